//! Tests of the compiler and evaluator: values against Rust's math, ngspice's measured
//! values, derivatives against finite differences (a property over random expressions),
//! breakpoints, folding, branches and errors.

use super::*;
use crate::parse::{parse_expression, Grammar};
use proptest::prelude::*;

const PARAMS: &[(&str, f64)] = &[("rv", 2.5), ("kt", 0.75), ("t", 0.8), ("zero", 0.0)];

fn lookup(name: &str) -> Option<f64> {
    PARAMS.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn program(text: &str) -> Program {
    let expr = parse_expression(text, Grammar::Behavioural).unwrap_or_else(|e| panic!("{e}"));
    compile(&expr, &Context::behavioural(&lookup)).unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn param_program(text: &str) -> Result<Program, CompileError> {
    let expr = parse_expression(text, Grammar::Param).unwrap_or_else(|e| panic!("{e}"));
    compile(&expr, &Context::param(&lookup))
}

/// Value and gradient at `controls` (ordered as the program's controls) and `time`.
fn at(p: &Program, controls: &[f64], time: f64) -> Result<(f64, Vec<f64>), DomainError> {
    let mut grad = vec![f64::NAN; p.controls().len()];
    let v = p.eval(controls, time, &mut p.scratch(), &mut grad)?;
    let only = p.value(controls, time, &mut Scratch::default())?;
    assert!(
        v == only || (v.is_nan() && only.is_nan()),
        "value paths differ: {v} {only}"
    );
    Ok((v, grad))
}

fn value(text: &str, controls: &[f64], time: f64) -> f64 {
    match at(&program(text), controls, time) {
        Ok((v, _)) => v,
        Err(e) => panic!("{text}: {e}"),
    }
}

#[test]
fn values_match_rust_math() {
    let x = 0.37_f64;
    let cases: &[(&str, f64)] = &[
        ("abs(-v(a))", x),
        ("sqrt(v(a))", x.sqrt()),
        ("exp(v(a))", x.exp()),
        ("ln(v(a))", x.ln()),
        ("log(v(a))", x.ln()),
        ("log10(v(a))", x.log10()),
        ("sin(v(a))", x.sin()),
        ("cos(v(a))", x.cos()),
        ("tan(v(a))", x.tan()),
        ("asin(v(a))", x.asin()),
        ("acos(v(a))", x.acos()),
        ("atan(v(a))", x.atan()),
        ("sinh(v(a))", x.sinh()),
        ("cosh(v(a))", x.cosh()),
        ("tanh(v(a))", x.tanh()),
        ("atanh(v(a))", x.atanh()),
        ("asinh(v(a))", x.asinh()),
        ("acosh(v(a) + 1)", (x + 1.0).acosh()),
        ("pow(v(a), 2.5)", x.powf(2.5)),
        ("v(a) ** 3", x.powi(3)),
        ("pwr(-v(a), 2)", -(x * x)),
        ("min(v(a), 0.2) + max(v(a), 0.2)", 0.2 + x),
        ("uramp(v(a) - 0.5) + uramp(v(a))", x),
        ("u(v(a)) + 2*u(-v(a)) + sgn(-v(a))", 0.0),
        (
            "floor(10*v(a)) + ceil(v(a)) + nint(2.5) + int(-2.7)",
            3.0 + 1.0 + 2.0 - 2.0,
        ),
        ("u2(v(a)) + u2(5)", x + 1.0),
        ("v(a) > 0.3 ? 10 : 20", 10.0),
        ("ternary_fcn(v(a) < 0.3, 10, 20)", 20.0),
        (
            "!(v(a) == 0.37) + (v(a) != 1) + (v(a) <= 0.37) + (v(a) >= 1)",
            2.0,
        ),
        ("(v(a) > 0) && (v(a) < 1) || 0", 1.0),
        ("pwl(v(a), 0, 1, 1, 3)", 1.0 + 2.0 * x),
        ("rv*v(a) + kt*abs(v(a))*v(a)", 2.5 * x + 0.75 * x * x),
        ("pi*e", std::f64::consts::PI * std::f64::consts::E),
        ("temper + hertz", 27.0),
        (
            "eq0(v(a)) + ne0(v(a)) + 2*gt0(v(a)) + lt0(v(a)) + ge0(-v(a)) + le0(v(a))",
            3.0,
        ),
    ];
    for &(text, expected) in cases {
        let got = value(text, &[x], 0.0);
        assert!(
            (got - expected).abs() <= 1e-12 * expected.abs().max(1.0),
            "{text}: {got} vs {expected}"
        );
    }
    assert_eq!(value("time*2", &[], 1.5), 3.0);
}

#[test]
fn behavioural_domain_follows_ngspice() {
    // Values printed by ngspice 39.3 (golden/NGSPICE-FACTS.md §10).
    assert_eq!(value("1/v(a)", &[0.0], 0.0), 1e32);
    assert_eq!(value("v(a)/v(a)", &[0.0], 0.0), 0.0);
    assert_eq!(value("ln(v(a))", &[0.0], 0.0), -1e99);
    assert_eq!(value("exp(300*v(a))", &[1.0], 0.0), 1e99);
    assert_eq!(value("v(a)^3", &[-2.0], 0.0), 8.0);
    assert_eq!(value("(-8)^(1/3)", &[], 0.0), 2.0);
    assert_eq!(value("pwr(v(a), 2)", &[-2.0], 0.0), -4.0);
    assert_eq!(value("-2^2", &[], 0.0), -4.0);
    assert_eq!(value("2^3^2", &[], 0.0), 64.0);
    assert_eq!(value("u(v(a))", &[0.0], 0.0), 0.5);
    assert_eq!(value("pwl(v(a), 0,0, 1,1, 2,4)", &[3.0], 0.0), 7.0);
    assert_eq!(value("pwl(v(a), 0,0, 1,1, 2,4)", &[-1.0], 0.0), -1.0);
    assert_eq!(value("-1e200*v(a)", &[1e200], 0.0), f64::NEG_INFINITY);
    for (text, x, op) in [
        ("sqrt(v(a))", -4.0, "sqrt"),
        ("ln(v(a))", -1.0, "ln"),
        ("log10(v(a))", -1.0, "log10"),
        ("v(a)^-1", 0.0, "^"),
        ("1e200*v(a)", 1e200, "*"),
        ("cosh(v(a))", 1000.0, "cosh"),
        ("atanh(v(a))", 1.0, "atanh"),
        ("asin(v(a))", 2.0, "asin"),
    ] {
        let e = at(&program(text), &[x], 0.0).unwrap_err();
        assert_eq!(e.op, op, "{text}");
        assert!(e.to_string().contains("out of range"), "{e}");
    }
    let e = at(&program("1 + sqrt(v(a))"), &[-1.0], 0.0).unwrap_err();
    assert_eq!(e.span.map(|s| s.col), Some(5));
    assert_eq!(
        e.to_string(),
        "sqrt(-1) is out of range (the result is inf)"
    );
}

#[test]
fn param_dialect_follows_numparam() {
    let v = |text: &str| {
        let p = param_program(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        p.value(&[], 0.0, &mut p.scratch())
    };
    assert_eq!(v("max(1, sqrt(4))"), Ok(2.0));
    assert_eq!(v("pow(-2, 3)"), Ok(-8.0));
    assert_eq!(v("pwr(-2, 3)"), Ok(8.0));
    assert_eq!(v("(-2)^3"), Ok(8.0));
    assert_eq!(v("0 == 1 < 2"), Ok(1.0));
    assert_eq!(v("1 > 0 ? 5 : 6"), Ok(5.0));
    assert_eq!(v("sqr(3) + int(-2.5)"), Ok(7.0));
    assert_eq!(v("t * 2"), Ok(1.6));
    assert_eq!(param_program("t*2").map(|p| p.constant()), Ok(Some(1.6)));
    for text in [
        "1/zero",
        "sqrt(-4)",
        "ln(zero)",
        "pow(-8, 1/3)",
        "exp(1000)",
    ] {
        assert!(v(text).is_err(), "{text}");
    }
    assert!(v("1/zero").is_err_and(|e| e.is_division_by_zero()));
    let e = param_program("v(a) + 1").unwrap_err();
    assert!(e.message.contains("only available in behavioural"), "{e}");
    assert_eq!(e.span.map(|s| s.col), Some(1));
    assert!(param_program("time").is_err());
    assert_eq!(v("temper + 1"), Ok(28.0));
    let e = param_program("nosuch * 2").unwrap_err();
    assert_eq!(e.unknown.as_deref(), Some("nosuch"));
    assert_eq!(e.message, "unknown parameter nosuch");
}

#[test]
fn controls_are_slots_in_first_use_order() {
    let p = program("v(b, a) * 2 + I(Vs) - V(A) + i(vs)");
    let names: Vec<(&str, bool)> = p
        .controls()
        .iter()
        .map(|c| (c.name(), matches!(c.kind, ControlKind::Node(_))))
        .collect();
    assert_eq!(names, [("b", true), ("a", true), ("Vs", false)]);
    assert_eq!(p.controls()[0].span.col, 1);
    assert_eq!(p.controls()[2].span.col, 15);
    let (v, g) = at(&p, &[3.0, 1.0, 0.5], 0.0).unwrap();
    assert_eq!(v, (3.0 - 1.0) * 2.0 + 0.5 - 1.0 + 0.5);
    assert_eq!(g, [2.0, -3.0, 2.0]);
    assert!(p.depends_on_controls() && !p.depends_on_time());
    let t = program("sin(time) * rv");
    assert!(t.depends_on_time() && !t.depends_on_controls() && t.controls().is_empty());
    assert_eq!(program("rv*kt + 1").constant(), Some(2.875));
}

#[test]
fn young_tsai_drop_and_its_derivative() {
    let p = program("Rv*i(vs) + kt*abs(i(vs))*i(vs)");
    for q in [-2.0, -0.1, 0.0, 0.3, 4.0] {
        let (v, g) = at(&p, &[q], 0.0).unwrap();
        assert_eq!(v, 2.5 * q + 0.75 * q.abs() * q);
        assert!((g[0] - (2.5 + 1.5 * q.abs())).abs() < 1e-15, "{q}: {g:?}");
    }
}

#[test]
fn only_the_branch_taken_runs_and_constant_conditions_fold() {
    let p = program("v(a) > 0 ? sqrt(v(a)) : 0");
    assert_eq!(at(&p, &[-1.0], 0.0).map(|r| r.0), Ok(0.0));
    let (v, g) = at(&p, &[4.0], 0.0).unwrap();
    assert_eq!((v, g[0]), (2.0, 0.25));
    // A constant condition keeps only its branch (the dead one's failure never happens).
    let folded = program("rv > 1 ? 2*v(a) : sqrt(-1)");
    assert_eq!(folded.len(), 1);
    assert_eq!(at(&folded, &[3.0], 0.0).map(|r| r.0), Ok(6.0));
    assert_eq!(program("zero ? v(a) : 5").constant(), Some(5.0));
    // A failing constant operation is kept, to fail when it runs.
    let kept = program("time > 1 ? sqrt(-1) : 3");
    assert_eq!(at(&kept, &[], 0.5).map(|r| r.0), Ok(3.0));
    assert_eq!(at(&kept, &[], 2.0).map_err(|e| e.op), Err("sqrt"));
    let nested = program("v(a) > 0 ? (v(a) > 1 ? 1 : 2) : (v(a) < -1 ? 3 : 4)");
    for (x, want) in [(2.0, 1.0), (0.5, 2.0), (-2.0, 3.0), (-0.5, 4.0)] {
        assert_eq!(at(&nested, &[x], 0.0).map(|r| r.0), Ok(want));
    }
}

#[test]
fn derivative_conventions_at_the_edges() {
    let d = |text: &str, x: f64| at(&program(text), &[x], 0.0).unwrap().1[0];
    assert_eq!(d("abs(v(a))", 0.0), 0.0);
    assert_eq!(d("uramp(v(a))", 0.0), 0.5);
    assert_eq!(d("u(v(a))", 0.0), 0.0);
    assert_eq!(d("min(v(a), 1)", 1.0), 0.0);
    assert_eq!(d("max(v(a), 1)", 1.0), 0.0);
    assert_eq!(d("max(v(a), 1)", 2.0), 1.0);
    assert_eq!(d("pwl(v(a), 0,0, 1,1, 2,4)", 1.0), 3.0);
    assert_eq!(d("pwl(v(a), 0,0, 1,1, 2,4)", 5.0), 3.0);
    assert_eq!(d("sqrt(v(a))", 0.0), 1e32);
    assert_eq!(d("v(a)^2", -3.0), -6.0);
    assert_eq!(d("pwr(v(a), 2)", -3.0), 6.0);
    assert_eq!(d("floor(v(a))", 0.5), 0.0);
    // A part independent of the control adds exactly 0, even where its own slope is infinite.
    let p = program("sqrt(v(b)) + v(a)");
    let (_, g) = at(&p, &[0.0, 1.0], 0.0).unwrap();
    assert_eq!(g, [1e32, 1.0]);
}

#[test]
fn time_breakpoints() {
    let b = |text: &str| program(text).time_breakpoints().to_vec();
    assert_eq!(b("u(time-1m)"), [TimeBreak::At(1e-3)]);
    assert_eq!(
        b("pwl(time, 0, 0, 1m, 1, 2m, 0)"),
        [TimeBreak::At(0.0), TimeBreak::At(1e-3), TimeBreak::At(2e-3)]
    );
    assert_eq!(
        b("floor(time/0.8)"),
        [TimeBreak::Every {
            first: 0.0,
            period: 0.8
        }]
    );
    assert_eq!(
        b("ceil((time - 0.1)/0.5)"),
        [TimeBreak::Every {
            first: 0.1,
            period: 0.5
        }]
    );
    assert_eq!(
        b("time > 2 && time < 3 ? v(a) : 0"),
        [TimeBreak::At(2.0), TimeBreak::At(3.0)]
    );
    assert_eq!(b("2*time - 1 > 0 ? 1 : 0"), [TimeBreak::At(0.5)]);
    assert_eq!(
        b("min(time, 4) + uramp(3 - time)"),
        [TimeBreak::At(3.0), TimeBreak::At(4.0)]
    );
    // Not affine in time, or not in time at all: nothing is known.
    assert!(b("u(sin(time))").is_empty());
    assert!(b("u(v(a) - 1)").is_empty());
    assert!(b("u(time*v(a))").is_empty());
    assert!(b("exp(time)").is_empty());
}

#[test]
fn compile_errors_point_at_what_is_wrong() {
    let ctx_lookup = |_: &str| None;
    let compile_text = |text: &str| {
        let expr = parse_expression(text, Grammar::Behavioural).unwrap();
        compile(&expr, &Context::behavioural(&ctx_lookup))
    };
    let e = compile_text("1 + pwl(v(a), 1, 0, 0, 1)").unwrap_err();
    assert!(e.message.contains("must increase"), "{e}");
    assert_eq!(e.span.map(|s| s.col), Some(5));
    let e = compile_text("pwl(time, 0, v(a), 1, 1)").unwrap_err();
    assert!(e.message.contains("must be constants"), "{e}");
    let e = compile_text("x * 2").unwrap_err();
    assert_eq!(e.unknown.as_deref(), Some("x"));
}

#[test]
fn deep_trees_built_by_code_compile_without_recursion() {
    let mut e = crate::parse::ast::Expr::Number(0.0);
    for _ in 0..200_000 {
        e = crate::parse::ast::Expr::Binary(
            crate::parse::ast::BinOp::Add,
            Box::new(e),
            Box::new(crate::parse::ast::Expr::Voltage {
                pos: "a".into(),
                neg: None,
                span: crate::parse::ast::Span::default(),
            }),
        );
    }
    let p = compile(&e, &Context::behavioural(&lookup)).unwrap();
    // The whole sum is one linear form: 200 000·v(a), one instruction.
    assert_eq!((p.len(), p.registers()), (1, 3));
    let (v, g) = at(&p, &[1.5], 0.0).unwrap();
    assert_eq!((v, g[0]), (300_000.0, 200_000.0));
    // Drop iteratively: the default drop of a deep Box chain would overflow.
    let mut cur = e;
    while let crate::parse::ast::Expr::Binary(_, a, _) = cur {
        cur = *a;
    }
}

/// Random expressions over v(a), v(b), i(vs) and time, smooth almost everywhere and defined
/// everywhere (arguments are kept in each function's domain).
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("v(a)".to_string()),
        Just("v(b)".to_string()),
        Just("i(vs)".to_string()),
        Just("v(a,b)".to_string()),
        Just("time".to_string()),
        (0.25f64..3.0).prop_map(|c| format!("{c}")),
    ];
    leaf.prop_recursive(4, 32, 2, |inner| {
        let pair = (inner.clone(), inner.clone());
        prop_oneof![
            pair.clone().prop_map(|(a, b)| format!("({a})+({b})")),
            pair.clone().prop_map(|(a, b)| format!("({a})-({b})")),
            pair.clone().prop_map(|(a, b)| format!("({a})*({b})")),
            pair.clone()
                .prop_map(|(a, b)| format!("({a})/(1.5+tanh({b}))")),
            (inner.clone(), 1u32..4).prop_map(|(a, n)| format!("({a})^{n}")),
            pair.clone()
                .prop_map(|(a, b)| format!("(abs({a})+0.5)**(tanh({b}))")),
            pair.clone()
                .prop_map(|(a, b)| format!("pow(2+sin({a}), {b}/3)")),
            inner.clone().prop_map(|a| format!("pwr(tanh({a}), 3)")),
            inner
                .clone()
                .prop_map(|a| format!("sqrt(({a})*({a})+0.25)")),
            inner.clone().prop_map(|a| format!("ln(({a})*({a})+0.5)")),
            inner.clone().prop_map(|a| format!("log10(abs({a})+0.5)")),
            inner.clone().prop_map(|a| format!("exp(tanh({a}))")),
            inner.clone().prop_map(|a| format!("sin({a})")),
            inner.clone().prop_map(|a| format!("cos({a})")),
            inner.clone().prop_map(|a| format!("tan(tanh({a}))")),
            inner.clone().prop_map(|a| format!("atan({a})")),
            inner.clone().prop_map(|a| format!("asin(tanh({a})/2)")),
            inner.clone().prop_map(|a| format!("acos(tanh({a})/2)")),
            inner.clone().prop_map(|a| format!("atanh(tanh({a})/2)")),
            inner.clone().prop_map(|a| format!("sinh(tanh({a}))")),
            inner.clone().prop_map(|a| format!("cosh(tanh({a}))")),
            inner.clone().prop_map(|a| format!("asinh({a})")),
            inner.clone().prop_map(|a| format!("acosh(abs({a})+1.5)")),
            inner.clone().prop_map(|a| format!("-({a})")),
            inner.clone().prop_map(|a| format!("abs({a})")),
            inner.clone().prop_map(|a| format!("uramp({a})")),
            inner.clone().prop_map(|a| format!("u({a})*({a})")),
            inner.clone().prop_map(|a| format!("u2({a})")),
            inner.clone().prop_map(|a| format!("floor({a})+({a})")),
            inner
                .clone()
                .prop_map(|a| format!("pwl({a}, -1, 0, 0, 1, 1, -1, 2, 3)")),
            pair.clone().prop_map(|(a, b)| format!("min({a}, {b})")),
            pair.clone().prop_map(|(a, b)| format!("max({a}, {b})")),
            pair.clone()
                .prop_map(|(a, b)| format!("({a}) > ({b}) ? ({a})*2 : ({b})")),
            pair.prop_map(|(a, b)| format!("(({a}) < 1 && ({b}) > 0) + ({a})")),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn derivatives_match_finite_differences(
        text in expression(),
        point in proptest::collection::vec(-2.0f64..2.0, 3),
        time in 0.0f64..2.0,
    ) {
        let p = program(&text);
        let n = p.controls().len();
        let x: Vec<f64> = point[..n].to_vec();
        let Ok((_, grad)) = at(&p, &x, time) else {
            return Ok(());
        };
        let f = |x: &[f64]| p.value(x, time, &mut p.scratch()).ok();
        for k in 0..n {
            let slope = |h: f64| {
                let (mut up, mut down) = (x.clone(), x.clone());
                up[k] += h;
                down[k] -= h;
                Some((f(&up)? - f(&down)?) / (2.0 * h))
            };
            let (Some(coarse), Some(fine)) = (slope(1e-4), slope(1e-5)) else {
                continue;
            };
            // Near a kink or jump the two estimates disagree: no derivative to compare there.
            if (coarse - fine).abs() > 1e-5 * (1.0 + fine.abs()) {
                continue;
            }
            prop_assert!(
                (grad[k] - fine).abs() <= 1e-5 * (1.0 + fine.abs()),
                "{text} at {x:?}, t={time}: d/d{} = {} but finite differences give {fine}",
                p.controls()[k].name(), grad[k]
            );
        }
    }

    #[test]
    fn every_random_expression_compiles_to_a_verified_program(text in expression()) {
        let p = program(&text);
        prop_assert!(p.registers() > p.controls().len());
        // Emitted text reads back to the same tree.
        let expr = parse_expression(&text, Grammar::Behavioural).unwrap();
        let again = parse_expression(&expr.to_string(), Grammar::Behavioural).unwrap();
        prop_assert_eq!(expr, again);
    }
}

/// Drive a program through transient time points as the transient analysis does: each new
/// point is recorded at the previous point's solution, then evaluated at its own.
fn ddt_run(p: &Program, scratch: &mut Scratch, xs: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut previous = xs[0].1;
    let mut out = Vec::new();
    for &(t, x) in xs {
        p.record_time_point(&[previous], t, scratch)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut grad = [f64::NAN];
        let v = p
            .eval(&[x], t, scratch, &mut grad)
            .unwrap_or_else(|e| panic!("{e}"));
        out.push((v, grad[0]));
        previous = x;
    }
    out
}

#[test]
fn ddt_is_the_slope_over_the_last_accepted_step_with_no_derivative() {
    let p = program("2*ddt(v(a)) + v(a)");
    assert!(p.has_history());
    // x = t², points at 0, 1, 3, 4, 6.
    let points: Vec<(f64, f64)> = [0.0, 1.0, 3.0, 4.0, 6.0]
        .iter()
        .map(|&t| (t, t * t))
        .collect();
    let got = ddt_run(&p, &mut p.scratch(), &points);
    // 0 at t = 0 and the first two points after it; then (x(t₋₁) − x(t₋₂)) / (t₋₁ − t₋₂).
    let slopes = [0.0, 0.0, 0.0, (9.0 - 1.0) / 2.0, (16.0 - 9.0) / 1.0];
    for ((v, g), ((_, x), s)) in got.iter().zip(points.iter().zip(slopes)) {
        assert_eq!(*v, 2.0 * s + x);
        assert_eq!(*g, 1.0, "ddt adds nothing to the derivative");
    }
}

#[test]
fn ddt_outside_a_transient_and_of_constants_is_zero() {
    let p = program("ddt(v(a)) + 1");
    assert_eq!(value("ddt(v(a)) + 1", &[5.0], 0.0), 1.0);
    let mut scratch = p.scratch();
    let run = ddt_run(
        &p,
        &mut scratch,
        &[(0.0, 0.0), (1.0, 1.0), (2.0, 3.0), (3.0, 6.0)],
    );
    assert_eq!(run.last().map(|r| r.0), Some(3.0));
    scratch.clear_history();
    assert_eq!(p.value(&[9.0], 5.0, &mut scratch), Ok(1.0));
    let c = program("ddt(rv * 3) + 2");
    assert_eq!(c.constant(), Some(2.0));
    assert!(!c.has_history());
}

#[test]
fn ddt_calls_in_dropped_branches_leave_no_record() {
    // A constant condition drops the other branch, its ddt with it: one record is left.
    let p = program("zero ? ddt(v(a)) : ddt(v(a)*2) + ddt(v(a)*3)");
    assert_eq!(p.ddt_calls, 2);
    let e = param_program("ddt(1)").map(|_| ()).unwrap_err();
    assert!(
        e.message.contains("only available in behavioural"),
        "{}",
        e.message
    );
}
