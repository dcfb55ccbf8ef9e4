//! High-frequency damping of the ascending aorta: a resistor `Rdamp_<key>_<k>` in parallel
//! with each segment's inductor, equal to the segment's characteristic impedance √(L/C).
//!
//! Why: the 27 ascending segments (2 mm each) are almost lossless (R/√(L/C) ≈ 3e-5), and the
//! open aortic valve ties them to the LV pressure source (zero impedance). The PWL corners of
//! the LV waveform then excite the ladder's own modes, which ring at ~250 Hz with 1–2 mmHg
//! during systole. Those modes are artefacts of lumping (a 27-section ladder has a cut-off
//! near 1/(π√(LC)) ≈ 560 Hz) and far above the physiological harmonics (< 20 Hz); in a real
//! artery they are removed by the frequency-dependent viscous loss (Womersley: the effective
//! resistance grows roughly with √ω) and by wall viscosity.
//!
//! `R ∥ L` models that growth: its impedance is jωL for ω ≪ R/L and R for ω ≫ R/L. With
//! R = √(L/C) the corner R/L = 1/√(LC) is the segment's own LC frequency (≈ 280 Hz), so the
//! ladder's spurious modes are damped within a few periods while the heart's harmonics see
//! a negligible extra resistance, ω²L²/R per segment: 27 × 1.2e-4 mmHg·s/ml at 10 Hz.
//! Only the ascending aorta is damped: it alone has many very short segments driven
//! directly by the valve; every other vessel (and every stenosable segment) is unchanged.

use super::data::Vessel;
use super::lumped::{round_sig, segment_rlc, SIGNIFICANT_DIGITS};

/// Vessels whose segments carry a damping resistor.
pub const DAMPED_VESSELS: [&str; 1] = ["asc_aorta"];

/// The damping resistor of each segment of `vessel`, mmHg·s/ml, or `None` when undamped.
pub fn damping_resistance(vessel: &Vessel) -> Option<f64> {
    if !DAMPED_VESSELS.contains(&vessel.key) {
        return None;
    }
    let rlc = segment_rlc(vessel, 1.0);
    Some(round_sig((rlc.l / rlc.c).sqrt(), SIGNIFICANT_DIGITS))
}

/// Name of the damping resistor of segment `k` of vessel `key`.
pub fn damping_name(key: &str, k: usize) -> String {
    format!("Rdamp_{key}_{k}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arterial::data::{vessel, VESSELS};

    #[test]
    fn only_the_ascending_aorta_is_damped_at_its_characteristic_impedance() {
        let asc = vessel("asc_aorta").and_then(damping_resistance);
        let z = asc.unwrap_or(f64::NAN);
        // √(5.46496e-5 / 0.00598389) mmHg·s/ml.
        assert!((z - 0.0955664).abs() < 1e-6, "{z}");
        let damped = VESSELS
            .iter()
            .filter(|v| damping_resistance(v).is_some())
            .count();
        assert_eq!(damped, 1);
    }

    #[test]
    fn extra_resistance_at_heart_harmonics_is_negligible() {
        let v = vessel("asc_aorta").map(|v| (segment_rlc(v, 1.0), damping_resistance(v)));
        let Some((rlc, Some(r))) = v else {
            panic!("asc_aorta missing")
        };
        // Re{R ∥ jωL} at 10 Hz over the 27 segments, against ~1 mmHg·s/ml of periphery.
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let x = w * rlc.l;
        let re = r * x * x / (r * r + x * x);
        assert!(27.0 * re < 5e-3, "{}", 27.0 * re);
        // At the ringing frequency (250 Hz) the damping is strong: Re > 30 % of |Z|.
        let w = 2.0 * std::f64::consts::PI * 250.0;
        let x = w * rlc.l;
        let re = r * x * x / (r * r + x * x);
        let im = r * r * x / (r * r + x * x);
        assert!(re / re.hypot(im) > 0.3);
    }
}
