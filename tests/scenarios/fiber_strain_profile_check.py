#!/usr/bin/env python3
"""Test of scripts/fiber_strain_profile.py against the host and against an
independent reading of the same snapshot.

1. A fiber of 8 springs in series (BuildFiber, elements jittered) stretched
   to +30% global strain, on the descending limb of equation 1, and
   activated (relaxed): the chain localises. The script's count of
   overstretched springs must be ActiveFiberLaw's
   active.fiber.overstretched_fraction x 8 (the plugin counts from the
   positions, the script from VtkWriter's bond_strain); with 8 bins each row
   must be the strain of the spring at that place along the fiber, read here
   from the snapshot (with the script's own read_vtp: its decoding is
   checked by the count against the plugin) and ordered by the springs'
   initial height, not walked as a chain (to 1e-5:
   the table has 6 significant digits); and the springs' strains weighted by
   their rest lengths must average to the fiber's strain (within 1e-6: the
   jittered springs are not exactly collinear, a second-order difference).
2. The test suite's coarse pennate MTC (24 fibers, elements numbered in
   Morton order by its builder, fibers rising along z), activated at 0%
   strain: the script must find every fiber spring of run.json's model in
   the 24 fibers, and every bin's mean strain must be the one computed here
   with each fiber's springs ordered by their initial height (to 1e-5), and
   every spring of fiber_strain_springs.csv must be in its place along its
   own fiber (to 1e-8: 9 significant digits); the summary's mean, min and
   max of the fibers' mean spring strains and the median strain of the
   springs not overstretched must be those computed here (to the digits
   printed).
3. A family whose springs do not join two elements of one fiber is refused
   with exit 2, as is an unknown one, each message naming the family.
4. Two ActiveFiberLaws on the family with two lc_ratios (fiber types): the
   script refuses to choose (exit 2, naming both and --lc-ratio), and runs
   with --lc-ratio.

  fiber_strain_profile_check.py --myodem BUILD/bin/myodem --source SRC --work DIR
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys

EXPERIMENT = """<?xml version="1.0" encoding="UTF-8"?>
<Experiment format="1" name="profile_check" out_dir="runs" damping="2000">
  <Step label="build">
    <BuildFiber element_radius="0.3e-3" fiber_length="0.134" fiber_springs="8" position_jitter="1e-4"/>
  </Step>
  <BondSpring family="fiber" young_modulus="37.44e3" compression_ratio="1e-3"/>
  <BondSpring family="tendon" young_modulus="800e6"/>
  <IsometricHold name="hold" fixed="tendon_bottom" moving="tendon_top" strain="0.3" stretch_duration="1"/>
  <AlphaRamp name="alpha" alpha_max="1" duration="10" start="1.5"/>
  <ActiveFiberLaw family="fiber" alpha="alpha" fmax="0.3" lc_ratio="0.56"/>
  <VtkWriter folder="vtk" every="1000000000"/>
  <ForceSensor file="force.csv" every="1000000000" quantities="hold.reaction,fiber.strain"/>
  <Step label="stretch" duration="1.5" solver="relax" load_levels="4" force_tolerance="1e-9"/>
  <Step label="activate" duration="10.5" solver="relax" load_levels="4" force_tolerance="1e-9"/>
</Experiment>
"""


PENNATE_COARSE = ["--set", "fibers=24", "--set", "element_radius=1e-3", "--set", "aponeurosis_layers=1",
                  "--set", "finger_length=1", "--set", "strain=0", "--set", "solver=relax",
                  "--set", "load_levels=4", "--set", "force_tolerance=1e-4", "--set", "stretch_duration=0.05",
                  "--set", "settle=0.1", "--set", "ramp_duration=0.1"]


def springs_by_height(read_vtp, snapshot, family_name):
    """{fiber: [(strain, rest length), ...]} ordered by the springs' initial mid-height."""
    arrays, field = read_vtp(snapshot)
    family = int(field["bond_family:" + family_name][0])
    conn = arrays[("Lines", "connectivity")]
    verts = len(arrays[("Verts", "offsets")])
    fam, strain = arrays[("CellData", "bond_family")], arrays[("CellData", "bond_strain")]
    pts, disp = arrays[("Points", "Points")], arrays[("PointData", "displacement")]
    fiber_of = arrays[("PointData", "fiber")]
    x0 = [pts[k] - disp[k] for k in range(len(pts))]
    out = {}
    for b in range(len(conn) // 2):
        if fam[verts + b] != family:
            continue
        i, j = conn[2 * b], conn[2 * b + 1]
        a, c = x0[3 * i:3 * i + 3], x0[3 * j:3 * j + 3]
        l0 = sum((a[k] - c[k]) ** 2 for k in range(3)) ** 0.5
        out.setdefault(fiber_of[i], []).append((0.5 * (a[2] + c[2]), strain[verts + b], l0))
    return {f: [(s, l0) for _, s, l0 in sorted(v)] for f, v in out.items()}


def check(condition, message):
    if not condition:
        print(f"FAILED: {message}")
        sys.exit(1)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--myodem", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--work", required=True)
    args = p.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    xml = os.path.join(args.work, "profile_check.xml")
    with open(xml, "w") as f:
        f.write(EXPERIMENT)
    run = os.path.join(args.work, "run")
    subprocess.run([args.myodem, "run", xml, "--quiet", "--out", run], check=True)
    final = json.load(open(os.path.join(run, "run.json")))["steps"][-1]["final"]
    expected = round(final["active.fiber.overstretched_fraction"] * 8)
    check(expected >= 1, f"the chain did not localise (overstretched fraction {final['active.fiber.overstretched_fraction']})")

    script = os.path.join(args.source, "scripts", "fiber_strain_profile.py")
    out = os.path.join(args.work, "profile")
    r = subprocess.run([sys.executable, script, run, "--bins", "8", "--out", out],
                       capture_output=True, text=True)
    print(r.stdout, r.stderr)
    check(r.returncode == 0, f"exit {r.returncode}")
    m = re.search(r"family 'fiber': (\d+) springs in (\d+) fibers \([^)]*\), (\d+) overstretched", r.stdout)
    check(m is not None, "no summary line")
    check((int(m.group(1)), int(m.group(2))) == (8, 1), f"springs / fibers {m.group(1)} / {m.group(2)}, expected 8 / 1")
    check(int(m.group(3)) == expected, f"{m.group(3)} overstretched, ActiveFiberLaw says {expected}")

    rows = list(csv.DictReader(open(os.path.join(out, "fiber_strain_profile.csv"))))
    check(len(rows) == 8, f"{len(rows)} bins")
    check(all(int(row["springs"]) == 1 for row in rows), "each of the 8 bins should hold one spring")
    over = sum(float(row["overstretched_fraction [1]"]) for row in rows)
    check(round(over) == expected, f"bins hold {over} overstretched springs, expected {expected}")
    sys.path.insert(0, os.path.join(args.source, "scripts"))
    from fiber_strain_profile import last_snapshot, read_vtp
    (chain,) = springs_by_height(read_vtp, last_snapshot(run), "fiber").values()
    for k, (row, (strain, _)) in enumerate(zip(rows, chain)):
        check(abs(float(row["mean_strain [1]"]) - strain) <= 1e-5 * max(1.0, abs(strain)),
              f"bin {k}: strain {row['mean_strain [1]']}, the spring there has {strain}")
    weighted = sum(s * l0 for s, l0 in chain) / sum(l0 for _, l0 in chain)
    check(abs(weighted - final["fiber.strain"]) < 1e-6,
          f"rest-length weighted spring strain {weighted} against the fiber's strain {final['fiber.strain']}")
    check(os.path.getsize(os.path.join(out, "fiber_strain_profile.png")) > 1000, "no chart")

    # a builder that numbers its elements in Morton order, many fibers
    pennate = os.path.join(args.work, "pennate")
    subprocess.run([args.myodem, "run", os.path.join(args.source, "xml_scenarios", "pennate_mtc.xml"), "--quiet",
                    "--out", pennate] + PENNATE_COARSE, check=True)
    springs = json.load(open(os.path.join(pennate, "run.json")))["model"]["bonds_per_family"]["fiber"]
    out2 = os.path.join(args.work, "pennate_profile")
    r = subprocess.run([sys.executable, script, pennate, "--bins", "5", "--out", out2], capture_output=True, text=True)
    print(r.stdout, r.stderr)
    check(r.returncode == 0, f"pennate: exit {r.returncode}")
    check(f"family 'fiber': {springs} springs in 24 fibers" in r.stdout, f"pennate: expected {springs} springs in 24 fibers")
    fibers = springs_by_height(read_vtp, last_snapshot(pennate), "fiber")
    sums = [[0.0, 0] for _ in range(5)]
    for chain in fibers.values():
        for k, (strain, _) in enumerate(chain):
            b = min(4, int((k + 0.5) / len(chain) * 5))
            sums[b][0] += strain
            sums[b][1] += 1
    rows = list(csv.DictReader(open(os.path.join(out2, "fiber_strain_profile.csv"))))
    for k, (row, (total, n)) in enumerate(zip(rows, sums)):
        check(int(row["springs"]) == n, f"pennate bin {k}: {row['springs']} springs, expected {n}")
        check(abs(float(row["mean_strain [1]"]) - total / n) <= 1e-5 * max(1.0, abs(total / n)),
              f"pennate bin {k}: mean strain {row['mean_strain [1]']}, expected {total / n}")
    check(len({float(row["mean_strain [1]"]) for row in rows}) > 1, "pennate: the bins do not differ")
    # each spring in its place along its own fiber (the aggregated bins of a model
    # symmetric end for end would not see a fiber read backwards)
    each = {}
    for row in csv.DictReader(open(os.path.join(out2, "fiber_strain_springs.csv"))):
        each.setdefault(int(row["fiber"]), []).append((int(row["spring"]), float(row["strain [1]"])))
    check(sorted(each) == sorted(fibers), "pennate: fibers of the springs table")
    asymmetric = 0
    for fiber, chain in fibers.items():
        got = [strain for _, strain in sorted(each[fiber])]
        want = [strain for strain, _ in chain]
        check(len(got) == len(want) and all(abs(a - b) <= 1e-8 * max(1.0, abs(b)) for a, b in zip(got, want)),
              f"pennate fiber {fiber}: springs out of order along the fiber")
        asymmetric += any(abs(a - b) > 1e-6 for a, b in zip(want, reversed(want)))
    check(asymmetric > 0, "pennate: every fiber is symmetric end for end, so the order is not tested")
    # the summary's fiber means (printed in % to 2 decimals) and the median of
    # the springs not overstretched (1 decimal), against this reading
    means = [sum(strain for strain, _ in chain) / len(chain) for chain in fibers.values()]
    m = re.search(r"a fiber's mean spring strain: mean ([-+0-9.]+)%, min ([-+0-9.]+)%, max ([-+0-9.]+)%; "
                  r"the springs not overstretched: median strain ([-+0-9.]+)%", r.stdout)
    check(m is not None, "pennate: no line of the fibers' mean spring strains")
    for got, want, name in [(m.group(1), sum(means) / len(means), "mean"), (m.group(2), min(means), "min"),
                            (m.group(3), max(means), "max")]:
        check(abs(float(got) - 100.0 * want) <= 0.0051, f"pennate: fibers' {name} spring strain {got}%, expected "
              f"{100.0 * want:.4f}%")
    kept = sorted(strain for chain in fibers.values() for strain, _ in chain if strain <= 0.56)
    median = kept[min(len(kept) - 1, max(0, round(0.5 * (len(kept) - 1))))]
    check(abs(float(m.group(4)) - 100.0 * median) <= 0.051,
          f"pennate: median strain of the springs not overstretched {m.group(4)}%, expected {100.0 * median:.3f}%")

    for family, message in [("tendon", "has no spring between two elements of one fiber"),
                            ("no_such_family", "no bond family 'no_such_family'")]:
        r = subprocess.run([sys.executable, script, run, "--family", family, "--out", out],
                           capture_output=True, text=True)
        check(r.returncode == 2, f"family {family}: exit {r.returncode}, expected 2")
        check(message in r.stderr and family in r.stderr, f"family {family}: message: {r.stderr}")
    # 4. two ActiveFiberLaws on the family with two lc_ratios (fiber types):
    # the script cannot choose, and asks for --lc-ratio (which it then uses)
    types = os.path.join(args.work, "pennate_types")
    shutil.copytree(pennate, types)
    xml_path = os.path.join(types, "experiment.xml")
    with open(xml_path) as f:
        text = f.read()
    law = re.search(r"<ActiveFiberLaw [^>]*/>", text)
    check(law is not None, "pennate: experiment.xml has no ActiveFiberLaw")
    second = re.sub(r'lc_ratio="[^"]*"', 'lc_ratio="0.4"', law.group(0))
    with open(xml_path, "w") as f:
        f.write(text[:law.end()] + "\n  " + second + text[law.end():])
    r = subprocess.run([sys.executable, script, types, "--out", os.path.join(args.work, "types_out")],
                       capture_output=True, text=True)
    check(r.returncode == 2 and "0.4, 0.56" in r.stderr and "--lc-ratio" in r.stderr,
          f"two lc_ratios: exit {r.returncode}, {r.stderr}")
    r = subprocess.run([sys.executable, script, types, "--lc-ratio", "0.56", "--out",
                        os.path.join(args.work, "types_out2")], capture_output=True, text=True)
    check(r.returncode == 0, f"two lc_ratios with --lc-ratio: exit {r.returncode}, {r.stderr}")
    print("fiber_strain_profile: OK")


if __name__ == "__main__":
    main()
