#!/usr/bin/env python3
"""myodem vs LAMMPS, serial bond updates per second on the same lattice.

Writes the BuildLattice lattice (same dimensions, element order, bonds and
initial velocities as myodem_bench_step) as a LAMMPS data file, then runs
myodem_bench_step and LAMMPS alternately (A B A B ...), each pinned to one
core with `taskset -c CPU`, and prints each pair's ratios and the medians.

  python3 bench/lammps_compare.py --build /work/main/build

Two ratios are printed:
  whole loop  myodem: clear forces + spring kernel + symplectic Euler, timed
              around the whole loop; LAMMPS: "Loop time of ..." (bond_style
              harmonic + fix nve + fix viscous + everything else in the loop)
  bond only   myodem: the spring kernel alone (timed inside the loop);
              LAMMPS: the "Bond" line of its timing breakdown
Rates are bond updates per second = nbonds * nsteps / time.
"""

import argparse
import math
import os
import re
import shutil
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_float, positive_int

LAMMPS_INPUT = """\
# myodem lattice benchmark: springs only, one core
units           si
atom_style      bond
boundary        f f f
read_data       {data}

# no pair forces; a cutoff of half the spacing holds no pair at all. The list
# is built once at setup and never rebuilt in the loop (the lattice moves by
# far less than a spacing), so neighbour-list cost stays out of the loop time.
pair_style      zero {pair_cutoff}
pair_coeff      * *
neighbor        0.0 bin
neigh_modify    every 1000000 delay 0 check no
# only 1-2 neighbours matter (no pair forces): do not build 1-3 / 1-4 lists
special_bonds   lj/coul 0.0 1.0 1.0

# E = K (r - r0)^2, K = stiffness/2; type 1 face bonds, type 2 edge bonds
bond_style      harmonic
bond_coeff      1 {k1!r} {r1!r}
bond_coeff      2 {k2!r} {r2!r}

fix             integrate all nve
fix             damping all viscous {gamma!r}
timestep        {dt!r}
thermo          0
run             {steps}
"""

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
BOND_RE = re.compile(r"^Bond\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)\s*\|", re.M)
BONDS_READ_RE = re.compile(r"^\s*(\d+) bonds\s*$", re.M)


def die(message):
    print(os.path.basename(sys.argv[0]) + ": " + message, file=sys.stderr)
    sys.exit(1)


def find_bench_step(build):
    for sub in ("bin", "bench", "."):
        path = os.path.join(build, sub, "myodem_bench_step")
        if os.access(path, os.X_OK):
            return path
    die("no myodem_bench_step under %s (bin/, bench/ or .): build it first" % build)


def parse_fields(line):
    return {k: v for k, v in re.findall(r"(\w+)=(\S+)", line)}


def add_lattice_args(ap):
    """the lattice's options, shared with bench/instructions_compare.py"""
    ap.add_argument("--build", default="build", help="myodem build folder (default: build)")
    ap.add_argument("--nx", type=positive_int, default=25)
    ap.add_argument("--ny", type=positive_int, default=20)
    ap.add_argument("--nz", type=positive_int, default=20)
    ap.add_argument("--dt", type=positive_float, default=1e-6, help="time step (s)")
    ap.add_argument("--speed", type=positive_float, default=1e-3,
                    help="initial velocity components uniform in +-speed (m/s, > 0, default 1e-3; "
                         "myodem_bench_step --speed 0 alone leaves every bond at its rest length)")
    ap.add_argument("--gamma", type=float, default=1e-9, help="LAMMPS fix viscous gamma (N s/m)")


def write_lammps_input(path, data, info, args, steps):
    """the LAMMPS input for the data file `data` that myodem_bench_step wrote
    (info: the fields it printed)"""
    spacing = float(info["spacing"])
    with open(path, "w") as out:
        out.write(LAMMPS_INPUT.format(
            data=data, pair_cutoff=0.5 * spacing, k1=float(info["K1"]), k2=float(info["K2"]),
            r1=spacing, r2=math.sqrt(2.0) * spacing, gamma=args.gamma, dt=args.dt, steps=steps))


def run(cmd, cwd=None):
    result = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    if result.returncode != 0:
        die("%s failed (exit %d):\n%s" % (" ".join(cmd), result.returncode, result.stdout[-3000:]))
    return result.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_lattice_args(ap)
    ap.add_argument("--morton", action="store_true", help="myodem element order along a Morton curve")
    ap.add_argument("--kernel", default="shipped",
                    help="myodem spring kernel: shipped (plugins/BondSpring, default), "
                         "baseline (the same loop without AVX2) or reference (the plain loop)")
    ap.add_argument("--pairs", type=positive_int, default=5, help="number of A/B pairs (default 5)")
    ap.add_argument("--myodem-steps", type=positive_int, default=10000)
    ap.add_argument("--lammps-steps", type=positive_int, default=4000)
    ap.add_argument("--cpu", default="1", help="core for taskset -c (default 1)")
    ap.add_argument("--lmp", default="lmp", help="LAMMPS executable (default lmp)")
    ap.add_argument("--workdir", default="/tmp/myodem_lammps_compare")
    args = ap.parse_args()

    lmp = shutil.which(args.lmp)
    if not lmp:
        die("LAMMPS executable '%s' not found" % args.lmp)
    if not shutil.which("taskset"):
        die("taskset not found (util-linux)")
    pin = ["taskset", "-c", args.cpu]
    head = run([lmp, "-h"]).splitlines()
    version = next((l.strip() for l in head if "Large-scale" in l), "LAMMPS")
    bench_step = find_bench_step(args.build)
    os.makedirs(args.workdir, exist_ok=True)

    dims = ["--nx", str(args.nx), "--ny", str(args.ny), "--nz", str(args.nz),
            "--speed", repr(args.speed)]
    if args.morton:
        dims.append("--morton")
    data = os.path.join(args.workdir, "lattice.data")
    info = parse_fields(run([bench_step] + dims + ["--write-lammps", data]))
    nbonds = int(info["nbonds"])
    script = os.path.join(args.workdir, "in.lattice")
    write_lammps_input(script, data, info, args, args.lammps_steps)

    print("%s; myodem: %s --kernel %s" % (version, bench_step, args.kernel))
    print("lattice %dx%dx%d%s: %s elements, %d bonds, initial speed %g m/s; %s; %d pairs"
          % (args.nx, args.ny, args.nz, " (morton)" if args.morton else "",
             info["elements"], nbonds, args.speed, " ".join(pin), args.pairs))
    print("%4s %14s %14s %14s %14s %8s %8s" % ("pair", "myodem loop/s", "lammps loop/s",
                                              "myodem bond/s", "lammps bond/s", "loop", "bond"))
    loop_ratios, bond_ratios = [], []
    for pair in range(1, args.pairs + 1):
        # A: myodem
        out = run(pin + [bench_step] + dims +
                  ["--steps", str(args.myodem_steps), "--dt", repr(args.dt),
                   "--kernel", args.kernel])
        m = parse_fields(out.strip().splitlines()[-1])
        if int(m["nbonds"]) != nbonds:
            die("myodem_bench_step timed %s bonds, the data file has %d" % (m["nbonds"], nbonds))
        m_loop = float(m["bond_updates_per_second"])
        m_bond = float(m["kernel_bond_updates_per_second"])
        # B: LAMMPS
        out = run(pin + [lmp, "-in", script, "-log", "none", "-nocite"],
                  cwd=args.workdir)
        loop = LOOP_RE.search(out)
        bond = BOND_RE.search(out)
        read = BONDS_READ_RE.search(out)
        if not loop or not bond:
            die("could not read LAMMPS's loop time / Bond line:\n" + out[-3000:])
        if read and int(read.group(1)) != nbonds:
            die("LAMMPS read %s bonds, expected %d" % (read.group(1), nbonds))
        loop_time, procs, steps = float(loop.group(1)), int(loop.group(2)), int(loop.group(3))
        if procs != 1:
            die("LAMMPS ran on %d procs" % procs)
        bond_time = float(bond.group(2))  # avg column
        l_loop = nbonds * steps / loop_time
        l_bond = nbonds * steps / bond_time
        loop_ratios.append(m_loop / l_loop)
        bond_ratios.append(m_bond / l_bond)
        print("%4d %14.4g %14.4g %14.4g %14.4g %7.2fx %7.2fx"
              % (pair, m_loop, l_loop, m_bond, l_bond, loop_ratios[-1], bond_ratios[-1]),
              flush=True)
    print("median myodem/LAMMPS: whole loop %.2fx, bond only %.2fx"
          % (statistics.median(loop_ratios), statistics.median(bond_ratios)))


if __name__ == "__main__":
    main()
