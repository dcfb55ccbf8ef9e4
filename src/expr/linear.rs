//! Linear forms the compiler keeps pending instead of emitting: Σ cᵢ·rᵢ + k₀ over at most
//! [`TERMS`] registers. A constant is a form without terms, a register one with a single unit
//! term. Sums, differences, negations and products or quotients by constants of such forms
//! stay forms, so a linear part of an expression becomes a single instruction (or none).
//!
//! Combining reorders floating-point work (`(x+1)*2` is computed as 2·x + 2), which can change
//! the last bit of a result, and a coefficient folded from two constants can be finite where
//! ngspice's intermediate would have overflowed; forms whose coefficients would not be finite
//! are not formed.

use super::program::Reg;

/// Most terms a pending form holds (what one instruction evaluates).
pub(crate) const TERMS: usize = 2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lin {
    terms: [(Reg, f64); TERMS],
    len: usize,
    pub k0: f64,
}

impl Lin {
    pub fn constant(c: f64) -> Self {
        Lin {
            terms: [(0, 0.0); TERMS],
            len: 0,
            k0: c,
        }
    }

    pub fn reg(r: Reg) -> Self {
        Lin {
            terms: [(r, 1.0), (0, 0.0)],
            len: 1,
            k0: 0.0,
        }
    }

    pub fn terms(&self) -> &[(Reg, f64)] {
        &self.terms[..self.len]
    }

    pub fn as_const(&self) -> Option<f64> {
        (self.len == 0).then_some(self.k0)
    }

    /// The register itself, when the form is exactly one register.
    pub fn as_reg(&self) -> Option<Reg> {
        match self.terms() {
            [(r, c)] if *c == 1.0 && self.k0 == 0.0 => Some(*r),
            _ => None,
        }
    }

    /// `s` times the form, unless a coefficient would not be finite.
    pub fn scaled(&self, s: f64) -> Option<Lin> {
        let mut out = *self;
        out.k0 *= s;
        for t in &mut out.terms[..out.len] {
            t.1 *= s;
        }
        out.finite().then_some(out)
    }

    /// The sum of two forms, unless it has more than [`TERMS`] terms or a coefficient
    /// would not be finite.
    pub fn plus(&self, other: &Lin) -> Option<Lin> {
        let mut out = *self;
        out.k0 += other.k0;
        for &(r, c) in other.terms() {
            match out.terms[..out.len].iter_mut().find(|t| t.0 == r) {
                Some(t) => t.1 += c,
                None if out.len < TERMS => {
                    out.terms[out.len] = (r, c);
                    out.len += 1;
                }
                None => return None,
            }
        }
        out.finite().then_some(out)
    }

    fn finite(&self) -> bool {
        self.k0.is_finite() && self.terms().iter().all(|t| t.1.is_finite())
    }

    /// The affine form in time (a, b), given each register's (`None`: not affine).
    pub fn affine(&self, of: impl Fn(Reg) -> Option<(f64, f64)>) -> Option<(f64, f64)> {
        let mut sum = (0.0, self.k0);
        for &(r, c) in self.terms() {
            let (a, b) = of(r)?;
            sum = (sum.0 + c * a, sum.1 + c * b);
        }
        Some(sum)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_merge_scale_and_stop_at_the_term_limit() {
        let x = Lin::reg(1);
        let y = Lin::reg(2);
        let sum = x
            .plus(&y)
            .and_then(|s| s.plus(&Lin::constant(3.0)))
            .unwrap();
        assert_eq!(sum.terms(), &[(1, 1.0), (2, 1.0)]);
        assert_eq!(sum.k0, 3.0);
        assert_eq!(sum.plus(&Lin::reg(3)), None);
        let twice = sum.plus(&x).unwrap();
        assert_eq!(twice.terms(), &[(1, 2.0), (2, 1.0)]);
        assert_eq!(x.scaled(f64::INFINITY), None);
        assert_eq!(x.as_reg(), Some(1));
        assert_eq!(x.scaled(2.0).unwrap().as_reg(), None);
        assert_eq!(Lin::constant(4.0).as_const(), Some(4.0));
        let affine = |r: Reg| (r == 1).then_some((1.0, 0.0));
        assert_eq!(
            x.scaled(2.0)
                .unwrap()
                .plus(&Lin::constant(-1.0))
                .unwrap()
                .affine(affine),
            Some((2.0, -1.0))
        );
        assert_eq!(sum.affine(affine), None);
    }
}
