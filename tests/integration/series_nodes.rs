//! Nodes between one resistor and one inductor, which the engine takes out of the matrix and
//! restores after each solve (`analysis::series`): their voltages against closed forms, in
//! both inductor orientations, at the operating point, and after a prepared system's
//! series resistance is changed.

use std::sync::atomic::AtomicBool;

use crate::support::{column, max_error, resistor};
use hemospice::analysis::{transient, Prepared};
use hemospice::circuit::{Circuit, Inductor, Node, Source, TranSpec};
use hemospice::output::Waveforms;

fn inductor(name: &str, a: Node, b: Node, l: f64) -> Inductor {
    Inductor {
        name: name.into(),
        nodes: [a, b],
        inductance: l,
        ic: Some(0.0),
    }
}

/// V1 1 V (applied at t = 0 by UIC) → R → node `mid` → L to ground, the inductor written
/// `mid → 0` or `0 → mid`: v(mid) = e^(−t·R/L), the inductor current ±(1/R)(1 − e^(−t·R/L)).
fn rl_step(r: f64, inductor_from_mid: bool) -> Circuit {
    let nodes = match inductor_from_mid {
        true => [Some(1), None],
        false => [None, Some(1)],
    };
    Circuit {
        title: "rl step".into(),
        nodes: vec!["in".into(), "mid".into()],
        vsources: vec![Source {
            name: "v1".into(),
            nodes: [Some(0), None],
            dc: 1.0,
            waveform: None,
            ac: None,
        }],
        resistors: vec![resistor("r1", Some(0), Some(1), r)],
        inductors: vec![Inductor {
            nodes,
            ..inductor("l1", None, None, 1e-3)
        }],
        tran: Some(TranSpec {
            tstep: 1e-6,
            tstop: 5e-4,
            tstart: 0.0,
            tmax: None,
            uic: true,
        }),
        ..Circuit::default()
    }
}

fn check_rl(w: &Waveforms, r: f64, sign: f64) {
    let tau = 1e-3 / r;
    let v_err = max_error(w, "v(mid)", |t| (-t / tau).exp());
    assert!(v_err < 2e-3, "v(mid) max error {v_err} (R = {r})");
    let i_err = max_error(w, "i(l1)", |t| sign / r * (1.0 - (-t / tau).exp()));
    assert!(i_err < 2e-3 / r, "i(l1) max error {i_err} (R = {r})");
    // The restored node obeys Ohm's law with the branch current at every point.
    let (vin, vmid, i) = (column(w, "v(in)"), column(w, "v(mid)"), column(w, "i(l1)"));
    for k in 0..vin.len() {
        let ohm = vin[k] - vmid[k] - r * sign * i[k];
        assert!(ohm.abs() < 1e-12, "point {k}: v(in) − v(mid) − R·i = {ohm}");
    }
}

#[test]
fn series_node_voltage_follows_the_exponential() {
    for (from_mid, sign) in [(true, 1.0), (false, -1.0)] {
        let mut w = Waveforms::default();
        transient(&rl_step(10.0, from_mid), &mut w).expect("transient runs");
        check_rl(&w, 10.0, sign);
    }
}

#[test]
fn changed_series_resistance_is_used_and_matches_a_fresh_build() {
    let circuit = rl_step(10.0, true);
    let mut prepared = Prepared::new(&circuit).expect("system");
    prepared.set_resistance(0, 40.0);
    let mut changed = Waveforms::default();
    prepared
        .transient(&mut changed, &AtomicBool::new(false))
        .expect("transient runs");
    check_rl(&changed, 40.0, 1.0);
    let mut fresh = Waveforms::default();
    transient(&rl_step(40.0, true), &mut fresh).expect("transient runs");
    assert_eq!(
        changed.data, fresh.data,
        "changed in place = built with the value"
    );
}

/// V1 1 V → R1 1 kΩ → `mid` → L 1 mH → `out` → R2 3 kΩ to ground, from the operating
/// point: the inductor is a short at DC, so v(mid) = v(out) = 0.75 V throughout.
#[test]
fn series_node_at_the_operating_point() {
    let circuit = Circuit {
        title: "divider through an inductor".into(),
        nodes: vec!["in".into(), "mid".into(), "out".into()],
        vsources: vec![Source {
            name: "v1".into(),
            nodes: [Some(0), None],
            dc: 1.0,
            waveform: None,
            ac: None,
        }],
        resistors: vec![
            resistor("r1", Some(0), Some(1), 1e3),
            resistor("r2", Some(2), None, 3e3),
        ],
        inductors: vec![inductor("l1", Some(1), Some(2), 1e-3)],
        tran: Some(TranSpec {
            tstep: 1e-6,
            tstop: 1e-5,
            tstart: 0.0,
            tmax: None,
            uic: false,
        }),
        ..Circuit::default()
    };
    let mut w = Waveforms::default();
    transient(&circuit, &mut w).expect("transient runs");
    for name in ["v(mid)", "v(out)"] {
        let err = max_error(&w, name, |_| 0.75);
        assert!(err < 1e-9, "{name} max error {err}");
    }
    let err = max_error(&w, "i(l1)", |_| 0.25e-3);
    assert!(err < 1e-12, "i(l1) max error {err}");
}
