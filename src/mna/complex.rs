//! Complex sparse LU over a fixed [`Pattern`]: the small-signal (`.ac`) system
//! `Y(ω)·x = b`, `Y = G + jω·C`, refactored numerically at every frequency over one
//! symbolic analysis (faer's sparse LU with partial pivoting, its default column ordering).
//!
//! Values come in the pattern's slot order, the last slot being the ground sink, and the
//! right-hand side carries the ground entry last, as in the real [`super::SparseLu`].

use super::{Pattern, Singular};
use faer::c64;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut};

/// A complex number as the small-signal analysis uses it.
pub type Complex = c64;

/// The symbolic factorisation of a pattern, and the numeric one of its last values.
pub struct ComplexLu {
    pattern: Pattern,
    symbolic: SymbolicLu<usize>,
    numeric: Option<Lu<usize, c64>>,
}

impl std::fmt::Debug for ComplexLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComplexLu")
            .field("size", &self.pattern.size)
            .field("nnz", &self.pattern.nnz())
            .finish()
    }
}

impl ComplexLu {
    pub fn new(pattern: Pattern) -> Result<Self, Singular> {
        let structure = SymbolicSparseColMatRef::new_checked(
            pattern.size,
            pattern.size,
            &pattern.col_ptr,
            None,
            &pattern.row_idx,
        );
        let symbolic = SymbolicLu::try_new(structure).map_err(|_| Singular { unknown: None })?;
        Ok(ComplexLu {
            pattern,
            symbolic,
            numeric: None,
        })
    }

    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// Factor the matrix whose slot values are `values` (`pattern.values_len()` of them).
    pub fn factor(&mut self, values: &[Complex]) -> Result<(), Singular> {
        self.numeric = None;
        let p = &self.pattern;
        let structure =
            SymbolicSparseColMatRef::new_checked(p.size, p.size, &p.col_ptr, None, &p.row_idx);
        let Some(values) = values.get(..p.nnz()) else {
            return Err(Singular { unknown: None });
        };
        let matrix = SparseColMatRef::new(structure, values);
        let lu = Lu::try_new_with_symbolic(self.symbolic.clone(), matrix).map_err(|e| {
            let unknown = match e {
                faer::sparse::linalg::LuError::SymbolicSingular { index } => Some(index),
                faer::sparse::linalg::LuError::Generic(_) => None,
            };
            Singular { unknown }
        })?;
        self.numeric = Some(lu);
        Ok(())
    }

    /// Solve with the last factorisation, in place; `rhs` has `size + 1` entries (ground
    /// last, set to 0 on return). A solution that is not finite (a zero pivot) is
    /// [`Singular`].
    pub fn solve(&self, rhs: &mut [Complex]) -> Result<(), Singular> {
        let n = self.pattern.size;
        let Some(lu) = &self.numeric else {
            return Err(Singular { unknown: None });
        };
        let Some(unknowns) = rhs.get_mut(..n) else {
            return Err(Singular { unknown: None });
        };
        lu.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(unknowns, n, 1),
        );
        if let Some(bad) = unknowns
            .iter()
            .position(|v| !(v.re.is_finite() && v.im.is_finite()))
        {
            return Err(Singular { unknown: Some(bad) });
        }
        if let Some(ground) = rhs.get_mut(n) {
            *ground = c64::new(0.0, 0.0);
        }
        Ok(())
    }
}
