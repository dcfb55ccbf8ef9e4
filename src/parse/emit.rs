//! AST → SPICE text (`Display` for [`Deck`], [`Item`], [`Value`], [`Expr`]).
//!
//! The output is standard SPICE that ngspice 39.3 and our parser read identically: the title
//! on line 1, one card per item, `*text` for comments, `.end` last. Numbers are printed in
//! Rust's shortest round-trip form (plain decimal for 1e-3 ≤ |x| < 1e6, `1.887e-4` style
//! otherwise), so re-parsing yields the identical `f64` and no SPICE suffix is ever produced.
//! Cards longer than [`MAX_LINE`] columns are wrapped at token boundaries onto `+`
//! continuation lines (ngspice joins them with a space, so a wrapped `PWL(...)` list reads
//! the same). A comment whose text has line breaks is printed as one `*` line per line.

use super::ast::{
    AcSpacing, BinOp, ControlledOutput, DcCard, DcTarget, Deck, Element, ElementKind, Expr,
    IcEntry, Item, ModelDef, OptionValue, ParamAssign, SourceSpec, SubcktDef, TranCard,
    TranFunction, UnaryOp, Value,
};
use std::fmt;

/// Wrap cards longer than this many columns.
pub const MAX_LINE: usize = 100;

/// A number in a form that re-parses to the same `f64` and carries no SPICE suffix.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".to_string()
    } else if (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(x) => f.write_str(&number(*x)),
            Value::Expr(e) => write!(f, "{{{e}}}"),
        }
    }
}

impl fmt::Display for Expr {
    /// Every operation parenthesised, so precedence never needs re-deriving (and the two
    /// grammars, B source and `.param`, read it alike); a negation is `(-x)` too, since
    /// ngspice's `.param` evaluator refuses `-` right after another operator (`3*-(2)`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Number(x) => f.write_str(&number(*x)),
            Expr::Name(p) => f.write_str(p),
            Expr::Unary(UnaryOp::Neg, e) => write!(f, "(-{e})"),
            Expr::Unary(UnaryOp::Not, e) => write!(f, "(!{e})"),
            Expr::Binary(op, a, b) => {
                let op = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                    BinOp::Eq => "==",
                    BinOp::Ne => "!=",
                    BinOp::Lt => "<",
                    BinOp::Le => "<=",
                    BinOp::Gt => ">",
                    BinOp::Ge => ">=",
                    BinOp::And => "&&",
                    BinOp::Or => "||",
                };
                write!(f, "({a}{op}{b})")
            }
            Expr::Ternary(c, a, b) => write!(f, "({c}?{a}:{b})"),
            Expr::Call { name, args, .. } => {
                write!(f, "{name}(")?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(",")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
            Expr::Voltage { pos, neg: None, .. } => write!(f, "v({pos})"),
            Expr::Voltage {
                pos, neg: Some(n), ..
            } => write!(f, "v({pos},{n})"),
            Expr::Current { source, .. } => write!(f, "i({source})"),
        }
    }
}

fn assign(p: &ParamAssign) -> String {
    format!("{}={}", p.name, p.value)
}

/// Tokens of an element card.
fn element_tokens(e: &Element) -> Vec<String> {
    let mut t = vec![e.name.clone()];
    match &e.kind {
        ElementKind::Resistor { nodes, value } => {
            t.extend(nodes.iter().cloned());
            t.push(value.to_string());
        }
        ElementKind::Capacitor { nodes, value, ic }
        | ElementKind::Inductor { nodes, value, ic } => {
            t.extend(nodes.iter().cloned());
            t.push(value.to_string());
            if let Some(ic) = ic {
                t.push(format!("ic={ic}"));
            }
        }
        ElementKind::Diode {
            nodes,
            model,
            area,
            off,
            ic,
        } => {
            t.extend(nodes.iter().cloned());
            t.push(model.clone());
            if let Some(a) = area {
                t.push(a.to_string());
            }
            if *off {
                t.push("off".into());
            }
            if let Some(ic) = ic {
                t.push(format!("ic={ic}"));
            }
        }
        ElementKind::CodeModel { nodes, model } => {
            t.extend(nodes.iter().cloned());
            t.push(model.clone());
        }
        ElementKind::VSource { nodes, source } | ElementKind::ISource { nodes, source } => {
            t.extend(nodes.iter().cloned());
            t.extend(source_tokens(source));
        }
        ElementKind::SubcktCall {
            nodes,
            subckt,
            params,
        } => {
            t.extend(nodes.iter().cloned());
            t.push(subckt.clone());
            t.extend(params.iter().map(assign));
        }
        ElementKind::VoltageControlled {
            nodes,
            control,
            gain,
            ..
        } => {
            t.extend(nodes.iter().cloned());
            t.extend(control.iter().cloned());
            t.push(gain.to_string());
        }
        ElementKind::CurrentControlled {
            nodes,
            source,
            gain,
            ..
        } => {
            t.extend(nodes.iter().cloned());
            t.push(source.clone());
            t.push(gain.to_string());
        }
        ElementKind::Behavioural {
            output,
            nodes,
            expr,
        } => {
            t.extend(nodes.iter().cloned());
            // E and G cards take the VALUE form (their output is given by the letter).
            let value_form = e.name.starts_with(['E', 'e', 'G', 'g']);
            let key = match (value_form, output) {
                (true, _) => "VALUE",
                (false, ControlledOutput::Voltage) => "V",
                (false, ControlledOutput::Current) => "I",
            };
            t.push(format!("{key}={{{expr}}}"));
        }
    }
    t
}

/// `FUNC(` + values + `)`, as tokens: the first value shares the `FUNC(` token and the
/// last carries `)`, so wrapping never leaves a lone parenthesis.
fn function_tokens(name: &str, values: Vec<String>) -> Vec<String> {
    if values.is_empty() {
        return vec![format!("{name}()")];
    }
    let last = values.len() - 1;
    values
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            let open = if i == 0 {
                format!("{name}(")
            } else {
                String::new()
            };
            let close = if i == last { ")" } else { "" };
            format!("{open}{v}{close}")
        })
        .collect()
}

fn source_tokens(s: &SourceSpec) -> Vec<String> {
    let mut t = Vec::new();
    if let Some(dc) = &s.dc {
        t.push("DC".into());
        t.push(dc.to_string());
    }
    if let Some(ac) = &s.ac {
        t.push("AC".into());
        t.push(ac.magnitude.to_string());
        if let Some(phase) = &ac.phase {
            t.push(phase.to_string());
        }
    }
    match &s.transient {
        None => {}
        Some(TranFunction::Pulse(v)) => t.extend(function_tokens(
            "PULSE",
            v.iter().map(Value::to_string).collect(),
        )),
        Some(TranFunction::Sin(v)) => t.extend(function_tokens(
            "SIN",
            v.iter().map(Value::to_string).collect(),
        )),
        Some(TranFunction::Pwl {
            points,
            repeat,
            delay,
        }) => {
            // Keep each (t, v) pair on one line.
            let pairs = points.iter().map(|(a, b)| format!("{a} {b}")).collect();
            t.extend(function_tokens("PWL", pairs));
            if let Some(r) = repeat {
                t.push(format!("r={r}"));
            }
            if let Some(d) = delay {
                t.push(format!("td={d}"));
            }
        }
    }
    t
}

fn model_tokens(m: &ModelDef) -> Vec<String> {
    let mut t = vec![".model".to_string(), m.name.clone()];
    t.extend(function_tokens(
        &m.kind,
        m.params.iter().map(assign).collect(),
    ));
    t
}

fn tran_tokens(c: &TranCard) -> Vec<String> {
    let mut t = vec![
        ".tran".to_string(),
        c.tstep.to_string(),
        c.tstop.to_string(),
    ];
    match (&c.tstart, &c.tmax) {
        (Some(s), Some(m)) => t.extend([s.to_string(), m.to_string()]),
        (Some(s), None) => t.push(s.to_string()),
        // TMAX needs a TSTART before it.
        (None, Some(m)) => t.extend(["0".to_string(), m.to_string()]),
        (None, None) => {}
    }
    if c.uic {
        t.push("uic".into());
    }
    t
}

fn ic_token(e: &IcEntry) -> String {
    format!("v({})={}", e.node, e.value)
}

/// Join tokens into lines of at most [`MAX_LINE`] columns (a single longer token stays whole).
fn write_wrapped(f: &mut fmt::Formatter<'_>, tokens: &[String]) -> fmt::Result {
    let mut line = String::new();
    for tok in tokens {
        if !line.is_empty() && line.len() + 1 + tok.len() > MAX_LINE {
            writeln!(f, "{line}")?;
            line = format!("+ {tok}");
        } else {
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(tok);
        }
    }
    writeln!(f, "{line}")
}

fn dc_tokens(card: &DcCard) -> Vec<String> {
    let mut t = vec![".dc".to_string()];
    for s in &card.sweeps {
        match &s.target {
            DcTarget::Source(name) => t.push(name.clone()),
            DcTarget::Param(name) => t.extend(["param".to_string(), name.clone()]),
            DcTarget::Temp => t.push("temp".into()),
        }
        t.extend([&s.start, &s.stop, &s.step].map(Value::to_string));
    }
    t
}

fn write_subckt(f: &mut fmt::Formatter<'_>, s: &SubcktDef) -> fmt::Result {
    let mut t = vec![".subckt".to_string(), s.name.clone()];
    t.extend(s.ports.iter().cloned());
    t.extend(s.params.iter().map(assign));
    write_wrapped(f, &t)?;
    for item in &s.items {
        write!(f, "{item}")?;
    }
    writeln!(f, ".ends {}", s.name)
}

impl fmt::Display for Item {
    /// One card, newline-terminated (several lines when wrapped).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Item::Comment(text) => {
                for line in text.split('\n') {
                    writeln!(f, "*{line}")?;
                }
                Ok(())
            }
            Item::Element(e) => write_wrapped(f, &element_tokens(e)),
            Item::Model(m) => write_wrapped(f, &model_tokens(m)),
            Item::Subckt(s) => write_subckt(f, s),
            Item::Param(list, _) => {
                let mut t = vec![".param".to_string()];
                t.extend(list.iter().map(assign));
                write_wrapped(f, &t)
            }
            Item::Tran(c) => write_wrapped(f, &tran_tokens(c)),
            Item::Ic(list, _) => {
                let mut t = vec![".ic".to_string()];
                t.extend(list.iter().map(ic_token));
                write_wrapped(f, &t)
            }
            Item::Options(list, _) => {
                let mut t = vec![".options".to_string()];
                t.extend(list.iter().map(|o| match &o.value {
                    OptionValue::Flag => o.name.clone(),
                    OptionValue::Number(v) => format!("{}={v}", o.name),
                    OptionValue::Word(w) => format!("{}={w}", o.name),
                }));
                write_wrapped(f, &t)
            }
            Item::Op(_) => writeln!(f, ".op"),
            Item::Save(list, _) => {
                let mut t = vec![".save".to_string()];
                t.extend(list.iter().cloned());
                write_wrapped(f, &t)
            }
            Item::Print {
                analysis, vectors, ..
            } => {
                let mut t = vec![".print".to_string(), analysis.clone()];
                t.extend(vectors.iter().cloned());
                write_wrapped(f, &t)
            }
            Item::Func(def) => {
                writeln!(
                    f,
                    ".func {}({}) {{{}}}",
                    def.name,
                    def.params.join(", "),
                    def.body
                )
            }
            Item::Global(nodes, _) => {
                let mut t = vec![".global".to_string()];
                t.extend(nodes.iter().cloned());
                write_wrapped(f, &t)
            }
            Item::If(c) => {
                for (i, (condition, items)) in c.branches.iter().enumerate() {
                    match (i, condition) {
                        (0, Some(v)) => writeln!(f, ".if ({v})")?,
                        (_, Some(v)) => writeln!(f, ".elseif ({v})")?,
                        (_, None) => writeln!(f, ".else")?,
                    }
                    for item in items {
                        write!(f, "{item}")?;
                    }
                }
                writeln!(f, ".endif")
            }
            Item::Dc(card) => write_wrapped(f, &dc_tokens(card)),
            Item::Ac(card) => {
                let spacing = match card.spacing {
                    AcSpacing::Dec => "dec",
                    AcSpacing::Oct => "oct",
                    AcSpacing::Lin => "lin",
                };
                let t = [".ac", spacing].map(String::from).into_iter();
                let values = [&card.points, &card.fstart, &card.fstop].map(Value::to_string);
                write_wrapped(f, &t.chain(values).collect::<Vec<_>>())
            }
            Item::Meas(card) => write_wrapped(f, &card.tokens()),
        }
    }
}

impl fmt::Display for Deck {
    /// Title line, every item, then `.end`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.title.replace('\n', " "))?;
        for item in &self.items {
            write!(f, "{item}")?;
        }
        writeln!(f, ".end")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::ast::Span;

    #[test]
    fn numbers_round_trip_exactly_without_suffixes() {
        for x in [
            1.887e-4, 0.05742, 120.0, 1e-6, 1e6, -0.142857, 3.0e-12, 0.8, 7.2,
        ] {
            let s = number(x);
            assert_eq!(s.parse::<f64>().ok(), Some(x), "{s}");
            assert!(!s.contains(['m', 'M', 'k', 'u', 'n', 'p', 'f']), "{s}");
        }
        assert_eq!(number(1.887e-4), "1.887e-4");
        assert_eq!(number(120.0), "120");
        assert_eq!(number(0.0), "0");
    }

    #[test]
    fn long_pwl_wraps_with_continuation_lines_keeping_pairs_together() {
        let points = (0..60)
            .map(|i| {
                (
                    Value::Number(i as f64 * 0.01),
                    Value::Number(100.0 + i as f64),
                )
            })
            .collect();
        let item = Item::Element(Element {
            name: "Vlv".into(),
            kind: ElementKind::VSource {
                nodes: ["lv".into(), "0".into()],
                source: Box::new(SourceSpec {
                    ac: None,
                    dc: None,
                    transient: Some(TranFunction::Pwl {
                        points,
                        repeat: Some(Value::Number(0.0)),
                        delay: None,
                    }),
                }),
            },
            span: Span::default(),
        });
        let text = item.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 1);
        assert!(lines[0].starts_with("Vlv lv 0 PWL(0 100 "));
        assert!(lines[1..].iter().all(|l| l.starts_with("+ ")));
        assert!(lines.iter().all(|l| l.len() <= MAX_LINE));
        assert!(text.trim_end().ends_with("0.59 159) r=0"));
        // Every pair survives intact: joining the lines gives back all 120 numbers in order.
        let joined: String = lines
            .iter()
            .map(|l| l.trim_start_matches("+ "))
            .collect::<Vec<_>>()
            .join(" ");
        let inner = joined.split_once("PWL(").map(|x| x.1).unwrap_or("");
        let inner = inner.split_once(')').map(|x| x.0).unwrap_or("");
        let nums: Vec<f64> = inner
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        assert_eq!(nums.len(), 120);
        assert_eq!(nums[119], 159.0);
    }

    #[test]
    fn cards_print_in_spice_syntax() {
        let model = Item::Model(ModelDef {
            name: "valve".into(),
            kind: "D".into(),
            params: vec![ParamAssign {
                name: "is".into(),
                value: Value::Number(1e-6),
            }],
            span: Span::default(),
        });
        assert_eq!(model.to_string(), ".model valve D(is=1e-6)\n");
        let tran = Item::Tran(TranCard {
            tstep: Value::Number(1e-3),
            tstop: Value::Number(8.0),
            tstart: None,
            tmax: Some(Value::Number(1e-3)),
            uic: true,
            span: Span::default(),
        });
        assert_eq!(tran.to_string(), ".tran 0.001 8 0 0.001 uic\n");
        let expr = Value::expr(Expr::Binary(
            BinOp::Mul,
            Box::new(Expr::Name("a".into())),
            Box::new(Expr::Unary(UnaryOp::Neg, Box::new(Expr::Number(2.0)))),
        ));
        assert_eq!(expr.to_string(), "{(a*(-2))}");
        assert_eq!(Item::Comment(" hi".into()).to_string(), "* hi\n");
    }
}
