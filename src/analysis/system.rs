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

use super::integrate::Coefficients;
use crate::circuit::{Circuit, Node};
use crate::device::{diode, sidiode};
use crate::mna::{EntryId, PatternBuilder, SparseLu};

/// Slots of a two-terminal conductance stamp: [aa, bb, ab, ba].
type ConductanceSlots = [usize; 4];

fn reserve_conductance(b: &mut PatternBuilder, a: usize, k: usize) -> [EntryId; 4] {
    [b.entry(a, a), b.entry(k, k), b.entry(a, k), b.entry(k, a)]
}

#[inline]
fn stamp_conductance(values: &mut [f64], slots: &ConductanceSlots, g: f64) {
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
pub struct CapacitorStamp {
    pub terminals: Terminals,
    pub capacitance: f64,
}

#[derive(Debug, Clone)]
pub struct InductorStamp {
    pub terminals: Terminals,
    pub branch: usize,
    pub inductance: f64,
}

#[derive(Debug, Clone)]
pub struct DiodeStamp {
    /// Junction terminals: internal node (or anode) and cathode.
    pub terminals: Terminals,
    pub model: usize,
    pub area: f64,
    pub vcrit: f64,
    pub nvt: f64,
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
    /// Junction current and conductance at `vd` (static part only).
    pub current: Vec<f64>,
    pub conductance: Vec<f64>,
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
    /// Number of unknowns; also the index of ground.
    pub size: usize,
    pub node_count: usize,
    /// First branch unknown (voltage sources first, then inductors).
    pub branch_base: usize,
    pub capacitors: Vec<CapacitorStamp>,
    pub inductors: Vec<InductorStamp>,
    pub vsource_branch: Vec<usize>,
    pub vsource_terms: Vec<Terminals>,
    pub isource_terms: Vec<Terminals>,
    pub diodes: Vec<DiodeStamp>,
    pub ideal_diodes: Vec<IdealDiodeStamp>,
    /// Slots of node diagonals (for gshunt and `.ic` forcing).
    node_diagonals: Vec<usize>,
    constant: Vec<f64>,
    reactive: Vec<f64>,
    pub values: Vec<f64>,
    pub lu: SparseLu,
    /// Coefficient `a0` and gshunt of the factorisation in `lu`, when it is of the linear
    /// matrix only (lets linear circuits reuse it across steps).
    factored_linear: Option<(f64, f64)>,
    /// Conductance holding `.ic` nodes during the operating point, with their targets.
    pub ic_hold: Vec<(usize, f64)>,
    pub ic_hold_active: bool,
    /// Diode owning each internal node (index `i - node_count`).
    internal_owner: Vec<usize>,
}

/// A node's unknown index (ground → `size`).
fn unknown(node: Node, size: usize) -> usize {
    node.unwrap_or(size)
}

impl<'c> System<'c> {
    /// Number the unknowns, reserve every stamp position, fix the pattern, factor it
    /// symbolically and fill the constant and a0-proportional value arrays.
    pub fn new(circuit: &'c Circuit) -> Result<Self, String> {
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
        let term = |nodes: &[Node; 2]| Terminals {
            a: unknown(nodes[0], size),
            b: unknown(nodes[1], size),
        };
        let mut builder = PatternBuilder::new(size);
        let mut constant_stamps: Vec<(EntryId, f64)> = Vec::new();
        let mut reactive_stamps: Vec<(EntryId, f64)> = Vec::new();
        let conductance = |b: &mut PatternBuilder, t: Terminals, g: f64, out: &mut Vec<_>| {
            let ids = reserve_conductance(b, t.a, t.b);
            out.push((ids[0], g));
            out.push((ids[1], g));
            out.push((ids[2], -g));
            out.push((ids[3], -g));
        };
        for r in &circuit.resistors {
            conductance(
                &mut builder,
                term(&r.nodes),
                1.0 / r.resistance,
                &mut constant_stamps,
            );
        }
        let capacitor_ids: Vec<_> = circuit
            .capacitors
            .iter()
            .map(|c| {
                let t = term(&c.nodes);
                let ids = reserve_conductance(&mut builder, t.a, t.b);
                for (id, sign) in ids.into_iter().zip([1.0, 1.0, -1.0, -1.0]) {
                    reactive_stamps.push((id, sign * c.capacitance));
                }
                t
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
        let inductors: Vec<InductorStamp> = circuit
            .inductors
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let t = term(&l.nodes);
                let j = branch_base + circuit.vsources.len() + k;
                incidence(&mut builder, t, j, &mut constant_stamps);
                reactive_stamps.push((builder.entry(j, j), -l.inductance));
                InductorStamp {
                    terminals: t,
                    branch: j,
                    inductance: l.inductance,
                }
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
        // GMIN from every voltage node to ground keeps capacitor-only nodes defined at DC.
        let gmin_diag: Vec<EntryId> = (0..branch_base).map(|i| builder.entry(i, i)).collect();
        for &id in &gmin_diag {
            constant_stamps.push((id, gmin));
        }
        let pattern = builder.build();
        let slots4 = |ids: &[EntryId; 4]| ids.map(|id| pattern.slot(id));
        let mut constant = vec![0.0; pattern.values_len()];
        let mut reactive = vec![0.0; pattern.values_len()];
        for (id, v) in constant_stamps {
            constant[pattern.slot(id)] += v;
        }
        for (id, v) in reactive_stamps {
            reactive[pattern.slot(id)] += v;
        }
        let sink = pattern.values_len() - 1;
        constant[sink] = 0.0;
        reactive[sink] = 0.0;
        let capacitors = circuit
            .capacitors
            .iter()
            .zip(&capacitor_ids)
            .map(|(c, t)| CapacitorStamp {
                terminals: *t,
                capacitance: c.capacitance,
            })
            .collect();
        let vt = diode::thermal_voltage();
        let diodes = circuit
            .diodes
            .iter()
            .zip(&diode_ids)
            .map(|(d, (t, ids))| {
                let model = &circuit.diode_models[d.model].1;
                DiodeStamp {
                    terminals: *t,
                    model: d.model,
                    area: d.area,
                    vcrit: diode::critical_voltage(model, d.area),
                    nvt: model.n * vt,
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
        let node_diagonals = (0..branch_base).map(|i| pattern.diagonal_slot(i)).collect();
        let values = vec![0.0; pattern.values_len()];
        let lu = SparseLu::new(pattern)
            .map_err(|_| "the circuit matrix is structurally singular".to_string())?;
        let ic_hold = circuit.initial_conditions.clone();
        Ok(System {
            circuit,
            size,
            node_count,
            branch_base,
            capacitors,
            inductors,
            vsource_branch,
            vsource_terms,
            isource_terms: circuit.isources.iter().map(|s| term(&s.nodes)).collect(),
            diodes,
            ideal_diodes,
            node_diagonals,
            constant,
            reactive,
            values,
            lu,
            factored_linear: None,
            ic_hold,
            ic_hold_active: false,
            internal_owner: internal
                .iter()
                .enumerate()
                .filter_map(|(d, inner)| inner.map(|_| d))
                .collect(),
        })
    }

    /// True when no element depends on the solution: one solve per time point suffices.
    pub fn is_linear(&self) -> bool {
        self.diodes.is_empty() && self.ideal_diodes.is_empty()
    }

    /// Source value at `time`, scaled for source stepping.
    fn source_value(source: &crate::circuit::Source, ctx: &LoadContext) -> f64 {
        let v = match &source.waveform {
            Some(w) => w.value(ctx.time),
            None => source.dc,
        };
        v * ctx.source_scale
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
        let a0 = ctx.coefficients.a0;
        let linear_key = (a0, ctx.gshunt);
        let reuse =
            self.is_linear() && !self.ic_hold_active && self.factored_linear == Some(linear_key);
        if !reuse {
            for ((v, &c), &r) in self
                .values
                .iter_mut()
                .zip(&self.constant)
                .zip(&self.reactive)
            {
                *v = c + a0 * r;
            }
            if ctx.gshunt > 0.0 {
                for &s in &self.node_diagonals {
                    self.values[s] += ctx.gshunt;
                }
            }
        }
        rhs.iter_mut().for_each(|v| *v = 0.0);
        for (source, &j) in self.circuit.vsources.iter().zip(&self.vsource_branch) {
            rhs[j] = Self::source_value(source, ctx);
        }
        for (source, t) in self.circuit.isources.iter().zip(&self.isource_terms) {
            let i = Self::source_value(source, ctx);
            rhs[t.a] -= i;
            rhs[t.b] += i;
        }
        if a0 != 0.0 {
            for (c, &h) in self.capacitors.iter().zip(history) {
                rhs[c.terminals.a] -= h;
                rhs[c.terminals.b] += h;
            }
            let offset = self.capacitors.len();
            for (l, &h) in self.inductors.iter().zip(&history[offset..]) {
                rhs[l.branch] = h;
            }
        }
        if self.ic_hold_active {
            const HOLD: f64 = 1e10;
            for &(node, value) in &self.ic_hold {
                if let Some(&s) = self.node_diagonals.get(node) {
                    self.values[s] += HOLD;
                    rhs[node] += HOLD * value;
                }
            }
        }
        let mut limited = false;
        let gmin = self.circuit.options.gmin;
        let diode_history = &history[self.capacitors.len() + self.inductors.len()..];
        for (k, d) in self.diodes.iter().enumerate() {
            let model = &self.circuit.diode_models[d.model].1;
            let raw = x[d.terminals.a] - x[d.terminals.b];
            let vd = if ctx.init_junctions {
                if self.circuit.diodes[k].off {
                    0.0
                } else {
                    d.vcrit
                }
            } else {
                let v = diode::limit_junction_voltage(raw, junctions.vd[k], d.nvt, d.vcrit);
                if v != raw {
                    limited = true;
                }
                v
            };
            let op = diode::evaluate(model, d.area, vd, gmin);
            junctions.vd[k] = vd;
            junctions.current[k] = op.current;
            junctions.conductance[k] = op.conductance;
            let (mut i, mut g) = (op.current, op.conductance);
            if a0 != 0.0 {
                i += a0 * op.charge + diode_history[k];
                g += a0 * op.capacitance;
            }
            stamp_conductance(&mut self.values, &d.slots, g);
            let ieq = i - g * vd;
            rhs[d.terminals.a] -= ieq;
            rhs[d.terminals.b] += ieq;
        }
        let base = self.diodes.len();
        for (k, d) in self.ideal_diodes.iter().enumerate() {
            let model = &self.circuit.sidiode_models[d.model].1;
            let vd = x[d.terminals.a] - x[d.terminals.b];
            let (i, g) = sidiode::evaluate(model, vd);
            junctions.vd[base + k] = vd;
            junctions.current[base + k] = i;
            junctions.conductance[base + k] = g;
            stamp_conductance(&mut self.values, &d.slots, g);
            let ieq = i - g * vd;
            rhs[d.terminals.a] -= ieq;
            rhs[d.terminals.b] += ieq;
        }
        let sink = self.size;
        rhs[sink] = 0.0;
        if !reuse {
            self.factored_linear = None;
        }
        limited
    }

    /// Factor the assembled matrix (skipped when a linear circuit's matrix is unchanged) and
    /// solve in place: `rhs` becomes the new iterate.
    pub fn solve(&mut self, rhs: &mut [f64], ctx: &LoadContext) -> Result<(), Option<usize>> {
        let key = (ctx.coefficients.a0, ctx.gshunt);
        if self.factored_linear != Some(key) || !self.is_linear() || self.ic_hold_active {
            self.lu.factor(&self.values).map_err(|e| e.unknown)?;
            if self.is_linear() && !self.ic_hold_active {
                self.factored_linear = Some(key);
            }
        }
        self.lu.solve(rhs).map_err(|e| e.unknown)
    }

    /// Number of integration states: capacitors, inductors, diodes.
    pub fn state_count(&self) -> usize {
        self.capacitors.len() + self.inductors.len() + self.diodes.len()
    }

    /// State values (charges and fluxes) and the junction data at solution `x`.
    pub fn states(&self, x: &[f64], junctions: &JunctionState, out: &mut [f64]) {
        let mut k = 0;
        for c in &self.capacitors {
            out[k] = c.capacitance * (x[c.terminals.a] - x[c.terminals.b]);
            k += 1;
        }
        for l in &self.inductors {
            out[k] = l.inductance * x[l.branch];
            k += 1;
        }
        for (d, &vd) in self.diodes.iter().zip(&junctions.vd) {
            let model = &self.circuit.diode_models[d.model].1;
            out[k] = diode::evaluate(model, d.area, vd, 0.0).charge;
            k += 1;
        }
    }

    /// Human-readable name of unknown `i` (node name, `<diode>#internal` or branch owner).
    pub fn unknown_name(&self, i: usize) -> String {
        let c = self.circuit;
        if i < self.node_count {
            return c.nodes[i].clone();
        }
        if i < self.branch_base {
            let owner = self.internal_owner.get(i - self.node_count);
            return match owner.and_then(|&d| c.diodes.get(d)) {
                Some(d) => format!("{}#internal", d.name),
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
