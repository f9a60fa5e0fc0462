#!/usr/bin/env python3
"""The cost of a small model's step: two builds, A/B interleaved.

Runs one single-fiber isometric point (xml_scenarios/single_fiber_isometric.xml,
4 elements, 3 springs: the model of the quickstart's sweep) with build A and
build B alternately, each pinned to one core with `taskset -c CPU`, and
prints each pair's CPU time (user + system of the child, from getrusage, so
time stolen by other guests of the machine does not count), the time per
step, the ratio B/A, and the median ratio. It also checks that both builds
give the same final force to the last bit (a change of speed only).

  python3 bench/small_model_compare.py --a /path/to/old/build --b build --pairs 10
"""
import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_float, positive_int

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_point(build, out, cpu, ramp):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cmd = ["taskset", "-c", str(cpu), os.path.join(build, "bin", "myodem"), "run",
           os.path.join(ROOT, "xml_scenarios", "single_fiber_isometric.xml"), "--quiet", "--out", out,
           "--set", "ramp_duration=%g" % ramp]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(os.path.join(out, "run.json")) as f:
        j = json.load(f)
    steps = j["timings"]["total_time_steps"]
    force = j["steps"][-1]["final"]["hold.reaction"]
    return cpu_s, steps, force


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--a", required=True, help="build folder A (the reference)")
    p.add_argument("--b", required=True, help="build folder B")
    p.add_argument("--pairs", type=positive_int, default=10)
    p.add_argument("--cpu", type=int, default=1, help="core for taskset")
    p.add_argument("--ramp", type=positive_float, default=0.3,
                   help="activation ramp (s): 0.3 gives about 6e6 steps (the paper's 10 s: 3e7)")
    args = p.parse_args()
    for b in (args.a, args.b):
        if not os.path.exists(os.path.join(b, "bin", "myodem")):
            sys.exit("small_model_compare.py: no %s/bin/myodem: build it first" % b)
    if not shutil.which("taskset"):
        sys.exit("small_model_compare.py: taskset (util-linux) is needed")
    work = tempfile.mkdtemp(prefix="small_model_")
    ratios = []
    print("single fiber point (4 elements, 3 springs), ramp %g s, taskset -c %d, %d pairs" %
          (args.ramp, args.cpu, args.pairs))
    print("pair   A cpu (s)   B cpu (s)   A us/step   B us/step   B/A")
    forces = set()
    try:
        for k in range(args.pairs):
            res = []
            for tag, build in (("a", args.a), ("b", args.b)):
                out = os.path.join(work, "%s%d" % (tag, k))
                res.append(run_point(build, out, args.cpu, args.ramp))
                shutil.rmtree(out)
            (ta, sa, fa), (tb, sb, fb) = res
            forces.update((fa, fb))
            ratios.append(tb / ta)
            print("%4d   %9.3f   %9.3f   %9.4f   %9.4f   %.3f" %
                  (k + 1, ta, tb, 1e6 * ta / sa, 1e6 * tb / sb, tb / ta))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("median B/A %.3f (range %.3f-%.3f)" % (statistics.median(ratios), min(ratios), max(ratios)))
    if len(forces) == 1:
        print("final force the same in every run: %r N" % forces.pop())
    else:
        print("final forces differ: %s" % sorted(forces))
        sys.exit(1)


if __name__ == "__main__":
    main()
