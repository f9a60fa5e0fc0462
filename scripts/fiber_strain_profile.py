#!/usr/bin/env python3
"""Where along the fibers the fiber springs localise: the strain of every
spring of a bond family, from a VtkWriter snapshot, binned by its position
along its fiber; a table and a chart.

  python3 scripts/fiber_strain_profile.py RUN_FOLDER        # its last snapshot
  python3 scripts/fiber_strain_profile.py vtk/snapshot_000040.vtp --out DIR

At 0% strain every fiber spring starts at the peak of equation 1, where a
chain in series is only marginally stable: springs pushed past the peak
overstretch past lc (dl > lc_ratio l0, no active force: "popped") while the
rest of their fiber shortens (xml_scenarios/README.md, "localisation").
This script says where those springs are. Position 0 is the fiber's first
element (BuildEquivalentMTC and BuildPennateMTC add each fiber from its
bottom end up), 1 its last; each fiber's springs are ordered by their
elements' indices in the model.

Writes, in --out (default: the run folder, or the snapshot's folder):
  fiber_strain_profile.csv   one row per bin: springs, overstretched
                             fraction, mean strain, 10th / 90th percentile
  fiber_strain_profile.png   the overstretched fraction and the mean strain
                             against the position (gnuplot)
and prints a summary: springs, fibers, the overstretched fraction, and how
many springs each fiber has overstretched.

Needs a snapshot with the per-element field `fiber` and the per-bond fields
`bond_family` and `bond_strain` (VtkWriter writes them) in its binary
format. Python's standard library only (no numpy).
"""
import argparse
import array
import base64
import csv
import glob
import os
import re
import struct
import subprocess
import sys

from argtypes import positive_int

TYPES = {"Float64": "d", "Float32": "f", "Int32": "i", "UInt32": "I", "Int64": "q", "UInt64": "Q",
         "UInt8": "B", "Int8": "b"}


def fail(message):
    print(f"fiber_strain_profile: {message}", file=sys.stderr)
    sys.exit(2)


def last_snapshot(folder):
    """The run folder's last VTK snapshot (by its number)."""
    files = sorted(glob.glob(os.path.join(folder, "vtk", "*.vtp")) + glob.glob(os.path.join(folder, "*.vtp")))
    if not files:
        fail(f"{folder}: no VTK snapshot (vtk/*.vtp): run the experiment with a VtkWriter")
    return files[-1]


def read_vtp(path):
    """Arrays of a VtkWriter .vtp file, by (section, name); field data by name."""
    try:
        text = open(path, "rb").read().decode("ascii")
    except (OSError, UnicodeDecodeError) as e:
        fail(f"{path}: cannot read: {e}")
    header = re.search(r'<VTKFile[^>]*header_type="(\w+)"', text)
    header_format = "<Q" if header is None or header.group(1) == "UInt64" else "<I"
    header_size = struct.calcsize(header_format)
    if re.search(r'compressor=', text):
        fail(f"{path}: compressed VTK is not read here (VtkWriter writes uncompressed)")
    arrays, field = {}, {}
    section = None
    pattern = re.compile(r"<(FieldData|PointData|CellData|Verts|Lines|Polys|Points)\b|"
                         r"<DataArray([^>]*)>([^<]*)</DataArray>")
    for m in pattern.finditer(text):
        if m.group(1):
            section = m.group(1)
            continue
        attributes, data = m.group(2), m.group(3).strip()
        name = re.search(r'Name="([^"]*)"', attributes).group(1)
        kind = re.search(r'type="([^"]*)"', attributes).group(1)
        form = re.search(r'format="([^"]*)"', attributes).group(1)
        if kind not in TYPES:
            continue
        values = array.array(TYPES[kind])
        if form == "ascii":
            values.extend(int(v) if TYPES[kind] not in "fd" else float(v) for v in data.split())
        elif form == "binary":
            raw = base64.b64decode(data)
            size = struct.unpack(header_format, raw[:header_size])[0]
            values.frombytes(raw[header_size:header_size + size])
            if sys.byteorder != "little":
                values.byteswap()
        else:
            fail(f"{path}: DataArray {name}: format {form} is not read here")
        if section == "FieldData":
            field[name] = values
        else:
            arrays[(section, name)] = values
    return arrays, field


def percentile(sorted_values, q):
    if not sorted_values:
        return float("nan")
    i = min(len(sorted_values) - 1, max(0, round(q * (len(sorted_values) - 1))))
    return sorted_values[i]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", help="a run folder (its last vtk/*.vtp) or a .vtp snapshot")
    parser.add_argument("--family", default="fiber", help="bond family of the fiber springs (default fiber)")
    parser.add_argument("--lc-ratio", type=float, default=0.56,
                        help="lc / l0 of ActiveFiberLaw: a spring with strain above it is overstretched (0.56)")
    parser.add_argument("--bins", type=positive_int,
                        help="bins along the fiber (default: 50, or the fewest springs a fiber has if fewer, "
                             "so that no bin is empty)")
    parser.add_argument("--out", help="folder for the table and the chart (default: beside the source)")
    parser.add_argument("--title", help="chart title (default: the source's path)")
    args = parser.parse_args()

    if os.path.isdir(args.source):
        path = last_snapshot(args.source)
        out = args.out or args.source
    elif os.path.isfile(args.source):
        path = args.source
        out = args.out or os.path.dirname(os.path.abspath(path))
    else:
        fail(f"{args.source}: no such run folder or snapshot")
    arrays, field = read_vtp(path)
    for key in [("Lines", "connectivity"), ("CellData", "bond_family"), ("CellData", "bond_strain"),
                ("PointData", "fiber")]:
        if key not in arrays:
            fail(f"{path}: no {key[0]} array '{key[1]}' (a VtkWriter snapshot with bonds is needed)")
    families = {name.split(":", 1)[1]: int(v[0]) for name, v in field.items() if name.startswith("bond_family:")}
    if args.family not in families:
        fail(f"{path}: no bond family '{args.family}' (it has: {', '.join(sorted(families)) or 'none'})")
    family = families[args.family]

    connectivity = arrays[("Lines", "connectivity")]
    verts = len(arrays.get(("Verts", "offsets"), []))  # cell data holds the vertices first, then the lines
    bond_family = arrays[("CellData", "bond_family")]
    bond_strain = arrays[("CellData", "bond_strain")]
    fiber_of = arrays[("PointData", "fiber")]
    lines = len(connectivity) // 2
    if len(bond_family) != verts + lines or len(bond_strain) != verts + lines:
        fail(f"{path}: {len(bond_family)} bond values for {verts} vertices and {lines} lines")

    per_fiber = {}
    for b in range(lines):
        if bond_family[verts + b] != family:
            continue
        i, j = connectivity[2 * b], connectivity[2 * b + 1]
        per_fiber.setdefault(fiber_of[i], []).append((min(i, j), bond_strain[verts + b]))
    per_fiber.pop(-1, None)
    if not per_fiber:
        fail(f"{path}: family '{args.family}' has no spring between elements of a fiber")

    if args.bins is None:
        args.bins = min(50, min(len(springs) for springs in per_fiber.values()))
    bins = [[] for _ in range(args.bins)]
    popped_per_fiber = []
    total = popped = 0
    for springs in per_fiber.values():
        springs.sort()
        n = len(springs)
        count = 0
        for k, (_, strain) in enumerate(springs):
            position = (k + 0.5) / n
            bins[min(args.bins - 1, int(position * args.bins))].append(strain)
            if strain > args.lc_ratio:
                count += 1
        popped_per_fiber.append(count)
        total += n
        popped += count

    os.makedirs(out, exist_ok=True)
    table = os.path.join(out, "fiber_strain_profile.csv")
    with open(table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["position [1]", "springs", "overstretched_fraction [1]", "mean_strain [1]",
                    "strain_p10 [1]", "strain_p90 [1]"])
        for k, values in enumerate(bins):
            values.sort()
            over = sum(1 for v in values if v > args.lc_ratio)
            mean = sum(values) / len(values) if values else float("nan")
            w.writerow([f"{(k + 0.5) / args.bins:.4f}", len(values),
                        f"{over / len(values):.6g}" if values else "nan", f"{mean:.6g}",
                        f"{percentile(values, 0.1):.6g}", f"{percentile(values, 0.9):.6g}"])

    popped_per_fiber.sort()
    print(f"snapshot: {path}")
    print(f"family '{args.family}': {total} springs in {len(per_fiber)} fibers, "
          f"{popped} overstretched (strain > {args.lc_ratio:g}: {100.0 * popped / total:.1f}%)")
    print(f"overstretched springs a fiber: min {popped_per_fiber[0]}, "
          f"median {popped_per_fiber[len(popped_per_fiber) // 2]}, max {popped_per_fiber[-1]}; "
          f"fibers without any: {sum(1 for c in popped_per_fiber if c == 0)}")
    print(f"table: {table}")

    title = (args.title or os.path.abspath(path)).replace('"', "'")
    script = os.path.join(out, "fiber_strain_profile.gp")
    with open(script, "w") as f:
        f.write(f"""set terminal pngcairo size 900,520 font ",11"
set output "fiber_strain_profile.png"
set datafile separator ","
set key outside bottom center horizontal
set bmargin 5
set title "{title}" noenhanced
set xlabel "position along the fiber (0 = first element, 1 = last)"
set ylabel "fiber springs overstretched (strain > {args.lc_ratio:g})"
set y2label "fiber spring strain"
set xrange [0:1]
set yrange [0:1]
set ytics nomirror
set y2tics
set grid
set arrow from 0, second 0 to 1, second 0 nohead dt 2 lc rgb "#2c3e50"
plot "fiber_strain_profile.csv" using 1:3 skip 1 with boxes fill solid 0.35 lc rgb "#c0392b" title "overstretched fraction", \\
     "" using 1:4 skip 1 axes x1y2 with linespoints pt 7 ps 0.5 lc rgb "#2c3e50" title "mean strain", \\
     "" using 1:5:6 skip 1 axes x1y2 with filledcurves fs transparent solid 0.15 lc rgb "#2c3e50" title "10th-90th percentile"
""")
    try:
        subprocess.run(["gnuplot", os.path.basename(script)], cwd=out, check=True)
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"fiber_strain_profile: no chart (gnuplot: {e}); the table is written", file=sys.stderr)
        return 1
    print(f"plot:  {os.path.join(out, 'fiber_strain_profile.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
