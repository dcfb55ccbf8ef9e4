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
