//! Analyses over an elaborated [`Circuit`]: the DC operating point, `.op`/`.dc` ([`dc`]),
//! the small-signal `.ac` ([`ac`]) and the transient.
//!
//! - [`engine`]: the engine's fast paths, each of which can be switched off;
//! - [`system`]: MNA unknowns, stamp slots and assembly;
//! - [`newton`]: Newton–Raphson with SPICE's convergence test and junction limiting;
//! - [`reduced`]: the same Newton on the junction voltages only, for nearly linear circuits;
//! - [`storage`]: capacitors and inductors in compact arrays, their per-step passes;
//! - [`series`]: series R–L nodes eliminated from the matrix, restored after each solve;
//! - [`elimination`]: inductor branch rows replaced by their companion conductance in a
//!   transient, the branch currents restored after each solve;
//! - [`op`]: operating point with gmin and source stepping fallbacks;
//! - [`integrate`]: backward Euler, trapezoidal and gear-2 companions, truncation error;
//! - [`ringing`]: trapezoidal ringing after a junction switches (gear-2 restart);
//! - [`tran`]: the time loop (breakpoints, step control, output);
//! - [`output`]: which vectors are written;
//! - [`periodic`]: the periodic steady state of a periodically driven circuit;
//! - [`wide`]: AVX2 copies of the per-state passes, chosen at run time.

pub mod ac;
pub mod breakpoints;
pub mod dc;
pub mod elimination;
pub mod engine;
pub mod integrate;
pub mod newton;
pub mod op;
pub mod output;
pub mod periodic;
pub mod reduced;
pub mod ringing;
pub mod series;
pub mod stamps;
pub mod storage;
pub mod system;
pub mod tran;
pub mod wide;

pub use engine::EngineOptions;

use crate::circuit::Circuit;
use crate::error::SimError;
use crate::output::OutputSink;
use std::sync::atomic::AtomicBool;

/// Counters of a finished transient run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TranStats {
    pub accepted_steps: usize,
    pub rejected_steps: usize,
    pub newton_iterations: usize,
    /// Time points solved by junction-space Newton (`reduced`) rather than full Newton.
    pub reduced_solves: usize,
}

/// Run the circuit's `.tran`, streaming every accepted point (from TSTART on) into `sink`.
/// On failure the points computed so far have been pushed and `sink.finish()` called.
pub fn transient(circuit: &Circuit, sink: &mut dyn OutputSink) -> Result<TranStats, SimError> {
    tran::run(circuit, &EngineOptions::ALL, sink, &AtomicBool::new(false))
}

/// As [`transient`], stopping cleanly (error "interrupted", output finished) at the next
/// time step once `stop` is set — e.g. by a Ctrl-C handler.
pub fn transient_until(
    circuit: &Circuit,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    tran::run(circuit, &EngineOptions::ALL, sink, stop)
}

/// As [`transient_until`], with the engine's fast paths chosen by `engine`.
pub fn transient_with(
    circuit: &Circuit,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    tran::run(circuit, engine, sink, stop)
}

/// The periodic steady state of `circuit` over `spec` (see [`periodic::solve`]), with the
/// engine's fast paths chosen by `engine`: `drive` is [`periodic::sources::drive`]'s verdict
/// on its sources. The converged cycles stream into `sink`.
pub fn periodic_with(
    circuit: &Circuit,
    engine: &EngineOptions,
    spec: &periodic::PeriodicSpec,
    drive: periodic::sources::Drive,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<periodic::PeriodicOutcome, SimError> {
    Prepared::with_engine(circuit, engine)?.periodic(spec, drive, None, sink, stop)
}

/// A circuit assembled once (numbering, sparsity pattern, symbolic factorisation) and run
/// many times with changed element values — e.g. the points of a stenosis sweep. Indices are
/// those of `circuit.resistors`, `circuit.capacitors` and `circuit.inductors`.
#[derive(Debug)]
pub struct Prepared<'c> {
    system: system::System<'c>,
}

impl<'c> Prepared<'c> {
    pub fn new(circuit: &'c Circuit) -> Result<Self, SimError> {
        Self::with_engine(circuit, &EngineOptions::ALL)
    }

    /// As [`Prepared::new`], with the engine's fast paths chosen by `engine`.
    pub fn with_engine(circuit: &'c Circuit, engine: &EngineOptions) -> Result<Self, SimError> {
        let system = system::System::with_engine(circuit, engine).map_err(|message| SimError {
            message,
            time: None,
            step: None,
            element: None,
        })?;
        Ok(Prepared { system })
    }

    pub fn set_resistance(&mut self, index: usize, ohms: f64) {
        self.system.set_resistance(index, ohms);
    }

    pub fn set_capacitance(&mut self, index: usize, farads: f64) {
        self.system.set_capacitance(index, farads);
    }

    pub fn set_inductance(&mut self, index: usize, henries: f64) {
        self.system.set_inductance(index, henries);
    }

    /// The periodic steady state with the current values (see [`periodic::solve`]).
    pub fn periodic(
        &mut self,
        spec: &periodic::PeriodicSpec,
        drive: periodic::sources::Drive,
        warm: Option<&periodic::BoundaryState>,
        sink: &mut dyn OutputSink,
        stop: &AtomicBool,
    ) -> Result<periodic::PeriodicOutcome, SimError> {
        let circuit = self.system.circuit;
        let tran = (circuit.tran.as_ref()).ok_or_else(|| SimError {
            message: "the deck has no .tran card".into(),
            time: None,
            step: None,
            element: None,
        })?;
        periodic::solve(&mut self.system, tran, spec, drive, warm, sink, stop)
    }

    /// Run the circuit's `.tran` with the current values (see [`transient_until`]).
    pub fn transient(
        &mut self,
        sink: &mut dyn OutputSink,
        stop: &AtomicBool,
    ) -> Result<TranStats, SimError> {
        tran::run_system(&mut self.system, sink, stop)
    }
}
