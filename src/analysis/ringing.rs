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
//! tolerance is ringing. That step is kept (redone across the switch with a damping rule, the
//! junction's charge lands in the wrong place and leaves a lasting offset), and the
//! next step is a gear-2 step (BDF2: amplification 0 for stiff modes, its derivative depends
//! on state values only) of [`RESTART_STEP`] times the planned length, which restarts the
//! trapezoidal recursion from derivatives consistent with the states. Junction charges are
//! watched on every step; the other states (capacitor charges, inductor fluxes: slow and often
//! under-resolved on purpose, where the cubic is no better than the rule) only for
//! [`WATCH_STEPS`] steps after a junction's static conductance changed by more than
//! [`SWITCH_RATIO`] within a step.
//!
//! A Shockley junction caught *mid-collapse* by a trapezoidal step — its static conductance
//! fell by more than [`SWITCH_RATIO`] but less than [`SNAP_RATIO_MAX`], so the step ends on
//! the steep part of a TT diode's snap-off at the end of its reverse recovery — is a kink in
//! the charge's slope inside the step: trapezoidal misses the endpoint current by
//! Irr·(1 − 2ε) when the kink sits at the fraction 1 − ε of the step, while the charge-based
//! truncation estimate (ε·Irr/72) lets it through. The error vanishes with the kink in the
//! middle of the step (ε = ½), so [`place_snap_step`] re-places the step there, the kink time
//! taken from the charge running out at its rate at the start of the step.
//! A fall beyond [`SNAP_RATIO_MAX`] (the junction ended the step fully off, or it runs out of
//! charge with a conductance proportional to what is left, as a TT diode without CJO fed by a
//! current) is not re-placed: there the snap's timing, not the step across it, dominates,
//! and steps moved towards it land between our snap and the true one.

use super::integrate::{state_tolerance, StateWindow, TruncationTolerances};
use super::system::System;
use super::wide;

/// Departure of a trapezoidal derivative from the cubic slope, in state tolerances, above
/// which the step counts as ringing. Pinned by the golden case `regress_ringing_tt_recovery`
/// and the differential test.
pub const RING_LIMIT: f64 = 30.0;
/// A junction whose static conductance changes by more than this factor within a step has
/// switched. Pinned by the golden cases `regress_ringing_tt_recovery` and
/// `regress_diode_tt_chain`, and the differential test.
pub const SWITCH_RATIO: f64 = 30.0;
/// Accepted steps, after a switch, during which every state is watched. Pinned as
/// [`RING_LIMIT`].
pub const WATCH_STEPS: usize = 4;
/// The gear-2 restart step, as a fraction of the step the truncation error planned: gear-2's
/// error constant (2/9) is 2.7 times the trapezoidal one (1/12), and the planned step was
/// sized for the trapezoidal rule.
pub const RESTART_STEP: f64 = 0.5;
/// A Shockley junction whose static conductance fell by more than [`SWITCH_RATIO`] and less
/// than this factor within a trapezoidal step is caught mid-collapse (see the module docs);
/// a larger fall means the junction ended the step off, or runs out of charge with a
/// conductance proportional to what is left, and is not re-placed. Pinned by the golden case
/// `regress_snap_tt_recovery` (a 260× fall, re-placed) and the differential test's seeds 174
/// (falls of 1.5e3× and 6e9×, not re-placed) and 184.
pub const SNAP_RATIO_MAX: f64 = 1e3;
/// After a re-placed snap step, none is re-placed again until this many accepted steps saw
/// no snap. Pinned by `regress_snap_tt_recovery` and differential seed 184.
pub const SNAP_COOLDOWN: usize = 4;
/// The shortest step before a snap, as a fraction of the rejected step.
const SNAP_MIN_FRACTION: f64 = 0.1;

/// How to retry a trapezoidal step across a snap (from [`place_snap_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SnapStep {
    /// Retry with this step: the kink is in its middle.
    Centred(f64),
    /// Retry with this shorter step, then take the step of twice the time left to `kink`
    /// (absolute time), no longer than `max` (the rejected step), so the kink is in its middle.
    Before { step: f64, kink: f64, max: f64 },
    /// The kink time is not known: halve the step.
    Halve,
}

/// Where to retry the trapezoidal step `h` from `t`, across which a junction's charge fell
/// from `q0` (slope `d0` at `t`) to `q1`: the kink is where the charge, falling at `d0`,
/// reaches `q1`, at `t + τ` with `τ = (q1 − q0)/d0`. A step of `2τ` (when not longer than `h`)
/// puts it in the middle; otherwise a step of `τ − h/2` first, then one of `h`.
pub fn place_snap_step(t: f64, h: f64, q0: f64, q1: f64, d0: f64) -> SnapStep {
    let tau = (q1 - q0) / d0;
    if !(tau.is_finite() && tau > 0.0 && tau < h) {
        SnapStep::Halve
    } else if 2.0 * tau <= h {
        SnapStep::Centred(2.0 * tau)
    } else {
        SnapStep::Before {
            step: (tau - 0.5 * h).max(SNAP_MIN_FRACTION * h),
            kink: t + tau,
            max: h,
        }
    }
}

/// Junction conductances at the last accepted point and the watch after a switch.
pub struct RingingGuard {
    accepted: Vec<f64>,
    candidate: Vec<f64>,
    /// Index of the first junction-charge state (capacitors and inductors come first).
    first_junction_state: usize,
    watch: usize,
    switched: bool,
    /// Number of Shockley junctions (they come first; sidiodes follow).
    shockley: usize,
    /// The Shockley junction whose static conductance fell the most within the observed
    /// step (by more than [`SWITCH_RATIO`]), and the ratio new/old.
    fell: Option<(usize, f64)>,
}

impl RingingGuard {
    pub fn new(sys: &System, vd: &[f64]) -> Self {
        let accepted: Vec<f64> = (0..vd.len()).map(|k| conductance(sys, k, vd[k])).collect();
        RingingGuard {
            candidate: accepted.clone(),
            accepted,
            first_junction_state: sys.junction_state(0),
            watch: 0,
            switched: false,
            shockley: sys.junctions.diodes.len(),
            fell: None,
        }
    }

    /// Records the candidate point's static junction conductances (as the solve's last
    /// load left them, [`JunctionState::static_conductance`](super::system::JunctionState)),
    /// for [`Self::rings`] and [`Self::accept`].
    pub fn observe(&mut self, static_conductance: &[f64]) {
        self.switched = false;
        self.fell = None;
        let each = self
            .accepted
            .iter()
            .zip(&mut self.candidate)
            .zip(static_conductance);
        for (k, ((old, new), &g)) in each.enumerate() {
            *new = g;
            let ratio = *new / *old;
            if !(1.0 / SWITCH_RATIO..=SWITCH_RATIO).contains(&ratio) {
                self.switched = true;
            }
            if k < self.shockley
                && ratio < 1.0 / SWITCH_RATIO
                && self.fell.is_none_or(|(_, r)| ratio < r)
            {
                self.fell = Some((k, ratio));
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

    /// Whether a Shockley junction's static conductance fell by more than [`SWITCH_RATIO`]
    /// within the observed step.
    pub fn fell(&self) -> bool {
        self.fell.is_some()
    }

    /// The Shockley junction caught mid-collapse by the observed step, if the junction whose
    /// conductance fell the most fell by less than [`SNAP_RATIO_MAX`] (see the module docs).
    pub fn mid_collapse(&self) -> Option<usize> {
        self.fell
            .filter(|&(_, ratio)| ratio > 1.0 / SNAP_RATIO_MAX)
            .map(|(k, _)| k)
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
    sys.junction_current(k, vd, 0.0, &[]).static_conductance
}

/// Largest ratio, over the states from index `from` on, of the new derivative's departure
/// from the slope at `t[0]` of the cubic through the window's four values, to the state's
/// truncation tolerance (as in [`super::integrate::truncation_limit`]). 0 when the window's
/// times are not distinct.
///
/// The spans are inverted once for all states, and the pass runs over zipped slices with a
/// plain-comparison maximum, so that it vectorises (wide where the processor allows).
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
    let [i01, i12, i23, i02, i13, i03] = [h01, h12, h23, h02, h13, h03].map(|v| 1.0 / v);
    let [s0, s1, s2, s3] = window.s.map(|s| s.get(from..).unwrap_or_default());
    let (d_new, d_old) = (
        window.d_new.get(from..).unwrap_or_default(),
        window.d_old.get(from..).unwrap_or_default(),
    );
    let charge_scale = tol.reltol / h;
    let states = s0
        .iter()
        .zip(s1)
        .zip(s2)
        .zip(s3)
        .zip(d_new.iter().zip(d_old));
    wide::run(
        #[inline(always)]
        || {
            let mut worst = 0.0f64;
            for ((((&a, &b), &c), &d), (&dn, &dp)) in states {
                // Newton form of the cubic; its derivative at t[0].
                let d01 = (a - b) * i01;
                let d12 = (b - c) * i12;
                let d23 = (c - d) * i23;
                let d012 = (d01 - d12) * i02;
                let d123 = (d12 - d23) * i13;
                let d0123 = (d012 - d123) * i03;
                let slope = d01 + d012 * h01 + d0123 * h01 * h02;
                let allowed = state_tolerance(tol, charge_scale, a, b, dn, dp);
                let ratio = (dn - slope).abs() / allowed;
                worst = if ratio > worst { ratio } else { worst };
            }
            worst
        },
    )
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
    fn a_snap_is_put_in_the_middle_of_the_retried_step() {
        // Charge 9 falling at 1 per unit time to 1 after the snap: the kink is at τ = 8.
        assert_eq!(
            place_snap_step(0.0, 20.0, 9.0, 1.0, -1.0),
            SnapStep::Centred(16.0)
        );
        // A step of 10 cannot hold [0, 16]: a step of 3 first, then one of 10 ending at 13.
        assert_eq!(
            place_snap_step(0.0, 10.0, 9.0, 1.0, -1.0),
            SnapStep::Before {
                step: 3.0,
                kink: 8.0,
                max: 10.0
            }
        );
        // A charge that was not falling, or a kink beyond the step: halve.
        assert_eq!(place_snap_step(0.0, 10.0, 9.0, 1.0, 1.0), SnapStep::Halve);
        assert_eq!(place_snap_step(0.0, 5.0, 9.0, 1.0, -1.0), SnapStep::Halve);
        assert_eq!(place_snap_step(0.0, 5.0, 9.0, 9.0, 0.0), SnapStep::Halve);
    }

    #[test]
    fn an_alternating_derivative_on_a_smooth_state_rings() {
        // s = t, true derivative 1; the trapezoidal recursion left +0.5 in the derivative.
        let t = [0.4, 0.3, 0.2, 0.1];
        let m = mismatch(t, t, 1.5, 0.5);
        assert!(m > RING_LIMIT, "{m}");
    }
}
