//! The circuit as an MNA system: unknown numbering, stamp slots bound once, and assembly of
//! the linearised matrix and right-hand side at a trial solution.
//!
//! Unknowns: node voltages (circuit order), diode-internal nodes (one per diode with RS > 0),
//! then branch currents (voltage sources, then inductors). Stamps (current n+ → n−):
//!
//! | element | matrix | right-hand side |
//! |---|---|---|
//! | conductance g (R, 1/RS, GMIN to ground) | +g at (a,a),(b,b); −g at (a,b),(b,a) | — |
//! | capacitor, i = a0·C·v + hist | conductance a0·C | −hist at a, +hist at b |
//! | inductor, branch j: v = a0·L·i + hist | +1 (a,j),(j,a); −1 (b,j),(j,b); −a0·L (j,j) | hist at j |
//! | voltage source, branch j | ±1 incidence as the inductor | V(t) at j |
//! | current source I(t) | — | −I at a, +I at b |
//! | diode / sidiode, linearised at vd | conductance g = gd + a0·Cd | −ieq at a, +ieq at b, ieq = i − g·vd |
//!
//! The constant part (resistors, incidences, GMIN) and the part proportional to a0 are kept
//! as two value arrays, so assembling the linear matrix for a step is one fused pass.
//! Capacitors and inductors are kept in compact per-element arrays
//! ([`storage`](super::storage)), which the per-step passes (states, the right-hand side's
//! history currents) stream.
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

use super::elimination::{BranchElimination, BranchSpec};
use super::engine::EngineOptions;
use super::integrate::Coefficients;
use super::series;
use super::storage::{compact, Capacitors, Inductors};
use crate::circuit::{Circuit, Node};
use crate::device::{diode, sidiode};
use crate::mna::{EntryId, FactorKey, PatternBuilder, SparseLu};

/// Slots of a two-terminal conductance stamp: [aa, bb, ab, ba].
pub(super) type ConductanceSlots = [usize; 4];

fn reserve_conductance(b: &mut PatternBuilder, a: usize, k: usize) -> [EntryId; 4] {
    [b.entry(a, a), b.entry(k, k), b.entry(a, k), b.entry(k, a)]
}

#[inline]
pub(super) fn stamp_conductance(values: &mut [f64], slots: &ConductanceSlots, g: f64) {
    values[slots[0]] += g;
    values[slots[1]] += g;
    values[slots[2]] -= g;
    values[slots[3]] -= g;
}

/// A two-terminal element's terminals as unknown indices (ground = `size`).
#[derive(Debug, Clone, Copy)]
pub struct Terminals {
    pub a: usize,
    pub b: usize,
}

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
    /// `−R` on the diagonal of the inductor branch it is in series with ([`series`]).
    Series(usize),
}

#[derive(Debug, Clone)]
pub struct DiodeStamp {
    /// Junction terminals: internal node (or anode) and cathode.
    pub terminals: Terminals,
    /// Model and area folded into the junction's constants once.
    pub junction: diode::DiodeJunction,
    slots: ConductanceSlots,
}

#[derive(Debug, Clone)]
pub struct IdealDiodeStamp {
    pub terminals: Terminals,
    pub model: usize,
    slots: ConductanceSlots,
}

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
}

/// A junction's current and conductances at one voltage ([`System::junction_current`]).
#[derive(Debug, Clone, Copy)]
pub struct JunctionCurrent {
    /// Current, including the charge's companion `a0·q + hist` in a transient.
    pub current: f64,
    /// Its derivative, including `a0·C`.
    pub conductance: f64,
    /// The derivative without the charge's companion.
    pub static_conductance: f64,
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
    /// Number of unknowns; also the index of ground.
    pub size: usize,
    pub node_count: usize,
    /// First branch unknown (voltage sources first, then inductors).
    pub branch_base: usize,
    pub resistors: Vec<ResistorStamp>,
    pub capacitors: Capacitors,
    pub inductors: Inductors,
    pub vsource_branch: Vec<usize>,
    pub vsource_terms: Vec<Terminals>,
    pub isource_terms: Vec<Terminals>,
    /// Each source's PWL segment at the last evaluation (voltage sources, then current
    /// sources), where the next one starts looking.
    source_hints: Vec<usize>,
    pub diodes: Vec<DiodeStamp>,
    pub ideal_diodes: Vec<IdealDiodeStamp>,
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
    /// Diode owning each internal node (index `i - node_count`).
    internal_owner: Vec<usize>,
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

/// A node's unknown index (ground → `size`).
fn unknown(node: Node, size: usize) -> usize {
    node.unwrap_or(size)
}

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

    /// Number the unknowns, reserve every stamp position, fix the pattern, factor it
    /// symbolically and fill the constant and a0-proportional value arrays; `engine` says
    /// which fast paths the system and the analyses over it take.
    pub fn with_engine(circuit: &'c Circuit, engine: &EngineOptions) -> Result<Self, String> {
        let node_count = circuit.nodes.len();
        let gmin = circuit.options.gmin;
        let internal: Vec<Option<usize>> = {
            let mut next = node_count;
            circuit
                .diodes
                .iter()
                .map(|d| {
                    let rs = diode::series_resistance(&circuit.diode_models[d.model].1, d.area);
                    (rs > 0.0).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect()
        };
        let branch_base = node_count + internal.iter().flatten().count();
        let size = branch_base + circuit.vsources.len() + circuit.inductors.len();
        // The compact per-element arrays hold unknown indices, ground included, as u32.
        if u32::try_from(size).is_err() {
            return Err(format!("the circuit has too many unknowns ({size})"));
        }
        let term = |nodes: &[Node; 2]| Terminals {
            a: unknown(nodes[0], size),
            b: unknown(nodes[1], size),
        };
        let topology = circuit.topology();
        // GMIN to ground keeps nodes without a DC path (reached only through capacitors or
        // current sources) defined at DC.
        let floating = topology.nodes_without_dc_path();
        let series = match engine.series_nodes {
            true => series::find(circuit, &topology, &floating, size),
            false => Vec::new(),
        };
        let mut in_series = vec![None; circuit.resistors.len()];
        let mut inductor_node = vec![None; circuit.inductors.len()];
        for s in &series {
            in_series[s.resistor] = Some(s.inductor);
            inductor_node[s.inductor] = Some(s);
        }
        let mut builder = PatternBuilder::new(size);
        let mut constant_stamps: Vec<(EntryId, f64)> = Vec::new();
        let conductance = |b: &mut PatternBuilder, t: Terminals, g: f64, out: &mut Vec<_>| {
            let ids = reserve_conductance(b, t.a, t.b);
            out.push((ids[0], g));
            out.push((ids[1], g));
            out.push((ids[2], -g));
            out.push((ids[3], -g));
        };
        // Resistors in series with an inductor stamp on its branch diagonal (below).
        let resistor_ids: Vec<Result<[EntryId; 4], usize>> = circuit
            .resistors
            .iter()
            .zip(&in_series)
            .map(|(r, series)| match series {
                Some(inductor) => Err(*inductor),
                None => {
                    let t = term(&r.nodes);
                    Ok(reserve_conductance(&mut builder, t.a, t.b))
                }
            })
            .collect();
        let capacitor_ids: Vec<_> = circuit
            .capacitors
            .iter()
            .map(|c| {
                let t = term(&c.nodes);
                let _ = c;
                (t, reserve_conductance(&mut builder, t.a, t.b))
            })
            .collect();
        let incidence = |b: &mut PatternBuilder, t: Terminals, j: usize, out: &mut Vec<_>| {
            out.push((b.entry(t.a, j), 1.0));
            out.push((b.entry(j, t.a), 1.0));
            out.push((b.entry(t.b, j), -1.0));
            out.push((b.entry(j, t.b), -1.0));
        };
        let vsource_terms: Vec<Terminals> =
            circuit.vsources.iter().map(|v| term(&v.nodes)).collect();
        let vsource_branch: Vec<usize> = (0..circuit.vsources.len())
            .map(|k| branch_base + k)
            .collect();
        for (t, &j) in vsource_terms.iter().zip(&vsource_branch) {
            incidence(&mut builder, *t, j, &mut constant_stamps);
        }
        let inductor_ids: Vec<(Terminals, usize, EntryId, [EntryId; 4])> = circuit
            .inductors
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let mut t = term(&l.nodes);
                if let Some(s) = inductor_node[k] {
                    // The eliminated node: the branch row stamps at the resistor's far end
                    // instead; the node keeps a lone unit diagonal.
                    match s.inductor_starts_here {
                        true => t.a = s.across,
                        false => t.b = s.across,
                    }
                    constant_stamps.push((builder.entry(s.node, s.node), 1.0));
                }
                let j = branch_base + circuit.vsources.len() + k;
                incidence(&mut builder, t, j, &mut constant_stamps);
                let companion = reserve_conductance(&mut builder, t.a, t.b);
                (t, j, builder.entry(j, j), companion)
            })
            .collect();
        let diode_ids: Vec<_> = circuit
            .diodes
            .iter()
            .zip(&internal)
            .map(|(d, inner)| {
                let model = &circuit.diode_models[d.model].1;
                let t = term(&d.nodes);
                let junction = match inner {
                    Some(i) => {
                        let rs = diode::series_resistance(model, d.area);
                        conductance(
                            &mut builder,
                            Terminals { a: t.a, b: *i },
                            1.0 / rs,
                            &mut constant_stamps,
                        );
                        Terminals { a: *i, b: t.b }
                    }
                    None => t,
                };
                (
                    junction,
                    reserve_conductance(&mut builder, junction.a, junction.b),
                )
            })
            .collect();
        let ideal_ids: Vec<_> = circuit
            .ideal_diodes
            .iter()
            .map(|d| {
                let t = term(&d.nodes);
                (t, reserve_conductance(&mut builder, t.a, t.b))
            })
            .collect();
        // GMIN to ground keeps nodes without a DC path (reached only through capacitors or
        // current sources) defined at DC; nodes with a path get none, as in ngspice.
        for node in floating {
            let id = builder.entry(node, node);
            constant_stamps.push((id, gmin));
        }
        let pattern = builder.build();
        let slots4 = |ids: &[EntryId; 4]| ids.map(|id| pattern.slot(id));
        // Everything constant except the resistors (incidences, diode RS, GMIN).
        let mut fixed_constant = vec![0.0; pattern.values_len()];
        for (id, v) in constant_stamps {
            fixed_constant[pattern.slot(id)] += v;
        }
        let resistors = circuit
            .resistors
            .iter()
            .zip(&resistor_ids)
            .map(|(r, ids)| ResistorStamp {
                conductance: 1.0 / r.resistance,
                resistance: r.resistance,
                slots: match ids {
                    Ok(ids) => ResistorSlots::Conductance(slots4(ids)),
                    Err(l) => ResistorSlots::Series(pattern.slot(inductor_ids[*l].2)),
                },
            })
            .collect();
        let mut inductors = Inductors::default();
        for (l, &(_, j, diagonal, _)) in circuit.inductors.iter().zip(&inductor_ids) {
            inductors.push(j, l.inductance, pattern.slot(diagonal));
        }
        let mut capacitors = Capacitors::default();
        for (c, (t, ids)) in circuit.capacitors.iter().zip(&capacitor_ids) {
            capacitors.push(t.a, t.b, c.capacitance, slots4(ids));
        }
        let diodes = circuit
            .diodes
            .iter()
            .zip(&diode_ids)
            .map(|(d, (t, ids))| {
                let model = &circuit.diode_models[d.model].1;
                DiodeStamp {
                    terminals: *t,
                    junction: diode::DiodeJunction::new(model, d.area),
                    slots: slots4(ids),
                }
            })
            .collect();
        let ideal_diodes = circuit
            .ideal_diodes
            .iter()
            .zip(&ideal_ids)
            .map(|(d, (t, ids))| IdealDiodeStamp {
                terminals: *t,
                model: d.model,
                slots: slots4(ids),
            })
            .collect();
        let elimination = match circuit.inductors.is_empty() || !engine.branch_elimination {
            true => None,
            false => {
                let specs = inductor_ids
                    .iter()
                    .map(|&(t, branch, diagonal, companion)| BranchSpec {
                        branch,
                        a: t.a,
                        b: t.b,
                        diagonal: pattern.slot(diagonal),
                        slots: slots4(&companion),
                    })
                    .collect();
                let nodes: Vec<usize> = series.iter().map(|s| s.node).collect();
                let e = BranchElimination::new(&pattern, specs, &nodes).map_err(|_| {
                    "the transient circuit matrix is structurally singular".to_string()
                })?;
                Some(e)
            }
        };
        let node_diagonals = (0..branch_base).map(|i| pattern.diagonal_slot(i)).collect();
        let values = vec![0.0; pattern.values_len()];
        let lu = SparseLu::new(pattern)
            .map_err(|_| "the circuit matrix is structurally singular".to_string())?;
        let ic_hold = circuit.initial_conditions.clone();
        let mut system = System {
            circuit,
            engine: *engine,
            size,
            node_count,
            branch_base,
            resistors,
            capacitors,
            inductors,
            vsource_branch,
            vsource_terms,
            isource_terms: circuit.isources.iter().map(|s| term(&s.nodes)).collect(),
            source_hints: vec![0; circuit.vsources.len() + circuit.isources.len()],
            diodes,
            ideal_diodes,
            node_diagonals,
            constant: fixed_constant.clone(),
            reactive: vec![0.0; fixed_constant.len()],
            fixed_constant,
            values,
            lu,
            ic_hold,
            ic_hold_active: false,
            internal_owner: internal
                .iter()
                .enumerate()
                .filter_map(|(d, inner)| inner.map(|_| d))
                .collect(),
            series: SeriesRestore {
                unknowns: series
                    .iter()
                    .map(|s| {
                        let branch = branch_base + circuit.vsources.len() + s.inductor;
                        [s.node, s.across, branch].map(compact)
                    })
                    .collect(),
                // Set by `rebuild_values`.
                drop: vec![0.0; series.len()],
            },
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
        };
        system.rebuild_values();
        Ok(system)
    }

    /// Recompute the constant and a0-proportional value arrays from the element values, in
    /// one fixed order: a system whose values were changed is bit-identical to one built
    /// with those values.
    fn rebuild_values(&mut self) {
        self.constant.copy_from_slice(&self.fixed_constant);
        for r in &self.resistors {
            match &r.slots {
                ResistorSlots::Conductance(slots) => {
                    stamp_conductance(&mut self.constant, slots, r.conductance)
                }
                ResistorSlots::Series(slot) => self.constant[*slot] -= r.resistance,
            }
        }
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
        self.resistors[k].conductance = 1.0 / ohms;
        self.resistors[k].resistance = ohms;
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
        self.lu.forget_factorisations();
        if let Some(e) = &mut self.elimination {
            e.lu().forget_factorisations();
        }
    }

    /// Forget what earlier runs taught the LUs (see [`SparseLu::restart`]).
    pub fn restart_lu(&mut self) {
        self.lu.restart();
        if let Some(e) = &mut self.elimination {
            e.lu().restart();
        }
    }

    /// The transient's eliminated branches, their conductances set for `ctx`'s step, when
    /// `ctx` is a transient step (a0 ≠ 0). Takes the field, not `self`, so that callers
    /// can borrow the value arrays beside it.
    fn eliminating<'e>(
        elimination: &'e mut Option<BranchElimination>,
        ctx: &LoadContext,
    ) -> Option<&'e mut BranchElimination> {
        let a0 = ctx.coefficients.a0;
        let e = elimination.as_mut().filter(|_| a0 != 0.0)?;
        e.set_step(a0);
        Some(e)
    }

    /// True when no element depends on the solution: one solve per time point suffices.
    pub fn is_linear(&self) -> bool {
        self.diodes.is_empty() && self.ideal_diodes.is_empty()
    }

    /// Source value at `time`, scaled for source stepping; `hint` is the source's PWL
    /// segment from the previous call ([`Waveform::value_hinted`]).
    ///
    /// [`Waveform::value_hinted`]: crate::device::source::Waveform::value_hinted
    fn source_value(source: &crate::circuit::Source, ctx: &LoadContext, hint: &mut usize) -> f64 {
        let v = match &source.waveform {
            Some(w) => w.value_hinted(ctx.time, hint),
            None => source.dc,
        };
        v * ctx.source_scale
    }

    /// Number of nonlinear two-terminal devices (diodes, then ideal diodes).
    pub fn junction_count(&self) -> usize {
        self.diodes.len() + self.ideal_diodes.len()
    }

    /// Terminals of junction `k` (diodes first, then ideal diodes).
    pub fn junction_terminals(&self, k: usize) -> Terminals {
        match self.diodes.get(k) {
            Some(d) => d.terminals,
            None => self.ideal_diodes[k - self.diodes.len()].terminals,
        }
    }

    /// Name of junction `k`'s element.
    pub fn junction_name(&self, k: usize) -> &str {
        match self.circuit.diodes.get(k) {
            Some(d) => &d.name,
            None => &self.circuit.ideal_diodes[k - self.diodes.len()].name,
        }
    }

    /// Junction `k`'s trial voltage for a Newton load: vcrit (0 if `off`) on the first
    /// operating-point iteration, otherwise `raw` limited against the previous load's `old`.
    /// Returns the voltage and whether limiting changed it.
    pub fn limit_junction(&self, k: usize, raw: f64, old: f64, init: bool) -> (f64, bool) {
        let Some(d) = self.diodes.get(k) else {
            return (raw, false);
        };
        if init {
            let v = if self.circuit.diodes[k].off {
                0.0
            } else {
                d.junction.critical_voltage()
            };
            return (v, true);
        }
        let v = d.junction.limit(raw, old);
        (v, v != raw)
    }

    /// Whether junction `k`'s current depends on its voltage alone (no charge, so neither
    /// the step nor the history enters it): a Shockley diode without CJO and TT, or a
    /// sidiode.
    pub fn junction_is_static(&self, k: usize) -> bool {
        self.diodes
            .get(k)
            .is_none_or(|d| !d.junction.stores_charge())
    }

    /// Junction `k` at voltage `vd`: current and conductance, including the charge's
    /// companion `a0·q + hist` in a transient, and the conductance without it.
    pub fn junction_current(&self, k: usize, vd: f64, a0: f64, history: &[f64]) -> JunctionCurrent {
        match self.diodes.get(k) {
            Some(d) => {
                let op = d.junction.evaluate(vd, self.circuit.options.gmin);
                let (mut i, mut g) = (op.current, op.conductance);
                // Without charge the companion is zero (so is its history): a static
                // junction's current depends on `vd` alone.
                if a0 != 0.0 && d.junction.stores_charge() {
                    i += a0 * op.charge + history[self.junction_state(k)];
                    g += a0 * op.capacitance;
                }
                JunctionCurrent {
                    current: i,
                    conductance: g,
                    static_conductance: op.conductance,
                }
            }
            None => {
                let d = &self.ideal_diodes[k - self.diodes.len()];
                let model = &self.circuit.sidiode_models[d.model].1;
                let (i, g) = sidiode::evaluate(model, vd);
                JunctionCurrent {
                    current: i,
                    conductance: g,
                    static_conductance: g,
                }
            }
        }
    }

    fn junction_slots(&self, k: usize) -> &ConductanceSlots {
        match self.diodes.get(k) {
            Some(d) => &d.slots,
            None => &self.ideal_diodes[k - self.diodes.len()].slots,
        }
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

    /// Right-hand side of the linear part: sources, integration history, `.ic` hold.
    pub fn linear_rhs(&mut self, ctx: &LoadContext, history: &[f64], rhs: &mut [f64]) {
        rhs.iter_mut().for_each(|v| *v = 0.0);
        let (v_hints, i_hints) = self.source_hints.split_at_mut(self.circuit.vsources.len());
        let vsources = self.circuit.vsources.iter().zip(&self.vsource_branch);
        for ((source, &j), hint) in vsources.zip(v_hints) {
            rhs[j] = Self::source_value(source, ctx, hint);
        }
        let isources = self.circuit.isources.iter().zip(&self.isource_terms);
        for ((source, t), hint) in isources.zip(i_hints) {
            let i = Self::source_value(source, ctx, hint);
            rhs[t.a] -= i;
            rhs[t.b] += i;
        }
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
    }

    /// Assemble matrix and right-hand side linearised at `x`; junction voltages are limited
    /// against `junctions.vd` (the previous load) and recorded there. `history[s]` is the
    /// integration history of state `s` (capacitors, inductors, then diodes). Returns true
    /// when some junction voltage was limited (the iterate cannot be final).
    pub fn load(
        &mut self,
        x: &[f64],
        ctx: &LoadContext,
        history: &[f64],
        junctions: &mut JunctionState,
        rhs: &mut [f64],
    ) -> bool {
        // A linear circuit whose factorisation is cached needs no values at all.
        if !(self.is_linear() && self.linear_factor_matches(ctx)) {
            self.assemble_linear_matrix(ctx);
        }
        self.linear_rhs(ctx, history, rhs);
        let mut limited = false;
        for k in 0..self.junction_count() {
            let t = self.junction_terminals(k);
            let raw = x[t.a] - x[t.b];
            let (vd, was_limited) =
                self.limit_junction(k, raw, junctions.vd[k], ctx.init_junctions);
            limited |= was_limited;
            let j = self.junction_current(k, vd, ctx.coefficients.a0, history);
            let (i, g) = (j.current, j.conductance);
            junctions.vd[k] = vd;
            junctions.current[k] = i;
            junctions.conductance[k] = g;
            junctions.static_conductance[k] = j.static_conductance;
            let slots = *self.junction_slots(k);
            stamp_conductance(&mut self.values, &slots, g);
            let ieq = i - g * vd;
            rhs[t.a] -= ieq;
            rhs[t.b] += ieq;
        }
        rhs[self.size] = 0.0;
        limited
    }

    /// Key of the linear part's matrix in this context.
    fn linear_key(ctx: &LoadContext) -> FactorKey {
        (ctx.coefficients.a0.to_bits(), ctx.gshunt.to_bits())
    }

    /// True when the LU holds (or has cached, and now activates) exactly the linear part for
    /// this context, with no junction stamps.
    fn linear_factor_matches(&mut self, ctx: &LoadContext) -> bool {
        if self.ic_hold_active {
            return false;
        }
        let key = Self::linear_key(ctx);
        self.eliminated_active = false;
        match Self::eliminating(&mut self.elimination, ctx) {
            Some(e) => {
                let found = e.lu().activate(key);
                self.eliminated_active = found;
                found
            }
            None => self.lu.activate(key),
        }
    }

    /// Factor the assembled values with the LU for this context: the transient one (values
    /// gathered) in a transient step, else the full one. Kept under `key` when given.
    fn factor_values(
        &mut self,
        ctx: &LoadContext,
        key: Option<FactorKey>,
    ) -> Result<(), Option<usize>> {
        self.eliminated_active = false;
        let values = &self.values;
        let outcome = match Self::eliminating(&mut self.elimination, ctx) {
            Some(e) => e.factor(key, values).map(|_| true),
            None => match key {
                Some(key) => self.lu.factor_keyed(key, values),
                None => self.lu.factor(values),
            }
            .map(|_| false),
        };
        self.eliminated_active = outcome.map_err(|e| e.unknown)?;
        Ok(())
    }

    /// Factor the matrix assembled by [`load`](Self::load) (skipped when a linear circuit's
    /// matrix is unchanged) and solve in place: `rhs` becomes the new iterate.
    pub fn solve(&mut self, rhs: &mut [f64], ctx: &LoadContext) -> Result<(), Option<usize>> {
        let linear_only = self.is_linear() && !self.ic_hold_active;
        if linear_only {
            if !self.linear_factor_matches(ctx) {
                self.factor_values(ctx, Some(Self::linear_key(ctx)))?;
            }
        } else {
            self.factor_values(ctx, None)?;
        }
        self.solve_factored(rhs)
    }

    /// Voltages of the nodes eliminated in series R–L pairs, from their neighbours: the
    /// resistor carries the inductor's branch current.
    fn restore_series_nodes(&self, x: &mut [f64]) {
        for (&[node, across, branch], &drop) in self.series.unknowns.iter().zip(&self.series.drop) {
            x[node as usize] = x[across as usize] - drop * x[branch as usize];
        }
    }

    /// Make the LU hold the linear part only (junctions left out) for this context, from
    /// the cache when possible. Returns the key, and whether it had to refactor.
    pub fn factor_linear_part(
        &mut self,
        ctx: &LoadContext,
    ) -> Result<(FactorKey, bool), Option<usize>> {
        let key = Self::linear_key(ctx);
        if self.linear_factor_matches(ctx) {
            return Ok((key, false));
        }
        self.assemble_linear_matrix(ctx);
        self.factor_values(ctx, Some(key))?;
        Ok((key, true))
    }

    /// Solve with the current factorisation, in place.
    pub fn solve_factored(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        match self.active_elimination_mut() {
            // The branch currents are restored there, before the series nodes need them.
            Some(e) => e.solve(rhs),
            None => self.lu.solve(rhs),
        }
        .map_err(|e| e.unknown)?;
        self.restore_series_nodes(rhs);
        Ok(())
    }

    /// Solve with the current factorisation, in place, leaving what the linear part's
    /// solve does not produce to [`Self::complete_solution`]: in a transient, the inductor
    /// branch currents (entries from [`Self::solved_prefix`] on) and the series nodes.
    pub fn solve_linear_part(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        self.linear_part_lu().solve(rhs).map_err(|e| e.unknown)
    }

    /// [`Self::solve_linear_part`] of a time step's right-hand side (mostly non-zero),
    /// without the entry count and the finiteness check ([`SparseLu::solve_dense`]): the
    /// caller checks the solution.
    pub fn solve_linear_part_dense(&mut self, rhs: &mut [f64]) -> Result<(), Option<usize>> {
        self.linear_part_lu()
            .solve_dense(rhs)
            .map_err(|e| e.unknown)
    }

    /// The LU of the linear part: the transient one over the coupled unknowns while the
    /// inductor branches are eliminated, else the system's.
    fn linear_part_lu(&mut self) -> &mut SparseLu {
        match self.elimination.as_mut().filter(|_| self.eliminated_active) {
            Some(e) => e.lu(),
            None => &mut self.lu,
        }
    }

    /// The inductor branch elimination, while a transient step has it in force.
    fn active_elimination(&self) -> Option<&BranchElimination> {
        self.elimination.as_ref().filter(|_| self.eliminated_active)
    }

    fn active_elimination_mut(&mut self) -> Option<&mut BranchElimination> {
        self.elimination.as_mut().filter(|_| self.eliminated_active)
    }

    /// Where [`Self::solve_linear_part`]'s solution ends: the eliminated inductor branches
    /// follow (none outside a transient).
    pub fn solved_prefix(&self) -> usize {
        match self.active_elimination() {
            Some(e) => e.first_branch(),
            None => self.size,
        }
    }

    /// Complete a solution of [`Self::solve_linear_part`] (or a combination of such
    /// solutions): the inductor branch currents from the node voltages and the inductors'
    /// integration history, then the series nodes.
    pub fn complete_solution(&self, history: &[f64], x: &mut [f64]) {
        if let Some(e) = self.active_elimination() {
            e.restore_branches(&history[self.capacitors.len()..], x);
        }
        self.restore_series_nodes(x);
    }

    /// The pattern and values of the matrix last factored (after a transient step's
    /// factorisation, the transient one over the coupled unknowns only).
    pub fn factored_matrix(&self) -> (&crate::mna::Pattern, &[f64]) {
        match self.active_elimination() {
            Some(e) => e.matrix(),
            None => (self.lu.pattern(), &self.values),
        }
    }

    /// Index of junction `k`'s charge among the integration states (capacitors and
    /// inductors come first).
    pub fn junction_state(&self, k: usize) -> usize {
        self.capacitors.len() + self.inductors.len() + k
    }

    /// Number of integration states: capacitors, inductors, diodes.
    pub fn state_count(&self) -> usize {
        self.junction_state(self.diodes.len())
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
        let each = self.diodes.iter().zip(&junctions.vd).zip(h_j);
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
        let c = self.circuit;
        if i < self.node_count {
            return format!("node {}", c.nodes[i]);
        }
        if i < self.branch_base {
            let owner = self.internal_owner.get(i - self.node_count);
            return match owner.and_then(|&d| c.diodes.get(d)) {
                Some(d) => format!("node {}#internal", d.name),
                None => format!("internal node {i}"),
            };
        }
        let j = i - self.branch_base;
        if let Some(v) = c.vsources.get(j) {
            return v.name.clone();
        }
        c.inductors
            .get(j - c.vsources.len())
            .map(|l| l.name.clone())
            .unwrap_or_else(|| format!("unknown {i}"))
    }
}
