#!/usr/bin/env bash
# From nothing to the paper's Figure 7: installs the dependencies, builds,
# and runs the default experiment (the single-fiber force/length curve,
# strain -70% .. +70% every 1%, 141 isometric points on all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
echo
echo "== default experiment: single fiber, force/length curve (paper Figure 7)"
./build/bin/myodem sweep xml_scenarios/single_fiber_isometric.xml \
  --vary strain=-0.7:0.7:0.01 --out runs/single_fiber_curve "$@"
echo
echo "results: runs/single_fiber_curve/table.csv"
echo "plot:    runs/single_fiber_curve/force_length.png"
echo "points:  runs/single_fiber_curve/points/ (one run folder each: experiment.xml, run.json, force.csv)"
