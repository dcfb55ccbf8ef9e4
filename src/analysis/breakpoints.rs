//! Breakpoints — the corners of the source waveforms, and TSTOP — which the time loop lands
//! on exactly, and which of them restart the integration.
//!
//! SPICE restarts at every breakpoint: order 1 and a first step a tenth of the last, because
//! a state's derivative may jump there, and the trapezoidal rule carried across such a jump
//! keeps its wrong derivative ringing for ever. A corner of a continuous waveform is a jump
//! of its slope only, and it makes a state's derivative jump where the source sets a state's
//! value: a capacitor in a loop of voltage sources and non-inductive elements follows the
//! source, so its current jumps; through a small resistor, a conducting junction (a heart
//! valve between the ventricle and the aortic root) or an inductor too small for the step,
//! the mode is stiff and acts the same. A current source's corner jumps the voltage of an
//! inductor in series with it.
//!
//! A voltage source that feeds the circuit only through *resolved inductors* is different:
//! one of its terminals lies in a resistor island (nodes joined by resistors only, not
//! ground) that the circuit leaves only through inductors, and each of those inductors' modes
//! is resolved by TMAX — its far node held by a capacitance C (ground: infinite) with
//! `L·C ≥ 4·TMAX²` (the L–C resonance turns by at most half a radian a step) and the island's
//! resistance `R ≤ L/(2·TMAX)` (the R–L time constant at least two steps). The source's
//! current is then the inductors' (continuous, with a continuous derivative), and its corners
//! change only the slope of the inductor voltages: every state derivative stays continuous,
//! only second derivatives jump — a series source feeding a vessel's R–L, the arterial deck's
//! wall motion. Such corners are still landed on (a step across one is first-order accurate
//! only), but without a restart: the trapezoidal rule goes on, and its truncation estimate,
//! whose window straddles the corner, chooses the steps.
//!
//! A breakpoint restarts the integration when any source that needs a restart has a corner
//! there (or within the merging gap after it): a current source, any other voltage source,
//! or a waveform whose value jumps anywhere ([`TimeBreaks::is_continuous`]): a behavioural
//! source's breakpoints of time always restart.

use crate::circuit::topology::{Entry, Kind, Topology};
use crate::circuit::{Circuit, Node};
use crate::device::breaks::TimeBreaks;

/// The element values the classification reads, by index into the circuit's lists: the
/// circuit's own, or a system's, which a sweep changes in place.
pub trait ElementValues {
    fn resistance(&self, k: usize) -> f64;
    fn capacitance(&self, k: usize) -> f64;
    fn inductance(&self, k: usize) -> f64;
}

impl ElementValues for Circuit {
    fn resistance(&self, k: usize) -> f64 {
        self.resistors[k].resistance
    }
    fn capacitance(&self, k: usize) -> f64 {
        self.capacitors[k].capacitance
    }
    fn inductance(&self, k: usize) -> f64 {
        self.inductors[k].inductance
    }
}

/// The next breakpoint, and whether the integration restarts there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Breakpoint {
    pub time: f64,
    pub restarts: bool,
}

/// Tracks the next breakpoint over all sources and TSTOP.
pub struct Breakpoints<'c> {
    /// Every source waveform whose corners are landed on, and whether they restart.
    waveforms: Vec<(&'c dyn TimeBreaks, bool)>,
    tstop: f64,
    /// A time to land on besides the corners (see [`Breakpoints::land_on`]).
    landing: Option<f64>,
    min_gap: f64,
}

impl<'c> Breakpoints<'c> {
    /// The breakpoints of `circuit`'s sources up to `tstop` for steps up to `tmax`, its
    /// elements having `values`; corners closer than `min_gap` are merged into one landing.
    /// Without `classify`, every breakpoint restarts the integration.
    pub fn new(
        circuit: &'c Circuit,
        values: &dyn ElementValues,
        tstop: f64,
        tmax: f64,
        min_gap: f64,
        classify: bool,
    ) -> Self {
        let topology = circuit.topology();
        let inductor_fed = match classify {
            true => inductor_fed_sources(circuit, &topology, values, tmax),
            false => vec![false; circuit.vsources.len()],
        };
        let smooth = |e: &Entry| e.kind() == Kind::VoltageSource && inductor_fed[e.element.index];
        // A source repeating faster than `min_gap` would force a landing every `min_gap`, for
        // ever: it is sampled instead (elaboration warns about it).
        let waveforms = (topology.entries.iter())
            .filter_map(|e| e.breaks.map(|w| (w, smooth(e))))
            .filter(|(w, _)| w.repeats_faster_than(min_gap).is_none())
            .map(|(w, smooth)| (w, !(smooth && w.is_continuous())))
            .collect();
        Breakpoints {
            waveforms,
            tstop,
            landing: None,
            min_gap,
        }
    }

    /// Run on past TSTOP, landing on `t` (a breakpoint without restart, beside the
    /// sources' corners).
    pub fn land_on(&mut self, t: f64) {
        self.tstop = f64::INFINITY;
        self.landing = Some(t);
    }

    /// First breakpoint more than `min_gap` after `t` (TSTOP at the latest); it restarts when
    /// a restarting source has a corner there or within `min_gap` after it (merged into it).
    pub fn next_after(&self, t: f64) -> Breakpoint {
        let corners = self
            .waveforms
            .iter()
            .filter_map(|&(w, restarts)| Some((w.next_breakpoint(t + self.min_gap)?, restarts)));
        let landing = self.landing.filter(|&l| l > t + self.min_gap);
        let mut next = Breakpoint {
            time: landing.map_or(self.tstop, |l| l.min(self.tstop)),
            restarts: false,
        };
        let mut first_restart = f64::INFINITY;
        for (corner, restarts) in corners {
            next.time = next.time.min(corner);
            if restarts {
                first_restart = first_restart.min(corner);
            }
        }
        next.restarts = first_restart <= next.time + self.min_gap;
        next
    }
}

/// The largest resistor island searched (nodes) before the source counts as restarting.
const ISLAND_LIMIT: usize = 16;

/// Per voltage source with a waveform: whether it feeds the circuit only through resolved
/// inductors (see the module docs); false for the others (no corners to classify).
fn inductor_fed_sources(
    circuit: &Circuit,
    topology: &Topology,
    values: &dyn ElementValues,
    tmax: f64,
) -> Vec<bool> {
    if circuit.vsources.iter().all(|s| s.waveform.is_none()) {
        return vec![false; circuit.vsources.len()];
    }
    let incidence = Incidence::new(topology);
    let fed = |k: usize, terminal: usize| {
        incidence.feeds_through_resolved_inductors(values, k, terminal, tmax)
    };
    (circuit.vsources.iter().enumerate())
        .map(|(k, s)| {
            s.waveform.is_some()
                && s.nodes
                    .into_iter()
                    .flatten()
                    .any(|terminal| fed(k, terminal))
        })
        .collect()
}

/// A two-terminal element of the circuit, by kind and index.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Element {
    Resistor(usize),
    Capacitor(usize),
    Inductor(usize),
    VoltageSource(usize),
    /// Current sources and junctions: never part of a resistor island.
    Other,
}

/// The elements at each node, with the node at their other end (`None`: ground).
struct Incidence {
    start: Vec<usize>,
    entries: Vec<(Element, Node)>,
}

impl Incidence {
    fn new(topology: &Topology) -> Self {
        let element = |e: &Entry| {
            let k = e.element.index;
            match e.kind() {
                Kind::Resistor => Element::Resistor(k),
                Kind::Capacitor => Element::Capacitor(k),
                Kind::Inductor => Element::Inductor(k),
                Kind::VoltageSource => Element::VoltageSource(k),
                _ => Element::Other,
            }
        };
        // Each terminal meets the element with the node at its other end; a controlling
        // read meets an `Other`, which no resistor island may touch.
        let n = topology.nodes;
        let mut start = vec![0usize; n + 1];
        for e in &topology.entries {
            let uses = e.terminals.iter().flatten().chain(&e.control_nodes);
            uses.for_each(|&v| start[v + 1] += 1);
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut entries = vec![(Element::Other, None); start[n]];
        for e in &topology.entries {
            let [a, b] = e.terminals;
            let meets = [(a, b), (b, a)]
                .into_iter()
                .map(|(here, there)| (here, element(e), there));
            let reads = e
                .control_nodes
                .iter()
                .map(|&v| (Some(v), Element::Other, None));
            for (here, element, there) in meets.chain(reads) {
                if let Some(v) = here {
                    entries[fill[v]] = (element, there);
                    fill[v] += 1;
                }
            }
        }
        Incidence { start, entries }
    }

    fn at(&self, node: usize) -> &[(Element, Node)] {
        &self.entries[self.start[node]..self.start[node + 1]]
    }

    /// Whether voltage source `source`'s `terminal` lies in a resistor island: nodes joined
    /// by resistors only (at most [`ISLAND_LIMIT`], ground not among them), left only through
    /// `source` and inductors, each inductor's mode resolved by TMAX — its far node's
    /// capacitance C (ground: infinite) with `L·C ≥ 4·TMAX²` (the L–C resonance below half a
    /// radian a step) and the island's resistance `R ≤ L/(2·TMAX)` (the R–L time constant
    /// over two steps).
    fn feeds_through_resolved_inductors(
        &self,
        values: &dyn ElementValues,
        source: usize,
        terminal: usize,
        tmax: f64,
    ) -> bool {
        let mut island = vec![terminal];
        let mut resistance = 0.0;
        let mut exits = Vec::new();
        let mut next = 0;
        while let Some(&v) = island.get(next) {
            next += 1;
            for &(element, there) in self.at(v) {
                match element {
                    Element::VoltageSource(k) if k == source => {}
                    Element::Resistor(k) => {
                        let Some(w) = there else { return false };
                        if !island.contains(&w) {
                            if island.len() == ISLAND_LIMIT {
                                return false;
                            }
                            island.push(w);
                            // Each resistor is met from both ends: count it once.
                            resistance += values.resistance(k);
                        }
                    }
                    Element::Inductor(k) => exits.push((k, there)),
                    _ => return false,
                }
            }
        }
        let capacitance_at = |node: Node| match node {
            None => f64::INFINITY,
            Some(w) => self
                .at(w)
                .iter()
                .filter_map(|&(e, _)| match e {
                    Element::Capacitor(k) => Some(values.capacitance(k)),
                    _ => None,
                })
                .sum(),
        };
        let resolved = |&(k, far): &(usize, Node)| {
            let inside = far.is_some_and(|w| island.contains(&w));
            let l = values.inductance(k);
            !inside
                && l * capacitance_at(far) >= 4.0 * tmax * tmax
                && resistance <= l / (2.0 * tmax)
        };
        !exits.is_empty() && exits.iter().all(resolved)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::circuit::{Capacitor, Diode, Inductor, Resistor, Source};
    use crate::device::source::Waveform;

    /// TMAX the test circuits' L–C mode (1/√(LC) = 3.2e4 rad/s) is resolved by.
    const TMAX: f64 = 1e-5;

    fn pwl(points: &[(f64, f64)]) -> Waveform {
        Waveform::pwl(points, None, None).unwrap()
    }

    fn source(name: &str, nodes: [Node; 2], waveform: Option<Waveform>) -> Source {
        Source {
            name: name.into(),
            nodes,
            dc: 0.0,
            waveform,
            ac: None,
        }
    }

    /// v1 (node `in` to ground, a triangle) through r1 (`resistance`) into `mid`, then either
    /// l1 (1 mH) to `out`, held by c1 (1 µF) to ground, or c1 straight from `mid`.
    fn series_circuit(inductor: bool, resistance: f64) -> Circuit {
        let mut c = Circuit {
            nodes: vec!["in".into(), "mid".into(), "out".into()],
            ..Circuit::default()
        };
        let corners = pwl(&[(0.0, 0.0), (1e-3, 1.0), (2e-3, 0.0)]);
        c.vsources
            .push(source("v1", [Some(0), None], Some(corners)));
        c.resistors.push(Resistor {
            name: "r1".into(),
            nodes: [Some(0), Some(1)],
            resistance,
        });
        if inductor {
            c.inductors.push(Inductor {
                name: "l1".into(),
                nodes: [Some(1), Some(2)],
                inductance: 1e-3,
                ic: None,
            });
        }
        c.capacitors.push(Capacitor {
            name: "c1".into(),
            nodes: [Some(if inductor { 2 } else { 1 }), None],
            capacitance: 1e-6,
            ic: None,
        });
        c
    }

    fn first_breakpoint(c: &Circuit, tmax: f64) -> Breakpoint {
        Breakpoints::new(c, c, 1.0, tmax, 1e-9, true).next_after(0.0)
    }

    #[test]
    fn a_source_feeding_a_resolved_inductor_does_not_restart() {
        let fed = series_circuit(true, 1.0);
        assert_eq!(
            inductor_fed_sources(&fed, &fed.topology(), &fed, TMAX),
            vec![true]
        );
        let first = first_breakpoint(&fed, TMAX);
        assert_eq!((first.time, first.restarts), (1e-3, false));
    }

    #[test]
    fn sources_in_rc_loops_or_before_unresolved_modes_restart() {
        // A capacitor in the source's loop: its current follows the source's slope.
        assert!(first_breakpoint(&series_circuit(false, 1.0), TMAX).restarts);
        // The L–C resonance turns by 3.2 radians a step of 1e-4.
        assert!(first_breakpoint(&series_circuit(true, 1.0), 1e-4).restarts);
        // R–L time constant 1 µs, a tenth of TMAX.
        assert!(first_breakpoint(&series_circuit(true, 1e3), TMAX).restarts);
        // An inductor into a node held by nothing but a junction and a resistor (stiff).
        let mut unheld = series_circuit(true, 1.0);
        unheld.capacitors.clear();
        unheld.resistors.push(Resistor {
            name: "r2".into(),
            nodes: [Some(2), None],
            resistance: 1e3,
        });
        unheld.diodes.push(Diode {
            name: "d1".into(),
            nodes: [Some(2), None],
            model: 0,
            area: 1.0,
            off: false,
            ic: None,
        });
        assert!(first_breakpoint(&unheld, TMAX).restarts);
    }

    /// The circuit's values but for one resistance, as a sweep changes a system's.
    struct Swept<'a>(&'a Circuit, f64);

    impl ElementValues for Swept<'_> {
        fn resistance(&self, _: usize) -> f64 {
            self.1
        }
        fn capacitance(&self, k: usize) -> f64 {
            self.0.capacitance(k)
        }
        fn inductance(&self, k: usize) -> f64 {
            self.0.inductance(k)
        }
    }

    #[test]
    fn the_values_given_decide_not_the_circuits() {
        let fed = series_circuit(true, 1.0);
        let at = |r| Breakpoints::new(&fed, &Swept(&fed, r), 1.0, TMAX, 1e-9, true).next_after(0.0);
        assert!(!at(1.0).restarts);
        assert!(at(1e3).restarts);
    }

    #[test]
    fn an_inductor_to_ground_is_held_by_ground() {
        let mut to_ground = series_circuit(true, 1.0);
        to_ground.capacitors.clear();
        to_ground.inductors[0].nodes = [Some(1), None];
        assert!(!first_breakpoint(&to_ground, TMAX).restarts);
    }

    #[test]
    fn a_value_jump_restarts_even_through_an_inductor() {
        let mut c = series_circuit(true, 1.0);
        c.vsources[0].waveform = Some(pwl(&[(0.0, 0.0), (1e-3, 0.0), (1e-3, 1.0)]));
        assert!(first_breakpoint(&c, TMAX).restarts);
    }

    #[test]
    fn a_restarting_corner_merged_into_a_smooth_one_restarts_it() {
        let mut c = series_circuit(true, 1.0);
        // A current source with a corner just after v1's first one (within min_gap).
        c.isources.push(source(
            "i1",
            [Some(2), None],
            Some(pwl(&[(0.0, 0.0), (1e-3 + 1e-10, 1e-6)])),
        ));
        let next = first_breakpoint(&c, TMAX);
        assert_eq!((next.time, next.restarts), (1e-3, true));
        // Further away it is a breakpoint of its own.
        c.isources[0].waveform = Some(pwl(&[(0.0, 0.0), (1.5e-3, 1e-6)]));
        let breakpoints = Breakpoints::new(&c, &c, 1.0, TMAX, 1e-9, true);
        let first = breakpoints.next_after(0.0);
        assert_eq!((first.time, first.restarts), (1e-3, false));
        let second = breakpoints.next_after(first.time);
        assert_eq!((second.time, second.restarts), (1.5e-3, true));
    }

    #[test]
    fn tstop_is_the_last_breakpoint() {
        let c = series_circuit(true, 1.0);
        let next = Breakpoints::new(&c, &c, 1.5e-3, TMAX, 1e-9, true).next_after(1e-3);
        assert_eq!((next.time, next.restarts), (1.5e-3, false));
    }
}
