//! The periodic steady state (`analysis::periodic`, `hemospice run --periodic`).
//!
//! - The arterial deck (default, ideal valves, an 80 % stenosis in each of the five default
//!   sweep vessels) solved at 0.8 s to 1e-3 mmHg: every node's systolic and diastolic
//!   pressure within 1e-3 mmHg of the last of 60 plain cycles, computed here; and the
//!   solve's time steps against those of the plain cycles that first reach that accuracy.
//! - An RC circuit whose time constant is 50 and 500 periods converges in the same few
//!   periods, to the analytic periodic state.
//! - ngspice's 60-cycle run of the arterial deck (the golden case `arterial_60`) agrees with
//!   the periodic cycles within the golden tolerance rule.
//! - Bad use exits 2 with a clear error.

use crate::cli::run_in;
use crate::golden::{judge, manifest, root};
use hemospice::analysis::periodic::{sources, PeriodicOutcome, PeriodicSpec};
use hemospice::analysis::{periodic_with, transient, EngineOptions};
use hemospice::arterial::{build_deck, ArterialOptions, Stenosis, ValveKind};
use hemospice::circuit::elaborate::elaborate;
use hemospice::circuit::Circuit;
use hemospice::metrics::cycle_metrics;
use hemospice::output::{OutputSink, VarKind, Variable, Waveforms};
use std::process::Command;
use std::sync::atomic::AtomicBool;

const BIN: &str = env!("CARGO_BIN_EXE_hemospice");
const PERIOD: f64 = 0.8;
const TOLERANCE_MMHG: f64 = 1e-3;
const REFERENCE_CYCLES: usize = 60;

/// The most time steps a solve of the arterial deck takes, in steady periods' worth (the
/// accepted steps of the 60th plain cycle): measured 13.5–16.3 over the decks below. The
/// deck's period map has 15 Floquet multipliers above 0.5 and 70 above 0.1 (docs/engine.md,
/// "The periodic steady state"), which holds a method that spends one period per Krylov
/// vector to about 0.55 per period.
const MAX_PERIODS_WORTH: f64 = 17.0;

/// Per cycle `[k·T, (k+1)·T]` of a plain run: every voltage's maximum and minimum over the
/// points in it (the boundaries are landed on, so they are points of both cycles), and the
/// accepted points in `(k·T, (k+1)·T]`.
struct CycleExtremes {
    period: f64,
    voltages: Vec<usize>,
    /// The voltages' names.
    names: Vec<String>,
    /// Per cycle: (max, min) per voltage.
    cycles: Vec<Vec<(f64, f64)>>,
    points: Vec<usize>,
}

impl CycleExtremes {
    fn new(period: f64) -> Self {
        CycleExtremes {
            period,
            voltages: Vec::new(),
            names: Vec::new(),
            cycles: Vec::new(),
            points: Vec::new(),
        }
    }

    fn include(&mut self, k: usize, row: &[f64]) {
        while self.cycles.len() <= k {
            let fresh = vec![(f64::NEG_INFINITY, f64::INFINITY); self.voltages.len()];
            self.cycles.push(fresh);
            self.points.push(0);
        }
        for (extreme, &i) in self.cycles[k].iter_mut().zip(&self.voltages) {
            extreme.0 = extreme.0.max(row[i]);
            extreme.1 = extreme.1.min(row[i]);
        }
    }
}

impl OutputSink for CycleExtremes {
    fn begin(&mut self, _: &str, _: &str, vars: &[Variable]) -> std::io::Result<()> {
        self.voltages = (vars.iter().enumerate())
            .filter(|(_, v)| v.kind == VarKind::Voltage)
            .map(|(i, _)| i)
            .collect();
        self.names = (self.voltages.iter())
            .map(|&i| vars[i].name.clone())
            .collect();
        Ok(())
    }

    fn push(&mut self, row: &[f64]) -> std::io::Result<()> {
        let phase = row[0] / self.period;
        let k = phase.floor() as usize;
        let on_boundary = (phase - phase.round()).abs() < 1e-9;
        match on_boundary {
            true => {
                let k = phase.round() as usize;
                if k > 0 {
                    self.include(k - 1, row);
                    self.points[k - 1] += 1;
                }
                self.include(k, row);
            }
            false => {
                self.include(k, row);
                self.points[k] += 1;
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn arterial(options: ArterialOptions) -> Circuit {
    let deck = build_deck(&options).unwrap_or_else(|e| panic!("build_deck: {e}"));
    elaborate(&deck)
        .unwrap_or_else(|e| panic!("elaborate: {e}"))
        .0
}

fn solve(circuit: &Circuit, spec: &PeriodicSpec) -> (PeriodicOutcome, Waveforms) {
    let drive = sources::drive(circuit, spec.period).unwrap_or_else(|e| panic!("{e}"));
    let mut waves = Waveforms::default();
    let stop = AtomicBool::new(false);
    let outcome = periodic_with(circuit, &EngineOptions::ALL, spec, drive, &mut waves, &stop)
        .unwrap_or_else(|e| panic!("periodic solve: {e}"));
    (outcome, waves)
}

fn spec(period: f64, tolerance: f64) -> PeriodicSpec {
    PeriodicSpec {
        period,
        tolerance,
        cycles: 1,
        max_periods: 100,
        accelerate: true,
    }
}

/// The periodic solve against 60 plain cycles: every node's SBP and DBP within the
/// tolerance, and the solve's accepted steps within [`MAX_PERIODS_WORTH`] steady periods
/// (printed beside those of the plain cycles that first get every node within the
/// tolerance of the 60th).
fn check_against_plain_cycles(what: &str, mut circuit: Circuit) {
    let (outcome, waves) = solve(&circuit, &spec(PERIOD, TOLERANCE_MMHG));
    assert!(outcome.converged, "{what}: not converged: {outcome:?}");
    let tran = circuit.tran.as_mut().expect("the deck has a .tran");
    (tran.tstart, tran.tstop) = (0.0, REFERENCE_CYCLES as f64 * PERIOD);
    let mut plain = CycleExtremes::new(PERIOD);
    transient(&circuit, &mut plain).unwrap_or_else(|e| panic!("{what}: plain run: {e}"));
    let reference = &plain.cycles[REFERENCE_CYCLES - 1];
    let time = &waves.data[0];
    let periodic: Vec<(String, f64, f64)> = (waves.vars.iter().zip(&waves.data))
        .filter(|(v, _)| v.kind == VarKind::Voltage)
        .map(|(v, values)| {
            let m = cycle_metrics(time, values, PERIOD).expect("one full cycle written");
            (v.name.clone(), m.last.max, m.last.min)
        })
        .collect();
    assert_eq!(periodic.len(), reference.len(), "{what}: voltages written");
    let worst = (periodic.iter().zip(reference))
        .map(|((name, max, min), (rmax, rmin))| ((max - rmax).abs().max((min - rmin).abs()), name))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .expect("voltages");
    assert!(
        worst.0 <= TOLERANCE_MMHG,
        "{what}: {} differs from the 60-cycle reference by {:.3e} mmHg",
        worst.1,
        worst.0
    );
    let within = |k: usize| {
        (plain.cycles[k].iter().zip(reference)).all(|(a, b)| {
            (a.0 - b.0).abs() <= TOLERANCE_MMHG && (a.1 - b.1).abs() <= TOLERANCE_MMHG
        })
    };
    let reached = (0..REFERENCE_CYCLES)
        .find(|&k| within(k))
        .expect("cycle 60 itself");
    let plain_steps: usize = plain.points[..=reached].iter().sum();
    let steps = outcome.stats.accepted_steps as f64;
    let worth = steps / plain.points[REFERENCE_CYCLES - 1] as f64;
    eprintln!(
        "{what}: worst SBP/DBP difference {:.2e} mmHg ({}); {} periods, {steps} steps \
         ({worth:.1} steady periods' worth); plain cycles reach {TOLERANCE_MMHG} mmHg at \
         cycle {}, {plain_steps} steps: ratio {:.2}",
        worst.0,
        worst.1,
        outcome.periods.len(),
        reached + 1,
        steps / plain_steps as f64
    );
    assert!(
        worth <= MAX_PERIODS_WORTH,
        "{what}: {worth:.1} periods' worth of steps"
    );
}

#[test]
fn arterial_periodic_state_matches_60_plain_cycles() {
    check_against_plain_cycles("default deck", arterial(ArterialOptions::default()));
}

#[test]
fn arterial_periodic_state_with_ideal_valves_matches_60_plain_cycles() {
    let options = ArterialOptions {
        valves: ValveKind::Ideal,
        ..ArterialOptions::default()
    };
    check_against_plain_cycles("ideal valves", arterial(options));
}

#[test]
fn arterial_periodic_state_with_a_stenosis_matches_60_plain_cycles() {
    for key in hemospice::sweep::plan::DEFAULT_VESSELS {
        let options = ArterialOptions {
            stenoses: vec![Stenosis {
                key: key.to_string(),
                segment: None,
                percent: 80.0,
            }],
            ..ArterialOptions::default()
        };
        check_against_plain_cycles(&format!("{key} at 80 %"), arterial(options));
    }
}

/// An RC low-pass driven by a 1 kHz square wave, time constant `tau`.
fn slow_rc(tau: f64) -> Circuit {
    let text = format!(
        "slow rc\nV1 in 0 PULSE(0 1 0 1u 1u 499u 1m)\nR1 in out 1k\nC1 out 0 {}\n.tran 10u 10m\n.end\n",
        tau / 1e3
    );
    let parsed =
        hemospice::parse::parse_str(&text, "slow_rc.cir").unwrap_or_else(|e| panic!("{e}"));
    elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}")).0
}

/// The periodic state of an RC low-pass under a square wave: the capacitor charges for half
/// a period and discharges for the other, so its extremes are `1/(1 + a)` and `a/(1 + a)`
/// with `a = exp(−T/(2τ))`, and its mean is the input's mean, 1/2 (no mean current flows
/// into C). The solve takes a handful of periods whatever the time constant; plain cycling
/// from the operating point (0.5 V off) to 1e-6 V takes τ/T·ln(0.5/1e-6) ≈ 13·τ/T periods,
/// 650 at τ = 50 T.
#[test]
fn slow_rc_converges_in_periods_independent_of_its_time_constant() {
    let period = 1e-3;
    let mut periods = Vec::new();
    for tau_periods in [50.0, 500.0, 5000.0] {
        let tau = tau_periods * period;
        let (outcome, waves) = solve(&slow_rc(tau), &spec(period, 1e-6));
        assert!(outcome.converged, "τ = {tau}: {outcome:?}");
        let column = waves.find("v(out)").expect("v(out)");
        let m = cycle_metrics(&waves.data[0], &waves.data[column], period).expect("a cycle");
        let a = (-period / (2.0 * tau)).exp();
        let (max, min) = (1.0 / (1.0 + a), a / (1.0 + a));
        let ripple = max - min;
        assert!(
            (m.last.mean - 0.5).abs() <= 1e-3 * ripple,
            "τ = {tau}: mean {}",
            m.last.mean
        );
        assert!(
            (m.last.max - max).abs() <= 1e-2 * ripple,
            "τ = {tau}: max {} vs {max}",
            m.last.max
        );
        assert!(
            (m.last.min - min).abs() <= 1e-2 * ripple,
            "τ = {tau}: min {} vs {min}",
            m.last.min
        );
        periods.push(outcome.periods.len());
    }
    eprintln!("periods for τ = 50 T, 500 T and 5000 T: {periods:?}");
    assert!(periods.iter().all(|&p| p <= 4), "{periods:?}");
    assert!(periods[2] <= periods[1], "{periods:?}");
}

/// ngspice's 60-cycle run of the arterial deck against the periodic cycles solved from the
/// same deck: the golden rule of the `arterial_60` case (tests/integration/golden.rs).
#[test]
fn ngspice_60_cycles_agree_with_the_periodic_cycles() {
    let manifest = manifest();
    let case = (manifest.cases.iter())
        .find(|c| c.name == "arterial_60")
        .expect("golden case arterial_60");
    let loaded = hemospice::load(&root().join(&case.netlist)).unwrap_or_else(|e| panic!("{e}"));
    let circuit = loaded.circuit;
    let tran = circuit.tran.as_ref().expect(".tran");
    let cycles = ((tran.tstop - tran.tstart) / PERIOD).round() as usize;
    let spec = PeriodicSpec {
        cycles,
        ..spec(PERIOD, TOLERANCE_MMHG)
    };
    let (outcome, waves) = solve(&circuit, &spec);
    assert!(outcome.converged);
    assert!(
        (outcome.written_from - tran.tstart).abs() < 1e-9,
        "{}",
        outcome.written_from
    );
    match judge(case, &waves) {
        Ok(line) => eprintln!("{line}"),
        Err(problems) => panic!("{problems}"),
    }
}

#[test]
fn bad_periodic_use_exits_2_with_a_clear_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let write =
        |name: &str, text: &str| std::fs::write(dir.path().join(name), text).expect("write");
    write(
        "square.cir",
        "rc\nV1 in 0 PULSE(0 1 0 1u 1u 499u 1m)\nR1 in out 1k\nC1 out 0 1u\n.tran 10u 10m\n.end\n",
    );
    write(
        "dc.cir",
        "dc\nV1 in 0 1\nR1 in out 1k\nC1 out 0 1u\n.tran 10u 10m\n.end\n",
    );
    let cases: [(&[&str], &[&str]); 6] = [
        (
            &["run", "square.cir", "--periodic", "0.0015"],
            &["--periodic 0.0015", "v1", "0.001"],
        ),
        (
            &["run", "dc.cir", "--periodic", "0.001"],
            &["no periodic source", "DC only"],
        ),
        (
            &["run", "square.cir", "--periodic", "0.001:0"],
            &["tolerance", "positive"],
        ),
        (
            &["run", "square.cir", "--periodic", "0.001:-1e-3"],
            &["tolerance", "positive"],
        ),
        (
            &["run", "square.cir", "--periodic", "0"],
            &["period", "positive"],
        ),
        (
            &["run", "square.cir", "--periodic", "fast"],
            &["period", "positive"],
        ),
    ];
    for (args, needles) in cases {
        let (code, err) = run_in(dir.path(), args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        for needle in needles {
            assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        }
    }
    let (code, err) = run_in(dir.path(), &["run", "square.cir", "--write-cycles", "2"]);
    assert_eq!(code, Some(2), "--write-cycles without --periodic: {err}");
    let (code, err) = run_in(
        dir.path(),
        &["run", "square.cir", "--periodic", "0.002:1e-6"],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("converged to 1e-6"), "{err}");
}

/// `hemospice demo` solves for the periodic state by default: its metrics.json says so, and
/// every site's SBP and DBP in it is within the tolerance of the 60th plain cycle (computed
/// here). `--cycles N` runs plain cycles, and the JSON and the table say that nothing
/// checked them against the periodic state.
#[test]
fn demo_is_the_periodic_state_by_default_and_flags_plain_cycles() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demo = |out: &str, extra: &[&str]| -> (serde_json::Value, String) {
        let mut args = vec!["demo", "--out", out];
        args.extend_from_slice(extra);
        let run = Command::new(BIN)
            .args(&args)
            .current_dir(dir.path())
            .output()
            .expect("run hemospice demo");
        let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
        assert!(run.status.success(), "{args:?}: {stdout}");
        let json = std::fs::read_to_string(dir.path().join(out).join("metrics.json"))
            .unwrap_or_else(|e| panic!("{out}: {e}"));
        (serde_json::from_str(&json).expect("metrics.json"), stdout)
    };
    let (periodic, table) = demo("periodic", &[]);
    let convergence = &periodic["convergence"];
    assert_eq!(convergence["method"], "periodic", "{convergence}");
    assert_eq!(convergence["converged"], true, "{convergence}");
    assert!(table.contains("periodic state within 1e-3 mmHg"), "{table}");
    let estimate = convergence["estimate"].as_f64().expect("an estimate");
    assert!(estimate <= TOLERANCE_MMHG, "{convergence}");

    let mut circuit = arterial(ArterialOptions::default());
    let tran = circuit.tran.as_mut().expect(".tran");
    (tran.tstart, tran.tstop) = (0.0, REFERENCE_CYCLES as f64 * PERIOD);
    let mut plain = CycleExtremes::new(PERIOD);
    transient(&circuit, &mut plain).unwrap_or_else(|e| panic!("plain run: {e}"));
    let names = &plain.names;
    let reference = &plain.cycles[REFERENCE_CYCLES - 1];
    let mut compared = 0;
    for v in periodic["vectors"].as_array().expect("vectors") {
        let name = v["name"].as_str().expect("name");
        let Some(k) = names.iter().position(|n| n == name) else {
            continue;
        };
        let last = &v["cycles"]["last"];
        let (max, min) = (last["max"].as_f64(), last["min"].as_f64());
        let (max, min) = (max.expect("max"), min.expect("min"));
        let (rmax, rmin) = reference[k];
        assert!(
            (max - rmax).abs() <= TOLERANCE_MMHG && (min - rmin).abs() <= TOLERANCE_MMHG,
            "{name}: {max}/{min} against the 60th cycle's {rmax}/{rmin}"
        );
        compared += 1;
    }
    assert_eq!(compared, 10, "the demo's ten pressure sites");

    let (plain_json, table) = demo("plain", &["--cycles", "3"]);
    let convergence = &plain_json["convergence"];
    assert_eq!(convergence["method"], "plain", "{convergence}");
    assert_eq!(convergence["converged"], false, "{convergence}");
    assert!(table.contains("NOT checked"), "{table}");
}
