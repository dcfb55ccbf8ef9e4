//! Diagnostics inside the parser: a [`Diag`] is an error at file index + line/column, turned
//! into the public [`ParseError`] (file name, source line) once, at the top, where the file
//! table and texts are at hand.

use crate::error::ParseError;

/// An error at a place: `file` indexes the deck's file table; line and column are 1-based
/// (columns count characters of the original line).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Diag {
    pub file: u32,
    pub line: u32,
    pub col: u32,
    pub message: String,
}

impl Diag {
    pub fn new(file: u32, line: u32, col: u32, message: impl Into<String>) -> Self {
        Diag {
            file,
            line,
            col,
            message: message.into(),
        }
    }

    /// The public error, with `file_name` and the text of the line (looked up in `text`).
    pub fn into_parse_error(self, file_name: &str, text: Option<&str>) -> ParseError {
        let source_line = text
            .and_then(|t| t.split('\n').nth((self.line as usize).saturating_sub(1)))
            .map(|l| l.strip_suffix('\r').unwrap_or(l).to_string())
            .unwrap_or_default();
        ParseError {
            file: file_name.to_string(),
            line: self.line as usize,
            col: self.col as usize,
            message: self.message,
            source_line,
        }
    }
}

/// Saturating conversion for line/column counters.
pub(crate) fn to_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}
