//! Parameters: scopes of evaluated `.param` values, and the evaluation of `.param` and `{…}`
//! value expressions with the shared expression compiler (`crate::expr`, in its `.param`
//! dialect: numparam's semantics; names are case-insensitive).
//!
//! Scoping follows ngspice 39.3 (checked by running it): a subcircuit instance sees its own
//! parameters first, then those of the instance that called it, and so on up to the global
//! `.param`s (dynamic scoping). Within one scope definitions are order-independent: a parameter
//! may use one defined later, and a cycle (`a -> b -> a`) is an error.
//!
//! Both the compiler and the dependency resolution use explicit stacks, so a deep expression
//! tree or a long chain of parameters cannot overflow the call stack.

use crate::expr::{compile, Context};
use crate::parse::ast::{Expr, Value};
use std::collections::HashMap;

/// Index of a scope in [`Scopes`].
pub(crate) type ScopeId = usize;

/// The global scope (the deck's top-level `.param`s).
pub(crate) const GLOBAL: ScopeId = 0;

#[derive(Debug, Default)]
struct Scope {
    values: HashMap<String, f64>,
    parent: Option<ScopeId>,
}

/// An arena of evaluated scopes; each points at the scope it was called from.
#[derive(Debug)]
pub(crate) struct Scopes {
    scopes: Vec<Scope>,
}

impl Default for Scopes {
    fn default() -> Self {
        Scopes {
            scopes: vec![Scope::default()],
        }
    }
}

impl Scopes {
    /// The value of a (lowercase) parameter seen from `scope`.
    pub(crate) fn lookup(&self, scope: ScopeId, name: &str) -> Option<f64> {
        let mut current = Some(scope);
        while let Some(id) = current {
            let s = self.scopes.get(id)?;
            if let Some(&v) = s.values.get(name) {
                return Some(v);
            }
            current = s.parent;
        }
        None
    }

    fn add(&mut self, values: HashMap<String, f64>, parent: Option<ScopeId>) -> ScopeId {
        self.scopes.push(Scope { values, parent });
        self.scopes.len() - 1
    }

    fn set_global(&mut self, values: HashMap<String, f64>) {
        if let Some(global) = self.scopes.get_mut(GLOBAL) {
            global.values = values;
        }
    }

    /// Evaluate a value in `scope`.
    pub(crate) fn eval(&self, scope: ScopeId, value: &Value) -> Result<f64, EvalError> {
        match value {
            Value::Number(x) if x.is_finite() => Ok(*x),
            Value::Number(_) => Err(EvalError::NotFinite),
            Value::Expr(e) => eval_expr(e, &|name| self.lookup(scope, name)),
        }
    }
}

/// Why an expression could not be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EvalError {
    /// Reference to a parameter that no scope defines (lowercase name).
    Unknown(String),
    DivisionByZero,
    /// The result (or an intermediate) is infinite or NaN.
    NotFinite,
    /// An operation out of its domain, described (`sqrt(-4) is out of range …`).
    OutOfRange(String),
    /// Not a value expression (`v()` in a `.param`, a bad `pwl` table), described.
    Invalid(String),
}

impl EvalError {
    /// A message naming what was being evaluated (`what`, e.g. "resistor r1").
    pub(crate) fn describe(&self, what: &str) -> String {
        match self {
            EvalError::Unknown(p) => format!("unknown parameter {p} in {what}"),
            EvalError::DivisionByZero => format!("division by zero in {what}"),
            EvalError::NotFinite => format!("{what} evaluates to a non-finite number"),
            EvalError::OutOfRange(m) | EvalError::Invalid(m) => format!("{m} in {what}"),
        }
    }
}

/// Evaluate an expression; `lookup` receives lowercase parameter names.
pub(crate) fn eval_expr(
    expr: &Expr,
    lookup: &dyn Fn(&str) -> Option<f64>,
) -> Result<f64, EvalError> {
    let program = compile(expr, &Context::param(lookup)).map_err(|e| match e.unknown {
        Some(name) => EvalError::Unknown(name),
        None => EvalError::Invalid(e.message),
    })?;
    let value = match program.constant() {
        Some(x) => Ok(x),
        None => program.value(&[], 0.0, &mut program.scratch()),
    };
    match value {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(EvalError::NotFinite),
        Err(e) if e.is_division_by_zero() => Err(EvalError::DivisionByZero),
        Err(e) => Err(EvalError::OutOfRange(e.to_string())),
    }
}

/// The lowercase names an expression refers to (with repeats).
fn references(value: &Value) -> Vec<String> {
    let mut out = Vec::new();
    let Value::Expr(expr) = value else {
        return out;
    };
    let mut stack = vec![&**expr];
    while let Some(e) = stack.pop() {
        match e {
            Expr::Number(_) | Expr::Voltage { .. } | Expr::Current { .. } => {}
            Expr::Name(p) => out.push(p.to_lowercase()),
            Expr::Unary(_, inner) => stack.push(inner),
            Expr::Binary(_, a, b) => stack.extend([&**a, &**b]),
            Expr::Ternary(c, a, b) => stack.extend([&**c, &**a, &**b]),
            Expr::Call { args, .. } => stack.extend(args),
        }
    }
    out
}

/// One definition to resolve: lowercase name and value as written.
pub(crate) struct ParamDef<'d> {
    pub name: String,
    pub value: &'d Value,
}

/// A failed resolution: the message, and the index (into the definitions) it concerns.
#[derive(Debug)]
pub(crate) struct ResolveError {
    pub message: String,
    pub def: usize,
}

/// Evaluate a set of order-independent definitions on top of already fixed values (`fixed`,
/// e.g. instance overrides), seen from `parent`. The last definition of a name wins.
fn resolve(
    scopes: &Scopes,
    fixed: HashMap<String, f64>,
    defs: &[ParamDef],
    parent: Option<ScopeId>,
) -> Result<HashMap<String, f64>, ResolveError> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, d) in defs.iter().enumerate() {
        if !fixed.contains_key(&d.name) {
            index.insert(d.name.as_str(), i);
        }
    }
    let deps: Vec<Vec<usize>> = defs
        .iter()
        .map(|d| {
            references(d.value)
                .iter()
                .filter_map(|r| index.get(r.as_str()).copied())
                .collect()
        })
        .collect();

    #[derive(Clone, Copy, PartialEq)]
    enum State {
        New,
        Active,
        Done,
    }
    let mut state = vec![State::New; defs.len()];
    let mut values = fixed;
    // In definition order, so the cycle reported is deterministic.
    for (root, def) in defs.iter().enumerate() {
        if index.get(def.name.as_str()) != Some(&root) || state.get(root) != Some(&State::New) {
            continue;
        }
        // Depth-first: (definition, next dependency to visit).
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        if let Some(s) = state.get_mut(root) {
            *s = State::Active;
        }
        while let Some(&mut (node, ref mut next)) = stack.last_mut() {
            let node_deps = deps.get(node).map(Vec::as_slice).unwrap_or(&[]);
            if let Some(&dep) = node_deps.get(*next) {
                *next += 1;
                match state.get(dep).copied() {
                    Some(State::New) => {
                        state[dep] = State::Active;
                        stack.push((dep, 0));
                    }
                    Some(State::Active) => {
                        let start = stack.iter().position(|&(n, _)| n == dep).unwrap_or(0);
                        let mut cycle: Vec<&str> = stack[start..]
                            .iter()
                            .map(|&(n, _)| defs[n].name.as_str())
                            .collect();
                        cycle.push(defs[dep].name.as_str());
                        return Err(ResolveError {
                            message: format!(
                                "parameter {} is defined in terms of itself: {}",
                                defs[dep].name,
                                cycle.join(" -> ")
                            ),
                            def: dep,
                        });
                    }
                    _ => {}
                }
                continue;
            }
            let def = &defs[node];
            let v = match def.value {
                Value::Number(x) if x.is_finite() => Ok(*x),
                Value::Number(_) => Err(EvalError::NotFinite),
                Value::Expr(e) => eval_expr(e, &|name| {
                    values
                        .get(name)
                        .copied()
                        .or_else(|| parent.and_then(|p| scopes.lookup(p, name)))
                }),
            };
            let v = v.map_err(|e| ResolveError {
                message: e.describe(&format!("parameter {}", def.name)),
                def: node,
            })?;
            values.insert(def.name.clone(), v);
            state[node] = State::Done;
            stack.pop();
        }
    }
    Ok(values)
}

impl Scopes {
    /// Resolve the global `.param`s into the global scope.
    pub(crate) fn define_global(&mut self, defs: &[ParamDef]) -> Result<(), ResolveError> {
        let values = resolve(self, HashMap::new(), defs, None)?;
        self.set_global(values);
        Ok(())
    }

    /// Resolve an instance scope (subckt defaults and local `.param`s over `fixed` overrides),
    /// called from `parent`, and add it.
    pub(crate) fn define_child(
        &mut self,
        fixed: HashMap<String, f64>,
        defs: &[ParamDef],
        parent: ScopeId,
    ) -> Result<ScopeId, ResolveError> {
        let values = resolve(self, fixed, defs, Some(parent))?;
        Ok(self.add(values, Some(parent)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::parse::ast::{BinOp, UnaryOp};

    fn p(n: &str) -> Box<Expr> {
        Box::new(Expr::Name(n.into()))
    }
    fn num(x: f64) -> Box<Expr> {
        Box::new(Expr::Number(x))
    }
    fn bin(op: BinOp, a: Box<Expr>, b: Box<Expr>) -> Value {
        Value::expr(Expr::Binary(op, a, b))
    }

    #[test]
    fn evaluates_arithmetic_with_precedence_as_built() {
        // (2 + 3) * -(4) / 8 = -2.5
        let e = Expr::Binary(
            BinOp::Div,
            Box::new(Expr::Binary(
                BinOp::Mul,
                Box::new(Expr::Binary(BinOp::Add, num(2.0), num(3.0))),
                Box::new(Expr::Unary(UnaryOp::Neg, num(4.0))),
            )),
            num(8.0),
        );
        assert_eq!(eval_expr(&e, &|_| None), Ok(-2.5));
    }

    #[test]
    fn deep_expression_does_not_overflow() {
        let mut e = Expr::Number(0.0);
        for _ in 0..200_000 {
            e = Expr::Binary(BinOp::Add, Box::new(e), num(1.0));
        }
        assert_eq!(eval_expr(&e, &|_| None), Ok(200_000.0));
        // Drop iteratively too: a deep Box chain would overflow in the default drop.
        let mut cur = e;
        while let Expr::Binary(_, a, _) = cur {
            cur = *a;
        }
    }

    #[test]
    fn forward_reference_and_case_folding() {
        let b_val = bin(BinOp::Mul, p("A"), num(2.0));
        let a_val = Value::Number(3.0);
        let defs = [
            ParamDef {
                name: "b".into(),
                value: &b_val,
            },
            ParamDef {
                name: "a".into(),
                value: &a_val,
            },
        ];
        let mut s = Scopes::default();
        s.define_global(&defs).map_err(|e| e.message).unwrap();
        assert_eq!(s.lookup(GLOBAL, "b"), Some(6.0));
    }

    #[test]
    fn cycle_is_reported_with_its_path() {
        let a_val = bin(BinOp::Add, p("b"), num(1.0));
        let b_val = bin(BinOp::Add, p("a"), num(1.0));
        let defs = [
            ParamDef {
                name: "a".into(),
                value: &a_val,
            },
            ParamDef {
                name: "b".into(),
                value: &b_val,
            },
        ];
        let err = Scopes::default().define_global(&defs).unwrap_err();
        assert!(err.message.contains("a -> b -> a"), "{}", err.message);
    }

    #[test]
    fn long_chain_resolves_without_recursion() {
        let n = 100_000;
        let values: Vec<Value> = (0..n)
            .map(|i| {
                if i + 1 == n {
                    Value::Number(1.0)
                } else {
                    bin(BinOp::Add, p(&format!("p{}", i + 1)), num(1.0))
                }
            })
            .collect();
        let defs: Vec<ParamDef> = values
            .iter()
            .enumerate()
            .map(|(i, v)| ParamDef {
                name: format!("p{i}"),
                value: v,
            })
            .collect();
        let mut s = Scopes::default();
        s.define_global(&defs).map_err(|e| e.message).unwrap();
        assert_eq!(s.lookup(GLOBAL, "p0"), Some(n as f64));
    }

    #[test]
    fn division_by_zero_and_unknown_names() {
        let v = bin(BinOp::Div, num(1.0), p("z"));
        let defs = [ParamDef {
            name: "q".into(),
            value: &v,
        }];
        let err = Scopes::default().define_global(&defs).unwrap_err();
        assert_eq!(err.message, "unknown parameter z in parameter q");
        let zero = Value::Number(0.0);
        let defs = [
            ParamDef {
                name: "q".into(),
                value: &v,
            },
            ParamDef {
                name: "z".into(),
                value: &zero,
            },
        ];
        let err = Scopes::default().define_global(&defs).unwrap_err();
        assert_eq!(err.message, "division by zero in parameter q");
    }

    #[test]
    fn child_scope_sees_caller_and_overrides() {
        let g = Value::Number(5.0);
        let mut s = Scopes::default();
        s.define_global(&[ParamDef {
            name: "g".into(),
            value: &g,
        }])
        .map_err(|e| e.message)
        .unwrap();
        let d = bin(BinOp::Mul, p("g"), p("k"));
        let k_default = Value::Number(1.0);
        let fixed = HashMap::from([("k".to_string(), 3.0)]);
        let child = s
            .define_child(
                fixed,
                &[
                    ParamDef {
                        name: "k".into(),
                        value: &k_default,
                    },
                    ParamDef {
                        name: "d".into(),
                        value: &d,
                    },
                ],
                GLOBAL,
            )
            .map_err(|e| e.message)
            .unwrap();
        assert_eq!(s.lookup(child, "d"), Some(15.0));
        assert_eq!(s.lookup(child, "g"), Some(5.0));
        assert_eq!(s.lookup(GLOBAL, "d"), None);
    }
}
