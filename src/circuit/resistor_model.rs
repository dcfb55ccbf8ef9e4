//! A resistor whose value is a model name (`r1 a b rmod` with `.model rmod r(r=1k)`): its
//! resistance is the model's default resistance `r` (ngspice also reads `res` and
//! `resistance`). The model's temperature coefficients (`tc1`, `tc2`, `tce`) change nothing
//! at the nominal temperature, and its noise parameters concern noise analysis only; a
//! resistance computed from the model's geometry (`rsh` with `l`, `w`, `narrow`, `short`) is
//! refused.

use super::diag::error_at;
use super::models::{evaluated, ModelEnv};
use crate::error::ElabError;
use crate::parse::ast::Span;

/// Names of a resistor model's default resistance.
const RESISTANCE: [&str; 3] = ["r", "res", "resistance"];

/// The resistance model `model` (as written) gives resistor `element`, seen from definition
/// scope `scope`; `None` when no model of that name exists there.
pub(crate) fn resistance(
    env: &ModelEnv,
    scope: usize,
    element: &str,
    model: &str,
    span: Span,
) -> Result<Option<f64>, ElabError> {
    let lower = model.to_lowercase();
    let Some((owner, def)) = env.defs.model(scope, &lower) else {
        return Ok(None);
    };
    let fail = |message: String| error_at(env.deck, span, message);
    let kind = def.kind.to_lowercase();
    if kind != "r" && kind != "res" {
        return Err(fail(format!(
            "resistor {element} uses model {lower} of type {kind}; a resistor model has type R"
        )));
    }
    let name = env.defs.qualified(owner, &lower);
    let params = evaluated(env, owner, def, &name)?;
    match params
        .iter()
        .find(|(p, _)| RESISTANCE.contains(&p.as_str()))
    {
        Some(&(_, r)) => Ok(Some(r)),
        None => Err(fail(format!(
            "resistor {element}: model {name} gives no resistance r=; a resistance from the \
             model's geometry (rsh, l, w) is not supported"
        ))),
    }
}
