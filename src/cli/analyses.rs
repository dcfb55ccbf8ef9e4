//! Running every analysis of a deck into one output, in the order ngspice runs them
//! ([`crate::circuit::analyses`]): each writes its own plot into the sink; `.op` is also
//! printed as ngspice prints it; the `.meas` cards of an analysis are computed over its plot
//! when it ends and printed (`name = value`, or `name = failed`).
//!
//! The first failure stops the run: the plots written so far stay complete, and the
//! measures computed so far are kept.

use super::run::Tee;
use crate::analysis::{ac, dc, EngineOptions};
use crate::circuit::analyses::Analysis;
use crate::circuit::Circuit;
use crate::error::SimError;
use crate::meas::{self, MeasResult};
use crate::output::{OutputSink, Waveforms};
use crate::parse::measure::MeasAnalysis;
use std::sync::atomic::AtomicBool;

/// What a run produced besides its plots.
#[derive(Debug, Default)]
pub struct Outcome {
    /// One line per analysis that ran (`.ac: 41 frequencies`).
    pub summary: Vec<String>,
    /// Every measure, in the order computed.
    pub measures: Vec<MeasResult>,
}

/// The measure analysis whose cards read `analysis`'s plot (none for `.op`).
fn meas_analysis(analysis: &Analysis) -> Option<MeasAnalysis> {
    match analysis {
        Analysis::Ac(_) => Some(MeasAnalysis::Ac),
        Analysis::Dc(_) => Some(MeasAnalysis::Dc),
        Analysis::Tran => Some(MeasAnalysis::Tran),
        Analysis::Op => None,
    }
}

/// Run `circuit`'s analyses into `sink`; `plot` also receives the transient's plot.
/// Measure lines and the `.op` listing go to `print` as they are ready.
pub fn run_all<'p>(
    circuit: &Circuit,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
    mut plot: Option<&mut (dyn OutputSink + 'p)>,
    stop: &AtomicBool,
    print: &mut dyn FnMut(&str),
) -> (Outcome, Result<(), SimError>) {
    let mut outcome = Outcome::default();
    for analysis in &circuit.analyses {
        let wanted =
            meas_analysis(analysis).filter(|&a| circuit.measures.iter().any(|m| m.analysis == a));
        let mut kept = Waveforms::default();
        let result = {
            let extra: Option<&mut (dyn OutputSink + 'p)> = match (wanted.is_some(), analysis) {
                (true, _) => Some(&mut kept),
                (false, Analysis::Tran) => plot.as_deref_mut(),
                (false, _) => None,
            };
            let mut tee = Tee {
                first: sink,
                second: extra,
            };
            one(circuit, analysis, engine, &mut tee, stop, print)
        };
        if let (Some(_), Analysis::Tran, Some(p)) = (wanted, analysis, plot.as_deref_mut()) {
            // The plot's recorder picks its vectors itself; replay the kept plot into it.
            let _ = replay(&kept, p);
        }
        match result {
            Ok(line) => outcome.summary.push(line),
            Err(e) => return (outcome, Err(e)),
        }
        if let Some(a) = wanted {
            let before = outcome.measures.len();
            meas::evaluate(&circuit.measures, a, &kept, &mut outcome.measures);
            for r in &outcome.measures[before..] {
                print(&format!("{}\n", r.line()));
            }
        }
    }
    (outcome, Ok(()))
}

/// Stream a real plot held in memory into `sink`.
fn replay(waves: &Waveforms, sink: &mut dyn OutputSink) -> std::io::Result<()> {
    sink.begin(&waves.title, &waves.plotname, &waves.vars)?;
    let mut row = vec![0.0; waves.vars.len()];
    for i in 0..waves.len() {
        for (v, column) in row.iter_mut().zip(&waves.data) {
            *v = column[i];
        }
        sink.push(&row)?;
    }
    sink.finish()
}

/// Run one analysis; its summary line.
fn one(
    circuit: &Circuit,
    analysis: &Analysis,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
    print: &mut dyn FnMut(&str),
) -> Result<String, SimError> {
    match analysis {
        Analysis::Op => {
            let plot = dc::op(circuit, engine)?;
            print(&dc::op_listing(&plot));
            let values: Vec<f64> = plot.data.iter().map(|c| c[0]).collect();
            sink.begin(&plot.title, &plot.plotname, &plot.vars)
                .and_then(|()| sink.push(&values))
                .and_then(|()| sink.finish())
                .map_err(|e| dc::io_error(&e))?;
            Ok(".op: operating point".into())
        }
        Analysis::Dc(spec) => {
            let points = dc::dc(circuit, spec, engine, sink)?;
            Ok(format!(".dc: {points} sweep points"))
        }
        Analysis::Ac(spec) => {
            let points = ac::ac(circuit, spec, engine, sink)?;
            Ok(format!(".ac: {points} frequencies"))
        }
        Analysis::Tran => {
            let stats = crate::analysis::transient_with(circuit, engine, sink, stop)?;
            Ok(format!(
                ".tran: {} time points ({} rejected steps, {} Newton iterations)",
                stats.accepted_steps + 1,
                stats.rejected_steps,
                stats.newton_iterations
            ))
        }
    }
}
