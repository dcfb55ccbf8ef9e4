//! `.func` user functions, expanded before anything is evaluated: every call `f(a, b)` of a
//! function defined by `.func f(x, y) {body}` is replaced by its body with `x` → `a`,
//! `y` → `b`, in every expression of the deck (values, `.param`s, model parameters, B
//! sources, other function bodies), so both evaluators (`.param` values and behavioural
//! sources) see plain expressions. A function's parameters shadow `.param`s of the same name.
//!
//! Functions are deck-wide (wherever the `.func` card stands, as ngspice's are outside
//! subcircuits); names are case-insensitive; a function defined twice, or one that calls
//! itself (directly or not), is an error. Expansion is bounded: a call chain deeper than
//! [`MAX_CALL_DEPTH`] or an expanded expression deeper than [`MAX_TREE_DEPTH`] is refused.

use super::diag::error_at;
use crate::error::ElabError;
use crate::parse::ast::{
    Deck, ElementKind, Expr, FuncDef, Item, OptionValue, SourceSpec, Span, TranFunction, Value,
};
use std::borrow::Cow;
use std::collections::HashMap;

/// Deepest chain of function calls expanded inside one another.
const MAX_CALL_DEPTH: usize = 64;
/// Deepest expression tree an expansion may produce.
const MAX_TREE_DEPTH: usize = 2048;

type Funcs = HashMap<String, FuncDef>;

/// The deck with every user function call expanded (borrowed as it is when it defines none).
pub(crate) fn expand(deck: &Deck) -> Result<Cow<'_, Deck>, ElabError> {
    let mut funcs = Funcs::new();
    collect(deck, &deck.items, &mut funcs)?;
    if funcs.is_empty() {
        return Ok(Cow::Borrowed(deck));
    }
    let mut expanded = deck.clone();
    let mut items = std::mem::take(&mut expanded.items);
    let mut failure = None;
    for_each_expr(&mut items, &mut |e, span| {
        if failure.is_none() {
            if let Err(message) = expand_expr(e, &funcs, 0, 0) {
                failure = Some(error_at(deck, span, message));
            }
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    expanded.items = items;
    Ok(Cow::Owned(expanded))
}

fn collect(deck: &Deck, items: &[Item], funcs: &mut Funcs) -> Result<(), ElabError> {
    for item in items {
        match item {
            Item::Func(def) => {
                let name = def.name.to_lowercase();
                if funcs.contains_key(&name) {
                    return Err(error_at(
                        deck,
                        def.span,
                        format!(".func {name} is defined twice"),
                    ));
                }
                let mut def = def.clone();
                for p in &mut def.params {
                    *p = p.to_lowercase();
                }
                funcs.insert(name, def);
            }
            Item::Subckt(s) => collect(deck, &s.items, funcs)?,
            Item::If(c) => {
                for (_, branch) in &c.branches {
                    collect(deck, branch, funcs)?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Expand the calls in `e`; `calls` is how many expansions enclose it, `depth` its depth in
/// the tree.
fn expand_expr(e: &mut Expr, funcs: &Funcs, calls: usize, depth: usize) -> Result<(), String> {
    if depth > MAX_TREE_DEPTH {
        return Err(format!(
            "expression too deep after expanding .func calls (more than {MAX_TREE_DEPTH} levels)"
        ));
    }
    match e {
        Expr::Number(_) | Expr::Name(_) | Expr::Voltage { .. } | Expr::Current { .. } => {}
        Expr::Unary(_, a) => expand_expr(a, funcs, calls, depth + 1)?,
        Expr::Binary(_, a, b) => {
            expand_expr(a, funcs, calls, depth + 1)?;
            expand_expr(b, funcs, calls, depth + 1)?;
        }
        Expr::Ternary(c, a, b) => {
            expand_expr(c, funcs, calls, depth + 1)?;
            expand_expr(a, funcs, calls, depth + 1)?;
            expand_expr(b, funcs, calls, depth + 1)?;
        }
        Expr::Call { name, args, .. } => {
            for a in args.iter_mut() {
                expand_expr(a, funcs, calls, depth + 1)?;
            }
            let lower = name.to_lowercase();
            if let Some(def) = funcs.get(&lower) {
                if args.len() != def.params.len() {
                    return Err(format!(
                        "function {lower} takes {} argument(s), got {}",
                        def.params.len(),
                        args.len()
                    ));
                }
                if calls >= MAX_CALL_DEPTH {
                    return Err(format!(
                        "function {lower} calls itself (or .func calls nest deeper than \
                         {MAX_CALL_DEPTH})"
                    ));
                }
                let bound: HashMap<&str, &Expr> = def
                    .params
                    .iter()
                    .map(String::as_str)
                    .zip(args.iter())
                    .collect();
                let mut body = def.body.clone();
                substitute(&mut body, &bound, depth)?;
                expand_expr(&mut body, funcs, calls + 1, depth)?;
                *e = body;
            }
        }
    }
    Ok(())
}

/// Replace the names in `bound` by their expressions.
fn substitute(e: &mut Expr, bound: &HashMap<&str, &Expr>, depth: usize) -> Result<(), String> {
    if depth > MAX_TREE_DEPTH {
        return Err(format!(
            "expression too deep after expanding .func calls (more than {MAX_TREE_DEPTH} levels)"
        ));
    }
    match e {
        Expr::Name(n) => {
            if let Some(&value) = bound.get(n.to_lowercase().as_str()) {
                *e = value.clone();
            }
        }
        Expr::Number(_) | Expr::Voltage { .. } | Expr::Current { .. } => {}
        Expr::Unary(_, a) => substitute(a, bound, depth + 1)?,
        Expr::Binary(_, a, b) => {
            substitute(a, bound, depth + 1)?;
            substitute(b, bound, depth + 1)?;
        }
        Expr::Ternary(c, a, b) => {
            substitute(c, bound, depth + 1)?;
            substitute(a, bound, depth + 1)?;
            substitute(b, bound, depth + 1)?;
        }
        Expr::Call { args, .. } => {
            for a in args {
                substitute(a, bound, depth + 1)?;
            }
        }
    }
    Ok(())
}

/// Visit every expression of `items` (recursively through subcircuits and conditionals) with
/// the span of the card it is on.
fn for_each_expr(items: &mut [Item], visit: &mut dyn FnMut(&mut Expr, Span)) {
    for item in items {
        let mut values: Vec<&mut Value> = Vec::new();
        let span = match item {
            Item::Element(el) => {
                match &mut el.kind {
                    ElementKind::Resistor { value, .. } => values.push(value),
                    ElementKind::Capacitor { value, ic, .. }
                    | ElementKind::Inductor { value, ic, .. } => {
                        values.push(value);
                        values.extend(ic.as_mut());
                    }
                    ElementKind::Diode { area, ic, .. } => {
                        values.extend(area.as_mut());
                        values.extend(ic.as_mut());
                    }
                    ElementKind::VSource { source, .. } | ElementKind::ISource { source, .. } => {
                        source_values(source, &mut values)
                    }
                    ElementKind::VoltageControlled { gain, .. }
                    | ElementKind::CurrentControlled { gain, .. } => values.push(gain),
                    ElementKind::Behavioural { expr, .. } => visit(expr, el.span),
                    ElementKind::SubcktCall { params, .. } => {
                        values.extend(params.iter_mut().map(|p| &mut p.value))
                    }
                    ElementKind::CodeModel { .. } => {}
                }
                el.span
            }
            Item::Model(m) => {
                values.extend(m.params.iter_mut().map(|p| &mut p.value));
                m.span
            }
            Item::Subckt(s) => {
                values.extend(s.params.iter_mut().map(|p| &mut p.value));
                for_each_expr(&mut s.items, visit);
                s.span
            }
            Item::Param(list, span) => {
                values.extend(list.iter_mut().map(|p| &mut p.value));
                *span
            }
            Item::Tran(t) => {
                values.extend([&mut t.tstep, &mut t.tstop]);
                values.extend(t.tstart.as_mut());
                values.extend(t.tmax.as_mut());
                t.span
            }
            Item::Ic(list, span) => {
                values.extend(list.iter_mut().map(|e| &mut e.value));
                *span
            }
            Item::Options(list, span) => {
                values.extend(list.iter_mut().filter_map(|o| match &mut o.value {
                    OptionValue::Number(v) => Some(v),
                    OptionValue::Flag | OptionValue::Word(_) => None,
                }));
                *span
            }
            Item::Func(def) => {
                visit(&mut def.body, def.span);
                def.span
            }
            Item::If(c) => {
                for (condition, branch) in &mut c.branches {
                    values.extend(condition.as_mut());
                    for_each_expr(branch, visit);
                }
                c.span
            }
            Item::Dc(card) => {
                for sweep in &mut card.sweeps {
                    values.extend([&mut sweep.start, &mut sweep.stop, &mut sweep.step]);
                }
                card.span
            }
            Item::Ac(card) => {
                values.extend([&mut card.points, &mut card.fstart, &mut card.fstop]);
                card.span
            }
            // A measure's PARAM= expression is compiled in the measure's own dialect.
            Item::Meas(_)
            | Item::Comment(_)
            | Item::Op(_)
            | Item::Save(..)
            | Item::Print { .. }
            | Item::Global(..) => continue,
        };
        for v in values {
            if let Value::Expr(e) = v {
                visit(e, span);
            }
        }
    }
}

fn source_values<'a>(source: &'a mut SourceSpec, values: &mut Vec<&'a mut Value>) {
    values.extend(source.dc.as_mut());
    if let Some(ac) = source.ac.as_deref_mut() {
        values.push(&mut ac.magnitude);
        values.extend(ac.phase.as_mut());
    }
    match &mut source.transient {
        Some(TranFunction::Pulse(list) | TranFunction::Sin(list)) => values.extend(list.iter_mut()),
        Some(TranFunction::Pwl {
            points,
            repeat,
            delay,
        }) => {
            for (t, v) in points {
                values.extend([t, v]);
            }
            values.extend(repeat.as_mut());
            values.extend(delay.as_mut());
        }
        None => {}
    }
}
