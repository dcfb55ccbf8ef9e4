//! DC operating point: capacitors open, inductors shorted, sources at their t = 0 values.
//!
//! Every Newton run here tests its junctions as ngspice's DC iterations do, at the load point
//! ([`newton::solve_dc`]), so it stops where ngspice's stops.
//!
//! Plain Newton from zero (junctions starting at vcrit) first; if that fails, gmin stepping
//! (a shunt conductance from every node to ground, 10⁻² S shrinking tenfold to zero, each
//! solve starting from the last), then source stepping (all sources ramped from 0 to full,
//! the ramp step halved on failure). `.ic` nodes are held at their values throughout
//! (a 10¹⁰ S conductance to the target) unless UIC skips the operating point altogether.
//!
//! Whichever way it converged, the answer is then confirmed as ngspice confirms it (its
//! `MODEINITFIX` convergence switches to `MODEINITFLOAT`, which must converge again): Newton
//! iterates on until a load passes the test, and the operating point is that load's iterate
//! ([`newton::settle`]), so the junction voltages the small-signal models use are the
//! operating point's own.

use super::integrate::Coefficients;
use super::newton::{self, NewtonFailure, NewtonState};
use super::system::{LoadContext, System};
use crate::circuit::SimOptions;

fn context(gshunt: f64, source_scale: f64, init_junctions: bool) -> LoadContext {
    LoadContext {
        time: 0.0,
        coefficients: Coefficients::DC,
        source_scale,
        gshunt,
        init_junctions,
    }
}

/// Solve the operating point into `state.x`; returns the Newton iterations spent.
pub fn operating_point(
    sys: &mut System,
    state: &mut NewtonState,
    options: &SimOptions,
) -> Result<usize, NewtonFailure> {
    sys.ic_hold_active = !sys.ic_hold.is_empty();
    let result = solve_with_fallbacks(sys, state, options).and_then(|n| {
        newton::settle(
            sys,
            state,
            &context(0.0, 1.0, false),
            options,
            options.itl1,
            true,
        )
        .map(|m| n + m)
    });
    sys.ic_hold_active = false;
    result
}

fn solve_with_fallbacks(
    sys: &mut System,
    state: &mut NewtonState,
    options: &SimOptions,
) -> Result<usize, NewtonFailure> {
    let limit = options.itl1;
    state.x.iter_mut().for_each(|v| *v = 0.0);
    let mut spent = 0;
    match newton::solve_dc(sys, state, &context(0.0, 1.0, true), options, limit) {
        Ok(n) => return Ok(spent + n),
        Err(NewtonFailure::Singular { culprit }) if sys.is_linear() => {
            return Err(NewtonFailure::Singular { culprit })
        }
        Err(_) => spent += limit,
    }
    if let Ok(n) = gmin_stepping(sys, state, options) {
        return Ok(spent + n);
    }
    source_stepping(sys, state, options).map(|n| spent + n)
}

fn gmin_stepping(
    sys: &mut System,
    state: &mut NewtonState,
    options: &SimOptions,
) -> Result<usize, NewtonFailure> {
    state.x.iter_mut().for_each(|v| *v = 0.0);
    let mut spent = 0;
    let mut gshunt = 1e-2;
    let mut first = true;
    while gshunt > options.gmin {
        spent += newton::solve_dc(
            sys,
            state,
            &context(gshunt, 1.0, first),
            options,
            options.itl1,
        )?;
        first = false;
        gshunt /= 10.0;
    }
    Ok(spent + newton::solve_dc(sys, state, &context(0.0, 1.0, false), options, options.itl1)?)
}

fn source_stepping(
    sys: &mut System,
    state: &mut NewtonState,
    options: &SimOptions,
) -> Result<usize, NewtonFailure> {
    state.x.iter_mut().for_each(|v| *v = 0.0);
    let mut spent = newton::solve_dc(sys, state, &context(0.0, 0.0, true), options, options.itl1)?;
    let mut scale: f64 = 0.0;
    let mut step: f64 = 0.1;
    let mut accepted = state.x.clone();
    let mut accepted_vd = state.junctions.vd.clone();
    while scale < 1.0 {
        let next = (scale + step).min(1.0);
        match newton::solve_dc(
            sys,
            state,
            &context(0.0, next, false),
            options,
            options.itl1,
        ) {
            Ok(n) => {
                spent += n;
                scale = next;
                accepted.copy_from_slice(&state.x);
                accepted_vd.copy_from_slice(&state.junctions.vd);
                step = (step * 1.5).min(0.25);
            }
            Err(e) => {
                step /= 4.0;
                if step < 1e-6 {
                    return Err(e);
                }
                state.x.copy_from_slice(&accepted);
                state.junctions.vd.copy_from_slice(&accepted_vd);
            }
        }
    }
    Ok(spent)
}
