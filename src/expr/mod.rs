//! Expressions compiled once into a flat program, evaluated with exact derivatives and no
//! allocation: the evaluator of behavioural sources (`B`, `E`/`G … VALUE=`) and of `.param`
//! and `{…}` values.
//!
//! ```text
//! ast::Expr ──compile(expr, Context)──▶ Program ──eval(controls, time, scratch, grad)──▶ value, ∂value/∂controls
//!            .param names folded to constants,
//!            v(n)/i(s) → control slots
//! ```
//!
//! **Program.** Three-address code over a register file ([`Program`]): the Young–Tsai drop
//! `Rv*i(vs) + kt*abs(i(vs))*i(vs)` is three instructions, the double-Hill elastance of
//! `benches/expr.rs` twenty. Constants are folded at compile time (a `.param`
//! expression compiles to a constant), linear parts are fused into single instructions (see
//! `linear`), an operator with a constant operand carries it inline, and the ternary (also
//! `ternary_fcn`) jumps, so only the chosen branch runs — as in ngspice, an error in the branch
//! not taken does not count. Every distinct node of a `v(n)`/`v(n1, n2)` and every element of
//! an `i(x)` is one control slot ([`Control`]), listed by [`Program::controls`] in order of
//! first use with the span of that use (uses in a branch dropped for a constant condition
//! included). `v(a, b)` is `v(a) − v(b)`, two slots, as in ngspice: each slot is one unknown
//! of the circuit (the ground node appears as a slot too; its value is 0). Names compare
//! case-insensitively.
//!
//! **Derivatives.** [`Program::eval`] computes, alongside the value, the derivative with
//! respect to every control by forward-mode automatic differentiation: each register carries
//! its gradient. A zero incoming derivative contributes exactly zero (0 · ∞ is 0 here), which
//! is what ngspice's symbolic differentiation gives for a subexpression that does not depend on
//! a control. The rules are ngspice's (`inpptree.c`), where it has them:
//! - `a/b`: (b·da − a·db) / (b² + guard) (the guarded division below);
//! - `a^b`, `pow(a,b)` with a constant exponent c: c·pwr(a, c−1)·da; `pwr(a,c)`:
//!   c·|a|^(c−1)·da; with a constant base: value·ln|a|·db; otherwise
//!   value·(b·da/a + ln|a|·db), `/` and `ln` guarded as below;
//! - `abs`: sgn(x) (0 at 0); `uramp`: u(x) (so 0.5 at 0); `u2`: u(x) − u(x−1);
//!   `u`, `sgn`, `floor`, `ceil`, `nint`, `int`, `eq0` … `le0`, comparisons, `!`, `&&`, `||`:
//!   0;
//! - `min(a,b)`: da where a − b < 0, else db; `max(a,b)`: da where a − b > 0, else db;
//! - `ddt`: 0 (ngspice's too: a `ddt` enters Newton as a known value);
//! - ternary: the derivative of the branch taken;
//! - `pwl`: the slope of the segment the value comes from (at a corner, the right-hand one;
//!   beyond the ends, the end segments');
//! - `sqrt`: 1/(2·sqrt x), `ln`: 1/x, `log10`: log10(e)/x, `asin`, `acos`, `atan`, `atanh`,
//!   `asinh`, `acosh` by their usual formulas, all with the guarded division; `tan`: 1 + tan²;
//!   `tanh`: 1 − tanh²; `exp`: exp with the saturation below.
//!
//! A derivative can still be infinite or NaN where the function has none (`sqrt` at 0 gives
//! 1e32 through the guard, `a^0.5` at 0 gives +∞); it is returned as computed, and the caller
//! decides (ngspice would stop there).
//!
//! **Memory.** `ddt(x)` is the one call whose value depends on earlier evaluations: ngspice's
//! lagged difference of x over the last accepted step (`ddt`, which has the equations). Its
//! records live in the [`Scratch`]; [`Program::record_time_point`] is the first look at a new
//! transient time point, [`Scratch::clear_history`] the start of a transient, and every other
//! evaluation only reads them ([`Program::has_history`] says whether there are any).
//!
//! **Domain, B sources** ([`Dialect::Behavioural`], measured on ngspice 39.3, see
//! golden/NGSPICE-FACTS.md §10):
//! - division moves the divisor away from 0 by gmin·1e-20 (1e-32 at the default gmin):
//!   `1/0` is 1e32, `0/0` is 0, `-1/0` is −1e32;
//! - `^`, `**` and `pow` are |a|^b (`(-2)^3` = 8, `(-8)^(1/3)` = 2); `pwr(a,b)` is
//!   sign(a)·|a|^b (`pwr(-2,2)` = −4);
//! - `ln`/`log` and `log10` of 0 are −1e99; `exp(x)` for x > 227.9559 is 1e99;
//! - `sin`, `cos` reduce their argument modulo 2π and `tan` modulo π first, as ngspice does;
//! - `u(0)` = 0.5, `nint` rounds half to even, `log` is the natural logarithm;
//! - `pi` and `e` are constants, `temper` the circuit temperature (°C), `hertz` 0 (there is
//!   no AC analysis), `time` the simulation time;
//! - an error ([`DomainError`]) wherever ngspice reports "out of range": a result of +∞
//!   (`ln`/`log10`/`sqrt` of a negative number, `0^-1`, `1e200*1e200`, `cosh(1000)`,
//!   `atanh(1)`); also, unlike ngspice, a NaN result (`asin(2)`), which ngspice carries into
//!   its matrix and then fails to converge on. −∞ passes, as in ngspice.
//!
//! **Domain, `.param`** ([`Dialect::Param`], numparam): plain IEEE arithmetic, `pow(a,b)` is
//! C's pow (−8 for `pow(-2,3)`, NaN for a negative base with a fractional exponent), `pwr(a,b)`
//! and `^` are |a|^b, and any result that is not finite is an error. `0 == 1 < 2` groups as
//! `(0 == 1) < 2` there (see `crate::parse`). `temper` is the circuit temperature (ngspice
//! evaluates such values at it); `time`, `hertz`, `v()` and `i()` are refused.
//!
//! **Breakpoints.** [`Program::time_breakpoints`] lists where the value can jump or kink in
//! time alone: the zero of the argument of `u`, `u2` (also at 1), `uramp`, `sgn`, `abs`,
//! `eq0` … `le0`, of a
//! comparison's difference, `!`, `&&`, `||`, `min`/`max` (where the operands cross) and of a
//! ternary condition; the corners of `pwl`; and the integer (for `nint`, half-integer)
//! crossings of `floor`, `ceil`, `int`, `nint` as a periodic train — each only where that
//! argument is affine in time (a·time + b with constants a ≠ 0 and b). Anything else gives
//! none.

mod compile;
mod ddt;
mod eval;
mod func;
mod linear;
mod math;
mod program;
mod verify;

pub use compile::{compile, CompileError, Context};
pub use eval::Scratch;
pub use func::{Arity, Func, Lookup};
pub use math::Dialect;
pub use program::{Control, ControlKind, DomainError, Program, TimeBreak};

#[cfg(test)]
mod tests;
