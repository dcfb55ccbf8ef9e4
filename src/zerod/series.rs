//! Boundary values given as a time series (`"Q": [...], "t": [...]`) or a constant, with
//! svZeroDSolver's semantics: linear interpolation, repeated with the period
//! `t_last − t_first`, and for the steady initial state the arithmetic mean of the listed
//! values (not the time average: svZeroD averages the samples).

use super::json::{Node, Result};

/// A parameter that is constant (`values.len() == 1`) or a periodic series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub times: Vec<f64>,
    pub values: Vec<f64>,
}

impl Series {
    /// Read `key` (a number or a list) with the block's `t` list when `key` is a list of more
    /// than one value.
    pub fn read(values: &Node<'_>, key: &str) -> Result<Series> {
        let node = values.get(key)?;
        let v = node.numbers()?;
        if v.is_empty() {
            return Err(node.error("expected at least one value"));
        }
        if v.len() == 1 {
            return Ok(Series {
                times: vec![0.0],
                values: v,
            });
        }
        let t_node = values.get("t")?;
        let t = t_node.numbers()?;
        if t.len() != v.len() {
            return Err(t_node.error(format!("{} times for {} values of {key}", t.len(), v.len())));
        }
        if t[0] != 0.0 {
            return Err(t_node.error(format!(
                "the time series must start at t = 0 (starts at {})",
                t[0]
            )));
        }
        if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
            return Err(t_node.error(format!(
                "times must increase: t[{i}] = {} follows {}",
                t[i],
                t[i - 1]
            )));
        }
        Ok(Series {
            times: t,
            values: v,
        })
    }

    pub fn constant(value: f64) -> Series {
        Series {
            times: vec![0.0],
            values: vec![value],
        }
    }

    /// One value, or every listed value the same.
    pub fn is_constant(&self) -> bool {
        self.values.iter().all(|&v| v == self.values[0])
    }

    /// The repeat period of a listed series (of more than one value, even if all are the
    /// same: svZeroD takes the cardiac period from it).
    pub fn period(&self) -> Option<f64> {
        match (self.values.len() > 1, self.times.last()) {
            (true, Some(last)) => Some(last - self.times[0]),
            _ => None,
        }
    }

    /// svZeroD's steady value: the mean of the listed values.
    pub fn mean(&self) -> f64 {
        self.values.iter().sum::<f64>() / self.values.len() as f64
    }

    /// The value at time `t` (periodic repetition, linear interpolation; at a whole number of
    /// periods the first value, as svZeroD's `fmod` gives).
    pub fn at(&self, t: f64) -> f64 {
        let Some(period) = self.period() else {
            return self.values[0];
        };
        let r = t.rem_euclid(period);
        let k = self.times.partition_point(|&x| x < r);
        if k < self.times.len() && self.times[k] == r {
            return self.values[k];
        }
        let k = k.clamp(1, self.times.len() - 1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let (v0, v1) = (self.values[k - 1], self.values[k]);
        v0 + (v1 - v0) / (t1 - t0) * (r - t0)
    }

    /// PWL corner points of the series repeated over `[0, stop]`: the listed points of each
    /// period (the last value taken as the first when they differ by at most 1e-6 of the
    /// series' range, a sampled smooth waveform); where they differ more, the jump back at each period
    /// boundary is a ramp of `jump` seconds (at most half the last interval) ending on the
    /// boundary.
    pub fn expanded(&self, stop: f64, jump: f64) -> Vec<(f64, f64)> {
        let Some(period) = self.period() else {
            return vec![(0.0, self.values[0])];
        };
        let n = self.values.len();
        // A smooth periodic waveform sampled at both ends differs there by rounding only.
        let range = self
            .values
            .iter()
            .fold(0.0f64, |m, v| m.max((v - self.values[0]).abs()));
        let continuous = (self.values[n - 1] - self.values[0]).abs() <= 1e-6 * range;
        let periods = ((stop / period).ceil() as usize).max(1);
        let mut points = Vec::with_capacity(periods * (n + 1) + 1);
        for k in 0..periods {
            let start = k as f64 * period;
            for i in 0..n - 1 {
                points.push((start + self.times[i], self.values[i]));
            }
            if !continuous {
                let last = self.times[n - 1] - self.times[n - 2];
                points.push((start + period - jump.min(0.5 * last), self.values[n - 1]));
            }
        }
        points.retain(|p| p.0 < stop);
        points.push((stop, self.at(stop)));
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(times: &[f64], values: &[f64]) -> Series {
        Series {
            times: times.to_vec(),
            values: values.to_vec(),
        }
    }

    #[test]
    fn interpolates_periodically() {
        let s = series(&[0.0, 0.5, 1.0], &[0.0, 2.0, 1.0]);
        assert_eq!(s.at(0.25), 1.0);
        assert_eq!(s.at(1.25), 1.0);
        assert_eq!(s.at(0.75), 1.5);
        // A whole number of periods gives the first value, like svZeroD's fmod.
        assert_eq!(s.at(2.0), 0.0);
        assert_eq!(s.mean(), 1.0);
    }

    #[test]
    fn expansion_matches_the_series_everywhere() {
        let s = series(&[0.0, 0.3, 1.0], &[1.0, 4.0, 1.0]);
        let pts = s.expanded(3.0, 1e-9);
        assert!(pts.windows(2).all(|w| w[1].0 > w[0].0));
        assert_eq!(pts.last(), Some(&(3.0, 1.0)));
        for i in 0..=300 {
            let t = i as f64 * 0.01;
            let k = pts.partition_point(|p| p.0 <= t).clamp(1, pts.len() - 1);
            let ((t0, v0), (t1, v1)) = (pts[k - 1], pts[k]);
            let v = v0 + (v1 - v0) * (t - t0) / (t1 - t0);
            assert!((v - s.at(t)).abs() < 1e-9, "t = {t}");
        }
    }

    #[test]
    fn a_discontinuous_series_jumps_at_the_period() {
        let s = series(&[0.0, 1.0], &[0.0, 1.0]);
        let pts = s.expanded(2.0, 1e-6);
        assert_eq!(
            pts,
            vec![
                (0.0, 0.0),
                (1.0 - 1e-6, 1.0),
                (1.0, 0.0),
                (2.0 - 1e-6, 1.0),
                (2.0, 0.0)
            ]
        );
    }
}
