//! Transient analysis: the time loop with breakpoints, truncation-error step control and
//! step rejection, in the manner of SPICE.
//!
//! - Start: the operating point (or, with UIC, `.ic`/`ic=` values), first step
//!   min(TSTEP, TSTOP/100)/10, order 1.
//! - Each step: companion coefficients for the method and order, Newton (ITL4 iterations at
//!   most). Non-convergence cuts the step ×1/8 and drops to order 1.
//! - Accepted Newton: the truncation-error step `h'` over every charge/flux state
//!   (`integrate`); the step is rejected when `h' < 0.9·h` and retried with `h'`. Accepted
//!   steps double only when `h' ≥ 3·h` (hysteresis against grow-reject cycles) and never
//!   exceed TMAX.
//! - Breakpoints (every source corner, repeated PWL periods included, and TSTOP) are hit
//!   exactly (the step landing there rounded to a grid of TMAX·2⁻³⁰, so that the landings
//!   of a periodic source recur, see [`landing_step`]); after one that restarts the
//!   integration (all but the corners of voltage sources feeding resolved inductors, see
//!   [`super::breakpoints`]) the order drops to 1 and the next step is at most a tenth of
//!   the smaller of the previous step and the gap to the following breakpoint. That step's
//!   truncation estimate counts the interval before the breakpoint as at most that long
//!   (`StateWindow::left_span_cap`): the curvature starting at a corner is not diluted by a
//!   long landing step over the flat stretch before it. After any other breakpoint the
//!   steps go on as after any accepted step.
//! - Trapezoidal ringing: an accepted trapezoidal step whose derivatives depart from the
//!   slope of the states' cubic (a junction switched inside it, see [`super::ringing`])
//!   makes the next step a gear-2 step of half the planned length, which restarts the
//!   trapezoidal recursion from derivatives consistent with the states.
//! - TT diode snap-off: a trapezoidal step in which a diode's static conductance fell by
//!   30–1000× (caught mid-collapse, see [`super::ringing`]) is rejected and retried so that
//!   the kink sits in the middle of a step, where the trapezoidal endpoint error vanishes;
//!   none again until [`SNAP_COOLDOWN`] accepted steps without a snap.
//! - "Timestep too small" below 10⁻¹¹·TMAX, naming the trouble element.
//! - Step sizes come from the ladder TMAX/2ᵏ (see [`quantize`]), so factorisations recur.
//! - Every accepted point from TSTART on is streamed to the sink.

use super::breakpoints::Breakpoints;
use super::integrate::{self, Coefficients, StateWindow, TruncationTolerances};
use super::newton::{self, NewtonFailure, NewtonState};
use super::op::operating_point;
use super::output::OutputPlan;
use super::reduced::{ReducedFailure, ReducedNewton};
use super::ringing::{place_snap_step, RingingGuard, SnapStep, RESTART_STEP, SNAP_COOLDOWN};
use super::system::{LoadContext, System};
use super::wide;
use super::{EngineOptions, TranStats};
use crate::circuit::{Circuit, Method};
use crate::error::SimError;
use crate::output::OutputSink;
use std::sync::atomic::{AtomicBool, Ordering};

/// The Newton iterate at the last accepted point, restored after a rejected step: the
/// junction voltages always, the solution only where a solve starts from it. A linear solve
/// reads no previous iterate, so a linear circuit keeps no copy and skips copying its
/// whole solution every step.
struct AcceptedIterate {
    x: Option<Vec<f64>>,
    vd: Vec<f64>,
}

impl AcceptedIterate {
    fn new(sys: &System, state: &NewtonState) -> Self {
        AcceptedIterate {
            x: (!sys.is_linear()).then(|| state.x.clone()),
            vd: state.junctions.vd.clone(),
        }
    }

    fn save(&mut self, state: &NewtonState) {
        if let Some(x) = &mut self.x {
            x.copy_from_slice(&state.x);
        }
        self.vd.copy_from_slice(&state.junctions.vd);
    }

    fn restore(&self, state: &mut NewtonState) {
        if let Some(x) = &self.x {
            state.x.copy_from_slice(x);
        }
        state.junctions.vd.copy_from_slice(&self.vd);
    }
}

/// Accepted history of every state: values at the last 4 accepted points (newest first) and
/// the derivative at the newest.
struct StateHistory {
    s: [Vec<f64>; 4],
    derivative: Vec<f64>,
    times: [f64; 4],
    /// How many of the 4 slots hold real accepted points.
    depth: usize,
}

impl StateHistory {
    fn new(initial: &[f64], t0: f64) -> Self {
        StateHistory {
            s: std::array::from_fn(|_| initial.to_vec()),
            derivative: vec![0.0; initial.len()],
            times: [t0, t0, t0, t0],
            depth: 1,
        }
    }

    /// The window of a candidate point (`s_new`, `d_new` at `t_new`) and the last three
    /// accepted ones.
    fn window_at<'a>(
        &'a self,
        s_new: &'a [f64],
        d_new: &'a [f64],
        t_new: f64,
        left_span_cap: f64,
    ) -> StateWindow<'a> {
        StateWindow {
            s: [s_new, &self.s[0], &self.s[1], &self.s[2]],
            t: [t_new, self.times[0], self.times[1], self.times[2]],
            d_new,
            d_old: &self.derivative,
            left_span_cap,
        }
    }

    fn accept(&mut self, s_new: &mut Vec<f64>, d_new: &mut Vec<f64>, t: f64) {
        self.s.rotate_right(1);
        std::mem::swap(&mut self.s[0], s_new);
        std::mem::swap(&mut self.derivative, d_new);
        self.times.rotate_right(1);
        self.times[0] = t;
        self.depth = (self.depth + 1).min(4);
    }
}

fn sim_error(
    message: impl Into<String>,
    time: f64,
    step: f64,
    element: Option<String>,
) -> SimError {
    SimError {
        message: message.into(),
        time: Some(time),
        step: Some(step),
        element,
    }
}

/// Run the transient analysis (see the module docs).
pub fn run(
    circuit: &Circuit,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    let mut sys = System::with_engine(circuit, engine).map_err(|m| SimError {
        message: m,
        time: None,
        step: None,
        element: None,
    })?;
    run_system(&mut sys, sink, stop)
}

/// Run the transient analysis on an already assembled system (its element values possibly
/// changed since it was built).
pub fn run_system(
    sys: &mut System,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    // The run depends on its own matrices only, not on the system's earlier runs.
    sys.restart_lu();
    let circuit = sys.circuit;
    let spec = circuit.tran.clone().ok_or_else(|| SimError {
        message: "the deck has no .tran card".into(),
        time: None,
        step: None,
        element: None,
    })?;
    let options = circuit.options.clone();
    let plan = OutputPlan::new(sys);
    sink.begin(&circuit.title, "Transient Analysis", plan.variables())
        .map_err(|e| io_error(&e))?;
    let result = integrate(sys, &spec, &options, &plan, sink, stop);
    let finished = sink.finish().map_err(|e| io_error(&e));
    let stats = result?;
    finished?;
    Ok(stats)
}

fn io_error(e: &std::io::Error) -> SimError {
    SimError {
        message: format!("cannot write output: {e}"),
        time: None,
        step: None,
        element: None,
    }
}

fn integrate(
    sys: &mut System,
    spec: &crate::circuit::TranSpec,
    options: &crate::circuit::SimOptions,
    plan: &OutputPlan,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    let circuit = sys.circuit;
    let tstop = spec.tstop;
    let tmax = spec.max_step();
    let delmin = 1e-11 * tmax;
    let engine = sys.engine;
    let breakpoints = Breakpoints::new(
        circuit,
        &*sys,
        tstop,
        tmax,
        spec.breakpoint_resolution(),
        engine.restart_classification,
    );
    // As ngspice: XSPICE devices (the ideal diode) run with TRTOL reduced to 1.
    let trtol = if circuit.ideal_diodes.is_empty() {
        options.trtol
    } else {
        options.trtol.min(1.0)
    };
    let tolerances = TruncationTolerances {
        reltol: options.reltol,
        abstol: options.abstol,
        chgtol: options.chgtol,
        trtol,
    };
    let max_order = if options.maxord >= 2 { 2 } else { 1 };
    let mut stats = TranStats::default();
    let mut state = NewtonState::new(sys);
    let mut row = vec![0.0; plan.variables().len()];
    let mut reduced = ReducedNewton::new(sys).filter(|_| engine.reduced_newton);

    if spec.uic {
        apply_uic(sys, &mut state);
    } else {
        stats.newton_iterations += operating_point(sys, &mut state, options).map_err(|f| {
            let what = match &f {
                NewtonFailure::Singular { .. } => "singular matrix in the operating point",
                NewtonFailure::NoConvergence { .. } => {
                    "the operating point did not converge (gmin and source stepping failed)"
                }
            };
            sim_error(what, 0.0, 0.0, f.culprit().map(str::to_string))
        })?;
    }
    let n_states = sys.state_count();
    let mut s_new = vec![0.0; n_states];
    let mut d_new = vec![0.0; n_states];
    // The derivatives written here (a0 = 0, no history) are not used: the history starts
    // with zero derivatives.
    sys.states(
        &state.x,
        &state.junctions,
        0.0,
        &state.history,
        &mut s_new,
        &mut d_new,
    );
    if spec.uic {
        seed_uic_states(sys, &mut s_new);
    }
    let mut history = StateHistory::new(&s_new, 0.0);
    let mut last_accepted = AcceptedIterate::new(sys, &state);
    let mut ringing = RingingGuard::new(sys, &state.junctions.vd);
    // The last accepted trapezoidal step rang: the next one restarts with gear-2 (`ringing`).
    let mut restart = false;
    // Accepted steps before a snap step may be re-placed again, and the snap time (with the
    // longest step allowed across it) the next step is to be centred on.
    let mut snap_cooldown = 0usize;
    let mut snap_kink: Option<(f64, f64)> = None;

    let mut t = 0.0;
    // As ngspice: the operating point is the t = 0 point; a UIC run has none to write.
    if spec.tstart <= 0.0 && !spec.uic {
        plan.fill(0.0, &state.x, &mut row);
        sink.push(&row).map_err(|e| io_error(&e))?;
    }
    let mut next_bp = breakpoints.next_after(t);
    // t = 0 counts as a breakpoint: the first step is a tenth of the usual start.
    let first = (tstop / 100.0).min(spec.tstep) / 10.0;
    let mut h = quantize(0.1 * first.min(next_bp.time), tmax);
    let mut h_prev = h;
    let mut order = 1;
    let mut last_culprit: Option<String> = None;
    // The planned first step after the breakpoint just landed on (∞ elsewhere): the longest
    // the step before the breakpoint counts for in the truncation estimate.
    let mut left_span_cap = f64::INFINITY;

    while t < tstop * (1.0 - 1e-15) {
        if stop.load(Ordering::Relaxed) {
            return Err(sim_error("interrupted", t, h, None));
        }
        h = h.min(tmax);
        let h_free = h;
        let mut at_breakpoint = false;
        if t + h >= next_bp.time - delmin {
            h = landing_step(next_bp.time - t, tmax);
            at_breakpoint = true;
        }
        if t + h <= t {
            // The step is below the resolution of t itself: no progress is possible.
            return Err(sim_error(
                "timestep too small (below the floating-point resolution of the time)",
                t,
                h,
                last_culprit,
            ));
        }
        let method = if restart && order == 2 {
            Method::Gear
        } else {
            options.method
        };
        let coefficients = Coefficients::new(method, order, h, h_prev);
        // Zipped slices (no bounds checks), so this per-state pass vectorises (wide where
        // the processor allows).
        let accepted = history.s[0]
            .iter()
            .zip(&history.s[1])
            .zip(&history.derivative);
        wide::run(
            #[inline(always)]
            || {
                for (hist, ((&s0, &s1), &d0)) in state.history.iter_mut().zip(accepted) {
                    *hist = coefficients.history(s0, s1, d0);
                }
            },
        );
        let ctx = LoadContext {
            time: t + h,
            coefficients,
            source_scale: 1.0,
            gshunt: 0.0,
            init_junctions: false,
        };
        let newton_result = match reduced
            .as_mut()
            .map(|r| r.solve(sys, &mut state, &ctx, options))
        {
            Some(Ok(n)) => {
                stats.reduced_solves += 1;
                Ok(n)
            }
            Some(Err(ReducedFailure::Newton(f))) => Err(f),
            Some(Err(ReducedFailure::Fallback)) | None => {
                newton::solve(sys, &mut state, &ctx, options, options.itl4)
            }
        };
        match newton_result {
            Ok(n) => stats.newton_iterations += n,
            Err(failure) => {
                stats.newton_iterations += options.itl4;
                stats.rejected_steps += 1;
                last_culprit = failure.culprit().map(str::to_string).or(last_culprit);
                last_accepted.restore(&mut state);
                h /= 8.0;
                order = 1;
                if h < delmin {
                    return Err(sim_error("timestep too small", t, h, last_culprit));
                }
                continue;
            }
        }
        let a0 = coefficients.a0;
        sys.states(
            &state.x,
            &state.junctions,
            a0,
            &state.history,
            &mut s_new,
            &mut d_new,
        );
        let h_lte = truncation_limit(
            &history,
            &s_new,
            &d_new,
            t + h,
            h,
            order,
            method,
            &tolerances,
            left_span_cap,
        );
        // Double only with margin (hysteresis): a step that barely fits its bound is often
        // rejected next time, which costs a whole solve.
        let h_next = if h_lte >= GROWTH_MARGIN * 2.0 * h {
            2.0 * h
        } else {
            h_lte.min(h)
        };
        if h_next < 0.9 * h && h > delmin {
            stats.rejected_steps += 1;
            last_accepted.restore(&mut state);
            h = quantize(h_next, tmax).max(delmin);
            continue;
        }
        ringing.observe(&state.junctions.static_conductance);
        let mid_collapse = ringing
            .mid_collapse()
            .filter(|_| engine.snap_guard)
            .filter(|_| method == Method::Trapezoidal && order == 2)
            .filter(|_| !at_breakpoint && h > delmin && snap_cooldown == 0);
        if let Some(k) = mid_collapse {
            let js = sys.junction_state(k);
            let (q0, q1, d0) = (history.s[0][js], s_new[js], history.derivative[js]);
            snap_cooldown = SNAP_COOLDOWN;
            stats.rejected_steps += 1;
            last_accepted.restore(&mut state);
            h = match place_snap_step(t, h, q0, q1, d0) {
                SnapStep::Centred(step) => step,
                SnapStep::Before { step, kink, max } => {
                    snap_kink = Some((kink, max));
                    step
                }
                SnapStep::Halve => quantize(0.5 * h, tmax),
            }
            .max(delmin);
            continue;
        }
        if !ringing.fell() {
            snap_cooldown = snap_cooldown.saturating_sub(1);
        }
        let rang = engine.ringing_guard
            && method == Method::Trapezoidal
            && order == 2
            && history.depth >= 3
            && ringing.rings(
                &history.window_at(&s_new, &d_new, t + h, f64::INFINITY),
                &tolerances,
                h,
            );
        ringing.accept();
        restart = rang;
        // Accept.
        t = if at_breakpoint { next_bp.time } else { t + h };
        stats.accepted_steps += 1;
        history.accept(&mut s_new, &mut d_new, t);
        last_accepted.save(&state);
        if t >= spec.tstart * (1.0 - 1e-12) {
            plan.fill(t, &state.x, &mut row);
            sink.push(&row).map_err(|e| io_error(&e))?;
        }
        h_prev = h;
        let restarts = at_breakpoint && next_bp.restarts;
        if at_breakpoint {
            next_bp = breakpoints.next_after(t);
        }
        if restarts {
            order = 1;
            left_span_cap = 0.1 * h_free.min(next_bp.time - t);
            h = quantize(h_next.min(left_span_cap), tmax);
        } else {
            left_span_cap = f64::INFINITY;
            h = quantize(
                if restart {
                    h_next * RESTART_STEP
                } else {
                    h_next
                },
                tmax,
            );
            if order == 1 && max_order == 2 && history.depth >= 3 {
                // Raise the order when order 2 would allow a longer step.
                let h2 = truncation_order2(&history, options.method, &tolerances, h_prev);
                if h2 >= 1.05 * h_prev {
                    order = 2;
                    h = quantize(h2.min(2.0 * h_prev), tmax);
                }
            }
        }
        if let Some((kink, max)) = snap_kink.take() {
            // The step before a snap was accepted: centre the next one on the snap.
            let centred = 2.0 * (kink - t);
            if !at_breakpoint && order == 2 && centred > 0.0 && centred <= max * (1.0 + 1e-9) {
                h = centred;
            }
        }
    }
    Ok(stats)
}

/// Landing steps are rounded to multiples of TMAX·2^−LANDING_GRID_BITS…
const LANDING_GRID_BITS: i32 = 30;
/// …where that changes them by at most this fraction.
const LANDING_TOLERANCE: f64 = 1e-6;

/// The step that lands on a breakpoint `gap` ahead, rounded to a multiple of TMAX·2⁻³⁰
/// (≈ 1e-9 of TMAX) when that changes it by at most [`LANDING_TOLERANCE`] of itself (gaps
/// from about 5e-4·TMAX up); the time itself still lands on the breakpoint exactly.
///
/// A landing step is off the ladder of [`quantize`], so it costs a factorisation of its
/// own. With a periodic source (the heartbeat), the landing gaps of later periods equal
/// those of earlier ones but for the rounding of the absolute times (an ulp of t, 1e-15 s
/// at t ≈ 6 s); rounded to the grid they repeat bit for bit, and their factorisations are
/// found in the cache. The rungs of the ladder are multiples of the grid, so they stay as
/// they are; shorter gaps keep their exact length.
fn landing_step(gap: f64, tmax: f64) -> f64 {
    let grid = tmax * (-LANDING_GRID_BITS as f64).exp2();
    let rounded = (gap / grid).round() * grid;
    if (rounded - gap).abs() <= LANDING_TOLERANCE * gap {
        rounded
    } else {
        gap
    }
}

/// A step doubles only when the truncation error allows this much more than the double.
const GROWTH_MARGIN: f64 = 1.5;

/// The largest step of the form TMAX/2ᵏ not above `h` (k ≥ 0).
///
/// Steps are taken from this ladder (except those that land on a breakpoint) so that step
/// sizes recur and the factorisations of the linear part, cached per step size, are reused
/// instead of recomputed on nearly every step. A ladder step is never larger than the
/// truncation-error bound, so accuracy is at least that of free step sizes.
fn quantize(h: f64, tmax: f64) -> f64 {
    if h.is_nan() || h >= tmax {
        return tmax;
    }
    let mut k = (tmax / h).log2().ceil().max(0.0) as i32;
    let mut q = tmax * (-k as f64).exp2();
    while q > h && k < 1100 {
        k += 1;
        q = tmax * (-k as f64).exp2();
    }
    q
}

/// Smallest truncation-error step over all states at the new point.
#[allow(clippy::too_many_arguments)]
fn truncation_limit(
    history: &StateHistory,
    s_new: &[f64],
    d_new: &[f64],
    t_new: f64,
    h: f64,
    order: usize,
    method: Method,
    tol: &TruncationTolerances,
    left_span_cap: f64,
) -> f64 {
    if history.depth < order + 1 {
        return f64::INFINITY;
    }
    let window = history.window_at(s_new, d_new, t_new, left_span_cap);
    integrate::truncation_limit(method, order, &window, h, tol)
}

/// Order-2 truncation step judged on accepted history alone (for raising the order).
fn truncation_order2(
    history: &StateHistory,
    method: Method,
    tol: &TruncationTolerances,
    h: f64,
) -> f64 {
    let window = StateWindow {
        s: [&history.s[0], &history.s[1], &history.s[2], &history.s[3]],
        t: history.times,
        d_new: &history.derivative,
        d_old: &history.derivative,
        left_span_cap: f64::INFINITY,
    };
    integrate::truncation_limit(method, 2, &window, h, tol)
}

/// UIC: node voltages from `.ic` (others 0), inductor currents from `ic=`.
fn apply_uic(sys: &System, state: &mut NewtonState) {
    state.x.iter_mut().for_each(|v| *v = 0.0);
    for &(node, value) in &sys.circuit.initial_conditions {
        if let Some(x) = state.x.get_mut(node) {
            *x = value;
        }
    }
    for (k, l) in sys.circuit.inductors.iter().enumerate() {
        if let Some(i) = l.ic {
            state.x[sys.inductors.branch(k)] = i;
        }
    }
    for (k, d) in sys.diodes.iter().enumerate() {
        let ic = sys.circuit.diodes[k].ic;
        state.junctions.vd[k] = ic.unwrap_or(state.x[d.terminals.a] - state.x[d.terminals.b]);
    }
}

/// UIC: capacitor charges from their `ic=` where given, diode charges at their `ic=`.
fn seed_uic_states(sys: &System, states: &mut [f64]) {
    for (k, (c, state)) in sys
        .circuit
        .capacitors
        .iter()
        .zip(states.iter_mut())
        .enumerate()
    {
        if let Some(v) = c.ic {
            // The system holds the current value (a prepared system may have changed it).
            *state = sys.capacitors.capacitance(k) * v;
        }
    }
    let first_diode = sys.junction_state(0);
    for ((d, stamp), state) in sys
        .circuit
        .diodes
        .iter()
        .zip(&sys.diodes)
        .zip(&mut states[first_diode..])
    {
        if let Some(v) = d.ic {
            *state = stamp.junction.evaluate(v, 0.0).charge;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landing_steps_change_by_rounding_only_and_recur() {
        let tmax = 1e-3;
        for &gap in &[3.7e-4, 1.234_567_891_234e-5, 0.999_999_999e-3, 6e-7, 5e-13] {
            let h = landing_step(gap, tmax);
            assert!((h - gap).abs() <= LANDING_TOLERANCE * gap, "{gap} -> {h}");
        }
        // Gaps a few ulps of t apart (a later heartbeat's rounding) give the same step.
        let gap = 2.345_678_9e-4;
        assert_eq!(landing_step(gap, tmax), landing_step(gap + 4e-16, tmax));
        assert_eq!(landing_step(gap, tmax), landing_step(gap - 4e-16, tmax));
        // Ladder rungs, short gaps and degenerate ones stay as they are.
        assert_eq!(landing_step(tmax / 8.0, tmax), tmax / 8.0);
        assert_eq!(landing_step(tmax, tmax), tmax);
        assert_eq!(landing_step(1.3e-12, tmax), 1.3e-12);
        assert_eq!(landing_step(0.0, tmax), 0.0);
        assert!(landing_step(f64::NAN, tmax).is_nan());
    }
}
