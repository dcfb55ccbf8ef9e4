//! Integration formulas and their local-truncation-error step control.
//!
//! Every reactive element owns one state `s` (capacitor charge q = C·v, inductor flux
//! φ = L·i, diode junction charge q(vd)) whose derivative is what the circuit sees
//! (capacitor/diode current, inductor voltage). At the new time point the derivative is
//! written as `ṡₙ₊₁ = a0·sₙ₊₁ + hist`, with `hist` built from accepted history only:
//!
//! | method, order | a0 | hist |
//! |---|---|---|
//! | backward Euler (1) | 1/h | −sₙ/h |
//! | trapezoidal (2) | 2/h | −(2/h)·sₙ − ṡₙ |
//! | gear/BDF (2), variable step h, h₁ = previous step | (2h+h₁)/(h(h+h₁)) | −(h+h₁)/(h·h₁)·sₙ + h/(h₁(h+h₁))·sₙ₋₁ |
//!
//! Step control follows the classic SPICE rule: the (order+1)-th divided difference of `s`
//! over the last order+2 points estimates the truncation error; a step is allowed when
//! `factor·|dd|·hᵒʳᵈᵉʳ ≤ TRTOL·tol`, with `tol = max(ABSTOL + RELTOL·max|ṡ|,
//! RELTOL·max(max|s|, CHGTOL)/h)`. Error constants: trapezoidal ½ (order 1) and 1/12
//! (order 2), gear ½ and 2/9.

use crate::circuit::Method;

/// The companion coefficients of one time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    pub a0: f64,
    /// Multiplies sₙ in `hist`.
    pub c_s0: f64,
    /// Multiplies sₙ₋₁ in `hist`.
    pub c_s1: f64,
    /// Multiplies ṡₙ in `hist`.
    pub c_d0: f64,
}

impl Coefficients {
    /// The DC operating point: no time derivative at all.
    pub const DC: Coefficients = Coefficients {
        a0: 0.0,
        c_s0: 0.0,
        c_s1: 0.0,
        c_d0: 0.0,
    };

    /// Coefficients for a step of size `h` (previous step `h_prev`) at `order` (1 or 2).
    pub fn new(method: Method, order: usize, h: f64, h_prev: f64) -> Self {
        match (method, order) {
            (_, 1) => Coefficients {
                a0: 1.0 / h,
                c_s0: -1.0 / h,
                c_s1: 0.0,
                c_d0: 0.0,
            },
            (Method::Trapezoidal, _) => Coefficients {
                a0: 2.0 / h,
                c_s0: -2.0 / h,
                c_s1: 0.0,
                c_d0: -1.0,
            },
            (Method::Gear, _) => {
                let h1 = h_prev;
                Coefficients {
                    a0: (2.0 * h + h1) / (h * (h + h1)),
                    c_s0: -(h + h1) / (h * h1),
                    c_s1: h / (h1 * (h + h1)),
                    c_d0: 0.0,
                }
            }
        }
    }

    /// `hist` for a state with accepted values sₙ, sₙ₋₁ and derivative ṡₙ.
    #[inline]
    pub fn history(&self, s0: f64, s1: f64, d0: f64) -> f64 {
        self.c_s0 * s0 + self.c_s1 * s1 + self.c_d0 * d0
    }
}

/// Error constant of `method` at `order`.
fn error_factor(method: Method, order: usize) -> f64 {
    match (method, order) {
        (_, 1) => 0.5,
        (Method::Trapezoidal, _) => 1.0 / 12.0,
        (Method::Gear, _) => 2.0 / 9.0,
    }
}

/// Tolerances that enter the truncation-error test.
#[derive(Debug, Clone, Copy)]
pub struct TruncationTolerances {
    pub reltol: f64,
    pub abstol: f64,
    pub chgtol: f64,
    pub trtol: f64,
}

/// Largest step the truncation error of one state allows.
///
/// `s` holds the state at the new point and the accepted ones before it (newest first),
/// `t` the matching times; `order + 2` entries of each are used. `d_new`/`d_old` are the
/// derivatives at the new and previous points; `h` is the step just taken.
pub fn truncation_step(
    method: Method,
    order: usize,
    s: &[f64; 4],
    t: &[f64; 4],
    d_new: f64,
    d_old: f64,
    h: f64,
    tol: &TruncationTolerances,
) -> f64 {
    let points = order + 2;
    let current_tol = tol.abstol + tol.reltol * d_new.abs().max(d_old.abs());
    let charge_tol = tol.reltol * s[0].abs().max(s[1].abs()).max(tol.chgtol) / h;
    let allowed = current_tol.max(charge_tol);
    // Divided differences of order `points - 1`.
    let mut dd = [0.0; 4];
    dd[..points].copy_from_slice(&s[..points]);
    for level in 1..points {
        for i in 0..points - level {
            let span = t[i] - t[i + level];
            if span <= 0.0 {
                return f64::INFINITY;
            }
            dd[i] = (dd[i] - dd[i + 1]) / span;
        }
    }
    let estimate = error_factor(method, order) * dd[0].abs();
    let ratio = tol.trtol * allowed / estimate.max(tol.abstol);
    if order == 1 {
        ratio
    } else {
        ratio.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoidal_is_exact_for_quadratic_charge() {
        // s(t) = t², ṡ = 2t: trap is exact for a linear derivative.
        let (h, t0) = (0.1, 1.0);
        let c = Coefficients::new(Method::Trapezoidal, 2, h, h);
        let s1 = (t0 + h) * (t0 + h);
        let d = c.a0 * s1 + c.history(t0 * t0, 0.0, 2.0 * t0);
        assert!((d - 2.0 * (t0 + h)).abs() < 1e-12);
    }

    #[test]
    fn gear2_is_exact_for_quadratic_charge_with_unequal_steps() {
        let (h, h1, t0) = (0.1, 0.3, 1.0);
        let c = Coefficients::new(Method::Gear, 2, h, h1);
        let s = |t: f64| t * t;
        let d = c.a0 * s(t0 + h) + c.history(s(t0), s(t0 - h1), 0.0);
        assert!((d - 2.0 * (t0 + h)).abs() < 1e-10, "{d}");
    }

    #[test]
    fn truncation_step_shrinks_as_curvature_grows() {
        let tol = TruncationTolerances {
            reltol: 1e-3,
            abstol: 1e-12,
            chgtol: 1e-14,
            trtol: 7.0,
        };
        let t = [0.3, 0.2, 0.1, 0.0];
        let step = |k: f64| {
            let s = t.map(|x: f64| (k * x).sin());
            truncation_step(Method::Trapezoidal, 2, &s, &t, k, k, 0.1, &tol)
        };
        assert!(step(10.0) < step(1.0));
    }
}
