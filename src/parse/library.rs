//! Library sections: a library file holds named sections `.lib NAME` … `.endl [NAME]`, and
//! `.lib FILE NAME` reads only section NAME of FILE (names are case-insensitive). A section
//! may itself read sections, of its own file or another. Line numbers are kept: the lines of
//! the file outside the section are read as blank lines.

/// The message for a `.lib NAME` section that is never closed.
pub(super) const UNTERMINATED: &str = "unterminated .lib section: missing .endl";

/// The words of a line up to an inline comment.
fn words(line: &str) -> impl Iterator<Item = &str> {
    line.split_whitespace()
        .take_while(|w| !w.starts_with([';', '$']) && !w.starts_with("//"))
}

/// Whether `line` opens a section: `.lib NAME` (one bare name, no file).
pub(super) fn opens_section(line: &str) -> bool {
    // Every line is asked: rule out the others before splitting words.
    let head = line.trim_start().as_bytes();
    if !head
        .get(..4)
        .is_some_and(|h| h.eq_ignore_ascii_case(b".lib"))
    {
        return false;
    }
    let mut w = words(line);
    matches!(
        (w.next(), w.next(), w.next()),
        (Some(head), Some(name), None)
            if head.eq_ignore_ascii_case(".lib") && !name.starts_with(['"', '\''])
    )
}

/// Section name opened by `line`, if it opens one.
fn opened(line: &str) -> Option<&str> {
    opens_section(line).then(|| words(line).nth(1)).flatten()
}

/// `text` with every line outside section `name` blanked (the `.lib`/`.endl` lines too), or
/// why there is no such section.
pub(super) fn section(text: &str, name: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len());
    let mut inside = false;
    let mut found = false;
    let mut closed = false;
    for line in text.split_inclusive('\n') {
        let head = line.split_whitespace().next().unwrap_or_default();
        let keep = if inside {
            if head.eq_ignore_ascii_case(".endl") {
                inside = false;
                closed = true;
                false
            } else {
                true
            }
        } else {
            if !found && opened(line).is_some_and(|n| n.eq_ignore_ascii_case(name)) {
                inside = true;
                found = true;
            }
            false
        };
        if keep {
            out.push_str(line);
        } else if line.ends_with('\n') {
            out.push('\n');
        }
    }
    match (found, closed) {
        (false, _) => Err(format!(
            "the library file has no section {name} (.lib {name} … .endl)"
        )),
        (true, false) => Err(format!(
            "section {name} of the library file: {UNTERMINATED}"
        )),
        (true, true) => Ok(out),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_keeps_its_lines_in_place() {
        let lib = "* lib\n.LIB A\nR1 a b 1\n.ENDL A\n.lib b\nR2 a b 2\n.endl\n";
        assert_eq!(section(lib, "b"), Ok("\n\n\n\n\nR2 a b 2\n\n".to_string()));
        assert_eq!(section(lib, "a"), Ok("\n\nR1 a b 1\n\n\n\n\n".to_string()));
        assert!(section(lib, "c").unwrap_err().contains("no section c"));
        assert!(section(".lib a\nR1 a b 1\n", "a")
            .unwrap_err()
            .contains("missing .endl"));
        assert!(opens_section(".lib tt ; typical"));
        assert!(!opens_section(".lib 'models.lib' tt"));
        assert!(!opens_section(".lib \"x.lib\""));
    }
}
