//! Integration tests: parse (netlist text → AST, diagnostics with positions).

use hemospice::error::ParseError;
use hemospice::parse::ast::*;
use hemospice::parse::{parse_bytes, parse_file, parse_str, Parsed};
use proptest::prelude::*;
use std::fs;

fn ok(text: &str) -> Parsed {
    match parse_str(text, "t.cir") {
        Ok(p) => p,
        Err(e) => panic!("unexpected parse error:\n{e}"),
    }
}

fn err(text: &str) -> ParseError {
    match parse_str(text, "t.cir") {
        Ok(p) => panic!("expected an error, got {:?}", p.deck.items),
        Err(e) => e,
    }
}

/// The elements of a deck (top level), in order.
fn elements(p: &Parsed) -> Vec<&Element> {
    p.deck
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Element(e) => Some(e),
            _ => None,
        })
        .collect()
}

fn num(v: &Value) -> f64 {
    match v {
        Value::Number(x) => *x,
        Value::Expr(e) => panic!("expected a number, got {e:?}"),
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs()
}

fn resistor_value(text: &str) -> f64 {
    let p = ok(&format!("t\nR1 a b {text}\n"));
    match &elements(&p)[0].kind {
        ElementKind::Resistor { value, .. } => num(value),
        k => panic!("{k:?}"),
    }
}

fn n(v: f64) -> Value {
    Value::Number(v)
}

fn param(name: &str) -> Box<Expr> {
    Box::new(Expr::Name(name.into()))
}

#[test]
fn suffixes_scale_values_and_ignore_trailing_letters() {
    let table = [
        ("1", 1.0),
        ("-2.5", -2.5),
        ("1e-3", 1e-3),
        (".5", 0.5),
        ("3T", 3e12),
        ("3g", 3e9),
        ("3MEG", 3e6),
        ("3meg", 3e6),
        ("3k", 3e3),
        ("3MIL", 3.0 * 25.4e-6),
        ("3m", 3e-3),
        ("3U", 3e-6),
        ("3n", 3e-9),
        ("3P", 3e-12),
        ("3f", 3e-15),
        ("10uF", 1e-5),
        ("2kOhm", 2e3),
        ("1MegOhm", 1e6),
        ("1MOhm", 1e-3),
        ("2.5mil", 63.5e-6),
    ];
    for (text, expected) in table {
        let got = resistor_value(text);
        assert!(close(got, expected), "{text}: {got} != {expected}");
    }
}

#[test]
fn suffix_traps_warn_with_location() {
    let p = ok("t\nC1 a b 1F\nR1 a b 1MOhm\nC2 a b 1fF\nR2 a b 1f\nR3 a b 1Meg\n");
    let messages: Vec<String> = p.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(messages.len(), 2, "{messages:?}");
    assert!(
        messages[0].starts_with("t.cir:2:8: warning: '1F' is 1e-15 (F = femto)"),
        "{}",
        messages[0]
    );
    assert!(
        messages[1].starts_with("t.cir:3:8: warning: '1MOhm' is 1e-3 (M = milli)"),
        "{}",
        messages[1]
    );
    // Characters after the suffix are ignored, as ngspice does (checked: `R3 a 0 1k5` draws
    // 1 mA from 1 V in ngspice 39.3), with a warning.
    let k5 = ok("t\nR1 a b 1k5\n");
    assert_eq!(resistor_value("1k5"), 1e3);
    assert_eq!(k5.warnings.len(), 1);
    assert_eq!(k5.warnings[0].location.as_deref(), Some("t.cir:2:8"));
    assert!(k5.warnings[0]
        .message
        .contains("'5' after the number is ignored"));
    // The value is still what ngspice reads.
    match &elements(&p)[0].kind {
        ElementKind::Capacitor { value, .. } => assert!(close(num(value), 1e-15)),
        k => panic!("{k:?}"),
    }
}

#[test]
fn title_is_line_one_even_if_it_looks_like_an_element() {
    let p = ok("R1 a b 1k\nR2 a 0 2k\n");
    assert_eq!(p.deck.title, "R1 a b 1k");
    let els = elements(&p);
    assert_eq!(els.len(), 1);
    assert_eq!(els[0].name, "R2");
    assert_eq!((els[0].span.line, els[0].span.col), (2, 1));
}

#[test]
fn names_and_nodes_keep_their_case_keywords_do_not_matter() {
    let p = ok("t\nRload OutA GND 1K\n.TRAN 1M 10m UIC\n.Model DX d(IS=1e-14)\n");
    let els = elements(&p);
    assert_eq!(
        els[0].kind,
        ElementKind::Resistor {
            nodes: ["OutA".into(), "GND".into()],
            value: n(1e3)
        }
    );
    assert_eq!(els[0].name, "Rload");
    assert!(p
        .deck
        .items
        .iter()
        .any(|i| matches!(i, Item::Tran(t) if t.uic)));
    assert!(p.deck.items.iter().any(
        |i| matches!(i, Item::Model(m) if m.name == "DX" && m.kind == "d" && m.params[0].name == "IS")
    ));
}

#[test]
fn continuation_lines_join_cards_and_keep_their_own_positions() {
    let text = "t\nV1 in 0 PWL(0 0\n* a comment between\n\n+ 1m 5\n  + 2m 0) r=0\nR1 in 0 1k\n";
    let p = ok(text);
    let els = elements(&p);
    match &els[0].kind {
        ElementKind::VSource { source, .. } => match &source.transient {
            Some(TranFunction::Pwl { points, repeat, .. }) => {
                assert_eq!(points.len(), 3);
                assert!(close(num(&points[1].0), 1e-3));
                assert_eq!(num(&points[1].1), 5.0);
                assert_eq!(repeat.as_ref().map(num), Some(0.0));
            }
            t => panic!("{t:?}"),
        },
        k => panic!("{k:?}"),
    }
    // The comment inside the card is kept, after the card.
    assert!(matches!(&p.deck.items[1], Item::Comment(c) if c == " a comment between"));
    // An error on a continuation line points at that line.
    let e = err("t\nR1 a\n+ b\n+   (\n");
    assert_eq!((e.line, e.col), (4, 5), "{e}");
    assert!(
        e.message.contains("expected a value for resistor R1"),
        "{e}"
    );
    assert_eq!(e.source_line, "+   (");
    // A long chain of continuations is fine.
    let mut long = String::from("t\nV1 a 0 PWL(\n");
    for i in 0..20_000 {
        long.push_str(&format!("+ {i} {}\n", i % 2));
    }
    long.push_str("+ )\n");
    let p = ok(&long);
    match &elements(&p)[0].kind {
        ElementKind::VSource { source, .. } => match &source.transient {
            Some(TranFunction::Pwl { points, .. }) => assert_eq!(points.len(), 20_000),
            t => panic!("{t:?}"),
        },
        k => panic!("{k:?}"),
    }
    let e = err("t\n+ R1 a b 1\n");
    assert_eq!((e.line, e.col), (2, 1));
    assert!(e.message.contains("continuation"), "{e}");
}

#[test]
fn every_comment_style() {
    let text = "title\n* full line; with $ stuff\n   *indented\nR1 a b 1k ; semicolon\nR2 a b 2k $ dollar\nR3 a b 3k // slashes\nR4 a b 4k;tight\n$ whole line\n; whole line\n// whole line\n\n";
    let p = ok(text);
    assert_eq!(
        p.deck.items[0],
        Item::Comment(" full line; with $ stuff".into())
    );
    assert_eq!(p.deck.items[1], Item::Comment("indented".into()));
    let values: Vec<f64> = elements(&p)
        .iter()
        .map(|e| match &e.kind {
            ElementKind::Resistor { value, .. } => num(value),
            k => panic!("{k:?}"),
        })
        .collect();
    assert_eq!(values, [1e3, 2e3, 3e3, 4e3]);
    assert_eq!(p.deck.items.len(), 6);
}

#[test]
fn end_stops_and_control_blocks_are_skipped_with_a_warning() {
    let p = ok("t\nR1 a 0 1\n.control\nrun\nplot v(a) %% garbage\n.endc\nR2 a 0 2\n.END\nthis is not a card ((\n");
    assert_eq!(elements(&p).len(), 2);
    assert_eq!(p.warnings.len(), 1);
    assert_eq!(p.warnings[0].location.as_deref(), Some("t.cir:3:1"));
    assert!(p.warnings[0].message.contains(".control"));
    let e = err("t\n.control\nrun\n");
    assert_eq!((e.line, e.col), (2, 1));
    assert!(e.message.contains("unterminated .control"), "{e}");
}

#[test]
fn unknown_dot_cards_warn_and_are_skipped() {
    let p = ok("t\n.four 1k v(a)\n.frobnicate 1 2\nR1 a 0 1\n");
    assert_eq!(elements(&p).len(), 1);
    assert_eq!(p.warnings.len(), 2);
    assert!(p.warnings[0].message.contains("'.four' is not supported"));
    assert!(p.warnings[1].message.contains("unknown card '.frobnicate'"));
    assert_eq!(p.warnings[1].location.as_deref(), Some("t.cir:3:1"));
}

#[test]
fn include_is_spliced_relative_to_the_including_file() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("sub")).unwrap();
    fs::write(
        dir.path().join("main.cir"),
        "main\nR1 a 0 1\n.include \"sub/mid.cir\"\nR4 a 0 4\n",
    )
    .unwrap();
    fs::write(dir.path().join("sub/mid.cir"), "R2 a 0 2\n.inc leaf.cir\n").unwrap();
    fs::write(
        dir.path().join("sub/leaf.cir"),
        "* leaf\nR3 a 0 3\n.end\nR99 x 0 1\n",
    )
    .unwrap();
    let p = parse_file(&dir.path().join("main.cir")).unwrap();
    let els = elements(&p);
    let names: Vec<&str> = els.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["R1", "R2", "R3", "R4"]);
    assert_eq!(p.deck.files.len(), 3);
    let file_of = |i: usize| p.deck.files[els[i].span.file as usize].clone();
    assert!(file_of(0).ends_with("main.cir"));
    assert!(file_of(1).ends_with("mid.cir"));
    assert!(file_of(2).ends_with("leaf.cir"));
    assert_eq!((els[2].span.line, els[2].span.col), (2, 1));
    assert!(file_of(3).ends_with("main.cir"));
    assert!(p.deck.items.contains(&Item::Comment(" leaf".into())));
}

#[test]
fn include_errors_cycles_and_missing_files() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("a.cir"), "a\n.include b.cir\n").unwrap();
    fs::write(dir.path().join("b.cir"), "R1 x 0 1\n.include a.cir\n").unwrap();
    let e = parse_file(&dir.path().join("a.cir")).unwrap_err();
    assert!(e.file.ends_with("b.cir"), "{e}");
    assert_eq!((e.line, e.col), (2, 10));
    assert!(e.message.contains("include cycle"), "{e}");

    fs::write(dir.path().join("self.cir"), "self\n.include self.cir\n").unwrap();
    let e = parse_file(&dir.path().join("self.cir")).unwrap_err();
    assert!(e.message.contains("include cycle"), "{e}");

    fs::write(
        dir.path().join("m.cir"),
        "m\nR1 a 0 1\n  .include 'nope.cir'\n",
    )
    .unwrap();
    let e = parse_file(&dir.path().join("m.cir")).unwrap_err();
    assert_eq!((e.line, e.col), (3, 12));
    assert!(
        e.message.starts_with("cannot read include file 'nope.cir'"),
        "{e}"
    );

    // An error inside an included file names that file and line.
    fs::write(dir.path().join("bad.cir"), "R1 a 0 1\nQ1 c b e\n").unwrap();
    fs::write(dir.path().join("top.cir"), "top\n.include bad.cir\n").unwrap();
    let e = parse_file(&dir.path().join("top.cir")).unwrap_err();
    assert!(e.file.ends_with("bad.cir"));
    assert_eq!((e.line, e.col, e.source_line.as_str()), (2, 1, "Q1 c b e"));
}

#[test]
fn params_and_expressions() {
    let p = ok("t\n.param a=1k b={a*2} c='a+1' d = a*3 , e={-(a+b)/2}\nR1 x 0 {a}\n");
    let Item::Param(params, _) = &p.deck.items[0] else {
        panic!("{:?}", p.deck.items[0]);
    };
    let got: Vec<(&str, &Value)> = params.iter().map(|p| (p.name.as_str(), &p.value)).collect();
    assert_eq!(got[0], ("a", &n(1e3)));
    assert_eq!(
        got[1],
        (
            "b",
            &Value::expr(Expr::Binary(
                BinOp::Mul,
                param("a"),
                Box::new(Expr::Number(2.0))
            ))
        )
    );
    assert_eq!(
        got[2],
        (
            "c",
            &Value::expr(Expr::Binary(
                BinOp::Add,
                param("a"),
                Box::new(Expr::Number(1.0))
            ))
        )
    );
    assert_eq!(
        got[3],
        (
            "d",
            &Value::expr(Expr::Binary(
                BinOp::Mul,
                param("a"),
                Box::new(Expr::Number(3.0))
            ))
        )
    );
    assert_eq!(
        got[4],
        (
            "e",
            &Value::expr(Expr::Binary(
                BinOp::Div,
                Box::new(Expr::Unary(
                    UnaryOp::Neg,
                    Box::new(Expr::Binary(BinOp::Add, param("a"), param("b")))
                )),
                Box::new(Expr::Number(2.0))
            ))
        )
    );
    match &elements(&p)[0].kind {
        ElementKind::Resistor { value, .. } => {
            assert_eq!(value, &Value::expr(Expr::Name("a".into())))
        }
        k => panic!("{k:?}"),
    }
    // Expression errors point into the expression.
    let e = err("t\nR1 x 0 {a + * 2}\n");
    assert_eq!((e.line, e.col), (2, 13), "{e}");
}

#[test]
fn subcircuits_nest_and_close_by_name() {
    let text = "t\n.subckt outer a b params: k=2\n.subckt inner p q r=1\nR1 p q {r}\n.ends inner\nX1 a b inner r={k*2}\n* inside outer\n.ENDS OUTER\nXtop n1 n2 outer\n";
    let p = ok(text);
    let Item::Subckt(outer) = &p.deck.items[0] else {
        panic!("{:?}", p.deck.items);
    };
    assert_eq!(outer.name, "outer");
    assert_eq!(outer.ports, ["a", "b"]);
    assert_eq!(outer.params[0].name, "k");
    assert_eq!((outer.span.line, outer.span.col), (2, 1));
    assert_eq!(outer.items.len(), 3);
    let Item::Subckt(inner) = &outer.items[0] else {
        panic!("{:?}", outer.items);
    };
    assert_eq!(
        (inner.name.as_str(), inner.ports.len(), inner.items.len()),
        ("inner", 2, 1)
    );
    assert_eq!(
        inner.params,
        [ParamAssign {
            name: "r".into(),
            value: n(1.0)
        }]
    );
    assert!(
        matches!(&outer.items[1], Item::Element(e) if matches!(&e.kind,
        ElementKind::SubcktCall { nodes, subckt, params } if nodes == &["a", "b"] && subckt == "inner" && params.len() == 1))
    );
    assert_eq!(outer.items[2], Item::Comment(" inside outer".into()));
    assert!(matches!(&p.deck.items[1], Item::Element(e) if e.name == "Xtop"));

    let e = err("t\nR1 a 0 1\n.subckt foo a b\nR2 a b 1\n");
    assert_eq!((e.line, e.col), (3, 1));
    assert_eq!(
        e.message,
        "unterminated .subckt foo (opened at line 3): missing .ends"
    );
    let e = err("t\n.subckt foo a\n.ends bar\n");
    assert_eq!((e.line, e.col), (3, 1));
    assert!(
        e.message
            .contains("'.ends bar' does not match the open .subckt foo"),
        "{e}"
    );
    let e = err("t\n.ends\n");
    assert!(e.message.contains(".ends without a matching .subckt"));
}

#[test]
fn passive_and_diode_forms() {
    let p = ok("t\nC1 a 0 10u ic=1.5\nL1 a b 1m IC={i0}\nD1 a b DMOD 2 off ic=0.6\nD2 a b DMOD\nA1 a b valve\na2 %d(a b) valve\nR2 a b r=5\n");
    let kinds: Vec<&ElementKind> = elements(&p).iter().map(|e| &e.kind).collect();
    assert_eq!(
        kinds[0],
        &ElementKind::Capacitor {
            nodes: ["a".into(), "0".into()],
            value: n(10e-6),
            ic: Some(n(1.5))
        }
    );
    assert_eq!(
        kinds[1],
        &ElementKind::Inductor {
            nodes: ["a".into(), "b".into()],
            value: n(1e-3),
            ic: Some(Value::expr(Expr::Name("i0".into())))
        }
    );
    assert_eq!(
        kinds[2],
        &ElementKind::Diode {
            nodes: ["a".into(), "b".into()],
            model: "DMOD".into(),
            area: Some(n(2.0)),
            off: true,
            ic: Some(n(0.6))
        }
    );
    assert_eq!(
        kinds[3],
        &ElementKind::Diode {
            nodes: ["a".into(), "b".into()],
            model: "DMOD".into(),
            area: None,
            off: false,
            ic: None
        }
    );
    let code = ElementKind::CodeModel {
        nodes: vec!["a".into(), "b".into()],
        model: "valve".into(),
    };
    assert_eq!(kinds[4], &code);
    assert_eq!(kinds[5], &code);
    assert_eq!(
        kinds[6],
        &ElementKind::Resistor {
            nodes: ["a".into(), "b".into()],
            value: n(5.0)
        }
    );
}

fn source_of(line: &str) -> SourceSpec {
    let p = ok(&format!("t\n{line}\n"));
    match &elements(&p)[0].kind {
        ElementKind::VSource { source, .. } | ElementKind::ISource { source, .. } => {
            (**source).clone()
        }
        k => panic!("{k:?}"),
    }
}

#[test]
fn source_forms() {
    assert_eq!(source_of("V1 a 0 5").dc, Some(n(5.0)));
    assert_eq!(source_of("V1 a 0 DC 5").dc, Some(n(5.0)));
    assert_eq!(
        source_of("I1 a 0 dc {x}").dc,
        Some(Value::expr(Expr::Name("x".into())))
    );
    assert_eq!(source_of("V1 a 0"), SourceSpec::default());
    assert_eq!(
        source_of("V1 a 0 PULSE(0 1 1u 1n 1n 5u 10u)").transient,
        Some(TranFunction::Pulse(
            [0.0, 1.0, 1e-6, 1e-9, 1e-9, 5e-6, 10e-6].map(n).to_vec()
        ))
    );
    let sin = source_of("V1 a 0 0 sin(0, 1, 1k)");
    assert_eq!(sin.dc, Some(n(0.0)));
    assert_eq!(
        sin.transient,
        Some(TranFunction::Sin(vec![n(0.0), n(1.0), n(1e3)]))
    );
    let pwl = |points: &[(f64, f64)], repeat: Option<f64>, delay: Option<f64>| {
        Some(TranFunction::Pwl {
            points: points.iter().map(|&(t, v)| (n(t), n(v))).collect(),
            repeat: repeat.map(n),
            delay: delay.map(n),
        })
    };
    let expected = pwl(&[(0.0, 0.0), (1.0, 5.0)], Some(0.0), Some(0.5));
    for line in [
        "V1 a 0 PWL(0 0 1 5) r=0 td=0.5",
        "V1 a 0 pwl(0,0,1,5) td=0.5 r=0",
        "V1 a 0 PWL 0 0 1 5 r=0 td=0.5",
        "V1 a 0 PWL(0 0 1 5 r=0 td=0.5)",
        "I1 a 0 pwl (0 0 , 1 5) R = 0 TD = 0.5",
    ] {
        assert_eq!(source_of(line).transient, expected, "{line}");
    }
    let with_expr = source_of("V1 a 0 PWL(0 {v0} {t1} 5)");
    match with_expr.transient {
        Some(TranFunction::Pwl { points, .. }) => {
            assert_eq!(points[0].1, Value::expr(Expr::Name("v0".into())));
            assert_eq!(points[1].0, Value::expr(Expr::Name("t1".into())));
        }
        t => panic!("{t:?}"),
    }
    let ac = source_of("V1 a 0 DC 1 AC 2 45").ac.unwrap();
    assert_eq!(ac.magnitude, Value::Number(2.0));
    assert_eq!(ac.phase, Some(Value::Number(45.0)));
    assert_eq!(
        source_of("I1 a 0 AC").ac.unwrap().magnitude,
        Value::Number(1.0)
    );
    assert!(ok("t\nV1 a 0 DC 1 AC 1 0\n").warnings.is_empty());
}

#[test]
fn directives() {
    let p = ok("t\n.tran 1u 1m 0.5m 2u UIC\n.tran 1m 8\n.ic v(a)=1 V(Out)={x}\n.options reltol=1e-4 method=gear noacct\n.opt abstol=1p\n.op\n.save v(a) i(v1) all\n.print tran v(a,b) i(V1)\n.model D1 D IS=1e-14, N=1.5\n.model S1 sidiode(Ron=0.001 Roff=1e6)\n.model E1 D\n");
    let it = &p.deck.items;
    assert_eq!(
        it[0],
        Item::Tran(TranCard {
            tstep: n(1e-6),
            tstop: n(1e-3),
            tstart: Some(n(0.5e-3)),
            tmax: Some(n(2e-6)),
            uic: true,
            span: Span::default()
        })
    );
    assert!(
        matches!(&it[1], Item::Tran(t) if t.tstart.is_none() && !t.uic && num(&t.tstop) == 8.0)
    );
    assert_eq!(
        it[2],
        Item::Ic(
            vec![
                IcEntry {
                    node: "a".into(),
                    value: n(1.0)
                },
                IcEntry {
                    node: "Out".into(),
                    value: Value::expr(Expr::Name("x".into()))
                }
            ],
            Span::default()
        )
    );
    assert_eq!(
        it[3],
        Item::Options(
            vec![
                OptionEntry {
                    name: "reltol".into(),
                    value: OptionValue::Number(n(1e-4))
                },
                OptionEntry {
                    name: "method".into(),
                    value: OptionValue::Word("gear".into())
                },
                OptionEntry {
                    name: "noacct".into(),
                    value: OptionValue::Flag
                },
            ],
            Span::default()
        )
    );
    assert!(matches!(&it[4], Item::Options(o, _) if o[0].value == OptionValue::Number(n(1e-12))));
    assert!(matches!(&it[5], Item::Op(s) if s.line == 7));
    assert_eq!(
        it[6],
        Item::Save(
            vec!["v(a)".into(), "i(v1)".into(), "all".into()],
            Span::default()
        )
    );
    assert_eq!(
        it[7],
        Item::Print {
            analysis: "tran".into(),
            vectors: vec!["v(a,b)".into(), "i(V1)".into()],
            span: Span::default()
        }
    );
    let model = |name: &str, kind: &str, params: &[(&str, f64)]| {
        Item::Model(ModelDef {
            name: name.into(),
            kind: kind.into(),
            params: params
                .iter()
                .map(|&(k, v)| ParamAssign {
                    name: k.into(),
                    value: n(v),
                })
                .collect(),
            span: Span::default(),
        })
    };
    assert_eq!(it[8], model("D1", "D", &[("IS", 1e-14), ("N", 1.5)]));
    assert_eq!(
        it[9],
        model("S1", "sidiode", &[("Ron", 1e-3), ("Roff", 1e6)])
    );
    assert_eq!(it[10], model("E1", "D", &[]));
}

/// (deck, line, col, message fragment)
const MALFORMED: &[(&str, usize, usize, &str)] = &[
    (
        "t\nR1 a b\n",
        2,
        8,
        "expected a value for resistor R1 (R n+ n- [model] value [m=n] [tc1=…])",
    ),
    ("t\nR1 a\n", 2, 6, "expected node n- for resistor R1"),
    (
        "t\nR1 a b 1k zz\n",
        2,
        11,
        "extra field 'zz' after resistor R1 value",
    ),
    (
        "t\nR1 a b 1k foo=0.1\n",
        2,
        11,
        "unknown parameter 'foo' for resistor R1",
    ),
    ("t\nR1 a b 1e999\n", 2, 8, "out of range"),
    ("t\nR1 a b inf\n", 2, 8, "'inf' is not a finite number"),
    (
        "t\nQ1 c b e qmod\n",
        2,
        1,
        "BJT element Q1 is not supported: supported elements are R",
    ),
    ("t\nV1 a 0 PWL(0 1 2 3\n", 2, 11, "unclosed '(' in PWL"),
    (
        "t\nV1 a 0 PWL(0 1 2 3 4)\n",
        2,
        8,
        "PWL needs an even number of values (time value pairs), got 5",
    ),
    ("t\nV1 a 0 PULSE(0)\n", 2, 8, "PULSE takes 2 to 8 values"),
    (
        "t\nV1 a 0 EXP(0 1)\n",
        2,
        8,
        "source function EXP of voltage source V1 is not supported",
    ),
    (
        "t\nV1 a 0 5 r=1\n",
        2,
        10,
        "'r=' applies to a PWL waveform only",
    ),
    (
        "t\n.tran 1m 10m x\n",
        2,
        14,
        "unknown parameter 'x' for .tran",
    ),
    ("t\n.tran 1m\n", 2, 10, "expected TSTOP for .tran"),
    ("t\n.tran\n", 2, 7, "expected TSTEP and TSTOP for .tran"),
    (
        "t\n.tran 1 2 3 4 5\n",
        2,
        15,
        "extra field '5' after .tran TMAX",
    ),
    ("t\n.ic a=1\n", 2, 5, "expected v(node)=value in .ic"),
    ("t\n.model D1 D(IS=1\n", 2, 12, "unclosed '(' in .model D1"),
    (
        "t\n.model D1 D(IS 1)\n",
        2,
        16,
        "expected '=' after 'IS' in .model D1",
    ),
    ("t\n.param a\n", 2, 10, "expected '=' after 'a' in .param"),
    ("t\nR1 a b {(1+2}\n", 2, 9, "unclosed '(' in expression"),
    ("t\nR1 a b {1+2\n", 2, 8, "unclosed '{'"),
    (
        "t\nC1 a b 1u ic=\n",
        2,
        15,
        "expected a value after 'ic=' for capacitor C1",
    ),
    (
        "t\nX1\n",
        2,
        4,
        "expected a subcircuit name for subcircuit call X1",
    ),
    (
        "t\n(R1 a b 1\n",
        2,
        1,
        "expected an element name or a dot card",
    ),
    ("t\nD1 a b\n", 2, 8, "expected a model name for diode D1"),
];

#[test]
fn malformed_decks_report_line_column_and_message() {
    let mut failures = Vec::new();
    for &(deck, line, col, fragment) in MALFORMED {
        let e = err(deck);
        let expected_line = deck.lines().nth(line - 1).unwrap_or_default();
        let good = e.message.contains(fragment)
            && (e.line, e.col) == (line, col)
            && e.file == "t.cir"
            && e.source_line == expected_line;
        if !good {
            failures.push(format!(
                "{deck:?}: expected {line}:{col} {fragment:?}, got\n{e}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn error_display_shows_the_line_and_a_caret() {
    let e = err("t\nR1 a b 1k zz\n");
    let shown = e.to_string();
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(
        lines[0],
        "t.cir:2:11: error: extra field 'zz' after resistor R1 value"
    );
    assert_eq!(lines[2], "2 | R1 a b 1k zz");
    assert_eq!(lines[3].find('^'), lines[2].find("zz"));
}

#[test]
fn empty_title_only_and_binary() {
    let e = err("");
    assert!(e.message.contains("empty deck"));
    assert!(err("  \n\n").message.contains("empty deck"));
    let p = ok("just a title");
    assert_eq!(p.deck.title, "just a title");
    assert!(p.deck.items.is_empty());

    let e = parse_bytes(b"title\nR1 a b 1k\nR2 a \xc3\x28 b\x00\n", "bin.cir").unwrap_err();
    assert_eq!((e.file.as_str(), e.line, e.col), ("bin.cir", 3, 10));
    assert!(e.message.contains("control character U+0000"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("garbage.cir");
    fs::write(
        &path,
        [0x7f, b'E', b'L', b'F', 0x02, 0x01, b'\n', 0xff, 0xfe, 0x00],
    )
    .unwrap();
    let e = parse_file(&path).unwrap_err();
    assert_eq!((e.line, e.col), (1, 1));
    assert!(e.message.contains("control character U+007F"));
}

#[test]
fn deeply_nested_expressions_fail_cleanly() {
    let deep = format!(
        "t\nR1 a b {{{}1{}}}\n",
        "(".repeat(50_000),
        ")".repeat(50_000)
    );
    let e = err(&deep);
    assert_eq!(e.line, 2);
    assert!(e.message.contains("nested too deeply"), "{}", e.message);
    let long_chain = format!("t\n.param x={{{}}}\n", vec!["1"; 50_000].join("+"));
    assert!(err(&long_chain).message.contains("nested too deeply"));
}

#[test]
fn a_million_element_lines_parse() {
    let count = 1_000_000;
    let mut text = String::with_capacity(count * 24);
    text.push_str("big deck\n");
    for i in 0..count {
        text.push_str(&format!("R{i} n{i} n{} 1k\n", i + 1));
    }
    let p = ok(&text);
    assert_eq!(p.deck.items.len(), count);
    match &p.deck.items[count - 1] {
        Item::Element(e) => {
            assert_eq!(e.name, format!("R{}", count - 1));
            assert_eq!(e.span.line as usize, count + 1);
        }
        i => panic!("{i:?}"),
    }
}

const VALID_DECK: &str = "valid deck\n* comment\n.param a=1k b={a*2}\nR1 in mid {a} ; x\nC1 mid 0 1u ic=0\nL1 mid out 1m\nD1 out 0 DM\n.model DM D(IS=1e-14 N=1)\nV1 in 0 PWL(0 0 1m 5\n+ 2m 0) r=0 td=1m\nI1 out 0 PULSE(0 1 0 1n 1n 1u 2u)\n.subckt s p q k=1\nR9 p q {k}\n.ends s\nX1 in out s k=2\n.tran 1u 10m UIC\n.options reltol=1e-4 method=gear\n.ic v(in)=0\n.end\n";

#[test]
fn the_valid_deck_used_by_the_fuzzer_parses() {
    let p = ok(VALID_DECK);
    assert_eq!(elements(&p).len(), 7);
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_bytes(&bytes, "fuzz.cir");
    }

    #[test]
    fn random_text_never_panics(text in "(\\PC|[(){}',=;+*$./\"\\n ])*") {
        let _ = parse_str(&text, "fuzz.cir");
    }

    #[test]
    fn mutated_valid_decks_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..3, "[ -~\\n]{0,4}"), 1..8)
    ) {
        let mut text = VALID_DECK.to_string();
        for (index, op, snippet) in edits {
            let at = index.index(text.len() + 1);
            let at = (0..=at).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
            match op {
                0 => text.insert_str(at, &snippet),
                1 => {
                    let end = (at + snippet.len()).min(text.len());
                    let end = (end..=text.len()).find(|&i| text.is_char_boundary(i)).unwrap_or(text.len());
                    text.replace_range(at..end, "");
                }
                _ => {
                    let end = (at + snippet.len()).min(text.len());
                    let end = (end..=text.len()).find(|&i| text.is_char_boundary(i)).unwrap_or(text.len());
                    text.replace_range(at..end, &snippet);
                }
            }
        }
        let _ = parse_str(&text, "fuzz.cir");
    }
}

/// Number forms whose meaning ngspice defines; cross-checked by running ngspice 39.3 when it is
/// installed (each resistor alone across a 1 V source: i(v) = -1/R).
const NGSPICE_NUMBERS: [&str; 12] = [
    "1MOhm", "2kOhm", "1MegOhm", "2.5mil", "10uF", "1k5", "3T", "1F", "4.7u", "-2.5", ".5e3", "7p",
];

#[test]
fn number_forms_match_ngspice() {
    let mut deck = String::from("numbers\n");
    for (k, text) in NGSPICE_NUMBERS.iter().enumerate() {
        deck.push_str(&format!("V{k} n{k} 0 1\nR{k} n{k} 0 {text}\n"));
    }
    let ours: Vec<f64> = elements(&ok(&deck))
        .iter()
        .filter_map(|e| match &e.kind {
            ElementKind::Resistor { value, .. } => Some(num(value)),
            _ => None,
        })
        .collect();
    assert_eq!(ours.len(), NGSPICE_NUMBERS.len());
    deck.push_str(".control\nop\n");
    for k in 0..NGSPICE_NUMBERS.len() {
        deck.push_str(&format!("print i(v{k})\n"));
    }
    deck.push_str(".endc\n.end\n");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("numbers.cir");
    fs::write(&path, &deck).unwrap();
    let Ok(out) = std::process::Command::new("ngspice")
        .arg("-n")
        .arg("-b")
        .arg(&path)
        .output()
    else {
        eprintln!("ngspice not installed: cross-check skipped");
        return;
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    for (k, text) in NGSPICE_NUMBERS.iter().enumerate() {
        let prefix = format!("i(v{k}) = ");
        let line = stdout
            .lines()
            .find_map(|l| l.trim().strip_prefix(prefix.as_str()));
        let current: f64 = match line.map(str::parse) {
            Some(Ok(i)) => i,
            _ => panic!("no i(v{k}) in ngspice output:\n{stdout}"),
        };
        let r = -1.0 / current;
        assert!(
            ((r - ours[k]) / ours[k]).abs() < 1e-5,
            "{text}: ngspice reads {r:e}, we read {:e}",
            ours[k]
        );
    }
}

fn voltage(pos: &str, neg: Option<&str>) -> Box<Expr> {
    Box::new(Expr::Voltage {
        pos: pos.into(),
        neg: neg.map(Into::into),
        span: Span::default(),
    })
}

fn kinds(text: &str) -> Vec<ElementKind> {
    elements(&ok(text)).iter().map(|e| e.kind.clone()).collect()
}

#[test]
fn behavioural_and_controlled_source_forms() {
    let k = kinds(
        "t\nB1 out 0 V = v(a, b)*2 + i(Vs)\nB2 x 0 I={abs(v(c))}\n+ + 1\nE1 o 0 c 0 2k\n\
         G1 o 0 VCCS c 0 gain=1m\nF1 o 0 Vs 3\nH1 o 0 Vs {r1}\nE2 o 0 VALUE={v(a)*2}\n\
         G2 o 0 cur = 'v(a)'\nE3 o 0 value v(a)\n",
    );
    let times = |a: Box<Expr>, b: Box<Expr>| Box::new(Expr::Binary(BinOp::Mul, a, b));
    let two = || Box::new(Expr::Number(2.0));
    assert_eq!(
        k[0],
        ElementKind::Behavioural {
            output: ControlledOutput::Voltage,
            nodes: ["out".into(), "0".into()],
            expr: Expr::Binary(
                BinOp::Add,
                times(voltage("a", Some("b")), two()),
                Box::new(Expr::Current {
                    source: "Vs".into(),
                    span: Span::default()
                })
            ),
        }
    );
    assert_eq!(
        k[1],
        ElementKind::Behavioural {
            output: ControlledOutput::Current,
            nodes: ["x".into(), "0".into()],
            expr: Expr::Binary(
                BinOp::Add,
                Box::new(Expr::Call {
                    name: "abs".into(),
                    args: vec![*voltage("c", None)],
                    span: Span::default()
                }),
                Box::new(Expr::Number(1.0))
            ),
        }
    );
    assert_eq!(
        k[2],
        ElementKind::VoltageControlled {
            output: ControlledOutput::Voltage,
            nodes: ["o".into(), "0".into()],
            control: ["c".into(), "0".into()],
            gain: n(2e3),
        }
    );
    assert_eq!(
        k[3],
        ElementKind::VoltageControlled {
            output: ControlledOutput::Current,
            nodes: ["o".into(), "0".into()],
            control: ["c".into(), "0".into()],
            gain: n(1e-3),
        }
    );
    assert_eq!(
        k[4],
        ElementKind::CurrentControlled {
            output: ControlledOutput::Current,
            nodes: ["o".into(), "0".into()],
            source: "Vs".into(),
            gain: n(3.0),
        }
    );
    assert_eq!(
        k[5],
        ElementKind::CurrentControlled {
            output: ControlledOutput::Voltage,
            nodes: ["o".into(), "0".into()],
            source: "Vs".into(),
            gain: Value::expr(Expr::Name("r1".into())),
        }
    );
    let value = |output, expr: Box<Expr>| ElementKind::Behavioural {
        output,
        nodes: ["o".into(), "0".into()],
        expr: *expr,
    };
    assert_eq!(
        k[6],
        value(ControlledOutput::Voltage, times(voltage("a", None), two()))
    );
    assert_eq!(k[7], value(ControlledOutput::Current, voltage("a", None)));
    assert_eq!(k[8], value(ControlledOutput::Voltage, voltage("a", None)));
}

#[test]
fn expression_spans_point_into_the_card() {
    let p = ok("t\nB1 out 0 V = 1 +\n+   abs(v(a))\n");
    let ElementKind::Behavioural { expr, .. } = &elements(&p)[0].kind else {
        panic!()
    };
    let Expr::Binary(_, _, call) = expr else {
        panic!("{expr:?}")
    };
    let Expr::Call { span, args, .. } = call.as_ref() else {
        panic!()
    };
    assert_eq!((span.line, span.col), (3, 5));
    let Expr::Voltage { span, .. } = &args[0] else {
        panic!()
    };
    assert_eq!((span.line, span.col), (3, 9));
}

#[test]
fn braces_in_behavioural_expressions_are_removed_as_ngspice_removes_them() {
    // ngspice 39.3 gives 8 for {2+3}*2 (golden/NGSPICE-FACTS.md §10).
    let p = ok("t\nB1 a 0 V={2+3}*2\n");
    let ElementKind::Behavioural { expr, .. } = &elements(&p)[0].kind else {
        panic!()
    };
    let two = || Box::new(Expr::Number(2.0));
    assert_eq!(
        expr,
        &Expr::Binary(
            BinOp::Add,
            two(),
            Box::new(Expr::Binary(BinOp::Mul, Box::new(Expr::Number(3.0)), two()))
        )
    );
    assert_eq!(p.warnings.len(), 1);
    assert!(
        p.warnings[0].message.contains("only delimit text"),
        "{}",
        p.warnings[0].message
    );
    assert_eq!(p.warnings[0].location.as_deref(), Some("t.cir:2:10"));
    for quiet in [
        "t\nB1 a 0 V={v(a)*2}\n",
        "t\nB5 2 0 V = V(1) < {Vlow} ? {Vlow} : V(1)\n",
        "t\nE1 a 0 VALUE = {v(a) + 1}\n",
    ] {
        assert!(ok(quiet).warnings.is_empty(), "{quiet}");
    }
}

const CONTROLLED_ERRORS: &[(&str, usize, usize, &str)] = &[
    (
        "t\nB1 a 0 v(a)\n",
        2,
        8,
        "expected V=expr or I=expr for behavioural source B1",
    ),
    (
        "t\nB1 a 0 V=\n",
        2,
        11,
        "expected an expression for behavioural source B1",
    ),
    ("t\nB1 a 0 V=(1+2\n", 2, 10, "unclosed '(' in expression"),
    ("t\nB1 a 0 V=1+2)\n", 2, 13, "unmatched ')'"),
    ("t\nB1 a 0 V=v(a) > 0 ? 2\n", 2, 19, "'?' without ':'"),
    ("t\nB1 a 0 V=1 +\n+ sqrt(2\n", 3, 7, "unclosed '('"),
    (
        "t\nB1 a 0 V=min(1)\n",
        2,
        10,
        "function 'min' with one argument is not supported",
    ),
    (
        "t\nB1 a 0 V=idt(v(a))\n",
        2,
        10,
        "function 'idt' is not supported",
    ),
    (
        "t\nB1 a 0 V=v(a) tc1=1\n",
        2,
        15,
        "instance parameter 'tc1=' of behavioural source B1 is not supported",
    ),
    (
        "t\nE1 a 0 b\n",
        2,
        10,
        "expected control node nc- for voltage-controlled voltage source E1",
    ),
    (
        "t\nE1 a 0 b 0\n",
        2,
        12,
        "expected gain for voltage-controlled voltage source E1",
    ),
    (
        "t\nG1 a 0\n",
        2,
        8,
        "expected control node nc+ for voltage-controlled current source G1",
    ),
    (
        "t\nF1 a 0\n",
        2,
        8,
        "expected a controlling source name for current-controlled current source F1",
    ),
    (
        "t\nH1 a 0 V1\n",
        2,
        11,
        "expected transresistance for current-controlled voltage source H1",
    ),
    (
        "t\nE1 a 0 POLY(1) b 0 1 2\n",
        2,
        8,
        "the POLY form of voltage-controlled voltage source E1 is not supported",
    ),
    (
        "t\nG1 a 0 TABLE {v(1)} = (0,0) (1,1)\n",
        2,
        8,
        "the TABLE form of voltage-controlled current source G1 is not supported",
    ),
    ("t\nE1 a 0 LAPLACE {v(1)} {1/s}\n", 2, 8, "the LAPLACE form"),
    (
        "t\nG1 a 0 nand(2) b 0 c 0 (1, 0) (2, 1)\n",
        2,
        8,
        "the NAND form of voltage-controlled current source G1 is not supported",
    ),
    (
        "t\nE1 a 0 xor(2) b 0 c 0 (1, 0) (2, 1)\n",
        2,
        8,
        "the XOR form of voltage-controlled voltage source E1 is not supported",
    ),
    (
        "t\nE1 a 0 and(2) b 0 c (1, 0) (2, 1)\n",
        2,
        21,
        "expected pairs of input nodes",
    ),
    (
        "t\nE1 a 0 or(2) b 0 c 0 (1, 0) (2, 1) (3, 2)\n",
        2,
        36,
        "takes exactly two points (x0, y0) (x1, y1), as ngspice; found a third",
    ),
    (
        "t\nE1 a 0 nor(2) b 0 c 0 (1, 0) (2 1)\n",
        2,
        33,
        "expected ',' between x and y of a gate point",
    ),
    (
        "t\nF1 a 0 POLY(1) V1 0 1\n",
        2,
        8,
        "the POLY form of current-controlled",
    ),
    (
        "t\nE1 a 0 b 0 2 3\n",
        2,
        14,
        "polynomial coefficient lists (POLY) are not supported",
    ),
    (
        "t\nG1 a 0 b 0 1 m=2\n",
        2,
        14,
        "unknown parameter 'm' for voltage-controlled current source G1",
    ),
];

#[test]
fn controlled_source_errors_report_line_column_and_message() {
    let mut failures = Vec::new();
    for &(deck, line, col, fragment) in CONTROLLED_ERRORS {
        let got = parse_str(deck, "t.cir")
            .map(|_| ())
            .map_err(|e| ((e.line, e.col), e.message));
        match got {
            Err((at, message)) if message.contains(fragment) && at == (line, col) => {}
            other => failures.push(format!(
                "{deck:?}: expected {line}:{col} {fragment:?}, got {other:?}"
            )),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A deck with every controlled and behavioural form, for the round trip.
const CONTROLLED_DECK: &str = "controlled sources\n\
    .param k=2 r0=1k\n\
    V1 a 0 DC 1\n\
    Vs s 0 0\n\
    B1 b 0 V=v(a)^2 - -2**k + (v(a) > 0.5 ? tanh(v(a,s)) : min(i(Vs), pwl(time, 0,0, 1m,1)))\n\
    B2 c 0 I={!v(a) || v(b) >= 1 && u(time-1m) != 0} * r0\n\
    B3 d 0 V=pwr(v(a), 3) + pow(-v(a), 0.5) + ternary_fcn(v(a) <= 0, 1, 2) + uramp(-time)\n\
    E1 e 0 a 0 {k*2}\n\
    G1 f 0 a s 1m\n\
    F1 g 0 Vs -3\n\
    H1 h 0 Vs {r0}\n\
    E2 i 0 VALUE={v(a)*2 + temper}\n\
    G2 j 0 cur='exp(-v(a))/r0'\n";

#[test]
fn controlled_sources_round_trip_through_emit() {
    let first = ok(CONTROLLED_DECK);
    let text = first.deck.to_string();
    let second = ok(&text);
    assert_eq!(first.deck, second.deck, "{text}");
    assert_eq!(elements(&second).len(), 11);
}

/// Behavioural expressions as text, from the whole grammar.
fn behavioural_text() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("v(a)".to_string()),
        Just("V(x1.n2, 0)".to_string()),
        Just("i(Vs)".to_string()),
        Just("time".to_string()),
        Just("k".to_string()),
        (0.0f64..1e4).prop_map(|c| format!("{c}")),
        Just("2.5meg".to_string()),
    ];
    leaf.prop_recursive(4, 24, 3, |inner| {
        let ops = prop::sample::select(vec![
            "+", "-", "*", "/", "^", "**", "==", "!=", "<>", "<", "<=", ">", ">=", "&&", "||",
        ]);
        let funcs = prop::sample::select(vec!["abs", "sqrt", "exp", "ln", "sin", "u", "floor"]);
        prop_oneof![
            (inner.clone(), ops, inner.clone()).prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            (prop::sample::select(vec!["-", "!", "+"]), inner.clone())
                .prop_map(|(op, a)| format!("{op}{a}")),
            inner.clone().prop_map(|a| format!("({a})")),
            (funcs, inner.clone()).prop_map(|(f, a)| format!("{f}({a})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("max({a}, {b})")),
            (inner.clone(), inner.clone(), inner.clone())
                .prop_map(|(c, a, b)| format!("{c} ? {a} : {b}")),
            inner.prop_map(|a| format!("pwl({a}, 0, 1, 2, 3)")),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn generated_controlled_cards_round_trip(
        expr in behavioural_text(),
        letter in prop::sample::select(vec!["B1 o 0 V=", "B2 o 0 I=", "E1 o 0 VALUE=", "G1 o 0 value "]),
        gain in 0.0f64..1e3,
    ) {
        let deck = format!(
            "t\n{letter}{expr}\nE2 a 0 b c {gain}\nF1 a 0 Vs {{k*{gain}}}\n"
        );
        let first = ok(&deck);
        let again = ok(&first.deck.to_string());
        prop_assert_eq!(&first.deck, &again.deck);
    }
}
