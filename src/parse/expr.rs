//! Parameter expressions, the text inside `{…}` or `'…'`, into [`Expr`].
//!
//! Grammar (usual precedence, left-associative binary operators):
//! ```text
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | atom
//! atom    := number | name | '(' sum ')'
//! ```
//! Numbers take SPICE suffixes (`2k`, `1meg`). Unary minus always builds [`Expr::Neg`] (a
//! literal inside an expression is never negative), so the tree mirrors the text. Nesting of
//! parentheses and unary operators, and the height of the resulting tree (long `a+b+c+…` chains
//! build deep left-leaning trees), are bounded by [`MAX_DEPTH`], so crafted input can exhaust
//! neither the parser's stack nor that of the recursive `Drop`/`PartialEq` of the tree.

use super::ast::{BinOp, Expr};
use super::number;
use nom::character::complete::{char, multispace0, one_of, satisfy};
use nom::multi::many0_count;
use nom::{IResult, Parser};

/// Deepest allowed nesting of parentheses and unary signs.
pub(crate) const MAX_DEPTH: usize = 256;

/// An expression error: byte offset into the expression text and a message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExprError {
    pub offset: usize,
    pub message: String,
}

/// nom's error type here: where it happened and, for committed errors, why.
#[derive(Debug)]
struct Failure<'a> {
    at: &'a str,
    message: Option<String>,
}

impl<'a> nom::error::ParseError<&'a str> for Failure<'a> {
    fn from_error_kind(input: &'a str, _kind: nom::error::ErrorKind) -> Self {
        Failure {
            at: input,
            message: None,
        }
    }

    fn append(_input: &'a str, _kind: nom::error::ErrorKind, other: Self) -> Self {
        other
    }
}

type PResult<'a, T> = IResult<&'a str, T, Failure<'a>>;

fn fail<T>(at: &str, message: String) -> PResult<'_, T> {
    Err(nom::Err::Failure(Failure {
        at,
        message: Some(message),
    }))
}

/// Parse a whole expression text.
pub(crate) fn parse(text: &str) -> Result<Expr, ExprError> {
    let offset = |at: &str| text.len() - at.len();
    if text.trim().is_empty() {
        return Err(ExprError {
            offset: 0,
            message: "empty expression".into(),
        });
    }
    match sum(text, 0) {
        Ok((rest, (expr, _))) => {
            let rest = rest.trim_start();
            match rest.chars().next() {
                None => Ok(expr),
                Some(')') => Err(ExprError {
                    offset: offset(rest),
                    message: "unmatched ')' in expression".into(),
                }),
                Some(c) => Err(ExprError {
                    offset: offset(rest),
                    message: unexpected(c),
                }),
            }
        }
        Err(nom::Err::Error(f) | nom::Err::Failure(f)) => Err(ExprError {
            offset: offset(f.at),
            message: f
                .message
                .unwrap_or_else(|| match f.at.trim_start().chars().next() {
                    None => {
                        "expression ends where a number, parameter name or '(' was expected".into()
                    }
                    Some(c) => unexpected(c),
                }),
        }),
        Err(nom::Err::Incomplete(_)) => Err(ExprError {
            offset: text.len(),
            message: "incomplete expression".into(),
        }),
    }
}

fn unexpected(c: char) -> String {
    match c {
        '^' => "unsupported operator '^' (expressions support + - * / and parentheses)".into(),
        _ => format!("unexpected '{c}' in expression (expected a number, parameter name, operator or parenthesis)"),
    }
}

fn ws(input: &str) -> PResult<'_, &str> {
    multispace0(input)
}

/// A parsed subexpression and the height of its tree.
type Sub = (Expr, usize);

/// Join two subexpressions, refusing trees taller than [`MAX_DEPTH`].
fn join<'a>(at: &'a str, op: BinOp, lhs: Sub, rhs: Sub) -> PResult<'a, Sub> {
    let height = 1 + lhs.1.max(rhs.1);
    if height > MAX_DEPTH {
        return fail(at, too_deep());
    }
    Ok((
        at,
        (Expr::Binary(op, Box::new(lhs.0), Box::new(rhs.0)), height),
    ))
}

fn too_deep() -> String {
    format!("expression nested too deeply (more than {MAX_DEPTH} levels)")
}

fn sum(input: &str, depth: usize) -> PResult<'_, Sub> {
    let (mut input, mut acc) = product(input, depth)?;
    loop {
        let (after_ws, _) = ws(input)?;
        let Ok((after_op, op)) = one_of::<_, _, Failure>("+-").parse(after_ws) else {
            return Ok((input, acc));
        };
        let (rest, rhs) = product(after_op, depth)?;
        let op = if op == '+' { BinOp::Add } else { BinOp::Sub };
        (input, acc) = join(rest, op, acc, rhs)?;
    }
}

fn product(input: &str, depth: usize) -> PResult<'_, Sub> {
    let (mut input, mut acc) = unary(input, depth)?;
    loop {
        let (after_ws, _) = ws(input)?;
        let Ok((after_op, op)) = one_of::<_, _, Failure>("*/").parse(after_ws) else {
            return Ok((input, acc));
        };
        if after_op.starts_with('*') {
            return fail(
                after_ws,
                "unsupported operator '**' (expressions support + - * / and parentheses)".into(),
            );
        }
        let (rest, rhs) = unary(after_op, depth)?;
        let op = if op == '*' { BinOp::Mul } else { BinOp::Div };
        (input, acc) = join(rest, op, acc, rhs)?;
    }
}

fn unary(input: &str, depth: usize) -> PResult<'_, Sub> {
    let (input, _) = ws(input)?;
    if depth >= MAX_DEPTH {
        return fail(input, too_deep());
    }
    if let Some(rest) = input.strip_prefix('-') {
        let (rest, (inner, height)) = unary(rest, depth + 1)?;
        return Ok((rest, (Expr::Neg(Box::new(inner)), height + 1)));
    }
    if let Some(rest) = input.strip_prefix('+') {
        return unary(rest, depth + 1);
    }
    atom(input, depth)
}

fn atom(input: &str, depth: usize) -> PResult<'_, Sub> {
    if let Some(rest) = input.strip_prefix('(') {
        let (rest, inner) = sum(rest, depth + 1)?;
        let (rest, _) = ws(rest)?;
        return match char::<_, Failure>(')').parse(rest) {
            Ok((rest, _)) => Ok((rest, inner)),
            Err(_) => fail(input, "unclosed '(' in expression".into()),
        };
    }
    if input.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
        return literal(input);
    }
    let (rest, name) = identifier(input)?;
    if rest.trim_start().starts_with('(') {
        return fail(
            input,
            format!("function '{name}(…)' is not supported in expressions (only + - * / and parentheses)"),
        );
    }
    Ok((rest, (Expr::Param(name.to_string()), 1)))
}

fn literal(input: &str) -> PResult<'_, Sub> {
    match number::scan_prefix(input) {
        Ok((rest, (value, _))) if value.is_finite() => Ok((rest, (Expr::Number(value), 1))),
        Ok(_) => fail(input, "number out of range (overflows f64)".into()),
        Err(_) => fail(input, "malformed number in expression".into()),
    }
}

fn identifier(input: &str) -> PResult<'_, &str> {
    let (rest, _) = (
        satisfy(|c: char| c.is_ascii_alphabetic() || c == '_'),
        many0_count(satisfy(|c: char| c.is_ascii_alphanumeric() || c == '_')),
    )
        .parse(input)?;
    Ok((rest, number::consumed(input, rest)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str) -> Box<Expr> {
        Box::new(Expr::Param(name.into()))
    }
    fn n(v: f64) -> Box<Expr> {
        Box::new(Expr::Number(v))
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(
            parse("a + b*2"),
            Ok(Expr::Binary(
                BinOp::Add,
                p("a"),
                Box::new(Expr::Binary(BinOp::Mul, p("b"), n(2.0)))
            ))
        );
        assert_eq!(
            parse("a-b-c"),
            Ok(Expr::Binary(
                BinOp::Sub,
                Box::new(Expr::Binary(BinOp::Sub, p("a"), p("b"))),
                p("c")
            ))
        );
        assert_eq!(
            parse("(a+b)/2k"),
            Ok(Expr::Binary(
                BinOp::Div,
                Box::new(Expr::Binary(BinOp::Add, p("a"), p("b"))),
                n(2e3)
            ))
        );
    }

    #[test]
    fn unary_minus_and_suffixes() {
        assert_eq!(parse("-x"), Ok(Expr::Neg(p("x"))));
        assert_eq!(parse("-1meg"), Ok(Expr::Neg(n(1e6))));
        assert_eq!(parse("+x"), Ok(Expr::Param("x".into())));
        assert_eq!(
            parse("2*-a"),
            Ok(Expr::Binary(
                BinOp::Mul,
                n(2.0),
                Box::new(Expr::Neg(p("a")))
            ))
        );
    }

    #[test]
    fn errors_have_offsets() {
        let e = parse("a + ").unwrap_err();
        assert_eq!(e.offset, 4);
        let e = parse("(a+b").unwrap_err();
        assert_eq!(
            (e.offset, e.message.as_str()),
            (0, "unclosed '(' in expression")
        );
        let e = parse("a+b)").unwrap_err();
        assert_eq!(e.offset, 3);
        let e = parse("sqrt(2)").unwrap_err();
        assert!(e.message.contains("function 'sqrt"), "{}", e.message);
        let e = parse("a ^ 2").unwrap_err();
        assert_eq!(e.offset, 2);
        assert!(e.message.contains("'^'"));
        let e = parse("a**2").unwrap_err();
        assert!(e.message.contains("'**'"));
        assert_eq!(parse("  ").unwrap_err().message, "empty expression");
        assert!(parse("1e999").unwrap_err().message.contains("out of range"));
    }

    #[test]
    fn depth_is_bounded() {
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        let e = parse(&deep).unwrap_err();
        assert!(e.message.contains("nested too deeply"), "{}", e.message);
        let minus = format!("{}1", "-".repeat(100_000));
        assert!(parse(&minus)
            .unwrap_err()
            .message
            .contains("nested too deeply"));
        let ok = format!("{}1{}", "(".repeat(200), ")".repeat(200));
        assert_eq!(parse(&ok), Ok(Expr::Number(1.0)));
        let chain = vec!["a"; 100_000].join("+");
        assert!(parse(&chain)
            .unwrap_err()
            .message
            .contains("nested too deeply"));
        let fine = vec!["a"; 200].join("*");
        assert!(parse(&fine).is_ok());
    }
}
