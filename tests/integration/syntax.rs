//! The ngspice syntax forms of issue-level compatibility, each checked against what ngspice
//! 39.3 makes of it (measured: golden/NGSPICE-FACTS.md §11): source keyword and SPICE2 forms,
//! R/C instance parameters, resistor models, negative resistances, `.func`, `.lib` sections,
//! `.if` blocks, `.global`, `.temp`, and the one-line refusals of unsupported features.

use super::support::resistance;
use hemospice::circuit::elaborate::elaborate;
use hemospice::circuit::Circuit;
use hemospice::parse::{parse_bytes, parse_file, parse_str};
use std::fs;

fn circuit(text: &str) -> Circuit {
    let parsed = parse_str(text, "deck.cir").unwrap_or_else(|e| panic!("{e}"));
    elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}")).0
}

/// The first error message, parse or elaboration.
fn refusal(text: &str) -> String {
    match parse_str(text, "deck.cir") {
        Err(e) => e.to_string(),
        Ok(p) => match elaborate(&p.deck) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {text}"),
        },
    }
}

fn dc(c: &Circuit, name: &str) -> f64 {
    c.vsources
        .iter()
        .chain(&c.isources)
        .find(|s| s.name == name)
        .map(|s| s.dc)
        .unwrap_or_else(|| panic!("no source {name}"))
}

#[test]
fn source_keyword_and_spice2_forms_give_ngspice_dc_values() {
    let c = circuit(
        "t\nV1 a 0 DC=1.5 AC=1\nV2 b 0 dc = 0.25 ac 1 0 DISTOF1 0.1 DISTOF2 0\n\
         V3 c 0 0.5V (PULSE 1 -1 1n 1p 1p 20n 40n) (AC 1v)\nV4 d 0 DC PWL(0 3 10 10)\n\
         I1 0 e dc=-1mA\nV5 f 0 dc 0 sine(0 1 1k)\nV6 g 0 PWL (0 0) (1 2) (2 2)\n\
         R1 a 0 1\nR2 b 0 1\nR3 c 0 1\nR4 d 0 1\nR5 e 0 1\nR6 f 0 1\nR7 g 0 1\n",
    );
    assert_eq!(dc(&c, "v1"), 1.5);
    assert_eq!(dc(&c, "v2"), 0.25);
    assert_eq!(dc(&c, "v3"), 0.5);
    assert_eq!(dc(&c, "v4"), 0.0, "DC with no value is DC 0 in ngspice");
    assert_eq!(dc(&c, "i1"), -1e-3);
    for name in ["v3", "v4", "v5", "v6"] {
        let s = c.vsources.iter().find(|s| s.name == name).unwrap();
        assert!(s.waveform.is_some(), "{name} has no waveform");
    }
}

#[test]
fn micro_sign_latin1_and_dos_eof() {
    let c = circuit("t\nV1 a 0 2µ\nR1 a 0 1k\nC1 a 0 2µF\n");
    assert_eq!(dc(&c, "v1"), 2e-6);
    assert_eq!(c.capacitors[0].capacitance, 2e-6);
    let p = parse_bytes(
        b"t\n* caf\xe9\nV1 a 0 2\xb5 ; \xe9\nR1 a 0 1k\x1a\n\x1a",
        "l1.cir",
    )
    .unwrap();
    let c = elaborate(&p.deck).unwrap().0;
    assert_eq!(dc(&c, "v1"), 2e-6);
    assert_eq!(resistance(&c, "r1"), 1e3);
}

#[test]
fn r_and_c_instance_parameters() {
    let c = circuit(
        "t\n.model rmod r (r=3k tc1=0.1)\n.model myres res(resistance=2k)\n.param rval=4k\n\
         V1 a 0 1\nR1 a 0 2k m=2 tc1=0.001 tc2=1e-5\nR2 a 0 1k TC=0.01 temp=27 dtemp=0\n\
         R3 a 0 rmod 1k\nR4 a 0 rmod\nR5 a 0 myres noisy=0 ac=5k\nR6 a 0 rval\n\
         R7 a 0 -500\nC1 a 0 1u m=3 ic=0.5\n",
    );
    assert_eq!(resistance(&c, "r1"), 1e3);
    assert_eq!(resistance(&c, "r2"), 1e3);
    assert_eq!(resistance(&c, "r3"), 1e3);
    assert_eq!(resistance(&c, "r4"), 3e3);
    assert_eq!(resistance(&c, "r5"), 2e3);
    assert_eq!(resistance(&c, "r6"), 4e3);
    assert_eq!(resistance(&c, "r7"), -500.0);
    assert!((c.capacitors[0].capacitance - 3e-6).abs() < 1e-18);
    assert_eq!(c.capacitors[0].ic, Some(0.5));
}

#[test]
fn other_temperatures_are_refused_as_unsupported() {
    for (deck, expected) in [
        ("t\nR1 a 0 1k temp=50\nV1 a 0 1\n", "temp= of resistor R1"),
        ("t\nR1 a 0 1k dtemp=1\nV1 a 0 1\n", "dtemp= of resistor R1"),
        ("t\n.temp 127\nR1 a 0 1k\nV1 a 0 1\n", ".temp 127"),
        (
            "t\n.options temp=50\nR1 a 0 1k\nV1 a 0 1\n",
            ".options temp=50",
        ),
        (
            "t\n.options tnom=25\nR1 a 0 1k\nV1 a 0 1\n",
            ".options tnom=25",
        ),
        ("t\n.model rm r(rsh=10)\nR1 a 0 rm\nV1 a 0 1\n", "geometry"),
    ] {
        let e = refusal(deck);
        assert!(
            e.contains(expected) && e.contains("is not supported"),
            "{e}"
        );
    }
    circuit("t\n.temp 27\nR1 a 0 1k\nV1 a 0 1\n");
    circuit("t\n.options temp=27 tnom=27\nR1 a 0 1k\nV1 a 0 1\n");
}

#[test]
fn func_global_and_conditionals() {
    let c = circuit(
        "t\n.func twice(x) {2*x}\n.func quad(y) = 'twice(twice(y))'\n.param select = 3 sel2=2\n\
         .global vdd\n.subckt pull n\nRp n vdd {quad(250)}\n.ends\n\
         V1 vdd 0 1\nX1 m pull\nRm m 0 1k\n\
         .if (select == 1)\nRs m 0 1\n.elseif (select = 3)\n\
         .if (sel2 == 1)\nRs m 0 2\n.else\nRs m 0 {max(3, sqrt(16))}\n.endif\n\
         .else\nRs m 0 5\n.endif\n",
    );
    assert_eq!(resistance(&c, "r.x1.rp"), 1e3);
    assert_eq!(resistance(&c, "rs"), 4.0);
    let rp = c.resistors.iter().find(|r| r.name == "r.x1.rp").unwrap();
    let vdd = c.nodes.iter().position(|n| n == "vdd");
    assert!(
        vdd.is_some() && rp.nodes.contains(&vdd),
        "{:?} {:?}",
        rp.nodes,
        c.nodes
    );
    for (deck, expected) in [
        (
            "t\n.func f(x) {f(x)}\nR1 a 0 {f(1)}\nV1 a 0 1\n",
            "calls itself",
        ),
        (
            "t\n.func f(x) {x}\nR1 a 0 {f(1, 2)}\nV1 a 0 1\n",
            "takes 1 argument",
        ),
        ("t\n.if (1)\nR1 a 0 1\nV1 a 0 1\n", "missing .endif"),
        ("t\n.else\nR1 a 0 1\n", ".else without a matching .if"),
        (
            "t\n.if (nope)\nR1 a 0 1\n.endif\nV1 a 0 1\n",
            "unknown parameter nope",
        ),
    ] {
        let e = refusal(deck);
        assert!(e.contains(expected), "{e}");
    }
}

#[test]
fn library_sections_are_read_by_name() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("m.lib"),
        "* library\n.lib A\nRa x 0 1k\n.endl A\n.LIB b\n.lib 'm.lib' a\nRb x 0 2k\n.ENDL\n",
    )
    .unwrap();
    let deck = dir.path().join("deck.cir");
    fs::write(
        &deck,
        "t\nV1 x 0 1\n.lib 'm.lib' B\n.lib skipped\nRz x 0 9\n.endl\n",
    )
    .unwrap();
    let c = elaborate(&parse_file(&deck).unwrap().deck).unwrap().0;
    let mut names: Vec<_> = c.resistors.iter().map(|r| r.name.as_str()).collect();
    names.sort();
    assert_eq!(names, ["ra", "rb"]);
    fs::write(&deck, "t\nV1 x 0 1\n.lib 'm.lib' c\n").unwrap();
    let e = parse_file(&deck).unwrap_err();
    assert!(e.message.contains("no section c"), "{e}");
    assert_eq!((e.line, e.col), (3, 6));
}

#[test]
fn unsupported_features_are_refused_in_one_line_naming_them() {
    for (deck, expected) in [
        (
            "t\nR1 a 0 1\nV1 a 0 1\n.pz a 0 a 0 vol pz\n",
            ".pz analysis is not supported",
        ),
        (
            "t\nR1 a 0 1\nV1 a 0 1\n.noise v(a) v1 dec 10 1 1k\n",
            ".noise analysis is not supported",
        ),
        (
            "t\nR1 a 0 1\nV1 a 0 1\n.sp lin 10 1 10\n",
            ".sp analysis is not supported",
        ),
        (
            "t\nV1 a 0 1\nR1 a 0 {v(a)}\n",
            "a behavioural resistor) is not supported",
        ),
        ("t\nQ1 c b e qmod\n", "BJT element Q1 is not supported"),
        ("t\nM1 d g s b nmod\n", "MOSFET element M1 is not supported"),
        ("t\nJ1 d g s jmod\n", "JFET element J1 is not supported"),
        ("t\nZ1 d g s zmod\n", "MESFET element Z1 is not supported"),
        (
            "t\nR1 a 0 1\na1 a 0 nand1\n.model nand1 d_nand\n",
            "code model d_nand is not supported",
        ),
        (
            "t\nV1 a 0 EXP(0 1)\n",
            "source function EXP of voltage source V1 is not supported",
        ),
    ] {
        let e = refusal(deck);
        assert!(e.contains(expected), "{e}");
        assert_eq!(
            e.lines().next().map(|l| l.contains(expected)),
            Some(true),
            "{e}"
        );
    }
}
