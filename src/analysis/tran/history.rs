//! What the time loop keeps of the accepted points: every state's last four values and
//! newest derivative (for the integration formulas and the truncation estimate), and the
//! Newton iterate to return to after a rejected step.

use crate::analysis::integrate::StateWindow;
use crate::analysis::newton::NewtonState;
use crate::analysis::system::System;

/// The Newton iterate at the last accepted point, restored after a rejected step: the
/// junction voltages always, the solution only where a solve starts from it. A linear solve
/// reads no previous iterate, so a linear circuit keeps no copy and skips copying its
/// whole solution every step.
pub(super) struct AcceptedIterate {
    x: Option<Vec<f64>>,
    vd: Vec<f64>,
}

impl AcceptedIterate {
    pub(super) fn new(sys: &System, state: &NewtonState) -> Self {
        AcceptedIterate {
            x: (!sys.is_linear()).then(|| state.x.clone()),
            vd: state.junctions.vd.clone(),
        }
    }

    pub(super) fn save(&mut self, state: &NewtonState) {
        if let Some(x) = &mut self.x {
            x.copy_from_slice(&state.x);
        }
        self.vd.copy_from_slice(&state.junctions.vd);
    }

    pub(super) fn restore(&self, state: &mut NewtonState) {
        if let Some(x) = &self.x {
            state.x.copy_from_slice(x);
        }
        state.junctions.vd.copy_from_slice(&self.vd);
    }
}

/// Accepted history of every state: values at the last 4 accepted points (newest first) and
/// the derivative at the newest.
pub(super) struct StateHistory {
    pub(super) s: [Vec<f64>; 4],
    pub(super) derivative: Vec<f64>,
    pub(super) times: [f64; 4],
    /// How many of the 4 slots hold real accepted points.
    pub(super) depth: usize,
}

impl StateHistory {
    pub(super) fn new(initial: &[f64], t0: f64) -> Self {
        StateHistory {
            s: std::array::from_fn(|_| initial.to_vec()),
            derivative: vec![0.0; initial.len()],
            times: [t0, t0, t0, t0],
            depth: 1,
        }
    }

    /// The window of a candidate point (`s_new`, `d_new` at `t_new`) and the last three
    /// accepted ones.
    pub(super) fn window_at<'a>(
        &'a self,
        s_new: &'a [f64],
        d_new: &'a [f64],
        t_new: f64,
        left_span_cap: f64,
    ) -> StateWindow<'a> {
        StateWindow {
            s: [s_new, &self.s[0], &self.s[1], &self.s[2]],
            t: [t_new, self.times[0], self.times[1], self.times[2]],
            d_new,
            d_old: &self.derivative,
            left_span_cap,
        }
    }

    /// The window of the accepted points alone (for raising the order).
    pub(super) fn accepted_window(&self) -> StateWindow<'_> {
        StateWindow {
            s: [&self.s[0], &self.s[1], &self.s[2], &self.s[3]],
            t: self.times,
            d_new: &self.derivative,
            d_old: &self.derivative,
            left_span_cap: f64::INFINITY,
        }
    }

    pub(super) fn accept(&mut self, s_new: &mut Vec<f64>, d_new: &mut Vec<f64>, t: f64) {
        self.s.rotate_right(1);
        std::mem::swap(&mut self.s[0], s_new);
        std::mem::swap(&mut self.derivative, d_new);
        self.times.rotate_right(1);
        self.times[0] = t;
        self.depth = (self.depth + 1).min(4);
    }
}
