#!/usr/bin/env python3
"""Where the force goes: a bar chart of a run's force_paths.csv, one panel
per set, one bar per force plugin (its net force on the set along one
axis), and the total.

  python3 scripts/force_paths_plot.py RUN_FOLDER
  python3 scripts/force_paths_plot.py RUN_FOLDER --step stretch --component x
  python3 scripts/force_paths_plot.py path/to/force_paths.csv --out DIR
  python3 scripts/force_paths_plot.py RUN_FOLDER --series     # against time

force_paths.csv is written by a run whose <Experiment> has force_paths="SETS"
(pennate_mtc.xml: --set force_paths=tendon_top_whole,fiber_ends_top): at
the end of each time step (and of each load level of a relaxation or
Newton step), the net force each force plugin alone applies to each set's
elements (README.md, "Experiment files"). The chart shows a step's end,
or with --time the level nearest that time; with --series, each plugin's
force on each set against time over the step's rows (a line a plugin,
the total dashed), into force_paths_series_<step>_<component>.png. A plugin whose
force on a set is below --hide (default 1e-6 of the set's largest bar) is
left out of that panel, so the families that do not touch it take no room.

Writes, in --out (default: the run folder, or the file's folder),
replacing earlier ones, force_paths_<step>_<component>.png (the step's
label with every character but letters, digits, '-', '.' and '_' made
'_') and the gnuplot script and data it is drawn from (.gp, .dat); prints
the table the chart shows.
"""
import argparse
import csv
import os
import subprocess
import sys

COMPONENTS = {"x": "fx [N]", "y": "fy [N]", "z": "fz [N]"}
# ten distinct colours (matplotlib's tab10), one per plugin
PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
           "#17becf"]
HEADER = ["step_label", "time [s]", "set", "source", "line", "fx [N]", "fy [N]", "fz [N]"]


def fail(message):
    print(f"force_paths_plot: {message}", file=sys.stderr)
    sys.exit(2)


def read_rows(path):
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header != HEADER:
                fail(f"{path}: not a force_paths.csv (its header is {header}, expected {HEADER})")
            rows = []
            for number, cells in enumerate(reader, start=2):
                if len(cells) != len(HEADER):
                    fail(f"{path}:{number}: {len(cells)} cells, expected {len(HEADER)}")
                row = dict(zip(HEADER, cells))
                try:
                    for key in ("time [s]", "fx [N]", "fy [N]", "fz [N]"):
                        row[key] = float(row[key])
                except ValueError as e:
                    fail(f"{path}:{number}: {e}")
                rows.append(row)
            return rows
    except OSError as e:
        fail(f"{path}: cannot read: {e}")


def gnuplot_text(text):
    return text.replace("\\", "\\\\").replace('"', '\\"')


def run_gnuplot(out, script, png, data_file):
    try:
        subprocess.run(["gnuplot", script], cwd=out, check=True)
    except (OSError, subprocess.CalledProcessError) as e:
        fail(f"no chart (gnuplot: {e}); the data are in {os.path.join(out, data_file)}")
    print(f"chart: {os.path.join(out, png)}")


def draw_series(rows, step, column, component, hide, out, stem, title):
    """One panel per set: each plugin's force on it against the time of the
    step's rows (a static step's load levels), the total dashed."""
    sets, sources = [], {}
    for r in rows:
        if r["set"] not in sets:
            sets.append(r["set"])
            sources[r["set"]] = []
        if r["source"] not in sources[r["set"]]:
            sources[r["set"]].append(r["source"])
    times = sorted({r["time [s]"] for r in rows})
    data_file, script, png = stem + ".dat", stem + ".gp", stem + ".png"
    value = {(r["set"], r["source"], r["time [s]"]): r[column] for r in rows}
    line_of = {(r["set"], r["source"]): r["line"] for r in rows}
    panels = []
    with open(os.path.join(out, data_file), "w") as data:
        for name in sets:
            largest = max(abs(value.get((name, src, t), 0.0)) for src in sources[name] for t in times)
            shown = [src for src in sources[name]
                     if src == "total" or max(abs(value.get((name, src, t), 0.0)) for t in times) > hide * largest]
            shown.sort(key=lambda src: src == "total")
            data.write(f"# set {name}, step {step}, {column}: time, then {', '.join(shown)}\n")
            for t in times:
                data.write(f"{t:.17g} " + " ".join(f"{value.get((name, src, t), float('nan')):.17g}" for src in shown) + "\n")
            data.write("\n\n")
            panels.append((name, shown))
            print(f"{name} ({step}, {column}), at {len(times)} times from {times[0]:g} to {times[-1]:g} s")
    panel_height = 330
    height = 50 + panel_height * len(panels)
    lines = [
        f"set terminal pngcairo size 1100,{height} font 'Sans,11'",
        f"set output \"{gnuplot_text(png)}\"",
        "set termoption noenhanced",
        f"set multiplot layout {len(panels)},1 title \"{gnuplot_text(title)}\"",
        "set grid",
        "set key outside right top",
        "set xzeroaxis lt -1",
        "set xlabel \"time (s)\"",
        f"set ylabel \"net force on the set along {component} (N)\"",
    ]
    # one colour per plugin in every panel
    every = []
    for name in sets:
        every += [src for src in sources[name] if src not in every and src != "total"]
    for k, (name, shown) in enumerate(panels):
        curves = []
        for i, src in enumerate(shown):
            label = src if src == "total" else f"{src} (line {line_of[(name, src)]})"
            style = ("lines lw 2 dt 2 lc rgb 'black'" if src == "total"
                     else f"linespoints lw 2 pt 7 ps 0.6 lc rgb '{PALETTE[every.index(src) % len(PALETTE)]}'")
            curves.append(f"\"{gnuplot_text(data_file)}\" index {k} using 1:{i + 2} with {style} "
                          f"title \"{gnuplot_text(label)}\"")
        lines += [f"set title \"set {gnuplot_text(name)}\"", "plot " + ", \\\n     ".join(curves)]
    lines.append("unset multiplot")
    with open(os.path.join(out, script), "w") as f:
        f.write("\n".join(lines) + "\n")
    run_gnuplot(out, script, png, data_file)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", help="a run folder holding force_paths.csv, or the file itself")
    parser.add_argument("--step", help="the step whose end is shown (default: the file's last)")
    parser.add_argument("--time", type=float,
                        help="a static step's rows nearest this time (s; default: the step's last, its end)")
    parser.add_argument("--series", action="store_true",
                        help="each plugin's force against time over the step's rows (a static step's load levels) "
                             "instead of the bars of one time")
    parser.add_argument("--component", choices=sorted(COMPONENTS), default="z",
                        help="the force component shown (default z, the MTC axis of the scenarios)")
    parser.add_argument("--hide", type=float, default=1e-6,
                        help="leave out bars below this fraction of the panel's largest (default 1e-6)")
    parser.add_argument("--out", help="folder for the chart (default: beside force_paths.csv)")
    parser.add_argument("--title", help="chart title (default: the run folder and the step)")
    args = parser.parse_args()
    if args.series and args.time is not None:
        fail("--series draws every time of the step; --time picks one for the bars: give one of them")

    path = os.path.join(args.source, "force_paths.csv") if os.path.isdir(args.source) else args.source
    if not os.path.isfile(path):
        if os.path.isdir(args.source):
            fail(f"{args.source}: no force_paths.csv (run the experiment with <Experiment force_paths=\"SETS\">, "
                 "e.g. --set force_paths=tendon_top_whole for pennate_mtc.xml)")
        fail(f"{args.source}: no such run folder or file")
    rows = read_rows(path)
    if not rows:
        fail(f"{path}: no rows")
    steps = []
    for row in rows:
        if row["step_label"] not in steps:
            steps.append(row["step_label"])
    step = args.step if args.step is not None else steps[-1]
    if step not in steps:
        fail(f"{path}: no step '{step}' (its steps: {', '.join(steps)})")
    rows = [r for r in rows if r["step_label"] == step]
    column = COMPONENTS[args.component]
    out = args.out or os.path.dirname(os.path.abspath(path))
    os.makedirs(out, exist_ok=True)
    # the step's label in a file name: letters, digits, '-', '.' and '_' kept
    safe = "".join(c if c.isalnum() or c in "-._" else "_" for c in step)
    run_name = os.path.basename(os.path.dirname(os.path.abspath(path)))
    if args.series:
        draw_series(rows, step, column, args.component, args.hide, out, f"force_paths_series_{safe}_{args.component}",
                    args.title or f"{run_name}: step '{step}', each force plugin's pull on the set")
        return
    # a static step writes its rows at every converged load level: the
    # last one, or the one nearest --time
    times = sorted({r["time [s]"] for r in rows})
    when = times[-1] if args.time is None else min(times, key=lambda t: abs(t - args.time))
    rows = [r for r in rows if r["time [s]"] == when]
    sets = []
    for row in rows:
        if row["set"] not in sets:
            sets.append(row["set"])

    stem = f"force_paths_{safe}_{args.component}" + ("" if when == times[-1] else f"_t{when:g}")
    data_file, script, png = stem + ".dat", stem + ".gp", stem + ".png"
    panels = []
    with open(os.path.join(out, data_file), "w") as data:
        for k, name in enumerate(sets):
            mine = [r for r in rows if r["set"] == name]
            largest = max(abs(r[column]) for r in mine)
            shown = [r for r in mine if r["source"] == "total" or abs(r[column]) > args.hide * largest]
            # the plugins in the file's order (the experiment's), the total last
            shown.sort(key=lambda r: r["source"] == "total")
            data.write(f"# set {name}, step {step}, t = {when:.17g} s, {column}\n")
            for i, r in enumerate(shown):
                data.write(f"{i} {r[column]:.17g} {1 if r['source'] == 'total' else 0}\n")
            data.write("\n\n")
            panels.append((name, shown))
            print(f"{name} ({step}, {column}):")
            for r in shown:
                print(f"  {r['source']:<40} {r[column]:>14.6g}")

    title = args.title or (f"{run_name}: end of step '{step}'" if when == times[-1]
                           else f"{run_name}: step '{step}' at t = {when:g} s")
    # each panel as tall as its bars need, stacked from the top
    heights = [110 + 30 * len(shown) for _, shown in panels]
    top, bottom_pad = 50, 10
    height = top + sum(heights) + bottom_pad
    lines = [
        f"set terminal pngcairo size 1100,{height} font 'Sans,11'",
        f"set output \"{gnuplot_text(png)}\"",
        "set termoption noenhanced",
        f"set multiplot title \"{gnuplot_text(title)}\"",
        "set style fill solid 0.8 border -1",
        "set yzeroaxis lt -1 lw 1.5",
        "set grid xtics",
        "set key off",
        "set lmargin 44",
        "set rmargin 6",
        f"set xlabel \"net force on the set along {args.component} (N): each force plugin alone (orange), their sum (blue)\"",
        "set ytics nomirror scale 0",
    ]
    y = height - top
    for k, (name, shown) in enumerate(panels):
        values = [r[column] for r in shown] + [0.0]
        lo, hi = min(values), max(values)
        pad = 0.08 * (hi - lo) if hi > lo else 1.0
        labels = ", ".join(f"\"{gnuplot_text(r['source'] if r['source'] == 'total' else r['source'] + ' (line ' + r['line'] + ')')}\" {i}"
                           for i, r in enumerate(shown))
        y -= heights[k]
        lines += [
            f"set size 1,{heights[k] / height:.6f}",
            f"set origin 0,{y / height:.6f}",
            f"set title \"set {gnuplot_text(name)}\"",
            f"set ytics ({labels})",
            f"set yrange [{len(shown) - 0.5}:-0.5]",
            f"set xrange [{lo - pad:.17g}:{hi + pad:.17g}]",
            f"plot \"{gnuplot_text(data_file)}\" index {k} using 2:1:(0):2:($1-0.38):($1+0.38):"
            "($3 > 0.5 ? 0x1f77b4 : 0xff7f0e) with boxxyerror lc rgb variable",
        ]
    lines.append("unset multiplot")
    with open(os.path.join(out, script), "w") as f:
        f.write("\n".join(lines) + "\n")
    run_gnuplot(out, script, png, data_file)


if __name__ == "__main__":
    main()
