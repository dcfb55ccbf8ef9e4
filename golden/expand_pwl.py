"""Write a repeating PWL out period by period (python3 standard library only).

    python3 golden/expand_pwl.py --points "0 0 1m 1 ..." --r 0.05 --td 0.02 --tstop 4

prints `PWL(...)` continuation lines with the same waveform as `PWL(points) r=R td=TD`, with
no r=/td=, covering [0, tstop]. Semantics (the ngspice manual's, which hemospice implements):
the list is shifted by td (before t1 + td the value is v1); after tn + td the part of the list
from t = r onwards repeats with period tn - r. r must equal one of the ti. Used to build the
reference decks in golden/decks/ for cases ngspice 39.3 cannot run or mis-handles.
"""

import argparse

SUFFIX = {"t": 1e12, "g": 1e9, "meg": 1e6, "k": 1e3, "m": 1e-3, "u": 1e-6, "n": 1e-9,
          "p": 1e-12, "f": 1e-15}


def number(text):
    t = text.lower()
    for s in ("meg", "t", "g", "k", "m", "u", "n", "p", "f"):
        if t.endswith(s):
            return float(t[: -len(s)]) * SUFFIX[s]
    return float(t)


def expand(points, r, td, tstop):
    out = [(t + td, v) for t, v in points]
    if r is None:
        return out
    times = [t for t, _ in points]
    if r not in times:
        raise SystemExit(f"r={r} is not one of the time points")
    start = times.index(r)
    period = times[-1] - r
    if period <= 0:
        raise SystemExit("r equals the last time point: no period")
    k = 1
    while out[-1][0] < tstop:
        base = td + times[-1] + (k - 1) * period
        for t, v in points[start + 1 :]:
            out.append((base + t - r, v))
        k += 1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", required=True)
    ap.add_argument("--r", type=number)
    ap.add_argument("--td", type=number, default=0.0)
    ap.add_argument("--tstop", type=number, required=True)
    a = ap.parse_args()
    fields = [number(x) for x in a.points.split()]
    points = list(zip(fields[0::2], fields[1::2]))
    pts = expand(points, a.r, a.td, a.tstop)
    if pts[0][0] > 0:
        pts.insert(0, (0.0, pts[0][1]))
    print("PWL(")
    for i in range(0, len(pts), 4):
        print("+ " + "  ".join(f"{t:.12g} {v:.12g}" for t, v in pts[i : i + 4]))
    print("+ )")


if __name__ == "__main__":
    main()
