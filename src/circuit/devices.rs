//! Flat elements ([`Leaf`]) → devices of the [`Circuit`]: values evaluated in the element's
//! parameter scope and checked. L and C must be positive and finite (strict: ngspice accepts
//! some zero or negative values, hemospice refuses them), R finite and nonzero (a negative
//! resistance is accepted, as in ngspice); a diode's area must be positive; initial
//! conditions must be finite.

use super::controlled::PendingBranch;
use super::diag::{error_at, warning_at};
use super::models::{ModelEnv, ModelUse, Models};
use super::nodes::NodeTable;
use super::params::Scopes;
use super::resistor_model;
use super::sources;
use super::subckt::Leaf;
use super::{Capacitor, Circuit, Diode, IdealDiode, Inductor, Resistor, Source, TranSpec};
use crate::error::{ElabError, Warning};
use crate::parse::ast::{ElementKind, Expr, Value};
use std::fmt::Display;

/// Everything building a device needs besides the leaf.
pub(crate) struct Builder<'a, 'd> {
    pub env: ModelEnv<'a, 'd>,
    pub tran: Option<&'a TranSpec>,
    pub models: Models,
    pub warnings: Vec<Warning>,
    /// The flat circuit's nodes (a behavioural source's `v(…)` is looked up there).
    pub nodes: &'a NodeTable,
    /// The circuit's GMIN (a behavioural source's divisions are guarded with it).
    pub gmin: f64,
    /// Branch currents read by elements, resolved once every element exists.
    pub pending: Vec<PendingBranch>,
}

/// An element for messages ("resistor r1"), formatted only when a message is made.
struct Named<'n> {
    noun: &'static str,
    name: &'n str,
}

impl Display for Named<'_> {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(out, "{} {}", self.noun, self.name)
    }
}

/// Resistance check: any finite value but 0.
fn nonzero(what: &Named, r: f64) -> Result<f64, String> {
    if r == 0.0 {
        Err(format!(
            "{what} has resistance 0; use a small value or a wire"
        ))
    } else {
        Ok(r)
    }
}

/// L, C value check: `what` like "capacitor c1", `quantity` like "capacitance".
fn positive(what: &Named, quantity: &str, v: f64, zero_hint: &str) -> Result<f64, String> {
    if v > 0.0 {
        Ok(v)
    } else if v == 0.0 {
        Err(format!("{what} has {quantity} 0; {zero_hint}"))
    } else {
        Err(format!(
            "{what} has negative {quantity} {v}; it must be positive"
        ))
    }
}

impl Builder<'_, '_> {
    pub(crate) fn eval(
        &self,
        leaf: &Leaf,
        value: &Value,
        what: impl Display,
    ) -> Result<f64, ElabError> {
        self.env.scopes.eval(leaf.scope, value).map_err(|e| {
            error_at(
                self.env.deck,
                leaf.element.span,
                e.describe(&what.to_string()),
            )
        })
    }

    fn eval_opt(
        &self,
        leaf: &Leaf,
        value: &Option<Value>,
        what: impl Display,
    ) -> Result<Option<f64>, ElabError> {
        value.as_ref().map(|v| self.eval(leaf, v, what)).transpose()
    }

    /// Add one flat element to `circuit`.
    pub(crate) fn add(&mut self, leaf: Leaf, circuit: &mut Circuit) -> Result<(), ElabError> {
        let deck = self.env.deck;
        let span = leaf.element.span;
        let fail = |m: String| error_at(deck, span, m);
        let nodes = leaf.nodes;
        match &leaf.element.kind {
            ElementKind::Resistor { value, .. } => {
                let what = Named {
                    noun: "resistor",
                    name: &leaf.name,
                };
                let named = match value {
                    Value::Expr(e) => match &**e {
                        Expr::Name(name) => Some(name),
                        _ => None,
                    },
                    Value::Number(_) => None,
                };
                let model = match named {
                    Some(name)
                        if self
                            .env
                            .scopes
                            .lookup(leaf.scope, &name.to_lowercase())
                            .is_none() =>
                    {
                        let r = resistor_model::resistance(
                            &self.env, leaf.defs, &leaf.name, name, span,
                        )?;
                        Some(r.ok_or_else(|| {
                            fail(format!(
                                "{what}: {} is neither a .param nor a resistor model",
                                name.to_lowercase()
                            ))
                        })?)
                    }
                    _ => None,
                };
                let r = match model {
                    Some(r) => r,
                    None => self.eval(&leaf, value, &what)?,
                };
                // ngspice accepts a negative resistance (a gain element), not a zero one.
                let resistance = nonzero(&what, r).map_err(fail)?;
                circuit.resistors.push(Resistor {
                    name: leaf.name,
                    nodes,
                    resistance,
                });
            }
            ElementKind::Capacitor { value, ic, .. } => {
                let what = Named {
                    noun: "capacitor",
                    name: &leaf.name,
                };
                let c = self.eval(&leaf, value, &what)?;
                let capacitance = positive(
                    &what,
                    "capacitance",
                    c,
                    "remove it or give it a positive value",
                )
                .map_err(fail)?;
                let ic = self.eval_opt(&leaf, ic, format_args!("ic= of {what}"))?;
                circuit.capacitors.push(Capacitor {
                    name: leaf.name,
                    nodes,
                    capacitance,
                    ic,
                });
            }
            ElementKind::Inductor { value, ic, .. } => {
                let what = Named {
                    noun: "inductor",
                    name: &leaf.name,
                };
                let l = self.eval(&leaf, value, &what)?;
                let inductance = positive(
                    &what,
                    "inductance",
                    l,
                    "use a wire or a small positive value",
                )
                .map_err(fail)?;
                let ic = self.eval_opt(&leaf, ic, format_args!("ic= of {what}"))?;
                circuit.inductors.push(Inductor {
                    name: leaf.name,
                    nodes,
                    inductance,
                    ic,
                });
            }
            ElementKind::Diode {
                model,
                area,
                off,
                ic,
                ..
            } => {
                let what = Named {
                    noun: "diode",
                    name: &leaf.name,
                };
                let area = match self.eval_opt(&leaf, area, format_args!("area of {what}"))? {
                    None => 1.0,
                    Some(a) if a > 0.0 => a,
                    Some(a) => {
                        return Err(fail(format!("{what} has area {a}; it must be positive")))
                    }
                };
                let ic = self.eval_opt(&leaf, ic, format_args!("ic= of {what}"))?;
                let model = self.models.resolve(
                    &self.env,
                    leaf.defs,
                    &what.to_string(),
                    model,
                    ModelUse::Diode,
                    span,
                    &mut self.warnings,
                )?;
                circuit.diodes.push(Diode {
                    name: leaf.name,
                    nodes,
                    model,
                    area,
                    off: *off,
                    ic,
                });
            }
            ElementKind::CodeModel {
                nodes: written,
                model,
            } => {
                let what = format!("code-model instance {}", leaf.name);
                if written.len() != 2 {
                    return Err(fail(format!(
                        "{what} has {} nodes; a sidiode instance takes 2 (anode cathode)",
                        written.len()
                    )));
                }
                let model = self.models.resolve(
                    &self.env,
                    leaf.defs,
                    &what,
                    model,
                    ModelUse::CodeModel,
                    span,
                    &mut self.warnings,
                )?;
                circuit.ideal_diodes.push(IdealDiode {
                    name: leaf.name,
                    nodes,
                    model,
                });
            }
            ElementKind::VSource { source, .. } | ElementKind::ISource { source, .. } => {
                let voltage = matches!(leaf.element.kind, ElementKind::VSource { .. });
                let what = format!(
                    "{} source {}",
                    if voltage { "voltage" } else { "current" },
                    leaf.name
                );
                let scopes: &Scopes = self.env.scopes;
                let scope = leaf.scope;
                let value = sources::evaluate(source, &what, &|v| scopes.eval(scope, v), self.tran)
                    .map_err(fail)?;
                if value.no_value {
                    self.warnings.push(warning_at(
                        deck,
                        span,
                        format!("{what} has no value; DC 0 assumed"),
                    ));
                }
                let source = Source {
                    name: leaf.name,
                    nodes,
                    dc: value.dc,
                    waveform: value.waveform,
                    ac: value.ac,
                };
                if voltage {
                    circuit.vsources.push(source);
                } else {
                    circuit.isources.push(source);
                }
            }
            ElementKind::SubcktCall { .. } => {
                return Err(fail(format!("instance {} was not expanded", leaf.name)));
            }
            ElementKind::VoltageControlled { output, gain, .. } => {
                return self.add_voltage_controlled(leaf, *output, gain, circuit);
            }
            ElementKind::CurrentControlled {
                output,
                source,
                gain,
                ..
            } => return self.add_current_controlled(leaf, *output, source, gain, circuit),
            ElementKind::Behavioural { output, expr, .. } => {
                return self.add_behavioural(leaf, *output, expr, circuit);
            }
        }
        Ok(())
    }
}
