//! The input impedance of the impedance deck ([`super::impedance`]) and the four figures
//! that characterise it (Westerhof; Nichols & O'Rourke), all in mmHg·s/ml and Hz:
//!
//! - input resistance `Z(0)`: the small-signal system solved at ω = 0 (capacitors open,
//!   inductors shorts), i.e. the resistive network's input resistance, exact rather than
//!   extrapolated from the lowest swept frequency;
//! - characteristic impedance: the mean of |Z| over 2–12 Hz, `∫|Z| df / 10 Hz` by the
//!   trapezoidal rule on the swept points (|Z| interpolated linearly at the band's ends);
//! - the first minimum of |Z|: the first swept point below both neighbours, refined by the
//!   vertex of the parabola through it and its neighbours in (ln f, |Z|);
//! - the first zero crossing of the phase: the first sign change between swept points,
//!   interpolated linearly in ln f.

use super::impedance::VECTOR;
use crate::analysis::{ac, EngineOptions};
use crate::circuit::analyses::{AcSpec, Analysis};
use crate::circuit::elaborate::elaborate;
use crate::error::Error;
use crate::meas::series::{self, Domain};
use crate::output::Waveforms;
use crate::parse::ast::Deck;

/// The band over which |Z| is averaged for the characteristic impedance, Hz.
pub const CHARACTERISTIC_BAND: (f64, f64) = (2.0, 12.0);

/// `Z(jω)` at the swept frequencies, and `Z(0)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The `.ac` plot as solved (every node voltage; `v(aortic_root)` is `Z`).
    pub waves: Waveforms,
    /// Hz.
    pub frequency: Vec<f64>,
    /// `(re, im)` of Z, mmHg·s/ml.
    pub z: Vec<(f64, f64)>,
    /// `Z(0)`, mmHg·s/ml.
    pub input_resistance: f64,
}

impl Spectrum {
    pub fn modulus(&self) -> Vec<f64> {
        self.z.iter().map(|(re, im)| re.hypot(*im)).collect()
    }

    /// Degrees, in (−180°, 180°].
    pub fn phase(&self) -> Vec<f64> {
        self.z
            .iter()
            .map(|(re, im)| im.atan2(*re).to_degrees())
            .collect()
    }
}

/// Elaborate the impedance deck and solve its `.ac` sweep and `Z(0)`.
pub fn solve(deck: &Deck) -> Result<Spectrum, Error> {
    let (circuit, _warnings) = elaborate(deck)?;
    let spec = circuit
        .analyses
        .iter()
        .find_map(|a| match a {
            Analysis::Ac(spec) => Some(spec.clone()),
            _ => None,
        })
        .ok_or_else(|| Error::Usage("the impedance deck has no .ac card".into()))?;
    let engine = EngineOptions::default();
    let mut waves = Waveforms::default();
    ac::ac(&circuit, &spec, &engine, &mut waves)?;
    let at_zero = AcSpec {
        frequencies: vec![0.0],
        location: spec.location.clone(),
    };
    let mut dc = Waveforms::default();
    ac::ac(&circuit, &at_zero, &engine, &mut dc)?;
    let column = |w: &Waveforms| {
        w.find(VECTOR)
            .ok_or_else(|| Error::Usage(format!("the impedance deck saves no {VECTOR}")))
    };
    let (k, k0) = (column(&waves)?, column(&dc)?);
    let input_resistance = dc.data[k0].first().copied().unwrap_or(f64::NAN);
    let z = waves.data[k]
        .iter()
        .copied()
        .zip(waves.imag[k].iter().copied())
        .collect();
    Ok(Spectrum {
        frequency: waves.data[0].clone(),
        z,
        input_resistance,
        waves,
    })
}

/// The four figures; `None` where the sweep does not show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// mmHg·s/ml.
    pub input_resistance: f64,
    /// mmHg·s/ml; `None` when the sweep does not cover [`CHARACTERISTIC_BAND`].
    pub characteristic_impedance: Option<f64>,
    /// Hz.
    pub first_minimum: Option<f64>,
    /// Hz.
    pub phase_zero: Option<f64>,
}

pub fn figures(s: &Spectrum) -> Figures {
    let modulus = s.modulus();
    Figures {
        input_resistance: s.input_resistance,
        characteristic_impedance: band_mean(&s.frequency, &modulus, CHARACTERISTIC_BAND),
        first_minimum: first_minimum(&s.frequency, &modulus),
        phase_zero: first_zero_crossing(&s.frequency, &s.phase()),
    }
}

/// `∫ y dx / (b − a)` over `[a, b]` by the trapezoidal rule; `None` unless `xs` covers it.
pub fn band_mean(xs: &[f64], ys: &[f64], (a, b): (f64, f64)) -> Option<f64> {
    let at = |x| series::at(Domain::Ac, xs, ys, x);
    let (ya, yb) = (at(a)?, at(b)?);
    let mut points = vec![(a, ya)];
    points.extend(
        xs.iter()
            .zip(ys)
            .filter(|(x, _)| a < **x && **x < b)
            .map(|(x, y)| (*x, *y)),
    );
    points.push((b, yb));
    let area: f64 = points
        .windows(2)
        .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
        .sum();
    (b > a).then(|| area / (b - a))
}

/// The first local minimum of `ys` over `xs` (> 0), refined by a parabola in ln x.
pub fn first_minimum(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let i = (1..ys.len().saturating_sub(1)).find(|&i| ys[i] < ys[i - 1] && ys[i] <= ys[i + 1])?;
    let (x0, x1, x2) = (xs[i - 1].ln(), xs[i].ln(), xs[i + 1].ln());
    let (y0, y1, y2) = (ys[i - 1], ys[i], ys[i + 1]);
    let num = (x1 - x0).powi(2) * (y1 - y2) - (x1 - x2).powi(2) * (y1 - y0);
    let den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0);
    let vertex = x1 - 0.5 * num / den;
    Some(if vertex.is_finite() && (x0..=x2).contains(&vertex) {
        vertex.exp()
    } else {
        xs[i]
    })
}

/// Where `ys` first changes sign between points, linear in ln x.
pub fn first_zero_crossing(xs: &[f64], ys: &[f64]) -> Option<f64> {
    if let Some(i) = ys.iter().position(|&y| y == 0.0) {
        return xs.get(i).copied();
    }
    let i = ys.windows(2).position(|w| (w[0] < 0.0) != (w[1] < 0.0))?;
    let (x0, x1) = (xs[i].ln(), xs[i + 1].ln());
    let t = ys[i] / (ys[i] - ys[i + 1]);
    Some((x0 + t * (x1 - x0)).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_mean_of_a_line_is_its_midpoint_value() {
        let xs: Vec<f64> = (0..=40).map(|k| 0.1 * 1.2f64.powi(k)).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 3.0 + 2.0 * x).collect();
        let mean = band_mean(&xs, &ys, (2.0, 12.0)).unwrap_or(f64::NAN);
        assert!((mean - 17.0).abs() < 1e-12, "{mean}");
        assert_eq!(band_mean(&xs[..20], &ys[..20], (2.0, 12.0)), None);
    }

    #[test]
    fn minimum_and_crossing_of_known_curves() {
        // |ln x − ln 4|² + 1 has its minimum at x = 4: the parabola in ln x is exact.
        let xs: Vec<f64> = (0..=60)
            .map(|k| 0.1 * 10f64.powf(k as f64 / 25.0))
            .collect();
        let ys: Vec<f64> = xs
            .iter()
            .map(|x| (x.ln() - 4f64.ln()).powi(2) + 1.0)
            .collect();
        let min = first_minimum(&xs, &ys).unwrap_or(f64::NAN);
        assert!((min / 4.0 - 1.0).abs() < 1e-9, "{min}");
        // ln x − ln 3 crosses zero at 3, linear in ln x.
        let phase: Vec<f64> = xs.iter().map(|x| x.ln() - 3f64.ln()).collect();
        let zero = first_zero_crossing(&xs, &phase).unwrap_or(f64::NAN);
        assert!((zero / 3.0 - 1.0).abs() < 1e-9, "{zero}");
        let rising: Vec<f64> = xs.clone();
        assert_eq!(first_minimum(&xs, &rising), None);
        assert_eq!(first_zero_crossing(&xs, &rising), None);
    }
}
