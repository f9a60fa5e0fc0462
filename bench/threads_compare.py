#!/usr/bin/env python3
"""Speed-up of a run from 1 to N threads (myodem run --threads), A/B interleaved.

Runs xml_scenarios/bench_lattice.xml (the benchmark lattice pulled in
tension through the whole host pipeline: BondSpring, IsometricHold,
ForceSensor, integration) with --threads 1 and --threads N alternately and
prints, for each pair, the time of the time loop (run.json, --profile: the
per-step phases, not the plugins' one-off init) and the ratio; then the
median.

  python3 bench/threads_compare.py --build build --nx 40 --ny 40 --nz 25 --steps 1000 --pairs 5
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_int


def run(build, args, threads, folder):
    """Seconds of the time loop: the per-step phases of --profile (every step
    timed), i.e. the 'pull' step without its plugins' one-off init (packing
    and sorting the springs, which is serial and differs with the threads)."""
    cmd = [os.path.join(build, "bin", "myodem"), "run", "xml_scenarios/bench_lattice.xml", "--quiet",
           "--force", "--out", folder, "--threads", str(threads), "--profile",
           "--set", f"nx={args.nx}", "--set", f"ny={args.ny}", "--set", f"nz={args.nz}",
           "--set", f"steps={args.steps}", "--set", f"renumber={args.renumber}"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(folder, "run.json")) as f:
        j = json.load(f)
    phases = j["timings"]["phase_seconds"]
    loop = sum(v for name, v in phases.items() if name not in ("build", "init"))
    return loop, j["model"]["elements"], j["model"]["bonds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--nx", type=positive_int, default=40)
    ap.add_argument("--ny", type=positive_int, default=40)
    ap.add_argument("--nz", type=positive_int, default=25)
    ap.add_argument("--steps", type=positive_int, default=1000)
    ap.add_argument("--threads", type=positive_int, default=2)
    ap.add_argument("--pairs", type=positive_int, default=5)
    ap.add_argument("--renumber", choices=["none", "morton"], default="none",
                    help="element order of the lattice (BuildLattice renumber=)")
    args = ap.parse_args()
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        print(f"lattice {args.nx}x{args.ny}x{args.nz} ({args.renumber} order), {args.steps} steps, 1 vs {args.threads} threads, {args.pairs} pairs")
        print("pair   1 thread (s)   %d threads (s)   speed-up" % args.threads)
        for p in range(args.pairs):
            one, n, nb = run(args.build, args, 1, os.path.join(tmp, "one"))
            many, _, _ = run(args.build, args, args.threads, os.path.join(tmp, "many"))
            ratios.append(one / many)
            print(f"{p + 1:4d}   {one:12.4f}   {many:13.4f}   {one / many:7.2f}x")
        print(f"elements {n}, bonds {nb}; median speed-up {statistics.median(ratios):.2f}x "
              f"(range {min(ratios):.2f}-{max(ratios):.2f})")


if __name__ == "__main__":
    sys.exit(main())
