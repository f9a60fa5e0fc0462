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
This script says where those springs are. Each fiber's springs are the
bonds of the family that join two of its elements; they are walked as a
chain from the fiber's end with the lower initial z (position 0) to the
other (position 1), whatever the builder's numbering.

A run folder's snapshot is the last one of the .pvd series its VtkWriter
wrote (in any sub-folder), and the overstretch threshold is its
ActiveFiberLaw's lc_ratio for that family (the experiment.xml of the run
folder, or of the nearest folder above a snapshot given by its path),
unless --lc-ratio is given (default 0.56).

Writes, in --out (default: the run folder, or the snapshot's folder),
replacing earlier ones:
  fiber_strain_profile.csv   one row per bin: springs, overstretched
                             fraction, mean and median strain, 10th / 90th
                             percentile, and the median strain of the
                             overstretched springs and of the others (empty
                             cells where a bin or a group is empty)
  fiber_strain_springs.csv   every spring: its fiber, its index along the
                             fiber from position 0, its position, its strain
  fiber_strain_profile.png   the overstretched fraction (top) and the
                             median strain of the overstretched springs and
                             of the others (bottom; one median of both would
                             jump between the two groups where about half
                             are overstretched) against the position
                             (gnuplot, from fiber_strain_profile.gp)
and prints a summary: springs, fibers, springs a fiber, the overstretched
fraction, how many springs each fiber has overstretched, each fiber's mean
spring strain (mean, min and max over the fibers: the fiber's length change
along its chain when its springs' rest lengths are equal, as the MTC
builders make them) and the median strain of the springs not
overstretched.

Needs a snapshot with the per-element field `fiber` and the per-bond fields
`bond_family` and `bond_strain` (VtkWriter writes them), binary or ascii.
Python's standard library only (no numpy).
"""
import argparse
import array
import base64
import binascii
import csv
import glob
import os
import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

from argtypes import positive_int

TYPES = {"Float64": "d", "Float32": "f", "Int32": "i", "UInt32": "I", "Int64": "q", "UInt64": "Q",
         "UInt8": "B", "Int8": "b"}


def fail(message):
    print(f"fiber_strain_profile: {message}", file=sys.stderr)
    sys.exit(2)


def last_snapshot(folder):
    """The run folder's last VTK snapshot: the last data set of the .pvd series
    its VtkWriter wrote (time order), in the folder or below."""
    series = sorted(glob.glob(os.path.join(glob.escape(folder), "**", "*.pvd"), recursive=True))
    if not series:
        fail(f"{folder}: no VTK series (*.pvd) in it or below: give a snapshot (.vtp), "
             "or run the experiment with a VtkWriter (in the scenarios of xml_scenarios/: --set pictures=1 "
             "where they have that parameter)")
    if len(series) > 1:
        fail(f"{folder}: several VTK series ({', '.join(os.path.relpath(f, folder) for f in series)}): "
             "give the snapshot (.vtp) to read")
    try:
        files = [d.get("file") for d in ET.parse(series[0]).getroot().iter("DataSet")]
    except ET.ParseError as e:
        fail(f"{series[0]}: not a readable .pvd: {e}")
    if not files or not files[-1]:
        fail(f"{series[0]}: the series has no snapshot")
    return os.path.join(os.path.dirname(series[0]), files[-1])


def lc_ratio_of_run(folder, family):
    """lc_ratio of the run's ActiveFiberLaws on `family` (experiment.xml), or None.

    Several laws on the family (activation areas, fiber types) must agree:
    the profile has one lc for every spring; if they do not, --lc-ratio is
    asked for."""
    try:
        root = ET.parse(os.path.join(folder, "experiment.xml")).getroot()
    except (OSError, ET.ParseError):
        return None
    ratios = set()
    for law in root.iter("ActiveFiberLaw"):
        if law.get("family", "fiber") == family:
            try:
                ratios.add(float(law.get("lc_ratio", "0.56")))
            except ValueError:
                return None
    if len(ratios) > 1:
        fail(f"{folder}: the ActiveFiberLaws on family '{family}' have lc_ratio "
             f"{', '.join(str(r) for r in sorted(ratios))}; give the one to use with --lc-ratio")
    return ratios.pop() if ratios else None


def read_vtp(path):
    """Arrays of a VtkWriter .vtp file, by (section, name); field data by name."""
    try:
        text = open(path, "rb").read().decode("utf-8")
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
            try:
                raw = base64.b64decode(data, validate=True)
                size = struct.unpack(header_format, raw[:header_size])[0]
                if size > len(raw) - header_size or size % values.itemsize:
                    raise ValueError(f"the header says {size} bytes, the data hold {len(raw) - header_size}")
                values.frombytes(raw[header_size:header_size + size])
            except (binascii.Error, struct.error, ValueError) as e:
                fail(f"{path}: DataArray '{name}': unreadable binary data ({e})")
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


def fiber_chains(path, connectivity, verts, bond_family, bond_strain, fiber_of, z0, family, family_name):
    """Each fiber's springs of `family` as a chain: {fiber: [strain, ...]} from the
    end with the lower initial z to the other; bonds of the family that do not
    join two elements of one fiber are counted and left out."""
    springs = {}
    other = 0
    for b in range(len(connectivity) // 2):
        if bond_family[verts + b] != family:
            continue
        i, j = connectivity[2 * b], connectivity[2 * b + 1]
        if fiber_of[i] < 0 or fiber_of[i] != fiber_of[j]:
            other += 1
            continue
        springs.setdefault(fiber_of[i], []).append((i, j, bond_strain[verts + b]))
    chains = {}
    for fiber, bonds in springs.items():
        neighbours = {}
        for i, j, strain in bonds:
            neighbours.setdefault(i, []).append((j, strain))
            neighbours.setdefault(j, []).append((i, strain))
        ends = [e for e, n in neighbours.items() if len(n) == 1]
        if len(ends) != 2 or any(len(n) > 2 for n in neighbours.values()):
            fail(f"{path}: the '{family_name}' springs of fiber {fiber} are not one chain "
                 f"({len(bonds)} springs, {len(ends)} ends)")
        element = min(ends, key=lambda e: (z0[e], e))
        previous, chain = None, []
        while True:
            step = [(n, strain) for n, strain in neighbours[element] if n != previous]
            if not step:
                break
            previous, (element, strain) = element, step[0]
            chain.append(strain)
        if len(chain) != len(bonds):
            fail(f"{path}: the '{family_name}' springs of fiber {fiber} are not one chain")
        chains[fiber] = chain
    return chains, other


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", help="a run folder (the last snapshot of its VTK series) or a .vtp snapshot")
    parser.add_argument("--family", default="fiber", help="bond family of the fiber springs (default fiber)")
    parser.add_argument("--lc-ratio", type=float,
                        help="lc / l0: a spring with a strain above it is overstretched (default: the run's "
                             "ActiveFiberLaw lc_ratio for the family, else 0.56)")
    parser.add_argument("--bins", type=positive_int,
                        help="bins along the fiber (default: 50, or the median springs a fiber if fewer)")
    parser.add_argument("--out", help="folder for the table and the chart (default: beside the source)")
    parser.add_argument("--title", help="chart title (default: the snapshot's path)")
    args = parser.parse_args()

    if os.path.isdir(args.source):
        path = last_snapshot(args.source)
        out = args.out or args.source
        run_folder = args.source
    elif os.path.isfile(args.source):
        path = args.source
        out = args.out or os.path.dirname(os.path.abspath(path))
        # the run folder holding the snapshot: the nearest one up with an experiment.xml
        run_folder = os.path.dirname(os.path.abspath(path))
        for _ in range(4):
            if os.path.isfile(os.path.join(run_folder, "experiment.xml")):
                break
            run_folder = os.path.dirname(run_folder)
    else:
        fail(f"{args.source}: no such run folder or snapshot")
    lc_ratio = args.lc_ratio
    if lc_ratio is None:
        lc_ratio = lc_ratio_of_run(run_folder, args.family) or 0.56
    arrays, field = read_vtp(path)
    for key in [("Points", "Points"), ("PointData", "displacement"), ("Lines", "connectivity"),
                ("CellData", "bond_family"), ("CellData", "bond_strain"), ("PointData", "fiber")]:
        if key not in arrays:
            fail(f"{path}: no {key[0]} array '{key[1]}' (a VtkWriter snapshot with bonds is needed)")
    families = {name.split(":", 1)[1]: int(v[0]) for name, v in field.items() if name.startswith("bond_family:")}
    if args.family not in families:
        fail(f"{path}: no bond family '{args.family}' (it has: {', '.join(sorted(families)) or 'none'})")

    connectivity = arrays[("Lines", "connectivity")]
    verts = len(arrays.get(("Verts", "offsets"), []))  # cell data holds the vertices first, then the lines
    lines = len(connectivity) // 2
    for name in ("bond_family", "bond_strain"):
        if len(arrays[("CellData", name)]) != verts + lines:
            fail(f"{path}: cell array '{name}' has {len(arrays[('CellData', name)])} values "
                 f"for {verts} vertices and {lines} lines")
    points, displacement = arrays[("Points", "Points")], arrays[("PointData", "displacement")]
    z0 = [points[3 * e + 2] - displacement[3 * e + 2] for e in range(len(points) // 3)]
    chains, other = fiber_chains(path, connectivity, verts, arrays[("CellData", "bond_family")],
                                 arrays[("CellData", "bond_strain")], arrays[("PointData", "fiber")], z0,
                                 families[args.family], args.family)
    if not chains:
        fail(f"{path}: family '{args.family}' has no spring between two elements of one fiber")

    lengths = sorted(len(c) for c in chains.values())
    if args.bins is None:
        args.bins = min(50, lengths[len(lengths) // 2])
    bins = [[] for _ in range(args.bins)]
    popped_per_fiber = []
    fiber_means = []  # each fiber's mean spring strain
    not_popped = []   # the strains of the springs not overstretched
    total = popped = 0
    for chain in chains.values():
        n = len(chain)
        count = 0
        fiber_means.append(sum(chain) / n)
        not_popped += [strain for strain in chain if strain <= lc_ratio]
        for k, strain in enumerate(chain):
            bins[min(args.bins - 1, int((k + 0.5) / n * args.bins))].append(strain)
            if strain > lc_ratio:
                count += 1
        popped_per_fiber.append(count)
        total += n
        popped += count

    os.makedirs(out, exist_ok=True)
    table = os.path.join(out, "fiber_strain_profile.csv")
    with open(table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["position [1]", "springs", "overstretched_fraction [1]", "mean_strain [1]",
                    "median_strain [1]", "strain_p10 [1]", "strain_p90 [1]",
                    "median_strain_overstretched [1]", "median_strain_others [1]"])
        for k, values in enumerate(bins):
            row = [f"{(k + 0.5) / args.bins:.4f}", len(values)]
            if values:
                values.sort()
                popped_values = [v for v in values if v > lc_ratio]
                others = values[:len(values) - len(popped_values)]  # sorted: the overstretched are last
                row += [f"{len(popped_values) / len(values):.6g}", f"{sum(values) / len(values):.6g}",
                        f"{percentile(values, 0.5):.6g}", f"{percentile(values, 0.1):.6g}",
                        f"{percentile(values, 0.9):.6g}",
                        f"{percentile(popped_values, 0.5):.6g}" if popped_values else "",
                        f"{percentile(others, 0.5):.6g}" if others else ""]
            else:
                row += [""] * 7
            w.writerow(row)

    springs_table = os.path.join(out, "fiber_strain_springs.csv")
    with open(springs_table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["fiber", "spring", "position [1]", "strain [1]"])
        for fiber in sorted(chains):
            n = len(chains[fiber])
            for k, strain in enumerate(chains[fiber]):
                w.writerow([fiber, k, f"{(k + 0.5) / n:.6g}", f"{strain:.9g}"])

    popped_per_fiber.sort()
    print(f"snapshot: {path}")
    print(f"family '{args.family}': {total} springs in {len(chains)} fibers "
          f"({lengths[0]} to {lengths[-1]} a fiber), {popped} overstretched "
          f"(strain > {lc_ratio:g}: {100.0 * popped / total:.1f}%)")
    print(f"overstretched springs a fiber: min {popped_per_fiber[0]}, "
          f"median {popped_per_fiber[len(popped_per_fiber) // 2]}, max {popped_per_fiber[-1]}; "
          f"fibers without any: {sum(1 for c in popped_per_fiber if c == 0)}")
    # with equal rest lengths (BuildEquivalentMTC, BuildPennateMTC), a fiber's
    # mean spring strain is its chain's length change
    print(f"a fiber's mean spring strain: mean {100.0 * sum(fiber_means) / len(fiber_means):+.2f}%, "
          f"min {100.0 * min(fiber_means):+.2f}%, max {100.0 * max(fiber_means):+.2f}%; the springs not "
          f"overstretched: median strain "
          + (f"{100.0 * percentile(sorted(not_popped), 0.5):+.1f}%" if not_popped else "(none)"))
    if other:
        print(f"({other} springs of the family do not join two elements of one fiber: left out)")
    print(f"table: {table}")
    print(f"each spring: {springs_table}")

    curves = []  # a group no bin has is left out (gnuplot warns about a column without points)
    if popped:
        curves.append('"fiber_strain_profile.csv" using 1:8 skip 1 with points pt 7 ps 0.7 lc rgb "#c0392b" '
                      'title "median of the overstretched springs"')
    if popped < total:
        curves.append('"fiber_strain_profile.csv" using 1:9 skip 1 with linespoints pt 7 ps 0.5 lc rgb "#2c3e50" '
                      'title "median of the springs not overstretched"')
    curves.append('0 with lines dt 2 lc rgb "#7f8c8d" notitle')
    title = (args.title or os.path.abspath(path)).replace('"', "'")
    script = os.path.join(out, "fiber_strain_profile.gp")
    with open(script, "w") as f:
        f.write(f"""set terminal pngcairo size 900,640 font ",11"
set output "fiber_strain_profile.png"
set datafile separator ","
set datafile missing ""
set multiplot layout 2,1 title "{title}" noenhanced
set xrange [0:1]
set grid
set lmargin 12
set rmargin 4
set style fill solid 0.35
set boxwidth {1.0 / args.bins:.6g} absolute
set yrange [0:1]
set ylabel "overstretched\\n(strain > {lc_ratio:g})"
set format x ""
set tmargin 2
set bmargin 1
{'' if popped else 'set label 1 "no spring is overstretched" at graph 0.5, 0.5 center front' + chr(10)}plot "fiber_strain_profile.csv" using 1:3 skip 1 with boxes lc rgb "#c0392b" notitle
unset label 1
set format x "%g"
set autoscale y
set ylabel "fiber spring strain"
set xlabel "position along the fiber (0 = its end with the lower initial z, 1 = the other)"
set tmargin 1
set bmargin 5
set key outside bottom center horizontal
plot {", ".join(curves)}
unset multiplot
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
