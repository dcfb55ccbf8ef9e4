//! Topology checks on the flat circuit, all near-linear (union-find with path halving and
//! union by size; ground is one extra vertex):
//!
//! - **Loops of voltage sources and inductors** (error): at DC an inductor is a 0 V source,
//!   so any cycle made only of V and L branches fixes a loop voltage twice and makes the MNA
//!   matrix singular. Found as the first V/L edge that joins two already-connected nodes; the
//!   loop is then read off the V/L forest (one breadth-first search).
//! - **Nodes without a DC path to ground** (warning): connectivity over R, L, V, D and
//!   sidiode branches (capacitors and current sources carry no DC path). The engine's GMIN
//!   to ground keeps such nodes defined; nothing is added here.
//! - **Dangling nodes** (warning): a node with only one element terminal on it.
//! - **Runs of more than [`STEP_COUNT_WARNING`] steps** at the largest step (warning): usually
//!   a scale-factor slip in `.tran` (`1t` is 1e12 s), and the run can be stopped with Ctrl-C.
//! - **Sources repeating faster than the breakpoint resolution** (warning, one per source):
//!   the engine cannot step on corners closer than `TranSpec::breakpoint_resolution`, so it
//!   samples such a waveform at its own steps instead.

use super::{Circuit, Node};
use crate::error::{ElabError, Warning};
use std::collections::VecDeque;

/// A `.tran` needing more steps than this, at the largest step, gets a warning.
const STEP_COUNT_WARNING: f64 = 1e8;

/// How many node names a warning lists before "and N more".
const LIST_LIMIT: usize = 10;

struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Join the sets of `a` and `b`; false when they were already one set.
    fn union(&mut self, a: usize, b: usize) -> bool {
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

/// Vertex of a node: its index, ground = `ground`.
fn vertex(node: Node, ground: usize) -> usize {
    node.unwrap_or(ground)
}

/// `locate(element)` gives the `file:line:col` of an element's card.
pub(crate) fn check(
    circuit: &Circuit,
    locate: &dyn Fn(&str) -> Option<String>,
) -> Result<Vec<Warning>, ElabError> {
    check_source_loops(circuit, locate)?;
    let mut warnings = Vec::new();
    warnings.extend(floating_nodes(circuit));
    warnings.extend(dangling_nodes(circuit));
    warnings.extend(unresolvable_sources(circuit, locate));
    warnings.extend(huge_step_count(circuit));
    Ok(warnings)
}

fn check_source_loops(
    circuit: &Circuit,
    locate: &dyn Fn(&str) -> Option<String>,
) -> Result<(), ElabError> {
    let ground = circuit.nodes.len();
    let edges = circuit
        .vsources
        .iter()
        .map(|v| (v.name.as_str(), v.nodes))
        .chain(circuit.inductors.iter().map(|l| (l.name.as_str(), l.nodes)));
    let mut uf = UnionFind::new(ground + 1);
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

fn floating_nodes(circuit: &Circuit) -> Option<Warning> {
    let ground = circuit.nodes.len();
    let mut uf = UnionFind::new(ground + 1);
    let dc_paths = circuit
        .resistors
        .iter()
        .map(|e| e.nodes)
        .chain(circuit.inductors.iter().map(|e| e.nodes))
        .chain(circuit.vsources.iter().map(|e| e.nodes))
        .chain(circuit.diodes.iter().map(|e| e.nodes))
        .chain(circuit.ideal_diodes.iter().map(|e| e.nodes));
    dc_paths.for_each(|[a, b]| {
        uf.union(vertex(a, ground), vertex(b, ground));
    });
    let root = uf.find(ground);
    let floating: Vec<&str> = (0..ground)
        .filter(|&i| uf.find(i) != root)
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

fn dangling_nodes(circuit: &Circuit) -> Option<Warning> {
    let mut degree = vec![0usize; circuit.nodes.len()];
    let terminals = circuit
        .resistors
        .iter()
        .map(|e| e.nodes)
        .chain(circuit.capacitors.iter().map(|e| e.nodes))
        .chain(circuit.inductors.iter().map(|e| e.nodes))
        .chain(circuit.vsources.iter().map(|e| e.nodes))
        .chain(circuit.isources.iter().map(|e| e.nodes))
        .chain(circuit.diodes.iter().map(|e| e.nodes))
        .chain(circuit.ideal_diodes.iter().map(|e| e.nodes));
    // `for_each` walks each list in turn (a `for` loop would re-test the chain per element).
    terminals.for_each(|pair| {
        for i in pair.into_iter().flatten() {
            if let Some(d) = degree.get_mut(i) {
                *d += 1;
            }
        }
    });
    let dangling: Vec<&str> = degree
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
    locate: &dyn Fn(&str) -> Option<String>,
) -> Vec<Warning> {
    let Some(resolution) = circuit.tran.as_ref().map(|t| t.breakpoint_resolution()) else {
        return Vec::new();
    };
    circuit
        .vsources
        .iter()
        .chain(&circuit.isources)
        .filter_map(|s| {
            let period = s.waveform.as_ref()?.repeats_faster_than(resolution)?;
            Some(Warning {
                message: format!(
                    "{} repeats every {period:e} s, faster than the breakpoint resolution \
                     ({resolution:e} s = 5e-5 × the largest step): its corners are not stepped \
                     on and the waveform is only sampled at the time steps (aliased); lower \
                     TMAX in .tran, or check the period's scale factor",
                    s.name
                ),
                location: locate(&s.name),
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
