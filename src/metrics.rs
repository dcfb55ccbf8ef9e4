//! Hemodynamic metrics of periodic waveforms, cycle by cycle.
//!
//! Cycles are aligned to multiples of the period from t = 0 (the heart's PWL waveforms start
//! there), so cycle k spans `[k·T, (k+1)·T]`. For the last *full* cycle in the data and the one
//! before it: systolic = max, diastolic = min, pulse = max − min, and
//! mean = `(1/T) ∫ v dt` by the trapezoidal rule over the samples, with the values at the
//! cycle's ends interpolated linearly (time-weighted, so uneven time steps do not bias it).
//! The change between the two cycles shows whether the run has reached a periodic steady
//! state. In the arterial netlists 1 V = 1 mmHg and 1 A = 1 ml/s; flows are also reported in
//! L/min (`× 60 / 1000`).

use crate::output::{VarKind, Waveforms};
use serde::Serialize;

/// Period used when none is given: 0.8 s, one heartbeat at 75 beats/min.
pub const DEFAULT_PERIOD_S: f64 = 0.8;

/// Statistics of one cycle `[start, end]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleStats {
    pub start: f64,
    pub end: f64,
    /// Systolic (maximum) value and when it occurs.
    pub max: f64,
    pub time_of_max: f64,
    /// Diastolic (minimum) value and when it occurs.
    pub min: f64,
    pub time_of_min: f64,
    /// Time-weighted mean over the cycle.
    pub mean: f64,
    /// `max − min`.
    pub pulse: f64,
}

/// Last cycle minus the previous one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleChange {
    pub max: f64,
    pub min: f64,
    pub mean: f64,
    pub pulse: f64,
}

/// Metrics of the last full cycle, and of the one before when the data holds it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleMetrics {
    pub period: f64,
    pub last: CycleStats,
    pub previous: Option<CycleStats>,
    pub change: Option<CycleChange>,
}

/// Metrics of one named vector (what `hemospice metrics` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VectorMetrics {
    pub name: String,
    /// `"voltage"` or `"current"`.
    pub kind: &'static str,
    pub cycles: CycleMetrics,
    /// For currents: the last cycle's mean flow in L/min (mean in ml/s × 60 / 1000).
    pub mean_l_per_min: Option<f64>,
}

/// ml/s to L/min.
pub fn ml_per_s_to_l_per_min(flow_ml_s: f64) -> f64 {
    flow_ml_s * 60.0 / 1000.0
}

/// Metrics for the last full cycle of period `period` (and the previous one). `None` when the
/// period is not positive and finite, the inputs are shorter than two points or differ in
/// length, or the data does not cover one full cycle.
pub fn cycle_metrics(time: &[f64], values: &[f64], period: f64) -> Option<CycleMetrics> {
    if !(period.is_finite() && period > 0.0) || time.len() != values.len() || time.len() < 2 {
        return None;
    }
    let (&first, &last) = (time.first()?, time.last()?);
    let slack = 1e-9;
    let k_end = (last / period + slack).floor();
    let cycle_start = |k: f64| k * period;
    if cycle_start(k_end - 1.0) < first - slack * period {
        return None;
    }
    let last_cycle = cycle_stats(time, values, cycle_start(k_end - 1.0), cycle_start(k_end))?;
    let previous = if cycle_start(k_end - 2.0) >= first - slack * period {
        cycle_stats(
            time,
            values,
            cycle_start(k_end - 2.0),
            cycle_start(k_end - 1.0),
        )
    } else {
        None
    };
    let change = previous.map(|p| CycleChange {
        max: last_cycle.max - p.max,
        min: last_cycle.min - p.min,
        mean: last_cycle.mean - p.mean,
        pulse: last_cycle.pulse - p.pulse,
    });
    Some(CycleMetrics {
        period,
        last: last_cycle,
        previous,
        change,
    })
}

/// Statistics over `[start, end]` (clamped to the data); see the module docs.
pub fn cycle_stats(time: &[f64], values: &[f64], start: f64, end: f64) -> Option<CycleStats> {
    if end <= start {
        return None;
    }
    let mut points = vec![(start, interpolate(time, values, start)?)];
    points.extend(
        time.iter()
            .zip(values)
            .filter(|(&t, _)| t > start && t < end)
            .map(|(&t, &v)| (t, v)),
    );
    points.push((end, interpolate(time, values, end)?));
    let mut stats = CycleStats {
        start,
        end,
        max: f64::NEG_INFINITY,
        time_of_max: start,
        min: f64::INFINITY,
        time_of_min: start,
        mean: 0.0,
        pulse: 0.0,
    };
    for &(t, v) in &points {
        if v > stats.max {
            (stats.max, stats.time_of_max) = (v, t);
        }
        if v < stats.min {
            (stats.min, stats.time_of_min) = (v, t);
        }
    }
    let integral: f64 = points
        .windows(2)
        .map(|w| match w {
            [(t0, v0), (t1, v1)] => 0.5 * (v0 + v1) * (t1 - t0),
            _ => 0.0,
        })
        .sum();
    stats.mean = integral / (end - start);
    stats.pulse = stats.max - stats.min;
    Some(stats)
}

/// Linear interpolation at `t` on a non-decreasing time scale; `None` outside the data
/// (beyond a relative slack of 1e-9 of the span).
fn interpolate(time: &[f64], values: &[f64], t: f64) -> Option<f64> {
    let (&first, &last) = (time.first()?, time.last()?);
    let slack = 1e-9 * (last - first).abs();
    if t < first - slack || t > last + slack {
        return None;
    }
    let upper = time.partition_point(|&x| x < t);
    let Some(&t1) = time.get(upper) else {
        return values.last().copied();
    };
    let v1 = *values.get(upper)?;
    if upper == 0 || t1 == t {
        return Some(v1);
    }
    let (t0, v0) = (*time.get(upper - 1)?, *values.get(upper - 1)?);
    Some(v0 + (v1 - v0) * (t - t0) / (t1 - t0))
}

/// Resolution of [`detect_period`]'s uniform resampling.
const DETECT_SAMPLES: usize = 2048;

/// The dominant period of a waveform, from its autocorrelation: the data is resampled onto
/// [`DETECT_SAMPLES`] uniform points, the mean removed, and the period is the lag of the
/// first autocorrelation peak, after it first turns negative, that reaches 90 % of the highest
/// (so a multiple of the period is not taken for it), then refined by [`refine_period`]. Needs at least two periods of data; `None` when nothing periodic is found.
pub fn detect_period(time: &[f64], values: &[f64]) -> Option<f64> {
    let (&first, &last) = (time.first()?, time.last()?);
    if time.len() != values.len() || time.len() < 4 || last <= first {
        return None;
    }
    let n = DETECT_SAMPLES;
    let dt = (last - first) / (n - 1) as f64;
    let samples: Vec<f64> = (0..n)
        .map(|i| interpolate(time, values, first + i as f64 * dt))
        .collect::<Option<_>>()?;
    let mean = samples.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = samples.iter().map(|v| v - mean).collect();
    let autocorr = |lag: usize| -> f64 {
        let pairs = centred.iter().zip(centred.iter().skip(lag));
        pairs.map(|(a, b)| a * b).sum::<f64>() / (n - lag) as f64
    };
    let zero = autocorr(0);
    if zero <= 0.0 {
        return None;
    }
    let r: Vec<f64> = (0..=n / 2).map(autocorr).collect();
    let negative = r.iter().position(|&x| x < 0.0)?;
    let highest = r
        .iter()
        .skip(negative)
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if highest < 0.3 * zero {
        return None;
    }
    // Multiples of the period peak about as high: take the first local maximum near the top.
    let peak = (negative.max(1)..r.len().saturating_sub(1)).find(|&k| {
        let (Some(&before), Some(&here), Some(&after)) = (r.get(k - 1), r.get(k), r.get(k + 1))
        else {
            return false;
        };
        here >= 0.9 * highest && here >= before && here >= after
    })?;
    let coarse = peak as f64 * dt;
    Some(refine_period(time, values, coarse, dt).unwrap_or(coarse))
}

/// The shift `P` within `coarse ± max(4·dt, 3 %)` (the autocorrelation peak can sit a few
/// samples off) that minimises the mean squared difference between
/// the waveform and itself shifted by `P` (zero at the exact period of a periodic signal),
/// by golden-section search on the original samples' interpolant.
fn refine_period(time: &[f64], values: &[f64], coarse: f64, dt: f64) -> Option<f64> {
    let (&first, &last) = (time.first()?, time.last()?);
    let mismatch = |shift: f64| -> Option<f64> {
        let n = DETECT_SAMPLES;
        let span = last - first - shift;
        if span <= 0.0 {
            return None;
        }
        let mut sum = 0.0;
        for i in 0..n {
            let t = first + span * i as f64 / (n - 1) as f64;
            let d = interpolate(time, values, t + shift)? - interpolate(time, values, t)?;
            sum += d * d;
        }
        Some(sum / n as f64)
    };
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let reach = (4.0 * dt).max(0.03 * coarse);
    let (mut a, mut b) = ((coarse - reach).max(dt), coarse + reach);
    for _ in 0..40 {
        let c = b - golden * (b - a);
        let d = a + golden * (b - a);
        if mismatch(c)? < mismatch(d)? {
            b = d;
        } else {
            a = c;
        }
    }
    Some(0.5 * (a + b))
}

/// Metrics of each requested vector (by name, case-insensitive), or of every voltage and
/// current when `probes` is empty. Vectors that do not span a full cycle are left out; an
/// unknown probe is an error naming it.
pub fn waveform_metrics(
    waves: &Waveforms,
    probes: &[String],
    period: f64,
) -> Result<Vec<VectorMetrics>, String> {
    let indices: Vec<usize> = if probes.is_empty() {
        (1..waves.vars.len()).collect()
    } else {
        probes
            .iter()
            .map(|p| {
                waves
                    .find(p)
                    .ok_or(format!("no vector named `{p}` in the results"))
            })
            .collect::<Result<_, _>>()?
    };
    let time = waves.data.first().map(Vec::as_slice).unwrap_or_default();
    let mut out = Vec::new();
    for index in indices {
        let (Some(var), Some(values)) = (waves.vars.get(index), waves.data.get(index)) else {
            continue;
        };
        if var.kind == VarKind::Time {
            continue;
        }
        let Some(cycles) = cycle_metrics(time, values, period) else {
            continue;
        };
        let current = var.kind == VarKind::Current;
        out.push(VectorMetrics {
            name: var.name.clone(),
            kind: if current { "current" } else { "voltage" },
            cycles,
            mean_l_per_min: current.then(|| ml_per_s_to_l_per_min(cycles.last.mean)),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_refuses_times_outside_the_data() {
        let t = [0.0, 1.0];
        let v = [0.0, 10.0];
        assert_eq!(interpolate(&t, &v, 0.25), Some(2.5));
        assert_eq!(interpolate(&t, &v, 1.5), None);
        assert_eq!(interpolate(&t, &v, -0.5), None);
    }

    #[test]
    fn refinement_finds_the_exact_period_of_a_sine() {
        let t: Vec<f64> = (0..=4000).map(|k| k as f64 * 1e-3).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * t / 0.8).sin())
            .collect();
        let refined = refine_period(&t, &v, 0.8012, 4.0 / 2047.0);
        assert!(
            refined.is_some_and(|p| (p - 0.8).abs() < 1e-5),
            "{refined:?}"
        );
    }

    #[test]
    fn too_short_data_has_no_cycle() {
        let t = [0.0, 0.5];
        assert!(cycle_metrics(&t, &[1.0, 2.0], 0.8).is_none());
        assert!(cycle_metrics(&t, &[1.0, 2.0], -1.0).is_none());
        assert!(cycle_metrics(&t, &[1.0], 0.2).is_none());
    }
}
