//! The convective (expansion) pressure loss of a stenosis, added to the narrowed segment's
//! Poiseuille resistance.
//!
//! Young & Tsai (1973) measured the pressure drop across a stenosis as
//! ΔP = Kv·μ/D0·U + Kt·ρ/2·(A0/A1 − 1)²·U|U| + Ku·ρ·Ls·dU/dt, with U the velocity in the
//! unobstructed lumen (area A0), A1 the narrowest area and Kt ≈ 1.52. The viscous term is the
//! narrowed segment's Poiseuille resistance, already in R ∝ r⁻⁴; the inertial term is smaller
//! than the segment's own inertance (L = 9ρl/(4πr'²) = 2.25·ρ·l/A1 over the whole segment,
//! against Ku·ρ·Ls/A0 with Ku ≈ 1.2), so only the quadratic expansion loss is added:
//! ΔP = k·Q|Q| with k = Kt·ρ/(2·A0²)·(A0/A1 − 1)² (mmHg·s²/ml² below).
//!
//! A deck has only linear resistors, so the loss is linearised at the moment systolic pressure
//! is measured: at the segment's **peak systolic flow**. Linearising at the mean flow (4× lower)
//! understates the systolic drop by the same factor; linearising at the healthy peak flow Q_h
//! overstates it at severe grades, where the stenosis itself throttles the flow (80 %
//! thoracic: 7.6 mmHg·s/ml instead of the self-consistent 1.5). The resistance used is the
//! self-consistent one for a stenosis in series with its own vessel: a forward wave that
//! carries Q_h through the healthy vessel (characteristic impedance Z0 = √(L/C) on both
//! sides) carries Q = Q_h·2Z0/(2Z0 + R) through a series R, and R = k·Q gives
//! R = √(Z0² + 2·k·Q_h·Z0) − Z0 (→ k·Q_h for a mild stenosis). Against the fixed point
//! R = k·Q_peak(R) iterated with full simulations (4 runs per point instead of 1) it is within
//! 11 % for the thoracic and iliac sweeps and 14 % for abd_upper; it overstates the loss by up
//! to 37 % for abd_lower and 88 % for femoral_r at 70 %, whose downstream impedance is far
//! from Z0 (docs/arterial-model.md, "Stenosis").
//!
//! Q_h is the peak of i(L<key>_<k>) over the last cycle of the healthy deck with the same
//! options ([`healthy_peak_flows`]); `hemospice sweep` reads it from its baseline run, so
//! both produce the same element values.

use super::data::Vessel;
use super::lumped::{segment_rlc, PA_PER_MMHG};
use super::{build, ArterialOptions};
use crate::analysis::Prepared;
use crate::circuit::elaborate::elaborate;
use crate::error::{Error, SimError};
use crate::metrics::cycle_metrics;
use crate::output::Waveforms;
use std::sync::atomic::AtomicBool;

/// Young–Tsai expansion-loss coefficient (dimensionless).
pub const KT: f64 = 1.52;
/// Blood density, kg/m³ (the value Table 1's inertances imply).
pub const BLOOD_DENSITY: f64 = 1050.0;

/// k of ΔP = k·Q|Q| for `vessel` with its radius scaled by `radius_scale`, mmHg·s²/ml².
pub fn loss_coefficient(vessel: &Vessel, radius_scale: f64) -> f64 {
    let radius_m = vessel.radius_cm * 1e-2;
    let a0 = std::f64::consts::PI * radius_m * radius_m;
    let area_ratio = radius_scale.powi(-2);
    let pa_s2_per_m6 = KT * BLOOD_DENSITY / (2.0 * a0 * a0) * (area_ratio - 1.0).powi(2);
    // 1 m⁶ = 1e12 ml².
    pa_s2_per_m6 / PA_PER_MMHG * 1e-12
}

/// The linearised loss resistance (mmHg·s/ml) for a healthy peak flow `healthy_peak_flow`
/// (ml/s): R = √(Z0² + 2·k·Q_h·Z0) − Z0 (see the module docs). 0 for an unnarrowed segment.
pub fn loss_resistance(vessel: &Vessel, radius_scale: f64, healthy_peak_flow: f64) -> f64 {
    let k = loss_coefficient(vessel, radius_scale);
    let healthy = segment_rlc(vessel, 1.0);
    let z0 = (healthy.l / healthy.c).sqrt();
    let q = healthy_peak_flow.max(0.0);
    let r = (z0 * z0 + 2.0 * k * q * z0).sqrt() - z0;
    r.max(0.0)
}

/// The vector holding the flow through segment `k` of vessel `key` (its inductor current).
pub fn flow_vector(key: &str, k: usize) -> String {
    format!("i({})", build::segment_names(key, k).inductor).to_ascii_lowercase()
}

/// Peak (systolic) flow, ml/s, of the last full cycle of `flow` sampled at `time`.
pub fn peak_flow(time: &[f64], flow: &[f64], period: f64) -> Option<f64> {
    cycle_metrics(time, flow, period).map(|m| m.last.max)
}

/// The peak systolic flow (ml/s) through each `(key, segment)` in the healthy deck with
/// `opts`' settings (its stenoses removed): one simulation.
pub fn healthy_peak_flows(
    opts: &ArterialOptions,
    segments: &[(&str, usize)],
) -> Result<Vec<f64>, Error> {
    let healthy = ArterialOptions {
        stenoses: Vec::new(),
        ..opts.clone()
    };
    let deck = build::build(&healthy, &[])
        .and_then(|g| g.deck())
        .map_err(Error::Usage)?;
    let (circuit, _warnings) = elaborate(&deck)?;
    let mut waves = Waveforms::default();
    Prepared::new(&circuit)
        .and_then(|mut p| p.transient(&mut waves, &AtomicBool::new(false)))
        .map_err(|e| {
            Error::Sim(SimError {
                message: format!("healthy run for the stenosis flow: {}", e.message),
                ..e
            })
        })?;
    let time = waves.data.first().map_or(&[][..], Vec::as_slice);
    segments
        .iter()
        .map(|&(key, k)| {
            let name = flow_vector(key, k);
            waves
                .find(&name)
                .and_then(|i| peak_flow(time, &waves.data[i], opts.period()))
                .ok_or_else(|| Error::Usage(format!("healthy run: no full cycle of {name}")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arterial::data::vessel;

    fn thoracic() -> &'static Vessel {
        vessel("thoracic").unwrap_or_else(|| panic!("thoracic"))
    }

    /// The example of docs/arterial-model.md ("Stenosis"): a 50 % diameter thoracic stenosis at 0.8 m/s loses
    /// Kt·ρ/2·(4 − 1)²·U² = 1.52·525·9·0.64 Pa ≈ 34.5 mmHg.
    #[test]
    fn fifty_percent_thoracic_at_peak_velocity_loses_about_35_mmhg() {
        let v = thoracic();
        let a0_ml_per_m = std::f64::consts::PI * (1.07e-2f64).powi(2) * 1e6;
        let q = 0.8 * a0_ml_per_m;
        let dp = loss_coefficient(v, 0.5) * q * q;
        let expected = 1.52 * 1050.0 / 2.0 * 9.0 * 0.64 / 133.322;
        assert!((dp / expected - 1.0).abs() < 1e-9, "{dp} vs {expected}");
        assert!((dp - 34.5).abs() < 0.1);
    }

    #[test]
    fn loss_resistance_solves_the_series_line_balance() {
        let v = thoracic();
        let rlc = segment_rlc(v, 1.0);
        let z0 = (rlc.l / rlc.c).sqrt();
        for (scale, q) in [(0.7, 250.0), (0.5, 290.0), (0.2, 290.0)] {
            let k = loss_coefficient(v, scale);
            let r = loss_resistance(v, scale, q);
            // R = k·Q with Q = Q_h·2Z0/(2Z0 + R), and never more than k·Q_h.
            let balance = k * q * 2.0 * z0 / (2.0 * z0 + r);
            assert!(
                (r / balance - 1.0).abs() < 1e-9,
                "{scale}: {r} vs {balance}"
            );
            assert!(r < k * q);
        }
        // Mild stenosis: the flow barely changes, R ≈ k·Q_h.
        let mild = loss_resistance(v, 0.95, 290.0);
        assert!((mild / (loss_coefficient(v, 0.95) * 290.0) - 1.0).abs() < 0.01);
        assert_eq!(loss_resistance(v, 1.0, 290.0), 0.0);
        assert_eq!(loss_resistance(v, 0.5, 0.0), 0.0);
    }
}
