//! The linear storage elements — capacitors and inductors — as compact per-element arrays
//! (structure of arrays), with the per-step passes over them.
//!
//! A capacitor's state is its charge `q = C·(v_a − v_b)`, an inductor's its flux `φ = L·i`
//! (`i` its branch unknown); the derivative at a new time point is `a0·s + hist`
//! ([`integrate`](super::integrate)), and a capacitor's companion puts `−hist` at `a` and
//! `+hist` at `b` on the right-hand side (the inductor's is the branch elimination's,
//! [`elimination`](super::elimination)).
//!
//! These passes run once per time point over every element, and on a large circuit each
//! streams megabytes from memory, so their cost is set by the bytes they read: terminals
//! are `u32` unknown indices, values sit in their own `Vec<f64>` (16 bytes a capacitor,
//! 12 an inductor), and the stamp slots, read only when element values change, are kept
//! apart. The state and its derivative are written in one pass.

use super::system::{stamp_conductance, ConductanceSlots};

/// An unknown index as stored in the compact arrays. The system checks once that every
/// index (ground included) fits in `u32`.
#[inline(always)]
pub(super) fn compact(i: usize) -> u32 {
    debug_assert!(u32::try_from(i).is_ok());
    i as u32
}

/// Every capacitor of the system.
#[derive(Debug, Clone, Default)]
pub struct Capacitors {
    /// Terminals `[a, b]` as unknown indices (ground = the system size).
    terminals: Vec<[u32; 2]>,
    /// Capacitances, F.
    capacitance: Vec<f64>,
    /// Slots of each a0-proportional conductance stamp.
    slots: Vec<ConductanceSlots>,
}

impl Capacitors {
    pub fn push(&mut self, a: usize, b: usize, capacitance: f64, slots: ConductanceSlots) {
        self.terminals.push([compact(a), compact(b)]);
        self.capacitance.push(capacitance);
        self.slots.push(slots);
    }

    pub fn len(&self) -> usize {
        self.capacitance.len()
    }

    pub fn is_empty(&self) -> bool {
        self.capacitance.is_empty()
    }

    /// Capacitance of capacitor `k`, F.
    pub fn capacitance(&self, k: usize) -> f64 {
        self.capacitance[k]
    }

    pub fn set_capacitance(&mut self, k: usize, farads: f64) {
        self.capacitance[k] = farads;
    }

    /// Add each capacitor's `C` to its conductance stamp in the a0-proportional values.
    pub fn stamp_reactive(&self, reactive: &mut [f64]) {
        for (slots, &c) in self.slots.iter().zip(&self.capacitance) {
            stamp_conductance(reactive, slots, c);
        }
    }

    /// Charges at solution `x` into `s`, derivatives `a0·q + hist` into `d` (`history`
    /// one entry per capacitor).
    pub fn states(&self, x: &[f64], a0: f64, history: &[f64], s: &mut [f64], d: &mut [f64]) {
        let each = self.terminals.iter().zip(&self.capacitance).zip(history);
        for ((([a, b], &c), &hist), (s, d)) in each.zip(s.iter_mut().zip(d)) {
            let q = c * (x[*a as usize] - x[*b as usize]);
            *s = q;
            *d = a0 * q + hist;
        }
    }

    /// The companions' history currents on the right-hand side: `−hist` at `a`, `+hist` at
    /// `b`. Ground terminals (`ground`, the system size) are skipped rather than accumulated
    /// into the sink entry: that would be one long chain of dependent additions, a capacitor
    /// after the other.
    pub fn history_currents(&self, history: &[f64], ground: usize, rhs: &mut [f64]) {
        let ground = compact(ground);
        for (&[a, b], &h) in self.terminals.iter().zip(history) {
            if a != ground {
                rhs[a as usize] -= h;
            }
            if b != ground {
                rhs[b as usize] += h;
            }
        }
    }
}

/// Every inductor of the system.
#[derive(Debug, Clone, Default)]
pub struct Inductors {
    /// Branch unknown of each inductor.
    branch: Vec<u32>,
    /// Inductances, H.
    inductance: Vec<f64>,
    /// Slot of the `−L` entry on each branch row's diagonal.
    slot: Vec<usize>,
}

impl Inductors {
    pub fn push(&mut self, branch: usize, inductance: f64, slot: usize) {
        self.branch.push(compact(branch));
        self.inductance.push(inductance);
        self.slot.push(slot);
    }

    pub fn len(&self) -> usize {
        self.inductance.len()
    }

    pub fn is_empty(&self) -> bool {
        self.inductance.is_empty()
    }

    /// Branch unknown of inductor `k`.
    pub fn branch(&self, k: usize) -> usize {
        self.branch[k] as usize
    }

    /// Inductance of inductor `k`, H.
    pub fn inductance(&self, k: usize) -> f64 {
        self.inductance[k]
    }

    pub fn set_inductance(&mut self, k: usize, henries: f64) {
        self.inductance[k] = henries;
    }

    /// Add each inductor's `−L` to its branch diagonal in the a0-proportional values.
    pub fn stamp_reactive(&self, reactive: &mut [f64]) {
        for (&slot, &l) in self.slot.iter().zip(&self.inductance) {
            reactive[slot] -= l;
        }
    }

    /// The companion's history on each branch row, `v_a − v_b − a0·L·i = hist` (`history`
    /// one entry per inductor), when the branch rows stay in the matrix.
    pub fn history_rhs(&self, history: &[f64], rhs: &mut [f64]) {
        for (&j, &hist) in self.branch.iter().zip(history) {
            rhs[j as usize] = hist;
        }
    }

    /// Fluxes at solution `x` into `s`, derivatives `a0·φ + hist` into `d` (`history` one
    /// entry per inductor).
    pub fn states(&self, x: &[f64], a0: f64, history: &[f64], s: &mut [f64], d: &mut [f64]) {
        let each = self.branch.iter().zip(&self.inductance).zip(history);
        for (((&j, &l), &hist), (s, d)) in each.zip(s.iter_mut().zip(d)) {
            let phi = l * x[j as usize];
            *s = phi;
            *d = a0 * phi + hist;
        }
    }
}
