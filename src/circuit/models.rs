//! `.model` cards → device models ([`DiodeModel`] for `D`, [`SidiodeModel`] for XSPICE
//! `sidiode`), resolved on first use and deduplicated: every element that names the same
//! model definition shares one entry of `Circuit::diode_models` / `sidiode_models`.
//!
//! Parameters start from the model's defaults (`Default`) and are applied by lowercase
//! name with `set_param`, then checked with `validate`. Parameters ngspice knows but
//! hemospice does not model (`level`, `tnom`, temperature and noise coefficients, …) are
//! ignored with a warning; so are LTspice's ideal-diode parameters on a `D` model (ngspice
//! ignores them too), with a pointer to `sidiode`.

use super::diag::{error_at, warning_at};
use super::params::Scopes;
use super::subckt::Definitions;
use crate::device::diode::DiodeModel;
use crate::device::sidiode::SidiodeModel;
use crate::error::{ElabError, Warning};
use crate::parse::ast::{Deck, ModelDef, Span};
use std::collections::HashMap;

/// `sidiode` parameters (XSPICE names). LTspice accepts the same names on its `D` model for
/// an ideal diode; ngspice's `D` model ignores them.
const SIDIODE_PARAMS: [&str; 9] = [
    "ron",
    "roff",
    "vfwd",
    "vrev",
    "rrev",
    "ilimit",
    "revilimit",
    "epsilon",
    "revepsilon",
];

/// Which element family is asking for a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ModelUse {
    /// A `D` element.
    Diode,
    /// An `A` element (XSPICE code model).
    CodeModel,
}

/// Where to look models up and evaluate their parameters.
pub(crate) struct ModelEnv<'a, 'd> {
    pub deck: &'d Deck,
    pub defs: &'a Definitions<'d>,
    pub scopes: &'a Scopes,
}

/// The deduplicated models used so far.
#[derive(Debug, Default)]
pub(crate) struct Models {
    index: HashMap<(usize, String), usize>,
    pub diodes: Vec<(String, DiodeModel)>,
    pub sidiodes: Vec<(String, SidiodeModel)>,
}

impl Models {
    /// The index of the model `model` (as written) used by `element` (flat name) of family
    /// `usage`, seen from definition scope `scope`: into `diodes` for [`ModelUse::Diode`],
    /// into `sidiodes` for [`ModelUse::CodeModel`].
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn resolve(
        &mut self,
        env: &ModelEnv,
        scope: usize,
        element: &str,
        model: &str,
        usage: ModelUse,
        span: Span,
        warnings: &mut Vec<Warning>,
    ) -> Result<usize, ElabError> {
        let lower = model.to_lowercase();
        let Some((owner, def)) = env.defs.model(scope, &lower) else {
            return Err(error_at(
                env.deck,
                span,
                format!("{element} refers to unknown model {lower}"),
            ));
        };
        let kind = def.kind.to_lowercase();
        match (usage, kind.as_str()) {
            (ModelUse::Diode, "d") | (ModelUse::CodeModel, "sidiode") => {}
            (ModelUse::Diode, "sidiode") => {
                return Err(error_at(
                    env.deck,
                    span,
                    format!(
                        "diode {element} uses model {lower} of type sidiode; a D element needs \
                         a D model (sidiode models are used by A elements: `a1 anode cathode {lower}`)"
                    ),
                ))
            }
            (ModelUse::CodeModel, "d") => {
                return Err(error_at(
                    env.deck,
                    span,
                    format!(
                        "code-model instance {element} uses model {lower} of type d; an A \
                         element needs a sidiode model (D models are used by D elements)"
                    ),
                ))
            }
            _ => {
                return Err(error_at(
                    env.deck,
                    span,
                    match usage {
                        ModelUse::CodeModel => format!(
                            "code model {kind} is not supported ({element} uses model {lower}; \
                             the supported code model is sidiode)"
                        ),
                        ModelUse::Diode => format!(
                            "{element} uses model {lower} of type {kind}; a D element needs a D \
                             model"
                        ),
                    },
                ))
            }
        }
        let key = (owner, lower);
        if let Some(&i) = self.index.get(&key) {
            return Ok(i);
        }
        let name = env.defs.qualified(owner, &key.1);
        let i = match usage {
            ModelUse::Diode => {
                let model = diode_model(env, owner, def, &name, warnings)?;
                self.diodes.push((name, model));
                self.diodes.len() - 1
            }
            ModelUse::CodeModel => {
                let model = sidiode_model(env, owner, def, &name, warnings)?;
                self.sidiodes.push((name, model));
                self.sidiodes.len() - 1
            }
        };
        self.index.insert(key, i);
        Ok(i)
    }
}

/// Evaluate every parameter of a model card: (lowercase name, value).
pub(crate) fn evaluated(
    env: &ModelEnv,
    owner: usize,
    def: &ModelDef,
    name: &str,
) -> Result<Vec<(String, f64)>, ElabError> {
    let scope = env.defs.params_of(owner);
    def.params
        .iter()
        .map(|p| {
            let pname = p.name.to_lowercase();
            env.scopes
                .eval(scope, &p.value)
                .map(|v| (pname.clone(), v))
                .map_err(|e| {
                    error_at(
                        env.deck,
                        def.span,
                        e.describe(&format!("parameter {pname} of model {name}")),
                    )
                })
        })
        .collect()
}

fn diode_model(
    env: &ModelEnv,
    owner: usize,
    def: &ModelDef,
    name: &str,
    warnings: &mut Vec<Warning>,
) -> Result<DiodeModel, ElabError> {
    let mut model = DiodeModel::default();
    let mut ltspice = Vec::new();
    for (pname, value) in evaluated(env, owner, def, name)? {
        if let Some(canonical) = crate::device::diode::canonical_param(&pname) {
            model.set_param(canonical, value).map_err(|e| {
                error_at(
                    env.deck,
                    def.span,
                    format!("model {name}, parameter {pname}={value}: {e}"),
                )
            })?;
        } else if SIDIODE_PARAMS.contains(&pname.as_str()) {
            ltspice.push(pname);
        } else {
            warnings.push(warning_at(
                env.deck,
                def.span,
                format!("model {name}: parameter {pname} is not supported and is ignored"),
            ));
        }
    }
    if !ltspice.is_empty() {
        warnings.push(warning_at(
            env.deck,
            def.span,
            format!(
                "model {name}: {} are LTspice ideal-diode parameters, which the D model ignores \
                 (as ngspice does); for an ideal diode use an A element with \
                 `.model {name} sidiode(Ron=… Roff=… Vfwd=…)`",
                ltspice.join(", ")
            ),
        ));
    }
    model
        .validate()
        .map_err(|e| error_at(env.deck, def.span, format!("model {name}: {e}")))?;
    Ok(model)
}

fn sidiode_model(
    env: &ModelEnv,
    owner: usize,
    def: &ModelDef,
    name: &str,
    warnings: &mut Vec<Warning>,
) -> Result<SidiodeModel, ElabError> {
    let mut model = SidiodeModel::default();
    for (pname, value) in evaluated(env, owner, def, name)? {
        if SIDIODE_PARAMS.contains(&pname.as_str()) {
            model.set_param(&pname, value).map_err(|e| {
                error_at(
                    env.deck,
                    def.span,
                    format!("model {name}, parameter {pname}={value}: {e}"),
                )
            })?;
        } else {
            warnings.push(warning_at(
                env.deck,
                def.span,
                format!(
                    "model {name}: parameter {pname} is not a sidiode parameter and is ignored"
                ),
            ));
        }
    }
    model
        .validate()
        .map_err(|e| error_at(env.deck, def.span, format!("model {name}: {e}")))?;
    Ok(model)
}
