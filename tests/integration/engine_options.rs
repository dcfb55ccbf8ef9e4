//! Every fast path of the engine can be switched off, and switching them off changes no
//! result: each golden deck is run with all of them on and all off, and the two runs agree,
//! vector by vector, within [`SPREAD`] times the deck's golden nrms tolerance. Each run is
//! within that tolerance of ngspice's tight reference at its own time points
//! (`golden::golden_cases_match_ngspice` and its fast-paths-off twin, which also bound the
//! largest point-wise error); comparing one run with the other, interpolated between its
//! points, adds that run's interpolation error, of the same order. The comparison is by nrms:
//! the largest point-wise difference of two coarse grids is that interpolation's at the
//! sharpest spike (the arterial deck's valve flows) rather than a difference of the runs.
//! Where a vector is all but flat apart from an edge a few steps wide (the elastance
//! chambers' filling flow stopping within 0.3 ms), interpolating one run's edge onto the
//! other's points dominates even the nrms: there the runs count as equal when each meets
//! the golden rule against ngspice's tight reference (`golden::judge`), the oracle both are
//! held to.
//!
//! The ringing and snap-off guards are accuracy guards as well as step savers: the decks
//! that show what they guard against ([`GUARD_DECKS`]) keep them in the plain run, and
//! `guards_are_needed_on_their_decks` shows that without them the trapezoidal rule misses
//! ngspice's answer there.

use super::golden::{check_case, judge, manifest, root, simulate};
use hemospice::analysis::EngineOptions;
use hemospice::output::compare::{compare, CompareOptions, VectorComparison};

/// The decks on which the trapezoidal rule rings (a diode's TT recovery) or steps across a
/// snap-off without the guards.
const GUARD_DECKS: [&str; 2] = ["regress_ringing_tt_recovery", "regress_snap_tt_recovery"];

/// The two runs' errors against ngspice, plus the interpolation of one onto the other's
/// time points.
const SPREAD: f64 = 3.0;

/// Every fast path off; on the guard decks, every fast path but the guards.
fn plain_engine(case: &str) -> EngineOptions {
    let guards = GUARD_DECKS.contains(&case);
    EngineOptions {
        ringing_guard: guards,
        snap_guard: guards,
        ..EngineOptions::NONE
    }
}

#[test]
fn fast_paths_change_no_result() {
    let mut failures = Vec::new();
    let cases = manifest().cases;
    assert!(cases.len() >= 20, "the golden decks are the test's decks");
    for case in &cases {
        let deck = root().join(&case.netlist);
        let run = |engine| simulate(&deck, engine).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let (fast, plain) = (run(&EngineOptions::ALL), run(&plain_engine(&case.name)));
        let tol = &case.tolerances;
        let opts = CompareOptions {
            abstol: SPREAD * tol.abstol,
            ..CompareOptions::default()
        };
        let report = compare(&plain, &fast, &opts);
        if report.vectors.len() != plain.vars.len() - 1 || !report.problems.is_empty() {
            failures.push(format!(
                "{}: the runs' vectors differ:\n{report}",
                case.name
            ));
        }
        // A vector equal to rounding in both runs (a source node) has no meaningful nrms.
        let differs = report
            .vectors
            .iter()
            .filter(|v| v.max_abs_error > opts.abstol);
        let within = |v: &VectorComparison| v.normalized_rms <= SPREAD * tol.nrms;
        let mut apart = differs.filter(|v| !within(v)).peekable();
        let both_meet_the_oracle = || judge(case, &fast).is_ok() && judge(case, &plain).is_ok();
        if apart.peek().is_some() && both_meet_the_oracle() {
            continue;
        }
        for v in apart {
            failures.push(format!(
                "{}: {} nrms {:.3e} > {:.3e}",
                case.name,
                v.name,
                v.normalized_rms,
                SPREAD * tol.nrms
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn guards_are_needed_on_their_decks() {
    let cases = manifest().cases;
    for name in GUARD_DECKS {
        let case = cases
            .iter()
            .find(|c| c.name == name)
            .expect("guard deck in the manifest");
        let unguarded = EngineOptions {
            ringing_guard: false,
            snap_guard: false,
            ..EngineOptions::ALL
        };
        assert!(
            check_case(case, &unguarded).is_err(),
            "{name}: without the guards the run still matches ngspice"
        );
        check_case(case, &plain_engine(name)).unwrap_or_else(|e| panic!("{e}"));
    }
}
