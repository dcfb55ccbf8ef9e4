//! The transient's initial point: the operating point, or with UIC the `.ic`/`ic=` values
//! (node voltages from `.ic`, others 0; inductor currents, capacitor voltages and diode
//! voltages from their `ic=`), and the states (charges, fluxes) there.

use super::{sim_error, SimError};
use crate::analysis::newton::{NewtonFailure, NewtonState};
use crate::analysis::op::operating_point;
use crate::analysis::system::System;
use crate::circuit::{SimOptions, TranSpec};

/// Solve (or, with UIC, set) the initial point into `state`; returns the Newton iterations.
pub(super) fn initial_point(
    sys: &mut System,
    state: &mut NewtonState,
    spec: &TranSpec,
    options: &SimOptions,
) -> Result<usize, SimError> {
    if spec.uic {
        apply_uic(sys, state);
        return Ok(0);
    }
    operating_point(sys, state, options).map_err(|f| {
        let what = match &f {
            NewtonFailure::Singular { .. } => "singular matrix in the operating point".into(),
            NewtonFailure::NoConvergence { .. } => {
                "the operating point did not converge (gmin and source stepping failed)".into()
            }
            NewtonFailure::Domain(fault) => {
                format!("the operating point failed: {}", fault.error)
            }
        };
        sim_error(what, 0.0, 0.0, f.culprit().map(str::to_string))
    })
}

/// The states at the initial point (with UIC, capacitor and diode charges at their `ic=`).
pub(super) fn initial_states(sys: &System, state: &NewtonState, uic: bool) -> Vec<f64> {
    let n = sys.state_count();
    let (mut s, mut d) = (vec![0.0; n], vec![0.0; n]);
    // The derivatives written here (a0 = 0, no history) are not used: the history starts
    // with zero derivatives.
    sys.states(
        &state.x,
        &state.junctions,
        0.0,
        &state.history,
        &mut s,
        &mut d,
    );
    if uic {
        seed_uic_states(sys, &mut s);
    }
    s
}

/// UIC: node voltages from `.ic` (others 0), inductor currents from `ic=`.
fn apply_uic(sys: &System, state: &mut NewtonState) {
    state.x.iter_mut().for_each(|v| *v = 0.0);
    for &(node, value) in &sys.circuit.initial_conditions {
        if let Some(x) = state.x.get_mut(node) {
            *x = value;
        }
    }
    for (k, l) in sys.circuit.inductors.iter().enumerate() {
        if let Some(i) = l.ic {
            state.x[sys.inductors.branch(k)] = i;
        }
    }
    for (vd, d) in state.junctions.vd.iter_mut().zip(&sys.junctions.diodes) {
        *vd =
            d.ic.unwrap_or(state.x[d.terminals.a] - state.x[d.terminals.b]);
    }
}

/// UIC: capacitor charges from their `ic=` where given, diode charges at their `ic=`.
fn seed_uic_states(sys: &System, states: &mut [f64]) {
    for (k, (c, state)) in sys
        .circuit
        .capacitors
        .iter()
        .zip(states.iter_mut())
        .enumerate()
    {
        if let Some(v) = c.ic {
            // The system holds the current value (a prepared system may have changed it).
            *state = sys.capacitors.capacitance(k) * v;
        }
    }
    let first_diode = sys.junction_state(0);
    for (d, state) in sys.junctions.diodes.iter().zip(&mut states[first_diode..]) {
        if let Some(v) = d.ic {
            *state = d.junction.evaluate(v, 0.0).charge;
        }
    }
}
