//! The complex sparse LU of the small-signal (`.ac`) system `Y(ω)·x = b`, `Y = G + jω·C`:
//! the LU of the real systems ([`super::SparseLu`]) over complex entries.
//!
//! Made with [`super::Lu::sharing`] from the operating point's LU, it takes that LU's
//! column ordering and pivot sequence; otherwise the first frequency is factored with
//! partial pivoting (faer's simplicial LU under COLAMD). Every frequency is then refactored
//! numerically over the pivot sequence and fill pattern — no graph search, no pivot
//! search, no allocation — while its pivots stay above the threshold
//! ([`super::PIVOT_TOLERANCE`] of their column), and pivots afresh when one does not. On a
//! ladder the factors are banded, so a frequency costs O(n). Several frequencies at once:
//! [`super::batch`].
//!
//! Values come in the pattern's slot order, the last slot being the ground sink, and the
//! right-hand side carries the ground entry last, as for the real LU.

use super::lu::Lu;
use faer::c64;

/// A complex number as the small-signal analysis uses it.
pub type Complex = c64;

/// The complex sparse LU.
pub type ComplexLu = Lu<Complex>;
