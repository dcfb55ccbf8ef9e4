//! The built-in functions of expressions: their names (case-insensitive), how many arguments
//! each takes, and the names ngspice knows that hemospice refuses with a clear message.
//!
//! The table is the union of ngspice 39's B-source functions (`ptfuncs.c`: abs … pwl,
//! `ternary_fcn`) and its `.param` functions (numparam: `sqr`, `int`, `arctan`), so one parser
//! serves both kinds of expression. Where the two define the same name differently (`pow`,
//! `pwr`), [`crate::expr::Dialect`] chooses; see the module documentation of `crate::expr`.

/// A built-in function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    Abs,
    Sgn,
    Sqrt,
    Exp,
    /// `ln` and `log` (both natural).
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
    /// `asin`
    Asin,
    Acos,
    /// `atan` and `arctan`
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Asinh,
    Acosh,
    Atanh,
    /// Unit step: 0 below 0, 0.5 at 0, 1 above.
    U,
    /// Clamped ramp: 0 below 0, x on [0, 1], 1 above.
    U2,
    /// Ramp: 0 below 0, x above.
    Uramp,
    Floor,
    Ceil,
    /// Round half to even.
    Nint,
    /// Truncate toward zero.
    Int,
    /// x².
    Sqr,
    Pow,
    Pwr,
    Min,
    Max,
    /// `pwl(x, x0, y0, x1, y1, …)`
    Pwl,
    /// `ternary_fcn(c, a, b)`, the same as `c ? a : b`.
    TernaryFcn,
    /// `eq0(x)` … `le0(x)`: 1 where x = 0 (≠ 0, > 0, < 0, ≥ 0, ≤ 0), else 0; ngspice builds
    /// its comparisons from them and lets B sources call them.
    Eq0,
    Ne0,
    Gt0,
    Lt0,
    Ge0,
    Le0,
    /// `ddt(x)`: the time derivative of x in a transient analysis, 0 elsewhere (see
    /// `crate::expr` for ngspice's lagged difference).
    Ddt,
}

/// How many arguments a function takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    Exactly(usize),
    /// `x` then two or more `(x, y)` pairs: an odd count, at least 5.
    Pwl,
}

/// What a name in call position is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lookup {
    Known(Func),
    /// A function of ngspice that hemospice does not implement (the name as ngspice spells it).
    Unsupported(&'static str),
    Unknown,
}

const TABLE: &[(&str, Func)] = &[
    ("abs", Func::Abs),
    ("sgn", Func::Sgn),
    ("sqrt", Func::Sqrt),
    ("exp", Func::Exp),
    ("ln", Func::Ln),
    ("log", Func::Ln),
    ("log10", Func::Log10),
    ("sin", Func::Sin),
    ("cos", Func::Cos),
    ("tan", Func::Tan),
    ("asin", Func::Asin),
    ("acos", Func::Acos),
    ("atan", Func::Atan),
    ("arctan", Func::Atan),
    ("sinh", Func::Sinh),
    ("cosh", Func::Cosh),
    ("tanh", Func::Tanh),
    ("asinh", Func::Asinh),
    ("acosh", Func::Acosh),
    ("atanh", Func::Atanh),
    ("u", Func::U),
    ("u2", Func::U2),
    ("uramp", Func::Uramp),
    ("floor", Func::Floor),
    ("ceil", Func::Ceil),
    ("nint", Func::Nint),
    ("int", Func::Int),
    ("sqr", Func::Sqr),
    ("pow", Func::Pow),
    ("pwr", Func::Pwr),
    ("min", Func::Min),
    ("max", Func::Max),
    ("pwl", Func::Pwl),
    ("ternary_fcn", Func::TernaryFcn),
    ("eq0", Func::Eq0),
    ("ne0", Func::Ne0),
    ("gt0", Func::Gt0),
    ("lt0", Func::Lt0),
    ("ge0", Func::Ge0),
    ("le0", Func::Le0),
    ("ddt", Func::Ddt),
];

/// ngspice functions refused with "… is not supported": time integrals, statistical
/// functions, and table look-ups of other simulators.
const UNSUPPORTED: &[&str] = &[
    "idt", "sdt", "agauss", "gauss", "aunif", "unif", "limit", "rand", "table", "tbl", "if", "stp",
    "buf", "inv", "uplim", "dnlim",
];

impl Func {
    /// Look a name up, ignoring case.
    pub fn lookup(name: &str) -> Lookup {
        if let Some(&(_, f)) = TABLE.iter().find(|(n, _)| n.eq_ignore_ascii_case(name)) {
            return Lookup::Known(f);
        }
        match UNSUPPORTED.iter().find(|n| n.eq_ignore_ascii_case(name)) {
            Some(n) => Lookup::Unsupported(n),
            None => Lookup::Unknown,
        }
    }

    /// The function's name as messages spell it.
    pub fn name(self) -> &'static str {
        TABLE
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("?", |(n, _)| n)
    }

    pub fn arity(self) -> Arity {
        match self {
            Func::Pow | Func::Pwr | Func::Min | Func::Max => Arity::Exactly(2),
            Func::TernaryFcn => Arity::Exactly(3),
            Func::Pwl => Arity::Pwl,
            _ => Arity::Exactly(1),
        }
    }

    /// Whether `count` arguments are right for this function.
    pub fn accepts(self, count: usize) -> bool {
        match self.arity() {
            Arity::Exactly(n) => count == n,
            Arity::Pwl => count >= 5 && count % 2 == 1,
        }
    }

    /// "takes 2 arguments", for messages.
    pub fn arity_text(self) -> String {
        match self.arity() {
            Arity::Exactly(1) => "takes 1 argument".into(),
            Arity::Exactly(n) => format!("takes {n} arguments"),
            Arity::Pwl => "takes x and two or more (x, y) points: pwl(x, x0, y0, x1, y1, …)".into(),
        }
    }

    /// All names, for the "unknown function" message.
    pub fn names() -> impl Iterator<Item = &'static str> {
        TABLE.iter().map(|(n, _)| *n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_ignores_case_and_knows_aliases() {
        assert_eq!(Func::lookup("SQRT"), Lookup::Known(Func::Sqrt));
        assert_eq!(Func::lookup("log"), Lookup::Known(Func::Ln));
        assert_eq!(Func::lookup("ArcTan"), Lookup::Known(Func::Atan));
        assert_eq!(Func::lookup("DDT"), Lookup::Known(Func::Ddt));
        assert_eq!(Func::lookup("idt"), Lookup::Unsupported("idt"));
        assert_eq!(Func::lookup("foo"), Lookup::Unknown);
        for name in Func::names() {
            assert!(matches!(Func::lookup(name), Lookup::Known(_)), "{name}");
        }
    }

    #[test]
    fn arity() {
        assert!(Func::Sin.accepts(1) && !Func::Sin.accepts(2));
        assert!(Func::Max.accepts(2) && !Func::Max.accepts(3));
        assert!(Func::TernaryFcn.accepts(3));
        assert!(Func::Pwl.accepts(5) && Func::Pwl.accepts(7));
        assert!(!Func::Pwl.accepts(3) && !Func::Pwl.accepts(6));
    }
}
