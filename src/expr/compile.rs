//! [`Expr`] → [`Program`]: names resolved (parameters folded to constants), constants and
//! linear parts folded, control slots assigned, breakpoints in time found, and the result
//! checked (`verify`).
//!
//! The walk uses an explicit task stack, so a tree of any height (built by code rather than
//! by the parser, which bounds it) compiles without recursion. Alongside the code it keeps a
//! stack of pending values, each a linear form over registers ([`Lin`]: a constant, a
//! register, or a combination not emitted yet), and for every register whether its value is
//! affine in time (a·time + b), which is what breakpoints are found from. A constant
//! operation whose value is a domain error is not folded but emitted, so it fails when (and
//! only if) it runs.
//!
//! While compiling, a register is a work register (numbered from 0), a control
//! (`CONTROL + k`) or `TIME`; they are renumbered into the file layout of `program` at the
//! end, when the number of controls is known.

use super::func::{Func, Lookup};
use super::linear::Lin;
use super::math::{Arith, Bin, Dialect, PwlTable};
use super::program::{Control, ControlKind, Op, Output, Program, Reg, TimeBreak};
use super::verify::verify;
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

/// Compile-time register of control `k`: `CONTROL + k`.
const CONTROL: Reg = 1 << 31;
/// Compile-time register of `time`.
const TIME: Reg = Reg::MAX;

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
        work: Vec::new(),
        jumps: Vec::new(),
    };
    c.run(expr)?;
    let top = c.pop()?;
    let output = match top.as_const() {
        Some(x) => Output::Const(x),
        None => Output::Reg(c.materialize(top)?),
    };
    let n = Reg::try_from(c.controls.len()).map_err(|_| error("too many controls", None))?;
    let renumber = |r: Reg| match r {
        TIME => n,
        r if r >= CONTROL => r - CONTROL,
        w => w + n + 1,
    };
    let mut code = c.code;
    let mut ddt_calls = 0;
    for op in &mut code {
        op.renumber(renumber);
        if let Op::Ddt { cell, .. } = op {
            *cell = u32::try_from(ddt_calls).map_err(|_| error("too many ddt calls", None))?;
            ddt_calls += 1;
        }
    }
    let output = match output {
        Output::Reg(r) => Output::Reg(renumber(r)),
        constant => constant,
    };
    let registers = c.work.len() + c.controls.len() + 1;
    verify(&code, registers, c.controls.len() + 1, ddt_calls, output)
        .map_err(|why| error(format!("internal error: bad program ({why})"), None))?;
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
        code,
        spans: c.spans,
        tables: c.tables,
        controls: c.controls,
        breaks,
        registers,
        output,
        arith,
        ddt_calls,
    })
}

/// What is known of a work register.
#[derive(Debug, Clone, Copy)]
struct Work {
    /// `(a, b)` when its value is a·time + b.
    affine: Option<(f64, f64)>,
    /// Written by both branches of a ternary (so its writer cannot be retargeted).
    join: bool,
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
    /// The then-branch is on top; `jump` is the condition's `JumpIfZero`, `join` the result
    /// register.
    Then {
        jump: usize,
        join: Reg,
    },
    /// The else-branch is on top.
    Else {
        join: Reg,
    },
    /// The discarded branch of a constant condition is on top: drop it and what it emitted.
    Dead {
        code: usize,
        tables: usize,
        breaks: usize,
        work: usize,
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
    values: Vec<Lin>,
    work: Vec<Work>,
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
                    if let Some(c) = cond.as_const() {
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
                            work: self.work.len(),
                        });
                        tasks.push(Task::Visit(dead));
                        continue;
                    }
                    self.zero_crossing(&cond);
                    let cond = self.materialize(cond)?;
                    let jump = self.code.len();
                    self.emit(Op::JumpIfZero { cond, target: 0 }, None);
                    let join = self.new_reg(None)?;
                    if let Some(w) = self.work.get_mut(join as usize) {
                        w.join = true;
                    }
                    tasks.push(Task::Else { join });
                    tasks.push(Task::Visit(otherwise));
                    tasks.push(Task::Then { jump, join });
                    tasks.push(Task::Visit(then));
                }
                Task::Then { jump, join } => {
                    self.deliver(join, jump + 1)?;
                    self.jumps.push(self.code.len());
                    self.emit(Op::Jump { target: 0 }, None);
                    self.patch(jump)?;
                }
                Task::Else { join } => {
                    let jump = self
                        .jumps
                        .pop()
                        .ok_or_else(|| error("internal error: ternary without its jump", None))?;
                    self.deliver(join, jump + 1)?;
                    self.patch(jump)?;
                    self.values.push(Lin::reg(join));
                }
                Task::Dead {
                    code,
                    tables,
                    breaks,
                    work,
                } => {
                    self.pop()?;
                    self.code.truncate(code);
                    self.spans.truncate(code);
                    self.tables.truncate(tables);
                    self.breaks.truncate(breaks);
                    self.work.truncate(work);
                }
            }
        }
        Ok(())
    }

    /// Put the branch result on top into `join`: by retargeting the instruction that
    /// computed it when it is the branch's last (emitted at or after `start`), else by a copy.
    fn deliver(&mut self, join: Reg, start: usize) -> Result<(), CompileError> {
        let top = self.pop()?;
        let r = self.materialize(top)?;
        let own = r < CONTROL && !self.work.get(r as usize).is_some_and(|w| w.join);
        let last = self.code.len().checked_sub(1).filter(|&i| i >= start);
        match last.and_then(|i| self.code.get_mut(i)) {
            Some(op) if own && op.dst() == Some(r) => op.set_dst(join),
            _ => self.emit(Op::Copy { dst: join, a: r }, None),
        }
        Ok(())
    }

    fn visit<'e>(&mut self, e: &'e Expr, tasks: &mut Vec<Task<'e>>) -> Result<(), CompileError> {
        match e {
            Expr::Number(x) => self.values.push(Lin::constant(*x)),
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
                        let known: Vec<&str> = Func::names().collect();
                        return Err(error(
                            format!(
                                "unknown function '{name}' (known: {}, v(), i(), and the \
                                 deck's .func functions)",
                                known.join(" ")
                            ),
                            Some(*span),
                        ));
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
                self.values.push(Lin::reg(TIME));
                return Ok(());
            }
            (_, "temper") => Some(self.ctx.temperature),
            (Dialect::Behavioural, "hertz") => Some(0.0),
            (Dialect::Behavioural, "pi") => Some(std::f64::consts::PI),
            (Dialect::Behavioural, "e") => Some(std::f64::consts::E),
            _ => None,
        };
        if let Some(x) = builtin.or_else(|| (self.ctx.params)(&lower)) {
            self.values.push(Lin::constant(x));
            return Ok(());
        }
        if matches!(lower.as_str(), "time" | "hertz") {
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
        let slot = Reg::try_from(slot)
            .ok()
            .filter(|&k| k < TIME - CONTROL)
            .ok_or_else(|| error("too many controls", Some(span)))?;
        self.values.push(Lin::reg(CONTROL + slot));
        Ok(())
    }

    fn emit(&mut self, op: Op, span: Option<Span>) {
        self.code.push(op);
        self.spans.push(span);
    }

    fn new_reg(&mut self, affine: Option<(f64, f64)>) -> Result<Reg, CompileError> {
        let r = Reg::try_from(self.work.len())
            .ok()
            .filter(|&r| r < CONTROL)
            .ok_or_else(|| error("expression too long", None))?;
        self.work.push(Work {
            affine,
            join: false,
        });
        Ok(r)
    }

    fn affine_of(&self, r: Reg) -> Option<(f64, f64)> {
        match r {
            TIME => Some((1.0, 0.0)),
            r if r >= CONTROL => None,
            w => self.work.get(w as usize).and_then(|w| w.affine),
        }
    }

    /// The affine form in time of a pending value.
    fn affine(&self, x: &Lin) -> Option<(f64, f64)> {
        x.affine(|r| self.affine_of(r))
    }

    /// The register holding a pending value, emitting what computes it.
    fn materialize(&mut self, x: Lin) -> Result<Reg, CompileError> {
        if let Some(r) = x.as_reg() {
            return Ok(r);
        }
        let dst = self.new_reg(self.affine(&x))?;
        let op = match *x.terms() {
            [] => Op::Const { dst, c: x.k0 },
            [(a, ka)] => Op::Lin1 {
                dst,
                a,
                ka,
                k0: x.k0,
            },
            [(a, ka), (b, kb)] => Op::Lin2 {
                dst,
                a,
                ka,
                b,
                kb,
                k0: x.k0,
            },
            _ => return Err(error("internal error: linear form too long", None)),
        };
        self.emit(op, None);
        Ok(dst)
    }

    fn pop(&mut self) -> Result<Lin, CompileError> {
        self.values
            .pop()
            .ok_or_else(|| error("internal error: operand missing", None))
    }

    fn patch(&mut self, at: usize) -> Result<(), CompileError> {
        let to = u32::try_from(self.code.len()).map_err(|_| error("expression too long", None))?;
        match self.code.get_mut(at) {
            Some(Op::JumpIfZero { target, .. } | Op::Jump { target }) => {
                *target = to;
                Ok(())
            }
            _ => Err(error("internal error: jump lost", None)),
        }
    }

    fn breakpoint_at(&mut self, (a, b): (f64, f64), level: f64) {
        let t = (level - b) / a;
        if t.is_finite() && t >= 0.0 {
            self.breaks.push(TimeBreak::At(t));
        }
    }

    /// The time-dependent affine form of a value (a ≠ 0), if it is one.
    fn in_time(&self, x: &Lin) -> Option<(f64, f64)> {
        self.affine(x)
            .filter(|&(a, b)| a != 0.0 && a.is_finite() && b.is_finite())
    }

    /// A breakpoint where an affine-in-time value crosses 0.
    fn zero_crossing(&mut self, x: &Lin) {
        if let Some(affine) = self.in_time(x) {
            self.breakpoint_at(affine, 0.0);
        }
    }

    /// Fold a one-operand operation of a constant, or emit `make(dst, operand)`.
    fn apply_unary(
        &mut self,
        x: Lin,
        value: impl Fn(f64) -> f64,
        make: impl Fn(Reg, Reg) -> Op,
        span: Option<Span>,
    ) -> Result<(), CompileError> {
        if let Some(c) = x.as_const() {
            let r = value(c);
            if !self.arith.is_error(r) {
                self.values.push(Lin::constant(r));
                return Ok(());
            }
        }
        let a = self.materialize(x)?;
        let dst = self.new_reg(None)?;
        self.emit(make(dst, a), span);
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    fn unary(&mut self, op: UnaryOp) -> Result<(), CompileError> {
        let x = self.pop()?;
        match op {
            UnaryOp::Neg => match x.scaled(-1.0) {
                Some(negated) => {
                    self.values.push(negated);
                    Ok(())
                }
                None => self.linear(x, -1.0),
            },
            UnaryOp::Not => {
                self.zero_crossing(&x);
                self.apply_unary(
                    x,
                    |v| if v == 0.0 { 1.0 } else { 0.0 },
                    |dst, a| Op::Not { dst, a },
                    None,
                )
            }
        }
    }

    /// `k·x` emitted (when the pending form cannot absorb the factor).
    fn linear(&mut self, x: Lin, k: f64) -> Result<(), CompileError> {
        let a = self.materialize(x)?;
        let dst = self.new_reg(None)?;
        self.emit(
            Op::Lin1 {
                dst,
                a,
                ka: k,
                k0: 0.0,
            },
            None,
        );
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    fn call(&mut self, f: Func, argc: usize, span: Span) -> Result<(), CompileError> {
        let bin = match (f, self.ctx.dialect) {
            (Func::Pow, Dialect::Behavioural) | (Func::Pwr, Dialect::Param) => Bin::PowAbs,
            (Func::Pow, Dialect::Param) => Bin::PowC,
            (Func::Pwr, Dialect::Behavioural) => Bin::PowSigned,
            (Func::Min, _) => Bin::Min,
            (Func::Max, _) => Bin::Max,
            (Func::Pwl, _) => return self.pwl(argc, span),
            (Func::Ddt, _) => return self.ddt(span),
            _ => {
                let x = self.pop()?;
                self.function_breaks(f, &x);
                let arith = self.arith;
                return self.apply_unary(
                    x,
                    |v| arith.call(f, v),
                    |dst, a| Op::Call { dst, f, a },
                    Some(span),
                );
            }
        };
        self.binary(bin, Some(span))
    }

    /// `ddt(x)`: a call with a memory (`super::ddt`); of a constant, 0.
    fn ddt(&mut self, span: Span) -> Result<(), CompileError> {
        if self.ctx.dialect == Dialect::Param {
            return Err(error(
                "ddt() is only available in behavioural-source expressions (B, E/G VALUE=)",
                Some(span),
            ));
        }
        let x = self.pop()?;
        if x.as_const().is_some() {
            self.values.push(Lin::constant(0.0));
            return Ok(());
        }
        let a = self.materialize(x)?;
        let dst = self.new_reg(None)?;
        // Numbered once the code is final (a dead branch may still drop this one).
        self.emit(Op::Ddt { dst, a, cell: 0 }, Some(span));
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    /// Breakpoints of a one-argument function of an affine-in-time argument.
    fn function_breaks(&mut self, f: Func, x: &Lin) {
        let Some((a, b)) = self.in_time(x) else {
            return;
        };
        match f {
            Func::U
            | Func::Uramp
            | Func::Sgn
            | Func::Abs
            | Func::Eq0
            | Func::Ne0
            | Func::Gt0
            | Func::Lt0
            | Func::Ge0
            | Func::Le0 => self.breakpoint_at((a, b), 0.0),
            Func::U2 => {
                self.breakpoint_at((a, b), 0.0);
                self.breakpoint_at((a, b), 1.0);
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
            match self.pop()?.as_const() {
                Some(v) => points.push(v),
                None => {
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
        if let Some(affine) = self.in_time(&x) {
            for &corner in &table.xs {
                self.breakpoint_at(affine, corner);
            }
        }
        if let Some(c) = x.as_const() {
            let r = table.eval(c).0;
            if !self.arith.is_error(r) {
                self.values.push(Lin::constant(r));
                return Ok(());
            }
        }
        let index = u32::try_from(self.tables.len())
            .map_err(|_| error("too many pwl tables", Some(span)))?;
        self.tables.push(table);
        let a = self.materialize(x)?;
        let dst = self.new_reg(None)?;
        self.emit(
            Op::Pwl {
                dst,
                a,
                table: index,
            },
            Some(span),
        );
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    /// `a + kb·b` (kb = ±1) of two pending forms: kept pending when it fits in one form,
    /// else the operand with more terms is emitted first.
    fn combine(&mut self, a: Lin, b: Lin, kb: f64) -> Result<(), CompileError> {
        let mut a = a;
        let mut b = b
            .scaled(kb)
            .ok_or_else(|| error("internal error: negation overflowed", None))?;
        loop {
            if let Some(sum) = a.plus(&b) {
                self.values.push(sum);
                return Ok(());
            }
            if a.as_reg().is_none() && a.terms().len() >= b.terms().len() {
                a = Lin::reg(self.materialize(a)?);
            } else if b.as_reg().is_none() {
                b = Lin::reg(self.materialize(b)?);
            } else {
                return Err(error("internal error: registers do not combine", None));
            }
        }
    }

    /// A binary operation on the top two values: folded, kept linear, or emitted with a
    /// constant operand inline.
    fn binary(&mut self, op: Bin, span: Option<Span>) -> Result<(), CompileError> {
        let b = self.pop()?;
        let a = self.pop()?;
        if let (Some(x), Some(y)) = (a.as_const(), b.as_const()) {
            let r = self.arith.binary(op, x, y);
            if !self.arith.is_error(r) {
                self.values.push(Lin::constant(r));
                return Ok(());
            }
            let ra = self.materialize(a)?;
            let dst = self.new_reg(None)?;
            self.emit(
                Op::BinR {
                    dst,
                    op,
                    a: ra,
                    c: y,
                },
                span,
            );
            self.values.push(Lin::reg(dst));
            return Ok(());
        }
        match op {
            Bin::Add => return self.combine(a, b, 1.0),
            Bin::Sub => return self.combine(a, b, -1.0),
            Bin::Mul => {
                let scaled = match (a.as_const(), b.as_const()) {
                    (Some(c), _) => b.scaled(c),
                    (_, Some(c)) => a.scaled(c),
                    _ => return self.product(a, b),
                };
                if let Some(product) = scaled {
                    self.values.push(product);
                    return Ok(());
                }
            }
            Bin::Div => {
                let inverse = b.as_const().map(|c| self.arith.div(1.0, c));
                if let Some(quotient) = inverse.filter(|s| *s != 0.0).and_then(|s| a.scaled(s)) {
                    self.values.push(quotient);
                    return Ok(());
                }
            }
            _ => {}
        }
        self.binary_breaks(op, &a, &b);
        // Operands first, so the result register is the newest.
        let left = match a.as_const() {
            Some(x) => Err(x),
            None => Ok(self.materialize(a)?),
        };
        let right = match b.as_const() {
            Some(y) => Err(y),
            None => Ok(self.materialize(b)?),
        };
        let dst = self.new_reg(None)?;
        let code = match (left, right) {
            (Err(c), Ok(b)) => Op::BinL { dst, op, c, b },
            (Ok(a), Err(c)) => Op::BinR { dst, op, a, c },
            (Ok(a), Ok(b)) => Op::Bin { dst, op, a, b },
            (Err(_), Err(_)) => return Err(error("internal error: constants not folded", None)),
        };
        self.emit(code, span);
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    /// `a · b` of two non-constant forms: one scaled product when both are single terms.
    fn product(&mut self, a: Lin, b: Lin) -> Result<(), CompileError> {
        let single = |x: &Lin| match *x.terms() {
            [(r, c)] if x.k0 == 0.0 => Some((r, c)),
            _ => None,
        };
        let (ra, rb, k) = match (single(&a), single(&b)) {
            (Some((ra, ka)), Some((rb, kb))) if (ka * kb).is_finite() => (ra, rb, ka * kb),
            _ => (self.materialize(a)?, self.materialize(b)?, 1.0),
        };
        let dst = self.new_reg(None)?;
        self.emit(
            Op::Mul {
                dst,
                a: ra,
                b: rb,
                k,
            },
            None,
        );
        self.values.push(Lin::reg(dst));
        Ok(())
    }

    fn binary_breaks(&mut self, op: Bin, a: &Lin, b: &Lin) {
        match op {
            Bin::Eq | Bin::Ne | Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::Min | Bin::Max => {
                if let (Some((a1, b1)), Some((a2, b2))) = (self.affine(a), self.affine(b)) {
                    let (a, b) = (a1 - a2, b1 - b2);
                    if a != 0.0 && a.is_finite() && b.is_finite() {
                        self.breakpoint_at((a, b), 0.0);
                    }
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
