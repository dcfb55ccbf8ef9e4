//! AST → [`Circuit`]: the elaboration pipeline.
//!
//! 0. `.func` calls expanded ([`super::funcs`]); `.if` blocks resolved on the global
//!    `.param`s ([`super::conditional`]).
//! 1. Global `.param`s, order-independent, cycles reported ([`super::params`]).
//! 2. `.tran` (its TSTEP/TSTOP feed the waveform defaults).
//! 3. Subcircuits flattened with ngspice's names, duplicates caught ([`super::subckt`]).
//! 4. Each flat element evaluated and checked, models resolved ([`super::devices`]).
//! 5. `.options`, `.ic`, `.op`, `.save`, `.print tran` ([`super::directives`]).
//! 6. `.meas` cards checked ([`crate::meas`]); `.ac`, `.dc` evaluated ([`super::analyses`]).
//! 7. Topology checks: V/L loops, nodes without a DC path, dangling nodes ([`super::checks`]).
//!
//! Every name is lowercased. Everything is hash-map based and linear in the deck size.

use super::devices::Builder;
use super::diag::{error_at, warning_at};
use super::directives::{self, OptionOutcome, Vector, VectorNames};
use super::models::{ModelEnv, Models};
use super::names::NameSet;
use super::params::{ParamDef, Scopes};
use super::{
    analyses, checks, conditional, controlled, funcs, subckt, Circuit, SimOptions, TranSpec,
};
use crate::error::{ElabError, Warning};
use crate::parse::ast::{Deck, ElementKind, Item, Span};
use std::borrow::Cow;
use std::collections::HashSet;

/// Elaborate a parsed deck into a flat circuit, with the warnings met on the way.
pub fn elaborate(deck: &Deck) -> Result<(Circuit, Vec<Warning>), ElabError> {
    let expanded = funcs::expand(deck)?;
    let mut scopes = Scopes::default();
    define_global_params(&expanded, &mut scopes)?;
    let selected = conditional::select(&expanded, &scopes)?;
    let deck: &Deck = &selected;
    if matches!(selected, Cow::Owned(_)) {
        scopes = Scopes::default();
        define_global_params(deck, &mut scopes)?;
    }
    let mut warnings = Vec::new();
    let tran = last_tran(deck, &scopes, &mut warnings)?;

    let flat = subckt::flatten(deck, &mut scopes, &mut warnings)?;
    if flat.leaves.is_empty() {
        return Err(ElabError {
            message: "deck has no elements".to_string(),
            location: deck.files.first().cloned(),
        });
    }

    let mut circuit = Circuit {
        title: deck.title.clone(),
        options: options(deck, &scopes, &mut warnings)?,
        ..Circuit::default()
    };
    let mut builder = Builder {
        env: ModelEnv {
            deck,
            defs: &flat.defs,
            scopes: &scopes,
        },
        tran: tran.as_ref(),
        models: Models::default(),
        warnings: Vec::new(),
        nodes: &flat.nodes,
        gmin: circuit.options.gmin,
        pending: Vec::new(),
    };
    reserve_families(&flat.leaves, &mut circuit);
    for leaf in flat.leaves {
        builder.add(leaf, &mut circuit)?;
    }
    controlled::resolve_branches(&mut circuit, &builder.pending, deck)?;
    warnings.append(&mut builder.warnings);
    circuit.diode_models = builder.models.diodes;
    circuit.sidiode_models = builder.models.sidiodes;
    circuit.tran = tran;
    let nodes = flat.nodes;

    circuit.op = deck.items.iter().any(|i| matches!(i, Item::Op(_)));
    circuit.initial_conditions = initial_conditions(deck, &scopes, &|n| nodes.get(n))?;
    let mut branches = NameSet::<&str>::default();
    circuit.for_each_device(&mut |element, device| {
        if element.kind.owns_branch() {
            branches.insert(device.name());
        }
    });
    let known = VectorNames {
        node_exists: &|n| nodes.get(n).is_some(),
        branches: &branches,
    };
    let (mut saves, prints) = output_vectors(deck, &known, &mut warnings)?;
    let eval = |v: &crate::parse::ast::Value| {
        scopes
            .eval(super::params::GLOBAL, v)
            .map_err(|e| e.describe("the value"))
    };
    let names = crate::meas::Names {
        node: &|n| nodes.get(n).is_some(),
        branch: &|b| branches.contains(b),
        param: &|p| scopes.lookup(super::params::GLOBAL, p),
        eval: &eval,
    };
    circuit.measures = analyses::measures(deck, &names, &mut saves)
        .map_err(|(span, message)| error_at(deck, span, message))?;
    circuit.saves = saves;
    circuit.prints = prints;
    circuit.nodes = nodes.into_names();

    let env = analyses::Env {
        deck,
        circuit: &circuit,
        eval: &eval,
        elaborate: &|variant| elaborate(variant).map(|(c, _)| c),
    };
    circuit.analyses =
        analyses::analyses(&env).map_err(|(span, message)| error_at(deck, span, message))?;
    let names = flat.names;
    let locate = |name: &str| names.get(name).map(|s| deck.location(*s));
    warnings.extend(checks::check(&circuit, &locate)?);
    Ok((circuit, dedup(warnings)))
}

/// Room in the R, C and L families for the leaves of their kind (the bulk of a large deck),
/// so those vectors are not copied and faulted in again at each doubling.
fn reserve_families(leaves: &[subckt::Leaf<'_>], circuit: &mut Circuit) {
    let (mut r, mut c, mut l) = (0, 0, 0);
    for leaf in leaves {
        match leaf.element.kind {
            ElementKind::Resistor { .. } => r += 1,
            ElementKind::Capacitor { .. } => c += 1,
            ElementKind::Inductor { .. } => l += 1,
            _ => {}
        }
    }
    circuit.resistors.reserve_exact(r);
    circuit.capacitors.reserve_exact(c);
    circuit.inductors.reserve_exact(l);
}

/// The same warning from every instance of a subckt is reported once.
fn dedup(warnings: Vec<Warning>) -> Vec<Warning> {
    let mut seen = HashSet::new();
    warnings
        .into_iter()
        .filter(|w| seen.insert((w.message.clone(), w.location.clone())))
        .collect()
}

fn define_global_params(deck: &Deck, scopes: &mut Scopes) -> Result<(), ElabError> {
    let mut defs = Vec::new();
    let mut spans: Vec<Span> = Vec::new();
    for item in &deck.items {
        if let Item::Param(assigns, span) = item {
            for a in assigns {
                defs.push(ParamDef {
                    name: a.name.to_lowercase(),
                    value: &a.value,
                });
                spans.push(*span);
            }
        }
    }
    scopes.define_global(&defs).map_err(|e| {
        let span = spans.get(e.def).copied().unwrap_or_default();
        error_at(deck, span, e.message)
    })
}

fn last_tran(
    deck: &Deck,
    scopes: &Scopes,
    warnings: &mut Vec<Warning>,
) -> Result<Option<TranSpec>, ElabError> {
    let cards: Vec<_> = deck
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Tran(t) => Some(t),
            _ => None,
        })
        .collect();
    let Some(last) = cards.last() else {
        return Ok(None);
    };
    for earlier in &cards[..cards.len() - 1] {
        warnings.push(warning_at(
            deck,
            earlier.span,
            format!(
                ".tran card ignored: a later one (at {}) is used",
                deck.location(last.span)
            ),
        ));
    }
    directives::tran(last, scopes)
        .map(Some)
        .map_err(|m| error_at(deck, last.span, m))
}

fn options(
    deck: &Deck,
    scopes: &Scopes,
    warnings: &mut Vec<Warning>,
) -> Result<SimOptions, ElabError> {
    let mut options = SimOptions::default();
    for item in &deck.items {
        let Item::Options(entries, span) = item else {
            continue;
        };
        for entry in entries {
            match directives::apply_option(&mut options, entry, scopes) {
                Ok(OptionOutcome::Applied) => {}
                Ok(OptionOutcome::Ignored(m)) => warnings.push(warning_at(deck, *span, m)),
                Err(m) => return Err(error_at(deck, *span, m)),
            }
        }
    }
    Ok(options)
}

fn initial_conditions(
    deck: &Deck,
    scopes: &Scopes,
    node: &dyn Fn(&str) -> Option<usize>,
) -> Result<Vec<(usize, f64)>, ElabError> {
    let mut out = Vec::new();
    for item in &deck.items {
        let Item::Ic(entries, span) = item else {
            continue;
        };
        for entry in entries {
            let lower = entry.node.to_lowercase();
            let name = lower
                .strip_prefix("v(")
                .and_then(|s| s.strip_suffix(')'))
                .unwrap_or(&lower)
                .trim();
            let Some(index) = node(name) else {
                return Err(error_at(
                    deck,
                    *span,
                    format!(".ic names unknown node {name}"),
                ));
            };
            let value = scopes
                .eval(super::params::GLOBAL, &entry.value)
                .map_err(|e| error_at(deck, *span, e.describe(&format!(".ic v({name})"))))?;
            out.push((index, value));
        }
    }
    Ok(out)
}

/// `.save` vectors and `.print tran` vectors, canonical and deduplicated.
fn output_vectors(
    deck: &Deck,
    known: &VectorNames,
    warnings: &mut Vec<Warning>,
) -> Result<(Vec<String>, Vec<String>), ElabError> {
    let mut saves = Vec::new();
    let mut save_all = false;
    let mut prints = Vec::new();
    let mut seen: [HashSet<String>; 2] = Default::default();
    for item in &deck.items {
        let (vectors, span, which) = match item {
            Item::Save(v, span) => (v, *span, 0),
            Item::Print {
                analysis,
                vectors,
                span,
            } => {
                if !analysis.eq_ignore_ascii_case("tran") {
                    warnings.push(warning_at(
                        deck,
                        *span,
                        format!(
                            ".print {} is not supported and is ignored",
                            analysis.to_lowercase()
                        ),
                    ));
                    continue;
                }
                (vectors, *span, 1)
            }
            _ => continue,
        };
        for written in vectors {
            match directives::vector(written, known) {
                Ok(Vector::All) => save_all |= which == 0,
                Ok(Vector::Named(n)) => {
                    if seen[which].insert(n.clone()) {
                        if which == 0 {
                            saves.push(n);
                        } else {
                            prints.push(n);
                        }
                    }
                }
                Err(m) => return Err(error_at(deck, span, m)),
            }
        }
    }
    if save_all {
        saves.clear();
    }
    Ok((saves, prints))
}
