"""The paper's five stenosis sweeps run point by point in ngspice 39.3 (research tool).

Each point's deck is written by `hemospice arterial` (the same deck `hemospice sweep` runs),
simulated by `ngspice -n -b -r`, and reduced with the sweep's definitions: the last full
cycle [k*T, (k+1)*T] of each probe (max = SBP, min = DBP, time-weighted mean = MAP), the
same for the cycle before (the change), pd_pa = MAP_down / MAP_up, the translesional
gradient p_up - p_down (mean and peak), the LV peak pressure and the cardiac output.

It serves two jobs: an independent check of `hemospice sweep`'s numbers (docs/physiology.md
quotes the largest difference), and the ngspice side of the sweep speed comparison (it
prints the wall time of the ngspice runs alone, and the sum of their per-run times). With --json DIR it also writes
DIR/sweep.json in hemospice's sweep format, so `hemospice sweep merge DIR --out OUT` draws
the same charts from ngspice's numbers.

    python3 golden/research/ngspice_sweep.py --hemospice target/release/hemospice \
        --heart elastance --stenosis-model young-tsai --jobs 2 --out sweep-ngspice.csv \
        --json ngspice-sweep

Needs python3 (standard library) and ngspice on PATH.
"""

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from ngraw import read_rawfile  # noqa: E402

PERIOD = 0.8
FIXED_PROBES = (("femoral", "femoral_r_5"), ("radial", "radial_r_5"))
CONVERGENCE_LIMIT_MMHG = 0.05
# vessel: (stenosed segment, upstream node, downstream node, percents)
SWEEPS = {
    "thoracic": (3, "thoracic_2", "thoracic_3", range(30, 81, 10)),
    "abd_upper": (1, "abd_upper_in", "abd_upper_1", range(30, 81, 10)),
    "abd_lower": (2, "abd_lower_1", "abd_lower_2", range(30, 81, 10)),
    "iliac_r": (3, "iliac_r_2", "iliac_r_3", range(30, 81, 10)),
    "femoral_r": (3, "femoral_r_2", "femoral_r_3", range(10, 71, 10)),
}


def interpolate(t, v, x):
    lo, hi = 0, len(t) - 1
    if x <= t[0]:
        return v[0]
    if x >= t[hi]:
        return v[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t[mid] < x:
            lo = mid
        else:
            hi = mid
    return v[lo] + (v[hi] - v[lo]) * (x - t[lo]) / (t[hi] - t[lo])


def cycle(t, v, start, end):
    """(max, min, time-weighted mean) over [start, end], ends interpolated."""
    start = max(start, t[0])
    pts = [(start, interpolate(t, v, start))]
    pts += [(a, b) for a, b in zip(t, v) if start < a < end]
    pts.append((end, interpolate(t, v, end)))
    area = sum(0.5 * (pts[i][1] + pts[i + 1][1]) * (pts[i + 1][0] - pts[i][0])
               for i in range(len(pts) - 1))
    values = [p[1] for p in pts]
    return max(values), min(values), area / (end - start)


def last_two(t, v):
    k = int(t[-1] / PERIOD + 1e-9)
    return cycle(t, v, (k - 1) * PERIOD, k * PERIOD), cycle(t, v, (k - 2) * PERIOD, (k - 1) * PERIOD)


def simulate(args, vessel, percent):
    """(plot, ngspice seconds) of one point; percent 0 is the healthy deck."""
    seg = SWEEPS[vessel][0]
    cmd = [args.hemospice, "arterial", "--heart", args.heart,
           "--stenosis-model", args.stenosis_model, "--cycles", str(args.cycles)]
    if percent > 0:
        cmd += ["--stenosis", f"{vessel}:{seg}:{percent}"]
    with tempfile.TemporaryDirectory() as d:
        cir, raw = os.path.join(d, "deck.cir"), os.path.join(d, "deck.raw")
        subprocess.run(cmd + ["-o", cir], check=True)
        began = time.monotonic()
        log = subprocess.run(["ngspice", "-n", "-b", "-r", raw, cir],
                             capture_output=True, text=True)
        seconds = time.monotonic() - began
        text = log.stdout + log.stderr
        if "Timestep too small" in text or "singular" in text:
            raise RuntimeError(f"{vessel} {percent}%: ngspice failed\n{text[-2000:]}")
        return read_rawfile(raw)[0], seconds


def reduce(plot, seconds, vessel, percent):
    """One row of the sweep's quantities for `vessel` from a simulated `plot`."""
    seg, up, down, _ = SWEEPS[vessel]
    names, data = plot["names"], plot["data"]
    t = data[0]
    col = lambda n: data[names.index(n)]
    row = {"vessel": vessel, "segment": seg, "percent": percent, "ngspice_s": seconds}
    changes, sites = [], {}
    for where, node in (("up", up), ("down", down)) + FIXED_PROBES:
        (s, d_, m), (ps, pd, pm) = last_two(t, col(f"v({node})"))
        row.update({f"{where}_sbp": s, f"{where}_dbp": d_, f"{where}_map": m})
        changes += [s - ps, d_ - pd, m - pm]
        sites[where] = {"probe": f"v({node})", "sbp_mmhg": s, "dbp_mmhg": d_, "map_mmhg": m,
                        "sbp_change_mmhg": s - ps, "dbp_change_mmhg": d_ - pd,
                        "map_change_mmhg": m - pm}
    gradient = [a - b for a, b in zip(col(f"v({up})"), col(f"v({down})"))]
    (gmax, _, gmean), (pgmax, _, pgmean) = last_two(t, gradient)
    (lv, _, _), (plv, _, _) = last_two(t, col("v(lv)"))
    (_, _, qmean), _ = last_two(t, col("i(vlv)"))
    changes += [gmean - pgmean, gmax - pgmax, lv - plv]
    max_change = max(abs(c) for c in changes)
    row.update({"pd_pa": row["down_map"] / row["up_map"], "mean_gradient": gmean,
                "peak_gradient": gmax, "lv_peak": lv, "co_l_min": -qmean * 0.06,
                "max_change": max_change})
    row["json"] = {
        "vessel": vessel, "segment": seg, "percent": float(percent),
        "upstream": sites["up"], "downstream": sites["down"],
        "femoral": sites["femoral"], "radial": sites["radial"],
        "mean_gradient_mmhg": {"value": gmean, "change": gmean - pgmean},
        "peak_gradient_mmhg": {"value": gmax, "change": gmax - pgmax},
        "pd_pa": row["pd_pa"], "lv_peak_mmhg": {"value": lv, "change": lv - plv},
        "stroke_volume_ml": -qmean * PERIOD, "cardiac_output_l_per_min": -qmean * 0.06,
        "max_change_mmhg": max_change, "converged": max_change <= CONVERGENCE_LIMIT_MMHG,
    }
    return row


def write_json(args, table, points_total):
    settings = {
        "vessels": [{"key": v, "segment": s[0], "percents": [float(p) for p in s[3]]}
                    for v, s in SWEEPS.items()],
        "stenosis_mode": "diameter", "heart": args.heart,
        "stenosis_model": args.stenosis_model, "baseline_cycles": args.cycles,
        "start": "cold",
    }
    result = {"format": "hemospice-sweep/2", "settings": settings, "shard": None,
              "points_total": points_total, "rows": [r["json"] for r in table]}
    os.makedirs(args.json, exist_ok=True)
    with open(os.path.join(args.json, "sweep.json"), "w") as f:
        json.dump(result, f, indent=2)
        f.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hemospice", default="target/release/hemospice")
    ap.add_argument("--heart", default="pwl")
    ap.add_argument("--stenosis-model", default="linear")
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="sweep-ngspice.csv")
    ap.add_argument("--json", metavar="DIR", help="also write DIR/sweep.json")
    args = ap.parse_args()
    points = [("thoracic", 0)] + [(v, p) for v, s in SWEEPS.items() for p in s[3]]
    began = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        runs = list(pool.map(lambda vp: simulate(args, *vp), points))
    wall = time.monotonic() - began
    healthy, healthy_s = runs[0]
    table, rows = [], []
    for vessel in SWEEPS:
        table.append(reduce(healthy, healthy_s, vessel, 0))
        for (v, p), (plot, s) in zip(points[1:], runs[1:]):
            if v == vessel:
                rows.append(reduce(plot, s, v, p))
                table.append(rows[-1])
    rows.append(table[0])
    if args.json:
        write_json(args, table, len(points))
    keys = [k for k in table[0].keys() if k != "json"]
    with open(args.out, "w") as f:
        f.write(",".join(keys) + "\n")
        for r in table:
            f.write(",".join(str(r[k]) for k in keys) + "\n")
    print(f"{'vessel':<10}{'%':>4}{'SBP up':>8}{'SBP dn':>8}{'MAP up':>8}{'MAP dn':>8}"
          f"{'pd/pa':>7}{'LV pk':>7}{'CO':>6}{'max d':>7}")
    for r in table:
        print(f"{r['vessel']:<10}{r['percent']:>4}{r['up_sbp']:8.1f}{r['down_sbp']:8.1f}"
              f"{r['up_map']:8.1f}{r['down_map']:8.1f}{r['pd_pa']:7.3f}{r['lv_peak']:7.1f}"
              f"{r['co_l_min']:6.2f}{r['max_change']:7.3f}")
    total = sum(r["ngspice_s"] for r in rows)
    print(f"{len(points)} ngspice runs: {wall:.1f} s wall on {args.jobs} job(s), "
          f"{total:.1f} s summed ({total / len(points):.2f} s per run); wrote {args.out}")


if __name__ == "__main__":
    main()
