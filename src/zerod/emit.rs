//! svZeroD blocks → SPICE elements, with the same equations (pressure = voltage, flow =
//! current, units those of the configuration).
//!
//! | block | elements (in → out) |
//! |---|---|
//! | `BloodVessel` | R, stenosis `B V={S·abs(i(vq))·i(vq)}` with Q_in metered by `vq`, C to ground, L |
//! | `BloodVesselCRL` | C to ground at the inlet, R, stenosis on Q_out, L |
//! | `BloodVesselRC` | Cp to ground and `G` drawing (P_in − P_out)/Rpd at the inlet; `F` feeding Q_in into the outlet |
//! | `NORMAL_JUNCTION` | one node |
//! | `BloodVesselJunction` | an R, stenosis, L branch from the inlet node to each outlet |
//! | `FLOW` | current source (into the vessel at an inlet, out of it at an outlet) |
//! | `PRESSURE` | voltage source to ground |
//! | `RESISTANCE` | R to a node held at Pd |
//! | `RCR` | Rp, C to ground, Rd to Pd |
//! | `CORONARY` | Ra, Ca to ground, Ram, Cim to a source at Pim(t), Rv to Pv; `CORONARY_VAR_RES` makes Ram a `B I={v/Ram(t)}` |
//! | `ClosedLoopRCR` | Rp, C to ground, Rd |
//! | `ValveTanh` | `B I={ΔP/(Rmin + (Rmax − Rmin)·½(1 + tanh(k(P_out − P_in))))}` |
//! | `PiecewiseValve` | `B I={ΔP/(P_out < P_in ? Rmin : Rmax)}` |
//! | chambers | `B V={P(V, A(t))}` at the inlet, metered by `vq`; the volume V a 1-farad node fed by `F` with the net inflow; L to the outlet; A(t) a `B` node of its own |
//!
//! A connection `A:B` is one node when a block on either side already meters its flow (an
//! inductor, a voltage source, a meter the block needs anyway); otherwise a 0 V source `vq_a__b`
//! meters it. A missing element (R = 0, no C, L = 0) merges its two nodes.
//!
//! Initial state: with `steady_initial` (svZeroD's default) every time-varying boundary value
//! starts at its steady value (the mean of its samples) at t = 0 and takes its waveform from
//! t = 1e-6·T on, so SPICE's operating point at t = 0 is svZeroD's steady state (capacitors
//! open, inductors shorted, boundary values at their means). Otherwise the deck starts from
//! `initial_condition` with UIC: `.ic` on capacitor nodes, `ic=` on inductors and floating
//! capacitors. Chambers always start from `initial_condition` (svZeroD does not average their
//! activation, so its "steady" phase is not a steady state).

use super::config::{Chamber, ChamberLaw, Config, Kind, VarRes};
use super::deck::{num, term, v, Deck, Naming, NodeId, Wave, GROUND};
use super::layout::{Layout, Quantity, Variable, VesselRow};
use super::series::Series;
use super::timing::Timing;

/// A deck made from a configuration, and how to read svZeroD's variables from its output.
#[derive(Debug, Clone)]
pub struct Imported {
    pub deck: String,
    pub layout: Layout,
    pub timing: Timing,
    /// Whether the deck starts from its operating point at t = 0 (svZeroD's steady initial
    /// state) rather than from `initial_condition`.
    pub steady: bool,
}

/// A current a block already has at one of its ports: `sign · vector` is the flow into the
/// block at an inlet, out of it at an outlet.
#[derive(Debug, Clone, PartialEq)]
struct Probe {
    vector: String,
    sign: f64,
}

impl Probe {
    fn current(element: &str, sign: f64) -> Option<Probe> {
        Some(Probe {
            vector: format!("i({element})"),
            sign,
        })
    }
}

/// What a block's emission gives back.
#[derive(Default)]
struct Ports {
    inlet: Vec<Option<Probe>>,
    outlet: Vec<Option<Probe>>,
    /// svZeroD's internal variables of the block, in its order.
    internals: Vec<Variable>,
}

/// Build the deck for `config`, simulating `timing.cycles` cycles. `source` names the
/// configuration in the header.
pub fn build(config: &Config, timing: &Timing, source: &str) -> Imported {
    let has_chamber = config
        .blocks
        .iter()
        .any(|b| matches!(b.kind, Kind::Chamber(_)));
    let steady = config.sim.steady_initial && !has_chamber;
    let mut e = Emitter {
        config,
        deck: Deck::new(),
        steady,
        stop: timing.stop(),
        period: config.period,
        dt: timing.dt,
        block_notes: Vec::new(),
    };
    let n = config.blocks.len();
    let mut ins: Vec<Vec<(usize, NodeId)>> = vec![Vec::new(); n];
    let mut outs: Vec<Vec<(usize, NodeId)>> = vec![Vec::new(); n];
    for (bi, b) in config.blocks.iter().enumerate() {
        let shared =
            matches!(b.kind, Kind::Junction).then(|| e.deck.node(Naming::Junction, &b.name));
        for (ci, c) in config.connections.iter().enumerate() {
            for (side, list, suffix) in [(c.down, &mut ins, "in"), (c.up, &mut outs, "out")] {
                if side == bi {
                    let node = shared.unwrap_or_else(|| {
                        e.deck.node(Naming::Block, &format!("{}_{suffix}", b.name))
                    });
                    list[bi].push((ci, node));
                }
            }
        }
    }
    let mut ports = Vec::with_capacity(n);
    for (bi, b) in config.blocks.iter().enumerate() {
        let a: Vec<NodeId> = ins[bi].iter().map(|p| p.1).collect();
        let z: Vec<NodeId> = outs[bi].iter().map(|p| p.1).collect();
        let in_names: Vec<String> = ins[bi].iter().map(|p| e.conn_name(p.0)).collect();
        let out_names: Vec<String> = outs[bi].iter().map(|p| e.conn_name(p.0)).collect();
        let first = e.deck.card_count();
        e.deck
            .comment(format!("{} ({}, {})", b.name, b.kind.type_name(), b.path));
        let p = e.block(bi, &a, &z, &in_names, &out_names);
        let elements = e.deck.elements_since(first);
        e.block_notes.push(format!(
            "{} ({}, {}): {}",
            b.name,
            b.kind.type_name(),
            b.path,
            if elements.is_empty() {
                "a node".to_string()
            } else {
                elements.join(" ")
            }
        ));
        ports.push(p);
    }
    // Connections: one node, or two with a meter.
    let mut flows: Vec<(Quantity, NodeId)> = Vec::new();
    e.deck
        .comment("connections without a flow meter of their own");
    for (ci, c) in config.connections.iter().enumerate() {
        let ui = outs[c.up].iter().position(|p| p.0 == ci).unwrap_or(0);
        let di = ins[c.down].iter().position(|p| p.0 == ci).unwrap_or(0);
        let up_node = outs[c.up][ui].1;
        let down_node = ins[c.down][di].1;
        let probe = ports[c.up].outlet[ui]
            .clone()
            .or_else(|| ports[c.down].inlet[di].clone());
        let name = format!(
            "{}__{}",
            config.blocks[c.up].name, config.blocks[c.down].name
        );
        let flow = match probe {
            Some(p) => {
                e.deck.merge(up_node, down_node);
                Quantity::vector(p.sign, p.vector)
            }
            None => {
                let meter = e.deck.unique(&format!("vq_{name}"));
                e.deck
                    .voltage_source_named(&meter, up_node, down_node, &Wave::Dc(0.0));
                e.deck
                    .rename(down_node, Naming::Connection, &format!("{name}_q"));
                Quantity::vector(1.0, format!("i({meter})"))
            }
        };
        e.deck.rename(up_node, Naming::Connection, &name);
        flows.push((flow, up_node));
    }
    e.deck.name_nodes();
    // Layout, in svZeroD's variable order: each connection's flow and pressure, then the
    // blocks' internal variables.
    let mut layout = Layout::default();
    for (ci, (flow, node)) in flows.into_iter().enumerate() {
        let conn = e.conn_name(ci);
        let flow_name = format!("flow:{conn}");
        let pressure_name = format!("pressure:{conn}");
        layout.variables.push(Variable {
            initial: config.initial.value(&flow_name),
            name: flow_name,
            quantity: flow,
        });
        layout.variables.push(Variable {
            initial: config.initial.value(&pressure_name),
            name: pressure_name,
            quantity: Quantity::vector(1.0, e.deck.voltage(node)),
        });
    }
    for p in &mut ports {
        for var in p.internals.drain(..) {
            let quantity = match var.quantity {
                Quantity::Linear {
                    terms,
                    offset,
                    from_start,
                } => Quantity::Linear {
                    terms: terms.into_iter().map(|(c, n)| (c, e.resolve(&n))).collect(),
                    offset,
                    from_start,
                },
                Quantity::ValveStatus { k, p_in, p_out } => Quantity::ValveStatus {
                    k,
                    p_in: e.resolve(&p_in),
                    p_out: e.resolve(&p_out),
                },
            };
            layout.variables.push(Variable { quantity, ..var });
        }
    }
    for (bi, b) in config.blocks.iter().enumerate() {
        if b.kind.in_vessel_output() {
            let (ci, co) = (ins[bi][0].0, outs[bi][0].0);
            layout.vessels.push(VesselRow {
                name: b.name.clone(),
                flow_in: 2 * ci,
                flow_out: 2 * co,
                pressure_in: 2 * ci + 1,
                pressure_out: 2 * co + 1,
            });
        }
    }
    layout.caps = caps(config, &ins, &outs);
    let header = e.header(source, timing);
    let mut directives = vec![
        format!(".options reltol={}", num(timing.accuracy.reltol)),
        format!(
            ".tran {} {} 0 {}{}",
            num(timing.dt),
            num(timing.stop()),
            num(timing.accuracy.tmax(timing.period)),
            if steady { "" } else { " uic" }
        ),
    ];
    directives.insert(0, String::new());
    let title = format!("svZeroDSolver model {source}");
    let deck = e.deck.render(&title, &header, &directives);
    Imported {
        deck,
        layout,
        timing: timing.clone(),
        steady,
    }
}

/// svZeroD's vessel caps: every vessel with a boundary condition named in its own
/// `boundary_conditions` (its outlet connection when it names an outlet, else its inlet
/// connection, as svZeroD marks a vessel with both an outlet); flow and pressure variables.
fn caps(
    config: &Config,
    ins: &[Vec<(usize, NodeId)>],
    outs: &[Vec<(usize, NodeId)>],
) -> Vec<(usize, usize)> {
    let named = |list: &Vec<(usize, NodeId)>| {
        list.iter()
            .find(|(ci, _)| config.connections[*ci].named_by_vessel)
            .map(|(ci, _)| *ci)
    };
    (0..config.blocks.len())
        .filter(|&bi| config.blocks[bi].path.starts_with("vessels["))
        .filter_map(|bi| named(&outs[bi]).or_else(|| named(&ins[bi])))
        .map(|ci| (2 * ci, 2 * ci + 1))
        .collect()
}

struct Emitter<'c> {
    config: &'c Config,
    deck: Deck,
    steady: bool,
    stop: f64,
    period: f64,
    /// svZeroD's step.
    dt: f64,
    block_notes: Vec<String>,
}

impl Emitter<'_> {
    /// `A:B`, svZeroD's name of connection `ci`.
    fn conn_name(&self, ci: usize) -> String {
        let c = self.config.connections[ci];
        format!(
            "{}:{}",
            self.config.blocks[c.up].name, self.config.blocks[c.down].name
        )
    }

    fn initial(&self, name: &str) -> f64 {
        self.config.initial.value(name)
    }

    /// A time-varying boundary value as a source waveform.
    fn wave(&self, s: &Series) -> Wave {
        if s.is_constant() {
            return Wave::Dc(s.values[0]);
        }
        // svZeroD resolves a jump at the period boundary over one of its steps.
        let mut points = s.expanded(self.stop, self.dt);
        if self.steady {
            let delta = 1e-6 * self.period;
            points.retain(|p| p.0 > delta);
            points.insert(0, (delta, s.at(delta)));
            points.insert(0, (0.0, s.mean()));
        }
        Wave::Pwl(points)
    }

    /// A node name placeholder for a `v(...)` vector, resolved after naming.
    fn vnode(node: NodeId) -> String {
        format!("\u{0}{node}")
    }

    /// Resolve [`Emitter::vnode`] placeholders to `v(name)`.
    fn resolve(&self, name: &str) -> String {
        match name
            .strip_prefix('\u{0}')
            .and_then(|n| n.parse::<usize>().ok())
        {
            Some(node) => self.deck.voltage(node),
            None => name.to_string(),
        }
    }

    /// `uic` only: a capacitor from `node` to ground starts at `value` (`.ic`).
    fn ic_node(&mut self, node: NodeId, value: f64) {
        if !self.steady {
            self.deck.initial(node, value);
        }
    }

    fn ic(&self, value: f64) -> Option<f64> {
        (!self.steady).then_some(value)
    }

    /// A series R from `a`; returns the far node (merged with `a` when R = 0).
    fn resistor(&mut self, name: &str, a: NodeId, r: f64, hint: &str) -> NodeId {
        let b = self.deck.node(Naming::Block, hint);
        if r > 0.0 {
            self.deck.resistor(name, a, b, r);
        } else {
            self.deck.merge(a, b);
        }
        b
    }

    /// A 0 V meter from `a`; returns its far node and name.
    fn meter(&mut self, name: &str, a: NodeId, hint: &str) -> (NodeId, String) {
        let b = self.deck.node(Naming::Block, hint);
        let meter = self.deck.unique(name);
        self.deck.voltage_source_named(&meter, a, b, &Wave::Dc(0.0));
        (b, meter)
    }

    /// The stenosis drop S·|Q|·Q from `a`, Q metered by `meter`; the far node.
    fn stenosis(&mut self, name: &str, a: NodeId, s: f64, meter: &str, hint: &str) -> NodeId {
        let b = self.deck.node(Naming::Block, hint);
        self.deck.behavioural(
            name,
            a,
            b,
            false,
            format!("{}*abs(i({meter}))*i({meter})", term(s)),
        );
        b
    }

    fn block(
        &mut self,
        bi: usize,
        ins: &[NodeId],
        outs: &[NodeId],
        in_names: &[String],
        out_names: &[String],
    ) -> Ports {
        let b = &self.config.blocks[bi];
        let name = b.name.as_str();
        let mut ports = Ports {
            inlet: vec![None; ins.len()],
            outlet: vec![None; outs.len()],
            internals: Vec::new(),
        };
        let pin0 = |e: &Self| {
            in_names
                .first()
                .map_or(0.0, |c| e.initial(&format!("pressure:{c}")))
        };
        let qin0 = |e: &Self| {
            in_names
                .first()
                .map_or(0.0, |c| e.initial(&format!("flow:{c}")))
        };
        let qout0 = |e: &Self, k: usize| {
            out_names
                .get(k)
                .map_or(0.0, |c| e.initial(&format!("flow:{c}")))
        };
        match b.kind.clone() {
            Kind::BloodVessel { r, c, l, s } => {
                let (a, z) = (ins[0], outs[0]);
                let mut x = a;
                let mut meter = None;
                if s != 0.0 {
                    let (m, vq) = self.meter(&format!("vq_{name}"), x, &format!("{name}_q"));
                    ports.inlet[0] = Probe::current(&vq, 1.0);
                    meter = Some(vq);
                    x = m;
                }
                x = self.resistor(&format!("r_{name}"), x, r, &format!("{name}_r"));
                if let Some(vq) = &meter {
                    x = self.stenosis(&format!("b_{name}"), x, s, vq, &format!("{name}_s"));
                }
                if c > 0.0 {
                    let q = qin0(self);
                    let pc = pin0(self) - (r + s * q.abs()) * q;
                    self.deck
                        .capacitor(&format!("c_{name}"), x, GROUND, c, None);
                    self.ic_node(x, pc);
                }
                if l > 0.0 {
                    let ic = self.ic(qout0(self, 0));
                    let el = self.deck.inductor(&format!("l_{name}"), x, z, l, ic);
                    ports.outlet[0] = Probe::current(&el, 1.0);
                } else {
                    self.deck.merge(x, z);
                    if c == 0.0 {
                        ports.outlet[0] = ports.inlet[0].clone();
                    }
                }
            }
            Kind::BloodVesselCrl { r, c, l, s } => {
                let (a, z) = (ins[0], outs[0]);
                if c > 0.0 {
                    self.deck
                        .capacitor(&format!("c_{name}"), a, GROUND, c, None);
                    let p = pin0(self);
                    self.ic_node(a, p);
                }
                let mut x = self.resistor(&format!("r_{name}"), a, r, &format!("{name}_r"));
                if s != 0.0 {
                    let (m, vq) = self.meter(&format!("vq_{name}"), x, &format!("{name}_q"));
                    ports.outlet[0] = Probe::current(&vq, 1.0);
                    x = self.stenosis(&format!("b_{name}"), m, s, &vq, &format!("{name}_s"));
                }
                if l > 0.0 {
                    let ic = self.ic(qout0(self, 0));
                    let el = self.deck.inductor(&format!("l_{name}"), x, z, l, ic);
                    ports.outlet[0] = Probe::current(&el, 1.0);
                } else {
                    self.deck.merge(x, z);
                }
                if c == 0.0 && ports.inlet[0].is_none() {
                    ports.inlet[0] = ports.outlet[0].clone();
                }
            }
            Kind::BloodVesselRc { rpd, cp } => {
                let (a, z) = (ins[0], outs[0]);
                let (x, vq) = self.meter(&format!("vq_{name}"), a, &format!("{name}_q"));
                ports.inlet[0] = Probe::current(&vq, 1.0);
                ports.outlet[0] = Probe::current(&vq, 1.0);
                if cp > 0.0 {
                    self.deck
                        .capacitor(&format!("c_{name}"), x, GROUND, cp, None);
                    let p = pin0(self);
                    self.ic_node(x, p);
                }
                self.deck
                    .vccs(&format!("g_{name}"), (x, GROUND), (x, z), 1.0 / rpd);
                self.deck.cccs(&format!("f_{name}"), GROUND, z, &vq, 1.0);
            }
            Kind::Junction => {}
            Kind::BloodVesselJunction { r, l, s } => {
                let a = ins[0];
                for (k, &z) in outs.iter().enumerate() {
                    let tag = format!("{name}_{k}");
                    let mut x = a;
                    let mut meter = None;
                    if s[k] != 0.0 {
                        let (m, vq) = self.meter(&format!("vq_{tag}"), x, &format!("{tag}_q"));
                        ports.outlet[k] = Probe::current(&vq, 1.0);
                        meter = Some(vq);
                        x = m;
                    }
                    x = self.resistor(&format!("r_{tag}"), x, r[k], &format!("{tag}_r"));
                    if let Some(vq) = &meter {
                        x = self.stenosis(&format!("b_{tag}"), x, s[k], vq, &format!("{tag}_s"));
                    }
                    if l[k] > 0.0 {
                        let ic = self.ic(qout0(self, k));
                        let el = self.deck.inductor(&format!("l_{tag}"), x, z, l[k], ic);
                        ports.outlet[k] = Probe::current(&el, 1.0);
                    } else {
                        self.deck.merge(x, z);
                    }
                }
            }
            Kind::Flow(q) => {
                let wave = self.wave(&q);
                // Into the vessel at an inlet (current from ground into the node), out of it
                // at an outlet.
                match (ins.first(), outs.first()) {
                    (_, Some(&n)) => {
                        self.deck
                            .current_source(&format!("i_{name}"), GROUND, n, &wave);
                    }
                    (Some(&n), None) => {
                        self.deck
                            .current_source(&format!("i_{name}"), n, GROUND, &wave);
                    }
                    (None, None) => {}
                }
            }
            Kind::Pressure(p) => {
                let wave = self.wave(&p);
                if let Some(&n) = outs.first() {
                    let el = self
                        .deck
                        .voltage_source(&format!("v_{name}"), n, GROUND, &wave);
                    ports.outlet[0] = Probe::current(&el, -1.0);
                } else if let Some(&n) = ins.first() {
                    let el = self
                        .deck
                        .voltage_source(&format!("v_{name}"), n, GROUND, &wave);
                    ports.inlet[0] = Probe::current(&el, 1.0);
                }
            }
            Kind::Resistance { r, pd } => {
                let n = ins[0];
                let d = self.distal(name, pd);
                self.deck.resistor(&format!("r_{name}"), n, d, r);
            }
            Kind::Rcr { rp, c, rd, pd } => {
                let n = ins[0];
                let pc = self.resistor(&format!("rp_{name}"), n, rp, &format!("{name}_pc"));
                if c > 0.0 {
                    self.deck
                        .capacitor(&format!("c_{name}"), pc, GROUND, c, None);
                    let p = self.initial(&format!("pressure_c:{name}"));
                    self.ic_node(pc, p);
                }
                let d = self.distal(name, pd);
                self.deck.resistor(&format!("rd_{name}"), pc, d, rd);
                ports.internals.push(Variable {
                    name: format!("pressure_c:{name}"),
                    quantity: Quantity::vector(1.0, Self::vnode(pc)),
                    initial: self.initial(&format!("pressure_c:{name}")),
                });
            }
            Kind::Coronary {
                ra,
                ram,
                rv,
                ca,
                cim,
                pim,
                pv,
                var_res,
            } => {
                let n = ins[0];
                let pa = self.resistor(&format!("ra_{name}"), n, ra, &format!("{name}_pa"));
                let (p0, q0) = (pin0(self), qin0(self));
                if ca > 0.0 {
                    self.deck
                        .capacitor(&format!("ca_{name}"), pa, GROUND, ca, None);
                    self.ic_node(pa, p0 - ra * q0);
                }
                let pcim = self.deck.node(Naming::Block, &format!("{name}_pcim"));
                let ram0 = match &var_res {
                    Some(vr) => {
                        let expr = format!(
                            "({}-{})/({})",
                            v(pa),
                            v(pcim),
                            var_resistance(vr, self.period)
                        );
                        self.deck
                            .behavioural(&format!("b_{name}_ram"), pa, pcim, true, expr);
                        vr.ram_min
                    }
                    None => {
                        if ram > 0.0 {
                            self.deck.resistor(&format!("ram_{name}"), pa, pcim, ram);
                        } else {
                            self.deck.merge(pa, pcim);
                        }
                        ram
                    }
                };
                let vim_name = format!("volume_im:{name}");
                let vim0 = self.initial(&vim_name);
                let pim_node = self.deck.node(Naming::Block, &format!("{name}_pim"));
                let wave = self.wave(&pim);
                self.deck
                    .voltage_source(&format!("v_{name}_pim"), pim_node, GROUND, &wave);
                if cim > 0.0 {
                    // svZeroD's V_im is 0 at the start and the Cim voltage then
                    // P_cim(0) − Pim(0), with P_cim(0) = P_a − Ram·Q_in from the initial state.
                    let vcap0 = vim0 / cim + (p0 - ra * q0 - ram0 * q0) - pim.at(0.0);
                    let ic = self.ic(vcap0);
                    self.deck
                        .capacitor(&format!("cim_{name}"), pcim, pim_node, cim, ic);
                }
                let d = self.distal(&format!("{name}_v"), pv);
                self.deck.resistor(&format!("rv_{name}"), pcim, d, rv);
                ports.internals.push(Variable {
                    name: vim_name,
                    quantity: Quantity::Linear {
                        terms: vec![(cim, Self::vnode(pcim)), (-cim, Self::vnode(pim_node))],
                        offset: vim0,
                        from_start: true,
                    },
                    initial: vim0,
                });
            }
            Kind::ClosedLoopRcr { rp, c, rd } => {
                let (a, z) = (ins[0], outs[0]);
                let pc = self.resistor(&format!("rp_{name}"), a, rp, &format!("{name}_pc"));
                let var = format!("P_c:{name}");
                if c > 0.0 {
                    self.deck
                        .capacitor(&format!("c_{name}"), pc, GROUND, c, None);
                    let p = self.initial(&var);
                    self.ic_node(pc, p);
                }
                if rd > 0.0 {
                    self.deck.resistor(&format!("rd_{name}"), pc, z, rd);
                } else {
                    self.deck.merge(pc, z);
                }
                ports.internals.push(Variable {
                    initial: self.initial(&var),
                    name: var,
                    quantity: Quantity::vector(1.0, Self::vnode(pc)),
                });
            }
            Kind::ValveTanh { rmax, rmin, k } => {
                let (a, z) = (ins[0], outs[0]);
                let expr = format!(
                    "({pa}-{pz})/({rmin}+{half}*(1+tanh({k}*({pz}-{pa}))))",
                    pa = v(a),
                    pz = v(z),
                    rmin = term(rmin),
                    half = term(0.5 * (rmax - rmin)),
                    k = term(k),
                );
                self.deck
                    .behavioural(&format!("b_{name}"), a, z, true, expr);
                let var = format!("valve_status:{name}");
                ports.internals.push(Variable {
                    initial: self.initial(&var),
                    name: var,
                    quantity: Quantity::ValveStatus {
                        k,
                        p_in: Self::vnode(a),
                        p_out: Self::vnode(z),
                    },
                });
            }
            Kind::PiecewiseValve { rmax, rmin } => {
                let (a, z) = (ins[0], outs[0]);
                let expr = format!(
                    "({pa}-{pz})/(({pz}<{pa}) ? {rmin} : {rmax})",
                    pa = v(a),
                    pz = v(z),
                    rmin = term(rmin),
                    rmax = term(rmax),
                );
                self.deck
                    .behavioural(&format!("b_{name}"), a, z, true, expr);
            }
            Kind::Chamber(ch) => {
                let (a, z) = (ins[0], outs[0]);
                self.chamber(name, &ch, a, z, &mut ports, qout0(self, 0));
            }
        }
        ports
    }

    /// The far end of a distal resistance: ground at 0, else a node held at `p`.
    fn distal(&mut self, name: &str, p: f64) -> NodeId {
        if p == 0.0 {
            return GROUND;
        }
        let d = self.deck.node(Naming::Block, &format!("{name}_pd"));
        self.deck
            .voltage_source(&format!("v_{name}_pd"), d, GROUND, &Wave::Dc(p));
        d
    }

    fn chamber(
        &mut self,
        name: &str,
        ch: &Chamber,
        a: NodeId,
        z: NodeId,
        ports: &mut Ports,
        q_out0: f64,
    ) {
        let act = self.deck.node(Naming::Block, &format!("{name}_act"));
        self.deck.behavioural(
            &format!("b_{name}_act"),
            act,
            GROUND,
            false,
            ch.activation.expression(self.period),
        );
        let vol = self.deck.node(Naming::Block, &format!("{name}_vol"));
        let var = format!("Vc:{name}");
        let v0 = self.initial(&var);
        self.deck
            .capacitor(&format!("c_{name}_vol"), vol, GROUND, 1.0, None);
        self.deck.initial(vol, v0);
        let (x, vq) = self.meter(&format!("vq_{name}"), a, &format!("{name}_p"));
        let (av, vv) = (v(act), v(vol));
        let expr = match ch.law {
            ChamberLaw::Elastance {
                emax,
                emin,
                vrd,
                vrs,
            } => format!(
                "({de}*{av}+{emin})*({vv}-((1-{av})*{dv}+{vrs}))",
                de = term(emax - emin),
                emin = term(emin),
                dv = term(vrd - vrs),
                vrs = term(vrs),
            ),
            ChamberLaw::Linear { emax, epass, vrest } => format!(
                "({epass}+{emax}*{av})*({vv}-{vrest})",
                epass = term(epass),
                emax = term(emax),
                vrest = term(vrest),
            ),
            ChamberLaw::Exponential {
                emax,
                kxp,
                kxv,
                vaso,
            } => format!(
                "{av}*{emax}*({vv}-{vaso})+(1-{av})*{kxp}*(exp({kxv}*({vv}-{vaso}))-1)",
                emax = term(emax),
                vaso = term(vaso),
                kxp = term(kxp),
                kxv = term(kxv),
            ),
        };
        self.deck
            .behavioural(&format!("b_{name}"), x, GROUND, false, expr);
        self.deck
            .cccs(&format!("f_{name}_vol"), GROUND, vol, &vq, 1.0);
        if ch.l > 0.0 {
            let el = self
                .deck
                .inductor(&format!("l_{name}"), a, z, ch.l, Some(q_out0));
            ports.outlet[0] = Probe::current(&el, 1.0);
        } else {
            self.deck.merge(a, z);
        }
        ports.internals.push(Variable {
            name: var,
            quantity: Quantity::vector(1.0, Self::vnode(vol)),
            initial: v0,
        });
    }

    fn header(&self, source: &str, timing: &Timing) -> Vec<String> {
        let sim = &self.config.sim;
        let mut h = vec![
            format!("Imported by `hemospice zerod import` from {source}."),
            "Pressure = voltage, flow = current, in the units of the configuration (svZeroD's"
                .into(),
            "cgs: dyn/cm^2 and ml/s): 1 V = 1 pressure unit, 1 A = 1 flow unit, 1 F = 1 volume"
                .into(),
            "per pressure unit, 1 H = 1 pressure unit s^2 per volume. Chamber volumes are the"
                .into(),
            "voltages of 1 F capacitors.".into(),
            String::new(),
            format!(
                "Time: cardiac period T = {} s, {} cycles ({} simulated), svZeroD step dt = T/{} = {} s.",
                num(timing.period),
                sim.cycles,
                timing.cycles,
                sim.pts_per_cycle - 1,
                num(timing.dt)
            ),
            format!(
                "Output: {} at svZeroD's points{}.",
                if sim.output_all_cycles {
                    "all cycles"
                } else {
                    "the last cycle"
                },
                if sim.output_interval > 1 {
                    format!(", every {}th", sim.output_interval)
                } else {
                    String::new()
                }
            ),
        ];
        if let Some(eps) = timing.settle {
            h.push(format!(
                "svZeroD adds cycles until the mean cap flows and pressures change by < {}%",
                num(eps * 100.0)
            ));
            h.push(
                "between cycles (`hemospice zerod run` does too; this deck has the cycles above)."
                    .into(),
            );
        }
        h.push(format!(
            "Tolerances: reltol {} and steps of at most T/{} keep the deck converged well",
            num(timing.accuracy.reltol),
            num(timing.accuracy.steps_per_cycle)
        ));
        h.push(
            "below svZeroD's own step error; periodic waveforms are written out period by".into(),
        );
        h.push("period.".into());
        if self.steady {
            h.push("Initial state: svZeroD's steady state (boundary values at the means of".into());
            h.push("their samples at t = 0, their waveforms from t = 1e-6 T on).".into());
            let ic = &self.config.initial;
            if !ic.values.is_empty() || ic.pressure_all.is_some() || ic.flow_all.is_some() {
                h.push(
                    "initial_condition only starts svZeroD's relaxation to that state; the".into(),
                );
                h.push("deck does not use it.".into());
            }
        } else {
            h.push("Initial state: initial_condition (0 where not given), with UIC.".into());
            if sim.steady_initial {
                h.push("(svZeroD first relaxes a model with chambers for 31 steps of T/10;".into());
                h.push("the deck starts from initial_condition instead.)".into());
            }
        }
        h.push(String::new());
        h.push("Blocks (svZeroD name, type, JSON path) and their elements:".into());
        for note in &self.block_notes {
            h.push(format!("  {note}"));
        }
        h.push(String::new());
        h.push("Each connection A:B is the node a__b; its flow is a meter vq_a__b, or the".into());
        h.push("current of the inductor or source of a block on either side.".into());
        h
    }
}

/// `CORONARY_VAR_RES`'s Ram(t) as an expression of `time`.
fn var_resistance(vr: &VarRes, period: f64) -> String {
    let t = term(period);
    let tc = format!("(time-{t}*floor(time/{t}))");
    let pi = std::f64::consts::PI;
    let e = format!(
        "(({tc}<={tvc}) ? (0.5*(1-cos({kc}*{tc}))) : (({tc}<={tend}) ? \
         (0.5*(1+cos({kr}*({tc}-{tvc})))) : 0))",
        tvc = term(vr.t_vc),
        tend = term(vr.t_vc + vr.t_vr),
        kc = term(pi / vr.t_vc),
        kr = term(pi / vr.t_vr),
    );
    let (lo, hi) = (vr.ram_min.sqrt(), vr.ram_max.sqrt());
    format!("pow({}+{}*{e},2)", term(lo), term(hi - lo))
}
