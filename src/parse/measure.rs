//! `.meas`/`.measure` cards, as ngspice 39's `com_measure2.c` reads them:
//!
//! ```text
//! .meas ANALYSIS NAME TRIG (VEC VAL=v | AT=t) [TD= FROM= TO= RISE=|FALL=|CROSS=n|LAST]
//! +                   TARG (VEC VAL=v | AT=t) [same]
//! .meas ANALYSIS NAME WHEN VEC=(v|VEC2) [TD= FROM= TO= RISE=|FALL=|CROSS=]
//! .meas ANALYSIS NAME FIND VEC (AT=t | WHEN VEC2=(v|VEC3) […])
//! .meas ANALYSIS NAME DERIV VEC (AT=t | WHEN VEC2=(v|VEC3) […])
//! .meas ANALYSIS NAME (MAX|MIN|AVG|RMS|PP|INTEG|MIN_AT|MAX_AT) VEC [TD= FROM= TO=]
//! .meas ANALYSIS NAME PARAM='expression over earlier measures and .params'
//! ```
//! `ANALYSIS` is `tran`, `ac` or `dc`. A vector is `v(n)`, `v(a,b)`, `i(vsrc)`, and in an
//! `ac` measure also `vm(…)`, `vdb(…)`, `vp(…)` (degrees), `vr(…)`, `vi(…)`; a plain `v(…)`
//! of a complex vector reads its real part, as in ngspice. Evaluation is `crate::meas`'s.

use super::ast::{Span, Value};
use super::cards::Token;
use super::diag::Diag;
use super::fields::{Fields, Unit};
use std::fmt;

/// Which analysis's plot a measure reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeasAnalysis {
    Tran,
    Ac,
    Dc,
}

impl MeasAnalysis {
    pub fn keyword(self) -> &'static str {
        match self {
            MeasAnalysis::Tran => "tran",
            MeasAnalysis::Ac => "ac",
            MeasAnalysis::Dc => "dc",
        }
    }
}

/// A vector as written: `func(args)`, lowercased (`v(out)`, `vdb(out)`, `i(v1)`).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasVector {
    pub func: String,
    pub args: Vec<String>,
    pub span: Span,
}

impl fmt::Display for MeasVector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.func, self.args.join(","))
    }
}

/// The statistics over a window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatFunc {
    Max,
    Min,
    Avg,
    Rms,
    Pp,
    Integ,
    /// Where the minimum is.
    MinAt,
    /// Where the maximum is.
    MaxAt,
}

impl StatFunc {
    const ALL: [(&'static str, StatFunc); 8] = [
        ("max", StatFunc::Max),
        ("min", StatFunc::Min),
        ("avg", StatFunc::Avg),
        ("rms", StatFunc::Rms),
        ("pp", StatFunc::Pp),
        ("integ", StatFunc::Integ),
        ("min_at", StatFunc::MinAt),
        ("max_at", StatFunc::MaxAt),
    ];

    pub fn keyword(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("max", |(k, _)| k)
    }
}

/// `TD=`, `FROM=`, `TO=`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Window {
    pub td: Option<Value>,
    pub from: Option<Value>,
    pub to: Option<Value>,
}

/// Which crossings count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CrossKind {
    Rise,
    Fall,
    Cross,
}

/// `RISE=n`, `FALL=n`, `CROSS=n` or `=LAST` (`count` `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub kind: CrossKind,
    pub count: Option<Value>,
}

/// What a crossing is measured against.
#[derive(Debug, Clone, PartialEq)]
pub enum Level {
    Value(Value),
    Vector(MeasVector),
}

/// `VEC=level` with its crossing count and window (a WHEN, or a TRIG/TARG with `VAL=`).
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub vector: MeasVector,
    pub level: Level,
    pub crossing: Option<Crossing>,
    pub window: Window,
}

/// A TRIG or TARG point: a fixed time, or a crossing.
#[derive(Debug, Clone, PartialEq)]
pub enum Edge {
    At(Value),
    Cross(Box<Condition>),
}

/// Where a FIND or DERIV reads its vector.
#[derive(Debug, Clone, PartialEq)]
pub enum Point {
    At(Value),
    When(Box<Condition>),
}

#[derive(Debug, Clone, PartialEq)]
pub enum MeasKind {
    Stat {
        func: StatFunc,
        vector: MeasVector,
        window: Window,
    },
    Find {
        vector: MeasVector,
        point: Point,
    },
    Deriv {
        vector: MeasVector,
        point: Point,
    },
    When(Condition),
    TrigTarg {
        trig: Edge,
        targ: Edge,
    },
    Param(Value),
}

/// One `.meas` card.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasCard {
    pub analysis: MeasAnalysis,
    /// Lowercased.
    pub name: String,
    pub kind: MeasKind,
    pub span: Span,
}

const USAGE: &str =
    "(.meas tran|ac|dc NAME MAX|MIN|AVG|RMS|PP|INTEG|FIND|WHEN|DERIV|TRIG|PARAM= …)";

/// Parse the fields after `.meas`; `None` (with a warning) for an analysis other than tran,
/// ac or dc, which ngspice too reports and skips.
pub(crate) fn parse(f: &mut Fields<'_, '_>) -> Result<Option<MeasCard>, Diag> {
    let span = f.span();
    let analysis = f.word(format_args!("expected tran, ac or dc after .meas {USAGE}"))?;
    let analysis = match analysis.text.to_ascii_lowercase().as_str() {
        "tran" => MeasAnalysis::Tran,
        "ac" => MeasAnalysis::Ac,
        "dc" => MeasAnalysis::Dc,
        _ => {
            let message = format!(
                "unknown .meas analysis '{}' (expected tran, ac or dc); measure ignored",
                analysis.text
            );
            f.warn(&analysis, message);
            return Ok(None);
        }
    };
    let name = f.word(format_args!("expected a measure name {USAGE}"))?;
    let name_text = name.text.to_ascii_lowercase();
    let kind = if f.eat_assign_of("param").is_some() {
        let value = f.value(
            format_args!("expected an expression after PARAM= in .meas {name_text}"),
            Unit::Other,
        )?;
        f.expect_end(&format!(".meas {name_text} PARAM=…"))?;
        MeasKind::Param(value)
    } else {
        let func = f.word(format_args!("expected a measure function {USAGE}"))?;
        kind(f, &func, &name_text)?
    };
    Ok(Some(MeasCard {
        analysis,
        name: name_text,
        kind,
        span,
    }))
}

fn kind(f: &mut Fields<'_, '_>, func: &Token<'_>, name: &str) -> Result<MeasKind, Diag> {
    let lower = func.text.to_ascii_lowercase();
    if let Some((_, stat)) = StatFunc::ALL.iter().find(|(k, _)| *k == lower) {
        let vector = vector(f, name)?;
        let mut window = Window::default();
        let mut crossing = None;
        options(f, name, &mut window, &mut crossing, &[])?;
        if crossing.is_some() {
            return Err(f.error_at(
                func,
                format!(
                    "RISE=/FALL=/CROSS= do not apply to {} in .meas {name}",
                    func.text
                ),
            ));
        }
        return Ok(MeasKind::Stat {
            func: *stat,
            vector,
            window,
        });
    }
    match lower.as_str() {
        "find" | "deriv" => {
            let vector = vector(f, name)?;
            let point = if let Some(key) = f.eat_assign_of("at") {
                let at = f.value(
                    format_args!("expected a value after {}= in .meas {name}", key.text),
                    Unit::Other,
                )?;
                f.expect_end(&format!(".meas {name} … AT=value"))?;
                Point::At(at)
            } else if f.peek().is_some_and(|t| t.is_keyword("when")) {
                f.next();
                Point::When(Box::new(condition(f, name, &[])?))
            } else {
                return Err(f.expected(format_args!(
                    "expected AT=value or WHEN vector=value after {} {vector} in .meas {name}",
                    func.text
                )));
            };
            Ok(match lower.as_str() {
                "find" => MeasKind::Find { vector, point },
                _ => MeasKind::Deriv { vector, point },
            })
        }
        "when" => Ok(MeasKind::When(condition(f, name, &[])?)),
        "trig" => {
            let trig = edge(f, name, func, &["targ"])?;
            let Some(targ_word) = f.next().filter(|t| t.is_keyword("targ")) else {
                return Err(f.error_here(format!("expected TARG after the TRIG of .meas {name}")));
            };
            let targ = edge(f, name, &targ_word, &[])?;
            Ok(MeasKind::TrigTarg { trig, targ })
        }
        _ => Err(f.error_at(
            func,
            format!(
                "unknown measure function '{}' in .meas {name} {USAGE}",
                func.text
            ),
        )),
    }
}

/// `VEC VAL=v [options]` or `AT=t`, up to a word in `stop`.
fn edge(f: &mut Fields<'_, '_>, name: &str, head: &Token<'_>, stop: &[&str]) -> Result<Edge, Diag> {
    if let Some(key) = f.eat_assign_of("at") {
        let at = f.value(
            format_args!("expected a time after {}= in .meas {name}", key.text),
            Unit::Other,
        )?;
        return Ok(Edge::At(at));
    }
    let vector = vector(f, name)?;
    let Some(key) = f.eat_assign_of("val") else {
        return Err(f.expected(format_args!(
            "expected VAL=value after {} {vector} in .meas {name}",
            head.text
        )));
    };
    let level = f.value(
        format_args!("expected a value after {}= in .meas {name}", key.text),
        Unit::Other,
    )?;
    let mut window = Window::default();
    let mut crossing = None;
    options(f, name, &mut window, &mut crossing, stop)?;
    if crossing.is_none() {
        return Err(f.error_at(
            head,
            format!(
                "{} of .meas {name} needs RISE=, FALL= or CROSS= (or AT=), as ngspice does",
                head.text
            ),
        ));
    }
    Ok(Edge::Cross(Box::new(Condition {
        vector,
        level: Level::Value(level),
        crossing,
        window,
    })))
}

/// `VEC=value` or `VEC=VEC2`, then its options.
fn condition(f: &mut Fields<'_, '_>, name: &str, stop: &[&str]) -> Result<Condition, Diag> {
    let vector = vector(f, name)?;
    if !f.eat_punct('=') {
        return Err(f.expected(format_args!(
            "expected '=' after WHEN {vector} in .meas {name}"
        )));
    }
    let level =
        if f.peek_at(1).is_some_and(|t| t.is_punct('(')) && f.peek().is_some_and(|t| t.is_word()) {
            Level::Vector(self::vector(f, name)?)
        } else {
            Level::Value(f.value(
                format_args!("expected a value or a vector after WHEN {vector}= in .meas {name}"),
                Unit::Other,
            )?)
        };
    let mut window = Window::default();
    let mut crossing = None;
    options(f, name, &mut window, &mut crossing, stop)?;
    Ok(Condition {
        vector,
        level,
        crossing,
        window,
    })
}

/// `TD= FROM= TO= RISE= FALL= CROSS=` in any order, up to the card's end or a word in
/// `stop`.
fn options(
    f: &mut Fields<'_, '_>,
    name: &str,
    window: &mut Window,
    crossing: &mut Option<Crossing>,
    stop: &[&str],
) -> Result<(), Diag> {
    loop {
        f.skip_commas();
        let Some(t) = f.peek() else {
            return Ok(());
        };
        if stop.iter().any(|s| t.is_keyword(s)) {
            return Ok(());
        }
        let Some(key) = f.assign_ahead() else {
            return Err(f.error_at(
                &t,
                format!(
                    "unexpected '{}' in .meas {name} (expected TD=, FROM=, TO=, RISE=, FALL= \
                     or CROSS=)",
                    t.display()
                ),
            ));
        };
        let lower = key.text.to_ascii_lowercase();
        let kind = match lower.as_str() {
            "rise" => Some(CrossKind::Rise),
            "fall" => Some(CrossKind::Fall),
            "cross" => Some(CrossKind::Cross),
            _ => None,
        };
        f.next();
        f.next();
        let what = format_args!("expected a value after {}= in .meas {name}", key.text);
        if let Some(kind) = kind {
            if crossing.is_some() {
                return Err(f.error_at(
                    &key,
                    format!("more than one of RISE=, FALL=, CROSS= in .meas {name}"),
                ));
            }
            let count = match f.peek() {
                Some(t) if t.is_keyword("last") => {
                    f.next();
                    None
                }
                _ => Some(f.value(what, Unit::Other)?),
            };
            *crossing = Some(Crossing { kind, count });
            continue;
        }
        let slot = match lower.as_str() {
            "td" => &mut window.td,
            "from" => &mut window.from,
            "to" => &mut window.to,
            _ => {
                return Err(f.error_at(
                    &key,
                    format!("unknown parameter '{}' in .meas {name}", key.text),
                ))
            }
        };
        if slot.is_some() {
            return Err(f.error_at(&key, format!("'{}=' given twice in .meas {name}", key.text)));
        }
        *slot = Some(f.value(what, Unit::Other)?);
    }
}

/// `func(arg[,arg])`.
fn vector(f: &mut Fields<'_, '_>, name: &str) -> Result<MeasVector, Diag> {
    let head = f.word(format_args!(
        "expected a vector (e.g. v(out), i(v1)) in .meas {name}"
    ))?;
    let span = Span {
        file: f.span().file,
        line: head.line,
        col: head.col,
    };
    if !f.eat_punct('(') {
        return Err(f.error_at(
            &head,
            format!(
                "expected a vector such as v(out) or i(v1) in .meas {name}, found '{}'",
                head.text
            ),
        ));
    }
    let mut args = Vec::new();
    loop {
        f.skip_commas();
        match f.next() {
            Some(t) if t.is_punct(')') => break,
            Some(t) if t.is_word() => args.push(t.text.to_ascii_lowercase()),
            Some(t) if head.text.eq_ignore_ascii_case("par") => {
                return Err(f.error_at(
                    &t,
                    format!("a par('…') expression in .meas {name} is not supported"),
                ))
            }
            Some(t) => {
                return Err(f.error_at(
                    &t,
                    format!("unexpected '{}' in vector {}(…)", t.display(), head.text),
                ))
            }
            None => return Err(f.error_at(&head, format!("unclosed '(' in {}(…)", head.text))),
        }
    }
    if args.is_empty() || args.len() > 2 {
        return Err(f.error_at(
            &head,
            format!("{}(…) takes one or two names in .meas {name}", head.text),
        ));
    }
    Ok(MeasVector {
        func: head.text.to_ascii_lowercase(),
        args,
        span,
    })
}

fn window_tokens(w: &Window, out: &mut Vec<String>) {
    for (key, v) in [("TD", &w.td), ("FROM", &w.from), ("TO", &w.to)] {
        if let Some(v) = v {
            out.push(format!("{key}={v}"));
        }
    }
}

fn condition_tokens(c: &Condition, out: &mut Vec<String>, level_key: Option<&str>) {
    match (&c.level, level_key) {
        (Level::Value(v), Some(key)) => {
            out.push(c.vector.to_string());
            out.push(format!("{key}={v}"));
        }
        (Level::Value(v), None) => out.push(format!("{}={v}", c.vector)),
        (Level::Vector(v), _) => out.push(format!("{}={v}", c.vector)),
    }
    window_tokens(&c.window, out);
    if let Some(x) = &c.crossing {
        let key = match x.kind {
            CrossKind::Rise => "RISE",
            CrossKind::Fall => "FALL",
            CrossKind::Cross => "CROSS",
        };
        match &x.count {
            Some(n) => out.push(format!("{key}={n}")),
            None => out.push(format!("{key}=LAST")),
        }
    }
}

fn point_tokens(p: &Point, out: &mut Vec<String>) {
    match p {
        Point::At(v) => out.push(format!("AT={v}")),
        Point::When(c) => {
            out.push("WHEN".into());
            condition_tokens(c, out, None);
        }
    }
}

fn edge_tokens(e: &Edge, out: &mut Vec<String>) {
    match e {
        Edge::At(v) => out.push(format!("AT={v}")),
        Edge::Cross(c) => condition_tokens(c, out, Some("VAL")),
    }
}

impl MeasCard {
    /// The card's fields as `emit` prints them.
    pub fn tokens(&self) -> Vec<String> {
        let mut t = vec![
            ".meas".to_string(),
            self.analysis.keyword().to_string(),
            self.name.clone(),
        ];
        match &self.kind {
            MeasKind::Stat {
                func,
                vector,
                window,
            } => {
                t.push(func.keyword().to_ascii_uppercase());
                t.push(vector.to_string());
                window_tokens(window, &mut t);
            }
            MeasKind::Find { vector, point } | MeasKind::Deriv { vector, point } => {
                let head = match &self.kind {
                    MeasKind::Find { .. } => "FIND",
                    _ => "DERIV",
                };
                t.push(head.into());
                t.push(vector.to_string());
                point_tokens(point, &mut t);
            }
            MeasKind::When(c) => {
                t.push("WHEN".into());
                condition_tokens(c, &mut t, None);
            }
            MeasKind::TrigTarg { trig, targ } => {
                t.push("TRIG".into());
                edge_tokens(trig, &mut t);
                t.push("TARG".into());
                edge_tokens(targ, &mut t);
            }
            MeasKind::Param(v) => t.push(format!("PARAM={v}")),
        }
        t
    }
}
