#!/usr/bin/env python3
"""Test of scripts/fiber_strain_profile.py against the host's own count.

A fiber of 8 springs in series (BuildFiber, elements jittered) stretched to
+30% global strain, on the descending limb of equation 1, and activated
(relaxed): the chain localises. The script reads the last VTK snapshot; its
count of overstretched springs must be ActiveFiberLaw's
active.fiber.overstretched_fraction x 8 (two independent computations: the
plugin from the positions, the script from VtkWriter's bond_strain), its
table must hold every spring once, and the springs' mean strain must be
the fiber's strain within 1e-4 (the springs are in series, their rest lengths
jittered by 1e-4). Then a family that does
not exist must be refused with exit 2 and a message naming it.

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
    m = re.search(r"family 'fiber': (\d+) springs in (\d+) fibers, (\d+) overstretched", r.stdout)
    check(m is not None, "no summary line")
    check((int(m.group(1)), int(m.group(2))) == (8, 1), f"springs / fibers {m.group(1)} / {m.group(2)}, expected 8 / 1")
    check(int(m.group(3)) == expected, f"{m.group(3)} overstretched, ActiveFiberLaw says {expected}")

    rows = list(csv.DictReader(open(os.path.join(out, "fiber_strain_profile.csv"))))
    check(len(rows) == 8, f"{len(rows)} bins")
    check(all(int(row["springs"]) == 1 for row in rows), "each of the 8 bins should hold one spring")
    over = sum(float(row["overstretched_fraction [1]"]) for row in rows)
    check(round(over) == expected, f"bins hold {over} overstretched springs, expected {expected}")
    mean = sum(float(row["mean_strain [1]"]) for row in rows) / 8
    # not to the last digit: the jittered springs' rest lengths differ by 1e-4, and the
    # table has 6 significant digits
    check(abs(mean - final["fiber.strain"]) < 1e-4,
          f"mean spring strain {mean} against the fiber's strain {final['fiber.strain']}")
    check(os.path.getsize(os.path.join(out, "fiber_strain_profile.png")) > 1000, "no chart")

    r = subprocess.run([sys.executable, script, run, "--family", "no_such_family", "--out", out],
                       capture_output=True, text=True)
    check(r.returncode == 2, f"an unknown family: exit {r.returncode}, expected 2")
    check("no bond family 'no_such_family'" in r.stderr and "fiber" in r.stderr, f"message: {r.stderr}")
    print("fiber_strain_profile: OK")


if __name__ == "__main__":
    main()
