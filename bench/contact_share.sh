#!/usr/bin/env bash
# Share of contact detection in a step of the default pennate MTC, stretched
# at the protocol's rate (10% in 1 s) for a few thousand steps: the
# stretch lasts 3e-4 s (strain 3e-5), run with --profile (the table's
# 'contacts' line; run.json has the ODE collide calls).
#   bench/contact_share.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# the protocol's rate, 10% in 1 s: 3e-5 strain in 3e-4 s; no picture
"$build/bin/myodem" run xml_scenarios/pennate_mtc.xml --set strain=3e-5 --set stretch_duration=3e-4 \
    --set settle=0 --set ramp_duration=1e-7 --out "$tmp/run" --quiet --profile
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('elements', j['model']['elements'], 'bonds', j['model']['bonds'], 'contacts', j['contacts'])" "$tmp/run/run.json"
