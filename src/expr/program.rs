//! The compiled form of an expression: three-address code over a register file, its `pwl`
//! tables, the control slots it reads, and what is known about it in time.
//!
//! The register file is: one register per control (`0..n`, loaded from the caller's values),
//! one for `time` (`n`), then one per instruction result. Every instruction writes a fresh
//! register (except the two branches of a ternary, which both write its result register), so
//! nothing is overwritten while it is still needed. Linear parts of an expression are fused
//! into one instruction: `Rv*i(vs) + kt*abs(i(vs))*i(vs)` is `abs`, a scaled product and one
//! two-term linear combination.

use super::func::Func;
use super::math::{Arith, Bin, PwlTable};
use crate::parse::ast::Span;
use std::fmt;

/// A register index.
pub(crate) type Reg = u32;

/// One instruction; `dst` is the register written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    Const {
        dst: Reg,
        c: f64,
    },
    Copy {
        dst: Reg,
        a: Reg,
    },
    /// ka·a + k0
    Lin1 {
        dst: Reg,
        a: Reg,
        ka: f64,
        k0: f64,
    },
    /// ka·a + kb·b + k0
    Lin2 {
        dst: Reg,
        a: Reg,
        ka: f64,
        b: Reg,
        kb: f64,
        k0: f64,
    },
    /// (k·a)·b
    Mul {
        dst: Reg,
        a: Reg,
        b: Reg,
        k: f64,
    },
    Bin {
        dst: Reg,
        op: Bin,
        a: Reg,
        b: Reg,
    },
    /// c OP b
    BinL {
        dst: Reg,
        op: Bin,
        c: f64,
        b: Reg,
    },
    /// a OP c
    BinR {
        dst: Reg,
        op: Bin,
        a: Reg,
        c: f64,
    },
    Call {
        dst: Reg,
        f: Func,
        a: Reg,
    },
    Not {
        dst: Reg,
        a: Reg,
    },
    Pwl {
        dst: Reg,
        a: Reg,
        table: u32,
    },
    /// `ddt(a)`, the value held by call `cell` (see `super::ddt`).
    Ddt {
        dst: Reg,
        a: Reg,
        cell: u32,
    },
    /// Jump to `target` when `cond` is 0.
    JumpIfZero {
        cond: Reg,
        target: u32,
    },
    Jump {
        target: u32,
    },
}

impl Op {
    /// The register written, if any.
    pub(crate) fn dst(&self) -> Option<Reg> {
        let mut op = *self;
        op.dst_mut().map(|d| *d)
    }

    /// Make the instruction write `to` instead.
    pub(crate) fn set_dst(&mut self, to: Reg) {
        if let Some(d) = self.dst_mut() {
            *d = to;
        }
    }

    fn dst_mut(&mut self) -> Option<&mut Reg> {
        match self {
            Op::Const { dst, .. }
            | Op::Copy { dst, .. }
            | Op::Lin1 { dst, .. }
            | Op::Lin2 { dst, .. }
            | Op::Mul { dst, .. }
            | Op::Bin { dst, .. }
            | Op::BinL { dst, .. }
            | Op::BinR { dst, .. }
            | Op::Call { dst, .. }
            | Op::Not { dst, .. }
            | Op::Pwl { dst, .. }
            | Op::Ddt { dst, .. } => Some(dst),
            Op::JumpIfZero { .. } | Op::Jump { .. } => None,
        }
    }

    /// Apply `f` to every register the instruction names.
    pub(crate) fn renumber(&mut self, f: impl Fn(Reg) -> Reg) {
        match self {
            Op::Const { dst, .. } => *dst = f(*dst),
            Op::Copy { dst, a }
            | Op::Lin1 { dst, a, .. }
            | Op::BinR { dst, a, .. }
            | Op::Call { dst, a, .. }
            | Op::Not { dst, a }
            | Op::Pwl { dst, a, .. }
            | Op::Ddt { dst, a, .. }
            | Op::BinL { dst, b: a, .. } => {
                *dst = f(*dst);
                *a = f(*a);
            }
            Op::Lin2 { dst, a, b, .. } | Op::Mul { dst, a, b, .. } | Op::Bin { dst, a, b, .. } => {
                *dst = f(*dst);
                *a = f(*a);
                *b = f(*b);
            }
            Op::JumpIfZero { cond, .. } => *cond = f(*cond),
            Op::Jump { .. } => {}
        }
    }

    /// The registers read (at most two).
    pub(crate) fn reads(&self) -> [Option<Reg>; 2] {
        match *self {
            Op::Const { .. } | Op::Jump { .. } => [None, None],
            Op::Copy { a, .. }
            | Op::Lin1 { a, .. }
            | Op::BinR { a, .. }
            | Op::Call { a, .. }
            | Op::Not { a, .. }
            | Op::Pwl { a, .. }
            | Op::Ddt { a, .. } => [Some(a), None],
            Op::BinL { b, .. } => [Some(b), None],
            Op::Lin2 { a, b, .. } | Op::Mul { a, b, .. } | Op::Bin { a, b, .. } => {
                [Some(a), Some(b)]
            }
            Op::JumpIfZero { cond, .. } => [Some(cond), None],
        }
    }
}

/// Where the result is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Output {
    Reg(Reg),
    Const(f64),
}

/// What a control slot reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControlKind {
    /// The voltage of a node (as written in `v(…)`).
    Node(String),
    /// The branch current of an element (as written in `i(…)`).
    Branch(String),
}

/// A control slot: what it reads and where it is first used.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    pub kind: ControlKind,
    /// The `v(`/`i(` of the first use.
    pub span: Span,
}

impl Control {
    /// The name inside `v(…)` or `i(…)`.
    pub fn name(&self) -> &str {
        match &self.kind {
            ControlKind::Node(n) | ControlKind::Branch(n) => n,
        }
    }
}

/// A time at which the value may jump or kink, known from the program alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeBreak {
    At(f64),
    /// `first`, `first + period`, `first + 2·period`, … (from `floor`, `ceil`, `int`, `nint`).
    Every {
        first: f64,
        period: f64,
    },
}

/// A value out of range during evaluation (ngspice: "… out of range for …").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DomainError {
    /// The operator or function: `"/"`, `"sqrt"`, `"*"`, …
    pub op: &'static str,
    /// Its arguments (one or two).
    pub args: [f64; 2],
    pub arity: u8,
    /// The result that is out of range (+∞ or NaN in a B source, any non-finite value in a
    /// `.param` expression).
    pub result: f64,
    /// Where the function call is written, when the operation is one.
    pub span: Option<Span>,
}

impl DomainError {
    /// Whether this is a division by zero (the `.param` evaluator names it so).
    pub fn is_division_by_zero(&self) -> bool {
        self.op == "/" && self.args[1] == 0.0
    }
}

impl fmt::Display for DomainError {
    /// "sqrt(-4) is out of range", "1e200 * 1e200 is out of range".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b] = self.args;
        let op = self.op;
        let operator = !op.chars().next().is_some_and(char::is_alphabetic);
        match (self.arity, operator) {
            (1, _) => write!(f, "{op}({a}) is out of range")?,
            (_, true) => write!(f, "{a} {op} {b} is out of range")?,
            (_, false) => write!(f, "{op}({a}, {b}) is out of range")?,
        }
        if self.result.is_nan() {
            write!(f, " (not a number)")
        } else {
            write!(f, " (the result is {})", self.result)
        }
    }
}

impl std::error::Error for DomainError {}

/// A compiled expression. Cheap to evaluate, immutable, shareable between threads.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    pub(crate) code: Vec<Op>,
    /// Span of the function call an instruction comes from (for [`DomainError::span`]).
    pub(crate) spans: Vec<Option<Span>>,
    pub(crate) tables: Vec<PwlTable>,
    pub(crate) controls: Vec<Control>,
    pub(crate) breaks: Vec<TimeBreak>,
    /// Size of the register file (controls, time, results).
    pub(crate) registers: usize,
    pub(crate) output: Output,
    pub(crate) arith: Arith,
    /// Number of `ddt` calls (each `Op::Ddt` names one, `0..ddt_calls`).
    pub(crate) ddt_calls: usize,
}

impl Program {
    /// The control slots, in order of first use: `controls[k]` is what `eval` reads from
    /// `controls[k]` and differentiates into `grad[k]`.
    pub fn controls(&self) -> &[Control] {
        &self.controls
    }

    /// The register of `time`.
    pub(crate) fn time_register(&self) -> Reg {
        self.controls.len() as Reg
    }

    /// Whether register `r` is read by the code or is the result.
    fn uses(&self, wanted: impl Fn(Reg) -> bool) -> bool {
        self.code
            .iter()
            .flat_map(|op| op.reads())
            .flatten()
            .chain(match self.output {
                Output::Reg(r) => Some(r),
                Output::Const(_) => None,
            })
            .any(wanted)
    }

    /// Whether the value depends on any control (after constant folding and dropping the
    /// branches of constant conditions).
    pub fn depends_on_controls(&self) -> bool {
        let time = self.time_register();
        self.uses(|r| r < time)
    }

    /// Whether the value depends on `time`.
    pub fn depends_on_time(&self) -> bool {
        let time = self.time_register();
        self.uses(|r| r == time)
    }

    /// Whether the value has a memory of earlier time points (it calls `ddt`).
    pub fn has_history(&self) -> bool {
        self.ddt_calls > 0
    }

    /// The value, when the program is a constant.
    pub fn constant(&self) -> Option<f64> {
        match self.output {
            Output::Const(c) => Some(c),
            Output::Reg(_) => None,
        }
    }

    /// Where the value may jump or kink in time alone (see the module documentation):
    /// single times ascending, then trains.
    pub fn time_breakpoints(&self) -> &[TimeBreak] {
        &self.breaks
    }

    /// Size of the register file an evaluation uses.
    pub fn registers(&self) -> usize {
        self.registers
    }

    /// Number of instructions (for diagnostics and benchmarks).
    pub fn len(&self) -> usize {
        self.code.len()
    }

    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }
}
