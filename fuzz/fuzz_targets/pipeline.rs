//! Fuzz target over the whole deck pipeline: bytes → parse → elaborate → a short transient.
//! Seeds: `fuzz/seeds/pipeline` (B/E/F/G/H decks) and `netlists/`; dictionary:
//! `fuzz/pipeline.dict` (see docs/verification.md for the command).
//!
//! Any panic, abort or hang is a finding. The simulated work is capped so one execution stays
//! fast: decks with more than [`MAX_ELEMENTS`] elements are only parsed and elaborated, the
//! `.tran` starts at 0 and is clamped to [`MAX_STEPS`] output steps (TMAX to at least a
//! [`MAX_STEPS`]th of TSTOP), and the run is stopped after [`MAX_POINTS`] accepted points.
//! Checked on every run: each pushed row has one value per declared vector, `begin` comes
//! first, and a failed parse/elaboration/simulation maps to exit code 2/2/1.

#![no_main]

use hemospice::analysis::transient_until;
use hemospice::error::Error;
use hemospice::output::{OutputSink, Variable};
use libfuzzer_sys::fuzz_target;
use std::sync::atomic::{AtomicBool, Ordering};

const MAX_ELEMENTS: usize = 64;
const MAX_STEPS: f64 = 200.0;
const MAX_POINTS: usize = 2000;

/// Checks the stream's shape and stops the run after `MAX_POINTS` points.
struct Bounded<'a> {
    columns: Option<usize>,
    points: usize,
    stop: &'a AtomicBool,
}

impl OutputSink for Bounded<'_> {
    fn begin(&mut self, _title: &str, _plot: &str, vars: &[Variable]) -> std::io::Result<()> {
        assert!(self.columns.is_none(), "begin called twice");
        assert!(!vars.is_empty(), "no vectors (time must be first)");
        self.columns = Some(vars.len());
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        assert_eq!(
            Some(values.len()),
            self.columns,
            "row width differs from header"
        );
        self.points += 1;
        if self.points >= MAX_POINTS {
            self.stop.store(true, Ordering::SeqCst);
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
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
    let elements = circuit.topology().entries.len();
    let Some(tran) = circuit.tran.as_mut() else {
        return;
    };
    if elements > MAX_ELEMENTS {
        return;
    }
    // Points before TSTART are not pushed, so they could not be stopped by the sink.
    tran.tstart = 0.0;
    let span = tran.tstop;
    if span > MAX_STEPS * tran.tstep {
        tran.tstep = span / MAX_STEPS;
    }
    if let Some(tmax) = tran.tmax.as_mut() {
        *tmax = tmax.max(span / MAX_STEPS);
    }
    let stop = AtomicBool::new(false);
    let mut sink = Bounded {
        columns: None,
        points: 0,
        stop: &stop,
    };
    if let Err(e) = transient_until(&circuit, &mut sink, &stop) {
        assert_eq!(Error::Sim(e).exit_code(), 1);
    }
});
