//! Anderson acceleration of the periodic state: the fixed point `x = Φ(x)` of the period map
//! `Φ` (one period of the transient from the states `x` at a period boundary).
//!
//! Cycle k starts at `x_k`, ends at `g_k = Φ(x_k)`, and leaves the residual
//! `f_k = g_k − x_k`. With the last `m` differences `ΔF_i = f_{i+1} − f_i` and
//! `ΔG_i = g_{i+1} − g_i` as columns, `θ` minimises `‖W·(f_k − ΔF·θ)‖₂` (`W` weighs each
//! state in its own unit: a charge by 1/C, a flux by 1/L) and the next cycle starts at
//!
//! ```text
//! x_{k+1} = g_k − ΔG·θ
//! ```
//!
//! Anderson's method with mixing 1 (type II). For a linear map `Φ(x) = M·x + b` its iterates
//! are those of GMRES on `(I − M)·x = b` (Walker & Ni, SIAM J. Numer. Anal. 49, 2011): a
//! Krylov vector per period, each period also a step of plain cycling. So `x_{k+1}` is
//! exact once the differences span the modes of `M` that have not died out, whatever their
//! decay rates, and `g_k − x_{k+1}` estimates the distance of `g_k` from the periodic state.
//! The least-squares problem is solved by SVD, dropping singular values below
//! [`RANK_CUTOFF`] of the largest: differences that have become collinear (their modes
//! resolved) add nothing but their noise.

use nalgebra::{DMatrix, DVector};
use std::collections::VecDeque;

/// Singular values of the weighted ΔF below this fraction of the largest are dropped.
const RANK_CUTOFF: f64 = 1e-9;

/// The last cycles' weighted residuals and end states.
#[derive(Debug, Clone)]
pub struct Anderson {
    memory: usize,
    weights: Vec<f64>,
    /// `W·f_i`, newest last (at most `memory + 1`).
    residuals: VecDeque<Vec<f64>>,
    /// `g_i`, newest last.
    ends: VecDeque<Vec<f64>>,
}

impl Anderson {
    /// An accelerator keeping `memory` differences, with one weight per state.
    pub fn new(memory: usize, weights: Vec<f64>) -> Self {
        Anderson {
            memory,
            weights,
            residuals: VecDeque::new(),
            ends: VecDeque::new(),
        }
    }

    /// Record the cycle from `start` to `end`; return the correction `x_{k+1} − g_k` to add
    /// to `end` (zero after the first cycle: no difference to learn from yet).
    pub fn correction(&mut self, start: &[f64], end: &[f64]) -> Vec<f64> {
        let residual: Vec<f64> = (end.iter().zip(start).zip(&self.weights))
            .map(|((g, x), w)| w * (g - x))
            .collect();
        self.residuals.push_back(residual);
        self.ends.push_back(end.to_vec());
        while self.residuals.len() > self.memory + 1 {
            self.residuals.pop_front();
            self.ends.pop_front();
        }
        let n = end.len();
        let m = self.residuals.len() - 1;
        if m == 0 {
            return vec![0.0; n];
        }
        let newest = &self.residuals[m];
        let df = DMatrix::from_fn(n, m, |r, c| self.residuals[c + 1][r] - self.residuals[c][r]);
        let svd = df.svd(true, true);
        let largest = svd.singular_values.max();
        if !(largest > 0.0 && largest.is_finite()) {
            return vec![0.0; n];
        }
        let rhs = DVector::from_column_slice(newest);
        let Ok(theta) = svd.solve(&rhs, RANK_CUTOFF * largest) else {
            return vec![0.0; n];
        };
        let mut delta = vec![0.0; n];
        for (c, &t) in theta.iter().enumerate() {
            let (newer, older) = (&self.ends[c + 1], &self.ends[c]);
            for ((d, a), b) in delta.iter_mut().zip(newer).zip(older) {
                *d -= t * (a - b);
            }
        }
        delta
    }

    /// Forget every cycle (after a correction was refused).
    pub fn forget(&mut self) {
        self.residuals.clear();
        self.ends.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An affine map with three modes (0.9, −0.5 and a rotation of modulus 0.7): after the
    /// first cycle, Anderson's iterates reach its fixed point once they hold as many
    /// differences as there are modes, where plain cycling is still 0.9ᵏ off.
    #[test]
    fn an_affine_map_with_three_modes_is_solved_in_four_corrections() {
        let (c, s) = (0.7 * 0.6, 0.7 * 0.8);
        let m = [[0.9, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]];
        let b = [1.0, -2.0, 0.5];
        let phi = |x: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| (0..3).map(|j| m[i][j] * x[j]).sum::<f64>() + b[i])
                .collect()
        };
        // The fixed point solves (I − M)·x = b: the first mode alone, the rotation's 2×2.
        let x0 = b[0] / (1.0 - 0.9);
        let (a11, a12, a21, a22) = (1.0 - c, s, -s, 1.0 - c);
        let det = a11 * a22 - a12 * a21;
        let fixed = [
            x0,
            (b[1] * a22 - a12 * b[2]) / det,
            (a11 * b[2] - a21 * b[1]) / det,
        ];
        let mut accel = Anderson::new(8, vec![1.0; 3]);
        let mut x = vec![0.0; 3];
        for _ in 0..4 {
            let g = phi(&x);
            let delta = accel.correction(&x, &g);
            x = g.iter().zip(&delta).map(|(g, d)| g + d).collect();
        }
        let error = (x.iter().zip(&fixed)).fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
        assert!(error < 1e-9, "{x:?} vs {fixed:?}");
    }

    #[test]
    fn the_first_cycle_asks_for_no_correction() {
        let mut accel = Anderson::new(4, vec![1.0, 1.0]);
        assert_eq!(accel.correction(&[0.0, 0.0], &[1.0, 2.0]), vec![0.0, 0.0]);
        accel.forget();
        assert_eq!(accel.correction(&[1.0, 2.0], &[1.5, 2.5]), vec![0.0, 0.0]);
    }
}
