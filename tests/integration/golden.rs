//! Golden suite: every deck in `netlists/` against the ngspice 39.3 reference recorded in
//! `golden/manifest.json`.
//!
//! The references are produced by `python3 golden/regen.py` (never by a test run). For each
//! case the manifest records the netlist's sha256 (and the reference deck's, for cases whose
//! reference ngspice could only produce from a rewritten deck), the rawfile, the generator
//! and command, and tolerances measured from ngspice's own error (see `golden/README.md`).
//!
//! - `golden_hashes_match_manifest`: a deck edited without regenerating its reference fails
//!   here even when the simulator does not work yet.
//! - `every_netlist_has_a_golden_case`: a deck added without a reference fails here.
//! - `references_match_hand_derived_values`: the ngspice references themselves agree with the
//!   analytic answers written in the decks' headers (guards against a bad regeneration).
//! - `golden_cases_match_ngspice`: hemospice simulates each deck; every vector must agree with
//!   ngspice's tight-tolerance run (`tight_reference`) within the case's tolerances — ngspice's
//!   own error at the deck's settings against that run, floored at 1e-4 nrms / 1e-3 max
//!   (nrms, and max |error| <= abstol + reltol * peak-to-peak).

use hemospice::analysis::{transient_with, EngineOptions};
use hemospice::output::compare::{compare, CompareOptions};
use hemospice::output::{read_rawfile, Waveforms};
use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

#[derive(Debug, Deserialize)]
pub(crate) struct Manifest {
    pub cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct Case {
    pub name: String,
    pub netlist: String,
    netlist_sha256: String,
    reference: String,
    /// The same deck run by ngspice at reltol 1e-6 and TMAX/10: the oracle for accuracy.
    tight_reference: String,
    plotname: String,
    vectors: Vec<String>,
    generator: String,
    command: String,
    pub tolerances: Tolerances,
    reference_deck: Option<String>,
    reference_deck_sha256: Option<String>,
}

#[derive(Debug, Deserialize)]
pub(crate) struct Tolerances {
    pub reltol: f64,
    pub abstol: f64,
    pub nrms: f64,
}

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn manifest() -> Manifest {
    let path = root().join("golden/manifest.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn sha256_hex(path: &Path) -> String {
    let bytes =
        std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn golden_hashes_match_manifest() {
    let manifest = manifest();
    assert!(
        manifest.cases.len() >= 14,
        "expected at least 14 golden cases"
    );
    let mut stale = Vec::new();
    for case in &manifest.cases {
        assert!(
            case.generator.starts_with("ngspice-39"),
            "{}: generator {:?} is not ngspice 39",
            case.name,
            case.generator
        );
        assert!(
            case.command.contains(&case.reference),
            "{}: command does not write the reference",
            case.name
        );
        let deck = case.reference_deck.as_deref().unwrap_or(&case.netlist);
        assert!(
            case.command.contains(deck),
            "{}: command does not run {deck}",
            case.name
        );
        assert!(
            root().join(&case.tight_reference).is_file(),
            "{}: tight reference {} missing",
            case.name,
            case.tight_reference
        );
        assert!(
            root().join(&case.reference).is_file(),
            "{}: reference {} missing",
            case.name,
            case.reference
        );
        let mut check = |file: &str, expected: &str| {
            let actual = sha256_hex(&root().join(file));
            if actual != expected {
                stale.push(format!(
                    "{}: {file} has sha256 {actual}, the manifest says {expected}",
                    case.name
                ));
            }
        };
        check(&case.netlist, &case.netlist_sha256);
        match (&case.reference_deck, &case.reference_deck_sha256) {
            (Some(deck), Some(hash)) => check(deck, hash),
            (None, None) => {}
            _ => panic!("{}: reference_deck without its sha256", case.name),
        }
    }
    assert!(
        stale.is_empty(),
        "decks edited without regenerating their references \
         (run `python3 golden/regen.py`):\n{}",
        stale.join("\n")
    );
}

#[test]
fn every_netlist_has_a_golden_case() {
    let manifest = manifest();
    let dir = root().join("netlists");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("netlists/ is readable") {
        let path = entry.expect("directory entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        // The arterial deck is generated by hemospice itself and checked by its own tests.
        if !name.ends_with(".cir") || name == "arterial.cir" {
            continue;
        }
        let rel = format!("netlists/{name}");
        if !manifest.cases.iter().any(|c| c.netlist == rel) {
            missing.push(rel);
        }
    }
    assert!(
        missing.is_empty(),
        "decks without a golden reference: {missing:?}"
    );
}

/// The plot of a rawfile with the given name (the first one when several share it).
fn pick_plot(plots: Vec<Waveforms>, plotname: &str) -> Option<Waveforms> {
    plots
        .into_iter()
        .find(|p| p.plotname.eq_ignore_ascii_case(plotname))
}

/// Run a deck file with the engine's fast paths chosen by `engine`, in memory.
pub(crate) fn simulate(netlist: &Path, engine: &EngineOptions) -> Result<Waveforms, String> {
    let loaded = hemospice::load(netlist).map_err(|e| e.to_string())?;
    let mut waves = Waveforms::default();
    let stop = AtomicBool::new(false);
    transient_with(&loaded.circuit, engine, &mut waves, &stop).map_err(|e| e.to_string())?;
    Ok(waves)
}

/// Compare one case, run with `engine`: `Ok` is its line of the figures table (see
/// [`summary`]), `Err` carries every disagreement found, each naming the case.
pub(crate) fn check_case(case: &Case, engine: &EngineOptions) -> Result<String, String> {
    let netlist = root().join(&case.netlist);
    let ours = simulate(&netlist, engine)
        .map_err(|e| format!("{}: hemospice failed on {}: {e}", case.name, case.netlist))?;
    judge(case, &ours)
}

/// Judge our result `ours` of a case against its tight reference: `Ok` is the case's line
/// of the figures table, `Err` every disagreement found.
pub(crate) fn judge(case: &Case, ours: &Waveforms) -> Result<String, String> {
    // Accuracy is judged against ngspice's tight run: our error must not exceed ngspice's own
    // error at the deck's settings (the measured tolerances).
    let plots = read_rawfile(&root().join(&case.tight_reference))
        .map_err(|e| format!("{}: cannot read {}: {e}", case.name, case.tight_reference))?;
    let reference = pick_plot(plots, &case.plotname).ok_or_else(|| {
        format!(
            "{}: no {:?} plot in {}",
            case.name, case.plotname, case.tight_reference
        )
    })?;

    let mut problems = Vec::new();
    let names: Vec<&str> = reference.vars.iter().map(|v| v.name.as_str()).collect();
    if names != case.vectors {
        problems.push(format!(
            "{}: reference vectors {names:?} differ from the manifest's {:?}",
            case.name, case.vectors
        ));
    }
    let ref_end = reference.data.first().and_then(|t| t.last()).copied();
    let our_end = ours.data.first().and_then(|t| t.last()).copied();
    match (ref_end, our_end) {
        (Some(r), Some(o)) if (r - o).abs() <= 1e-9 * r.abs().max(1e-30) => {}
        _ => problems.push(format!(
            "{}: simulation ends at {our_end:?} s, the reference at {ref_end:?} s",
            case.name
        )),
    }

    let opts = CompareOptions {
        reltol: case.tolerances.reltol,
        abstol: case.tolerances.abstol,
        // The tight run is ten times denser: sample at our points, interpolate it.
        grid: hemospice::output::Grid::Other,
        ..CompareOptions::default()
    };
    let report = compare(&reference, ours, &opts);
    if !report.passed() {
        problems.push(format!(
            "{}: max error beyond abstol {:e} + reltol {:e} * peak-to-peak:\n{report}",
            case.name, case.tolerances.abstol, case.tolerances.reltol
        ));
    }
    for v in &report.vectors {
        if v.normalized_rms.is_nan() || v.normalized_rms > case.tolerances.nrms {
            problems.push(format!(
                "{}: {} nrms error {:.3e} > {:.3e} (max |error| {:.3e} at t = {:.6e} s)",
                case.name,
                v.name,
                v.normalized_rms,
                case.tolerances.nrms,
                v.max_abs_error,
                v.time_of_max
            ));
        }
    }
    if problems.is_empty() {
        Ok(summary(case, &report.vectors))
    } else {
        Err(problems.join("\n"))
    }
}

/// One case's figures: vectors compared, the worst nrms and the worst max |error| over
/// peak-to-peak (each with its vector), and the case's tolerances.
fn summary(case: &Case, vectors: &[hemospice::output::compare::VectorComparison]) -> String {
    let max_rel = |v: &hemospice::output::compare::VectorComparison| {
        if v.peak_to_peak > 0.0 {
            v.max_abs_error / v.peak_to_peak
        } else {
            0.0
        }
    };
    let worst_nrms = vectors
        .iter()
        .max_by(|a, b| a.normalized_rms.total_cmp(&b.normalized_rms));
    let worst_max = vectors
        .iter()
        .max_by(|a, b| max_rel(a).total_cmp(&max_rel(b)));
    match (worst_nrms, worst_max) {
        (Some(n), Some(m)) => format!(
            "{:30} {:3} {:.2e} ({}) {:.2e} ({}) tolerance {:.1e} / {:.1e}",
            case.name,
            vectors.len(),
            n.normalized_rms,
            n.name,
            max_rel(m),
            m.name,
            case.tolerances.nrms,
            case.tolerances.reltol
        ),
        _ => format!("{:30} no vectors", case.name),
    }
}

/// Check every case run with `engine`, printing each one's figures (`-- --nocapture`).
fn check_every_case(engine: &EngineOptions) {
    let mut failures = Vec::new();
    eprintln!("case  vectors  worst nrms  worst max/peak-to-peak  tolerance nrms / reltol");
    for case in &manifest().cases {
        match check_case(case, engine) {
            Ok(line) => eprintln!("{line}"),
            Err(problem) => failures.push(problem),
        }
    }
    assert!(
        failures.is_empty(),
        "{} golden case(s) disagree with ngspice ({engine:?}):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn golden_cases_match_ngspice() {
    check_every_case(&EngineOptions::ALL);
}

/// The plain methods, with every fast path of the engine off but the accuracy guards
/// (`engine_options::guards_are_needed_on_their_decks`), agree with ngspice too.
#[test]
fn golden_cases_match_ngspice_with_the_fast_paths_off() {
    let plain = EngineOptions {
        ringing_guard: true,
        snap_guard: true,
        ..EngineOptions::NONE
    };
    check_every_case(&plain);
}

/// Linear interpolation of `ys(ts)` at `t` (clamped at the ends).
fn value_at(ts: &[f64], ys: &[f64], t: f64) -> f64 {
    let i = ts.partition_point(|&x| x < t);
    match (i.checked_sub(1), ts.get(i)) {
        (Some(j), Some(&t1)) => {
            let t0 = ts[j];
            let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
            ys[j] + w * (ys[i] - ys[j])
        }
        (None, _) => ys[0],
        (Some(j), None) => ys[j],
    }
}

fn reference_of(name: &str) -> Waveforms {
    let manifest = manifest();
    let case = manifest
        .cases
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no golden case {name}"));
    let plots = read_rawfile(&root().join(&case.reference))
        .unwrap_or_else(|e| panic!("{}: {e}", case.reference));
    pick_plot(plots, &case.plotname).unwrap_or_else(|| panic!("{name}: no transient plot"))
}

#[test]
fn references_match_hand_derived_values() {
    use std::f64::consts::PI;
    // (case, vector, time s, expected, relative tolerance): the numbers in each deck's header.
    let rlc = |t: f64| {
        let (alpha, w0) = (1000.0_f64, 1.0 / (1e-3_f64 * 1e-6).sqrt());
        let wd = (w0 * w0 - alpha * alpha).sqrt();
        (-alpha * t).exp() * ((wd * t).cos() + alpha / wd * (wd * t).sin())
    };
    let tank = |t: f64| {
        let alpha = 1.0 / (2.0 * (100.0 * 1000.0 / 1100.0) * 1e-6);
        let w0 = 1.0 / (1e-3_f64 * 1e-6).sqrt();
        let wd = (w0 * w0 - alpha * alpha).sqrt();
        0.01 / (1e-6 * wd) * (-alpha * t).exp() * (wd * t).sin()
    };
    let checks: Vec<(&str, &str, f64, f64, f64)> = vec![
        ("rc_step", "v(out)", 1e-3, 1.0 - (-1.0_f64).exp(), 1e-4),
        ("rc_step", "v(out)", 5e-3, 1.0 - (-5.0_f64).exp(), 1e-4),
        (
            "rl_step",
            "i(l1)",
            1e-3,
            0.1 * (1.0 - (-1.0_f64).exp()),
            1e-4,
        ),
        ("rl_step", "v(a)", 1e-3, (-1.0_f64).exp(), 1e-3),
        ("rlc_ring_uic", "v(top)", 99.4e-6, rlc(99.4e-6), 1e-3),
        ("rlc_ring_uic", "v(top)", 2e-3, rlc(2e-3), 1e-2),
        (
            "rc_discharge_ic",
            "v(a)",
            1e-3,
            2.0 * (-1.0_f64).exp(),
            1e-4,
        ),
        ("rc_discharge_ic", "v(b)", 2e-3, (-2.0_f64).exp(), 1e-4),
        (
            "rlc_ladder_200",
            "v(n200)",
            20e-6,
            31.6228 / (2.0 * 31.6228 + 2.0),
            2e-3,
        ),
        ("isource_pwl", "v(a)", 1e-3, (-1.0_f64).exp(), 1e-4),
        (
            "isource_pwl",
            "v(a)",
            3e-3,
            1.0 - (1.0 - (-1.0_f64).exp()) * (-2.0_f64).exp(),
            1e-4,
        ),
        ("isource_pwl_repeat", "v(a)", 1.1e-3, 0.09492, 1e-3),
        ("isource_pwl_repeat", "v(a)", 4.1e-3, 0.09556, 1e-3),
        ("gear_rlc_tank", "v(tank)", 44.83e-6, tank(44.83e-6), 2e-3),
        ("gear_rlc_tank", "v(tank)", 145.7e-6, tank(145.7e-6), 2e-3),
        ("param_subckt_include", "i(v.xf.vsense)", 1.1e-6, 1e-3, 1e-2),
        ("sources_mix", "v(s1)", 0.1e-3, 1.5, 1e-9),
        (
            "sources_mix",
            "v(s1)",
            0.3e-3,
            0.5 + (-500.0_f64 * 0.1e-3).exp() * (2.0 * PI * 1e3 * 0.1e-3 + PI / 2.0).sin(),
            1e-3,
        ),
        ("sources_mix", "v(ia)", 0.125e-3, 1.0, 1e-3),
        ("sources_mix", "v(ic)", 1e-3, 1.5, 1e-9),
        ("sources_mix", "i(vs1)", 0.1e-3, -1.5e-3, 1e-9),
        ("source_keyword_forms", "v(a)", 25e-6, 1.5, 1e-9),
        ("source_keyword_forms", "v(b)", 25e-6, 0.25, 1e-9),
        ("source_keyword_forms", "v(c)", 20e-6, 2.0, 1e-9),
        ("source_keyword_forms", "v(d)", 10e-6, 1.5, 1e-3),
        ("source_keyword_forms", "v(e)", 10e-6, 0.5, 1e-3),
        ("source_keyword_forms", "v(f)", 20e-6, 3.0, 1e-3),
        ("source_keyword_forms", "v(g)", 25e-6, 2e-6, 1e-9),
        (
            "rc_instance_params",
            "v(out1)",
            1e-3,
            1.0 - (-1.0_f64).exp(),
            1e-3,
        ),
        (
            "rc_instance_params",
            "v(out2)",
            1e-3,
            1.0 - (-0.25_f64).exp(),
            1e-3,
        ),
        (
            "rc_instance_params",
            "v(out3)",
            1e-3,
            1.0 - (-2.0_f64).exp(),
            1e-3,
        ),
        (
            "negative_resistor",
            "v(a)",
            1e-3,
            2.0 / 3.0 * (1.0 - (-1.5_f64).exp()),
            1e-3,
        ),
        (
            "negative_resistor",
            "v(a)",
            4e-3,
            2.0 / 3.0 * (1.0 - (-6.0_f64).exp()),
            1e-3,
        ),
        ("func_lib_if", "v(h)", 19e-6, 2.0 * 750.0 / 1750.0, 1e-3),
        ("func_lib_if", "v(n)", 19e-6, 1.0, 1e-9),
    ];
    let mut failures = Vec::new();
    for (case, vector, t, expected, rel) in checks {
        let waves = reference_of(case);
        let col = waves
            .find(vector)
            .unwrap_or_else(|| panic!("{case}: no vector {vector}"));
        let got = value_at(&waves.data[0], &waves.data[col], t);
        if (got - expected).abs() > rel * expected.abs() {
            failures.push(format!(
                "{case}: {vector}({t:e}) = {got:.6e}, hand-derived {expected:.6e}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn references_show_the_expected_clamps_and_peaks() {
    // Extremes stated in the deck headers: zener clamp at about BV + 0.06 V and -0.74 V;
    // bridge output between 7.87 V and 8.52 V; sidiode sawtooth between 4.1 V and 9.2 V.
    let extremes = |case: &str, vector: &str, from: f64| {
        let w = reference_of(case);
        let col = w.find(vector).unwrap_or_else(|| panic!("{case}: {vector}"));
        let vals: Vec<f64> = w.data[0]
            .iter()
            .zip(&w.data[col])
            .filter(|(t, _)| **t >= from)
            .map(|(_, v)| *v)
            .collect();
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (lo, hi) = extremes("zener_clamp", "v(out)", 0.0);
    assert!((5.1..5.25).contains(&hi), "zener clamp top {hi}");
    assert!((-0.8..-0.7).contains(&lo), "zener forward clamp {lo}");
    let (lo, hi) = extremes("sidiode_rectifier", "v(out)", 3e-3);
    assert!(
        (9.1..9.29).contains(&hi) && (3.9..4.4).contains(&lo),
        "sidiode {lo}..{hi}"
    );
    let w = reference_of("bridge_rectifier");
    let (p, n) = (
        w.find("v(pos)").expect("v(pos)"),
        w.find("v(neg)").expect("v(neg)"),
    );
    let out: Vec<f64> = (0..w.len())
        .filter(|&i| w.data[0][i] >= 40e-3)
        .map(|i| w.data[p][i] - w.data[n][i])
        .collect();
    let hi = out.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = out.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((8.3..8.7).contains(&hi), "bridge peak {hi}");
    assert!((0.5..0.8).contains(&(hi - lo)), "bridge ripple {}", hi - lo);
}

/// The B/E/F/G/H references agree with the values and identities in their decks' headers.
#[test]
fn controlled_source_references_match_their_headers() {
    let e = std::f64::consts::E;
    let w2 = 4.0 * std::f64::consts::PI; // 2 omega tau of bsource_voltage's R1 C1
    let ripple = |t: f64| {
        let (s, x) = (t / 1e-3, (-t / 1e-3).exp());
        1.0 - x - ((w2 * s).cos() + w2 * (w2 * s).sin() - x) / (1.0 + w2 * w2)
    };
    // (case, vector, time s, expected, absolute tolerance): the numbers in each deck's header,
    // held to the accuracy the header states or the reference's time resolution.
    let checks: Vec<(&str, &str, f64, f64, f64)> = vec![
        ("bsource_voltage", "v(sq)", 0.25e-3, 2.0, 3e-3),
        ("bsource_voltage", "v(th)", 0.25e-3, 4.0_f64.tanh(), 1e-4),
        ("bsource_voltage", "v(th)", 0.75e-3, -(4.0_f64.tanh()), 1e-4),
        ("bsource_voltage", "v(sw)", 1.25e-3, -1.0, 1e-3),
        ("bsource_voltage", "v(f)", 2.5e-3, ripple(2.5e-3), 1e-3),
        ("bsource_current", "v(d)", 1.8e-3, 2.75, 2e-3),
        (
            "bsource_current",
            "v(t)",
            1.5e-3,
            1.0 / std::f64::consts::PI,
            1e-3,
        ),
        ("bsource_current", "v(t)", 2e-3, 0.0, 1e-3),
        ("bsource_current", "v(n)", 3e-3, 0.96668, 2e-3),
        ("bsource_functions", "v(p)", 1e-3, 0.5, 1e-9),
        ("bsource_functions", "v(p)", 2e-3, -0.5, 1e-9),
        ("bsource_functions", "v(p)", 3e-3, 0.5, 1e-9),
        ("bsource_functions", "v(x)", 0.5e-3, 2.0 / e, 1e-3),
        (
            "bsource_functions",
            "v(x)",
            2e-3,
            2.0 * (-4.0_f64).exp(),
            1e-4,
        ),
        ("bsource_functions", "v(l)", 0.0, 3.0_f64.ln(), 1e-9),
        (
            "bsource_functions",
            "v(w)",
            0.0,
            2.0_f64.powf(1.5) + 4.0,
            1e-9,
        ),
        ("bsource_functions", "v(s)", 1e-3, 2.5, 1e-9),
        ("bsource_functions", "v(s)", 2e-3, 6.0, 1e-9),
        ("controlled_rc", "v(a)", 1.105e-3, 1.0 - 1.0 / e, 1e-4),
        ("controlled_rc", "i(vs)", 1.105e-3, 1e-3 / e, 1e-7),
        ("controlled_rc", "v(h)", 1.105e-3, 0.5 / e, 1e-4),
        ("controlled_rc", "v(f)", 1.105e-3, 2.0 / e, 1e-4),
        ("controlled_rc", "v(o)", 1.105e-3, -1.0, 1e-3),
        ("controlled_rc", "v(o)", 2.4e-3, -1.51, 1e-3),
    ];
    let mut failures = Vec::new();
    for (case, vector, t, expected, tol) in checks {
        let waves = reference_of(case);
        let col = waves
            .find(vector)
            .unwrap_or_else(|| panic!("{case}: no vector {vector}"));
        let got = value_at(&waves.data[0], &waves.data[col], t);
        if (got - expected).abs() > tol {
            failures.push(format!(
                "{case}: {vector}({t:e}) = {got:.6e}, hand-derived {expected:.6e}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    let column =
        |w: &Waveforms, v: &str| w.data[w.find(v).unwrap_or_else(|| panic!("{v}"))].clone();
    // The cubic law's bound: v(y) < 0.747 V, the root of 3 y^3 + y = 2.
    let y = column(&reference_of("bsource_voltage"), "v(y)");
    let top = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (0.3..0.747).contains(&top),
        "bsource_voltage: max v(y) = {top}"
    );
    // Stenosis: the drop is Rv i + Kt |i| i at every point, and the flow reverses.
    let w = reference_of("stenosis_pulsatile");
    let (st, b, q) = (column(&w, "v(st)"), column(&w, "v(b)"), column(&w, "i(vs)"));
    for k in 0..w.len() {
        let drop = 0.02 * q[k] + 1e-4 * q[k].abs() * q[k];
        assert!(
            (st[k] - b[k] - drop).abs() <= 1e-3 * (1.0 + drop.abs()),
            "stenosis drop at t = {}: {} vs {drop}",
            w.data[0][k],
            st[k] - b[k]
        );
    }
    assert!(q.iter().any(|&x| x < -50.0), "the flow never reverses");
    // Elastance chambers: P = E(t) (V - V0) at every point, the F and B versions agree.
    let f = reference_of("elastance_chamber_f");
    let bref = reference_of("elastance_chamber_b");
    let (p, act, vol) = (
        column(&f, "v(lvp)"),
        column(&f, "v(act)"),
        column(&f, "v(vol)"),
    );
    for k in 0..f.len() {
        let law = (0.06 + 1.94 * act[k]) * (vol[k] - 10.0);
        assert!(
            (p[k] - law).abs() <= 1e-3 * (1.0 + law.abs()),
            "chamber pressure at t = {}: {} vs {law}",
            f.data[0][k],
            p[k]
        );
    }
    let vol_b = column(&bref, "v(vol)");
    assert_eq!(
        vol.len(),
        vol_b.len(),
        "F and B chambers differ in time points"
    );
    let worst = vol
        .iter()
        .zip(&vol_b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-6,
        "F and B chamber volumes differ by {worst} ml"
    );
    let (lo, hi) = (
        vol.iter().copied().fold(f64::INFINITY, f64::min),
        vol.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    assert!(
        (55.0..70.0).contains(&lo) && hi <= 131.0,
        "chamber volume {lo}..{hi} ml"
    );
}
