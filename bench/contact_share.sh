#!/usr/bin/env bash
# Share of contact detection in a step of the default pennate MTC, stretched
# at the protocol's rate (10% in 1 s) for a few thousand steps: a copy of
# xml_scenarios/pennate_mtc.xml whose stretch step lasts 3e-4 s, run with
# --profile (the table's 'contacts' line; run.json has the ODE collide calls).
#   bench/contact_share.sh [build]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed -e 's|<Step label="stretch" duration="${stretch_duration}+${settle}" max_quasi_static="${max_quasi_static}"/>|<Step label="stretch" duration="3e-4"/>|' \
    -e 's|<Step label="activate" duration="${ramp_duration}+${settle}" max_quasi_static="${max_quasi_static}"/>|<Step label="activate" duration="1e-6"/>|' \
    -e 's|<ModelPicture[^>]*/>||' \
    xml_scenarios/pennate_mtc.xml > "$tmp/pennate_rate.xml"
"$build/bin/myodem" run "$tmp/pennate_rate.xml" --set strain=0.1 --out "$tmp/run" --quiet --profile
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('elements', j['model']['elements'], 'bonds', j['model']['bonds'], 'contacts', j['contacts'])" "$tmp/run/run.json"
