//! Inductor branch rows taken out of the transient matrix: the classic companion form.
//!
//! In a transient step (a0 > 0) an inductor's branch row, with the series resistor of
//! [`series`](super::series) folded in (R = 0 without one), reads
//!
//! ```text
//!   v_a − v_b − (R + a0·L)·i = hist
//!   ⇔  i = g·(v_a − v_b) − g·hist,      g = 1 / (R + a0·L)
//! ```
//!
//! so the inductor stamps a conductance g between `a` and `b` and a current source `g·hist`
//! (from `b` into `a`: `+g·hist` at `a`, `−g·hist` at `b` on the right-hand side), and the
//! branch unknown leaves the coupled system. It keeps its index with a lone unit diagonal and
//! `hist` on its right-hand side, so the solve returns `hist` there, and
//! `i = g·(v_a − v_b − hist)` is written after every solve — output vectors, the states, the
//! junction-space Newton's influence columns (the restoration is linear) and the convergence
//! test see the full MNA solution. (The junction-space Newton solves without it and writes
//! the currents once, into its final solution: [`BranchElimination::restore_branches`].)
//! The operating point (a0 = 0: the inductor a short) keeps the branch row.
//!
//! g is not affine in a0, so it is stamped when a step size's matrix is assembled (rare:
//! factorisations are cached per step size), over the constant + a0·reactive values. The
//! transient matrix is factored over its own, smaller pattern: the system's without the
//! branch unknowns and without the nodes of series R–L pairs (their unit diagonals stand
//! alone once the branch rows are gone), its values gathered from the system's array; its
//! solves read and write the coupled unknowns' entries of the system's vectors in place.

use super::storage::compact;
use super::system::{stamp_conductance, ConductanceSlots};
use crate::mna::{FactorKey, Pattern, Singular, SparseLu};

/// One inductor's element values and stamp slots.
#[derive(Debug, Clone)]
struct Element {
    /// Series resistance folded in (0 without a series resistor), Ω, and inductance, H.
    resistance: f64,
    inductance: f64,
    /// Value slots (system pattern) of the branch diagonal and of the conductance stamp.
    diagonal: usize,
    slots: ConductanceSlots,
}

/// Every inductor in companion form, and the LU of the transient matrix over the coupled
/// unknowns only.
#[derive(Debug)]
pub struct BranchElimination {
    elements: Vec<Element>,
    /// Per inductor: branch unknown and terminals (ground = the system size, whose
    /// right-hand-side and solution entries are zero), after series elimination; `u32`, as
    /// the per-step passes over them stream these from memory on large circuits.
    terminals: Vec<[u32; 3]>,
    /// Per inductor: g = 1/(R + a0·L) at the current a0.
    g: Vec<f64>,
    /// The a0 the conductances were computed for (NaN: none yet).
    a0: f64,
    lu: SparseLu,
    /// The lowest branch unknown (the pattern's size when there is none).
    first_branch: usize,
    /// The unknowns the LU solves for (system numbering, ascending): all but the branches
    /// and the series nodes, whose unit diagonals stand alone.
    coupled: Vec<usize>,
    /// For each value slot of the LU's pattern, the system slot it is gathered from.
    gather: Vec<usize>,
    values: Vec<f64>,
}

/// What [`BranchElimination::new`] needs to know of one inductor.
pub struct BranchSpec {
    pub branch: usize,
    pub a: usize,
    pub b: usize,
    pub diagonal: usize,
    pub slots: ConductanceSlots,
}

impl BranchElimination {
    /// The eliminated branches of `pattern` (the system's, with every conductance stamp
    /// reserved) and the nodes of series R–L pairs (`series_nodes`, lone unit diagonals),
    /// with the symbolic analysis of the transient pattern over the other unknowns.
    pub fn new(
        pattern: &Pattern,
        specs: Vec<BranchSpec>,
        series_nodes: &[usize],
    ) -> Result<Self, Singular> {
        let mut alone = vec![false; pattern.size()];
        specs.iter().for_each(|s| alone[s.branch] = true);
        series_nodes.iter().for_each(|&m| alone[m] = true);
        let coupled: Vec<usize> = (0..pattern.size()).filter(|&i| !alone[i]).collect();
        let (reduced, gather) = pattern.restricted(&coupled);
        let values = vec![0.0; reduced.values_len()];
        let first_branch = specs
            .iter()
            .map(|s| s.branch)
            .min()
            .unwrap_or(pattern.size());
        Ok(BranchElimination {
            first_branch,
            terminals: specs
                .iter()
                .map(|s| [s.branch, s.a, s.b].map(compact))
                .collect(),
            g: vec![0.0; specs.len()],
            elements: specs
                .into_iter()
                .map(|s| Element {
                    resistance: 0.0,
                    inductance: 0.0,
                    diagonal: s.diagonal,
                    slots: s.slots,
                })
                .collect(),
            a0: f64::NAN,
            lu: SparseLu::new_embedded(reduced, &coupled)?,
            coupled,
            gather,
            values,
        })
    }

    /// Set branch `k`'s series resistance and inductance (forgets the conductances; the
    /// caller forgets the factorisations).
    pub fn set_element(&mut self, k: usize, resistance: f64, inductance: f64) {
        self.elements[k].resistance = resistance;
        self.elements[k].inductance = inductance;
        self.a0 = f64::NAN;
    }

    /// Compute the conductances for `a0` (> 0) unless they are already.
    pub fn set_step(&mut self, a0: f64) {
        if a0.to_bits() == self.a0.to_bits() {
            return;
        }
        self.a0 = a0;
        for (g, e) in self.g.iter_mut().zip(&self.elements) {
            *g = 1.0 / (e.resistance + a0 * e.inductance);
        }
    }

    /// Turn the system's constant + a0·reactive values into the transient matrix: unit
    /// branch diagonals, the conductances stamped (the branch rows' and columns' other
    /// entries are not gathered).
    pub fn stamp(&self, values: &mut [f64]) {
        for (e, &g) in self.elements.iter().zip(&self.g) {
            values[e.diagonal] = 1.0;
            stamp_conductance(values, &e.slots, g);
        }
    }

    /// Right-hand side of the branches: `hist` on each branch row, `±g·hist` at its
    /// terminals (ground's entry is left for the caller to zero). `history[k]` is
    /// inductor k's.
    pub fn rhs(&self, history: &[f64], rhs: &mut [f64]) {
        for ((&[j, a, b], &g), &h) in self.terminals.iter().zip(&self.g).zip(history) {
            rhs[j as usize] = h;
            rhs[a as usize] += g * h;
            rhs[b as usize] -= g * h;
        }
    }

    /// Solve in place with the active factorisation (system numbering, ground sink last,
    /// left zero): the coupled unknowns through the LU (embedded in the system's vector),
    /// the branch entries left holding `hist`, then the branch currents restored from the
    /// node voltages. Series nodes are the caller's.
    pub fn solve(&mut self, rhs: &mut [f64]) -> Result<(), Singular> {
        self.lu.solve(rhs)?;
        for (&[j, a, b], &g) in self.terminals.iter().zip(&self.g) {
            let (j, a, b) = (j as usize, a as usize, b as usize);
            rhs[j] = g * (rhs[a] - rhs[b] - rhs[j]);
        }
        Ok(())
    }

    /// The branch currents of a solution `x` whose coupled unknowns are solved (their
    /// branch entries may hold anything): `i = g·(v_a − v_b − hist)`, `history[k]` being
    /// inductor k's, as [`Self::solve`] restores them.
    pub fn restore_branches(&self, history: &[f64], x: &mut [f64]) {
        for ((&[j, a, b], &g), &h) in self.terminals.iter().zip(&self.g).zip(history) {
            x[j as usize] = g * (x[a as usize] - x[b as usize] - h);
        }
    }

    /// The first branch unknown (the branches are the system's last unknowns, ground's
    /// sink aside).
    pub fn first_branch(&self) -> usize {
        self.first_branch
    }

    pub fn lu(&mut self) -> &mut SparseLu {
        &mut self.lu
    }

    /// Factor the transient matrix gathered from the system's `values` (kept under `key`
    /// when given).
    pub fn factor(&mut self, key: Option<FactorKey>, values: &[f64]) -> Result<(), Singular> {
        for (v, &slot) in self.values.iter_mut().zip(&self.gather) {
            *v = values[slot];
        }
        if let Some(sink) = self.values.last_mut() {
            *sink = 0.0;
        }
        let outcome = match key {
            Some(key) => self.lu.factor_keyed(key, &self.values),
            None => self.lu.factor(&self.values),
        };
        outcome.map_err(|e| Singular {
            unknown: e.unknown.map(|k| self.coupled[k]),
        })
    }

    /// The transient pattern (over the coupled unknowns) and the values last factored.
    pub fn matrix(&self) -> (&Pattern, &[f64]) {
        (self.lu.pattern(), &self.values)
    }
}
