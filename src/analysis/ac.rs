//! `.ac`: the small-signal analysis about the DC operating point.
//!
//! The circuit is linearised at its operating point ([`super::dc::solve_op`]) into
//! `Y(ω) = G + jω·C` ([`System::small_signal`]): resistors and the linear controlled
//! sources as they stand, each junction its conductance and capacitance there, each
//! behavioural source its gradient, a capacitor `jωC`, an inductor `−jωL` on its branch row
//! (`v_a − v_b − jωL·i = 0`). The excitation is every source's `AC mag [phase]`
//! (`mag·e^{j·phase}`, phase in degrees): a voltage source's branch row, a current
//! source's injection at its terminals; the sources without one are zero (a voltage source
//! a short, a current source open). At every frequency the complex matrix is factored over
//! one symbolic analysis ([`ComplexLu`]) and solved.
//!
//! The plot is `AC Analysis`, complex, its scale `frequency` (imaginary part 0), then the
//! vectors of the transient's plot in the same order.

use super::dc::{io_error, setup_error, solve_op};
use super::engine::EngineOptions;
use super::output::OutputPlan;
use super::system::System;
use crate::circuit::analyses::AcSpec;
use crate::circuit::Circuit;
use crate::error::SimError;
use crate::mna::complex::{Complex, ComplexLu};
use crate::output::{OutputSink, VarKind, Variable};

/// The excitation vector: every source's `AC mag [phase]`.
fn excitation(sys: &System) -> Vec<Complex> {
    let c = sys.circuit;
    let mut b = vec![Complex::new(0.0, 0.0); sys.size + 1];
    let phasor = |s: &crate::circuit::Source| {
        s.ac.map(|ac| {
            let phase = ac.phase_degrees.to_radians();
            Complex::new(ac.magnitude * phase.cos(), ac.magnitude * phase.sin())
        })
    };
    for (s, &j) in c.vsources.iter().zip(&sys.sources.vsource_branch) {
        if let Some(v) = phasor(s) {
            b[j] = v;
        }
    }
    for (s, t) in c.isources.iter().zip(&sys.sources.isource_terms) {
        if let Some(i) = phasor(s) {
            b[t.a] -= i;
            b[t.b] += i;
        }
    }
    b[sys.size] = Complex::new(0.0, 0.0);
    b
}

/// Run `.ac`, streaming one complex point per frequency into `sink`; returns the number of
/// frequencies. On failure the points solved so far have been written and the plot
/// finished.
pub fn ac(
    circuit: &Circuit,
    spec: &AcSpec,
    engine: &EngineOptions,
    sink: &mut dyn OutputSink,
) -> Result<usize, SimError> {
    let (mut sys, state) = solve_op(circuit, engine, "the .ac operating point")?;
    let plan = OutputPlan::new(&sys).with_scale(Some(Variable {
        name: "frequency".into(),
        kind: VarKind::Frequency,
    }));
    let small = sys
        .small_signal(&state.x, &state.junctions)
        .map_err(|fault| SimError {
            element: Some(fault.element.clone()),
            ..setup_error(format!(".ac linearisation: {}", fault.error))
        })?;
    let mut lu = ComplexLu::new(small.pattern.clone())
        .map_err(|_| setup_error(".ac: the circuit matrix is structurally singular"))?;
    let b = excitation(&sys);
    sink.begin_complex(&circuit.title, "AC Analysis", plan.variables())
        .map_err(|e| io_error(&e))?;
    let mut values = vec![Complex::new(0.0, 0.0); small.conductance.len()];
    let mut x = b.clone();
    let mut row = vec![0.0; 2 * plan.variables().len()];
    let mut result = Ok(spec.frequencies.len());
    for &f in &spec.frequencies {
        let omega = 2.0 * std::f64::consts::PI * f;
        for ((v, &g), &c) in values
            .iter_mut()
            .zip(&small.conductance)
            .zip(&small.capacitance)
        {
            *v = Complex::new(g, omega * c);
        }
        x.copy_from_slice(&b);
        let solved = lu.factor(&values).and_then(|()| lu.solve(&mut x));
        if let Err(e) = solved {
            let element = e.unknown.map(|u| sys.unknown_name(u));
            result = Err(SimError {
                element,
                ..setup_error(format!(".ac: singular matrix at {f} Hz"))
            });
            break;
        }
        small.restore_series_nodes(&mut x);
        row[0] = f;
        row[1] = 0.0;
        for (pair, &u) in row[2..].chunks_exact_mut(2).zip(plan.unknowns()) {
            pair[0] = x[u].re;
            pair[1] = x[u].im;
        }
        if let Err(e) = sink.push(&row) {
            result = Err(io_error(&e));
            break;
        }
    }
    let finished = sink.finish().map_err(|e| io_error(&e));
    let points = result?;
    finished?;
    Ok(points)
}
