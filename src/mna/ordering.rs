//! Fill-reducing column orderings to choose from: COLAMD on A (faer's default for LU) and
//! AMD on the pattern of A + Aᵀ. Which one fills less depends on the circuit (on the
//! arterial tree AMD, on long ladders COLAMD), so the LU factors with both once and keeps
//! the sparser (after enough solves to repay the extra factorisation).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::{amd, colamd};
use faer::sparse::SymbolicSparseColMatRef;

use super::Pattern;

/// A column permutation: permuted column j is original column `forward[j]`.
#[derive(Debug, Clone)]
pub struct Ordering {
    pub forward: Vec<usize>,
    inverse: Vec<usize>,
}

impl Ordering {
    pub fn perm(&self) -> PermRef<'_, usize> {
        PermRef::new_checked(&self.forward, &self.inverse, self.forward.len())
    }
}

fn structure(pattern: &Pattern) -> SymbolicSparseColMatRef<'_, usize> {
    SymbolicSparseColMatRef::new_checked(
        pattern.size,
        pattern.size,
        &pattern.col_ptr,
        None,
        &pattern.row_idx,
    )
}

/// COLAMD on A (the ordering used first; the one faer's symbolic LU computes, without the
/// rest of that analysis, which the pivoting factorisation does not use); `None` when it
/// cannot be computed (index overflow, out of memory).
pub fn colamd(pattern: &Pattern) -> Option<Ordering> {
    let (n, nnz) = (pattern.size, pattern.nnz());
    let mut memory = MemBuffer::try_new(colamd::order_scratch::<usize>(n, n, nnz)).ok()?;
    let (mut forward, mut inverse) = (vec![0usize; n], vec![0usize; n]);
    colamd::order(
        &mut forward,
        &mut inverse,
        structure(pattern),
        colamd::Control::default(),
        MemStack::new(&mut memory),
    )
    .ok()?;
    Some(Ordering { forward, inverse })
}

/// The other orderings worth trying (those that can be computed).
pub fn alternatives(pattern: &Pattern) -> Vec<Ordering> {
    amd_ordering(pattern).into_iter().collect()
}

/// AMD on A + Aᵀ.
fn amd_ordering(pattern: &Pattern) -> Option<Ordering> {
    let n = pattern.size;
    let mut memory = MemBuffer::try_new(amd::order_scratch::<usize>(n, pattern.nnz())).ok()?;
    let (mut forward, mut inverse) = (vec![0usize; n], vec![0usize; n]);
    amd::order(
        &mut forward,
        &mut inverse,
        structure(pattern),
        amd::Control::default(),
        MemStack::new(&mut memory),
    )
    .ok()?;
    Some(Ordering { forward, inverse })
}
