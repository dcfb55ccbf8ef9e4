#!/usr/bin/env python3
"""Whole-process wall time of `hemospice zerod run` against ngspice on the imported deck.

    python3 benches/zerod_side_by_side.py [--runs N] [CASE]

CASE is an svZeroDSolver test case in ../shared/zerod-cases/ (default
piecewise_Chamber_and_Valve, the largest one hemospice runs: 4 chambers, 4 valves,
7 vessels, 30 cycles). Builds target/release/hemospice, imports the case once
(`hemospice zerod import`), then runs, alternately N times each, hemospice
(`zerod run CASE.json -o DIR`: import, simulate, write CSV, JSON, PNG) and ngspice 39.3
(`ngspice -n -b -r out.raw DECK.cir`), and prints the median wall time of each and their
ratio (hemospice / ngspice). Only the ratio of medians taken in one run means anything.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CASES = os.path.join(ROOT, "..", "shared", "zerod-cases")


def wall(cmd):
    start = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("case", nargs="?", default="piecewise_Chamber_and_Valve")
    args = ap.parse_args()
    subprocess.run(["cargo", "build", "--release"], cwd=ROOT, check=True)
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    exe = os.path.join(target, "release", "hemospice")
    config = os.path.join(CASES, args.case + ".json")
    with tempfile.TemporaryDirectory() as tmp:
        deck = os.path.join(tmp, args.case + ".cir")
        subprocess.run([exe, "zerod", "import", config, "-o", deck], check=True)
        ours = [exe, "zerod", "run", config, "-o", os.path.join(tmp, "out")]
        theirs = ["ngspice", "-n", "-b", "-r", os.path.join(tmp, "ng.raw"), deck]
        wall(ours)
        wall(theirs)
        a, b = [], []
        for _ in range(args.runs):
            a.append(wall(ours))
            b.append(wall(theirs))
    ma, mb = statistics.median(a), statistics.median(b)
    print(f"{args.case}: hemospice {ma:.3f} s, ngspice {mb:.3f} s, ratio {ma / mb:.2f}")


if __name__ == "__main__":
    sys.exit(main())
