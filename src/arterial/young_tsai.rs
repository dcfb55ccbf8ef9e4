//! The Young–Tsai stenosis: the pressure drop across the narrowed segment as a function of
//! its flow, written as a behavioural source.
//!
//! Young & Tsai (1973): `ΔP = Kv·μ/(2π·r0³)·Q + Kt·ρ/(2·A0²)·(A0/As − 1)²·|Q|·Q`
//! (+ `Ku·ρ·Ls/A0·dQ/dt`), with `Kv = 32·(Ls/D0)·(A0/As)²`, `Kt` = [`KT`] 1.52 and
//! `Ku` ≈ 1.2; r0, D0, A0 the healthy radius, diameter and area, As the narrowed area and Ls
//! the stenosis length (one segment). The viscous coefficient equals the narrowed segment's
//! Poiseuille resistance `8μLs/(π·rs⁴)`; the quadratic one is the expansion loss.
//!
//! Units: μ = [`VISCOSITY_POISE`] 0.035 P (dyn·s/cm², the viscosity Table 1's resistances
//! imply: R = 8μl/(πr⁴) with μ = 3.5 mPa·s), ρ = [`DENSITY_G_PER_CM3`] 1.06 g/cm³, lengths in
//! cm; dyn/cm² ÷ 1333.22 = mmHg, so `Rv` is in mmHg·s/ml and `kt` in mmHg·s²/ml².
//!
//! Cards, for segment k of vessel `key` (in place of its resistor `R<key>_<k>`):
//! ```text
//! Vst_<key>_<k> <input> st_<key>_<k> 0                    0 V sensor: the segment's flow
//! Bst_<key>_<k> st_<key>_<k> <key>_<k>_m V = Rv*i(Vst_<key>_<k>) + kt*abs(i(...))*i(...)
//! ```
//! followed by the segment's `L` (∝ r⁻²) and `C` (∝ r³) as in the linear model. The inertial
//! term is not added: the narrowed segment's own inductance, 9ρLs/(4π·rs²) = 2.25·ρ·Ls/As, is
//! already larger than `Ku·ρ·Ls/A0`. A deck with a Young–Tsai source sets
//! `.options abstol=` [`ABSTOL`] so ngspice converges with the sensor chain.

use super::cards::Card;
use super::data::Vessel;
use super::lumped::{round_sig, SIGNIFICANT_DIGITS};
use crate::parse::emit::number;

/// Young–Tsai's turbulent (expansion) coefficient Kt.
pub const KT: f64 = 1.52;
/// Blood viscosity, poise.
pub const VISCOSITY_POISE: f64 = 0.035;
/// Blood density, g/cm³.
pub const DENSITY_G_PER_CM3: f64 = 1.06;
/// dyn/cm² per mmHg.
pub const DYN_PER_CM2_PER_MMHG: f64 = 1333.22;
/// `.options abstol` (ml/s) of a deck with a Young–Tsai source: ngspice 39.3 stops with
/// "timestep too small" near t = 1e-5 s on the thoracic 30 % deck at its default 1e-12 and
/// at 1e-9 or 1e-8; at 1e-6 every default sweep deck runs (`golden/research/ngspice_sweep.py`),
/// and the healthy deck's pressures move by ≤ 0.003 mmHg (a millionth of the ~100 ml/s flows).
pub const ABSTOL: f64 = 1e-6;

/// `ΔP = rv·Q + kt·|Q|·Q` of one stenosed segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Viscous term, mmHg·s/ml.
    pub rv: f64,
    /// Expansion term, mmHg·s²/ml².
    pub kt: f64,
}

/// The coefficients of a segment of `vessel` narrowed to `radius_scale` of its radius,
/// rounded to the generator's significant digits.
pub fn coefficients(vessel: &Vessel, radius_scale: f64) -> Coefficients {
    let r0 = vessel.radius_cm;
    let ls = vessel.segment_length_cm;
    let a0 = std::f64::consts::PI * r0 * r0;
    let area_ratio = radius_scale.powi(-2);
    let kv = 32.0 * ls / (2.0 * r0) * area_ratio * area_ratio;
    let rv = kv * VISCOSITY_POISE / (2.0 * std::f64::consts::PI * r0.powi(3));
    let kt = KT * DENSITY_G_PER_CM3 / (2.0 * a0 * a0) * (area_ratio - 1.0).powi(2);
    Coefficients {
        rv: round_sig(rv / DYN_PER_CM2_PER_MMHG, SIGNIFICANT_DIGITS),
        kt: round_sig(kt / DYN_PER_CM2_PER_MMHG, SIGNIFICANT_DIGITS),
    }
}

/// Name of the sensor of segment `k` of `key`.
pub fn sensor_name(key: &str, k: usize) -> String {
    format!("Vst_{key}_{k}")
}

/// The sensor and drop cards from `input` to `output` (see the module docs).
pub fn cards(key: &str, k: usize, input: &str, output: &str, c: Coefficients) -> Vec<Card> {
    let sensor = sensor_name(key, k);
    let node = format!("st_{key}_{k}");
    let q = format!("i({sensor})");
    vec![
        super::cards::dc_source(sensor.clone(), input, &node, 0.0).into(),
        Card::Text(format!(
            "Bst_{key}_{k} {node} {output} V = {}*{q}+{}*abs({q})*{q}",
            number(c.rv),
            number(c.kt)
        )),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arterial::data::vessel;
    use crate::arterial::lumped::segment_rlc;

    fn iliac() -> &'static Vessel {
        vessel("iliac_r").unwrap_or_else(|| panic!("iliac_r"))
    }

    #[test]
    fn viscous_term_is_the_narrowed_segments_poiseuille_resistance() {
        // Table 1's R is Poiseuille with the same μ, so Rv = R_healthy / s⁴ (within the
        // reconstruction's rounding of r and l, 1 %).
        for v in [
            iliac(),
            vessel("thoracic").unwrap_or_else(|| panic!("thoracic")),
        ] {
            for s in [0.8, 0.5, 0.2] {
                let rv = coefficients(v, s).rv;
                let r = segment_rlc(v, s).r;
                assert!((rv / r - 1.0).abs() < 0.01, "{} {s}: {rv} vs {r}", v.key);
            }
        }
    }

    #[test]
    fn expansion_term_of_an_80_percent_iliac_stenosis() {
        // Kt·ρ/(2A0²)·(A0/As − 1)² with A0 = π·0.52² cm², A0/As = 25:
        // 1.52·1.06/(2·0.84949²)·24² dyn·s²/cm⁸ = 643.4 → 0.4826 mmHg·s²/ml².
        let kt = coefficients(iliac(), 0.2).kt;
        let a0 = std::f64::consts::PI * 0.52f64.powi(2);
        let expected = 1.52 * 1.06 / (2.0 * a0 * a0) * 576.0 / 1333.22;
        assert!((kt / expected - 1.0).abs() < 1e-5, "{kt} vs {expected}");
        assert!((kt - 0.4826).abs() < 1e-3);
        assert_eq!(coefficients(iliac(), 1.0).kt, 0.0);
    }
}
