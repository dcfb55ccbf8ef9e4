//! The circuit as an MNA system: the unknowns ([`numbering`]), every family's stamp slots
//! bound once ([`super::stamps`]), and assembly of the linearised matrix and right-hand side
//! at a trial solution; the factorisations and solves are [`solve`]'s.
//!
//! The constant part (resistors, incidences, fixed conductances, GMIN) and the part
//! proportional to a0 (capacitor and inductor companions) are kept as two value arrays, so
//! assembling the linear matrix for a step is one fused pass. Capacitors and inductors are
//! kept in compact per-element arrays ([`storage`](super::storage)), which the per-step
//! passes (states, the right-hand side's history currents) stream.
//!
//! A node between one resistor and one inductor only is not solved for ([`series`]): the
//! inductor's branch row stamps at the resistor's far terminal with `−R` on its diagonal,
//! the node keeps a lone unit diagonal, and its voltage is restored after every solve (by
//! the junction-space solve once, into its final solution).
//!
//! In a transient the inductor branch rows leave the coupled system too ([`elimination`]):
//! each inductor stamps its companion conductance `1/(R + a0·L)` between its terminals, and
//! the transient matrix is factored over the other unknowns only (the series nodes, whose
//! unit diagonals then stand alone, left out as well).
//!
//! Integration states, in order: capacitor charges, inductor fluxes, diode junction
//! charges ([`System::states`]).
//!
//! [`elimination`]: super::elimination

pub mod numbering;
pub mod small_signal;
mod solve;

use super::elimination::BranchElimination;
use super::engine::EngineOptions;
use super::integrate::Coefficients;
use super::series::{self, SeriesNode};
use super::stamps::behavioural::{self, Behaviourals, EvalFault};
use super::stamps::junction::{self, Junction, Junctions};
use super::stamps::resistor::{self, ResistorStamp};
use super::stamps::source::{self, Sources};
use super::stamps::{controlled, reactive, Setup};
use super::storage::{compact, Capacitors, Inductors};
use crate::circuit::topology::Control;
use crate::circuit::Circuit;
use crate::mna::SparseLu;
use numbering::Unknowns;

pub use super::stamps::junction::JunctionCurrent;
pub use super::stamps::{stamp_conductance, ConductanceSlots, Terminals};

/// Where the solution of one Newton load was taken: what each nonlinear device saw.
#[derive(Debug, Clone, Default)]
pub struct JunctionState {
    /// Junction voltage used in the last load (after limiting).
    pub vd: Vec<f64>,
    /// Junction current and conductance at `vd`, including the charge's companion
    /// (`a0·q + hist`) in a transient: the convergence test must see the capacitive current,
    /// or a large diffusion capacitance turns tiny voltage errors into large current errors.
    pub current: Vec<f64>,
    pub conductance: Vec<f64>,
    /// The conductance at `vd` without the charge's companion (the DC one), which the
    /// ringing guard compares from step to step.
    pub static_conductance: Vec<f64>,
    /// Junction voltages the next load takes instead of the iterate's (ngspice's
    /// `MODEINITPRED` extrapolation along a `.dc` sweep); that load consumes them.
    pub predicted: Option<Vec<f64>>,
}

/// Everything that parameterises one assembly.
#[derive(Debug, Clone, Copy)]
pub struct LoadContext {
    pub time: f64,
    pub coefficients: Coefficients,
    /// Source stepping factor (1 = full sources).
    pub source_scale: f64,
    /// Extra conductance from every node to ground (gmin stepping), S.
    pub gshunt: f64,
    /// First iteration of an operating point: junctions start at vcrit (0 when `off`).
    pub init_junctions: bool,
}

/// The assembled MNA system of one circuit.
#[derive(Debug)]
pub struct System<'c> {
    pub circuit: &'c Circuit,
    /// The fast paths taken.
    pub engine: EngineOptions,
    pub unknowns: Unknowns,
    /// Number of unknowns; also the index of ground.
    pub size: usize,
    pub node_count: usize,
    /// First branch unknown (voltage sources first, then inductors).
    pub branch_base: usize,
    pub resistors: Vec<ResistorStamp>,
    pub capacitors: Capacitors,
    pub inductors: Inductors,
    pub sources: Sources,
    pub junctions: Junctions,
    pub behavioural: Behaviourals,
    /// Slots of node diagonals (for gshunt and `.ic` forcing).
    node_diagonals: Vec<usize>,
    /// Constant stamps other than resistors, fixed at construction.
    fixed_constant: Vec<f64>,
    constant: Vec<f64>,
    reactive: Vec<f64>,
    pub values: Vec<f64>,
    lu: SparseLu,
    /// Conductance holding `.ic` nodes during the operating point, with their targets.
    pub ic_hold: Vec<(usize, f64)>,
    pub ic_hold_active: bool,
    /// Nodes eliminated in series R–L pairs, restored after each solve: what each is
    /// restored from (compact, read every solve) and the resistor setting its drop.
    series: SeriesRestore,
    series_resistor: Vec<SeriesResistor>,
    /// Inductor branch rows eliminated in a transient (`None` without inductors).
    elimination: Option<BranchElimination>,
    /// Whether the LU last factored or activated is the transient one of `elimination`.
    eliminated_active: bool,
}

/// How the eliminated series nodes are restored: `x[node] = x[across] − drop · x[branch]`,
/// `drop` being ±R (see [`series`]), in compact arrays (one pass per solve).
#[derive(Debug, Clone, Default)]
struct SeriesRestore {
    /// `[node, across, branch]` per eliminated node.
    unknowns: Vec<[u32; 3]>,
    drop: Vec<f64>,
}

/// The resistor that sets an eliminated series node's drop.
#[derive(Debug, Clone, Copy)]
struct SeriesResistor {
    resistor: usize,
    /// Inductor index (into `circuit.inductors`).
    inductor: usize,
    /// +1 when the node is the inductor's first terminal, else −1.
    sign: f64,
}

/// Conductance (S) that holds an `.ic` node at its value during the operating point.
const IC_HOLD_CONDUCTANCE: f64 = 1e10;

/// The values as they stand now (a sweep changes them in place), for the breakpoints'
/// restart classification.
impl super::breakpoints::ElementValues for System<'_> {
    fn resistance(&self, k: usize) -> f64 {
        self.resistors[k].resistance
    }
    fn capacitance(&self, k: usize) -> f64 {
        self.capacitors.capacitance(k)
    }
    fn inductance(&self, k: usize) -> f64 {
        self.inductors.inductance(k)
    }
}

impl<'c> System<'c> {
    /// A system with every fast path on (see [`Self::with_engine`]).
    pub fn new(circuit: &'c Circuit) -> Result<Self, String> {
        Self::with_engine(circuit, &EngineOptions::ALL)
    }

    /// Number the unknowns, let every family reserve its stamp positions, fix the pattern,
    /// factor it symbolically and fill the constant and a0-proportional value arrays;
    /// `engine` says which fast paths the system and the analyses over it take.
    pub fn with_engine(circuit: &'c Circuit, engine: &EngineOptions) -> Result<Self, String> {
        let unknowns = Unknowns::number(circuit)?;
        let size = unknowns.size;
        let topology = circuit.topology();
        // GMIN to ground keeps nodes without a DC path (reached only through capacitors or
        // current sources) defined at DC; nodes with a path get none, as in ngspice.
        let floating = topology.nodes_without_dc_path();
        let series = match engine.series_nodes {
            true => series::find(circuit, &topology, &floating, size),
            false => Vec::new(),
        };
        let mut in_series = vec![None; circuit.resistors.len()];
        let mut series_node: Vec<Option<&SeriesNode>> = vec![None; circuit.inductors.len()];
        for s in &series {
            in_series[s.resistor] = Some(s.inductor);
            series_node[s.inductor] = Some(s);
        }
        let mut setup = Setup::new(size, topology.entries.len());
        let resistor_ids = resistor::reserve(circuit, &in_series, &mut setup);
        let capacitor_ids = reactive::reserve_capacitors(circuit, &mut setup);
        let sources = source::setup(circuit, unknowns.branch_base, &mut setup);
        let inductor_ids =
            reactive::reserve_inductors(circuit, unknowns.inductor_base, &series_node, &mut setup);
        let junction_ids = junction::reserve(circuit, &unknowns.diode_internal, &mut setup);
        controlled::setup(circuit, &unknowns, &mut setup)?;
        let control_unknown = |c| match c {
            Control::Voltage(node, _) => Some(node.unwrap_or(size)),
            Control::Branch(owner) => unknowns.branch_of(owner),
        };
        let behavioural_ids = behavioural::reserve(
            circuit,
            &unknowns.behavioural_branch,
            &control_unknown,
            &mut setup,
        )?;
        for &node in &floating {
            setup.constant(node, node, circuit.options.gmin);
        }
        let (pattern, fixed_constant) = setup.build();
        let diagonals = reactive::branch_diagonals(&inductor_ids, &pattern);
        let resistors = resistor::bind(circuit, &resistor_ids, &pattern, &|inductor| {
            diagonals[inductor]
        });
        let elimination = match circuit.inductors.is_empty() || !engine.branch_elimination {
            true => None,
            false => {
                let specs = reactive::elimination_specs(&inductor_ids, &pattern);
                let nodes: Vec<usize> = series.iter().map(|s| s.node).collect();
                let e = BranchElimination::new(&pattern, specs, &nodes).map_err(|_| {
                    "the transient circuit matrix is structurally singular".to_string()
                })?;
                Some(e)
            }
        };
        let mut system = System {
            circuit,
            engine: *engine,
            size,
            node_count: unknowns.node_count,
            branch_base: unknowns.branch_base,
            resistors,
            capacitors: reactive::bind_capacitors(circuit, &capacitor_ids, &pattern),
            inductors: reactive::bind_inductors(circuit, &inductor_ids, &pattern),
            sources,
            junctions: junction::bind(circuit, junction_ids, &pattern),
            behavioural: behavioural::bind(circuit, behavioural_ids, &pattern),
            node_diagonals: (0..unknowns.branch_base)
                .map(|i| pattern.diagonal_slot(i))
                .collect(),
            constant: fixed_constant.clone(),
            reactive: vec![0.0; fixed_constant.len()],
            values: vec![0.0; fixed_constant.len()],
            fixed_constant,
            lu: SparseLu::new(pattern)
                .map_err(|_| "the circuit matrix is structurally singular".to_string())?,
            ic_hold: circuit.initial_conditions.clone(),
            ic_hold_active: false,
            series: series_restore(&series, unknowns.inductor_base),
            series_resistor: series
                .iter()
                .map(|s| SeriesResistor {
                    resistor: s.resistor,
                    inductor: s.inductor,
                    sign: if s.inductor_starts_here { 1.0 } else { -1.0 },
                })
                .collect(),
            elimination,
            eliminated_active: false,
            unknowns,
        };
        system.rebuild_values();
        Ok(system)
    }

    /// Recompute the constant and a0-proportional value arrays from the element values, in
    /// one fixed order: a system whose values were changed is bit-identical to one built
    /// with those values.
    fn rebuild_values(&mut self) {
        self.constant.copy_from_slice(&self.fixed_constant);
        resistor::stamp_constant(&self.resistors, &mut self.constant);
        for (drop, s) in self.series.drop.iter_mut().zip(&self.series_resistor) {
            *drop = s.sign * self.resistors[s.resistor].resistance;
        }
        self.reactive.iter_mut().for_each(|v| *v = 0.0);
        self.capacitors.stamp_reactive(&mut self.reactive);
        self.inductors.stamp_reactive(&mut self.reactive);
        if let Some(e) = &mut self.elimination {
            let mut series_resistance = vec![0.0; self.inductors.len()];
            for s in &self.series_resistor {
                series_resistance[s.inductor] = self.resistors[s.resistor].resistance;
            }
            for (k, &r) in series_resistance.iter().enumerate() {
                e.set_element(k, r, self.inductors.inductance(k));
            }
        }
        let sink = self.constant.len() - 1;
        self.constant[sink] = 0.0;
        self.reactive[sink] = 0.0;
    }

    /// Change resistor `k` (index into `circuit.resistors`) in place: the pattern and the
    /// symbolic factorisation stay, cached numeric factorisations are dropped.
    pub fn set_resistance(&mut self, k: usize, ohms: f64) {
        self.resistors[k].set_resistance(ohms);
        self.values_changed();
    }

    /// Change capacitor `k` in place (see [`set_resistance`](Self::set_resistance)).
    pub fn set_capacitance(&mut self, k: usize, farads: f64) {
        self.capacitors.set_capacitance(k, farads);
        self.values_changed();
    }

    /// Change inductor `k` in place (see [`set_resistance`](Self::set_resistance)).
    pub fn set_inductance(&mut self, k: usize, henries: f64) {
        self.inductors.set_inductance(k, henries);
        self.values_changed();
    }

    fn values_changed(&mut self) {
        self.rebuild_values();
        self.forget_factorisations();
    }

    /// True when no element depends on the solution: one solve per time point suffices.
    pub fn is_linear(&self) -> bool {
        self.junctions.is_empty() && self.behavioural.nonlinear.is_empty()
    }

    /// Number of junctions (diodes, then ideal diodes).
    pub fn junction_count(&self) -> usize {
        self.junctions.len()
    }

    /// Junction `k` (diodes first, then ideal diodes).
    pub fn junction(&self, k: usize) -> Junction<'_> {
        self.junctions.get(k)
    }

    /// Junction `k`'s current and conductances at `vd`, with its charge's companion in a
    /// transient (`a0` ≠ 0; `history` as in [`Self::load`]), and the static conductance
    /// without it.
    pub fn junction_current(&self, k: usize, vd: f64, a0: f64, history: &[f64]) -> JunctionCurrent {
        let charge_history = match a0 != 0.0 && k < self.junctions.charge_states() {
            true => history[self.junction_state(k)],
            false => 0.0,
        };
        (self.junctions.get(k)).current(vd, self.circuit.options.gmin, a0, charge_history)
    }

    /// Matrix values of the linear part: constant + a0·reactive (+ gshunt on node diagonals,
    /// + the `.ic` hold).
    fn assemble_linear_matrix(&mut self, ctx: &LoadContext) {
        let a0 = ctx.coefficients.a0;
        for ((v, &c), &r) in self
            .values
            .iter_mut()
            .zip(&self.constant)
            .zip(&self.reactive)
        {
            *v = c + a0 * r;
        }
        if let Some(e) = Self::eliminating(&mut self.elimination, ctx) {
            e.stamp(&mut self.values);
        }
        if ctx.gshunt > 0.0 {
            for &s in &self.node_diagonals {
                self.values[s] += ctx.gshunt;
            }
        }
        if self.ic_hold_active {
            for &(node, _) in &self.ic_hold {
                if let Some(&s) = self.node_diagonals.get(node) {
                    self.values[s] += IC_HOLD_CONDUCTANCE;
                }
            }
        }
    }

    /// Right-hand side of the linear part: sources (behavioural ones of time alone among
    /// them), integration history, `.ic` hold.
    pub fn linear_rhs(
        &mut self,
        ctx: &LoadContext,
        history: &[f64],
        rhs: &mut [f64],
    ) -> Result<(), EvalFault> {
        rhs.iter_mut().for_each(|v| *v = 0.0);
        self.sources.stamp_rhs(self.circuit, ctx, rhs);
        self.behavioural.stamp_timed(ctx.time, rhs)?;
        if ctx.coefficients.a0 != 0.0 {
            self.capacitors.history_currents(history, self.size, rhs);
            let inductor_history = &history[self.capacitors.len()..];
            match Self::eliminating(&mut self.elimination, ctx) {
                Some(e) => e.rhs(inductor_history, rhs),
                None => self.inductors.history_rhs(inductor_history, rhs),
            }
        }
        if self.ic_hold_active {
            for &(node, value) in &self.ic_hold {
                if node < self.node_count {
                    rhs[node] += IC_HOLD_CONDUCTANCE * value;
                }
            }
        }
        rhs[self.size] = 0.0;
        Ok(())
    }

    /// Assemble matrix and right-hand side linearised at `x`; junction voltages are limited
    /// against `junctions.vd` (the previous load) and recorded there. `history[s]` is the
    /// integration history of state `s` (capacitors, inductors, then diodes). Returns the
    /// last junction whose voltage was limited (the iterate cannot be final; ngspice blames
    /// the last limited device too); an error when a behavioural source's expression cannot
    /// be evaluated there.
    pub fn load(
        &mut self,
        x: &[f64],
        ctx: &LoadContext,
        history: &[f64],
        junctions: &mut JunctionState,
        rhs: &mut [f64],
    ) -> Result<Option<usize>, EvalFault> {
        // A linear circuit whose factorisation is cached needs no values at all.
        if !(self.is_linear() && self.linear_factor_matches(ctx)) {
            self.assemble_linear_matrix(ctx);
        }
        self.linear_rhs(ctx, history, rhs)?;
        let mut limited = None;
        for k in 0..self.junction_count() {
            let junction = self.junctions.get(k);
            let t = junction.terminals();
            let raw = match &junctions.predicted {
                Some(p) => p[k],
                None => x[t.a] - x[t.b],
            };
            let (vd, was_limited) = junction.limit(raw, junctions.vd[k], ctx.init_junctions);
            if was_limited {
                limited = Some(k);
            }
            let j = self.junction_current(k, vd, ctx.coefficients.a0, history);
            junctions.vd[k] = vd;
            junctions.current[k] = j.current;
            junctions.conductance[k] = j.conductance;
            junctions.static_conductance[k] = j.static_conductance;
            self.junctions.get(k).stamp(vd, &j, &mut self.values, rhs);
        }
        junctions.predicted = None;
        (self.behavioural).load(x, ctx.time, &mut self.values, rhs)?;
        rhs[self.size] = 0.0;
        Ok(limited)
    }

    /// Index of junction `k`'s charge among the integration states (capacitors and
    /// inductors come first).
    pub fn junction_state(&self, k: usize) -> usize {
        self.capacitors.len() + self.inductors.len() + k
    }

    /// Number of integration states: capacitors, inductors, diodes.
    pub fn state_count(&self) -> usize {
        self.junction_state(self.junctions.charge_states())
    }

    /// State values (charges and fluxes) at solution `x` into `s`, and their derivatives
    /// `a0·s + history` into `d` (one pass per element family).
    ///
    /// A junction's charge is its linearisation at the last load point `junctions.vd`,
    /// evaluated at the solution's junction voltage: `q(vd) + C(vd)·(vd(x) − vd)`. That is
    /// the charge the solved equations actually used, so the stored history conserves charge
    /// with respect to `x`. (The charge at the load point alone, as SPICE stores it, differs
    /// by up to C·(the last Newton update), and that difference reappears as a spurious
    /// current `C·δ/h` on the next step: a visible glitch on high-impedance nodes after the
    /// operating point, where δ may be as large as the convergence tolerance.)
    pub fn states(
        &self,
        x: &[f64],
        junctions: &JunctionState,
        a0: f64,
        history: &[f64],
        s: &mut [f64],
        d: &mut [f64],
    ) {
        let (nc, nl) = (self.capacitors.len(), self.inductors.len());
        let (s_c, s) = s.split_at_mut(nc);
        let (d_c, d) = d.split_at_mut(nc);
        let (h_c, history) = history.split_at(nc);
        self.capacitors.states(x, a0, h_c, s_c, d_c);
        let (s_l, s_j) = s.split_at_mut(nl);
        let (d_l, d_j) = d.split_at_mut(nl);
        let (h_l, h_j) = history.split_at(nl);
        self.inductors.states(x, a0, h_l, s_l, d_l);
        let each = self.junctions.diodes.iter().zip(&junctions.vd).zip(h_j);
        for (((diode, &vd), &hist), (s, d)) in each.zip(s_j.iter_mut().zip(d_j)) {
            let (charge, capacitance) = diode.junction.charge(vd);
            let solved = x[diode.terminals.a] - x[diode.terminals.b];
            *s = charge + capacitance * (solved - vd);
            *d = a0 * *s + hist;
        }
    }

    /// Human-readable name of unknown `i`: `node <name>`, `node <diode>#internal`, or the
    /// element owning a branch current.
    pub fn unknown_name(&self, i: usize) -> String {
        self.unknowns.name(self.circuit, i)
    }
}

/// How each eliminated series node is restored; the drops are set by `rebuild_values`.
fn series_restore(series: &[SeriesNode], inductor_base: usize) -> SeriesRestore {
    SeriesRestore {
        unknowns: (series.iter())
            .map(|s| [s.node, s.across, inductor_base + s.inductor].map(compact))
            .collect(),
        drop: vec![0.0; series.len()],
    }
}
