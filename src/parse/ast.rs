//! The netlist AST: plain data, one node per card, each carrying the [`Span`] it was read from.
//!
//! The parser (`crate::parse`) produces it from text; the arterial generator builds it directly
//! and prints it with `Display` (`crate::parse::emit`). Nothing here is evaluated: values stay
//! as written ([`Value`]), names keep their case (SPICE is case-insensitive; elaboration folds
//! case), and `.include` has already been spliced in (spans say which file each card came from).
//!
//! Equality ignores spans and the file table, so `parse(emit(ast)) == ast` is meaningful.

/// Where a card (or a field of it) starts: file index into [`Deck::files`], 1-based line/column.
#[derive(Debug, Clone, Copy, Default)]
pub struct Span {
    pub file: u32,
    pub line: u32,
    pub col: u32,
}

impl PartialEq for Span {
    /// Spans never take part in AST equality (a re-emitted deck has other positions).
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// A whole deck: title line, cards in order, and the files they came from.
#[derive(Debug, Clone, Default)]
pub struct Deck {
    pub title: String,
    pub items: Vec<Item>,
    /// Paths of the files read, index = `Span::file` (0 = the deck itself).
    pub files: Vec<String>,
}

impl PartialEq for Deck {
    fn eq(&self, other: &Self) -> bool {
        self.title == other.title && self.items == other.items
    }
}

/// A numeric field as written: a literal (suffix already applied) or a `{…}` / `'…'` expression.
///
/// The expression is boxed: most values are literals, and a value sits in most element
/// cards (16 bytes instead of an expression's 64 keeps a large deck's items small).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Number(f64),
    Expr(Box<Expr>),
}

impl Value {
    /// The value of expression `e`.
    pub fn expr(e: Expr) -> Self {
        Value::Expr(Box::new(e))
    }
}

/// An expression: the text of a `{…}`/`'…'` value, or of a behavioural source (`B1 a 0 V=…`).
///
/// The same tree serves both: `.param`/value expressions simply may not use [`Expr::Voltage`],
/// [`Expr::Current`] or `time` (the compiler in `crate::expr` refuses them there). Parentheses
/// leave no node; a unary `+` leaves none either. Function names and names stay as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A literal, suffix applied; never negative as parsed (`-2` is `Unary(Neg, 2)`).
    Number(f64),
    /// A `.param` name, or one of the built-in variables `time`, `temper`, `hertz` and
    /// constants `pi`, `e` of behavioural expressions.
    Name(String),
    Unary(UnaryOp, Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    /// `cond ? then : otherwise`
    Ternary(Box<Expr>, Box<Expr>, Box<Expr>),
    /// `name(args…)`: a built-in function (`crate::expr::Func`); `span` is where its name
    /// starts.
    Call {
        name: String,
        args: Vec<Expr>,
        span: Span,
    },
    /// `v(pos)` or `v(pos, neg)`; `span` is where the `v` starts.
    Voltage {
        pos: String,
        neg: Option<String>,
        span: Span,
    },
    /// `i(source)`: the branch current of an element; `span` is where the `i` starts.
    Current {
        source: String,
        span: Span,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnaryOp {
    /// `-x`
    Neg,
    /// `!x`: 1 where x is 0, else 0.
    Not,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    /// `^` or `**`
    Pow,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
}

/// What a controlled or behavioural source drives: a voltage across its nodes (with a branch
/// current of its own, like a V source) or a current from `n+` through it to `n-`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlledOutput {
    Voltage,
    Current,
}

/// One card of the deck.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A full-line `*` comment (text after the `*`, untrimmed). Kept so emitted decks stay readable.
    Comment(String),
    Element(Element),
    Model(ModelDef),
    Subckt(SubcktDef),
    /// `.param a=1 b={a*2}`
    Param(Vec<ParamAssign>, Span),
    Tran(TranCard),
    /// `.ic v(n1)=1 v(n2)=0`
    Ic(Vec<IcEntry>, Span),
    /// `.options reltol=1e-4 method=gear`
    Options(Vec<OptionEntry>, Span),
    /// `.op`
    Op(Span),
    /// `.save v(a) i(v1)` (vector names as written)
    Save(Vec<String>, Span),
    /// `.print tran v(a) …`: analysis name and vectors as written
    Print {
        analysis: String,
        vectors: Vec<String>,
        span: Span,
    },
    /// `.func name(args) {body}`
    Func(FuncDef),
    /// `.global n1 n2`: nodes that keep their name inside every subcircuit
    Global(Vec<String>, Span),
    /// `.if (cond)` … [`.elseif (cond)` …] [`.else` …] `.endif`
    If(Conditional),
    /// `.dc SRC start stop step [SRC2 start2 stop2 step2]`
    Dc(Box<DcCard>),
    /// `.ac dec|oct|lin N fstart fstop`
    Ac(Box<AcCard>),
    /// `.meas[ure] tran|ac|dc name …`
    Meas(Box<super::measure::MeasCard>),
}

/// `.func name(p1, p2) {body}`: a user function of expressions (parameters as written).
#[derive(Debug, Clone, PartialEq)]
pub struct FuncDef {
    pub name: String,
    pub params: Vec<String>,
    pub body: Expr,
    pub span: Span,
}

/// `.if` … `.endif`: branches in order, each with its condition (`None` for `.else`) and the
/// items it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Conditional {
    pub branches: Vec<(Option<Value>, Vec<Item>)>,
    pub span: Span,
}

/// What one `.dc` sweep varies: an independent source's DC value, a `.param`, or the
/// temperature (parsed so it can be refused with a clear message).
#[derive(Debug, Clone, PartialEq)]
pub enum DcTarget {
    /// `V1`, `I2` as written.
    Source(String),
    /// `param NAME`
    Param(String),
    Temp,
}

/// One sweep of a `.dc` card.
#[derive(Debug, Clone, PartialEq)]
pub struct DcSweepCard {
    pub target: DcTarget,
    pub start: Value,
    pub stop: Value,
    pub step: Value,
}

/// `.dc` with its sweeps, outermost last (the first sweep varies fastest, as in ngspice).
#[derive(Debug, Clone, PartialEq)]
pub struct DcCard {
    pub sweeps: Vec<DcSweepCard>,
    pub span: Span,
}

/// How `.ac` spaces its frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AcSpacing {
    /// N points per decade.
    Dec,
    /// N points per octave.
    Oct,
    /// N points in all, evenly spaced.
    Lin,
}

/// `.ac dec|oct|lin N fstart fstop`
#[derive(Debug, Clone, PartialEq)]
pub struct AcCard {
    pub spacing: AcSpacing,
    pub points: Value,
    pub fstart: Value,
    pub fstop: Value,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ParamAssign {
    pub name: String,
    pub value: Value,
}

#[derive(Debug, Clone, PartialEq)]
pub struct IcEntry {
    pub node: String,
    pub value: Value,
}

#[derive(Debug, Clone, PartialEq)]
pub struct OptionEntry {
    pub name: String,
    pub value: OptionValue,
}

#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// `.options noacct` (no `=`)
    Flag,
    Number(Value),
    /// `method=gear`
    Word(String),
}

/// `.tran TSTEP TSTOP [TSTART [TMAX]] [UIC]`
#[derive(Debug, Clone, PartialEq)]
pub struct TranCard {
    pub tstep: Value,
    pub tstop: Value,
    pub tstart: Option<Value>,
    pub tmax: Option<Value>,
    pub uic: bool,
    pub span: Span,
}

/// `.model NAME TYPE(p=v …)`; `kind` as written (`D`, `sidiode`).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDef {
    pub name: String,
    pub kind: String,
    pub params: Vec<ParamAssign>,
    pub span: Span,
}

/// `.subckt NAME ports… [p=v …]` … `.ends`
#[derive(Debug, Clone, PartialEq)]
pub struct SubcktDef {
    pub name: String,
    pub ports: Vec<String>,
    pub params: Vec<ParamAssign>,
    pub items: Vec<Item>,
    pub span: Span,
}

/// An element card: its name as written (`R1`, `Vlv`, `a1`, `X3`) and what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    pub name: String,
    pub kind: ElementKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ElementKind {
    /// `R n+ n- value`
    Resistor { nodes: [String; 2], value: Value },
    /// `C n+ n- value [ic=v]`
    Capacitor {
        nodes: [String; 2],
        value: Value,
        ic: Option<Value>,
    },
    /// `L n+ n- value [ic=i]`
    Inductor {
        nodes: [String; 2],
        value: Value,
        ic: Option<Value>,
    },
    /// `D n+ n- MODEL [area] [off] [ic=vd]`
    Diode {
        nodes: [String; 2],
        model: String,
        area: Option<Value>,
        off: bool,
        ic: Option<Value>,
    },
    /// XSPICE code-model instance `A… n+ n- MODEL` (only `sidiode` models are supported).
    CodeModel { nodes: Vec<String>, model: String },
    /// `V n+ n- [[DC] v] [PULSE(…)|SIN(…)|PWL(…) [r=] [td=]]`
    VSource {
        nodes: [String; 2],
        source: Box<SourceSpec>,
    },
    /// `I n+ n- …` (same forms as V)
    ISource {
        nodes: [String; 2],
        source: Box<SourceSpec>,
    },
    /// `E n+ n- nc+ nc- gain` (output [`ControlledOutput::Voltage`]) or
    /// `G n+ n- nc+ nc- gm` ([`ControlledOutput::Current`]): `gain` times v(nc+, nc-).
    VoltageControlled {
        output: ControlledOutput,
        nodes: [String; 2],
        control: [String; 2],
        gain: Value,
    },
    /// `F n+ n- Vctrl gain` (output [`ControlledOutput::Current`]) or `H n+ n- Vctrl r`
    /// ([`ControlledOutput::Voltage`]): `gain` times the branch current of `source`.
    CurrentControlled {
        output: ControlledOutput,
        nodes: [String; 2],
        source: String,
        gain: Value,
    },
    /// `B n+ n- V=expr` / `B n+ n- I=expr`, and `E n+ n- VALUE=expr` (voltage) /
    /// `G n+ n- VALUE=expr` (current), which ngspice reads as the same thing.
    Behavioural {
        output: ControlledOutput,
        nodes: [String; 2],
        expr: Expr,
    },
    /// `X… nodes… SUBCKT [p=v …]`
    SubcktCall {
        nodes: Vec<String>,
        subckt: String,
        params: Vec<ParamAssign>,
    },
}

/// The value part of an independent source.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceSpec {
    /// `DC v` or a bare leading value.
    pub dc: Option<Value>,
    pub transient: Option<TranFunction>,
    /// `AC mag [phase]` (phase in degrees) for the small-signal analysis.
    pub ac: Option<Box<AcSource>>,
}

/// `AC mag [phase]` of an independent source.
#[derive(Debug, Clone, PartialEq)]
pub struct AcSource {
    pub magnitude: Value,
    /// Degrees.
    pub phase: Option<Value>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum TranFunction {
    /// `PULSE(V1 V2 TD TR TF PW PER [NP])`: the values as written (trailing ones may be missing).
    Pulse(Vec<Value>),
    /// `SIN(VO VA FREQ TD THETA PHASE)`: as written, trailing ones may be missing.
    Sin(Vec<Value>),
    /// `PWL(t1 v1 t2 v2 …) [r=t] [td=t]`
    Pwl {
        points: Vec<(Value, Value)>,
        repeat: Option<Value>,
        delay: Option<Value>,
    },
}

impl Deck {
    /// `file:line:col` of a span, for diagnostics.
    pub fn location(&self, span: Span) -> String {
        let file = self
            .files
            .get(span.file as usize)
            .map(String::as_str)
            .unwrap_or("<deck>");
        format!("{file}:{}:{}", span.line, span.col)
    }
}
