#!/usr/bin/env python3
"""Cost of a force/length curve of the 20-degree pennate MTC.

Runs `myodem sweep xml_scenarios/pennate_mtc.xml` over a strain grid with one
of two protocols of bench/README.md and prints, per point, the relaxation
iterations (or time steps) of the stretch and of the activation, F_passive,
F_global, the largest net force on a free element at the end of the
activation and the point's wall time, then the totals and the sweep's own
wall time.

  --protocol relax     dynamic relaxation (0.1 mN, 4 load levels for the
                       activation; the default)
  --protocol dynamic   explicit dynamics with the masses scaled to 1e-5 s, a
                       10 ms stretch and 50 ms settles, a 0.1 s activation
                       ramp (the fast dynamic protocol: a fixed number of
                       time steps a point; the residual force says how near
                       equilibrium it ends)

  Every point runs with pictures=0 (no model.png, no VTK snapshots: 45 MB
  and 0.8 s a point at the paper's resolution).

  --continuation   each point starts from its neighbour's passive state
                   (myodem sweep --continuation stretch), the stretch in one
                   load level; without it every point is stretched from the
                   built model in 4 levels (the independent points)

Iterations do not drift with the machine; wall times do (quote them from one
run, two cores, nothing else running).

  python3 bench/curve_cost.py --build build --resolution medium \\
      --vary strain=-0.1:0.1:0.01 --continuation --out /tmp/curve_cont
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_int

RESOLUTIONS = {
    # fibers, element radius (m), contact skin (m), other settings
    "coarse": ("24", "1e-3", "0", ("aponeurosis_layers=1", "finger_length=1")),  # the tests' coarse model
    "medium": ("100", "0.5e-3", "5e-4", ()),
    "paper": ("400", "0.3e-3", "3e-4", ()),
}


def summary(folder):
    rows = []
    for d in glob.glob(os.path.join(folder, "points", "*")):
        try:
            with open(os.path.join(d, "run.json")) as f:
                j = json.load(f)
        except (OSError, ValueError):
            continue
        value = float(d.rsplit("=", 1)[1])
        steps = {s["label"]: s for s in j["steps"] if s["kind"] == "time"}

        def get(label, key, default=0):
            return steps[label].get(key, default) if label in steps else default

        def force(label):
            return steps[label]["final"].get("hold.reaction", float("nan")) if label in steps else float("nan")

        def work(label):
            return get(label, "relaxation_iterations") or get(label, "time_steps")

        def residual(label):
            return steps[label]["final"].get("residual_force", float("nan")) if label in steps else float("nan")

        rows.append((value, j["status"], work("stretch"), work("activate"), force("stretch"), force("activate"),
                     get("stretch", "wall_seconds") + get("activate", "wall_seconds"), "initial_state" in j,
                     residual("activate")))
    rows.sort()
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--resolution", choices=sorted(RESOLUTIONS), default="medium")
    ap.add_argument("--vary", default="strain=-0.1:0.1:0.01")
    ap.add_argument("--continuation", action="store_true")
    ap.add_argument("--protocol", choices=["relax", "dynamic"], default="relax")
    ap.add_argument("--jobs", type=positive_int, default=2)
    ap.add_argument("--out", required=True, help="sweep folder (resumed if it holds this sweep)")
    ap.add_argument("--summary-only", action="store_true", help="only print the summary of --out")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="one more override of the scenario, after the protocol's (repeatable), "
                         "e.g. --set numbering=structured")
    a = ap.parse_args()
    fibers, radius, skin, other = RESOLUTIONS[a.resolution]
    here = os.path.dirname(os.path.abspath(__file__))
    scenario = os.path.join(here, "..", "xml_scenarios", "pennate_mtc.xml")
    cmd = [os.path.join(a.build, "bin", "myodem"), "sweep", scenario, "--vary", a.vary, "--out", a.out, "-j", str(a.jobs)]
    if a.protocol == "relax":
        protocol = ("solver=relax", "load_levels=4", "force_tolerance=1e-4", "stretch_duration=0.05", "settle=0",
                    "ramp_duration=0.1")
    else:
        protocol = ("mass_scaling=1e-5", "stretch_duration=0.01", "settle=0.05", "ramp_duration=0.1")
    # no model picture or VTK snapshots in the points (45 MB and 0.8 s a
    # point at the paper's resolution)
    protocol += ("pictures=0",)
    for s in ("fibers=" + fibers, "element_radius=" + radius, "contact_skin=" + skin) + protocol + other:
        cmd += ["--set", s]
    for s in a.set:
        if "=" not in s:
            ap.error("--set %r: expected NAME=VALUE" % s)
        cmd += ["--set", s]
    if a.continuation:
        if a.protocol == "relax":
            cmd += ["--set", "stretch_levels=1"]
        cmd += ["--continuation", "stretch"]
    wall = None
    if not a.summary_only:
        print(" ".join(cmd), flush=True)
        t0 = time.monotonic()
        rc = subprocess.call(cmd)
        wall = time.monotonic() - t0
        if rc not in (0, 1):
            sys.exit(rc)
    rows = summary(a.out)
    unit = "it" if a.protocol == "relax" else "steps"
    print("%8s %-9s %12s %12s %11s %11s %10s %8s %s" % ("strain", "status", "stretch_" + unit, "activ_" + unit,
                                                       "F_passive", "F_global", "residual", "wall_s", "from"))
    for v, status, si, ai, fp, fg, w, continued, res in rows:
        print("%8.3f %-9s %12d %12d %11.4f %11.4f %10.2e %8.1f %s" % (v, status, si, ai, fp, fg, res, w,
                                                                     "neighbour" if continued else "built"))
    name = "iterations" if a.protocol == "relax" else "time steps"
    print("points %d, stretch %s %d, activation %s %d, point wall times summed %.0f s" %
          (len(rows), name, sum(r[2] for r in rows), name, sum(r[3] for r in rows), sum(r[6] for r in rows)))
    if wall is not None:
        print("sweep wall time %.0f s (%s jobs)" % (wall, a.jobs))


if __name__ == "__main__":
    main()
