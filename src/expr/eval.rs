//! Running a [`Program`]: a loop over its instructions with a register file and, for
//! [`Program::eval`], one gradient row per register (forward-mode differentiation: row `r`
//! holds ∂(register r)/∂(control k) for every k). Nothing is allocated once the [`Scratch`]
//! has its size.
//!
//! The loop is generic over how rows are stored ([`Rows`]): none for [`Program::value`],
//! fixed-size arrays for up to [`FIXED_ROWS`] controls (the common case, so the per-control
//! loops unroll), and slices of a flat buffer beyond that.

use super::ddt::DdtCell;
use super::math::{Arith, Bin};
use super::program::{DomainError, Op, Output, Program, Reg};

/// Working memory for evaluating a program: a register file and its gradient rows, and the
/// memory of its `ddt` calls (which lasts from one evaluation to the next, see
/// [`Program::record_time_point`]). Made for a program by [`Program::scratch`]; a smaller one
/// (e.g. `Scratch::default()`) grows once, on first use.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    values: Vec<f64>,
    grads: Vec<f64>,
    ddt: Vec<DdtCell>,
}

impl Scratch {
    #[inline]
    fn fit(&mut self, slots: usize, controls: usize) {
        if self.values.len() < slots {
            self.values.resize(slots, 0.0);
        }
        if self.grads.len() < slots * controls {
            self.grads.resize(slots * controls, 0.0);
        }
    }

    fn fit_ddt(&mut self, calls: usize) {
        if self.ddt.len() < calls {
            self.ddt.resize(calls, DdtCell::default());
        }
    }

    /// Forget every `ddt` call's record: the state before a transient analysis, where every
    /// `ddt` is 0.
    pub fn clear_history(&mut self) {
        self.ddt.fill(DdtCell::default());
    }
}

/// What a run does with the `ddt` records.
#[derive(Clone, Copy, PartialEq, Eq)]
enum History {
    Read,
    /// The first evaluation at a transient time point: record it.
    Record,
}

/// The register file and the `ddt` records of one run.
struct Registers<'s> {
    values: &'s mut [f64],
    ddt: &'s mut [DdtCell],
    history: History,
}

/// Programs with at most this many controls keep their gradient rows in arrays.
const FIXED_ROWS: usize = 4;

/// `d · g`, but exactly 0 when `g` is 0: a part that does not depend on a control contributes
/// nothing to its derivative, even where `d` is infinite.
#[inline(always)]
fn scaled(d: f64, g: f64) -> f64 {
    if g == 0.0 {
        0.0
    } else {
        d * g
    }
}

/// The gradient rows of the registers.
trait Rows {
    /// Whether derivatives are wanted at all.
    const ACTIVE: bool;
    fn zero(&mut self, dst: usize);
    /// Row of control `k`: e_k.
    fn unit(&mut self, dst: usize, k: usize);
    /// Row `dst` := d · row `a`.
    fn scale(&mut self, dst: usize, a: usize, d: f64);
    /// Row `dst` := da · row `a` + db · row `b`.
    fn combine(&mut self, dst: usize, a: usize, da: f64, b: usize, db: f64);
    /// Copy row `r` into `out`.
    fn result(&self, r: usize, out: &mut [f64]);
}

/// No derivatives.
struct NoRows;

impl Rows for NoRows {
    const ACTIVE: bool = false;
    fn zero(&mut self, _: usize) {}
    fn unit(&mut self, _: usize, _: usize) {}
    fn scale(&mut self, _: usize, _: usize, _: f64) {}
    fn combine(&mut self, _: usize, _: usize, _: f64, _: usize, _: f64) {}
    fn result(&self, _: usize, _: &mut [f64]) {}
}

/// Rows of exactly `N` controls.
struct Fixed<'s, const N: usize>(&'s mut [[f64; N]]);

impl<const N: usize> Rows for Fixed<'_, N> {
    const ACTIVE: bool = true;

    #[inline(always)]
    fn zero(&mut self, dst: usize) {
        self.0[dst] = [0.0; N];
    }

    #[inline(always)]
    fn unit(&mut self, dst: usize, k: usize) {
        let row = &mut self.0[dst];
        *row = [0.0; N];
        if let Some(g) = row.get_mut(k) {
            *g = 1.0;
        }
    }

    #[inline(always)]
    fn scale(&mut self, dst: usize, a: usize, d: f64) {
        let ra = self.0[a];
        self.0[dst] = ra.map(|g| scaled(d, g));
    }

    #[inline(always)]
    fn combine(&mut self, dst: usize, a: usize, da: f64, b: usize, db: f64) {
        let (ra, rb) = (self.0[a], self.0[b]);
        let row = &mut self.0[dst];
        for k in 0..N {
            row[k] = scaled(da, ra[k]) + scaled(db, rb[k]);
        }
    }

    fn result(&self, r: usize, out: &mut [f64]) {
        if let Some(row) = self.0.get(r) {
            for (o, g) in out.iter_mut().zip(row) {
                *o = *g;
            }
        }
    }
}

/// Rows of `n` controls in a flat buffer.
struct Flat<'s> {
    rows: &'s mut [f64],
    n: usize,
}

impl Flat<'_> {
    fn range(&self, r: usize) -> std::ops::Range<usize> {
        r * self.n..(r + 1) * self.n
    }
}

impl Rows for Flat<'_> {
    const ACTIVE: bool = true;

    fn zero(&mut self, dst: usize) {
        let range = self.range(dst);
        self.rows[range].fill(0.0);
    }

    fn unit(&mut self, dst: usize, k: usize) {
        let range = self.range(dst);
        let row = &mut self.rows[range];
        row.fill(0.0);
        if let Some(g) = row.get_mut(k) {
            *g = 1.0;
        }
    }

    fn scale(&mut self, dst: usize, a: usize, d: f64) {
        for k in 0..self.n {
            let g = self.rows[a * self.n + k];
            self.rows[dst * self.n + k] = scaled(d, g);
        }
    }

    fn combine(&mut self, dst: usize, a: usize, da: f64, b: usize, db: f64) {
        for k in 0..self.n {
            let (ga, gb) = (self.rows[a * self.n + k], self.rows[b * self.n + k]);
            self.rows[dst * self.n + k] = scaled(da, ga) + scaled(db, gb);
        }
    }

    fn result(&self, r: usize, out: &mut [f64]) {
        for (o, g) in out.iter_mut().zip(&self.rows[self.range(r)]) {
            *o = *g;
        }
    }
}

impl Program {
    /// Scratch space sized for this program.
    pub fn scratch(&self) -> Scratch {
        let mut s = Scratch::default();
        s.fit(self.registers, self.controls.len());
        s.fit_ddt(self.ddt_calls);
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
        let n = self.controls.len();
        scratch.fit(self.registers, n);
        scratch.fit_ddt(self.ddt_calls);
        let rows = &mut scratch.grads[..self.registers * n];
        let mut regs = Registers {
            values: &mut scratch.values[..self.registers],
            ddt: &mut scratch.ddt[..self.ddt_calls],
            history: History::Read,
        };
        let regs = &mut regs;
        match n {
            0 => self.run(controls, time, regs, NoRows, grad),
            1 => self.run(
                controls,
                time,
                regs,
                Fixed::<1>(rows.as_chunks_mut().0),
                grad,
            ),
            2 => self.run(
                controls,
                time,
                regs,
                Fixed::<2>(rows.as_chunks_mut().0),
                grad,
            ),
            3 => self.run(
                controls,
                time,
                regs,
                Fixed::<3>(rows.as_chunks_mut().0),
                grad,
            ),
            FIXED_ROWS => self.run(
                controls,
                time,
                regs,
                Fixed::<FIXED_ROWS>(rows.as_chunks_mut().0),
                grad,
            ),
            _ => self.run(controls, time, regs, Flat { rows, n }, grad),
        }
    }

    /// The value only.
    pub fn value(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
    ) -> Result<f64, DomainError> {
        self.value_with(controls, time, scratch, History::Read)
    }

    /// The first evaluation at transient time point `time > 0` (or at the initial point,
    /// `time = 0`), `controls` being the solution Newton starts from (that of the point
    /// before): every `ddt` call reached records its argument, as ngspice's does at its first
    /// evaluation at a new time (see `super::ddt`). Returns the value there.
    pub fn record_time_point(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
    ) -> Result<f64, DomainError> {
        self.value_with(controls, time, scratch, History::Record)
    }

    fn value_with(
        &self,
        controls: &[f64],
        time: f64,
        scratch: &mut Scratch,
        history: History,
    ) -> Result<f64, DomainError> {
        scratch.fit(self.registers, 0);
        scratch.fit_ddt(self.ddt_calls);
        let mut regs = Registers {
            values: &mut scratch.values[..self.registers],
            ddt: &mut scratch.ddt[..self.ddt_calls],
            history,
        };
        self.run(controls, time, &mut regs, NoRows, &mut [])
    }

    /// The domain error of instruction `pc`, which failed: its operands are still in
    /// `values` (no register is overwritten), so the failing step is recomputed.
    fn domain_error(&self, pc: usize, values: &[f64]) -> DomainError {
        let arith = self.arith;
        let get = |r: Reg| values.get(r as usize).copied().unwrap_or(f64::NAN);
        let error = |op: &'static str, args: [f64; 2], arity: u8, result: f64| DomainError {
            op,
            args,
            arity,
            result,
            span: self.spans.get(pc).copied().flatten(),
        };
        // The first failing step of `k·x`, `+ y`: products first, then sums, in order.
        let linear = |parts: &[(f64, f64)], k0: f64| {
            let mut sum: Option<f64> = None;
            for &(k, x) in parts {
                let p = if k == 1.0 { x } else { k * x };
                if arith.is_error(p) {
                    return error("*", [k, x], 2, p);
                }
                if let Some(s) = sum {
                    let t = s + p;
                    if arith.is_error(t) {
                        return error("+", [s, p], 2, t);
                    }
                    sum = Some(t);
                } else {
                    sum = Some(p);
                }
            }
            let s = sum.unwrap_or(0.0);
            error("+", [s, k0], 2, s + k0)
        };
        match self.code.get(pc).copied() {
            Some(Op::Lin1 { a, ka, k0, .. }) => linear(&[(ka, get(a))], k0),
            Some(Op::Lin2 {
                a, ka, b, kb, k0, ..
            }) => linear(&[(ka, get(a)), (kb, get(b))], k0),
            Some(Op::Mul { a, b, k, .. }) => {
                let scaled = if k == 1.0 { get(a) } else { k * get(a) };
                if arith.is_error(scaled) {
                    return error("*", [k, get(a)], 2, scaled);
                }
                error("*", [scaled, get(b)], 2, scaled * get(b))
            }
            Some(Op::Bin { op, a, b, .. }) => {
                let (x, y) = (get(a), get(b));
                error(op.symbol(), [x, y], 2, arith.binary(op, x, y))
            }
            Some(Op::BinL { op, c, b, .. }) => {
                let y = get(b);
                error(op.symbol(), [c, y], 2, arith.binary(op, c, y))
            }
            Some(Op::BinR { op, a, c, .. }) => {
                let x = get(a);
                error(op.symbol(), [x, c], 2, arith.binary(op, x, c))
            }
            Some(Op::Call { f, a, .. }) => {
                let x = get(a);
                error(f.name(), [x, 0.0], 1, arith.call(f, x))
            }
            Some(Op::Pwl { a, table, .. }) => {
                let x = get(a);
                let r = self
                    .tables
                    .get(table as usize)
                    .map_or(f64::NAN, |t| t.eval(x).0);
                error("pwl", [x, 0.0], 1, r)
            }
            _ => error("?", [f64::NAN; 2], 0, f64::NAN),
        }
    }

    /// `c OP x` (`left`) or `x OP c` into `dst`, x in register `src`.
    #[inline(always)]
    fn with_constant<R: Rows>(
        &self,
        values: &mut [f64],
        rows: &mut R,
        (dst, op, src, c): (Reg, Bin, Reg, f64),
        left: bool,
    ) -> Result<(), ()> {
        let arith = self.arith;
        let x = values[src as usize];
        let (a, b) = if left { (c, x) } else { (x, c) };
        let r = arith.binary(op, a, b);
        if arith.is_error(r) {
            return Err(());
        }
        values[dst as usize] = r;
        if R::ACTIVE {
            let (da, db) = arith.binary_partials(op, a, b, r, left, !left);
            rows.scale(dst as usize, src as usize, if left { db } else { da });
        }
        Ok(())
    }

    fn run<R: Rows>(
        &self,
        controls: &[f64],
        time: f64,
        regs: &mut Registers<'_>,
        rows: R,
        grad: &mut [f64],
    ) -> Result<f64, DomainError> {
        self.steps(controls, time, regs, rows, grad)
            .map_err(|pc| self.domain_error(pc, regs.values))
    }

    /// The loop; a failure gives the index of the failing instruction.
    fn steps<R: Rows>(
        &self,
        controls: &[f64],
        time: f64,
        regs: &mut Registers<'_>,
        mut rows: R,
        grad: &mut [f64],
    ) -> Result<f64, usize> {
        let values = &mut *regs.values;
        let arith: Arith = self.arith;
        let n = self.controls.len();
        for (k, v) in values.iter_mut().take(n).enumerate() {
            *v = controls.get(k).copied().unwrap_or(f64::NAN);
            rows.unit(k, k);
        }
        values[n] = time;
        rows.zero(n);
        // `verify` (at compile time) guarantees every register named below is in the file.
        let mut pc = 0usize;
        while let Some(&op) = self.code.get(pc) {
            match op {
                Op::Const { dst, c } => {
                    values[dst as usize] = c;
                    rows.zero(dst as usize);
                }
                Op::Copy { dst, a } => {
                    values[dst as usize] = values[a as usize];
                    rows.scale(dst as usize, a as usize, 1.0);
                }
                Op::Lin1 { dst, a, ka, k0 } => {
                    let p = ka * values[a as usize];
                    let r = p + k0;
                    if arith.is_error(p) || arith.is_error(r) {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    rows.scale(dst as usize, a as usize, ka);
                }
                Op::Lin2 {
                    dst,
                    a,
                    ka,
                    b,
                    kb,
                    k0,
                } => {
                    let p = ka * values[a as usize];
                    let q = kb * values[b as usize];
                    let s = p + q;
                    let r = s + k0;
                    if arith.is_error(p)
                        || arith.is_error(q)
                        || arith.is_error(s)
                        || arith.is_error(r)
                    {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    rows.combine(dst as usize, a as usize, ka, b as usize, kb);
                }
                Op::Mul { dst, a, b, k } => {
                    let (x, y) = (values[a as usize], values[b as usize]);
                    let scaled = k * x;
                    let r = scaled * y;
                    if arith.is_error(scaled) || arith.is_error(r) {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    rows.combine(dst as usize, a as usize, k * y, b as usize, scaled);
                }
                Op::Bin { dst, op, a, b } => {
                    let (x, y) = (values[a as usize], values[b as usize]);
                    let r = arith.binary(op, x, y);
                    if arith.is_error(r) {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    if R::ACTIVE {
                        let (da, db) = arith.binary_partials(op, x, y, r, false, false);
                        rows.combine(dst as usize, a as usize, da, b as usize, db);
                    }
                }
                Op::BinL { dst, op, c, b } => {
                    self.with_constant(values, &mut rows, (dst, op, b, c), true)
                        .map_err(|()| pc)?;
                }
                Op::BinR { dst, op, a, c } => {
                    self.with_constant(values, &mut rows, (dst, op, a, c), false)
                        .map_err(|()| pc)?;
                }
                Op::Call { dst, f, a } => {
                    let x = values[a as usize];
                    let r = arith.call(f, x);
                    if arith.is_error(r) {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    if R::ACTIVE {
                        rows.scale(dst as usize, a as usize, arith.call_derivative(f, x));
                    }
                }
                Op::Not { dst, a } => {
                    values[dst as usize] = if values[a as usize] == 0.0 { 1.0 } else { 0.0 };
                    rows.zero(dst as usize);
                }
                Op::Pwl { dst, a, table } => {
                    let x = values[a as usize];
                    let (r, slope) = self
                        .tables
                        .get(table as usize)
                        .map_or((f64::NAN, f64::NAN), |t| t.eval(x));
                    if arith.is_error(r) {
                        return Err(pc);
                    }
                    values[dst as usize] = r;
                    rows.scale(dst as usize, a as usize, slope);
                }
                Op::Ddt { dst, a, cell } => {
                    // `verify` checks every cell index too.
                    let cell = &mut regs.ddt[cell as usize];
                    if regs.history == History::Record {
                        cell.record(time, values[a as usize]);
                    }
                    values[dst as usize] = cell.value();
                    rows.zero(dst as usize);
                }
                Op::JumpIfZero { cond, target } => {
                    if values[cond as usize] == 0.0 {
                        pc = target as usize;
                        continue;
                    }
                }
                Op::Jump { target } => {
                    pc = target as usize;
                    continue;
                }
            }
            pc += 1;
        }
        match self.output {
            Output::Const(c) => {
                grad.iter_mut().for_each(|g| *g = 0.0);
                Ok(c)
            }
            Output::Reg(r) => {
                rows.result(r as usize, grad);
                Ok(values[r as usize])
            }
        }
    }
}
