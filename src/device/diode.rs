//! Shockley junction diode: ngspice `D` model, level 1, at the nominal temperature 27 °C.
//!
//! Units: volts, amperes, siemens, coulombs, farads, seconds. `vd` is the junction voltage
//! anode → cathode (series resistance excluded: the engine puts `RS/area` between the anode
//! and an internal node, see [`series_resistance`]). `Vt = k·T/q` with ngspice's constants
//! (k = 1.38064852e-23 J/K, q = 1.6021766208e-19 C, T = 300.15 K), `Vte = N·Vt`,
//! `IS' = IS·area`, `CJO' = CJO·area`.
//!
//! Current (`BV'` is the breakdown voltage matched to IBV, see below):
//!
//! | region                 | current `Id`                              |
//! |------------------------|-------------------------------------------|
//! | `vd ≥ −3·Vte`          | `IS'·(exp(vd/Vte) − 1)`                   |
//! | `−BV' ≤ vd < −3·Vte`   | `−IS'·(1 + (3·Vte/(e·vd))³)`              |
//! | `vd < −BV'` (BV given) | `−IS'·exp(−(BV' + vd)/Vte)`               |
//!
//! GMIN is added in parallel: `I = Id + GMIN·vd`, `g = dId/dvd + GMIN`.
//!
//! Breakdown matching (as ngspice's temperature update does): with `IBV` not scaled by area,
//! if `IBV < IS'·BV/Vt` then `IBV` is raised to that and `BV' = BV`; otherwise `BV'` solves
//! `IS'·(exp((BV − BV')/Vte) − 1 + BV'/Vt) = IBV` by ngspice's fixed-point iteration (start
//! `BV − Vte·ln(1 + IBV/IS')`, at most 25 steps, stop within 1e-3·IBV), so `I(−BV) ≈ −IBV`.
//! The breakdown emission coefficient NBV is N (ngspice's default; NBV itself is not supported).
//!
//! Charge `Q = Qdep + TT·Id` and capacitance `C = dQ/dvd = Cdep + TT·dId/dvd` (GMIN excluded),
//! with `M' = min(M, 0.9)` and `VJ' = min(VJ, 1/FC)` (ngspice limits both, with a warning: see
//! [`DiodeModel::warnings`]):
//!
//! - `vd < FC·VJ'`: `Qdep = CJO'·VJ'·(1 − (1 − vd/VJ')^(1−M'))/(1 − M')`,
//!   `Cdep = CJO'·(1 − vd/VJ')^(−M')`;
//! - `vd ≥ FC·VJ'` (linear extension of the capacitance): with `F1 = VJ'·(1 − (1−FC)^(1−M'))/(1−M')`,
//!   `F2 = (1−FC)^(1+M')`, `F3 = 1 − FC·(1+M')`:
//!   `Qdep = CJO'·F1 + CJO'/F2·(F3·(vd − FC·VJ') + M'/(2·VJ')·(vd² − (FC·VJ')²))`,
//!   `Cdep = CJO'/F2·(F3 + M'·vd/VJ')`.
//!
//! Newton limiting: see [`limit_junction_voltage`] and [`DiodeJunction::limit`].

use std::f64::consts::{E, SQRT_2};

/// Boltzmann constant, J/K (the value ngspice uses).
pub const BOLTZMANN: f64 = 1.380_648_52e-23;
/// Elementary charge, C (the value ngspice uses).
pub const ELEMENTARY_CHARGE: f64 = 1.602_176_620_8e-19;
/// ngspice's nominal temperature, 27 °C in kelvin.
pub const NOMINAL_TEMPERATURE_K: f64 = 300.15;
/// ngspice's upper limit on the grading coefficient (`DIOgradingCoeffMax`).
const GRADING_COEFFICIENT_MAX: f64 = 0.9;
/// Relative tolerance of ngspice's breakdown-current match (its default RELTOL).
const BREAKDOWN_MATCH_RELTOL: f64 = 1e-3;
/// Iteration limit of ngspice's breakdown-current match.
const BREAKDOWN_MATCH_ITERATIONS: usize = 25;

/// Model card parameters, ngspice defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct DiodeModel {
    pub is: f64,
    pub n: f64,
    pub rs: f64,
    pub cjo: f64,
    pub vj: f64,
    pub m: f64,
    pub fc: f64,
    pub tt: f64,
    /// Reverse breakdown voltage (positive number); `f64::INFINITY` = no breakdown.
    pub bv: f64,
    pub ibv: f64,
}

/// The junction's state at one trial voltage (series resistance excluded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiodeOperatingPoint {
    /// Current anode→cathode through the junction, A (includes GMIN·vd).
    pub current: f64,
    /// d current / d vd, S (includes GMIN).
    pub conductance: f64,
    /// Stored charge (depletion + diffusion), C.
    pub charge: f64,
    /// d charge / d vd, F.
    pub capacitance: f64,
}

impl Default for DiodeModel {
    fn default() -> Self {
        DiodeModel {
            is: 1e-14,
            n: 1.0,
            rs: 0.0,
            cjo: 0.0,
            vj: 1.0,
            m: 0.5,
            fc: 0.5,
            tt: 0.0,
            bv: f64::INFINITY,
            ibv: 1e-3,
        }
    }
}

/// Parameter names `set_param` accepts (aliases included), for error messages.
const KNOWN_PARAMETERS: &str = "is (js), n, rs, cjo (cj0, cj), vj (pb), m (mj), fc, tt, bv, ibv";

/// The canonical name of a supported `.model … D(…)` parameter (ngspice's aliases `js`,
/// `cj0`/`cj`, `pb`, `mj` mapped), or `None` when hemospice does not model it.
pub fn canonical_param(name: &str) -> Option<&'static str> {
    Some(match name {
        "is" | "js" => "is",
        "n" => "n",
        "rs" => "rs",
        "cjo" | "cj0" | "cj" => "cjo",
        "vj" | "pb" => "vj",
        "m" | "mj" => "m",
        "fc" => "fc",
        "tt" => "tt",
        "bv" => "bv",
        "ibv" => "ibv",
        _ => return None,
    })
}

impl DiodeModel {
    /// Set one `.model` parameter by lowercase name. Unknown names and invalid values are errors.
    ///
    /// Unknown names give an error starting with `unknown parameter`, so the elaborator can
    /// tell them from invalid values (and choose to warn instead).
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), String> {
        let canonical = canonical_param(name).ok_or_else(|| {
            format!("unknown parameter '{name}' for a diode model (known: {KNOWN_PARAMETERS})")
        })?;
        check_parameter(canonical, value)?;
        let slot = match canonical {
            "is" => &mut self.is,
            "n" => &mut self.n,
            "rs" => &mut self.rs,
            "cjo" => &mut self.cjo,
            "vj" => &mut self.vj,
            "m" => &mut self.m,
            "fc" => &mut self.fc,
            "tt" => &mut self.tt,
            "bv" => &mut self.bv,
            _ => &mut self.ibv,
        };
        *slot = value;
        Ok(())
    }

    /// Check the whole parameter set (every field may have been set directly).
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("is", self.is),
            ("n", self.n),
            ("rs", self.rs),
            ("cjo", self.cjo),
            ("vj", self.vj),
            ("m", self.m),
            ("fc", self.fc),
            ("tt", self.tt),
            ("ibv", self.ibv),
        ];
        for (name, value) in fields {
            check_parameter(name, value)?;
        }
        // BV is the one parameter whose "absent" value (infinity) is not finite.
        if self.bv != f64::INFINITY {
            check_parameter("bv", self.bv)?;
        }
        Ok(())
    }

    /// Values ngspice accepts but silently changes (it prints a warning): the grading
    /// coefficient is limited to 0.9 and the junction potential to 1/FC. [`evaluate`] applies
    /// the same limits; the elaborator should show these messages as warnings.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.m > GRADING_COEFFICIENT_MAX {
            out.push(format!(
                "grading coefficient m = {} is limited to {GRADING_COEFFICIENT_MAX} (as ngspice does)",
                self.m
            ));
        }
        if self.fc * self.vj > 1.0 {
            out.push(format!(
                "junction potential vj = {} is limited to 1/fc = {} (as ngspice does)",
                self.vj,
                1.0 / self.fc
            ));
        }
        out
    }
}

/// Range check of one parameter, by canonical name.
fn check_parameter(name: &str, value: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!(
            "diode parameter {name} = {value} is not a finite number"
        ));
    }
    let (ok, range) = match name {
        "is" => (value > 0.0, "> 0"),
        "n" => (value > 0.0, "> 0"),
        "rs" => (value >= 0.0, ">= 0"),
        "cjo" => (value >= 0.0, ">= 0"),
        "vj" => (value > 0.0, "> 0"),
        "m" => ((0.0..1.0).contains(&value), "in [0, 1)"),
        "fc" => ((0.0..1.0).contains(&value), "in [0, 1)"),
        "tt" => (value >= 0.0, ">= 0"),
        "bv" => (value > 0.0, "> 0 (a positive reverse voltage)"),
        _ => (value > 0.0, "> 0"),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("diode parameter {name} = {value} must be {range}"))
    }
}

/// Thermal voltage `k·T/q` at ngspice's nominal 27 °C, V (≈ 0.025865).
pub fn thermal_voltage() -> f64 {
    BOLTZMANN / ELEMENTARY_CHARGE * NOMINAL_TEMPERATURE_K
}

/// ngspice's critical voltage `Vte·ln(Vte/(√2·IS·area))`, V: the junction voltage above which
/// Newton steps are limited, and the initial guess for a junction that is not `off`.
pub fn critical_voltage(model: &DiodeModel, area: f64) -> f64 {
    let vte = model.n * thermal_voltage();
    vte * (vte / (SQRT_2 * model.is * area)).ln()
}

/// Series resistance of an instance, `RS/area`, Ω (0 means the anode is the junction).
pub fn series_resistance(model: &DiodeModel, area: f64) -> f64 {
    model.rs / area
}

/// Current, conductance, charge and capacitance of the junction at `vd` (see the module doc).
/// For many calls on one instance, build a [`DiodeJunction`] once instead.
pub fn evaluate(model: &DiodeModel, area: f64, vd: f64, gmin: f64) -> DiodeOperatingPoint {
    DiodeJunction::new(model, area).evaluate(vd, gmin)
}

/// ngspice 39.3's `pnjlim`: keep a Newton step from overshooting the exponential. Returns the
/// limited voltage (`vnew` itself when no limiting applies; compare to know whether it did,
/// which is what makes ngspice count the element as not converged).
///
/// - Forward, `vnew > vcrit` and `|vnew − vold| > 2·vt_n`, with `a = (vnew − vold)/vt_n`:
///   - `vold > 0`, rising (`a > 2`): `vold + vt_n·(2 + ln(a − 2))`;
///   - `vold > 0`, falling (`a < −2`): `vold − vt_n·(2 + ln(2 − a))`;
///   - `vold ≤ 0`: `vt_n·ln(vnew/vt_n)`.
/// - Reverse, `vnew < 0`: the step is bounded below by `−vold − 1` when `vold > 0`, else by
///   `2·vold − 1` (ngspice's negative-voltage limiting).
///
/// The rising rule is discontinuous at `a = 2` (for `a < 2 + e⁻²` it moves the voltage below
/// `vold`) and the falling one steps further than asked while `a > −3.749`; both are
/// ngspice's own, and the Newton iterates follow them (so a `.dc` sweep's Newton stops where
/// ngspice's does, not merely within RELTOL of it:
/// `golden_analyses::nested_dc_through_diodes_with_rs_matches_the_golden`).
/// Where ngspice's logarithm has no finite value the voltage is kept finite: a rising step
/// that rounds to `a = 2` gives `vold + 2·vt_n`, and `vnew ≤ 0` from `vold ≤ 0` (possible
/// only with `vcrit < 0`, an IS of tens of mA) is left as it is.
pub fn limit_junction_voltage(vnew: f64, vold: f64, vt_n: f64, vcrit: f64) -> f64 {
    let step = vnew - vold;
    if vnew > vcrit && step.abs() > vt_n + vt_n {
        if vold > 0.0 {
            let a = step / vt_n;
            if a > 0.0 {
                let excess = a - 2.0;
                if excess > 0.0 {
                    vold + vt_n * (2.0 + excess.ln())
                } else {
                    vold + 2.0 * vt_n
                }
            } else {
                vold - vt_n * (2.0 + (2.0 - a).ln())
            }
        } else if vnew > 0.0 {
            vt_n * (vnew / vt_n).ln()
        } else {
            vnew
        }
    } else if vnew < 0.0 {
        let floor = if vold > 0.0 {
            -vold - 1.0
        } else {
            2.0 * vold - 1.0
        };
        vnew.max(floor)
    } else {
        vnew
    }
}

/// A diode instance's parameters with area applied and ngspice's limits resolved, computed
/// once (the breakdown match iterates): evaluate and limit with it in the Newton loop.
#[derive(Debug, Clone, PartialEq)]
pub struct DiodeJunction {
    /// `IS·area`, A.
    saturation_current: f64,
    /// `N·Vt`, V.
    vte: f64,
    /// Critical voltage, V.
    vcrit: f64,
    /// Matched breakdown voltage `BV'` (positive), when BV is given.
    breakdown_voltage: Option<f64>,
    /// `CJO·area`, F.
    cjo: f64,
    /// Junction potential after ngspice's `1/FC` limit, V.
    vj: f64,
    /// Grading coefficient after ngspice's 0.9 limit.
    m: f64,
    fc: f64,
    tt: f64,
}

impl DiodeJunction {
    pub fn new(model: &DiodeModel, area: f64) -> Self {
        let vt = thermal_voltage();
        let vte = model.n * vt;
        let saturation_current = model.is * area;
        let vj = if model.fc * model.vj > 1.0 {
            1.0 / model.fc
        } else {
            model.vj
        };
        let breakdown_voltage = model
            .bv
            .is_finite()
            .then(|| matched_breakdown_voltage(model.bv, model.ibv, saturation_current, vt, vte));
        DiodeJunction {
            saturation_current,
            vte,
            vcrit: critical_voltage(model, area),
            breakdown_voltage,
            cjo: model.cjo * area,
            vj,
            m: model.m.min(GRADING_COEFFICIENT_MAX),
            fc: model.fc,
            tt: model.tt,
        }
    }

    /// The matched breakdown voltage `BV'` (positive), when BV is given.
    pub fn breakdown_voltage(&self) -> Option<f64> {
        self.breakdown_voltage
    }

    /// The critical voltage (see [`critical_voltage`]).
    pub fn critical_voltage(&self) -> f64 {
        self.vcrit
    }

    /// Newton limiting of a new junction voltage given the previous iterate. Near and beyond
    /// breakdown (BV given and `vnew < min(0, −BV' + 10·Vte)`), ngspice limits the mirrored
    /// voltage `−(v + BV')` with [`limit_junction_voltage`] (same `Vte` and critical voltage),
    /// so the reverse exponential is tamed like the forward one; elsewhere it limits `vnew`.
    pub fn limit(&self, vnew: f64, vold: f64) -> f64 {
        match self.breakdown_voltage {
            Some(bv) if vnew < (-bv + 10.0 * self.vte).min(0.0) => {
                let mirrored =
                    limit_junction_voltage(-(vnew + bv), -(vold + bv), self.vte, self.vcrit);
                -(mirrored + bv)
            }
            _ => limit_junction_voltage(vnew, vold, self.vte, self.vcrit),
        }
    }

    /// Current, conductance, charge and capacitance at `vd` (see the module doc).
    pub fn evaluate(&self, vd: f64, gmin: f64) -> DiodeOperatingPoint {
        let (id, gd) = self.junction_current(vd);
        let (qdep, cdep) = self.depletion_charge(vd);
        DiodeOperatingPoint {
            current: id + gmin * vd,
            conductance: gd + gmin,
            charge: qdep + self.tt * id,
            capacitance: cdep + self.tt * gd,
        }
    }

    /// Whether the junction stores charge (CJO or TT given).
    pub fn stores_charge(&self) -> bool {
        self.cjo != 0.0 || self.tt != 0.0
    }

    /// Charge and capacitance at `vd` alone (depletion plus diffusion `TT·id`), as
    /// [`Self::evaluate`] gives them; a junction with neither CJO nor TT stores none, and
    /// its current is not evaluated for it.
    pub fn charge(&self, vd: f64) -> (f64, f64) {
        if !self.stores_charge() {
            return (0.0, 0.0);
        }
        let op = self.evaluate(vd, 0.0);
        (op.charge, op.capacitance)
    }

    /// Junction current and its derivative, GMIN excluded.
    fn junction_current(&self, vd: f64) -> (f64, f64) {
        let is = self.saturation_current;
        let vte = self.vte;
        if vd >= -3.0 * vte {
            let e = (vd / vte).exp();
            return (is * (e - 1.0), is * e / vte);
        }
        match self.breakdown_voltage {
            Some(bv) if vd < -bv => {
                let e = (-(bv + vd) / vte).exp();
                (-is * e, is * e / vte)
            }
            _ => {
                let cube = (3.0 * vte / (E * vd)).powi(3);
                (-is * (1.0 + cube), 3.0 * is * cube / vd)
            }
        }
    }

    /// Depletion charge and capacitance.
    fn depletion_charge(&self, vd: f64) -> (f64, f64) {
        if self.cjo == 0.0 {
            return (0.0, 0.0);
        }
        let (cjo, vj, m, fc) = (self.cjo, self.vj, self.m, self.fc);
        let knee = fc * vj;
        if vd < knee {
            let x = 1.0 - vd / vj;
            let s = x.powf(-m);
            (vj * cjo * (1.0 - x * s) / (1.0 - m), cjo * s)
        } else {
            let f1 = vj * (1.0 - (1.0 - fc).powf(1.0 - m)) / (1.0 - m);
            let f2 = (1.0 - fc).powf(1.0 + m);
            let f3 = 1.0 - fc * (1.0 + m);
            let czof2 = cjo / f2;
            let charge =
                cjo * f1 + czof2 * (f3 * (vd - knee) + m / (2.0 * vj) * (vd * vd - knee * knee));
            (charge, czof2 * (f3 + m * vd / vj))
        }
    }
}

/// ngspice's breakdown match: the `BV'` at which the reverse-breakdown exponential carries
/// `IBV` (see the module doc). `vt` is the thermal voltage, `vte = N·vt`.
fn matched_breakdown_voltage(bv: f64, ibv: f64, is: f64, vt: f64, vte: f64) -> f64 {
    if ibv < is * bv / vt {
        return bv;
    }
    let tolerance = BREAKDOWN_MATCH_RELTOL * ibv;
    let mut xbv = bv - vte * (1.0 + ibv / is).ln();
    for _ in 0..BREAKDOWN_MATCH_ITERATIONS {
        xbv = bv - vte * (ibv / is + 1.0 - xbv / vt).ln();
        let current = is * (((bv - xbv) / vte).exp() - 1.0 + xbv / vt);
        if (current - ibv).abs() <= tolerance {
            break;
        }
    }
    xbv
}
