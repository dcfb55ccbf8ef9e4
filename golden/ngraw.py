"""Read ngspice rawfiles and compare waveforms (python3 standard library only).

Used by regen.py (tolerance measurement) and by the scripts in research/. This is a tool for
producing and checking golden references, not part of hemospice.

Comparison metrics (the same definitions the golden test applies, see golden/README.md):
  - the other run is linearly interpolated onto the reference's time points inside the
    common time range;
  - max_err   = max |ref - other|, and the time where it occurs;
  - scale     = peak-to-peak of the reference vector (max |ref| if flat, 1 if all zero);
  - max_rel   = max_err / scale;
  - nrms      = RMS(ref - other) / scale.
"""

import bisect
import math
import struct


def read_rawfile(path):
    """Return a list of plots: dicts with title, plotname, names, kinds, data (per variable)."""
    with open(path, "rb") as f:
        blob = f.read()
    plots = []
    pos = 0
    while pos < len(blob):
        header = {}
        variables = []
        in_vars = False
        nvars = npoints = None
        while True:
            end = blob.index(b"\n", pos)
            line = blob[pos:end].decode("latin-1")
            pos = end + 1
            if in_vars and line.startswith("\t"):
                fields = line.split()
                variables.append((fields[1], fields[2]))
                continue
            in_vars = False
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "Variables":
                in_vars = True
            elif key == "No. Variables":
                nvars = int(value)
            elif key == "No. Points":
                npoints = int(value)
            elif key in ("Binary", "Values"):
                break
            else:
                header[key] = value.strip()
        assert nvars == len(variables), f"{path}: variable count mismatch"
        data = [[] for _ in range(nvars)]
        complex_plot = "complex" in header.get("Flags", "").lower()
        if key == "Binary" and complex_plot:
            # (re, im) per value; `data` keeps Python complex numbers.
            values = struct.unpack_from(f"<{2 * nvars * npoints}d", blob, pos)
            pos += 16 * nvars * npoints
            for p in range(npoints):
                for v in range(nvars):
                    k = 2 * (p * nvars + v)
                    data[v].append(complex(values[k], values[k + 1]))
        elif key == "Binary":
            size = 8 * nvars * npoints
            values = struct.unpack_from(f"<{nvars * npoints}d", blob, pos)
            pos += size
            for p in range(npoints):
                for v in range(nvars):
                    data[v].append(values[p * nvars + v])
        else:
            tokens = []
            need = npoints * (nvars + 1)
            while len(tokens) < need:
                end = blob.find(b"\n", pos)
                if end < 0:
                    end = len(blob)
                tokens.extend(blob[pos:end].split())
                pos = end + 1
            for p in range(npoints):
                row = tokens[p * (nvars + 1) + 1 : (p + 1) * (nvars + 1)]
                for v in range(nvars):
                    data[v].append(float(row[v]))
        # skip blank lines between plots
        while pos < len(blob) and blob[pos : pos + 1] in (b"\n", b"\r"):
            pos += 1
        plots.append(
            {
                "title": header.get("Title", ""),
                "plotname": header.get("Plotname", ""),
                "names": [n for n, _ in variables],
                "kinds": [k for _, k in variables],
                "data": data,
            }
        )
    return plots


def transient_plot(plots):
    for p in plots:
        if p["plotname"].lower().startswith("transient"):
            return p
    raise ValueError("no transient plot")


def interpolate(ts, ys, t):
    """Linear interpolation of (ts, ys) at t (ts ascending; duplicated times allowed)."""
    i = bisect.bisect_left(ts, t)
    if i < len(ts) and ts[i] == t:
        # at a duplicated time point ngspice keeps both samples; take the later one
        j = bisect.bisect_right(ts, t) - 1
        return ys[j]
    if i == 0:
        return ys[0]
    if i >= len(ts):
        return ys[-1]
    t0, t1 = ts[i - 1], ts[i]
    w = (t - t0) / (t1 - t0)
    return ys[i - 1] + w * (ys[i] - ys[i - 1])


def compare_vector(t_ref, y_ref, t_other, y_other):
    """Metrics of y_other against y_ref (see module doc)."""
    lo = max(t_ref[0], t_other[0])
    hi = min(t_ref[-1], t_other[-1])
    lo_ref, hi_ref = min(y_ref), max(y_ref)
    scale = hi_ref - lo_ref
    if scale == 0.0:
        scale = max(abs(lo_ref), abs(hi_ref)) or 1.0
    sq = 0.0
    n = 0
    max_err = 0.0
    t_max = t_ref[0]
    for t, y in zip(t_ref, y_ref):
        if t < lo or t > hi:
            continue
        e = abs(y - interpolate(t_other, y_other, t))
        sq += e * e
        n += 1
        if e > max_err:
            max_err, t_max = e, t
    nrms = math.sqrt(sq / n) / scale if n else float("nan")
    return {
        "nrms": nrms,
        "max_err": max_err,
        "max_rel": max_err / scale,
        "t_max": t_max,
        "scale": scale,
    }


def compare_plots(ref, other):
    """Per-vector metrics for every vector of ref (other must contain them all)."""
    t_ref = ref["data"][0]
    t_other = other["data"][0]
    out = {}
    for name, ys in zip(ref["names"][1:], ref["data"][1:]):
        j = other["names"].index(name)
        out[name] = compare_vector(t_ref, ys, t_other, other["data"][j])
    return out
