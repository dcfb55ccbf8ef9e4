//! A cursor over the fields of one card, shared by the element, source and directive
//! grammars: reads words, values (numbers with suffixes, `{…}`/`'…'` expressions) and
//! `name=value` pairs, collects suffix-trap warnings, and builds errors that point at the
//! offending field (or just past the card's last field when one is missing).

use super::ast::{ParamAssign, Span, Value};
use super::cards::{Card, Kind, Token};
use super::diag::{to_u32, Diag};
use super::expr::{self, Grammar};
use super::number::{self, NumberError, Trap};

/// Warnings as collected during parsing: where, and what.
pub(crate) type Warnings = Vec<(Span, String)>;

/// Which suffix traps a value field warns about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Unit {
    /// A capacitance: a lone `F` suffix (femto) is suspicious.
    Farad,
    /// Anything else (`MOhm` is still suspicious).
    Other,
}

pub(crate) struct Fields<'c, 'a> {
    card: &'c Card<'a>,
    pos: usize,
    warnings: &'c mut Warnings,
}

impl<'c, 'a> Fields<'c, 'a> {
    pub fn new(card: &'c Card<'a>, warnings: &'c mut Warnings) -> Self {
        Fields {
            card,
            pos: 0,
            warnings,
        }
    }

    pub fn span(&self) -> Span {
        self.card.span()
    }

    pub fn peek(&self) -> Option<Token<'a>> {
        self.card.tokens.get(self.pos).copied()
    }

    pub fn peek_at(&self, ahead: usize) -> Option<Token<'a>> {
        self.card.tokens.get(self.pos + ahead).copied()
    }

    pub fn next(&mut self) -> Option<Token<'a>> {
        let token = self.peek();
        if token.is_some() {
            self.pos += 1;
        }
        token
    }

    pub fn at_end(&self) -> bool {
        self.pos >= self.card.tokens.len()
    }

    /// Step over `,` separators.
    pub fn skip_commas(&mut self) {
        while self.peek().is_some_and(|t| t.is_punct(',')) {
            self.pos += 1;
        }
    }

    /// Whether the next token is `c`; consumes it if so.
    pub fn eat_punct(&mut self, c: char) -> bool {
        let found = self.peek().is_some_and(|t| t.is_punct(c));
        if found {
            self.pos += 1;
        }
        found
    }

    pub fn error_at(&self, token: &Token<'_>, message: impl Into<String>) -> Diag {
        Diag::new(self.card.file, token.line, token.col, message)
    }

    /// An error at the next field, or just past the last one when the card has ended.
    pub fn error_here(&self, message: impl Into<String>) -> Diag {
        match self.peek() {
            Some(t) => self.error_at(&t, message),
            None => {
                let (line, col) = self
                    .card
                    .tokens
                    .last()
                    .map_or((1, 1), |t| (t.line, t.end_col().saturating_add(1)));
                Diag::new(self.card.file, line, col, message)
            }
        }
    }

    /// "expected …": at the next field (saying what was found there) or past the card's end.
    /// `what` is formatted only here, on the error path: the callers pass descriptions
    /// built lazily, which a large deck would otherwise format once per field.
    pub fn expected(&self, what: impl std::fmt::Display) -> Diag {
        match self.peek() {
            Some(t) => self.error_here(format!("{what}, found '{}'", t.display())),
            None => self.error_here(what.to_string()),
        }
    }

    /// The next field as a word (name, node, keyword).
    pub fn word(&mut self, what: impl std::fmt::Display) -> Result<Token<'a>, Diag> {
        match self.peek() {
            Some(t) if t.is_word() => {
                self.pos += 1;
                Ok(t)
            }
            _ => Err(self.expected(what)),
        }
    }

    /// If the next fields are `name =`, the name token (nothing consumed).
    pub fn assign_ahead(&self) -> Option<Token<'a>> {
        let name = self.peek()?;
        let eq = self.peek_at(1)?;
        (name.is_word() && eq.is_punct('=')).then_some(name)
    }

    /// If the next fields are `keyword =` (any case), consume them.
    pub fn eat_assign_of(&mut self, keyword: &str) -> Option<Token<'a>> {
        let name = self.assign_ahead().filter(|t| t.is_keyword(keyword))?;
        self.pos += 2;
        Some(name)
    }

    /// Whether the next field reads as a value (a number or an expression).
    pub fn value_ahead(&self) -> bool {
        self.peek().is_some_and(|t| match t.kind {
            Kind::Expr => true,
            Kind::Word => number::looks_numeric(t.text),
            Kind::Punct | Kind::Quoted => false,
        })
    }

    /// The next field as a value; `what` says what was expected if it is not one.
    pub fn value(&mut self, what: impl std::fmt::Display, unit: Unit) -> Result<Value, Diag> {
        let Some(token) = self.peek() else {
            return Err(self.expected(what));
        };
        match self.value_of(&token, unit)? {
            Some(value) => {
                self.pos += 1;
                Ok(value)
            }
            None => Err(self.expected(what)),
        }
    }

    /// A token's value, `None` when it is not written as a value at all.
    pub fn value_of(&mut self, token: &Token<'_>, unit: Unit) -> Result<Option<Value>, Diag> {
        match token.kind {
            Kind::Expr => self.expression(token).map(Some),
            Kind::Punct | Kind::Quoted => Ok(None),
            Kind::Word if number::looks_numeric(token.text) => {
                self.number(token, unit).map(|v| Some(Value::Number(v)))
            }
            Kind::Word => {
                let lower = token.text.to_ascii_lowercase();
                let bare = lower.trim_start_matches(['+', '-']);
                if matches!(bare, "inf" | "infinity" | "nan") {
                    return Err(
                        self.error_at(token, format!("'{}' is not a finite number", token.text))
                    );
                }
                Ok(None)
            }
        }
    }

    /// Parse the inside of a `{…}`/`'…'` token (or a bare word used as an expression), in
    /// ngspice's `.param` grammar.
    pub fn expression(&self, token: &Token<'_>) -> Result<Value, Diag> {
        let inner_col = match token.kind {
            Kind::Expr | Kind::Quoted => token.col.saturating_add(1),
            Kind::Word | Kind::Punct => token.col,
        };
        let col_of = |offset: usize| {
            let before = token.text.get(..offset).unwrap_or(token.text);
            inner_col.saturating_add(to_u32(before.chars().count()))
        };
        let file = self.card.file;
        let locate = |offset: usize| Span {
            file,
            line: token.line,
            col: col_of(offset),
        };
        expr::parse(token.text, Grammar::Param, &locate)
            .map(Value::expr)
            .map_err(|e| Diag::new(file, token.line, col_of(e.offset), e.message))
    }

    fn number(&mut self, token: &Token<'_>, unit: Unit) -> Result<f64, Diag> {
        let scanned = number::parse_word(token.text).map_err(|e| {
            let message = match e {
                NumberError::Malformed => format!("malformed number '{}'", token.text),
                NumberError::NotFinite => {
                    format!("number '{}' is out of range (overflows f64)", token.text)
                }
            };
            self.error_at(token, message)
        })?;
        let span = Span {
            file: self.card.file,
            line: token.line,
            col: token.col,
        };
        let v = scanned.value;
        if let Some(ignored) = scanned.ignored {
            let hint = if ignored.contains('µ') {
                " (write 'u' for micro, not 'µ')"
            } else {
                ""
            };
            self.warnings.push((
                span,
                format!(
                    "'{}' is read as {v:e}: '{ignored}' after the number is ignored{hint}",
                    token.text
                ),
            ));
        }
        match scanned.trap {
            Some(Trap::Femto) if unit == Unit::Farad => self.warnings.push((
                span,
                format!(
                    "'{}' is {v:e} (F = femto), not farads; write the number alone for farads, \
                     or 'fF' to keep femtofarads",
                    token.text
                ),
            )),
            Some(Trap::MilliOhm) => self.warnings.push((
                span,
                format!(
                    "'{}' is {v:e} (M = milli), not mega; write 'Meg' for megaohms",
                    token.text
                ),
            )),
            _ => {}
        }
        Ok(v)
    }

    /// `name = value`, where `owner` names the card for messages (".param", "model D1").
    pub fn assignment(&mut self, owner: &str, unit: Unit) -> Result<ParamAssign, Diag> {
        let name = self.word(format_args!("expected name=value in {owner}"))?;
        if !self.eat_punct('=') {
            return Err(self.expected(format!("expected '=' after '{}' in {owner}", name.text)));
        }
        let value = self.value(
            format_args!("expected a value for '{}' in {owner}", name.text),
            unit,
        )?;
        Ok(ParamAssign {
            name: name.text.to_string(),
            value,
        })
    }

    /// No fields may follow; `after` says what came last, for the message.
    pub fn expect_end(&self, after: &str) -> Result<(), Diag> {
        match self.peek() {
            None => Ok(()),
            Some(t) => {
                Err(self.error_at(&t, format!("extra field '{}' after {after}", t.display())))
            }
        }
    }

    /// A warning at a token.
    pub fn warn(&mut self, token: &Token<'_>, message: String) {
        let span = Span {
            file: self.card.file,
            line: token.line,
            col: token.col,
        };
        self.warnings.push((span, message));
    }
}
