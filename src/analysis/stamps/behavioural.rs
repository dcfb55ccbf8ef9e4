//! Behavioural sources (`B … V=`/`I=`, and `E`/`G … VALUE=`): the value `f(c, t)` of a
//! compiled expression of the control unknowns `c_k = x[u_k]` (node voltages, branch
//! currents) and the time, linearised at the trial solution with the exact gradient
//! `g_k = ∂f/∂c_k` ([`crate::expr`]), as ngspice's ASRC does:
//!
//! | output | matrix | right-hand side, `r = f − Σ g_k·c_k` |
//! |---|---|---|
//! | voltage, branch j: `v_a − v_b = f` | incidence of j (constant); −g_k at (j, u_k) | +r at j |
//! | current from a through it to b | +g_k at (a, u_k), −g_k at (b, u_k) | −r at a, +r at b |
//!
//! In the small-signal analysis a nonlinear source is its gradient alone (the matrix column
//! of the table above, at the operating point); a time-only source is a constant there.
//!
//! A source whose value depends on time alone puts `f(t)` on the right-hand side of the
//! linear part, like an independent source; one that reads the solution is nonlinear and is
//! loaded at every Newton iteration. Its convergence test is ngspice's: the value at the new
//! iterate within `RELTOL·max(|f|, |f_prev|) + VNTOL` (voltage) or `+ ABSTOL` (current) of the
//! value at the last load.

use super::{Setup, Terminals};
use crate::circuit::{Circuit, Output};
use crate::expr::{DomainError, Program, Scratch};
use crate::mna::{EntryId, Pattern};

/// One behavioural source, bound to its unknowns and slots, with its evaluation workspace.
#[derive(Debug, Clone)]
pub struct BehaviouralStamp {
    pub name: String,
    pub output: Output,
    pub terminals: Terminals,
    /// The branch unknown of a voltage output.
    branch: usize,
    program: Program,
    /// The unknown each control slot reads (ground = the system size, which reads 0).
    controls: Vec<usize>,
    /// Jacobian slots: per control, (j, u_k) for a voltage output; (a, u_k), (b, u_k) for a
    /// current output.
    slots: Vec<usize>,
    scratch: Scratch,
    control_values: Vec<f64>,
    gradient: Vec<f64>,
    /// The value at the last load.
    last: f64,
}

/// A value the expression cannot take, at some element.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalFault {
    pub element: String,
    pub error: DomainError,
}

impl BehaviouralStamp {
    /// Whether the value reads the solution (else it depends on time alone).
    pub fn is_nonlinear(&self) -> bool {
        self.program.depends_on_controls()
    }

    /// The unknowns its controls read (ground = the system size).
    pub fn control_unknowns(&self) -> &[usize] {
        &self.controls
    }

    /// Where its value `f` enters the equations, as the pair `(a, b)` with
    /// `A·x = b − (e_a − e_b)·f`: its terminals for a current output, `(ground, j)` for a
    /// voltage output on branch j.
    pub fn injection(&self, ground: usize) -> (usize, usize) {
        match self.output {
            Output::Current => (self.terminals.a, self.terminals.b),
            Output::Voltage => (ground, self.branch),
        }
    }

    /// The value and, into `gradient`, its derivatives at the given control values.
    pub fn eval_at(
        &mut self,
        controls: &[f64],
        time: f64,
        gradient: &mut [f64],
    ) -> Result<f64, EvalFault> {
        let result = self
            .program
            .eval(controls, time, &mut self.scratch, gradient);
        result.map_err(|e| self.fault(e))
    }

    /// The value alone at the given control values.
    pub fn value_at(&mut self, controls: &[f64], time: f64) -> Result<f64, EvalFault> {
        let result = self.program.value(controls, time, &mut self.scratch);
        result.map_err(|e| self.fault(e))
    }

    /// How far its value may move between two iterations, `old` and `new`, and count as
    /// converged: RELTOL of the larger plus VNTOL for a voltage, ABSTOL for a current.
    pub fn value_tolerance(&self, old: f64, new: f64, tol: &Tolerances) -> f64 {
        let floor = match self.output {
            Output::Voltage => tol.vntol,
            Output::Current => tol.abstol,
        };
        tol.reltol * new.abs().max(old.abs()) + floor
    }

    fn fault(&self, error: DomainError) -> EvalFault {
        EvalFault {
            element: self.name.clone(),
            error,
        }
    }

    /// The value at `x` and `time`, with its gradient into the workspace.
    fn evaluate(&mut self, x: &[f64], time: f64) -> Result<f64, EvalFault> {
        for (c, &u) in self.control_values.iter_mut().zip(&self.controls) {
            *c = x[u];
        }
        let (values, scratch, gradient) =
            (&self.control_values, &mut self.scratch, &mut self.gradient);
        self.program
            .eval(values, time, scratch, gradient)
            .map_err(|e| self.fault(e))
    }

    /// Record the time point `time` for the `ddt` calls, at the solution `x` Newton starts
    /// from.
    fn record_time_point(&mut self, x: &[f64], time: f64) {
        for (c, &u) in self.control_values.iter_mut().zip(&self.controls) {
            *c = x[u];
        }
        // A value out of range here is out of range at the first load too, which reports it.
        let _ = (self.program).record_time_point(&self.control_values, time, &mut self.scratch);
    }

    /// Put a time-only source's value on the right-hand side.
    fn stamp_rhs(&mut self, time: f64, rhs: &mut [f64]) -> Result<(), EvalFault> {
        // No control is read: the workspace's values stand in for them.
        let f = (self.program)
            .value(&self.control_values, time, &mut self.scratch)
            .map_err(|e| self.fault(e))?;
        self.inject(f, rhs);
        Ok(())
    }

    fn inject(&self, r: f64, rhs: &mut [f64]) {
        match self.output {
            Output::Voltage => rhs[self.branch] += r,
            Output::Current => {
                rhs[self.terminals.a] -= r;
                rhs[self.terminals.b] += r;
            }
        }
    }

    /// Stamp the linearisation at `x`.
    fn load(
        &mut self,
        x: &[f64],
        time: f64,
        values: &mut [f64],
        rhs: &mut [f64],
    ) -> Result<(), EvalFault> {
        let f = self.evaluate(x, time)?;
        self.last = f;
        let mut r = f;
        let each = self.gradient.iter().zip(&self.control_values);
        match self.output {
            Output::Voltage => {
                for ((&g, &c), &slot) in each.zip(&self.slots) {
                    values[slot] -= g;
                    r -= g * c;
                }
            }
            Output::Current => {
                for ((&g, &c), pair) in each.zip(self.slots.chunks_exact(2)) {
                    values[pair[0]] += g;
                    values[pair[1]] -= g;
                    r -= g * c;
                }
            }
        }
        self.inject(r, rhs);
        Ok(())
    }

    /// Whether the value at the new iterate `x` is within tolerance of the last load's.
    fn converged(&mut self, x: &[f64], time: f64, tol: &Tolerances) -> bool {
        for (c, &u) in self.control_values.iter_mut().zip(&self.controls) {
            *c = x[u];
        }
        let Ok(f) = self
            .program
            .value(&self.control_values, time, &mut self.scratch)
        else {
            return false;
        };
        (f - self.last).abs() <= self.value_tolerance(self.last, f, tol)
    }
}

/// The convergence tolerances ([`crate::circuit::SimOptions`]).
#[derive(Debug, Clone, Copy)]
pub struct Tolerances {
    pub reltol: f64,
    pub vntol: f64,
    pub abstol: f64,
}

impl Tolerances {
    /// The deck's RELTOL, VNTOL and ABSTOL.
    pub fn of(options: &crate::circuit::SimOptions) -> Self {
        Tolerances {
            reltol: options.reltol,
            vntol: options.vntol,
            abstol: options.abstol,
        }
    }
}

/// Every behavioural source of the system: those that read the solution, and those that
/// depend on time alone.
#[derive(Debug, Clone, Default)]
pub struct Behaviourals {
    pub nonlinear: Vec<BehaviouralStamp>,
    pub timed: Vec<BehaviouralStamp>,
}

impl Behaviourals {
    /// Put every time-only source's value on the right-hand side.
    pub fn stamp_timed(&mut self, time: f64, rhs: &mut [f64]) -> Result<(), EvalFault> {
        self.timed
            .iter_mut()
            .try_for_each(|b| b.stamp_rhs(time, rhs))
    }

    /// The first look at transient time point `time` (`x` the solution Newton starts from,
    /// that of the point before): every source calling `ddt` records it.
    pub fn record_time_point(&mut self, x: &[f64], time: f64) {
        for b in self.with_history() {
            b.record_time_point(x, time);
        }
    }

    /// Forget the earlier time points (a transient analysis starts).
    pub fn clear_history(&mut self) {
        for b in self.with_history() {
            b.scratch.clear_history();
        }
    }

    fn with_history(&mut self) -> impl Iterator<Item = &mut BehaviouralStamp> {
        (self.nonlinear.iter_mut().chain(self.timed.iter_mut())).filter(|b| b.program.has_history())
    }

    /// Stamp every nonlinear source's linearisation at `x`.
    pub fn load(
        &mut self,
        x: &[f64],
        time: f64,
        values: &mut [f64],
        rhs: &mut [f64],
    ) -> Result<(), EvalFault> {
        (self.nonlinear.iter_mut()).try_for_each(|b| b.load(x, time, values, rhs))
    }

    /// Stamp every nonlinear source's gradient at `x` into `values` (the small-signal
    /// analysis: the right-hand side of the linearisation, `rhs`, is scratch).
    pub fn stamp_gradients(
        &mut self,
        x: &[f64],
        values: &mut [f64],
        rhs: &mut [f64],
    ) -> Result<(), EvalFault> {
        self.load(x, 0.0, values, rhs)
    }

    /// The first nonlinear source whose value at `x` is not within tolerance of its last
    /// load's.
    pub fn first_unconverged(&mut self, x: &[f64], time: f64, tol: &Tolerances) -> Option<&str> {
        let k = (0..self.nonlinear.len()).find(|&k| !self.nonlinear[k].converged(x, time, tol))?;
        Some(self.nonlinear[k].name.as_str())
    }
}

/// A behavioural source's reserved positions.
pub struct Reserved {
    terminals: Terminals,
    branch: usize,
    controls: Vec<usize>,
    entries: Vec<EntryId>,
}

/// Set up every behavioural source: the incidence of a voltage output's branch (a constant)
/// and the Jacobian positions; `branch[k]` is source k's branch (voltage outputs), and
/// `unknown` the unknown a control reads.
pub fn reserve(
    circuit: &Circuit,
    branch: &[Option<usize>],
    unknown: &dyn Fn(crate::circuit::topology::Control) -> Option<usize>,
    setup: &mut Setup,
) -> Result<Vec<Reserved>, String> {
    let mut reserved = Vec::with_capacity(circuit.behavioural.len());
    for (b, &j) in circuit.behavioural.iter().zip(branch) {
        let t = setup.terminals(&b.nodes);
        let controls = (b.controls.iter())
            .map(|&c| unknown(c).ok_or_else(|| format!("{}: a control has no unknown", b.name)))
            .collect::<Result<Vec<usize>, String>>()?;
        let mut entries = Vec::new();
        let j = match (b.output, j) {
            (Output::Voltage, Some(j)) => {
                setup.incidence(t, j);
                entries.extend(controls.iter().map(|&u| setup.builder.entry(j, u)));
                j
            }
            (Output::Voltage, None) => return Err(format!("{}: no branch numbered", b.name)),
            (Output::Current, _) => {
                for &u in &controls {
                    entries.push(setup.builder.entry(t.a, u));
                    entries.push(setup.builder.entry(t.b, u));
                }
                setup.size
            }
        };
        reserved.push(Reserved {
            terminals: t,
            branch: j,
            controls,
            entries,
        });
    }
    Ok(reserved)
}

/// The behavioural sources bound to the fixed pattern.
pub fn bind(circuit: &Circuit, reserved: Vec<Reserved>, pattern: &Pattern) -> Behaviourals {
    let mut all = Behaviourals::default();
    for (b, r) in circuit.behavioural.iter().zip(reserved) {
        let n = r.controls.len();
        let stamp = BehaviouralStamp {
            name: b.name.clone(),
            output: b.output,
            terminals: r.terminals,
            branch: r.branch,
            scratch: b.program.scratch(),
            program: b.program.clone(),
            slots: r.entries.iter().map(|&id| pattern.slot(id)).collect(),
            controls: r.controls,
            control_values: vec![0.0; n],
            gradient: vec![0.0; n],
            last: 0.0,
        };
        match stamp.is_nonlinear() {
            true => all.nonlinear.push(stamp),
            false => all.timed.push(stamp),
        }
    }
    all
}
