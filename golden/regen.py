#!/usr/bin/env python3
"""Regenerate the ngspice golden references and golden/manifest.json (python3 stdlib only).

Run from anywhere (paths are resolved against the repository root):

    python3 golden/regen.py            # rerun ngspice on every case, rewrite .raw + manifest
    python3 golden/regen.py rc_step    # only these cases (the manifest keeps the others)
    python3 golden/regen.py --check    # only verify the committed hashes; writes nothing

For every case this
  1. runs `ngspice -n -b -r golden/<name>.raw <deck>` from the repository root, where <deck> is
     the netlist itself or, for cases ngspice 39.3 cannot run correctly, its reference deck
     golden/decks/<name>.ref.cir (same circuit, the periodic PWL written out period by period);
  2. fails if the log shows `Error`, `Timestep too small` or `singular matrix` (ngspice's exit
     code is unreliable);
  3. reruns the same deck at tight settings (`.options reltol=1e-6`, TMAX = min(TSTEP, TMAX)/10),
     keeps that run as golden/<name>.tight.raw (the accuracy oracle of the test), and
     measures how far ngspice's own answer at the deck's settings is from it: per vector
     nrms and max error relative to the reference's peak-to-peak (definitions in ngraw.py),
     the tight run interpolated onto the reference's time points;
  4. sets the case's tolerances from that measurement:
        nrms   = max(1.05 * measured nrms,    1e-4)
        reltol = max(1.05 * measured max_rel, 1e-3)   (max |error| <= abstol + reltol * p-p)
        abstol = 1e-9
     i.e. hemospice, compared with the tight run at its own time points, must be as close to
     the converged answer as ngspice is at the deck's settings (1.05: the tight run's own
     error), but never held tighter than 1e-4 nrms / 1e-3 max, the realistic agreement of two
     correct simulators (golden/README.md, "Tolerances").

The analysis cases (ANALYSIS_CASES: .op, .dc, .ac and .meas decks, golden/analyses/*.cir) are
recorded in golden/analyses.json instead. For each, regen.py
  1. runs `ngspice -n -b -r golden/<name>.raw <deck>` (every plot of the deck in one rawfile:
     AC, DC transfer characteristic, Operating Point, Transient, in ngspice's order);
  2. when the deck has .meas cards, runs `ngspice -n -b <deck>` a second time (ngspice skips
     .meas when -r is given) and records each printed `name = value` line: the value and its
     text (the test checks hemospice prints as many decimals);
  3. for a DERIV measure, which ngspice 39.3 refuses ("currently not supported"), records the
     slope of ngspice's own waveform in the rawfile: the secant of the two samples around AT
     (the interpolation ngspice's other measures use).

Normal test runs never write any of these files.
"""

import cmath
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import ngraw  # noqa: E402

NRMS_FLOOR = 1e-4
RELTOL_FLOOR = 1e-3
# The tight run is itself off by about 1 % of ngspice's default-settings error (its steps are
# 10x smaller, its trapezoidal error ~100x): "as accurate as ngspice" is judged with that
# measurement uncertainty.
MEASUREMENT_MARGIN = 1.05
ABSTOL = 1e-9
TIGHT_RELTOL = 1e-6
TIGHT_TMAX_DIVISOR = 10.0
LOG_FAILURES = re.compile(r"error|timestep too small|singular matrix", re.IGNORECASE)
MAX_RAW_BYTES = 400_000

REF_DECK_NOTE = (
    "reference produced from the reference deck (same circuit, the periodic PWL written out "
    "period by period without r=/td=), because ngspice 39.3 {why}."
)

# name, notes, reason ngspice needs a reference deck (None: it runs the netlist itself)
CASES = [
    ("rc_step", "RC step, tau = 1 ms: v(out) = 1 - exp(-t/tau).", None),
    ("rl_step", "RL step, tau = 1 ms: i(l1) = 0.1 (1 - exp(-t/tau)) A.", None),
    ("rlc_ring_uic", "Underdamped series RLC from C ic=1 with UIC.", None),
    ("rc_discharge_ic", ".ic v(a)=2 without UIC, plus .op (the rawfile's first plot is the "
     "operating point; compare the transient plot).", None),
    ("rlc_ladder_200", "200-section RLC ladder, .save of 7 vectors.", None),
    ("bridge_rectifier", "Shockley diodes with IS, N, RS; the RS internal nodes are not in "
     "the rawfile.", None),
    ("zener_clamp", "Zener clamp: BV, IBV, RS, CJO, VJ, M.", None),
    ("diode_recovery", "Reverse recovery: TT, CJO, VJ, M, FC.", None),
    ("sidiode_rectifier", "XSPICE sidiode; ngspice reduces TRTOL to 1 when 'A' devices are "
     "present.", None),
    ("pwl_repeat_v", "V-source PWL with r= and td=.",
     "places breakpoints only at the raw PWL times (not shifted by td, not repeated), so it "
     "steps over the corners of later periods (0.45 V = 0.37 % error at the 120 V peaks)"),
    ("isource_pwl", "I-source PWL ramp/plateau/ramp into R || C.", None),
    ("pwl_series_rl", "Floating PWL V-source feeding an R-L into a held node (the arterial "
     "deck's wall motion in miniature): its corners are landed on without an integration "
     "restart (src/analysis/breakpoints.rs).", None),
    ("isource_pwl_repeat", "I-source PWL with r= and td=.",
     "rejects r= and td= on current sources ('unknown parameter (r)')"),
    ("param_subckt_include", ".include, .param {} and '' expressions, nested subcircuits with "
     "params, a V source inside a subcircuit.", None),
    ("gear_rlc_tank", "Gear integration and every tolerance option.", None),
    ("regress_diode_tt_chain", "Regression from the differential test (seed 20, shrunk): SIN "
     "I source into an R/L chain with TT diodes.", None),
    ("regress_diode_charge_start", "Regression from the differential test (seeds 20, 142): "
     "a TT diode on a 10 MOhm node must stay at its operating point until the source "
     "steps.", None),
    ("regress_breakpoint_first_step", "Regression from the differential test (seeds 38, "
     "230): an RC driven by a 0.12 us PULSE edge; the first step after each corner must be "
     "checked against the curvature that starts there.", None),
    ("regress_inductor_fed_diode", "Regression from the differential test (seed 116): a TT "
     "diode fed only through a 0.5 H inductor must not move before the pulse (junction-space "
     "Newton accuracy on short steps).", None),
    ("regress_ringing_tt_recovery", "Regression from the differential test (seed 75): a TT "
     "diode switching at the end of its reverse recovery must not leave the trapezoidal rule "
     "ringing (src/analysis/ringing.rs).",
     "places breakpoints only at the raw PWL times (not shifted by td, not repeated), so it "
     "steps over the corners of later periods"),
    ("regress_snap_tt_recovery", "Regression from the differential test (seed 184, shrunk): a "
     "TT diode whose reverse-recovery current collapses inside a trapezoidal step; that step "
     "must be retried with the collapse in the middle of a step (src/analysis/ringing.rs).",
     "places breakpoints only at the raw PWL times (not shifted by td, not repeated), so it "
     "steps over the corners of later periods"),
    ("sources_mix", "SIN/PULSE/PWL/DC forms on V and I sources, .save, .print (ngspice "
     "ignores .print when it writes a rawfile).", None),
    ("source_keyword_forms", "Source values in DC=/AC= keyword forms, SPICE2 bracketed parts, "
     "the SINE alias, DC PWL without a DC value, PWL in (t v) groups, a micro sign.", None),
    ("rc_instance_params", "R and C instance parameters at 27 C: tc1/tc2/TC= (no-ops), m=, "
     "resistor model names, temp=27/dtemp=0, a 2µ capacitor.", None),
    ("negative_resistor", "A negative resistor in parallel with positive ones: a stable RC "
     "with Rth = 666.7 Ohm.", None),
    ("func_lib_if", ".func, .lib FILE SECTION (nested), .if/.elseif/.else/.endif on .params, "
     ".global, max/sqrt/ternary in .param.", None),
    ("bsource_voltage", "B voltage sources: a square law, a tanh, a ternary on time, a B "
     "source in a feedback loop.", None),
    ("bsource_current", "B current sources: a square-law transconductor, a cubic "
     "conductance, a sine gated by u(time).", None),
    ("bsource_functions", "pwl(time), exp, ln, pow, ** and u() in B sources with .param "
     "parameters.", None),
    ("bsource_ddt", "ddt() in B sources: of an RC node, of a source node, of an expression "
     "and of a constant.", None),
    ("egate_pwl", "E-source and/nand/or/nor(n) gates with two-point transfer curves.", None),
    ("controlled_rc", "E, F, G and H around an RC network; an E-source integrator.", None),
    ("controlled_rectifier", "E, F, G and H around a Shockley-diode half-wave rectifier.",
     None),
    ("stenosis_pulsatile", "Flow-dependent (Young-Tsai) stenosis drop Rv*i + Kt*|i|*i "
     "through a 0 V sensor, in an RLC line driven by a periodic pressure.", None),
    ("elastance_chamber_f", "Time-varying-elastance chamber with diode valves, its volume a "
     "1 F capacitor fed by two F sources.", None),
    ("elastance_chamber_b", "The elastance chamber with its volume fed by one B current "
     "source of the two sensor currents.", None),
    ("arterial", "The generated arterial tree (hemospice arterial): 135 RLC segments, Shockley "
     "valves, PWL heart and wall-motion sources with r=0, the last two of ten 0.8 s cycles; "
     "12 vectors saved (aorta, periphery, i(vlv)). Reference deck made by golden/expand_deck.py.",
     "does not repeat the PWL breakpoints in later periods (r=), so it steps over the heart "
     "waveform's corners (0.05 mmHg in the mean pressure)"),
    ("arterial_60", "The arterial tree as `arterial` but run for 60 cycles (`hemospice arterial "
     "--cycles 60`), the last two saved: the periodic steady state, against which `hemospice "
     "run --periodic` is judged (tests/integration/periodic.rs). Reference deck made by "
     "golden/expand_deck.py.",
     "does not repeat the PWL breakpoints in later periods (r=), so it steps over the heart "
     "waveform's corners"),
]


# name, notes: the decks golden/analyses/<name>.cir of the .op/.dc/.ac/.meas goldens.
ANALYSIS_CASES = [
    ("an_op_bridge", ".op of a diode bridge with a B source."),
    ("an_dc_nested_diode", "Nested .dc of a diode with a series resistor."),
    ("an_dc_nested_rs_diodes", "Nested .dc through two diodes with rs (one with n=1.8)."),
    ("an_dc_resistor_rs_diode", ".dc of a resistor, a source stepped, through a diode with rs."),
    ("an_ac_rlc_ladder", ".ac of an RLC ladder, source phase 30 degrees."),
    ("an_ac_biased_diode", ".ac of a diode biased at an operating point (RS, CJO, TT)."),
    ("an_ac_controlled", ".ac of an E/G/F/H network."),
    ("an_meas_tran", "Every .meas kind on a transient."),
    ("an_meas_ac", "Every .meas kind on an .ac."),
]

MEAS_LINE = re.compile(r"^(\w+)\s+=\s+(\S+)")


def printed_measures(log, names):
    """The `name = value` lines ngspice printed for the deck's measures: name -> value, text."""
    out = {}
    for line in log.splitlines():
        m = MEAS_LINE.match(line)
        if m and m.group(1).lower() in names and m.group(2) != "failed":
            out[m.group(1).lower()] = {"value": float(m.group(2)), "printed": m.group(2)}
    return out


def waveform_slope(plots, card):
    """DERIV's reference: the secant of ngspice's own samples around AT (see the docstring)."""
    fields = card.split()
    vector = fields[4].lower()
    at = ngraw_number(next(f for f in fields if f.lower().startswith("at=")).split("=")[1])
    analysis = fields[1].lower()
    plot = next(p for p in plots if p["plotname"].lower().startswith(
        {"tran": "transient", "ac": "ac", "dc": "dc"}[analysis]))
    x = [v.real for v in plot["data"][0]]
    func, _, node = vector.partition("(")
    y = plot["data"][plot["names"].index(func[0] + "(" + node)]
    part = {"": lambda c: c.real, "m": abs, "r": lambda c: c.real, "i": lambda c: c.imag,
            "db": lambda c: 20 * math.log10(abs(c)), "p": lambda c: cmath.phase(c)}[func[1:]]
    i = next(k for k in range(1, len(x)) if x[k - 1] <= at <= x[k])
    return (part(complex(y[i])) - part(complex(y[i - 1]))) / (x[i] - x[i - 1])


def regenerate_analysis(name, notes, gen):
    netlist = f"golden/analyses/{name}.cir"
    raw = f"golden/{name}.raw"
    argv, _, _ = run_ngspice(netlist, raw, ROOT)
    plots = ngraw.read_rawfile(os.path.join(ROOT, raw))
    cards = [line for line in open(os.path.join(ROOT, netlist)).read().splitlines()
             if line.lower().startswith(".meas")]
    case = {
        "name": name,
        "netlist": netlist,
        "netlist_sha256": sha256(os.path.join(ROOT, netlist)),
        "reference": raw,
        "plots": [p["plotname"] for p in plots],
        "generator": gen,
        "command": " ".join(argv) + "   (run from the repository root)",
        "notes": notes,
    }
    if cards:
        meas_argv = ["ngspice", "-n", "-b", netlist]
        proc = subprocess.run(meas_argv, cwd=ROOT, capture_output=True, text=True, timeout=600)
        names = {c.split()[2].lower() for c in cards}
        case["measures_command"] = " ".join(meas_argv) + "   (without -r: ngspice skips .meas with it)"
        case["measures"] = printed_measures(proc.stdout + proc.stderr, names)
        derived = {}
        for card in cards:
            if card.split()[3].lower() == "deriv":
                derived[card.split()[2].lower()] = {
                    "value": waveform_slope(plots, card),
                    "how": "ngspice 39.3 refuses DERIV; the secant of the two samples of "
                    "ngspice's waveform (the reference rawfile) around AT",
                }
        case["derived_measures"] = derived
    return case


def kept_cases(path, args):
    """The cases of the manifest at `path` by name, when only `args` are regenerated."""
    if not args or not os.path.exists(path):
        return {}
    with open(path) as f:
        return {c["name"]: c for c in json.load(f)["cases"]}


def main_analyses(args):
    path = os.path.join(HERE, "analyses.json")
    old = kept_cases(path, args)
    gen = generator()
    cases = []
    for name, notes in ANALYSIS_CASES:
        if args and name not in args:
            if name in old:
                cases.append(old[name])
            continue
        case = regenerate_analysis(name, notes, gen)
        print(f"{name:22s} plots {case['plots']}  measures {len(case.get('measures', {}))}")
        cases.append(case)
    with open(path, "w") as f:
        json.dump({"cases": cases}, f, indent=2)
        f.write("\n")


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def generator():
    out = subprocess.run(["ngspice", "--version"], capture_output=True, text=True).stdout
    m = re.search(r"(ngspice-[0-9.]+)", out)
    name = m.group(1) if m else "ngspice (unknown version)"
    try:
        pkg = subprocess.run(
            ["dpkg-query", "-W", "-f=${Version}", "ngspice"], capture_output=True, text=True
        ).stdout.strip()
    except FileNotFoundError:
        pkg = ""
    return f"{name} (Debian package {pkg})" if pkg else name


def run_ngspice(deck_rel, raw_rel, cwd):
    """Run ngspice in batch mode; return (argv, log text, seconds)."""
    argv = ["ngspice", "-n", "-b", "-r", raw_rel, deck_rel]
    env = dict(os.environ)
    env.pop("SPICE_ASCIIRAWFILE", None)
    start = time.monotonic()
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, env=env, timeout=600)
    elapsed = time.monotonic() - start
    log = proc.stdout + proc.stderr
    bad = [line for line in log.splitlines() if LOG_FAILURES.search(line)]
    if bad or not os.path.exists(os.path.join(cwd, raw_rel)):
        raise SystemExit(f"ngspice failed on {deck_rel}:\n" + "\n".join(bad or [log]))
    return argv, log, elapsed


# Cases whose tight run also divides TSTEP by TIGHT_TMAX_DIVISOR: with TSTEP 1 ms and TMAX
# 0.1 ms, ngspice 39.3 stops the arterial deck at t = 1e-5 s ("Timestep too small", node
# abd_upper_in); with TSTEP = TMAX = 0.1 ms it runs. In regress_diode_tt_chain the first
# step (TSTEP/100) would not resolve the fast start-up transient of the TT diodes.
TIGHT_TSTEP_TOO = {"arterial", "arterial_60", "regress_diode_tt_chain"}


def tight_copy(deck_path, out_path, shrink_tstep=False):
    """The deck with reltol 1e-6 and a 10x smaller TMAX (and TSTEP, when `shrink_tstep`),
    written next to the original so relative .include paths still resolve."""
    lines = open(deck_path).read().splitlines()
    out = []
    for line in lines:
        fields = line.split()
        if fields and fields[0].lower() == ".tran":
            args = [f for f in fields[1:] if f.lower() != "uic"]
            uic = len(args) != len(fields) - 1
            tstep, tstop = args[0], args[1]
            tstart = args[2] if len(args) > 2 else "0"
            tmax = ngraw_number(args[3]) if len(args) > 3 else ngraw_number(tstep)
            tmax = min(tmax, ngraw_number(tstep)) / TIGHT_TMAX_DIVISOR
            if shrink_tstep:
                tstep = f"{tmax:.6g}"
            line = f".tran {tstep} {tstop} {tstart} {tmax:.6g}" + (" uic" if uic else "")
        if fields and fields[0].lower() == ".end":
            out.append(f".options reltol={TIGHT_RELTOL:g}")
        out.append(line)
    with open(out_path, "w") as f:
        f.write("\n".join(out) + "\n")


def ngraw_number(text):
    suffixes = [("meg", 1e6), ("t", 1e12), ("g", 1e9), ("k", 1e3), ("m", 1e-3), ("u", 1e-6),
                ("n", 1e-9), ("p", 1e-12), ("f", 1e-15)]
    t = text.lower()
    for s, scale in suffixes:
        if t.endswith(s):
            return float(t[: -len(s)]) * scale
    return float(t)


TIGHT_RELTOL_NOTE = "'.options reltol=1e-6' appended and TMAX divided by 10"


def regenerate(name, notes, why, gen):
    netlist = f"netlists/{name}.cir"
    ref_deck = f"golden/decks/{name}.ref.cir" if why else None
    deck = ref_deck or netlist
    raw = f"golden/{name}.raw"
    argv, log, seconds = run_ngspice(deck, raw, ROOT)
    size = os.path.getsize(os.path.join(ROOT, raw))
    if size > MAX_RAW_BYTES:
        raise SystemExit(f"{raw} is {size} bytes; .save fewer vectors or coarsen .tran")

    deck_dir = os.path.dirname(os.path.join(ROOT, deck))
    tight_deck = os.path.join(deck_dir, f".tight-{name}.cir")
    tight_raw = f"golden/{name}.tight.raw"
    try:
        tight_copy(os.path.join(ROOT, deck), tight_deck, name in TIGHT_TSTEP_TOO)
        tight_argv, _, _ = run_ngspice(os.path.relpath(tight_deck, ROOT), tight_raw, ROOT)
        ref = ngraw.transient_plot(ngraw.read_rawfile(os.path.join(ROOT, raw)))
        tight = ngraw.transient_plot(ngraw.read_rawfile(os.path.join(ROOT, tight_raw)))
    finally:
        if os.path.exists(tight_deck):
            os.remove(tight_deck)
    metrics = ngraw.compare_plots(ref, tight)
    worst_nrms = max(metrics, key=lambda k: metrics[k]["nrms"])
    worst_max = max(metrics, key=lambda k: metrics[k]["max_rel"])
    measured = {
        "nrms": metrics[worst_nrms]["nrms"],
        "nrms_vector": worst_nrms,
        "max_rel": metrics[worst_max]["max_rel"],
        "max_err": metrics[worst_max]["max_err"],
        "max_vector": worst_max,
        "max_time": metrics[worst_max]["t_max"],
        "tight_settings": f"reltol={TIGHT_RELTOL:g}, TMAX = min(TSTEP, TMAX)/{TIGHT_TMAX_DIVISOR:g}"
        + (" (TSTEP too)" if name in TIGHT_TSTEP_TOO else ""),
    }
    all_notes = [notes]
    if why:
        all_notes.append(REF_DECK_NOTE.format(why=why))
    if "Reducing trtol to 1" in log:
        all_notes.append("ngspice log: 'Reducing trtol to 1 for xspice 'A' devices'.")
    all_notes.append(
        "tolerances: nrms = max(1.05 * measured nrms, 1e-4), reltol = max(1.05 * measured "
        "max_rel, 1e-3) (1.05: the tight run's own error), "
        "where 'measured' is ngspice at the deck's settings against ngspice at "
        + measured["tight_settings"]
        + "; scale = peak-to-peak of each reference vector; pass when nrms <= tolerances.nrms "
        "and max|err| <= abstol + reltol * scale."
    )
    case = {
        "name": name,
        "netlist": netlist,
        "netlist_sha256": sha256(os.path.join(ROOT, netlist)),
        "reference": raw,
        "tight_reference": tight_raw,
        "tight_command": " ".join(tight_argv)
        + f"   (on the deck with {TIGHT_RELTOL_NOTE})",
        "plotname": ref["plotname"],
        "vectors": ref["names"],
        "points": len(ref["data"][0]),
        "generator": gen,
        "command": " ".join(argv) + "   (run from the repository root)",
        "tolerances": {
            "reltol": max(MEASUREMENT_MARGIN * measured["max_rel"], RELTOL_FLOOR),
            "abstol": ABSTOL,
            "nrms": max(MEASUREMENT_MARGIN * measured["nrms"], NRMS_FLOOR),
        },
        "measured": measured,
        "notes": " ".join(all_notes),
    }
    case["_seconds"] = seconds
    if ref_deck:
        case["reference_deck"] = ref_deck
        case["reference_deck_sha256"] = sha256(os.path.join(ROOT, ref_deck))
    return case


def check(manifest):
    bad = 0
    for case in manifest["cases"]:
        for key, hkey in (("netlist", "netlist_sha256"), ("reference_deck", "reference_deck_sha256")):
            if key in case and sha256(os.path.join(ROOT, case[key])) != case[hkey]:
                print(f"{case['name']}: {case[key]} changed since its reference was generated")
                bad += 1
    print("hashes ok" if not bad else f"{bad} stale case(s): run python3 golden/regen.py")
    return 1 if bad else 0


def main(args):
    path = os.path.join(HERE, "manifest.json")
    if args == ["--check"]:
        with open(path) as f:
            bad = check(json.load(f))
        with open(os.path.join(HERE, "analyses.json")) as f:
            return check(json.load(f)) or bad
    analysis_names = {c[0] for c in ANALYSIS_CASES}
    if not args or any(a in analysis_names for a in args):
        main_analyses([a for a in args if a in analysis_names])
        args = [a for a in args if a not in analysis_names]
        if not args and sys.argv[1:]:
            return 0
    known = {c[0] for c in CASES}
    unknown = [a for a in args if a not in known]
    if unknown:
        raise SystemExit(f"unknown case(s): {unknown}; known: {sorted(known)}")
    old = kept_cases(path, args)
    gen = generator()
    cases = []
    for name, notes, why in CASES:
        if args and name not in args:
            if name in old:
                cases.append(old[name])
            continue
        case = regenerate(name, notes, why, gen)
        m = case["measured"]
        print(f"{name:22s} {case['points']:6d} pts  nrms {m['nrms']:.2e} ({m['nrms_vector']})  "
              f"max_rel {m['max_rel']:.2e} ({m['max_vector']} at {m['max_time']:.4g} s)  "
              f"{case.pop('_seconds'):.2f} s")
        cases.append(case)
    with open(path, "w") as f:
        json.dump({"cases": cases}, f, indent=2)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
