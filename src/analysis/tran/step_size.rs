//! The step sizes the time loop takes: the ladder TMAX/2ᵏ, landing steps rounded so that
//! periodic landings recur, and the growth rule.

/// Landing steps are rounded to multiples of TMAX·2^−LANDING_GRID_BITS…
const LANDING_GRID_BITS: i32 = 30;
/// …where that changes them by at most this fraction.
const LANDING_TOLERANCE: f64 = 1e-6;

/// A step doubles only when the truncation error allows this much more than the double:
/// a step that barely fits its bound is often rejected next time, which costs a whole
/// solve.
pub(super) const GROWTH_MARGIN: f64 = 1.5;

/// The step that lands on a breakpoint `gap` ahead, rounded to a multiple of TMAX·2⁻³⁰
/// (≈ 1e-9 of TMAX) when that changes it by at most [`LANDING_TOLERANCE`] of itself (gaps
/// from about 5e-4·TMAX up); the time itself still lands on the breakpoint exactly.
///
/// A landing step is off the ladder of [`quantize`], so it costs a factorisation of its
/// own. With a periodic source (the heartbeat), the landing gaps of later periods equal
/// those of earlier ones but for the rounding of the absolute times (an ulp of t, 1e-15 s
/// at t ≈ 6 s); rounded to the grid they repeat bit for bit, and their factorisations are
/// found in the cache. The rungs of the ladder are multiples of the grid, so they stay as
/// they are; shorter gaps keep their exact length.
pub(super) fn landing_step(gap: f64, tmax: f64) -> f64 {
    let grid = tmax * (-LANDING_GRID_BITS as f64).exp2();
    let rounded = (gap / grid).round() * grid;
    if (rounded - gap).abs() <= LANDING_TOLERANCE * gap {
        rounded
    } else {
        gap
    }
}

/// The largest step of the form TMAX/2ᵏ not above `h` (k ≥ 0).
///
/// Steps are taken from this ladder (except those that land on a breakpoint) so that step
/// sizes recur and the factorisations of the linear part, cached per step size, are reused
/// instead of recomputed on nearly every step. A ladder step is never larger than the
/// truncation-error bound, so accuracy is at least that of free step sizes.
pub(super) fn quantize(h: f64, tmax: f64) -> f64 {
    if h.is_nan() || h >= tmax {
        return tmax;
    }
    let mut k = (tmax / h).log2().ceil().max(0.0) as i32;
    let mut q = tmax * (-k as f64).exp2();
    while q > h && k < 1100 {
        k += 1;
        q = tmax * (-k as f64).exp2();
    }
    q
}

/// The step after an accepted one of length `h` whose truncation bound is `h_lte`: double
/// only with margin ([`GROWTH_MARGIN`]), else the bound (never more than `h`).
pub(super) fn next_step(h: f64, h_lte: f64) -> f64 {
    if h_lte >= GROWTH_MARGIN * 2.0 * h {
        2.0 * h
    } else {
        h_lte.min(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landing_steps_change_by_rounding_only_and_recur() {
        let tmax = 1e-3;
        for &gap in &[3.7e-4, 1.234_567_891_234e-5, 0.999_999_999e-3, 6e-7, 5e-13] {
            let h = landing_step(gap, tmax);
            assert!((h - gap).abs() <= LANDING_TOLERANCE * gap, "{gap} -> {h}");
        }
        // Gaps a few ulps of t apart (a later heartbeat's rounding) give the same step.
        let gap = 2.345_678_9e-4;
        assert_eq!(landing_step(gap, tmax), landing_step(gap + 4e-16, tmax));
        assert_eq!(landing_step(gap, tmax), landing_step(gap - 4e-16, tmax));
        // Ladder rungs, short gaps and degenerate ones stay as they are.
        assert_eq!(landing_step(tmax / 8.0, tmax), tmax / 8.0);
        assert_eq!(landing_step(tmax, tmax), tmax);
        assert_eq!(landing_step(1.3e-12, tmax), 1.3e-12);
        assert_eq!(landing_step(0.0, tmax), 0.0);
        assert!(landing_step(f64::NAN, tmax).is_nan());
    }

    #[test]
    fn ladder_steps_are_the_largest_rung_not_above_the_request() {
        let tmax = 1e-3;
        assert_eq!(quantize(2e-3, tmax), tmax);
        assert_eq!(quantize(f64::NAN, tmax), tmax);
        for &h in &[7.3e-4, 2.5e-4, 1.0e-7, 3.3e-12] {
            let q = quantize(h, tmax);
            assert!(q <= h && 2.0 * q > h, "{h} -> {q}");
            assert_eq!((tmax / q).log2().fract(), 0.0, "{q} is a rung");
        }
    }
}
