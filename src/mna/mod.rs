//! Modified nodal analysis storage: a sparsity pattern fixed once, values restamped in place,
//! and a sparse LU ([`SparseLu`]) that orders columns once, pivots rows when it must and
//! otherwise refactors numerically over a fixed elimination structure.
//!
//! Unknowns are numbered `0..size`: node voltages, then device-internal nodes, then branch
//! currents. Ground is the extra index `size`: every stamp aimed at a ground row or column
//! lands in one spare "sink" slot (the last entry of the value array, and the last entry of
//! the right-hand side), so device stamps need no branches for grounded terminals.
//!
//! Columns are ordered by COLAMD, and AMD on A + Aᵀ is tried once a run has made enough
//! solves to repay the try: the sparser is kept (`ordering`). Rows pivot partially (MNA's zero diagonals, the
//! voltage-source branch rows, need it) in faer's simplicial LU; the pivot sequence and fill
//! pattern it finds are then kept (`factors`) and later matrices are refactored over them
//! while their pivots stay large enough (`lu`).
//!
//! The small-signal analysis factors complex systems over the same patterns with the same
//! LU, generic over its [`scalar`] ([`complex`]).

pub mod batch;
pub mod complex;
mod factors;
mod lu;
mod ordering;
pub mod scalar;
#[cfg(test)]
pub(crate) mod tests;

pub use factors::PIVOT_TOLERANCE;
pub use lu::{FactorKey, Lu, LuStats, Singular, SparseLu, CACHED_FACTORS, EXPLORE_AFTER_SOLVES};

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
        Self::with_capacity(size, 0)
    }

    /// A builder with room for `requests` entry requests.
    pub fn with_capacity(size: usize, requests: usize) -> Self {
        PatternBuilder {
            size,
            requests: Vec::with_capacity(requests),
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
        // Bucketed by column (every diagonal and every request inside the matrix), then each
        // short column sorted and deduplicated: linear in the requests, where one sort of
        // them all would not be.
        let inside = || self.requests.iter().filter(|&&(r, c)| r < n && c < n);
        let mut start = vec![0usize; n + 1];
        for &(_, c) in inside() {
            start[c + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c] + 1;
        }
        let mut bucket = vec![0usize; start[n]];
        let mut next: Vec<usize> = start[..n].to_vec();
        for (r, c) in (0..n).map(|i| (i, i)).chain(inside().copied()) {
            bucket[next[c]] = r;
            next[c] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(bucket.len());
        col_ptr.push(0);
        for c in 0..n {
            let column = &mut bucket[start[c]..start[c + 1]];
            column.sort_unstable();
            let first = row_idx.len();
            for &r in column.iter() {
                if row_idx.len() == first || row_idx.last() != Some(&r) {
                    row_idx.push(r);
                }
            }
            col_ptr.push(row_idx.len());
        }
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

    /// The pattern of the unknowns `kept` (ascending; renumbered `0..kept.len()` in that
    /// order) and of all entries between them, with, for each of its value slots, the slot
    /// of the same entry here (the sink mapping to the sink): its values are gathered from
    /// a value array of this pattern. It has no reserved entries of its own.
    pub fn restricted(&self, kept: &[usize]) -> (Pattern, Vec<usize>) {
        let mut renumber = vec![None; self.size];
        kept.iter()
            .enumerate()
            .for_each(|(k, &i)| renumber[i] = Some(k));
        let mut col_ptr = Vec::with_capacity(kept.len() + 1);
        let (mut row_idx, mut gather) = (Vec::new(), Vec::new());
        let mut diagonal = Vec::with_capacity(kept.len());
        col_ptr.push(0);
        for &c in kept {
            for slot in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[slot];
                let Some(new_row) = renumber[r] else {
                    continue;
                };
                if r == c {
                    diagonal.push(row_idx.len());
                }
                row_idx.push(new_row);
                gather.push(slot);
            }
            col_ptr.push(row_idx.len());
        }
        gather.push(self.nnz());
        let pattern = Pattern {
            size: kept.len(),
            col_ptr,
            row_idx,
            slots: Vec::new(),
            diagonal,
        };
        (pattern, gather)
    }
}
