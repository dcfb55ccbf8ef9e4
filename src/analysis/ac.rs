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
                for (row, v) in self.rows.iter_mut().zip(self.lane_x[u].lanes()) {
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
            for (k, v) in self.values.iter_mut().enumerate() {
                *v = self.small.admittance(k, w);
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
        for (x, &b) in self.lane_x.iter_mut().zip(&self.b) {
            *x = Lanes::splat(b);
        }
        let lane_x = &mut self.lane_x;
        let small = self.small;
        let value = |k: usize| Lanes::from_fn(|lane| small.admittance(k, w[lane]));
        super::wide::run(
            #[inline(always)]
            || batch.factor_and_solve(value, lane_x),
        )
        .is_ok()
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
        lane_x: vec![Lanes::splat(zero); b.len()],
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::circuit::analyses::Analysis;
    use crate::output::Waveforms;

    /// An n-section ladder (series `r` + `l` from n(k−1) through m(k) to n(k), shunt `c`
    /// at n(k), load `rl` at n(n)) driven by `AC 1` at n0, and its `.ac` plot.
    fn ladder_ac(n: usize, (r, l, c, rl): (f64, f64, f64, f64), sweep: &str) -> Waveforms {
        let mut deck = format!("ladder\nV1 n0 0 DC 0 AC 1\nRload n{n} 0 {rl}\n.ac {sweep}\n");
        for k in 1..=n {
            deck += &format!(
                "R{k} n{} m{k} {r}\nL{k} m{k} n{k} {l}\nC{k} n{k} 0 {c}\n",
                k - 1
            );
        }
        let parsed = crate::parse::parse_str(&deck, "ladder.cir").unwrap();
        let (circuit, _) = crate::circuit::elaborate::elaborate(&parsed.deck).unwrap();
        let Some(Analysis::Ac(spec)) = circuit.analyses.first().cloned() else {
            panic!("no .ac in {:?}", circuit.analyses);
        };
        let mut waves = Waveforms::default();
        ac(&circuit, &spec, &EngineOptions::ALL, &mut waves).unwrap();
        waves
    }

    /// Every node voltage of the ladder at angular frequency `w`, from its ABCD chain
    /// walked back from the load: at n(k) the series current is the current onward plus
    /// `jωC·v(n(k))`, and `v(n(k−1)) = v(n(k)) + (r + jωL)·i`, `v(m(k)) = v(n(k−1)) − r·i`;
    /// scaled so that `v(n0) = 1`. Returns (name, phasor) pairs.
    fn ladder_exact(
        n: usize,
        (r, l, c, rl): (f64, f64, f64, f64),
        w: f64,
    ) -> Vec<(String, Complex)> {
        let mut v = Complex::new(1.0, 0.0);
        let mut onward = v / rl;
        let mut nodes = vec![(format!("v(n{n})"), v)];
        for k in (1..=n).rev() {
            let i = onward + Complex::new(0.0, w * c) * v;
            let before = v + Complex::new(r, w * l) * i;
            nodes.push((format!("v(m{k})"), before - i * r));
            nodes.push((format!("v(n{})", k - 1), before));
            (v, onward) = (before, i);
            // Deep in the stop band the voltages grow by orders of magnitude per section:
            // rescale the chain before it overflows (the result is scaled at the end).
            let size = v.norm();
            if size > 1e100 {
                nodes.iter_mut().for_each(|(_, x)| *x /= size);
                (v, onward) = (v / size, onward / size);
            }
        }
        let scale = v.inv();
        nodes
            .into_iter()
            .map(|(name, x)| (name, x * scale))
            .collect()
    }

    /// A 200-section LC ladder through its pass band, its cutoff (≈ 10 MHz) and its stop
    /// band: every node voltage at every frequency agrees with the ABCD-chain solution
    /// within 1e-9 of that node's peak. 41 frequencies: ten batches of [`LANES`] and one
    /// solved alone.
    #[test]
    fn ladder_matches_its_abcd_chain() {
        let (n, values) = (200, (1.0, 1e-6, 1e-9, 50.0));
        let waves = ladder_ac(n, values, "dec 10 10k 100meg");
        assert_eq!(waves.len(), 41);
        let exact: Vec<_> = (waves.data[0].iter())
            .map(|&f| ladder_exact(n, values, 2.0 * std::f64::consts::PI * f))
            .collect();
        assert_eq!(exact[0].len(), 2 * n + 1);
        for (k, (name, _)) in exact[0].iter().enumerate() {
            let column = waves.find(name).unwrap_or_else(|| panic!("no {name}"));
            let peak = exact.iter().map(|e| e[k].1.norm()).fold(0.0, f64::max);
            for (p, e) in exact.iter().enumerate() {
                let ours = Complex::new(waves.data[column][p], waves.imag[column][p]);
                let err = (ours - e[k].1).norm();
                assert!(
                    err <= 1e-9 * peak,
                    "{name} at {} Hz: {ours} vs {}",
                    waves.data[0][p],
                    e[k].1
                );
            }
        }
    }

    /// A batch gives each lane exactly what that frequency gives alone: the same sweep run
    /// whole and one frequency at a time.
    #[test]
    fn batched_frequencies_equal_lone_ones_bit_for_bit() {
        let values = (2.0, 3e-6, 2e-9, 20.0);
        let whole = ladder_ac(30, values, "lin 8 1meg 8meg");
        for (p, f) in whole.data[0].iter().enumerate() {
            let alone = ladder_ac(30, values, &format!("lin 1 {f} {f}"));
            for (column, name) in whole.vars.iter().enumerate().skip(1) {
                let j = alone.find(&name.name).unwrap();
                assert_eq!(
                    whole.data[column][p], alone.data[j][0],
                    "{} at {f}",
                    name.name
                );
                assert_eq!(
                    whole.imag[column][p], alone.imag[j][0],
                    "{} at {f}",
                    name.name
                );
            }
        }
    }
}
