//! The periodic steady state of a periodically driven circuit: the states `x` at a period
//! boundary with `Φ(x) = x`, `Φ` being one period `T` of the transient (every step, Newton
//! solve and diode switching of it), found by cycling with Anderson acceleration
//! ([`anderson`]); the converged cycles are then written as the result.
//!
//! - The states are the transient's integration states (capacitor charges, inductor fluxes,
//!   junction charges). Each is measured in its own unit: a charge over its capacitance is a
//!   voltage (a pressure in mmHg in the arterial deck), a flux over its inductance a current
//!   (a flow in ml/s). The tolerance is in the voltage unit and bounds the capacitor
//!   (and junction) voltages; a circuit without them is held to it in its current unit.
//! - The run starts as the deck's transient does (operating point or UIC) and integrates to
//!   the first period boundary at or after every source's onset ([`sources`]). Then each
//!   period is one transient run on, landing on the next boundary, and Anderson
//!   acceleration corrects the states there ([`Transient::correct_states`]: the step
//!   control goes on, the integration restarts).
//! - Stop rule: the estimated distance of the period's start and of its end from the
//!   periodic state, in every voltage-unit state, is at most the tolerance. With `δ` the
//!   correction asked for at the end, `f` the residual, `ρ` its rate of decay over the last
//!   [`RATE_WINDOW`] periods and `e` its envelope (the largest of those residuals brought
//!   forward at that rate: a mode that turns from period to period, as the closed loop's
//!   does, shows in the largest state now and then only), the end is `|δ| + e·ρ/(1−ρ)` away
//!   and the start `|f|` more. Plain cycling (see below) is the same rule with `δ = 0`.
//! - A correction that does not pay is refused: when the residual after [`STALL_PERIODS`]
//!   accelerated periods has not fallen below [`STALL_FRACTION`] of the best before them,
//!   the accelerator is dropped and the periods go on plainly, with the same stop rule.
//! - The converged cycle is the last one integrated. Its first point is its last one a
//!   period earlier (equal within the tolerance; the point solved at its start belongs to
//!   the states before the last correction). Further cycles continue plainly from its end.
//!   The written time axis is shifted by a whole number of periods (which the sources do
//!   not see) so that the cycles end at the last period boundary at or before the deck's
//!   TSTOP, as the deck's own run would write them.

pub mod anderson;
pub mod sources;

use super::output::OutputPlan;
use super::system::System;
use super::tran::{Attempt, Transient};
use super::TranStats;
use crate::circuit::TranSpec;
use crate::error::SimError;
use crate::output::OutputSink;
use anderson::Anderson;
use sources::Drive;
use std::sync::atomic::{AtomicBool, Ordering};

/// Differences the accelerator keeps.
pub const ANDERSON_MEMORY: usize = 8;

/// Periods over which the residual's rate of decay is measured, for the stop rule.
pub const RATE_WINDOW: usize = 3;

/// Accelerated periods after which the residual must have fallen…
pub const STALL_PERIODS: usize = 4;
/// …below this fraction of the best residual before them, or the accelerator is dropped.
pub const STALL_FRACTION: f64 = 0.5;

/// What to solve for and how much to write.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicSpec {
    /// The period T, s: a whole number of every source's period.
    pub period: f64,
    /// The largest estimated distance from the periodic state, in the deck's voltage unit.
    pub tolerance: f64,
    /// Converged cycles written.
    pub cycles: usize,
    /// Periods integrated at most, the initial stretch not counted.
    pub max_periods: usize,
    /// Accelerate (Anderson), or cycle plainly from the start.
    pub accelerate: bool,
}

/// A state to start from instead of the deck's initial point: the states and the solution
/// at a period boundary (e.g. a neighbouring sweep point's periodic state).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryState {
    pub states: Vec<f64>,
    /// The solution at the boundary (unknowns in system order, ground last).
    pub solution: Vec<f64>,
}

/// The largest magnitude over each kind of state, in its unit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KindNorms {
    /// Capacitor and junction voltages (V; mmHg in the arterial deck).
    pub voltage: f64,
    /// Inductor currents (A; ml/s in the arterial deck).
    pub current: f64,
}

/// One period of the solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodRecord {
    /// `Φ(x) − x` of the period.
    pub residual: KindNorms,
    /// Estimated distance of the period's end from the periodic state (∞: no estimate yet).
    pub error_estimate: KindNorms,
    /// Accepted plus rejected time steps of the period.
    pub steps: usize,
    /// Whether a correction was applied at its end.
    pub corrected: bool,
}

/// What a periodic solve came to.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOutcome {
    /// Every step of the run: the initial stretch, the periods, the written cycles.
    pub stats: TranStats,
    /// Steps of the initial stretch up to the first boundary.
    pub initial_steps: usize,
    pub periods: Vec<PeriodRecord>,
    /// Whether the stop rule was met (else the last period is written, and flagged).
    pub converged: bool,
    /// Whether acceleration was dropped for plain cycling.
    pub fell_back: bool,
    /// Time of the first written point, and how many were written.
    pub written_from: f64,
    pub written_points: usize,
    /// The state at the end of the written cycles.
    pub final_state: BoundaryState,
}

impl PeriodicOutcome {
    /// Periods integrated: the solve's and the written cycles beyond the first.
    pub fn periods_integrated(&self, spec: &PeriodicSpec) -> usize {
        self.periods.len() + spec.cycles.saturating_sub(1)
    }

    /// The last period of the solve.
    pub fn last(&self) -> Option<&PeriodRecord> {
        self.periods.last()
    }
}

/// Solve for the periodic state of `sys` over `spec.period` and write `spec.cycles` cycles
/// of it to `sink` (begun and finished here). `drive` is [`sources::drive`]'s verdict on the
/// deck; `warm` a state to start from at the first boundary instead of the deck's initial
/// point.
pub fn solve(
    sys: &mut System,
    tran: &TranSpec,
    spec: &PeriodicSpec,
    drive: Drive,
    warm: Option<&BoundaryState>,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<PeriodicOutcome, SimError> {
    sys.restart_lu();
    let plan = OutputPlan::new(sys);
    let units = StateUnits::new(sys);
    sink.begin(&sys.circuit.title, "Transient Analysis", plan.variables())
        .map_err(|e| io_error(&e))?;
    let mut solver = Solver {
        spec,
        tran,
        plan: &plan,
        units: &units,
        first_boundary: drive.first_boundary,
        cycle: Cycle {
            width: plan.variables().len(),
            rows: Vec::new(),
        },
        stop,
    };
    let result = solver.run(sys, warm, sink);
    let finished = sink.finish().map_err(|e| io_error(&e));
    let outcome = result?;
    finished?;
    Ok(outcome)
}

fn plain_error(message: impl Into<String>) -> SimError {
    SimError {
        message: message.into(),
        time: None,
        step: None,
        element: None,
    }
}

fn io_error(e: &std::io::Error) -> SimError {
    plain_error(format!("cannot write output: {e}"))
}

/// Each state's weight (1/C, 1/L) and kind.
struct StateUnits {
    weight: Vec<f64>,
    is_current: Vec<bool>,
    /// Whether any state is a voltage: else the tolerance holds the currents.
    has_voltages: bool,
}

impl StateUnits {
    fn new(sys: &System) -> Self {
        let (nc, nl) = (sys.capacitors.len(), sys.inductors.len());
        let inverse = |v: f64| if v > 0.0 { 1.0 / v } else { 0.0 };
        let mut weight: Vec<f64> = (0..nc)
            .map(|k| inverse(sys.capacitors.capacitance(k)))
            .collect();
        weight.extend((0..nl).map(|k| inverse(sys.inductors.inductance(k))));
        // A junction charge at its zero-bias capacitance (none: the state stays 0).
        weight.extend(
            sys.junctions
                .diodes
                .iter()
                .map(|d| inverse(d.junction.charge(0.0).1)),
        );
        let is_current: Vec<bool> = (0..weight.len()).map(|s| s >= nc && s < nc + nl).collect();
        let has_voltages = (weight.iter().zip(&is_current)).any(|(&w, &c)| !c && w > 0.0);
        StateUnits {
            weight,
            is_current,
            has_voltages,
        }
    }

    /// The largest weighted magnitude of `v` per kind.
    fn norms(&self, v: &[f64]) -> KindNorms {
        let mut n = KindNorms::default();
        for ((&x, &w), &current) in v.iter().zip(&self.weight).zip(&self.is_current) {
            let m = (w * x).abs();
            match current {
                true => n.current = n.current.max(m),
                false => n.voltage = n.voltage.max(m),
            }
        }
        n
    }

    /// The norm the tolerance applies to.
    fn held(&self, n: &KindNorms) -> f64 {
        match self.has_voltages {
            true => n.voltage,
            false => n.current,
        }
    }
}

/// The accepted points of the period being integrated, as output rows (time first) one
/// after another.
struct Cycle {
    width: usize,
    rows: Vec<f64>,
}

impl Cycle {
    fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.rows.chunks_exact(self.width)
    }

    /// Push every row to `sink`, its time moved by `offset`; returns the rows pushed.
    fn write(&self, sink: &mut dyn OutputSink, offset: f64) -> Result<usize, SimError> {
        let mut shifted = vec![0.0; self.width];
        for row in self.rows() {
            shifted.copy_from_slice(row);
            shifted[0] += offset;
            sink.push(&shifted).map_err(|e| io_error(&e))?;
        }
        Ok(self.rows().len())
    }
}

struct Solver<'a> {
    spec: &'a PeriodicSpec,
    tran: &'a TranSpec,
    plan: &'a OutputPlan,
    units: &'a StateUnits,
    first_boundary: f64,
    cycle: Cycle,
    stop: &'a AtomicBool,
}

/// How the periods go on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Accelerated,
    Plain,
}

/// The periods of a solve so far.
struct Progress {
    periods: Vec<PeriodRecord>,
    converged: bool,
    fell_back: bool,
}

impl Solver<'_> {
    fn boundary(&self, k: usize) -> f64 {
        self.first_boundary + k as f64 * self.spec.period
    }

    /// Start, converge, write. A failure writes the points of the period it happened in
    /// (at their own times) before it returns.
    fn run(
        &mut self,
        sys: &mut System,
        warm: Option<&BoundaryState>,
        sink: &mut dyn OutputSink,
    ) -> Result<PeriodicOutcome, SimError> {
        let mut run = match warm {
            Some(w) => {
                let span = (self.first_boundary, self.boundary(1));
                Transient::start_from(sys, self.tran, span, &w.states, &w.solution)
            }
            None => Transient::start(sys, self.tran)?,
        };
        let outcome = self
            .converge(&mut run)
            .and_then(|(initial_steps, progress)| {
                let written_from = self.written_from();
                let written_points = self.write(sink, &mut run, written_from)?;
                Ok(PeriodicOutcome {
                    stats: run.stats.clone(),
                    initial_steps,
                    periods: progress.periods,
                    converged: progress.converged,
                    fell_back: progress.fell_back,
                    written_from,
                    written_points,
                    final_state: BoundaryState {
                        states: run.states().to_vec(),
                        solution: run.solution().to_vec(),
                    },
                })
            });
        if outcome.is_err() {
            // What was computed of the failed period; a write error here adds nothing.
            let _ = self.cycle.write(sink, 0.0);
        }
        outcome
    }

    /// The initial stretch, then periods until the stop rule holds (or the limit): the
    /// steps of the initial stretch and the periods' records. The last period's points
    /// are in `self.cycle`.
    fn converge(&mut self, run: &mut Transient) -> Result<(usize, Progress), SimError> {
        if run.time() < self.first_boundary {
            self.integrate(run, self.first_boundary)?;
        }
        let initial_steps = steps(&run.stats);
        let mut accel = Anderson::new(ANDERSON_MEMORY, self.units.weight.clone());
        let mut mode = match self.spec.accelerate {
            true => Mode::Accelerated,
            false => Mode::Plain,
        };
        let mut progress = Progress {
            periods: Vec::new(),
            converged: false,
            fell_back: false,
        };
        let mut held: Vec<f64> = Vec::new();
        let mut start = run.states().to_vec();
        let limit = self.spec.max_periods.max(1);
        for k in 0..limit {
            let before = steps(&run.stats);
            self.integrate(run, self.boundary(k + 1))?;
            let end = run.states().to_vec();
            let f: Vec<f64> = end.iter().zip(&start).map(|(g, x)| g - x).collect();
            let residual = self.units.norms(&f);
            held.push(self.units.held(&residual));
            let mut delta = match mode {
                Mode::Accelerated => accel.correction(&start, &end),
                Mode::Plain => vec![0.0; end.len()],
            };
            if mode == Mode::Accelerated && stalled(&held) {
                mode = Mode::Plain;
                progress.fell_back = true;
                accel.forget();
                delta.iter_mut().for_each(|d| *d = 0.0);
            }
            let (at_start, at_end) =
                estimate(&progress.periods, residual, self.units.norms(&delta));
            let tol = self.spec.tolerance;
            progress.converged =
                self.units.held(&at_start) <= tol && self.units.held(&at_end) <= tol;
            let corrected = !progress.converged && k + 1 < limit && delta.iter().any(|&d| d != 0.0);
            progress.periods.push(PeriodRecord {
                residual,
                error_estimate: at_end,
                steps: steps(&run.stats) - before,
                corrected,
            });
            if progress.converged || k + 1 == limit {
                break;
            }
            if corrected {
                run.correct_states(&delta);
            }
            start = end.iter().zip(&delta).map(|(g, d)| g + d).collect();
        }
        Ok((initial_steps, progress))
    }

    /// The first written time: the cycles end at the last boundary at or before TSTOP
    /// (never before the first boundary).
    fn written_from(&self) -> f64 {
        let t = self.spec.period;
        let n = self.spec.cycles.max(1) as f64;
        let ends = (self.tran.tstop / t * (1.0 + 1e-12)).floor() * t;
        (ends - n * t).max(self.first_boundary)
    }

    /// Write the period just integrated (its first point its last, a period earlier), then
    /// the further cycles, integrated plainly, all shifted to start at `from`; returns the
    /// points written.
    fn write(
        &mut self,
        sink: &mut dyn OutputSink,
        run: &mut Transient,
        from: f64,
    ) -> Result<usize, SimError> {
        let t = self.spec.period;
        let offset = from - (run.time() - t);
        let mut written = 0;
        if let Some(last) = self.cycle.rows().last() {
            let mut first = last.to_vec();
            first[0] = from;
            sink.push(&first).map_err(|e| io_error(&e))?;
            written += 1;
        }
        written += self.cycle.write(sink, offset)?;
        for _ in 1..self.spec.cycles {
            self.integrate(run, run.time() + t)?;
            written += self.cycle.write(sink, offset)?;
        }
        Ok(written)
    }

    /// Integrate to time `until`, keeping the accepted points in `self.cycle`.
    fn integrate(&mut self, run: &mut Transient, until: f64) -> Result<(), SimError> {
        self.cycle.rows.clear();
        run.land_on(until);
        while run.time() < until {
            if self.stop.load(Ordering::Relaxed) {
                return Err(SimError {
                    time: Some(run.time()),
                    ..plain_error("interrupted")
                });
            }
            if run.advance()? == Attempt::Accepted {
                (self.plan).append(run.time(), run.solution(), &mut self.cycle.rows);
            }
        }
        Ok(())
    }
}

fn steps(stats: &TranStats) -> usize {
    stats.accepted_steps + stats.rejected_steps
}

/// The estimated distance from the periodic state of a period's start and end (see the
/// module docs), from its residual, the correction asked for at its end and the residuals
/// before it.
fn estimate(
    before: &[PeriodRecord],
    residual: KindNorms,
    correction: KindNorms,
) -> (KindNorms, KindNorms) {
    // The last RATE_WINDOW periods, oldest first.
    let recent = &before[before.len() - before.len().min(RATE_WINDOW)..];
    let tail = |now: f64, kind: fn(&KindNorms) -> f64| -> f64 {
        if now == 0.0 {
            return 0.0;
        }
        let Some(oldest) = recent.first() else {
            return f64::INFINITY;
        };
        let rho = (now / kind(&oldest.residual)).powf(1.0 / recent.len() as f64);
        if rho >= 1.0 {
            return f64::INFINITY;
        }
        let envelope = (recent.iter().rev().zip(1..))
            .map(|(p, j)| kind(&p.residual) * rho.powi(j))
            .fold(now, f64::max);
        envelope * rho / (1.0 - rho)
    };
    let end = KindNorms {
        voltage: correction.voltage + tail(residual.voltage, |n| n.voltage),
        current: correction.current + tail(residual.current, |n| n.current),
    };
    let start = KindNorms {
        voltage: residual.voltage + end.voltage,
        current: residual.current + end.current,
    };
    (start, end)
}

/// Whether the last [`STALL_PERIODS`] residuals have all stayed above [`STALL_FRACTION`]
/// of the best one before them.
fn stalled(residuals: &[f64]) -> bool {
    let n = residuals.len();
    if n <= STALL_PERIODS {
        return false;
    }
    let (before, recent) = residuals.split_at(n - STALL_PERIODS);
    let best = before.iter().copied().fold(f64::INFINITY, f64::min);
    recent.iter().all(|&r| r > STALL_FRACTION * best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(voltage: f64) -> PeriodRecord {
        PeriodRecord {
            residual: KindNorms {
                voltage,
                current: 0.0,
            },
            error_estimate: KindNorms::default(),
            steps: 0,
            corrected: false,
        }
    }

    #[test]
    fn acceleration_stalls_when_the_residual_has_not_halved_in_four_periods() {
        assert!(!stalled(&[1.0, 0.9, 0.8, 0.7]));
        assert!(stalled(&[1.0, 0.9, 0.8, 0.7, 0.6]));
        assert!(!stalled(&[1.0, 0.9, 0.8, 0.7, 0.4]));
        assert!(!stalled(&[1.0, 2.0, 0.3, 0.8, 0.9, 0.4]));
        assert!(stalled(&[1.0, 0.3, 0.8, 0.9, 0.4, 0.2]));
    }

    /// A residual decaying by ρ = 1/2 per period leaves a tail of ρ/(1 − ρ) = 1 residual
    /// beyond the correction at the end, and one residual more at the start.
    #[test]
    fn the_estimate_adds_the_tail_at_the_measured_rate() {
        let before = [record(8.0), record(4.0), record(2.0)];
        let correction = KindNorms {
            voltage: 0.25,
            current: 0.0,
        };
        let (start, end) = estimate(&before, residual_of(1.0), correction);
        assert!((end.voltage - 1.25).abs() < 1e-12, "{end:?}");
        assert!((start.voltage - 2.25).abs() < 1e-12, "{start:?}");
        assert_eq!(end.current, 0.0);
        // No period before: no rate, no estimate; a growing residual: none either.
        let (_, end) = estimate(&[], residual_of(1.0), correction);
        assert!(end.voltage.is_infinite());
        let (_, end) = estimate(&[record(0.5)], residual_of(1.0), correction);
        assert!(end.voltage.is_infinite());
    }

    fn residual_of(voltage: f64) -> KindNorms {
        KindNorms {
            voltage,
            current: 0.0,
        }
    }
}
