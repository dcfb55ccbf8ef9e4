//! The MNA unknowns and their order:
//!
//! 1. node voltages, in circuit order;
//! 2. diode-internal nodes, one per diode with RS > 0, in diode order;
//! 3. branch currents: voltage sources, `E`, `H`, `B … V=` sources, then inductors —
//!    inductors always last, so that the transient's branch elimination
//!    ([`crate::analysis::elimination`]) leaves a prefix of coupled unknowns.
//!
//! Ground is the extra index `size`.

use crate::circuit::topology::{ElementRef, Kind};
use crate::circuit::{Circuit, Output};
use crate::device::diode;

/// Where each kind of unknown starts.
#[derive(Debug, Clone)]
pub struct Unknowns {
    pub node_count: usize,
    /// Internal node of each diode (`None` without series resistance).
    pub diode_internal: Vec<Option<usize>>,
    /// Diode owning each internal node (index `i − node_count`).
    internal_owner: Vec<usize>,
    /// First branch unknown (the first voltage source's).
    pub branch_base: usize,
    /// First `E` branch, first `H` branch.
    pub vcvs_base: usize,
    pub ccvs_base: usize,
    /// Branch of each behavioural source with a voltage output.
    pub behavioural_branch: Vec<Option<usize>>,
    /// First inductor branch.
    pub inductor_base: usize,
    /// Number of unknowns; also the index of ground.
    pub size: usize,
}

impl Unknowns {
    pub fn number(circuit: &Circuit) -> Result<Self, String> {
        let node_count = circuit.nodes.len();
        let mut next = node_count;
        let diode_internal: Vec<Option<usize>> = (circuit.diodes.iter())
            .map(|d| {
                let rs = diode::series_resistance(&circuit.diode_models[d.model].1, d.area);
                (rs > 0.0).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        let internal_owner = (diode_internal.iter().enumerate())
            .filter_map(|(d, inner)| inner.map(|_| d))
            .collect();
        let branch_base = next;
        let vcvs_base = branch_base + circuit.vsources.len();
        let ccvs_base = vcvs_base + circuit.vcvs.len();
        let mut next = ccvs_base + circuit.ccvs.len();
        let behavioural_branch = (circuit.behavioural.iter())
            .map(|b| {
                (b.output == Output::Voltage).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        let inductor_base = next;
        let size = inductor_base + circuit.inductors.len();
        // The compact per-element arrays hold unknown indices, ground included, as u32.
        if u32::try_from(size).is_err() {
            return Err(format!("the circuit has too many unknowns ({size})"));
        }
        Ok(Unknowns {
            node_count,
            diode_internal,
            internal_owner,
            branch_base,
            vcvs_base,
            ccvs_base,
            behavioural_branch,
            inductor_base,
            size,
        })
    }

    /// The branch unknown of an element that owns one.
    pub fn branch_of(&self, element: ElementRef) -> Option<usize> {
        let k = element.index;
        match element.kind {
            Kind::VoltageSource => Some(self.branch_base + k),
            Kind::Vcvs => Some(self.vcvs_base + k),
            Kind::Ccvs => Some(self.ccvs_base + k),
            Kind::BehaviouralVoltage => self.behavioural_branch.get(k).copied().flatten(),
            Kind::Inductor => Some(self.inductor_base + k),
            _ => None,
        }
    }

    /// Human-readable name of unknown `i`: `node <name>`, `node <diode>#internal`, or the
    /// element owning a branch current.
    pub fn name(&self, circuit: &Circuit, i: usize) -> String {
        if i < self.node_count {
            return format!("node {}", circuit.nodes[i]);
        }
        if i < self.branch_base {
            let owner = self.internal_owner.get(i - self.node_count);
            return match owner.and_then(|&d| circuit.diodes.get(d)) {
                Some(d) => format!("node {}#internal", d.name),
                None => format!("internal node {i}"),
            };
        }
        let c = circuit;
        let name = if i >= self.inductor_base {
            c.inductors.get(i - self.inductor_base).map(|l| &l.name)
        } else if i >= self.ccvs_base + c.ccvs.len() {
            let k = self.behavioural_branch.iter().position(|&b| b == Some(i));
            k.map(|k| &c.behavioural[k].name)
        } else if i >= self.ccvs_base {
            c.ccvs.get(i - self.ccvs_base).map(|h| &h.name)
        } else if i >= self.vcvs_base {
            c.vcvs.get(i - self.vcvs_base).map(|e| &e.name)
        } else {
            c.vsources.get(i - self.branch_base).map(|v| &v.name)
        };
        name.cloned().unwrap_or_else(|| format!("unknown {i}"))
    }
}
