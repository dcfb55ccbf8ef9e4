//! Series R–L nodes taken out of the matrix: a node touched by exactly one resistor and one
//! inductor (and nothing else) carries the inductor's current through the resistor, so its
//! voltage follows from its neighbours and need not be solved for.
//!
//! ```text
//!   a ──R── m ──L── b        i: the inductor's branch current (a → b)
//!   v_a − v_b = (R + a0·L)·i + hist          (the branch row, m gone)
//!   v_m = v_a − R·i                          (restored after each solve)
//! ```
//!
//! The inductor's branch row then stamps at `a` instead of `m`, with `−R` added to its
//! diagonal (`−a0·L`); the resistor stamps nothing else. Node `m` keeps its unknown (output
//! vectors and unknown numbers stay as they are) with a lone unit diagonal, decoupled from
//! the rest, and its voltage is written after every solve. Each arterial segment has such a
//! node, as has every section of an RLC ladder: 135 of the arterial deck's 464 unknowns and
//! a third of a ladder's drop out of the coupled system.
//!
//! When `m` is the inductor's second terminal (`b ──L── m ──R── a`) the branch current
//! flows from `m` into the resistor the other way: `v_m = v_a + R·i`, and the branch row
//! is the same with `a` in `m`'s place.

use crate::circuit::topology::{Kind, Topology};
use crate::circuit::{Circuit, Node};

/// One eliminated node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeriesNode {
    /// The eliminated node (its unknown index).
    pub node: usize,
    /// The resistor's other terminal (unknown index; ground = the system size).
    pub across: usize,
    /// Index into `circuit.resistors`.
    pub resistor: usize,
    /// Index into `circuit.inductors`.
    pub inductor: usize,
    /// Whether `node` is the inductor's first terminal (`v_m = v_a − R·i`; else `+ R·i`).
    pub inductor_starts_here: bool,
}

/// The nodes to eliminate: each touched by one resistor and one inductor terminal only,
/// not in `keep` (nodes with `.ic`, or without a DC path, which get GMIN), the resistor's
/// and the inductor's other terminals distinct, each resistor and inductor used once.
/// `ground` is the unknown index of ground (the system size).
pub fn find(
    circuit: &Circuit,
    topology: &Topology,
    keep: &[usize],
    ground: usize,
) -> Vec<SeriesNode> {
    let n = circuit.nodes.len();
    // Every use of a node counts, controlling reads included: a node whose voltage some
    // stamp reads must stay an unknown.
    let touches = topology.node_uses();
    let at = |kind: Kind| {
        let mut found = vec![None; n];
        for e in topology.of_kind(kind) {
            e.terminals
                .iter()
                .flatten()
                .for_each(|&m| found[m] = Some(e.element.index));
        }
        found
    };
    let (resistor_at, inductor_at) = (at(Kind::Resistor), at(Kind::Inductor));
    let c = circuit;
    let mut kept = vec![false; n];
    keep.iter()
        .filter(|&&m| m < n)
        .for_each(|&m| kept[m] = true);
    c.initial_conditions
        .iter()
        .filter(|(m, _)| *m < n)
        .for_each(|&(m, _)| kept[m] = true);
    let mut resistor_used = vec![false; c.resistors.len()];
    let mut inductor_used = vec![false; c.inductors.len()];
    let other = |nodes: &[Node; 2], m: usize| {
        let [p, q] = nodes.map(|x| x.unwrap_or(ground));
        if p == m {
            q
        } else {
            p
        }
    };
    let mut found = Vec::new();
    for m in 0..n {
        let (Some(r), Some(l)) = (resistor_at[m], inductor_at[m]) else {
            continue;
        };
        if touches[m] != 2 || kept[m] || resistor_used[r] || inductor_used[l] {
            continue;
        }
        let (rn, ln) = (&c.resistors[r].nodes, &c.inductors[l].nodes);
        let (across, far) = (other(rn, m), other(ln, m));
        if across == m || far == m || across == far {
            continue;
        }
        resistor_used[r] = true;
        inductor_used[l] = true;
        found.push(SeriesNode {
            node: m,
            across,
            resistor: r,
            inductor: l,
            inductor_starts_here: ln[0] == Some(m),
        });
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::circuit::{Capacitor, Inductor, Resistor};

    fn r(a: Node, b: Node) -> Resistor {
        Resistor {
            name: "r".into(),
            nodes: [a, b],
            resistance: 1.0,
        }
    }

    fn l(a: Node, b: Node) -> Inductor {
        Inductor {
            name: "l".into(),
            nodes: [a, b],
            inductance: 1e-3,
            ic: None,
        }
    }

    /// 0 ─R0─ 1 ─L0─ 2 ─R1─ 3 ─L1─ 4, C at 3, R2 from 4 to ground.
    fn chain() -> Circuit {
        Circuit {
            nodes: (0..5).map(|i| format!("n{i}")).collect(),
            resistors: vec![r(Some(0), Some(1)), r(Some(2), Some(3)), r(Some(4), None)],
            inductors: vec![l(Some(1), Some(2)), l(Some(3), Some(4))],
            capacitors: vec![Capacitor {
                name: "c".into(),
                nodes: [Some(3), None],
                capacitance: 1e-6,
                ic: None,
            }],
            ..Circuit::default()
        }
    }

    #[test]
    fn finds_the_lone_series_nodes_only() {
        let c = chain();
        let ground = 7;
        // Node 1: R0 and L0 only. Node 2: L0 and R1, but L0 is taken. Node 3 has the
        // capacitor. Node 4: L1 and R2 (L1 written 3 → 4, so 4 is its second terminal).
        let found = find(&c, &c.topology(), &[], ground);
        let expect = vec![
            SeriesNode {
                node: 1,
                across: 0,
                resistor: 0,
                inductor: 0,
                inductor_starts_here: true,
            },
            SeriesNode {
                node: 4,
                across: ground,
                resistor: 2,
                inductor: 1,
                inductor_starts_here: false,
            },
        ];
        assert_eq!(found, expect);
    }

    #[test]
    fn kept_and_ic_nodes_stay() {
        let mut c = chain();
        assert_eq!(
            find(&c, &c.topology(), &[1], 7).len(),
            2,
            "node 2 takes over L0 when 1 is kept"
        );
        assert_eq!(find(&c, &c.topology(), &[1], 7)[0].node, 2);
        c.initial_conditions = vec![(1, 0.5), (2, 0.5), (4, 0.0)];
        assert!(find(&c, &c.topology(), &[], 7).is_empty());
    }
}
