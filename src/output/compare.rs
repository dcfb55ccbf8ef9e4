//! Numerical comparison of two results (e.g. ours against ngspice's) on common time points.
//!
//! Vectors are matched by name, case-insensitively. The other file's values are linearly
//! interpolated onto the reference's time points that lie in the common time range (times
//! never match between two simulators: each picks its own steps) — or, with
//! [`Grid::Other`], the reference is interpolated onto the other's points, skipping points
//! inside a reference interval that jumps by more than 5 % of its swing (unresolved there). Per vector, with
//! `e_k = other(t_k) − ref(t_k)`:
//! - `max |e|` and the time where it occurs;
//! - normalised RMS error `sqrt(mean e_k²) / scale`, where `scale` is the reference's
//!   peak-to-peak (max − min) over the compared points, or `max |ref|` if it is flat (and 1 if
//!   it is identically zero, making the figure absolute);
//! - pass when every `|e_k| <= abstol + reltol · peak_to_peak(ref)`.
//!
//! The tolerance is relative to the waveform's swing, not to each point's value: a pointwise
//! relative test is unfair at zero crossings and lax on a large DC offset (an arterial
//! pressure of 100 mmHg with a 40 mmHg pulse). Defaults: `reltol = 1e-3` (ngspice's own
//! RELTOL; two correct simulators at that setting agree to about 1e-4 of the swing, so this
//! leaves a tenfold margin and still catches a 2 % error) and `abstol = 1e-6` (ngspice's VNTOL,
//! 1 µV: keeps a flat or zero vector from demanding bit-identical output). Set `abstol` lower
//! when comparing µA-scale currents.
//!
//! Vectors present in only one file are always listed. They fail the comparison only when
//! they were asked for as probes; a comparison with no vector in common fails too.

use super::Waveforms;
use std::fmt;

/// What to compare and how strictly; see the module docs for the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOptions {
    /// Names of the vectors to compare; empty means every vector the two have in common.
    pub probes: Vec<String>,
    pub reltol: f64,
    pub abstol: f64,
    /// Whose time points the errors are measured at.
    pub grid: Grid,
}

/// The time points a comparison samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grid {
    /// The reference's points; the other result is interpolated (default).
    #[default]
    Reference,
    /// The other result's points; the reference is interpolated. Right when the reference is
    /// much denser (a tight-tolerance run): the interpolation error of the coarser result's
    /// own grid then stays out of the figures.
    Other,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            probes: Vec::new(),
            reltol: 1e-3,
            abstol: 1e-6,
            grid: Grid::Reference,
        }
    }
}

/// The comparison of one vector.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorComparison {
    /// The name as the reference spells it.
    pub name: String,
    /// Reference points compared (those inside the common time range).
    pub points: usize,
    pub max_abs_error: f64,
    /// Time of the largest error, seconds.
    pub time_of_max: f64,
    /// RMS error divided by the reference's scale (see the module docs).
    pub normalized_rms: f64,
    /// Peak-to-peak of the reference over the compared points.
    pub peak_to_peak: f64,
    /// `abstol + reltol · peak_to_peak`.
    pub tolerance: f64,
    pub passed: bool,
}

/// Everything [`compare`] found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CompareReport {
    pub vectors: Vec<VectorComparison>,
    /// Vectors (or probes) the reference has but the other lacks.
    pub only_in_reference: Vec<String>,
    /// Vectors (or probes) the other has but the reference lacks.
    pub only_in_other: Vec<String>,
    /// Probes found in neither.
    pub missing_probes: Vec<String>,
    /// Probes absent from at least one side (these fail the comparison).
    pub failed_probes: Vec<String>,
    /// The common time range compared, when there is one.
    pub common_range: Option<(f64, f64)>,
    /// Reasons the comparison could not be made at all (no time overlap, …).
    pub problems: Vec<String>,
}

impl CompareReport {
    /// True when at least one vector was compared, every compared vector is within
    /// tolerance, every probe exists on both sides and nothing prevented the comparison.
    pub fn passed(&self) -> bool {
        !self.vectors.is_empty()
            && self.vectors.iter().all(|v| v.passed)
            && self.failed_probes.is_empty()
            && self.problems.is_empty()
    }
}

/// Compare `other` against `reference`; see the module docs.
pub fn compare(reference: &Waveforms, other: &Waveforms, opts: &CompareOptions) -> CompareReport {
    let mut report = CompareReport::default();
    let names = names_to_compare(reference, other, opts, &mut report);
    let (Some(ref_time), Some(other_time)) = (reference.data.first(), other.data.first()) else {
        report.problems.push("a file holds no data".into());
        return report;
    };
    let range = common_range(ref_time, other_time);
    let Some((start, end)) = range else {
        report
            .problems
            .push("the two results have no time range in common".into());
        return report;
    };
    report.common_range = range;
    let slack = 1e-12 * (end - start).abs().max(f64::MIN_POSITIVE);
    let sample_time = match opts.grid {
        Grid::Reference => ref_time,
        Grid::Other => other_time,
    };
    let compared: Vec<usize> = (0..sample_time.len())
        .filter(|&k| {
            sample_time
                .get(k)
                .is_some_and(|&t| t >= start - slack && t <= end + slack)
        })
        .collect();
    for (ref_index, other_index) in names {
        let (Some(ref_values), Some(other_values), Some(var)) = (
            reference.data.get(ref_index),
            other.data.get(other_index),
            reference.vars.get(ref_index),
        ) else {
            continue;
        };
        let mut samples = Vec::with_capacity(compared.len());
        match opts.grid {
            Grid::Reference => {
                let interpolated = Interpolator::new(other_time, other_values);
                for &k in &compared {
                    if let (Some(&t), Some(&r)) = (ref_time.get(k), ref_values.get(k)) {
                        samples.push((t, r, interpolated.at(t) - r));
                    }
                }
            }
            Grid::Other => {
                let interpolated = Interpolator::new(ref_time, ref_values);
                let swing = peak_to_peak(ref_values);
                for &k in &compared {
                    if let (Some(&t), Some(&o)) = (other_time.get(k), other_values.get(k)) {
                        if interpolated.step_across(t) > UNRESOLVED_JUMP * swing {
                            continue;
                        }
                        let r = interpolated.at(t);
                        samples.push((t, r, o - r));
                    }
                }
            }
        }
        report
            .vectors
            .push(judge(&var.name, &samples, opts.reltol, opts.abstol));
    }
    report
}

/// Pairs of (reference index, other index) to compare; records what is missing.
fn names_to_compare(
    reference: &Waveforms,
    other: &Waveforms,
    opts: &CompareOptions,
    report: &mut CompareReport,
) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    if opts.probes.is_empty() {
        for var in reference.vars.iter().skip(1) {
            match (reference.find(&var.name), other.find(&var.name)) {
                (Some(r), Some(o)) => pairs.push((r, o)),
                _ => report.only_in_reference.push(var.name.clone()),
            }
        }
        for var in other.vars.iter().skip(1) {
            if reference.find(&var.name).is_none() {
                report.only_in_other.push(var.name.clone());
            }
        }
    } else {
        for probe in &opts.probes {
            match (reference.find(probe), other.find(probe)) {
                (Some(r), Some(o)) => pairs.push((r, o)),
                (Some(_), None) => report.only_in_reference.push(probe.clone()),
                (None, Some(_)) => report.only_in_other.push(probe.clone()),
                (None, None) => report.missing_probes.push(probe.clone()),
            }
            if reference.find(probe).is_none() || other.find(probe).is_none() {
                report.failed_probes.push(probe.clone());
            }
        }
    }
    pairs
}

/// The overlap of two time scales, assumed non-decreasing.
fn common_range(a: &[f64], b: &[f64]) -> Option<(f64, f64)> {
    let start = a.first()?.max(*b.first()?);
    let end = a.last()?.min(*b.last()?);
    (start <= end).then_some((start, end))
}

/// Linear interpolation on a non-decreasing time scale (queries may come in any order).
/// With [`Grid::Other`], a point falling inside a reference interval across which the
/// reference changes by more than this fraction of its swing is not judged: the reference
/// does not resolve what happens there (a jump at a source corner), so interpolating it
/// would charge its own coarseness to the other result.
const UNRESOLVED_JUMP: f64 = 0.05;

fn peak_to_peak(values: &[f64]) -> f64 {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

struct Interpolator<'a> {
    time: &'a [f64],
    values: &'a [f64],
}

impl<'a> Interpolator<'a> {
    fn new(time: &'a [f64], values: &'a [f64]) -> Self {
        let n = time.len().min(values.len());
        Interpolator {
            time: time.get(..n).unwrap_or_default(),
            values: values.get(..n).unwrap_or_default(),
        }
    }

    /// |change| across the reference interval that contains `t` (0 at a sample point).
    fn step_across(&self, t: f64) -> f64 {
        let upper = self.time.partition_point(|&x| x < t);
        if upper == 0 || self.time.get(upper) == Some(&t) {
            return 0.0;
        }
        match (self.values.get(upper - 1), self.values.get(upper)) {
            (Some(v0), Some(v1)) => (v1 - v0).abs(),
            _ => 0.0,
        }
    }

    fn at(&self, t: f64) -> f64 {
        // First index whose time is >= t.
        let upper = self.time.partition_point(|&x| x < t);
        let (Some(&t1), Some(&v1)) = (self.time.get(upper), self.values.get(upper)) else {
            return self.values.last().copied().unwrap_or(f64::NAN);
        };
        if upper == 0 || t1 == t {
            return v1;
        }
        let (Some(&t0), Some(&v0)) = (self.time.get(upper - 1), self.values.get(upper - 1)) else {
            return v1;
        };
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }
}

/// Statistics and verdict for one vector from `(time, reference, error)` samples.
fn judge(name: &str, samples: &[(f64, f64, f64)], reltol: f64, abstol: f64) -> VectorComparison {
    let mut max_abs_error = 0.0f64;
    let mut time_of_max = samples.first().map_or(f64::NAN, |s| s.0);
    let mut sum_sq = 0.0;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut peak = 0.0f64;
    let mut finite = true;
    for &(t, r, e) in samples {
        finite &= e.is_finite();
        if e.abs() > max_abs_error || e.is_nan() {
            max_abs_error = if e.is_nan() { f64::NAN } else { e.abs() };
            time_of_max = t;
        }
        sum_sq += e * e;
        lo = lo.min(r);
        hi = hi.max(r);
        peak = peak.max(r.abs());
    }
    let peak_to_peak = if samples.is_empty() { 0.0 } else { hi - lo };
    let scale = if peak_to_peak > 0.0 {
        peak_to_peak
    } else if peak > 0.0 {
        peak
    } else {
        1.0
    };
    let rms = if samples.is_empty() {
        0.0
    } else {
        (sum_sq / samples.len() as f64).sqrt()
    };
    let tolerance = abstol + reltol * peak_to_peak;
    VectorComparison {
        name: name.to_string(),
        points: samples.len(),
        max_abs_error,
        time_of_max,
        normalized_rms: rms / scale,
        peak_to_peak,
        tolerance,
        passed: !samples.is_empty() && finite && max_abs_error <= tolerance,
    }
}

impl fmt::Display for CompareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .vectors
            .iter()
            .map(|v| v.name.len())
            .max()
            .unwrap_or(0)
            .max("vector".len());
        writeln!(
            f,
            "{:<width$}  {:>7}  {:>11}  {:>11}  {:>10}  {:>11}  result",
            "vector", "points", "max |err|", "at t (s)", "nRMS", "tolerance"
        )?;
        for v in &self.vectors {
            writeln!(
                f,
                "{:<width$}  {:>7}  {:>11.4e}  {:>11.4e}  {:>10.3e}  {:>11.4e}  {}",
                v.name,
                v.points,
                v.max_abs_error,
                v.time_of_max,
                v.normalized_rms,
                v.tolerance,
                if v.passed { "ok" } else { "FAIL" }
            )?;
        }
        if let Some((a, b)) = self.common_range {
            writeln!(f, "common time range: {a:e} s to {b:e} s")?;
        }
        let lists = [
            ("only in reference", &self.only_in_reference),
            ("only in other", &self.only_in_other),
            ("in neither file", &self.missing_probes),
            ("probes missing (fail)", &self.failed_probes),
            ("problem", &self.problems),
        ];
        for (label, items) in lists {
            if !items.is_empty() {
                writeln!(f, "{label}: {}", items.join(", "))?;
            }
        }
        let failed = self.vectors.iter().filter(|v| !v.passed).count();
        write!(
            f,
            "{}: {} of {} vectors within tolerance",
            if self.passed() { "PASS" } else { "FAIL" },
            self.vectors.len() - failed,
            self.vectors.len()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let t = [0.0, 1.0, 3.0];
        let v = [0.0, 2.0, 6.0];
        let i = Interpolator::new(&t, &v);
        assert_eq!(i.at(0.5), 1.0);
        assert_eq!(i.at(2.0), 4.0);
        assert_eq!(i.at(3.0), 6.0);
        assert_eq!(i.at(-1.0), 0.0);
        assert_eq!(i.at(9.0), 6.0);
    }

    #[test]
    fn flat_reference_uses_its_magnitude_as_scale() {
        let samples = [(0.0, 2.0, 0.02), (1.0, 2.0, -0.02)];
        let v = judge("v(a)", &samples, 1e-3, 1e-6);
        assert!((v.normalized_rms - 0.01).abs() < 1e-12);
        assert!(!v.passed, "flat vector: tolerance is abstol only");
    }
}
