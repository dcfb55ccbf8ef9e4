//! Wall motion ("peristaltic" sources of the paper): a PWL voltage source in series at the inlet
//! of the thoracic aorta, both abdominal parts, the common iliacs and the femorals.
//!
//! `Vwm_<key> <key>_in <parent node> PWL(...) r=0` raises the vessel's inlet pressure by the
//! waveform (mmHg). One beat: a triangle that starts `ONSET` after the beat starts plus the
//! pulse-wave delay, peaks `RISE` later at `+amplitude` and is back `FALL` after that, on a
//! constant negative baseline chosen so the beat's mean is exactly 0 (the sources add pressure
//! in systole without shifting mean pressure). The delay is the LC transit time Σ√(L·C) of the
//! healthy segments from the aortic root to the vessel's inlet (the model's own wave speed).
//! ONSET, RISE and FALL scale with the period; the delay does not.

use super::data::path_from_root;
use super::lumped::{round_sig, transit_time};

/// Vessels with a wall-motion source and its amplitude, mmHg (our choice: the paper gives none).
pub const SOURCES: [(&str, f64); 7] = [
    ("thoracic", 2.0),
    ("abd_upper", 2.0),
    ("abd_lower", 2.0),
    ("iliac_l", 3.0),
    ("iliac_r", 3.0),
    ("femoral_l", 3.0),
    ("femoral_r", 3.0),
];

/// Timing of the triangle at 75 bpm (period 0.8 s), s.
pub const ONSET: f64 = 0.04;
pub const RISE: f64 = 0.10;
pub const FALL: f64 = 0.14;

/// Pulse-wave delay from the aortic root to the inlet of vessel `key`, s.
pub fn delay(key: &str) -> Option<f64> {
    let path = path_from_root(key)?;
    let upstream = path.len().saturating_sub(1);
    Some(
        path.iter()
            .take(upstream)
            .map(|(v, k)| transit_time(v) * *k as f64)
            .sum(),
    )
}

/// One beat of the source for `amplitude` mmHg, `delay` s and `period` s.
pub fn waveform(amplitude: f64, delay: f64, period: f64) -> Result<Vec<(f64, f64)>, String> {
    let k = period / super::heart::BASE_PERIOD_S;
    let start = ONSET * k + delay;
    let peak = start + RISE * k;
    let end = peak + FALL * k;
    if end >= period {
        return Err(format!(
            "wall motion: the pulse (delay {delay:.3} s) does not fit in a {period:.3} s beat; \
             lower the heart rate or use --no-wall-motion"
        ));
    }
    let width = end - start;
    // Triangle of height (A + b) over `width` on baseline −b has mean (A+b)·width/2/T − b = 0.
    let baseline = -amplitude * width / (2.0 * period - width);
    let r = |x: f64| round_sig(x, 9);
    Ok(vec![
        (0.0, r(baseline)),
        (r(start), r(baseline)),
        (r(peak), amplitude),
        (r(end), r(baseline)),
        (r(period), r(baseline)),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean(points: &[(f64, f64)]) -> f64 {
        let area: f64 = points
            .windows(2)
            .map(|w| (w[1].0 - w[0].0) * (w[1].1 + w[0].1) / 2.0)
            .sum();
        area / points.last().map_or(1.0, |p| p.0)
    }

    #[test]
    fn waveform_has_zero_mean_and_the_requested_peak() {
        let w = waveform(3.0, 0.1, 0.8).unwrap_or_default();
        assert!(mean(&w).abs() < 1e-8, "{}", mean(&w));
        let peak = w.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(peak, 3.0);
        assert_eq!(w.first().map(|p| p.1), w.last().map(|p| p.1));
    }

    #[test]
    fn delays_grow_down_the_aorta_at_physiological_speed() {
        let d: Vec<f64> = ["thoracic", "abd_upper", "abd_lower", "iliac_r", "femoral_r"]
            .iter()
            .map(|k| delay(k).unwrap_or(f64::NAN))
            .collect();
        assert!(d.windows(2).all(|w| w[1] > w[0]), "{d:?}");
        // Femoral inlet is 5.5 + 18.5 + 4.3 + 9.6 + 19.2 = 57.1 cm from the root.
        let speed = 0.571 / d[4];
        assert!((3.0..8.0).contains(&speed), "{speed} m/s");
    }

    #[test]
    fn too_fast_a_heart_is_an_error() {
        assert!(waveform(3.0, 0.2, 0.25).is_err());
    }
}
