#!/usr/bin/env python3
"""Replays a finished family of curves (`myodem sweep --by`) through the
two ways of scheduling its points, for a number of jobs: the curves one
after the other (each with the jobs to itself, as before 2026-12-17) and
the curves sharing the jobs (what `myodem sweep --by` does now: a curve's
points first, a point waiting for its neighbour's state letting the next
curve's start).

Each point's measured times come from its run.json (the wall time of its
steps; a continued point's successor may start once the step it continues
from has ended), so the replay answers "how long would this family take
on N cores" without running it again. Spawn and tabulation overheads are
ignored, and the points are assumed to take as long on N cores as they
took when measured.

  python3 bench/family_schedule.py FAMILY_FOLDER [--jobs 2,4,8]
"""
import argparse
import glob
import heapq
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_int_list


def load_curve(folder):
    """(values, times, predecessor) of one curve's sweep folder."""
    with open(os.path.join(folder, "sweep.json")) as f:
        sweep = json.load(f)
    step = sweep.get("continuation", "")
    values = [float(v) for v in sweep["values"]]
    times = {}
    for d in glob.glob(os.path.join(folder, "points", "*")):
        value = float(os.path.basename(d).split("=", 1)[1])
        with open(os.path.join(d, "run.json")) as f:
            run = json.load(f)
        wall, ready, passed = 0.0, None, False
        for s in run["steps"]:
            wall += s.get("wall_seconds", 0.0)
            if s["label"] == step:
                ready, passed = wall, True
        times[value] = (wall, ready if passed else wall)
    missing = [v for v in values if v not in times]
    if missing:
        sys.exit(f"{folder}: no run.json for {missing}: replay a finished family")
    predecessor = {}
    if step:
        anchor = min(range(len(values)), key=lambda k: abs(values[k]))
        for k, v in enumerate(values):
            if k != anchor:
                predecessor[v] = values[k - 1] if k > anchor else values[k + 1]
    return values, times, predecessor


def start_order(values, predecessor):
    def depth(v):
        n = 0
        while v in predecessor:
            v, n = predecessor[v], n + 1
        return n
    return sorted(values, key=depth)  # stable: as the sweep sorts its points


def replay(curves, jobs):
    """Wall time of the points of `curves` (a list) sharing `jobs` jobs."""
    waiting = [(c, v) for c, (values, _, pred) in enumerate(curves) for v in start_order(values, pred)]
    now, running, ready_at = 0.0, [], {}
    while waiting or running:
        k = 0
        while k < len(waiting) and len(running) < jobs:
            c, v = waiting[k]
            _, times, pred = curves[c]
            p = pred.get(v)
            if p is None or ready_at.get((c, p), float("inf")) <= now:
                wall, ready = times[v]
                ready_at[(c, v)] = now + ready
                heapq.heappush(running, now + wall)
                waiting.pop(k)
            else:
                k += 1
        events = running[:1] + [ready_at[(c, curves[c][2][v])] for c, v in waiting
                                if (c, curves[c][2].get(v)) in ready_at and ready_at[(c, curves[c][2][v])] > now]
        now = min(events)
        while running and running[0] <= now:
            heapq.heappop(running)
    return now


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("family", help="a finished family folder (with family.json)")
    ap.add_argument("--jobs", type=positive_int_list, default="2,4,8", help="job counts to replay, comma-separated")
    args = ap.parse_args()
    manifest = os.path.join(args.family, "family.json")
    if not os.path.exists(manifest):
        sys.exit(f"{args.family}: no family.json (not a family of curves)")
    with open(manifest) as f:
        family = json.load(f)
    # the curves in the order the family runs them (family.json's by_values)
    by_folder = {float(os.path.basename(d).split("=", 1)[1]): d
                 for d in glob.glob(os.path.join(args.family, family["by"] + "=*"))
                 if os.path.exists(os.path.join(d, "sweep.json"))}
    missing = [b for b in family["by_values"] if float(b) not in by_folder]
    if missing:
        sys.exit(f"{args.family}: no curve folder for {family['by']} = {missing}")
    curves = [load_curve(by_folder[float(b)]) for b in family["by_values"]]
    total = sum(w for _, times, _ in curves for w, _ in times.values())
    print(f"{args.family}: {len(curves)} curves, {sum(len(v) for v, _, _ in curves)} points, "
          f"{total:.0f} s of point time")
    print("jobs | one curve after the other | curves sharing the jobs | point time / jobs | gain")
    for jobs in args.jobs:
        one_by_one = sum(replay([c], jobs) for c in curves)
        shared = replay(curves, jobs)
        print(f"{jobs} | {one_by_one:.0f} s | {shared:.0f} s | {total / jobs:.0f} s | {one_by_one / shared:.2f}x")


if __name__ == "__main__":
    main()
