//! Control cards: `.tran` (checked: TSTEP, TSTOP > 0, 0 ≤ TSTART < TSTOP, TMAX ≥ 0 with 0
//! meaning "engine default"), `.options` (the tolerances and limits of [`SimOptions`];
//! `temp`/`tnom` only at the nominal 27 °C; unknown options are warnings, bad values errors) and output vector names for
//! `.save`/`.print` (`v(node)`, `i(vsource)`, `i(inductor)`, lowercase).

use super::names::NameSet;
use super::params::{Scopes, GLOBAL};
use super::{Method, SimOptions, TranSpec};
use crate::parse::ast::{OptionEntry, OptionValue, TranCard, Value};
use crate::parse::NOMINAL_CELSIUS;

fn eval_global(scopes: &Scopes, v: &Value, what: &str) -> Result<f64, String> {
    scopes.eval(GLOBAL, v).map_err(|e| e.describe(what))
}

/// Evaluate and check a `.tran` card.
pub(crate) fn tran(card: &TranCard, scopes: &Scopes) -> Result<TranSpec, String> {
    let tstep = eval_global(scopes, &card.tstep, ".tran TSTEP")?;
    let tstop = eval_global(scopes, &card.tstop, ".tran TSTOP")?;
    let tstart = match &card.tstart {
        Some(v) => eval_global(scopes, v, ".tran TSTART")?,
        None => 0.0,
    };
    let tmax = match &card.tmax {
        Some(v) => Some(eval_global(scopes, v, ".tran TMAX")?),
        None => None,
    };
    if tstep <= 0.0 {
        return Err(format!(".tran TSTEP must be positive, got {tstep}"));
    }
    if tstop <= 0.0 {
        return Err(format!(".tran TSTOP must be positive, got {tstop}"));
    }
    if tstart < 0.0 {
        return Err(format!(".tran TSTART must not be negative, got {tstart}"));
    }
    if tstart >= tstop {
        return Err(format!(
            ".tran TSTART ({tstart}) must be less than TSTOP ({tstop})"
        ));
    }
    if let Some(t) = tmax {
        if t < 0.0 {
            return Err(format!(".tran TMAX must not be negative, got {t}"));
        }
    }
    Ok(TranSpec {
        tstep,
        tstop,
        tstart,
        tmax: tmax.filter(|&t| t > 0.0),
        uic: card.uic,
    })
}

/// What applying one option did, when it did not fail.
pub(crate) enum OptionOutcome {
    Applied,
    /// Not an option hemospice knows: ignored (the message says so).
    Ignored(String),
}

fn positive(name: &str, v: f64) -> Result<f64, String> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!(".options {name}={v}: must be a positive number"))
    }
}

fn count(name: &str, v: f64, min: f64, max: f64) -> Result<usize, String> {
    if v.fract() == 0.0 && v >= min && v <= max {
        Ok(v as usize)
    } else {
        Err(format!(
            ".options {name}={v}: must be a whole number from {min} to {max}"
        ))
    }
}

/// `.options temp=` / `tnom=`: devices are modelled at the nominal 27 °C only, so that value is
/// accepted and any other refused (ngspice would rescale the diode and resistor parameters).
fn nominal_temperature(
    name: &str,
    entry: &OptionEntry,
    scopes: &Scopes,
) -> Result<OptionOutcome, String> {
    let OptionValue::Number(v) = &entry.value else {
        return Err(format!(".options {name} needs a number ({name}=27)"));
    };
    let celsius = eval_global(scopes, v, &format!(".options {name}"))?;
    if celsius != NOMINAL_CELSIUS {
        return Err(format!(
            ".options {name}={celsius}: a temperature other than the nominal 27 °C is not supported"
        ));
    }
    Ok(OptionOutcome::Applied)
}

/// Apply one `.options` entry.
pub(crate) fn apply_option(
    options: &mut SimOptions,
    entry: &OptionEntry,
    scopes: &Scopes,
) -> Result<OptionOutcome, String> {
    let name = entry.name.to_lowercase();
    const NUMERIC: [&str; 9] = [
        "reltol", "abstol", "vntol", "chgtol", "trtol", "gmin", "itl1", "itl4", "maxord",
    ];
    if name == "method" {
        let OptionValue::Word(w) = &entry.value else {
            return Err(".options method needs a value: trap, trapezoidal or gear".to_string());
        };
        options.method = match w.to_lowercase().as_str() {
            "trap" | "trapezoidal" => Method::Trapezoidal,
            "gear" => Method::Gear,
            other => {
                return Err(format!(
                    ".options method={other}: must be trap, trapezoidal or gear"
                ))
            }
        };
        return Ok(OptionOutcome::Applied);
    }
    if name == "temp" || name == "tnom" {
        return nominal_temperature(&name, entry, scopes);
    }
    if !NUMERIC.contains(&name.as_str()) {
        return Ok(OptionOutcome::Ignored(format!(
            "unknown option {name} is ignored"
        )));
    }
    let v = match &entry.value {
        OptionValue::Number(v) => eval_global(scopes, v, &format!(".options {name}"))?,
        OptionValue::Word(w) => return Err(format!(".options {name}={w}: expected a number")),
        OptionValue::Flag => return Err(format!(".options {name} needs a value ({name}=…)")),
    };
    match name.as_str() {
        "reltol" => options.reltol = positive(&name, v)?,
        "abstol" => options.abstol = positive(&name, v)?,
        "vntol" => options.vntol = positive(&name, v)?,
        "chgtol" => options.chgtol = positive(&name, v)?,
        "trtol" => options.trtol = positive(&name, v)?,
        "gmin" => options.gmin = positive(&name, v)?,
        "itl1" => options.itl1 = count(&name, v, 1.0, 1e9)?,
        "itl4" => options.itl4 = count(&name, v, 1.0, 1e9)?,
        _ => options.maxord = count(&name, v, 1.0, 6.0)?,
    }
    Ok(OptionOutcome::Applied)
}

/// Known names an output vector can be checked against.
pub(crate) struct VectorNames<'a> {
    pub node_exists: &'a dyn Fn(&str) -> bool,
    /// Flat names of voltage sources and inductors (the elements with a branch current).
    pub branches: &'a NameSet<&'a str>,
}

/// A checked output request.
#[derive(Debug, PartialEq)]
pub(crate) enum Vector {
    /// `all`: every vector.
    All,
    /// A canonical vector name: `v(node)` or `i(element)`.
    Named(String),
}

/// Canonicalise and check one vector as written (`V(Out)`, `out`, `i(V1)`, `v1#branch`).
pub(crate) fn vector(written: &str, known: &VectorNames) -> Result<Vector, String> {
    let lower: String = written
        .to_lowercase()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    if lower == "all" {
        return Ok(Vector::All);
    }
    if lower.starts_with('@') {
        return Err(format!(
            "device-parameter vector {lower} is not supported (save v(node) or i(source))"
        ));
    }
    let (kind, inner) =
        if let Some(inner) = lower.strip_prefix("v(").and_then(|s| s.strip_suffix(')')) {
            ('v', inner)
        } else if let Some(inner) = lower.strip_prefix("i(").and_then(|s| s.strip_suffix(')')) {
            ('i', inner)
        } else if let Some(inner) = lower.strip_suffix("#branch") {
            ('i', inner)
        } else {
            ('v', lower.as_str())
        };
    if inner.is_empty() {
        return Err(format!("vector {written} names nothing"));
    }
    if inner.contains(',') {
        return Err(format!(
            "vector {written}: differences like v(a,b) are not supported; save v(a) and v(b)"
        ));
    }
    if kind == 'v' {
        if super::nodes::is_ground(inner) {
            return Err(format!(
                "vector {written}: node {inner} is ground (always 0 V)"
            ));
        }
        if !(known.node_exists)(inner) {
            return Err(format!("vector {written}: unknown node {inner}"));
        }
        Ok(Vector::Named(format!("v({inner})")))
    } else {
        if !known.branches.contains(inner) {
            return Err(format!(
                "vector {written}: {inner} is not a voltage source or inductor"
            ));
        }
        Ok(Vector::Named(format!("i({inner})")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known<'a>(
        branches: &'a NameSet<&'a str>,
        nodes: &'a dyn Fn(&str) -> bool,
    ) -> VectorNames<'a> {
        VectorNames {
            node_exists: nodes,
            branches,
        }
    }

    #[test]
    fn vector_forms_are_canonicalised() {
        let branches = NameSet::from_iter(["v1", "l.x1.l1"]);
        let nodes = |n: &str| n == "out" || n == "x1.n1";
        let k = known(&branches, &nodes);
        let named = |s: &str| Ok(Vector::Named(s.to_string()));
        assert_eq!(vector("V(Out)", &k), named("v(out)"));
        assert_eq!(vector("OUT", &k), named("v(out)"));
        assert_eq!(vector("v( x1.N1 )", &k), named("v(x1.n1)"));
        assert_eq!(vector("I(V1)", &k), named("i(v1)"));
        assert_eq!(vector("v1#branch", &k), named("i(v1)"));
        assert_eq!(vector("i(l.x1.l1)", &k), named("i(l.x1.l1)"));
        assert_eq!(vector("ALL", &k), Ok(Vector::All));
    }

    #[test]
    fn bad_vectors_name_the_problem() {
        let branches = NameSet::from_iter(["v1"]);
        let nodes = |n: &str| n == "a" || n == "b";
        let k = known(&branches, &nodes);
        let err = |s: &str| vector(s, &k).unwrap_err();
        assert!(err("v(a,b)").contains("differences"));
        assert!(err("v(zz)").contains("unknown node zz"));
        assert!(err("i(r1)").contains("r1 is not a voltage source or inductor"));
        assert!(err("v(0)").contains("ground"));
        assert!(err("@r1[i]").contains("not supported"));
    }
}
