//! Lines → logical cards. Line 1 of the deck is the title; `*` lines are comments (kept);
//! `;`, `//` and a `$` starting a field begin inline comments (dropped); a line whose first
//! non-blank character is `+` continues the previous card (comments and blank lines may sit in
//! between); `.control … .endc` is skipped; `.end` stops the deck; `.include` splices a file in
//! place (relative to the including file, cycles refused), `.lib FILE SECTION` one section of
//! a library file ([`super::library`]); a `.lib SECTION … .endl` block read otherwise is
//! skipped.
//!
//! Each physical line is split into [`Token`]s that keep their own line and column, so a card
//! assembled from continuation lines still points at the original text. Fields are separated by
//! blanks, and `(`, `)`, `,`, `=` are fields of their own (as in ngspice); `{…}` and `'…'` are
//! expressions and `"…"` is a quoted string, each one token that must close on its line.
//! Everything is a single pass over the text, tokens borrow from it: linear in its size.

use super::ast::Span;
use super::diag::{to_u32, Diag};
use super::library;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Deepest allowed `.include` nesting (cycles are caught separately).
const MAX_INCLUDE_DEPTH: usize = 64;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A bare field: name, node, number, keyword.
    Word,
    /// One of `(` `)` `,` `=`.
    Punct,
    /// The text inside `{…}` or `'…'`.
    Expr,
    /// The text inside `"…"`.
    Quoted,
}

/// One field of a card, borrowed from the source text; `col` is that of its first character
/// (the opening delimiter for [`Kind::Expr`] and [`Kind::Quoted`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Token<'a> {
    pub kind: Kind,
    pub text: &'a str,
    pub line: u32,
    pub col: u32,
}

impl Token<'_> {
    pub fn is_word(&self) -> bool {
        self.kind == Kind::Word
    }

    pub fn is_punct(&self, c: char) -> bool {
        self.kind == Kind::Punct && self.text.starts_with(c)
    }

    /// A word equal to `keyword`, ignoring case.
    pub fn is_keyword(&self, keyword: &str) -> bool {
        self.kind == Kind::Word && self.text.eq_ignore_ascii_case(keyword)
    }

    /// Column just after the token.
    pub fn end_col(&self) -> u32 {
        let delimiters = match self.kind {
            Kind::Expr | Kind::Quoted => 2,
            Kind::Word | Kind::Punct => 0,
        };
        self.col
            .saturating_add(to_u32(self.text.chars().count()))
            .saturating_add(delimiters)
    }

    /// The token as written (delimiters included), for messages.
    pub fn display(&self) -> String {
        match self.kind {
            Kind::Expr => format!("{{{}}}", self.text),
            Kind::Quoted => format!("\"{}\"", self.text),
            Kind::Word | Kind::Punct => self.text.to_string(),
        }
    }
}

/// A logical card: never empty, tokens in order across continuation lines.
#[derive(Debug, Clone)]
pub(crate) struct Card<'a> {
    pub file: u32,
    pub tokens: Vec<Token<'a>>,
}

impl Card<'_> {
    /// Where the card starts (its first token).
    pub fn span(&self) -> Span {
        let (line, col) = self.tokens.first().map_or((1, 1), |t| (t.line, t.col));
        Span {
            file: self.file,
            line,
            col,
        }
    }
}

/// What reading cards is for: the deck builder implements it.
pub(crate) trait CardSink {
    fn card(&mut self, card: &Card<'_>) -> Result<(), Diag>;
    fn comment(&mut self, text: &str, span: Span);
    fn warn(&mut self, span: Span, message: String);
}

/// Whether reading stopped at `.end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Flow {
    Continue,
    End,
}

/// Reads the deck and its includes, keeping the file table.
pub(crate) struct Reader {
    /// Display names, index = `Span::file`.
    pub files: Vec<String>,
    /// Texts of included files (for error source lines); `None` for the deck itself.
    pub texts: Vec<Option<Rc<str>>>,
    /// Directory each file's includes are relative to.
    dirs: Vec<PathBuf>,
    /// Canonical paths of the files being read (include cycle guard).
    stack: Vec<PathBuf>,
}

impl Reader {
    pub fn new(file_name: &str) -> Self {
        let path = Path::new(file_name);
        Reader {
            files: vec![file_name.to_string()],
            texts: vec![None],
            dirs: vec![path.parent().map(Path::to_path_buf).unwrap_or_default()],
            stack: path.canonicalize().into_iter().collect(),
        }
    }

    /// Read the deck text (file 0): returns its title; cards go to `sink`.
    pub fn read_deck(&mut self, text: &str, sink: &mut dyn CardSink) -> Result<String, Diag> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(Diag::new(
                0,
                1,
                1,
                "empty deck: expected a title line followed by cards",
            ));
        }
        let first = text.split('\n').next().unwrap_or_default();
        let title = first.trim_end().to_string();
        self.read_lines(0, text, true, sink)?;
        Ok(title)
    }

    fn read_lines(
        &mut self,
        file: u32,
        text: &str,
        has_title: bool,
        sink: &mut dyn CardSink,
    ) -> Result<Flow, Diag> {
        let mut pending: Option<Card> = None;
        // The token buffer of the last card handed on, reused for the next line.
        let mut spare: Vec<Token> = Vec::new();
        let mut held_comments: Vec<(&str, Span)> = Vec::new();
        let mut control: Option<Span> = None;
        let mut library_section: Option<Span> = None;
        for (index, raw) in text.split('\n').enumerate() {
            if has_title && index == 0 {
                continue;
            }
            let line_no = to_u32(index + 1);
            let line = raw.strip_suffix('\r').unwrap_or(raw);
            let line = if index == 0 {
                line.strip_prefix('\u{feff}').unwrap_or(line)
            } else {
                line
            };
            if control.is_some() {
                if first_word(line).eq_ignore_ascii_case(".endc") {
                    control = None;
                }
                continue;
            }
            if library_section.is_some() {
                if first_word(line).eq_ignore_ascii_case(".endl") {
                    library_section = None;
                }
                continue;
            }
            if library::opens_section(line) {
                // A section of a file read in full is skipped: only `.lib FILE SECTION`
                // selects one.
                library_section = Some(Span {
                    file,
                    line: line_no,
                    col: 1,
                });
                continue;
            }
            let body = line.trim_start();
            let indent = line.len() - body.len();
            let col = to_u32(line[..indent].chars().count()) + 1;
            if let Some(comment) = body.strip_prefix('*') {
                let span = Span {
                    file,
                    line: line_no,
                    col,
                };
                if pending.is_some() {
                    held_comments.push((comment, span));
                } else {
                    sink.comment(comment, span);
                }
                continue;
            }
            if body.starts_with('+') {
                match pending.as_mut() {
                    Some(card) => tokenize(line, indent + 1, line_no, file, &mut card.tokens)?,
                    None => {
                        return Err(Diag::new(
                            file,
                            line_no,
                            col,
                            "continuation line '+' with no card before it to continue",
                        ))
                    }
                }
                continue;
            }
            let mut tokens = std::mem::take(&mut spare);
            tokenize(line, indent, line_no, file, &mut tokens)?;
            let Some(first) = tokens.first().copied() else {
                spare = tokens;
                continue; // blank, or only an inline comment
            };
            if let Some(emptied) = self.flush(pending.take(), &mut held_comments, sink)? {
                spare = emptied;
            }
            if first.is_keyword(".end") {
                return Ok(Flow::End);
            }
            if first.is_keyword(".control") {
                let span = Span {
                    file,
                    line: line_no,
                    col: first.col,
                };
                sink.warn(
                    span,
                    "'.control' … '.endc' block skipped (ngspice control scripts are not \
                     supported; analyses come from the netlist's own cards)"
                        .into(),
                );
                control = Some(span);
                continue;
            }
            pending = Some(Card { file, tokens });
        }
        self.flush(pending, &mut held_comments, sink)?;
        if let Some(open) = library_section {
            return Err(Diag::new(file, open.line, open.col, library::UNTERMINATED));
        }
        if let Some(open) = control {
            return Err(Diag::new(
                file,
                open.line,
                open.col,
                format!(
                    "unterminated .control (opened at line {}): missing .endc",
                    open.line
                ),
            ));
        }
        Ok(Flow::Continue)
    }

    /// Hand a finished card to the sink (or splice its include), then the comments that sat
    /// between its continuation lines; gives back the card's token buffer, emptied.
    fn flush<'a>(
        &mut self,
        card: Option<Card<'a>>,
        held_comments: &mut Vec<(&str, Span)>,
        sink: &mut dyn CardSink,
    ) -> Result<Option<Vec<Token<'a>>>, Diag> {
        let Some(card) = card else {
            return Ok(None);
        };
        let head = card.tokens.first();
        if head.is_some_and(|t| t.is_keyword(".include") || t.is_keyword(".inc")) {
            self.include(&card, false, sink)?;
        } else if head.is_some_and(|t| t.is_keyword(".lib")) {
            self.include(&card, true, sink)?;
        } else {
            sink.card(&card)?;
        }
        for (text, span) in held_comments.drain(..) {
            sink.comment(text, span);
        }
        let mut tokens = card.tokens;
        tokens.clear();
        Ok(Some(tokens))
    }

    /// `.include FILE`, or `.lib FILE SECTION` when `library` (the section's cards only, see
    /// [`super::library`]).
    fn include(
        &mut self,
        card: &Card<'_>,
        library: bool,
        sink: &mut dyn CardSink,
    ) -> Result<(), Diag> {
        let span = card.span();
        let usage = if library {
            ".lib needs a file name and a section: .lib \"file.lib\" SECTION"
        } else {
            ".include needs one file name: .include \"file.cir\""
        };
        let Some(arg) = card.tokens.get(1) else {
            let end = card.tokens.last().map_or(span.col, Token::end_col);
            return Err(Diag::new(card.file, span.line, end + 1, usage));
        };
        // `Kind::Expr` covers a single-quoted name.
        if arg.kind == Kind::Punct {
            return Err(Diag::new(card.file, arg.line, arg.col, usage));
        }
        let section = match card.tokens.get(2) {
            Some(name) if library && name.is_word() => Some(name.text),
            Some(name) if library => return Err(Diag::new(card.file, name.line, name.col, usage)),
            None if library => {
                return Err(Diag::new(card.file, arg.line, arg.end_col() + 1, usage));
            }
            _ => None,
        };
        let extra = if library { 3 } else { 2 };
        if let Some(extra) = card.tokens.get(extra) {
            return Err(Diag::new(
                card.file,
                extra.line,
                extra.col,
                format!(
                    "extra field '{}' after {}",
                    extra.display(),
                    if library {
                        ".lib file name and section"
                    } else {
                        ".include file name"
                    }
                ),
            ));
        }
        let at = |message: String| Diag::new(card.file, arg.line, arg.col, message);
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(at(format!(
                ".include nested deeper than {MAX_INCLUDE_DEPTH} files"
            )));
        }
        let base = self
            .dirs
            .get(card.file as usize)
            .cloned()
            .unwrap_or_default();
        let path = base.join(arg.text);
        let bytes = std::fs::read(&path).map_err(|e| {
            at(format!(
                "cannot read include file '{}' ({}): {e}",
                arg.text,
                path.display()
            ))
        })?;
        let mut canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
        if let Some(section) = section {
            // A library may read another section of itself: the guard is per section.
            canonical
                .as_mut_os_string()
                .push(format!("#{}", section.to_lowercase()));
        }
        if self.stack.contains(&canonical) {
            let chain: Vec<String> = self
                .stack
                .iter()
                .chain(std::iter::once(&canonical))
                .map(|p| p.display().to_string())
                .collect();
            return Err(at(format!(
                "include cycle: '{}' is already being read ({})",
                arg.text,
                chain.join(" → ")
            )));
        }
        let index = to_u32(self.files.len());
        self.files.push(path.display().to_string());
        self.dirs
            .push(path.parent().map(Path::to_path_buf).unwrap_or_default());
        let text: Rc<str> = match decode(&bytes) {
            Ok(text) => Rc::from(text.as_ref()),
            Err(not_text) => {
                self.texts
                    .push(Some(Rc::from(String::from_utf8_lossy(&bytes).as_ref())));
                return Err(Diag::new(
                    index,
                    not_text.line,
                    not_text.col,
                    not_text.message,
                ));
            }
        };
        self.texts.push(Some(text.clone()));
        let selected = match section {
            Some(section) => Cow::Owned(
                library::section(&text, section)
                    .map_err(|m| Diag::new(card.file, arg.line, arg.col, m))?,
            ),
            None => Cow::Borrowed(text.as_ref()),
        };
        self.stack.push(canonical);
        // `.end` in an included file ends that file only.
        self.read_lines(index, &selected, false, sink)?;
        self.stack.pop();
        Ok(())
    }
}

/// Why a file's bytes are not netlist text, and where (1-based line and column).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NotText {
    pub line: u32,
    pub col: u32,
    pub message: String,
}

/// The text of a file, or where it stops being text: the first control character other than
/// tab, newline, carriage return and form feed (a NUL inside a word would otherwise be read as
/// part of a node name or number). Bytes that are not UTF-8 are read as Latin-1, as ngspice
/// reads them (a `µ` byte 0xB5 is then the micro sign, `é` in a comment is a letter), and the
/// DOS end-of-file byte 0x1A is a blank, as in ngspice.
pub(crate) fn decode(bytes: &[u8]) -> Result<Cow<'_, str>, NotText> {
    let mut text = match std::str::from_utf8(bytes) {
        Ok(text) => Cow::Borrowed(text),
        Err(_) => Cow::Owned(bytes.iter().copied().map(char::from).collect()),
    };
    if text.contains(DOS_EOF) {
        text = Cow::Owned(text.replace(DOS_EOF, " "));
    }
    let is_stray_control = |c: char| c.is_control() && !matches!(c, '\t' | '\n' | '\r' | '\x0c');
    // Skip whole 64-byte blocks of plain ASCII (a branch-free test the compiler vectorises),
    // then check by chars from the first block with a control or a non-ASCII byte: all bytes
    // before it are ASCII, so it starts on a character boundary.
    let suspect = |b: u8| b >= 0x7f || (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | b'\x0c'));
    let ascii = text
        .as_bytes()
        .chunks(64)
        .position(|block| block.iter().fold(false, |any, &b| any | suspect(b)))
        .map_or(text.len(), |block| block * 64);
    let rest = text.get(ascii..).unwrap_or_default();
    match rest.char_indices().find(|&(_, c)| is_stray_control(c)) {
        None => Ok(text),
        Some((i, c)) => {
            let valid = &text[..ascii + i];
            let line_start = valid.rfind('\n').map_or(0, |i| i + 1);
            Err(NotText {
                line: to_u32(valid.matches('\n').count() + 1),
                col: to_u32(valid[line_start..].chars().count() + 1),
                message: format!(
                    "control character U+{:04X} in the text (binary data or a corrupted file): \
                     netlists must be plain text",
                    u32::from(c)
                ),
            })
        }
    }
}

/// The DOS end-of-file byte (Ctrl-Z), which old editors append to text files.
const DOS_EOF: char = '\x1a';

fn first_word(line: &str) -> &str {
    line.split_whitespace().next().unwrap_or_default()
}

/// Split `line[start..]` into tokens, appending to `out`. Stops at an inline comment.
pub(crate) fn tokenize<'a>(
    line: &'a str,
    start: usize,
    line_no: u32,
    file: u32,
    out: &mut Vec<Token<'a>>,
) -> Result<(), Diag> {
    let mut col = to_u32(line.get(..start).map_or(0, |s| s.chars().count())) + 1;
    let mut rest = line.get(start..).unwrap_or_default();
    while let Some(c) = rest.chars().next() {
        if c.is_whitespace() {
            rest = &rest[c.len_utf8()..];
            col += 1;
            continue;
        }
        if c == ';' || c == '$' || rest.starts_with("//") {
            return Ok(());
        }
        let (kind, text, len) = match c {
            '(' | ')' | ',' | '=' => (Kind::Punct, &rest[..1], 1),
            '{' | '\'' | '"' => {
                let close = if c == '{' { '}' } else { c };
                let Some(end) = rest[1..].find(close) else {
                    let what = if c == '"' { "string" } else { "expression" };
                    return Err(Diag::new(
                        file,
                        line_no,
                        col,
                        format!("unclosed '{c}' in {what} (it must close on the same line)"),
                    ));
                };
                let kind = if c == '"' { Kind::Quoted } else { Kind::Expr };
                (kind, &rest[1..1 + end], end + 2)
            }
            _ => {
                let len = word_len(rest);
                (Kind::Word, &rest[..len], len)
            }
        };
        out.push(Token {
            kind,
            text,
            line: line_no,
            col,
        });
        col = col.saturating_add(to_u32(char_count(&rest[..len])));
        rest = &rest[len..];
    }
    Ok(())
}

/// The ASCII bytes that can end a word, all below 64: the blanks of `char::is_whitespace`
/// (space, `\t` `\n` `\x0b` `\x0c` `\r`), `(` `)` `,` `=` `;`, and `/` when a second one follows.
const WORD_ENDS: u64 = 1 << b' '
    | 1 << b'\t'
    | 1 << b'\n'
    | 1 << 0x0b
    | 1 << 0x0c
    | 1 << b'\r'
    | 1 << b'('
    | 1 << b')'
    | 1 << b','
    | 1 << b'='
    | 1 << b';'
    | 1 << b'/';

/// Byte length of the word at the start of `s` (up to a blank, a separator or a comment).
/// Works on bytes: only a character's first byte can end a word, and only ASCII ones (or a
/// Unicode blank) do.
fn word_len(s: &str) -> usize {
    let bytes = s.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        let ends = if b < 64 {
            (WORD_ENDS >> b) & 1 == 1 && (b != b'/' || bytes.get(i + 1) == Some(&b'/'))
        } else {
            // `get` is `None` inside a character.
            !b.is_ascii()
                && s.get(i..)
                    .and_then(|c| c.chars().next())
                    .is_some_and(char::is_whitespace)
        };
        if ends {
            return i;
        }
    }
    s.len()
}

/// `s.chars().count()`, without decoding ASCII text.
fn char_count(s: &str) -> usize {
    if s.is_ascii() {
        s.len()
    } else {
        s.chars().count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(line: &str) -> Vec<(Kind, String, u32)> {
        let mut out = Vec::new();
        match tokenize(line, 0, 1, 0, &mut out) {
            Ok(()) => out
                .iter()
                .map(|t| (t.kind, t.text.to_string(), t.col))
                .collect(),
            Err(e) => panic!("{e:?}"),
        }
    }

    #[test]
    fn fields_and_columns() {
        use Kind::*;
        assert_eq!(
            toks("R1  a b {x*2} ; note"),
            vec![
                (Word, "R1".into(), 1),
                (Word, "a".into(), 5),
                (Word, "b".into(), 7),
                (Expr, "x*2".into(), 9),
            ]
        );
        assert_eq!(
            toks("V1 a 0 PWL(0,1)r=2"),
            vec![
                (Word, "V1".into(), 1),
                (Word, "a".into(), 4),
                (Word, "0".into(), 6),
                (Word, "PWL".into(), 8),
                (Punct, "(".into(), 11),
                (Word, "0".into(), 12),
                (Punct, ",".into(), 13),
                (Word, "1".into(), 14),
                (Punct, ")".into(), 15),
                (Word, "r".into(), 16),
                (Punct, "=".into(), 17),
                (Word, "2".into(), 18),
            ]
        );
        assert_eq!(
            toks("c='a+1' \"f.cir\""),
            vec![
                (Word, "c".into(), 1),
                (Punct, "=".into(), 2),
                (Expr, "a+1".into(), 3),
                (Quoted, "f.cir".into(), 9),
            ]
        );
    }

    #[test]
    fn inline_comment_styles() {
        assert_eq!(toks("R1 a b 1k $ x y").len(), 4);
        assert_eq!(toks("R1 a b 1k // x y").len(), 4);
        assert_eq!(toks("R1 a b 1k//x").len(), 4);
        assert_eq!(toks("R1 a b 1k;x").len(), 4);
        assert_eq!(
            toks("µ1 é ü").iter().map(|t| t.2).collect::<Vec<_>>(),
            [1, 4, 6]
        );
    }

    #[test]
    fn words_end_where_chars_say() {
        let by_chars = |s: &str| {
            let mut chars = s.char_indices().peekable();
            while let Some((i, c)) = chars.next() {
                let comment = c == '/' && chars.peek().is_some_and(|&(_, n)| n == '/');
                if c.is_whitespace() || matches!(c, '(' | ')' | ',' | '=' | ';') || comment {
                    return i;
                }
            }
            s.len()
        };
        for s in [
            "",
            "r1",
            "r1 a",
            "a\tb",
            "a\x0bb",
            "a\x0cb",
            "1k;x",
            "1k//x",
            "a/b",
            "a/",
            "v(a)",
            "x=1",
            "µ1 é",
            "é\u{a0}b",
            "a\u{2003}b",
            "a\u{85}b",
            "ü/",
            "名前(",
            "a\u{3000}",
        ] {
            assert_eq!(word_len(s), by_chars(s), "{s:?}");
            assert_eq!(char_count(s), s.chars().count(), "{s:?}");
        }
        for c in (0..0x3000).filter_map(char::from_u32) {
            for s in [format!("a{c}b"), format!("{c}/"), format!("é{c}/")] {
                assert_eq!(word_len(&s), by_chars(&s), "{s:?}");
            }
        }
    }

    #[test]
    fn unclosed_delimiters() {
        let mut out = Vec::new();
        let e = tokenize("R1 a b {x*2", 0, 3, 0, &mut out).unwrap_err();
        assert_eq!((e.line, e.col), (3, 8));
        assert!(e.message.contains("unclosed '{'"));
    }

    #[test]
    fn block_scan_finds_what_a_char_scan_finds() {
        let by_chars = |text: &str| {
            let stray =
                |c: char| c.is_control() && !matches!(c, '\t' | '\n' | '\r' | '\x0c' | '\x1a');
            text.char_indices().find(|&(_, c)| stray(c)).map(|(i, _)| i)
        };
        let found = |text: &str| match decode(text.as_bytes()) {
            Ok(_) => None,
            Err(e) => Some((e.line, e.col)),
        };
        let long = "R1 a b 1k\n".repeat(20);
        for c in (0..=0x7f).chain(0x80..0xa1).filter_map(char::from_u32) {
            for text in [
                format!("t\nab{c}c"),
                format!("{long}é{c}"),
                format!("{long}x{c}"),
            ] {
                let expected = by_chars(&text).map(|i| {
                    let line_start = text[..i].rfind('\n').map_or(0, |n| n + 1);
                    let line = text[..i].matches('\n').count() + 1;
                    (
                        to_u32(line),
                        to_u32(text[line_start..i].chars().count() + 1),
                    )
                });
                assert_eq!(found(&text), expected, "{text:?}");
            }
        }
    }

    #[test]
    fn latin1_dos_eof_and_control_positions() {
        fn at(bytes: &[u8]) -> Result<Cow<'_, str>, (u32, u32)> {
            decode(bytes).map_err(|e| (e.line, e.col))
        }
        assert_eq!(
            at(b"title\n* caf\xe9\nR1 a b 2\xb5"),
            Ok("title\n* café\nR1 a b 2µ".into())
        );
        assert_eq!(
            at(b"title\nR1 a b 1k\x1a\n\x1a"),
            Ok("title\nR1 a b 1k \n ".into())
        );
        assert_eq!(at(b"title\nR1 a \xff\x85 b"), Err((2, 7)));
        assert_eq!(at(b"title\nR1 a\0\0 b 1k"), Err((2, 5)));
        assert_eq!(
            at(b"t\r\n\tR1 a b 1k\x0c\n"),
            Ok("t\r\n\tR1 a b 1k\x0c\n".into())
        );
        assert_eq!(at("t\nµ1 é\x7f".as_bytes()), Err((2, 5)));
        assert_eq!(at("t\nµ1 é\u{85}".as_bytes()), Err((2, 5)));
        assert_eq!(at("t\nµ1\x01 é".as_bytes()), Err((2, 3)));
        assert_eq!(at("t\nµ1 é ü".as_bytes()), Ok("t\nµ1 é ü".into()));
    }
}
