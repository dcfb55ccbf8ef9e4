//! Newton–Raphson on the MNA system, with SPICE's convergence test.
//!
//! Each iteration loads the system linearised at the current iterate (junction voltages
//! limited by `pnjlim`), solves for the next iterate, and declares convergence when — from
//! the second iteration on, with no junction limited in the load —
//! `|xₖ₊₁ − xₖ| ≤ RELTOL·max(|xₖ₊₁|, |xₖ|) + VNTOL` for voltages (`ABSTOL` for branch
//! currents) and every junction's current predicted by its linearisation,
//! `îd = id + gd·Δvd`, is within `RELTOL·max(|îd|, |id|) + ABSTOL` of `id`, and every
//! behavioural source's value at the new iterate is within its tolerance of the value it was
//! loaded with ([`super::stamps::behavioural`]). Linear circuits are solved exactly by one
//! iteration.
//!
//! Where `Δvd` is taken decides how strict the junction test is. A transient step
//! ([`solve`]) takes it from the load point to the new iterate, so a junction whose current
//! would still move by more than RELTOL fails. The DC analyses ([`solve_dc`], [`settle`])
//! take it as ngspice's `DIOconvTest` does, at the load point itself (`CKTrhsOld`): there
//! `Δvd` is only what limiting or a sweep's extrapolation moved the junction off its iterate,
//! and the node voltages decide. That is the test whose Newton iterates — and so the
//! operating points and sweep points, each within RELTOL of the solution — are ngspice's.
//!
//! A behavioural source whose expression cannot be evaluated at an iterate (`sqrt` of a
//! negative number, …) ends the iteration with [`NewtonFailure::Domain`]; the caller treats it
//! as a failure to converge (a shorter step may avoid that iterate).

use super::stamps::behavioural::{EvalFault, Tolerances};
use super::system::{JunctionState, LoadContext, System};
use crate::circuit::SimOptions;

/// Why Newton stopped without converging.
#[derive(Debug, Clone, PartialEq)]
pub enum NewtonFailure {
    /// The iteration limit was reached; the unknown or element that last failed the test.
    NoConvergence { culprit: Option<String> },
    /// The matrix could not be factored; the unknown where the pivot failed, when known.
    Singular { culprit: Option<String> },
    /// A behavioural source's expression has no value at the iterate.
    Domain(EvalFault),
}

impl NewtonFailure {
    pub fn culprit(&self) -> Option<&str> {
        match self {
            NewtonFailure::NoConvergence { culprit } | NewtonFailure::Singular { culprit } => {
                culprit.as_deref()
            }
            NewtonFailure::Domain(fault) => Some(&fault.element),
        }
    }

    /// What went wrong, for messages: the element and its expression's fault for a domain
    /// failure.
    pub fn fault(&self) -> Option<&EvalFault> {
        match self {
            NewtonFailure::Domain(fault) => Some(fault),
            _ => None,
        }
    }
}

/// The fewest iterations any Newton solve is allowed: ngspice 39.3's `NIiter` raises every
/// iteration limit below 100 to 100, so ITL1 and ITL4 (10 by default) set no lower limit
/// there; a transient point that needs 11 iterations (an elastance heart started with UIC,
/// `arterial::elastance_deck_is_physiological_in_hemospice_and_matches_ngspice`) converges in
/// ngspice and must here too.
pub const MIN_ITERATIONS: usize = 100;

/// Working vectors of the iteration, allocated once per analysis.
#[derive(Debug, Clone)]
pub struct NewtonState {
    /// Current iterate (size + 1: the last entry is ground, always 0).
    pub x: Vec<f64>,
    rhs: Vec<f64>,
    pub junctions: JunctionState,
    /// Integration history per state (see [`System::load`]).
    pub history: Vec<f64>,
}

impl NewtonState {
    pub fn new(sys: &System) -> Self {
        let nonlinear = sys.junction_count();
        NewtonState {
            x: vec![0.0; sys.size + 1],
            rhs: vec![0.0; sys.size + 1],
            junctions: JunctionState {
                vd: vec![0.0; nonlinear],
                current: vec![0.0; nonlinear],
                conductance: vec![0.0; nonlinear],
                static_conductance: vec![0.0; nonlinear],
                predicted: None,
            },
            history: vec![0.0; sys.state_count()],
        }
    }
}

/// Iterate to convergence from `state.x`, junctions tested at the new iterate (see the
/// module doc); returns the iteration count.
pub fn solve(
    sys: &mut System,
    state: &mut NewtonState,
    ctx: &LoadContext,
    options: &SimOptions,
    max_iterations: usize,
) -> Result<usize, NewtonFailure> {
    iterate(sys, state, ctx, options, max_iterations, Ending::Solution)
}

/// Iterate to convergence from `state.x` as ngspice's DC operating-point iterations
/// (`MODEINITJCT`, `MODEINITFIX`) do: the first iteration never converges, each junction's
/// current test is ngspice's, at the load point (see the module doc), and `state.x` is left
/// at the solve that confirmed convergence. Returns the iteration count.
pub fn solve_dc(
    sys: &mut System,
    state: &mut NewtonState,
    ctx: &LoadContext,
    options: &SimOptions,
    max_iterations: usize,
) -> Result<usize, NewtonFailure> {
    iterate(sys, state, ctx, options, max_iterations, Ending::DcSolution)
}

/// Iterate to convergence from `state.x` as ngspice's `MODEINITFLOAT` iterations end: the
/// first iteration may already converge when `first_may_converge`, and `state.x` is left at
/// the iterate the converged load was linearised at (ngspice reports `CKTrhsOld`, whose
/// junction voltages are the ones its small-signal models and next sweep point use), not
/// at the solve that confirmed it. Each junction's current test is ngspice's: predicted at
/// the load point, so it fails only where that load moved the junction off the iterate
/// (limited, or extrapolated along a sweep). Returns the iteration count.
pub fn settle(
    sys: &mut System,
    state: &mut NewtonState,
    ctx: &LoadContext,
    options: &SimOptions,
    max_iterations: usize,
    first_may_converge: bool,
) -> Result<usize, NewtonFailure> {
    let ending = if first_may_converge {
        Ending::LoadPoint
    } else {
        Ending::LoadPointAfterFirst
    };
    iterate(sys, state, ctx, options, max_iterations, ending)
}

/// Which iterate a converged run leaves in `state.x`, where its junctions are tested, and
/// whether its first iteration may converge.
#[derive(Clone, Copy, PartialEq)]
enum Ending {
    /// The last solve, junctions tested at it; the first iteration never converges.
    Solution,
    /// The last solve, junctions tested at the load point; the first iteration never
    /// converges.
    DcSolution,
    /// The last load point, junctions tested there; the first iteration may converge.
    LoadPoint,
    /// The last load point, junctions tested there; the first iteration never converges.
    LoadPointAfterFirst,
}

impl Ending {
    /// Whether a converged run leaves the load point (not the last solve) in `state.x`.
    fn leaves_load_point(self) -> bool {
        matches!(self, Ending::LoadPoint | Ending::LoadPointAfterFirst)
    }
}

fn iterate(
    sys: &mut System,
    state: &mut NewtonState,
    ctx: &LoadContext,
    options: &SimOptions,
    max_iterations: usize,
    ending: Ending,
) -> Result<usize, NewtonFailure> {
    let mut ctx = *ctx;
    let linear = sys.is_linear() && !sys.ic_hold_active;
    let mut culprit = None;
    for iteration in 0..max_iterations.max(MIN_ITERATIONS) {
        let limited = sys
            .load(
                &state.x,
                &ctx,
                &state.history,
                &mut state.junctions,
                &mut state.rhs,
            )
            .map_err(NewtonFailure::Domain)?;
        let limited = limited.map(|k| sys.junctions.get(k).name().to_string());
        if let Err(unknown) = sys.solve(&mut state.rhs, &ctx) {
            // A junction limited in this load is what drove the matrix singular.
            return Err(NewtonFailure::Singular {
                culprit: limited.or_else(|| unknown.map(|i| sys.unknown_name(i))),
            });
        }
        if linear {
            std::mem::swap(&mut state.x, &mut state.rhs);
            return Ok(1);
        }
        let failing = if limited.is_some() {
            Some(limited)
        } else if iteration == 0 && ending != Ending::LoadPoint {
            Some(None)
        } else {
            // ngspice's DIOconvTest reads the junction voltage from CKTrhsOld, the load
            // point: it only fails where the load moved a junction off its iterate.
            let junctions_at = match ending {
                Ending::Solution => &state.rhs,
                Ending::DcSolution | Ending::LoadPoint | Ending::LoadPointAfterFirst => &state.x,
            };
            first_unconverged(
                sys,
                &state.rhs,
                &state.x,
                junctions_at,
                &state.junctions,
                options,
            )
            .or_else(|| behavioural_unconverged(sys, &state.rhs, ctx.time, options))
        };
        ctx.init_junctions = false;
        match failing {
            None if ending.leaves_load_point() => return Ok(iteration + 1),
            None => {
                std::mem::swap(&mut state.x, &mut state.rhs);
                return Ok(iteration + 1);
            }
            Some(name) => culprit = name.or(culprit),
        }
        std::mem::swap(&mut state.x, &mut state.rhs);
    }
    Err(NewtonFailure::NoConvergence { culprit })
}

/// `None` when converged; otherwise `Some(name of the first unknown/element that is not)`.
/// The junctions' currents are predicted at the iterate `junctions_at`.
fn first_unconverged(
    sys: &System,
    new: &[f64],
    old: &[f64],
    junctions_at: &[f64],
    junctions: &JunctionState,
    options: &SimOptions,
) -> Option<Option<String>> {
    // Junctions first: when both fail, the device is the more useful name to report.
    for (k, junction) in sys.junctions.iter().enumerate() {
        let t = junction.terminals();
        let vd = junctions_at[t.a] - junctions_at[t.b];
        let id = junctions.current[k];
        let predicted = id + junctions.conductance[k] * (vd - junctions.vd[k]);
        let tol = options.reltol * predicted.abs().max(id.abs()) + options.abstol;
        if (predicted - id).abs() > tol {
            return Some(Some(junction.name().to_string()));
        }
    }
    for i in 0..sys.size {
        let (n, o) = (new[i], old[i]);
        let floor = if i < sys.branch_base {
            options.vntol
        } else {
            options.abstol
        };
        if (n - o).abs() > options.reltol * n.abs().max(o.abs()) + floor {
            return Some(Some(sys.unknown_name(i)));
        }
    }
    None
}

/// `None` when every behavioural source's value at `new` is within tolerance of the value
/// it was loaded with; otherwise `Some(its name)`.
fn behavioural_unconverged(
    sys: &mut System,
    new: &[f64],
    time: f64,
    options: &SimOptions,
) -> Option<Option<String>> {
    let tol = Tolerances::of(options);
    let name = sys.behavioural.first_unconverged(new, time, &tol)?;
    Some(Some(name.to_string()))
}
