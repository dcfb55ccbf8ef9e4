//! `.if (cond)`, `.elseif (cond)`, `.else`, `.endif`: the condition cards of a conditional
//! block (the block itself is assembled by the deck builder, which nests it like a `.subckt`).
//! A condition is a `.param` expression, written in parentheses or braces; as in ngspice, a
//! single `=` there compares (`.if (a = 2)` is `.if (a == 2)`). Which branch holds is decided
//! when the circuit is built, from the parameters (`crate::circuit`).

use super::ast::Value;
use super::cards::{Kind, Token};
use super::diag::Diag;
use super::fields::Fields;

/// The condition after `.if`/`.elseif` (`head`): the rest of the card as one expression.
pub(super) fn condition(f: &mut Fields<'_, '_>, head: &Token<'_>) -> Result<Value, Diag> {
    rest_as_expression(f, &format!("a condition after {}", head.text))
}

/// The rest of the card read as one `.param` expression (its fields joined as written, a
/// lone `=` read as `==`); `what` names it for the message when nothing is left.
pub(super) fn rest_as_expression(f: &mut Fields<'_, '_>, what: &str) -> Result<Value, Diag> {
    let mut tokens = Vec::new();
    while let Some(t) = f.next() {
        tokens.push(t);
    }
    if tokens.is_empty() {
        return Err(f.error_here(format!("expected {what}")));
    }
    tokens_as_expression(f, &tokens)
}

/// Fields read as one `.param` expression: joined as written (a blank where the text had
/// one), a lone `=` read as `==`, `{…}`/`'…'` parenthesised.
pub(super) fn tokens_as_expression(
    f: &Fields<'_, '_>,
    tokens: &[Token<'_>],
) -> Result<Value, Diag> {
    let Some(first) = tokens.first().copied() else {
        return Err(f.error_here("expected an expression"));
    };
    let mut text = String::new();
    let mut previous: Option<Token<'_>> = None;
    let mut i = 0;
    while let Some(t) = tokens.get(i).copied() {
        let touching = |a: &Token<'_>, b: &Token<'_>| a.line == b.line && a.end_col() == b.col;
        if previous.is_some_and(|p| !touching(&p, &t)) {
            text.push(' ');
        }
        match t.kind {
            Kind::Punct if t.is_punct('=') => {
                let doubled = tokens
                    .get(i + 1)
                    .is_some_and(|n| n.is_punct('=') && touching(&t, n));
                let compound = previous.is_some_and(|p| {
                    touching(&p, &t) && p.kind == Kind::Word && p.text.ends_with(['<', '>', '!'])
                });
                if doubled {
                    i += 1;
                }
                text.push_str(if compound { "=" } else { "==" });
            }
            Kind::Expr => {
                text.push('(');
                text.push_str(t.text);
                text.push(')');
            }
            _ => text.push_str(t.text),
        }
        previous = tokens.get(i).copied();
        i += 1;
    }
    let whole = Token {
        kind: Kind::Word,
        text: &text,
        line: first.line,
        col: first.col,
    };
    f.expression(&whole)
}
