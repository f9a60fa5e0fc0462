#!/usr/bin/env bash
# Cost of the pennate MTC (20 deg) against its size: for three resolutions,
# a short stretch at the protocol's rate (10% in 1 s) with --profile, one
# core; prints elements, bonds, the auto time step, wall time per step and
# the steps and hours an isometric point takes with the paper's protocol
# (1 s stretch, 0.5 s settle, 10 s ramp, 0.5 s settle: 12 s simulated).
#   bench/mtc_cost.sh [build] [core]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
core=${2:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf "%-34s %9s %9s %10s %12s %12s %10s\n" resolution elements bonds dt_s step_ms point_steps point_h
run() {
  local label=$1 steps=$2; shift 2
  # the same rate as 10% in 1 s: 3e-5 strain in 3e-4 s
  taskset -c "$core" "$build/bin/myodem" run xml_scenarios/pennate_mtc.xml --quiet --profile --out "$tmp/$label" \
    --set strain=3e-5 --set stretch_duration=3e-4 --set settle=0 --set ramp_duration=1e-7 \
    --set vtk_every=1000000000 "$@" > /dev/null
  python3 - "$tmp/$label/run.json" "$label" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
stretch = [s for s in j["steps"] if s["label"] == "stretch"][0]
phases = j["timings"]["phase_seconds"]
loop = sum(phases.get(k, 0.0) for k in ("begin_step", "clear_forces", "contacts", "pre_force", "force",
                                         "post_force", "integrate", "end_of_step", "checks"))
steps = j["timings"]["total_time_steps"]
per_step = loop / steps
dt = stretch["time_step_s"]
point = 12.0 / dt
print("%-34s %9d %9d %10.3g %12.3f %12.3g %10.3g" % (sys.argv[2], j["model"]["elements"], j["model"]["bonds"], dt,
      1e3 * per_step, point, point * per_step / 3600))
PY
}
run "coarse: 24 fibers, r = 1 mm" 0 --set fibers=24 --set element_radius=1e-3 --set aponeurosis_layers=1 --set finger_length=1
run "medium: 100 fibers, r = 0.5 mm" 0 --set fibers=100 --set element_radius=0.5e-3
run "paper: 400 fibers, r = 0.3 mm" 0
