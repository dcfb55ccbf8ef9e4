//! Netlist text → [`ast::Deck`]. SKELETON: the parser helper replaces the body of this module.

pub mod ast;
pub mod emit;

use crate::error::{ParseError, Warning};
use std::path::Path;

/// A parsed deck and the warnings found on the way (suffix traps, skipped `.control`, …).
#[derive(Debug, Clone)]
pub struct Parsed {
    pub deck: ast::Deck,
    pub warnings: Vec<Warning>,
}

/// Parse a deck file; `.include` paths are resolved relative to the including file.
pub fn parse_file(path: &Path) -> Result<Parsed, ParseError> {
    let text = std::fs::read_to_string(path).map_err(|e| ParseError {
        file: path.display().to_string(),
        line: 1,
        col: 1,
        message: format!("cannot read file: {e}"),
        source_line: String::new(),
    })?;
    parse_str(&text, &path.display().to_string())
}

/// Parse deck text; `file_name` is used in diagnostics and as the base for `.include`.
pub fn parse_str(text: &str, file_name: &str) -> Result<Parsed, ParseError> {
    let _ = text;
    Err(ParseError {
        file: file_name.into(),
        line: 1,
        col: 1,
        message: "parser not implemented yet".into(),
        source_line: String::new(),
    })
}
