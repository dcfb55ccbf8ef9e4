//! `--periodic PERIOD[:TOL]`: reading the option, checking it against the deck, and the
//! report of a periodic solve ([`crate::analysis::periodic`]).

use crate::analysis::periodic::{sources, KindNorms, PeriodicOutcome, PeriodicSpec, STALL_PERIODS};
use crate::circuit::Circuit;
use crate::error::{Error, SimError};

/// Tolerance when `--periodic` gives none: 1e-3 of the deck's voltage unit (mmHg).
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Periods a solve integrates at most when none is given.
pub const DEFAULT_MAX_PERIODS: usize = 100;

/// The units a report prints states in: the deck's voltage and current units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateUnits {
    pub voltage: &'static str,
    pub current: &'static str,
}

impl StateUnits {
    pub const SI: StateUnits = StateUnits {
        voltage: "V",
        current: "A",
    };
    /// The arterial deck's: 1 V = 1 mmHg, 1 A = 1 ml/s.
    pub const ARTERIAL: StateUnits = StateUnits {
        voltage: "mmHg",
        current: "ml/s",
    };
}

/// `PERIOD[:TOL]`: the period in seconds and the tolerance (default [`DEFAULT_TOLERANCE`]),
/// both positive and finite.
pub fn parse(text: &str) -> Result<(f64, f64), Error> {
    let (period_text, tol_text) = match text.split_once(':') {
        Some((p, t)) => (p, Some(t)),
        None => (text, None),
    };
    let positive = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let period = positive(period_text).ok_or_else(|| {
        Error::Usage(format!(
            "--periodic {text}: the period must be a positive number of seconds, e.g. \
             `--periodic 0.8` or `--periodic 0.8:1e-3`"
        ))
    })?;
    let tolerance = match tol_text {
        None => DEFAULT_TOLERANCE,
        Some(t) => positive(t).ok_or_else(|| {
            Error::Usage(format!(
                "--periodic {text}: the tolerance after ':' must be a positive number (in the \
                 deck's voltage unit, e.g. 1e-3)"
            ))
        })?,
    };
    Ok((period, tolerance))
}

/// The spec for `circuit`, once its sources are checked against the period (usage errors).
pub fn spec_for(
    circuit: &Circuit,
    text: &str,
    cycles: usize,
    max_periods: usize,
) -> Result<(PeriodicSpec, sources::Drive), Error> {
    let (period, tolerance) = parse(text)?;
    let drive = sources::drive(circuit, period).map_err(Error::Usage)?;
    let spec = PeriodicSpec {
        period,
        tolerance,
        cycles,
        max_periods,
        accelerate: true,
    };
    Ok((spec, drive))
}

fn norms(n: &KindNorms, units: StateUnits) -> String {
    format!(
        "{:.3e} {} (voltages), {:.3e} {} (currents)",
        n.voltage, units.voltage, n.current, units.current
    )
}

/// The lines printed after a solve: periods and steps, the last period's residual and
/// estimated distance from the periodic state, a fallback if there was one.
pub fn report(outcome: &PeriodicOutcome, spec: &PeriodicSpec, units: StateUnits) -> String {
    let steps = outcome.stats.accepted_steps + outcome.stats.rejected_steps;
    let state = match outcome.converged {
        true => format!("converged to {:e} {}", spec.tolerance, units.voltage),
        false => format!("NOT converged to {:e} {}", spec.tolerance, units.voltage),
    };
    let mut out = format!(
        "periodic steady state over {} s: {state} in {} periods of {} integrated ({steps} time \
         steps in all{})\n",
        spec.period,
        outcome.periods.len(),
        outcome.periods_integrated(spec),
        match outcome.initial_steps {
            0 => String::new(),
            n => format!(", {n} before the first period boundary"),
        },
    );
    if let Some(last) = outcome.last() {
        out.push_str(&format!(
            "  residual |Φ(x0) − x0| of the last period: {}\n",
            norms(&last.residual, units)
        ));
        out.push_str(&format!(
            "  estimated distance from the periodic state: {}\n",
            norms(&last.error_estimate, units)
        ));
    }
    if outcome.fell_back {
        out.push_str(&format!(
            "  Anderson acceleration stalled (the residual did not halve in {STALL_PERIODS} \
             periods): the periods went on with plain cycling, under the same stop rule\n"
        ));
    }
    out
}

/// The error of a solve that did not meet its tolerance (exit 1; its last period was
/// written).
pub fn not_converged(
    outcome: &PeriodicOutcome,
    spec: &PeriodicSpec,
    units: StateUnits,
) -> SimError {
    let estimate = outcome
        .last()
        .map_or("none".to_string(), |p| norms(&p.error_estimate, units));
    SimError {
        message: format!(
            "the periodic steady state did not converge to {:e} {} within {} periods \
             (estimated distance {estimate}); the last period was written (raise \
             --max-periods, or the tolerance)",
            spec.tolerance, units.voltage, spec.max_periods
        ),
        time: None,
        step: None,
        element: None,
    }
}

/// How far a result is from the periodic state, as the demo's table, JSON and plots say it:
/// a periodic solve (converged or not, with its last period's figures), or a plain run of a
/// given number of cycles, whose convergence nothing checked.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Convergence {
    /// Whether the result is the periodic state within `tolerance` (false for a plain run).
    pub converged: bool,
    /// `periodic` (the stop rule) or `plain` (`cycles` cycles from the initial state).
    pub method: &'static str,
    /// The stop rule's tolerance, in the deck's voltage unit (periodic only).
    pub tolerance: Option<f64>,
    /// Periods the solve took, or the plain run's cycles.
    pub periods: usize,
    /// The last period's largest |Φ(x0) − x0| and estimated distance from the periodic
    /// state over the capacitor voltages (periodic only).
    pub residual: Option<f64>,
    pub estimate: Option<f64>,
}

impl Convergence {
    pub fn periodic(outcome: &PeriodicOutcome, spec: &PeriodicSpec) -> Self {
        Convergence {
            converged: outcome.converged,
            method: "periodic",
            tolerance: Some(spec.tolerance),
            periods: outcome.periods.len(),
            residual: outcome.last().map(|p| p.residual.voltage),
            estimate: outcome.last().map(|p| p.error_estimate.voltage),
        }
    }

    pub fn plain(cycles: usize) -> Self {
        Convergence {
            converged: false,
            method: "plain",
            tolerance: None,
            periods: cycles,
            residual: None,
            estimate: None,
        }
    }

    /// One line for a table or a plot title, in `unit` (the deck's voltage unit).
    pub fn describe(&self, unit: &str) -> String {
        match (self.tolerance, self.converged) {
            (Some(tol), true) => {
                format!(
                    "periodic state within {tol:e} {unit} ({} periods)",
                    self.periods
                )
            }
            (Some(tol), false) => format!(
                "NOT converged to {tol:e} {unit} in {} periods (estimated distance {:.2e} {unit})",
                self.periods,
                self.estimate.unwrap_or(f64::INFINITY)
            ),
            (None, _) => format!(
                "plain run of {} cycles: NOT checked against the periodic state",
                self.periods
            ),
        }
    }
}
