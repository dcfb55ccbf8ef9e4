//! Running a [`Program`]: a loop over its instructions with a value stack and, for
//! [`Program::eval`], one gradient row per stack slot (forward-mode differentiation: row `s`
//! holds ∂(value in slot s)/∂(control k) for every k). Nothing is allocated once the
//! [`Scratch`] has its size.

use super::math::Arith;
use super::program::{DomainError, Op, Program};

/// Working memory for evaluating a program: a value stack and its gradient rows. Made for a
/// program by [`Program::scratch`]; a smaller one (e.g. `Scratch::default()`) grows once, on
/// first use.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    values: Vec<f64>,
    grads: Vec<f64>,
}

impl Scratch {
    fn fit(&mut self, slots: usize, controls: usize) {
        if self.values.len() < slots {
            self.values.resize(slots, 0.0);
        }
        if self.grads.len() < slots * controls {
            self.grads.resize(slots * controls, 0.0);
        }
    }
}

/// `d · g`, but exactly 0 when `g` is 0: a part that does not depend on a control contributes
/// nothing to its derivative, even where `d` is infinite.
#[inline]
fn scaled(d: f64, g: f64) -> f64 {
    if g == 0.0 {
        0.0
    } else {
        d * g
    }
}

fn scale_row(row: &mut [f64], d: f64) {
    for g in row {
        *g = scaled(d, *g);
    }
}

impl Program {
    /// Scratch space sized for this program.
    pub fn scratch(&self) -> Scratch {
        let mut s = Scratch::default();
        s.fit(self.stack, self.controls.len());
        s
    }

    /// The value at `controls` (indexed as [`Program::controls`]) and `time`, and into
    /// `grad[k]` its derivative with respect to `controls[k]`. Missing controls read as NaN;
    /// a shorter `grad` receives the first derivatives.
    pub fn eval(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
        grad: &mut [f64],
    ) -> Result<f64, DomainError> {
        self.run::<true>(controls, time, scratch, grad)
    }

    /// The value only.
    pub fn value(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
    ) -> Result<f64, DomainError> {
        self.run::<false>(controls, time, scratch, &mut [])
    }

    fn domain_error(&self, pc: usize, args: [f64; 2], arity: u8, result: f64) -> DomainError {
        let op = match self.code.get(pc) {
            Some(Op::Neg) => "-",
            Some(Op::Call(f)) => f.name(),
            Some(Op::Bin(b) | Op::BinL(b, _) | Op::BinR(b, _)) => b.symbol(),
            Some(Op::Pwl(_)) => "pwl",
            _ => "?",
        };
        DomainError {
            op,
            args,
            arity,
            result,
            span: self.spans.get(pc).copied().flatten(),
        }
    }

    fn run<const GRAD: bool>(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
        grad: &mut [f64],
    ) -> Result<f64, DomainError> {
        let n = if GRAD { self.controls.len() } else { 0 };
        scratch.fit(self.stack, n);
        let values = &mut scratch.values[..self.stack];
        let grads = &mut scratch.grads[..self.stack * n];
        let arith: Arith = self.arith;
        // The stack holds `sp` values; `verify` (at compile time) guarantees every access
        // below is in bounds.
        let mut sp = 0usize;
        let mut pc = 0usize;
        while let Some(&op) = self.code.get(pc) {
            match op {
                Op::Const(c) => {
                    values[sp] = c;
                    if GRAD {
                        grads[sp * n..(sp + 1) * n].fill(0.0);
                    }
                    sp += 1;
                }
                Op::Time => {
                    values[sp] = time;
                    if GRAD {
                        grads[sp * n..(sp + 1) * n].fill(0.0);
                    }
                    sp += 1;
                }
                Op::Load(k) => {
                    let k = k as usize;
                    values[sp] = controls.get(k).copied().unwrap_or(f64::NAN);
                    if GRAD {
                        let row = &mut grads[sp * n..(sp + 1) * n];
                        row.fill(0.0);
                        if let Some(g) = row.get_mut(k) {
                            *g = 1.0;
                        }
                    }
                    sp += 1;
                }
                Op::Neg => {
                    let x = values[sp - 1];
                    let r = -x;
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [x, 0.0], 1, r));
                    }
                    values[sp - 1] = r;
                    if GRAD {
                        for g in &mut grads[(sp - 1) * n..sp * n] {
                            *g = -*g;
                        }
                    }
                }
                Op::Not => {
                    values[sp - 1] = if values[sp - 1] == 0.0 { 1.0 } else { 0.0 };
                    if GRAD {
                        grads[(sp - 1) * n..sp * n].fill(0.0);
                    }
                }
                Op::Call(f) => {
                    let x = values[sp - 1];
                    let r = arith.call(f, x);
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [x, 0.0], 1, r));
                    }
                    values[sp - 1] = r;
                    if GRAD {
                        let d = arith.call_derivative(f, x);
                        scale_row(&mut grads[(sp - 1) * n..sp * n], d);
                    }
                }
                Op::Bin(b) => {
                    let (x, y) = (values[sp - 2], values[sp - 1]);
                    let r = arith.binary(b, x, y);
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [x, y], 2, r));
                    }
                    if GRAD {
                        let (da, db) = arith.binary_partials(b, x, y, r, false, false);
                        let (lower, upper) = grads.split_at_mut((sp - 1) * n);
                        let row_a = &mut lower[(sp - 2) * n..];
                        for (ga, gb) in row_a.iter_mut().zip(&upper[..n]) {
                            *ga = scaled(da, *ga) + scaled(db, *gb);
                        }
                    }
                    sp -= 1;
                    values[sp - 1] = r;
                }
                Op::BinL(b, c) => {
                    let y = values[sp - 1];
                    let r = arith.binary(b, c, y);
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [c, y], 2, r));
                    }
                    values[sp - 1] = r;
                    if GRAD {
                        let (_, db) = arith.binary_partials(b, c, y, r, true, false);
                        scale_row(&mut grads[(sp - 1) * n..sp * n], db);
                    }
                }
                Op::BinR(b, c) => {
                    let x = values[sp - 1];
                    let r = arith.binary(b, x, c);
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [x, c], 2, r));
                    }
                    values[sp - 1] = r;
                    if GRAD {
                        let (da, _) = arith.binary_partials(b, x, c, r, false, true);
                        scale_row(&mut grads[(sp - 1) * n..sp * n], da);
                    }
                }
                Op::Pwl(k) => {
                    let x = values[sp - 1];
                    let (r, slope) = self
                        .tables
                        .get(k as usize)
                        .map_or((f64::NAN, f64::NAN), |t| t.eval(x));
                    if arith.is_error(r) {
                        return Err(self.domain_error(pc, [x, 0.0], 1, r));
                    }
                    values[sp - 1] = r;
                    if GRAD {
                        scale_row(&mut grads[(sp - 1) * n..sp * n], slope);
                    }
                }
                Op::JumpIfZero(target) => {
                    sp -= 1;
                    if values[sp] == 0.0 {
                        pc = target as usize;
                        continue;
                    }
                }
                Op::Jump(target) => {
                    pc = target as usize;
                    continue;
                }
            }
            pc += 1;
        }
        if GRAD {
            for (out, g) in grad.iter_mut().zip(&grads[..n]) {
                *out = *g;
            }
        }
        Ok(values[0])
    }
}
