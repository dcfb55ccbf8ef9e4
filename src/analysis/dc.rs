//! The DC analyses: `.op` (the operating point as one plot) and `.dc` (operating points
//! along one or two sweeps), with every source at its `DC` value as ngspice holds it in
//! these analyses (a swept source at the sweep's value), capacitors open, inductors
//! shorted, and `.ic` not applied (ngspice applies it to the transient's operating point
//! only).
//!
//! A sweep point starts Newton from the previous point's solution with the junction
//! voltages linearly extrapolated from the two points before, as ngspice's `MODEINITPRED`
//! does (`dctrcurv.c`, `DEVpred`); the first point of every inner sweep, and a point where
//! that fails, runs the full operating-point sequence (plain Newton from the critical
//! voltages, gmin stepping, source stepping, [`super::op`]). Each point is the iterate of
//! its converged load, as ngspice writes it ([`newton::settle`]). A `.dc param` or resistor
//! sweep solves the circuit made for each value ([`DcSpec::variants`]).
//!
//! Plots, as ngspice names them: `Operating Point` (no scale: one point of every vector),
//! `DC transfer characteristic` with the scale `v(v-sweep)` (a V source swept),
//! `i(i-sweep)` (an I source), `res-sweep` (a resistor) or `param-sweep` (a `.param`), the
//! first sweep's value.

use super::engine::EngineOptions;
use super::integrate::Coefficients;
use super::newton::{self, NewtonFailure, NewtonState};
use super::op::operating_point;
use super::output::OutputPlan;
use super::stamps::source::dc_values;
use super::system::{LoadContext, System};
use crate::circuit::analyses::{DcSpec, SweepTarget};
use crate::circuit::Circuit;
use crate::error::SimError;
use crate::output::{OutputSink, VarKind, Variable, Waveforms};

pub(crate) fn setup_error(message: impl Into<String>) -> SimError {
    SimError {
        message: message.into(),
        time: None,
        step: None,
        element: None,
    }
}

pub(crate) fn io_error(e: &std::io::Error) -> SimError {
    setup_error(format!("cannot write output: {e}"))
}

/// A failed operating point as a simulation error; `what` names the analysis.
pub(crate) fn op_error(f: &NewtonFailure, what: &str) -> SimError {
    let message = match f {
        NewtonFailure::Singular { .. } => format!("{what}: singular matrix"),
        NewtonFailure::NoConvergence { .. } => {
            format!("{what}: no convergence (gmin and source stepping failed)")
        }
        NewtonFailure::Domain(fault) => format!("{what}: {}", fault.error),
    };
    SimError {
        element: f.culprit().map(str::to_string),
        ..setup_error(message)
    }
}

/// A system of `circuit` for the DC analyses: sources held at their DC values, no `.ic`.
/// No transient step follows, so the transient's branch elimination (a matrix of its own,
/// with its own ordering) is not built; the operating point keeps the branch rows anyway.
pub(crate) fn dc_system<'c>(
    circuit: &'c Circuit,
    engine: &EngineOptions,
) -> Result<System<'c>, SimError> {
    let engine = EngineOptions {
        branch_elimination: false,
        ..*engine
    };
    let mut sys = System::with_engine(circuit, &engine).map_err(setup_error)?;
    sys.sources.fixed = Some(dc_values(circuit));
    sys.ic_hold.clear();
    Ok(sys)
}

/// The operating point of `circuit` (see the module doc): the system and the Newton state
/// it converged in.
pub(crate) fn solve_op<'c>(
    circuit: &'c Circuit,
    engine: &EngineOptions,
    what: &str,
) -> Result<(System<'c>, NewtonState), SimError> {
    let mut sys = dc_system(circuit, engine)?;
    let mut state = NewtonState::new(&sys);
    operating_point(&mut sys, &mut state, &circuit.options).map_err(|f| op_error(&f, what))?;
    Ok((sys, state))
}

/// `.op`: the operating point as a plot of one point (no scale vector).
pub fn op(circuit: &Circuit, engine: &EngineOptions) -> Result<Waveforms, SimError> {
    let (sys, state) = solve_op(circuit, engine, "operating point")?;
    let plan = OutputPlan::new(&sys).with_scale(None);
    let mut waves = Waveforms::default();
    let _ = waves_begin(&mut waves, circuit, "Operating Point", plan.variables());
    waves.data = (plan.unknowns().iter())
        .map(|&u| vec![state.x[u]])
        .collect();
    Ok(waves)
}

fn waves_begin(
    waves: &mut Waveforms,
    circuit: &Circuit,
    plotname: &str,
    vars: &[Variable],
) -> std::io::Result<()> {
    waves.begin(&circuit.title, plotname, vars)
}

/// The operating point as ngspice prints it in batch mode: node voltages, then the branch
/// currents, each in the reverse of the plot's order.
pub fn op_listing(plot: &Waveforms) -> String {
    let mut out = String::new();
    let value = |k: usize| plot.data.get(k).and_then(|c| c.first()).copied();
    out.push_str("\tNode                                  Voltage\n");
    out.push_str("\t----                                  -------\n");
    out.push_str("\t----\t-------\n");
    let inner = |name: &str| {
        let open = name.find('(').map_or(0, |i| i + 1);
        name.get(open..name.len().saturating_sub(1))
            .unwrap_or(name)
            .to_string()
    };
    for (k, v) in plot.vars.iter().enumerate().rev() {
        if v.kind == VarKind::Voltage {
            let x = value(k).unwrap_or(f64::NAN);
            out.push_str(&format!(
                "\t{:<32} {}\n",
                inner(&v.name),
                crate::output::cformat::format_c_e(x, 6)
            ));
        }
    }
    out.push_str("\n\tSource\tCurrent\n\t------\t-------\n\n");
    for (k, v) in plot.vars.iter().enumerate().rev() {
        if v.kind == VarKind::Current {
            let x = value(k).unwrap_or(f64::NAN);
            out.push_str(&format!(
                "\t{:<32} {}\n",
                format!("{}#branch", inner(&v.name)),
                crate::output::cformat::format_c_e(x, 5)
            ));
        }
    }
    out
}

/// The scale vector of a `.dc` plot: the first sweep's value.
fn scale(spec: &DcSpec) -> Variable {
    match spec.sweeps.first().map(|s| &s.target) {
        Some(SweepTarget::Isource(_)) => Variable {
            name: "i(i-sweep)".into(),
            kind: VarKind::Current,
        },
        Some(SweepTarget::Param(_)) => Variable {
            name: "param-sweep".into(),
            kind: VarKind::Voltage,
        },
        Some(SweepTarget::Resistor(_)) => Variable {
            name: "res-sweep".into(),
            kind: VarKind::Voltage,
        },
        _ => Variable {
            name: "v(v-sweep)".into(),
            kind: VarKind::Voltage,
        },
    }
}

/// Junction voltages of the last two sweep points of the running inner sweep (the point
/// that started it counts twice, as ngspice copies its state into the older slot).
struct SweepHistory {
    last: Vec<f64>,
    before: Vec<f64>,
}

impl SweepHistory {
    /// ngspice's `DEVpred` with equal sweep steps: `2·vd₁ − vd₂`.
    fn predicted(&self) -> Vec<f64> {
        (self.last.iter().zip(&self.before))
            .map(|(a, b)| 2.0 * a - b)
            .collect()
    }
}

/// The operating point at a source setting. With `history` (a point inside an inner
/// sweep), Newton starts from the previous point's solution with the junction voltages
/// extrapolated from the two points before, its first iteration never converged and its
/// answer the converged load's iterate (ngspice's `MODEINITPRED`, then `MODEINITFLOAT`);
/// when that fails, and at the first point of every inner sweep, the operating-point
/// sequence runs from the junctions' critical voltages (ngspice's `MODEINITJCT`).
fn sweep_point(
    sys: &mut System,
    state: &mut NewtonState,
    history: Option<&SweepHistory>,
) -> Result<(), NewtonFailure> {
    let options = &sys.circuit.options.clone();
    if let Some(history) = history {
        let ctx = LoadContext {
            time: 0.0,
            coefficients: Coefficients::DC,
            source_scale: 1.0,
            gshunt: 0.0,
            init_junctions: false,
        };
        state.junctions.predicted = Some(history.predicted());
        if newton::settle(
            sys,
            state,
            &ctx,
            options,
            options.itl1.max(newton::MIN_ITERATIONS),
            false,
        )
        .is_ok()
        {
            return Ok(());
        }
    }
    operating_point(sys, state, options).map(|_| ())
}

/// `.dc`: stream every sweep point into `sink` (first sweep fastest). On failure the points
/// solved so far have been written and the plot finished.
pub fn dc(
    circuit: &Circuit,
    spec: &DcSpec,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
) -> Result<usize, SimError> {
    let first = spec.circuit_at(circuit, &[0, 0]);
    let plan = OutputPlan::new(&dc_system(first, engine)?).with_scale(Some(scale(spec)));
    sink.begin(
        &circuit.title,
        "DC transfer characteristic",
        plan.variables(),
    )
    .map_err(|e| io_error(&e))?;
    let result = sweep(circuit, spec, engine, &plan, sink);
    let finished = sink.finish().map_err(|e| io_error(&e));
    let points = result?;
    finished?;
    Ok(points)
}

fn sweep(
    circuit: &Circuit,
    spec: &DcSpec,
    engine: &EngineOptions,
    plan: &OutputPlan,
    sink: &mut dyn OutputSink,
) -> Result<usize, SimError> {
    let lens: Vec<usize> = spec.sweeps.iter().map(|s| s.values.len()).collect();
    let mut row = vec![0.0; plan.variables().len()];
    let mut current: Option<(&Circuit, System, NewtonState)> = None;
    // A resistor's variant is the same circuit with one value changed: the sweep goes on
    // from the solution before it, as ngspice sweeps a resistor. A parameter's variant is
    // elaborated anew and starts afresh.
    let carry_state = spec
        .sweeps
        .iter()
        .all(|s| !matches!(s.target, SweepTarget::Param(_)));
    let mut history: Option<SweepHistory> = None;
    for k in 0..spec.points() {
        let mut rest = k;
        let indices: Vec<usize> = lens
            .iter()
            .map(|&n| {
                let i = rest % n;
                rest /= n;
                i
            })
            .collect();
        let point_circuit = spec.circuit_at(circuit, &indices);
        let fresh = current
            .as_ref()
            .is_none_or(|(c, _, _)| !std::ptr::eq(*c, point_circuit));
        let mut continued = false;
        if fresh {
            let sys = dc_system(point_circuit, engine)?;
            let carried = current
                .take()
                .map(|(_, _, before)| before)
                .filter(|before| carry_state && before.x.len() == sys.size + 1);
            continued = carried.is_some();
            let state = carried.unwrap_or_else(|| NewtonState::new(&sys));
            current = Some((point_circuit, sys, state));
        }
        let Some((_, sys, state)) = current.as_mut() else {
            return Err(setup_error(".dc: no system"));
        };
        let mut values = dc_values(point_circuit);
        let nv = point_circuit.vsources.len();
        for (sweep, &i) in spec.sweeps.iter().zip(&indices) {
            let v = sweep.values[i];
            match sweep.target {
                SweepTarget::Vsource(s) => values[s] = v,
                SweepTarget::Isource(s) => values[nv + s] = v,
                SweepTarget::Param(_) | SweepTarget::Resistor(_) => {}
            }
        }
        sys.sources.fixed = Some(values);
        let scale_value = spec.sweeps[0].values[indices[0]];
        // ngspice restarts from the critical voltages whenever an outer sweep steps.
        if (fresh && !continued) || indices[0] == 0 {
            history = None;
        }
        sweep_point(sys, state, history.as_ref()).map_err(|f| {
            let mut e = op_error(&f, "the .dc sweep point did not converge");
            e.message = format!(
                "{} at {} = {scale_value}",
                e.message,
                plan.variables()[0].name
            );
            e
        })?;
        let vd = state.junctions.vd.clone();
        history = Some(match history.take() {
            Some(h) => SweepHistory {
                before: h.last,
                last: vd,
            },
            None => SweepHistory {
                before: vd.clone(),
                last: vd,
            },
        });
        plan.fill(scale_value, &state.x, &mut row);
        sink.push(&row).map_err(|e| io_error(&e))?;
    }
    Ok(spec.points())
}
