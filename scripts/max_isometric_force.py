#!/usr/bin/env python3
"""Maximal isometric force (alpha = 1, held at 0% global strain) of every
architecture of the paper's Figure 4, beside the paper's Figure 8a, and of
the pennate MTC at 10-40 degrees: one table and one bar chart.

  python3 scripts/max_isometric_force.py                   # coarse models (minutes)
  python3 scripts/max_isometric_force.py --resolution paper  # 400 fibers (see below)

Each architecture is one `myodem run` of its scenario in xml_scenarios/ with
strain=0 (no stretch) and the activation ramp; the force is hold.reaction at
the end of the activation. Since a coarse model has fewer fibers than the
paper's 400, the table also gives the force per fiber relative to Fmax
(F / (fibers x 0.3 N)), the quantity that compares across resolutions; the
paper's values are converted the same way (400 x 0.3 N = 120 N).

Both resolutions use the same fast protocol: masses scaled to a 3 us time
step (validated against physical masses on the coarse pennate MTC,
tests/scenarios/test_quasi_static.cc), a 100 ms activation ramp and settles
(100 ms coarse, 300 ms at the paper's resolution, whose fibers have twice
the springs and settle slower), and an equilibrium guard: a run whose free
elements still feel more than 10 mN fails instead of giving a number.
--resolution paper runs the 400-fiber models (the parallelepipeds: 1.1e5
elements, 1.3e6 springs, about 25 minutes each on one core; the pennate
MTCs: 3.6e4 elements, a few minutes each). The validation holds at the
coarse resolution only: at the paper's, fiber springs localise at the peak
of equation 1 and the force depends on the protocol (the 20-degree pennate
MTC: 64 N with this one, 69 N with a 1 s ramp, 71 N with 3 s; see
xml_scenarios/README.md).
--protocol relax relaxes each model to static equilibrium instead
(solver=relax, the activation in 2 load levels, alpha 0.5 and 1, net forces
below 0.1 mN; at the paper's resolution the contact skin is one radius,
3e-4 m): the relaxed column of xml_scenarios/README.md's paper-resolution
table (aligned parallelepiped 165 s, pennate MTCs 2-4 minutes, angled
parallelepiped 14 minutes, cylinder 2-4 minutes on one core).
The angled equivalent MTCs are built as their scenarios build them by
default: the parallelepiped oblique (sheared along the fibers, every fiber
from tendon to tendon), the cylinder upright (along z, the fibers clipped
by its sides, shorter at the surface); --construction oblique or upright
builds both one way (BuildEquivalentMTC README; the oblique cylinder at
the paper's resolution relaxes in 48 minutes).
--set NAME=VALUE changes the protocol, e.g. --set ramp_duration=1, or a
model parameter, e.g. --set ecm_compression=2; each goes to the scenarios
that declare that Param (ecm_compression to the MTCs, not to the single
fiber), and a name no scenario declares is refused before anything runs,
as are strain, angle and construction (the table's own: 0 strain,
Figure 4's angles and --angles, --construction).
The table gives, for each run, the fraction of its fiber springs left
overstretched past lc at the end (ActiveFiberLaw's
active.fiber.overstretched_fraction: where the fibers localised; with
--set active_region=..., of the active fibers' springs only;
scripts/fiber_strain_profile.py shows where along them), and the MTCs'
mean fiber angle and end-to-end fiber strain at the end
(PennationSensor's pennation.mean_angle and pennation.mean_fiber_strain:
held at 0% strain between stiff tendons, a fiber shortens as it turns
towards the axis, so the boxes' and the 10-degree MTC's fibers keep their
length; xml_scenarios/README.md, "Why the 10-degree MTC localises most").
The exit status is 1 if a run failed (the table and the chart are still
written, the failed rows empty).
"""
import argparse
import concurrent.futures
import csv
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree

from argtypes import positive_int

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# written first into --out: the mark of a folder --force may replace
MARKER = "max_isometric_force.json"
FMAX = 0.3  # N per fiber

# the fast protocol (see the docstring), and its longer settle at the
# paper's resolution
COARSE_TIMING = {"stretch_duration": "0.01", "settle": "0.1", "ramp_duration": "0.1",
                 "mass_scaling": "3e-6", "max_residual_force": "1e-2"}
PAPER_TIMING = dict(COARSE_TIMING, settle="0.3")
# relaxation: the ramp's 0.2 s (ramp + settle) in 4 levels, i.e. the
# activation at alpha 0.5 and 1 and twice at 1
RELAX = {"solver": "relax", "load_levels": "4", "force_tolerance": "1e-4", "stretch_duration": "0.05",
         "settle": "0.1", "ramp_duration": "0.1"}
# parameters the table itself is defined by, not to be changed by --set
RESERVED = {"strain": "the maximal isometric force is at 0 strain, which every run uses",
            "angle": "the equivalent MTCs' angles are Figure 4's; the pennate MTCs' are --angles",
            "construction": "use --construction"}
# scenarios with a contact list (contact_skin) and with a construction
MTC_SCENARIOS = ("mtc_parallelepiped_aligned.xml", "mtc_parallelepiped_angled.xml", "mtc_cylinder_angled.xml",
                 "pennate_mtc.xml")
ANGLED = ("mtc_parallelepiped_angled.xml", "mtc_cylinder_angled.xml")

# architecture, scenario, paper value (N), coarse overrides, paper fibers
ARCHITECTURES = [
    ("1 fiber + tendons", "single_fiber_isometric.xml", 0.3, {"fiber_springs": None}, 1),
    ("parallelepiped, aligned", "mtc_parallelepiped_aligned.xml", 104.1, {"fibers": "16"}, 400),
    ("parallelepiped, 20 deg", "mtc_parallelepiped_angled.xml", 68.8, {"fibers": "16"}, 400),
    ("cylinder, 20 deg", "mtc_cylinder_angled.xml", 37.3, {"fibers": "16"}, 400),
]
PENNATE_COARSE = {"fibers": "24", "element_radius": "1e-3", "aponeurosis_layers": "1", "finger_length": "1"}


def scenario_params(scenario):
    """{name: default value} of a scenario's <Param> elements."""
    root = xml.etree.ElementTree.parse(os.path.join(ROOT, "xml_scenarios", scenario)).getroot()
    return {param.get("name"): param.get("value") for param in root.iter("Param")}


def make_jobs(args, angles, extra, declared):
    """(name, scenario, paper value, overrides, fibers) of each run, in the table's order."""
    def protocol(scenario):
        if args.protocol == "relax":
            timing = dict(RELAX)
            if args.resolution == "paper" and scenario in MTC_SCENARIOS:
                timing["contact_skin"] = "3e-4"
        else:
            timing = dict(COARSE_TIMING) if args.resolution == "coarse" else dict(PAPER_TIMING)
        if scenario in ANGLED and args.construction != "default":
            timing["construction"] = args.construction
        return timing

    jobs = []
    for name, scenario, paper, coarse, paper_fibers in ARCHITECTURES:
        overrides = protocol(scenario)
        if args.resolution == "coarse":
            overrides.update(coarse)
        overrides.update({k: v for k, v in extra.items() if k in declared[scenario]})
        fibers = int(overrides.get("fibers") or paper_fibers) if scenario != "single_fiber_isometric.xml" else 1
        if scenario in ANGLED:
            name += ", " + overrides.get("construction", declared[scenario]["construction"])
        jobs.append((name, scenario, paper, overrides, fibers))
    for angle in angles:
        overrides = protocol("pennate_mtc.xml")
        if args.resolution == "coarse":
            overrides.update(PENNATE_COARSE)
        overrides["angle"] = angle
        overrides.update({k: v for k, v in extra.items() if k in declared["pennate_mtc.xml"]})
        fibers = int(overrides.get("fibers", 400))
        jobs.append((f"pennate, {angle} deg", "pennate_mtc.xml", None, overrides, fibers))
    return jobs


def set_options(overrides):
    out = ["--set", "strain=0"]
    for k, v in overrides.items():
        if v is not None:
            out += ["--set", f"{k}={v}"]
    return out


def check_command(myodem, scenario, overrides):
    return [myodem, "check", os.path.join(ROOT, "xml_scenarios", scenario)] + set_options(overrides)


def run_one(myodem, scenario, overrides, folder):
    cmd = [myodem, "run", os.path.join(ROOT, "xml_scenarios", scenario), "--quiet", "--force", "--out",
           folder] + set_options(overrides)
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if not os.path.exists(os.path.join(folder, "run.json")):
        # refused before the run started (e.g. a bad parameter value): myodem's message
        lines = [l for l in done.stdout.splitlines() if l.strip()]
        return None, (lines[0] if lines else f"myodem exited with status {done.returncode}"), None
    try:
        with open(os.path.join(folder, "run.json")) as f:
            j = json.load(f)
    except ValueError as e:  # e.g. a run killed while it wrote run.json
        return None, f"{folder}/run.json unreadable ({e})", None
    if j["status"] != "completed":
        return None, j.get("message", "failed"), j
    final = j["steps"][-1]["final"]
    return final["hold.reaction"], "", j


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--resolution", choices=["coarse", "paper"], default="coarse")
    ap.add_argument("--angles", default="10,20,30,40", help="pennation angles (deg)")
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "max_isometric_force"))
    ap.add_argument("--protocol", choices=["fast", "relax"], default="fast",
                    help="fast: the dynamic protocol above; relax: dynamic relaxation to static equilibrium")
    ap.add_argument("--construction", choices=["default", "oblique", "upright"], default="default",
                    help="how the angled equivalent MTCs are built: each scenario's default (parallelepiped "
                         "oblique, cylinder upright) or both one way (BuildEquivalentMTC README)")
    ap.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1, help="runs at a time (>= 1)")
    ap.add_argument("--force", action="store_true", help="replace --out if it exists")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="an extra parameter for every run, after the protocol's (repeatable), "
                         "e.g. --set solver=relax --set load_levels=4")
    args = ap.parse_args()
    extra = {}
    for item in args.set:
        name, eq, value = item.partition("=")
        if not eq or not name:
            sys.exit(f"--set {item}: expected NAME=VALUE")
        extra[name] = value
    # what the table is about is the script's: its own options set it
    for name, why in RESERVED.items():
        if name in extra:
            sys.exit(f"--set {name}={extra[name]}: {why}; nothing was run")
    # each --set goes to the scenarios that declare it (e.g. ecm_compression
    # to the MTCs, not to the single fiber); a name none declares is a typo
    angles = [a.strip() for a in args.angles.split(",") if a.strip()]
    for a in angles:
        try:
            ok = 0.0 < float(a) < 90.0
        except ValueError:
            ok = False
        if not ok:
            sys.exit(f"--angles {args.angles}: '{a}' is not a pennation angle in degrees, between 0 and 90 "
                     "(e.g. --angles 10,20,30,40); nothing was run")
    scenarios = sorted({a[1] for a in ARCHITECTURES} | ({"pennate_mtc.xml"} if angles else set()))
    declared = {sc: scenario_params(sc) for sc in scenarios}
    for name in extra:
        missing = [sc for sc in scenarios if name not in declared[sc]]
        if len(missing) == len(scenarios):
            sys.exit(f"--set {name}={extra[name]}: no scenario run here has a Param '{name}' "
                     f"({', '.join(scenarios)}); nothing was run")
        if missing:
            print(f"note: --set {name} is not passed to {', '.join(missing)} (no such Param)")
    myodem = os.path.join(args.build, "bin", "myodem")
    if not os.path.exists(myodem):
        sys.exit(f"{myodem}: not built (run scripts/build.sh)")
    jobs = make_jobs(args, angles, extra, declared)
    # every run checked first (`myodem check`, nothing written): a bad
    # --set value is refused here, not run by run after the folder is made
    for name, scenario, paper, overrides, fibers in jobs:
        done = subprocess.run(check_command(myodem, scenario, overrides), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
        if done.returncode != 0:
            lines = [l for l in done.stdout.splitlines() if l.strip()]
            sys.exit(f"{name}: {lines[-1] if lines else 'myodem check failed'}\nnothing was run")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        sys.exit(f"{args.out}: exists and is not a folder; nothing was run")
    if os.path.exists(args.out) and os.listdir(args.out):
        if not args.force:
            sys.exit(f"{args.out}: exists and is not empty; nothing was overwritten (use --force or --out)")
        # --force replaces this script's folder only (its runs/ or table),
        # never the current folder or one holding it
        out = os.path.realpath(args.out)
        if os.path.commonpath([out, os.getcwd()]) == out:
            sys.exit(f"{args.out}: is the current folder or holds it; --force does not empty it (nothing was touched)")
        if not os.path.exists(os.path.join(out, MARKER)):
            sys.exit(f"{args.out}: is not a folder of this script (no {MARKER}); --force replaces only "
                     "such a folder, so nothing was touched (choose another --out)")
        shutil.rmtree(args.out)
    os.makedirs(os.path.join(args.out, "runs"))
    with open(os.path.join(args.out, MARKER), "w") as f:
        json.dump({"script": "max_isometric_force.py", "argv": sys.argv[1:]}, f, indent=1)

    print(f"maximal isometric force, {args.resolution} resolution, {args.protocol} protocol, "
          f"{args.construction} angled MTCs, {len(jobs)} runs, {args.jobs} at a time")
    rows = []
    width = max(len(job[0]) for job in jobs) + 1
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {}
        for k, (name, scenario, paper, overrides, fibers) in enumerate(jobs):
            folder = os.path.join(args.out, "runs", f"{k:02d}_" + name.replace(" ", "_").replace(",", ""))
            futures[pool.submit(run_one, myodem, scenario, overrides, folder)] = (name, scenario, paper, fibers, folder)
        for future in concurrent.futures.as_completed(futures):
            name, scenario, paper, fibers, folder = futures[future]
            force, message, j = future.result()
            print(f"  {name:{width}s} {'failed: ' + message if force is None else f'{force:.4g} N'}")
            if j is None:  # no run folder: no model either
                rows.append((name, scenario, fibers, None, paper, "", "", float("nan"), folder, None, None, None))
            else:
                # how much the fiber springs localised (ActiveFiberLaw: past lc, no active force)
                last = (j.get("steps") or [{}])[-1].get("final", {})
                over = last.get("active.fiber.overstretched_fraction")
                # the fibers' geometry at the end (PennationSensor; none in the single fiber's scenario)
                angle = last.get("pennation.mean_angle")
                shortening = last.get("pennation.mean_fiber_strain")
                rows.append((name, scenario, fibers, force, paper, j["model"]["elements"], j["model"]["bonds"],
                             j["timings"]["wall_seconds"], folder, over, angle, shortening))
    order = {job[0]: k for k, job in enumerate(jobs)}
    rows.sort(key=lambda r: order[r[0]])

    table = os.path.join(args.out, "table.csv")
    with open(table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["architecture", "fibers", "elements", "bonds", "F_max [N]", "F_max / (fibers x Fmax) [1]",
                    "paper F_max [N]", "paper F_max / (paper's fibers x Fmax) [1]", "deviation of the ratio [%]",
                    "overstretched fiber springs [%]", "mean fiber angle [deg]", "fiber end-to-end strain [%]",
                    "wall time [s]", "run folder"])
        for name, scenario, fibers, force, paper, ne, nb, wall, folder, over, angle, shortening in rows:
            ratio = force / (fibers * FMAX) if force is not None else float("nan")
            paper_fibers = 1 if scenario == "single_fiber_isometric.xml" else 400
            paper_ratio = paper / (paper_fibers * FMAX) if paper is not None else float("nan")
            dev = 100.0 * (ratio - paper_ratio) / paper_ratio if paper is not None and force is not None else float("nan")
            dev = round(dev, 1) + 0.0  # a deviation of -0.04% is 0.0, not -0.0
            w.writerow([name, fibers, ne, nb, "nan" if force is None else f"{force:.6g}", f"{ratio:.4f}",
                        "" if paper is None else paper, "" if paper is None else f"{paper_ratio:.4f}",
                        "" if paper is None or force is None else f"{dev:+.1f}",
                        "" if over is None or force is None else f"{100.0 * over:.2f}",
                        "" if angle is None or force is None else f"{angle:.2f}",
                        "" if shortening is None or force is None else f"{100.0 * shortening:+.2f}", f"{wall:.2f}",
                        os.path.relpath(folder, args.out) if os.path.isdir(folder) else "(not created)"])

    # bar chart: the ratio per architecture, ours beside the paper's
    data = os.path.join(args.out, "max_isometric_force.dat")
    with open(data, "w") as f:
        f.write("# architecture ours paper\n")
        for name, scenario, fibers, force, paper, *_ in rows:
            paper_fibers = 1 if scenario == "single_fiber_isometric.xml" else 400
            # a failed run: a bar of 0 (with a NaN, gnuplot drops the row and its label)
            ours = force / (fibers * FMAX) if force is not None else 0
            theirs = paper / (paper_fibers * FMAX) if paper is not None else "NaN"
            # each bar says how many fibers it has: the coarse models are not the paper's 400
            f.write(f"\"{name} ({fibers})\" {ours} {theirs}\n")
    # a failed run is marked where its bar would be, not left as an empty slot
    failed_labels = "".join(f"set label \"failed\" at {k - 0.22}, 0.03 left rotate by 90 front tc rgb '#cc0000'\n"
                            for k, r in enumerate(rows) if r[3] is None)
    counts = sorted({r[2] for r in rows if r[1] != "single_fiber_isometric.xml"})
    models = (f"the paper's resolution, {', '.join(map(str, counts))} fibers" if args.resolution == "paper"
              else f"coarse models of {', '.join(map(str, counts))} fibers, not the paper's 400")
    # the protocol changes (--set) in the title, so the chart says what it shows
    changes = ([f"protocol={args.protocol}"] if args.protocol != "fast" else []) + \
              ([f"construction={args.construction}"] if args.construction != "default" else []) + \
              [f"{k}={v}" for k, v in extra.items()]
    label = ("\\n" + " ".join(changes)) if changes else ""
    script = os.path.join(args.out, "max_isometric_force.gp")
    with open(script, "w") as f:
        f.write(f"""set terminal pngcairo size 1100,650 enhanced font 'Sans,11'
set output 'max_isometric_force.png'
set title "Maximal isometric force per fiber, F_max / (fibers x 0.3 N): myodem ({models}; fibers in brackets)\\nbeside the paper's Figure 8a (400 fibers){label}" noenhanced font ',10'
set tmargin 5
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set boxwidth 0.9
set yrange [0:1.15]
set ylabel "F_max / (fibers x Fmax)" noenhanced
set xtics rotate by -30 noenhanced
set grid ytics
set key top right
set datafile missing 'NaN'
{failed_labels}plot 'max_isometric_force.dat' using 2:xtic(1) title 'myodem' lc rgb '#3366aa', \\
     '' using 3 title 'paper (Figure 8a)' lc rgb '#cc6633'
""")
    subprocess.run(["gnuplot", os.path.basename(script)], cwd=args.out, check=True)
    print(f"table: {table}")
    print(f"plot:  {os.path.join(args.out, 'max_isometric_force.png')}")
    failed = [r[0] for r in rows if r[3] is None]
    if failed:
        sys.exit(f"{len(failed)} of {len(rows)} runs failed ({'; '.join(failed)}): see the messages above "
                 "and each run folder")


if __name__ == "__main__":
    main()
