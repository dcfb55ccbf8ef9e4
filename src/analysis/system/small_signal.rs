//! The system linearised at an operating point, for the small-signal (`.ac`) analysis:
//! `Y(ω) = G + jω·C` over the system's own pattern.
//!
//! - `G`: the constant part (resistors, incidences, controlled-source gains, the GMIN of
//!   nodes without a DC path), each junction's conductance `gd` at the voltage of its last
//!   Newton load (what ngspice's small-signal load reads from its state), and each nonlinear
//!   behavioural source's gradient at the solution;
//! - `C`: the a0-proportional part (capacitances on their conductance slots, `−L` on the
//!   inductor branch diagonals) and each junction's capacitance `dq/dvd` at that voltage.
//!
//! Its LU starts from the operating point's: the same pattern, column ordering and, when
//! the full system was factored there, pivot sequence ([`crate::mna::Lu::sharing`]).
//!
//! A node eliminated in a series R–L pair ([`crate::analysis::series`]) is restored after
//! each solve from its neighbours, `x[node] = x[across] − drop·x[branch]`, as in the real
//! solves.

use super::{JunctionState, System};
use crate::analysis::stamps::behavioural::EvalFault;
use crate::mna::complex::{Complex, ComplexLu};

/// `G` and `C` of the linearised system, in the pattern's slot order.
#[derive(Debug)]
pub struct SmallSignal {
    /// The LU of `Y(ω)`, over the system's pattern (`None`: it could not be set up).
    pub lu: Option<ComplexLu>,
    pub conductance: Vec<f64>,
    pub capacitance: Vec<f64>,
    /// `([node, across, branch], drop)` per eliminated series node.
    series: Vec<([u32; 3], f64)>,
}

impl SmallSignal {
    /// Value slot `k` of `Y(ω) = G + jω·C` at angular frequency `w`.
    #[inline(always)]
    pub fn admittance(&self, k: usize, w: f64) -> Complex {
        Complex::new(self.conductance[k], w * self.capacitance[k])
    }

    /// Complete a solution (complex, or lanes of several): the voltages of the eliminated
    /// series nodes.
    pub fn restore_series_nodes<T>(&self, x: &mut [T])
    where
        T: Copy + std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        for &([node, across, branch], drop) in &self.series {
            x[node as usize] = x[across as usize] - x[branch as usize] * drop;
        }
    }
}

impl System<'_> {
    /// The system linearised at the operating point `x`, whose last Newton load left
    /// `junctions`.
    pub fn small_signal(
        &mut self,
        x: &[f64],
        junctions: &JunctionState,
    ) -> Result<SmallSignal, EvalFault> {
        let mut conductance = self.constant.clone();
        let mut capacitance = self.reactive.clone();
        let gmin = self.circuit.options.gmin;
        for (k, &vd) in junctions.vd.iter().enumerate().take(self.junction_count()) {
            (self.junctions.get(k)).stamp_small_signal(
                vd,
                gmin,
                &mut conductance,
                &mut capacitance,
            );
        }
        let mut scratch = vec![0.0; self.size + 1];
        self.behavioural
            .stamp_gradients(x, &mut conductance, &mut scratch)?;
        let sink = conductance.len() - 1;
        conductance[sink] = 0.0;
        capacitance[sink] = 0.0;
        let series = (self.series.unknowns.iter().copied())
            .zip(self.series.drop.iter().copied())
            .collect();
        Ok(SmallSignal {
            lu: ComplexLu::sharing(&self.lu).ok(),
            conductance,
            capacitance,
            series,
        })
    }
}
