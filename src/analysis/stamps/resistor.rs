//! Resistors: a conductance `1/R` between the terminals, or, for a resistor in series with an
//! inductor whose shared node is eliminated ([`crate::analysis::series`]), `−R` on that
//! inductor's branch diagonal. Both go into the constant value array, rebuilt whenever a
//! value changes.

use super::{stamp_conductance, ConductanceIds, ConductanceSlots, Setup};
use crate::circuit::Circuit;
use crate::mna::Pattern;

#[derive(Debug, Clone)]
pub struct ResistorStamp {
    pub conductance: f64,
    pub resistance: f64,
    slots: ResistorSlots,
}

/// Where a resistor stamps.
#[derive(Debug, Clone)]
enum ResistorSlots {
    /// A conductance between its terminals.
    Conductance(ConductanceSlots),
    /// `−R` on the diagonal of the inductor branch it is in series with.
    Series(usize),
}

/// A resistor's reserved positions: its conductance, or the inductor it is in series with.
pub enum Reserved {
    Conductance(ConductanceIds),
    Series { inductor: usize },
}

/// Reserve every resistor's stamp; `in_series[k]` is the inductor resistor k is in series
/// with, when their shared node is eliminated.
pub fn reserve(circuit: &Circuit, in_series: &[Option<usize>], setup: &mut Setup) -> Vec<Reserved> {
    (circuit.resistors.iter().zip(in_series))
        .map(|(r, series)| match series {
            Some(inductor) => Reserved::Series {
                inductor: *inductor,
            },
            None => Reserved::Conductance(setup.conductance(setup.terminals(&r.nodes))),
        })
        .collect()
}

/// The resistors bound to the fixed pattern; `branch_diagonal(l)` is the slot of inductor
/// `l`'s branch diagonal.
pub fn bind(
    circuit: &Circuit,
    reserved: &[Reserved],
    pattern: &Pattern,
    branch_diagonal: &dyn Fn(usize) -> usize,
) -> Vec<ResistorStamp> {
    (circuit.resistors.iter().zip(reserved))
        .map(|(r, reserved)| ResistorStamp {
            conductance: 1.0 / r.resistance,
            resistance: r.resistance,
            slots: match reserved {
                Reserved::Conductance(ids) => ResistorSlots::Conductance(ids.slots(pattern)),
                Reserved::Series { inductor } => ResistorSlots::Series(branch_diagonal(*inductor)),
            },
        })
        .collect()
}

impl ResistorStamp {
    /// Change the resistance (the caller rebuilds the value arrays).
    pub fn set_resistance(&mut self, ohms: f64) {
        self.conductance = 1.0 / ohms;
        self.resistance = ohms;
    }
}

/// Add every resistor's stamp to the constant values.
pub fn stamp_constant(resistors: &[ResistorStamp], constant: &mut [f64]) {
    for r in resistors {
        match &r.slots {
            ResistorSlots::Conductance(slots) => stamp_conductance(constant, slots, r.conductance),
            ResistorSlots::Series(slot) => constant[*slot] -= r.resistance,
        }
    }
}
