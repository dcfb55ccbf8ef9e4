//! Fuzz target over the expression language and the cards that carry it: the input is read
//! both as one expression (in the B-source and in the `.param` grammar) and as a deck, whose
//! B/E/F/G/H cards and `{…}` values are compiled and evaluated.
//!
//! Seeds: `fuzz/seeds/expressions` (every operator, function and variable, ternaries, deep
//! nesting, the Young–Tsai drop and the double-Hill elastance); dictionary:
//! `fuzz/expressions.dict`.
//!
//! Any panic, abort or hang is a finding. Checked on every run: an expression that parses
//! prints (`Display`) as text that parses back to the same tree; a compiled program's value
//! is the same with and without derivatives; a successful value is not a domain error (+∞ or
//! NaN in a B source, non-finite in a `.param` expression); the gradient has one entry per
//! control; breakpoints are finite and single times come sorted.

#![no_main]

use hemospice::expr::{compile, Context, Program, TimeBreak};
use hemospice::parse::ast::{ElementKind, Expr, Item, Value};
use hemospice::parse::{parse_bytes, parse_expression, Grammar};
use libfuzzer_sys::fuzz_target;

/// Every parameter is defined, so names never stop a compilation.
fn params(name: &str) -> Option<f64> {
    Some(name.len() as f64 * 0.5 - 1.0)
}

/// Control values and a time drawn from the input's bytes.
fn inputs(data: &[u8], n: usize) -> (Vec<f64>, f64) {
    let byte = |k: usize| data.get(k % data.len().max(1)).copied().unwrap_or(0);
    let controls = (0..n)
        .map(|k| (f64::from(byte(k)) - 128.0) / 16.0)
        .collect();
    (controls, f64::from(byte(n)) * 1e-3)
}

fn exercise(program: &Program, behavioural: bool, data: &[u8]) {
    let n = program.controls().len();
    let (controls, time) = inputs(data, n);
    let mut grad = vec![0.0; n];
    let with = program.eval(&controls, time, &mut program.scratch(), &mut grad);
    let without = program.value(&controls, time, &mut program.scratch());
    match (with, without) {
        (Ok(a), Ok(b)) => {
            assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
            if behavioural {
                assert!(
                    a != f64::INFINITY && !a.is_nan(),
                    "domain error passed: {a}"
                );
            } else {
                assert!(a.is_finite(), "non-finite .param value passed: {a}");
            }
        }
        (Err(a), Err(b)) => assert_eq!(a.op, b.op),
        (a, b) => panic!("paths disagree: {a:?} vs {b:?}"),
    }
    let mut last = f64::NEG_INFINITY;
    for b in program.time_breakpoints() {
        match *b {
            TimeBreak::At(t) => {
                assert!(t.is_finite() && t >= 0.0 && t >= last, "{t} after {last}");
                last = t;
            }
            TimeBreak::Every { first, period } => {
                assert!(first.is_finite() && period.is_finite() && period > 0.0);
            }
        }
    }
}

fn compile_and_run(expr: &Expr, behavioural: bool, data: &[u8]) {
    let ctx = if behavioural {
        Context::behavioural(&params)
    } else {
        Context::param(&params)
    };
    if let Ok(program) = compile(expr, &ctx) {
        exercise(&program, behavioural, data);
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        for grammar in [Grammar::Behavioural, Grammar::Param] {
            let Ok(expr) = parse_expression(text, grammar) else {
                continue;
            };
            let printed = expr.to_string();
            match parse_expression(&printed, grammar) {
                Ok(again) => assert!(again == expr, "{printed:?} reads differently"),
                Err(e) => panic!("printed {printed:?} does not parse: {e}"),
            }
            compile_and_run(&expr, grammar == Grammar::Behavioural, data);
        }
    }
    let Ok(parsed) = parse_bytes(data, "fuzz.cir") else {
        return;
    };
    for item in &parsed.deck.items {
        let Item::Element(e) = item else {
            continue;
        };
        match &e.kind {
            ElementKind::Behavioural { expr, .. } => compile_and_run(expr, true, data),
            ElementKind::VoltageControlled { gain, .. }
            | ElementKind::CurrentControlled { gain, .. }
            | ElementKind::Resistor { value: gain, .. } => {
                if let Value::Expr(expr) = gain {
                    compile_and_run(expr, false, data);
                }
            }
            _ => {}
        }
    }
});
