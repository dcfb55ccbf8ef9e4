//! Breakpoints in time: the instants at which an element's value, a function of time, has a
//! corner or a jump, which the time loop lands on exactly (`crate::analysis::breakpoints`).
//!
//! [`TimeBreaks`] is what the time loop asks of such an element: an independent source's
//! waveform ([`Waveform`]), or a behavioural source's expression of `time` ([`TimeEvents`],
//! from the breakpoints the expression compiler finds: single instants and periodic trains).
//! "Strictly after `t`" means more than [`BREAKPOINT_RELTOL`]·max(|t|, |corner|) after it, so a
//! corner the engine has just reached is never returned again.

use super::source::{Waveform, BREAKPOINT_RELTOL};
use crate::expr::TimeBreak;

/// The breakpoints of an element whose value is a function of time.
pub trait TimeBreaks: std::fmt::Debug {
    /// The first breakpoint strictly after `t`, if any.
    fn next_breakpoint(&self, t: f64) -> Option<f64>;
    /// Whether the value is continuous in time (corners only, no steps).
    fn is_continuous(&self) -> bool;
    /// The period, when the breakpoints repeat without end faster than `resolution`: they
    /// cannot be stepped on, only sampled.
    fn repeats_faster_than(&self, resolution: f64) -> Option<f64>;
}

impl TimeBreaks for Waveform {
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        Waveform::next_breakpoint(self, t)
    }
    fn is_continuous(&self) -> bool {
        Waveform::is_continuous(self)
    }
    fn repeats_faster_than(&self, resolution: f64) -> Option<f64> {
        Waveform::repeats_faster_than(self, resolution)
    }
}

/// The breakpoints of an expression of time: instants, ascending, and periodic trains
/// `first + k·period` (k ≥ 0). Treated as possible jumps.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeEvents {
    instants: Vec<f64>,
    trains: Vec<(f64, f64)>,
}

/// Whether `corner` lies strictly after `t`, beyond rounding.
fn is_after(corner: f64, t: f64) -> bool {
    corner - t > BREAKPOINT_RELTOL * corner.abs().max(t.abs())
}

impl TimeEvents {
    /// From an expression's breakpoints; those before time 0 and trains without a positive,
    /// finite period are dropped.
    pub fn new(breaks: &[TimeBreak]) -> Self {
        let mut events = TimeEvents::default();
        for b in breaks {
            match *b {
                TimeBreak::At(t) if t.is_finite() && t >= 0.0 => events.instants.push(t),
                TimeBreak::Every { first, period }
                    if first.is_finite() && period.is_finite() && period > 0.0 =>
                {
                    events.trains.push((first, period))
                }
                _ => {}
            }
        }
        events.instants.sort_by(f64::total_cmp);
        events
    }

    pub fn is_empty(&self) -> bool {
        self.instants.is_empty() && self.trains.is_empty()
    }
}

impl TimeBreaks for TimeEvents {
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let start = self.instants.partition_point(|&x| x <= t);
        let instant = self.instants[start..]
            .iter()
            .copied()
            .find(|&x| is_after(x, t));
        let trains = self.trains.iter().filter_map(|&(first, period)| {
            // The first member strictly after t, allowing for rounding in first + k·period.
            let k = ((t - first) / period).floor().max(-1.0) + 1.0;
            (0..3)
                .map(|d| first + (k + d as f64) * period)
                .find(|&x| is_after(x, t))
        });
        instant.into_iter().chain(trains).min_by(f64::total_cmp)
    }

    fn is_continuous(&self) -> bool {
        false
    }

    fn repeats_faster_than(&self, resolution: f64) -> Option<f64> {
        (self.trains.iter())
            .map(|&(_, period)| period)
            .filter(|&p| p < resolution)
            .min_by(f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_and_trains_come_in_order_and_never_twice() {
        let events = TimeEvents::new(&[
            TimeBreak::At(1e-3),
            TimeBreak::Every {
                first: 0.2,
                period: 0.8,
            },
            TimeBreak::At(-1.0),
        ]);
        let mut t = 0.0;
        let mut seen = Vec::new();
        while let Some(next) = events.next_breakpoint(t) {
            if next > 3.0 {
                break;
            }
            assert!(next > t);
            seen.push(next);
            t = next;
        }
        let expect = [1e-3, 0.2, 1.0, 1.8, 2.6];
        assert_eq!(seen.len(), expect.len(), "{seen:?}");
        for (a, b) in seen.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{seen:?}");
        }
        // Just past a train member (rounding), the next one.
        let next = events.next_breakpoint(1.0 + 1e-15).unwrap();
        assert!((next - 1.8).abs() < 1e-12);
        assert_eq!(events.repeats_faster_than(1.0), Some(0.8));
        assert_eq!(events.repeats_faster_than(0.5), None);
    }
}
