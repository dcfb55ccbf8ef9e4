//! Error and warning types shared by every stage, and the exit code each maps to
//! (0 ok, 1 simulation failure, 2 usage/parse/elaboration error).

use std::fmt;

/// A syntax error at a place in a file. Displays as
/// `file:line:col: error: message`, then the source line and a caret under the column.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    pub file: String,
    /// 1-based line and column.
    pub line: usize,
    pub col: usize,
    pub message: String,
    /// The offending source line, without its newline ("" when unknown).
    pub source_line: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: error: {}",
            self.file, self.line, self.col, self.message
        )?;
        if !self.source_line.is_empty() {
            let gutter = self.line.to_string();
            let pad = " ".repeat(gutter.len());
            // Keep tabs so the caret lines up under tab-indented text; a column past the end
            // of the line (a missing field) puts the caret after it.
            let lead: String = self
                .source_line
                .chars()
                .map(|c| if c == '\t' { '\t' } else { ' ' })
                .chain(std::iter::repeat(' '))
                .take(self.col.saturating_sub(1))
                .collect();
            // Control characters (a binary file) would garble the terminal: shown as U+FFFD.
            let shown: String = self
                .source_line
                .chars()
                .map(|c| {
                    if c.is_control() && c != '\t' {
                        '\u{fffd}'
                    } else {
                        c
                    }
                })
                .collect();
            write!(f, "\n{pad} |\n{gutter} | {shown}\n{pad} | {lead}^")?;
        }
        Ok(())
    }
}

/// A deck that parses but does not make a circuit: the message names the element, node or model
/// (and `location`, when known, says `file:line:col` of the card).
#[derive(Debug, Clone, PartialEq)]
pub struct ElabError {
    pub message: String,
    pub location: Option<String>,
}

impl fmt::Display for ElabError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{loc}: error: {}", self.message),
            None => write!(f, "error: {}", self.message),
        }
    }
}

/// A simulation that could not finish: when and where it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct SimError {
    pub message: String,
    /// Simulated time of the failure, seconds.
    pub time: Option<f64>,
    /// Last step size tried, seconds.
    pub step: Option<f64>,
    /// What failed to converge: an element name (`d1`) or `node <name>`.
    pub element: Option<String>,
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error: {}", self.message)?;
        if let Some(t) = self.time {
            write!(f, " at time {t:e} s")?;
        }
        if let Some(h) = self.step {
            write!(f, ", step {h:e} s")?;
        }
        if let Some(e) = &self.element {
            write!(f, ", trouble with {e}")?;
        }
        Ok(())
    }
}

/// A non-fatal diagnostic (`file:line:col: warning: …`).
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub message: String,
    pub location: Option<String>,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{loc}: warning: {}", self.message),
            None => write!(f, "warning: {}", self.message),
        }
    }
}

/// Any failure of a command, with the exit code it maps to.
#[derive(Debug)]
pub enum Error {
    Parse(ParseError),
    Elab(ElabError),
    Sim(SimError),
    /// Bad command-line use or unreadable input (exit 2).
    Usage(String),
    /// A file could not be read or written (exit 2).
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl Error {
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Sim(_) => 1,
            _ => 2,
        }
    }

    pub fn io(path: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parse(e) => e.fmt(f),
            Error::Elab(e) => e.fmt(f),
            Error::Sim(e) => e.fmt(f),
            Error::Usage(m) => write!(f, "error: {m}"),
            Error::Io { path, source } => write!(f, "error: {path}: {source}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<ParseError> for Error {
    fn from(e: ParseError) -> Self {
        Error::Parse(e)
    }
}
impl From<ElabError> for Error {
    fn from(e: ElabError) -> Self {
        Error::Elab(e)
    }
}
impl From<SimError> for Error {
    fn from(e: SimError) -> Self {
        Error::Sim(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caret_column(col: usize, source_line: &str) -> usize {
        let e = ParseError {
            file: "f.cir".into(),
            line: 3,
            col,
            message: "m".into(),
            source_line: source_line.into(),
        };
        let text = e.to_string();
        let last = text.lines().last().unwrap_or_default();
        // "  | " is the gutter before the line's first column.
        last.find('^').map_or(0, |i| i + 1 - "  | ".len())
    }

    #[test]
    fn caret_sits_under_the_column() {
        assert_eq!(caret_column(1, "R1 a b"), 1);
        assert_eq!(caret_column(6, "R1 a b"), 6);
        // A missing field: the column is past the end of the line.
        assert_eq!(caret_column(8, "R1 a b"), 8);
    }
}
