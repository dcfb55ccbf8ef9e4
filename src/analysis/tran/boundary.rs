//! What the periodic steady state ([`crate::analysis::periodic`]) needs of a run in
//! progress: land on a given time and run on past TSTOP, read the integration states (capacitor
//! charges, inductor fluxes, junction charges, in [`System::states`] order) at the last
//! accepted point, and move them by a correction with an integration restart.
//!
//! A correction `δ` is added to every accepted point the history holds, so the divided
//! differences the truncation estimate takes over them are those of the uncorrected run: the
//! step control goes on as it would have. The derivative at the corrected point belongs to
//! the uncorrected states, so the integration restarts there (order 1, whose formula reads
//! the state only), with the first step of a restart at a breakpoint. A point that is
//! already a restarting breakpoint (the heartbeat's period boundary) keeps its restart as
//! planned.
//!
//! [`System::states`]: crate::analysis::system::System::states

use super::step_size::quantize;
use super::Transient;

impl Transient<'_, '_> {
    /// Land on time `t` (after the last accepted point) without an integration restart
    /// (unless a source has a restarting corner there), and run on past TSTOP: the caller
    /// decides when the run ends.
    pub fn land_on(&mut self, t: f64) {
        self.tstop = f64::INFINITY;
        self.breakpoints.land_on(t);
        self.step.next_bp = self.breakpoints.next_after(self.step.t);
    }

    /// The integration states at the last accepted point.
    pub fn states(&self) -> &[f64] {
        &self.history.s[0]
    }

    /// Add `delta` (one entry per state) to the states of the last accepted point, and to
    /// the older points of the history, then restart the integration there.
    pub fn correct_states(&mut self, delta: &[f64]) {
        let depth = self.history.depth;
        for s in self.history.s.iter_mut().take(depth) {
            for (v, d) in s.iter_mut().zip(delta) {
                *v += d;
            }
        }
        let step = &mut self.step;
        let restarted = step.order == 1 && step.left_span_cap.is_finite();
        if !restarted {
            step.order = 1;
            step.restart = false;
            step.left_span_cap = 0.1 * step.h_prev.min(step.next_bp.time - step.t);
            step.h = quantize(step.h.min(step.left_span_cap), self.tmax);
        }
    }
}
