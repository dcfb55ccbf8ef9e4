//! Table 1 → netlist units (1 V = 1 mmHg, 1 A = 1 ml/s, 1 s), and the radius scaling used for
//! stenosis.
//!
//! | quantity | Table 1 unit         | netlist unit        | factor           |
//! |----------|----------------------|---------------------|------------------|
//! | R        | "kΩ" = Pa·s/ml       | mmHg·s/ml (Ω)       | ÷ 133.322        |
//! | C        | "µF" = 1e-3 ml/Pa    | ml/mmHg (F)         | × 0.133322       |
//! | L        | "µH" = Pa·s²/ml      | mmHg·s²/ml (H)      | ÷ 133.322        |
//!
//! (The paper's own unit list is off by 10× for C and 10⁹ for L; see docs/arterial-model.md, "Units".) A segment whose
//! radius is scaled by `s = r'/r` (wall thickness and Young's modulus unchanged) has
//! R ∝ r⁻⁴, L ∝ r⁻², C ∝ r³, so R' = R·s⁻⁴, L' = L·s⁻², C' = C·s³.
//! Values are rounded to [`SIGNIFICANT_DIGITS`] so the emitted deck stays readable and a sweep
//! that sets them on an elaborated circuit uses exactly the numbers the deck prints.

use super::data::Vessel;

/// Pascal per mmHg.
pub const PA_PER_MMHG: f64 = 133.322;

/// Significant digits kept in every generated element value.
pub const SIGNIFICANT_DIGITS: i32 = 6;

/// One segment's element values in netlist units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rlc {
    /// Series resistance, mmHg·s/ml.
    pub r: f64,
    /// Series inertance, mmHg·s²/ml.
    pub l: f64,
    /// Shunt compliance, ml/mmHg.
    pub c: f64,
}

/// Round to `digits` significant decimal digits (0 stays 0).
pub fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let magnitude = x.abs().log10().floor() as i32;
    let shift = digits - 1 - magnitude;
    let scaled = (x * 10f64.powi(shift)).round();
    // Dividing by an exact power of ten rounds once, so the result is the nearest f64 to the
    // decimal with `digits` digits (for the magnitudes used here).
    if shift >= 0 {
        scaled / 10f64.powi(shift)
    } else {
        scaled * 10f64.powi(-shift)
    }
}

/// A vessel's per-segment values with its radius scaled by `radius_scale` (1 = healthy).
pub fn segment_rlc(vessel: &Vessel, radius_scale: f64) -> Rlc {
    let s = radius_scale;
    Rlc {
        r: round_sig(vessel.r_table / PA_PER_MMHG / s.powi(4), SIGNIFICANT_DIGITS),
        l: round_sig(vessel.l_table / PA_PER_MMHG / (s * s), SIGNIFICANT_DIGITS),
        c: round_sig(
            vessel.c_table * PA_PER_MMHG * 1e-3 * s.powi(3),
            SIGNIFICANT_DIGITS,
        ),
    }
}

/// LC transit time of one healthy segment, s (segment length / pulse-wave speed).
pub fn transit_time(vessel: &Vessel) -> f64 {
    let rlc = segment_rlc(vessel, 1.0);
    (rlc.l * rlc.c).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arterial::data::{vessel, VESSELS};

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    #[test]
    fn thoracic_segment_matches_spec_example() {
        let th = vessel("thoracic").map(|v| segment_rlc(v, 1.0));
        let th = th.unwrap_or(Rlc {
            r: 0.0,
            l: 0.0,
            c: 0.0,
        });
        assert!(rel(th.r, 1.887e-4) < 1e-3, "R {}", th.r);
        assert!(rel(th.c, 0.05742) < 1e-3, "C {}", th.c);
        assert!(rel(th.l, 1.823e-3) < 1e-3, "L {}", th.l);
    }

    #[test]
    fn radius_scaling_follows_poiseuille_and_thin_wall_laws() {
        for v in &VESSELS {
            let a = segment_rlc(v, 1.0);
            let b = segment_rlc(v, 0.5);
            assert!(rel(b.r, a.r * 16.0) < 2e-5, "{}", v.key);
            assert!(rel(b.l, a.l * 4.0) < 2e-5, "{}", v.key);
            assert!(rel(b.c, a.c / 8.0) < 2e-5, "{}", v.key);
        }
    }

    #[test]
    fn total_arterial_compliance_and_aortic_wave_speed_are_physiological() {
        let total: f64 = VESSELS
            .iter()
            .map(|v| segment_rlc(v, 1.0).c * v.segments as f64)
            .sum();
        assert!(
            (0.8..1.0).contains(&total),
            "total compliance {total} ml/mmHg"
        );
        let th = vessel("thoracic").map_or(0.0, |v| v.segment_length_cm * 1e-2 / transit_time(v));
        assert!((3.0..5.0).contains(&th), "thoracic wave speed {th} m/s");
    }

    #[test]
    fn round_sig_keeps_six_digits() {
        assert_eq!(round_sig(1.8867852e-4, 6), 1.88679e-4);
        assert_eq!(round_sig(123456.7, 3), 123000.0);
        assert_eq!(round_sig(0.0, 6), 0.0);
        assert_eq!(round_sig(-0.0123456789, 4), -0.01235);
    }
}
