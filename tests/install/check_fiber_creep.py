#!/usr/bin/env python3
"""Checks the run folder of examples/constant_pull/fiber_creep.xml.

The two ConstantPull loads (top: +load, bottom: -load along z) stretch a free
fiber until its spring carries the load: fiber.strain = load / (E A), with
A = pi r^2 (BondSpring, k = E A / l0). Reads the parameters from run.json,
the final values from run.json and the samples from creep.csv, among them
the rows within the load's ramp (F = load (t - dt) / ramp).

usage: check_fiber_creep.py RUN_DIR
"""
import csv
import json
import math
import sys
from pathlib import Path

YOUNG_MODULUS_FIBER = 37.44e3  # Pa, as in fiber_creep.xml


def main() -> int:
    run = Path(sys.argv[1])
    errors = []

    def check(condition, message):
        if not condition:
            errors.append(message)

    record = json.loads((run / "run.json").read_text())
    check(record["status"] == "completed", f"run.json status is {record['status']!r}")
    params = {k: float(v["value"]) for k, v in record["parameters"].items()}
    load, radius = params["load"], params["element_radius"]
    fiber_length, duration = params["fiber_length"], params["duration"]
    expected_strain = load / (YOUNG_MODULUS_FIBER * math.pi * radius**2)

    steps = {s["label"]: s for s in record["steps"]}
    final = steps["creep"]["final"]
    for q in ("top.force", "top.displacement", "bottom.force", "bottom.displacement"):
        check(q in final, f"run.json: quantity {q} (published by ConstantPull) missing")
    if errors:
        print("\n".join(errors), file=sys.stderr)
        return 1

    def close(name, value, expected, rel):
        ok = math.isfinite(value) and abs(value - expected) <= rel * abs(expected)
        check(ok, f"{name} = {value!r}, expected {expected!r} (relative tolerance {rel})")

    close("top.force", final["top.force"], load, 1e-12)
    close("bottom.force", final["bottom.force"], -load, 1e-12)
    close("fiber.strain", final["fiber.strain"], expected_strain, 1e-4)
    # a free body pulled by opposite equal loads: no rigid motion
    close("bottom.displacement", final["bottom.displacement"],
          -final["top.displacement"], 1e-9)
    # total elongation: the fiber plus two very stiff tendon springs
    close("top.displacement - bottom.displacement",
          final["top.displacement"] - final["bottom.displacement"],
          expected_strain * fiber_length, 1e-4)
    # stored energy of the stretched fiber: F^2 / (2 k), k = E A / l0
    close("elastic_energy", final["elastic_energy"],
          0.5 * load * expected_strain * fiber_length, 1e-4)
    check(final["kinetic_energy"] < 1e-12, f"not settled: kinetic_energy = {final['kinetic_energy']!r}")

    # the CSV of the ForceSensor
    with open(run / "creep.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    for column in ("top.force [N]", "top.displacement [m]", "bottom.displacement [m]",
                   "fiber.strain [1]"):
        check(column in header, f"creep.csv: no column {column!r} in {header}")
    if errors:
        print("\n".join(errors), file=sys.stderr)
        return 1
    col = {name: header.index(name) for name in header}
    check(len(rows) >= 2, f"creep.csv: {len(rows)} rows")
    last = rows[-1]
    close("creep.csv last time", float(last[col["time [s]"]]), duration, 1e-12)
    close("creep.csv last top.force", float(last[col["top.force [N]"]]), load, 1e-12)
    close("creep.csv last fiber.strain", float(last[col["fiber.strain [1]"]]),
          expected_strain, 1e-4)
    # the ramp: a row at time t holds the force of the step that ended at t,
    # applied at its start t - dt, so F = load (t - dt) / ramp (1e-9
    # relative) while t - dt < ramp (every="1000" puts several rows there:
    # at least 2 are required, so that the check is not empty), then the load
    # (1e-12). A ConstantPull that ignored `ramp` fails the first.
    ramp = params["ramp"]
    dt = duration / steps["creep"]["time_steps"]  # as the host steps: exact step ends
    forces = [float(r[col["top.force [N]"]]) for r in rows]
    in_ramp = 0
    for r, f in zip(rows, forces):
        t = float(r[col["time [s]"]])
        if t - dt < ramp * (1 - 1e-9):
            in_ramp += 1
            close(f"top.force at t = {t!r} (in the ramp)", f, load * (t - dt) / ramp, 1e-9)
            check(f < load, f"top.force = {f!r} at t = {t!r}, not below the load {load!r} in the ramp")
        elif t - dt > ramp * (1 + 1e-9):
            close(f"top.force at t = {t!r} (after the ramp)", f, load, 1e-12)
    check(in_ramp >= 2, f"creep.csv: {in_ramp} rows in the ramp (t - dt < {ramp!r}), expected at least 2")
    check(all(0 < f <= load * (1 + 1e-12) for f in forces), f"top.force out of (0, load]: {forces}")
    check(all(a <= b * (1 + 1e-12) for a, b in zip(forces, forces[1:])),
          f"top.force decreases: {forces}")
    strains = [float(r[col["fiber.strain [1]"]]) for r in rows]
    check(all(s > 0 for s in strains), f"fiber.strain not positive: {strains}")

    if errors:
        print("\n".join(errors), file=sys.stderr)
        return 1
    print(f"fiber.strain = {final['fiber.strain']:.9g} (load/(E A) = {expected_strain:.9g}), "
          f"top.displacement = {final['top.displacement']:.6g} m, {len(rows)} CSV rows: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
