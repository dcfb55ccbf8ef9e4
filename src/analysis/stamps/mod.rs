//! Matrix stamps, one module per element family. Each family has a setup step, which reserves
//! the pattern positions it will write ([`Setup`]) and puts its constant entries there, and a
//! load step, which writes its values at a trial solution; the system ([`super::system`])
//! calls each family in turn and owns the value arrays.
//!
//! Sign conventions (current n+ → n− through the element, unknown indices, ground = the
//! system size, whose row and column land in the sink slot):
//!
//! | stamp | matrix | right-hand side |
//! |---|---|---|
//! | conductance g between a and b | +g at (a,a),(b,b); −g at (a,b),(b,a) | — |
//! | current i from a through the element to b | — | −i at a, +i at b |
//! | branch j between a and b (its current an unknown) | +1 (a,j),(j,a); −1 (b,j),(j,b) | the branch equation's constant at j |
//!
//! - [`resistor`]: resistors (a conductance, or `−R` on a series inductor's branch row);
//! - [`source`]: independent voltage and current sources;
//! - [`junction`]: diodes and ideal diodes, the nonlinear two-terminal junctions;
//! - [`controlled`]: the linear controlled sources E, F, G, H (constant stamps);
//! - [`behavioural`]: B sources, linearised with their exact gradient.
//!
//! Capacitors and inductors are the compact arrays of [`super::storage`], set up here by
//! [`reactive`].

pub mod behavioural;
pub mod controlled;
pub mod junction;
pub mod reactive;
pub mod resistor;
pub mod source;

use crate::circuit::Node;
use crate::mna::{EntryId, Pattern, PatternBuilder};

/// Slots of a two-terminal conductance stamp: [aa, bb, ab, ba].
pub type ConductanceSlots = [usize; 4];

#[inline]
pub fn stamp_conductance(values: &mut [f64], slots: &ConductanceSlots, g: f64) {
    values[slots[0]] += g;
    values[slots[1]] += g;
    values[slots[2]] -= g;
    values[slots[3]] -= g;
}

/// A two-terminal element's terminals as unknown indices (ground = the system size).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terminals {
    pub a: usize,
    pub b: usize,
}

/// Positions reserved for a conductance stamp, [aa, bb, ab, ba], before the pattern is fixed.
#[derive(Debug, Clone, Copy)]
pub struct ConductanceIds([EntryId; 4]);

impl ConductanceIds {
    /// Their value slots in the fixed pattern.
    pub fn slots(&self, pattern: &Pattern) -> ConductanceSlots {
        self.0.map(|id| pattern.slot(id))
    }
}

/// The pattern being built, and the constant entries stamped into it (incidences, fixed
/// conductances, gains), summed in the order they are added.
#[derive(Debug)]
pub struct Setup {
    pub builder: PatternBuilder,
    pub constants: Vec<(EntryId, f64)>,
    /// The system size, also the index of ground.
    pub size: usize,
}

impl Setup {
    /// A setup for a `size`×`size` system of `elements` elements, with room for the four
    /// entries most of them reserve (one conductance or incidence stamp each).
    pub fn new(size: usize, elements: usize) -> Self {
        Setup {
            builder: PatternBuilder::with_capacity(size, 4 * elements),
            constants: Vec::with_capacity(4 * elements),
            size,
        }
    }

    /// A node's unknown index (ground → the system size).
    pub fn unknown(&self, node: Node) -> usize {
        node.unwrap_or(self.size)
    }

    pub fn terminals(&self, nodes: &[Node; 2]) -> Terminals {
        Terminals {
            a: self.unknown(nodes[0]),
            b: self.unknown(nodes[1]),
        }
    }

    /// Reserve a conductance stamp between `t.a` and `t.b`.
    pub fn conductance(&mut self, t: Terminals) -> ConductanceIds {
        let b = &mut self.builder;
        ConductanceIds([
            b.entry(t.a, t.a),
            b.entry(t.b, t.b),
            b.entry(t.a, t.b),
            b.entry(t.b, t.a),
        ])
    }

    /// A constant conductance `g` between `t.a` and `t.b`.
    pub fn constant_conductance(&mut self, t: Terminals, g: f64) {
        let ids = self.conductance(t).0;
        self.constants
            .extend([(ids[0], g), (ids[1], g), (ids[2], -g), (ids[3], -g)]);
    }

    /// The constant ±1 incidence of branch `j` between `t.a` and `t.b`.
    pub fn incidence(&mut self, t: Terminals, j: usize) {
        let b = &mut self.builder;
        let entries = [
            (b.entry(t.a, j), 1.0),
            (b.entry(j, t.a), 1.0),
            (b.entry(t.b, j), -1.0),
            (b.entry(j, t.b), -1.0),
        ];
        self.constants.extend(entries);
    }

    /// A constant `value` at (`row`, `col`).
    pub fn constant(&mut self, row: usize, col: usize, value: f64) {
        let id = self.builder.entry(row, col);
        self.constants.push((id, value));
    }

    /// Fix the pattern; the constants summed into a value array of it.
    pub fn build(self) -> (Pattern, Vec<f64>) {
        let pattern = self.builder.build();
        let mut constant = vec![0.0; pattern.values_len()];
        for (id, v) in self.constants {
            constant[pattern.slot(id)] += v;
        }
        (pattern, constant)
    }
}
