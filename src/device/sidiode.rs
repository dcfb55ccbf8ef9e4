//! XSPICE `sidiode` ideal diode. SKELETON: the device helper replaces this.

#[derive(Debug, Clone, PartialEq)]
pub struct SidiodeModel {
    pub ron: f64,
    pub roff: f64,
    pub vfwd: f64,
    pub vrev: f64,
    pub rrev: f64,
    pub ilimit: f64,
    pub revilimit: f64,
    pub epsilon: f64,
    pub revepsilon: f64,
}

impl SidiodeModel {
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

impl Default for SidiodeModel {
    /// SKELETON values; the device helper sets ngspice's defaults.
    fn default() -> Self {
        SidiodeModel {
            ron: 1.0,
            roff: 1.0,
            vfwd: 0.0,
            vrev: 10.0,
            rrev: 1.0,
            ilimit: 0.0,
            revilimit: 0.0,
            epsilon: 0.0,
            revepsilon: 0.0,
        }
    }
}

/// SKELETON: piecewise-linear without smoothing.
pub fn evaluate(model: &SidiodeModel, vd: f64) -> (f64, f64) {
    if vd >= model.vfwd {
        (
            model.vfwd / model.roff + (vd - model.vfwd) / model.ron,
            1.0 / model.ron,
        )
    } else {
        (vd / model.roff, 1.0 / model.roff)
    }
}
