//! The elastance heart: both ventricles as time-varying elastances, so the pressure they
//! develop depends on their filling and on the load they eject into.
//!
//! Law (pressure mmHg, volume ml, time s): `P(t) = E(t)·(V(t) − V0)`, `dV/dt = Q_in − Q_out`,
//! with `E(t) = Emin + (Emax − Emin)·a(t)`. The activation `a` is the normalised double-Hill
//! function of Stergiopulos, Meister & Westerhof (1996), as also used by Mynard et al. (2012):
//! `a = k·[g1/(1+g1)]·[1/(1+g2)]`, `g1 = (tn/0.7)^1.9`, `g2 = (tn/1.17)^21.9`, where
//! `k` = [`HILL_SCALE`] makes its maximum 1, `tn = tc/Tmax`, `Tmax = 0.2 + 0.15·T` s for a
//! period `T`, and `tc = (t + shift) mod T`. Both ventricles share one activation.
//!
//! Cards, for ventricle `lv` (`rv` likewise, node names are the interface):
//! ```text
//! Btn tn 0 V = ((time+shift) - T*floor((time+shift)/T))/Tmax     normalised cycle time
//! Bact act 0 V = k*pow(v(tn),1.9)/(0.7^1.9+pow(v(tn),1.9))*1.17^21.9/(1.17^21.9+pow(v(tn),21.9))
//! Blv_p lv_p 0 V = (Emin+(Emax-Emin)*v(act))*(v(lv_vol)-V0)       chamber pressure
//! Vlv lv lv_p 0                 sensor: i(vlv) = −(aortic-valve flow), as with the PWL heart
//! Vlv_fill lv_fill lv_p 0       sensor: i(vlv_fill) = mitral flow
//! Flv_out 0 lv_vol Vlv 1        the chamber volume integrates i(vlv) + i(vlv_fill)
//! Flv_in 0 lv_vol Vlv_fill 1
//! Clv_vol lv_vol 0 1 ic=V       1 F: v(lv_vol) is the volume in ml
//! Rlv_vol lv_vol 0 1e12         DC path
//! ```
//! The valves connect to `lv` and `lv_fill` exactly as to the PWL sources, so every probe of
//! the PWL deck (`v(lv)`, `i(vlv)`) means the same here.
//!
//! Parameters: LV `Emax` 2.2, `Emin` 0.067 mmHg/ml, `V0` 12 ml (Stergiopulos et al. 1996's
//! shape; `Emax` lowered from the prototype's 2.5 so the ascending aorta reads ≈ 120/70 with
//! this deck's valves and beds: test `elastance_deck_is_physiological_in_ngspice`); RV
//! `Emax` 1.15, `Emin` 0.1, `V0` 10 (Korakianitis & Shi 2006). The atria are passive
//! (`periphery`). Shift 0.045 s at 75 bpm (scaled with the period) opens the aortic valve
//! when the PWL heart's does, so the wall-motion sources stay in step with systole.
//!
//! The loop is closed: every capacitor and both volume nodes exchange flow only with each
//! other, so the blood volume `Σ C·v(0)` ([`circuit_volume`]) is conserved and, with the
//! initial state (`periphery::INITIAL_ELASTANCE`), fixes the mean pressures.

use super::cards::{capacitor, dc_source, resistor, Card};
use crate::parse::ast::{ElementKind, Item, Value};
use crate::parse::emit::number;

/// k of the double-Hill activation: 1 / max of `g1/(1+g1)·1/(1+g2)`.
pub const HILL_SCALE: f64 = 1.55613;
/// (time constant, exponent) of the contraction and relaxation terms, in units of Tmax.
pub const CONTRACTION: (f64, f64) = (0.7, 1.9);
pub const RELAXATION: (f64, f64) = (1.17, 21.9);
/// Activation shift at 75 bpm, s (see the module docs).
pub const SHIFT_S: f64 = 0.045;

/// One ventricle's elastance parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chamber {
    /// Node and element stem: `lv` or `rv`.
    pub name: &'static str,
    /// mmHg/ml
    pub emax: f64,
    pub emin: f64,
    /// Unstressed volume, ml.
    pub v0: f64,
    /// Volume at t = 0 (end of diastole in the periodic state, measured in ngspice 39.3
    /// after 40 beats), ml.
    pub initial_volume: f64,
}

pub const LEFT: Chamber = Chamber {
    name: "lv",
    emax: 2.2,
    emin: 0.067,
    v0: 12.0,
    initial_volume: 124.9,
};

pub const RIGHT: Chamber = Chamber {
    name: "rv",
    emax: 1.15,
    emin: 0.1,
    v0: 10.0,
    initial_volume: 93.7,
};

/// Time to peak elastance for a period `period`, s.
pub fn t_max(period: f64) -> f64 {
    0.2 + 0.15 * period
}

fn n(x: f64) -> String {
    number(super::lumped::round_sig(x, 9))
}

/// The activation cards (shared by both ventricles).
pub fn activation_cards(period: f64) -> Vec<Card> {
    let shift = n(SHIFT_S * period / super::heart::BASE_PERIOD_S);
    let (t, tmax) = (n(period), n(t_max(period)));
    let (a1, n1) = CONTRACTION;
    let (a2, n2) = RELAXATION;
    vec![
        Card::Text(format!(
            "Btn tn 0 V = ((time+{shift})-{t}*floor((time+{shift})/{t}))/{tmax}"
        )),
        Card::Text(format!(
            "Bact act 0 V = {k}*pow(v(tn),{n1})/({c1}+pow(v(tn),{n1}))*{c2}/({c2}+pow(v(tn),{n2}))",
            k = n(HILL_SCALE),
            c1 = n(a1.powf(n1)),
            c2 = n(a2.powf(n2)),
        )),
    ]
}

/// The cards of one ventricle (see the module docs).
pub fn chamber_cards(c: &Chamber) -> Vec<Card> {
    let name = c.name;
    let vol = format!("{name}_vol");
    vec![
        Card::Text(format!(
            "B{name}_p {name}_p 0 V = ({}+{}*v(act))*(v({vol})-{})",
            n(c.emin),
            n(c.emax - c.emin),
            n(c.v0)
        )),
        Card::from(dc_source(
            format!("V{name}"),
            name,
            &format!("{name}_p"),
            0.0,
        )),
        Card::from(dc_source(
            format!("V{name}_fill"),
            &format!("{name}_fill"),
            &format!("{name}_p"),
            0.0,
        )),
        Card::Text(format!("F{name}_out 0 {vol} V{name} 1")),
        Card::Text(format!("F{name}_in 0 {vol} V{name}_fill 1")),
        capacitor(format!("C{vol}"), &vol, "0", 1.0, c.initial_volume).into(),
        resistor(format!("R{vol}"), &vol, "0", 1e12).into(),
    ]
}

/// The blood volume the circuit holds, ml: Σ C·ic over every capacitor card (vessel stressed
/// volumes and, through their 1 F volume capacitors, the ventricles' volumes).
pub fn circuit_volume(cards: &[Card]) -> f64 {
    cards
        .iter()
        .filter_map(|c| match c {
            Card::Item(item) => match &**item {
                Item::Element(e) => Some(e),
                _ => None,
            },
            Card::Text(_) => None,
        })
        .filter_map(|e| match &e.kind {
            ElementKind::Capacitor {
                value: Value::Number(c),
                ic: Some(Value::Number(v)),
                ..
            } => Some(c * v),
            _ => None,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The activation a(t) the `Bact` card computes, from the same constants.
    fn activation(t: f64, period: f64) -> f64 {
        let shift = SHIFT_S * period / crate::arterial::heart::BASE_PERIOD_S;
        let tc = (t + shift).rem_euclid(period);
        let tn = tc / t_max(period);
        let g1 = (tn / CONTRACTION.0).powf(CONTRACTION.1);
        let g2 = (tn / RELAXATION.0).powf(RELAXATION.1);
        HILL_SCALE * g1 / (1.0 + g1) / (1.0 + g2)
    }

    #[test]
    fn activation_peaks_at_one_near_tmax_and_relaxes_to_zero() {
        let period = 0.8;
        let shift = SHIFT_S;
        let samples: Vec<(f64, f64)> = (0..8000)
            .map(|i| {
                let t = i as f64 * period / 8000.0 - shift;
                (t + shift, activation(t, period))
            })
            .collect();
        let (tc_peak, peak) =
            samples
                .iter()
                .copied()
                .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        assert!((peak - 1.0).abs() < 1e-4, "peak {peak}");
        // The maximum of the double Hill is just past Tmax (≈ 1.0–1.1 Tmax).
        let tn = tc_peak / t_max(period);
        assert!((0.95..1.15).contains(&tn), "peak at tn {tn}");
        // Relaxed before the next beat: a < 1 % in the last 40 % of the cycle.
        assert!(samples
            .iter()
            .filter(|s| s.0 > 0.6 * period)
            .all(|s| s.1 < 0.01));
        assert!(samples.iter().all(|s| (0.0..=1.0 + 1e-4).contains(&s.1)));
    }

    #[test]
    fn circuit_volume_sums_charge_over_capacitor_cards() {
        let cards = chamber_cards(&LEFT);
        assert!((circuit_volume(&cards) - LEFT.initial_volume).abs() < 1e-12);
    }
}
