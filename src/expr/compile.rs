//! [`Expr`] → [`Program`]: names resolved (parameters folded to constants), constants folded,
//! control slots assigned, breakpoints in time found, and the stack discipline of the result
//! checked.
//!
//! The walk uses an explicit task stack, so a tree of any height (built by code rather than
//! by the parser, which bounds it) compiles without recursion. Alongside the code it keeps a
//! stack of what each pending value is: a constant not yet emitted, or a value on the run-time
//! stack, and whether that value is affine in time (a·time + b), which is what breakpoints are
//! found from. A constant operation whose value is a domain error is not folded but emitted,
//! so it fails when (and only if) it runs.

use super::func::{Func, Lookup};
use super::math::{Arith, Bin, Dialect, PwlTable};
use super::program::{Control, ControlKind, Op, Program, TimeBreak};
use crate::parse::ast::{BinOp, Expr, Span, UnaryOp};
use std::fmt;

/// What an expression is compiled against.
pub struct Context<'a> {
    pub dialect: Dialect,
    /// The value of a `.param`, given its lowercase name (`None`: not defined).
    pub params: &'a dyn Fn(&str) -> Option<f64>,
    /// The circuit temperature in °C (`temper`).
    pub temperature: f64,
    /// The circuit's gmin: a B source's divisors are guarded by gmin · 1e-20.
    pub gmin: f64,
}

/// ngspice's default temperature, °C.
const DEFAULT_TEMPERATURE: f64 = 27.0;
/// ngspice's default gmin, S.
const DEFAULT_GMIN: f64 = 1e-12;
/// ngspice's divisor guard is gmin times this (`PTfudge_factor`).
const FUDGE_PER_GMIN: f64 = 1e-20;

impl<'a> Context<'a> {
    /// A B-source expression at ngspice's default temperature and gmin.
    pub fn behavioural(params: &'a dyn Fn(&str) -> Option<f64>) -> Self {
        Context {
            dialect: Dialect::Behavioural,
            params,
            temperature: DEFAULT_TEMPERATURE,
            gmin: DEFAULT_GMIN,
        }
    }

    /// A `.param` or `{…}` value expression.
    pub fn param(params: &'a dyn Fn(&str) -> Option<f64>) -> Self {
        Context {
            dialect: Dialect::Param,
            ..Context::behavioural(params)
        }
    }
}

/// Why an expression does not compile.
#[derive(Debug, Clone, PartialEq)]
pub struct CompileError {
    pub message: String,
    /// Where, when the offending part has a position (functions, `v()`, `i()`).
    pub span: Option<Span>,
    /// The lowercase name, when the error is an undefined parameter.
    pub unknown: Option<String>,
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CompileError {}

fn error(message: impl Into<String>, span: Option<Span>) -> CompileError {
    CompileError {
        message: message.into(),
        span,
        unknown: None,
    }
}

/// Compile an expression.
pub fn compile(expr: &Expr, ctx: &Context<'_>) -> Result<Program, CompileError> {
    let arith = Arith {
        dialect: ctx.dialect,
        fudge: match ctx.dialect {
            Dialect::Behavioural => ctx.gmin * FUDGE_PER_GMIN,
            Dialect::Param => 0.0,
        },
    };
    let mut c = Compiler {
        ctx,
        arith,
        code: Vec::new(),
        spans: Vec::new(),
        tables: Vec::new(),
        controls: Vec::new(),
        breaks: Vec::new(),
        values: Vec::new(),
        depth: 0,
        max_depth: 0,
        jumps: Vec::new(),
    };
    c.run(expr)?;
    let Some(top) = c.values.pop() else {
        return Err(error("internal error: expression left no value", None));
    };
    if let Val::Const(x) = top.val {
        c.emit_const(x);
    }
    let stack = c.max_depth.max(1);
    verify(&c.code, stack)?;
    let mut breaks = c.breaks;
    breaks.sort_by(|x, y| match (x, y) {
        (TimeBreak::At(s), TimeBreak::At(t)) => s.total_cmp(t),
        (TimeBreak::At(_), TimeBreak::Every { .. }) => std::cmp::Ordering::Less,
        (TimeBreak::Every { .. }, TimeBreak::At(_)) => std::cmp::Ordering::Greater,
        (
            TimeBreak::Every {
                first: f,
                period: p,
            },
            TimeBreak::Every {
                first: g,
                period: q,
            },
        ) => f.total_cmp(g).then(p.total_cmp(q)),
    });
    breaks.dedup();
    Ok(Program {
        code: c.code,
        spans: c.spans,
        tables: c.tables,
        controls: c.controls,
        breaks,
        stack,
        arith,
    })
}

/// A pending value: a constant not emitted yet, or the top of the run-time stack.
#[derive(Debug, Clone, Copy)]
enum Val {
    Const(f64),
    Dynamic,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    val: Val,
    /// `(a, b)` when the value is a·time + b.
    affine: Option<(f64, f64)>,
}

impl Entry {
    fn constant(x: f64) -> Self {
        Entry {
            val: Val::Const(x),
            affine: Some((0.0, x)),
        }
    }

    fn dynamic(affine: Option<(f64, f64)>) -> Self {
        Entry {
            val: Val::Dynamic,
            affine,
        }
    }

    /// The time-dependent affine form, when the value is one (a ≠ 0).
    fn in_time(&self) -> Option<(f64, f64)> {
        self.affine
            .filter(|&(a, b)| a != 0.0 && a.is_finite() && b.is_finite())
    }
}

enum Task<'e> {
    Visit(&'e Expr),
    Unary(UnaryOp),
    Call(Func, usize, Span),
    Binary(Bin),
    /// The condition is on top: choose or branch.
    Cond {
        then: &'e Expr,
        otherwise: &'e Expr,
    },
    /// The then-branch is on top; `jump` is the condition's `JumpIfZero`.
    Then {
        jump: usize,
    },
    /// The else-branch is on top.
    Else,
    /// The discarded branch of a constant condition is on top: drop it and what it emitted.
    Dead {
        code: usize,
        tables: usize,
        breaks: usize,
    },
}

struct Compiler<'c, 'a> {
    ctx: &'c Context<'a>,
    arith: Arith,
    code: Vec<Op>,
    spans: Vec<Option<Span>>,
    tables: Vec<PwlTable>,
    controls: Vec<Control>,
    breaks: Vec<TimeBreak>,
    values: Vec<Entry>,
    /// Values on the run-time stack now, and at most.
    depth: usize,
    max_depth: usize,
    /// The `Jump`s of open ternaries, innermost last.
    jumps: Vec<usize>,
}

fn bin_of(op: BinOp) -> Bin {
    match op {
        BinOp::Add => Bin::Add,
        BinOp::Sub => Bin::Sub,
        BinOp::Mul => Bin::Mul,
        BinOp::Div => Bin::Div,
        BinOp::Pow => Bin::PowAbs,
        BinOp::Eq => Bin::Eq,
        BinOp::Ne => Bin::Ne,
        BinOp::Lt => Bin::Lt,
        BinOp::Le => Bin::Le,
        BinOp::Gt => Bin::Gt,
        BinOp::Ge => Bin::Ge,
        BinOp::And => Bin::And,
        BinOp::Or => Bin::Or,
    }
}

impl Compiler<'_, '_> {
    fn run(&mut self, expr: &Expr) -> Result<(), CompileError> {
        let mut tasks = vec![Task::Visit(expr)];
        while let Some(task) = tasks.pop() {
            match task {
                Task::Visit(e) => self.visit(e, &mut tasks)?,
                Task::Unary(op) => self.unary(op)?,
                Task::Binary(op) => self.binary(op, None)?,
                Task::Call(f, argc, span) => self.call(f, argc, span)?,
                Task::Cond { then, otherwise } => {
                    let cond = self.pop()?;
                    match cond.val {
                        Val::Const(c) => {
                            let (live, dead) = if c != 0.0 {
                                (then, otherwise)
                            } else {
                                (otherwise, then)
                            };
                            tasks.push(Task::Visit(live));
                            tasks.push(Task::Dead {
                                code: self.code.len(),
                                tables: self.tables.len(),
                                breaks: self.breaks.len(),
                            });
                            tasks.push(Task::Visit(dead));
                        }
                        Val::Dynamic => {
                            self.zero_crossing(cond);
                            let jump = self.code.len();
                            self.emit(Op::JumpIfZero(0), None);
                            tasks.push(Task::Else);
                            tasks.push(Task::Visit(otherwise));
                            tasks.push(Task::Then { jump });
                            tasks.push(Task::Visit(then));
                        }
                    }
                }
                Task::Then { jump } => {
                    self.materialize_top()?;
                    self.pop()?;
                    self.jumps.push(self.code.len());
                    self.emit(Op::Jump(0), None);
                    self.patch(jump)?;
                }
                Task::Else => {
                    self.materialize_top()?;
                    self.pop()?;
                    self.push(Entry::dynamic(None));
                    let jump = self
                        .jumps
                        .pop()
                        .ok_or_else(|| error("internal error: ternary without its jump", None))?;
                    self.patch(jump)?;
                }
                Task::Dead {
                    code,
                    tables,
                    breaks,
                } => {
                    self.pop()?;
                    self.code.truncate(code);
                    self.spans.truncate(code);
                    self.tables.truncate(tables);
                    self.breaks.truncate(breaks);
                }
            }
        }
        Ok(())
    }

    fn visit<'e>(&mut self, e: &'e Expr, tasks: &mut Vec<Task<'e>>) -> Result<(), CompileError> {
        match e {
            Expr::Number(x) => self.push(Entry::constant(*x)),
            Expr::Name(name) => self.name(name)?,
            Expr::Unary(op, inner) => {
                tasks.push(Task::Unary(*op));
                tasks.push(Task::Visit(inner));
            }
            Expr::Binary(op, a, b) => {
                tasks.push(Task::Binary(bin_of(*op)));
                tasks.push(Task::Visit(b));
                tasks.push(Task::Visit(a));
            }
            Expr::Ternary(c, a, b) => {
                tasks.push(Task::Cond {
                    then: a,
                    otherwise: b,
                });
                tasks.push(Task::Visit(c));
            }
            Expr::Call { name, args, span } => {
                let func = match Func::lookup(name) {
                    Lookup::Known(f) => f,
                    Lookup::Unsupported(n) => {
                        return Err(error(
                            format!("function '{n}' is not supported"),
                            Some(*span),
                        ))
                    }
                    Lookup::Unknown => {
                        return Err(error(format!("unknown function '{name}'"), Some(*span)))
                    }
                };
                if !func.accepts(args.len()) {
                    return Err(error(
                        format!(
                            "function '{}' {}, found {}",
                            func.name(),
                            func.arity_text(),
                            args.len()
                        ),
                        Some(*span),
                    ));
                }
                if let (Func::TernaryFcn, [c, a, b]) = (func, args.as_slice()) {
                    tasks.push(Task::Cond {
                        then: a,
                        otherwise: b,
                    });
                    tasks.push(Task::Visit(c));
                    return Ok(());
                }
                tasks.push(Task::Call(func, args.len(), *span));
                for arg in args.iter().rev() {
                    tasks.push(Task::Visit(arg));
                }
            }
            Expr::Voltage { pos, neg, span } => {
                self.probe(ControlKind::Node(pos.clone()), *span)?;
                if let Some(neg) = neg {
                    self.probe(ControlKind::Node(neg.clone()), *span)?;
                    self.binary(Bin::Sub, None)?;
                }
            }
            Expr::Current { source, span } => {
                self.probe(ControlKind::Branch(source.clone()), *span)?;
            }
        }
        Ok(())
    }

    fn name(&mut self, name: &str) -> Result<(), CompileError> {
        let lower = name.to_lowercase();
        let builtin = match (self.ctx.dialect, lower.as_str()) {
            (Dialect::Behavioural, "time") => {
                self.emit(Op::Time, None);
                self.push(Entry::dynamic(Some((1.0, 0.0))));
                return Ok(());
            }
            (Dialect::Behavioural, "temper") => Some(self.ctx.temperature),
            (Dialect::Behavioural, "hertz") => Some(0.0),
            (Dialect::Behavioural, "pi") => Some(std::f64::consts::PI),
            (Dialect::Behavioural, "e") => Some(std::f64::consts::E),
            _ => None,
        };
        if let Some(x) = builtin.or_else(|| (self.ctx.params)(&lower)) {
            self.push(Entry::constant(x));
            return Ok(());
        }
        if matches!(lower.as_str(), "time" | "temper" | "hertz") {
            return Err(error(
                format!(
                    "'{name}' is only available in behavioural-source expressions (B, E/G \
                     VALUE=)"
                ),
                None,
            ));
        }
        Err(CompileError {
            message: format!("unknown parameter {lower}"),
            span: None,
            unknown: Some(lower),
        })
    }

    /// `v(node)` or `i(element)`: a control slot, shared by every use of the same name.
    fn probe(&mut self, kind: ControlKind, span: Span) -> Result<(), CompileError> {
        if self.ctx.dialect == Dialect::Param {
            let what = match &kind {
                ControlKind::Node(n) => format!("v({n})"),
                ControlKind::Branch(n) => format!("i({n})"),
            };
            return Err(error(
                format!(
                    "{what} is only available in behavioural-source expressions (B, E/G VALUE=)"
                ),
                Some(span),
            ));
        }
        let same = |c: &Control| match (&c.kind, &kind) {
            (ControlKind::Node(a), ControlKind::Node(b))
            | (ControlKind::Branch(a), ControlKind::Branch(b)) => a.eq_ignore_ascii_case(b),
            _ => false,
        };
        let slot = match self.controls.iter().position(same) {
            Some(k) => k,
            None => {
                self.controls.push(Control { kind, span });
                self.controls.len() - 1
            }
        };
        let slot = u32::try_from(slot).map_err(|_| error("too many controls", Some(span)))?;
        self.emit(Op::Load(slot), None);
        self.push(Entry::dynamic(None));
        Ok(())
    }

    fn emit(&mut self, op: Op, span: Option<Span>) {
        self.code.push(op);
        self.spans.push(span);
    }

    fn emit_const(&mut self, x: f64) {
        self.emit(Op::Const(x), None);
        self.depth += 1;
        self.max_depth = self.max_depth.max(self.depth);
    }

    fn push(&mut self, entry: Entry) {
        if let Val::Dynamic = entry.val {
            self.depth += 1;
            self.max_depth = self.max_depth.max(self.depth);
        }
        self.values.push(entry);
    }

    fn pop(&mut self) -> Result<Entry, CompileError> {
        let entry = self
            .values
            .pop()
            .ok_or_else(|| error("internal error: operand missing", None))?;
        if let Val::Dynamic = entry.val {
            self.depth = self.depth.saturating_sub(1);
        }
        Ok(entry)
    }

    /// Put a pending constant on top onto the run-time stack.
    fn materialize_top(&mut self) -> Result<(), CompileError> {
        let top = self.pop()?;
        if let Val::Const(x) = top.val {
            self.emit(Op::Const(x), None);
        }
        self.push(Entry::dynamic(top.affine));
        Ok(())
    }

    fn patch(&mut self, at: usize) -> Result<(), CompileError> {
        let target =
            u32::try_from(self.code.len()).map_err(|_| error("expression too long", None))?;
        match self.code.get_mut(at) {
            Some(Op::JumpIfZero(t) | Op::Jump(t)) => {
                *t = target;
                Ok(())
            }
            _ => Err(error("internal error: jump lost", None)),
        }
    }

    fn breakpoint_at_zero(&mut self, (a, b): (f64, f64), level: f64) {
        let t = (level - b) / a;
        if t.is_finite() && t >= 0.0 {
            self.breaks.push(TimeBreak::At(t));
        }
    }

    /// A breakpoint where an affine-in-time value crosses 0.
    fn zero_crossing(&mut self, entry: Entry) {
        if let Some(affine) = entry.in_time() {
            self.breakpoint_at_zero(affine, 0.0);
        }
    }

    fn unary(&mut self, op: UnaryOp) -> Result<(), CompileError> {
        match op {
            UnaryOp::Neg => {
                let x = self.pop()?;
                let affine = x.affine.map(|(a, b)| (-a, -b));
                self.apply_unary(x, Op::Neg, |v| -v, None, affine);
            }
            UnaryOp::Not => {
                let x = self.pop()?;
                self.zero_crossing(x);
                self.apply_unary(x, Op::Not, |v| if v == 0.0 { 1.0 } else { 0.0 }, None, None);
            }
        }
        Ok(())
    }

    /// Fold a one-operand operation of a constant, or emit it.
    fn apply_unary(
        &mut self,
        x: Entry,
        op: Op,
        value: impl Fn(f64) -> f64,
        span: Option<Span>,
        affine: Option<(f64, f64)>,
    ) {
        match x.val {
            Val::Const(c) => {
                let r = value(c);
                if self.arith.is_error(r) {
                    self.emit_on_constant(c, op, span);
                } else {
                    self.push(Entry::constant(r));
                }
            }
            Val::Dynamic => {
                self.emit(op, span);
                self.push(Entry::dynamic(affine));
            }
        }
    }

    /// Emit `Const(c)` and then `op`, which consumes it, and push the result: for an
    /// operation on constants that is not folded because it fails.
    fn emit_on_constant(&mut self, c: f64, op: Op, span: Option<Span>) {
        self.emit(Op::Const(c), None);
        self.emit(op, span);
        self.push(Entry::dynamic(None));
    }

    fn call(&mut self, f: Func, argc: usize, span: Span) -> Result<(), CompileError> {
        let two = |pow_abs_in: Dialect| -> Bin {
            match (f, pow_abs_in) {
                (Func::Pow, Dialect::Behavioural) | (Func::Pwr, Dialect::Param) => Bin::PowAbs,
                (Func::Pow, Dialect::Param) => Bin::PowC,
                (Func::Pwr, Dialect::Behavioural) => Bin::PowSigned,
                (Func::Min, _) => Bin::Min,
                _ => Bin::Max,
            }
        };
        match f {
            Func::Pow | Func::Pwr | Func::Min | Func::Max => {
                self.binary(two(self.ctx.dialect), Some(span))
            }
            Func::Pwl => self.pwl(argc, span),
            _ => {
                let x = self.pop()?;
                self.function_breaks(f, x);
                let arith = self.arith;
                self.apply_unary(x, Op::Call(f), |v| arith.call(f, v), Some(span), None);
                Ok(())
            }
        }
    }

    /// Breakpoints of a one-argument function of an affine-in-time argument.
    fn function_breaks(&mut self, f: Func, x: Entry) {
        let Some((a, b)) = x.in_time() else {
            return;
        };
        match f {
            Func::U | Func::Uramp | Func::Sgn | Func::Abs => self.breakpoint_at_zero((a, b), 0.0),
            Func::U2 => {
                self.breakpoint_at_zero((a, b), 0.0);
                self.breakpoint_at_zero((a, b), 1.0);
            }
            Func::Floor | Func::Ceil | Func::Int | Func::Nint => {
                // Jumps where a·t + b crosses an integer (a half-integer for nint).
                let offset = if f == Func::Nint { 0.5 } else { 0.0 };
                let shifted = b - offset;
                let next = if a > 0.0 {
                    shifted.ceil()
                } else {
                    shifted.floor()
                };
                let first = (next - shifted) / a;
                let period = 1.0 / a.abs();
                if first.is_finite() && period.is_finite() && period > 0.0 {
                    self.breaks.push(TimeBreak::Every { first, period });
                }
            }
            _ => {}
        }
    }

    fn pwl(&mut self, argc: usize, span: Span) -> Result<(), CompileError> {
        let mut points = Vec::with_capacity(argc.saturating_sub(1));
        for _ in 1..argc {
            match self.pop()?.val {
                Val::Const(v) => points.push(v),
                Val::Dynamic => {
                    return Err(error(
                        "pwl(x, x0, y0, …): the points must be constants (numbers or \
                         parameters), only x may vary",
                        Some(span),
                    ))
                }
            }
        }
        points.reverse();
        let xs: Vec<f64> = points.iter().step_by(2).copied().collect();
        let ys: Vec<f64> = points.iter().skip(1).step_by(2).copied().collect();
        if let Some(w) = xs.windows(2).find(|w| w[0] >= w[1]) {
            return Err(error(
                format!(
                    "pwl(x, x0, y0, …): the x values must increase ({} is followed by {})",
                    w[0], w[1]
                ),
                Some(span),
            ));
        }
        let table = PwlTable { xs, ys };
        let x = self.pop()?;
        if let Some(affine) = x.in_time() {
            for &corner in &table.xs {
                self.breakpoint_at_zero(affine, corner);
            }
        }
        let index = u32::try_from(self.tables.len())
            .map_err(|_| error("too many pwl tables", Some(span)))?;
        let folded = match x.val {
            Val::Const(c) => Some(table.eval(c).0).filter(|r| !self.arith.is_error(*r)),
            Val::Dynamic => None,
        };
        if let Some(r) = folded {
            self.push(Entry::constant(r));
            return Ok(());
        }
        self.tables.push(table);
        match x.val {
            Val::Const(c) => self.emit_on_constant(c, Op::Pwl(index), Some(span)),
            Val::Dynamic => {
                self.emit(Op::Pwl(index), Some(span));
                self.push(Entry::dynamic(None));
            }
        }
        Ok(())
    }

    /// A binary operation on the top two values: folded, or emitted with a constant operand
    /// inline.
    fn binary(&mut self, op: Bin, span: Option<Span>) -> Result<(), CompileError> {
        let b = self.pop()?;
        let a = self.pop()?;
        let affine = self.affine(op, a, b);
        let code = match (a.val, b.val) {
            (Val::Const(x), Val::Const(y)) => {
                let r = self.arith.binary(op, x, y);
                if self.arith.is_error(r) {
                    self.emit_on_constant(x, Op::BinR(op, y), span);
                } else {
                    self.push(Entry::constant(r));
                }
                return Ok(());
            }
            (Val::Dynamic, Val::Const(y)) => Op::BinR(op, y),
            (Val::Const(x), Val::Dynamic) => Op::BinL(op, x),
            (Val::Dynamic, Val::Dynamic) => Op::Bin(op),
        };
        self.binary_breaks(op, a, b);
        self.emit(code, span);
        self.push(Entry::dynamic(affine));
        Ok(())
    }

    /// The affine form of `a op b`, where both are affine and the operation keeps it so.
    fn affine(&self, op: Bin, a: Entry, b: Entry) -> Option<(f64, f64)> {
        let ((a1, b1), (a2, b2)) = (a.affine?, b.affine?);
        match op {
            Bin::Add => Some((a1 + a2, b1 + b2)),
            Bin::Sub => Some((a1 - a2, b1 - b2)),
            Bin::Mul if a1 == 0.0 => Some((b1 * a2, b1 * b2)),
            Bin::Mul if a2 == 0.0 => Some((a1 * b2, b1 * b2)),
            Bin::Div if a2 == 0.0 => {
                let scale = self.arith.div(1.0, b2);
                Some((a1 * scale, b1 * scale))
            }
            _ => None,
        }
    }

    fn binary_breaks(&mut self, op: Bin, a: Entry, b: Entry) {
        match op {
            Bin::Eq | Bin::Ne | Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Min | Bin::Max => {
                if let (Some((a1, b1)), Some((a2, b2))) = (a.affine, b.affine) {
                    let difference = Entry::dynamic(Some((a1 - a2, b1 - b2)));
                    self.zero_crossing(difference);
                }
            }
            Bin::And | Bin::Or => {
                self.zero_crossing(a);
                self.zero_crossing(b);
            }
            _ => {}
        }
    }
}

/// Check the stack discipline of `code`: every instruction finds its operands, both ways
/// into a jump target agree on the stack height, the stack never exceeds `stack`, and one
/// value is left. Jumps only go forward.
fn verify(code: &[Op], stack: usize) -> Result<(), CompileError> {
    let bad = |why: &str| error(format!("internal error: bad program ({why})"), None);
    let mut height: Vec<Option<usize>> = vec![None; code.len() + 1];
    let set = |height: &mut Vec<Option<usize>>, at: usize, h: usize| match height.get(at) {
        Some(Some(old)) if *old != h => Err(bad("stack heights differ at a join")),
        Some(_) => {
            height[at] = Some(h);
            Ok(())
        }
        None => Err(bad("jump out of the program")),
    };
    set(&mut height, 0, 0)?;
    for (pc, op) in code.iter().enumerate() {
        let Some(h) = height[pc] else {
            return Err(bad("unreachable instruction"));
        };
        let (needs, after) = match op {
            Op::Const(_) | Op::Time | Op::Load(_) => (0, h + 1),
            Op::Neg | Op::Not | Op::Call(_) | Op::BinL(..) | Op::BinR(..) | Op::Pwl(_) => (1, h),
            Op::Bin(_) => (2, h.wrapping_sub(1)),
            Op::JumpIfZero(_) => (1, h.wrapping_sub(1)),
            Op::Jump(_) => (0, h),
        };
        if h < needs || after > stack {
            return Err(bad("stack"));
        }
        match op {
            Op::JumpIfZero(t) | Op::Jump(t) => {
                let t = *t as usize;
                if t <= pc {
                    return Err(bad("backward jump"));
                }
                set(&mut height, t, after)?;
                if let Op::JumpIfZero(_) = op {
                    set(&mut height, pc + 1, after)?;
                }
            }
            _ => set(&mut height, pc + 1, after)?,
        }
    }
    match height[code.len()] {
        Some(1) => Ok(()),
        _ => Err(bad("result")),
    }
}
