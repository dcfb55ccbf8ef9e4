//! The elaborated circuit: flat, evaluated, ready to simulate.
//!
//! Elaboration (`elaborate`) turns a parsed [`Deck`](crate::parse::ast::Deck) into a
//! [`Circuit`]: parameters evaluated, subcircuits flattened (internal nodes `x1.node`,
//! elements `r.x1.r1`, as ngspice names them), names lowercased, models resolved with their
//! defaults, and the deck checked (duplicates, unknown models, floating nodes, source loops).
//! Nodes are numbered 0.. in order of first appearance; ground (`0`, `gnd`) is `None`.

pub mod analyses;
mod checks;
mod conditional;
mod controlled;
mod devices;
mod diag;
mod directives;
pub mod elaborate;
mod funcs;
mod models;
mod names;
mod nodes;
mod params;
mod resistor_model;
mod sources;
mod subckt;
pub mod topology;

use crate::device::breaks::{TimeBreaks, TimeEvents};
use crate::device::diode::DiodeModel;
use crate::device::sidiode::SidiodeModel;
use crate::device::source::Waveform;
use topology::{Control, Device, ElementRef, Kind};

/// A circuit node: `None` is ground, `Some(i)` indexes [`Circuit::nodes`].
pub type Node = Option<usize>;

#[derive(Debug, Clone, PartialEq)]
pub struct Resistor {
    pub name: String,
    pub nodes: [Node; 2],
    /// Ohms, nonzero (negative: a negative resistance, as ngspice allows).
    pub resistance: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Capacitor {
    pub name: String,
    pub nodes: [Node; 2],
    /// Farads, > 0.
    pub capacitance: f64,
    /// Initial voltage v(n+) − v(n−), used with UIC.
    pub ic: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Inductor {
    pub name: String,
    pub nodes: [Node; 2],
    /// Henries, > 0.
    pub inductance: f64,
    /// Initial current n+ → n−, used with UIC.
    pub ic: Option<f64>,
}

/// Independent V or I source. Current is positive flowing from n+ through the source to n−.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    pub name: String,
    pub nodes: [Node; 2],
    /// Value for `.op`: the `DC` value; when absent, the waveform's value at t = 0 (as
    /// ngspice 39.3 does); 0 when neither is given.
    pub dc: f64,
    /// Transient waveform; `None` means constant `dc`. The transient operating point uses
    /// the waveform's value at t = 0.
    pub waveform: Option<Waveform>,
    /// `AC mag [phase]`: the excitation of the small-signal analysis (none: 0).
    pub ac: Option<AcValue>,
}

/// A source's small-signal excitation `magnitude · e^{j·phase}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcValue {
    pub magnitude: f64,
    pub phase_degrees: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Diode {
    pub name: String,
    /// [anode, cathode]
    pub nodes: [Node; 2],
    /// Index into [`Circuit::diode_models`].
    pub model: usize,
    pub area: f64,
    pub off: bool,
    pub ic: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct IdealDiode {
    pub name: String,
    /// [anode, cathode]
    pub nodes: [Node; 2],
    /// Index into [`Circuit::sidiode_models`].
    pub model: usize,
}

/// `E n+ n- nc+ nc- gain` (voltage output) and `G n+ n- nc+ nc- gm` (current output): the
/// output is `gain · (v(nc+) − v(nc−))`.
#[derive(Debug, Clone, PartialEq)]
pub struct VoltageControlled {
    pub name: String,
    pub nodes: [Node; 2],
    pub control: [Node; 2],
    pub gain: f64,
}

/// `F n+ n- Vctrl gain` (current output) and `H n+ n- Vctrl r` (voltage output): the output
/// is `gain · i(Vctrl)`, `Vctrl` any element that owns a branch current
/// ([`topology::Kind::owns_branch`]) other than an inductor.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentControlled {
    pub name: String,
    pub nodes: [Node; 2],
    pub source: ElementRef,
    pub gain: f64,
}

/// What a controlled or behavioural source drives.
pub use crate::parse::ast::ControlledOutput as Output;

/// `B n+ n- V=expr` / `I=expr`: a voltage across its nodes (a branch of its own) or a current
/// from n+ through it to n−, the value of a compiled expression of `time` and of the
/// unknowns in `controls`.
#[derive(Debug, Clone, PartialEq)]
pub struct Behavioural {
    pub name: String,
    pub nodes: [Node; 2],
    pub output: Output,
    pub program: crate::expr::Program,
    /// What each control slot of `program` reads: a node voltage (ground reads 0) or a
    /// branch current.
    pub controls: Vec<topology::Control>,
    /// Where the value has corners or jumps in time alone.
    pub events: TimeEvents,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Trapezoidal,
    Gear,
}

/// `.options` values, ngspice 39.3 defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    pub reltol: f64,
    pub abstol: f64,
    pub vntol: f64,
    pub chgtol: f64,
    pub trtol: f64,
    pub gmin: f64,
    /// DC iteration limit.
    pub itl1: usize,
    /// Transient per-timepoint iteration limit.
    pub itl4: usize,
    pub method: Method,
    pub maxord: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            reltol: 1e-3,
            abstol: 1e-12,
            vntol: 1e-6,
            chgtol: 1e-14,
            trtol: 7.0,
            gmin: 1e-12,
            itl1: 100,
            itl4: 10,
            method: Method::Trapezoidal,
            maxord: 2,
        }
    }
}

/// `.tran TSTEP TSTOP [TSTART [TMAX]] [UIC]`, evaluated. `tmax` is resolved by
/// [`TranSpec::max_step`] (default min(TSTEP, (TSTOP−TSTART)/50)) when `None`.
#[derive(Debug, Clone, PartialEq)]
pub struct TranSpec {
    pub tstep: f64,
    pub tstop: f64,
    pub tstart: f64,
    pub tmax: Option<f64>,
    pub uic: bool,
}

impl TranSpec {
    /// The largest time step: TMAX when given, else min(TSTEP, (TSTOP − TSTART)/50).
    pub fn max_step(&self) -> f64 {
        self.tmax
            .filter(|&m| m > 0.0)
            .unwrap_or_else(|| self.tstep.min((self.tstop - self.tstart) / 50.0))
    }

    /// Source corners closer together than this (5e-5 × the largest step) are merged into
    /// one step; a source that repeats faster than this has its corners ignored.
    pub fn breakpoint_resolution(&self) -> f64 {
        5e-5 * self.max_step()
    }
}

/// A flat, evaluated circuit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Circuit {
    pub title: String,
    /// Node names, lowercase, index = node number.
    pub nodes: Vec<String>,
    pub resistors: Vec<Resistor>,
    pub capacitors: Vec<Capacitor>,
    pub inductors: Vec<Inductor>,
    pub vsources: Vec<Source>,
    pub isources: Vec<Source>,
    pub diodes: Vec<Diode>,
    pub diode_models: Vec<(String, DiodeModel)>,
    pub ideal_diodes: Vec<IdealDiode>,
    pub sidiode_models: Vec<(String, SidiodeModel)>,
    /// `E` elements.
    pub vcvs: Vec<VoltageControlled>,
    /// `G` elements.
    pub vccs: Vec<VoltageControlled>,
    /// `F` elements.
    pub cccs: Vec<CurrentControlled>,
    /// `H` elements.
    pub ccvs: Vec<CurrentControlled>,
    /// `B` elements (and `E`/`G` with `VALUE=`).
    pub behavioural: Vec<Behavioural>,
    pub options: SimOptions,
    pub tran: Option<TranSpec>,
    /// `.op` present.
    pub op: bool,
    /// The `.ac`, `.dc`, `.op` and `.tran` analyses, in the order ngspice runs them
    /// ([`analyses::Analysis`]).
    pub analyses: Vec<analyses::Analysis>,
    /// The `.meas` cards, in deck order, checked against the vectors the analyses write.
    pub measures: Vec<analyses::Measure>,
    /// `.ic v(node)=value`
    pub initial_conditions: Vec<(usize, f64)>,
    /// Vectors to keep (`.save`), lowercase like `v(n1)`, `i(v1)`; empty = all.
    pub saves: Vec<String>,
    /// Vectors requested by `.print tran`, same form as `saves` (they do not limit what is
    /// saved, as in ngspice).
    pub prints: Vec<String>,
}

/// A family whose elements keep their name in `name` and their terminals in `nodes`.
macro_rules! two_terminal {
    ($($family:ty),*) => {$(
        impl Device for $family {
            fn name(&self) -> &str {
                &self.name
            }
            fn terminals(&self) -> [Node; 2] {
                self.nodes
            }
        }
    )*};
}

two_terminal!(Resistor, Capacitor, Inductor, Diode, IdealDiode);

impl Device for VoltageControlled {
    fn name(&self) -> &str {
        &self.name
    }
    fn terminals(&self) -> [Node; 2] {
        self.nodes
    }
    fn for_each_control(&self, read: &mut dyn FnMut(Control)) {
        read(Control::Voltage(self.control[0], self.control[1]));
    }
}

impl Device for CurrentControlled {
    fn name(&self) -> &str {
        &self.name
    }
    fn terminals(&self) -> [Node; 2] {
        self.nodes
    }
    fn for_each_control(&self, read: &mut dyn FnMut(Control)) {
        read(Control::Branch(self.source));
    }
}

impl Device for Behavioural {
    fn name(&self) -> &str {
        &self.name
    }
    fn terminals(&self) -> [Node; 2] {
        self.nodes
    }
    fn for_each_control(&self, read: &mut dyn FnMut(Control)) {
        self.controls.iter().for_each(|&c| read(c));
    }
    fn breaks(&self) -> Option<&dyn TimeBreaks> {
        (!self.events.is_empty()).then_some(&self.events as &dyn TimeBreaks)
    }
}

impl Device for Source {
    fn name(&self) -> &str {
        &self.name
    }
    fn terminals(&self) -> [Node; 2] {
        self.nodes
    }
    fn breaks(&self) -> Option<&dyn TimeBreaks> {
        self.waveform.as_ref().map(|w| w as &dyn TimeBreaks)
    }
}

impl Circuit {
    /// Every element, family by family (sources before inductors: a loop of voltage-defining
    /// elements is reported at the inductor that closes it), each family in deck order, with
    /// its kind and index in the family. The one list of the element families that the topology view
    /// ([`topology::Topology`]) and everything reading it rely on.
    pub fn for_each_device<'c>(&'c self, visit: &mut dyn FnMut(ElementRef, &'c dyn Device)) {
        fn each<'c, D: Device>(
            family: &'c [D],
            kind: impl Fn(&D) -> Kind,
            visit: &mut dyn FnMut(ElementRef, &'c dyn Device),
        ) {
            for (index, d) in family.iter().enumerate() {
                visit(
                    ElementRef {
                        kind: kind(d),
                        index,
                    },
                    d,
                );
            }
        }
        each(&self.resistors, |_| Kind::Resistor, visit);
        each(&self.capacitors, |_| Kind::Capacitor, visit);
        each(&self.vsources, |_| Kind::VoltageSource, visit);
        each(&self.isources, |_| Kind::CurrentSource, visit);
        each(&self.inductors, |_| Kind::Inductor, visit);
        each(&self.diodes, |_| Kind::Diode, visit);
        each(&self.ideal_diodes, |_| Kind::IdealDiode, visit);
        each(&self.vcvs, |_| Kind::Vcvs, visit);
        each(&self.vccs, |_| Kind::Vccs, visit);
        each(&self.cccs, |_| Kind::Cccs, visit);
        each(&self.ccvs, |_| Kind::Ccvs, visit);
        each(&self.behavioural, |b| Kind::behavioural(b.output), visit);
    }

    /// The topology view of the circuit.
    pub fn topology(&self) -> topology::Topology<'_> {
        topology::Topology::new(self)
    }
}
