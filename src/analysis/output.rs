//! Which vectors a run writes and how each is read off the solution.
//!
//! Default (as ngspice 39.3 orders them): `time`, every circuit node voltage `v(node)` in
//! order of first appearance (diode-internal nodes are not written), then the branch
//! currents: inductors `i(l…)`, then voltage sources `i(v…)`, each in reverse deck order. A `.save`/`.print` list restricts it to those
//! vectors, in their order (time always first).

use super::system::System;
use crate::output::{VarKind, Variable};

/// The output vectors and the unknown each one reads.
#[derive(Debug, Clone)]
pub struct OutputPlan {
    variables: Vec<Variable>,
    /// Unknown index per non-time variable.
    sources: Vec<usize>,
}

impl OutputPlan {
    pub fn new(sys: &System) -> Self {
        let c = sys.circuit;
        let mut all: Vec<(Variable, usize)> = Vec::new();
        for (i, n) in c.nodes.iter().enumerate() {
            all.push((voltage(n), i));
        }
        for (k, l) in c.inductors.iter().enumerate().rev() {
            all.push((current(&l.name), sys.inductors.branch(k)));
        }
        for (v, &j) in c.vsources.iter().zip(&sys.vsource_branch).rev() {
            all.push((current(&v.name), j));
        }
        let chosen: Vec<(Variable, usize)> = if c.saves.is_empty() {
            all
        } else {
            c.saves
                .iter()
                .filter_map(|name| {
                    let wanted = normalise(name);
                    all.iter().find(|(v, _)| v.name == wanted).cloned()
                })
                .collect()
        };
        let mut variables = vec![Variable {
            name: "time".into(),
            kind: VarKind::Time,
        }];
        let mut sources = Vec::with_capacity(chosen.len());
        for (v, i) in chosen {
            variables.push(v);
            sources.push(i);
        }
        OutputPlan { variables, sources }
    }

    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Fill one output row (time first) from solution `x`.
    pub fn fill(&self, time: f64, x: &[f64], row: &mut [f64]) {
        row[0] = time;
        for (slot, &i) in row[1..].iter_mut().zip(&self.sources) {
            *slot = x[i];
        }
    }
}

fn voltage(node: &str) -> Variable {
    Variable {
        name: format!("v({node})"),
        kind: VarKind::Voltage,
    }
}

fn current(element: &str) -> Variable {
    Variable {
        name: format!("i({element})"),
        kind: VarKind::Current,
    }
}

/// `.save` names: `v(a)`/`i(v1)` as given (lowercase), a bare `a` meaning `v(a)`.
fn normalise(name: &str) -> String {
    let lower = name.to_ascii_lowercase();
    if lower.starts_with("v(") || lower.starts_with("i(") {
        lower
    } else {
        format!("v({lower})")
    }
}
