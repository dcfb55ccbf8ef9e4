//! The compiled form of an expression: bytecode for a value stack, its constants and `pwl`
//! tables, the control slots it reads, and what is known about it in time.
//!
//! Each instruction pops its operands from the stack and pushes its result; the stack never
//! holds more than [`Program::stack_size`] values (checked when the program is built). An
//! operator with one constant operand carries it inline (`BinL`: constant on the left, `BinR`:
//! on the right) instead of pushing it.

use super::func::Func;
use super::math::{Arith, Bin, PwlTable};
use crate::parse::ast::Span;
use std::fmt;

/// One instruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    Const(f64),
    Time,
    /// Push control slot `k`.
    Load(u32),
    Neg,
    Not,
    /// A one-argument function.
    Call(Func),
    /// Both operands on the stack (`a` below `b`).
    Bin(Bin),
    /// `c OP top`.
    BinL(Bin, f64),
    /// `top OP c`.
    BinR(Bin, f64),
    /// `pwl` of the top with table `k`.
    Pwl(u32),
    /// Pop; jump to the target when the value is 0.
    JumpIfZero(u32),
    Jump(u32),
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
    /// The operator or function: `"/"`, `"sqrt"`, `"-"` (negation), …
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
    pub(crate) stack: usize,
    pub(crate) arith: Arith,
}

impl Program {
    /// The control slots, in order of first use: `controls[k]` is what `eval` reads from
    /// `controls[k]` and differentiates into `grad[k]`.
    pub fn controls(&self) -> &[Control] {
        &self.controls
    }

    /// Whether the value depends on any control (after constant folding and dropping the
    /// branches of constant conditions).
    pub fn depends_on_controls(&self) -> bool {
        self.code.iter().any(|op| matches!(op, Op::Load(_)))
    }

    /// Whether the value depends on `time`.
    pub fn depends_on_time(&self) -> bool {
        self.code.iter().any(|op| matches!(op, Op::Time))
    }

    /// The value, when the program is a constant.
    pub fn constant(&self) -> Option<f64> {
        match self.code.as_slice() {
            [Op::Const(c)] => Some(*c),
            _ => None,
        }
    }

    /// Where the value may jump or kink in time alone (see the module documentation):
    /// single times ascending, then trains.
    pub fn time_breakpoints(&self) -> &[TimeBreak] {
        &self.breaks
    }

    /// Values the evaluation stack holds at most.
    pub fn stack_size(&self) -> usize {
        self.stack
    }

    /// Number of instructions (for diagnostics and benchmarks).
    pub fn len(&self) -> usize {
        self.code.len()
    }

    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }
}
