//! The gate form of the E source, PSpice's behavioural gate that ngspice reads:
//!
//! ```text
//! E n+ n- {and|nand|or|nor}(n) in1+ in1- … inn+ inn- (x0, y0) (x1, y1)
//! ```
//!
//! ngspice turns the card into its XSPICE `multi_input_pwl` model (`inp_chk_for_multi_in_vcvs`
//! in `inpcom.c`, the model in `xspice/icm/analog/multi_input_pwl/cfunc.mod`): the output
//! voltage is a transfer curve of one controlling input, the smallest of the differential
//! input voltages for `and`/`nand`, the largest for `or`/`nor`:
//!
//! ```text
//! x = min_k v(ink+, ink-)  (and, nand)      x = max_k v(ink+, ink-)  (or, nor)
//! v(n+, n-) = y0                         for x ≤ x0
//!           = y0 + (y1 − y0)·(x − x0)/(x1 − x0)   for x0 < x < x1
//!           = y1                         for x ≥ x1
//! ```
//!
//! The name only picks min or max: `nand` does not invert, the points do (ngspice 39.3). The
//! curve has exactly two points, as in ngspice, written `(x, y)` or `x,y`; `n` is not checked
//! against the inputs there, and a mismatch is only warned of here. The card becomes a
//! behavioural voltage source of that expression. ngspice's XSPICE model loads no derivative
//! (its Newton iterates it as a fixed point); the behavioural source has the exact one, which
//! changes how Newton gets there, not where.

use super::ast::{BinOp, ControlledOutput, ElementKind, Expr, Span, Value};
use super::cards::{Kind, Token};
use super::diag::Diag;
use super::element::Form;
use super::fields::{Fields, Unit};

/// The gate names ngspice's rewrite recognises, and whether the controlling input is the
/// smallest.
const GATES: [(&str, bool); 4] = [("and", true), ("nand", true), ("or", false), ("nor", false)];

/// Whether the card goes on with a gate form (`and(`, `nand(`, `or(`, `nor(`).
pub(super) fn ahead(f: &Fields<'_, '_>) -> bool {
    f.peek()
        .is_some_and(|t| GATES.iter().any(|(g, _)| t.is_keyword(g)))
        && f.peek_at(1).is_some_and(|p| p.is_punct('('))
}

fn binary(op: BinOp, a: Expr, b: Expr) -> Expr {
    Expr::Binary(op, Box::new(a), Box::new(b))
}

fn constant(v: Value) -> Expr {
    match v {
        Value::Number(x) => Expr::Number(x),
        Value::Expr(e) => *e,
    }
}

/// `E n+ n- gate(n) inputs… points…`, the cursor on the gate name.
pub(super) fn gate(
    f: &mut Fields<'_, '_>,
    form: &Form<'_>,
    nodes: [String; 2],
) -> Result<ElementKind, Diag> {
    let Some(name) = f.next() else {
        return Err(f.expected(form.expected("a gate")));
    };
    let smallest = GATES
        .iter()
        .find(|(g, _)| name.is_keyword(g))
        .is_some_and(|(_, s)| *s);
    let file = f.span().file;
    let at = |t: &Token<'_>| Span {
        file,
        line: t.line,
        col: t.col,
    };
    let span = at(&name);
    f.eat_punct('(');
    let count = f.value(
        form.expected("the number of gate inputs in gate(n)"),
        Unit::Other,
    )?;
    if !f.eat_punct(')') {
        return Err(f.expected(form.expected("')' after the number of gate inputs")));
    }
    let mut inputs = Vec::new();
    while let Some(t) = f.peek() {
        if t.kind != Kind::Word || f.peek_at(1).is_some_and(|c| c.is_punct(',')) {
            break;
        }
        inputs.push(t);
        f.next();
    }
    if inputs.is_empty() || inputs.len() % 2 == 1 {
        return Err(f.expected(form.expected(
            "pairs of input nodes (in+ in-) after the gate: gate(n) in1+ in1- … (x0, y0) (x1, y1)",
        )));
    }
    let two_points = |found: &str| {
        format!(
            "the gate form of {} {} takes exactly two points (x0, y0) (x1, y1), as ngspice; \
             found {found}",
            form.noun, form.name
        )
    };
    let mut points = Vec::new();
    while let Some(t) = f.peek() {
        if points.len() == 2 {
            return Err(f.error_at(&t, two_points("a third")));
        }
        let open = f.eat_punct('(');
        let x = f.value(
            form.expected("a point x,y of the gate's transfer curve"),
            Unit::Other,
        )?;
        if !f.eat_punct(',') {
            return Err(f.expected(form.expected("',' between x and y of a gate point")));
        }
        let y = f.value(form.expected("the y of a gate point x,y"), Unit::Other)?;
        if open && !f.eat_punct(')') {
            return Err(f.expected(form.expected("')' closing a gate point (x, y)")));
        }
        points.push((constant(x), constant(y)));
    }
    let [(x0, y0), (x1, y1)]: [(Expr, Expr); 2] = points
        .try_into()
        .map_err(|p: Vec<_>| f.error_here(two_points(&p.len().to_string())))?;
    if let Value::Number(n) = count {
        if n != (inputs.len() / 2) as f64 {
            f.warn(
                &name,
                format!(
                    "{} {}: {}({n}) names {n} inputs but {} are given; all of them are used, \
                     as in ngspice",
                    form.noun,
                    form.name,
                    name.text,
                    inputs.len() / 2
                ),
            );
        }
    }
    let voltage = |pair: &[Token<'_>]| Expr::Voltage {
        pos: pair[0].text.to_string(),
        neg: Some(pair[1].text.to_string()),
        span: at(&pair[0]),
    };
    let pick = if smallest { "min" } else { "max" };
    let x = extremum(inputs.chunks_exact(2).map(voltage).collect(), pick, span);
    Ok(ElementKind::Behavioural {
        output: ControlledOutput::Voltage,
        nodes,
        expr: transfer(x, [x0, y0, x1, y1]),
    })
}

/// `min` (or `max`) of the terms, as a balanced tree of two-argument calls (so that many
/// inputs do not make a tall tree).
fn extremum(mut terms: Vec<Expr>, pick: &str, span: Span) -> Expr {
    while terms.len() > 1 {
        let mut paired = Vec::with_capacity(terms.len().div_ceil(2));
        let mut rest = terms.into_iter();
        while let Some(a) = rest.next() {
            paired.push(match rest.next() {
                Some(b) => Expr::Call {
                    name: pick.into(),
                    args: vec![a, b],
                    span,
                },
                None => a,
            });
        }
        terms = paired;
    }
    terms.pop().unwrap_or(Expr::Number(0.0))
}

/// `x ≤ x0 ? y0 : (x ≥ x1 ? y1 : y0 + (y1 − y0)·(x − x0)/(x1 − x0))`.
fn transfer(x: Expr, [x0, y0, x1, y1]: [Expr; 4]) -> Expr {
    let ramp = binary(
        BinOp::Add,
        y0.clone(),
        binary(
            BinOp::Div,
            binary(
                BinOp::Mul,
                binary(BinOp::Sub, y1.clone(), y0.clone()),
                binary(BinOp::Sub, x.clone(), x0.clone()),
            ),
            binary(BinOp::Sub, x1.clone(), x0.clone()),
        ),
    );
    let upper = Expr::Ternary(
        Box::new(binary(BinOp::Ge, x.clone(), x1)),
        Box::new(y1),
        Box::new(ramp),
    );
    Expr::Ternary(
        Box::new(binary(BinOp::Le, x, x0)),
        Box::new(y0),
        Box::new(upper),
    )
}
