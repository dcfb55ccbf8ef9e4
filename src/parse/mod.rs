//! Netlist text → [`ast::Deck`], with positions for every diagnostic.
//!
//! ```text
//! bytes ─decode─▶ text ─cards─▶ tokens per logical card ─element/source/directive─▶ items
//!                    (title, comments, '+', .include, .control, .end)     (deck: .subckt stack)
//! ```
//! Language: ngspice 39.3 as far as this project needs it (see the submodules). Names and
//! nodes keep their case; values stay unevaluated ([`ast::Value`]). Errors are
//! [`ParseError`]s pointing at file:line:col of the offending field; non-fatal findings
//! (suffix traps, skipped cards) are [`Warning`]s. The whole parse is a single linear pass;
//! no recursion depth depends on the input except expression nesting, which is bounded.
//!
//! The leaves (numbers, expressions) are nom parsers; the card level is a small cursor over
//! tokens ([`fields`]), since SPICE cards are flat sequences of fields with a few keywords.

mod analysis;
pub mod ast;
mod cards;
mod conditional;
mod controlled;
mod deck;
mod diag;
mod directive;
mod element;
pub mod emit;
mod expr;
mod fields;
mod func;
mod gate;
mod instance;
pub(crate) use instance::NOMINAL_CELSIUS;
mod library;
pub mod measure;
mod number;
mod source;

pub use expr::Grammar;

use crate::error::{ParseError, Warning};
use cards::Reader;
use deck::DeckBuilder;
use diag::Diag;
use std::path::Path;

/// A parsed deck and the warnings found on the way (suffix traps, skipped `.control`, …).
#[derive(Debug, Clone)]
pub struct Parsed {
    pub deck: ast::Deck,
    pub warnings: Vec<Warning>,
}

/// Parse a deck file; `.include` paths are resolved relative to the including file.
pub fn parse_file(path: &Path) -> Result<Parsed, ParseError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ParseError {
        file: name.clone(),
        line: 1,
        col: 1,
        message: format!("cannot read file: {e}"),
        source_line: String::new(),
    })?;
    parse_bytes(&bytes, &name)
}

/// Parse deck bytes: UTF-8 text (or Latin-1, when the bytes are not UTF-8) without stray
/// control characters; the first offending character is reported by position.
pub fn parse_bytes(bytes: &[u8], file_name: &str) -> Result<Parsed, ParseError> {
    match cards::decode(bytes) {
        Ok(text) => parse_str(&text, file_name),
        Err(not_text) => {
            let lossy = String::from_utf8_lossy(bytes);
            Err(Diag::new(0, not_text.line, not_text.col, not_text.message)
                .into_parse_error(file_name, Some(&lossy)))
        }
    }
}

/// Parse deck text; `file_name` is used in diagnostics and as the base for `.include`.
pub fn parse_str(text: &str, file_name: &str) -> Result<Parsed, ParseError> {
    let mut reader = Reader::new(file_name);
    let mut builder = DeckBuilder::for_text(text);
    let result = reader
        .read_deck(text, &mut builder)
        .and_then(|title| builder.finish().map(|done| (title, done)));
    let located = |d: Diag| {
        let index = d.file as usize;
        let name = reader.files.get(index).map_or(file_name, String::as_str);
        let source = match reader.texts.get(index) {
            Some(Some(included)) => Some(included.as_ref()),
            _ if index == 0 => Some(text),
            _ => None,
        };
        d.into_parse_error(name, source)
    };
    let (title, (items, warnings)) = result.map_err(located)?;
    let warnings = warnings
        .into_iter()
        .map(|(span, message)| Warning {
            message,
            location: Some(format!(
                "{}:{}:{}",
                reader
                    .files
                    .get(span.file as usize)
                    .map_or(file_name, String::as_str),
                span.line,
                span.col
            )),
        })
        .collect();
    Ok(Parsed {
        deck: ast::Deck {
            title,
            items,
            files: reader.files,
        },
        warnings,
    })
}

/// Parse one expression on its own: `text` as written inside `{…}` ([`Grammar::Param`]) or
/// after a B source's `V=` ([`Grammar::Behavioural`]). Positions (errors, the spans of calls
/// and probes) are line 1 of `<expression>`, columns from 1.
pub fn parse_expression(text: &str, grammar: Grammar) -> Result<ast::Expr, ParseError> {
    let col = |offset: usize| {
        let before = text.get(..offset).unwrap_or(text);
        diag::to_u32(before.chars().count() + 1)
    };
    let locate = |offset: usize| ast::Span {
        file: 0,
        line: 1,
        col: col(offset),
    };
    expr::parse(text, grammar, &locate).map_err(|e| {
        Diag::new(0, 1, col(e.offset), e.message).into_parse_error("<expression>", Some(text))
    })
}
