//! Fuzz target over the whole deck pipeline: bytes → parse → elaborate → every analysis of
//! the deck (`.ac`, `.dc`, `.op`, a short `.tran`) in ngspice's order, with its `.meas`
//! cards, through the same runner as `hemospice run`.
//! Seeds: `fuzz/seeds/pipeline` (B/E/F/G/H decks, analysis and measure cards) and
//! `netlists/`; dictionary: `fuzz/pipeline.dict` (see docs/verification.md for the command).
//!
//! Any panic, abort or hang is a finding. The simulated work is capped so one execution stays
//! fast: decks with more than [`MAX_ELEMENTS`] elements are only parsed and elaborated; an
//! `.ac` keeps its first [`MAX_SWEEP`] frequencies, each source sweep of a `.dc` its first
//! [`MAX_SWEEP`] values, and a `.dc` with more than [`MAX_SWEEP`]² points (a long `.param`
//! sweep) is dropped; the `.tran` starts at 0 and is clamped to [`MAX_STEPS`] output steps
//! (TMAX to at least a [`MAX_STEPS`]th of TSTOP), and the run is stopped after
//! [`MAX_POINTS`] accepted points.
//! Checked on every run: each plot opens with `begin`, each pushed row has one value per
//! vector of its plot (two in a complex one), and a failed parse/elaboration/simulation maps to exit code 2/2/1.

#![no_main]

use hemospice::analysis::EngineOptions;
use hemospice::circuit::analyses::{Analysis, SweepTarget};
use hemospice::cli::analyses::run_all;
use hemospice::error::Error;
use hemospice::output::{OutputSink, Variable};
use libfuzzer_sys::fuzz_target;
use std::sync::atomic::{AtomicBool, Ordering};

const MAX_ELEMENTS: usize = 64;
const MAX_STEPS: f64 = 200.0;
const MAX_POINTS: usize = 2000;
const MAX_SWEEP: usize = 24;

/// Checks each plot's shape and stops the transient after `MAX_POINTS` points.
struct Bounded<'a> {
    columns: Option<usize>,
    points: usize,
    stop: &'a AtomicBool,
}

impl OutputSink for Bounded<'_> {
    fn begin(&mut self, _title: &str, _plot: &str, vars: &[Variable]) -> std::io::Result<()> {
        assert!(self.columns.is_none(), "begin inside an open plot");
        assert!(!vars.is_empty(), "no vectors (the scale must be first)");
        self.columns = Some(vars.len());
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        let columns = self.columns.expect("push before begin");
        assert_eq!(values.len(), columns, "row width differs from header");
        self.points += 1;
        if self.points >= MAX_POINTS {
            self.stop.store(true, Ordering::SeqCst);
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        self.columns = None;
        Ok(())
    }

    fn begin_complex(&mut self, title: &str, plot: &str, vars: &[Variable]) -> std::io::Result<()> {
        self.begin(title, plot, vars)?;
        // Real and imaginary part of each vector.
        self.columns = Some(2 * vars.len());
        Ok(())
    }
}

fuzz_target!(|data: &[u8]| {
    let parsed = match hemospice::parse::parse_bytes(data, "fuzz.cir") {
        Ok(p) => p,
        Err(e) => {
            assert_eq!(Error::Parse(e).exit_code(), 2);
            return;
        }
    };
    let mut circuit = match hemospice::circuit::elaborate::elaborate(&parsed.deck) {
        Ok((c, _)) => c,
        Err(e) => {
            assert_eq!(Error::Elab(e).exit_code(), 2);
            return;
        }
    };
    // Every family, B/E/F/G/H included, through the one list of them.
    if circuit.topology().entries.len() > MAX_ELEMENTS {
        return;
    }
    for analysis in &mut circuit.analyses {
        match analysis {
            Analysis::Ac(spec) => spec.frequencies.truncate(MAX_SWEEP),
            Analysis::Dc(spec) => spec
                .sweeps
                .iter_mut()
                .filter(|s| !matches!(s.target, SweepTarget::Param(_)))
                .for_each(|s| s.values.truncate(MAX_SWEEP)),
            Analysis::Op | Analysis::Tran => {}
        }
    }
    circuit
        .analyses
        .retain(|a| !matches!(a, Analysis::Dc(spec) if spec.points() > MAX_SWEEP * MAX_SWEEP));
    if let Some(tran) = circuit.tran.as_mut() {
        // Points before TSTART are not pushed, so they could not be stopped by the sink.
        tran.tstart = 0.0;
        let span = tran.tstop;
        if span > MAX_STEPS * tran.tstep {
            tran.tstep = span / MAX_STEPS;
        }
        if let Some(tmax) = tran.tmax.as_mut() {
            *tmax = tmax.max(span / MAX_STEPS);
        }
    }
    let stop = AtomicBool::new(false);
    let mut sink = Bounded {
        columns: None,
        points: 0,
        stop: &stop,
    };
    let (_, result) = run_all(
        &circuit,
        &EngineOptions::default(),
        &mut sink,
        None,
        &stop,
        &mut |_| {},
    );
    if let Err(e) = result {
        assert_eq!(Error::Sim(e).exit_code(), 1);
    }
});
