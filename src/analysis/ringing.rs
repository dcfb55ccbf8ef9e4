//! Trapezoidal ringing after a junction switches, and the order restart that prevents it.
//!
//! The trapezoidal rule's amplification factor for a stiff mode (time constant far below the
//! step) is −1: an error put into a state's derivative is never damped, it alternates in sign
//! from step to step for ever. A diode that switches inside a step puts one there (a TT
//! diode snapping off at the end of its reverse recovery; a sidiode whose conductance jumps
//! by orders of magnitude under an inductor). The state itself stays smooth, so no
//! charge-based truncation estimate sees it; its derivative — the current the circuit sees —
//! does not.
//!
//! The guard compares every trapezoidal derivative about to be accepted with the slope, at the
//! new point, of the cubic through the state's last four values (the new one included): a
//! derivative that departs from it by more than [`RING_LIMIT`] times the state's truncation
//! tolerance is ringing. That step is kept (redoing it across the switch with another rule
//! misplaces the charge: seed 174 of the differential test kept a 0.14 V offset), and the
//! next step is a gear-2 step (BDF2: amplification 0 for stiff modes, its derivative depends
//! on state values only) of [`RESTART_STEP`] times the planned length, which restarts the
//! trapezoidal recursion from derivatives consistent with the states. Junction charges are
//! watched on every step; the other states (capacitor charges, inductor fluxes: slow and often
//! under-resolved on purpose, where the cubic is no better than the rule) only for
//! [`WATCH_STEPS`] steps after a junction's static conductance changed by more than
//! [`SWITCH_RATIO`] within a step.

use super::integrate::{state_tolerance, StateWindow, TruncationTolerances};
use super::system::System;

/// Departure of a trapezoidal derivative from the cubic slope, in state tolerances, above
/// which the step counts as ringing.
pub const RING_LIMIT: f64 = 30.0;
/// A junction whose static conductance changes by more than this factor within a step has
/// switched.
pub const SWITCH_RATIO: f64 = 30.0;
/// Accepted steps, after a switch, during which every state is watched.
pub const WATCH_STEPS: usize = 4;
/// The gear-2 restart step, as a fraction of the step the truncation error planned: gear-2's
/// error constant (2/9) is 2.7 times the trapezoidal one (1/12), and the planned step was
/// sized for the trapezoidal rule.
pub const RESTART_STEP: f64 = 0.5;

/// Junction conductances at the last accepted point and the watch after a switch.
pub struct RingingGuard {
    accepted: Vec<f64>,
    candidate: Vec<f64>,
    /// Index of the first junction-charge state (capacitors and inductors come first).
    first_junction_state: usize,
    watch: usize,
    switched: bool,
}

impl RingingGuard {
    pub fn new(sys: &System, vd: &[f64]) -> Self {
        let accepted: Vec<f64> = (0..vd.len()).map(|k| conductance(sys, k, vd[k])).collect();
        RingingGuard {
            candidate: accepted.clone(),
            accepted,
            first_junction_state: sys.capacitors.len() + sys.inductors.len(),
            watch: 0,
            switched: false,
        }
    }

    /// Records the candidate point's junction conductances (junction voltages `vd`), for
    /// [`Self::rings`] and [`Self::accept`].
    pub fn observe(&mut self, sys: &System, vd: &[f64]) {
        self.switched = false;
        for (k, (old, new)) in self.accepted.iter().zip(&mut self.candidate).enumerate() {
            *new = conductance(sys, k, vd[k]);
            let ratio = *new / *old;
            if !(1.0 / SWITCH_RATIO..=SWITCH_RATIO).contains(&ratio) {
                self.switched = true;
            }
        }
    }

    /// Whether the observed candidate step (its states and derivatives in `window`, step
    /// `h`) rings: junction charges always, every state during the watch after a switch.
    pub fn rings(&self, window: &StateWindow, tol: &TruncationTolerances, h: f64) -> bool {
        let from = if self.switched || self.watch > 0 {
            0
        } else {
            self.first_junction_state
        };
        derivative_mismatch(window, tol, h, from) > RING_LIMIT
    }

    /// The observed candidate step was accepted.
    pub fn accept(&mut self) {
        std::mem::swap(&mut self.accepted, &mut self.candidate);
        self.watch = if self.switched {
            WATCH_STEPS
        } else {
            self.watch.saturating_sub(1)
        };
    }
}

/// Static (DC) conductance of junction `k` at `vd`.
fn conductance(sys: &System, k: usize, vd: f64) -> f64 {
    sys.junction_current(k, vd, 0.0, &[]).1
}

/// Largest ratio, over the states from index `from` on, of the new derivative's departure
/// from the slope at `t[0]` of the cubic through the window's four values, to the state's
/// truncation tolerance (as in [`super::integrate::truncation_limit`]). 0 when the window's
/// times are not distinct.
pub fn derivative_mismatch(
    window: &StateWindow,
    tol: &TruncationTolerances,
    h: f64,
    from: usize,
) -> f64 {
    let t = window.t;
    let (h01, h02, h03) = (t[0] - t[1], t[0] - t[2], t[0] - t[3]);
    let (h12, h13, h23) = (t[1] - t[2], t[1] - t[3], t[2] - t[3]);
    if [h01, h12, h23].iter().any(|&v| v <= 0.0) {
        return 0.0;
    }
    let [s0, s1, s2, s3] = window.s;
    let charge_scale = tol.reltol / h;
    let mut worst = 0.0f64;
    for k in from..s0.len() {
        // Newton form of the cubic; its derivative at t[0].
        let d01 = (s0[k] - s1[k]) / h01;
        let d12 = (s1[k] - s2[k]) / h12;
        let d23 = (s2[k] - s3[k]) / h23;
        let d012 = (d01 - d12) / h02;
        let d123 = (d12 - d23) / h13;
        let d0123 = (d012 - d123) / h03;
        let slope = d01 + d012 * h01 + d0123 * h01 * h02;
        let (d_new, d_old) = (window.d_new[k], window.d_old[k]);
        let allowed = state_tolerance(tol, charge_scale, s0[k], s1[k], d_new, d_old);
        worst = worst.max((d_new - slope).abs() / allowed);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: TruncationTolerances = TruncationTolerances {
        reltol: 1e-3,
        abstol: 1e-12,
        chgtol: 1e-14,
        trtol: 7.0,
    };

    fn mismatch(t: [f64; 4], s: [f64; 4], d_new: f64, d_old: f64) -> f64 {
        let s = s.map(|x| vec![x]);
        let (dn, dp) = ([d_new], [d_old]);
        let window = StateWindow {
            s: [&s[0], &s[1], &s[2], &s[3]],
            t,
            d_new: &dn,
            d_old: &dp,
            left_span_cap: f64::INFINITY,
        };
        derivative_mismatch(&window, &TOL, t[0] - t[1], 0)
    }

    #[test]
    fn a_cubic_state_with_its_true_derivative_does_not_ring() {
        // s = t³ on unequal steps: the cubic through four values is s itself.
        let t = [1.0, 0.7, 0.5, 0.1];
        let m = mismatch(t, t.map(|x| x * x * x), 3.0, 3.0 * 0.49);
        assert!(m < 1e-6, "{m}");
    }

    #[test]
    fn an_alternating_derivative_on_a_smooth_state_rings() {
        // s = t, true derivative 1; the trapezoidal recursion left +0.5 in the derivative.
        let t = [0.4, 0.3, 0.2, 0.1];
        let m = mismatch(t, t, 1.5, 0.5);
        assert!(m > RING_LIMIT, "{m}");
    }
}
