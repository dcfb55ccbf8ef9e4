//! An svZeroDSolver configuration read into typed blocks and connections, checked for the
//! faults that would make a meaningless deck (each reported with its JSON path).
//!
//! Blocks are kept in svZeroDSolver's creation order (vessels, boundary conditions, junctions,
//! valves, chambers) and connections in its order (each vessel's inlet then outlet boundary
//! condition, then each junction's inlets and outlets, then each valve's upstream and
//! downstream block): that order is the order of its output variables.
//! A connection `A:B` carries one pressure and one flow, positive from `A` into `B`.

use super::activation::Activation;
use super::json::{ConfigError, Node, Result};
use super::series::Series;
use serde_json::Value;
use std::collections::BTreeMap;

/// Simulation settings (`simulation_parameters`), with svZeroDSolver's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    pub cycles: usize,
    pub pts_per_cycle: usize,
    pub output_all_cycles: bool,
    pub output_variable_based: bool,
    pub output_mean_only: bool,
    pub output_derivative: bool,
    pub output_interval: usize,
    pub steady_initial: bool,
    /// `use_cycle_to_cycle_error`: the allowed relative change of the mean flow and pressure
    /// at the vessel caps between the last two cycles (a fraction).
    pub cycle_to_cycle: Option<f64>,
    /// `cardiac_period`, when given.
    pub cardiac_period: Option<f64>,
    /// `rho_infty`, the spectral radius of svZeroD's generalized-α integrator at infinite
    /// step (it defines the derivatives svZeroD reports).
    pub rho_infty: f64,
}

/// One svZeroD block: its name, where it is in the file, what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub name: String,
    /// JSON path of the block's entry, e.g. `vessels[2]`.
    pub path: String,
    pub kind: Kind,
}

/// The block types and their parameters (svZeroD's names in the comments).
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// `BloodVessel`: R, then the stenosis drop S·|Q_in|·Q_in, C to ground, L.
    BloodVessel { r: f64, c: f64, l: f64, s: f64 },
    /// `BloodVesselCRL`: C to ground at the inlet, then R, S·|Q_out|·Q_out, L.
    BloodVesselCrl { r: f64, c: f64, l: f64, s: f64 },
    /// `BloodVesselRC`: Cp·dP_in/dt = Q_in − (P_in − P_out)/Rpd, Q_out = Q_in.
    BloodVesselRc { rpd: f64, cp: f64 },
    /// `NORMAL_JUNCTION`: one pressure, mass conserved.
    Junction,
    /// `BloodVesselJunction`: an R–S–L branch from the inlet to each outlet.
    BloodVesselJunction {
        r: Vec<f64>,
        l: Vec<f64>,
        s: Vec<f64>,
    },
    /// `FLOW`: prescribed flow.
    Flow(Series),
    /// `PRESSURE`: prescribed pressure.
    Pressure(Series),
    /// `RESISTANCE`: P − Pd = R·Q.
    Resistance { r: f64, pd: f64 },
    /// `RCR`: Rp, C to ground, Rd to Pd.
    Rcr { rp: f64, c: f64, rd: f64, pd: f64 },
    /// `CORONARY` (`Ra1`, `Ra2`, `Rv1`, `Ca`, `Cc`, `Pim`, `P_v`): Ra, Ca to ground, Ram,
    /// Cim to the intramyocardial pressure Pim(t), Rv to Pv.
    Coronary {
        ra: f64,
        ram: f64,
        rv: f64,
        ca: f64,
        cim: f64,
        pim: Series,
        pv: f64,
        /// `CORONARY_VAR_RES`: Ram(t) between `Ra2_min` and `Ra2_max`.
        var_res: Option<VarRes>,
    },
    /// `ClosedLoopRCR`: Rp, C to ground, Rd, connected on both sides.
    ClosedLoopRcr { rp: f64, c: f64, rd: f64 },
    /// `ValveTanh`: P_in − P_out = Q·(Rmin + (Rmax − Rmin)·½(1 + tanh(k(P_out − P_in)))).
    ValveTanh { rmax: f64, rmin: f64, k: f64 },
    /// `PiecewiseValve`: Rmin when P_out < P_in, else Rmax.
    PiecewiseValve { rmax: f64, rmin: f64 },
    /// `ChamberElastanceInductor` and `LinearElastanceChamber` (then `l` = 0):
    /// P_in = E(t)(V − Vrest(t)), dV/dt = Q_in − Q_out, P_in − P_out = L·dQ_out/dt.
    Chamber(Chamber),
}

/// `CORONARY_VAR_RES`'s microvascular resistance
/// Ram(t) = ((√Rmax − √Rmin)·e(t) + √Rmin)², e(t) a raised cosine over T_vc + T_vr.
#[derive(Debug, Clone, PartialEq)]
pub struct VarRes {
    pub ram_min: f64,
    pub ram_max: f64,
    pub t_vc: f64,
    pub t_vr: f64,
}

/// A time-varying elastance chamber.
#[derive(Debug, Clone, PartialEq)]
pub struct Chamber {
    pub law: ChamberLaw,
    /// Outflow inductance (`Impedance`), 0 for `LinearElastanceChamber`.
    pub l: f64,
    pub activation: Activation,
}

/// How a chamber's pressure follows its volume V and activation A(t).
#[derive(Debug, Clone, PartialEq)]
pub enum ChamberLaw {
    /// `ChamberElastanceInductor`: E = (Emax − Emin)A + Emin,
    /// Vrest = (1 − A)(Vrd − Vrs) + Vrs, P = E(V − Vrest).
    Elastance {
        emax: f64,
        emin: f64,
        vrd: f64,
        vrs: f64,
    },
    /// `LinearElastanceChamber`: P = (Epass + Emax·A)(V − Vrest).
    Linear { emax: f64, epass: f64, vrest: f64 },
    /// `ChamberElastanceInductorExponential`:
    /// P = A·Emax(V − Vaso) + (1 − A)·Kxp(exp(Kxv(V − Vaso)) − 1).
    Exponential {
        emax: f64,
        kxp: f64,
        kxv: f64,
        vaso: f64,
    },
}

impl Kind {
    /// svZeroD's type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::BloodVessel { .. } => "BloodVessel",
            Kind::BloodVesselCrl { .. } => "BloodVesselCRL",
            Kind::BloodVesselRc { .. } => "BloodVesselRC",
            Kind::Junction => "NORMAL_JUNCTION",
            Kind::BloodVesselJunction { .. } => "BloodVesselJunction",
            Kind::Flow(_) => "FLOW",
            Kind::Pressure(_) => "PRESSURE",
            Kind::Resistance { .. } => "RESISTANCE",
            Kind::Rcr { .. } => "RCR",
            Kind::Coronary { var_res: None, .. } => "CORONARY",
            Kind::Coronary { .. } => "CORONARY_VAR_RES",
            Kind::ClosedLoopRcr { .. } => "ClosedLoopRCR",
            Kind::ValveTanh { .. } => "ValveTanh",
            Kind::PiecewiseValve { .. } => "PiecewiseValve",
            Kind::Chamber(c) => match c.law {
                ChamberLaw::Elastance { .. } => "ChamberElastanceInductor",
                ChamberLaw::Linear { .. } => "LinearElastanceChamber",
                ChamberLaw::Exponential { .. } => "ChamberElastanceInductorExponential",
            },
        }
    }

    /// Blocks svZeroD writes in its vessel-based output (`name, time, flow_in, …`).
    pub fn in_vessel_output(&self) -> bool {
        matches!(
            self,
            Kind::BloodVessel { .. }
                | Kind::BloodVesselCrl { .. }
                | Kind::PiecewiseValve { .. }
                | Kind::Chamber(Chamber {
                    law: ChamberLaw::Linear { .. },
                    ..
                })
        )
    }

    fn is_boundary(&self) -> bool {
        matches!(
            self,
            Kind::Flow(_)
                | Kind::Pressure(_)
                | Kind::Resistance { .. }
                | Kind::Rcr { .. }
                | Kind::Coronary { .. }
        )
    }

    /// The time series among the parameters.
    pub fn series(&self) -> Vec<&Series> {
        match self {
            Kind::Flow(s) | Kind::Pressure(s) => vec![s],
            Kind::Coronary { pim, .. } => vec![pim],
            _ => Vec::new(),
        }
    }
}

/// A connection from block `up` to block `down` (indices into [`Config::blocks`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    pub up: usize,
    pub down: usize,
    /// Made by a vessel's own `boundary_conditions` (svZeroD's vessel caps).
    pub named_by_vessel: bool,
}

/// `initial_condition`: values by svZeroD variable name, and the `pressure_all` / `flow_all`
/// defaults.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Initial {
    pub values: BTreeMap<String, f64>,
    pub pressure_all: Option<f64>,
    pub flow_all: Option<f64>,
}

impl Initial {
    /// The initial value of variable `name` (svZeroD's rule: the named value, else
    /// `pressure_all` for `pressure:*` and `P_c:*`, `flow_all` for `flow:*`, else 0).
    pub fn value(&self, name: &str) -> f64 {
        if let Some(v) = self.values.get(name) {
            return *v;
        }
        if name.starts_with("pressure:") || name.starts_with("P_c:") {
            return self.pressure_all.unwrap_or(0.0);
        }
        if name.starts_with("flow:") {
            return self.flow_all.unwrap_or(0.0);
        }
        0.0
    }
}

/// A whole configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub sim: SimParams,
    pub blocks: Vec<Block>,
    pub connections: Vec<Connection>,
    pub initial: Initial,
    /// The cardiac period: from the time series, the closed-loop blocks or
    /// `cardiac_period` (all must agree), else 1 s.
    pub period: f64,
}

/// Block types svZeroDSolver has that hemospice does not import, and why.
pub const UNSUPPORTED: &[(&str, &str)] = &[
    (
        "ClosedLoopHeartAndPulmonary",
        "a whole heart and pulmonary circulation in one block (atrial and ventricular \
         elastances with exponential passive laws, four valves switched on the sign of \
         their flow and pressure, the pulmonary RC); import its parts as separate chambers, \
         valves and vessels instead (as svZeroD's `_decomposed` case does)",
    ),
    (
        "ClosedLoopCoronaryLeft",
        "its intramyocardial pressure is the ventricular pressure of a \
         ClosedLoopHeartAndPulmonary block, which is not imported",
    ),
    (
        "ClosedLoopCoronaryRight",
        "its intramyocardial pressure is the ventricular pressure of a \
         ClosedLoopHeartAndPulmonary block, which is not imported",
    ),
    (
        "ChamberSphere",
        "a spherical-shell chamber with active stress as an internal ODE state and \
         nonlinear wall mechanics: not expressible with the element set",
    ),
    (
        "resistive_junction",
        "not documented as a configuration block by svZeroDSolver",
    ),
];

fn unsupported(node: &Node<'_>, type_name: &str) -> ConfigError {
    match UNSUPPORTED.iter().find(|(name, _)| *name == type_name) {
        Some((_, why)) => node.error(format!(
            "block type {type_name} is not supported by hemospice zerod: {why}"
        )),
        None => node.error(format!("unknown block type {type_name}")),
    }
}

/// Parse and check a configuration.
pub fn parse(text: &str) -> Result<Config> {
    let value: Value = serde_json::from_str(text).map_err(|e| {
        ConfigError::new(
            "",
            format!(
                "malformed JSON at line {} column {}: {e}",
                e.line(),
                e.column()
            ),
        )
    })?;
    let root = Node::root(&value);
    root.object()?;
    for (key, why) in [
        (
            "external_solver_coupling_blocks",
            "coupling to an external (3D) solver",
        ),
        ("closed_loop_blocks", "ClosedLoopHeartAndPulmonary"),
        ("calibration_parameters", "svZeroDCalibrator input"),
    ] {
        if let Some(node) = root.opt(key)? {
            let nonempty = node.value.as_array().is_none_or(|a| !a.is_empty());
            if key == "closed_loop_blocks" && nonempty {
                let first = node.items()?.into_iter().next();
                if let Some(block) = first {
                    let t = block.get_string("closed_loop_type")?;
                    return Err(unsupported(&block, t));
                }
            }
            if nonempty {
                return Err(node.error(format!("{why} is not supported by hemospice zerod")));
            }
        }
    }
    let sim = sim_params(&root.get("simulation_parameters")?)?;
    let mut builder = Builder::default();
    for v in opt_items(&root, "vessels")? {
        builder.vessel(&v)?;
    }
    for bc in root.get("boundary_conditions")?.items()? {
        builder.boundary(&bc)?;
    }
    for j in opt_items(&root, "junctions")? {
        builder.junction(&j)?;
    }
    for v in opt_items(&root, "valves")? {
        builder.valve(&v)?;
    }
    for c in opt_items(&root, "chambers")? {
        builder.chamber(&c)?;
    }
    let initial = initial_condition(&root)?;
    if let Some(d) = root.opt("initial_condition_d")? {
        d.object()?;
    }
    let (blocks, connections) = builder.finish()?;
    let period = period(&blocks, &sim, &root)?;
    Ok(Config {
        sim,
        blocks,
        connections,
        initial,
        period,
    })
}

fn opt_items<'a>(root: &Node<'a>, key: &str) -> Result<Vec<Node<'a>>> {
    match root.opt(key)? {
        Some(list) => list.items(),
        None => Ok(Vec::new()),
    }
}

fn count(node: &Node<'_>, key: &str) -> Result<Option<usize>> {
    match node.opt(key)? {
        None => Ok(None),
        Some(n) => {
            let i = n.integer()?;
            usize::try_from(i)
                .ok()
                .filter(|&c| c >= 1)
                .map(Some)
                .ok_or_else(|| n.error("expected a positive whole number"))
        }
    }
}

fn sim_params(node: &Node<'_>) -> Result<SimParams> {
    if node.opt_bool("coupled_simulation")? == Some(true) {
        return Err(node.error(
            "coupled_simulation: coupling to an external solver is not supported by hemospice \
             zerod",
        ));
    }
    let cycles = count(node, "number_of_cardiac_cycles")?.ok_or_else(|| {
        ConfigError::new(
            format!("{}.number_of_cardiac_cycles", node.path),
            "missing (this key is required)",
        )
    })?;
    let pts = count(node, "number_of_time_pts_per_cardiac_cycle")?.ok_or_else(|| {
        ConfigError::new(
            format!("{}.number_of_time_pts_per_cardiac_cycle", node.path),
            "missing (this key is required)",
        )
    })?;
    if pts < 2 {
        return Err(ConfigError::new(
            format!("{}.number_of_time_pts_per_cardiac_cycle", node.path),
            "must be at least 2",
        ));
    }
    let cycle_to_cycle = if node.opt_bool("use_cycle_to_cycle_error")? == Some(true) {
        if cycles < 2 {
            return Err(
                node.error("use_cycle_to_cycle_error needs number_of_cardiac_cycles of at least 2")
            );
        }
        let percent = node
            .opt_number("sim_cycle_to_cycle_percent_error")?
            .unwrap_or(1.0);
        if !(percent > 0.0 && percent < 100.0) {
            return Err(node.error("sim_cycle_to_cycle_percent_error must be in (0, 100)"));
        }
        Some(percent / 100.0)
    } else {
        None
    };
    let cardiac_period = match node.opt_number("cardiac_period")? {
        Some(p) if p > 0.0 => Some(p),
        _ => None,
    };
    node.opt_number("absolute_tolerance")?;
    let rho_infty = node.opt_number("rho_infty")?.unwrap_or(0.5);
    if !(0.0..=1.0).contains(&rho_infty) {
        return Err(ConfigError::new(
            format!("{}.rho_infty", node.path),
            format!("{rho_infty} must be in [0, 1]"),
        ));
    }
    node.opt_integer("maximum_nonlinear_iterations")?;
    Ok(SimParams {
        cycles,
        pts_per_cycle: pts,
        output_all_cycles: node.opt_bool("output_all_cycles")?.unwrap_or(false),
        output_variable_based: node.opt_bool("output_variable_based")?.unwrap_or(false),
        output_mean_only: node.opt_bool("output_mean_only")?.unwrap_or(false),
        output_derivative: node.opt_bool("output_derivative")?.unwrap_or(false),
        output_interval: count(node, "output_interval")?.unwrap_or(1),
        steady_initial: node.opt_bool("steady_initial")?.unwrap_or(true),
        cycle_to_cycle,
        cardiac_period,
        rho_infty,
    })
}

fn initial_condition(root: &Node<'_>) -> Result<Initial> {
    let mut initial = Initial::default();
    if let Some(ic) = root.opt("initial_condition")? {
        for (key, _) in ic.object()? {
            let value = ic.get_number(key)?;
            match key.as_str() {
                "pressure_all" => initial.pressure_all = Some(value),
                "flow_all" => initial.flow_all = Some(value),
                _ => {
                    initial.values.insert(key.clone(), value);
                }
            }
        }
    }
    Ok(initial)
}

/// A connection by block name, with the JSON path that made it.
struct PendingConnection {
    up: String,
    down: String,
    path: String,
}

#[derive(Default)]
struct Builder {
    blocks: Vec<Block>,
    /// `vessel_id` → vessel name.
    vessel_ids: BTreeMap<i64, String>,
    pending: Vec<PendingConnection>,
}

impl Builder {
    fn add(&mut self, node: &Node<'_>, name: &str, kind: Kind) -> Result<()> {
        if name.is_empty() {
            return Err(node.error("block name is empty"));
        }
        if let Some(other) = self.blocks.iter().find(|b| b.name == name) {
            return Err(node.error(format!(
                "block name {name} is already used by {}",
                other.path
            )));
        }
        self.blocks.push(Block {
            name: name.to_string(),
            path: node.path.clone(),
            kind,
        });
        Ok(())
    }

    fn connect(&mut self, up: &str, down: &str, path: String) {
        self.pending.push(PendingConnection {
            up: up.to_string(),
            down: down.to_string(),
            path,
        });
    }

    fn vessel(&mut self, v: &Node<'_>) -> Result<()> {
        let name = v.get_string("vessel_name")?;
        let id = v.get("vessel_id")?.integer()?;
        let type_node = v.get("zero_d_element_type")?;
        let type_name = type_node.string()?;
        let values = v.get("zero_d_element_values")?;
        let kind = match type_name {
            "BloodVessel" | "BloodVesselCRL" => {
                values.only_keys(&["R_poiseuille", "C", "L", "stenosis_coefficient"])?;
                let r = values.get_number("R_poiseuille")?;
                let c = values.opt_number("C")?.unwrap_or(0.0);
                let l = values.opt_number("L")?.unwrap_or(0.0);
                let s = values.opt_number("stenosis_coefficient")?.unwrap_or(0.0);
                non_negative(&values, &[("R_poiseuille", r), ("C", c), ("L", l)])?;
                if type_name == "BloodVessel" {
                    Kind::BloodVessel { r, c, l, s }
                } else {
                    Kind::BloodVesselCrl { r, c, l, s }
                }
            }
            "BloodVesselRC" => {
                values.only_keys(&["Rpd", "Cp"])?;
                let rpd = values.get_number("Rpd")?;
                let cp = values.get_number("Cp")?;
                positive(&values, &[("Rpd", rpd)])?;
                non_negative(&values, &[("Cp", cp)])?;
                Kind::BloodVesselRc { rpd, cp }
            }
            other => return Err(unsupported(&type_node, other)),
        };
        if let Some(previous) = self.vessel_ids.insert(id, name.to_string()) {
            return Err(v.get("vessel_id")?.error(format!(
                "vessel_id {id} is already used by vessel {previous}"
            )));
        }
        self.add(v, name, kind)?;
        if let Some(bcs) = v.opt("boundary_conditions")? {
            bcs.only_keys(&["inlet", "outlet"])?;
            if let Some(inlet) = bcs.opt("inlet")? {
                self.connect(inlet.string()?, name, inlet.path.clone());
            }
            if let Some(outlet) = bcs.opt("outlet")? {
                self.connect(name, outlet.string()?, outlet.path.clone());
            }
        }
        Ok(())
    }

    fn boundary(&mut self, bc: &Node<'_>) -> Result<()> {
        let name = bc.get_string("bc_name")?;
        let type_node = bc.get("bc_type")?;
        let type_name = type_node.string()?;
        let values = bc.get("bc_values")?;
        let kind = match type_name {
            "FLOW" => {
                values.only_keys(&["Q", "t"])?;
                Kind::Flow(Series::read(&values, "Q")?)
            }
            "PRESSURE" => {
                values.only_keys(&["P", "t"])?;
                Kind::Pressure(Series::read(&values, "P")?)
            }
            "RESISTANCE" => {
                values.only_keys(&["R", "Pd"])?;
                let r = values.get_number("R")?;
                positive(&values, &[("R", r)])?;
                Kind::Resistance {
                    r,
                    pd: values.get_number("Pd")?,
                }
            }
            "RCR" => {
                values.only_keys(&["Rp", "C", "Rd", "Pd"])?;
                let (rp, c, rd) = (
                    values.get_number("Rp")?,
                    values.get_number("C")?,
                    values.get_number("Rd")?,
                );
                non_negative(&values, &[("Rp", rp), ("C", c)])?;
                positive(&values, &[("Rd", rd)])?;
                Kind::Rcr {
                    rp,
                    c,
                    rd,
                    pd: values.opt_number("Pd")?.unwrap_or(0.0),
                }
            }
            "CORONARY" | "CORONARY_VAR_RES" => {
                let var = type_name == "CORONARY_VAR_RES";
                let mut keys = vec!["Ra1", "Rv1", "Ca", "Cc", "t", "Pim", "P_v"];
                keys.extend(if var {
                    ["Ra2_min", "Ra2_max", "T_vc", "T_vr"].as_slice()
                } else {
                    ["Ra2"].as_slice()
                });
                keys.push("closed_loop_outlet");
                values.only_keys(&keys)?;
                if values.opt_bool("closed_loop_outlet")? == Some(true) {
                    return Err(values.error(
                        "closed_loop_outlet: coronary outlets into a ClosedLoopHeartAndPulmonary \
                         block are not supported by hemospice zerod",
                    ));
                }
                let (ra, rv, ca, cim) = (
                    values.get_number("Ra1")?,
                    values.get_number("Rv1")?,
                    values.get_number("Ca")?,
                    values.get_number("Cc")?,
                );
                non_negative(&values, &[("Ra1", ra), ("Ca", ca), ("Cc", cim)])?;
                positive(&values, &[("Rv1", rv)])?;
                let var_res = if var {
                    let vr = VarRes {
                        ram_min: values.get_number("Ra2_min")?,
                        ram_max: values.get_number("Ra2_max")?,
                        t_vc: values.get_number("T_vc")?,
                        t_vr: values.get_number("T_vr")?,
                    };
                    positive(
                        &values,
                        &[
                            ("Ra2_min", vr.ram_min),
                            ("Ra2_max", vr.ram_max),
                            ("T_vc", vr.t_vc),
                            ("T_vr", vr.t_vr),
                        ],
                    )?;
                    Some(vr)
                } else {
                    None
                };
                let ram = if var {
                    0.0
                } else {
                    let ram = values.get_number("Ra2")?;
                    non_negative(&values, &[("Ra2", ram)])?;
                    ram
                };
                Kind::Coronary {
                    ra,
                    ram,
                    rv,
                    ca,
                    cim,
                    pim: Series::read(&values, "Pim")?,
                    pv: values.get_number("P_v")?,
                    var_res,
                }
            }
            "ClosedLoopRCR" => {
                values.only_keys(&["Rp", "C", "Rd", "closed_loop_outlet"])?;
                if values.opt_bool("closed_loop_outlet")? == Some(true) {
                    return Err(values.error(
                        "closed_loop_outlet: outlets into a ClosedLoopHeartAndPulmonary block \
                         are not supported by hemospice zerod",
                    ));
                }
                let (rp, c, rd) = (
                    values.get_number("Rp")?,
                    values.get_number("C")?,
                    values.get_number("Rd")?,
                );
                non_negative(&values, &[("Rp", rp), ("C", c), ("Rd", rd)])?;
                Kind::ClosedLoopRcr { rp, c, rd }
            }
            other => return Err(unsupported(&type_node, other)),
        };
        self.add(bc, name, kind)
    }

    fn junction(&mut self, j: &Node<'_>) -> Result<()> {
        let name = j.get_string("junction_name")?;
        let type_node = j.get("junction_type")?;
        let type_name = type_node.string()?;
        let mut inlets = Vec::new();
        let mut outlets = Vec::new();
        let by_id = j.opt("inlet_vessels")?.is_some() || j.opt("outlet_vessels")?.is_some();
        if by_id {
            for (key, list) in [
                ("inlet_vessels", &mut inlets),
                ("outlet_vessels", &mut outlets),
            ] {
                for item in j.get(key)?.items()? {
                    let id = item.integer()?;
                    let vessel = self.vessel_ids.get(&id).ok_or_else(|| {
                        item.error(format!(
                            "junction {name} names vessel_id {id}, but no vessel has that id"
                        ))
                    })?;
                    list.push((vessel.clone(), item.path.clone()));
                }
            }
        } else {
            for (key, list) in [
                ("inlet_blocks", &mut inlets),
                ("outlet_blocks", &mut outlets),
            ] {
                for item in j.get(key)?.items()? {
                    list.push((item.string()?.to_string(), item.path.clone()));
                }
            }
        }
        let kind = match type_name {
            "NORMAL_JUNCTION" => Kind::Junction,
            "BloodVesselJunction" => {
                let values = j.get("junction_values")?;
                values.only_keys(&["R_poiseuille", "C", "L", "stenosis_coefficient"])?;
                let n = outlets.len();
                let list = |key: &str| -> Result<Vec<f64>> {
                    let node = values.get(key)?;
                    let v = node.numbers()?;
                    if v.len() != n {
                        return Err(node.error(format!(
                            "expected {n} values, one per outlet vessel, found {}",
                            v.len()
                        )));
                    }
                    Ok(v)
                };
                let (r, l, s) = (
                    list("R_poiseuille")?,
                    list("L")?,
                    list("stenosis_coefficient")?,
                );
                if let Some(c) = values.opt("C")? {
                    if c.numbers()?.iter().any(|&x| x != 0.0) {
                        return Err(c.error(
                            "BloodVesselJunction has no capacitance (svZeroD ignores C \
                             here); set it to 0 or remove it",
                        ));
                    }
                }
                Kind::BloodVesselJunction { r, l, s }
            }
            other => return Err(unsupported(&type_node, other)),
        };
        self.add(j, name, kind)?;
        for (vessel, path) in inlets {
            self.connect(&vessel, name, path);
        }
        for (vessel, path) in outlets {
            self.connect(name, &vessel, path);
        }
        Ok(())
    }

    fn valve(&mut self, v: &Node<'_>) -> Result<()> {
        let name = v.get_string("name")?;
        let type_node = v.get("type")?;
        let params = v.get("params")?;
        let kind = match type_node.string()? {
            "ValveTanh" => {
                params.only_keys(&[
                    "Rmax",
                    "Rmin",
                    "Steepness",
                    "upstream_block",
                    "downstream_block",
                ])?;
                let (rmax, rmin, k) = (
                    params.get_number("Rmax")?,
                    params.get_number("Rmin")?,
                    params.get_number("Steepness")?,
                );
                positive(&params, &[("Rmax", rmax), ("Rmin", rmin)])?;
                Kind::ValveTanh { rmax, rmin, k }
            }
            "PiecewiseValve" => {
                params.only_keys(&["Rmax", "Rmin", "upstream_block", "downstream_block"])?;
                let (rmax, rmin) = (params.get_number("Rmax")?, params.get_number("Rmin")?);
                positive(&params, &[("Rmax", rmax), ("Rmin", rmin)])?;
                Kind::PiecewiseValve { rmax, rmin }
            }
            other => return Err(unsupported(&type_node, other)),
        };
        self.add(v, name, kind)?;
        let up = params.get("upstream_block")?;
        let down = params.get("downstream_block")?;
        self.connect(up.string()?, name, up.path.clone());
        self.connect(name, down.string()?, down.path.clone());
        Ok(())
    }

    fn chamber(&mut self, c: &Node<'_>) -> Result<()> {
        let name = c.get_string("name")?;
        let type_node = c.get("type")?;
        let values = c.get("values")?;
        let (law, l) = match type_node.string()? {
            "ChamberElastanceInductor" => {
                values.only_keys(&["Impedance", "Emax", "Emin", "Vrd", "Vrs"])?;
                (
                    ChamberLaw::Elastance {
                        emax: values.get_number("Emax")?,
                        emin: values.get_number("Emin")?,
                        vrd: values.get_number("Vrd")?,
                        vrs: values.get_number("Vrs")?,
                    },
                    values.get_number("Impedance")?,
                )
            }
            "LinearElastanceChamber" => {
                values.only_keys(&["Emax", "Epass", "Vrest"])?;
                (
                    ChamberLaw::Linear {
                        emax: values.get_number("Emax")?,
                        epass: values.get_number("Epass")?,
                        vrest: values.get_number("Vrest")?,
                    },
                    0.0,
                )
            }
            "ChamberElastanceInductorExponential" => {
                values.only_keys(&["Emax", "Impedance", "Kxp", "Kxv", "Vaso"])?;
                (
                    ChamberLaw::Exponential {
                        emax: values.get_number("Emax")?,
                        kxp: values.get_number("Kxp")?,
                        kxv: values.get_number("Kxv")?,
                        vaso: values.get_number("Vaso")?,
                    },
                    values.get_number("Impedance")?,
                )
            }
            other => return Err(unsupported(&type_node, other)),
        };
        non_negative(&values, &[("Impedance", l)])?;
        let activation = Activation::read(&c.get("activation_function")?)?;
        self.add(c, name, Kind::Chamber(Chamber { law, l, activation }))
    }

    /// Resolve connections by name and check that every block is connected as its type
    /// needs.
    fn finish(self) -> Result<(Vec<Block>, Vec<Connection>)> {
        let index = |name: &str, path: &str| -> Result<usize> {
            self.blocks
                .iter()
                .position(|b| b.name == name)
                .ok_or_else(|| ConfigError::new(path, format!("no block is named {name}")))
        };
        let mut connections = Vec::new();
        for p in &self.pending {
            let c = Connection {
                up: index(&p.up, &p.path)?,
                down: index(&p.down, &p.path)?,
                named_by_vessel: p.path.starts_with("vessels["),
            };
            if c.up == c.down {
                return Err(ConfigError::new(
                    &p.path,
                    format!("block {} is connected to itself", p.up),
                ));
            }
            if connections
                .iter()
                .any(|o: &Connection| (o.up, o.down) == (c.up, c.down))
            {
                return Err(ConfigError::new(
                    &p.path,
                    format!("{} and {} are connected twice", p.up, p.down),
                ));
            }
            connections.push(c);
        }
        for (i, b) in self.blocks.iter().enumerate() {
            let ins = connections.iter().filter(|c| c.down == i).count();
            let outs = connections.iter().filter(|c| c.up == i).count();
            let what = format!("{} ({})", b.path, b.name);
            let fault = if b.kind.is_boundary() {
                let terminal = matches!(
                    b.kind,
                    Kind::Resistance { .. } | Kind::Rcr { .. } | Kind::Coronary { .. }
                );
                match ins + outs {
                    1 if terminal && outs == 1 => Some(format!(
                        "{} at a vessel inlet is not supported: svZeroD's {} equations take \
                         the flow as entering the boundary condition (use it at an outlet)",
                        b.kind.type_name(),
                        b.kind.type_name()
                    )),
                    0 => Some(
                        "never used: no vessel, junction or valve connects to this boundary \
                         condition"
                            .to_string(),
                    ),
                    1 => None,
                    n => Some(format!(
                        "connected {n} times; a boundary condition has one end"
                    )),
                }
            } else {
                let (need_in, need_out) = match &b.kind {
                    Kind::Junction => (None, None),
                    Kind::BloodVesselJunction { r, .. } => (Some(1), Some(r.len())),
                    _ => (Some(1), Some(1)),
                };
                let side = |n: usize, need: Option<usize>, end: &str| -> Option<String> {
                    match need {
                        Some(k) if n != k => Some(if n == 0 {
                            format!(
                                "no {end} connection (connected on one side only): name it in \
                                 its boundary_conditions, a junction or a valve"
                            )
                        } else {
                            format!("{n} {end} connections, expected {k}")
                        }),
                        None if n == 0 => Some(format!("no {end} connection")),
                        _ => None,
                    }
                };
                side(ins, need_in, "inlet").or_else(|| side(outs, need_out, "outlet"))
            };
            if let Some(fault) = fault {
                return Err(ConfigError::new(what, fault));
            }
        }
        Ok((self.blocks, connections))
    }
}

fn non_negative(node: &Node<'_>, values: &[(&str, f64)]) -> Result<()> {
    for (key, v) in values {
        if *v < 0.0 {
            return Err(ConfigError::new(
                format!("{}.{key}", node.path),
                format!("{v} is negative"),
            ));
        }
    }
    Ok(())
}

fn positive(node: &Node<'_>, values: &[(&str, f64)]) -> Result<()> {
    for (key, v) in values {
        if *v <= 0.0 {
            return Err(ConfigError::new(
                format!("{}.{key}", node.path),
                format!("{v} must be positive"),
            ));
        }
    }
    Ok(())
}

/// The cardiac period (svZeroD's rules: every time series and `cardiac_period` must agree
/// exactly; 1 s when none gives one).
fn period(blocks: &[Block], sim: &SimParams, root: &Node<'_>) -> Result<f64> {
    let mut found: Option<(f64, String)> = None;
    for b in blocks {
        for s in b.kind.series() {
            if let Some(p) = s.period() {
                match &found {
                    Some((q, at)) if *q != p => {
                        return Err(ConfigError::new(
                            &b.path,
                            format!(
                                "inconsistent cardiac cycle period: this block's time series \
                                 spans {p} s, {at}'s spans {q} s"
                            ),
                        ))
                    }
                    Some(_) => {}
                    None => found = Some((p, b.path.clone())),
                }
            }
        }
    }
    match (found, sim.cardiac_period) {
        (Some((p, at)), Some(q)) if p != q => Err(ConfigError::new(
            format!("{}.cardiac_period", root.get("simulation_parameters")?.path),
            format!("inconsistent cardiac cycle period: {q} s, but {at}'s time series spans {p} s"),
        )),
        (Some((p, _)), _) => Ok(p),
        (None, Some(q)) => Ok(q),
        (None, None) => Ok(1.0),
    }
}
