//! Newton on the few unknowns that nonlinear elements read, for circuits that are linear
//! apart from them: two-terminal junctions (diodes, ideal diodes — the arterial deck's four
//! valves among hundreds of unknowns) and behavioural voltage sources (an elastance heart's
//! `V = E(t)·(v(vol) − V0)`, a Young–Tsai drop `V = Rv·Q + Kt·|Q|·Q`).
//!
//! A behavioural current source keeps the whole circuit on full Newton: on svZeroDSolver's
//! chamber_elastance_inductor case (tanh valves `I = f(v, v)` feeding an inductor) the
//! reduced solution differed from full Newton's by ~10⁻⁹ V at the valve nodes, within the
//! Newton tolerance but enough for the truncation-error control to collapse the step at a
//! valve closing (pinned by the zerod test `svzerod_cases_agree_with_their_references`;
//! `reduced_newton_steps_aside_for_behavioural_current_sources` in
//! tests/integration/engine.rs checks the rule).
//!
//! With the linear part `A` (resistors, sources, linear controlled sources, companion
//! conductances) factored once per step size, every nonlinear element reads *controls*
//! `c = Cᵀx` (a junction its voltage `x_a − x_b`, a behavioural source the unknowns of its
//! `v(…)`/`i(…)`) and injects its *output* `o(c)` through a column `P` (`e_a − e_b` for a
//! junction's current or a current output; `−e_j` for a voltage output on branch j), so MNA
//! reads `A·x = b − P·o(c)`. Writing `y = A⁻¹b`, `Z = A⁻¹P`, `S = CᵀZ` (m controls × p
//! outputs) and `w = Cᵀy`, the controls solve the small system
//!
//! ```text
//! F(c) = c + S·o(c) − w = 0,     J = I + S·D,   D = ∂o/∂c
//! ```
//!
//! (dense; `D` is diagonal for junctions, a junction's conductance, and holds a behavioural
//! source's gradient in its row), after which `x = y − Z·ô` with ô the outputs linearised at
//! the last evaluation — exactly the iterate full Newton would produce, at the cost of one
//! sparse solve per time step instead of one factorisation per iteration. In a transient `y`
//! and `x` are formed over the unknowns the linear part's solve produces only; the inductor
//! branch currents and the series nodes are completed once, from `x`
//! ([`System::complete_solution`]), not restored in `y` and carried through. Limiting and the
//! convergence test are those of [`newton`](super::newton): junction voltages limited and
//! tested as there; a behavioural source's controls tested as unknowns (RELTOL, VNTOL or
//! ABSTOL) and its value at the new controls within its tolerance of the last one. When `A`
//! alone is too ill-conditioned (a node held only by junctions and GMIN, visible as
//! `|y| ≫ |x|`), or when the reconstructed `x` does not reproduce the solved controls within
//! the convergence tolerance (the rounding error of `y`, up to cond(A)·ε·|y|, survives the
//! cancellation in `y − Z·ô`: a node fed only by a large inductor and junctions, where a
//! short step makes `a0·L` huge, can lose 2·10⁻⁵ V, which a diffusion capacitance `a0·C` of
//! 10⁴ S turns into a spurious 0.3 A: `netlists/regress_inductor_fed_diode.cir`), the caller
//! falls back to full Newton.

use super::newton::{NewtonFailure, NewtonState};
use super::stamps::behavioural::Tolerances;
use super::system::{LoadContext, System};
use super::wide;
use crate::circuit::{Output, SimOptions};
use crate::mna::FactorKey;
use nalgebra::{DMatrix, DVector};

/// More controls than this and the dense m×m work per iteration outgrows a full
/// factorisation (m² against the sparse LU's fill); no test depends on the exact value
/// (`reduced_newton_steps_aside_for_too_many_controls` checks the step aside).
pub const MAX_CONTROLS: usize = 24;

/// Influence matrices kept, one per cached linear factorisation.
const INFLUENCE_CACHE: usize = crate::mna::CACHED_FACTORS;

/// Iteration limit in the reduced space (each iteration costs microseconds).
const REDUCED_ITERATIONS: usize = 50;

/// Passes of the lagged sources' fixed-point iteration before full Newton takes the step.
const LAGGED_PASSES: usize = 8;

/// Solves left to full Newton after the lagged iteration failed, before it is tried again
/// (a circuit where it diverges, such as `reduced_newton_lags_sources_beyond_the_dense_space`'s
/// drops between capacitors at short steps, would otherwise pay for the failed passes at
/// every step).
const LAGGED_COOLDOWN: usize = 64;

/// Largest mismatch between the reconstructed and the solved controls, as a fraction of the
/// convergence tolerance.
const RECONSTRUCT_FRACTION: f64 = 1e-3;

/// Why the reduced solve gave up.
#[derive(Debug, Clone, PartialEq)]
pub enum ReducedFailure {
    /// Use full Newton for this step (conditioning or a singular linear part).
    Fallback,
    Newton(NewtonFailure),
}

/// Z and S of one linear-part factorisation.
#[derive(Debug, Clone)]
struct Influence {
    /// The factorisation's key (`None`: not computed, or left half-computed by a failure).
    key: Option<FactorKey>,
    /// Z, column-major (size + 1) × p, ground entries 0.
    z: Vec<f64>,
    /// S, m × p.
    s: DMatrix<f64>,
    last_used: u64,
}

/// The behavioural sources' part of the reduced space: controls `junctions..m`, outputs
/// `junctions..p`, in the order of `System::behavioural.nonlinear`.
#[derive(Debug, Clone, Default)]
struct Behavioural {
    /// First control of each source (its controls are consecutive).
    first: Vec<usize>,
    /// The unknown each of their controls reads (ground = the system size).
    unknowns: Vec<usize>,
    /// Whether a control reads a branch current (ABSTOL) rather than a voltage (VNTOL).
    reads_current: Vec<bool>,
    /// Control values at the last evaluation, the values there, and the gradients (one
    /// entry per control).
    at: Vec<f64>,
    value: Vec<f64>,
    gradient: Vec<f64>,
}

/// Behavioural voltage sources held at a value during each linear solve, the value then
/// updated from the solution (a fixed-point iteration around the junction-space Newton),
/// when there are more of them than the dense space takes: a drop `V = f(Q)` in series with
/// a branch converges in one or two passes while `|∂f/∂Q|` is small beside the impedance of
/// the branch; a pass that does not settle within [`LAGGED_PASSES`] hands the step to full
/// Newton.
#[derive(Debug, Clone, Default)]
struct Lagged {
    /// Whether the behavioural sources are lagged (else they are in the dense space).
    active: bool,
    /// Each source's value in the last solve.
    value: Vec<f64>,
    /// One source's control values (sized for the most controls of any).
    controls: Vec<f64>,
    /// The last two settled solves, earlier first: their times and values, from which
    /// the next solve's values are extrapolated.
    settled: [(f64, Vec<f64>); 2],
    settled_count: usize,
    /// Solves still left to full Newton after a failure ([`LAGGED_COOLDOWN`]).
    cooldown: usize,
}

impl Lagged {
    /// Start a solve at `time` from the values extrapolated linearly through the last two
    /// settled solves before it; false when there are not two (the caller evaluates the
    /// sources at the starting point instead).
    fn predict(&mut self, time: f64) -> bool {
        while self.settled_count > 0 && self.settled[self.settled_count - 1].0 >= time {
            self.settled_count -= 1;
        }
        if self.settled_count < 2 {
            return false;
        }
        let [(t1, v1), (t2, v2)] = &self.settled;
        let ratio = (time - t2) / (t2 - t1);
        for ((v, &a), &b) in self.value.iter_mut().zip(v1).zip(v2) {
            *v = b + (b - a) * ratio;
        }
        true
    }

    /// Keep the values of a solve at `time` that settled.
    fn record(&mut self, time: f64) {
        if self.settled_count == 2 {
            self.settled.swap(0, 1);
            self.settled_count = 1;
        }
        let slot = &mut self.settled[self.settled_count];
        slot.0 = time;
        slot.1.clone_from(&self.value);
        self.settled_count += 1;
    }
}

/// Workspace of the reduced Newton, sized once.
#[derive(Debug, Clone)]
pub struct ReducedNewton {
    /// Controls (rows of S): the junctions' first, then the behavioural sources'.
    m: usize,
    /// Outputs (columns of S and Z): one per junction, then one per behavioural source.
    p: usize,
    junctions: usize,
    /// Z = A⁻¹·P and S = CᵀZ per linear-part factorisation (at most as many as the LU
    /// caches), each kept in place; `active` is the one the current step uses.
    influence: Vec<Influence>,
    active: usize,
    /// Counts selections, for least-recently-used replacement.
    clock: u64,
    y: Vec<f64>,
    w: DVector<f64>,
    jacobian: DMatrix<f64>,
    residual: DVector<f64>,
    current: Vec<f64>,
    conductance: Vec<f64>,
    static_conductance: Vec<f64>,
    /// The voltage `current`, `conductance` and `static_conductance` were evaluated at, per
    /// junction (NaN: none yet). A static junction (see
    /// [`Junction::is_static`](super::stamps::junction::Junction::is_static)) asked again at
    /// the same voltage — every step's first iteration starts where the last one's final
    /// load was — reuses them instead of evaluating its exponential again.
    evaluated_at: Vec<f64>,
    is_static: Vec<bool>,
    behavioural: Behavioural,
    /// Behavioural voltage sources too many for the dense space, iterated as fixed sources.
    lagged: Lagged,
    /// ô: the outputs linearised at the last evaluation, at the final controls.
    corrected: Vec<f64>,
    candidate: Vec<f64>,
}

impl ReducedNewton {
    /// A workspace for `sys`, or `None` when the circuit has no nonlinear element or too
    /// many controls.
    pub fn new(sys: &System) -> Option<Self> {
        let junctions = sys.junction_count();
        let sources = &sys.behavioural.nonlinear;
        let reads_current = |u: &usize| *u >= sys.branch_base && *u < sys.size;
        if sources.iter().any(|b| b.output == Output::Current) {
            return None;
        }
        let mut behavioural = Behavioural::default();
        for b in sources {
            behavioural
                .first
                .push(junctions + behavioural.unknowns.len());
            for &u in b.control_unknowns() {
                behavioural.unknowns.push(u);
                behavioural.reads_current.push(reads_current(&u));
            }
        }
        let mut lagged = Lagged::default();
        if junctions + behavioural.unknowns.len() > MAX_CONTROLS {
            lagged = Lagged {
                active: true,
                value: vec![0.0; sources.len()],
                settled: [
                    (0.0, vec![0.0; sources.len()]),
                    (0.0, vec![0.0; sources.len()]),
                ],
                settled_count: 0,
                cooldown: 0,
                controls: Vec::with_capacity(
                    (sources.iter().map(|b| b.control_unknowns().len()))
                        .max()
                        .unwrap_or(0),
                ),
            };
            behavioural = Behavioural::default();
        }
        let m = junctions + behavioural.unknowns.len();
        let p = junctions + behavioural.first.len();
        if (p == 0 && !lagged.active) || m > MAX_CONTROLS {
            return None;
        }
        behavioural.at = vec![0.0; m - junctions];
        behavioural.gradient = vec![0.0; m - junctions];
        behavioural.value = vec![0.0; sources.len()];
        let n = sys.size + 1;
        Some(ReducedNewton {
            m,
            p,
            junctions,
            influence: Vec::new(),
            active: 0,
            clock: 0,
            y: vec![0.0; n],
            w: DVector::zeros(m),
            jacobian: DMatrix::zeros(m, m),
            residual: DVector::zeros(m),
            current: vec![0.0; junctions],
            conductance: vec![0.0; junctions],
            static_conductance: vec![0.0; junctions],
            evaluated_at: vec![f64::NAN; junctions],
            is_static: (0..junctions)
                .map(|k| sys.junction(k).is_static())
                .collect(),
            behavioural,
            lagged,
            corrected: vec![0.0; p],
            candidate: Vec::with_capacity(m),
        })
    }

    /// Control `c`'s pair of unknowns (`x_pos − x_neg`).
    fn control(&self, sys: &System, c: usize) -> (usize, usize) {
        match c.checked_sub(self.junctions) {
            None => {
                let t = sys.junction(c).terminals();
                (t.a, t.b)
            }
            Some(i) => (self.behavioural.unknowns[i], sys.size),
        }
    }

    /// Output `o`'s injection pair (`P` column `e_a − e_b`).
    fn output(&self, sys: &System, o: usize) -> (usize, usize) {
        match o.checked_sub(self.junctions) {
            None => {
                let t = sys.junction(o).terminals();
                (t.a, t.b)
            }
            Some(e) => sys.behavioural.nonlinear[e].injection(sys.size),
        }
    }

    /// Compute Z and S for the factorisation now active in the LU into entry `slot`
    /// (filled in place), keeping them under `key`.
    fn compute_influence(
        &mut self,
        sys: &mut System,
        key: FactorKey,
        slot: usize,
    ) -> Result<(), ReducedFailure> {
        let n = sys.size + 1;
        let pairs: Vec<(usize, usize)> = (0..self.p).map(|o| self.output(sys, o)).collect();
        let controls: Vec<(usize, usize)> = (0..self.m).map(|c| self.control(sys, c)).collect();
        let entry = &mut self.influence[slot];
        // Not valid until the columns are all solved.
        entry.key = None;
        entry.z.resize(n * self.p, 0.0);
        for (o, &(a, b)) in pairs.iter().enumerate() {
            let column = &mut entry.z[o * n..(o + 1) * n];
            column.iter_mut().for_each(|v| *v = 0.0);
            column[a] += 1.0;
            column[b] -= 1.0;
            column[sys.size] = 0.0;
            // Only the entries the linear solve produces are read (`reconstruct`).
            sys.solve_linear_part(column)
                .map_err(|_| ReducedFailure::Fallback)?;
        }
        for (c, &(pos, neg)) in controls.iter().enumerate() {
            for o in 0..self.p {
                let column = &entry.z[o * n..(o + 1) * n];
                entry.s[(c, o)] = column[pos] - column[neg];
            }
        }
        entry.key = Some(key);
        Ok(())
    }

    /// Make the influence matrices of `key` the active ones, computing them when they are
    /// not kept or the factorisation under `key` was just `refactored`. Entries stay where
    /// they are (a new one takes a free or the least recently used place), so switching
    /// between step sizes moves no memory.
    fn select_influence(
        &mut self,
        sys: &mut System,
        key: FactorKey,
        refactored: bool,
    ) -> Result<(), ReducedFailure> {
        self.clock += 1;
        let found = match self.influence.get(self.active) {
            Some(e) if e.key == Some(key) => Some(self.active),
            _ => self.influence.iter().position(|e| e.key == Some(key)),
        };
        let slot = match found {
            Some(slot) => slot,
            None if self.influence.len() < INFLUENCE_CACHE => {
                self.influence.push(Influence {
                    key: None,
                    z: Vec::new(),
                    s: DMatrix::zeros(self.m, self.p),
                    last_used: 0,
                });
                self.influence.len() - 1
            }
            None => self
                .influence
                .iter()
                .enumerate()
                .min_by_key(|(_, e)| (e.key.is_some(), e.last_used))
                .map(|(i, _)| i)
                .ok_or(ReducedFailure::Fallback)?,
        };
        self.active = slot;
        self.influence[slot].last_used = self.clock;
        if refactored || found.is_none() {
            self.compute_influence(sys, key, slot)?;
        }
        Ok(())
    }

    /// Solve one time point into `state.x`; returns the iterations spent.
    pub fn solve(
        &mut self,
        sys: &mut System,
        state: &mut NewtonState,
        ctx: &LoadContext,
        options: &SimOptions,
    ) -> Result<usize, ReducedFailure> {
        let (key, refactored) = sys
            .factor_linear_part(ctx)
            .map_err(|_| ReducedFailure::Fallback)?;
        self.select_influence(sys, key, refactored)?;
        if !self.lagged.active {
            return self.solve_dense(sys, state, ctx, options);
        }
        if self.lagged.cooldown > 0 {
            self.lagged.cooldown -= 1;
            return Err(ReducedFailure::Fallback);
        }
        let result = self.solve_lagged(sys, state, ctx, options);
        if result == Err(ReducedFailure::Fallback) {
            self.lagged.cooldown = LAGGED_COOLDOWN;
        }
        result
    }

    /// The fixed-point iteration of the lagged sources around the junction-space Newton;
    /// `Fallback` when it does not settle, or when a pass moves the values further than the
    /// one before (diverging).
    fn solve_lagged(
        &mut self,
        sys: &mut System,
        state: &mut NewtonState,
        ctx: &LoadContext,
        options: &SimOptions,
    ) -> Result<usize, ReducedFailure> {
        let time = ctx.time;
        if !self.lagged.predict(time) {
            self.update_lagged(sys, &state.x, time, options)?;
        }
        let (mut spent, mut last_move) = (0, f64::INFINITY);
        for _ in 0..LAGGED_PASSES {
            spent += self.solve_dense(sys, state, ctx, options)?;
            let moved = self.update_lagged(sys, &state.x, time, options)?;
            if moved <= 1.0 {
                self.lagged.record(time);
                return Ok(spent);
            }
            if moved >= last_move {
                break;
            }
            last_move = moved;
        }
        Err(ReducedFailure::Fallback)
    }

    /// Evaluate every lagged source at `x` into [`Lagged::value`]; returns the largest
    /// change, in convergence tolerances (settled when at most 1). A value the expression
    /// cannot take there hands the step to full Newton, which starts again from the step's
    /// starting point.
    fn update_lagged(
        &mut self,
        sys: &mut System,
        x: &[f64],
        time: f64,
        options: &SimOptions,
    ) -> Result<f64, ReducedFailure> {
        let tol = Tolerances::of(options);
        let lagged = &mut self.lagged;
        let mut moved = 0.0f64;
        for (source, old) in (sys.behavioural.nonlinear.iter_mut()).zip(&mut lagged.value) {
            lagged.controls.clear();
            lagged
                .controls
                .extend(source.control_unknowns().iter().map(|&u| x[u]));
            let new =
                (source.value_at(&lagged.controls, time)).map_err(|_| ReducedFailure::Fallback)?;
            if !new.is_finite() {
                return Err(ReducedFailure::Fallback);
            }
            moved = moved.max((new - *old).abs() / source.value_tolerance(*old, new, &tol));
            *old = new;
        }
        Ok(moved)
    }

    /// The junction-space Newton at the current factorisation, the lagged sources (if any)
    /// held at their values.
    // `k` indexes several parallel per-junction arrays at once.
    #[allow(clippy::needless_range_loop)]
    fn solve_dense(
        &mut self,
        sys: &mut System,
        state: &mut NewtonState,
        ctx: &LoadContext,
        options: &SimOptions,
    ) -> Result<usize, ReducedFailure> {
        sys.linear_rhs(ctx, &state.history, &mut self.y)
            .map_err(|fault| ReducedFailure::Newton(NewtonFailure::Domain(fault)))?;
        if self.lagged.active {
            let sources = sys.behavioural.nonlinear.iter();
            for (source, &value) in sources.zip(&self.lagged.value) {
                let (a, b) = source.injection(sys.size);
                self.y[a] -= value;
                self.y[b] += value;
            }
            self.y[sys.size] = 0.0;
        }
        // The controls are coupled unknowns: the branch currents and series nodes are
        // completed once, on the final solution. The reconstruction checks that the
        // solution is finite (`sane_scale`).
        sys.solve_linear_part_dense(&mut self.y)
            .map_err(|_| ReducedFailure::Fallback)?;
        for c in 0..self.m {
            let (pos, neg) = self.control(sys, c);
            self.w[c] = self.y[pos] - self.y[neg];
        }
        let a0 = ctx.coefficients.a0;
        let mj = self.junctions;
        let mut candidate = std::mem::take(&mut self.candidate);
        candidate.clear();
        candidate.extend_from_slice(&state.junctions.vd);
        candidate.extend(self.behavioural.unknowns.iter().map(|&u| state.x[u]));
        let mut culprit = None;
        for iteration in 0..REDUCED_ITERATIONS {
            let mut limited = false;
            for k in 0..mj {
                let (vd, was_limited) =
                    (sys.junction(k)).limit(candidate[k], state.junctions.vd[k], false);
                limited |= was_limited && iteration > 0;
                let known = self.is_static[k] && vd.to_bits() == self.evaluated_at[k].to_bits();
                if !known {
                    let j = sys.junction_current(k, vd, a0, &state.history);
                    self.current[k] = j.current;
                    self.conductance[k] = j.conductance;
                    self.static_conductance[k] = j.static_conductance;
                    self.evaluated_at[k] = vd;
                }
                state.junctions.vd[k] = vd;
                state.junctions.current[k] = self.current[k];
                state.junctions.conductance[k] = self.conductance[k];
                state.junctions.static_conductance[k] = self.static_conductance[k];
            }
            self.evaluate_behavioural(sys, &candidate[mj..], ctx.time)?;
            self.assemble(state);
            if !solve_dense_in_place(self.jacobian.as_mut_slice(), self.residual.as_mut_slice()) {
                return Err(ReducedFailure::Fallback);
            }
            let step = &self.residual;
            let mut converged = iteration > 0 && !limited;
            for k in 0..mj {
                let old = state.junctions.vd[k];
                let new = old + step[k];
                candidate[k] = new;
                if converged {
                    let id = state.junctions.current[k];
                    let predicted = id + state.junctions.conductance[k] * step[k];
                    let v_ok =
                        step[k].abs() <= options.reltol * new.abs().max(old.abs()) + options.vntol;
                    let i_ok = (predicted - id).abs()
                        <= options.reltol * predicted.abs().max(id.abs()) + options.abstol;
                    if !(v_ok && i_ok) {
                        converged = false;
                        culprit = Some(sys.junction(k).name().to_string());
                    }
                }
            }
            for c in mj..self.m {
                let old = self.behavioural.at[c - mj];
                let new = old + step[c];
                candidate[c] = new;
                let floor = match self.behavioural.reads_current[c - mj] {
                    true => options.abstol,
                    false => options.vntol,
                };
                if converged && step[c].abs() > options.reltol * new.abs().max(old.abs()) + floor {
                    converged = false;
                }
            }
            if converged {
                if let Some(name) = self.unsettled_source(sys, &candidate[mj..], ctx.time, options)
                {
                    culprit = Some(name);
                    continue;
                }
                let result = self.reconstruct(sys, state, &candidate, options);
                self.candidate = candidate;
                return result.map(|_| iteration + 1);
            }
        }
        self.candidate = candidate;
        Err(ReducedFailure::Newton(NewtonFailure::NoConvergence {
            culprit,
        }))
    }

    /// Evaluate every behavioural source at the controls `at` (its values and gradients
    /// into the workspace).
    fn evaluate_behavioural(
        &mut self,
        sys: &mut System,
        at: &[f64],
        time: f64,
    ) -> Result<(), ReducedFailure> {
        let b = &mut self.behavioural;
        b.at.copy_from_slice(at);
        let mj = self.junctions;
        let sources = sys.behavioural.nonlinear.iter_mut().take(b.first.len());
        for (e, source) in sources.enumerate() {
            let start = b.first[e] - mj;
            let end = b.first.get(e + 1).map_or(b.at.len(), |&f| f - mj);
            let value = source.eval_at(&b.at[start..end], time, &mut b.gradient[start..end]);
            b.value[e] = value.map_err(|f| ReducedFailure::Newton(NewtonFailure::Domain(f)))?;
        }
        Ok(())
    }

    /// The Newton system `J·Δ = −F`, `F = c + S·o − w`, `J = I + S·D`, over the column-major
    /// storage as plain slices (nalgebra's checked indexing through `self` would reload every
    /// field on every entry).
    #[allow(clippy::needless_range_loop)]
    fn assemble(&mut self, state: &NewtonState) {
        let (m, mj) = (self.m, self.junctions);
        let s = self.influence[self.active].s.as_slice();
        let (jacobian, residual) = (self.jacobian.as_mut_slice(), self.residual.as_mut_slice());
        let (w, current, conductance) = (self.w.as_slice(), &self.current, &self.conductance);
        let b = &self.behavioural;
        for j in 0..m {
            let mut f = match j < mj {
                true => state.junctions.vd[j],
                false => b.at[j - mj],
            } - w[j];
            for k in 0..mj {
                let s_jk = s[k * m + j];
                f += s_jk * current[k];
                jacobian[k * m + j] = s_jk * conductance[k];
            }
            for (e, &first) in b.first.iter().enumerate() {
                let s_jo = s[(mj + e) * m + j];
                f += s_jo * b.value[e];
                let end = b.first.get(e + 1).copied().unwrap_or(m);
                for c in first..end {
                    jacobian[c * m + j] = s_jo * b.gradient[c - mj];
                }
            }
            jacobian[j * m + j] += 1.0;
            residual[j] = -f;
        }
    }

    /// The first behavioural source whose value at the candidate controls `at` is not
    /// within its tolerance of its value at the last evaluation (ngspice's test).
    fn unsettled_source(
        &self,
        sys: &mut System,
        at: &[f64],
        time: f64,
        options: &SimOptions,
    ) -> Option<String> {
        let tol = Tolerances::of(options);
        let (b, mj) = (&self.behavioural, self.junctions);
        let sources = sys.behavioural.nonlinear.iter_mut().take(b.first.len());
        for (e, source) in sources.enumerate() {
            let start = b.first[e] - mj;
            let end = b.first.get(e + 1).map_or(b.at.len(), |&f| f - mj);
            let old = b.value[e];
            let settled = match source.value_at(&at[start..end], time) {
                Ok(new) => (new - old).abs() <= source.value_tolerance(old, new, &tol),
                Err(_) => false,
            };
            if !settled {
                return Some(source.name.clone());
            }
        }
        None
    }

    /// x = y − Z·ô, ô linearised at the last evaluation and evaluated at the final controls;
    /// `Fallback` when `x` is not accurate enough (see the module docs).
    #[allow(clippy::needless_range_loop)]
    fn reconstruct(
        &mut self,
        sys: &System,
        state: &mut NewtonState,
        final_controls: &[f64],
        options: &SimOptions,
    ) -> Result<(), ReducedFailure> {
        let (mj, b) = (self.junctions, &self.behavioural);
        for k in 0..mj {
            self.corrected[k] =
                self.current[k] + self.conductance[k] * (final_controls[k] - state.junctions.vd[k]);
        }
        for (e, &first) in b.first.iter().enumerate() {
            let end = b.first.get(e + 1).copied().unwrap_or(self.m);
            let shift: f64 = (first..end)
                .map(|c| b.gradient[c - mj] * (final_controls[c] - b.at[c - mj]))
                .sum();
            self.corrected[mj + e] = b.value[e] + shift;
        }
        // x = y − Σₒ zₒ·ôₒ over what the linear solve produced (wide vectors where the
        // processor has them), then the branch currents and series nodes from it.
        let (z, y, corrected) = (&self.influence[self.active].z, &self.y, &self.corrected);
        let solved = sys.solved_prefix();
        wide::run(
            #[inline(always)]
            || subtract_columns(&mut state.x[..solved], &y[..solved], z, y.len(), corrected),
        );
        state.x[sys.size] = 0.0;
        sys.complete_solution(&state.history, &mut state.x);
        let sane = wide::run(
            #[inline(always)]
            || sane_scale(&state.x[..solved], &y[..solved]),
        );
        if !sane {
            return Err(ReducedFailure::Fallback);
        }
        for k in 0..mj {
            let t = sys.junction(k).terminals();
            let mismatch = state.x[t.a] - state.x[t.b] - final_controls[k];
            let v_tol =
                RECONSTRUCT_FRACTION * (options.reltol * final_controls[k].abs() + options.vntol);
            let i_tol =
                RECONSTRUCT_FRACTION * (options.reltol * self.current[k].abs() + options.abstol);
            if mismatch.abs() > v_tol || (self.conductance[k] * mismatch).abs() > i_tol {
                return Err(ReducedFailure::Fallback);
            }
        }
        for c in mj..self.m {
            let i = c - mj;
            let mismatch = state.x[b.unknowns[i]] - final_controls[c];
            let floor = match b.reads_current[i] {
                true => options.abstol,
                false => options.vntol,
            };
            let tol = RECONSTRUCT_FRACTION * (options.reltol * final_controls[c].abs() + floor);
            if mismatch.abs() > tol {
                return Err(ReducedFailure::Fallback);
            }
        }
        Ok(())
    }
}

/// `x = y − Σₖ zₖ·iₖ` over the first `y.len()` entries of the columns `zₖ` of `z` (column
/// k starts at `k·stride`), four columns per pass (each entry still subtracts them in order
/// k = 0, 1, …: the same rounding as one column per pass, less traffic on x); the first
/// pass reads y (no copy of y into x first), the later ones x. Always inlined, so that it
/// is compiled with its caller's wide vectors.
#[inline(always)]
fn subtract_columns(x: &mut [f64], y: &[f64], z: &[f64], stride: usize, i: &[f64]) {
    let n = y.len();
    let m = i.len();
    let columns = |k: usize| {
        let column = |c: usize| &z[(k + c) * stride..(k + c) * stride + n];
        column(0)
            .iter()
            .zip(column(1))
            .zip(column(2))
            .zip(column(3))
    };
    let minus = |x: f64, (((z0, z1), z2), z3): Zs, i: &[f64]| {
        x - z0 * i[0] - z1 * i[1] - z2 * i[2] - z3 * i[3]
    };
    let mut k = 0;
    if m >= 4 {
        let i = &i[..4];
        for ((x, &y), zs) in x.iter_mut().zip(y).zip(columns(0)) {
            *x = minus(y, zs, i);
        }
        k = 4;
    } else {
        x.copy_from_slice(y);
    }
    while k + 4 <= m {
        let i = &i[k..k + 4];
        for (x, zs) in x.iter_mut().zip(columns(k)) {
            *x = minus(*x, zs, i);
        }
        k += 4;
    }
    for (k, &ik) in i.iter().enumerate().skip(k) {
        for (x, z) in x.iter_mut().zip(&z[k * stride..k * stride + n]) {
            *x -= z * ik;
        }
    }
}

/// Four entries of a block of Z columns, one per column.
type Zs<'a> = (((&'a f64, &'a f64), &'a f64), &'a f64);

/// Whether `x` is finite and `y` not vastly larger (`max |y| ≤ 10⁹·(max |x| + 1)`: else
/// `y − Z·î` cancelled, see the module docs). Four lanes of maxima and of a NaN probe
/// (`Σ |x|·0` is NaN exactly when some x is not finite) over fixed-size blocks, so that it
/// vectorises (`f64::max`, a boolean flag and a sequential float sum do not). Always
/// inlined, so that it is compiled with its caller's wide vectors.
#[inline(always)]
fn sane_scale(x: &[f64], y: &[f64]) -> bool {
    let (mut scale_x, mut scale_y, mut probe) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let ((xs, x_tail), (ys, y_tail)) = (x.as_chunks::<4>(), y.as_chunks::<4>());
    let larger = |a: f64, b: f64| if a > b { a } else { b };
    for (xs, ys) in xs.iter().zip(ys) {
        for l in 0..4 {
            let a = xs[l].abs();
            scale_x[l] = larger(a, scale_x[l]);
            scale_y[l] = larger(ys[l].abs(), scale_y[l]);
            probe[l] += a * 0.0;
        }
    }
    for (a, b) in x_tail.iter().zip(y_tail) {
        let a = a.abs();
        scale_x[0] = larger(a, scale_x[0]);
        scale_y[0] = larger(b.abs(), scale_y[0]);
        probe[0] += a * 0.0;
    }
    let largest = |s: [f64; 4]| s.iter().fold(0.0f64, |m, &v| larger(v, m));
    let finite = probe.iter().sum::<f64>() == 0.0;
    finite && largest(scale_y) <= 1e9 * (largest(scale_x) + 1.0)
}

/// Gaussian elimination with partial pivoting, in place: `b` becomes the solution of
/// `a·x = b`, `a` being m×m column-major (m = `b.len()`). False when singular or not finite.
///
/// One division a column (the pivot's reciprocal, kept on the diagonal for the back
/// substitution) rather than one an entry eliminated: the divisions, each waiting for the
/// one before, would be most of the junction-space iteration's own time.
fn solve_dense_in_place(a: &mut [f64], b: &mut [f64]) -> bool {
    let m = b.len();
    let at = |row: usize, col: usize| col * m + row;
    for col in 0..m {
        // The largest entry in the column (a NaN is never larger: it fails below, as its
        // row or the solution turns out not finite).
        let (mut pivot, mut largest) = (col, a[at(col, col)].abs());
        for row in col + 1..m {
            let v = a[at(row, col)].abs();
            if v > largest {
                (pivot, largest) = (row, v);
            }
        }
        let p = a[at(pivot, col)];
        if p == 0.0 || !p.is_finite() {
            return false;
        }
        if pivot != col {
            // Columns before `col` are eliminated and no longer read.
            for k in col..m {
                a.swap(at(pivot, k), at(col, k));
            }
            b.swap(pivot, col);
        }
        let reciprocal = 1.0 / p;
        for row in col + 1..m {
            let factor = a[at(row, col)] * reciprocal;
            if factor != 0.0 {
                for k in col + 1..m {
                    a[at(row, k)] -= factor * a[at(col, k)];
                }
                b[row] -= factor * b[col];
            }
        }
        a[at(col, col)] = reciprocal;
    }
    for col in (0..m).rev() {
        let mut v = b[col];
        for k in col + 1..m {
            v -= a[at(col, k)] * b[k];
        }
        b[col] = v * a[at(col, col)];
    }
    b.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_solver_matches_nalgebra() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0]);
        let b = DVector::from_row_slice(&[1.0, 2.0, 3.0]);
        let expect = a.clone().lu().solve(&b).unwrap();
        let (mut a2, mut b2) = (a, b);
        assert!(solve_dense_in_place(a2.as_mut_slice(), b2.as_mut_slice()));
        assert!((b2 - expect).norm() < 1e-12);
    }

    #[test]
    fn dense_solver_matches_nalgebra_on_random_systems_that_need_pivoting() {
        let mut rng = crate::mna::tests::Rng(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.next() - 0.5;
        for m in 1..=8 {
            // A small diagonal, so that rows must be exchanged.
            let a = DMatrix::from_fn(m, m, |i, j| if i == j { 1e-3 * next() } else { next() });
            let b = DVector::from_fn(m, |_, _| next());
            let expect = a.clone().lu().solve(&b).unwrap();
            let (mut a2, mut b2) = (a, b);
            assert!(solve_dense_in_place(a2.as_mut_slice(), b2.as_mut_slice()));
            assert!(
                (&b2 - &expect).norm() < 1e-9 * expect.norm().max(1.0),
                "m = {m}"
            );
        }
    }

    #[test]
    fn dense_solver_reports_singular_and_not_finite_systems() {
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        let mut b = DVector::from_row_slice(&[1.0, 1.0]);
        assert!(!solve_dense_in_place(
            singular.clone().as_mut_slice(),
            b.as_mut_slice()
        ));
        for bad in [f64::NAN, f64::INFINITY] {
            let mut a = DMatrix::from_row_slice(2, 2, &[1.0, bad, 0.5, 1.0]);
            let mut b = DVector::from_row_slice(&[1.0, 1.0]);
            assert!(
                !solve_dense_in_place(a.as_mut_slice(), b.as_mut_slice()),
                "{bad}"
            );
        }
    }
}
