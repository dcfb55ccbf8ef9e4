//! The sparse LU bound to one pattern, with a small cache of keyed factorisations.
//!
//! A factorisation is first tried as a refactorisation over the elimination structure of the
//! latest pivoting one (same row pivots and fill pattern: no graph search, no pivot search;
//! see [`Factors::refactor`]). When a pivot has become too small, or there is no structure
//! yet, faer's simplicial LU factors with partial pivoting and its pivots and pattern become
//! the new structure. Factorisations kept in the cache share their structure.

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch, SimplicialLu,
};
use faer::sparse::linalg::LuError;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

use super::factors::{Factors, RawFactor, Structure};
use super::ordering::{self, Ordering};
use super::scalar::{PivotScalar, Scalar};
use super::Pattern;

/// The LU factorisation failed: the matrix is singular at (permuted) pivot `unknown`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Singular {
    /// Unknown (column) at which no usable pivot was found, when known.
    pub unknown: Option<usize>,
}

/// Identifies a matrix whose factorisation may be reused (e.g. the linear part at one step
/// size): callers derive it from everything the values depend on.
pub type FactorKey = (u64, u64);

/// How many keyed factorisations are kept at most (least recently used is replaced): enough
/// for every rung of the step-size ladder at both integration orders and for the landing
/// steps onto a periodic source's breakpoints (the arterial deck's heartbeat: about 80
/// distinct ones) …
pub const CACHED_FACTORS: usize = 128;

/// … unless their L and U together would hold more values than this (≈ 64 MB), as for very
/// large circuits, where fewer are kept.
const CACHE_VALUE_BUDGET: usize = 8_000_000;

/// How the numeric factorisations so far were made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LuStats {
    /// Full factorisations with partial pivoting (the first, and after a refactorisation
    /// met a small pivot).
    pub pivoting: u64,
    /// Refactorisations over a kept structure.
    pub refactored: u64,
    /// Refactorisations abandoned for a small pivot (each followed by a pivoting one).
    pub pivot_fallbacks: u64,
    /// Solves with any factorisation.
    pub solves: u64,
}

/// The other column orderings are computed and tried (one more pivoting factorisation
/// each, and the sparser kept) at the first factorisation after this many solves. A try
/// costs about as much as a hundred solves or more, so a run makes it only once it is long
/// enough to repay it: the arterial deck (about 11,600 solves), where AMD's factors have
/// 18 % fewer entries, does; a 1,000-step RLC ladder, where COLAMD's are the sparser and
/// the try would cost 3–5 % of the run, does not. `mna::tests` checks the try itself.
pub const EXPLORE_AFTER_SOLVES: u64 = 2_000;

/// One cached factorisation and the key it was made for (`None`: not reusable).
struct NumericSlot<T> {
    key: Option<FactorKey>,
    lu: Option<(Arc<Structure>, Factors<T>)>,
    last_used: u64,
}

/// faer's pivoting factorisation and its workspace.
struct Pivoting<T: Scalar> {
    /// Whether the other column orderings have been tried (by the first factorisation
    /// after [`EXPLORE_AFTER_SOLVES`] solves).
    explored: bool,
    lu: SimplicialLu<usize, T>,
    row_perm: Vec<usize>,
    row_perm_inv: Vec<usize>,
    memory: MemBuffer,
}

/// Sparse LU bound to one pattern: column ordering at construction, numeric per `factor`.
/// A few keyed factorisations are cached, so a transient that returns to an earlier step
/// size does not refactor. Real ([`SparseLu`]) or complex ([`super::complex::ComplexLu`]).
pub struct Lu<T: Scalar> {
    pattern: Pattern,
    pivoting: Pivoting<T>,
    /// Column ordering Q: permuted column j is original column `col_perm.forward[j]`.
    col_perm: Ordering,
    /// The ordering chosen at construction, restored by [`restart`](Self::restart).
    initial_col_perm: Ordering,
    /// Structure of the latest pivoting factorisation, refactored over while it holds.
    current: Option<Arc<Structure>>,
    slots: Vec<NumericSlot<T>>,
    /// Slot used by the next `solve`, when it holds a valid factorisation.
    active: Option<usize>,
    clock: u64,
    /// Workspace of the refactorisation (kept zeroed), and its L values by columns.
    work: Vec<T>,
    l_by_columns: Vec<T>,
    /// Workspace of the solve.
    solve_work: Vec<T>,
    /// Where each unknown sits in the vectors solved, when they are larger than the
    /// matrix ([`new_embedded`](Self::new_embedded)).
    embedding: Option<Vec<u32>>,
    stats: LuStats,
}

/// The real sparse LU.
pub type SparseLu = Lu<f64>;

impl<T: Scalar> std::fmt::Debug for Lu<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lu")
            .field("size", &self.pattern.size)
            .field("nnz", &self.pattern.nnz())
            .finish()
    }
}

impl<T: PivotScalar> Lu<T> {
    /// Symbolic analysis of `pattern` (candidate column orderings).
    pub fn new(pattern: Pattern) -> Result<Self, Singular> {
        let col_perm = ordering::colamd(&pattern).ok_or(Singular { unknown: None })?;
        Self::with_ordering(pattern, col_perm)
    }

    /// An LU of `other`'s pattern, over this scalar, that starts from what `other` has
    /// learnt: its column ordering (no ordering is computed) and, once `other` has
    /// factored, its pivot sequence and fill pattern, which the first factorisation here
    /// refactors over (pivoting afresh if a pivot is too small there). The small-signal
    /// system shares the pattern of the operating point's.
    pub fn sharing<U: Scalar>(other: &Lu<U>) -> Result<Self, Singular> {
        let mut lu = Self::with_ordering(other.pattern.clone(), other.col_perm.clone())?;
        lu.initial_col_perm = other.initial_col_perm.clone();
        lu.current = other.current.clone();
        lu.embedding = other.embedding.clone();
        Ok(lu)
    }

    fn with_ordering(pattern: Pattern, col_perm: Ordering) -> Result<Self, Singular> {
        let n = pattern.size;
        let scratch = factorize_simplicial_numeric_lu_scratch::<usize, T>(n, n);
        let memory = MemBuffer::try_new(scratch).map_err(|_| Singular { unknown: None })?;
        Ok(Lu {
            pattern,
            pivoting: Pivoting {
                explored: false,
                lu: SimplicialLu::new(),
                row_perm: vec![0; n],
                row_perm_inv: vec![0; n],
                memory,
            },
            initial_col_perm: col_perm.clone(),
            col_perm,
            current: None,
            slots: Vec::new(),
            active: None,
            clock: 0,
            work: vec![T::ZERO; n],
            l_by_columns: Vec::new(),
            solve_work: vec![T::ZERO; n],
            embedding: None,
            stats: LuStats::default(),
        })
    }

    /// An LU of `pattern` whose solves work in place on vectors of another numbering:
    /// unknown i is entry `embedding[i]` there (distinct entries), the last entry is the
    /// ground sink, and the other entries are left as they are.
    pub fn new_embedded(pattern: Pattern, embedding: &[usize]) -> Result<Self, Singular> {
        let mut lu = Self::new(pattern)?;
        let embedding = embedding
            .iter()
            .map(|&i| u32::try_from(i).map_err(|_| Singular { unknown: None }))
            .collect::<Result<_, _>>()?;
        lu.embedding = Some(embedding);
        Ok(lu)
    }

    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// The pivots and fill pattern the next factorisation refactors over, once there are.
    pub(super) fn structure(&self) -> Option<Arc<Structure>> {
        self.current.clone()
    }

    /// Counts of pivoting factorisations and refactorisations so far.
    pub fn stats(&self) -> LuStats {
        self.stats
    }

    /// Numeric factorisation of the matrix whose values (pattern order, sink slot last) are
    /// given, not kept for reuse.
    pub fn factor(&mut self, values: &[T]) -> Result<(), Singular> {
        let slot = self.slot_for(None);
        self.factor_into(slot, values)
    }

    /// Stored entries of L and U in the active factorisation (fill-in diagnostics; unit and
    /// U diagonals included).
    pub fn factor_nonzeros(&self) -> Option<(usize, usize)> {
        let (structure, _) = self.slots[self.active?].lu.as_ref()?;
        Some(structure.factor_nonzeros())
    }

    /// Solved entries of the active factorisation that an off-diagonal pivot moves.
    #[cfg(test)]
    pub fn moved_entries(&self) -> usize {
        self.active
            .and_then(|a| self.slots[a].lu.as_ref())
            .map_or(0, |(structure, _)| structure.moved_entries())
    }

    /// Drop every cached factorisation (the matrix values changed under the same keys).
    pub fn forget_factorisations(&mut self) {
        self.slots.iter_mut().for_each(|s| s.key = None);
        self.active = None;
    }

    /// Forget everything earlier factorisations taught: the kept pivot structure, the
    /// ordering try and the solve count, as well as the cached factorisations. A transient
    /// starts with this, so its result depends on its own matrices only — not on which runs
    /// the same system did before (a sweep worker's earlier points).
    pub fn restart(&mut self) {
        self.drop_cached_factorisations();
        self.col_perm = self.initial_col_perm.clone();
        self.current = None;
        self.pivoting.explored = false;
        self.stats = LuStats::default();
    }

    /// Make the factorisation made for `key` active again; false when it is not cached.
    pub fn activate(&mut self, key: FactorKey) -> bool {
        self.clock += 1;
        // Most steps repeat the last step size: try the active slot before the scan.
        if let Some(i) = self.active.filter(|&i| self.slots[i].key == Some(key)) {
            self.slots[i].last_used = self.clock;
            return true;
        }
        match self.slots.iter().position(|s| s.key == Some(key)) {
            Some(i) => {
                self.slots[i].last_used = self.clock;
                self.active = Some(i);
                true
            }
            None => false,
        }
    }

    /// Factor `values` and keep the result under `key` (replacing the least recently used).
    pub fn factor_keyed(&mut self, key: FactorKey, values: &[T]) -> Result<(), Singular> {
        let slot = self.slot_for(Some(key));
        self.factor_into(slot, values)
    }

    /// A slot to factor into: the scratch slot for `None`, else a free or the oldest keyed one.
    fn slot_for(&mut self, key: Option<FactorKey>) -> usize {
        self.clock += 1;
        let wanted = if key.is_none() {
            self.slots.iter().position(|s| s.key.is_none())
        } else if self.slots.iter().filter(|s| s.key.is_some()).count() < self.cache_capacity() {
            // A free slot (forgotten factorisations leave some), else a new one.
            self.slots.iter().position(|s| s.key.is_none())
        } else {
            self.slots
                .iter()
                .enumerate()
                .filter(|(_, s)| s.key.is_some())
                .min_by_key(|(_, s)| s.last_used)
                .map(|(i, _)| i)
        };
        let i = wanted.unwrap_or_else(|| {
            self.slots.push(NumericSlot {
                key: None,
                lu: None,
                last_used: 0,
            });
            self.slots.len() - 1
        });
        self.slots[i].key = key;
        self.slots[i].last_used = self.clock;
        i
    }

    /// Drop every cached factorisation (after a change of column ordering: the matrices
    /// that recur are then refactored over the sparser factors). Their slots are reused.
    fn drop_cached_factorisations(&mut self) {
        for s in &mut self.slots {
            s.key = None;
            s.lu = None;
        }
        self.active = None;
    }

    /// Keyed factorisations kept: [`CACHED_FACTORS`], fewer when each one is large.
    fn cache_capacity(&self) -> usize {
        let per_factor = self
            .slots
            .iter()
            .find_map(|s| s.lu.as_ref())
            .map_or(0, |(_, f)| f.value_count());
        (CACHE_VALUE_BUDGET / per_factor.max(1)).clamp(1, CACHED_FACTORS)
    }

    fn factor_into(&mut self, slot: usize, values: &[T]) -> Result<(), Singular> {
        self.active = None;
        let previous = self.slots[slot].lu.take();
        let explore = !self.pivoting.explored && self.stats.solves >= EXPLORE_AFTER_SOLVES;
        if let Some(structure) = self.current.clone().filter(|_| !explore) {
            // Reuse the slot's value arrays when they are laid out for this structure.
            let reuse = previous
                .filter(|(s, _)| Arc::ptr_eq(s, &structure))
                .map(|(_, f)| f);
            match Factors::refactor(
                &structure,
                |k| values[k],
                &mut self.work,
                &mut self.l_by_columns,
                reuse,
            ) {
                Ok(factors) => {
                    self.stats.refactored += 1;
                    self.slots[slot].lu = Some((structure, factors));
                    self.active = Some(slot);
                    return Ok(());
                }
                Err(_) => self.stats.pivot_fallbacks += 1,
            }
        }
        let key = self.slots[slot].key;
        match self.factor_pivoting(values, explore) {
            Ok((structure, factors)) => {
                self.stats.pivoting += 1;
                self.slots[slot].key = key;
                self.slots[slot].lu = Some((structure, factors));
                self.active = Some(slot);
                Ok(())
            }
            Err(e) => {
                self.slots[slot].key = None;
                Err(e)
            }
        }
    }

    /// Factor with partial pivoting (faer) and make its pivots and pattern the current
    /// structure (kept as it is when the pivots did not change). When `explore`, every
    /// untried column ordering is tried too and the one with the sparsest factors kept.
    fn factor_pivoting(
        &mut self,
        values: &[T],
        explore: bool,
    ) -> Result<(Arc<Structure>, Factors<T>), Singular> {
        let mut best = self.factor_ordered(&self.col_perm.clone(), values)?;
        let untried = match explore {
            true => ordering::alternatives(&self.pattern),
            false => Vec::new(),
        };
        self.pivoting.explored |= explore;
        for ordering in untried {
            if let Ok(other) = self.factor_ordered(&ordering, values) {
                if other.0.entries() < best.0.entries() {
                    best = other;
                    self.col_perm = ordering;
                    self.drop_cached_factorisations();
                }
            }
        }
        let (structure, factors) = best;
        let structure = match &self.current {
            Some(s) if s.row_perm == structure.row_perm && s.col_perm == structure.col_perm => {
                s.clone()
            }
            _ => Arc::new(structure),
        };
        self.current = Some(structure.clone());
        Ok((structure, factors))
    }

    /// Factor with partial pivoting under column ordering `q`.
    fn factor_ordered(
        &mut self,
        q: &Ordering,
        values: &[T],
    ) -> Result<(Structure, Factors<T>), Singular> {
        let p = &mut self.pivoting;
        let nnz = self.pattern.nnz();
        let pattern = SymbolicSparseColMatRef::new_checked(
            self.pattern.size,
            self.pattern.size,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        );
        let matrix = SparseColMatRef::new(pattern, &values[..nnz]);
        let outcome = factorize_simplicial_numeric_lu(
            &mut p.row_perm,
            &mut p.row_perm_inv,
            &mut p.lu,
            matrix,
            q.perm(),
            MemStack::new(&mut p.memory),
        );
        if let Err(e) = outcome {
            let unknown = match e {
                LuError::SymbolicSingular { index } => q.forward.get(index).copied(),
                _ => None,
            };
            return Err(Singular { unknown });
        }
        let (l, u) = (p.lu.l_factor_unsorted(), p.lu.u_factor_unsorted());
        // An index overflow or an unclosed pattern cannot be refactored or solved here.
        let mut structure =
            Structure::from_factors(&self.pattern, &p.row_perm, &q.forward, &raw(l), &raw(u))
                .map_err(|_| Singular { unknown: None })?;
        if let Some(embedding) = &self.embedding {
            structure.0.embed(embedding);
        }
        Ok(structure)
    }

    /// [`Self::solve`] of a right-hand side the caller knows to be mostly non-zero (a time
    /// step's), without counting its entries first ([`Factors::solve_dense`]) and without
    /// checking that the solution is finite: the caller checks it (the junction-space
    /// Newton's reconstruction does, over every entry this solve writes).
    pub fn solve_dense(&mut self, rhs: &mut [T]) -> Result<(), Singular> {
        self.solve_with(rhs, Factors::solve_dense).map(|_| ())
    }

    /// Solve with the active factorisation by `solve` (into the workspace and `rhs`), the
    /// ground sink left zero; the active slot.
    fn solve_with(
        &mut self,
        rhs: &mut [T],
        solve: fn(&Factors<T>, &Structure, &mut [T], &mut [T]),
    ) -> Result<usize, Singular> {
        let Some(active) = self.active else {
            return Err(Singular { unknown: None });
        };
        let Some((structure, factors)) = self.slots[active].lu.as_ref() else {
            return Err(Singular { unknown: None });
        };
        let n = match self.embedding {
            Some(_) => rhs.len().saturating_sub(1),
            None => self.pattern.size,
        };
        solve(factors, structure, rhs, &mut self.solve_work);
        self.stats.solves += 1;
        if let Some(sink) = rhs.get_mut(n) {
            *sink = T::ZERO;
        }
        Ok(active)
    }

    /// Solve A·x = rhs in place using the active factorisation. `rhs` has the pattern's size
    /// plus the ground sink at the end (left zero); embedded, the size of the vectors solved.
    pub fn solve(&mut self, rhs: &mut [T]) -> Result<(), Singular> {
        let active = self.solve_with(rhs, Factors::solve)?;
        // Over the solved entries (the permuted solution left in the workspace; embedded, the
        // caller's other entries are its own): one pass without early exit (vectorised), the
        // position only when something failed.
        let Some((structure, _)) = self.slots[active].lu.as_ref() else {
            return Err(Singular { unknown: None });
        };
        let solved = &self.solve_work;
        if solved.iter().fold(false, |bad, v| bad | !v.finite()) {
            let unknown = solved
                .iter()
                .position(|v| !v.finite())
                .map(|p| structure.solved_entry(p));
            return Err(Singular { unknown });
        }
        Ok(())
    }
}

/// A faer factor's compressed columns.
fn raw<T: PivotScalar>(f: SparseColMatRef<'_, usize, T>) -> RawFactor<'_, T> {
    RawFactor {
        col_ptr: f.col_ptr(),
        row_idx: f.row_idx(),
        val: f.val(),
    }
}
