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
//!
//! The lanes' arithmetic and [`Batch::factor_and_solve`] are always inlined, so that the
//! caller's `analysis::wide::run` compiles the whole elimination for AVX2.

use std::ops::{Add, Mul, MulAssign, Sub, SubAssign};
use std::sync::Arc;

use faer::c64;

use super::complex::ComplexLu;
use super::factors::{PivotTooSmall, Structure, Upper};
use super::scalar::{acceptable, Scalar};

/// Entry (i, j) of `K` complex matrices, or entry i of `K` vectors: the real parts of the
/// `K` lanes side by side, then their imaginary parts, so that a complex product over the
/// lanes is four vector multiplies and two adds with no shuffling of parts. Each lane's
/// arithmetic is `c64`'s own, operation for operation (`re·re − im·im`, `re·im + im·re`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes<const K: usize> {
    re: [f64; K],
    im: [f64; K],
}

impl<const K: usize> Lanes<K> {
    /// Lane k is `lane(k)`.
    #[inline(always)]
    pub fn from_fn(lane: impl Fn(usize) -> c64) -> Self {
        let values: [c64; K] = std::array::from_fn(lane);
        Lanes {
            re: values.map(|v| v.re),
            im: values.map(|v| v.im),
        }
    }

    /// Every lane `v`.
    pub fn splat(v: c64) -> Self {
        Lanes {
            re: [v.re; K],
            im: [v.im; K],
        }
    }

    /// Lane k.
    pub fn lane(&self, k: usize) -> c64 {
        c64::new(self.re[k], self.im[k])
    }

    /// Each lane, in order.
    pub fn lanes(&self) -> [c64; K] {
        std::array::from_fn(|k| self.lane(k))
    }

    #[inline(always)]
    fn each(a: [f64; K], b: [f64; K], f: impl Fn(f64, f64) -> f64) -> [f64; K] {
        std::array::from_fn(|k| f(a[k], b[k]))
    }
}

impl<const K: usize> Add for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        Lanes {
            re: Self::each(self.re, other.re, |a, b| a + b),
            im: Self::each(self.im, other.im, |a, b| a + b),
        }
    }
}

impl<const K: usize> Sub for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        Lanes {
            re: Self::each(self.re, other.re, |a, b| a - b),
            im: Self::each(self.im, other.im, |a, b| a - b),
        }
    }
}

impl<const K: usize> Mul for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        let (a, b) = (self, other);
        Lanes {
            re: std::array::from_fn(|k| a.re[k] * b.re[k] - a.im[k] * b.im[k]),
            im: std::array::from_fn(|k| a.re[k] * b.im[k] + a.im[k] * b.re[k]),
        }
    }
}

impl<const K: usize> Mul<f64> for Lanes<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, scale: f64) -> Self {
        Lanes {
            re: self.re.map(|v| v * scale),
            im: self.im.map(|v| v * scale),
        }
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
    const ZERO: Self = Lanes {
        re: [0.0; K],
        im: [0.0; K],
    };
    type Size = [f64; K];
    const NO_SIZE: [f64; K] = [0.0; K];
    #[inline(always)]
    fn size(self) -> [f64; K] {
        Self::each(self.re, self.im, |re, im| re.abs() + im.abs())
    }
    #[inline(always)]
    fn larger(a: [f64; K], b: [f64; K]) -> [f64; K] {
        Self::each(a, b, f64::max)
    }
    fn acceptable_pivot(self, largest: [f64; K]) -> bool {
        (self.size().iter().zip(largest)).all(|(&p, l)| acceptable(p, l))
    }
    fn finite(self) -> bool {
        self.re.iter().chain(&self.im).all(|v| v.is_finite())
    }
    fn reciprocal(self) -> Self {
        Self::from_fn(|k| self.lane(k).reciprocal())
    }
}

/// Why a batch gave no solutions: a pivot of some lane failed the threshold test (its
/// matrix needs pivoting afresh), or a solution is not finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchFailure {
    PivotTooSmall,
    NotFinite,
}

/// `K` matrices factored together over one elimination structure.
pub struct Batch<const K: usize> {
    structure: Arc<Structure>,
    upper: Option<Upper<Lanes<K>>>,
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
            upper: None,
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
    /// by lane (computed as the elimination reads it: the matrices are never stored), and
    /// solve the `K` systems in place, lane k with matrix k. `rhs` has the pattern's size
    /// plus the ground sink (left zero). L is applied to `rhs` during the elimination
    /// ([`Upper::refactor_solving`]), each lane getting exactly the arithmetic of its own
    /// [`ComplexLu`] refactorisation and dense solve.
    #[inline(always)]
    pub fn factor_and_solve(
        &mut self,
        value: impl Fn(usize) -> Lanes<K>,
        rhs: &mut [Lanes<K>],
    ) -> Result<(), BatchFailure> {
        let n = self.structure.size();
        if rhs.len() <= n {
            return Err(BatchFailure::NotFinite);
        }
        let reuse = self.upper.take();
        let s = &self.structure;
        let upper =
            Upper::refactor_solving(s, value, &mut self.work, &mut self.l_by_columns, reuse, rhs)
                .map_err(|PivotTooSmall| BatchFailure::PivotTooSmall)?;
        upper.back_solve_dense(s, rhs, &mut self.solve_work);
        self.upper = Some(upper);
        rhs[n] = Lanes::ZERO;
        match rhs.iter().all(|v| v.finite()) {
            true => Ok(()),
            false => Err(BatchFailure::NotFinite),
        }
    }
}
