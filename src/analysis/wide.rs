//! Wide vector registers for the passes over every state or unknown of a time point,
//! chosen at run time.
//!
//! Those passes (the truncation-error minimum over the states, the junction-space Newton's
//! reconstruction of the solution) are written so that the compiler vectorises them. Built
//! for the baseline x86-64 target, it can only use 128-bit SSE2 registers, two `f64` lanes.
//! [`run`] executes such a pass compiled for AVX2 (256-bit registers, four lanes) when the
//! processor has it, and as built otherwise. Each element still goes through the same IEEE
//! operations in the same order (Rust never contracts `a·b + c` into a fused multiply-add),
//! so the results are bit-identical either way; only the speed differs.
//!
//! The pass must be inlined into [`run`]'s AVX2 copy to be compiled for it: mark the closure
//! `#[inline(always)]`, and the functions it calls too (out of line they keep the baseline
//! code).

/// Run `pass`, compiled for AVX2 when the processor supports it.
#[inline(always)]
pub fn run<R>(pass: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: `with_avx2` only requires the processor to support AVX2, checked just
        // above.
        return unsafe { with_avx2(pass) };
    }
    pass()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn with_avx2<R>(pass: impl FnOnce() -> R) -> R {
    pass()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_the_pass_and_returns_its_value() {
        let values: Vec<f64> = (0..37).map(|k| (k as f64 * 0.37).sin()).collect();
        let scalar: f64 = values.iter().map(|v| v * 3.0 - 1.0).sum();
        let wide = run(|| values.iter().map(|v| v * 3.0 - 1.0).sum::<f64>());
        assert_eq!(scalar.to_bits(), wide.to_bits());
    }
}
