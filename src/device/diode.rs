//! Shockley diode (ngspice `D` model, level 1). SKELETON: the device helper replaces this.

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

impl DiodeModel {
    /// Set one `.model` parameter by lowercase name. Unknown names and invalid values are errors.
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), String> {
        let _ = (name, value);
        Err("SKELETON".into())
    }

    /// Check the whole parameter set for consistency.
    pub fn validate(&self) -> Result<(), String> {
        Ok(())
    }
}

/// SKELETON (replaced by the device helper): thermal voltage at 27 °C.
pub fn thermal_voltage() -> f64 {
    1.380_649e-23 * 300.15 / 1.602_176_634e-19
}

/// SKELETON: vcrit = nVt·ln(nVt/(√2·IS·area)).
pub fn critical_voltage(model: &DiodeModel, area: f64) -> f64 {
    let nvt = model.n * thermal_voltage();
    nvt * (nvt / (std::f64::consts::SQRT_2 * model.is * area)).ln()
}

/// SKELETON: series resistance of an instance.
pub fn series_resistance(model: &DiodeModel, area: f64) -> f64 {
    model.rs / area
}

/// SKELETON: plain Shockley junction with GMIN, no charge.
pub fn evaluate(model: &DiodeModel, area: f64, vd: f64, gmin: f64) -> DiodeOperatingPoint {
    let nvt = model.n * thermal_voltage();
    let e = (vd / nvt).min(80.0).exp();
    DiodeOperatingPoint {
        current: model.is * area * (e - 1.0) + gmin * vd,
        conductance: model.is * area * e / nvt + gmin,
        charge: 0.0,
        capacitance: 0.0,
    }
}

/// SKELETON: junction limiting.
pub fn limit_junction_voltage(vnew: f64, vold: f64, vt_n: f64, vcrit: f64) -> f64 {
    if vnew > vcrit && (vnew - vold).abs() > 2.0 * vt_n {
        if vold > 0.0 {
            let arg = 1.0 + (vnew - vold) / vt_n;
            if arg > 0.0 {
                vold + vt_n * arg.ln()
            } else {
                vcrit
            }
        } else {
            vt_n * (vnew / vt_n).ln()
        }
    } else {
        vnew
    }
}
