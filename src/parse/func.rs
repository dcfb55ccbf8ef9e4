//! `.func name(p1, p2, …) [=] body`: a user function of `.param` and value expressions. The
//! body is a `{…}`/`'…'` expression or the rest of the card; the parameters are names. Calls
//! are expanded when the circuit is built (`crate::circuit`).

use super::ast::{FuncDef, Value};
use super::conditional::rest_as_expression;
use super::diag::Diag;
use super::fields::Fields;

const USAGE: &str = "(.func name(p1, p2) {body})";

pub(super) fn parse(f: &mut Fields<'_, '_>) -> Result<FuncDef, Diag> {
    let name = f.word(format_args!("expected a function name {USAGE}"))?;
    if !f.eat_punct('(') {
        return Err(f.expected(format!("expected '(' after .func {} {USAGE}", name.text)));
    }
    let mut params = Vec::new();
    loop {
        f.skip_commas();
        if f.eat_punct(')') {
            break;
        }
        let p = f.word(format_args!("expected a parameter name or ')' {USAGE}"))?;
        if params
            .iter()
            .any(|q: &String| q.eq_ignore_ascii_case(p.text))
        {
            return Err(f.error_at(&p, format!("parameter {} given twice in .func", p.text)));
        }
        params.push(p.text.to_string());
    }
    f.eat_punct('=');
    let body = match rest_as_expression(f, &format!("a body for .func {} {USAGE}", name.text))? {
        Value::Expr(e) => *e,
        Value::Number(x) => super::ast::Expr::Number(x),
    };
    Ok(FuncDef {
        name: name.text.to_string(),
        params,
        body,
        span: f.span(),
    })
}
