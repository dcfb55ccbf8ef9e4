//! svZeroDSolver's time grid and the transient settings of the imported deck.
//!
//! svZeroD steps with a fixed `dt = T/(pts − 1)` (T the cardiac period, pts
//! `number_of_time_pts_per_cardiac_cycle`) for `(pts − 1)·cycles` steps and reports the last
//! `pts` points (times relabelled to start at 0), or every `output_interval`-th point of all
//! cycles with `output_all_cycles`. With `use_cycle_to_cycle_error` and an RCR boundary
//! condition it runs `ceil(−τ_max/T · ln ε)` cycles instead (τ_max the largest Rd·C, its
//! equation 21 of Pfaller 2021); without one it adds cycles until the mean flow and pressure at
//! every vessel cap change by less than ε between the last two cycles ([`cap_converged`]).
//!
//! The deck integrates the same equations with SPICE's variable-step trapezoidal rule to a
//! tight tolerance ([`Accuracy`]); its results are sampled at svZeroD's output times.

use super::config::{Config, Kind};

/// The deck's RELTOL (truncation-error and Newton tolerance relative to each unknown) and
/// largest step, as a fraction of the cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    pub reltol: f64,
    pub steps_per_cycle: f64,
}

impl Accuracy {
    /// Tight enough that our answer is converged well below svZeroD's own discretisation
    /// error, which is what remains against its results (`tests/integration/zerod.rs`,
    /// `imported_decks_are_converged`, runs every case 10x tighter):
    /// - smooth models (vessels, junctions, boundary conditions): reltol 1e-6 and steps of at
    ///   most T/2000, within 1e-6 of the converged answer;
    /// - models with valves or chambers, whose flows switch within a fraction of a
    ///   millisecond: reltol 1e-7 and T/10000 (at 1e-6 and T/2000 a valve's flow was 2e-3
    ///   off at its switching instants).
    pub fn for_config(config: &Config) -> Accuracy {
        let switching = config.blocks.iter().any(|b| {
            matches!(
                b.kind,
                Kind::ValveTanh { .. } | Kind::PiecewiseValve { .. } | Kind::Chamber(_)
            )
        });
        if switching {
            Accuracy {
                reltol: 1e-7,
                steps_per_cycle: 1e4,
            }
        } else {
            Accuracy {
                reltol: 1e-6,
                steps_per_cycle: 2e3,
            }
        }
    }

    /// The largest step for cardiac period `period`.
    pub fn tmax(&self, period: f64) -> f64 {
        period / self.steps_per_cycle
    }
}

/// The simulated cycles and the output points, in svZeroD's step numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    pub period: f64,
    /// svZeroD's step, seconds.
    pub dt: f64,
    pub pts_per_cycle: usize,
    /// Cycles simulated.
    pub cycles: usize,
    /// Cycles svZeroD adds until the cap flows and pressures settle (`run` only).
    pub settle: Option<f64>,
    pub output_all_cycles: bool,
    pub output_interval: usize,
    /// The cycles of the configuration before any settling was added.
    pub base_cycles: usize,
    pub accuracy: Accuracy,
}

impl Timing {
    pub fn new(config: &Config) -> Timing {
        let sim = &config.sim;
        let period = config.period;
        let mut cycles = sim.cycles;
        let mut settle = None;
        if let Some(eps) = sim.cycle_to_cycle {
            let tau = config
                .blocks
                .iter()
                .filter_map(|b| match b.kind {
                    Kind::Rcr { c, rd, .. } => Some(rd * c),
                    _ => None,
                })
                .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.max(t))));
            match tau {
                Some(tau) => cycles = ((-tau / period * eps.ln()).ceil() as usize).max(1),
                None => settle = Some(eps),
            }
        }
        Timing {
            period,
            dt: period / (sim.pts_per_cycle as f64 - 1.0),
            pts_per_cycle: sim.pts_per_cycle,
            cycles,
            settle,
            output_all_cycles: sim.output_all_cycles,
            output_interval: sim.output_interval,
            base_cycles: cycles,
            accuracy: Accuracy::for_config(config),
        }
    }

    /// Steps of svZeroD's grid in `cycles` cycles.
    pub fn steps(&self, cycles: usize) -> usize {
        (self.pts_per_cycle - 1) * cycles
    }

    pub fn stop(&self) -> f64 {
        self.cycles as f64 * self.period
    }

    /// The time of step `i` (as svZeroD computes it: `dt·i`).
    pub fn time(&self, i: usize) -> f64 {
        self.dt * i as f64
    }

    /// svZeroD's output steps and the times it labels them with, after `self.cycles` cycles
    /// of which the last `self.cycles − self.base_cycles` were added to settle.
    pub fn output(&self) -> Vec<(usize, f64)> {
        let n = self.steps(self.base_cycles) + 1;
        let start_last = n as i64 - self.pts_per_cycle as i64;
        let all = self.output_all_cycles;
        let mut out = Vec::new();
        if all || start_last <= 0 {
            out.push(0);
        }
        let mut counter = 0;
        for i in 1..n {
            counter += 1;
            if counter == self.output_interval || (!all && i as i64 == start_last) {
                if all || i as i64 >= start_last {
                    out.push(i);
                }
                counter = 0;
            }
        }
        // Cycles added to settle are output only with output_all_cycles (svZeroD's loop).
        if all {
            for i in n..=self.steps(self.cycles) {
                counter += 1;
                if counter == self.output_interval {
                    out.push(i);
                    counter = 0;
                }
            }
        }
        let shift = if all {
            0.0
        } else {
            out.first().map_or(0.0, |&i| self.time(i))
        };
        out.into_iter().map(|i| (i, self.time(i) - shift)).collect()
    }
}

/// svZeroD's settling test: the relative change of the mean (over the `pts` points of each
/// cycle) of every cap series between the last two cycles is at most `eps`.
/// `series[k][j]` is cap series `k` at step `j` of the last two cycles (`2·pts − 1` points).
pub fn cap_converged(series: &[Vec<f64>], pts: usize, eps: f64) -> bool {
    series.iter().all(|s| {
        let prev: f64 = s[..pts].iter().sum::<f64>() / pts as f64;
        let last: f64 = s[pts - 1..2 * pts - 1].iter().sum::<f64>() / pts as f64;
        ((last - prev) / prev).abs() <= eps
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(cycles: usize, pts: usize, all: bool, interval: usize) -> Timing {
        Timing {
            period: 1.0,
            dt: 1.0 / (pts as f64 - 1.0),
            pts_per_cycle: pts,
            cycles,
            settle: None,
            output_all_cycles: all,
            output_interval: interval,
            base_cycles: cycles,
            accuracy: Accuracy {
                reltol: 1e-6,
                steps_per_cycle: 2e3,
            },
        }
    }

    #[test]
    fn last_cycle_is_relabelled_from_zero() {
        let out = timing(2, 5, false, 1).output();
        let steps: Vec<usize> = out.iter().map(|p| p.0).collect();
        assert_eq!(steps, vec![4, 5, 6, 7, 8]);
        assert_eq!(out[0].1, 0.0);
        assert_eq!(out[4].1, 1.0);
    }

    #[test]
    fn all_cycles_with_an_interval() {
        let out = timing(2, 5, true, 2).output();
        let steps: Vec<usize> = out.iter().map(|p| p.0).collect();
        assert_eq!(steps, vec![0, 2, 4, 6, 8]);
    }

    #[test]
    fn settling_cycles_extend_the_all_cycles_output() {
        let mut t = timing(2, 5, true, 1);
        t.cycles = 3;
        assert_eq!(t.output().len(), 13);
        t.output_all_cycles = false;
        // Without output_all_cycles svZeroD keeps the last configured cycle.
        assert_eq!(t.output()[0].0, 4);
        assert_eq!(t.output().len(), 5);
    }

    #[test]
    fn convergence_is_relative() {
        let s = vec![vec![1.0, 1.0, 1.0, 1.005, 1.005]];
        assert!(cap_converged(&s, 3, 0.01));
        assert!(!cap_converged(&s, 3, 0.001));
    }
}
