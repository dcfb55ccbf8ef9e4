//! Expression text → [`Expr`]: the inside of `{…}`/`'…'` values, and behavioural-source
//! expressions (`B1 a 0 V=…`, `E1 a 0 VALUE=…`).
//!
//! Precedence, loosest first, as ngspice 39's B-source grammar (`inpptree-parser.y`) has it;
//! every binary operator is left-associative, the ternary right-associative:
//! ```text
//! expr    := or ('?' expr ':' expr)?
//! or      := and (('||' | '|') and)*
//! and     := eq (('&&' | '&') eq)*
//! eq      := rel (('==' | '!=' | '<>' | '~=') rel)*
//! rel     := sum (('<' | '<=' | '>' | '>=') sum)*
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '!' | '~' | '+') unary | power
//! power   := atom (('^' | '**') (unary | atom))*      -- `-2^2` is −4, `2^3^2` is 64
//! atom    := number | name | name '(' args ')' | 'v(' node [',' node] ')' | 'i(' name ')'
//!          | '(' expr ')'
//! ```
//! The PSpice/LTspice spellings `&`, `|` and `~` are `&&`, `||` and `!`: ngspice rewrites every
//! `&` to `&&`, `|` to `||` and `~` to `!` in the deck's text in its PSpice and LTspice
//! compatibility modes (`ngbehavior=ps`, `lt`, `ltps`, `psa`, `lta`, `ltpsa`:
//! `pspice_compat` in `inpcom.c`) and refuses them as syntax errors otherwise; hemospice reads
//! them so always (so `~=` is `!=`, as the rewrite makes it).
//!
//! After `^`, a prefix operator takes the rest of the power chain (`2^-3^2` is 2^(−(3^2))), as
//! yacc's precedence gives. ngspice's `.param` evaluator (numparam) differs in one place: its
//! equality and relational operators share one level, so `0 == 1 < 2` is (0 == 1) < 2 = 1
//! there but 0 == (1 < 2) = 0 in a B source; [`Grammar::Param`] parses that way.
//!
//! Numbers take SPICE suffixes (`2k`, `1meg`) and are never negative (a leading `-` is
//! [`UnaryOp::Neg`]); a unary `+` and parentheses leave no node. In the behavioural grammar
//! a number is rounded to 11 significant digits, as ngspice's preprocessing of B-source lines
//! rounds it (golden/NGSPICE-FACTS.md §10); `.param` numbers keep every digit. Function names are checked
//! against [`Func`] here, with the number of arguments, so a misspelt function is reported at
//! its name. Node and source names in `v(…)`/`i(…)` are any run of characters other than
//! blanks, commas and parentheses (`v(x1.n1)`, `i(v.x1.vs)`).
//!
//! The height of the resulting tree (long `a+b+c+…` chains build deep left-leaning trees) is
//! bounded by [`MAX_DEPTH`], and the nesting of parentheses, arguments, ternaries and prefix
//! operators by twice that (the fully parenthesised text `emit` prints for a tree of the
//! largest height nests that deep), so crafted input can exhaust neither the parser's stack
//! nor that of the recursive `Drop`/`PartialEq` of the tree.

use super::ast::{BinOp, Expr, Span, UnaryOp};
use super::number;
use crate::expr::{Func, Lookup};

/// Tallest allowed tree.
pub(crate) const MAX_DEPTH: usize = 256;

/// Deepest allowed nesting in the text.
const MAX_NESTING: usize = 2 * MAX_DEPTH;

/// An expression error: byte offset into the expression text and a message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExprError {
    pub offset: usize,
    pub message: String,
}

/// Which of ngspice's two expression grammars to follow (they differ only in the precedence
/// of `==`/`!=` against `<`/`>`; see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grammar {
    /// B sources and `VALUE=` expressions (ngspice's `inpptree` parser).
    Behavioural,
    /// `{…}` values and `.param` (ngspice's numparam).
    Param,
}

/// Parse a whole expression text. `locate` turns a byte offset of `text` into the span that
/// [`Expr::Call`], [`Expr::Voltage`] and [`Expr::Current`] record.
pub(crate) fn parse(
    text: &str,
    grammar: Grammar,
    locate: &dyn Fn(usize) -> Span,
) -> Result<Expr, ExprError> {
    let mut p = Parser {
        text,
        pos: 0,
        grammar,
        locate,
    };
    p.skip_ws();
    if p.pos >= text.len() {
        return Err(p.error_at(0, "empty expression"));
    }
    let (expr, _) = p.expr(0)?;
    p.skip_ws();
    match p.peek() {
        None => Ok(expr),
        Some(b')') => Err(p.error_here("unmatched ')' in expression")),
        Some(_) => Err(p.unexpected()),
    }
}

/// A parsed subexpression and the height of its tree.
type Sub = (Expr, usize);

type PResult = Result<Sub, ExprError>;

struct Parser<'t, 'l> {
    text: &'t str,
    pos: usize,
    grammar: Grammar,
    locate: &'l dyn Fn(usize) -> Span,
}

/// A binary operator as read, with its binding level (higher binds tighter).
fn level(grammar: Grammar, op: BinOp) -> u8 {
    match op {
        BinOp::Or => 1,
        BinOp::And => 2,
        BinOp::Eq | BinOp::Ne => 3,
        BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => match grammar {
            Grammar::Behavioural => 4,
            Grammar::Param => 3,
        },
        BinOp::Add | BinOp::Sub => 5,
        BinOp::Mul | BinOp::Div => 6,
        BinOp::Pow => 7,
    }
}

/// `x` rounded to 11 significant digits: ngspice prints every literal of a B-source
/// expression with `%18.10e` before its B-source parser reads it back
/// (`inp_modify_exp`), so `0.123456789012345` is 0.12345678901 there.
fn eleven_digits(x: f64) -> f64 {
    format!("{x:.10e}").parse().unwrap_or(x)
}

fn too_deep() -> String {
    format!("expression nested too deeply (more than {MAX_DEPTH} levels)")
}

fn nested_too_deeply() -> String {
    format!("expression nested too deeply (more than {MAX_NESTING} levels)")
}

impl Parser<'_, '_> {
    fn peek(&self) -> Option<u8> {
        self.text.as_bytes().get(self.pos).copied()
    }

    fn peek_at(&self, ahead: usize) -> Option<u8> {
        self.text.as_bytes().get(self.pos + ahead).copied()
    }

    fn skip_ws(&mut self) {
        while let Some(c) = self.rest().chars().next().filter(|c| c.is_whitespace()) {
            self.pos += c.len_utf8();
        }
    }

    fn rest(&self) -> &str {
        self.text.get(self.pos..).unwrap_or_default()
    }

    fn error_at(&self, offset: usize, message: impl Into<String>) -> ExprError {
        ExprError {
            offset,
            message: message.into(),
        }
    }

    fn error_here(&self, message: impl Into<String>) -> ExprError {
        self.error_at(self.pos, message)
    }

    /// "unexpected X" at the current position (or "ends where … was expected").
    fn unexpected(&self) -> ExprError {
        match self.rest().chars().next() {
            None => self
                .error_here("expression ends where a number, name, function or '(' was expected"),
            Some('=') => self.error_here("unexpected '=' in expression (write '==' to compare)"),
            Some(c) => self.error_here(format!(
                "unexpected '{c}' in expression (expected a number, name, function, operator \
                 or parenthesis)"
            )),
        }
    }

    /// Join two subexpressions, refusing trees taller than [`MAX_DEPTH`].
    fn join(&self, at: usize, op: BinOp, lhs: Sub, rhs: Sub) -> PResult {
        let height = 1 + lhs.1.max(rhs.1);
        if height > MAX_DEPTH {
            return Err(self.error_at(at, too_deep()));
        }
        Ok((Expr::Binary(op, Box::new(lhs.0), Box::new(rhs.0)), height))
    }

    fn expr(&mut self, depth: usize) -> PResult {
        self.skip_ws();
        if depth >= MAX_NESTING {
            return Err(self.error_here(nested_too_deeply()));
        }
        let cond = self.binary(1, depth)?;
        self.skip_ws();
        if self.peek() != Some(b'?') {
            return Ok(cond);
        }
        let question = self.pos;
        self.pos += 1;
        let then = self.expr(depth + 1)?;
        self.skip_ws();
        if self.peek() != Some(b':') {
            return Err(match self.rest().chars().next() {
                None => self.error_at(question, "'?' without ':' in expression (c ? a : b)"),
                Some(c) => {
                    self.error_here(format!("expected the ':' of '?' (c ? a : b), found '{c}'"))
                }
            });
        }
        self.pos += 1;
        let otherwise = self.expr(depth + 1)?;
        let height = 1 + cond.1.max(then.1).max(otherwise.1);
        if height > MAX_DEPTH {
            return Err(self.error_at(question, too_deep()));
        }
        Ok((
            Expr::Ternary(Box::new(cond.0), Box::new(then.0), Box::new(otherwise.0)),
            height,
        ))
    }

    /// The binary operator at the cursor (after blanks), with its length in bytes.
    fn binary_op(&mut self) -> Option<(BinOp, usize)> {
        self.skip_ws();
        let two = (self.peek()?, self.peek_at(1).unwrap_or(0));
        Some(match two {
            (b'|', b'|') => (BinOp::Or, 2),
            (b'&', b'&') => (BinOp::And, 2),
            (b'|', _) => (BinOp::Or, 1),
            (b'&', _) => (BinOp::And, 1),
            (b'=', b'=') => (BinOp::Eq, 2),
            (b'!' | b'~', b'=') | (b'<', b'>') => (BinOp::Ne, 2),
            (b'<', b'=') => (BinOp::Le, 2),
            (b'>', b'=') => (BinOp::Ge, 2),
            (b'<', _) => (BinOp::Lt, 1),
            (b'>', _) => (BinOp::Gt, 1),
            (b'+', _) => (BinOp::Add, 1),
            (b'-', _) => (BinOp::Sub, 1),
            (b'*', b'*') => (BinOp::Pow, 2),
            (b'*', _) => (BinOp::Mul, 1),
            (b'/', _) => (BinOp::Div, 1),
            (b'^', _) => (BinOp::Pow, 1),
            _ => return None,
        })
    }

    /// Operators binding at `min` or tighter, by precedence climbing (recursion bounded by
    /// the number of levels).
    fn binary(&mut self, min: u8, depth: usize) -> PResult {
        let mut lhs = self.unary(depth)?;
        loop {
            let at = self.pos;
            let Some((op, len)) = self.binary_op() else {
                return Ok(lhs);
            };
            let lvl = level(self.grammar, op);
            if lvl < min || op == BinOp::Pow {
                self.pos = at;
                return Ok(lhs);
            }
            let op_at = self.pos;
            self.pos += len;
            let rhs = self.binary(lvl + 1, depth)?;
            lhs = self.join(op_at, op, lhs, rhs)?;
        }
    }

    fn unary(&mut self, depth: usize) -> PResult {
        self.skip_ws();
        let op = match (self.peek(), self.peek_at(1)) {
            (Some(b'-'), _) => Some(Some(UnaryOp::Neg)),
            (Some(b'!' | b'~'), next) if next != Some(b'=') => Some(Some(UnaryOp::Not)),
            (Some(b'+'), _) => Some(None),
            _ => None,
        };
        let Some(op) = op else {
            return self.power(depth);
        };
        if depth >= MAX_NESTING {
            return Err(self.error_here(nested_too_deeply()));
        }
        let at = self.pos;
        self.pos += 1;
        let (inner, height) = self.unary(depth + 1)?;
        match op {
            Some(_) if height + 1 > MAX_DEPTH => Err(self.error_at(at, too_deep())),
            Some(op) => Ok((Expr::Unary(op, Box::new(inner)), height + 1)),
            None => Ok((inner, height)),
        }
    }

    fn power(&mut self, depth: usize) -> PResult {
        let mut lhs = self.atom(depth)?;
        loop {
            let at = self.pos;
            match self.binary_op() {
                Some((BinOp::Pow, len)) => {
                    let op_at = self.pos;
                    self.pos += len;
                    self.skip_ws();
                    let prefix = matches!(self.peek(), Some(b'-' | b'+'))
                        || (matches!(self.peek(), Some(b'!' | b'~'))
                            && self.peek_at(1) != Some(b'='));
                    let rhs = if prefix {
                        self.unary(depth)?
                    } else {
                        self.atom(depth)?
                    };
                    lhs = self.join(op_at, BinOp::Pow, lhs, rhs)?;
                }
                _ => {
                    self.pos = at;
                    return Ok(lhs);
                }
            }
        }
    }

    fn atom(&mut self, depth: usize) -> PResult {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            Some(b'(') => {
                self.pos += 1;
                let inner = self.expr(depth + 1)?;
                self.skip_ws();
                if self.peek() != Some(b')') {
                    return Err(match self.peek() {
                        None => self.error_at(start, "unclosed '(' in expression"),
                        Some(_) => self.unexpected_in_parens("an operator or ')'"),
                    });
                }
                self.pos += 1;
                Ok(inner)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.literal(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => self.named(depth),
            _ => Err(self.unexpected()),
        }
    }

    /// Something other than `)` (or `,`) where a parenthesised list goes on.
    fn unexpected_in_parens(&self, expected: &str) -> ExprError {
        let found = self.rest().chars().next().unwrap_or(' ');
        self.error_here(format!("expected {expected}, found '{found}'"))
    }

    fn literal(&mut self) -> PResult {
        let rest = self.rest();
        match number::scan_prefix(rest) {
            Ok((after, (value, _))) if value.is_finite() => {
                self.pos += rest.len() - after.len();
                let value = match self.grammar {
                    Grammar::Behavioural => eleven_digits(value),
                    Grammar::Param => value,
                };
                Ok((Expr::Number(value), 1))
            }
            Ok(_) => Err(self.error_here("number out of range (overflows f64)")),
            Err(_) => Err(self.error_here("malformed number in expression")),
        }
    }

    fn identifier(&mut self) -> &str {
        let start = self.pos;
        let len = self
            .rest()
            .bytes()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == b'_')
            .count();
        self.pos += len;
        self.text.get(start..self.pos).unwrap_or_default()
    }

    /// A name, a function call, or `v(…)`/`i(…)`.
    fn named(&mut self, depth: usize) -> PResult {
        let start = self.pos;
        let name = self.identifier().to_string();
        let after_name = self.pos;
        self.skip_ws();
        if self.peek() != Some(b'(') {
            self.pos = after_name;
            return Ok((Expr::Name(name), 1));
        }
        if name.eq_ignore_ascii_case("v") || name.eq_ignore_ascii_case("i") {
            return self.probe(start, name.eq_ignore_ascii_case("v"));
        }
        // A name that is no built-in may be a `.func` of the deck: whether it is one is
        // known once the deck is read (`crate::circuit`, which refuses unknown functions).
        let func = match Func::lookup(&name) {
            Lookup::Known(f) => Some(f),
            Lookup::Unsupported(n) => {
                return Err(self.error_at(start, format!("function '{n}' is not supported")))
            }
            Lookup::Unknown => None,
        };
        let open = self.pos;
        self.pos += 1;
        let mut args = Vec::new();
        let mut height = 0;
        self.skip_ws();
        if self.peek() == Some(b')') {
            self.pos += 1;
        } else {
            loop {
                let (arg, h) = self.expr(depth + 1)?;
                args.push(arg);
                height = height.max(h);
                self.skip_ws();
                match self.peek() {
                    Some(b',') => self.pos += 1,
                    Some(b')') => {
                        self.pos += 1;
                        break;
                    }
                    None => return Err(self.error_at(open, "unclosed '(' in expression")),
                    Some(_) => {
                        return Err(self.unexpected_in_parens("',' or ')' after an argument"))
                    }
                }
            }
        }
        if let Some(func) = func.filter(|f| !f.accepts(args.len())) {
            if args.len() == 1 && matches!(func, Func::Min | Func::Max) {
                // Measured: ngspice's `.param` evaluator reads `max(0.5)` as 1, `min(7)` as 1.
                return Err(self.error_at(
                    start,
                    format!(
                        "function '{}' with one argument is not supported (ngspice's .param \
                         evaluator reads the missing one as 1; write both)",
                        func.name()
                    ),
                ));
            }
            return Err(self.error_at(
                start,
                format!(
                    "function '{}' {}, found {} argument{}",
                    func.name(),
                    func.arity_text(),
                    args.len(),
                    if args.len() == 1 { "" } else { "s" }
                ),
            ));
        }
        if height + 1 > MAX_DEPTH {
            return Err(self.error_at(start, too_deep()));
        }
        Ok((
            Expr::Call {
                name,
                args,
                span: (self.locate)(start),
            },
            height + 1,
        ))
    }

    /// A name inside `v(…)`/`i(…)`: characters other than blanks, commas and parentheses.
    fn probe_name(&mut self, what: &str) -> Result<String, ExprError> {
        self.skip_ws();
        let start = self.pos;
        let len: usize = self
            .rest()
            .chars()
            .take_while(|c| !c.is_whitespace() && !matches!(c, ',' | '(' | ')'))
            .map(char::len_utf8)
            .sum();
        if len == 0 {
            return Err(self.error_here(format!("expected {what}")));
        }
        self.pos += len;
        Ok(self
            .text
            .get(start..self.pos)
            .unwrap_or_default()
            .to_string())
    }

    /// `v(a)`, `v(a, b)` or `i(name)`, the cursor on the `(`.
    fn probe(&mut self, start: usize, voltage: bool) -> PResult {
        let open = self.pos;
        self.pos += 1;
        let span = (self.locate)(start);
        if voltage {
            let pos = self.probe_name("a node name in v(…)")?;
            self.skip_ws();
            let neg = if self.peek() == Some(b',') {
                self.pos += 1;
                Some(self.probe_name("a second node name in v(n1, n2)")?)
            } else {
                None
            };
            self.close_probe(open, "v(node) or v(node1, node2)")?;
            Ok((Expr::Voltage { pos, neg, span }, 1))
        } else {
            let source = self.probe_name("an element name in i(…)")?;
            self.close_probe(open, "i(element), one name")?;
            Ok((Expr::Current { source, span }, 1))
        }
    }

    fn close_probe(&mut self, open: usize, form: &str) -> Result<(), ExprError> {
        self.skip_ws();
        match self.peek() {
            Some(b')') => {
                self.pos += 1;
                Ok(())
            }
            None => Err(self.error_at(open, "unclosed '(' in expression")),
            Some(_) => Err(self.error_here(format!(
                "expected ')' after the name: {form}, found '{}'",
                self.rest().chars().next().unwrap_or(' ')
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(text: &str) -> Result<Expr, ExprError> {
        parse(text, Grammar::Behavioural, &|_| Span::default())
    }
    fn pp(text: &str) -> Result<Expr, ExprError> {
        parse(text, Grammar::Param, &|_| Span::default())
    }
    fn name(n: &str) -> Box<Expr> {
        Box::new(Expr::Name(n.into()))
    }
    fn n(v: f64) -> Box<Expr> {
        Box::new(Expr::Number(v))
    }
    fn bin(op: BinOp, a: Box<Expr>, c: Box<Expr>) -> Box<Expr> {
        Box::new(Expr::Binary(op, a, c))
    }
    fn neg(a: Box<Expr>) -> Box<Expr> {
        Box::new(Expr::Unary(UnaryOp::Neg, a))
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(
            b("a + b*2"),
            Ok(*bin(
                BinOp::Add,
                name("a"),
                bin(BinOp::Mul, name("b"), n(2.0))
            ))
        );
        assert_eq!(
            b("a-b-c"),
            Ok(*bin(
                BinOp::Sub,
                bin(BinOp::Sub, name("a"), name("b")),
                name("c")
            ))
        );
        assert_eq!(
            b("(a+b)/2k"),
            Ok(*bin(
                BinOp::Div,
                bin(BinOp::Add, name("a"), name("b")),
                n(2e3)
            ))
        );
        // ngspice: -2^2 = -4, 2^3^2 = 64, 2**3 is 2^3.
        assert_eq!(b("-2^2"), Ok(*neg(bin(BinOp::Pow, n(2.0), n(2.0)))));
        assert_eq!(
            b("2^3^2"),
            Ok(*bin(BinOp::Pow, bin(BinOp::Pow, n(2.0), n(3.0)), n(2.0)))
        );
        assert_eq!(b("2**3"), b("2^3"));
        assert_eq!(
            b("2^-3^2"),
            Ok(*bin(
                BinOp::Pow,
                n(2.0),
                neg(bin(BinOp::Pow, n(3.0), n(2.0)))
            ))
        );
        assert_eq!(b("-a*b"), Ok(*bin(BinOp::Mul, neg(name("a")), name("b"))));
        assert_eq!(
            b("a || b && c"),
            Ok(*bin(
                BinOp::Or,
                name("a"),
                bin(BinOp::And, name("b"), name("c"))
            ))
        );
        assert_eq!(
            b("a + 1 > b * 2"),
            Ok(*bin(
                BinOp::Gt,
                bin(BinOp::Add, name("a"), n(1.0)),
                bin(BinOp::Mul, name("b"), n(2.0))
            ))
        );
        assert_eq!(
            b("!a == b"),
            Ok(*bin(
                BinOp::Eq,
                Box::new(Expr::Unary(UnaryOp::Not, name("a"))),
                name("b")
            ))
        );
        assert_eq!(b("a <> b"), b("a != b"));
    }

    #[test]
    fn comparisons_share_a_level_in_param_grammar() {
        // B source: 0 == (1 < 2); numparam: (0 == 1) < 2.
        assert_eq!(
            b("0 == 1 < 2"),
            Ok(*bin(BinOp::Eq, n(0.0), bin(BinOp::Lt, n(1.0), n(2.0))))
        );
        assert_eq!(
            pp("0 == 1 < 2"),
            Ok(*bin(BinOp::Lt, bin(BinOp::Eq, n(0.0), n(1.0)), n(2.0)))
        );
    }

    #[test]
    fn ternary_is_right_associative() {
        let t = |c, a, o| Box::new(Expr::Ternary(c, a, o));
        assert_eq!(
            b("a ? b : c ? d : e"),
            Ok(*t(name("a"), name("b"), t(name("c"), name("d"), name("e"))))
        );
        assert_eq!(
            b("a ? b ? 1 : 2 : 3"),
            Ok(*t(name("a"), t(name("b"), n(1.0), n(2.0)), n(3.0)))
        );
        assert_eq!(
            b("x > 1 ? 5 : 6 + 1"),
            Ok(*t(
                bin(BinOp::Gt, name("x"), n(1.0)),
                n(5.0),
                bin(BinOp::Add, n(6.0), n(1.0))
            ))
        );
    }

    #[test]
    fn calls_and_probes() {
        assert_eq!(
            b("max(1, sqrt(4))"),
            Ok(Expr::Call {
                name: "max".into(),
                args: vec![
                    Expr::Number(1.0),
                    Expr::Call {
                        name: "sqrt".into(),
                        args: vec![Expr::Number(4.0)],
                        span: Span::default()
                    }
                ],
                span: Span::default()
            })
        );
        assert_eq!(
            b("V(a, b)*I(Vs)"),
            Ok(*bin(
                BinOp::Mul,
                Box::new(Expr::Voltage {
                    pos: "a".into(),
                    neg: Some("b".into()),
                    span: Span::default()
                }),
                Box::new(Expr::Current {
                    source: "Vs".into(),
                    span: Span::default()
                })
            ))
        );
        assert_eq!(
            b("v(x1.n1)"),
            Ok(Expr::Voltage {
                pos: "x1.n1".into(),
                neg: None,
                span: Span::default()
            })
        );
        assert_eq!(b("time"), Ok(Expr::Name("time".into())));
        assert!(b("pwl(time, 0, 0, 1, 1)").is_ok());
    }

    #[test]
    fn spans_come_from_the_locator() {
        let at = |offset: usize| Span {
            file: 0,
            line: 1,
            col: offset as u32 + 1,
        };
        let e = parse("1 + abs(v(a))", Grammar::Behavioural, &at).unwrap();
        let Expr::Binary(_, _, call) = e else {
            panic!("{e:?}")
        };
        let Expr::Call { span, args, .. } = *call else {
            panic!()
        };
        assert_eq!(span.col, 5);
        let Expr::Voltage { span, .. } = &args[0] else {
            panic!()
        };
        assert_eq!(span.col, 9);
    }

    #[test]
    fn unary_minus_and_suffixes() {
        assert_eq!(b("-x"), Ok(*neg(name("x"))));
        assert_eq!(b("-1meg"), Ok(*neg(n(1e6))));
        assert_eq!(b("+x"), Ok(Expr::Name("x".into())));
        assert_eq!(b("2*-a"), Ok(*bin(BinOp::Mul, n(2.0), neg(name("a")))));
        assert_eq!(b("3 - -2"), Ok(*bin(BinOp::Sub, n(3.0), neg(n(2.0)))));
        assert_eq!(b("1.5e-3mV"), Ok(Expr::Number(1.5e-6)));
        assert_eq!(b("0.123456789012345"), Ok(Expr::Number(0.12345678901)));
        assert_eq!(pp("0.123456789012345"), Ok(Expr::Number(0.123456789012345)));
    }

    #[test]
    fn errors_have_offsets() {
        let e = b("a + ").unwrap_err();
        assert_eq!(e.offset, 4);
        let e = b("(a+b").unwrap_err();
        assert_eq!(
            (e.offset, e.message.as_str()),
            (0, "unclosed '(' in expression")
        );
        let e = b("a+b)").unwrap_err();
        assert_eq!(
            (e.offset, e.message.as_str()),
            (3, "unmatched ')' in expression")
        );
        // Not a built-in: perhaps a `.func` of the deck, which elaboration knows.
        assert!(matches!(
            b("1 + foo(2)"),
            Ok(Expr::Binary(BinOp::Add, _, call))
                if matches!(&*call, Expr::Call { name, .. } if name == "foo")
        ));
        let e = b("idt(v(a))").unwrap_err();
        assert_eq!(e.message, "function 'idt' is not supported");
        let e = b("min(1, 2, 3)").unwrap_err();
        assert!(
            e.message.contains("'min' takes 2 arguments, found 3"),
            "{}",
            e.message
        );
        let e = b("pwl(time, 0, 0)").unwrap_err();
        assert!(
            e.message.contains("'pwl' takes x and two or more"),
            "{}",
            e.message
        );
        let e = b("c ? 1").unwrap_err();
        assert_eq!(e.offset, 2);
        assert!(e.message.contains("'?' without ':'"), "{}", e.message);
        let e = b("c ? 1 ) 2").unwrap_err();
        assert!(
            e.message.contains("expected the ':' of '?'"),
            "{}",
            e.message
        );
        let e = b("a = b").unwrap_err();
        assert!(e.message.contains("'=='"), "{}", e.message);
        let e = b("v(a b)").unwrap_err();
        assert!(e.message.contains("expected ')'"), "{}", e.message);
        assert!(b("v()").unwrap_err().message.contains("node name"));
        assert!(b("i(a, b)").is_err());
        assert_eq!(b("  ").unwrap_err().message, "empty expression");
        assert!(b("1e999").unwrap_err().message.contains("out of range"));
        assert!(b("a # b").is_err());
        assert!(b("sqrt(4").unwrap_err().message.contains("unclosed"));
    }

    #[test]
    fn pspice_operators_read_as_ngspice_rewrites_them() {
        // ngspice's pspice_compat: & → &&, | → ||, ~ → ! (so ~= → !=).
        assert_eq!(b("~(~a & b) | c"), b("!(!a && b) || c"));
        assert_eq!(b("a ~= b"), b("a != b"));
        assert_eq!(b("2^~a"), b("2^!a"));
        assert_eq!(b("a & b == c"), b("a && (b == c)"));
    }

    #[test]
    fn depth_is_bounded() {
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        let e = b(&deep).unwrap_err();
        assert!(e.message.contains("nested too deeply"), "{}", e.message);
        for prefix in ["-", "!", "+"] {
            let chain = format!("{}1", prefix.repeat(100_000));
            assert!(b(&chain).unwrap_err().message.contains("nested too deeply"));
        }
        let ok = format!("{}1{}", "(".repeat(200), ")".repeat(200));
        assert_eq!(b(&ok), Ok(Expr::Number(1.0)));
        for op in ["+", "^", "**", "&&", "<"] {
            let chain = vec!["a"; 100_000].join(op);
            assert!(
                b(&chain).unwrap_err().message.contains("nested too deeply"),
                "{op}"
            );
        }
        let ternaries = "a ? 1 : ".repeat(100_000) + "2";
        assert!(b(&ternaries)
            .unwrap_err()
            .message
            .contains("nested too deeply"));
        let calls = format!("{}1{}", "abs(".repeat(100_000), ")".repeat(100_000));
        assert!(b(&calls).unwrap_err().message.contains("nested too deeply"));
        let fine = vec!["a"; 200].join("*");
        assert!(b(&fine).is_ok());
    }
}
