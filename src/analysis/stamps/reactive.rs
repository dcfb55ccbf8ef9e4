//! Capacitors and inductors: their companion stamps, set up into the compact arrays of
//! [`crate::analysis::storage`].
//!
//! A capacitor reserves an `a0·C` conductance between its terminals. An inductor is a branch
//! `j` with its incidence and `−a0·L` on the branch diagonal (`v_a − v_b − a0·L·i = hist`);
//! when the node it shares with a series resistor is eliminated ([`crate::analysis::series`]),
//! the branch stamps at the resistor's far terminal instead and the node keeps a lone unit
//! diagonal. Each inductor also reserves the conductance stamp between its (possibly moved)
//! terminals that the transient's branch elimination ([`crate::analysis::elimination`])
//! writes its companion `1/(R + a0·L)` into.

use super::{ConductanceIds, Setup, Terminals};
use crate::analysis::elimination::BranchSpec;
use crate::analysis::series::SeriesNode;
use crate::analysis::storage::{Capacitors, Inductors};
use crate::circuit::Circuit;
use crate::mna::{EntryId, Pattern};

/// Reserve every capacitor's companion conductance.
pub fn reserve_capacitors(
    circuit: &Circuit,
    setup: &mut Setup,
) -> Vec<(Terminals, ConductanceIds)> {
    (circuit.capacitors.iter())
        .map(|c| {
            let t = setup.terminals(&c.nodes);
            (t, setup.conductance(t))
        })
        .collect()
}

pub fn bind_capacitors(
    circuit: &Circuit,
    reserved: &[(Terminals, ConductanceIds)],
    pattern: &Pattern,
) -> Capacitors {
    let mut capacitors = Capacitors::default();
    for (c, (t, ids)) in circuit.capacitors.iter().zip(reserved) {
        capacitors.push(t.a, t.b, c.capacitance, ids.slots(pattern));
    }
    capacitors
}

/// An inductor's reserved positions.
pub struct ReservedInductor {
    /// Its terminals as stamped (a series node replaced by the resistor's far end).
    terminals: Terminals,
    branch: usize,
    diagonal: EntryId,
    companion: ConductanceIds,
}

/// Set up every inductor: inductor `k` is branch `first_branch + k`; `series_node[k]` is
/// the eliminated node it shares with a resistor, if any.
pub fn reserve_inductors(
    circuit: &Circuit,
    first_branch: usize,
    series_node: &[Option<&SeriesNode>],
    setup: &mut Setup,
) -> Vec<ReservedInductor> {
    (circuit.inductors.iter().zip(series_node).enumerate())
        .map(|(k, (l, series))| {
            let mut t = setup.terminals(&l.nodes);
            if let Some(s) = series {
                match s.inductor_starts_here {
                    true => t.a = s.across,
                    false => t.b = s.across,
                }
                setup.constant(s.node, s.node, 1.0);
            }
            let j = first_branch + k;
            setup.incidence(t, j);
            let companion = setup.conductance(t);
            ReservedInductor {
                terminals: t,
                branch: j,
                diagonal: setup.builder.entry(j, j),
                companion,
            }
        })
        .collect()
}

/// The slot of each inductor's branch diagonal.
pub fn branch_diagonals(reserved: &[ReservedInductor], pattern: &Pattern) -> Vec<usize> {
    reserved.iter().map(|r| pattern.slot(r.diagonal)).collect()
}

pub fn bind_inductors(
    circuit: &Circuit,
    reserved: &[ReservedInductor],
    pattern: &Pattern,
) -> Inductors {
    let mut inductors = Inductors::default();
    for (l, r) in circuit.inductors.iter().zip(reserved) {
        inductors.push(r.branch, l.inductance, pattern.slot(r.diagonal));
    }
    inductors
}

/// What the transient's branch elimination needs of each inductor.
pub fn elimination_specs(reserved: &[ReservedInductor], pattern: &Pattern) -> Vec<BranchSpec> {
    (reserved.iter())
        .map(|r| BranchSpec {
            branch: r.branch,
            a: r.terminals.a,
            b: r.terminals.b,
            diagonal: pattern.slot(r.diagonal),
            slots: r.companion.slots(pattern),
        })
        .collect()
}
