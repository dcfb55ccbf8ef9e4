#!/usr/bin/env python3
"""CPU time of two hemospice binaries on one deck, alternated (the machine is noisy).

    python3 benches/ab_cpu.py OLD_BINARY NEW_BINARY DECK.cir [--runs 9]

Runs `BINARY run DECK -o <tmp>.raw` with OLD and NEW in turn, `--runs` times each, and
prints the median user+system CPU time of each and the ratio new/old.
"""

import argparse
import os
import resource
import statistics
import subprocess
import tempfile


def cpu_of(argv):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(argv, check=True, capture_output=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("deck")
    ap.add_argument("--runs", type=int, default=9)
    args = ap.parse_args()
    out = os.path.join(tempfile.mkdtemp(prefix="ab-cpu-"), "out.raw")
    times = {"old": [], "new": []}
    for _ in range(args.runs):
        for which in ("old", "new"):
            binary = getattr(args, which)
            times[which].append(cpu_of([binary, "run", args.deck, "-o", out]))
    old, new = (statistics.median(times[w]) for w in ("old", "new"))
    print(f"{os.path.basename(args.deck)}: old {old:.4f} s, new {new:.4f} s, new/old {new / old:.3f}"
          f" (median CPU of {args.runs} alternated runs)")


if __name__ == "__main__":
    main()
