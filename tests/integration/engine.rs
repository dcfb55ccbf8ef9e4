//! Integration tests: the engine against closed-form solutions, on circuits built directly
//! (no parser), so each test isolates the analysis.

use crate::support::resistor;
use hemospice::analysis::{transient, transient_with, EngineOptions, TranStats};
use hemospice::circuit::{
    Capacitor, Circuit, Diode, Inductor, Method, Node, SimOptions, Source, TranSpec,
};
use hemospice::device::diode::{self, DiodeModel};
use hemospice::output::Waveforms;

fn dc_source(name: &str, a: Node, b: Node, v: f64) -> Source {
    Source {
        name: name.into(),
        nodes: [a, b],
        dc: v,
        waveform: None,
        ac: None,
    }
}

fn tran(tstep: f64, tstop: f64, tmax: Option<f64>, uic: bool) -> Option<TranSpec> {
    Some(TranSpec {
        tstep,
        tstop,
        tstart: 0.0,
        tmax,
        uic,
    })
}

fn run(c: &Circuit) -> Waveforms {
    let mut w = Waveforms::default();
    transient(c, &mut w).expect("transient runs");
    w
}

fn column<'a>(w: &'a Waveforms, name: &str) -> &'a [f64] {
    let i = w.find(name).unwrap_or_else(|| panic!("no vector {name}"));
    &w.data[i]
}

/// Largest |simulated − exact| over the output points.
/// The t = 0 point is left out: with UIC it holds the node voltages before any capacitor
/// `ic=` takes effect (as in ngspice).
fn max_error(w: &Waveforms, name: &str, exact: impl Fn(f64) -> f64) -> f64 {
    let t = &w.data[0];
    column(w, name)
        .iter()
        .zip(t)
        .skip(1)
        .map(|(v, &t)| (v - exact(t)).abs())
        .fold(0.0, f64::max)
}

/// V1 (1 V, applied at t = 0 by UIC) → R 1k → C 1µ: v(out) = 1 − e^(−t/RC).
fn rc_step(reltol: f64) -> Circuit {
    Circuit {
        title: "rc step".into(),
        nodes: vec!["in".into(), "out".into()],
        vsources: vec![dc_source("v1", Some(0), None, 1.0)],
        resistors: vec![resistor("r1", Some(0), Some(1), 1e3)],
        capacitors: vec![Capacitor {
            name: "c1".into(),
            nodes: [Some(1), None],
            capacitance: 1e-6,
            ic: Some(0.0),
        }],
        options: SimOptions {
            reltol,
            ..SimOptions::default()
        },
        tran: tran(1e-5, 5e-3, None, true),
        ..Circuit::default()
    }
}

#[test]
fn rc_step_matches_exponential() {
    let w = run(&rc_step(1e-3));
    let err = max_error(&w, "v(out)", |t| 1.0 - (-t / 1e-3).exp());
    assert!(err < 2e-3, "max error {err}");
    let last = *column(&w, "v(out)").last().unwrap();
    assert!((last - (1.0 - (-5.0f64).exp())).abs() < 1e-3);
    assert!(
        (w.data[0].last().unwrap() - 5e-3).abs() < 1e-15,
        "ends at TSTOP"
    );
}

#[test]
fn rc_step_error_falls_with_reltol() {
    let exact = |t: f64| 1.0 - (-t / 1e-3).exp();
    // TMAX out of the way, so truncation-error control alone sets the step.
    let free = |reltol| {
        let mut c = rc_step(reltol);
        c.tran = tran(1e-5, 5e-3, Some(1e-3), true);
        max_error(&run(&c), "v(out)", exact)
    };
    let (loose, tight) = (free(1e-3), free(1e-6));
    assert!(tight < loose / 10.0, "loose {loose}, tight {tight}");
}

/// V1 1 V → R 10 Ω → L 1 mH to ground: i(l1) = (1/R)(1 − e^(−tR/L)).
#[test]
fn rl_current_rise() {
    let c = Circuit {
        title: "rl".into(),
        nodes: vec!["in".into(), "mid".into()],
        vsources: vec![dc_source("v1", Some(0), None, 1.0)],
        resistors: vec![resistor("r1", Some(0), Some(1), 10.0)],
        inductors: vec![Inductor {
            name: "l1".into(),
            nodes: [Some(1), None],
            inductance: 1e-3,
            ic: Some(0.0),
        }],
        tran: tran(1e-6, 5e-4, None, true),
        ..Circuit::default()
    };
    let w = run(&c);
    let tau = 1e-3 / 10.0;
    let err = max_error(&w, "i(l1)", |t| 0.1 * (1.0 - (-t / tau).exp()));
    assert!(err < 0.1 * 2e-3, "max error {err}");
}

/// Series RLC discharging from v(c) = 1 V: underdamped ringing
/// v(t) = e^(−αt)(cos ωd t + (α/ωd) sin ωd t), α = R/2L, ωd = √(1/LC − α²).
fn ringing(method: Method) -> f64 {
    let (r, l, cap) = (1.0, 1e-3, 1e-6);
    let c = Circuit {
        title: "rlc".into(),
        nodes: vec!["top".into(), "mid".into()],
        resistors: vec![resistor("r1", Some(0), Some(1), r)],
        inductors: vec![Inductor {
            name: "l1".into(),
            nodes: [Some(1), None],
            inductance: l,
            ic: Some(0.0),
        }],
        capacitors: vec![Capacitor {
            name: "c1".into(),
            nodes: [Some(0), None],
            capacitance: cap,
            ic: Some(1.0),
        }],
        options: SimOptions {
            method,
            reltol: 1e-4,
            ..SimOptions::default()
        },
        tran: tran(1e-6, 1e-3, None, true),
        ..Circuit::default()
    };
    let w = run(&c);
    let alpha = r / (2.0 * l);
    let wd = (1.0 / (l * cap) - alpha * alpha).sqrt();
    max_error(&w, "v(top)", |t| {
        (-alpha * t).exp() * ((wd * t).cos() + alpha / wd * (wd * t).sin())
    })
}

#[test]
fn rlc_ringing_trapezoidal() {
    let err = ringing(Method::Trapezoidal);
    assert!(err < 1e-2, "max error {err}");
}

#[test]
fn rlc_ringing_gear() {
    let err = ringing(Method::Gear);
    assert!(err < 2e-2, "max error {err}");
}

/// With a fixed step (TMAX forcing it), halving the step divides the trapezoidal error by
/// about four: second-order convergence.
#[test]
fn trapezoidal_converges_at_second_order() {
    let err = |h: f64| {
        let mut c = rc_step(1.0);
        c.options.trtol = 1e9;
        c.tran = tran(h, 2e-3, Some(h), true);
        max_error(&run(&c), "v(out)", |t| 1.0 - (-t / 1e-3).exp())
    };
    // Skip the first (order-1) step's influence by comparing two small steps.
    let (e1, e2) = (err(2e-5), err(1e-5));
    let ratio = e1 / e2;
    assert!((3.0..5.0).contains(&ratio), "ratio {ratio} ({e1} vs {e2})");
}

/// 5 V → 1 kΩ → diode: the operating point solves 5 = R·Id + Vd with
/// Id = IS(e^(Vd/Vt) − 1) + GMIN·Vd; compare with a bisection solve. The t = 0 point is the
/// load point of the operating point's converged Newton iteration, as ngspice reports it:
/// within the node test's RELTOL·|Vd| + VNTOL of the root (3.4e-6 V off here, ngspice's
/// value too). The transient's Newton, whose junction test is the stricter one at the new
/// iterate, ends at the root within 1e-6 V.
#[test]
fn diode_operating_point_matches_bisection() {
    let model = DiodeModel::default();
    let c = Circuit {
        title: "diode op".into(),
        nodes: vec!["in".into(), "a".into()],
        vsources: vec![dc_source("v1", Some(0), None, 5.0)],
        resistors: vec![resistor("r1", Some(0), Some(1), 1e3)],
        diodes: vec![Diode {
            name: "d1".into(),
            nodes: [Some(1), None],
            model: 0,
            area: 1.0,
            off: false,
            ic: None,
        }],
        diode_models: vec![("dmod".into(), model.clone())],
        tran: tran(1e-6, 1e-5, None, false),
        ..Circuit::default()
    };
    let w = run(&c);
    let f = |vd: f64| 5.0 - 1e3 * diode::evaluate(&model, 1.0, vd, 1e-12).current - vd;
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v = column(&w, "v(a)");
    let options = &c.options;
    let newton = options.reltol * lo + options.vntol;
    assert!(
        (v[0] - lo).abs() <= newton,
        "engine {}, bisection {lo}",
        v[0]
    );
    let last = v[v.len() - 1];
    assert!((last - lo).abs() < 1e-6, "engine {last}, bisection {lo}");
}

/// A run stopped by its flag still delivers the points computed so far.
#[test]
fn stop_flag_ends_the_run_and_keeps_points() {
    // Not UIC: the operating point is written as the t = 0 point before the first step.
    let mut c = rc_step(1e-3);
    c.tran = tran(1e-5, 5e-3, None, false);
    let stop = std::sync::atomic::AtomicBool::new(true);
    let mut w = Waveforms::default();
    let result = hemospice::analysis::transient_until(&c, &mut w, &stop);
    assert!(result.is_err());
    assert_eq!(w.len(), 1, "the t = 0 point was written before the stop");
}

/// 5 V step → 100 Ω → diode → 10 µF ‖ 1 kΩ: the junction-space Newton gives the same
/// waveform as full Newton.
#[test]
fn reduced_newton_matches_full_newton() {
    let circuit = Circuit {
        title: "diode charger".into(),
        nodes: vec!["in".into(), "a".into(), "out".into()],
        vsources: vec![dc_source("v1", Some(0), None, 5.0)],
        resistors: vec![
            resistor("r1", Some(0), Some(1), 100.0),
            resistor("rload", Some(2), None, 1e3),
        ],
        capacitors: vec![Capacitor {
            name: "c1".into(),
            nodes: [Some(2), None],
            capacitance: 1e-5,
            ic: Some(0.0),
        }],
        diodes: vec![Diode {
            name: "d1".into(),
            nodes: [Some(1), Some(2)],
            model: 0,
            area: 1.0,
            off: false,
            ic: None,
        }],
        diode_models: vec![("dmod".into(), DiodeModel::default())],
        tran: tran(1e-5, 5e-3, None, true),
        ..Circuit::default()
    };
    let (mut fast, mut full) = (Waveforms::default(), Waveforms::default());
    let full_newton = EngineOptions {
        reduced_newton: false,
        ..EngineOptions::ALL
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let fast_stats = transient(&circuit, &mut fast).unwrap();
    let full_stats = transient_with(&circuit, &full_newton, &mut full, &stop).unwrap();
    assert!(fast_stats.reduced_solves > 0 && full_stats.reduced_solves == 0);
    let (vf, vs) = (column(&fast, "v(out)"), column(&full, "v(out)"));
    assert_eq!(fast.len(), full.len());
    let worst = vf
        .iter()
        .zip(vs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "worst difference {worst}");
    // Charged to 5 V·1k/1.1k minus a diode drop, so between 3 and 4.5 V.
    let end = *vf.last().unwrap();
    assert!((3.0..4.5).contains(&end), "{end}");
}

/// Changing a value on a prepared system gives the same waveform as building the circuit
/// with those values (RC step with R doubled and C halved: same τ, half the current).
#[test]
fn prepared_system_value_change_matches_a_fresh_circuit() {
    let base = rc_step(1e-3);
    let mut doubled = base.clone();
    doubled.resistors[0].resistance = 2e3;
    doubled.capacitors[0].capacitance = 0.5e-6;
    let fresh = run(&doubled);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let mut prepared = hemospice::analysis::Prepared::new(&base).unwrap();
    let mut first = Waveforms::default();
    prepared.transient(&mut first, &stop).unwrap();
    prepared.set_resistance(0, 2e3);
    prepared.set_capacitance(0, 0.5e-6);
    let mut changed = Waveforms::default();
    prepared.transient(&mut changed, &stop).unwrap();
    assert_eq!(changed.data, fresh.data);
    assert_ne!(changed.data, first.data);
}

/// A prepared system whose values were changed and restored is bit-identical to a fresh one,
/// and a changed capacitance also changes the UIC charge (`ic=` times the new C).
#[test]
fn prepared_values_restore_exactly_and_seed_uic_charge() {
    let stop = std::sync::atomic::AtomicBool::new(false);
    let base = rc_step(1e-3);
    let mut prepared = hemospice::analysis::Prepared::new(&base).unwrap();
    let mut first = Waveforms::default();
    prepared.transient(&mut first, &stop).unwrap();
    prepared.set_resistance(0, 1234.5);
    prepared.set_capacitance(0, 3.3e-6);
    prepared.set_resistance(0, 1e3);
    prepared.set_capacitance(0, 1e-6);
    let mut again = Waveforms::default();
    prepared.transient(&mut again, &stop).unwrap();
    assert_eq!(first.data, again.data);

    // C charged to 1 V discharging into R: q0 = C·ic follows the changed C.
    let mut discharge = rc_step(1e-3);
    discharge.vsources.clear();
    discharge.nodes = vec!["out".into()];
    discharge.resistors[0].nodes = [Some(0), None];
    discharge.capacitors[0].nodes = [Some(0), None];
    discharge.capacitors[0].ic = Some(1.0);
    let mut expected_circuit = discharge.clone();
    expected_circuit.capacitors[0].capacitance = 2e-6;
    let expected = run(&expected_circuit);
    let mut p = hemospice::analysis::Prepared::new(&discharge).unwrap();
    p.set_capacitance(0, 2e-6);
    let mut got = Waveforms::default();
    p.transient(&mut got, &stop).unwrap();
    assert_eq!(got.data, expected.data);
    let v = column(&got, "v(out)");
    assert!((v[1] - 1.0).abs() < 1e-2, "starts near 1 V: {}", v[1]);
}

/// A deck's circuit (the deck text given whole).
fn deck(text: &str) -> Circuit {
    let parsed = hemospice::parse::parse_str(text, "deck.cir").unwrap_or_else(|e| panic!("{e}"));
    let (circuit, _) =
        hemospice::circuit::elaborate::elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}"));
    circuit
}

/// Runs with the fast paths as given, and the stats.
fn run_with(c: &Circuit, engine: &EngineOptions) -> (Waveforms, TranStats) {
    let mut w = Waveforms::default();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let stats = transient_with(c, engine, &mut w, &stop).unwrap_or_else(|e| panic!("{e}"));
    (w, stats)
}

fn worst_difference(a: &Waveforms, b: &Waveforms, name: &str) -> f64 {
    assert_eq!(a.len(), b.len(), "{name}: the runs took different steps");
    (column(a, name).iter().zip(column(b, name)))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// A pulsed elastance-like chamber: a B pressure source reading a volume node and a time
/// law, diode valves, a B quadratic drop through a 0 V sensor, an RC load.
const ELASTANCE_CHAMBER: &str = "node-controlled behavioural source beside junctions
Vfill fill 0 10
Din fill ch dv
Bp ch 0 V = (0.05 + 2*(time - 0.8*floor(time/0.8) < 0.3 ? 1 : 0))*(v(vol) - 10)
Vsense ch chs 0
Fin 0 vol Vsense -1
Cvol vol 0 1 ic=100
Rleak vol 0 1e9
Dout chs out dv
Vmeter out m 0
Bdrop m load V = 0.01*i(vmeter) + 0.001*abs(i(vmeter))*i(vmeter)
Rload load 0 1
Cload load 0 1
.model dv D(is=1e-6 n=2)
.tran 1m 2.4
.end
";

/// Full Newton's options: the reduced Newton off.
const FULL_NEWTON: EngineOptions = EngineOptions {
    reduced_newton: false,
    ..EngineOptions::ALL
};

/// The reduced Newton, taking the junctions and both behavioural voltage sources (one
/// reading node voltages, one a branch current), solves most points and gives full
/// Newton's waveforms.
#[test]
fn reduced_newton_takes_behavioural_voltage_sources_and_matches_full_newton() {
    let c = deck(ELASTANCE_CHAMBER);
    let (fast, fast_stats) = run_with(&c, &EngineOptions::ALL);
    let (full, full_stats) = run_with(&c, &FULL_NEWTON);
    assert!(
        fast_stats.reduced_solves > fast_stats.accepted_steps / 2,
        "{fast_stats:?}"
    );
    assert_eq!(full_stats.reduced_solves, 0);
    for name in ["v(ch)", "v(vol)", "v(load)", "i(vmeter)"] {
        let scale = column(&full, name)
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = worst_difference(&fast, &full, name);
        assert!(worst <= 1e-6 * scale.max(1.0), "{name}: {worst} of {scale}");
    }
}

/// A behavioural current source (a tanh valve into an inductor) keeps the circuit on full
/// Newton (see `analysis::reduced`), which solves it: the valve passes the forward flow.
#[test]
fn reduced_newton_steps_aside_for_behavioural_current_sources() {
    let text = "tanh valve into an inductor
V1 in 0 SIN(0 10 1)
Bvalve in mid I = (v(in)-v(mid))/(100+49950*(1+tanh(100*(v(mid)-v(in)))))
L1 mid out 1m
R1 out 0 100
.tran 1m 2
.end
";
    let (waves, stats) = run_with(&deck(text), &EngineOptions::ALL);
    assert_eq!(stats.reduced_solves, 0, "{stats:?}");
    let flow = column(&waves, "i(l1)");
    let forward = flow.iter().fold(0.0f64, |m, &q| m.max(q));
    let backward = flow.iter().fold(0.0f64, |m, &q| m.max(-q));
    // Open: 10 V over 200 Ω; closed: over ~10⁵ Ω.
    assert!((forward - 0.05).abs() < 1e-3, "forward peak {forward}");
    assert!(backward < 2e-4, "backward peak {backward}");
}

/// A chain of `count` sections, each a behavioural drop `law(i)` behind a 0 V sensor, then
/// `series` (an element card from the drop's output `d{k}` to the next node `{b}`), and
/// a capacitor to ground; driven by a 50 Hz sine into a 10 Ω load, at RELTOL 1e-5 so that
/// runs taking different steps agree closely.
fn drop_chain(count: usize, law: &str, series: &str) -> String {
    let mut text = String::from("behavioural drop chain\nV1 n0 0 SIN(0 1 50)\n");
    for k in 0..count {
        let (a, b) = (format!("n{k}"), format!("n{}", k + 1));
        let law = law.replace("{i}", &format!("i(vs{k})"));
        text += &format!("Vs{k} {a} s{k} 0\nB{k} s{k} d{k} V = {law}\n");
        let series = series.replace("{k}", &k.to_string()).replace("{b}", &b);
        text += &format!("{series}\nC{k} {b} 0 1m\n");
    }
    text + &format!("R n{count} 0 10\n.options reltol=1e-5\n.tran 1m 40m\n.end\n")
}

/// Full Newton's and the default engine's waveforms of `text` agree within `fraction` of
/// each vector's peak; returns the default engine's statistics.
fn agrees_with_full_newton(text: &str, names: &[&str], fraction: f64) -> TranStats {
    let c = deck(text);
    let (fast, fast_stats) = run_with(&c, &EngineOptions::ALL);
    let (full, full_stats) = run_with(&c, &FULL_NEWTON);
    assert_eq!(full_stats.reduced_solves, 0);
    for name in names {
        let scale = column(&full, name)
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = interpolated_difference(&fast, &full, name);
        assert!(worst <= fraction * scale, "{name}: {worst} of {scale}");
    }
    fast_stats
}

/// The largest difference of `name` between `a`, interpolated linearly, and `b` at `b`'s
/// time points (the two runs may take different steps).
fn interpolated_difference(a: &Waveforms, b: &Waveforms, name: &str) -> f64 {
    let (ta, va) = (column(a, "time"), column(a, name));
    let (tb, vb) = (column(b, "time"), column(b, name));
    let at = |t: f64| {
        let k = ta.partition_point(|&x| x < t).clamp(1, ta.len() - 1);
        let f = (t - ta[k - 1]) / (ta[k] - ta[k - 1]);
        va[k - 1] + f * (va[k] - va[k - 1])
    };
    (tb.iter().zip(vb))
        .map(|(&t, &v)| (at(t) - v).abs())
        .fold(0.0, f64::max)
}

/// More behavioural drops than the dense reduced space takes, each in series with an
/// inductor: they are lagged (held at a value per linear solve, then updated), most points
/// solve that way, and the waveforms are full Newton's.
#[test]
fn reduced_newton_lags_sources_beyond_the_dense_space() {
    let count = hemospice::analysis::reduced::MAX_CONTROLS + 1;
    let text = drop_chain(count, "0.1*{i} + 0.01*abs({i})*{i}", "L{k} d{k} {b} 10m");
    let last = format!("v(n{count})");
    let stats = agrees_with_full_newton(&text, &["v(n1)", &last, "i(vs0)"], 1e-3);
    assert!(stats.reduced_solves > stats.accepted_steps / 2, "{stats:?}");
}

/// The same drops straight between capacitors: the lagged iteration diverges at
/// short steps and full Newton takes those steps; the waveforms are still full Newton's.
#[test]
fn diverging_lagged_sources_hand_their_steps_to_full_newton() {
    let count = hemospice::analysis::reduced::MAX_CONTROLS + 1;
    let text = drop_chain(count, "0.1*{i} + 0.01*abs({i})*{i}", "Rd{k} d{k} {b} 1e-6");
    let last = format!("v(n{count})");
    let stats = agrees_with_full_newton(&text, &["v(n1)", &last, "i(vs0)"], 1e-3);
    assert!(stats.reduced_solves < stats.accepted_steps, "{stats:?}");
}
