//! XSPICE `sidiode` "simple diode" (ngspice code model `cm_sidiode`): a piecewise-linear
//! I(V) curve with quadratic corners and optional tanh current limits. No charge storage.
//!
//! Units: volts, amperes, ohms, siemens. `v` is anode → cathode, all parameters are positive
//! numbers. With `gon = 1/RON`, `goff = 1/ROFF`, `grev = 1/RREV` (`RREV = 0` means `grev = gon`),
//! `Vr = −VREV`, `Va = Vr − REVEPSILON`, `Vc = VFWD`, `Vd = VFWD + EPSILON`,
//! `a1 = (goff − grev)/REVEPSILON`, `b1 = (gon − goff)/EPSILON`:
//!
//! | region        | current `I(v)`                                                         |
//! |---------------|------------------------------------------------------------------------|
//! | `v < Va`      | `Vr·goff + (v − Vr)·grev`, or with REVILIMIT: `(−REVILIMIT − Ia)·tanh(grev·(v − Va)/(−REVILIMIT)) + Ia` |
//! | `Va ≤ v < Vr` | `a1·(v − Vr)²/2 + goff·v` (only when REVEPSILON > 0)                   |
//! | `Vr ≤ v < Vc` | `goff·v`                                                               |
//! | `Vc ≤ v < Vd` | `b1·(v − Vc)²/2 + goff·v` (only when EPSILON > 0)                      |
//! | `v ≥ Vd`      | `Vc·goff + (v − Vc)·gon`, or with ILIMIT: `(ILIMIT − Id)·tanh(gon·(v − Vd)/ILIMIT) + Id` |
//!
//! where `Ia`, `Id` are the quadratic pieces' values at `Va`, `Vd`. A limit counts as given
//! when it is below 1e29 (the defaults are 1e30).
//!
//! These are exactly ngspice 39.3's equations (checked against its DC sweeps). Two of their
//! properties are ngspice's, not ours to fix silently:
//! - with EPSILON > 0 and no ILIMIT the current jumps up by `EPSILON·(gon − goff)/2` at `Vd`
//!   (the on-line starts from `(VFWD, VFWD·goff)`, not from the end of the quadratic); likewise
//!   by `REVEPSILON·(grev − goff)/2` at `Va` without REVILIMIT. We reproduce the jump so that
//!   solutions agree with ngspice.
//! - ngspice reports `gon·(1 − tanh²)` as the slope of the limited regions, which is not the
//!   derivative of its current; [`evaluate`] returns the exact derivative (the converged
//!   solution depends on the current only; an exact Jacobian converges faster).

/// A current limit at or above this value counts as "not given" (ngspice's test).
const LIMIT_NOT_GIVEN: f64 = 1e29;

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

const KNOWN_PARAMETERS: &str =
    "ron, roff, vfwd, vrev, rrev, ilimit, revilimit, epsilon, revepsilon";

impl SidiodeModel {
    /// Set one `.model` parameter by lowercase name. Unknown names and invalid values are errors
    /// (unknown names give an error starting with `unknown parameter`).
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), String> {
        let slot = match name {
            "ron" => &mut self.ron,
            "roff" => &mut self.roff,
            "vfwd" => &mut self.vfwd,
            "vrev" => &mut self.vrev,
            "rrev" => &mut self.rrev,
            "ilimit" => &mut self.ilimit,
            "revilimit" => &mut self.revilimit,
            "epsilon" => &mut self.epsilon,
            "revepsilon" => &mut self.revepsilon,
            _ => {
                return Err(format!(
                    "unknown parameter '{name}' for a sidiode model (known: {KNOWN_PARAMETERS})"
                ))
            }
        };
        check_parameter(name, value)?;
        *slot = value;
        Ok(())
    }

    /// Check the whole parameter set (every field may have been set directly).
    pub fn validate(&self) -> Result<(), String> {
        let fields = [
            ("ron", self.ron),
            ("roff", self.roff),
            ("vfwd", self.vfwd),
            ("vrev", self.vrev),
            ("rrev", self.rrev),
            ("ilimit", self.ilimit),
            ("revilimit", self.revilimit),
            ("epsilon", self.epsilon),
            ("revepsilon", self.revepsilon),
        ];
        for (name, value) in fields {
            check_parameter(name, value)?;
        }
        Ok(())
    }
}

/// ngspice's limits for each parameter (its `ifspec.ifs`), plus `rrev ≥ 0`: ngspice accepts a
/// negative RREV (a negative resistance), which can only be a typing mistake.
fn check_parameter(name: &str, value: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!(
            "sidiode parameter {name} = {value} is not a finite number"
        ));
    }
    let minimum = match name {
        "ron" => 1e-6,
        "roff" => 1e-12,
        "ilimit" | "revilimit" => 1e-15,
        _ => 0.0,
    };
    if value < minimum {
        return Err(format!(
            "sidiode parameter {name} = {value} must be >= {minimum}"
        ));
    }
    Ok(())
}

impl Default for SidiodeModel {
    /// ngspice 39.3's defaults (measured: ROFF defaults to 1 Ω, not to RON, and VREV to 1e30,
    /// i.e. no breakdown).
    fn default() -> Self {
        SidiodeModel {
            ron: 1.0,
            roff: 1.0,
            vfwd: 0.0,
            vrev: 1e30,
            rrev: 0.0,
            ilimit: 1e30,
            revilimit: 1e30,
            epsilon: 0.0,
            revepsilon: 0.0,
        }
    }
}

/// Current (A, anode → cathode) and its derivative (S) at `v` (see the module doc).
pub fn evaluate(model: &SidiodeModel, v: f64) -> (f64, f64) {
    let gon = 1.0 / model.ron;
    let goff = 1.0 / model.roff;
    let grev = if model.rrev == 0.0 {
        gon
    } else {
        1.0 / model.rrev
    };
    let v_rev = -model.vrev;
    let va = v_rev - model.revepsilon;
    let vc = model.vfwd;
    let vd = model.vfwd + model.epsilon;
    // Quadratic-corner coefficients; zero when the corner has no width (ngspice leaves them 0).
    let a1 = if model.revepsilon > 0.0 {
        (goff - grev) / model.revepsilon
    } else {
        0.0
    };
    let b1 = if model.epsilon > 0.0 {
        (gon - goff) / model.epsilon
    } else {
        0.0
    };

    if v < va {
        if model.revilimit < LIMIT_NOT_GIVEN {
            let limit = -model.revilimit;
            let ia = goff * va + 0.5 * (va - v_rev) * (va - v_rev) * a1;
            let slope = grev / limit;
            let t = (slope * (v - va)).tanh();
            ((limit - ia) * t + ia, (limit - ia) * slope * (1.0 - t * t))
        } else {
            (v_rev * goff + (v - v_rev) * grev, grev)
        }
    } else if model.revepsilon > 0.0 && v < v_rev {
        (
            0.5 * (v - v_rev) * (v - v_rev) * a1 + v * goff,
            (v - v_rev) * a1 + goff,
        )
    } else if v < vc {
        (v * goff, goff)
    } else if model.epsilon > 0.0 && v < vd {
        (
            0.5 * (v - vc) * (v - vc) * b1 + v * goff,
            (v - vc) * b1 + goff,
        )
    } else if model.ilimit < LIMIT_NOT_GIVEN {
        let limit = model.ilimit;
        let id = goff * vd + 0.5 * (vd - vc) * (vd - vc) * b1;
        let slope = gon / limit;
        let t = (slope * (v - vd)).tanh();
        ((limit - id) * t + id, (limit - id) * slope * (1.0 - t * t))
    } else {
        (vc * goff + (v - vc) * gon, gon)
    }
}
