//! Modified nodal analysis storage: a sparsity pattern fixed once, values restamped in place,
//! and a sparse LU that factors symbolically once and numerically per Newton iteration.
//!
//! Unknowns are numbered `0..size`: node voltages, then device-internal nodes, then branch
//! currents. Ground is the extra index `size`: every stamp aimed at a ground row or column
//! lands in one spare "sink" slot (the last entry of the value array, and the last entry of
//! the right-hand side), so device stamps need no branches for grounded terminals.
//!
//! The LU is faer's simplicial sparse LU with a COLAMD column ordering chosen once from the
//! pattern; each numeric factorisation pivots rows partially, which MNA's zero diagonals
//! (voltage-source branch rows) need.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch, SimplicialLu,
};
use faer::sparse::linalg::lu::{LuSymbolicParams, SymbolicLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// Collects the (row, column) positions devices will stamp, then fixes the pattern.
#[derive(Debug)]
pub struct PatternBuilder {
    size: usize,
    requests: Vec<(usize, usize)>,
}

/// A request made to [`PatternBuilder::entry`]; resolved to a value slot by [`Pattern::slot`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EntryId(usize);

impl PatternBuilder {
    /// A builder for a `size`×`size` system (ground is index `size`).
    pub fn new(size: usize) -> Self {
        PatternBuilder {
            size,
            requests: Vec::new(),
        }
    }

    /// Reserve position (row, col); either index may be `size` (ground), which maps to the sink.
    pub fn entry(&mut self, row: usize, col: usize) -> EntryId {
        self.requests.push((row, col));
        EntryId(self.requests.len() - 1)
    }

    /// Fix the pattern: compressed columns, with every diagonal present (so gmin can be added
    /// anywhere) and every request resolved to its value slot.
    pub fn build(self) -> Pattern {
        let n = self.size;
        let mut positions: Vec<(usize, usize)> = self
            .requests
            .iter()
            .copied()
            .filter(|&(r, c)| r < n && c < n)
            .map(|(r, c)| (c, r))
            .chain((0..n).map(|i| (i, i)))
            .collect();
        positions.sort_unstable();
        positions.dedup();
        let mut col_ptr = vec![0usize; n + 1];
        for &(c, _) in &positions {
            col_ptr[c + 1] += 1;
        }
        for c in 0..n {
            col_ptr[c + 1] += col_ptr[c];
        }
        let row_idx: Vec<usize> = positions.iter().map(|&(_, r)| r).collect();
        let nnz = row_idx.len();
        let slots = self
            .requests
            .iter()
            .map(|&(r, c)| {
                if r >= n || c >= n {
                    return nnz;
                }
                let column = &row_idx[col_ptr[c]..col_ptr[c + 1]];
                // Present by construction: every request was inserted above.
                col_ptr[c] + column.binary_search(&r).unwrap_or(0)
            })
            .collect();
        let diagonal = (0..n)
            .map(|i| {
                let column = &row_idx[col_ptr[i]..col_ptr[i + 1]];
                col_ptr[i] + column.binary_search(&i).unwrap_or(0)
            })
            .collect();
        Pattern {
            size: n,
            col_ptr,
            row_idx,
            slots,
            diagonal,
        }
    }
}

/// A fixed sparsity pattern in compressed-column form.
#[derive(Debug, Clone)]
pub struct Pattern {
    size: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    slots: Vec<usize>,
    diagonal: Vec<usize>,
}

impl Pattern {
    /// Number of unknowns.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Structural non-zeros (excluding the sink slot).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Length of a value array: `nnz + 1`, the last slot being the ground sink.
    pub fn values_len(&self) -> usize {
        self.nnz() + 1
    }

    /// Value slot of a reserved entry (the sink slot when it touches ground).
    pub fn slot(&self, id: EntryId) -> usize {
        self.slots[id.0]
    }

    /// Value slot of diagonal entry `i`.
    pub fn diagonal_slot(&self, i: usize) -> usize {
        self.diagonal[i]
    }
}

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
/// for every rung of the step-size ladder at both integration orders …
pub const CACHED_FACTORS: usize = 32;

/// … unless their L and U together would hold more values than this (≈ 64 MB), as for very
/// large circuits, where fewer are kept.
const CACHE_VALUE_BUDGET: usize = 8_000_000;

/// One numeric factorisation `P·A·Q = L·U` (row pivots P found while factoring, Q the
/// fixed column ordering) and the key it was made for (`None`: not reusable).
struct NumericSlot {
    key: Option<FactorKey>,
    lu: SimplicialLu<usize, f64>,
    /// Row pivoting: permuted row i is original row `row_perm[i]`.
    row_perm: Vec<usize>,
    row_perm_inv: Vec<usize>,
    /// 1 / U's diagonal, so the back substitution multiplies: a division on the solve's
    /// critical path (each column waits for the previous) cost a third of its time.
    u_diagonal_recip: Vec<f64>,
    last_used: u64,
}

/// Sparse LU bound to one pattern: symbolic analysis at construction, numeric per `factor`.
/// A few keyed factorisations are cached, so a transient that returns to an earlier step
/// size does not refactor.
pub struct SparseLu {
    pattern: Pattern,
    symbolic: SymbolicLu<usize>,
    slots: Vec<NumericSlot>,
    /// Slot used by the next `solve`, when it holds a valid factorisation.
    active: Option<usize>,
    clock: u64,
    memory: MemBuffer,
    /// Column ordering Q: permuted column j is original column `col_perm[j]`.
    col_perm: Vec<usize>,
    /// Solve workspace (permuted right-hand side).
    work: Vec<f64>,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu")
            .field("size", &self.pattern.size)
            .field("nnz", &self.pattern.nnz())
            .finish()
    }
}

impl SparseLu {
    /// Symbolic factorisation of `pattern` (column ordering, elimination structure).
    pub fn new(pattern: Pattern) -> Result<Self, Singular> {
        let symbolic = {
            let structure = SymbolicSparseColMatRef::new_checked(
                pattern.size,
                pattern.size,
                &pattern.col_ptr,
                None,
                &pattern.row_idx,
            );
            let params = LuSymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            };
            faer::sparse::linalg::lu::factorize_symbolic_lu(structure, params)
                .map_err(|_| Singular { unknown: None })?
        };
        let n = pattern.size;
        let scratch = factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n);
        let memory = MemBuffer::try_new(scratch).map_err(|_| Singular { unknown: None })?;
        let col_perm = symbolic.col_perm().arrays().0.to_vec();
        Ok(SparseLu {
            pattern,
            symbolic,
            slots: Vec::new(),
            active: None,
            clock: 0,
            memory,
            col_perm,
            work: vec![0.0; n],
        })
    }

    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// Numeric factorisation of the matrix whose values (pattern order, sink slot last) are
    /// given, not kept for reuse.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), Singular> {
        let slot = self.slot_for(None);
        self.factor_into(slot, values)
    }

    /// Stored entries of L and U in the active factorisation (fill-in diagnostics).
    pub fn factor_nonzeros(&self) -> Option<(usize, usize)> {
        let slot = &self.slots[self.active?];
        Some((
            slot.lu.l_factor_unsorted().val().len(),
            slot.lu.u_factor_unsorted().val().len(),
        ))
    }

    /// Drop every cached factorisation (the matrix values changed under the same keys).
    pub fn forget_factorisations(&mut self) {
        self.slots.iter_mut().for_each(|s| s.key = None);
        self.active = None;
    }

    /// Make the factorisation made for `key` active again; false when it is not cached.
    pub fn activate(&mut self, key: FactorKey) -> bool {
        self.clock += 1;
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
    pub fn factor_keyed(&mut self, key: FactorKey, values: &[f64]) -> Result<(), Singular> {
        let slot = self.slot_for(Some(key));
        self.factor_into(slot, values)
    }

    /// A slot to factor into: the scratch slot for `None`, else a free or the oldest keyed one.
    fn slot_for(&mut self, key: Option<FactorKey>) -> usize {
        self.clock += 1;
        let wanted = if key.is_none() {
            self.slots.iter().position(|s| s.key.is_none())
        } else if self.slots.iter().filter(|s| s.key.is_some()).count() < self.cache_capacity() {
            None
        } else {
            self.slots
                .iter()
                .enumerate()
                .filter(|(_, s)| s.key.is_some())
                .min_by_key(|(_, s)| s.last_used)
                .map(|(i, _)| i)
        };
        let i = wanted.unwrap_or_else(|| {
            let n = self.pattern.size;
            self.slots.push(NumericSlot {
                key: None,
                lu: SimplicialLu::new(),
                row_perm: vec![0; n],
                row_perm_inv: vec![0; n],
                u_diagonal_recip: vec![0.0; n],
                last_used: 0,
            });
            self.slots.len() - 1
        });
        self.slots[i].key = key;
        self.slots[i].last_used = self.clock;
        i
    }

    /// Keyed factorisations kept: [`CACHED_FACTORS`], fewer when each one is large.
    fn cache_capacity(&self) -> usize {
        let per_factor = self.slots.iter().find(|s| s.lu.nrows() > 0).map_or(0, |s| {
            s.lu.l_factor_unsorted().val().len() + s.lu.u_factor_unsorted().val().len()
        });
        (CACHE_VALUE_BUDGET / per_factor.max(1)).clamp(1, CACHED_FACTORS)
    }

    fn factor_into(&mut self, slot: usize, values: &[f64]) -> Result<(), Singular> {
        self.active = None;
        let nnz = self.pattern.nnz();
        let structure = SymbolicSparseColMatRef::new_checked(
            self.pattern.size,
            self.pattern.size,
            &self.pattern.col_ptr,
            None,
            &self.pattern.row_idx,
        );
        let matrix = SparseColMatRef::new(structure, &values[..nnz]);
        let stack = MemStack::new(&mut self.memory);
        let numeric = &mut self.slots[slot];
        let outcome = factorize_simplicial_numeric_lu(
            &mut numeric.row_perm,
            &mut numeric.row_perm_inv,
            &mut numeric.lu,
            matrix,
            self.symbolic.col_perm(),
            stack,
        );
        match outcome {
            Ok(_) => {
                let u = numeric.lu.u_factor_unsorted();
                let (u_ptr, u_val) = (u.col_ptr(), u.val());
                // faer keeps each U column's diagonal entry last.
                for (recip, end) in numeric.u_diagonal_recip.iter_mut().zip(&u_ptr[1..]) {
                    *recip = 1.0 / u_val[end - 1];
                }
                self.active = Some(slot);
                Ok(())
            }
            Err(e) => {
                self.slots[slot].key = None;
                let unknown = match e {
                    faer::sparse::linalg::LuError::SymbolicSingular { index } => {
                        self.symbolic.col_perm().arrays().0.get(index).copied()
                    }
                    _ => None,
                };
                Err(Singular { unknown })
            }
        }
    }

    /// Solve A·x = rhs in place using the active factorisation. `rhs` has the pattern's size
    /// plus the ground sink at the end (left zero).
    ///
    /// x = Q·U⁻¹·L⁻¹·P·b, written out over the factors' compressed columns (faer keeps each
    /// L column's unit diagonal first and each U column's diagonal last).
    pub fn solve(&mut self, rhs: &mut [f64]) -> Result<(), Singular> {
        let Some(active) = self.active else {
            return Err(Singular { unknown: None });
        };
        let n = self.pattern.size;
        let slot = &self.slots[active];
        let y = &mut self.work;
        for (yi, &row) in y.iter_mut().zip(&slot.row_perm) {
            *yi = rhs[row];
        }
        let l = slot.lu.l_factor_unsorted();
        let (l_ptr, l_idx, l_val) = (l.col_ptr(), l.row_idx(), l.val());
        for j in 0..n {
            let xj = y[j];
            if xj != 0.0 {
                let column = l_ptr[j] + 1..l_ptr[j + 1];
                for (&i, &v) in l_idx[column.clone()].iter().zip(&l_val[column]) {
                    y[i] -= v * xj;
                }
            }
        }
        let u = slot.lu.u_factor_unsorted();
        let (u_ptr, u_idx, u_val) = (u.col_ptr(), u.row_idx(), u.val());
        for j in (0..n).rev() {
            let last = u_ptr[j + 1] - 1;
            let xj = y[j] * slot.u_diagonal_recip[j];
            y[j] = xj;
            if xj != 0.0 {
                let column = u_ptr[j]..last;
                for (&i, &v) in u_idx[column.clone()].iter().zip(&u_val[column]) {
                    y[i] -= v * xj;
                }
            }
        }
        for (&col, &yj) in self.col_perm.iter().zip(y.iter()) {
            rhs[col] = yj;
        }
        if let Some(sink) = rhs.get_mut(n) {
            *sink = 0.0;
        }
        match rhs[..n].iter().position(|v| !v.is_finite()) {
            Some(i) => Err(Singular { unknown: Some(i) }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense reference: Gaussian elimination with partial pivoting (nalgebra).
    fn dense_solve(n: usize, entries: &[(usize, usize, f64)], b: &[f64]) -> Vec<f64> {
        let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
        for &(r, c, v) in entries {
            a[(r, c)] += v;
        }
        let x = a
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(b))
            .unwrap();
        x.iter().copied().collect()
    }

    #[test]
    fn sparse_lu_matches_dense_on_mna_with_zero_diagonal() {
        // 1 V source (branch 2) into R1 (n0-n1) and R2 (n1-gnd): zero diagonal at the branch row.
        let n = 3;
        let ground = n;
        let mut b = PatternBuilder::new(n);
        let stamps = [
            (0, 0, 1e-3),
            (0, 1, -1e-3),
            (1, 0, -1e-3),
            (1, 1, 1e-3 + 5e-4),
            (1, ground, 0.0),
            (0, 2, 1.0),
            (2, 0, 1.0),
        ];
        let ids: Vec<_> = stamps.iter().map(|&(r, c, _)| b.entry(r, c)).collect();
        let pattern = b.build();
        let mut values = vec![0.0; pattern.values_len()];
        for (id, &(_, _, v)) in ids.iter().zip(&stamps) {
            values[pattern.slot(*id)] += v;
        }
        let mut lu = SparseLu::new(pattern).unwrap();
        lu.factor(&values).unwrap();
        let mut rhs = vec![0.0, 0.0, 1.0, 0.0];
        lu.solve(&mut rhs).unwrap();
        let dense: Vec<_> = stamps
            .iter()
            .filter(|s| s.0 < n && s.1 < n)
            .copied()
            .collect();
        let expect = dense_solve(n, &dense, &[0.0, 0.0, 1.0]);
        for (x, e) in rhs.iter().zip(&expect) {
            assert!((x - e).abs() < 1e-12, "{x} vs {e}");
        }
        // v(n1) = 1 V · 2k/(1k+2k)
        assert!((rhs[1] - 2.0 / 3.0).abs() < 1e-12);
    }

    /// Random resistor networks with voltage-source branches (zero diagonals, so rows must
    /// pivot) solve as the dense reference does, and repeated keyed factorisations reuse.
    #[test]
    fn random_mna_systems_match_dense_solutions() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..40 {
            let nodes = 3 + trial % 17;
            let sources = 1 + trial % 3;
            let n = nodes + sources;
            let mut stamps: Vec<(usize, usize, f64)> = Vec::new();
            let conductance = |a: usize, b: usize, g: f64, out: &mut Vec<_>| {
                out.push((a, a, g));
                out.push((b, b, g));
                out.push((a, b, -g));
                out.push((b, a, -g));
            };
            for i in 0..nodes {
                // A chain to ground keeps the network connected, plus random extra links.
                let g = 10f64.powf(next() * 6.0 - 3.0);
                conductance(i, if i == 0 { n } else { i - 1 }, g, &mut stamps);
                let j = (next() * nodes as f64) as usize;
                if j != i {
                    conductance(i, j, 10f64.powf(next() * 6.0 - 3.0), &mut stamps);
                }
            }
            for k in 0..sources {
                let (a, branch) = (k, nodes + k);
                stamps.push((a, branch, 1.0));
                stamps.push((branch, a, 1.0));
            }
            let mut b = PatternBuilder::new(n);
            let ids: Vec<_> = stamps.iter().map(|&(r, c, _)| b.entry(r, c)).collect();
            let pattern = b.build();
            let mut values = vec![0.0; pattern.values_len()];
            for (id, &(_, _, v)) in ids.iter().zip(&stamps) {
                values[pattern.slot(*id)] += v;
            }
            let rhs_in: Vec<f64> = (0..n).map(|_| next() * 2.0 - 1.0).collect();
            let dense: Vec<_> = stamps
                .iter()
                .filter(|s| s.0 < n && s.1 < n)
                .copied()
                .collect();
            let expect = dense_solve(n, &dense, &rhs_in);
            let mut lu = SparseLu::new(pattern).unwrap();
            lu.factor_keyed((1, 0), &values).unwrap();
            for _ in 0..2 {
                assert!(lu.activate((1, 0)));
                let mut rhs = rhs_in.clone();
                rhs.push(0.0);
                lu.solve(&mut rhs).unwrap();
                let scale = expect.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for (x, e) in rhs.iter().zip(&expect) {
                    assert!((x - e).abs() <= 1e-9 * scale, "trial {trial}: {x} vs {e}");
                }
            }
        }
    }

    #[test]
    fn singular_matrix_is_reported_not_panicked() {
        let mut b = PatternBuilder::new(2);
        let e = b.entry(0, 1);
        let pattern = b.build();
        let mut values = vec![0.0; pattern.values_len()];
        values[pattern.slot(e)] = 1.0;
        let mut lu = SparseLu::new(pattern).unwrap();
        let result = lu.factor(&values).and_then(|_| {
            let mut rhs = vec![1.0, 1.0, 0.0];
            lu.solve(&mut rhs)
        });
        assert!(result.is_err());
    }
}
