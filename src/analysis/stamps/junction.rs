//! The junctions: nonlinear two-terminal elements whose current depends on their own voltage
//! `vd = v_a − v_b` alone (Shockley diodes, with their charge; `sidiode` ideal diodes).
//!
//! Linearised at `vd` a junction stamps its conductance `g = gd + a0·Cd` between its
//! terminals and the current `ieq = i − g·vd` (−ieq at a, +ieq at b), `i` including the
//! charge's companion `a0·q + hist` in a transient. A diode with RS > 0 puts the constant
//! conductance `area/RS` between its anode and an internal node, and the junction between
//! that node and the cathode.
//!
//! In the small-signal analysis a junction is its conductance `gd` and capacitance `dq/dvd`
//! at the operating point ([`Junction::stamp_small_signal`]).
//!
//! The families stay typed vectors (diodes, then ideal diodes); a junction is named by its
//! index `k` over both, and [`Junctions::get`] is the one place that decodes it.

use super::{ConductanceIds, ConductanceSlots, Setup, Terminals};
use crate::circuit::Circuit;
use crate::device::diode::{self, DiodeJunction};
use crate::device::sidiode::{self, SidiodeModel};
use crate::mna::Pattern;

#[derive(Debug, Clone)]
pub struct DiodeStamp {
    pub name: String,
    /// Junction terminals: internal node (or anode) and cathode.
    pub terminals: Terminals,
    /// Model and area folded into the junction's constants once.
    pub junction: DiodeJunction,
    /// `off`: the first operating-point iteration starts at 0 V rather than vcrit.
    pub off: bool,
    pub ic: Option<f64>,
    slots: ConductanceSlots,
}

#[derive(Debug, Clone)]
pub struct IdealDiodeStamp {
    pub name: String,
    pub terminals: Terminals,
    pub model: SidiodeModel,
    slots: ConductanceSlots,
}

/// One junction, whichever its family.
#[derive(Debug, Clone, Copy)]
pub enum Junction<'j> {
    Diode(&'j DiodeStamp),
    Ideal(&'j IdealDiodeStamp),
}

/// A junction's current and conductances at one voltage.
#[derive(Debug, Clone, Copy)]
pub struct JunctionCurrent {
    /// Current, including the charge's companion `a0·q + hist` in a transient.
    pub current: f64,
    /// Its derivative, including `a0·C`.
    pub conductance: f64,
    /// The derivative without the charge's companion.
    pub static_conductance: f64,
}

impl Junction<'_> {
    pub fn terminals(&self) -> Terminals {
        match self {
            Junction::Diode(d) => d.terminals,
            Junction::Ideal(d) => d.terminals,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            Junction::Diode(d) => &d.name,
            Junction::Ideal(d) => &d.name,
        }
    }

    /// Trial voltage for a Newton load: vcrit (0 if `off`) on the first operating-point
    /// iteration (`init`), otherwise `raw` limited against the previous load's `old`
    /// (`pnjlim`; an ideal diode is not limited). Returns it and whether limiting changed it.
    pub fn limit(&self, raw: f64, old: f64, init: bool) -> (f64, bool) {
        let Junction::Diode(d) = self else {
            return (raw, false);
        };
        if init {
            let v = if d.off {
                0.0
            } else {
                d.junction.critical_voltage()
            };
            return (v, true);
        }
        let v = d.junction.limit(raw, old);
        (v, v != raw)
    }

    /// Whether the current depends on `vd` alone (no charge, so neither the step nor the
    /// history enters it): a Shockley diode without CJO and TT, or an ideal diode.
    pub fn is_static(&self) -> bool {
        match self {
            Junction::Diode(d) => !d.junction.stores_charge(),
            Junction::Ideal(_) => true,
        }
    }

    /// Current and conductances at `vd`; `a0` and `charge_history` (the junction's state
    /// history) add the charge's companion in a transient.
    pub fn current(&self, vd: f64, gmin: f64, a0: f64, charge_history: f64) -> JunctionCurrent {
        match self {
            Junction::Diode(d) => {
                let op = d.junction.evaluate(vd, gmin);
                let (mut i, mut g) = (op.current, op.conductance);
                // Without charge the companion is zero (so is its history): a static
                // junction's current depends on `vd` alone.
                if a0 != 0.0 && d.junction.stores_charge() {
                    i += a0 * op.charge + charge_history;
                    g += a0 * op.capacitance;
                }
                JunctionCurrent {
                    current: i,
                    conductance: g,
                    static_conductance: op.conductance,
                }
            }
            Junction::Ideal(d) => {
                let (i, g) = sidiode::evaluate(&d.model, vd);
                JunctionCurrent {
                    current: i,
                    conductance: g,
                    static_conductance: g,
                }
            }
        }
    }

    fn slots(&self) -> &ConductanceSlots {
        match self {
            Junction::Diode(d) => &d.slots,
            Junction::Ideal(d) => &d.slots,
        }
    }

    /// Small-signal admittance at `vd`: the conductance `gd` (GMIN included) into `g`, the
    /// capacitance `dq/dvd` (depletion and diffusion) into `c`, both between the junction's
    /// terminals (an ideal diode has no capacitance).
    pub fn stamp_small_signal(&self, vd: f64, gmin: f64, g: &mut [f64], c: &mut [f64]) {
        let (conductance, capacitance) = match self {
            Junction::Diode(d) => {
                let op = d.junction.evaluate(vd, gmin);
                let capacitance = match d.junction.stores_charge() {
                    true => op.capacitance,
                    false => 0.0,
                };
                (op.conductance, capacitance)
            }
            Junction::Ideal(d) => (sidiode::evaluate(&d.model, vd).1, 0.0),
        };
        super::stamp_conductance(g, self.slots(), conductance);
        super::stamp_conductance(c, self.slots(), capacitance);
    }

    /// Stamp the linearisation at `vd` (current `j`).
    pub fn stamp(&self, vd: f64, j: &JunctionCurrent, values: &mut [f64], rhs: &mut [f64]) {
        super::stamp_conductance(values, self.slots(), j.conductance);
        let t = self.terminals();
        let ieq = j.current - j.conductance * vd;
        rhs[t.a] -= ieq;
        rhs[t.b] += ieq;
    }
}

/// Every junction of the system: the diodes, then the ideal diodes.
#[derive(Debug, Clone, Default)]
pub struct Junctions {
    pub diodes: Vec<DiodeStamp>,
    pub ideal: Vec<IdealDiodeStamp>,
}

impl Junctions {
    pub fn len(&self) -> usize {
        self.diodes.len() + self.ideal.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Junction `k` (diodes first, then ideal diodes).
    pub fn get(&self, k: usize) -> Junction<'_> {
        match self.diodes.get(k) {
            Some(d) => Junction::Diode(d),
            None => Junction::Ideal(&self.ideal[k - self.diodes.len()]),
        }
    }

    /// Every junction in order.
    pub fn iter(&self) -> impl Iterator<Item = Junction<'_>> {
        let diodes = self.diodes.iter().map(Junction::Diode);
        diodes.chain(self.ideal.iter().map(Junction::Ideal))
    }

    /// Number of junctions with a charge state (the diodes; they come first).
    pub fn charge_states(&self) -> usize {
        self.diodes.len()
    }
}

/// Positions reserved by the junctions, before the pattern is fixed.
pub struct Reserved {
    diodes: Vec<(Terminals, ConductanceIds)>,
    ideal: Vec<(Terminals, ConductanceIds)>,
}

/// Reserve every junction's conductance stamp and stamp the diodes' constant series
/// conductances; `internal[k]` is diode k's internal node (RS > 0).
pub fn reserve(circuit: &Circuit, internal: &[Option<usize>], setup: &mut Setup) -> Reserved {
    let diodes = (circuit.diodes.iter().zip(internal))
        .map(|(d, inner)| {
            let t = setup.terminals(&d.nodes);
            let junction = match inner {
                Some(i) => {
                    let model = &circuit.diode_models[d.model].1;
                    let rs = diode::series_resistance(model, d.area);
                    setup.constant_conductance(Terminals { a: t.a, b: *i }, 1.0 / rs);
                    Terminals { a: *i, b: t.b }
                }
                None => t,
            };
            (junction, setup.conductance(junction))
        })
        .collect();
    let ideal = (circuit.ideal_diodes.iter())
        .map(|d| {
            let t = setup.terminals(&d.nodes);
            (t, setup.conductance(t))
        })
        .collect();
    Reserved { diodes, ideal }
}

/// The junctions, bound to their slots in the fixed pattern.
pub fn bind(circuit: &Circuit, reserved: Reserved, pattern: &Pattern) -> Junctions {
    let diodes = (circuit.diodes.iter().zip(reserved.diodes))
        .map(|(d, (terminals, ids))| DiodeStamp {
            name: d.name.clone(),
            terminals,
            junction: DiodeJunction::new(&circuit.diode_models[d.model].1, d.area),
            off: d.off,
            ic: d.ic,
            slots: ids.slots(pattern),
        })
        .collect();
    let ideal = (circuit.ideal_diodes.iter().zip(reserved.ideal))
        .map(|(d, (terminals, ids))| IdealDiodeStamp {
            name: d.name.clone(),
            terminals,
            model: circuit.sidiode_models[d.model].1.clone(),
            slots: ids.slots(pattern),
        })
        .collect();
    Junctions { diodes, ideal }
}
