//! Which vectors a run writes and how each is read off the solution.
//!
//! Default (as ngspice 39.3 orders them): `time`, every circuit node voltage `v(node)` in
//! order of first appearance (diode-internal nodes are not written), then the branch
//! currents in the order ngspice creates them ([`branch_order`]). A `.save`/`.print` list
//! restricts it to those vectors, in their order (time always first).

use super::system::System;
use crate::circuit::topology::{Control, ElementRef, Kind};
use crate::circuit::{Circuit, Output};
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
            .chain(branch_order(c).into_iter().filter_map(|owner| {
                let unknown = sys.unknowns.branch_of(owner)?;
                Some(Candidate::new(
                    VarKind::Current,
                    branch_name(c, owner),
                    unknown,
                ))
            }))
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
        let mut variables = Vec::with_capacity(1 + chosen.len());
        variables.push(Variable {
            name: "time".into(),
            kind: VarKind::Time,
        });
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

    /// The same vectors under another scale (`frequency`, `v(v-sweep)`), or none (`.op`).
    pub fn with_scale(mut self, scale: Option<Variable>) -> Self {
        match scale {
            Some(v) => self.variables[0] = v,
            None => {
                self.variables.remove(0);
            }
        }
        self
    }

    /// The unknown each non-scale vector reads, in order.
    pub fn unknowns(&self) -> &[usize] {
        &self.sources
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
            name: [self.prefix(), self.inner, ")"].concat(),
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

/// The branch currents in the order ngspice 39.3 creates them (`golden/NGSPICE-FACTS.md`):
/// device types in its order — B sources, F, H, inductors, E, V sources — each type's
/// elements in reverse deck order; an element creates its own branch first, then those of
/// the elements it reads (an F's or H's controlling source, a B source's `i(…)`s), unless
/// they exist already.
fn branch_order(c: &Circuit) -> Vec<ElementRef> {
    let mut order = Vec::new();
    let mut created = std::collections::HashSet::new();
    let mut create = |e: ElementRef, order: &mut Vec<ElementRef>| {
        if e.kind.owns_branch() && created.insert(e) {
            order.push(e);
        }
    };
    let at = |kind, index| ElementRef { kind, index };
    for (k, b) in c.behavioural.iter().enumerate().rev() {
        if b.output == Output::Voltage {
            create(at(Kind::BehaviouralVoltage, k), &mut order);
        }
        for control in &b.controls {
            if let Control::Branch(owner) = control {
                create(*owner, &mut order);
            }
        }
    }
    for f in c.cccs.iter().rev() {
        create(f.source, &mut order);
    }
    for (k, h) in c.ccvs.iter().enumerate().rev() {
        create(at(Kind::Ccvs, k), &mut order);
        create(h.source, &mut order);
    }
    for k in (0..c.inductors.len()).rev() {
        create(at(Kind::Inductor, k), &mut order);
    }
    for k in (0..c.vcvs.len()).rev() {
        create(at(Kind::Vcvs, k), &mut order);
    }
    for k in (0..c.vsources.len()).rev() {
        create(at(Kind::VoltageSource, k), &mut order);
    }
    order
}

/// The name of an element that owns a branch.
fn branch_name(c: &Circuit, e: ElementRef) -> &str {
    match e.kind {
        Kind::VoltageSource => &c.vsources[e.index].name,
        Kind::Inductor => &c.inductors[e.index].name,
        Kind::Vcvs => &c.vcvs[e.index].name,
        Kind::Ccvs => &c.ccvs[e.index].name,
        _ => &c.behavioural[e.index].name,
    }
}
