//! Dependent-source cards, after the element name:
//! - `B n+ n- V=expr` / `I=expr` (behavioural voltage / current source);
//! - `E n+ n- nc+ nc- gain`, `G n+ n- nc+ nc- gm` (`gain=` may name the value; the HSPICE
//!   keyword `vcvs`/`vccs` before the control nodes is skipped);
//! - `E n+ n- VALUE[=]expr` (also `VOL=`) and `G n+ n- VALUE[=]expr` (also `CUR=`), which
//!   ngspice turns into B sources;
//! - `E n+ n- nand(n) in1+ in1- … (x0, y0) (x1, y1)` and the `and`, `or`, `nor` gates
//!   ([`super::gate`]);
//! - `F n+ n- Vctrl gain`, `H n+ n- Vctrl r`.
//!
//! A behavioural expression runs to the end of the card, across continuation lines. It is
//! rebuilt from the card's fields with their original columns, so positions inside it (errors,
//! the spans of `v(`, `i(` and function names) are file:line:col. As in ngspice, `{…}` and
//! `'…'` inside it only delimit text: the braces are removed, not read as parentheses (ngspice
//! gives 8 for `V={2+3}*2`); a warning says so wherever that changes the grouping. The
//! B-source instance parameters (`tc1=`, `m=`, …) and the POLY, TABLE, LAPLACE, FREQ and
//! CHEBYSHEV forms are refused by name.

use super::ast::{ControlledOutput, ElementKind, Expr, Span, Value};
use super::cards::{Kind, Token};
use super::diag::{to_u32, Diag};
use super::element::{leftover, two_nodes, Form};
use super::expr::{self, Grammar};
use super::fields::{Fields, Unit};
use super::gate;

/// Instance parameters ngspice accepts after a B source's expression.
const B_PARAMETERS: [&str; 7] = [
    "tc1",
    "tc2",
    "temp",
    "dtemp",
    "m",
    "reciproctc",
    "reciprocm",
];

/// Forms of E/F/G/H that ngspice (or PSpice) has and hemospice does not.
const UNSUPPORTED_FORMS: [&str; 5] = ["poly", "table", "laplace", "freq", "chebyshev"];

/// `B n+ n- V=expr | I=expr`.
pub(super) fn behavioural(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    let output = if f.eat_assign_of("v").is_some() {
        ControlledOutput::Voltage
    } else if f.eat_assign_of("i").is_some() {
        ControlledOutput::Current
    } else {
        return Err(f.expected(form.expected("V=expr or I=expr")));
    };
    let expr = expression(f, form)?;
    Ok(ElementKind::Behavioural {
        output,
        nodes,
        expr,
    })
}

/// Gate forms of E/G (`E1 out 0 nand(2) in1 0 in2 0 …`) that are refused: every gate of a G
/// source, and `xor`/`nxor` (which ngspice does not read either); the E source's `and`,
/// `nand`, `or`, `nor` are [`super::gate`].
const GATES: [&str; 6] = ["and", "nand", "or", "nor", "xor", "nxor"];

/// The POLY/TABLE/gate keyword at the cursor, refused by name.
fn refuse_form(f: &Fields<'_, '_>, form: &Form<'_>) -> Result<(), Diag> {
    let gate = |t: &Token<'_>| {
        GATES.iter().any(|k| t.is_keyword(k)) && f.peek_at(1).is_some_and(|p| p.is_punct('('))
    };
    match f.peek() {
        Some(t) if UNSUPPORTED_FORMS.iter().any(|k| t.is_keyword(k)) || gate(&t) => Err(f
            .error_at(
                &t,
                format!(
                    "the {} form of {} {} is not supported ({})",
                    t.text.to_uppercase(),
                    form.noun,
                    form.name,
                    form.usage
                ),
            )),
        _ => Ok(()),
    }
}

/// A gain: `value` or `gain=value`, and nothing after it.
fn gain(f: &mut Fields<'_, '_>, form: &Form<'_>, what: &'static str) -> Result<Value, Diag> {
    let _ = f.eat_assign_of("gain");
    let value = f.value(form.expected(what), Unit::Other)?;
    if let Some(t) = f.peek().filter(|_| f.value_ahead()) {
        return Err(f.error_at(
            &t,
            format!(
                "extra value '{}' after the {what} of {} {}: polynomial coefficient lists \
                 (POLY) are not supported",
                t.display(),
                form.noun,
                form.name
            ),
        ));
    }
    if !f.at_end() {
        return Err(leftover(f, form, what));
    }
    Ok(value)
}

/// `E`/`G`: `n+ n- nc+ nc- gain` or `n+ n- VALUE=expr`.
pub(super) fn voltage_controlled(
    f: &mut Fields<'_, '_>,
    form: &Form<'_>,
    output: ControlledOutput,
) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    if output == ControlledOutput::Voltage && gate::ahead(f) {
        return gate::gate(f, form, nodes);
    }
    refuse_form(f, form)?;
    let (alias, keyword) = match output {
        ControlledOutput::Voltage => ("vol", "vcvs"),
        ControlledOutput::Current => ("cur", "vccs"),
    };
    if f.peek()
        .is_some_and(|t| t.is_keyword("value") || t.is_keyword(alias))
    {
        f.next();
        f.eat_punct('=');
        let expr = expression(f, form)?;
        return Ok(ElementKind::Behavioural {
            output,
            nodes,
            expr,
        });
    }
    if f.peek().is_some_and(|t| t.is_keyword(keyword)) && f.peek_at(3).is_some() {
        f.next();
    }
    let plus = f.word(form.expected("control node nc+"))?;
    let minus = f.word(form.expected("control node nc-"))?;
    let gain = gain(f, form, "gain")?;
    Ok(ElementKind::VoltageControlled {
        output,
        nodes,
        control: [plus.text.to_string(), minus.text.to_string()],
        gain,
    })
}

/// `F`/`H`: `n+ n- Vctrl gain`.
pub(super) fn current_controlled(
    f: &mut Fields<'_, '_>,
    form: &Form<'_>,
    output: ControlledOutput,
) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    refuse_form(f, form)?;
    let source = f.word(form.expected("a controlling source name"))?;
    let what = match output {
        ControlledOutput::Current => "gain",
        ControlledOutput::Voltage => "transresistance",
    };
    let gain = gain(f, form, what)?;
    Ok(ElementKind::CurrentControlled {
        output,
        nodes,
        source: source.text.to_string(),
        gain,
    })
}

/// Where each piece of a rebuilt expression text came from: from byte `offset` on, the text
/// is that of `line` starting at column `col`.
struct Segment {
    offset: usize,
    line: u32,
    col: u32,
}

/// An expression's text rebuilt from fields.
struct Rebuilt {
    text: String,
    segments: Vec<Segment>,
}

/// What the braces and quotes of an expression become when its text is rebuilt.
#[derive(Clone, Copy, PartialEq)]
enum Delimiters {
    /// Blanks: what ngspice does.
    Removed,
    /// Parentheses: what the writer may have meant.
    Grouping,
}

/// Whether a field holds a `{…}`/`'…'` delimiter (a whole expression field, or braces or
/// quotes inside a word such as `2*{k}`).
fn delimited(t: &Token<'_>) -> bool {
    t.kind == Kind::Expr || (t.kind == Kind::Word && t.text.contains(['{', '}', '\'']))
}

fn rebuild(tokens: &[Token<'_>], delimiters: Delimiters) -> Rebuilt {
    let (open, close) = match delimiters {
        Delimiters::Removed => (' ', ' '),
        Delimiters::Grouping => ('(', ')'),
    };
    let mut quote_open = false;
    let mut text = String::new();
    let mut segments = Vec::new();
    let mut last: Option<(u32, u32)> = None;
    for t in tokens {
        match last {
            Some((line, end)) if line == t.line && t.col >= end => {
                text.extend(std::iter::repeat_n(' ', (t.col - end) as usize));
            }
            _ => {
                if last.is_some() {
                    text.push(' ');
                }
                segments.push(Segment {
                    offset: text.len(),
                    line: t.line,
                    col: t.col,
                });
            }
        }
        if t.kind == Kind::Expr {
            text.push(open);
        }
        for c in t.text.chars() {
            text.push(match c {
                '{' => open,
                '}' => close,
                '\'' => {
                    quote_open = !quote_open;
                    if quote_open {
                        open
                    } else {
                        close
                    }
                }
                c => c,
            });
        }
        if t.kind == Kind::Expr {
            text.push(close);
        }
        last = Some((t.line, t.end_col()));
    }
    Rebuilt { text, segments }
}

impl Rebuilt {
    /// Line and column of a byte offset.
    fn position(&self, offset: usize) -> (u32, u32) {
        let segment = self
            .segments
            .iter()
            .rev()
            .find(|s| s.offset <= offset)
            .or(self.segments.first());
        match segment {
            Some(s) => {
                let chars = self
                    .text
                    .get(s.offset..offset.max(s.offset))
                    .map_or(0, |t| t.chars().count());
                (s.line, s.col.saturating_add(to_u32(chars)))
            }
            None => (1, 1),
        }
    }
}

/// The rest of the card as a behavioural expression.
fn expression(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<Expr, Diag> {
    let mut tokens = Vec::new();
    while let Some(t) = f.peek() {
        let is_parameter = t.is_word()
            && B_PARAMETERS.iter().any(|k| t.is_keyword(k))
            && f.peek_at(1).is_some_and(|e| e.is_punct('='))
            && !f.peek_at(2).is_some_and(|e| e.is_punct('='));
        if is_parameter {
            return Err(f.error_at(
                &t,
                format!(
                    "instance parameter '{}=' of {} {} is not supported",
                    t.text, form.noun, form.name
                ),
            ));
        }
        if t.kind == Kind::Quoted {
            return Err(f.error_at(
                &t,
                format!("unexpected string \"{}\" in an expression", t.text),
            ));
        }
        tokens.push(t);
        f.next();
    }
    if tokens.is_empty() {
        return Err(f.expected(form.expected("an expression")));
    }
    let file = f.span().file;
    let removed = rebuild(&tokens, Delimiters::Removed);
    let locate = |offset: usize| {
        let (line, col) = removed.position(offset);
        Span { file, line, col }
    };
    let expr = expr::parse(&removed.text, Grammar::Behavioural, &locate).map_err(|e| {
        let (line, col) = removed.position(e.offset);
        Diag::new(file, line, col, e.message)
    })?;
    let braced = tokens.iter().find(|t| delimited(t));
    if let Some(brace) = braced {
        let grouped = rebuild(&tokens, Delimiters::Grouping);
        let as_parentheses = expr::parse(&grouped.text, Grammar::Behavioural, &|_| Span::default());
        if as_parentheses.is_ok_and(|g| g != expr) {
            f.warn(
                brace,
                format!(
                    "braces in the expression of {} {} only delimit text: ngspice removes them, \
                     so it reads as '{}'; use parentheses to group",
                    form.noun,
                    form.name,
                    removed
                        .text
                        .split_whitespace()
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            );
        }
    }
    Ok(expr)
}
