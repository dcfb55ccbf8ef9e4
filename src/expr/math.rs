//! The scalar semantics of every operator and function, in the two dialects, and their
//! partial derivatives (the rules are listed in the documentation of `crate::expr`).
//!
//! Values follow ngspice 39.3's `ptfuncs.c` (B sources) and numparam's `xpressn.c`
//! (`.param`); the derivatives follow the symbolic rules of ngspice's `inpptree.c`, evaluated
//! pointwise (so a derivative divides with the same guarded division as a value does).

use super::func::Func;

/// Which of ngspice's two evaluators an expression follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// B sources and `E`/`G … VALUE=` (ngspice's ASRC parse trees).
    Behavioural,
    /// `.param` and `{…}` values (ngspice's numparam).
    Param,
}

/// `exp` saturates to this value above [`EXP_ARG_MAX`] (ngspice `PTexp`).
pub(crate) const EXP_MAX: f64 = 1e99;
/// The largest argument `exp` evaluates (ngspice `PTexp`: exp(227.96) ≈ 1e99).
pub(crate) const EXP_ARG_MAX: f64 = 227.955_924_2;
/// `ln`/`log10` of exactly 0 in a B source (ngspice `PTlog`: "don't bail out").
pub(crate) const LOG_OF_ZERO: f64 = -1e99;

/// The arithmetic a compiled program runs with: the dialect and the divisor guard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Arith {
    pub dialect: Dialect,
    /// Added to (subtracted from) every non-negative (negative) divisor in a B source:
    /// ngspice's `PTfudge_factor`, gmin · 1e-20.
    pub fudge: f64,
}

/// Binary operations of the bytecode (operators, and the two-argument functions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    /// |a|^b: `^`, `**`, B-source `pow`, `.param` `pwr`.
    PowAbs,
    /// sign(a)·|a|^b: B-source `pwr`.
    PowSigned,
    /// C's pow(a, b) (NaN for a negative base and a fractional exponent): `.param` `pow`.
    PowC,
    Min,
    Max,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    And,
    Or,
}

impl Bin {
    /// The operator or function as messages write it.
    pub fn symbol(self) -> &'static str {
        match self {
            Bin::Add => "+",
            Bin::Sub => "-",
            Bin::Mul => "*",
            Bin::Div => "/",
            Bin::PowAbs => "^",
            Bin::PowSigned => "pwr",
            Bin::PowC => "pow",
            Bin::Min => "min",
            Bin::Max => "max",
            Bin::Eq => "==",
            Bin::Ne => "!=",
            Bin::Lt => "<",
            Bin::Le => "<=",
            Bin::Gt => ">",
            Bin::Ge => ">=",
            Bin::And => "&&",
            Bin::Or => "||",
        }
    }
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// `x - (int)(x / limit) * limit`, ngspice's argument reduction for sin, cos and tan; a
/// quotient outside `i32` (undefined behaviour in C) is left unreduced.
fn modulus(x: f64, limit: f64) -> f64 {
    let q = (x / limit).trunc();
    if q.abs() < 2_147_483_648.0 {
        x - q * limit
    } else {
        x
    }
}

/// ngspice's unit step: 0.5 at 0.
pub(crate) fn ustep(x: f64) -> f64 {
    if x < 0.0 {
        0.0
    } else if x > 0.0 {
        1.0
    } else {
        0.5
    }
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Arith {
    fn behavioural(self) -> bool {
        self.dialect == Dialect::Behavioural
    }

    /// `a / b`; in a B source the divisor is moved away from 0 by the fudge (so 1/0 is 1e32
    /// at the default gmin), and a divisor that stays 0 gives +∞ (ngspice's `HUGE`).
    #[inline]
    pub fn div(self, a: f64, b: f64) -> f64 {
        if !self.behavioural() {
            return a / b;
        }
        let b = if b >= 0.0 {
            b + self.fudge
        } else {
            b - self.fudge
        };
        if b == 0.0 {
            f64::INFINITY
        } else {
            a / b
        }
    }

    /// A logarithm in the dialect: B sources give −1e99 at 0 and +∞ (an error) below.
    fn log(self, x: f64, log: fn(f64) -> f64) -> f64 {
        if self.behavioural() {
            if x < 0.0 {
                return f64::INFINITY;
            }
            if x == 0.0 {
                return LOG_OF_ZERO;
            }
        }
        log(x)
    }

    fn ln(self, x: f64) -> f64 {
        self.log(x, f64::ln)
    }

    fn sqrt(self, x: f64) -> f64 {
        if self.behavioural() && x < 0.0 {
            return f64::INFINITY;
        }
        x.sqrt()
    }

    fn exp(self, x: f64) -> f64 {
        if self.behavioural() && x > EXP_ARG_MAX {
            return EXP_MAX;
        }
        x.exp()
    }

    fn sin(self, x: f64) -> f64 {
        if self.behavioural() {
            modulus(x, 2.0 * std::f64::consts::PI).sin()
        } else {
            x.sin()
        }
    }

    fn cos(self, x: f64) -> f64 {
        if self.behavioural() {
            modulus(x, 2.0 * std::f64::consts::PI).cos()
        } else {
            x.cos()
        }
    }

    fn tan(self, x: f64) -> f64 {
        if self.behavioural() {
            modulus(x, std::f64::consts::PI).tan()
        } else {
            x.tan()
        }
    }

    /// A one-argument function's value.
    #[inline]
    pub fn call(self, f: Func, x: f64) -> f64 {
        match f {
            Func::Abs => x.abs(),
            Func::Sgn => sgn(x),
            Func::Sqrt => self.sqrt(x),
            Func::Exp => self.exp(x),
            Func::Ln => self.ln(x),
            Func::Log10 => self.log(x, f64::log10),
            Func::Sin => self.sin(x),
            Func::Cos => self.cos(x),
            Func::Tan => self.tan(x),
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
            Func::Asinh => x.asinh(),
            Func::Acosh => x.acosh(),
            Func::Atanh => x.atanh(),
            Func::U => ustep(x),
            Func::U2 => x.clamp(0.0, 1.0),
            Func::Uramp => {
                if x < 0.0 {
                    0.0
                } else {
                    x
                }
            }
            Func::Floor => x.floor(),
            Func::Ceil => x.ceil(),
            Func::Nint => x.round_ties_even(),
            Func::Int => x.trunc(),
            Func::Sqr => x * x,
            Func::Eq0 => flag(x == 0.0),
            Func::Ne0 => flag(x != 0.0),
            Func::Gt0 => flag(x > 0.0),
            Func::Lt0 => flag(x < 0.0),
            Func::Ge0 => flag(x >= 0.0),
            Func::Le0 => flag(x <= 0.0),
            // Not one-argument functions of a value: never compiled to a one-argument call.
            Func::Pow
            | Func::Pwr
            | Func::Min
            | Func::Max
            | Func::Pwl
            | Func::TernaryFcn
            | Func::Ddt => f64::NAN,
        }
    }

    /// d f(x) / dx of a one-argument function (ngspice's rule where it has one).
    #[inline]
    pub fn call_derivative(self, f: Func, x: f64) -> f64 {
        let one_minus_sq = 1.0 - x * x;
        match f {
            Func::Abs => sgn(x),
            Func::Sqrt => self.div(1.0, 2.0 * self.sqrt(x)),
            Func::Exp => self.exp(x),
            Func::Ln => self.div(1.0, x),
            Func::Log10 => self.div(std::f64::consts::LOG10_E, x),
            Func::Sin => self.cos(x),
            Func::Cos => -self.sin(x),
            Func::Tan => {
                let t = self.tan(x);
                1.0 + t * t
            }
            Func::Asin => self.div(1.0, one_minus_sq.sqrt()),
            Func::Acos => self.div(-1.0, one_minus_sq.sqrt()),
            Func::Atan => self.div(1.0, x * x + 1.0),
            Func::Sinh => x.cosh(),
            Func::Cosh => x.sinh(),
            Func::Tanh => {
                let t = x.tanh();
                1.0 - t * t
            }
            Func::Asinh => self.div(1.0, (x * x + 1.0).sqrt()),
            Func::Acosh => self.div(1.0, (x * x - 1.0).sqrt()),
            Func::Atanh => self.div(1.0, one_minus_sq),
            Func::U2 => ustep(x) - ustep(x - 1.0),
            Func::Uramp => ustep(x),
            Func::Sqr => 2.0 * x,
            Func::Sgn
            | Func::U
            | Func::Eq0
            | Func::Ne0
            | Func::Gt0
            | Func::Lt0
            | Func::Ge0
            | Func::Le0
            | Func::Floor
            | Func::Ceil
            | Func::Nint
            | Func::Int
            | Func::Pow
            | Func::Pwr
            | Func::Min
            | Func::Max
            | Func::Pwl
            | Func::TernaryFcn
            | Func::Ddt => 0.0,
        }
    }

    /// A comparison: in a B source `a OP b` is `OP0(a - b)` (ngspice builds `gt0(a-b)`), so the
    /// difference is what is compared, and an overflowing difference is the error it is there.
    fn compare(self, a: f64, b: f64, op: Bin) -> f64 {
        let (x, y) = if self.behavioural() {
            let difference = a - b;
            if self.is_error(difference) {
                return difference;
            }
            (difference, 0.0)
        } else {
            (a, b)
        };
        flag(match op {
            Bin::Eq => x == y,
            Bin::Ne => x != y,
            Bin::Lt => x < y,
            Bin::Le => x <= y,
            Bin::Gt => x > y,
            _ => x >= y,
        })
    }

    /// A binary operation's value.
    #[inline]
    pub fn binary(self, op: Bin, a: f64, b: f64) -> f64 {
        match op {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => self.div(a, b),
            Bin::PowAbs => a.abs().powf(b),
            Bin::PowSigned => {
                if a < 0.0 {
                    -(-a).powf(b)
                } else {
                    a.powf(b)
                }
            }
            Bin::PowC => a.powf(b),
            Bin::Min => {
                if a > b {
                    b
                } else {
                    a
                }
            }
            Bin::Max => {
                if a > b {
                    a
                } else {
                    b
                }
            }
            Bin::Eq | Bin::Ne | Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge => self.compare(a, b, op),
            Bin::And => flag(a != 0.0 && b != 0.0),
            Bin::Or => flag(a != 0.0 || b != 0.0),
        }
    }

    /// The partial derivatives (∂/∂a, ∂/∂b) of a binary operation at (a, b), whose value is
    /// `value`. `a_const`/`b_const` say which operand is a compile-time constant: ngspice picks
    /// the rule for `^` by that (`c·pwr(a, c−1)` for a constant exponent).
    #[inline]
    pub fn binary_partials(
        self,
        op: Bin,
        a: f64,
        b: f64,
        value: f64,
        a_const: bool,
        b_const: bool,
    ) -> (f64, f64) {
        match op {
            Bin::Add => (1.0, 1.0),
            Bin::Sub => (1.0, -1.0),
            Bin::Mul => (b, a),
            Bin::Div => {
                let d = self.div(1.0, b * b);
                (b * d, -a * d)
            }
            Bin::PowAbs | Bin::PowSigned if self.behavioural() => {
                if b_const {
                    let lowered = if op == Bin::PowAbs {
                        Bin::PowSigned
                    } else {
                        Bin::PowAbs
                    };
                    (b * self.binary(lowered, a, b - 1.0), 0.0)
                } else if a_const && op == Bin::PowAbs {
                    (0.0, value * self.ln(a.abs()))
                } else {
                    (value * b * self.div(1.0, a), value * self.ln(a.abs()))
                }
            }
            Bin::PowAbs => (b * a.abs().powf(b - 1.0) * sgn(a), value * a.abs().ln()),
            Bin::PowSigned => (b * a.abs().powf(b - 1.0), value * a.abs().ln()),
            Bin::PowC => (b * a.powf(b - 1.0), value * a.ln()),
            Bin::Min => {
                if a - b < 0.0 {
                    (1.0, 0.0)
                } else {
                    (0.0, 1.0)
                }
            }
            Bin::Max => {
                if a - b > 0.0 {
                    (1.0, 0.0)
                } else {
                    (0.0, 1.0)
                }
            }
            Bin::Eq | Bin::Ne | Bin::Lt | Bin::Le | Bin::Gt | Bin::Ge | Bin::And | Bin::Or => {
                (0.0, 0.0)
            }
        }
    }

    /// Whether a result is a domain error: in a B source ngspice's `HUGE` (+∞) and NaN (which
    /// ngspice would carry into the matrix); in `.param` anything not finite.
    #[inline(always)]
    pub fn is_error(self, x: f64) -> bool {
        // `is_finite` is one comparison, which decides for every finite value.
        !x.is_finite() && (x != f64::NEG_INFINITY || !self.behavioural())
    }
}

/// A piecewise-linear table of `pwl(x, x0, y0, …)`: abscissae strictly increasing, at least
/// two points.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PwlTable {
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
}

impl PwlTable {
    /// The segment (k, k+1) ngspice's bisection picks for `x`: the last point at or below x,
    /// clamped to the first and last segment, so the ends extrapolate linearly.
    fn segment(&self, x: f64) -> usize {
        let (mut k0, mut k1) = (0, self.xs.len().saturating_sub(1));
        while k1 - k0 > 1 {
            let k = (k0 + k1) / 2;
            if self.xs.get(k).is_some_and(|&xk| xk > x) {
                k1 = k;
            } else {
                k0 = k;
            }
        }
        k0
    }

    /// Value and slope at `x`.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let k = self.segment(x);
        let (Some(&x0), Some(&x1), Some(&y0), Some(&y1)) = (
            self.xs.get(k),
            self.xs.get(k + 1),
            self.ys.get(k),
            self.ys.get(k + 1),
        ) else {
            return (f64::NAN, f64::NAN);
        };
        let slope = (y1 - y0) / (x1 - x0);
        (y0 + (y1 - y0) * (x - x0) / (x1 - x0), slope)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: Arith = Arith {
        dialect: Dialect::Behavioural,
        fudge: 1e-32,
    };
    const P: Arith = Arith {
        dialect: Dialect::Param,
        fudge: 0.0,
    };

    #[test]
    fn behavioural_values_measured_in_ngspice() {
        // golden/NGSPICE-FACTS.md §10: each value as ngspice 39.3 printed it.
        assert_eq!(B.div(1.0, 0.0), 1.0 / 1e-32);
        assert_eq!(B.div(-1.0, 0.0), -1.0 / 1e-32);
        assert_eq!(B.div(0.0, 0.0), 0.0);
        assert_eq!(B.call(Func::Ln, 0.0), -1e99);
        assert!(B.is_error(B.call(Func::Ln, -1.0)));
        assert!(B.is_error(B.call(Func::Sqrt, -4.0)));
        assert_eq!(B.call(Func::Exp, 300.0), 1e99);
        assert_eq!(B.call(Func::U, 0.0), 0.5);
        assert_eq!(B.binary(Bin::PowAbs, -2.0, 3.0), 8.0);
        assert_eq!(B.binary(Bin::PowSigned, -2.0, 2.0), -4.0);
        assert!(B.is_error(B.binary(Bin::PowAbs, 0.0, -1.0)));
        assert!(B.is_error(B.binary(Bin::Mul, 1e200, 1e200)));
        assert!(!B.is_error(B.binary(Bin::Mul, -1e200, 1e200)));
        assert!(B.is_error(B.call(Func::Cosh, 1000.0)));
        assert_eq!(B.call(Func::Nint, 2.5), 2.0);
        assert_eq!(B.call(Func::U2, 0.3), 0.3);
    }

    #[test]
    fn param_values_measured_in_ngspice() {
        assert_eq!(P.binary(Bin::PowC, -2.0, 3.0), -8.0);
        assert!(P.is_error(P.binary(Bin::PowC, -8.0, 1.0 / 3.0)));
        assert!(P.is_error(P.div(1.0, 0.0)));
        assert!(P.is_error(P.call(Func::Ln, 0.0)));
        assert!(P.is_error(P.call(Func::Sqrt, -4.0)));
        assert_eq!(P.call(Func::Int, -2.5), -2.0);
        assert_eq!(P.call(Func::Sqr, 3.0), 9.0);
    }

    #[test]
    fn sine_reduction_matches_the_plain_function_closely() {
        for x in [0.1, 7.0, -13.5, 1e3, 1e10] {
            assert!((B.call(Func::Sin, x) - x.sin()).abs() < 1e-6 * x.abs().max(1.0));
            assert!((B.call(Func::Cos, x) - x.cos()).abs() < 1e-6 * x.abs().max(1.0));
        }
    }

    #[test]
    fn pwl_extrapolates_and_takes_the_right_segment_at_corners() {
        let t = PwlTable {
            xs: vec![0.0, 1.0, 2.0],
            ys: vec![0.0, 1.0, 4.0],
        };
        assert_eq!(t.eval(-1.0), (-1.0, 1.0));
        assert_eq!(t.eval(3.0), (7.0, 3.0));
        assert_eq!(t.eval(1.0), (1.0, 3.0));
        assert_eq!(t.eval(0.5), (0.5, 1.0));
    }
}
