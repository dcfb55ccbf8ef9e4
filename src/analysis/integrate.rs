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
//! RELTOL·max(max|s|, CHGTOL)/h)` (without SPICE's ABSTOL floor under `factor·|dd|`, which
//! would cap steps near √TRTOL s on slow decks). Error constants: trapezoidal ½ (order 1) and 1/12
//! (order 2), gear ½ and 2/9.

use super::wide;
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

/// The states of a whole circuit at the new point and the accepted points before it.
#[derive(Debug, Clone, Copy)]
pub struct StateWindow<'a> {
    /// `s[0]` at the new point, then the accepted ones, newest first.
    pub s: [&'a [f64]; 4],
    /// Times of those points.
    pub t: [f64; 4],
    /// Derivatives at the new and at the previous point.
    pub d_new: &'a [f64],
    pub d_old: &'a [f64],
    /// Longest span the interval `t[2]..t[1]` may count for in the order-1 divided
    /// difference (∞: its real length). Right after a breakpoint `t[1]` is the breakpoint and
    /// the interval before it belongs to another smooth piece of the solution: counted at its
    /// full length, a long landing step dilutes the curvature that starts at the breakpoint
    /// (the difference of slopes is divided by the whole span) and the first step after it
    /// passes with an error many times its tolerance.
    pub left_span_cap: f64,
}

/// Largest step the truncation error of every state allows (the minimum over states).
///
/// Uses `order + 2` points of the window. The divided-difference spans are shared by all
/// states, so they are inverted once; the order-2 root is taken once, at the end.
pub fn truncation_limit(
    method: Method,
    order: usize,
    window: &StateWindow,
    h: f64,
    tol: &TruncationTolerances,
) -> f64 {
    let t = window.t;
    let spans = [
        t[0] - t[1],
        t[1] - t[2],
        t[2] - t[3],
        (t[0] - t[1]) + (t[1] - t[2]).min(window.left_span_cap),
        t[1] - t[3],
        t[0] - t[3],
    ];
    let used: &[usize] = if order == 1 {
        &[0, 1, 3]
    } else {
        &[0, 1, 2, 3, 4, 5]
    };
    if used.iter().any(|&i| spans[i] <= 0.0) {
        return f64::INFINITY;
    }
    let inv = spans.map(|v| 1.0 / v);
    let factor = error_factor(method, order);
    let charge_scale = tol.reltol / h;
    let allowed = |s0, s1, d_new, d_old| state_tolerance(tol, charge_scale, s0, s1, d_new, d_old);
    // allowed / estimate per state (∞ for an exact state; 0/0 is NaN, which the minimum
    // skips).
    let ratio = |num: f64, dd: f64| num / (factor * dd.abs());
    // The pass over every state, with wide vectors where the processor has them.
    let best = wide::run(
        #[inline(always)]
        || {
            if order == 1 {
                min_ratio(window, |a, b, c, _, dn, dp| {
                    let d01 = (a - b) * inv[0];
                    let d12 = (b - c) * inv[1];
                    ratio(allowed(a, b, dn, dp), (d01 - d12) * inv[3])
                })
            } else {
                min_ratio(window, |a, b, c, d, dn, dp| {
                    let d01 = (a - b) * inv[0];
                    let d12 = (b - c) * inv[1];
                    let d23 = (c - d) * inv[2];
                    let dd = ((d01 - d12) * inv[3] - (d12 - d23) * inv[4]) * inv[5];
                    ratio(allowed(a, b, dn, dp), dd)
                })
            }
        },
    );
    // No ABSTOL floor under the error estimate (SPICE has one): it mixes units (a current
    // against charge/s^(order+1)) and caps the step near sqrt(TRTOL) seconds once a state
    // settles, so slow decks (hours of simulated time) would crawl. Instead a state whose
    // estimate allows more than 4h — beyond what one step may grow to — is not a limit at
    // all; when even the tightest state allows that, nothing limits the step.
    let unconstrained = (4.0 * h).powi(order as i32);
    let worst = tol.trtol * best;
    if worst >= unconstrained {
        f64::INFINITY
    } else if order == 1 {
        worst
    } else {
        worst.sqrt()
    }
}

/// Truncation tolerance of a state (the numerator of its step ratio): the larger of the
/// current tolerance `abstol + reltol·max(|d_new|, |d_old|)` and the charge tolerance
/// `charge_scale·max(|s0|, |s1|, chgtol)`, `charge_scale` being `reltol / h`.
#[inline(always)]
pub fn state_tolerance(
    tol: &TruncationTolerances,
    charge_scale: f64,
    s0: f64,
    s1: f64,
    d_new: f64,
    d_old: f64,
) -> f64 {
    let current_tol = tol.abstol + tol.reltol * larger(d_new.abs(), d_old.abs());
    let charge_tol = charge_scale * larger(larger(s0.abs(), s1.abs()), tol.chgtol);
    larger(current_tol, charge_tol)
}

/// `a` if it is the larger, else `b` (a plain comparison: `f64::max` handles NaN by a
/// branch and keeps the loops below from vectorising; the values here are finite).
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Independent running minima in [`min_ratio`]: two 256-bit registers' worth (with four,
/// the AVX2 copy would stay on 128-bit registers).
const LANES: usize = 8;

/// Minimum of `ratio` over the window's states, NaN skipped: [`LANES`] independent running
/// minima (plain comparisons), so the pass vectorises (`f64::min` folded in sequence
/// does not); the minimum is exact, so the lanes change nothing but the speed. Always
/// inlined, so that it is compiled with its caller's wide vectors ([`wide`]).
#[inline(always)]
fn min_ratio(window: &StateWindow, ratio: impl Fn(f64, f64, f64, f64, f64, f64) -> f64) -> f64 {
    let [s0, s1, s2, s3] = window.s.map(|s| s.as_chunks::<LANES>());
    let (dn, dp) = (
        window.d_new.as_chunks::<LANES>(),
        window.d_old.as_chunks::<LANES>(),
    );
    let mut best = [f64::INFINITY; LANES];
    let blocks =
        s0.0.iter()
            .zip(s1.0)
            .zip(s2.0)
            .zip(s3.0)
            .zip(dn.0.iter().zip(dp.0));
    for ((((a, b), c), d), (n, p)) in blocks {
        for l in 0..LANES {
            let r = ratio(a[l], b[l], c[l], d[l], n[l], p[l]);
            best[l] = if r < best[l] { r } else { best[l] };
        }
    }
    let tail =
        s0.1.iter()
            .zip(s1.1)
            .zip(s2.1)
            .zip(s3.1)
            .zip(dn.1.iter().zip(dp.1));
    for ((((&a, &b), &c), &d), (&n, &p)) in tail {
        let r = ratio(a, b, c, d, n, p);
        best[0] = if r < best[0] { r } else { best[0] };
    }
    best.iter()
        .fold(f64::INFINITY, |m, &v| if v < m { v } else { m })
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
    fn truncation_limit_shrinks_as_curvature_grows() {
        let tol = TruncationTolerances {
            reltol: 1e-3,
            abstol: 1e-12,
            chgtol: 1e-14,
            trtol: 7.0,
        };
        let t = [0.3, 0.2, 0.1, 0.0];
        let step = |k: f64| {
            let s = t.map(|x: f64| vec![(k * x).sin()]);
            let d = [k];
            let window = StateWindow {
                s: [&s[0], &s[1], &s[2], &s[3]],
                t,
                d_new: &d,
                d_old: &d,
                left_span_cap: f64::INFINITY,
            };
            truncation_limit(Method::Trapezoidal, 2, &window, 0.1, &tol)
        };
        assert!(step(10.0) < step(1.0));
    }

    #[test]
    fn capped_left_span_sees_the_curvature_that_starts_at_a_breakpoint() {
        // s = 0 up to the breakpoint t = 1, then (t - 1)²: one backward-Euler step h after it.
        let tol = TruncationTolerances {
            reltol: 0.0,
            abstol: 1e-6,
            chgtol: 0.0,
            trtol: 1.0,
        };
        let h = 1e-3;
        let limit = |landing: f64, cap: f64| {
            let t = [1.0 + h, 1.0, 1.0 - landing, 1.0 - 2.0 * landing];
            let s = t.map(|x: f64| vec![if x > 1.0 { (x - 1.0) * (x - 1.0) } else { 0.0 }]);
            let d = [0.0];
            let window = StateWindow {
                s: [&s[0], &s[1], &s[2], &s[3]],
                t,
                d_new: &d,
                d_old: &d,
                left_span_cap: cap,
            };
            truncation_limit(Method::Trapezoidal, 1, &window, h, &tol)
        };
        // Second divided difference over [1 - h, 1, 1 + h]: (h²/h − 0)/(2h) = ½, error
        // estimate ½·½ = ¼ per unit step, so the allowed step is TRTOL·ABSTOL/¼ = 4e-6.
        // A landing step 100× longer than h dilutes the estimate ~50×; capping the span at h
        // restores the undiluted answer.
        assert!((limit(h, f64::INFINITY) - 4e-6).abs() < 1e-15);
        assert!(limit(0.1, f64::INFINITY) > 40.0 * 4e-6);
        assert!((limit(0.1, h) - 4e-6).abs() < 1e-15);
    }

    #[test]
    fn truncation_limit_follows_the_third_derivative() {
        // s = t³: third divided difference is 1, so h² = trtol·tol/(1/12).
        let tol = TruncationTolerances {
            reltol: 0.0,
            abstol: 1e-3,
            chgtol: 0.0,
            trtol: 1.0,
        };
        let t = [0.4, 0.3, 0.1, 0.0];
        let s = t.map(|x: f64| vec![x * x * x]);
        let d = [0.0];
        let window = StateWindow {
            s: [&s[0], &s[1], &s[2], &s[3]],
            t,
            d_new: &d,
            d_old: &d,
            left_span_cap: f64::INFINITY,
        };
        let h = truncation_limit(Method::Trapezoidal, 2, &window, 0.1, &tol);
        assert!((h - (1e-3f64 * 12.0).sqrt()).abs() < 1e-12, "{h}");
    }
}
