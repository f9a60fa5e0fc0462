#!/usr/bin/env python3
"""Test of scripts/force_paths_plot.py on a real force_paths.csv.

1. The test suite's coarse pennate MTC (24 fibers), relaxed at 0% strain
   with force_paths="tendon_top_whole,fiber_ends_top": the script's chart is
   a PNG; its data file has, for each set, the plugins whose z force on the
   set is above 1e-6 of the set's largest (every other one is 0 or below
   it in the CSV) and the total last, each with the CSV's value to 17
   digits; the whole top tendon's total is minus the hold's reaction
   (force.csv) within 1e-3 N (the relaxation leaves up to 1e-4 N on each
   free element).
2. --step stretch --component x draws that step instead, into its own file,
   --time a relaxation level's rows (the nearest level) into one of its own,
   --series every level's value of each plugin shown (the CSV's);
   a step label with a quote and a slash gets a file name of its own.
3. A run folder without force_paths.csv, an unknown step and a file that
   is not a force_paths.csv are refused with exit 2 and a message naming
   what is wrong.

  force_paths_plot_check.py --myodem BUILD/bin/myodem --source SRC --work DIR
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys

PENNATE_COARSE = ["--set", "fibers=24", "--set", "element_radius=1e-3", "--set", "aponeurosis_layers=1",
                  "--set", "finger_length=1", "--set", "strain=0", "--set", "solver=relax",
                  "--set", "load_levels=4", "--set", "force_tolerance=1e-4", "--set", "stretch_duration=0.05",
                  "--set", "settle=0.1", "--set", "ramp_duration=0.1",
                  "--set", "force_paths=tendon_top_whole,fiber_ends_top"]


def check(condition, message):
    if not condition:
        print(f"FAIL: {message}", file=sys.stderr)
        sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--myodem", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    script = os.path.join(args.source, "scripts", "force_paths_plot.py")
    run = os.path.join(args.work, "pennate")
    subprocess.run([args.myodem, "run", os.path.join(args.source, "xml_scenarios", "pennate_mtc.xml"), "--quiet",
                    "--out", run] + PENNATE_COARSE, check=True)

    # 1. the default: the last step, z
    done = subprocess.run([sys.executable, script, run], capture_output=True, text=True)
    check(done.returncode == 0, f"the script failed: {done.stderr}")
    png = os.path.join(run, "force_paths_activate_z.png")
    with open(png, "rb") as f:
        check(f.read(8) == b"\x89PNG\r\n\x1a\n", f"{png} is not a PNG")
    rows = list(csv.DictReader(open(os.path.join(run, "force_paths.csv"))))
    panels = open(os.path.join(run, "force_paths_activate_z.dat")).read().strip().split("\n\n\n")
    gp = open(os.path.join(run, "force_paths_activate_z.gp")).read()
    check(len(panels) == 2, f"{len(panels)} panels, expected 2")
    for panel, name in zip(panels, ["tendon_top_whole", "fiber_ends_top"]):
        lines = panel.strip().split("\n")
        last = max(float(r["time [s]"]) for r in rows if r["step_label"] == "activate")
        check(lines[0] == f"# set {name}, step activate, t = {last:.17g} s, fz [N]", f"panel header {lines[0]!r}")
        mine = [r for r in rows if r["step_label"] == "activate" and r["set"] == name and float(r["time [s]"]) == last]
        largest = max(abs(float(r["fz [N]"])) for r in mine)
        wanted = [r for r in mine if r["source"] == "total" or abs(float(r["fz [N]"])) > 1e-6 * largest]
        got = lines[1:]
        check(len(got) == len(wanted), f"{name}: {len(got)} bars, expected {len(wanted)}")
        for i, (line, r) in enumerate(zip(got, wanted)):
            index, value, is_total = line.split(" ")
            check(int(index) == i, f"{name}: bar {i} numbered {index}")
            check(float(value) == float(r["fz [N]"]), f"{name}: {r['source']}: {value} against {r['fz [N]']}")
            check((is_total == "1") == (r["source"] == "total"), f"{name}: {r['source']} total flag {is_total}")
            label = "total" if r["source"] == "total" else f"{r['source']} (line {r['line']})"
            check(f'"{label}" {i}' in gp, f"{name}: no tick label {label!r} at bar {i} in the script")
        check(got[-1].split(" ")[2] == "1", f"{name}: the total is not last")
        if name == "tendon_top_whole":
            check(len(got) < len(mine), "no plugin left out of the tendon's panel (the fibers' own do not touch it)")
    reaction = float(list(csv.DictReader(open(os.path.join(run, "force.csv"))))[-1]["hold.reaction [N]"])
    total = [float(r["fz [N]"]) for r in rows
             if r["step_label"] == "activate" and r["set"] == "tendon_top_whole" and r["source"] == "total"][-1]
    check(abs(total + reaction) < 1e-3, f"whole top tendon {total} N against the reaction {reaction} N")
    check(f"chart: {png}" in done.stdout, f"the chart's path is not printed: {done.stdout}")

    # 2. another step and component, into its own file
    done = subprocess.run([sys.executable, script, run, "--step", "stretch", "--component", "x"],
                          capture_output=True, text=True)
    check(done.returncode == 0, f"--step stretch failed: {done.stderr}")
    check(os.path.isfile(os.path.join(run, "force_paths_stretch_x.png")), "no force_paths_stretch_x.png")

    # --time: a relaxation level's rows, the one nearest the time, in a file of its own
    levels = sorted({float(r["time [s]"]) for r in rows if r["step_label"] == "activate"})
    check(len(levels) == 4, f"the activation's levels: {levels}")
    done = subprocess.run([sys.executable, script, run, "--time", str(levels[0] + 1e-4)], capture_output=True, text=True)
    check(done.returncode == 0, f"--time failed: {done.stderr}")
    first = os.path.join(run, f"force_paths_activate_z_t{levels[0]:g}.dat")
    check(os.path.isfile(first), f"no {first}: {os.listdir(run)}")
    check(f"t = {levels[0]:.17g} s" in open(first).read(), f"{first} is not of the first level")

    # --series: a column per plugin shown, a row per level, the CSV's values
    done = subprocess.run([sys.executable, script, run, "--series"], capture_output=True, text=True)
    check(done.returncode == 0, f"--series failed: {done.stderr}")
    check(os.path.isfile(os.path.join(run, "force_paths_series_activate_z.png")), "no series chart")
    series = open(os.path.join(run, "force_paths_series_activate_z.dat")).read().strip().split("\n\n\n")
    check(len(series) == 2, f"{len(series)} series panels, expected 2")
    for panel, name in zip(series, ["tendon_top_whole", "fiber_ends_top"]):
        head, *lines = panel.strip().split("\n")
        shown = head.split(": time, then ")[1].split(", ")
        check(shown[-1] == "total", f"{name}: the total is not the last curve: {shown}")
        check(len(lines) == len(levels), f"{name}: {len(lines)} times, expected {len(levels)}")
        for line, t in zip(lines, levels):
            cells = [float(c) for c in line.split()]
            check(cells[0] == t, f"{name}: time {cells[0]} against {t}")
            for src, v in zip(shown, cells[1:]):
                want = [float(r["fz [N]"]) for r in rows if r["step_label"] == "activate" and r["set"] == name
                        and r["source"] == src and float(r["time [s]"]) == t][0]
                check(v == want, f"{name} {src} at {t}: {v} against {want}")

    # a step label with a quote and a slash: a file name of its own, the
    # label shown as it is (the CSV's quoting read back)
    odd = os.path.join(args.work, "odd")
    os.makedirs(odd)
    with open(os.path.join(run, "force_paths.csv"), newline="") as f, \
            open(os.path.join(odd, "force_paths.csv"), "w", newline="") as g:
        writer = csv.writer(g)
        for cells in csv.reader(f):
            writer.writerow([("it's/\"odd\"" if cells[0] == "stretch" else cells[0])] + cells[1:])
    done = subprocess.run([sys.executable, script, odd, "--step", "it's/\"odd\""], capture_output=True, text=True)
    check(done.returncode == 0, f"an odd step label: {done.stderr}")
    check(os.path.isfile(os.path.join(odd, "force_paths_it_s__odd__z.png")), f"no chart for the odd label: {os.listdir(odd)}")

    # 3. refusals
    empty = os.path.join(args.work, "empty")
    os.makedirs(empty)
    not_csv = os.path.join(args.work, "force.csv")
    shutil.copy(os.path.join(run, "force.csv"), not_csv)
    for argv, words in [([empty], "no force_paths.csv"),
                        ([run, "--step", "activat"], "no step 'activat' (its steps: stretch, activate)"),
                        ([not_csv], "not a force_paths.csv"),
                        ([run, "--series", "--time", "0.2"], "give one of them")]:
        done = subprocess.run([sys.executable, script] + argv, capture_output=True, text=True)
        check(done.returncode == 2, f"{argv}: exit {done.returncode}, expected 2")
        check(words in done.stderr, f"{argv}: {done.stderr!r} does not say {words!r}")
    print("force_paths_plot: all checks passed")


if __name__ == "__main__":
    main()
