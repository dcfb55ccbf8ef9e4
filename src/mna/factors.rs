//! Compact L·U factors for one pivot sequence, refactored numerically without pivoting and
//! solved without per-column bookkeeping.
//!
//! [`Structure`] is the elimination structure of `P·A·Q` for fixed row pivots P and column
//! ordering Q: which entries of L (unit lower, diagonal implicit) and U (upper, diagonal
//! stored apart as reciprocals) exist, plus where each entry of A lands in the permuted
//! matrix. It is taken once from a pivoting factorisation; [`Factors`] holds one set of
//! values over it.
//!
//! [`Factors::refactor`] recomputes the values of a matrix with the same pattern by
//! left-looking elimination over the known structure (no depth-first search, no pivot
//! search). It gives up — the caller then pivots afresh — when a pivot has become small
//! against its column (`|pivot| < PIVOT_TOLERANCE · max |L column|`), so accuracy stays
//! that of partial pivoting within a bounded growth factor.
//!
//! [`Factors::solve`] applies each triangle entry by entry, `y[row] −= value · y[col]`, in
//! *dependency levels* rather than column by column: an entry's level is one more than
//! the levels of the last update to its row and to the entry its column reads, and the
//! entries are stored sorted by level (stably, so every row receives its updates in the
//! same order as by columns: the result is bit-identical). Within a level no entry reads
//! what another writes, so the processor overlaps them; by columns, each column of a
//! long chain would wait for the one before (a store, its reload, a multiply and a
//! subtract: the latency that bounds the arterial deck's solve). The values are kept in that
//! order; the by-column view used by the refactorisation and the sparse-vector solve maps
//! to them through a position array.
//!
//! A matrix factored to be solved once ([`Upper::refactor_solving`], the `.ac` batches)
//! applies each column of L to its right-hand side during the elimination instead, and
//! keeps only U: one pass over L instead of three (stored, permuted, read back).

use super::scalar::{PivotScalar, Scalar};
use super::Pattern;

/// A refactorisation keeps the old pivot only while it is at least this fraction of the
/// largest entry below it in its column (the threshold-pivoting rule).
pub const PIVOT_TOLERANCE: f64 = 1e-3;

/// Elimination structure of `P·A·Q = L·U` (indices are permuted positions, `u32`).
#[derive(Debug)]
pub struct Structure {
    /// Permuted row i is original row `row_perm[i]`.
    pub row_perm: Vec<u32>,
    /// Permuted column j is original column `col_perm[j]`.
    pub col_perm: Vec<u32>,
    /// Where the solve reads permuted row i and writes permuted column j in the caller's
    /// vector: `row_perm`/`col_perm`, or their images under an embedding ([`Self::embed`]).
    rhs_row: Vec<u32>,
    rhs_col: Vec<u32>,
    /// The dense solve in the caller's vector: `l_level`/`u_level` with both indices mapped
    /// through `rhs_row` (where step k's entry lives while it is being solved for), and the
    /// steps whose solved entry then moves (`rhs_row[k] ≠ rhs_col[k]`: an off-diagonal
    /// pivot) as (k, from, to).
    l_level_in_place: Vec<[u32; 2]>,
    u_level_in_place: Vec<[u32; 2]>,
    moves: Vec<[u32; 3]>,
    /// Permuted column j of A: entries `a_ptr[j]..a_ptr[j + 1]` of (value slot, permuted row).
    a_ptr: Vec<u32>,
    a_slot: Vec<u32>,
    a_row: Vec<u32>,
    /// Strictly lower L by columns, rows ascending; `l_pos[e]`: where by-column entry e
    /// sits in the level order; `l_level`: (row, column) in level order.
    l_ptr: Vec<u32>,
    l_row: Vec<u32>,
    l_pos: Vec<u32>,
    l_level: Vec<[u32; 2]>,
    /// Strictly upper U by columns, rows ascending (a topological order for elimination);
    /// the level order is that of the back substitution (columns last to first).
    u_ptr: Vec<u32>,
    u_row: Vec<u32>,
    u_pos: Vec<u32>,
    u_level: Vec<[u32; 2]>,
}

/// Why a structure could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StructureError {
    /// More entries than `u32` indices address.
    TooLarge,
    /// The factors' pattern is not closed under elimination (refactoring would write
    /// outside it); never expected from a Gilbert–Peierls factorisation.
    NotClosed,
}

fn index(v: usize) -> Result<u32, StructureError> {
    u32::try_from(v).map_err(|_| StructureError::TooLarge)
}

/// Compressed columns `(ptr, row, value)` of one triangular factor as produced by the
/// pivoting factorisation (rows permuted, any order, diagonal included).
pub struct RawFactor<'a, T> {
    pub col_ptr: &'a [usize],
    pub row_idx: &'a [usize],
    pub val: &'a [T],
}

impl Structure {
    /// The structure of factors `l`, `u` of `pattern`'s matrix under pivots `row_perm`
    /// (permuted row i = original row `row_perm[i]`) and ordering `col_perm`, with
    /// [`Factors`] holding their values.
    pub fn from_factors<T: PivotScalar>(
        pattern: &Pattern,
        row_perm: &[usize],
        col_perm: &[usize],
        l: &RawFactor<T>,
        u: &RawFactor<T>,
    ) -> Result<(Structure, Factors<T>), StructureError> {
        let n = pattern.size;
        let mut row_perm_inv = vec![0usize; n];
        for (i, &r) in row_perm.iter().enumerate() {
            row_perm_inv[r] = i;
        }
        let mut a_ptr = Vec::with_capacity(n + 1);
        let (mut a_slot, mut a_row) = (Vec::new(), Vec::new());
        a_ptr.push(0);
        for &c in col_perm {
            for slot in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
                a_slot.push(index(slot)?);
                a_row.push(index(row_perm_inv[pattern.row_idx[slot]])?);
            }
            a_ptr.push(index(a_slot.len())?);
        }
        let (l_ptr, l_row, l_val, _) = strict_part(l, |i, j| i > j)?;
        let (u_ptr, u_row, mut u_val, diagonal) = strict_part(u, |i, j| i < j)?;
        for (v, &i) in u_val.iter_mut().zip(&u_row) {
            *v /= diagonal[i as usize];
        }
        let (l_pos, l_level) = level_order(&l_row, &columns_of(&l_ptr), false, n);
        let (u_pos, u_level) = level_order(&u_row, &columns_of(&u_ptr), true, n);
        let row_perm: Vec<u32> = row_perm
            .iter()
            .map(|&r| index(r))
            .collect::<Result<_, _>>()?;
        let col_perm: Vec<u32> = col_perm
            .iter()
            .map(|&c| index(c))
            .collect::<Result<_, _>>()?;
        let mut structure = Structure {
            rhs_row: row_perm.clone(),
            rhs_col: col_perm.clone(),
            l_level_in_place: Vec::new(),
            u_level_in_place: Vec::new(),
            moves: Vec::new(),
            row_perm,
            col_perm,
            a_ptr,
            a_slot,
            a_row,
            l_ptr,
            l_row,
            l_pos,
            l_level,
            u_ptr,
            u_row,
            u_pos,
            u_level,
        };
        if !structure.is_closed() {
            return Err(StructureError::NotClosed);
        }
        structure.place_in_place();
        let factors = Factors {
            l_val: in_level_order(&l_val, &structure.l_pos),
            upper: Upper {
                u_val: in_level_order(&u_val, &structure.u_pos),
                u_diagonal_recip: diagonal.iter().map(|d| d.reciprocal()).collect(),
            },
        };
        Ok((structure, factors))
    }

    pub fn size(&self) -> usize {
        self.row_perm.len()
    }

    /// Solve in a larger vector: unknown i of this matrix is entry `embedding[i]` there.
    pub fn embed(&mut self, embedding: &[u32]) {
        self.rhs_row = self
            .row_perm
            .iter()
            .map(|&r| embedding[r as usize])
            .collect();
        self.rhs_col = self
            .col_perm
            .iter()
            .map(|&c| embedding[c as usize])
            .collect();
        self.place_in_place();
    }

    /// The in-place solve's index arrays for the current `rhs_row`/`rhs_col`.
    fn place_in_place(&mut self) {
        let at = |pairs: &[[u32; 2]]| -> Vec<[u32; 2]> {
            pairs
                .iter()
                .map(|&[i, j]| [self.rhs_row[i as usize], self.rhs_row[j as usize]])
                .collect()
        };
        self.l_level_in_place = at(&self.l_level);
        self.u_level_in_place = at(&self.u_level);
        self.moves = (0u32..)
            .zip(self.rhs_row.iter().zip(&self.rhs_col))
            .filter(|(_, (from, to))| from != to)
            .map(|(k, (&from, &to))| [k, from, to])
            .collect();
    }

    /// Steps whose solved entry an off-diagonal pivot moves.
    #[cfg(test)]
    pub fn moved_entries(&self) -> usize {
        self.moves.len()
    }

    /// Where the solve writes permuted column `p` in the caller's vector.
    pub fn solved_entry(&self, p: usize) -> usize {
        self.rhs_col[p] as usize
    }

    /// Entries of L and U together, diagonals included.
    pub fn entries(&self) -> usize {
        self.l_row.len() + self.u_row.len() + 2 * self.size()
    }

    /// Entries of L and U, diagonals included.
    pub fn factor_nonzeros(&self) -> (usize, usize) {
        (
            self.l_row.len() + self.size(),
            self.u_row.len() + self.size(),
        )
    }

    /// Whether every write of [`Factors::refactor`] stays inside the structure: A's entries
    /// and, for each U entry (k, j), L's column k fall in column j's rows.
    fn is_closed(&self) -> bool {
        let n = self.size();
        let mut mark = vec![usize::MAX; n];
        for j in 0..n {
            let (us, ls) = (self.u_column(j), self.l_column(j));
            us.iter().chain(ls).for_each(|&i| mark[i as usize] = j);
            mark[j] = j;
            let a_rows = &self.a_row[range(&self.a_ptr, j)];
            let updates = us.iter().flat_map(|&k| self.l_column(k as usize));
            if !a_rows.iter().chain(updates).all(|&i| mark[i as usize] == j) {
                return false;
            }
        }
        true
    }

    fn l_column(&self, j: usize) -> &[u32] {
        &self.l_row[range(&self.l_ptr, j)]
    }

    fn u_column(&self, j: usize) -> &[u32] {
        &self.u_row[range(&self.u_ptr, j)]
    }
}

/// Level order of one triangle's entries (`rows`, `cols` by columns; applied last column
/// first when `reverse`): each entry's position in it, and (row, column) in it. See the
/// module docs.
fn level_order(rows: &[u32], cols: &[u32], reverse: bool, n: usize) -> (Vec<u32>, Vec<[u32; 2]>) {
    let mut last = vec![0u32; n];
    let mut level = vec![0u32; rows.len()];
    let sequence: Vec<usize> = match reverse {
        true => (0..rows.len()).rev().collect(),
        false => (0..rows.len()).collect(),
    };
    for &e in &sequence {
        let (i, j) = (rows[e] as usize, cols[e] as usize);
        let l = last[i].max(last[j]) + 1;
        last[i] = l;
        level[e] = l;
    }
    let mut order = sequence;
    order.sort_by_key(|&e| level[e]);
    let mut pos = vec![0u32; rows.len()];
    for (p, &e) in order.iter().enumerate() {
        // Fits: the entry counts were checked against u32 when the rows were built.
        pos[e] = p as u32;
    }
    let pairs = order.iter().map(|&e| [rows[e], cols[e]]).collect();
    (pos, pairs)
}

/// By-column values `v` rearranged into the level order `pos`.
fn in_level_order<T: Scalar>(v: &[T], pos: &[u32]) -> Vec<T> {
    let mut out = vec![T::ZERO; v.len()];
    for (&x, &p) in v.iter().zip(pos) {
        out[p as usize] = x;
    }
    out
}

/// The column of every entry of compressed columns `ptr`.
fn columns_of(ptr: &[u32]) -> Vec<u32> {
    ptr.windows(2)
        .zip(0u32..)
        .flat_map(|(w, j)| (w[0]..w[1]).map(move |_| j))
        .collect()
}

fn range(ptr: &[u32], j: usize) -> std::ops::Range<usize> {
    ptr[j] as usize..ptr[j + 1] as usize
}

type StrictPart<T> = (Vec<u32>, Vec<u32>, Vec<T>, Vec<T>);

/// The entries of `f` with `keep(row, col)`, by columns with rows ascending, and the
/// diagonal apart.
fn strict_part<T: PivotScalar>(
    f: &RawFactor<T>,
    keep: impl Fn(usize, usize) -> bool,
) -> Result<StrictPart<T>, StructureError> {
    let n = f.col_ptr.len() - 1;
    let mut ptr = Vec::with_capacity(n + 1);
    let (mut rows, mut vals, mut diagonal) = (Vec::new(), Vec::new(), vec![T::ZERO; n]);
    let mut column: Vec<(usize, T)> = Vec::new();
    ptr.push(0);
    for (j, d) in diagonal.iter_mut().enumerate() {
        column.clear();
        for e in f.col_ptr[j]..f.col_ptr[j + 1] {
            let (i, v) = (f.row_idx[e], f.val[e]);
            if i == j {
                *d = v;
            } else if keep(i, j) {
                column.push((i, v));
            }
        }
        column.sort_unstable_by_key(|&(i, _)| i);
        for &(i, v) in &column {
            rows.push(index(i)?);
            vals.push(v);
        }
        ptr.push(index(rows.len())?);
    }
    Ok((ptr, rows, vals, diagonal))
}

/// Values of L, Ũ and D⁻¹ over one [`Structure`], where U = D·Ũ (D its diagonal, Ũ unit
/// upper triangular).
#[derive(Debug, Clone)]
pub struct Factors<T> {
    l_val: Vec<T>,
    upper: Upper<T>,
}

/// Ũ and D⁻¹ alone: what the back half of a dense solve reads. [`Upper::refactor_solving`]
/// keeps only these, having applied L to its right-hand side during the elimination.
#[derive(Debug, Clone)]
pub struct Upper<T> {
    /// Ũ's strictly upper entries.
    u_val: Vec<T>,
    /// 1 / U's diagonal: the back substitution multiplies (a division would sit on its
    /// critical path, each column waiting for the previous).
    u_diagonal_recip: Vec<T>,
}

/// A refactorisation met a pivot below [`PIVOT_TOLERANCE`] (or zero, or not finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PivotTooSmall;

/// Left-looking elimination of the matrix whose value slot `k` is `value(k)` over `s`'s
/// pivots, into `upper` and `l_by_columns` (L's values by columns); `column_done(j, rows,
/// values)` sees each column of L as soon as it is final. `x` has `s.size()` zeros and is
/// left zeroed.
#[inline(always)]
fn eliminate<T: Scalar>(
    s: &Structure,
    value: impl Fn(usize) -> T,
    x: &mut [T],
    l_by_columns: &mut Vec<T>,
    upper: &mut Upper<T>,
    mut column_done: impl FnMut(usize, &[u32], &[T]),
) -> Result<(), PivotTooSmall> {
    let n = s.size();
    upper.u_val.resize(s.u_row.len(), T::ZERO);
    upper.u_diagonal_recip.resize(n, T::ZERO);
    l_by_columns.resize(s.l_row.len(), T::ZERO);
    let l_val = l_by_columns;
    for j in 0..n {
        for e in range(&s.a_ptr, j) {
            x[s.a_row[e] as usize] = value(s.a_slot[e] as usize);
        }
        for e in range(&s.u_ptr, j) {
            let k = s.u_row[e] as usize;
            let xk = x[k];
            x[k] = T::ZERO;
            // Ũ = D⁻¹·U: row k's pivot was found at column k < j.
            upper.u_val[s.u_pos[e] as usize] = xk * upper.u_diagonal_recip[k];
            let column = range(&s.l_ptr, k);
            for (&i, &l) in s.l_row[column.clone()].iter().zip(&l_val[column]) {
                x[i as usize] -= l * xk;
            }
        }
        let pivot = x[j];
        x[j] = T::ZERO;
        let column = range(&s.l_ptr, j);
        let rows = &s.l_row[column.clone()];
        let largest = (rows.iter()).fold(T::NO_SIZE, |m, &i| T::larger(m, x[i as usize].size()));
        if !pivot.acceptable_pivot(largest) {
            x.fill(T::ZERO);
            return Err(PivotTooSmall);
        }
        let recip = pivot.reciprocal();
        upper.u_diagonal_recip[j] = recip;
        let values = &mut l_val[column];
        for (&i, l) in rows.iter().zip(values.iter_mut()) {
            *l = x[i as usize] * recip;
            x[i as usize] = T::ZERO;
        }
        column_done(j, rows, values);
    }
    Ok(())
}

impl<T: Scalar> Upper<T> {
    fn empty() -> Self {
        Upper {
            u_val: Vec::new(),
            u_diagonal_recip: Vec::new(),
        }
    }

    /// [`Factors::refactor`] and the forward half of [`Factors::solve_dense`] of `rhs` in one
    /// pass: each column of L is applied to `rhs` as soon as it is final, while it is still
    /// in the caches, and never stored in level order. What remains of the solve is
    /// [`Self::back_solve_dense`]. A column applied whole, in column order, gives every row
    /// its updates in the order the level loop gives them: the same result, bit for bit.
    /// Always inlined, as [`Factors::refactor`] is. On `Err`, `rhs` is partly reduced.
    #[inline(always)]
    pub fn refactor_solving(
        s: &Structure,
        value: impl Fn(usize) -> T,
        work: &mut [T],
        l_by_columns: &mut Vec<T>,
        reuse: Option<Upper<T>>,
        rhs: &mut [T],
    ) -> Result<Upper<T>, PivotTooSmall> {
        let mut upper = reuse.unwrap_or_else(Upper::empty);
        eliminate(
            s,
            value,
            work,
            l_by_columns,
            &mut upper,
            |j, rows, values| {
                let yj = rhs[s.rhs_row[j] as usize];
                for (&i, &l) in rows.iter().zip(values) {
                    rhs[s.rhs_row[i as usize] as usize] -= l * yj;
                }
            },
        )?;
        Ok(upper)
    }

    /// The back half of [`Factors::solve_dense`]: D⁻¹, then Ũ in level order, then the
    /// moves of off-diagonal pivots' entries (through `y`).
    #[inline(always)]
    pub fn back_solve_dense(&self, s: &Structure, rhs: &mut [T], y: &mut [T]) {
        for (&i, &d) in s.rhs_row.iter().zip(&self.u_diagonal_recip) {
            rhs[i as usize] *= d;
        }
        subtract_levels(&s.u_level_in_place, &self.u_val, rhs);
        for &[k, from, _] in &s.moves {
            y[k as usize] = rhs[from as usize];
        }
        for &[k, _, to] in &s.moves {
            rhs[to as usize] = y[k as usize];
        }
    }
}

impl<T: Scalar> Factors<T> {
    /// Values of the matrix whose value slot `k` (pattern order) is `value(k)`, factored
    /// over `s` with its pivots. `work` has `s.size()` zeros and is left zeroed;
    /// `l_by_columns` is scratch (L's values by columns, as the elimination reads them back).
    /// Always inlined, so that a caller's `analysis::wide::run` compiles it for AVX2 (the
    /// `.ac` sweep's batches).
    #[inline(always)]
    pub fn refactor(
        s: &Structure,
        value: impl Fn(usize) -> T,
        work: &mut [T],
        l_by_columns: &mut Vec<T>,
        reuse: Option<Factors<T>>,
    ) -> Result<Factors<T>, PivotTooSmall> {
        let mut f = reuse.unwrap_or_else(|| Factors {
            l_val: Vec::new(),
            upper: Upper::empty(),
        });
        eliminate(s, value, work, l_by_columns, &mut f.upper, |_, _, _| {})?;
        f.l_val.resize(s.l_row.len(), T::ZERO);
        for (&v, &p) in l_by_columns.iter().zip(&s.l_pos) {
            f.l_val[p as usize] = v;
        }
        Ok(f)
    }

    /// Stored values (memory accounting).
    pub fn value_count(&self) -> usize {
        self.l_val.len() + self.upper.u_val.len() + self.upper.u_diagonal_recip.len()
    }

    /// Solve `A·x = rhs` in place (`rhs[..n]`); `y` is an n-long workspace.
    ///
    /// x = Q·Ũ⁻¹·D⁻¹·L⁻¹·P·b with U = D·Ũ (Ũ unit upper), each triangle over flat `u32`
    /// arrays in one of two ways, chosen by how many entries of the vector it is applied to
    /// are non-zero (counting costs a vectorised pass):
    /// - mostly non-zero: one loop over all entries, `y[row] -= value · y[col]`, no
    ///   per-column bookkeeping (the arterial deck's factors average under three entries a
    ///   column, so that bookkeeping would cost as much as the arithmetic);
    /// - mostly zero (a wave that has not yet travelled far down a long line): by columns,
    ///   skipping those whose solution entry is zero.
    ///
    /// Either way gives the same result, bit for bit (a skipped update would subtract an
    /// exact zero); only the speed differs.
    pub fn solve(&self, s: &Structure, rhs: &mut [T], y: &mut [T]) {
        gather(s, rhs, y);
        let dense = mostly_nonzero(y);
        if dense {
            subtract_levels(&s.l_level, &self.l_val, y);
        } else {
            self.forward_columns(s, y);
        }
        self.scale(y);
        // Forward substitution fills y in (an exact cancellation to zero aside), so a vector
        // that was mostly non-zero still is and is not counted again.
        if dense || mostly_nonzero(y) {
            subtract_levels(&s.u_level, &self.upper.u_val, y);
        } else {
            self.back_columns(s, y);
        }
        scatter(s, y, rhs);
    }

    /// [`Self::solve`] for a right-hand side the caller knows to be mostly non-zero (a time
    /// step's): the level loops without counting the entries first, and in the caller's
    /// vector itself, with no gather into the permuted order and no scatter back. Step k's
    /// entry lives at `rhs_row[k]` throughout; where an off-diagonal pivot makes the solved
    /// entry's home `rhs_col[k]` another one (26 of the arterial deck's 219), it moves
    /// there at the end, through `y`. The same operations in the same order as
    /// [`Self::solve`]: the same result, bit for bit. Always inlined, as
    /// [`Self::refactor`] is.
    #[inline(always)]
    pub fn solve_dense(&self, s: &Structure, rhs: &mut [T], y: &mut [T]) {
        subtract_levels(&s.l_level_in_place, &self.l_val, rhs);
        self.upper.back_solve_dense(s, rhs, y);
    }

    fn forward_columns(&self, s: &Structure, y: &mut [T]) {
        for (j, w) in s.l_ptr.windows(2).enumerate() {
            let (xj, entries) = (y[j], w[0] as usize..w[1] as usize);
            if xj != T::ZERO {
                for (&i, &p) in s.l_row[entries.clone()].iter().zip(&s.l_pos[entries]) {
                    y[i as usize] -= self.l_val[p as usize] * xj;
                }
            }
        }
    }

    fn scale(&self, y: &mut [T]) {
        for (yi, &d) in y.iter_mut().zip(&self.upper.u_diagonal_recip) {
            *yi *= d;
        }
    }

    fn back_columns(&self, s: &Structure, y: &mut [T]) {
        for (j, w) in s.u_ptr.windows(2).enumerate().rev() {
            let (xj, entries) = (y[j], w[0] as usize..w[1] as usize);
            if xj != T::ZERO {
                for (&i, &p) in s.u_row[entries.clone()].iter().zip(&s.u_pos[entries]) {
                    y[i as usize] -= self.upper.u_val[p as usize] * xj;
                }
            }
        }
    }
}

/// One triangle in level order: `y[i] −= v·y[j]` for each entry (i, j) of `pairs` and its
/// value `v` (see the module docs); inlined into its callers, as [`Factors::refactor`] is.
#[inline(always)]
fn subtract_levels<T: Scalar>(pairs: &[[u32; 2]], values: &[T], y: &mut [T]) {
    for (&[i, j], &v) in pairs.iter().zip(values) {
        let yj = y[j as usize];
        y[i as usize] -= v * yj;
    }
}

/// The permuted right-hand side into the workspace.
fn gather<T: Scalar>(s: &Structure, rhs: &[T], y: &mut [T]) {
    for (yi, &row) in y.iter_mut().zip(&s.rhs_row) {
        *yi = rhs[row as usize];
    }
}

/// The permuted solution back into the caller's vector.
fn scatter<T: Scalar>(s: &Structure, y: &[T], rhs: &mut [T]) {
    for (&col, &yj) in s.rhs_col.iter().zip(y) {
        rhs[col as usize] = yj;
    }
}

/// Whether at least half of `y` is non-zero.
fn mostly_nonzero<T: Scalar>(y: &[T]) -> bool {
    2 * y.iter().filter(|v| **v != T::ZERO).count() >= y.len()
}
