//! Transient analysis: the time loop with breakpoints, truncation-error step control and
//! step rejection, in the manner of SPICE.
//!
//! - Start: the operating point (or, with UIC, `.ic`/`ic=` values), first step
//!   min(TSTEP, TSTOP/100)/10, order 1.
//! - Each step: companion coefficients for the method and order, Newton (ITL4 iterations at
//!   most, but never fewer than 100, as in ngspice). Non-convergence cuts the step ×1/8 and drops to order 1.
//! - Accepted Newton: the truncation-error step `h'` over every charge/flux state
//!   (`integrate`); the step is rejected when `h' < 0.9·h` and retried with `h'`. Accepted
//!   steps double only when `h' ≥ 3·h` (hysteresis against grow-reject cycles) and never
//!   exceed TMAX.
//! - Breakpoints (every source corner, repeated PWL periods included, and TSTOP) are hit
//!   exactly (the step landing there rounded to a grid of TMAX·2⁻³⁰, so that the landings
//!   of a periodic source recur, see [`step_size::landing_step`]); after one that restarts
//!   the integration (all but the corners of voltage sources feeding resolved inductors, see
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
//! - Step sizes come from the ladder TMAX/2ᵏ (see [`step_size::quantize`]), so
//!   factorisations recur.
//! - Every accepted point from TSTART on is streamed to the sink.
//!
//! [`Transient`] is a run in progress: [`Transient::start`] solves the initial point,
//! [`Transient::advance`] makes one step attempt; [`run_system`] drives it to TSTOP.

mod boundary;
mod history;
mod start;
mod step_size;

use super::breakpoints::{Breakpoint, Breakpoints};
use super::integrate::{self, Coefficients, TruncationTolerances};
use super::newton::{self, NewtonFailure, NewtonState};
use super::output::OutputPlan;
use super::reduced::{ReducedFailure, ReducedNewton};
use super::ringing::{place_snap_step, RingingGuard, SnapStep, RESTART_STEP, SNAP_COOLDOWN};
use super::stamps::behavioural::EvalFault;
use super::system::{LoadContext, System};
use super::wide;
use super::{EngineOptions, TranStats};
use crate::circuit::{Circuit, Method, SimOptions, TranSpec};
use crate::error::SimError;
use crate::output::OutputSink;
use history::{AcceptedIterate, StateHistory};
use std::sync::atomic::{AtomicBool, Ordering};
use step_size::{landing_step, next_step, quantize};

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

fn setup_error(message: impl Into<String>) -> SimError {
    SimError {
        message: message.into(),
        time: None,
        step: None,
        element: None,
    }
}

/// Run the transient analysis (see the module docs).
pub fn run(
    circuit: &Circuit,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    let mut sys = System::with_engine(circuit, engine).map_err(setup_error)?;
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
    let spec = (circuit.tran.clone()).ok_or_else(|| setup_error("the deck has no .tran card"))?;
    let plan = OutputPlan::new(sys);
    sink.begin(&circuit.title, "Transient Analysis", plan.variables())
        .map_err(|e| io_error(&e))?;
    let result = stream(sys, &spec, &plan, sink, stop);
    // The analyses after this one see no `ddt` memory of it.
    sys.behavioural.clear_history();
    let finished = sink.finish().map_err(|e| io_error(&e));
    let stats = result?;
    finished?;
    Ok(stats)
}

fn io_error(e: &std::io::Error) -> SimError {
    setup_error(format!("cannot write output: {e}"))
}

/// Integrate to TSTOP, pushing every accepted point from TSTART on.
fn stream(
    sys: &mut System,
    spec: &TranSpec,
    plan: &OutputPlan,
    sink: &mut dyn OutputSink,
    stop: &AtomicBool,
) -> Result<TranStats, SimError> {
    let mut row = vec![0.0; plan.variables().len()];
    let mut run = Transient::start(sys, spec)?;
    let mut push = |run: &Transient, sink: &mut dyn OutputSink| {
        plan.fill(run.time(), run.solution(), &mut row);
        sink.push(&row).map_err(|e| io_error(&e))
    };
    // As ngspice: the operating point is the t = 0 point; a UIC run has none to write.
    if spec.tstart <= 0.0 && !spec.uic {
        push(&run, sink)?;
    }
    while !run.finished() {
        if stop.load(Ordering::Relaxed) {
            return Err(sim_error("interrupted", run.time(), run.step.h, None));
        }
        if run.advance()? == Attempt::Accepted && run.time() >= spec.tstart * (1.0 - 1e-12) {
            push(&run, sink)?;
        }
    }
    Ok(run.stats)
}

/// What one step attempt came to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attempt {
    Accepted,
    /// Rejected (Newton failed, the truncation error was too large, or a snap-off is to be
    /// re-placed): the time did not move, the next attempt uses a new step.
    Rejected,
}

/// The step control's state between attempts.
struct StepControl {
    t: f64,
    /// The step the next attempt plans with.
    h: f64,
    h_prev: f64,
    order: usize,
    /// The last accepted trapezoidal step rang: the next one restarts with gear-2
    /// ([`super::ringing`]).
    restart: bool,
    /// Accepted steps before a snap step may be re-placed again, and the snap time (with the
    /// longest step allowed across it) the next step is to be centred on.
    snap_cooldown: usize,
    snap_kink: Option<(f64, f64)>,
    /// The planned first step after the breakpoint just landed on (∞ elsewhere): the
    /// longest the step before the breakpoint counts for in the truncation estimate.
    left_span_cap: f64,
    next_bp: Breakpoint,
    /// The element that last failed to converge, for "timestep too small", and the last
    /// expression fault of a behavioural source.
    last_culprit: Option<String>,
    last_fault: Option<EvalFault>,
}

/// One attempt's step: its length, method and coefficients.
struct PlannedStep {
    h: f64,
    /// The step before it was shortened to land on a breakpoint.
    h_free: f64,
    at_breakpoint: bool,
    method: Method,
    coefficients: Coefficients,
}

/// A transient run in progress over a system (see the module docs).
pub struct Transient<'s, 'c> {
    sys: &'s mut System<'c>,
    options: SimOptions,
    engine: EngineOptions,
    tolerances: TruncationTolerances,
    tstop: f64,
    tmax: f64,
    /// "Timestep too small" below this.
    delmin: f64,
    max_order: usize,
    breakpoints: Breakpoints<'c>,
    state: NewtonState,
    history: StateHistory,
    last_accepted: AcceptedIterate,
    ringing: RingingGuard,
    reduced: Option<ReducedNewton>,
    step: StepControl,
    /// The candidate point's states and their derivatives.
    s_new: Vec<f64>,
    d_new: Vec<f64>,
    pub stats: TranStats,
}

impl<'s, 'c> Transient<'s, 'c> {
    /// Solve the initial point (the operating point, or the UIC state) and plan the first
    /// step.
    pub fn start(sys: &'s mut System<'c>, spec: &TranSpec) -> Result<Self, SimError> {
        let options = sys.circuit.options.clone();
        sys.behavioural.clear_history();
        let mut state = NewtonState::new(sys);
        let iterations = start::initial_point(sys, &mut state, spec, &options)?;
        let initial = start::initial_states(sys, &state, spec.uic);
        let mut run = Self::begin(sys, spec, (0.0, None), state, initial);
        run.stats.newton_iterations += iterations;
        Ok(run)
    }

    /// Start at time `t0` from the integration `states` (in [`System::states`] order), `x`
    /// being the solution there as far as it is known (the first Newton's starting point;
    /// size + 1 entries, ground last), and run on to land on `until` (as
    /// [`Transient::land_on`]): the point is not solved, and the first step is an
    /// integration restart, as at t = 0, with `until − t0` for TSTOP.
    pub fn start_from(
        sys: &'s mut System<'c>,
        spec: &TranSpec,
        (t0, until): (f64, f64),
        states: &[f64],
        x: &[f64],
    ) -> Self {
        sys.behavioural.clear_history();
        let mut state = NewtonState::new(sys);
        for (v, &known) in state.x.iter_mut().zip(x) {
            *v = known;
        }
        for k in 0..sys.junction_count() {
            let t = sys.junction(k).terminals();
            state.junctions.vd[k] = state.x[t.a] - state.x[t.b];
        }
        Self::begin(sys, spec, (t0, Some(until)), state, states.to_vec())
    }

    /// The run at its initial point `t0`, whose solution is in `state` and whose states are
    /// `initial`, to TSTOP or, past it, to land on `landing`: the first step planned.
    fn begin(
        sys: &'s mut System<'c>,
        spec: &TranSpec,
        (t0, landing): (f64, Option<f64>),
        state: NewtonState,
        initial: Vec<f64>,
    ) -> Self {
        let circuit = sys.circuit;
        let options = circuit.options.clone();
        let engine = sys.engine;
        let tmax = spec.max_step();
        let mut breakpoints = Breakpoints::new(
            circuit,
            &*sys,
            spec.tstop,
            tmax,
            spec.breakpoint_resolution(),
            engine.restart_classification,
        );
        if let Some(t) = landing {
            breakpoints.land_on(t);
        }
        let (tstop, span) = match landing {
            Some(t) => (f64::INFINITY, t - t0),
            None => (spec.tstop, spec.tstop),
        };
        // As ngspice: XSPICE devices (the ideal diode) run with TRTOL reduced to 1.
        let trtol = match circuit.ideal_diodes.is_empty() {
            true => options.trtol,
            false => options.trtol.min(1.0),
        };
        let tolerances = TruncationTolerances {
            reltol: options.reltol,
            abstol: options.abstol,
            chgtol: options.chgtol,
            trtol,
        };
        let next_bp = breakpoints.next_after(t0);
        // The initial point counts as a breakpoint: the first step is a tenth of the usual
        // start.
        let first = (span / 100.0).min(spec.tstep) / 10.0;
        let h = quantize(0.1 * first.min(next_bp.time - t0), tmax);
        let max_order = if options.maxord >= 2 { 2 } else { 1 };
        Transient {
            options,
            engine,
            tolerances,
            tstop,
            tmax,
            delmin: 1e-11 * tmax,
            max_order,
            breakpoints,
            history: StateHistory::new(&initial, t0),
            last_accepted: AcceptedIterate::new(sys, &state),
            ringing: RingingGuard::new(sys, &state.junctions.vd),
            reduced: ReducedNewton::new(sys).filter(|_| engine.reduced_newton),
            s_new: vec![0.0; initial.len()],
            d_new: vec![0.0; initial.len()],
            state,
            step: StepControl {
                t: t0,
                h,
                h_prev: h,
                order: 1,
                restart: false,
                snap_cooldown: 0,
                snap_kink: None,
                left_span_cap: f64::INFINITY,
                next_bp,
                last_culprit: None,
                last_fault: None,
            },
            stats: TranStats::default(),
            sys,
        }
    }

    /// The time of the last accepted point.
    pub fn time(&self) -> f64 {
        self.step.t
    }

    /// The solution at the last accepted point (unknowns in system order, ground last).
    pub fn solution(&self) -> &[f64] {
        &self.state.x
    }

    /// Whether the run has reached TSTOP.
    pub fn finished(&self) -> bool {
        self.step.t >= self.tstop * (1.0 - 1e-15)
    }

    /// One step attempt from the last accepted point.
    pub fn advance(&mut self) -> Result<Attempt, SimError> {
        let planned = self.plan()?;
        if let Err(failure) = self.solve(&planned) {
            return self.reject_unconverged(&planned, failure);
        }
        let a0 = planned.coefficients.a0;
        let state = &self.state;
        (self.sys).states(
            &state.x,
            &state.junctions,
            a0,
            &state.history,
            &mut self.s_new,
            &mut self.d_new,
        );
        let h = planned.h;
        let h_next = next_step(h, self.truncation_limit(&planned));
        if h_next < 0.9 * h && h > self.delmin {
            self.stats.rejected_steps += 1;
            self.last_accepted.restore(&mut self.state);
            self.step.h = quantize(h_next, self.tmax).max(self.delmin);
            return Ok(Attempt::Rejected);
        }
        self.ringing
            .observe(&self.state.junctions.static_conductance);
        if let Some(k) = self.caught_snap(&planned) {
            self.reject_snap(&planned, k);
            return Ok(Attempt::Rejected);
        }
        self.accept(&planned, h_next);
        Ok(Attempt::Accepted)
    }

    /// The next attempt's step: the planned one, shortened to land on a breakpoint.
    fn plan(&self) -> Result<PlannedStep, SimError> {
        let step = &self.step;
        let (t, h_free) = (step.t, step.h.min(self.tmax));
        let at_breakpoint = t + h_free >= step.next_bp.time - self.delmin;
        let h = match at_breakpoint {
            true => landing_step(step.next_bp.time - t, self.tmax),
            false => h_free,
        };
        if t + h <= t {
            // The step is below the resolution of t itself: no progress is possible.
            return Err(sim_error(
                "timestep too small (below the floating-point resolution of the time)",
                t,
                h,
                step.last_culprit.clone(),
            ));
        }
        let method = match step.restart && step.order == 2 {
            true => Method::Gear,
            false => self.options.method,
        };
        Ok(PlannedStep {
            h,
            h_free,
            at_breakpoint,
            method,
            coefficients: Coefficients::new(method, step.order, h, step.h_prev),
        })
    }

    /// Newton at the planned step's time point: junction-space where it applies, else full.
    fn solve(&mut self, planned: &PlannedStep) -> Result<(), NewtonFailure> {
        let coefficients = planned.coefficients;
        let history = &self.history;
        // Zipped slices (no bounds checks), so this per-state pass vectorises (wide where
        // the processor allows).
        let accepted = history.s[0]
            .iter()
            .zip(&history.s[1])
            .zip(&history.derivative);
        let companion = self.state.history.iter_mut();
        wide::run(
            #[inline(always)]
            || {
                for (hist, ((&s0, &s1), &d0)) in companion.zip(accepted) {
                    *hist = coefficients.history(s0, s1, d0);
                }
            },
        );
        // A landing step is rounded (`landing_step`), the time it lands on is not: the sources
        // see the breakpoint itself, as ngspice's do (a corner's value exactly).
        let time = match planned.at_breakpoint {
            true => self.step.next_bp.time,
            false => self.step.t + planned.h,
        };
        let ctx = LoadContext {
            time,
            coefficients,
            source_scale: 1.0,
            gshunt: 0.0,
            init_junctions: false,
        };
        let (sys, state, options) = (&mut *self.sys, &mut self.state, &self.options);
        // `state.x` is still the last accepted solution, where ngspice's Newton starts too.
        sys.behavioural.record_time_point(&state.x, ctx.time);
        let iterations = match self
            .reduced
            .as_mut()
            .map(|r| r.solve(sys, state, &ctx, options))
        {
            Some(Ok(n)) => {
                self.stats.reduced_solves += 1;
                Ok(n)
            }
            Some(Err(ReducedFailure::Newton(f))) => Err(f),
            Some(Err(ReducedFailure::Fallback)) | None => {
                newton::solve(sys, state, &ctx, options, options.itl4)
            }
        };
        let limit = options.itl4.max(newton::MIN_ITERATIONS);
        let spent = iterations.as_ref().map_or(limit, |&n| n);
        self.stats.newton_iterations += spent;
        iterations.map(|_| ())
    }

    /// Newton did not converge: the step ×1/8 at order 1, or "timestep too small".
    fn reject_unconverged(
        &mut self,
        planned: &PlannedStep,
        failure: NewtonFailure,
    ) -> Result<Attempt, SimError> {
        self.stats.rejected_steps += 1;
        let step = &mut self.step;
        step.last_culprit = failure
            .culprit()
            .map(str::to_string)
            .or(step.last_culprit.take());
        if let Some(fault) = failure.fault() {
            step.last_fault = Some(fault.clone());
        }
        self.last_accepted.restore(&mut self.state);
        step.h = planned.h / 8.0;
        step.order = 1;
        if step.h < self.delmin {
            let message = match &step.last_fault {
                Some(f) => format!("timestep too small: {}", f.error),
                None => "timestep too small".to_string(),
            };
            return Err(sim_error(
                message,
                step.t,
                step.h,
                step.last_culprit.clone(),
            ));
        }
        Ok(Attempt::Rejected)
    }

    /// The truncation-error step bound over every state at the candidate point.
    fn truncation_limit(&self, planned: &PlannedStep) -> f64 {
        let order = self.step.order;
        if self.history.depth < order + 1 {
            return f64::INFINITY;
        }
        let (t_new, cap) = (self.step.t + planned.h, self.step.left_span_cap);
        let window = self.history.window_at(&self.s_new, &self.d_new, t_new, cap);
        integrate::truncation_limit(planned.method, order, &window, planned.h, &self.tolerances)
    }

    /// The junction whose snap-off the candidate trapezoidal step caught mid-collapse, when
    /// the step is to be re-placed around it ([`super::ringing`]).
    fn caught_snap(&self, planned: &PlannedStep) -> Option<usize> {
        let trapezoidal = planned.method == Method::Trapezoidal && self.step.order == 2;
        let free = !planned.at_breakpoint && planned.h > self.delmin;
        (self.ringing.mid_collapse())
            .filter(|_| self.engine.snap_guard && trapezoidal && free)
            .filter(|_| self.step.snap_cooldown == 0)
    }

    /// Retry the step so that junction `k`'s snap-off sits in the middle of a step.
    fn reject_snap(&mut self, planned: &PlannedStep, k: usize) {
        let js = self.sys.junction_state(k);
        let (q0, q1, d0) = (
            self.history.s[0][js],
            self.s_new[js],
            self.history.derivative[js],
        );
        let step = &mut self.step;
        step.snap_cooldown = SNAP_COOLDOWN;
        self.stats.rejected_steps += 1;
        self.last_accepted.restore(&mut self.state);
        step.h = match place_snap_step(step.t, planned.h, q0, q1, d0) {
            SnapStep::Centred(h) => h,
            SnapStep::Before { step: h, kink, max } => {
                step.snap_kink = Some((kink, max));
                h
            }
            SnapStep::Halve => quantize(0.5 * planned.h, self.tmax),
        }
        .max(self.delmin);
    }

    /// Accept the candidate point and plan the next step from its truncation bound `h_next`.
    fn accept(&mut self, planned: &PlannedStep, h_next: f64) {
        if !self.ringing.fell() {
            self.step.snap_cooldown = self.step.snap_cooldown.saturating_sub(1);
        }
        let (h, order) = (planned.h, self.step.order);
        let rang = self.engine.ringing_guard
            && planned.method == Method::Trapezoidal
            && order == 2
            && self.history.depth >= 3
            && self.ringing.rings(
                &(self.history).window_at(&self.s_new, &self.d_new, self.step.t + h, f64::INFINITY),
                &self.tolerances,
                h,
            );
        self.ringing.accept();
        let step = &mut self.step;
        step.restart = rang;
        step.t = match planned.at_breakpoint {
            true => step.next_bp.time,
            false => step.t + h,
        };
        self.stats.accepted_steps += 1;
        (self.history).accept(&mut self.s_new, &mut self.d_new, step.t);
        self.last_accepted.save(&self.state);
        step.h_prev = h;
        let restarts = planned.at_breakpoint && step.next_bp.restarts;
        if planned.at_breakpoint {
            step.next_bp = self.breakpoints.next_after(step.t);
        }
        if restarts {
            step.order = 1;
            step.left_span_cap = 0.1 * planned.h_free.min(step.next_bp.time - step.t);
            step.h = quantize(h_next.min(step.left_span_cap), self.tmax);
        } else {
            step.left_span_cap = f64::INFINITY;
            let planned_next = if step.restart {
                h_next * RESTART_STEP
            } else {
                h_next
            };
            step.h = quantize(planned_next, self.tmax);
            self.raise_order();
        }
        self.centre_on_snap(planned.at_breakpoint);
    }

    /// Raise the order from 1 to 2 when order 2 would allow a longer step.
    fn raise_order(&mut self) {
        let step = &mut self.step;
        if step.order == 1 && self.max_order == 2 && self.history.depth >= 3 {
            let window = self.history.accepted_window();
            let h2 = integrate::truncation_limit(
                self.options.method,
                2,
                &window,
                step.h_prev,
                &self.tolerances,
            );
            if h2 >= 1.05 * step.h_prev {
                step.order = 2;
                step.h = quantize(h2.min(2.0 * step.h_prev), self.tmax);
            }
        }
    }

    /// The step before a snap was accepted: centre the next one on the snap.
    fn centre_on_snap(&mut self, at_breakpoint: bool) {
        let step = &mut self.step;
        if let Some((kink, max)) = step.snap_kink.take() {
            let centred = 2.0 * (kink - step.t);
            if !at_breakpoint && step.order == 2 && centred > 0.0 && centred <= max * (1.0 + 1e-9) {
                step.h = centred;
            }
        }
    }
}
