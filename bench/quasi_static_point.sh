#!/usr/bin/env bash
# One maximal-isometric point (strain 0, alpha 1) of the pennate MTC with the
# quasi-static options, one after the other on one core: the wall time, the
# iterations or steps, the force and the fraction of overstretched fiber
# springs of each.
#   bench/quasi_static_point.sh [build] [resolution] [protocols]
#   resolution: coarse (24 fibers, r = 1 mm), medium (100 fibers,
#   r = 0.5 mm) or paper (400 fibers, r = 0.3 mm; the dynamic runs take
#   10-40 minutes each)
#   protocols: a comma-separated subset of
#   dyn0.1,dyn1,dyn3,relax4,relax20 (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
resolution=${2:-medium}
protocols=${3:-dyn0.1,dyn1,dyn3,relax4,relax20}
case "$resolution" in
  coarse) model=(--set fibers=24 --set element_radius=1e-3 --set aponeurosis_layers=1 --set finger_length=1) ;;
  medium) model=(--set fibers=100 --set element_radius=0.5e-3) ;;
  paper) model=() ;;
  *) echo "resolution: coarse, medium or paper" >&2; exit 2 ;;
esac
cpu=${MYODEM_BENCH_CPU:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# dynamic: masses scaled to a 3 us step, 100 ms settles, the ramp in seconds,
# equilibrium guard 10 mN; relax: the ramp's levels (settle 0), 0.1 mN
printf '%-9s %10s %12s %10s %9s %s\n' protocol wall_s steps F_max_N angle_deg overstretched_fibers
for p in ${protocols//,/ }; do
  case "$p" in
    dyn*) args=(--set stretch_duration=0.01 --set settle=0.1 --set "ramp_duration=${p#dyn}" --set mass_scaling=3e-6
                --set max_residual_force=1e-2) ;;
    relax*) args=(--set solver=relax --set "load_levels=${p#relax}" --set force_tolerance=1e-4
                  --set stretch_duration=0.05 --set settle=0 --set ramp_duration=0.1) ;;
    *) echo "unknown protocol $p" >&2; exit 2 ;;
  esac
  taskset -c "$cpu" "$build/bin/myodem" run xml_scenarios/pennate_mtc.xml --set strain=0 "${model[@]}" "${args[@]}" \
      --out "$tmp/$p" --quiet > /dev/null 2>&1 || true
  python3 - "$tmp/$p/run.json" "$p" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
if j["status"] != "completed":
    print(f"{sys.argv[2]:9s} failed: {j.get('message', '')}")
    sys.exit(0)
f = j["steps"][-1]["final"]
steps = sum(s["time_steps"] for s in j["steps"][1:])
print(f"{sys.argv[2]:9s} {j['timings']['wall_seconds']:10.1f} {steps:12d} {f['hold.reaction']:10.4f} "
      f"{f['pennation.mean_angle']:9.2f} {f['active.fiber.overstretched_fraction']:.4f}")
EOF
done
