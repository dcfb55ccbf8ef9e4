//! Integration tests: devices (diode and sidiode physics, source waveforms and breakpoints).
//!
//! Expected values are closed forms, numerical derivatives, hand-computed waveform values, or
//! ngspice 39.3 DC sweeps (deck and command given next to each table).

use hemospice::device::diode::{
    self, critical_voltage, limit_junction_voltage, series_resistance, thermal_voltage,
    DiodeJunction, DiodeModel,
};
use hemospice::device::sidiode::{self, SidiodeModel};
use hemospice::device::source::Waveform;

const GMIN: f64 = 1e-12;

fn assert_rel(actual: f64, expected: f64, rel: f64, what: &str) {
    let scale = expected.abs().max(1e-300);
    assert!(
        (actual - expected).abs() <= rel * scale,
        "{what}: got {actual:e}, expected {expected:e} (relative tolerance {rel:e})"
    );
}

fn assert_close(actual: f64, expected: f64, abs: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= abs,
        "{what}: got {actual}, expected {expected} (tolerance {abs:e})"
    );
}

fn central_difference(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

fn diode_model(params: &[(&str, f64)]) -> DiodeModel {
    let mut model = DiodeModel::default();
    for &(name, value) in params {
        model
            .set_param(name, value)
            .unwrap_or_else(|e| panic!("{name}={value}: {e}"));
    }
    model
}

// ---------------------------------------------------------------- diode

#[test]
fn diode_thermal_voltage_is_k_over_q_at_27_celsius() {
    assert_rel(
        thermal_voltage(),
        1.380_648_52e-23 * 300.15 / 1.602_176_620_8e-19,
        1e-15,
        "Vt",
    );
}

#[test]
fn diode_forward_current_is_shockley_closed_form() {
    let model = diode_model(&[("is", 2e-14), ("n", 1.7)]);
    let area = 2.5;
    let vte = 1.7 * thermal_voltage();
    for vd in [-0.1, 0.0, 0.1, 0.3, 0.5, 0.65, 0.8, 1.0] {
        let op = diode::evaluate(&model, area, vd, GMIN);
        let expected = 2e-14 * area * ((vd / vte).exp() - 1.0) + GMIN * vd;
        assert_rel(op.current, expected, 1e-12, &format!("I({vd})"));
    }
}

/// ngspice 39.3, `ngspice -n -b -r out.raw` on:
/// ```text
/// v1 a 0 0
/// d1 a 0 dm
/// .model dm D(IS=1e-12 N=1.5 BV=5 IBV=1m)
/// .dc v1 -6 0.8 0.1
/// ```
/// (sweep voltage as written in the rawfile, diode current = −i(v1)).
const NGSPICE_DIODE_SWEEP: [(f64, f64); 12] = [
    (-5.200000000000003, -0.1732936761083614),
    (-5.100000000000003, -0.01316410453839545),
    (-5.000000000000004, -0.0009999998437729418),
    (-4.900000000000004, -7.596412954035368e-05),
    (-4.800000000000004, -5.770553962743943e-06),
    (-4.700000000000005, -4.383594865166229e-07),
    (-4.600000000000005, -3.330384300838375e-08),
    (-2.000000000000005, -2.999990187099934e-12),
    (0.4999999999999954, 3.953269412268274e-07),
    (0.5999999999999954, 5.204132200237234e-06),
    (0.6999999999999954, 6.850775629995863e-05),
    (0.7999999999999954, 0.0009018434144249868),
];

#[test]
fn diode_current_matches_ngspice_across_forward_reverse_and_breakdown() {
    let model = diode_model(&[("is", 1e-12), ("n", 1.5), ("bv", 5.0), ("ibv", 1e-3)]);
    for (vd, expected) in NGSPICE_DIODE_SWEEP {
        let op = diode::evaluate(&model, 1.0, vd, GMIN);
        assert_rel(op.current, expected, 1e-9, &format!("I({vd})"));
    }
}

#[test]
fn diode_breakdown_current_at_minus_bv_is_ibv() {
    for (is, n, bv, ibv) in [
        (1e-14, 1.0, 10.0, 1e-3),
        (1e-12, 1.5, 5.0, 1e-3),
        (1e-9, 2.0, 30.0, 5e-2),
    ] {
        let model = diode_model(&[("is", is), ("n", n), ("bv", bv), ("ibv", ibv)]);
        let op = diode::evaluate(&model, 1.0, -bv, 0.0);
        // ngspice matches to its RELTOL (1e-3).
        assert_rel(op.current, -ibv, 1e-3, &format!("I(-{bv})"));
        let matched = DiodeJunction::new(&model, 1.0)
            .breakdown_voltage()
            .expect("bv given");
        assert!(matched > 0.0 && matched < bv, "matched BV' = {matched}");
    }
    // IBV below IS·BV/Vt: ngspice raises IBV and keeps BV' = BV.
    let model = diode_model(&[("is", 1e-6), ("bv", 2.0), ("ibv", 1e-9)]);
    assert_eq!(
        DiodeJunction::new(&model, 1.0).breakdown_voltage(),
        Some(2.0)
    );
}

#[test]
fn diode_conductance_is_derivative_of_current_in_every_region() {
    let model = diode_model(&[("is", 1e-12), ("n", 1.5), ("bv", 5.0), ("ibv", 1e-3)]);
    let junction = DiodeJunction::new(&model, 1.0);
    let matched = junction.breakdown_voltage().expect("bv given");
    let vte = 1.5 * thermal_voltage();
    let voltages = [
        0.8,
        0.6,
        0.2,
        0.0,
        -0.05,
        -3.0 * vte + 0.01,
        -3.0 * vte - 0.01,
        -0.5,
        -2.0,
        -matched + 0.01,
        -matched - 0.01,
        -5.0,
        -5.3,
    ];
    for vd in voltages {
        let numeric = central_difference(|v| junction.evaluate(v, GMIN).current, vd, 1e-7);
        let op = junction.evaluate(vd, GMIN);
        assert_rel(op.conductance, numeric, 1e-6, &format!("g({vd})"));
    }
}

#[test]
fn diode_current_and_conductance_are_continuous_at_minus_three_vte() {
    let model = diode_model(&[("is", 1e-12), ("n", 1.5)]);
    let edge = -3.0 * 1.5 * thermal_voltage();
    let below = diode::evaluate(&model, 1.0, edge * (1.0 + 1e-12), 0.0);
    let above = diode::evaluate(&model, 1.0, edge * (1.0 - 1e-12), 0.0);
    assert_rel(below.current, above.current, 1e-9, "I at -3Vte");
    assert_rel(below.conductance, above.conductance, 1e-9, "g at -3Vte");
}

fn capacitive_model() -> DiodeModel {
    diode_model(&[
        ("is", 1e-14),
        ("cjo", 2e-12),
        ("vj", 0.8),
        ("m", 0.4),
        ("fc", 0.5),
        ("tt", 5e-9),
    ])
}

#[test]
fn diode_capacitance_is_derivative_of_charge() {
    let junction = DiodeJunction::new(&capacitive_model(), 1.5);
    for vd in [-5.0, -1.0, -0.2, 0.0, 0.2, 0.39, 0.41, 0.6, 0.75, 0.9] {
        let numeric = central_difference(|v| junction.evaluate(v, GMIN).charge, vd, 1e-7);
        let op = junction.evaluate(vd, GMIN);
        assert_rel(op.capacitance, numeric, 1e-6, &format!("C({vd})"));
    }
}

#[test]
fn diode_depletion_charge_matches_closed_form_below_fc_vj() {
    // tt = 0: pure depletion, Q = CJO·VJ·(1 − (1 − v/VJ)^(1−M))/(1 − M).
    let model = diode_model(&[("cjo", 1e-12), ("vj", 0.7), ("m", 0.33)]);
    for vd in [-3.0, -0.5, 0.0, 0.2] {
        let op = diode::evaluate(&model, 1.0, vd, 0.0);
        let x: f64 = 1.0 - vd / 0.7;
        let q = 1e-12 * 0.7 * (1.0 - x.powf(0.67)) / 0.67;
        assert_close(op.charge, q, 1e-24, &format!("Q({vd})"));
        assert_rel(op.capacitance, 1e-12 * x.powf(-0.33), 1e-12, "C");
    }
}

#[test]
fn diode_charge_and_capacitance_are_continuous_at_fc_vj() {
    let model = capacitive_model();
    let knee = 0.5 * 0.8;
    let below = diode::evaluate(&model, 1.0, knee - 1e-12, GMIN);
    let above = diode::evaluate(&model, 1.0, knee + 1e-12, GMIN);
    assert_rel(below.charge, above.charge, 1e-9, "Q at fc·vj");
    assert_rel(below.capacitance, above.capacitance, 1e-9, "C at fc·vj");
}

#[test]
fn diode_diffusion_charge_is_transit_time_times_current() {
    let model = diode_model(&[("tt", 1e-8)]);
    let op = diode::evaluate(&model, 1.0, 0.7, GMIN);
    // No depletion capacitance (cjo = 0); the diffusion charge excludes GMIN·vd.
    assert_rel(op.charge, 1e-8 * (op.current - GMIN * 0.7), 1e-12, "Q");
    assert_rel(op.capacitance, 1e-8 * (op.conductance - GMIN), 1e-12, "C");
}

#[test]
fn diode_area_scales_saturation_current_capacitance_and_resistance() {
    let model = diode_model(&[("cjo", 1e-12), ("rs", 10.0)]);
    let one = diode::evaluate(&model, 1.0, 0.6, 0.0);
    let three = diode::evaluate(&model, 3.0, 0.6, 0.0);
    assert_rel(three.current, 3.0 * one.current, 1e-12, "I");
    assert_rel(three.capacitance, 3.0 * one.capacitance, 1e-12, "C");
    assert_rel(series_resistance(&model, 4.0), 2.5, 1e-15, "RS/area");
}

#[test]
fn diode_critical_voltage_is_where_is_exp_equals_vte_over_sqrt2() {
    let model = diode_model(&[("is", 3e-15), ("n", 1.2)]);
    let vte = 1.2 * thermal_voltage();
    let vcrit = critical_voltage(&model, 2.0);
    assert_rel(
        2.0 * 3e-15 * (vcrit / vte).exp(),
        vte / std::f64::consts::SQRT_2,
        1e-12,
        "IS·exp(vcrit/Vte)",
    );
}

#[test]
fn diode_grading_coefficient_is_limited_to_ngspice_maximum() {
    let steep = diode_model(&[("cjo", 1e-12), ("m", 0.95)]);
    let limited = diode_model(&[("cjo", 1e-12), ("m", 0.9)]);
    let a = diode::evaluate(&steep, 1.0, -0.3, GMIN);
    let b = diode::evaluate(&limited, 1.0, -0.3, GMIN);
    assert_eq!(a, b);
    assert!(steep.warnings()[0].contains("limited to 0.9"));
    assert!(limited.warnings().is_empty());
}

// ---------------------------------------------------------------- limiting

#[test]
fn pnjlim_leaves_small_steps_and_steps_below_vcrit_unchanged() {
    let vt = thermal_voltage();
    let vcrit = 0.73;
    // |step| ≤ 2·vt above vcrit.
    for (vnew, vold) in [(0.75, 0.74), (0.80, 0.80 - 1.9 * vt), (0.9, 0.9 + 1.5 * vt)] {
        assert_eq!(limit_junction_voltage(vnew, vold, vt, vcrit), vnew);
    }
    // Below vcrit, any positive step.
    for (vnew, vold) in [(0.7, 0.0), (0.5, -3.0), (0.72, 0.1)] {
        assert_eq!(limit_junction_voltage(vnew, vold, vt, vcrit), vnew);
    }
    // Moderate negative steps.
    for (vnew, vold) in [(-0.5, 0.0), (-1.0, -0.5), (-1.2, 0.3)] {
        assert_eq!(limit_junction_voltage(vnew, vold, vt, vcrit), vnew);
    }
}

#[test]
fn pnjlim_compresses_large_steps_as_ngspice_does() {
    let vt = thermal_voltage();
    let vcrit = 0.73;
    for (vnew, vold) in [(5.0, 0.6), (1.2, 0.75), (40.0, 0.9), (0.8, 0.8 - 2.5 * vt)] {
        let limited = limit_junction_voltage(vnew, vold, vt, vcrit);
        assert!(
            limited > vold && limited < vnew,
            "{vold} → {vnew} limited to {limited}"
        );
        // ngspice 39.3's compression (devsup.c): a rising step of Δ becomes
        // vt·(2 + ln(Δ/vt − 2)).
        let expected = vold + vt * (2.0 + ((vnew - vold) / vt - 2.0).ln());
        assert_rel(limited, expected, 1e-12, "limited voltage");
    }
    // ngspice's rule is discontinuous at a step of 2·vt: just above it the voltage falls
    // below the old one, by vt·(ln(1/(a − 2)) − 2).
    let just_above = limit_junction_voltage(0.8 + 2.001 * vt, 0.8, vt, vcrit);
    assert_rel(
        just_above,
        0.8 + vt * (2.0 + 1e-3f64.ln()),
        1e-9,
        "just above 2·vt",
    );
    assert!(just_above < 0.8);
    // A falling step of Δ becomes vt·(2 + ln(2 + Δ/vt)), further than asked for Δ = 3·vt.
    let falling = limit_junction_voltage(0.8, 0.8 + 3.0 * vt, vt, vcrit);
    assert_rel(
        falling,
        0.8 + 3.0 * vt - vt * (2.0 + 5f64.ln()),
        1e-12,
        "falling",
    );
    assert!(falling < 0.8);
    // From a non-positive old voltage: vt·ln(vnew/vt).
    let limited = limit_junction_voltage(3.0, -0.2, vt, vcrit);
    assert_rel(limited, vt * (3.0 / vt).ln(), 1e-12, "from vold ≤ 0");
    // Large negative steps: bounded by 2·vold − 1 (vold ≤ 0) or −vold − 1 (vold > 0).
    assert_eq!(limit_junction_voltage(-50.0, -0.5, vt, vcrit), -2.0);
    assert_close(
        limit_junction_voltage(-10.0, 0.7, vt, vcrit),
        -1.7,
        1e-15,
        "from vold > 0",
    );
}

#[test]
fn diode_limiting_mirrors_pnjlim_in_breakdown() {
    let model = diode_model(&[("bv", 5.0), ("ibv", 1e-3)]);
    let junction = DiodeJunction::new(&model, 1.0);
    let matched = junction.breakdown_voltage().expect("bv given");
    let vte = thermal_voltage();
    // A big step deep into breakdown is compressed like a forward one, mirrored about −BV'.
    let (vold, vnew) = (-matched - 0.05, -8.0);
    let limited = junction.limit(vnew, vold);
    assert!(limited < vold && limited > vnew, "limited to {limited}");
    let step = (vnew - vold).abs();
    let expected = vold - vte * (2.0 + (step / vte - 2.0).ln());
    assert_rel(limited, expected, 1e-12, "breakdown-limited voltage");
    // Away from breakdown the forward rule applies.
    assert_eq!(
        junction.limit(3.0, 0.7),
        limit_junction_voltage(3.0, 0.7, vte, junction.critical_voltage())
    );
}

// ---------------------------------------------------------------- diode parameters

#[test]
fn diode_set_param_accepts_aliases() {
    let model = diode_model(&[
        ("js", 2e-15),
        ("cj0", 1e-12),
        ("pb", 0.6),
        ("mj", 0.3),
        ("n", 1.1),
    ]);
    assert_eq!(model.is, 2e-15);
    assert_eq!(model.cjo, 1e-12);
    assert_eq!(model.vj, 0.6);
    assert_eq!(model.m, 0.3);
    let model = diode_model(&[("cj", 3e-12)]);
    assert_eq!(model.cjo, 3e-12);
    assert_eq!(model.validate(), Ok(()));
}

#[test]
fn diode_set_param_rejects_out_of_range_values_naming_the_parameter() {
    let bad = [
        ("is", 0.0, "> 0"),
        ("n", -1.0, "> 0"),
        ("rs", -1.0, ">= 0"),
        ("cjo", -1e-12, ">= 0"),
        ("vj", 0.0, "> 0"),
        ("m", 1.0, "[0, 1)"),
        ("m", -0.1, "[0, 1)"),
        ("fc", 1.0, "[0, 1)"),
        ("tt", -1e-9, ">= 0"),
        ("bv", 0.0, "> 0"),
        ("ibv", -1e-3, "> 0"),
        ("is", f64::NAN, "finite"),
        ("bv", f64::INFINITY, "finite"),
    ];
    for (name, value, range) in bad {
        let mut model = DiodeModel::default();
        let err = model
            .set_param(name, value)
            .expect_err(&format!("{name}={value} accepted"));
        assert!(err.contains(name) && err.contains(range), "{err}");
        assert_eq!(
            model,
            DiodeModel::default(),
            "model changed by a rejected value"
        );
    }
}

#[test]
fn diode_unknown_parameter_is_reported_as_unknown() {
    let err = DiodeModel::default()
        .set_param("ron", 1.0)
        .expect_err("ron accepted");
    assert!(err.starts_with("unknown parameter"), "{err}");
    assert!(err.contains("ron"), "{err}");
}

#[test]
fn diode_validate_checks_fields_set_directly() {
    let model = DiodeModel {
        n: 0.0,
        ..DiodeModel::default()
    };
    assert!(model.validate().expect_err("n = 0").contains('n'));
    assert_eq!(DiodeModel::default().validate(), Ok(()));
}

// ---------------------------------------------------------------- sidiode

fn sidiode_model(params: &[(&str, f64)]) -> SidiodeModel {
    let mut model = SidiodeModel::default();
    for &(name, value) in params {
        model
            .set_param(name, value)
            .unwrap_or_else(|e| panic!("{name}={value}: {e}"));
    }
    model
}

/// ngspice 39.3, `ngspice -n -b -r out.raw` on:
/// ```text
/// v1 a 0 0
/// a1 a 0 ds1
/// .model ds1 sidiode(Roff=1000 Ron=0.7 Vfwd=1 Epsilon=0.2 vrev=10 revepsilon=0.5 rrev=2)
/// .dc v1 -11 1.4 0.05
/// ```
const NGSPICE_SIDIODE_PLAIN: [(f64, f64); 10] = [
    (-11.0, -0.5099999999999998),
    (-10.75, -0.384999999999998),
    (-10.44999999999999, -0.1114974999999969),
    (-10.34999999999999, -0.07147749999999675),
    (-0.04999999999997815, -4.999999999997815e-05),
    (1.050000000000022, 0.0099723214285794),
    (1.100000000000022, 0.03678928571430162),
    (1.150000000000022, 0.08145089285716689),
    (1.250000000000022, 0.3581428571428893),
    (1.400000000000023, 0.5724285714286035),
];

/// ngspice 39.3, the manual's example model, `.dc v1 -14 6 0.25`:
/// `sidiode(Roff=1000 Ron=0.7 Rrev=0.2 Vfwd=1 Vrev=10 Revepsilon=0.2 Epsilon=0.2 Ilimit=7
/// Revilimit=7)`.
const NGSPICE_SIDIODE_LIMITED: [(f64, f64); 8] = [
    (-14.0, -6.943275943562002),
    (-12.0, -6.078433951426458),
    (-11.0, -3.8615340413863),
    (-10.25, -0.7417836462807443),
    (1.25, 0.2139143358077418),
    (2.0, 1.253470321043586),
    (4.0, 3.684470158563387),
    (6.0, 5.30579749080612),
];

fn plain_sidiode() -> SidiodeModel {
    sidiode_model(&[
        ("roff", 1000.0),
        ("ron", 0.7),
        ("vfwd", 1.0),
        ("epsilon", 0.2),
        ("vrev", 10.0),
        ("revepsilon", 0.5),
        ("rrev", 2.0),
    ])
}

fn limited_sidiode() -> SidiodeModel {
    sidiode_model(&[
        ("roff", 1000.0),
        ("ron", 0.7),
        ("rrev", 0.2),
        ("vfwd", 1.0),
        ("vrev", 10.0),
        ("revepsilon", 0.2),
        ("epsilon", 0.2),
        ("ilimit", 7.0),
        ("revilimit", 7.0),
    ])
}

#[test]
fn sidiode_current_matches_ngspice() {
    for (model, table) in [
        (plain_sidiode(), &NGSPICE_SIDIODE_PLAIN[..]),
        (limited_sidiode(), &NGSPICE_SIDIODE_LIMITED[..]),
    ] {
        for &(v, expected) in table {
            let (i, _) = sidiode::evaluate(&model, v);
            assert_rel(i, expected, 1e-9, &format!("I({v})"));
        }
    }
}

#[test]
fn sidiode_regions_follow_their_formulas() {
    let model = plain_sidiode();
    let (gon, goff, grev) = (1.0 / 0.7, 1e-3, 0.5);
    // Off: goff·v. On (no limit): vfwd·goff + (v − vfwd)·gon. Breakdown: −vrev·goff + (v + vrev)·grev.
    let cases = [
        (-3.0, -3.0 * goff, goff),
        (0.5, 0.5 * goff, goff),
        (2.0, goff + 1.0 * gon, gon),
        (-12.0, -10.0 * goff - 2.0 * grev, grev),
        // Quadratic corners: b1·(v − vfwd)²/2 + goff·v, a1·(v + vrev)²/2 + goff·v.
        (
            1.1,
            0.5 * (gon - goff) / 0.2 * 0.01 + 1.1 * goff,
            (gon - goff) / 0.2 * 0.1 + goff,
        ),
        (
            -10.2,
            0.5 * (goff - grev) / 0.5 * 0.04 - 10.2 * goff,
            (goff - grev) / 0.5 * -0.2 + goff,
        ),
    ];
    for (v, current, conductance) in cases {
        let (i, g) = sidiode::evaluate(&model, v);
        assert_rel(i, current, 1e-12, &format!("I({v})"));
        assert_rel(g, conductance, 1e-12, &format!("g({v})"));
    }
    // Limited: the current tends to ±limit far from the corners.
    let (i, _) = sidiode::evaluate(&limited_sidiode(), 1e3);
    assert_rel(i, 7.0, 1e-12, "I → ilimit");
    let (i, _) = sidiode::evaluate(&limited_sidiode(), -1e3);
    assert_rel(i, -7.0, 1e-12, "I → −revilimit");
}

#[test]
fn sidiode_conductance_is_derivative_of_current() {
    for model in [plain_sidiode(), limited_sidiode()] {
        for v in [
            -14.0, -11.0, -10.3, -10.1, -5.0, 0.3, 1.05, 1.15, 1.3, 3.0, 6.0,
        ] {
            let numeric = central_difference(|x| sidiode::evaluate(&model, x).0, v, 1e-6);
            let (_, g) = sidiode::evaluate(&model, v);
            assert_rel(g, numeric, 1e-6, &format!("g({v})"));
        }
    }
}

fn jump_at(model: &SidiodeModel, v: f64) -> (f64, f64) {
    let h = 1e-9;
    let (below, g_below) = sidiode::evaluate(model, v - h);
    let (above, g_above) = sidiode::evaluate(model, v + h);
    (above - below, g_above - g_below)
}

#[test]
fn sidiode_is_continuous_at_every_corner_with_limits() {
    // Corners of the limited model: Va = −10.2, Vr = −10, Vc = 1, Vd = 1.2.
    let model = limited_sidiode();
    for corner in [-10.2, -10.0, 1.0, 1.2] {
        let (di, dg) = jump_at(&model, corner);
        assert_close(di, 0.0, 1e-7, &format!("current jump at {corner}"));
        // The slope is continuous where the quadratic meets the off line.
        if corner == -10.0 || corner == 1.0 {
            assert_close(dg, 0.0, 1e-6, &format!("slope jump at {corner}"));
        }
    }
    // Without smoothing the corners are kinks: continuous current, slope jumps.
    let sharp = sidiode_model(&[("ron", 0.5), ("roff", 100.0), ("vfwd", 0.7), ("vrev", 3.0)]);
    for corner in [-3.0, 0.7] {
        let (di, _) = jump_at(&sharp, corner);
        assert_close(di, 0.0, 1e-8, &format!("current jump at {corner}"));
    }
}

#[test]
fn sidiode_without_limits_jumps_like_ngspice_at_the_end_of_the_quadratic_corners() {
    // ngspice 39.3 starts the on-line at (VFWD, VFWD·goff): at Vd = VFWD + EPSILON the current
    // steps up by EPSILON·(gon − goff)/2 (measured: 0.1439571 A below, 0.2867143 A at 1.2 V).
    let model = plain_sidiode();
    let (gon, goff, grev) = (1.0 / 0.7, 1e-3, 0.5);
    let (di, dg) = jump_at(&model, 1.2);
    assert_close(di, 0.2 * (gon - goff) / 2.0, 1e-7, "jump at Vd");
    assert_close(dg, 0.0, 1e-6, "slope at Vd");
    let (di, _) = jump_at(&model, -10.5);
    assert_close(di, 0.5 * (grev - goff) / 2.0, 1e-7, "jump at Va");
    // Continuous where the quadratics meet the off line.
    for corner in [-10.0, 1.0] {
        let (di, dg) = jump_at(&model, corner);
        assert_close(di, 0.0, 1e-8, &format!("current jump at {corner}"));
        assert_close(dg, 0.0, 1e-6, &format!("slope jump at {corner}"));
    }
}

#[test]
fn sidiode_defaults_are_ngspice_defaults() {
    let model = SidiodeModel::default();
    assert_eq!(model.validate(), Ok(()));
    // 1 Ω on and off, no breakdown, no limits (measured with `sidiode()` in ngspice 39.3).
    assert_eq!(sidiode::evaluate(&model, -1e3), (-1e3, 1.0));
    assert_eq!(sidiode::evaluate(&model, 2.0), (2.0, 1.0));
    // ROFF stays 1 Ω when only RON is given.
    let model = sidiode_model(&[("ron", 0.5), ("vfwd", 1.0)]);
    assert_eq!(sidiode::evaluate(&model, -2.0).0, -2.0);
    assert_eq!(sidiode::evaluate(&model, 2.0).0, 3.0);
}

#[test]
fn sidiode_set_param_rejects_invalid_values() {
    for (name, value) in [
        ("ron", 1e-7),
        ("roff", 0.0),
        ("vfwd", -0.1),
        ("vrev", -1.0),
        ("rrev", -1.0),
        ("ilimit", 0.0),
        ("revilimit", -1.0),
        ("epsilon", -0.1),
        ("revepsilon", f64::NAN),
    ] {
        let err = SidiodeModel::default()
            .set_param(name, value)
            .expect_err(&format!("{name}={value} accepted"));
        assert!(err.contains(name), "{err}");
    }
    let err = SidiodeModel::default()
        .set_param("is", 1e-14)
        .expect_err("is accepted");
    assert!(err.starts_with("unknown parameter"), "{err}");
}

// ---------------------------------------------------------------- PWL

fn pwl(points: &[(f64, f64)], r: Option<f64>, td: Option<f64>) -> Waveform {
    Waveform::pwl(points, r, td).unwrap_or_else(|e| panic!("{e}"))
}

fn breakpoints(w: &Waveform, from: f64, count: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut t = from;
    while out.len() < count {
        match w.next_breakpoint(t) {
            Some(b) => {
                assert!(b > t, "breakpoint {b} not after {t}");
                out.push(b);
                t = b;
            }
            None => break,
        }
    }
    out
}

fn assert_all_close(actual: &[f64], expected: &[f64], abs: f64) {
    assert_eq!(actual.len(), expected.len(), "{actual:?} vs {expected:?}");
    for (a, e) in actual.iter().zip(expected) {
        assert_close(*a, *e, abs, &format!("{actual:?} vs {expected:?}"));
    }
}

#[test]
fn pwl_repeat_and_delay_values() {
    // PWL(0 0 1 1 2 0) r=1 td=0.5: base 0→1→0 over [0.5, 2.5], then the section 1→0 of the
    // base repeats every second, ending each period at vn = 0.
    let w = pwl(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)], Some(1.0), Some(0.5));
    let expected = [
        (0.0, 0.0),
        (0.5, 0.0),
        (1.0, 0.5),
        (1.5, 1.0),
        (2.0, 0.5),
        (2.5, 0.0),
        (2.75, 0.75),
        (3.0, 0.5),
        (3.25, 0.25),
        (3.5, 0.0),
        (3.6, 0.9),
        (4.0, 0.5),
        (4.5, 0.0),
        (10.25, 0.25),
        (100.5, 0.0),
    ];
    for (t, v) in expected {
        assert_close(w.value(t), v, 1e-9, &format!("v({t})"));
    }
}

#[test]
fn pwl_value_before_first_point_and_after_last() {
    let w = pwl(&[(1.0, 2.0), (3.0, 4.0)], None, Some(1.0));
    assert_eq!(w.value(0.0), 2.0);
    assert_eq!(w.value(2.0), 2.0);
    assert_close(w.value(3.0), 3.0, 1e-12, "v(3)");
    assert_eq!(w.value(4.0), 4.0);
    assert_eq!(w.value(1e9), 4.0);
    assert_eq!(w.dc_value(), 2.0);
    assert_eq!(breakpoints(&w, 0.0, 10), vec![2.0, 4.0]);
    // A single point is a constant.
    let w = pwl(&[(0.5, 7.0)], None, None);
    assert_eq!(w.value(0.0), 7.0);
    assert_eq!(w.value(3.0), 7.0);
}

#[test]
fn pwl_repeated_breakpoints_over_five_periods() {
    // Period 0.7 (section 0.1 → 0.8), shifted by td = 0.05.
    let w = pwl(
        &[(0.0, 0.0), (0.1, 5.0), (0.3, 2.0), (0.8, 0.0)],
        Some(0.1),
        Some(0.05),
    );
    let mut expected = vec![0.05, 0.15, 0.35, 0.85];
    for m in 1..=5 {
        let shift = 0.05 + 0.7 * m as f64;
        expected.extend([shift + 0.3, shift + 0.8]);
    }
    let found = breakpoints(&w, 0.0, expected.len());
    assert_all_close(&found, &expected, 1e-12);
    // Every corner of every period carries its base value.
    for m in 1..=5 {
        let shift = 0.05 + 0.7 * m as f64;
        assert_close(w.value(shift + 0.3), 2.0, 1e-9, "v at 0.3 corner");
        assert_close(w.value(shift + 0.8), 0.0, 1e-9, "v at period end");
        assert_close(
            w.value(shift + 0.1 + 1e-9),
            5.0,
            1e-6,
            "v after period start",
        );
    }
}

#[test]
fn pwl_breakpoint_just_reached_is_not_returned_again() {
    let w = pwl(&[(0.0, 0.0), (0.3, 1.0), (1.0, 0.0)], Some(0.0), Some(0.2));
    let corners = breakpoints(&w, 0.0, 40);
    assert_eq!(corners.len(), 40);
    for pair in corners.windows(2) {
        let (c, next) = (pair[0], pair[1]);
        // Reaching a corner up to rounding, from either side, moves on to the next one.
        for t in [c, c * (1.0 - 1e-15), c * (1.0 + 1e-15)] {
            assert_close(
                w.next_breakpoint(t).unwrap_or(f64::NAN),
                next,
                1e-12,
                "next",
            );
        }
    }
}

#[test]
fn pwl_breakpoints_far_into_the_repetition() {
    // 1e6 periods in: the period index is computed, not stepped to.
    let w = pwl(&[(0.0, 0.0), (0.2, 1.0), (0.8, 0.0)], Some(0.0), None);
    let t = 0.8 * 1e6 + 0.1;
    let next = w.next_breakpoint(t).expect("periodic");
    assert_close(next, 0.8 * 1e6 + 0.2, 1e-6, "next corner");
    assert_close(w.value(0.8 * 1e6 + 0.5), 0.5, 1e-6, "value");
}

#[test]
fn pwl_vertical_step_takes_earlier_value_at_the_step_like_ngspice() {
    // ngspice 39.3 (with a "non-increasing PWL time points" warning): v(1) = 1, then 3.
    let w = pwl(
        &[(0.0, 0.0), (1.0, 1.0), (1.0, 3.0), (2.0, 0.0)],
        None,
        None,
    );
    assert_eq!(w.value(1.0), 1.0);
    assert_close(w.value(1.0 + 1e-9), 3.0, 1e-8, "just after the step");
    assert_close(w.value(1.5), 1.5, 1e-12, "v(1.5)");
    assert_eq!(breakpoints(&w, 0.0, 10), vec![1.0, 2.0]);
}

#[test]
fn pwl_validation_errors() {
    let points = [(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)];
    let err = |p: &[(f64, f64)], r: Option<f64>, td: Option<f64>| {
        Waveform::pwl(p, r, td).expect_err("accepted")
    };
    assert!(err(&[], None, None).contains("at least one"));
    assert!(err(&[(0.0, 0.0), (2.0, 1.0), (1.0, 0.0)], None, None).contains("decrease"));
    assert!(err(&points, Some(0.5), None).contains("must equal one of the time points"));
    assert!(err(&points, Some(2.0), None)
        .contains("equals the last time point: the repeat period would be zero"));
    assert!(err(&points, None, Some(-1.0)).contains("td"));
    // r matches a time point within rounding; r = -1 means no repeat.
    let w = pwl(&points, Some(1.0 + 1e-15), None);
    assert_close(w.value(2.5), 0.5, 1e-9, "repeating");
    let w = pwl(&points, Some(-1.0), None);
    assert_eq!(w.value(5.0), 0.0);
    assert_eq!(w.next_breakpoint(2.0), None);
}

// ---------------------------------------------------------------- PULSE

#[test]
fn pulse_follows_its_definition_with_count() {
    // PULSE(0 1 1 0.5 0.25 1 3 2): rise 1→1.5, high to 2.5, fall to 2.75; period 3; 2 pulses.
    let w = Waveform::pulse(&[0.0, 1.0, 1.0, 0.5, 0.25, 1.0, 3.0, 2.0], 0.01, 12.0).expect("valid");
    let expected = [
        (0.0, 0.0),
        (1.0, 0.0),
        (1.25, 0.5),
        (1.5, 1.0),
        (2.5, 1.0),
        (2.625, 0.5),
        (2.75, 0.0),
        (3.9, 0.0),
        (4.25, 0.5),
        (5.0, 1.0),
        (5.7, 0.2),
        (7.25, 0.0), // third pulse suppressed by NP = 2
        (11.0, 0.0),
    ];
    for (t, v) in expected {
        assert_close(w.value(t), v, 1e-12, &format!("v({t})"));
    }
    assert_all_close(
        &breakpoints(&w, 0.0, 20),
        &[1.0, 1.5, 2.5, 2.75, 4.0, 4.5, 5.5, 5.75],
        1e-12,
    );
}

#[test]
fn pulse_defaults_come_from_tstep_and_tstop() {
    // PULSE(1 5): TD 0, TR = TF = TSTEP, PW = PER = TSTOP.
    let w = Waveform::pulse(&[1.0, 5.0], 0.1, 2.0).expect("valid");
    assert_eq!(w.dc_value(), 1.0);
    assert_close(w.value(0.05), 3.0, 1e-12, "mid-rise");
    assert_close(w.value(1.0), 5.0, 1e-12, "high");
    // Written zeros take the defaults too (TR = 0 → TSTEP).
    let z = Waveform::pulse(&[1.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1, 2.0).expect("valid");
    assert_eq!(z, w);
    // PW reaches past PER: the pulse is cut at t = 2, where the next one starts.
    assert_all_close(&breakpoints(&w, 0.0, 3), &[0.1, 2.0, 2.1], 1e-12);
    // Without a .tran the missing times are an ideal step and an endless pulse.
    let w = Waveform::pulse(&[0.0, 2.0, 1.0], 0.0, 0.0).expect("valid");
    assert_eq!(w.value(0.5), 0.0);
    assert_eq!(w.value(1.5), 2.0);
    assert_eq!(w.value(1e9), 2.0);
}

#[test]
fn pulse_periodic_breakpoints_survive_rounding() {
    let w = Waveform::pulse(&[0.0, 1.0, 0.1, 1e-3, 1e-3, 0.3, 0.7], 1e-3, 10.0).expect("valid");
    let corners = breakpoints(&w, 0.0, 4 * 12);
    assert_eq!(corners.len(), 48);
    for (k, chunk) in corners.chunks(4).enumerate() {
        let start = 0.1 + 0.7 * k as f64;
        assert_all_close(
            chunk,
            &[start, start + 1e-3, start + 0.301, start + 0.302],
            1e-12,
        );
    }
}

#[test]
fn pulse_validation_errors() {
    assert!(Waveform::pulse(&[1.0], 1e-3, 1.0).is_err());
    assert!(Waveform::pulse(&[0.0; 9], 1e-3, 1.0).is_err());
    assert!(Waveform::pulse(&[0.0, 1.0, 0.0, -1e-3], 1e-3, 1.0)
        .expect_err("negative TR")
        .contains("TR"));
    assert!(
        Waveform::pulse(&[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.5], 1e-3, 1.0)
            .expect_err("fractional NP")
            .contains("NP")
    );
    assert!(Waveform::pulse(&[0.0, f64::NAN], 1e-3, 1.0).is_err());
}

// ---------------------------------------------------------------- SIN

#[test]
fn sin_follows_its_definition() {
    // SIN(1 2 0.5 2 0.1 30).
    let w = Waveform::sin(&[1.0, 2.0, 0.5, 2.0, 0.1, 30.0], 0.01, 12.0).expect("valid");
    let phase = 30f64.to_radians();
    // Before TD: VO + VA·sin(PHASE), as ngspice 39.3 computes (measured 2.0).
    assert_close(w.value(0.0), 2.0, 1e-12, "v(0)");
    assert_close(w.dc_value(), 2.0, 1e-12, "dc value");
    assert_close(w.value(1.9), 2.0, 1e-12, "v(1.9)");
    for t in [2.0, 2.3, 3.7, 6.1, 11.0] {
        let x: f64 = t - 2.0;
        let expected =
            1.0 + 2.0 * (-0.1 * x).exp() * (2.0 * std::f64::consts::PI * 0.5 * x + phase).sin();
        assert_close(w.value(t), expected, 1e-12, &format!("v({t})"));
    }
    assert_eq!(w.next_breakpoint(0.0), Some(2.0));
    assert_eq!(w.next_breakpoint(2.0), None);
}

#[test]
fn sin_frequency_defaults_to_one_over_tstop() {
    let w = Waveform::sin(&[0.0, 1.0], 1e-3, 4.0).expect("valid");
    assert_close(w.value(1.0), 1.0, 1e-12, "quarter period");
    assert_close(w.value(2.0), 0.0, 1e-12, "half period");
    assert!(Waveform::sin(&[0.0], 1e-3, 4.0).is_err());
    assert!(Waveform::sin(&[0.0; 7], 1e-3, 4.0).is_err());
}

#[test]
fn dc_waveform_is_constant_without_breakpoints() {
    let w = Waveform::Dc(3.3);
    assert_eq!(w.value(5.0), 3.3);
    assert_eq!(w.dc_value(), 3.3);
    assert_eq!(w.next_breakpoint(0.0), None);
}
