//! The paper's heart: ventricles as PWL pressure sources (mmHg vs s) repeated every period with `r=0`,
//! and the four valves as diodes (flow ml/s vs pressure drop mmHg).
//!
//! Each ventricle is written as two sources with the same waveform: `Vlv` feeds the aortic valve
//! and `Vlv_fill` receives the mitral flow (`Vrv`/`Vrv_fill` likewise). Node voltages and every
//! branch current are exactly those of one shared source; the split only makes `i(Vlv)` the
//! (negated) aortic-valve flow, so cardiac output = mean(−i(vlv)).
//!
//! `r=0` is used because ngspice 39.3 hangs with `r` equal to the last time point and holds
//! v(r) at the end of each period: with r=0, v(r) = v(tn), so the waveform repeats exactly.
//! ngspice does not repeat the breakpoints in later periods; `.tran` TMAX = 1 ms limits the
//! error at the corners.

use super::cards;
use crate::parse::ast::Item;

/// Period of the waveforms below, s (75 bpm).
pub const BASE_PERIOD_S: f64 = 0.8;

/// LV pressure over one beat at 75 bpm (t s, mmHg): 11 → 120 mmHg (paper Fig. 6).
pub const LV_PRESSURE: [(f64, f64); 9] = [
    (0.0, 11.0),
    (0.05, 80.0),
    (0.10, 112.0),
    (0.15, 120.0),
    (0.22, 115.0),
    (0.28, 100.0),
    (0.32, 60.0),
    (0.36, 11.0),
    (0.8, 11.0),
];

/// RV pressure over one beat at 75 bpm (t s, mmHg): 7 → 29 mmHg (paper Fig. 5).
pub const RV_PRESSURE: [(f64, f64); 8] = [
    (0.0, 7.0),
    (0.03, 12.0),
    (0.08, 25.0),
    (0.13, 29.0),
    (0.22, 26.0),
    (0.28, 20.0),
    (0.33, 7.0),
    (0.8, 7.0),
];

/// How the ventricles are modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeartKind {
    /// The paper's prescribed-pressure PWL sources (this module).
    #[default]
    Pwl,
    /// Time-varying elastances in a closed loop (`super::elastance`).
    Elastance,
}

/// How the valves are modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ValveKind {
    /// Standard `D` diode: I = IS·(exp(V/(N·Vt)) − 1) with series RS.
    #[default]
    Shockley,
    /// XSPICE `sidiode`: piecewise-linear Ron/Roff with a large Vrev.
    Ideal,
}

/// Shockley valve: IS (ml/s), N, RS (mmHg·s/ml). Open at 500 ml/s the valve drops
/// N·Vt·ln(500/IS) + 500·RS ≈ 1.0 + 0.5 mmHg; closed, it leaks IS = 1e-6 ml/s.
pub const SHOCKLEY_VALVE: [(&str, f64); 3] = [("is", 1e-6), ("n", 2.0), ("rs", 1e-3)];

/// Ideal valve: Ron 1e-3 mmHg·s/ml, Roff 1e6 (closed leak ≤ 1e-4 ml/s), no forward drop,
/// reverse breakdown far beyond any pressure in the deck.
pub const IDEAL_VALVE: [(&str, f64); 4] =
    [("ron", 1e-3), ("roff", 1e6), ("vfwd", 0.0), ("vrev", 1e6)];

/// Model name used by every valve.
pub fn valve_model_name(kind: ValveKind) -> &'static str {
    match kind {
        ValveKind::Shockley => "valve",
        ValveKind::Ideal => "valve_ideal",
    }
}

/// The `.model` card of the valves.
pub fn valve_model(kind: ValveKind) -> Item {
    match kind {
        ValveKind::Shockley => cards::model(valve_model_name(kind), "D", &SHOCKLEY_VALVE),
        ValveKind::Ideal => cards::model(valve_model_name(kind), "sidiode", &IDEAL_VALVE),
    }
}

/// A valve element named `D<name>` (Shockley) or `A<name>` (ideal), conducting anode → cathode.
pub fn valve(name: &str, anode: &str, cathode: &str, kind: ValveKind) -> Item {
    let model = valve_model_name(kind);
    match kind {
        ValveKind::Shockley => cards::diode(format!("D{name}"), anode, cathode, model),
        ValveKind::Ideal => cards::code_model(format!("A{name}"), anode, cathode, model),
    }
}

/// A waveform with its time axis scaled to `period` s, without repeated end points.
pub fn scaled(shape: &[(f64, f64)], period: f64) -> Vec<(f64, f64)> {
    let k = period / BASE_PERIOD_S;
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(shape.len());
    for &(t, v) in shape {
        let point = (super::lumped::round_sig(t * k, 9), v);
        if out.last() != Some(&point) {
            out.push(point);
        }
    }
    out
}

/// A ventricle source `V<name> node 0 PWL(...) r=0` with the shape scaled to `period`.
pub fn ventricle(name: &str, node: &str, shape: &[(f64, f64)], period: f64) -> Item {
    cards::pwl_source(
        format!("V{name}"),
        node,
        "0",
        &scaled(shape, period),
        Some(0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn extremes(shape: &[(f64, f64)]) -> (f64, f64) {
        shape
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &(_, v)| {
                (lo.min(v), hi.max(v))
            })
    }

    #[test]
    fn ventricles_span_the_papers_pressures_and_close_the_period() {
        assert_eq!(extremes(&LV_PRESSURE), (11.0, 120.0));
        assert_eq!(extremes(&RV_PRESSURE), (7.0, 29.0));
        for shape in [&LV_PRESSURE[..], &RV_PRESSURE[..]] {
            let s = scaled(shape, 0.6);
            assert!(s.windows(2).all(|w| w[1].0 > w[0].0), "times increase");
            assert_eq!(s.first().map(|p| p.0), Some(0.0));
            assert!(s.last().is_some_and(|p| (p.0 - 0.6).abs() < 1e-12));
            // r=0 repeats correctly in ngspice only when v(0) == v(tn).
            assert_eq!(s.first().map(|p| p.1), s.last().map(|p| p.1));
        }
    }

    #[test]
    fn shockley_valve_drops_one_to_two_mmhg_at_peak_flow_and_barely_leaks() {
        let get = |k: &str| {
            SHOCKLEY_VALVE
                .iter()
                .find(|p| p.0 == k)
                .map_or(0.0, |p| p.1)
        };
        let (is, n, rs) = (get("is"), get("n"), get("rs"));
        let vt = 1.380649e-23 * 300.15 / 1.602176634e-19;
        let drop = |i: f64| n * vt * (i / is + 1.0).ln() + i * rs;
        assert!((1.0..2.0).contains(&drop(500.0)), "{}", drop(500.0));
        assert!(is <= 1e-5, "closed-valve leak {is} ml/s");
    }
}
