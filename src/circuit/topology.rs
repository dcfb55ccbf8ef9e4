//! One view of the circuit's connectivity: every element's kind, terminals, and the nodes and
//! branch currents it reads.
//!
//! Every topology check ([`super::checks`]) and every engine fast path (series-node
//! elimination, the GMIN on nodes without a DC path, the breakpoint restart classification)
//! reads this view, never the per-family element lists. An element kind joins them all by
//! implementing [`Device`] and being listed once, in [`Circuit::for_each_device`] (which also
//! says its [`Kind`]).
//!
//! What a kind is between its terminals at DC ([`Dc`]) is what the checks need:
//!
//! | kind | at DC | owns a branch current |
//! |---|---|---|
//! | R, D, sidiode | conducts | no |
//! | V, L (a short at DC), E, H, B `V=` | fixes the voltage between its terminals | yes |
//! | C, I, G, F, B `I=` | open | no |
//!
//! Controlling nodes and branches are read, not connected: they add no DC path, but they do
//! count as a use of the node (it is not dangling, and it cannot be eliminated from the
//! matrix, since a stamp reads its voltage).

use super::{Circuit, Node};
use crate::device::breaks::TimeBreaks;

/// The element kinds, one per family of [`Circuit`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Resistor,
    Capacitor,
    Inductor,
    VoltageSource,
    CurrentSource,
    Diode,
    IdealDiode,
    /// `E`: voltage-controlled voltage source.
    Vcvs,
    /// `G`: voltage-controlled current source.
    Vccs,
    /// `F`: current-controlled current source.
    Cccs,
    /// `H`: current-controlled voltage source.
    Ccvs,
    /// `B … V=`.
    BehaviouralVoltage,
    /// `B … I=`.
    BehaviouralCurrent,
}

/// What an element is between its two terminals at DC.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dc {
    /// A finite conductance: a DC path.
    Conducts,
    /// It fixes the voltage between its terminals (a source, or an inductor's short): a DC
    /// path, and a cycle made only of such elements fixes a loop voltage twice.
    FixesVoltage,
    /// No DC path (a capacitor, a current source).
    Open,
}

impl Kind {
    /// What the kind is between its terminals at DC.
    pub fn dc(self) -> Dc {
        match self {
            Kind::Resistor | Kind::Diode | Kind::IdealDiode => Dc::Conducts,
            Kind::Inductor
            | Kind::VoltageSource
            | Kind::Vcvs
            | Kind::Ccvs
            | Kind::BehaviouralVoltage => Dc::FixesVoltage,
            Kind::Capacitor
            | Kind::CurrentSource
            | Kind::Vccs
            | Kind::Cccs
            | Kind::BehaviouralCurrent => Dc::Open,
        }
    }

    /// Whether the element's current is an MNA unknown (a branch), which output vectors
    /// `i(name)` and current-controlled elements can read.
    pub fn owns_branch(self) -> bool {
        self.dc() == Dc::FixesVoltage
    }

    /// The kind in words, for messages ("voltage source v1").
    pub fn noun(self) -> &'static str {
        match self {
            Kind::Resistor => "resistor",
            Kind::Capacitor => "capacitor",
            Kind::Inductor => "inductor",
            Kind::VoltageSource => "voltage source",
            Kind::CurrentSource => "current source",
            Kind::Diode => "diode",
            Kind::IdealDiode => "ideal diode",
            Kind::Vcvs => "voltage-controlled voltage source",
            Kind::Vccs => "voltage-controlled current source",
            Kind::Cccs => "current-controlled current source",
            Kind::Ccvs => "current-controlled voltage source",
            Kind::BehaviouralVoltage => "behavioural voltage source",
            Kind::BehaviouralCurrent => "behavioural current source",
        }
    }

    /// The kind of a behavioural source with this output.
    pub fn behavioural(output: crate::parse::ast::ControlledOutput) -> Kind {
        match output {
            crate::parse::ast::ControlledOutput::Voltage => Kind::BehaviouralVoltage,
            crate::parse::ast::ControlledOutput::Current => Kind::BehaviouralCurrent,
        }
    }
}

/// An element of the circuit: its kind and its index in that kind's family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ElementRef {
    pub kind: Kind,
    pub index: usize,
}

/// What a controlled element reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// The voltage `v(a) − v(b)`.
    Voltage(Node, Node),
    /// The branch current of an element that owns one ([`Kind::owns_branch`]).
    Branch(ElementRef),
}

/// What every element family tells the topology view about each of its elements.
pub trait Device {
    fn name(&self) -> &str;
    /// `[n+, n−]`.
    fn terminals(&self) -> [Node; 2];
    /// The voltages and branch currents the element reads.
    fn for_each_control(&self, _read: &mut dyn FnMut(Control)) {}
    /// The element's own breakpoints in time (source corners), if it has any.
    fn breaks(&self) -> Option<&dyn TimeBreaks> {
        None
    }
}

/// One element in the view.
#[derive(Debug, Clone)]
pub struct Entry<'c> {
    pub element: ElementRef,
    pub name: &'c str,
    pub terminals: [Node; 2],
    /// Nodes whose voltage the element reads (ground left out).
    pub control_nodes: Vec<usize>,
    /// Branch currents the element reads.
    pub control_branches: Vec<ElementRef>,
    /// Its breakpoints in time, if its value is a function of time.
    pub breaks: Option<&'c dyn TimeBreaks>,
}

impl Entry<'_> {
    pub fn kind(&self) -> Kind {
        self.element.kind
    }
}

/// The whole circuit as one list of elements, families in [`Circuit::for_each_device`] order,
/// each family in deck order.
#[derive(Debug, Clone)]
pub struct Topology<'c> {
    pub entries: Vec<Entry<'c>>,
    /// Number of circuit nodes (ground excluded).
    pub nodes: usize,
}

impl<'c> Topology<'c> {
    pub fn new(circuit: &'c Circuit) -> Self {
        // Sized first: a 30,000-element deck's entries would otherwise be copied and
        // faulted in again at each doubling.
        let mut count = 0;
        circuit.for_each_device(&mut |_, _| count += 1);
        let mut entries = Vec::with_capacity(count);
        circuit.for_each_device(&mut |element, device| {
            let (mut control_nodes, mut control_branches) = (Vec::new(), Vec::new());
            device.for_each_control(&mut |control| match control {
                Control::Voltage(a, b) => control_nodes.extend([a, b].into_iter().flatten()),
                Control::Branch(owner) => control_branches.push(owner),
            });
            entries.push(Entry {
                element,
                name: device.name(),
                terminals: device.terminals(),
                control_nodes,
                control_branches,
                breaks: device.breaks(),
            });
        });
        Topology {
            entries,
            nodes: circuit.nodes.len(),
        }
    }

    /// The elements of one kind, in deck order.
    pub fn of_kind(&self, kind: Kind) -> impl Iterator<Item = &Entry<'c>> {
        self.entries.iter().filter(move |e| e.kind() == kind)
    }

    /// How many times each node is used: element terminals and controlling reads.
    pub fn node_uses(&self) -> Vec<u32> {
        let mut uses = vec![0u32; self.nodes];
        for e in &self.entries {
            let terminals = e.terminals.iter().flatten();
            for &node in terminals.chain(&e.control_nodes) {
                uses[node] += 1;
            }
        }
        uses
    }

    /// Nodes with no DC path to ground through elements that conduct or fix a voltage
    /// ([`Dc`]): reached only through capacitors, current sources or controls.
    pub fn nodes_without_dc_path(&self) -> Vec<usize> {
        let ground = self.nodes;
        let mut sets = DisjointSets::new(ground + 1);
        for e in self.entries.iter().filter(|e| e.kind().dc() != Dc::Open) {
            let [a, b] = e.terminals.map(|n| n.unwrap_or(ground));
            sets.union(a, b);
        }
        let root = sets.find(ground);
        (0..ground).filter(|&i| sets.find(i) != root).collect()
    }
}

/// Union-find with path halving and union by size; vertices `0..n`.
#[derive(Debug, Clone)]
pub struct DisjointSets {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl DisjointSets {
    pub fn new(n: usize) -> Self {
        DisjointSets {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }

    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Join the sets of `a` and `b`; false when they were already one set.
    pub fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        if self.size[ra] < self.size[rb] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb] = ra;
        self.size[ra] += self.size[rb];
        true
    }
}
