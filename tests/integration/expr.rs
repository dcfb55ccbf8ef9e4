//! Integration tests: the expression language against ngspice 39.3, the oracle. Decks of B
//! sources (each into its own 1 Ω load, controlled by independent sources, so its node
//! voltage is exactly the expression's value) and of `{…}` source values are run by ngspice;
//! every value it wrote is compared with our compiler's evaluation at the same controls and
//! time, read from ngspice's own rawfile.

use crate::support::have_ngspice;
use hemospice::circuit::elaborate::elaborate;
use hemospice::expr::{compile, Context, ControlKind, Program};
use hemospice::output::raw_read::read_rawfile;
use hemospice::output::Waveforms;
use hemospice::parse::ast::{ElementKind, Item, Value};
use hemospice::parse::parse_str;
use std::process::Command;

/// B-source expressions over v(a), v(b), i(vs) and time: operators, precedence, every
/// function, the physiology laws of the project (Young–Tsai drop, double-Hill elastance).
const TRANSIENT_EXPRESSIONS: &[&str] = &[
    "rv*i(vs) + kt*abs(i(vs))*i(vs)",
    "(emin + (emax-emin)*kh*((time+sh-tc*floor((time+sh)/tc))/tmax/0.7)^1.9/(1+((time+sh-tc*floor((time+sh)/tc))/tmax/0.7)^1.9)/(1+((time+sh-tc*floor((time+sh)/tc))/tmax/1.17)^21.9))*(v(b)+3-v0)",
    "-v(a)^2 + 2^3^2*v(b) - 3 - -v(a)",
    "v(a)**3 + pow(v(a), 2) + pwr(v(a), 3) + pow(abs(v(b))+0.5, v(a)) + (abs(v(a))+0.1)^0.5",
    "v(a) > 0 ? sqrt(v(a)) : -sqrt(-v(a))",
    "v(a) > 0.5 ? 1 : v(a) < -0.5 ? -1 : 0",
    "v(a) == v(a) && v(b) != 0.3 || !(v(a) <= v(b)) + (v(a) >= 1)",
    "0 == v(a) < 2",
    "1 + v(a) > v(b) * 2",
    "ternary_fcn(v(b) > 0, v(a), -v(a))",
    "abs(v(a)) + sgn(v(b)) + u(v(a)) + uramp(v(b)) + u2(v(a))",
    "exp(v(a)) + ln(abs(v(b))+0.1) + log(2+v(a)) + log10(abs(v(a)) + 1e-3)",
    "sin(1e3*v(a)) + cos(v(b)*7) + tan(v(a)/2)",
    "asin(v(a)/2) + acos(v(b)/3) + atan(v(a)*5) + atanh(v(a)/2)",
    "sinh(v(a)) + cosh(v(b)) + tanh(3*v(a)) + asinh(v(b)) + acosh(abs(v(a))+1)",
    "floor(3*v(a)) + ceil(2*v(b)) + nint(4*v(a))",
    "min(v(a), v(b)) * max(v(a), i(vs))",
    "pwl(v(a), -1, 0, 0, 1, 1, -1, 1.2, 3)",
    "pwl(time, 0, 0, 0.5m, 1, 1m, -1, 2m, 0.5)",
    "u(time - 1m) * v(a) + (time > 0.7m ? 2 : 0)",
    "v(a, b) / (v(b) - 2.5) + i(vs) * 1k",
    "v(a) / 0.7 + 1 / (3 + v(a)) + v(a) * 1e-3k",
    "pi * e * temper + hertz",
];

/// The deck's parameters (also in the ngspice deck's `.param`).
const PARAMS: &[(&str, f64)] = &[
    ("rv", 2.09),
    ("kt", 0.482),
    ("emax", 2.5),
    ("emin", 0.067),
    ("kh", 1.55613),
    ("v0", 1.2),
    ("tc", 0.8e-3),
    ("tmax", 0.32e-3),
    ("sh", 0.045e-3),
];

fn lookup(name: &str) -> Option<f64> {
    PARAMS.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

fn run_ngspice(deck: &str) -> Vec<Waveforms> {
    let dir = tempfile::tempdir().unwrap();
    let cir = dir.path().join("deck.cir");
    let raw = dir.path().join("deck.raw");
    std::fs::write(&cir, deck).unwrap();
    let out = Command::new("ngspice")
        .args(["-n", "-b", "-r"])
        .arg(&raw)
        .arg(&cir)
        .output()
        .unwrap();
    read_rawfile(&raw).unwrap_or_else(|e| {
        panic!(
            "ngspice wrote no rawfile ({e}):\n{}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

fn params_card() -> String {
    let list: Vec<String> = PARAMS.iter().map(|(n, v)| format!("{n}={v}")).collect();
    format!(".param {}\n", list.join(" "))
}

/// The B sources of a deck, compiled, with their output node.
fn behavioural_programs(deck: &str) -> Vec<(String, Program)> {
    let parsed = parse_str(deck, "deck.cir").unwrap_or_else(|e| panic!("{e}"));
    parsed
        .deck
        .items
        .iter()
        .filter_map(|item| match item {
            Item::Element(e) => match &e.kind {
                ElementKind::Behavioural { nodes, expr, .. } => {
                    let program = compile(expr, &Context::behavioural(&lookup))
                        .unwrap_or_else(|err| panic!("{}: {err}", e.name));
                    Some((nodes[0].clone(), program))
                }
                _ => None,
            },
            _ => None,
        })
        .collect()
}

/// The value of every control of `p` at point `k` of `plot`, read from ngspice's vectors.
fn controls_at(p: &Program, plot: &Waveforms, k: usize) -> Vec<f64> {
    p.controls()
        .iter()
        .map(|c| {
            let name = match &c.kind {
                ControlKind::Node(n) if n == "0" => return 0.0,
                ControlKind::Node(n) => format!("v({})", n.to_lowercase()),
                ControlKind::Branch(s) => format!("i({})", s.to_lowercase()),
            };
            let column = plot
                .find(&name)
                .unwrap_or_else(|| panic!("ngspice wrote no {name}"));
            plot.data[column][k]
        })
        .collect()
}

fn assert_agrees(plot: &Waveforms, programs: &[(String, Program)], texts: &[&str]) {
    let time = plot.find("time");
    let mut failures = Vec::new();
    for ((node, program), text) in programs.iter().zip(texts) {
        let column = plot
            .find(&format!("v({node})"))
            .unwrap_or_else(|| panic!("no v({node})"));
        let mut scratch = program.scratch();
        let mut grad = vec![0.0; program.controls().len()];
        for (k, &theirs) in plot.data[column].iter().enumerate() {
            let t = time.map_or(0.0, |c| plot.data[c][k]);
            let controls = controls_at(program, plot, k);
            let ours = program.eval(&controls, t, &mut scratch, &mut grad);
            let good = ours.is_ok_and(|v| (v - theirs).abs() <= 1e-9 * theirs.abs().max(1.0));
            if !good {
                failures.push(format!(
                    "{text}: at t={t:e}, controls {controls:?}: ngspice {theirs:e}, ours {ours:?}"
                ));
                break;
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn behavioural_expressions_evaluate_as_in_ngspice_over_a_transient() {
    if !have_ngspice() {
        return;
    }
    let mut deck = String::from("expressions against ngspice\n");
    deck.push_str(&params_card());
    deck.push_str(
        "Va a 0 SIN(0 1.9 1.3k)\nVb b 0 PWL(0 -2 2m 2.2)\nVs s 0 SIN(0.2 1 700)\nRs s 0 2\n",
    );
    for (k, text) in TRANSIENT_EXPRESSIONS.iter().enumerate() {
        deck.push_str(&format!("B{k} n{k} 0 V={text}\nR{k} n{k} 0 1\n"));
    }
    deck.push_str(".tran 10u 2m\n.end\n");
    let plots = run_ngspice(&deck);
    let plot = plots.last().unwrap();
    assert!(plot.data[0].len() > 150, "{} points", plot.data[0].len());
    assert_agrees(plot, &behavioural_programs(&deck), TRANSIENT_EXPRESSIONS);
}

/// Constant B-source expressions at the edges of the domain and of the grammar.
const CONSTANT_EXPRESSIONS: &[&str] = &[
    "1/0",
    "-1/0",
    "0/0",
    "ln(0)",
    "log10(0)",
    "exp(300)",
    "(-2)^3",
    "(-8)^(1/3)",
    "pwr(-2, 2)",
    "pow(-2, 3)",
    "u(0)",
    "uramp(0) + u2(0.3)",
    "nint(2.5) + nint(3.5)",
    "-2^2",
    "2^3^2",
    "2^-3^2",
    "0 == 1 < 2",
    "1 ? 2 : 0 ? 3 : 4",
    "!0 + !1 + (1 <> 2)",
    "{2+3}*2",
    "2*{1+1}",
    "0.123456789012345678",
    "1.5e-3mV + 2meg + 3k*2",
    "pwl(3, 0,0, 1,1, 2,4) + pwl(-1, 0,0, 1,1, 2,4)",
    "sin(1e10) + cos(-7e5) + tan(1.5)",
    "rv > 1 ? kt : sqrt(-1)",
    "eq0(0) + ne0(2) + gt0(1) + lt0(-1) + ge0(0) + le0(0) + 10*gt0(-1)",
];

#[test]
fn constant_expressions_evaluate_as_in_ngspice() {
    if !have_ngspice() {
        return;
    }
    let mut deck = String::from("constant expressions against ngspice\n");
    deck.push_str(&params_card());
    for (k, text) in CONSTANT_EXPRESSIONS.iter().enumerate() {
        deck.push_str(&format!("B{k} n{k} 0 V={text}\nR{k} n{k} 0 1\n"));
    }
    deck.push_str(".op\n.end\n");
    let plots = run_ngspice(&deck);
    assert_agrees(
        &plots[0],
        &behavioural_programs(&deck),
        CONSTANT_EXPRESSIONS,
    );
}

/// `.param`/`{…}` expressions (numparam's dialect), each the DC value of a source.
const PARAM_EXPRESSIONS: &[&str] = &[
    "max(1, sqrt(4))",
    "pow(-2, 3) + pwr(-2, 3) + (-2)^3",
    "1 > 0 ? 5 : 6",
    "0 ? 2 : 0 ? 3 : 4",
    "0 == 1 < 2",
    "2 < 3 && 1 || 0",
    "!0 + (1 <> 2) + (2 >= 2)",
    "-2^2 + 2^3^2 + 2**3",
    "sqr(3) + int(-2.5) + nint(2.5) + floor(2.5) + ceil(2.1)",
    "sgn(-2) + abs(-1) + atan(1) + arctan(1)",
    "exp(2) + ln(3) + log(4) + log10(5) + sin(1e10) + tan(1.5)",
    "sinh(1) + cosh(1) + tanh(1) + asin(0.5) + acos(0.5) + asinh(1) + acosh(2) + atanh(0.5)",
    "rv*kt + emax/emin - 3 - -2",
    "min(rv, kt) * max(rv, kt)",
    "0.123456789012345678",
];

#[test]
fn param_expressions_evaluate_as_in_ngspice() {
    if !have_ngspice() {
        return;
    }
    let mut deck = String::from("param expressions against ngspice\n");
    deck.push_str(&params_card());
    for (k, text) in PARAM_EXPRESSIONS.iter().enumerate() {
        deck.push_str(&format!(
            ".param p{k} = {{{text}}}\nV{k} n{k} 0 DC {{p{k}}}\nR{k} n{k} 0 1\n"
        ));
    }
    deck.push_str(".op\n.end\n");
    let plots = run_ngspice(&deck);
    let plot = &plots[0];
    let parsed = parse_str(&deck, "deck.cir").unwrap_or_else(|e| panic!("{e}"));
    let (circuit, _) = elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}"));
    let mut failures = Vec::new();
    for (k, text) in PARAM_EXPRESSIONS.iter().enumerate() {
        let theirs = plot.data[plot.find(&format!("v(n{k})")).unwrap()][0];
        let ours = circuit.vsources[k].dc;
        if (ours - theirs).abs() > 1e-12 * theirs.abs().max(1.0) {
            failures.push(format!("{text}: ngspice {theirs:e}, ours {ours:e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn temper_in_a_resistor_value_is_the_circuit_temperature() {
    if !have_ngspice() {
        return;
    }
    let deck = "temper\n.param rr=10\nR1 a 0 {rr + 40*TEMPER}\nV1 a 0 1\n.op\n.end\n";
    let plots = run_ngspice(deck);
    let current = plots[0].data[plots[0].find("i(v1)").unwrap()][0];
    let parsed = parse_str(deck, "deck.cir").unwrap();
    let (circuit, _) = elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}"));
    let ours = circuit.resistors[0].resistance;
    assert!(
        (ours + 1.0 / current).abs() < 1e-9 * ours,
        "{ours} vs {}",
        -1.0 / current
    );
}

#[test]
fn param_errors_name_the_element() {
    for (value, fragment) in [
        (
            "{sqrt(-4)}",
            "sqrt(-4) is out of range (not a number) in resistor r1",
        ),
        ("{1/0}", "division by zero in resistor r1"),
        (
            "{pow(-8, 1/3)}",
            "pow(-8, 0.3333333333333333) is out of range",
        ),
    ] {
        let deck = format!("t\nV1 a 0 1\nR1 a 0 {value}\n.end\n");
        let parsed = parse_str(&deck, "deck.cir").unwrap_or_else(|e| panic!("{e}"));
        match elaborate(&parsed.deck) {
            Ok(_) => panic!("{value}: elaborated"),
            Err(e) => assert!(e.message.contains(fragment), "{value}: {}", e.message),
        }
    }
    // A used-before-defined parameter is still found, through functions and ternaries.
    let deck = "t\n.param a = {max(b, 2) > 2 ? b : -b} b = 3\nV1 x 0 {a}\nR1 x 0 1\n.end\n";
    let parsed = parse_str(deck, "deck.cir").unwrap();
    let (circuit, _) = elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(circuit.vsources[0].dc, 3.0);
    assert!(matches!(
        parsed.deck.items.first(),
        Some(Item::Param(list, _)) if matches!(list[0].value, Value::Expr(_))
    ));
}
