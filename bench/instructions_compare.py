#!/usr/bin/env python3
"""myodem vs LAMMPS, instructions executed per bond update (valgrind callgrind).

Instruction counts do not drift with the machine, unlike times, and tell
how much work each program does per bond. Each program runs twice on the
same lattice (the data file of bench/lammps_compare.py), with a low and a
high number of steps; the difference of the counts divided by the extra
steps and the bonds removes the set-up (reading the data, building lists):

  python3 bench/instructions_compare.py --build build

Two rows are printed for each program:
  whole step  every instruction of the run loop (myodem_bench_step: clear,
              pack, kernel, unpack, integration; LAMMPS: its run loop)
  kernel      the bond force function alone (myodem:
              detail::stencil_span_avx512, _avx2 or _scalar and
              detail::spring_groups_avx2 or _scalar, every variant;
              LAMMPS: BondHarmonic::compute)
Needs valgrind (Debian package valgrind) and, for the LAMMPS rows, lmp
(Debian package lammps). Slow: valgrind runs the programs ~50x slower
(about 2 minutes in all for the default lattice).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_compare import add_lattice_args, find_bench_step, parse_fields, write_lammps_input  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from argtypes import positive_int

COLLECTED_RE = re.compile(r"Collected\s*:\s*(\d+)")
MYODEM_KERNEL_RE = re.compile(r"(spring_groups|stencil_span)_(avx2|avx512|scalar)<")
LAMMPS_KERNEL_RE = re.compile(r"BondHarmonic::compute\(")


def die(message):
    print("instructions_compare.py: " + message, file=sys.stderr)
    sys.exit(1)


def run(cmd, cwd=None):
    result = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if result.returncode != 0:
        die("%s failed (exit %d):\n%s" % (" ".join(cmd), result.returncode,
                                          (result.stdout + result.stderr)[-3000:]))
    return result


def callgrind(cmd, out_file, kernel_re, cwd=None):
    """(total instructions, instructions in the functions kernel_re matches)"""
    result = run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + out_file] + cmd, cwd=cwd)
    m = COLLECTED_RE.search(result.stderr)
    if not m:
        die("no 'Collected' line in valgrind's output for %s" % " ".join(cmd))
    total = int(m.group(1))
    annotated = run(["callgrind_annotate", "--threshold=100", out_file]).stdout
    kernel = 0
    for line in annotated.splitlines():
        if kernel_re.search(line):
            count = line.strip().split()[0].replace(",", "")
            if count.isdigit():
                kernel += int(count)
    return total, kernel


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_lattice_args(ap)
    ap.add_argument("--low", type=positive_int, default=20, help="steps of the first run (default 20)")
    ap.add_argument("--high", type=positive_int, default=120, help="steps of the second run (default 120)")
    ap.add_argument("--lmp", default="lmp", help="LAMMPS executable (default lmp); --no-lammps to skip")
    ap.add_argument("--no-lammps", action="store_true", help="count myodem only")
    ap.add_argument("--workdir", default="/tmp/myodem_instructions_compare")
    args = ap.parse_args()

    if args.high <= args.low:
        die("--high (%d) must be larger than --low (%d)" % (args.high, args.low))
    for tool in ("valgrind", "callgrind_annotate"):
        if not shutil.which(tool):
            die("%s not found: install Debian's valgrind package (apt-get install valgrind)" % tool)
    lmp = None
    if not args.no_lammps:
        lmp = shutil.which(args.lmp)
        if not lmp:
            die("LAMMPS executable '%s' not found (Debian package lammps, or --no-lammps)" % args.lmp)
    bench_step = find_bench_step(args.build)
    os.makedirs(args.workdir, exist_ok=True)

    dims = ["--nx", str(args.nx), "--ny", str(args.ny), "--nz", str(args.nz), "--speed", repr(args.speed)]
    data = os.path.join(args.workdir, "lattice.data")
    info = parse_fields(run([bench_step] + dims + ["--write-lammps", data]).stdout)
    nbonds = int(info["nbonds"])
    extra = args.high - args.low
    print("lattice %dx%dx%d: %s elements, %d bonds; callgrind, %d and %d steps"
          % (args.nx, args.ny, args.nz, info["elements"], nbonds, args.low, args.high))

    rows = []
    counts = []
    for steps in (args.low, args.high):
        counts.append(callgrind([bench_step] + dims + ["--steps", str(steps), "--dt", repr(args.dt)],
                                os.path.join(args.workdir, "myodem.%d.callgrind" % steps), MYODEM_KERNEL_RE))
    rows.append(("myodem", [(b - a) / extra / nbonds for a, b in zip(counts[0], counts[1])]))

    if lmp:
        counts = []
        for steps in (args.low, args.high):
            script = os.path.join(args.workdir, "in.%d" % steps)
            write_lammps_input(script, data, info, args, steps)
            counts.append(callgrind([lmp, "-in", script, "-log", "none", "-nocite"],
                                    os.path.join(args.workdir, "lammps.%d.callgrind" % steps),
                                    LAMMPS_KERNEL_RE, cwd=args.workdir))
        rows.append(("LAMMPS", [(b - a) / extra / nbonds for a, b in zip(counts[0], counts[1])]))

    print("%-8s %22s %22s" % ("", "whole step (instr/bond)", "kernel (instr/bond)"))
    for name, (whole, kernel) in rows:
        print("%-8s %22.1f %22.1f" % (name, whole, kernel))
    if len(rows) == 2 and rows[0][1][0] > 0 and rows[0][1][1] > 0:
        print("LAMMPS / myodem: whole step %.2fx, kernel %.2fx more instructions"
              % (rows[1][1][0] / rows[0][1][0], rows[1][1][1] / rows[0][1][1]))


if __name__ == "__main__":
    main()
