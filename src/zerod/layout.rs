//! Where each svZeroDSolver output variable is in a simulation's vectors, and the sampling of
//! a simulation onto svZeroD's output times.
//!
//! A variable is a linear combination of output vectors (`v(node)`, `i(vsource)`,
//! `i(inductor)`), or a valve's opening ½(1 + tanh(k(P_out − P_in))). svZeroD's
//! `volume_im` of a coronary boundary condition is Cim times the change of the Cim capacitor's
//! voltage since t = 0 (`from_start`), plus its initial value.

use crate::output::Waveforms;

/// How a variable follows from the simulation's vectors.
#[derive(Debug, Clone, PartialEq)]
pub enum Quantity {
    /// `Σ coefficient·vector + offset`, minus its own value at t = 0 when `from_start`.
    Linear {
        terms: Vec<(f64, String)>,
        offset: f64,
        from_start: bool,
    },
    /// ½(1 + tanh(k·(v(p_out) − v(p_in)))).
    ValveStatus { k: f64, p_in: String, p_out: String },
}

impl Quantity {
    pub fn vector(coefficient: f64, name: String) -> Quantity {
        Quantity::Linear {
            terms: vec![(coefficient, name)],
            offset: 0.0,
            from_start: false,
        }
    }

    /// Every vector the quantity reads.
    pub fn vectors(&self) -> Vec<&str> {
        match self {
            Quantity::Linear { terms, .. } => terms.iter().map(|(_, n)| n.as_str()).collect(),
            Quantity::ValveStatus { p_in, p_out, .. } => vec![p_in, p_out],
        }
    }
}

/// One svZeroD output variable (`flow:A:B`, `pressure:A:B`, `pressure_c:OUT`, …).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub quantity: Quantity,
    /// Its value in svZeroD's initial state (reported at t = 0 when the run starts from
    /// `initial_condition`, as svZeroD reports it).
    pub initial: f64,
}

/// A block of svZeroD's vessel-based output: indices into [`Layout::variables`].
#[derive(Debug, Clone, PartialEq)]
pub struct VesselRow {
    pub name: String,
    pub flow_in: usize,
    pub flow_out: usize,
    pub pressure_in: usize,
    pub pressure_out: usize,
}

/// Every variable in svZeroD's order, and the vessel rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layout {
    pub variables: Vec<Variable>,
    pub vessels: Vec<VesselRow>,
    /// The (flow, pressure) variables at each vessel cap, for svZeroD's settling test.
    pub caps: Vec<(usize, usize)>,
}

/// Values of the variables sampled at times: `values[variable][time]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
}

impl Layout {
    /// Every vector named in the layout that `waves` lacks.
    pub fn missing(&self, waves: &Waveforms) -> Vec<String> {
        let mut missing: Vec<String> = self
            .variables
            .iter()
            .flat_map(|v| v.quantity.vectors())
            .filter(|n| waves.find(n).is_none())
            .map(str::to_string)
            .collect();
        missing.sort();
        missing.dedup();
        missing
    }

    /// Sample every variable at simulation times `at` (linear interpolation). Vectors the simulation lacks read as 0 (see
    /// [`Layout::missing`]).
    pub fn sample(&self, waves: &Waveforms, at: &[f64]) -> Samples {
        let time = waves.data.first().map(Vec::as_slice).unwrap_or_default();
        let read = |name: &str, t: f64| -> f64 {
            waves
                .find(name)
                .and_then(|i| waves.data.get(i))
                .map_or(0.0, |col| interpolate(time, col, t))
        };
        let eval = |q: &Quantity, t: f64| -> f64 {
            match q {
                Quantity::Linear { terms, offset, .. } => {
                    offset + terms.iter().map(|(c, n)| c * read(n, t)).sum::<f64>()
                }
                Quantity::ValveStatus { k, p_in, p_out } => {
                    0.5 * (1.0 + (k * (read(p_out, t) - read(p_in, t))).tanh())
                }
            }
        };
        let start = time.first().copied().unwrap_or(0.0);
        let values = self
            .variables
            .iter()
            .map(|v| {
                let base = match &v.quantity {
                    Quantity::Linear {
                        from_start: true,
                        offset,
                        ..
                    } => eval(&v.quantity, start) - offset,
                    _ => 0.0,
                };
                at.iter().map(|&t| eval(&v.quantity, t) - base).collect()
            })
            .collect();
        Samples {
            times: at.to_vec(),
            values,
        }
    }
}

/// `y(t)` from samples `(ts, ys)` by linear interpolation (clamped outside the range).
/// With the deck's steps (at most 1/2000 of a cycle, see [`super::timing::Accuracy`]) its
/// error on a smooth waveform is below 2e-6 of the swing, and it stays exact at the corners
/// of a PWL input, where the simulator puts a time point.
pub fn interpolate(ts: &[f64], ys: &[f64], t: f64) -> f64 {
    let n = ts.len().min(ys.len());
    if n == 0 {
        return 0.0;
    }
    if t <= ts[0] {
        return ys[0];
    }
    if t >= ts[n - 1] {
        return ys[n - 1];
    }
    let k = ts[..n].partition_point(|&x| x < t);
    if ts[k] == t {
        return ys[k];
    }
    let (a, b) = (k - 1, k);
    ys[a] + (ys[b] - ys[a]) * (t - ts[a]) / (ts[b] - ts[a])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_interpolation_is_exact_on_lines_and_clamps() {
        let ts: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = ts.iter().map(|t| 3.0 * t - 2.0).collect();
        for &t in &[0.05, 0.33, 0.77, 0.9] {
            assert!((interpolate(&ts, &ys, t) - (3.0 * t - 2.0)).abs() < 1e-12);
        }
        assert_eq!(interpolate(&ts, &ys, -1.0), ys[0]);
        assert_eq!(interpolate(&ts, &ys, 5.0), ys[9]);
        assert_eq!(interpolate(&ts, &ys, ts[3]), ys[3]);
    }
}
