#!/usr/bin/env python3
"""Side-by-side wall-time comparison of hemospice and ngspice on the same decks.

    python3 benches/side_by_side.py [--runs N] [--sizes 1000,10000,100000] [--skip-ngspice-above N]

Builds `target/release/hemospice` first (cargo build --release), then for every case runs
ngspice (`ngspice -n -b -r out.raw deck.cir`) and hemospice (`hemospice run deck.cir -o
out.raw`) alternately, N times each, and prints the median wall time of each and their ratio
(hemospice / ngspice). Both write a binary rawfile of the same vectors. Machines here are
noisy: only the ratio of medians taken in one run means anything.

Cases:
- arterial-shockley / arterial-ideal: `hemospice arterial` (10 cycles, `.tran 1m 8 … 1m`,
  reltol 1e-4), with Shockley and with sidiode valves;
- arterial-yt-1 / arterial-yt-135: the Shockley deck with a Young–Tsai B drop
  (`--stenosis-model young-tsai`) at a 50 % thoracic stenosis, and with a 10 % one in every
  one of its 135 segments;
- ladder-N: an N-section RLC ladder (series 1 Ω + 1 µH, shunt 1 nF, 50 Ω load) driven by a
  1 V pulse with 10 ns edges, `.tran 1n 1u 0 1n`: 1,000 steps; only the last node is saved,
  so the run measures the solver, not the disk.
- ac-ladder-10k: the same ladder, 10,000 sections, 50 ohm load, `AC 1` at the source,
  `.ac dec 33 10k 10meg` (100 frequencies through the pass band to the cutoff); every node
  voltage and branch current is saved by both (30,003 complex vectors, 48 MB of rawfile).
Also prints hemospice's cost per section per step for the ladders (the scaling target).
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Where `cargo build --release` puts the binary (CARGO_TARGET_DIR moves it).
HEMOSPICE = os.path.join(
    os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")), "release", "hemospice"
)


def ladder_cards(sections):
    """The series 1 ohm + 1 uH, shunt 1 nF sections and the 50 ohm load."""
    lines = []
    for k in range(1, sections + 1):
        lines.append(f"R{k} n{k-1} m{k} 1")
        lines.append(f"L{k} m{k} n{k} 1u")
        lines.append(f"C{k} n{k} 0 1n")
    lines.append(f"Rload n{sections} 0 50")
    return lines


def ladder_deck(sections):
    lines = [f"RLC ladder, {sections} sections", "V1 n0 0 PULSE(0 1 0 10n 10n 1 2)"]
    lines += ladder_cards(sections)
    lines.append(f".save v(n{sections})")
    lines.append(".tran 1n 1u 0 1n")
    lines.append(".end")
    return "\n".join(lines) + "\n"


def ac_ladder_deck(sections):
    lines = [f"RLC ladder .ac, {sections} sections", "V1 n0 0 DC 0 AC 1"]
    lines += ladder_cards(sections)
    lines.append(".ac dec 33 10k 10meg")
    lines.append(".end")
    return "\n".join(lines) + "\n"


def every_segment(deck):
    """`--stenosis KEY:K:10` for every segment `R<key>_<k> in <key>_<k>_m` of `deck`."""
    args = []
    with open(deck) as f:
        for line in f:
            m = re.match(r"R(\w+)_(\d+) \S+ (\S+)", line)
            if m and not m.group(1).startswith("damp_") and m.group(3) == f"{m.group(1)}_{m.group(2)}_m":
                args += ["--stenosis", f"{m.group(1)}:{m.group(2)}:10"]
    return args


def timed(argv, cwd):
    start = time.perf_counter()
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    log = proc.stdout + proc.stderr
    if proc.returncode != 0 or "Error" in log or "Timestep too small" in log:
        sys.exit(f"{' '.join(argv)} failed:\n{log[-2000:]}")
    return elapsed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument(
        "--skip-ngspice-above",
        type=int,
        default=10000,
        help="do not run ngspice on ladders larger than this (it takes hours at 100k)",
    )
    args = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    work = tempfile.mkdtemp(prefix="side-by-side-")
    cases = []
    for valves in ("shockley", "ideal"):
        deck = os.path.join(work, f"arterial-{valves}.cir")
        subprocess.run([HEMOSPICE, "arterial", "--valves", valves, "-o", deck], check=True)
        cases.append((f"arterial-{valves}", deck, None))
    young_tsai = [HEMOSPICE, "arterial", "--stenosis-model", "young-tsai"]
    for name, stenoses in (
        ("arterial-yt-1", ["--stenosis", "thoracic:50"]),
        ("arterial-yt-135", every_segment(os.path.join(work, "arterial-shockley.cir"))),
    ):
        deck = os.path.join(work, f"{name}.cir")
        subprocess.run(young_tsai + stenoses + ["-o", deck], check=True)
        cases.append((name, deck, None))
    deck = os.path.join(work, "ac-ladder-10k.cir")
    with open(deck, "w") as f:
        f.write(ac_ladder_deck(10000))
    cases.append(("ac-ladder-10k", deck, None))
    for n in (int(s) for s in args.sizes.split(",")):
        deck = os.path.join(work, f"ladder-{n}.cir")
        with open(deck, "w") as f:
            f.write(ladder_deck(n))
        cases.append((f"ladder-{n}", deck, n))

    print(f"{'case':<20} {'ngspice s':>10} {'hemospice s':>12} {'ratio':>8} {'ns/section/step':>16}")
    for name, deck, sections in cases:
        run_ng = sections is None or sections <= args.skip_ngspice_above
        ours, theirs = [], []
        for _ in range(args.runs):
            if run_ng:
                theirs.append(timed(["ngspice", "-n", "-b", "-r", "ng.raw", deck], work))
            ours.append(timed([HEMOSPICE, "run", deck, "-o", "hs.raw"], work))
        mo = statistics.median(ours)
        mt = statistics.median(theirs) if theirs else float("nan")
        per = f"{mo / (sections * 1000) * 1e9:16.1f}" if sections else f"{'':>16}"
        ratio = mo / mt if theirs else float("nan")
        print(f"{name:<20} {mt:10.3f} {mo:12.3f} {ratio:8.3f} {per}", flush=True)


if __name__ == "__main__":
    main()
