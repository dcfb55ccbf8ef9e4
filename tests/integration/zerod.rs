//! svZeroDSolver interop: its own test cases (configurations and reference results, read
//! from `../shared/zerod-cases/` when that directory exists), closed-form answers, the
//! imported decks in ngspice, and the errors for bad configurations.
//!
//! The per-case accuracies are svZeroD's: it steps with a fixed dt = T/(pts − 1) and a
//! second-order generalized-α method, so its results carry an error of order dt² that ours
//! (a converged variable-step run, `imported_decks_are_converged`) does not. Running
//! svZeroDSolver itself at 2, 4, 8 and 16 times finer steps converges on ours in every case
//! listed in [`ACCURACY`] (the table in docs/zerod.md).

use crate::support::have_ngspice;
use hemospice::zerod::{self, compare, config, timing::Accuracy, Table};
use std::path::{Path, PathBuf};
use std::process::Command;

fn cases_dir() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/zerod-cases");
    if dir.join("results").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: {} not found (svZeroDSolver's test cases are not part of the project)",
            dir.display()
        );
        None
    }
}

/// Block types the importer supports, and those it refuses (with a reason).
const SUPPORTED_BLOCKS: &[&str] = &[
    "BloodVessel",
    "BloodVesselCRL",
    "BloodVesselRC",
    "NORMAL_JUNCTION",
    "BloodVesselJunction",
    "FLOW",
    "PRESSURE",
    "RESISTANCE",
    "RCR",
    "CORONARY",
    "CORONARY_VAR_RES",
    "ClosedLoopRCR",
    "ValveTanh",
    "PiecewiseValve",
    "ChamberElastanceInductor",
    "ChamberElastanceInductorExponential",
    "LinearElastanceChamber",
];

/// Cases the importer refuses, and a word its message must contain.
const REFUSED: &[(&str, &str)] = &[
    ("chamber_sphere", "ChamberSphere"),
    (
        "closedLoopHeart_singleVessel",
        "ClosedLoopHeartAndPulmonary",
    ),
    (
        "closedLoopHeart_withCoronaries",
        "ClosedLoopHeartAndPulmonary",
    ),
    (
        "closedLoopHeart_singleVessel_mistmatchPeriod",
        "ClosedLoopHeartAndPulmonary",
    ),
    ("closedLoopHeart_singleVessel_decomposed", "fourier"),
    ("coupledBlock_closedLoopHeart_singleVessel", "external"),
    ("coupledBlock_closedLoopHeart_withCoronaries", "external"),
    // svZeroD itself refuses it (its tests mark it an expected failure).
    (
        "pulsatileFlow_R_RCR_mismatchPeriod",
        "inconsistent cardiac cycle period",
    ),
    ("steadyFlow_calibration", "svZeroDCalibrator"),
];

/// The agreement each case must reach with svZeroD's reference: the largest relative error
/// (see `hemospice::zerod::compare`) of its pressure, flow and other series (volumes, valve
/// states), after leaving out its first `skip` output points, and why it is not 1e-4.
/// Every case not listed must reach 1e-4 on all points.
struct Expect {
    case: &'static str,
    pressure: f64,
    flow: f64,
    other: f64,
    skip: usize,
    why: &'static str,
}

const ACCURACY: &[Expect] = &[
    Expect {
        case: "pulsatileFlow_CRL",
        pressure: 5e-4,
        flow: 4e-3,
        other: 1e-4,
        skip: 0,
        why: "300 points a cycle: svZeroD is 2.3e-4 (pressure) and 3.1e-4 (outflow) off, \
              8x less at 16x finer steps; the inflow C·dP/dt of a PWL pressure is a \
              staircase whose steps svZeroD's midpoint evaluation averages (2e-3)",
    },
    Expect {
        case: "pulsatileFlow_R_RCR_derivative",
        pressure: 4e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 0,
        why: "derivatives of pressure (svZeroD's backward differences) amplify its 3e-5 \
              step error to 1.6e-4",
    },
    Expect {
        case: "pulsatileFlow_R_RCR_derivative_variable",
        pressure: 7e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 0,
        why: "as pulsatileFlow_R_RCR_derivative; the RCR's own capacitor pressure \
              derivative is 3.4e-4 off",
    },
    Expect {
        case: "pulsatileFlow_R_RCR_mean_derivative",
        pressure: 3e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 0,
        why: "the mean of svZeroD's pressure derivative, 1.3e-4 off (its step error)",
    },
    Expect {
        case: "pulsatileFlow_R_RCR_mean_derivative_variable",
        pressure: 3e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 0,
        why: "as pulsatileFlow_R_RCR_mean_derivative",
    },
    Expect {
        case: "pulsatileFlow_R_coronary_cycle_error",
        pressure: 1e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 20,
        why: "starts from an inconsistent zero state: svZeroD meets the flow condition at \
              the α_f point of each step, so its inflow oscillates about the prescribed \
              one, halving each step (3.38, 1.81, 2.71 for 2.28, 2.36, 2.44); from its \
              20th point (0.1 s) on it agrees to 2.3e-5",
    },
    Expect {
        case: "pulsatileFlow_bifurcationR_RCR_cycle_error",
        pressure: 8e-2,
        flow: 0.45,
        other: 1e-4,
        skip: 0,
        why: "5 points a cycle (dt = T/4): svZeroD's inflow, met at the α_f point of each \
              step, is 25% off the prescribed one; at 16x finer steps svZeroD is within \
              1e-3 of ours",
    },
    Expect {
        case: "pulsatileFlow_CStenosis_steadyPressure",
        pressure: 1e-3,
        flow: 5e-2,
        other: 1e-4,
        skip: 0,
        why: "its capacitor sits on the fixed outlet pressure; svZeroD's outflow \
              oscillates by 2.4e-2 about the inflow it must equal (1.3e-4 at 16x finer \
              steps); inlet pressure 4.4e-4 (step error)",
    },
    Expect {
        case: "pulsatileFlow_CStenosis_steadyPressure_definedPeriod",
        pressure: 1e-3,
        flow: 5e-2,
        other: 1e-4,
        skip: 0,
        why: "as pulsatileFlow_CStenosis_steadyPressure",
    },
    Expect {
        case: "pulsatileFlow_R_coronary_varres",
        pressure: 2e-4,
        flow: 1e-4,
        other: 1e-4,
        skip: 0,
        why: "a time-varying resistance: svZeroD's step error 7.7e-5",
    },
    Expect {
        case: "valve_tanh",
        pressure: 6e-3,
        flow: 6e-2,
        other: 1.0,
        skip: 0,
        why: "101 points a cycle for a valve that switches within 0.02 s: svZeroD's flows \
              are 3e-2 off at the switching instants, its valve state (a tanh of steepness \
              100) up to 0.5; 16x finer steps bring them to 7e-5 and 1.8e-2",
    },
    Expect {
        case: "chamber_elastance_inductor",
        pressure: 8e-3,
        flow: 0.15,
        other: 1.05,
        skip: 0,
        why: "101 points a cycle with two switching valves, and svZeroD's steady_initial \
              phase (31 steps of T/10 through the active chamber) starts it elsewhere: \
              with steady_initial off, svZeroD at 16x finer steps is within 6e-8 of ours",
    },
    Expect {
        case: "piecewise_Chamber_and_Valve",
        pressure: 4e-3,
        flow: 4e-2,
        other: 3e-4,
        skip: 0,
        why: "on/off valves: flows jump at each switching, which svZeroD places to within \
              its step; at 16x finer steps it is within 1.5e-6 (pressure), 2.3e-4 (flow)",
    },
    Expect {
        case: "closed_loop_two_hill",
        pressure: 3e-3,
        flow: 0.16,
        other: 3e-4,
        skip: 0,
        why: "on/off valves, as piecewise_Chamber_and_Valve, over 3 cycles only; at 16x \
              finer steps svZeroD is within 2.8e-5 (pressure), 1e-4 (flow)",
    },
];

fn expectation(case: &str) -> Expect {
    ACCURACY.iter().find(|e| e.case == case).map_or(
        Expect {
            case: "",
            pressure: 1e-4,
            flow: 1e-4,
            other: 1e-4,
            skip: 0,
            why: "",
        },
        |e| Expect { ..*e },
    )
}

/// Worst relative errors (pressure, flow, other) of `ours` against `reference`, after
/// dropping the first `skip` rows of every name.
fn errors(reference: &Table, ours: &Table, skip: usize) -> (f64, f64, f64, Vec<String>) {
    let cut = |t: &Table| {
        let mut seen: Vec<(String, usize)> = Vec::new();
        let rows = t
            .rows
            .iter()
            .filter(|r| {
                let n = match seen.iter_mut().find(|s| s.0 == r.name) {
                    Some(s) => {
                        s.1 += 1;
                        s.1
                    }
                    None => {
                        seen.push((r.name.clone(), 1));
                        1
                    }
                };
                n > skip
            })
            .cloned()
            .collect();
        Table {
            columns: t.columns.clone(),
            rows,
        }
    };
    let c = compare::compare(&cut(reference), &cut(ours), 0.0);
    let other = c
        .series
        .iter()
        .filter(|s| {
            let key = if s.column == "y" || s.column == "ydot" {
                s.name.split(':').next().unwrap_or("").to_string()
            } else {
                s.column.clone()
            };
            !key.contains("pressure") && !key.contains("flow")
        })
        .map(|s| s.relative)
        .fold(0.0, f64::max);
    (
        c.worst("pressure").unwrap_or(0.0),
        c.worst("flow").unwrap_or(0.0),
        other,
        c.problems,
    )
}

fn reference(dir: &Path, case: &str) -> Table {
    let path = dir.join(format!("results/result_{case}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    Table::from_json(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

fn case_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("cases directory")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    names
}

#[test]
fn svzerod_cases_agree_with_their_references() {
    let Some(dir) = cases_dir() else { return };
    println!("supported blocks: {}", SUPPORTED_BLOCKS.join(", "));
    println!(
        "unsupported blocks: {}",
        config::UNSUPPORTED
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut failures = Vec::new();
    println!(
        "{:<52} {:>10} {:>10} {:>10}  status",
        "case", "pressure", "flow", "other"
    );
    for case in case_names(&dir) {
        let path = dir.join(format!("{case}.json"));
        let read = zerod::read_config(&path);
        if let Some((_, word)) = REFUSED.iter().find(|(c, _)| *c == case) {
            match read {
                Err(e) if e.exit_code() == 2 && e.to_string().contains(word) => {
                    println!("{case:<52} refused: {e}");
                }
                Err(e) => failures.push(format!("{case}: refused without naming {word}: {e}")),
                Ok(_) => failures.push(format!("{case}: accepted, expected a refusal")),
            }
            continue;
        }
        let config = match read {
            Ok(c) => c,
            Err(e) => {
                failures.push(format!("{case}: {e}"));
                continue;
            }
        };
        let outcome = match zerod::run(&config, &case) {
            Ok(o) => o,
            Err(e) => {
                failures.push(format!("{case}: {e}"));
                continue;
            }
        };
        assert!(outcome.failure.is_none(), "{case}: {:?}", outcome.failure);
        let want = expectation(&case);
        let (p, q, o, problems) = errors(&reference(&dir, &case), &outcome.table, want.skip);
        let ok = problems.is_empty() && p <= want.pressure && q <= want.flow && o <= want.other;
        println!(
            "{case:<52} {p:>10.2e} {q:>10.2e} {o:>10.2e}  {}",
            if ok { "ok" } else { "FAILS" }
        );
        if !want.why.is_empty() {
            println!(
                "    allowed {:.1e} / {:.1e} / {:.1e}: {}",
                want.pressure, want.flow, want.other, want.why
            );
        }
        if !ok {
            failures.push(format!(
                "{case}: pressure {p:.2e} (allowed {:.0e}), flow {q:.2e} ({:.0e}), other \
                 {o:.2e} ({:.0e}) {problems:?}",
                want.pressure, want.flow, want.other
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Our answer does not move when the deck is made ten times tighter (reltol/10, steps/10):
/// whatever differs from svZeroD is svZeroD's, not ours. Each case's own change must stay
/// below a tenth of what it is allowed against svZeroD.
#[test]
fn imported_decks_are_converged() {
    let Some(dir) = cases_dir() else { return };
    for case in case_names(&dir) {
        if REFUSED.iter().any(|(c, _)| *c == case) {
            continue;
        }
        let config = zerod::read_config(&dir.join(format!("{case}.json"))).expect("config");
        let normal = Accuracy::for_config(&config);
        let tight = Accuracy {
            reltol: normal.reltol / 10.0,
            steps_per_cycle: normal.steps_per_cycle * 10.0,
        };
        let (a, b) = match (
            zerod::run_with(&config, &case, normal),
            zerod::run_with(&config, &case, tight),
        ) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => panic!("{case}: {e}"),
        };
        let want = expectation(&case);
        let (p, q, o, problems) = errors(&b.table, &a.table, want.skip);
        println!("{case:<52} change {p:.2e} {q:.2e} {o:.2e}");
        assert!(problems.is_empty(), "{case}: {problems:?}");
        assert!(
            p <= want.pressure / 10.0 && q <= want.flow / 10.0 && o <= want.other / 10.0,
            "{case}: tightening the deck changes pressure {p:.2e}, flow {q:.2e}, other {o:.2e}"
        );
    }
}

/// The result tables of `config` from hemospice, and from ngspice on the imported deck when
/// it is installed.
fn hemospice_and_ngspice(config: &config::Config, case: &str) -> Vec<(&'static str, Table)> {
    let ours = zerod::run(config, "inline").expect("runs");
    let mut tables = vec![("hemospice", ours.table)];
    if have_ngspice() {
        let work = tempfile::tempdir().expect("temp dir");
        let deck = zerod::import(config, "inline").deck;
        tables.push(("ngspice", ngspice_table(config, case, &deck, work.path())));
    }
    tables
}

fn ngspice_table(config: &config::Config, case: &str, deck: &str, dir: &Path) -> Table {
    let cir = dir.join(format!("{case}.cir"));
    let raw = dir.join(format!("{case}.raw"));
    std::fs::write(&cir, deck).expect("write deck");
    let out = Command::new("ngspice")
        .args(["-n", "-b", "-r"])
        .arg(&raw)
        .arg(&cir)
        .output()
        .expect("ngspice runs");
    let log =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    let failed = log.lines().any(|l| {
        let l = l.trim_start().to_ascii_lowercase();
        l.starts_with("error") || l.contains("timestep too small") || l.contains("singular matrix")
    });
    assert!(!failed, "{case}: ngspice: {log}");
    let waves = hemospice::output::read_results(&raw)
        .ok()
        .and_then(|p| hemospice::output::select_plot(p, None, &raw).ok())
        .unwrap_or_else(|| panic!("{case}: ngspice's rawfile"));
    zerod::from_waveforms(config, case, waves)
        .unwrap_or_else(|e| panic!("{case}: {e}"))
        .table
}

/// Every imported deck runs in ngspice 39.3 unchanged, and hemospice and ngspice agree on
/// it at the golden suite's rule (each series' largest difference within 1e-3 of its swing,
/// its RMS within 1e-4).
#[test]
fn imported_decks_run_in_ngspice() {
    let Some(dir) = cases_dir() else { return };
    if !have_ngspice() {
        return;
    }
    let work = tempfile::tempdir().expect("temp dir");
    for case in case_names(&dir) {
        if REFUSED.iter().any(|(c, _)| *c == case) {
            continue;
        }
        let config = zerod::read_config(&dir.join(format!("{case}.json"))).expect("config");
        let ours = zerod::run(&config, &case).unwrap_or_else(|e| panic!("{case}: {e}"));
        let theirs = ngspice_table(&config, &case, &ours.imported.deck, work.path());
        let (worst_max, worst_rms) = golden_rule(&theirs, &ours.table);
        println!("{case:<52} vs ngspice: max {worst_max:.2e} rms {worst_rms:.2e}");
        assert!(
            worst_max <= 1e-3 && worst_rms <= 1e-4,
            "{case}: hemospice and ngspice differ by {worst_max:.2e} of a swing \
             (RMS {worst_rms:.2e})"
        );
    }
}

/// Per series: max |a − b| and RMS(a − b) over the series' peak-to-peak (its max |value|
/// when flat, 1 when zero); the worst of each.
fn golden_rule(reference: &Table, other: &Table) -> (f64, f64) {
    let mut worst = (0.0f64, 0.0f64);
    let mut names: Vec<&str> = reference.rows.iter().map(|r| r.name.as_str()).collect();
    names.dedup();
    for name in names {
        let a: Vec<_> = reference.rows.iter().filter(|r| r.name == name).collect();
        let b: Vec<_> = other.rows.iter().filter(|r| r.name == name).collect();
        assert_eq!(a.len(), b.len(), "{name}: row counts");
        for (c, column) in reference.columns.iter().enumerate() {
            let oc = other
                .columns
                .iter()
                .position(|x| x == column)
                .expect("same columns");
            let values: Vec<f64> = a.iter().map(|r| r.values[c]).collect();
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut scale = hi - lo;
            if scale <= 1e-12 * hi.abs().max(lo.abs()) {
                scale = hi.abs().max(lo.abs());
            }
            if scale == 0.0 {
                scale = 1.0;
            }
            let errs: Vec<f64> = a
                .iter()
                .zip(&b)
                .map(|(x, y)| y.values[oc] - x.values[c])
                .collect();
            let max = errs.iter().map(|e| e.abs()).fold(0.0, f64::max) / scale;
            let rms =
                (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt() / scale;
            worst = (worst.0.max(max), worst.1.max(rms));
        }
    }
    worst
}

// ---- closed forms, computed here from the parameters -------------------------------------

/// A flow `q` into vessel `v` (R, C, L, stenosis S) and on into RESISTANCE `rd` to `pd`.
fn single_vessel(q: f64, vessel: &str, rd: f64, pd: f64, sim: &str) -> String {
    format!(
        r#"{{"simulation_parameters": {sim},
  "boundary_conditions": [
    {{"bc_name": "IN", "bc_type": "FLOW", "bc_values": {{"Q": [{q}, {q}], "t": [0.0, 1.0]}}}},
    {{"bc_name": "OUT", "bc_type": "RESISTANCE", "bc_values": {{"R": {rd}, "Pd": {pd}}}}}],
  "vessels": [{{"vessel_id": 0, "vessel_name": "v", "zero_d_element_type": "BloodVessel",
    "zero_d_element_values": {vessel},
    "boundary_conditions": {{"inlet": "IN", "outlet": "OUT"}}}}]}}"#
    )
}

const STEADY: &str =
    r#"{"number_of_cardiac_cycles": 3, "number_of_time_pts_per_cardiac_cycle": 11}"#;

fn run_text(text: &str) -> Result<zerod::Outcome, hemospice::error::Error> {
    let config = config::parse(text).map_err(|e| hemospice::error::Error::Usage(e.to_string()))?;
    zerod::run(&config, "inline")
}

/// (flow_in, flow_out, pressure_in, pressure_out) of vessel-based rows named `name`.
fn rows<'a>(t: &'a Table, name: &'a str) -> impl Iterator<Item = (Option<f64>, &'a [f64])> + 'a {
    t.rows
        .iter()
        .filter(move |r| r.name == name)
        .map(|r| (r.time, r.values.as_slice()))
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= 1e-6 * want.abs().max(1.0),
        "{what}: {got} vs the closed form {want}"
    );
}

#[test]
fn steady_flow_through_r_rc_rl_rlc_matches_ohms_law() {
    let (q, r, rd, pd) = (5.0, 100.0, 250.0, 100.0);
    for vessel in [
        format!(r#"{{"R_poiseuille": {r}}}"#),
        format!(r#"{{"R_poiseuille": {r}, "C": 1e-4}}"#),
        format!(r#"{{"R_poiseuille": {r}, "L": 2.0}}"#),
        format!(r#"{{"R_poiseuille": {r}, "C": 1e-4, "L": 2.0}}"#),
    ] {
        let out = run_text(&single_vessel(q, &vessel, rd, pd, STEADY)).expect("runs");
        let p_out = pd + q * rd;
        let p_in = p_out + q * r;
        for (t, v) in rows(&out.table, "v") {
            let what = format!("{vessel} at {t:?}");
            assert_close(v[0], q, &what);
            assert_close(v[1], q, &what);
            assert_close(v[2], p_in, &what);
            assert_close(v[3], p_out, &what);
        }
    }
}

/// From rest (steady_initial off), a constant flow Q charges the vessel's C through the
/// distal resistance: P_out(t) = (Pd + Q·Rd)(1 − e^(−t/(Rd·C))) + Pd·e^(−t/(Rd·C)) with the
/// node starting at 0, i.e. P_out = Pd + Q·Rd − (Pd + Q·Rd)·e^(−t/τ); P_in = P_out + Q·R.
#[test]
fn a_vessel_capacitance_charges_with_its_time_constant() {
    let (q, r, c, rd, pd) = (5.0, 100.0, 1e-4, 1000.0, 0.0);
    let sim = r#"{"number_of_cardiac_cycles": 1, "number_of_time_pts_per_cardiac_cycle": 101,
        "output_all_cycles": true, "steady_initial": false}"#;
    let vessel = format!(r#"{{"R_poiseuille": {r}, "C": {c}}}"#);
    let out = run_text(&single_vessel(q, &vessel, rd, pd, sim)).expect("runs");
    let tau = rd * c;
    let mut checked = 0;
    for (t, v) in rows(&out.table, "v") {
        let t = t.expect("time");
        if t == 0.0 {
            // svZeroD reports the initial state (all zero) at t = 0.
            assert_eq!(v[3], 0.0);
            continue;
        }
        let p_out = (pd + q * rd) * (1.0 - (-t / tau).exp());
        assert!(
            (v[3] - p_out).abs() <= 1e-5 * (q * rd),
            "t = {t}: {} vs {p_out}",
            v[3]
        );
        assert!((v[2] - (p_out + q * r)).abs() <= 1e-5 * (q * rd), "t = {t}");
        assert_close(v[0], q, "flow_in");
        checked += 1;
    }
    assert_eq!(checked, 100);
}

/// A bifurcation: Q through R0 to a junction, then R1 + Rd1 and R2 + Rd2 in parallel to Pd.
#[test]
fn a_bifurcation_splits_the_flow_by_conductance() {
    let (q, r0, r1, r2, rd1, rd2, pd) = (7.0, 50.0, 100.0, 300.0, 400.0, 200.0, 10.0);
    let text = format!(
        r#"{{"simulation_parameters": {STEADY},
  "boundary_conditions": [
    {{"bc_name": "IN", "bc_type": "FLOW", "bc_values": {{"Q": {q}}}}},
    {{"bc_name": "O1", "bc_type": "RESISTANCE", "bc_values": {{"R": {rd1}, "Pd": {pd}}}}},
    {{"bc_name": "O2", "bc_type": "RESISTANCE", "bc_values": {{"R": {rd2}, "Pd": {pd}}}}}],
  "junctions": [{{"junction_name": "J0", "junction_type": "NORMAL_JUNCTION",
     "inlet_vessels": [0], "outlet_vessels": [1, 2]}}],
  "vessels": [
    {{"vessel_id": 0, "vessel_name": "a", "zero_d_element_type": "BloodVessel",
      "zero_d_element_values": {{"R_poiseuille": {r0}}}, "boundary_conditions": {{"inlet": "IN"}}}},
    {{"vessel_id": 1, "vessel_name": "b", "zero_d_element_type": "BloodVessel",
      "zero_d_element_values": {{"R_poiseuille": {r1}}}, "boundary_conditions": {{"outlet": "O1"}}}},
    {{"vessel_id": 2, "vessel_name": "c", "zero_d_element_type": "BloodVessel",
      "zero_d_element_values": {{"R_poiseuille": {r2}}}, "boundary_conditions": {{"outlet": "O2"}}}}]}}"#
    );
    let out = run_text(&text).expect("runs");
    let (g1, g2) = (1.0 / (r1 + rd1), 1.0 / (r2 + rd2));
    let q1 = q * g1 / (g1 + g2);
    let p_j = pd + q1 * (r1 + rd1);
    for (_, v) in rows(&out.table, "a") {
        assert_close(v[2], p_j + q * r0, "inlet pressure");
        assert_close(v[3], p_j, "junction pressure");
    }
    for (_, v) in rows(&out.table, "b") {
        assert_close(v[0], q1, "branch b flow");
        assert_close(v[3], pd + q1 * rd1, "branch b outlet");
    }
    for (_, v) in rows(&out.table, "c") {
        assert_close(v[0], q - q1, "branch c flow");
    }
}

/// Steady stenosis: ΔP = R·Q + S·|Q|·Q, for forward and reverse flow, in hemospice and (when
/// installed) in ngspice on the same deck.
#[test]
fn steady_stenosis_loses_s_q_abs_q() {
    let (r, s, rd, pd) = (100.0, 40.0, 100.0, 1000.0);
    for q in [5.0, -3.0] {
        let vessel = format!(r#"{{"R_poiseuille": {r}, "stenosis_coefficient": {s}}}"#);
        let text = single_vessel(q, &vessel, rd, pd, STEADY);
        let config = config::parse(&text).expect("config");
        let p_out = pd + q * rd;
        let p_in = p_out + r * q + s * q.abs() * q;
        for (who, table) in hemospice_and_ngspice(&config, "stenosis") {
            for (_, v) in rows(&table, "v") {
                assert_close(v[2], p_in, &format!("{who}: inlet pressure at Q = {q}"));
                assert_close(v[3], p_out, &format!("{who}: outlet pressure at Q = {q}"));
            }
        }
    }
}

// ---- bad input ------------------------------------------------------------------------

const BIN: &str = env!("CARGO_BIN_EXE_hemospice");

/// The bifurcation of svZeroD's `steadyFlow_bifurcationR_R1`, written here.
fn bifurcation() -> serde_json::Value {
    let vessel = |id: u32, name: &str, bc: serde_json::Value| {
        serde_json::json!({"vessel_id": id, "vessel_name": name, "vessel_length": 10.0,
            "zero_d_element_type": "BloodVessel",
            "zero_d_element_values": {"R_poiseuille": 100.0}, "boundary_conditions": bc})
    };
    serde_json::json!({
        "simulation_parameters": {"number_of_cardiac_cycles": 2,
            "number_of_time_pts_per_cardiac_cycle": 5},
        "boundary_conditions": [
            {"bc_name": "INFLOW", "bc_type": "FLOW", "bc_values": {"Q": [5.0, 5.0], "t": [0.0, 1.0]}},
            {"bc_name": "OUT1", "bc_type": "RESISTANCE", "bc_values": {"R": 100.0, "Pd": 100.0}},
            {"bc_name": "OUT2", "bc_type": "RESISTANCE", "bc_values": {"R": 100.0, "Pd": 100.0}}],
        "junctions": [{"junction_name": "J0", "junction_type": "NORMAL_JUNCTION",
            "inlet_vessels": [0], "outlet_vessels": [1, 2]}],
        "vessels": [
            vessel(0, "branch0_seg0", serde_json::json!({"inlet": "INFLOW"})),
            vessel(1, "branch1_seg0", serde_json::json!({"outlet": "OUT1"})),
            vessel(2, "branch2_seg0", serde_json::json!({"outlet": "OUT2"}))]
    })
}

/// `hemospice zerod import FILE` (exit code, stderr).
fn import_file(text: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("model.json");
    std::fs::write(&path, text).expect("write");
    let out = Command::new(BIN)
        .args(["zerod", "import"])
        .arg(&path)
        .output()
        .expect("run hemospice");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_configurations_exit_2_naming_the_json_path() {
    let good = bifurcation();
    assert_eq!(import_file(&good.to_string()).0, Some(0));
    let mut faults: Vec<(&str, String, &[&str])> = Vec::new();
    let text = good.to_string();
    faults.push((
        "malformed",
        text[..text.len() / 2].to_string(),
        &["line", "column"],
    ));
    let mut v = good.clone();
    v["vessels"][1]["zero_d_element_values"]
        .as_object_mut()
        .expect("object")
        .remove("R_poiseuille");
    faults.push((
        "missing key",
        v.to_string(),
        &["vessels[1].zero_d_element_values.R_poiseuille: missing"],
    ));
    let mut v = good.clone();
    v["vessels"][2]["zero_d_element_values"]["R_poiseuille"] = "100".into();
    faults.push((
        "wrong type",
        v.to_string(),
        &["vessels[2].zero_d_element_values.R_poiseuille: expected a number, found a string"],
    ));
    let mut v = good.clone();
    v["vessels"][2]["boundary_conditions"] = serde_json::json!({});
    v["boundary_conditions"]
        .as_array_mut()
        .expect("array")
        .pop();
    faults.push((
        "one-sided vessel",
        v.to_string(),
        &["vessels[2] (branch2_seg0)", "no outlet connection"],
    ));
    let mut v = good.clone();
    v["junctions"][0]["outlet_vessels"][1] = 7.into();
    faults.push((
        "unknown vessel",
        v.to_string(),
        &["junctions[0].outlet_vessels[1]", "vessel_id 7"],
    ));
    let mut v = good.clone();
    v["boundary_conditions"]
        .as_array_mut()
        .expect("array")
        .push(serde_json::json!(
        {"bc_name": "OUT3", "bc_type": "RESISTANCE", "bc_values": {"R": 1.0, "Pd": 0.0}}));
    faults.push((
        "unused boundary condition",
        v.to_string(),
        &["boundary_conditions[3] (OUT3)", "never used"],
    ));
    let mut v = good.clone();
    v["boundary_conditions"][0]["bc_type"] = "WOMERSLEY".into();
    faults.push((
        "unknown block type",
        v.to_string(),
        &["boundary_conditions[0].bc_type", "WOMERSLEY"],
    ));
    let mut v = good.clone();
    v["vessels"][0]["zero_d_element_type"] = "ChamberSphere".into();
    faults.push((
        "unsupported block",
        v.to_string(),
        &["vessels[0]", "ChamberSphere", "not supported"],
    ));
    for (what, text, words) in faults {
        let (code, err) = import_file(&text);
        assert_eq!(code, Some(2), "{what}: {err}");
        assert!(err.contains("model.json"), "{what}: names the file: {err}");
        for w in words {
            assert!(err.contains(w), "{what}: expected `{w}` in: {err}");
        }
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

/// The malformed variants in `../shared/zerod-cases/errors/` (one fault each, listed with the
/// words their message should contain in `expect.json`).
#[test]
fn shared_error_cases_exit_2() {
    let Some(dir) = cases_dir() else { return };
    let errors = dir.join("errors");
    let expect: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(errors.join("expect.json")).expect("expect.json"),
    )
    .expect("expect.json parses");
    for (file, spec) in expect.as_object().expect("object") {
        if file.starts_with('_') {
            continue;
        }
        let text = std::fs::read_to_string(errors.join(file)).expect("case file");
        let (code, err) = import_file(&text);
        assert_eq!(code, Some(2), "{file}: {err}");
        let names: Vec<&str> = spec["names"]
            .as_array()
            .expect("names")
            .iter()
            .filter_map(|n| n.as_str())
            .collect();
        assert!(
            names.iter().any(|n| err.contains(n)),
            "{file}: none of {names:?} in: {err}"
        );
    }
}

// ---- the command line -------------------------------------------------------------------

#[test]
fn run_writes_svzerod_layout_and_compare_reports_per_variable() {
    let dir = tempfile::tempdir().expect("temp dir");
    let config = dir.path().join("bif.json");
    std::fs::write(&config, bifurcation().to_string()).expect("write");
    let out_dir = dir.path().join("out");
    let status = Command::new(BIN)
        .args(["zerod", "run"])
        .arg(&config)
        .arg("-o")
        .arg(&out_dir)
        .status()
        .expect("run");
    assert_eq!(status.code(), Some(0));
    for f in ["model.cir", "result.csv", "result.json", "result.png"] {
        assert!(out_dir.join(f).is_file(), "{f} written");
    }
    let csv = std::fs::read_to_string(out_dir.join("result.csv")).expect("csv");
    assert!(csv.starts_with("name,time,flow_in,flow_out,pressure_in,pressure_out\n"));
    // Three vessels, svZeroD's last cycle of 5 points each.
    assert_eq!(csv.lines().count(), 1 + 3 * 5);
    let ours = out_dir.join("result.json");
    let compare = |reference: &Path| {
        Command::new(BIN)
            .args(["zerod", "compare"])
            .arg(reference)
            .arg(&ours)
            .output()
            .expect("compare")
    };
    let same = compare(&ours);
    assert_eq!(same.status.code(), Some(0));
    let report = String::from_utf8_lossy(&same.stdout);
    assert!(report.contains("branch1_seg0.pressure_in"), "{report}");
    // A reference 1 % off in one vessel's inlet pressure: exit 1, naming it.
    let mut table =
        Table::from_json(&std::fs::read_to_string(&ours).expect("json")).expect("table");
    let col = table
        .columns
        .iter()
        .position(|c| c == "pressure_in")
        .expect("column");
    for r in table.rows.iter_mut().filter(|r| r.name == "branch2_seg0") {
        r.values[col] *= 1.01;
    }
    let off = dir.path().join("off.json");
    std::fs::write(&off, table.to_json()).expect("write");
    let differs = compare(&off);
    assert_eq!(differs.status.code(), Some(1));
    let report = String::from_utf8_lossy(&differs.stdout);
    assert!(
        report
            .lines()
            .any(|l| l.starts_with("branch2_seg0.pressure_in") && l.contains("DIFFERS")),
        "{report}"
    );
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"name\": 3}").expect("write");
    assert_eq!(compare(&bad).status.code(), Some(2));
}

/// Steady flow Q through vessel `a` (R0), a junction, a ClosedLoopRCR (Rp, C, Rd), a
/// junction, a BloodVesselRC (Rpd, Cp) and a RESISTANCE (Rout, Pd): every drop is Q times
/// its resistance, and the RC vessel passes its inflow on unchanged.
#[test]
fn steady_flow_through_closed_loop_rcr_and_rc_vessel() {
    let (q, r0, rp, rd, rpd, rout, pd) = (3.0, 20.0, 40.0, 60.0, 80.0, 100.0, 5.0);
    let text = format!(
        r#"{{"simulation_parameters": {STEADY},
  "boundary_conditions": [
    {{"bc_name": "IN", "bc_type": "FLOW", "bc_values": {{"Q": {q}}}}},
    {{"bc_name": "LOOP", "bc_type": "ClosedLoopRCR",
      "bc_values": {{"Rp": {rp}, "C": 1e-3, "Rd": {rd}, "closed_loop_outlet": false}}}},
    {{"bc_name": "OUT", "bc_type": "RESISTANCE", "bc_values": {{"R": {rout}, "Pd": {pd}}}}}],
  "junctions": [
    {{"junction_name": "J1", "junction_type": "NORMAL_JUNCTION",
      "inlet_blocks": ["a"], "outlet_blocks": ["LOOP"]}},
    {{"junction_name": "J2", "junction_type": "NORMAL_JUNCTION",
      "inlet_blocks": ["LOOP"], "outlet_blocks": ["b"]}}],
  "vessels": [
    {{"vessel_id": 0, "vessel_name": "a", "zero_d_element_type": "BloodVessel",
      "zero_d_element_values": {{"R_poiseuille": {r0}}}, "boundary_conditions": {{"inlet": "IN"}}}},
    {{"vessel_id": 1, "vessel_name": "b", "zero_d_element_type": "BloodVesselRC",
      "zero_d_element_values": {{"Rpd": {rpd}, "Cp": 1e-3}},
      "boundary_conditions": {{"outlet": "OUT"}}}}]}}"#
    );
    let config = config::parse(&text).expect("config");
    let p_b_out = pd + q * rout;
    let p_j2 = p_b_out + q * rpd;
    let p_j1 = p_j2 + q * (rp + rd);
    let p_in = p_j1 + q * r0;
    for (who, table) in hemospice_and_ngspice(&config, "loop") {
        for (_, v) in rows(&table, "a") {
            assert_close(v[2], p_in, &format!("{who}: a inlet"));
            assert_close(v[3], p_j1, &format!("{who}: J1"));
        }
        for (_, v) in rows(&table, "b") {
            assert_close(v[0], q, &format!("{who}: b inflow"));
            assert_close(v[1], q, &format!("{who}: b outflow"));
            assert_close(v[2], p_j2, &format!("{who}: J2"));
            assert_close(v[3], p_b_out, &format!("{who}: b outlet"));
        }
    }
}
