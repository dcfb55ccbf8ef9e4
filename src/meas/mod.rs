//! `.meas` cards: checked at elaboration ([`elaborate`]: every vector names a node or a
//! branch the analysis writes, every value evaluated), computed over the plot of their
//! analysis ([`evaluate`], with the algorithms of [`series`]), printed as ngspice prints
//! them ([`MeasResult::line`]) and written as JSON ([`to_json`]).
//!
//! A measure that cannot be computed (a crossing that never happens, a point outside the
//! plot, a `PARAM=` over a failed measure) is a failed result, as in ngspice: it is reported
//! and does not change the exit code.
//!
//! Vectors: `v(n)`, `v(a,b)` (= `v(a) − v(b)`), `i(source)`; in an `ac` measure a complex
//! value is read as ngspice reads it — `v(…)`/`i(…)` its real part, `vm` the magnitude,
//! `vdb` 20·log10 of it, `vp` the phase in degrees, `vr`/`vi` the real/imaginary part
//! (`im`, `idb`, `ip`, `ir`, `ii` the same for currents).

pub mod series;

use crate::output::Waveforms;
use crate::parse::ast::{Expr, Value};
use crate::parse::measure::{
    self as card, CrossKind, Crossing, Level as CardLevel, MeasAnalysis, MeasCard, MeasKind,
    StatFunc,
};
use series::{Against, Count, Domain, Window};

/// How a complex sample is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Real,
    Imag,
    Magnitude,
    Decibel,
    /// Radians, as ngspice's `vp()` (its `units` default).
    Phase,
}

/// A measured vector: the output vector(s) it reads and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Vector {
    /// As written, for messages.
    pub text: String,
    /// Output vector names (`v(a)`, `i(v1)`): the value is `pos − neg`.
    pub pos: String,
    pub neg: Option<String>,
    pub part: Part,
}

/// A crossing: the vector, its level, which crossing, the window.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub vector: Vector,
    pub level: Level,
    pub count: Count,
    pub window: Window,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Level {
    Value(f64),
    Vector(Vector),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Edge {
    At(f64),
    Cross(Condition),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Point {
    At(f64),
    When(Condition),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Stat {
        func: StatFunc,
        vector: Vector,
        window: Window,
    },
    Find {
        vector: Vector,
        point: Point,
    },
    Deriv {
        vector: Vector,
        point: Point,
    },
    When(Condition),
    TrigTarg {
        trig: Edge,
        targ: Edge,
    },
    /// An expression over earlier measures, with the `.param` values it reads.
    Param {
        expr: Expr,
        params: Vec<(String, f64)>,
    },
}

/// One checked `.meas` card.
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    pub name: String,
    pub analysis: MeasAnalysis,
    pub kind: Kind,
    /// `file:line:col` of the card.
    pub location: String,
}

impl Measure {
    pub fn domain(&self) -> Domain {
        domain(self.analysis)
    }
}

fn domain(analysis: MeasAnalysis) -> Domain {
    match analysis {
        MeasAnalysis::Tran => Domain::Tran,
        MeasAnalysis::Ac => Domain::Ac,
        MeasAnalysis::Dc => Domain::Dc,
    }
}

/// What checking a card needs to know of the circuit.
pub struct Names<'a> {
    pub node: &'a dyn Fn(&str) -> bool,
    pub branch: &'a dyn Fn(&str) -> bool,
    /// A `.param`'s value.
    pub param: &'a dyn Fn(&str) -> Option<f64>,
    pub eval: &'a dyn Fn(&Value) -> Result<f64, String>,
}

/// An error at a place of the card (`file:line:col` is the caller's).
pub type CardError = (crate::parse::ast::Span, String);

/// Check a card and evaluate its values; `earlier` are the names of the measures before it.
pub fn elaborate(
    c: &MeasCard,
    names: &Names,
    earlier: &[String],
    location: String,
) -> Result<Measure, CardError> {
    let domain = domain(c.analysis);
    let at = |m: String| (c.span, m);
    let value = |v: &Value, what: &str| {
        (names.eval)(v).map_err(|e| at(format!(".meas {}: {what}: {e}", c.name)))
    };
    let vector = |v: &card::MeasVector| self::vector(v, c, names);
    let window = |w: &card::Window| -> Result<Window, CardError> {
        let mut out = Window::default_for(domain);
        if let Some(v) = &w.td {
            out.td = value(v, "TD")?;
        }
        if let Some(v) = &w.from {
            out.from = value(v, "FROM")?;
        }
        if let Some(v) = &w.to {
            out.to = value(v, "TO")?;
        }
        if domain == Domain::Dc && out.to < out.from {
            std::mem::swap(&mut out.from, &mut out.to);
        }
        Ok(out)
    };
    let condition = |k: &card::Condition| -> Result<Condition, CardError> {
        Ok(Condition {
            vector: vector(&k.vector)?,
            level: match &k.level {
                CardLevel::Value(v) => Level::Value(value(v, "the level")?),
                CardLevel::Vector(v) => Level::Vector(vector(v)?),
            },
            count: match &k.crossing {
                None => Count::default(),
                Some(x) => count(x, &value)?,
            },
            window: window(&k.window)?,
        })
    };
    let point = |p: &card::Point| -> Result<Point, CardError> {
        Ok(match p {
            card::Point::At(v) => Point::At(value(v, "AT")?),
            card::Point::When(k) => Point::When(condition(k)?),
        })
    };
    let edge = |e: &card::Edge| -> Result<Edge, CardError> {
        Ok(match e {
            card::Edge::At(v) => Edge::At(value(v, "AT")?),
            card::Edge::Cross(k) => Edge::Cross(condition(k)?),
        })
    };
    let kind = match &c.kind {
        MeasKind::Stat {
            func,
            vector: v,
            window: w,
        } => Kind::Stat {
            func: *func,
            vector: vector(v)?,
            window: window(w)?,
        },
        MeasKind::Find {
            vector: v,
            point: p,
        } => Kind::Find {
            vector: vector(v)?,
            point: point(p)?,
        },
        MeasKind::Deriv {
            vector: v,
            point: p,
        } => Kind::Deriv {
            vector: vector(v)?,
            point: point(p)?,
        },
        MeasKind::When(k) => Kind::When(condition(k)?),
        MeasKind::TrigTarg { trig, targ } => {
            let (mut trig, mut targ) = (edge(trig)?, edge(targ)?);
            propagate_from(&mut trig, &mut targ);
            Kind::TrigTarg { trig, targ }
        }
        MeasKind::Param(v) => param(c, v, names, earlier)?,
    };
    Ok(Measure {
        name: c.name.clone(),
        analysis: c.analysis,
        kind,
        location,
    })
}

/// ngspice: a FROM= given on one of TRIG and TARG only applies to both.
fn propagate_from(trig: &mut Edge, targ: &mut Edge) {
    if let (Edge::Cross(a), Edge::Cross(b)) = (trig, targ) {
        if a.window.from != 0.0 && b.window.from == 0.0 {
            b.window.from = a.window.from;
        } else if b.window.from != 0.0 && a.window.from == 0.0 {
            a.window.from = b.window.from;
        }
    }
}

fn count(
    x: &Crossing,
    value: &dyn Fn(&Value, &str) -> Result<f64, CardError>,
) -> Result<Count, CardError> {
    let n = match &x.count {
        None => series::LAST,
        Some(v) => (value(v, "the crossing count")? + 0.5).floor() as i64,
    };
    let mut c = Count::default();
    match x.kind {
        CrossKind::Rise => c.rise = n,
        CrossKind::Fall => c.fall = n,
        CrossKind::Cross => c.cross = n,
    }
    Ok(c)
}

fn vector(v: &card::MeasVector, c: &MeasCard, names: &Names) -> Result<Vector, CardError> {
    let at = |m: String| (v.span, m);
    let (prefix, part) = match v.func.as_str() {
        "v" => ('v', Part::Real),
        "i" => ('i', Part::Real),
        f if c.analysis == MeasAnalysis::Ac && f.len() >= 2 && f.is_char_boundary(1) => {
            let part = match &f[1..] {
                "m" => Part::Magnitude,
                "db" => Part::Decibel,
                "p" => Part::Phase,
                "r" => Part::Real,
                "i" => Part::Imag,
                _ => return Err(at(unknown_function(v))),
            };
            match f.as_bytes()[0] {
                b'v' => ('v', part),
                b'i' => ('i', part),
                _ => return Err(at(unknown_function(v))),
            }
        }
        _ => return Err(at(unknown_function(v))),
    };
    let check = |name: &str| -> Result<String, CardError> {
        let known = match prefix {
            'v' => (names.node)(name),
            _ => (names.branch)(name),
        };
        match known {
            true => Ok(format!("{prefix}({name})")),
            false => Err(at(format!(
                ".meas {}: no such vector {v}: {} '{name}' is not in the circuit",
                c.name,
                if prefix == 'v' {
                    "node"
                } else {
                    "branch-current element"
                }
            ))),
        }
    };
    if prefix == 'i' && v.args.len() > 1 {
        return Err(at(format!("{v}: i(…) takes one element name")));
    }
    let pos = check(&v.args[0])?;
    let neg = v.args.get(1).map(|n| check(n)).transpose()?;
    Ok(Vector {
        text: v.to_string(),
        pos,
        neg,
        part,
    })
}

fn unknown_function(v: &card::MeasVector) -> String {
    format!(
        "unknown vector function '{}' in {v} (v(…) and i(…); in an ac measure also vm, vdb, \
         vp, vr, vi)",
        v.func
    )
}

/// Every name an expression reads.
fn names_in(e: &Expr, out: &mut Vec<String>) {
    match e {
        Expr::Name(n) => out.push(n.to_ascii_lowercase()),
        Expr::Number(_) | Expr::Voltage { .. } | Expr::Current { .. } => {}
        Expr::Unary(_, a) => names_in(a, out),
        Expr::Binary(_, a, b) => {
            names_in(a, out);
            names_in(b, out);
        }
        Expr::Ternary(a, b, c) => {
            names_in(a, out);
            names_in(b, out);
            names_in(c, out);
        }
        Expr::Call { args, .. } => args.iter().for_each(|a| names_in(a, out)),
    }
}

fn param(c: &MeasCard, v: &Value, names: &Names, earlier: &[String]) -> Result<Kind, CardError> {
    let expr = match v {
        Value::Number(x) => Expr::Number(*x),
        Value::Expr(e) => (**e).clone(),
    };
    let mut used = Vec::new();
    names_in(&expr, &mut used);
    let mut params = Vec::new();
    for name in used {
        if earlier.contains(&name) {
            continue;
        }
        if let Some(value) = (names.param)(&name) {
            params.push((name, value));
        }
    }
    // Compile once now, every measure at 0, to report unknown names and functions here.
    let lookup = |n: &str| {
        let n = n.to_ascii_lowercase();
        match earlier.contains(&n) {
            true => Some(0.0),
            false => params.iter().find(|(p, _)| *p == n).map(|(_, v)| *v),
        }
    };
    crate::expr::compile(&expr, &crate::expr::Context::param(&lookup)).map_err(|e| {
        (
            c.span,
            format!(
                ".meas {} PARAM=: {} (names an earlier measure or a .param)",
                c.name, e.message
            ),
        )
    })?;
    Ok(Kind::Param { expr, params })
}

/// One measure's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasResult {
    pub name: String,
    pub analysis: MeasAnalysis,
    /// `None`: the measure failed.
    pub value: Option<f64>,
    /// What ngspice prints beside the value (`at`, `from`, `to`, `targ`, `trig`, `with`).
    pub extra: Vec<(&'static str, f64)>,
    /// Why it failed.
    pub failure: Option<String>,
    style: Style,
}

/// How ngspice 39.3 prints each kind: `%e` (6 decimals) or its measure precision (5
/// decimals, `NGSPICE_MEAS_PRECISION`), with two or three blanks after the `=`; a `PARAM=`
/// result with two blanks and 5 decimals (measured: `twice               =  3.41793e+00`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Style {
    Plain,
    Precise,
    Param,
}

impl MeasResult {
    fn failed(m: &Measure, why: impl Into<String>) -> Self {
        MeasResult {
            name: m.name.clone(),
            analysis: m.analysis,
            value: None,
            extra: Vec::new(),
            failure: Some(why.into()),
            style: Style::Plain,
        }
    }

    /// The line ngspice prints for it (`name = value …`, or `name = failed`).
    pub fn line(&self) -> String {
        use crate::output::cformat::format_c_e;
        let Some(value) = self.value else {
            return format!("{:<20}=   failed", self.name);
        };
        let (digits, gap) = match self.style {
            Style::Plain => (6, "  "),
            Style::Precise => (5, "   "),
            Style::Param => (5, "  "),
        };
        let mut line = format!("{:<20}={gap}{}", self.name, format_c_e(value, digits));
        for (key, v) in &self.extra {
            let digits = if self.style == Style::Plain { 6 } else { 5 };
            line.push_str(&format!(" {key}=  {}", format_c_e(*v, digits)));
        }
        line
    }
}

/// A plot's vector `v`, read as its part says.
fn samples(plot: &Waveforms, v: &Vector) -> Option<Vec<f64>> {
    let column = |name: &str| plot.find(name);
    let p = column(&v.pos)?;
    let n = v.neg.as_deref().map(column);
    if n.is_some_and(|n| n.is_none()) {
        return None;
    }
    let n = n.flatten();
    let re = |k: usize, i: usize| plot.data[k][i];
    let im = |k: usize, i: usize| plot.imag.get(k).map_or(0.0, |c| c[i]);
    let out = (0..plot.len())
        .map(|i| {
            let (mut a, mut b) = (re(p, i), im(p, i));
            if let Some(n) = n {
                a -= re(n, i);
                b -= im(n, i);
            }
            match v.part {
                Part::Real => a,
                Part::Imag => b,
                Part::Magnitude => a.hypot(b),
                Part::Decibel => 20.0 * a.hypot(b).log10(),
                Part::Phase => b.atan2(a),
            }
        })
        .collect();
    Some(out)
}

/// The plot's scale (its real part).
fn scale(plot: &Waveforms) -> &[f64] {
    plot.data.first().map_or(&[], Vec::as_slice)
}

/// Compute every measure of `analysis` over `plot`, in order; `done` holds the results of
/// earlier measures (of any analysis), which `PARAM=` reads; the new results are appended.
pub fn evaluate(
    measures: &[Measure],
    analysis: MeasAnalysis,
    plot: &Waveforms,
    done: &mut Vec<MeasResult>,
) {
    for m in measures.iter().filter(|m| m.analysis == analysis) {
        let result = one(m, plot, done);
        done.push(result);
    }
}

fn one(m: &Measure, plot: &Waveforms, done: &[MeasResult]) -> MeasResult {
    let d = m.domain();
    let x = scale(plot);
    let read = |v: &Vector| samples(plot, v).ok_or(format!("no such vector {}", v.text));
    let ok = |value: f64, extra: Vec<(&'static str, f64)>, style: Style| MeasResult {
        name: m.name.clone(),
        analysis: m.analysis,
        value: Some(value),
        extra,
        failure: None,
        style,
    };
    let out_of_interval = || MeasResult::failed(m, "out of interval");
    let crossing = |c: &Condition| -> Result<Option<f64>, String> {
        let y = read(&c.vector)?;
        let level_samples;
        let level = match &c.level {
            Level::Value(v) => Against::Value(*v),
            Level::Vector(v) => {
                level_samples = read(v)?;
                Against::Series(&level_samples)
            }
        };
        Ok(series::when(d, x, &y, level, c.count, c.window))
    };
    let located = |p: &Point| -> Result<Option<f64>, String> {
        match p {
            Point::At(at) => Ok(Some(*at)),
            Point::When(c) => crossing(c),
        }
    };
    let run = || -> Result<MeasResult, String> {
        Ok(match &m.kind {
            Kind::Stat {
                func,
                vector,
                window,
            } => {
                let y = read(vector)?;
                let w = *window;
                let result = match func {
                    StatFunc::Max | StatFunc::Min => {
                        series::extremum(d, x, &y, w, *func == StatFunc::Max)
                            .map(|(v, at)| ok(v, vec![("at", at)], Style::Plain))
                    }
                    StatFunc::MaxAt | StatFunc::MinAt => {
                        series::extremum(d, x, &y, w, *func == StatFunc::MaxAt)
                            .map(|(v, at)| ok(at, vec![("with", v)], Style::Plain))
                    }
                    StatFunc::Avg => series::average(d, x, &y, w)
                        .map(|(v, _, to)| ok(v, vec![("from", w.from), ("to", to)], Style::Plain)),
                    StatFunc::Pp => {
                        let lo = series::extremum(d, x, &y, w, false);
                        let hi = series::extremum(d, x, &y, w, true);
                        lo.zip(hi).map(|((lo, _), (hi, _))| {
                            ok(hi - lo, vec![("from", w.from), ("to", w.to)], Style::Plain)
                        })
                    }
                    StatFunc::Rms | StatFunc::Integ => {
                        series::integral(x, &y, w, *func == StatFunc::Rms).map(|(v, from, to)| {
                            ok(v, vec![("from", from), ("to", to)], Style::Precise)
                        })
                    }
                };
                result.unwrap_or_else(out_of_interval)
            }
            Kind::Find { vector, point } => {
                let y = read(vector)?;
                match located(point)?.and_then(|at| series::at(d, x, &y, at)) {
                    Some(v) => ok(v, Vec::new(), Style::Plain),
                    None => out_of_interval(),
                }
            }
            Kind::Deriv { vector, point } => {
                let y = read(vector)?;
                match located(point)?.and_then(|at| series::slope(d, x, &y, at)) {
                    Some(v) => ok(v, Vec::new(), Style::Plain),
                    None => out_of_interval(),
                }
            }
            Kind::When(c) => match crossing(c)? {
                Some(v) => ok(v, Vec::new(), Style::Precise),
                None => out_of_interval(),
            },
            Kind::TrigTarg { trig, targ } => {
                let edge = |e: &Edge| match e {
                    Edge::At(t) => Ok(Some(*t)),
                    Edge::Cross(c) => crossing(c),
                };
                match (edge(trig)?, edge(targ)?) {
                    (Some(a), Some(b)) => ok(b - a, vec![("targ", b), ("trig", a)], Style::Plain),
                    _ => out_of_interval(),
                }
            }
            Kind::Param { expr, params } => param_value(m, expr, params, done),
        })
    };
    run().unwrap_or_else(|why| MeasResult::failed(m, why))
}

fn param_value(
    m: &Measure,
    expr: &Expr,
    params: &[(String, f64)],
    done: &[MeasResult],
) -> MeasResult {
    let mut failed = None;
    let lookup = |n: &str| {
        let n = n.to_ascii_lowercase();
        if let Some(r) = done.iter().rev().find(|r| r.name == n) {
            return r.value.or(Some(f64::NAN));
        }
        params.iter().find(|(p, _)| *p == n).map(|(_, v)| *v)
    };
    let program = match crate::expr::compile(expr, &crate::expr::Context::param(&lookup)) {
        Ok(p) => p,
        Err(e) => return MeasResult::failed(m, e.message),
    };
    let mut scratch = program.scratch();
    let value = match program.value(&[], 0.0, &mut scratch) {
        Ok(v) if v.is_finite() => Some(v),
        Ok(_) => None,
        Err(e) => {
            failed = Some(format!("{e:?}"));
            None
        }
    };
    match value {
        Some(v) => MeasResult {
            name: m.name.clone(),
            analysis: m.analysis,
            value: Some(v),
            extra: Vec::new(),
            failure: None,
            style: Style::Param,
        },
        None => MeasResult::failed(
            m,
            failed.unwrap_or_else(|| "it reads a measure that failed".to_string()),
        ),
    }
}

/// The results as JSON: `{"measures": [{"name", "analysis", "value" (null when failed),
/// "failed", "reason", and the printed extras}]}`.
pub fn to_json(results: &[MeasResult]) -> String {
    let items: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            let mut o = serde_json::Map::new();
            o.insert("name".into(), r.name.clone().into());
            o.insert("analysis".into(), r.analysis.keyword().into());
            o.insert(
                "value".into(),
                r.value.map_or(serde_json::Value::Null, Into::into),
            );
            o.insert("failed".into(), r.value.is_none().into());
            if let Some(why) = &r.failure {
                o.insert("reason".into(), why.clone().into());
            }
            for (k, v) in &r.extra {
                o.insert((*k).into(), (*v).into());
            }
            serde_json::Value::Object(o)
        })
        .collect();
    let doc = serde_json::json!({ "measures": items });
    serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
}

impl Measure {
    /// The output vectors the measure reads.
    pub fn vectors(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut add = |v: &Vector| {
            out.push(v.pos.clone());
            out.extend(v.neg.clone());
        };
        let condition = |c: &Condition, add: &mut dyn FnMut(&Vector)| {
            add(&c.vector);
            if let Level::Vector(v) = &c.level {
                add(v);
            }
        };
        match &self.kind {
            Kind::Stat { vector, .. } => add(vector),
            Kind::Find { vector, point } | Kind::Deriv { vector, point } => {
                add(vector);
                if let Point::When(c) = point {
                    condition(c, &mut add);
                }
            }
            Kind::When(c) => condition(c, &mut add),
            Kind::TrigTarg { trig, targ } => {
                for e in [trig, targ] {
                    if let Edge::Cross(c) = e {
                        condition(c, &mut add);
                    }
                }
            }
            Kind::Param { .. } => {}
        }
        out
    }
}
