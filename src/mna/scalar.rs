//! The numbers the sparse LU works over: real for the transient, `.op` and `.dc` systems,
//! complex for the small-signal `.ac` system `Y(ω) = G + jω·C`, and lanes of complex
//! numbers for several frequencies refactored and solved together ([`super::batch`]).
//!
//! Beyond ring arithmetic the refactorisation needs a reciprocal for its pivots, the
//! threshold-pivoting test (`|pivot| ≥ PIVOT_TOLERANCE · max |L column|` and `pivot ≠ 0`,
//! lane by lane) and a finiteness check of its solutions. A complex magnitude is taken as
//! `|re| + |im|`, within √2 of the modulus: the test only bounds the growth of the
//! factors, and a square root per entry would cost as much as the refactorisation's
//! arithmetic.

use std::ops::{Add, Mul, MulAssign, Sub, SubAssign};

use faer::c64;
use faer::traits::ComplexField;

use super::PIVOT_TOLERANCE;

/// An entry of a matrix the refactorisation and the solves work over.
pub trait Scalar:
    Copy
    + PartialEq
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + SubAssign
    + MulAssign
{
    const ZERO: Self;
    /// Magnitudes the threshold test compares, one per lane.
    type Size: Copy;
    /// The magnitude of an empty column.
    const NO_SIZE: Self::Size;
    /// `|x|` for a real, `|re| + |im|` for a complex (see the module docs), per lane.
    fn size(self) -> Self::Size;
    /// The larger of two magnitudes, per lane.
    fn larger(a: Self::Size, b: Self::Size) -> Self::Size;
    /// Whether `self` may stay the pivot of a column whose largest entry below it has
    /// magnitude `largest`: non-zero and at least [`PIVOT_TOLERANCE`] of it in every lane,
    /// and false for a NaN or an infinite column.
    fn acceptable_pivot(self, largest: Self::Size) -> bool;
    /// Whether every part is finite.
    fn finite(self) -> bool;
    /// `1 / x`.
    fn reciprocal(self) -> Self;
}

/// A scalar that faer's pivoting sparse LU factors too (real or complex).
pub trait PivotScalar: Scalar + ComplexField + std::ops::DivAssign {}

impl<T: Scalar + ComplexField + std::ops::DivAssign> PivotScalar for T {}

/// The threshold test on one lane's magnitudes.
pub fn acceptable(pivot: f64, largest: f64) -> bool {
    // Written so that a NaN pivot fails too.
    pivot >= PIVOT_TOLERANCE * largest && pivot > 0.0 && largest.is_finite()
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    type Size = f64;
    const NO_SIZE: f64 = 0.0;
    fn size(self) -> f64 {
        self.abs()
    }
    fn larger(a: f64, b: f64) -> f64 {
        a.max(b)
    }
    fn acceptable_pivot(self, largest: f64) -> bool {
        acceptable(self.abs(), largest)
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
    fn reciprocal(self) -> Self {
        1.0 / self
    }
}

impl Scalar for c64 {
    const ZERO: Self = c64::new(0.0, 0.0);
    type Size = f64;
    const NO_SIZE: f64 = 0.0;
    fn size(self) -> f64 {
        self.re.abs() + self.im.abs()
    }
    fn larger(a: f64, b: f64) -> f64 {
        a.max(b)
    }
    fn acceptable_pivot(self, largest: f64) -> bool {
        acceptable(self.size(), largest)
    }
    fn finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    fn reciprocal(self) -> Self {
        self.inv()
    }
}
