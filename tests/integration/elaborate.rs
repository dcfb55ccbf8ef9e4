//! Integration tests: elaboration (AST → flat Circuit). ASTs are built by hand, so these tests
//! do not depend on the parser. Subckt names are checked against ngspice 39.3: the names asserted
//! below were observed with `ngspice -n -b -r out.raw` and `listing expand`, and
//! `flattened_names_match_ngspice_rawfile` re-runs ngspice when it is on PATH.

use super::support::resistance;
use hemospice::circuit::elaborate::elaborate;
use hemospice::circuit::{Circuit, Method};
use hemospice::error::{ElabError, Warning};
use hemospice::parse::ast::*;

fn at(line: u32) -> Span {
    Span {
        file: 0,
        line,
        col: 1,
    }
}

fn deck(items: Vec<Item>) -> Deck {
    Deck {
        title: "test deck".into(),
        items,
        files: vec!["deck.cir".into()],
    }
}

fn num(x: f64) -> Value {
    Value::Number(x)
}

fn p(name: &str) -> Box<Expr> {
    Box::new(Expr::Name(name.into()))
}

fn n(x: f64) -> Box<Expr> {
    Box::new(Expr::Number(x))
}

fn ex(op: BinOp, a: Box<Expr>, b: Box<Expr>) -> Value {
    Value::expr(Expr::Binary(op, a, b))
}

fn pv(name: &str) -> Value {
    Value::expr(Expr::Name(name.into()))
}

fn nodes2(a: &str, b: &str) -> [String; 2] {
    [a.into(), b.into()]
}

fn el(name: &str, kind: ElementKind, line: u32) -> Item {
    Item::Element(Element {
        name: name.into(),
        kind,
        span: at(line),
    })
}

fn r(name: &str, a: &str, b: &str, value: Value, line: u32) -> Item {
    el(
        name,
        ElementKind::Resistor {
            nodes: nodes2(a, b),
            value,
        },
        line,
    )
}

fn c(name: &str, a: &str, b: &str, value: Value, line: u32) -> Item {
    el(
        name,
        ElementKind::Capacitor {
            nodes: nodes2(a, b),
            value,
            ic: None,
        },
        line,
    )
}

fn l(name: &str, a: &str, b: &str, value: Value, line: u32) -> Item {
    el(
        name,
        ElementKind::Inductor {
            nodes: nodes2(a, b),
            value,
            ic: None,
        },
        line,
    )
}

fn v(name: &str, a: &str, b: &str, dc: f64, line: u32) -> Item {
    el(
        name,
        ElementKind::VSource {
            nodes: nodes2(a, b),
            source: Box::new(SourceSpec {
                ac: None,
                dc: Some(num(dc)),
                transient: None,
            }),
        },
        line,
    )
}

fn i(name: &str, a: &str, b: &str, dc: f64, line: u32) -> Item {
    el(
        name,
        ElementKind::ISource {
            nodes: nodes2(a, b),
            source: Box::new(SourceSpec {
                ac: None,
                dc: Some(num(dc)),
                transient: None,
            }),
        },
        line,
    )
}

fn d(name: &str, a: &str, b: &str, model: &str, line: u32) -> Item {
    el(
        name,
        ElementKind::Diode {
            nodes: nodes2(a, b),
            model: model.into(),
            area: None,
            off: false,
            ic: None,
        },
        line,
    )
}

fn a(name: &str, a: &str, b: &str, model: &str, line: u32) -> Item {
    el(
        name,
        ElementKind::CodeModel {
            nodes: vec![a.into(), b.into()],
            model: model.into(),
        },
        line,
    )
}

fn assign(name: &str, value: Value) -> ParamAssign {
    ParamAssign {
        name: name.into(),
        value,
    }
}

fn x(name: &str, nodes: &[&str], subckt: &str, params: Vec<ParamAssign>, line: u32) -> Item {
    el(
        name,
        ElementKind::SubcktCall {
            nodes: nodes.iter().map(|s| s.to_string()).collect(),
            subckt: subckt.into(),
            params,
        },
        line,
    )
}

fn sub(name: &str, ports: &[&str], params: Vec<ParamAssign>, items: Vec<Item>, line: u32) -> Item {
    Item::Subckt(SubcktDef {
        name: name.into(),
        ports: ports.iter().map(|s| s.to_string()).collect(),
        params,
        items,
        span: at(line),
    })
}

fn model(name: &str, kind: &str, params: Vec<ParamAssign>, line: u32) -> Item {
    Item::Model(ModelDef {
        name: name.into(),
        kind: kind.into(),
        params,
        span: at(line),
    })
}

fn param(assigns: Vec<ParamAssign>, line: u32) -> Item {
    Item::Param(assigns, at(line))
}

fn ok(items: Vec<Item>) -> (Circuit, Vec<Warning>) {
    match elaborate(&deck(items)) {
        Ok(result) => result,
        Err(e) => panic!("unexpected elaboration error: {e}"),
    }
}

fn err(items: Vec<Item>) -> ElabError {
    match elaborate(&deck(items)) {
        Ok(_) => panic!("elaboration should have failed"),
        Err(e) => e,
    }
}

fn node_name(c: &Circuit, node: Option<usize>) -> &str {
    node.map_or("0", |i| c.nodes[i].as_str())
}

// ---------------------------------------------------------------- parameters

#[test]
fn params_may_reference_later_params() {
    // .param r2={r1*2+rb}  .param r1=1k  .param rb={-(10)}   → r2 = 1990
    let (c, _) = ok(vec![
        param(
            vec![assign(
                "R2",
                ex(
                    BinOp::Add,
                    Box::new(Expr::Binary(BinOp::Mul, p("r1"), n(2.0))),
                    p("RB"),
                ),
            )],
            2,
        ),
        param(
            vec![
                assign("r1", num(1e3)),
                assign("rb", Value::expr(Expr::Unary(UnaryOp::Neg, n(10.0)))),
            ],
            3,
        ),
        v("V1", "in", "0", 1.0, 4),
        r("R1", "in", "0", pv("r2"), 5),
    ]);
    assert_eq!(resistance(&c, "r1"), 1990.0);
}

#[test]
fn recursive_params_report_the_cycle() {
    let e = err(vec![
        param(vec![assign("a", ex(BinOp::Add, p("b"), n(1.0)))], 2),
        param(vec![assign("b", ex(BinOp::Mul, p("A"), n(2.0)))], 3),
        v("v1", "in", "0", 1.0, 4),
        r("r1", "in", "0", pv("a"), 5),
    ]);
    assert!(e.message.contains("a -> b -> a"), "{e}");
    assert!(e.location.is_some_and(|l| l.starts_with("deck.cir:")));
}

#[test]
fn unknown_parameter_names_parameter_and_element() {
    let e = err(vec![
        v("v1", "in", "0", 1.0, 2),
        r("R7", "in", "0", ex(BinOp::Mul, p("Rbase"), n(2.0)), 3),
    ]);
    assert_eq!(e.message, "unknown parameter rbase in resistor r7");
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));
}

#[test]
fn division_by_zero_names_the_parameter_or_element() {
    let e = err(vec![
        param(vec![assign("z", num(0.0))], 2),
        param(vec![assign("q", ex(BinOp::Div, n(1.0), p("z")))], 3),
        v("v1", "in", "0", 1.0, 4),
        r("r1", "in", "0", num(1.0), 5),
    ]);
    assert_eq!(e.message, "division by zero in parameter q");
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));

    let e = err(vec![
        v("v1", "in", "0", 1.0, 4),
        r("r1", "in", "0", ex(BinOp::Div, n(1.0), n(0.0)), 5),
    ]);
    assert_eq!(e.message, "division by zero in resistor r1");
}

// ---------------------------------------------------------------- subcircuits

/// The deck of `flattened_names_match_ngspice_rawfile`, as an AST.
fn nested_deck_items() -> Vec<Item> {
    vec![
        param(vec![assign("rv", num(2e3))], 2),
        sub(
            "inner",
            &["a", "b"],
            vec![assign("rr", num(1e3))],
            vec![
                r("R1", "a", "n1", pv("rr"), 4),
                v("V1", "n1", "b", 1.0, 5),
                l("L1", "b", "mid", num(1e-3), 6),
                d("D1", "mid", "0", "dmod", 7),
            ],
            3,
        ),
        sub(
            "outer",
            &["p", "q"],
            vec![],
            vec![
                x("X2", &["p", "m"], "inner", vec![assign("rr", pv("rv"))], 10),
                r("R2", "m", "q", num(1e3), 11),
                v("Vx", "m", "nn", 0.0, 12),
                r("Rq", "nn", "0", num(1e3), 13),
            ],
            9,
        ),
        // No parameters: the stub DiodeModel::set_param must not be needed.
        model("dmod", "D", vec![], 15),
        v("V1", "in", "0", 1.0, 16),
        x("X1", &["in", "out"], "outer", vec![], 17),
        r("Rload", "out", "0", num(1e3), 18),
    ]
}

const NESTED_DECK_TEXT: &str = "subckt naming test
.param rv=2k
.subckt inner a b rr=1k
R1 a n1 {rr}
V1 n1 b 1
L1 b mid 1m
D1 mid 0 dmod
.ends
.subckt outer p q
X2 p m inner rr={rv}
R2 m q 1k
Vx m nn 0
Rq nn 0 1k
.ends
.model dmod D
V1 in 0 1
X1 in out outer
Rload out 0 1k
.tran 1m 10m
.end
";

/// Vector names a rawfile of this circuit would hold (nodes, then V and L branches), sorted.
fn vector_names(c: &Circuit) -> Vec<String> {
    let mut names: Vec<String> = c
        .nodes
        .iter()
        .map(|n| format!("v({n})"))
        .chain(c.vsources.iter().map(|v| format!("i({})", v.name)))
        .chain(c.inductors.iter().map(|l| format!("i({})", l.name)))
        .collect();
    names.sort();
    names
}

#[test]
fn flattened_names_are_ngspice_names() {
    let (c, _) = ok(nested_deck_items());
    // Observed in ngspice 39.3's rawfile for NESTED_DECK_TEXT.
    let mut expected = vec![
        "v(in)",
        "v(x1.x2.n1)",
        "v(x1.m)",
        "v(x1.x2.mid)",
        "v(out)",
        "v(x1.nn)",
        "i(l.x1.x2.l1)",
        "i(v.x1.vx)",
        "i(v.x1.x2.v1)",
        "i(v1)",
    ];
    expected.sort();
    assert_eq!(vector_names(&c), expected);
    // `listing expand` shows r.x1.x2.r1 in x1.x2.n1 2k, d.x1.x2.d1 x1.x2.mid 0 dmod.
    let r1 = c.resistors.iter().find(|r| r.name == "r.x1.x2.r1").unwrap();
    assert_eq!(node_name(&c, r1.nodes[0]), "in");
    assert_eq!(node_name(&c, r1.nodes[1]), "x1.x2.n1");
    assert_eq!(r1.resistance, 2e3, "instance override rr={{rv}} applies");
    let d1 = &c.diodes[0];
    assert_eq!(d1.name, "d.x1.x2.d1");
    assert_eq!(node_name(&c, d1.nodes[1]), "0");
    let r2 = c.resistors.iter().find(|r| r.name == "r.x1.r2").unwrap();
    assert_eq!(node_name(&c, r2.nodes[1]), "out");
}

#[test]
fn flattened_names_match_ngspice_rawfile() {
    use std::process::Command;
    if Command::new("ngspice").arg("--version").output().is_err() {
        eprintln!("ngspice not on PATH; names checked against recorded ones only");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cir = dir.path().join("deck.cir");
    let raw = dir.path().join("out.raw");
    std::fs::write(&cir, NESTED_DECK_TEXT).unwrap();
    let status = Command::new("ngspice")
        .args(["-n", "-b", "-r"])
        .arg(&raw)
        .arg(&cir)
        .env("SPICE_ASCIIRAWFILE", "1")
        .output()
        .unwrap();
    assert!(raw.exists(), "ngspice wrote no rawfile: {status:?}");
    let text = std::fs::read_to_string(&raw).unwrap();
    let mut theirs: Vec<String> = text
        .lines()
        .skip_while(|l| !l.starts_with("Variables:"))
        .skip(1)
        .take_while(|l| !l.starts_with("Values:") && !l.starts_with("Binary:"))
        .filter_map(|l| l.split_whitespace().nth(1).map(str::to_string))
        .filter(|n| n != "time")
        .collect();
    theirs.sort();
    let (c, _) = ok(nested_deck_items());
    assert_eq!(vector_names(&c), theirs);
}

#[test]
fn subckt_params_default_override_and_dynamic_scope() {
    // ngspice 39.3 checked: `inner` sees `pp` of the calling `outer` instance (2k).
    let (c, _) = ok(vec![
        sub(
            "inner",
            &["a", "b"],
            vec![],
            vec![r("R1", "a", "b", pv("pp"), 3)],
            2,
        ),
        sub(
            "outer",
            &["a", "b"],
            vec![assign("pp", num(2e3))],
            vec![x("X2", &["a", "b"], "inner", vec![], 6)],
            5,
        ),
        sub(
            "leg",
            &["t"],
            vec![assign("k", num(3.0))],
            vec![
                param(vec![assign("rl", ex(BinOp::Mul, p("k"), p("base")))], 10),
                r("R", "t", "0", pv("rl"), 11),
            ],
            9,
        ),
        param(vec![assign("base", num(100.0))], 13),
        v("V1", "in", "0", 1.0, 14),
        x("X1", &["in", "0"], "outer", vec![], 15),
        x("XA", &["in"], "leg", vec![], 16),
        x("XB", &["in"], "leg", vec![assign("K", num(5.0))], 17),
    ]);
    assert_eq!(resistance(&c, "r.x1.x2.r1"), 2e3);
    assert_eq!(resistance(&c, "r.xa.r"), 300.0);
    assert_eq!(resistance(&c, "r.xb.r"), 500.0);
}

#[test]
fn unknown_subckt_and_port_count_name_the_instance() {
    let e = err(vec![
        v("V1", "in", "0", 1.0, 2),
        x("X9", &["in", "0"], "nosuch", vec![], 3),
    ]);
    assert_eq!(e.message, "instance x9 refers to unknown subckt nosuch");
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));

    let e = err(vec![
        sub(
            "two",
            &["a", "b"],
            vec![],
            vec![r("R1", "a", "b", num(1.0), 3)],
            2,
        ),
        v("V1", "in", "0", 1.0, 5),
        x("X1", &["in", "0", "extra"], "two", vec![], 6),
    ]);
    assert!(
        e.message
            .starts_with("instance x1 connects 3 nodes but subckt two has 2 ports"),
        "{e}"
    );

    let e = err(vec![
        sub(
            "two",
            &["a", "b"],
            vec![],
            vec![r("R1", "a", "b", num(1.0), 3)],
            2,
        ),
        v("V1", "in", "0", 1.0, 5),
        x("X1", &["in", "0"], "two", vec![assign("zz", num(1.0))], 6),
    ]);
    assert!(e.message.contains("x1 sets parameter zz"), "{e}");
}

#[test]
fn recursive_subckt_is_reported_with_chain() {
    let e = err(vec![
        sub(
            "a",
            &["t"],
            vec![],
            vec![x("X1", &["t"], "b", vec![], 3)],
            2,
        ),
        sub(
            "b",
            &["t"],
            vec![],
            vec![x("X1", &["t"], "a", vec![], 6)],
            5,
        ),
        v("V1", "in", "0", 1.0, 8),
        x("Xtop", &["in"], "a", vec![], 9),
    ]);
    assert!(e.message.contains("a -> b -> a"), "{e}");
}

/// A chain of `depth` distinct subckts s0 → s1 → … each holding one resistor.
fn chain(depth: usize) -> Vec<Item> {
    let mut items: Vec<Item> = (0..depth)
        .map(|k| {
            let mut body = vec![r("R1", "t", "0", num(1.0), 2)];
            if k + 1 < depth {
                body.push(x("X1", &["t"], &format!("s{}", k + 1), vec![], 3));
            }
            sub(&format!("s{k}"), &["t"], vec![], body, 1)
        })
        .collect();
    items.push(v("V1", "in", "0", 1.0, 4));
    items.push(x("X1", &["in"], "s0", vec![], 5));
    items
}

#[test]
fn nesting_is_bounded_not_a_stack_overflow() {
    let (c, _) = ok(chain(100));
    assert_eq!(c.resistors.len(), 100);
    let deepest = format!("r.{}.r1", vec!["x1"; 100].join("."));
    assert!(c.resistors.iter().any(|r| r.name == deepest));

    let e = err(chain(5000));
    assert!(e.message.contains("deeper than 100 levels"), "{e}");
}

// ---------------------------------------------------------------- element values

#[test]
fn zero_and_negative_storage_values_are_errors_naming_the_element() {
    let base = || vec![v("V1", "in", "0", 1.0, 2)];
    let with = |item: Item| {
        let mut items = base();
        items.push(item);
        err(items)
    };
    let e = with(r("R1", "in", "0", num(0.0), 3));
    assert_eq!(
        e.message,
        "resistor r1 has resistance 0; use a small value or a wire"
    );
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));
    let e = with(c("C1", "in", "0", num(0.0), 3));
    assert!(
        e.message.starts_with("capacitor c1 has capacitance 0"),
        "{e}"
    );
    let e = with(l("L1", "in", "x", num(-1e-3), 3));
    assert!(
        e.message.contains("inductor l1 has negative inductance"),
        "{e}"
    );
    let e = with(r("R3", "in", "0", num(f64::INFINITY), 3));
    assert!(
        e.message.contains("r3") && e.message.contains("non-finite"),
        "{e}"
    );
}

#[test]
fn duplicate_names_after_folding_and_flattening() {
    let e = err(vec![
        v("V1", "in", "0", 1.0, 2),
        r("R1", "in", "0", num(1.0), 3),
        r("r1", "in", "0", num(2.0), 4),
    ]);
    assert_eq!(
        e.message,
        "duplicate element name r1 (first defined at deck.cir:3:1)"
    );
    assert_eq!(e.location.as_deref(), Some("deck.cir:4:1"));

    // A top-level element spelled like a flattened one collides with it.
    let e = err(vec![
        sub("s", &["t"], vec![], vec![r("R1", "t", "0", num(1.0), 3)], 2),
        v("V1", "in", "0", 1.0, 5),
        r("R.X1.R1", "in", "0", num(1.0), 6),
        x("X1", &["in"], "s", vec![], 7),
    ]);
    assert!(e.message.contains("duplicate element name r.x1.r1"), "{e}");
    assert!(e.message.contains("deck.cir:6:1"), "{e}");
}

#[test]
fn case_folding_and_ground_aliases() {
    let (c, _) = ok(vec![
        v("VIN", "IN", "GND", 1.0, 2),
        r("R1", "in", "00", num(1.0), 3),
        r("R2", "00", "0", num(1.0), 4),
    ]);
    assert_eq!(c.nodes, vec!["in".to_string(), "00".to_string()]);
    assert_eq!(c.vsources[0].name, "vin");
    assert_eq!(c.vsources[0].nodes, [Some(0), None]);
}

#[test]
fn ground_inside_subckt_is_global_but_00_is_local() {
    // ngspice 39.3 on the same deck: vectors in, x1.00 (= 0.5 V), v1#branch = -1.5 mA,
    // so `gnd` inside the subckt is ground and `00` is the local node x1.00.
    let (c, _) = ok(vec![
        sub(
            "s",
            &["a"],
            vec![],
            vec![
                r("R1", "a", "gnd", num(1e3), 3),
                r("R2", "a", "00", num(1e3), 4),
                r("R3", "00", "0", num(1e3), 5),
            ],
            2,
        ),
        v("V1", "in", "0", 1.0, 7),
        x("X1", &["in"], "s", vec![], 8),
    ]);
    assert_eq!(c.nodes, vec!["in".to_string(), "x1.00".to_string()]);
    let r1 = c.resistors.iter().find(|r| r.name == "r.x1.r1").unwrap();
    assert_eq!(r1.nodes, [Some(0), None]);
}

#[test]
fn definitions_inside_a_subckt_are_local_to_it() {
    let outer = || {
        sub(
            "outer",
            &["t"],
            vec![],
            vec![
                model("dl", "D", vec![], 3),
                sub("leaf", &["u"], vec![], vec![d("D1", "u", "0", "dl", 5)], 4),
                x("X1", &["t"], "leaf", vec![], 7),
            ],
            2,
        )
    };
    let (c, _) = ok(vec![
        outer(),
        v("V1", "in", "0", 1.0, 9),
        r("R1", "in", "0", num(1.0), 10),
        x("XA", &["in"], "outer", vec![], 11),
        x("XB", &["in"], "outer", vec![], 12),
    ]);
    let names: Vec<&str> = c.diodes.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["d.xa.x1.d1", "d.xb.x1.d1"]);
    // A model local to a subckt is one model per instance (its values may use their params).
    let models: Vec<&str> = c.diode_models.iter().map(|m| m.0.as_str()).collect();
    assert_eq!(models, ["xa.dl", "xb.dl"]);

    let e = err(vec![
        outer(),
        v("V1", "in", "0", 1.0, 9),
        x("XL", &["in"], "leaf", vec![], 10),
    ]);
    assert_eq!(e.message, "instance xl refers to unknown subckt leaf");
    let e = err(vec![
        outer(),
        v("V1", "in", "0", 1.0, 9),
        d("D9", "in", "0", "dl", 10),
    ]);
    assert_eq!(e.message, "diode d9 refers to unknown model dl");
}

// ---------------------------------------------------------------- models

#[test]
fn models_are_deduplicated_and_checked() {
    let (c, w) = ok(vec![
        model(
            "DV",
            "D",
            vec![assign("ron", num(0.01)), assign("level", num(1.0))],
            2,
        ),
        v("V1", "in", "0", 1.0, 3),
        d("D1", "in", "mid", "dv", 4),
        d("D2", "mid", "0", "DV", 5),
    ]);
    assert_eq!(c.diode_models.len(), 1);
    assert_eq!(c.diode_models[0].0, "dv");
    assert!(c.diodes.iter().all(|d| d.model == 0 && d.area == 1.0));
    assert!(
        w.iter()
            .any(|w| w.message.contains("ron") && w.message.contains("sidiode")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.message.contains("level") && w.message.contains("ignored")),
        "{w:?}"
    );

    let e = err(vec![
        v("V1", "in", "0", 1.0, 3),
        d("D1", "in", "0", "nomodel", 4),
    ]);
    assert_eq!(e.message, "diode d1 refers to unknown model nomodel");

    let e = err(vec![
        model("sv", "sidiode", vec![], 2),
        v("V1", "in", "0", 1.0, 3),
        d("D1", "in", "0", "sv", 4),
    ]);
    assert!(
        e.message.contains("diode d1 uses model sv of type sidiode"),
        "{e}"
    );

    let e = err(vec![
        model("dm", "D", vec![], 2),
        v("V1", "in", "0", 1.0, 3),
        a("A1", "in", "0", "dm", 4),
    ]);
    assert!(e.message.contains("a1 uses model dm of type d"), "{e}");

    let (c, _) = ok(vec![
        model("sv", "SIDIODE", vec![], 2),
        v("V1", "in", "0", 1.0, 3),
        a("A1", "in", "0", "sv", 4),
        a("A2", "in", "0", "sv", 5),
    ]);
    assert_eq!(c.sidiode_models.len(), 1);
    assert_eq!(c.ideal_diodes.len(), 2);
}

// ---------------------------------------------------------------- sources

#[test]
fn source_values_and_waveform_errors_name_the_source() {
    let (c, w) = ok(vec![
        param(vec![assign("vs", num(2.5))], 2),
        el(
            "V1",
            ElementKind::VSource {
                nodes: nodes2("in", "0"),
                source: Box::new(SourceSpec {
                    ac: None,
                    dc: Some(pv("vs")),
                    transient: None,
                }),
            },
            3,
        ),
        el(
            "V2",
            ElementKind::VSource {
                nodes: nodes2("b", "0"),
                source: Box::default(),
            },
            4,
        ),
        r("R1", "in", "b", num(1.0), 5),
        i("I1", "0", "in", 1e-3, 6),
    ]);
    assert_eq!(c.vsources[0].dc, 2.5);
    assert!(c.vsources[0].waveform.is_none());
    assert_eq!(c.vsources[1].dc, 0.0);
    assert_eq!(c.isources[0].dc, 1e-3);
    assert!(w
        .iter()
        .any(|w| w.message == "voltage source v2 has no value; DC 0 assumed"));

    // Decreasing PWL times: the waveform constructor rejects them; the error names the source.
    let e = err(vec![
        el(
            "Vp",
            ElementKind::VSource {
                nodes: nodes2("in", "0"),
                source: Box::new(SourceSpec {
                    ac: None,
                    dc: None,
                    transient: Some(TranFunction::Pwl {
                        points: vec![(num(1.0), num(0.0)), (num(0.5), num(1.0))],
                        repeat: None,
                        delay: None,
                    }),
                }),
            },
            3,
        ),
        r("R1", "in", "0", num(1.0), 4),
    ]);
    assert!(e.message.starts_with("voltage source vp: PWL"), "{e}");
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));
}

// ---------------------------------------------------------------- control cards

fn tran(tstep: f64, tstop: f64, tstart: Option<f64>, tmax: Option<f64>) -> Item {
    Item::Tran(TranCard {
        tstep: num(tstep),
        tstop: num(tstop),
        tstart: tstart.map(num),
        tmax: tmax.map(num),
        uic: false,
        span: at(9),
    })
}

fn simple() -> Vec<Item> {
    vec![v("V1", "in", "0", 1.0, 2), r("R1", "in", "0", num(1.0), 3)]
}

#[test]
fn tran_card_is_evaluated_and_checked() {
    let mut items = simple();
    items.push(tran(1e-3, 8.0, Some(7.2), Some(1e-3)));
    let (c, _) = ok(items);
    let t = c.tran.unwrap();
    assert_eq!(
        (t.tstep, t.tstop, t.tstart, t.tmax),
        (1e-3, 8.0, 7.2, Some(1e-3))
    );
    assert!(ok(simple()).0.tran.is_none(), "a missing .tran is allowed");

    for (card, needle) in [
        (tran(0.0, 1.0, None, None), "TSTEP"),
        (tran(1e-3, -1.0, None, None), "TSTOP"),
        (tran(1e-3, 1.0, Some(1.0), None), "TSTART"),
        (tran(1e-3, 1.0, None, Some(-1.0)), "TMAX"),
    ] {
        let mut items = simple();
        items.push(card);
        let e = err(items);
        assert!(
            e.message.starts_with(".tran") && e.message.contains(needle),
            "{e}"
        );
        assert_eq!(e.location.as_deref(), Some("deck.cir:9:1"));
    }
}

fn options(entries: Vec<(&str, OptionValue)>) -> Item {
    Item::Options(
        entries
            .into_iter()
            .map(|(name, value)| OptionEntry {
                name: name.into(),
                value,
            })
            .collect(),
        at(8),
    )
}

#[test]
fn options_apply_warn_and_reject() {
    let mut items = simple();
    items.push(options(vec![
        ("RELTOL", OptionValue::Number(num(1e-4))),
        ("method", OptionValue::Word("Gear".into())),
        ("maxord", OptionValue::Number(num(3.0))),
        ("noacct", OptionValue::Flag),
    ]));
    let (c, w) = ok(items);
    assert_eq!(c.options.reltol, 1e-4);
    assert_eq!(c.options.method, Method::Gear);
    assert_eq!(c.options.maxord, 3);
    assert_eq!(
        c.options.abstol, 1e-12,
        "untouched options keep ngspice defaults"
    );
    assert!(w.iter().any(|w| w.message.contains("noacct")));

    for (entry, needle) in [
        (("reltol", OptionValue::Number(num(-1.0))), "reltol"),
        (("method", OptionValue::Word("euler".into())), "euler"),
        (("itl4", OptionValue::Number(num(2.5))), "itl4"),
        (("gmin", OptionValue::Flag), "gmin"),
    ] {
        let mut items = simple();
        items.push(options(vec![entry]));
        let e = err(items);
        assert!(e.message.contains(needle), "{e}");
        assert_eq!(e.location.as_deref(), Some("deck.cir:8:1"));
    }
}

#[test]
fn initial_conditions_and_output_vectors() {
    let mut items = simple();
    items.push(l("L1", "in", "mid", num(1e-3), 4));
    items.push(r("R2", "mid", "0", num(1.0), 5));
    items.push(Item::Ic(
        vec![IcEntry {
            node: "MID".into(),
            value: num(0.5),
        }],
        at(6),
    ));
    items.push(Item::Save(
        vec!["V(Mid)".into(), "i(L1)".into(), "in".into()],
        at(7),
    ));
    items.push(Item::Print {
        analysis: "tran".into(),
        vectors: vec!["i(v1)".into()],
        span: at(8),
    });
    items.push(Item::Op(at(9)));
    let (c, _) = ok(items.clone());
    let mid = c.nodes.iter().position(|n| n == "mid").unwrap();
    assert_eq!(c.initial_conditions, vec![(mid, 0.5)]);
    assert_eq!(c.saves, vec!["v(mid)", "i(l1)", "v(in)"]);
    assert_eq!(c.prints, vec!["i(v1)"]);
    assert!(c.op);

    let with = |extra: Item| {
        let mut items = simple();
        items.push(extra);
        err(items)
    };
    let e = with(Item::Ic(
        vec![IcEntry {
            node: "nowhere".into(),
            value: num(1.0),
        }],
        at(6),
    ));
    assert_eq!(e.message, ".ic names unknown node nowhere");
    let e = with(Item::Save(vec!["v(in,0)".into()], at(7)));
    assert!(e.message.contains("not supported"), "{e}");
    let e = with(Item::Save(vec!["v(zz)".into()], at(7)));
    assert!(e.message.contains("unknown node zz"), "{e}");
    let e = with(Item::Save(vec!["i(r1)".into()], at(7)));
    assert!(
        e.message.contains("r1 is not a voltage source or inductor"),
        "{e}"
    );
}

// ---------------------------------------------------------------- topology

#[test]
fn voltage_source_loops_are_errors_naming_the_loop() {
    let e = err(vec![
        v("V1", "a", "0", 1.0, 2),
        v("V2", "a", "0", 2.0, 3),
        r("R1", "a", "0", num(1.0), 4),
    ]);
    assert!(e.message.contains("v1 -> v2"), "{e}");
    assert_eq!(e.location.as_deref(), Some("deck.cir:3:1"));

    // V1 a-0, L1 a-b, V2 b-0: a loop through an inductor (a short at DC).
    let e = err(vec![
        v("V1", "a", "0", 1.0, 2),
        l("L1", "a", "b", num(1e-3), 3),
        v("V2", "b", "0", 2.0, 4),
        r("R1", "a", "0", num(1.0), 5),
    ]);
    for name in ["v1", "v2", "l1"] {
        assert!(e.message.contains(name), "{e}");
    }

    let e = err(vec![
        v("V1", "a", "A", 1.0, 2),
        r("R1", "a", "0", num(1.0), 3),
    ]);
    assert!(e.message.contains("v1 is shorted"), "{e}");

    // A V/L tree (no loop) is fine.
    ok(vec![
        v("V1", "a", "0", 1.0, 2),
        l("L1", "a", "b", num(1e-3), 3),
        r("R1", "b", "0", num(1.0), 4),
    ]);
}

#[test]
fn nodes_without_dc_path_warn_and_mention_gmin() {
    // mid is reached only through C1 and I1: no DC path.
    let (_, w) = ok(vec![
        v("V1", "in", "0", 1.0, 2),
        r("R1", "in", "0", num(1.0), 3),
        c("C1", "in", "mid", num(1e-6), 4),
        i("I1", "mid", "0", 1e-3, 5),
    ]);
    let floating: Vec<_> = w
        .iter()
        .filter(|w| w.message.contains("no DC path"))
        .collect();
    assert_eq!(floating.len(), 1, "{w:?}");
    assert!(floating[0].message.contains("mid") && floating[0].message.contains("GMIN"));
    assert!(!floating[0].message.contains("in,"));

    let (_, w) = ok(simple());
    assert!(w.is_empty(), "a clean deck has no warnings: {w:?}");
}

#[test]
fn dangling_node_warns() {
    let (_, w) = ok(vec![
        v("V1", "in", "0", 1.0, 2),
        r("R1", "in", "0", num(1.0), 3),
        r("R2", "in", "stub", num(1.0), 4),
    ]);
    assert!(
        w.iter()
            .any(|w| w.message.contains("dangling") && w.message.contains("stub")),
        "{w:?}"
    );
}

#[test]
fn deck_without_elements_is_an_error() {
    let e = err(vec![
        sub("s", &["t"], vec![], vec![r("R1", "t", "0", num(1.0), 3)], 2),
        tran(1e-3, 1.0, None, None),
    ]);
    assert_eq!(e.message, "deck has no elements");
}

#[test]
fn million_element_ladder_elaborates() {
    let sections = 500_000;
    let mut items = Vec::with_capacity(2 * sections + 1);
    items.push(v("V1", "n0", "0", 1.0, 1));
    for k in 0..sections {
        let line = k as u32 + 2;
        items.push(r(
            &format!("R{k}"),
            &format!("n{k}"),
            &format!("n{}", k + 1),
            num(1.0),
            line,
        ));
        items.push(c(
            &format!("C{k}"),
            &format!("n{}", k + 1),
            "0",
            num(1e-9),
            line,
        ));
    }
    let started = std::time::Instant::now();
    let (c, w) = ok(items);
    eprintln!("1,000,000 elements elaborated in {:?}", started.elapsed());
    assert_eq!(c.resistors.len() + c.capacitors.len(), 1_000_000);
    assert_eq!(c.nodes.len(), sections + 1);
    assert!(w.is_empty(), "{w:?}");
}
