#!/usr/bin/env python3
"""Test that scripts/max_isometric_force.py refuses a --set that no scenario
declares before it runs anything (a typo would otherwise fail every run):

1. it exits with status 1 (its refusals are sys.exit(message), whose status
   is 1; 0 would tell a caller that the table was made);
2. its message names the parameter and says nothing was run;
3. the --out folder was not created (the script makes --out, with its
   marker and runs/, only once every check passed; a folder there means it
   went on towards the runs).

The folder is removed first, so that one left by an earlier run of this
test cannot hide a script that creates it, nor make it refuse for another
reason ("exists and is not empty").

  refused_set_check.py --script SRC/scripts/max_isometric_force.py --build BUILD --work DIR
"""
import argparse
import os
import shutil
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--script", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    out = os.path.join(args.work, "refused_set")
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    done = subprocess.run([sys.executable, args.script, "--build", args.build, "--out", out,
                           "--set", "no_such_param=1"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
    failures = []
    if done.returncode != 1:
        failures.append(f"exit status {done.returncode}, expected 1")
    message = "--set no_such_param=1: no scenario run here has a Param 'no_such_param'"
    if message not in done.stdout or "nothing was run" not in done.stdout:
        failures.append(f"the message does not say: {message} ... nothing was run")
    if os.path.lexists(out):
        failures.append(f"{out} was created")
    if failures:
        print(done.stdout)
        for f in failures:
            print("FAILED:", f)
        return 1
    print("ok: exit 1, the parameter named, no --out folder")
    return 0


if __name__ == "__main__":
    sys.exit(main())
