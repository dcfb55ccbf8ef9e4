//! Several matrices of one pattern refactored and solved together, lane by lane, over one
//! elimination structure: the frequencies of a small-signal sweep, `Y(ωₖ) = G + jωₖ·C`.
//!
//! A long ladder's elimination is one chain — each column's pivot waits for the previous
//! column's reciprocal, each solved entry for the one before — so one matrix at a time
//! runs at the latency of that chain. [`Lanes`] holds entry (i, j) of `K` matrices side by
//! side, so the processor overlaps `K` independent chains and reads the structure's index
//! arrays once for all of them. Every lane gets exactly the arithmetic of its own
//! [`super::complex::ComplexLu`] refactorisation and dense solve (the same operations in
//! the same order).
//!
//! A batch refactors over the pivots of the LU it was made from; when a pivot of any lane
//! fails the threshold test the caller factors those matrices one by one with the LU,
//! which pivots afresh, and makes a new batch over its new structure.

use std::ops::{Add, Mul, MulAssign, Sub, SubAssign};
use std::sync::Arc;

use faer::c64;

use super::complex::ComplexLu;
use super::factors::{Factors, PivotTooSmall, Structure};
use super::scalar::{acceptable, Scalar};
use super::Singular;

/// Entry (i, j) of `K` complex matrices, or entry i of `K` vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes<const K: usize>(pub [c64; K]);

impl<const K: usize> Lanes<K> {
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(c64, c64) -> c64) -> Self {
        Lanes(std::array::from_fn(|k| f(self.0[k], other.0[k])))
    }
}

impl<const K: usize> Add for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self.zip(other, |a, b| a + b)
    }
}

impl<const K: usize> Sub for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        self.zip(other, |a, b| a - b)
    }
}

impl<const K: usize> Mul for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        self.zip(other, |a, b| a * b)
    }
}

impl<const K: usize> Mul<f64> for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, scale: f64) -> Self {
        Lanes(self.0.map(|v| v * scale))
    }
}

impl<const K: usize> SubAssign for Lanes<K> {
    #[inline(always)]
    fn sub_assign(&mut self, other: Self) {
        *self = *self - other;
    }
}

impl<const K: usize> MulAssign for Lanes<K> {
    #[inline(always)]
    fn mul_assign(&mut self, other: Self) {
        *self = *self * other;
    }
}

impl<const K: usize> Scalar for Lanes<K> {
    const ZERO: Self = Lanes([c64::new(0.0, 0.0); K]);
    type Size = [f64; K];
    const NO_SIZE: [f64; K] = [0.0; K];
    fn size(self) -> [f64; K] {
        self.0.map(Scalar::size)
    }
    fn larger(a: [f64; K], b: [f64; K]) -> [f64; K] {
        std::array::from_fn(|k| a[k].max(b[k]))
    }
    fn acceptable_pivot(self, largest: [f64; K]) -> bool {
        (self.0.iter().zip(largest)).all(|(p, l)| acceptable(p.size(), l))
    }
    fn finite(self) -> bool {
        self.0.iter().all(|v| v.finite())
    }
    fn reciprocal(self) -> Self {
        Lanes(self.0.map(Scalar::reciprocal))
    }
}

/// `K` matrices factored together over one elimination structure.
pub struct Batch<const K: usize> {
    structure: Arc<Structure>,
    factors: Option<Factors<Lanes<K>>>,
    /// Workspace of the refactorisation (kept zeroed), its L values by columns, and the
    /// solve's workspace.
    work: Vec<Lanes<K>>,
    l_by_columns: Vec<Lanes<K>>,
    solve_work: Vec<Lanes<K>>,
}

impl<const K: usize> std::fmt::Debug for Batch<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batch")
            .field("lanes", &K)
            .field("size", &self.structure.size())
            .finish()
    }
}

impl<const K: usize> Batch<K> {
    /// A batch over the pivots and fill pattern `lu` factors over now (`None` before it
    /// has factored).
    pub fn new(lu: &ComplexLu) -> Option<Self> {
        let structure = lu.structure()?;
        let n = structure.size();
        Some(Batch {
            structure,
            factors: None,
            work: vec![Lanes::ZERO; n],
            l_by_columns: Vec::new(),
            solve_work: vec![Lanes::ZERO; n],
        })
    }

    /// Whether this batch factors over the structure `lu` factors over now.
    pub fn follows(&self, lu: &ComplexLu) -> bool {
        lu.structure()
            .is_some_and(|s| Arc::ptr_eq(&s, &self.structure))
    }

    /// Factor the `K` matrices whose value slot `k` (pattern order) is `value(k)`, lane
    /// by lane (computed as the elimination reads it: the matrices are never stored).
    #[inline(always)]
    pub fn factor(&mut self, value: impl Fn(usize) -> Lanes<K>) -> Result<(), PivotTooSmall> {
        let reuse = self.factors.take();
        let factors = Factors::refactor(
            &self.structure,
            value,
            &mut self.work,
            &mut self.l_by_columns,
            reuse,
        )?;
        self.factors = Some(factors);
        Ok(())
    }

    /// Solve the `K` systems in place, lane k with matrix k; `rhs` has the pattern's size
    /// plus the ground sink (left zero). A solution with an entry that is not finite is
    /// [`Singular`] there.
    #[inline(always)]
    pub fn solve(&mut self, rhs: &mut [Lanes<K>]) -> Result<(), Singular> {
        let Some(factors) = &self.factors else {
            return Err(Singular { unknown: None });
        };
        let n = self.structure.size();
        if rhs.len() <= n {
            return Err(Singular { unknown: None });
        }
        factors.solve_dense(&self.structure, rhs, &mut self.solve_work);
        rhs[n] = Lanes::ZERO;
        match rhs.iter().position(|v| !v.finite()) {
            Some(bad) => Err(Singular { unknown: Some(bad) }),
            None => Ok(()),
        }
    }
}
