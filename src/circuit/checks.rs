//! Topology checks on the flat circuit, read off its topology view
//! ([`super::topology`]), all near-linear (union-find; ground is one extra vertex):
//!
//! - **Loops of voltage-defining elements** (error): voltage sources, controlled voltage
//!   sources and inductors (at DC a 0 V source) each fix the voltage between their
//!   terminals, so any cycle made only of them fixes a loop voltage twice and makes the MNA
//!   matrix singular. Found as the first such edge that joins two already-connected nodes;
//!   the loop is then read off the forest of the others (one breadth-first search).
//! - **Nodes without a DC path to ground** (warning): connectivity over the elements that
//!   conduct or fix a voltage at DC (capacitors, current sources and controls carry no DC
//!   path). The engine's GMIN to ground keeps such nodes defined; nothing is added here.
//! - **Dangling nodes** (warning): a node with only one use (an element terminal, or a
//!   controlled element reading its voltage).
//! - **Runs of more than [`STEP_COUNT_WARNING`] steps** at the largest step (warning): usually
//!   a scale-factor slip in `.tran` (`1t` is 1e12 s), and the run can be stopped with Ctrl-C.
//! - **Sources repeating faster than the breakpoint resolution** (warning, one per source):
//!   the engine cannot step on corners closer than `TranSpec::breakpoint_resolution`, so it
//!   samples such a waveform at its own steps instead.

use super::topology::{Dc, DisjointSets, Topology};
use super::{Circuit, Node};
use crate::error::{ElabError, Warning};
use std::collections::VecDeque;

/// A `.tran` needing more steps than this, at the largest step, gets a warning.
const STEP_COUNT_WARNING: f64 = 1e8;

/// How many node names a warning lists before "and N more".
const LIST_LIMIT: usize = 10;

/// Vertex of a node: its index, ground = `ground`.
fn vertex(node: Node, ground: usize) -> usize {
    node.unwrap_or(ground)
}

/// `locate(element)` gives the `file:line:col` of an element's card.
pub(crate) fn check(
    circuit: &Circuit,
    locate: &dyn Fn(&str) -> Option<String>,
) -> Result<Vec<Warning>, ElabError> {
    let topology = circuit.topology();
    check_source_loops(&topology, locate)?;
    let mut warnings = Vec::new();
    warnings.extend(floating_nodes(circuit, &topology));
    warnings.extend(dangling_nodes(circuit, &topology));
    warnings.extend(unresolvable_sources(circuit, &topology, locate));
    warnings.extend(huge_step_count(circuit));
    Ok(warnings)
}

fn check_source_loops(
    topology: &Topology,
    locate: &dyn Fn(&str) -> Option<String>,
) -> Result<(), ElabError> {
    let ground = topology.nodes;
    let edges = (topology.entries.iter())
        .filter(|e| e.kind().dc() == Dc::FixesVoltage)
        .map(|e| (e.name, e.terminals));
    let mut uf = DisjointSets::new(ground + 1);
    let mut forest: Vec<(usize, usize, &str)> = Vec::new();
    for (name, [a, b]) in edges {
        let (a, b) = (vertex(a, ground), vertex(b, ground));
        if uf.union(a, b) {
            forest.push((a, b, name));
            continue;
        }
        let mut names = path_in_forest(&forest, ground + 1, a, b);
        names.push(name);
        let message = if names.len() == 1 {
            format!("{name} is shorted: both of its terminals are on the same node")
        } else {
            format!(
                "loop of voltage sources and/or inductors: {} (at DC this loop has no \
                 resistance, so its currents are undetermined; add a series resistance)",
                names.join(" -> ")
            )
        };
        return Err(ElabError {
            message,
            location: locate(name),
        });
    }
    Ok(())
}

/// Element names on the path from `from` to `to` in a forest of edges.
fn path_in_forest<'n>(
    forest: &[(usize, usize, &'n str)],
    vertices: usize,
    from: usize,
    to: usize,
) -> Vec<&'n str> {
    if from == to {
        return Vec::new();
    }
    let mut adjacency: Vec<Vec<(usize, usize)>> = vec![Vec::new(); vertices];
    for (i, &(a, b, _)) in forest.iter().enumerate() {
        adjacency[a].push((b, i));
        adjacency[b].push((a, i));
    }
    // came_from[v] = edge used to reach v.
    let mut came_from: Vec<Option<usize>> = vec![None; vertices];
    let mut seen = vec![false; vertices];
    seen[from] = true;
    let mut queue = VecDeque::from([from]);
    while let Some(v) = queue.pop_front() {
        if v == to {
            break;
        }
        for &(w, e) in &adjacency[v] {
            if !seen[w] {
                seen[w] = true;
                came_from[w] = Some(e);
                queue.push_back(w);
            }
        }
    }
    let mut names = Vec::new();
    let mut v = to;
    while let Some(e) = came_from[v] {
        let (a, b, name) = forest[e];
        names.push(name);
        v = if a == v { b } else { a };
    }
    names.reverse();
    names
}

fn listed(names: &[&str]) -> String {
    let shown = names
        .iter()
        .take(LIST_LIMIT)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > LIST_LIMIT {
        format!("{shown} and {} more", names.len() - LIST_LIMIT)
    } else {
        shown
    }
}

fn floating_nodes(circuit: &Circuit, topology: &Topology) -> Option<Warning> {
    let floating: Vec<&str> = (topology.nodes_without_dc_path().into_iter())
        .filter_map(|i| circuit.nodes.get(i).map(String::as_str))
        .collect();
    if floating.is_empty() {
        return None;
    }
    Some(Warning {
        message: format!(
            "{} node(s) have no DC path to ground (only capacitors or current sources lead \
             there): {}; GMIN ({:e} S) to ground keeps them defined",
            floating.len(),
            listed(&floating),
            circuit.options.gmin
        ),
        location: None,
    })
}

fn dangling_nodes(circuit: &Circuit, topology: &Topology) -> Option<Warning> {
    let dangling: Vec<&str> = (topology.node_uses())
        .iter()
        .zip(&circuit.nodes)
        .filter(|(&d, _)| d == 1)
        .map(|(_, n)| n.as_str())
        .collect();
    if dangling.is_empty() {
        return None;
    }
    Some(Warning {
        message: format!(
            "{} node(s) have only one element connected (dangling): {}",
            dangling.len(),
            listed(&dangling)
        ),
        location: None,
    })
}

fn unresolvable_sources(
    circuit: &Circuit,
    topology: &Topology,
    locate: &dyn Fn(&str) -> Option<String>,
) -> Vec<Warning> {
    let Some(resolution) = circuit.tran.as_ref().map(|t| t.breakpoint_resolution()) else {
        return Vec::new();
    };
    (topology.entries.iter())
        .filter_map(|s| {
            let period = s.breaks?.repeats_faster_than(resolution)?;
            Some(Warning {
                message: format!(
                    "{} repeats every {period:e} s, faster than the breakpoint resolution \
                     ({resolution:e} s = 5e-5 × the largest step): its corners are not stepped \
                     on and the waveform is only sampled at the time steps (aliased); lower \
                     TMAX in .tran, or check the period's scale factor",
                    s.name
                ),
                location: locate(s.name),
            })
        })
        .collect()
}

fn huge_step_count(circuit: &Circuit) -> Option<Warning> {
    let tran = circuit.tran.as_ref()?;
    let steps = (tran.tstop - tran.tstart) / tran.max_step();
    (steps > STEP_COUNT_WARNING).then(|| Warning {
        message: format!(
            ".tran to {:e} s with a largest step of {:e} s takes at least {steps:.1e} \
             steps: check the scale factors (Ctrl-C stops the run and keeps what it computed)",
            tran.tstop,
            tran.max_step()
        ),
        location: None,
    })
}
