//! Inductors in companion form during a transient (`analysis::elimination`: the branch row
//! replaced by the conductance `1/(R + a0·L)`, the branch current restored after each
//! solve): an inductor alone fed a current ramp, an RL response in both orientations, an LC
//! tank and a diode fed through an inductor, against closed forms.

use crate::support::{column, max_error};
use hemospice::output::Waveforms;

fn simulate(deck: &str) -> Waveforms {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("deck.cir");
    std::fs::write(&path, deck).unwrap_or_else(|e| panic!("{e}"));
    hemospice::simulate_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A current ramp of 10 A/s into 1 mH alone (no series resistance: g = 1/(a0·L)):
/// v = L·di/dt = 10 mV from the first step on, and the restored branch current is the
/// source's, ±10·t (both orientations); every integration method is exact on a ramp.
#[test]
fn inductor_alone_fed_a_current_ramp() {
    for (nodes, sign) in [("n 0", 1.0), ("0 n", -1.0)] {
        let w = simulate(&format!(
            "ramp\nI1 0 n PWL(0 0 100u 1m)\nL1 {nodes} 1m ic=0\n.tran 1u 100u uic\n.end\n"
        ));
        let i_err = max_error(&w, "i(l1)", |t| sign * 10.0 * t);
        assert!(i_err < 1e-12, "i(l1) max error {i_err} A ({nodes})");
        let (t, v) = (&w.data[0], column(&w, "v(n)"));
        for k in (0..t.len()).filter(|&k| t[k] > 0.0) {
            let err = (v[k] - 0.01).abs();
            assert!(err < 1e-9, "t = {:e}: v(n) off by {err} V ({nodes})", t[k]);
        }
    }
}

/// V1 1 V → R1 1 kΩ → `mid`, R2 1 kΩ and 10 mH from `mid` to ground (`mid` touches three
/// elements, so no series node is eliminated): Thévenin 0.5 V behind 500 Ω, τ = 20 µs,
/// v(mid) = 0.5·e^(−t/τ), the inductor current ±(1/1 kΩ)(1 − e^(−t/τ)). The restored
/// current closes KCL at `mid` at every point.
#[test]
fn rl_response_in_both_orientations() {
    let tau = 10e-3 / 500.0;
    for (nodes, sign) in [("mid 0", 1.0), ("0 mid", -1.0)] {
        let w = simulate(&format!(
            "rl\nV1 in 0 1\nR1 in mid 1k\nR2 mid 0 1k\nL1 {nodes} 10m ic=0\n\
             .tran 0.2u 100u uic\n.end\n"
        ));
        let v_err = max_error(&w, "v(mid)", |t| 0.5 * (-t / tau).exp());
        assert!(v_err < 1e-3, "v(mid) max error {v_err} V ({nodes})");
        let i_err = max_error(&w, "i(l1)", |t| sign * 1e-3 * (1.0 - (-t / tau).exp()));
        assert!(i_err < 1e-6, "i(l1) max error {i_err} A ({nodes})");
        let (vin, vmid, i) = (
            column(&w, "v(in)"),
            column(&w, "v(mid)"),
            column(&w, "i(l1)"),
        );
        for k in 0..vin.len() {
            let kcl = (vin[k] - vmid[k]) / 1e3 - vmid[k] / 1e3 - sign * i[k];
            assert!(kcl.abs() < 1e-12, "point {k}: KCL at mid leaves {kcl} A");
        }
    }
}

/// 1 µF charged to 1 V across 1 mH: v = cos(ωt), i(L) = √(C/L)·sin(ωt), ω = 1/√(LC),
/// over ten periods; the energy ½Cv² + ½Li² stays ½C.
#[test]
fn lc_tank_rings_at_its_resonance() {
    let (l, c): (f64, f64) = (1e-3, 1e-6);
    let w = simulate("lc\nC1 n 0 1u ic=1\nL1 n 0 1m ic=0\n.tran 0.5u 2m uic\n.end\n");
    let omega = 1.0 / (l * c).sqrt();
    let v_err = max_error(&w, "v(n)", |t| (omega * t).cos());
    assert!(v_err < 1e-2, "v(n) max error {v_err} V");
    let amplitude = (c / l).sqrt();
    let i_err = max_error(&w, "i(l1)", |t| amplitude * (omega * t).sin());
    assert!(i_err < 1e-2 * amplitude, "i(l1) max error {i_err} A");
    let (v, i) = (column(&w, "v(n)"), column(&w, "i(l1)"));
    for k in 0..v.len() {
        let energy = 0.5 * c * v[k] * v[k] + 0.5 * l * i[k] * i[k];
        let drift = (energy / (0.5 * c) - 1.0).abs();
        assert!(drift < 1e-3, "point {k}: energy off by a fraction {drift}");
    }
}

/// 2 V → 1 mH → `d`, an ideal diode (RON = 1 Ω, VFWD = 0.5 V, ROFF = 1 MΩ, sharp corners)
/// from `d` to ground: `d` is held by the inductor and the junction only. Once on (after
/// ~0.3 ns), v(d) = 0.5 + i and L·di/dt = 1.5 − i: i = 1.5·(1 − e^(−t/τ)), τ = 1 ms.
#[test]
fn diode_fed_through_an_inductor() {
    let w = simulate(
        "valve\nV1 in 0 2\nL1 in d 1m ic=0\nA1 d 0 valve\n\
         .model valve sidiode(Ron=1 Roff=1Meg Vfwd=0.5 Vrev=100)\n\
         .tran 2u 3m uic\n.end\n",
    );
    let i_err = max_error(&w, "i(l1)", |t| 1.5 * (1.0 - (-t / 1e-3).exp()));
    assert!(i_err < 1.5e-3, "i(l1) max error {i_err} A");
    let (t, v, i) = (&w.data[0], column(&w, "v(d)"), column(&w, "i(l1)"));
    for k in (0..t.len()).filter(|&k| t[k] > 1e-6) {
        // On the diode's forward line: i = VFWD·goff + (v − VFWD)·gon.
        let line = 0.5e-6 + (v[k] - 0.5) - i[k];
        assert!(
            line.abs() < 1e-6,
            "t = {:e}: off the forward line by {line} A",
            t[k]
        );
    }
}
