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
        // Every vector that can be written, in the default order; names are formatted only
        // for those chosen (a large circuit with a short `.save` list would otherwise format
        // a name per node and branch).
        let nodes = c.nodes.iter().enumerate();
        let all: Vec<Candidate> = nodes
            .map(|(i, n)| Candidate::new(VarKind::Voltage, n, i))
            .chain((0..c.inductors.len()).rev().map(|k| {
                Candidate::new(
                    VarKind::Current,
                    &c.inductors[k].name,
                    sys.inductors.branch(k),
                )
            }))
            .chain(
                c.vsources
                    .iter()
                    .zip(&sys.vsource_branch)
                    .rev()
                    .map(|(v, &j)| Candidate::new(VarKind::Current, &v.name, j)),
            )
            .collect();
        let chosen: Vec<&Candidate> = if c.saves.is_empty() {
            all.iter().collect()
        } else {
            c.saves
                .iter()
                .filter_map(|name| {
                    let wanted = normalise(name);
                    all.iter().find(|v| v.is(&wanted))
                })
                .collect()
        };
        let mut variables = vec![Variable {
            name: "time".into(),
            kind: VarKind::Time,
        }];
        let mut sources = Vec::with_capacity(chosen.len());
        for v in chosen {
            variables.push(v.variable());
            sources.push(v.unknown);
        }
        OutputPlan { variables, sources }
    }

    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// Append one output row (time first) from solution `x` to `rows`.
    pub fn append(&self, time: f64, x: &[f64], rows: &mut Vec<f64>) {
        rows.push(time);
        rows.extend(self.sources.iter().map(|&i| x[i]));
    }

    /// Fill one output row (time first) from solution `x`.
    pub fn fill(&self, time: f64, x: &[f64], row: &mut [f64]) {
        row[0] = time;
        for (slot, &i) in row[1..].iter_mut().zip(&self.sources) {
            *slot = x[i];
        }
    }
}

/// A vector that can be written: `v(node)` or `i(element)`, and the unknown it reads.
struct Candidate<'c> {
    kind: VarKind,
    /// The node or element named inside the parentheses.
    inner: &'c str,
    unknown: usize,
}

impl<'c> Candidate<'c> {
    fn new(kind: VarKind, inner: &'c str, unknown: usize) -> Self {
        Candidate {
            kind,
            inner,
            unknown,
        }
    }

    fn prefix(&self) -> &'static str {
        match self.kind {
            VarKind::Current => "i(",
            _ => "v(",
        }
    }

    /// Whether its name is `wanted`, without formatting the name.
    fn is(&self, wanted: &str) -> bool {
        wanted
            .strip_prefix(self.prefix())
            .and_then(|rest| rest.strip_suffix(')'))
            == Some(self.inner)
    }

    fn variable(&self) -> Variable {
        Variable {
            name: format!("{}{})", self.prefix(), self.inner),
            kind: self.kind,
        }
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
