//! The system's factorisations and solves: the LU of the whole system (DC, operating point)
//! or, in a transient with inductors, of the coupled unknowns left by the branch
//! elimination; factorisations of the linear part cached by step size; and the completion of
//! a solution (eliminated branch currents, series nodes).

use super::{LoadContext, System};
use crate::analysis::elimination::BranchElimination;
use crate::mna::{FactorKey, SparseLu};

impl System<'_> {
    /// Drop every cached numeric factorisation (the values changed).
    pub(super) fn forget_factorisations(&mut self) {
        self.lu.forget_factorisations();
        if let Some(e) = &mut self.elimination {
            e.lu().forget_factorisations();
        }
    }

    /// Forget what earlier runs taught the LUs (see [`SparseLu::restart`]).
    pub fn restart_lu(&mut self) {
        self.lu.restart();
        if let Some(e) = &mut self.elimination {
            e.lu().restart();
        }
    }

    /// The transient's eliminated branches, their conductances set for `ctx`'s step, when
    /// `ctx` is a transient step (a0 ≠ 0). Takes the field, not `self`, so that callers
    /// can borrow the value arrays beside it.
    pub(super) fn eliminating<'e>(
        elimination: &'e mut Option<BranchElimination>,
        ctx: &LoadContext,
    ) -> Option<&'e mut BranchElimination> {
        let a0 = ctx.coefficients.a0;
        let e = elimination.as_mut().filter(|_| a0 != 0.0)?;
        e.set_step(a0);
        Some(e)
    }

    /// Key of the linear part's matrix in this context.
    fn linear_key(ctx: &LoadContext) -> FactorKey {
        (ctx.coefficients.a0.to_bits(), ctx.gshunt.to_bits())
    }

    /// True when the LU holds (or has cached, and now activates) exactly the linear part for
    /// this context, with no junction stamps.
    pub(super) fn linear_factor_matches(&mut self, ctx: &LoadContext) -> bool {
        if self.ic_hold_active {
            return false;
        }
        let key = Self::linear_key(ctx);
        self.eliminated_active = false;
        match Self::eliminating(&mut self.elimination, ctx) {
            Some(e) => {
                let found = e.lu().activate(key);
                self.eliminated_active = found;
                found
            }
            None => self.lu.activate(key),
        }
    }

    /// Factor the assembled values with the LU for this context: the transient one (values
    /// gathered) in a transient step, else the full one. Kept under `key` when given.
    fn factor_values(
        &mut self,
        ctx: &LoadContext,
        key: Option<FactorKey>,
    ) -> Result<(), Option<usize>> {
        self.eliminated_active = false;
        let values = &self.values;
        let outcome = match Self::eliminating(&mut self.elimination, ctx) {
            Some(e) => e.factor(key, values).map(|_| true),
            None => match key {
                Some(key) => self.lu.factor_keyed(key, values),
                None => self.lu.factor(values),
            }
            .map(|_| false),
        };
        self.eliminated_active = outcome.map_err(|e| e.unknown)?;
        Ok(())
    }

    /// Factor the matrix assembled by [`load`](Self::load) (skipped when a linear circuit's
    /// matrix is unchanged) and solve in place: `rhs` becomes the new iterate.
    pub fn solve(&mut self, rhs: &mut [f64], ctx: &LoadContext) -> Result<(), Option<usize>> {
        let linear_only = self.is_linear() && !self.ic_hold_active;
        if linear_only {
            if !self.linear_factor_matches(ctx) {
                self.factor_values(ctx, Some(Self::linear_key(ctx)))?;
            }
        } else {
            self.factor_values(ctx, None)?;
        }
        self.solve_factored(rhs)
    }

    /// Voltages of the nodes eliminated in series R–L pairs, from their neighbours: the
    /// resistor carries the inductor's branch current.
    fn restore_series_nodes(&self, x: &mut [f64]) {
        for (&[node, across, branch], &drop) in self.series.unknowns.iter().zip(&self.series.drop) {
            x[node as usize] = x[across as usize] - drop * x[branch as usize];
        }
    }

    /// Make the LU hold the linear part only (junctions left out) for this context, from
    /// the cache when possible. Returns the key, and whether it had to refactor.
    pub fn factor_linear_part(
        &mut self,
        ctx: &LoadContext,
    ) -> Result<(FactorKey, bool), Option<usize>> {
        let key = Self::linear_key(ctx);
        if self.linear_factor_matches(ctx) {
            return Ok((key, false));
        }
        self.assemble_linear_matrix(ctx);
        self.factor_values(ctx, Some(key))?;
        Ok((key, true))
    }

    /// Solve with the current factorisation, in place.
    pub fn solve_factored(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        match self.active_elimination_mut() {
            // The branch currents are restored there, before the series nodes need them.
            Some(e) => e.solve(rhs),
            None => self.lu.solve(rhs),
        }
        .map_err(|e| e.unknown)?;
        self.restore_series_nodes(rhs);
        Ok(())
    }

    /// Solve with the current factorisation, in place, leaving what the linear part's
    /// solve does not produce to [`Self::complete_solution`]: in a transient, the inductor
    /// branch currents (entries from [`Self::solved_prefix`] on) and the series nodes.
    pub fn solve_linear_part(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        self.linear_part_lu().solve(rhs).map_err(|e| e.unknown)
    }

    /// [`Self::solve_linear_part`] of a time step's right-hand side (mostly non-zero),
    /// without the entry count and the finiteness check ([`SparseLu::solve_dense`]): the
    /// caller checks the solution.
    pub fn solve_linear_part_dense(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        self.linear_part_lu()
            .solve_dense(rhs)
            .map_err(|e| e.unknown)
    }

    /// The LU of the linear part: the transient one over the coupled unknowns while the
    /// inductor branches are eliminated, else the system's.
    fn linear_part_lu(&mut self) -> &mut SparseLu {
        match self.elimination.as_mut().filter(|_| self.eliminated_active) {
            Some(e) => e.lu(),
            None => &mut self.lu,
        }
    }

    /// The inductor branch elimination, while a transient step has it in force.
    fn active_elimination(&self) -> Option<&BranchElimination> {
        self.elimination.as_ref().filter(|_| self.eliminated_active)
    }

    fn active_elimination_mut(&mut self) -> Option<&mut BranchElimination> {
        self.elimination.as_mut().filter(|_| self.eliminated_active)
    }

    /// Where [`Self::solve_linear_part`]'s solution ends: the eliminated inductor branches
    /// follow (none outside a transient).
    pub fn solved_prefix(&self) -> usize {
        match self.active_elimination() {
            Some(e) => e.first_branch(),
            None => self.size,
        }
    }

    /// Complete a solution of [`Self::solve_linear_part`] (or a combination of such
    /// solutions): the inductor branch currents from the node voltages and the inductors'
    /// integration history, then the series nodes.
    pub fn complete_solution(&self, history: &[f64], x: &mut [f64]) {
        if let Some(e) = self.active_elimination() {
            e.restore_branches(&history[self.capacitors.len()..], x);
        }
        self.restore_series_nodes(x);
    }

    /// The pattern and values of the matrix last factored (after a transient step's
    /// factorisation, the transient one over the coupled unknowns only).
    pub fn factored_matrix(&self) -> (&crate::mna::Pattern, &[f64]) {
        match self.active_elimination() {
            Some(e) => e.matrix(),
            None => (self.lu.pattern(), &self.values),
        }
    }
}
