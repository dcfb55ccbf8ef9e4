//! `.ac`: the small-signal analysis about the DC operating point.
//!
//! The circuit is linearised at its operating point ([`super::dc::solve_op`]) into
//! `Y(ω) = G + jω·C` ([`System::small_signal`]): resistors and the linear controlled
//! sources as they stand, each junction its conductance and capacitance there, each
//! behavioural source its gradient, a capacitor `jωC`, an inductor `−jωL` on its branch row
//! (`v_a − v_b − jωL·i = 0`). The excitation is every source's `AC mag [phase]`
//! (`mag·e^{j·phase}`, phase in degrees): a voltage source's branch row, a current
//! source's injection at its terminals; the sources without one are zero (a voltage source
//! a short, a current source open).
//!
//! The complex LU ([`ComplexLu`]) starts from the operating point's column ordering and
//! pivots, and every frequency is refactored over them — no ordering, no pivot search —
//! while its pivots pass the threshold test; [`LANES`] frequencies at a time go through
//! one [`Batch`], lane by lane, so that a long ladder's elimination chains overlap. A
//! frequency whose pivots fail is factored alone with pivoting, and later batches follow
//! its new pivots.
//!
//! The plot is `AC Analysis`, complex, its scale `frequency` (imaginary part 0), then the
//! vectors of the transient's plot in the same order.

use super::dc::{io_error, setup_error, solve_op};
use super::engine::EngineOptions;
use super::output::OutputPlan;
use super::system::small_signal::SmallSignal;
use super::system::System;
use crate::circuit::analyses::AcSpec;
use crate::circuit::Circuit;
use crate::error::SimError;
use crate::mna::batch::{Batch, Lanes};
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

/// Frequencies refactored and solved together: enough independent elimination chains to
/// keep the processor busy, few enough that a batch's workspace (`LANES` × 16 bytes per
/// unknown, three times) stays in the caches of a 10,000-section ladder.
pub const LANES: usize = 4;

/// The small-signal system, the LU state of the sweep and its output rows.
struct Sweep<'s> {
    small: &'s SmallSignal,
    lu: ComplexLu,
    batch: Option<Batch<LANES>>,
    /// The excitation, the values and solution of one frequency, and the solutions of one
    /// batch.
    b: Vec<Complex>,
    values: Vec<Complex>,
    x: Vec<Complex>,
    lane_x: Vec<Lanes<LANES>>,
    /// The unknown each output vector reads, and one output row per lane: frequency,
    /// then (re, im) per vector.
    unknowns: &'s [usize],
    rows: [Vec<f64>; LANES],
}

/// A failed solve: the frequency and the unknown it failed at, when known.
type Failure = (f64, Option<usize>);

/// The frequency in rad/s.
fn omega(f: f64) -> f64 {
    2.0 * std::f64::consts::PI * f
}

impl Sweep<'_> {
    /// Solve at the frequencies of `chunk` (at most [`LANES`]), handing each point's row,
    /// in order, to `out`.
    fn chunk(
        &mut self,
        chunk: &[f64],
        out: &mut dyn FnMut(&[f64]) -> Result<(), SimError>,
    ) -> Result<(), Result<SimError, Failure>> {
        if chunk.len() == LANES && self.solve_batch(chunk) {
            self.small.restore_series_nodes(&mut self.lane_x);
            for (i, &u) in self.unknowns.iter().enumerate() {
                for (row, v) in self.rows.iter_mut().zip(self.lane_x[u].0) {
                    row[2 + 2 * i] = v.re;
                    row[3 + 2 * i] = v.im;
                }
            }
            for (row, &f) in self.rows.iter_mut().zip(chunk) {
                row[0] = f;
                out(row).map_err(Ok)?;
            }
            return Ok(());
        }
        for &f in chunk {
            let w = omega(f);
            for ((v, &g), &c) in (self.values.iter_mut())
                .zip(&self.small.conductance)
                .zip(&self.small.capacitance)
            {
                *v = Complex::new(g, w * c);
            }
            self.x.copy_from_slice(&self.b);
            let lu = &mut self.lu;
            (lu.factor(&self.values).and_then(|()| lu.solve(&mut self.x)))
                .map_err(|e| Err((f, e.unknown)))?;
            self.small.restore_series_nodes(&mut self.x);
            let row = &mut self.rows[0];
            row[0] = f;
            for (pair, &u) in row[2..].chunks_exact_mut(2).zip(self.unknowns) {
                pair[0] = self.x[u].re;
                pair[1] = self.x[u].im;
            }
            out(row).map_err(Ok)?;
        }
        Ok(())
    }

    /// Solve the batch at the frequencies `chunk` (one per lane) over the LU's current
    /// pivots, into `lane_x`; false when there are none yet, a pivot fails the threshold
    /// test or a solution is not finite (the frequencies are then solved one by one).
    fn solve_batch(&mut self, chunk: &[f64]) -> bool {
        if !self.batch.as_ref().is_some_and(|b| b.follows(&self.lu)) {
            self.batch = Batch::new(&self.lu);
        }
        let Some(batch) = &mut self.batch else {
            return false;
        };
        let w: [f64; LANES] = std::array::from_fn(|k| omega(chunk[k]));
        let (g, c) = (&self.small.conductance, &self.small.capacitance);
        if batch
            .factor(|k| Lanes(w.map(|w| Complex::new(g[k], w * c[k]))))
            .is_err()
        {
            return false;
        }
        for (x, &b) in self.lane_x.iter_mut().zip(&self.b) {
            *x = Lanes([b; LANES]);
        }
        batch.solve(&mut self.lane_x).is_ok()
    }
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
    let mut small = sys
        .small_signal(&state.x, &state.junctions)
        .map_err(|fault| SimError {
            element: Some(fault.element.clone()),
            ..setup_error(format!(".ac linearisation: {}", fault.error))
        })?;
    let lu = (small.lu.take())
        .ok_or_else(|| setup_error(".ac: out of memory for the small-signal LU"))?;
    let b = excitation(&sys);
    let zero = Complex::new(0.0, 0.0);
    let mut sweep = Sweep {
        small: &small,
        lu,
        batch: None,
        values: vec![zero; small.conductance.len()],
        x: b.clone(),
        lane_x: vec![Lanes([zero; LANES]); b.len()],
        b,
        unknowns: plan.unknowns(),
        // The scale's imaginary part stays 0.
        rows: std::array::from_fn(|_| vec![0.0; 2 * plan.variables().len()]),
    };
    sink.begin_complex(&circuit.title, "AC Analysis", plan.variables())
        .map_err(|e| io_error(&e))?;
    let mut out = |row: &[f64]| sink.push(row).map_err(|e| io_error(&e));
    let mut result = Ok(spec.frequencies.len());
    for chunk in spec.frequencies.chunks(LANES) {
        if let Err(failure) = sweep.chunk(chunk, &mut out) {
            result = Err(failure.unwrap_or_else(|(f, unknown)| SimError {
                element: unknown.map(|u| sys.unknown_name(u)),
                ..setup_error(format!(".ac: singular matrix at {f} Hz"))
            }));
            break;
        }
    }
    let finished = sink.finish().map_err(|e| io_error(&e));
    let points = result?;
    finished?;
    Ok(points)
}
