//! Independent sources. A voltage source is a branch `j` between its terminals with
//! `v_a − v_b = V(t)` on its row (the constant incidence stamped at setup, `V(t)` on the
//! right-hand side at every load); a current source puts `−I(t)` at n+ and `+I(t)` at n−.
//! Both are scaled by the source-stepping factor of the operating point. The DC analyses
//! (`.op`, `.dc`, the operating point of `.ac`) hold every source at a constant instead,
//! its `DC` value as ngspice does, which a `.dc` sweep changes ([`Sources::fixed`]).

use super::{Setup, Terminals};
use crate::analysis::system::LoadContext;
use crate::circuit::{Circuit, Source};

/// Every independent source of the system.
#[derive(Debug, Clone)]
pub struct Sources {
    /// Branch unknown of each voltage source.
    pub vsource_branch: Vec<usize>,
    pub vsource_terms: Vec<Terminals>,
    pub isource_terms: Vec<Terminals>,
    /// Each source's PWL segment at the last evaluation (voltage sources, then current
    /// sources), where the next one starts looking.
    hints: Vec<usize>,
    /// Constant values that replace every source's waveform, voltage sources then current
    /// sources (`None`: the waveforms at the load's time).
    pub fixed: Option<Vec<f64>>,
}

/// Set up every source: voltage source `k` is branch `first_branch + k`.
pub fn setup(circuit: &Circuit, first_branch: usize, setup: &mut Setup) -> Sources {
    let vsource_terms: Vec<Terminals> = circuit
        .vsources
        .iter()
        .map(|v| setup.terminals(&v.nodes))
        .collect();
    let vsource_branch: Vec<usize> = (0..circuit.vsources.len())
        .map(|k| first_branch + k)
        .collect();
    for (t, &j) in vsource_terms.iter().zip(&vsource_branch) {
        setup.incidence(*t, j);
    }
    Sources {
        vsource_branch,
        vsource_terms,
        isource_terms: circuit
            .isources
            .iter()
            .map(|s| setup.terminals(&s.nodes))
            .collect(),
        hints: vec![0; circuit.vsources.len() + circuit.isources.len()],
        fixed: None,
    }
}

/// Every source's `DC` value (voltage sources, then current sources), for
/// [`Sources::fixed`].
pub fn dc_values(circuit: &Circuit) -> Vec<f64> {
    (circuit.vsources.iter().chain(&circuit.isources))
        .map(|s| s.dc)
        .collect()
}

impl Sources {
    /// Put every source's value at `ctx.time` on the right-hand side.
    pub fn stamp_rhs(&mut self, circuit: &Circuit, ctx: &LoadContext, rhs: &mut [f64]) {
        if let Some(fixed) = &self.fixed {
            let (v, i) = fixed.split_at(self.vsource_branch.len().min(fixed.len()));
            for (&j, &v) in self.vsource_branch.iter().zip(v) {
                rhs[j] = v * ctx.source_scale;
            }
            for (t, &i) in self.isource_terms.iter().zip(i) {
                rhs[t.a] -= i * ctx.source_scale;
                rhs[t.b] += i * ctx.source_scale;
            }
            return;
        }
        let (v_hints, i_hints) = self.hints.split_at_mut(circuit.vsources.len());
        let vsources = circuit.vsources.iter().zip(&self.vsource_branch);
        for ((source, &j), hint) in vsources.zip(v_hints) {
            rhs[j] = value(source, ctx, hint);
        }
        let isources = circuit.isources.iter().zip(&self.isource_terms);
        for ((source, t), hint) in isources.zip(i_hints) {
            let i = value(source, ctx, hint);
            rhs[t.a] -= i;
            rhs[t.b] += i;
        }
    }
}

/// Source value at `ctx.time`, scaled for source stepping; `hint` is the source's PWL
/// segment from the previous call ([`Waveform::value_hinted`]).
///
/// [`Waveform::value_hinted`]: crate::device::source::Waveform::value_hinted
fn value(source: &Source, ctx: &LoadContext, hint: &mut usize) -> f64 {
    let v = match &source.waveform {
        Some(w) => w.value_hinted(ctx.time, hint),
        None => source.dc,
    };
    v * ctx.source_scale
}
