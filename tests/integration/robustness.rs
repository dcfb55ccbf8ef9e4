//! Robustness, through the real `hemospice` binary where the user would meet it:
//! the error catalogue (every bad-deck class → exit code, message, file:line:col and caret),
//! simulation faults that keep their data (timestep too small, Ctrl-C), near-ideal valves in
//! the arterial deck, size and nesting limits, and a bounded fuzz-style property test over
//! parse → elaborate → simulate.

use hemospice::arterial::{build_deck, ArterialOptions, ValveKind};
use hemospice::error::Error;
use hemospice::output::{read_rawfile, OutputSink, Variable};
use proptest::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hemospice");

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Run the binary in `dir` with `args`.
fn hemospice(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hemospice")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `hemospice check deck.cir` on `bytes`: (exit code, stderr). A death by signal fails here.
fn check(bytes: &[u8]) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "deck.cir", bytes);
    let out = hemospice(dir.path(), &["check", "deck.cir"]);
    let code = out
        .status
        .code()
        .unwrap_or_else(|| panic!("killed by a signal: {:?}\n{}", out.status, stderr(&out)));
    (code, stderr(&out))
}

/// One catalogue entry: a deck, the message fragments its error must contain and, for parse
/// errors, the (line, col) the diagnostic must point at (with the caret under that column).
struct Case {
    name: &'static str,
    deck: &'static str,
    expect: &'static [&'static str],
    caret: Option<(usize, usize)>,
    /// Elaboration errors without a caret still name the card's line.
    line: Option<usize>,
}

const fn parse_case(
    name: &'static str,
    deck: &'static str,
    expect: &'static [&'static str],
    line: usize,
    col: usize,
) -> Case {
    Case {
        name,
        deck,
        expect,
        caret: Some((line, col)),
        line: Some(line),
    }
}

const fn elab_case(
    name: &'static str,
    deck: &'static str,
    expect: &'static [&'static str],
    line: usize,
) -> Case {
    Case {
        name,
        deck,
        expect,
        caret: None,
        line: Some(line),
    }
}

const CATALOGUE: &[Case] = &[
    parse_case(
        "unknown element letter",
        "t\nR1 1 0 1k\nQ1 1 2 3 mod\n.end\n",
        &["BJT element Q1 is not supported"],
        3,
        1,
    ),
    parse_case(
        "missing value",
        "t\nR1 1 0\n.end\n",
        &["expected a value for resistor R1"],
        2,
        8,
    ),
    parse_case(
        "missing node",
        "t\nV1 1\n.end\n",
        &["expected node n- for voltage source V1"],
        2,
        6,
    ),
    parse_case(
        "extra field",
        "t\nR1 1 0 1k 2k 3k\n.end\n",
        &["extra field '2k'", "R1"],
        2,
        11,
    ),
    elab_case(
        "a word that is no parameter or model as a resistor value",
        "t\nR1 1 0 abc\n.end\n",
        &["resistor r1: abc is neither a .param nor a resistor model"],
        2,
    ),
    elab_case(
        "suffix with no digits",
        "t\nR1 1 0 k\n.end\n",
        &["resistor r1: k is neither a .param nor a resistor model"],
        2,
    ),
    parse_case(
        "number overflow",
        "t\nR1 1 0 1e999\n.end\n",
        &["'1e999' is out of range"],
        2,
        8,
    ),
    elab_case(
        "duplicate element name (case-insensitive)",
        "t\nV1 1 0 1\nR1 1 0 1k\nr1 1 0 2k\n.end\n",
        &["duplicate element name r1", "first defined at deck.cir:3:1"],
        4,
    ),
    elab_case(
        "unknown model",
        "t\nV1 1 0 1\nD1 1 0 nomodel\n.end\n",
        &["diode d1", "unknown model nomodel"],
        3,
    ),
    elab_case(
        "unknown subcircuit",
        "t\nV1 1 0 1\nX1 1 0 nosub\n.end\n",
        &["instance x1", "unknown subckt nosub"],
        3,
    ),
    elab_case(
        "unknown parameter",
        "t\nV1 1 0 1\nR1 1 0 {rr}\n.end\n",
        &["resistor r1: rr is neither a .param nor a resistor model"],
        3,
    ),
    elab_case(
        "recursive parameters",
        "t\n.param a={b} b={a}\nV1 1 0 1\nR1 1 0 {a}\n.end\n",
        &["parameter a", "itself", "a -> b -> a"],
        2,
    ),
    elab_case(
        "division by zero in a parameter expression",
        "t\nV1 1 0 1\nR1 1 0 {1/0}\n.end\n",
        &["division by zero", "resistor r1"],
        3,
    ),
    parse_case(
        "unclosed parenthesis in PWL",
        "t\nV1 1 0 PWL(0 0 1m 1\nR1 1 0 1k\n.end\n",
        &["unclosed '('", "PWL", "V1"],
        2,
        11,
    ),
    parse_case(
        "unclosed parenthesis in .model",
        "t\nV1 1 0 1\nD1 1 0 dm\n.model dm D(IS=1e-14 N=1\n.end\n",
        &["unclosed '('", ".model dm"],
        4,
        12,
    ),
    parse_case(
        "PWL with an odd count",
        "t\nV1 1 0 PWL(0 0 1m)\nR1 1 0 1k\n.tran 1u 1m\n.end\n",
        &["even number of values", "got 3", "V1"],
        2,
        8,
    ),
    elab_case(
        "PWL times going backwards",
        "t\nV1 1 0 PWL(0 0 2m 1 1m 0)\nR1 1 0 1k\n.tran 1u 1m\n.end\n",
        &["voltage source v1", "must not decrease", "point 3"],
        2,
    ),
    elab_case(
        "PWL r= not one of its time points",
        "t\nV1 1 0 PWL(0 0 1m 1 2m 0) r=0.5m\nR1 1 0 1k\n.tran 1u 1m\n.end\n",
        &["voltage source v1", "r = 0.0005", "one of the time points"],
        2,
    ),
    parse_case(
        ".tran without values",
        "t\nV1 1 0 1\nR1 1 0 1k\n.tran\n.end\n",
        &["expected TSTEP and TSTOP for .tran"],
        4,
        7,
    ),
    elab_case(
        ".tran zero step",
        "t\nV1 1 0 1\nR1 1 0 1k\n.tran 0 1m\n.end\n",
        &[".tran TSTEP must be positive", "got 0"],
        4,
    ),
    elab_case(
        ".tran negative stop",
        "t\nV1 1 0 1\nR1 1 0 1k\n.tran 1u -1m\n.end\n",
        &[".tran TSTOP must be positive", "-0.001"],
        4,
    ),
    elab_case(
        ".tran start after stop",
        "t\nV1 1 0 1\nR1 1 0 1k\n.tran 1u 1m 2m\n.end\n",
        &["TSTART", "less than TSTOP"],
        4,
    ),
    elab_case(
        "invalid model parameter value",
        "t\nV1 1 0 1\nD1 1 0 dm\n.model dm D(IS=-1)\n.end\n",
        &["model dm", "is", "must be > 0"],
        4,
    ),
    elab_case(
        "invalid sidiode parameter value",
        "t\nV1 1 0 1\nA1 1 0 sv\n.model sv sidiode(ron=-1 roff=1e6)\n.end\n",
        &["model sv", "ron=-1", "must be >="],
        4,
    ),
    parse_case(
        ".include of a missing file",
        "t\n.include nothere.cir\nV1 1 0 1\nR1 1 0 1k\n.end\n",
        &["cannot read include file 'nothere.cir'"],
        2,
        10,
    ),
    parse_case(
        "unterminated .subckt",
        "t\n.subckt foo a b\nR1 a b 1k\nV1 1 0 1\nR1 1 0 1k\n.end\n",
        &["unterminated .subckt foo", "missing .ends"],
        2,
        1,
    ),
    elab_case(
        ".ic on a node that does not exist",
        "t\nV1 1 0 1\nR1 1 0 1k\n.ic v(zz)=1\n.tran 1u 1m\n.end\n",
        &[".ic", "unknown node zz"],
        4,
    ),
    elab_case(
        "voltage-source loop",
        "t\nV1 1 0 1\nV2 1 0 2\nR1 1 0 1k\n.end\n",
        &["loop of voltage sources", "v1", "v2"],
        3,
    ),
    elab_case(
        "inductor/source loop",
        "t\nV1 1 0 1\nL1 1 0 1m\nR1 1 0 1k\n.end\n",
        &["loop of voltage sources and/or inductors", "v1", "l1"],
        3,
    ),
    elab_case(
        "zero resistance",
        "t\nV1 1 0 1\nR1 1 0 0\n.end\n",
        &["resistor r1 has resistance 0"],
        3,
    ),
    elab_case(
        "zero capacitance",
        "t\nV1 1 0 1\nR1 1 0 1k\nC1 1 0 0\n.end\n",
        &["capacitor c1 has capacitance 0"],
        4,
    ),
    elab_case(
        "negative inductance",
        "t\nV1 1 0 1\nR1 1 0 1k\nL1 1 2 -1m\nR2 2 0 1\n.end\n",
        &["inductor l1 has negative inductance"],
        4,
    ),
    elab_case(
        "subckt that instantiates itself",
        "t\n.subckt a p q\nX1 p q a\n.ends\nV1 1 0 1\nX1 1 0 a\n.end\n",
        &["instantiates itself", "a -> a"],
        3,
    ),
    elab_case(
        "instance with the wrong number of nodes",
        "t\n.subckt a p q\nR1 p q 1k\n.ends\nV1 1 0 1\nX1 1 a\n.end\n",
        &["instance x1", "connects 1 nodes", "2 ports"],
        6,
    ),
    Case {
        name: "i() of a source that is not in the circuit",
        deck: "t\nV1 a 0 1\nR1 a 0 1k\nB1 b 0 V=i(vx)\nR2 b 0 1k\n.end\n",
        expect: &[
            "deck.cir:4:10: error: ",
            "b1",
            "current of vx",
            "not in the circuit",
        ],
        caret: None,
        line: None,
    },
    Case {
        name: "i() of an element without a branch current",
        deck: "t\nV1 a 0 1\nR1 a 0 1k\nB1 b 0 V=i(r1)\nR2 b 0 1k\n.end\n",
        expect: &[
            "deck.cir:4:10: error: ",
            "b1",
            "resistor r1",
            "no branch current",
        ],
        caret: None,
        line: None,
    },
    elab_case(
        "F controlled by an element without a branch current",
        "t\nV1 a 0 1\nR1 a 0 1k\nF1 b 0 R1 2\nR2 b 0 1k\n.end\n",
        &["f1", "resistor r1", "no branch current"],
        4,
    ),
    elab_case(
        "H controlled by a source that is not in the circuit",
        "t\nV1 a 0 1\nR1 a 0 1k\nH1 b 0 Vnone 2\nR2 b 0 1k\n.end\n",
        &["h1", "current of vnone", "not in the circuit"],
        4,
    ),
    Case {
        name: "v() of a node that is not in the circuit",
        deck: "t\nV1 a 0 1\nR1 a 0 1k\nB1 b 0 V=v(zz)\nR2 b 0 1k\n.end\n",
        expect: &[
            "deck.cir:4:10: error: ",
            "b1",
            "node zz",
            "not in the circuit",
        ],
        caret: None,
        line: None,
    },
    elab_case(
        "E source in a loop with a V source",
        "t\nV1 a 0 1\nE1 a 0 b 0 2\nR2 b 0 1k\nR1 a 0 1k\n.end\n",
        &["loop of voltage sources", "v1", "e1"],
        3,
    ),
    elab_case(
        "H and B V= sources in a loop with a V source",
        "t\nV1 a 0 1\nH1 a b V1 2\nB1 b 0 V=1\nR1 a 0 1k\n.end\n",
        &["loop of voltage sources", "h1", "v1", "b1"],
        4,
    ),
    parse_case("empty deck", "", &["empty deck"], 1, 1),
    Case {
        name: "title only",
        deck: "just a title\n",
        expect: &["deck has no elements"],
        caret: None,
        line: None,
    },
];

#[test]
fn every_catalogued_bad_deck_exits_2_with_a_located_message() {
    let mut failures = String::new();
    for case in CATALOGUE {
        let (code, err) = check(case.deck.as_bytes());
        let mut problems = Vec::new();
        if code != 2 {
            problems.push(format!("exit {code}, want 2"));
        }
        for fragment in case.expect {
            if !err.contains(fragment) {
                problems.push(format!("missing {fragment:?}"));
            }
        }
        if let Some(line) = case.line {
            let col = case.caret.map_or(1, |(_, c)| c);
            let at = format!("deck.cir:{line}:{col}: error: ");
            if !err.contains(&at) {
                problems.push(format!("missing location {at:?}"));
            }
        }
        if let Some((line, col)) = case.caret {
            let source = case.deck.lines().nth(line - 1).unwrap_or("");
            if !source.is_empty() {
                if !err.contains(&format!("{line} | {source}")) {
                    problems.push("source line not shown".into());
                }
                // The caret is under the reported column, also past the end of the line
                // (where a missing field would go).
                let lead = col - 1;
                let caret = format!("| {}^", " ".repeat(lead));
                if !err.lines().any(|l| l.trim_start().starts_with(&caret)) {
                    problems.push(format!("no caret under column {col}"));
                }
            }
        }
        if !problems.is_empty() {
            let _ = writeln!(failures, "{}: {}\n{err}", case.name, problems.join("; "));
        }
    }
    assert!(failures.is_empty(), "{failures}");
}

#[test]
fn latin1_text_and_a_dos_eof_byte_are_read_as_ngspice_reads_them() {
    let (code, err) = check(b"title\n* caf\xe9 \xb0C\nV1 1 0 2\xb5 ; \xe9t\xe9\nR1 1 0 1k\n\x1a");
    assert_eq!(code, 0, "{err}");
    let (code, err) = check(b"title\n* caf\xe9\nR1 1 0 1k\nR2 1 0 1k\x85\n");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("deck.cir:4:10: error: control character U+0085"),
        "{err}"
    );
}

#[test]
fn binary_garbage_is_rejected_not_crashed_on() {
    // A PNG signature, NULs and a deterministic pseudo-random tail.
    let mut bytes = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR".to_vec();
    let mut x: u32 = 0x1234_5678;
    for _ in 0..4096 {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        bytes.push(x as u8);
    }
    let (code, err) = check(&bytes);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("deck.cir:1:"), "{err}");
    assert!(err.contains("control character"), "{err}");
}

#[test]
fn control_characters_are_located_and_not_echoed() {
    // A NUL inside a word would otherwise become part of a node name or number.
    let (code, err) = check(b"title\nR1 a\0\0b 0 1k\n.tran 1u 1m\n");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("deck.cir:2:5: error: control character U+0000"),
        "{err}"
    );
    assert!(
        !err.contains('\0'),
        "the source line is shown without its NULs: {err:?}"
    );
    // Tabs, CRLF line ends and form feeds are text.
    let (code, err) = check(b"title\r\n\tR1 a 0 1k\x0c\r\n.tran 1u 1m\r\n");
    assert_eq!(code, 0, "{err}");
}

#[test]
fn letters_after_a_number_that_are_no_unit_are_reported() {
    let (code, err) =
        check(b"t\nR1 a 0 1x\nR2 a 0 1kq\nC1 a 0 10uF\nR3 a 0 2kOhm\nV1 a 0 1V\n.tran 1us 1ms\n");
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("deck.cir:2:8: warning: '1x' is read as 1e0: 'x'"),
        "{err}"
    );
    assert!(err.contains("'1kq' is read as 1e3: 'q'"), "{err}");
    assert_eq!(
        err.matches("warning").count(),
        2,
        "units are not reported: {err}"
    );
}

#[test]
fn a_tran_of_absurdly_many_steps_is_warned_about() {
    let (code, err) = check(b"t\nR1 a 0 1k\nV1 a 0 SIN(0 1 1k)\n.tran 10u 1t\n");
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("takes at least 1.0e17 steps"), "{err}");
}

#[test]
fn nodes_without_a_dc_path_are_named_in_a_warning() {
    let deck = "t\nV1 1 0 1\nR1 1 0 1k\nC1 2 3 1u\nR2 2 3 1k\n.tran 1u 1m\n.end\n";
    let (code, err) = check(deck.as_bytes());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: 2 node(s) have no DC path to ground"),
        "{err}"
    );
    assert!(err.contains(": 2, 3;"), "{err}");
    assert!(err.contains("GMIN"), "{err}");
}

#[test]
fn unsupported_model_parameter_is_a_warning_naming_it() {
    let deck = "t\nV1 1 0 1\nD1 1 0 dm\n.model dm D(FOO=1)\n.end\n";
    let (code, err) = check(deck.as_bytes());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("deck.cir:4:1: warning: model dm: parameter foo"),
        "{err}"
    );
}

/// Deck text for `levels` nested subckts, each instantiating the previous one `fanout` times;
/// level 0 holds one resistor.
fn nested_deck(levels: usize, fanout: usize) -> String {
    let mut s = String::from("nested\nV1 1 0 1\n.subckt s0 a b\nR1 a b 1k\n.ends\n");
    for k in 1..levels {
        let _ = writeln!(s, ".subckt s{k} a b");
        for j in 0..fanout {
            let _ = writeln!(s, "X{j} a b s{}", k - 1);
        }
        if fanout == 1 {
            let _ = writeln!(s, "R1 a b 1k");
        }
        s.push_str(".ends\n");
    }
    let _ = writeln!(s, "X1 1 0 s{}\n.end", levels - 1);
    s
}

#[test]
fn one_hundred_nested_subckt_levels_elaborate() {
    let (code, err) = check(nested_deck(100, 1).as_bytes());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn nesting_beyond_the_limit_is_an_error_not_a_stack_overflow() {
    let (code, err) = check(nested_deck(5000, 1).as_bytes());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("subckt nesting deeper than 100 levels"),
        "{err}"
    );
}

#[test]
fn exponential_subckt_expansion_is_refused() {
    // 10 levels × 10 instances each would be 10⁹ resistors.
    let (code, err) = check(nested_deck(10, 10).as_bytes());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("expands to more than 5000000 elements"),
        "{err}"
    );
}

#[test]
fn crafted_nesting_in_expressions_and_parentheses_exits_2() {
    let depth = 200_000;
    let decks = [
        format!(
            "p\nR1 1 0 {{{}1{}}}\n.end\n",
            "(".repeat(depth),
            ")".repeat(depth)
        ),
        format!("p\nR1 1 0 {{{}1}}\n.end\n", "-".repeat(depth)),
        format!("p\nR1 1 0 {{{}}}\n.end\n", vec!["1"; depth].join("+")),
        format!("p\nR1 1 0 {{{}}}\n.end\n", vec!["2"; depth].join("**")),
        format!("p\nV1 1 0 PWL{}\n.end\n", "(".repeat(depth)),
        format!("p\n.model d D{}\n.end\n", "(".repeat(depth)),
    ];
    for deck in &decks {
        let (code, err) = check(deck.as_bytes());
        assert_eq!(code, 2, "{}", &err[..err.len().min(400)]);
        assert!(
            err.contains("deck.cir:2:"),
            "{}",
            &err[..err.len().min(400)]
        );
    }
}

#[test]
fn self_including_file_is_refused() {
    let (code, err) = check(b"t\n.include deck.cir\nR1 1 0 1k\n.end\n");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("deck.cir:2:10: error: include cycle"), "{err}");
}

#[test]
fn long_continuation_chain_parses() {
    let mut s = String::from("continued\nV1 1 0 PWL(0 0\n");
    for i in 1..=200_000 {
        let _ = writeln!(s, "+ {i}u {}", i % 2);
    }
    s.push_str("+ )\nR1 1 0 1k\n.end\n");
    let (code, err) = check(s.as_bytes());
    assert_eq!(code, 0, "{err}");
}

#[test]
fn million_element_deck_checks() {
    let mut s = String::with_capacity(24_000_000);
    s.push_str("million\nV1 n0 0 1\n");
    for i in 0..999_999 {
        let _ = writeln!(s, "R{i} n{i} n{} 1", i + 1);
    }
    s.push_str("Rend n999999 0 1\n.end\n");
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "million.cir", s.as_bytes());
    let out = hemospice(dir.path(), &["check", "million.cir"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(summary.contains("1000000 nodes, 1000000 R"), "{summary}");
}

/// Rawfile header: (variables, points, byte offset of the binary data).
fn raw_header(bytes: &[u8]) -> (usize, usize, usize) {
    let marker = b"Binary:\n";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("binary rawfile");
    let header = String::from_utf8_lossy(&bytes[..at]);
    let field = |key: &str| -> usize {
        header
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {key} in {header}"))
    };
    (
        field("No. Variables:"),
        field("No. Points:"),
        at + marker.len(),
    )
}

/// The file's header agrees with its data, both by size and through `read_rawfile`; returns
/// the time vector.
fn assert_rawfile_complete(path: &Path) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap();
    let (vars, points, data) = raw_header(&bytes);
    assert!(points > 0, "no points in {}", path.display());
    assert_eq!(
        bytes.len() - data,
        vars * points * 8,
        "header points vs data"
    );
    let plots = read_rawfile(path).unwrap();
    assert_eq!(plots.len(), 1);
    assert_eq!(plots[0].len(), points);
    let time = plots[0].data[0].clone();
    assert!(time.windows(2).all(|w| w[0] < w[1]), "time not increasing");
    time
}

/// Two near-ideal diodes in series, driven by a 1 kV edge in 1 ps into a 1 fF node.
const HARD_SWITCH: &str = "hard switch\nV1 a 0 PULSE(0 1e3 1u 1p 1p 1u 2u)\nD1 a b dsharp\n\
D2 b 0 dsharp\nC1 b 0 1e-15\n.model dsharp D(is=1e-30 n=0.001)\n";

#[test]
fn timestep_too_small_exits_1_naming_time_step_and_element_and_keeps_the_points() {
    let dir = tempfile::tempdir().unwrap();
    let deck = format!("{HARD_SWITCH}.options itl4=2\n.tran 10n 10u\n.end\n");
    write(dir.path(), "hard.cir", deck.as_bytes());
    let out = hemospice(dir.path(), &["run", "hard.cir", "-o", "hard.raw"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("error: timestep too small at time 1.0000"),
        "{err}"
    );
    assert!(err.contains("e-6 s, step "), "{err}");
    assert!(
        err.contains("trouble with d1") || err.contains("trouble with d2"),
        "{err}"
    );
    let time = assert_rawfile_complete(&dir.path().join("hard.raw"));
    // Every point before the edge at 1 µs was kept, and none after the failure.
    let last = *time.last().unwrap();
    assert!((0.99e-6..1.001e-6).contains(&last), "last point at {last}");
}

#[test]
fn expression_domain_error_exits_1_naming_element_and_time_and_keeps_the_points() {
    let dir = tempfile::tempdir().unwrap();
    // sqrt of a negative number past 1 ms: ngspice stops there too (NGSPICE-FACTS.md §10).
    let deck = "domain\nV1 a 0 1\nR1 a b 1k\nB1 b 0 V=sqrt(1m-time)\nR2 b 0 1k\n\
                .tran 10u 2m\n.end\n";
    write(dir.path(), "domain.cir", deck.as_bytes());
    let out = hemospice(dir.path(), &["run", "domain.cir", "-o", "domain.raw"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("sqrt(") && err.contains("out of range"),
        "{err}"
    );
    assert!(err.contains("at time 9.99"), "{err}");
    assert!(err.contains("trouble with b1"), "{err}");
    let time = assert_rawfile_complete(&dir.path().join("domain.raw"));
    let last = *time.last().unwrap();
    assert!((0.99e-3..=1e-3).contains(&last), "last point at {last}");
    // The points kept are the solution: v(b) = sqrt(1 ms - t) before the failure.
    let plots = read_rawfile(&dir.path().join("domain.raw")).unwrap();
    let w = &plots[0];
    let b = w.find("v(b)").expect("v(b)");
    for (t, v) in w.data[0].iter().zip(&w.data[b]) {
        assert!(
            (v - (1e-3 - t).max(0.0).sqrt()).abs() <= 1e-9,
            "v(b)({t}) = {v}"
        );
    }
}

#[test]
fn ctrl_c_leaves_a_valid_rawfile_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let deck = "long rc\nV1 in 0 SIN(0 1 1k)\nR1 in out 1k\nC1 out 0 1u\n.tran 1u 1000\n.end\n";
    write(dir.path(), "long.cir", deck.as_bytes());
    let raw = dir.path().join("long.raw");
    let mut child = Command::new(BIN)
        .args(["run", "long.cir", "-o", "long.raw"])
        .current_dir(dir.path())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until points are streaming (a safety bound, not a timing assertion).
    let give_up = Instant::now() + Duration::from_secs(300);
    while std::fs::metadata(&raw).map_or(0, |m| m.len()) < 100_000 {
        assert!(Instant::now() < give_up, "no output appeared");
        assert!(child.try_wait().unwrap().is_none(), "run ended early");
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted at time"), "{err}");
    let time = assert_rawfile_complete(&raw);
    assert!(*time.last().unwrap() < 1000.0);
}

/// Run the default arterial deck (2 cycles) with `edit` applied to its valve `.model` line.
fn run_arterial(valves: ValveKind, edit: (&str, &str)) {
    let opts = ArterialOptions {
        cycles: 2,
        valves,
        ..ArterialOptions::default()
    };
    let text = build_deck(&opts).unwrap().to_string();
    let model = text
        .lines()
        .find(|l| l.starts_with(".model valve"))
        .expect("valve model line");
    assert!(model.contains(edit.0), "{model} has no {}", edit.0);
    let edited = text.replace(model, &model.replace(edit.0, edit.1));
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "art.cir", edited.as_bytes());
    let out = hemospice(dir.path(), &["run", "art.cir", "-o", "art.raw"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let time = assert_rawfile_complete(&dir.path().join("art.raw"));
    let tstop = 2.0 * opts.period();
    assert!((time.last().unwrap() - tstop).abs() < 1e-9, "stopped early");
}

#[test]
fn arterial_with_shockley_valves_at_n_0_05_completes() {
    run_arterial(ValveKind::Shockley, ("n=2", "n=0.05"));
}

#[test]
fn arterial_with_sidiode_ron_1e_4_completes() {
    run_arterial(ValveKind::Ideal, ("ron=0.001", "ron=1e-4"));
}

/// Checks every pushed row against the header and stops after `limit` points.
struct Bounded<'a> {
    columns: Option<usize>,
    times: Vec<f64>,
    limit: usize,
    stop: &'a AtomicBool,
}

impl OutputSink for Bounded<'_> {
    fn begin(&mut self, _title: &str, _plot: &str, vars: &[Variable]) -> std::io::Result<()> {
        assert!(self.columns.is_none(), "begin twice");
        assert_eq!(vars.first().map(|v| v.name.as_str()), Some("time"));
        self.columns = Some(vars.len());
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        assert_eq!(Some(values.len()), self.columns, "row width");
        self.times.push(values[0]);
        if self.times.len() >= self.limit {
            self.stop.store(true, Ordering::SeqCst);
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        (
            1u32..1000,
            prop::sample::select(vec!["", "m", "u", "n", "k", "meg", "p"])
        )
            .prop_map(|(m, s)| format!("{m}{s}")),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e300".to_string()),
        Just("1e-300".to_string()),
        Just("{2*3}".to_string()),
    ]
}

/// `.tran` values on laboratory time scales (long time axes are covered by
/// `steps_scale_with_the_time_axis`).
fn tran_value() -> impl Strategy<Value = String> {
    prop::sample::select(vec!["1n", "1u", "10u", "1m", "10m", "1", "0", "-1"])
        .prop_map(str::to_string)
}

fn node() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec!["0", "1", "2", "3", "4"])
}

fn element() -> impl Strategy<Value = String> {
    let two = (node(), node());
    (0u8..8, two, value(), value()).prop_map(|(kind, (a, b), v, w)| match kind {
        0 => format!("R {a} {b} {v}"),
        1 => format!("C {a} {b} {v}"),
        2 => format!("L {a} {b} {v}"),
        3 => format!("V {a} {b} {v}"),
        4 => format!("I {a} {b} {v}"),
        5 => format!("D {a} {b} dm"),
        6 => format!("V {a} {b} PULSE(0 {v} 0 1u 1u {w} 10u)"),
        _ => format!("V {a} {b} PWL(0 0 {w} {v}) r=0"),
    })
}

fn deck() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(element(), 1..10),
        tran_value(),
        tran_value(),
        any::<bool>(),
    )
        .prop_map(|(elements, tstep, tstop, uic)| {
            let mut s = String::from("generated\n");
            for (i, e) in elements.iter().enumerate() {
                // Name each element by its letter plus its index.
                let (letter, rest) = e.split_at(1);
                let _ = writeln!(s, "{letter}{i}{rest}");
            }
            s.push_str(".model dm D(is=1e-14 n=1 cjo=1p)\n");
            let _ = writeln!(s, ".tran {tstep} {tstop}{}", if uic { " uic" } else { "" });
            s.push_str(".end\n");
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Parse → elaborate → a bounded transient never panics; errors carry their exit codes;
    /// a run that ends well covers [0, TSTOP] in increasing time with full rows.
    #[test]
    fn generated_decks_parse_elaborate_and_simulate_without_panicking(text in deck()) {
        let parsed = match hemospice::parse::parse_str(&text, "gen.cir") {
            Ok(p) => p,
            Err(e) => {
                prop_assert_eq!(Error::Parse(e).exit_code(), 2);
                return Ok(());
            }
        };
        let mut circuit = match hemospice::circuit::elaborate::elaborate(&parsed.deck) {
            Ok((c, _)) => c,
            Err(e) => {
                prop_assert!(e.location.is_some(), "unlocated: {}", e);
                prop_assert_eq!(Error::Elab(e).exit_code(), 2);
                return Ok(());
            }
        };
        let tran = circuit.tran.as_mut().unwrap();
        if tran.tstop > 200.0 * tran.tstep {
            tran.tstep = tran.tstop / 200.0;
        }
        let (tstop, uic) = (tran.tstop, tran.uic);
        let stop = AtomicBool::new(false);
        let mut sink = Bounded { columns: None, times: Vec::new(), limit: 5000, stop: &stop };
        let result = hemospice::analysis::transient_until(&circuit, &mut sink, &stop);
        prop_assert!(sink.times.windows(2).all(|w| w[0] < w[1]), "time not increasing");
        match result {
            Ok(_) => {
                // UIC writes no t = 0 point (as ngspice); otherwise the run starts there.
                if !uic {
                    prop_assert_eq!(sink.times.first().copied(), Some(0.0));
                }
                let last = *sink.times.last().unwrap();
                prop_assert!((last - tstop).abs() <= 1e-9 * tstop, "ended at {} not {}", last, tstop);
            }
            Err(e) => {
                let interrupted = stop.load(Ordering::SeqCst);
                prop_assert!(interrupted || !e.message.is_empty());
                prop_assert_eq!(Error::Sim(e).exit_code(), 1);
            }
        }
    }
}

/// Run the binary with a hang guard: a run still going after `limit` is killed and fails the
/// test as a hang (a correctness check, not a speed threshold: these decks finish in well under
/// a second).
fn run_with_hang_guard(dir: &Path, args: &[&str], limit: std::time::Duration) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run hemospice");
    let start = std::time::Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("hemospice {args:?} still running after {limit:?}: hang");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

/// The fuzzer's `timeout-*` findings (`fuzz/findings/`) carry control characters: they are
/// refused at once, at the first one.
#[test]
fn fuzz_timeout_findings_are_refused_as_binary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/findings");
    let dir = tempfile::tempdir().unwrap();
    let mut seen = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.starts_with("timeout-") {
            continue;
        }
        seen += 1;
        let out = run_with_hang_guard(
            dir.path(),
            &["run", path.to_str().unwrap(), "-o", "out.raw"],
            std::time::Duration::from_secs(60),
        );
        assert_eq!(out.status.code(), Some(2), "{name}: {}", stderr(&out));
        assert!(stderr(&out).contains("error: control character"), "{name}");
    }
    assert!(seen >= 2, "the findings are in fuzz/findings");
}

/// The engine half of `timeout-dbd1…`, without its NULs: a PULSE repeating every 1 ps, whose
/// corners, stepped on, would make every landing on another source's corner schedule the
/// next landing 5e-10 s later, to TSTOP (10⁹ steps). Such a source is sampled, with a
/// warning naming it.
#[test]
fn a_source_repeating_faster_than_the_breakpoint_resolution_is_sampled() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/findings");
    let deck = root.join("fast_pulse_flood.cir");
    let dir = tempfile::tempdir().unwrap();
    let out = run_with_hang_guard(
        dir.path(),
        &["run", deck.to_str().unwrap(), "-o", "out.raw"],
        std::time::Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("vp repeats every 1e-12 s, faster than the breakpoint resolution"),
        "{}",
        stderr(&out)
    );
    let time = assert_rawfile_complete(&dir.path().join("out.raw"));
    // TSTOP / TMAX = 60,000 steps; Ib's corners add a few hundred.
    assert!(time.len() < 70_000, "{} points", time.len());
    assert_eq!(time.last().copied(), Some(0.6), "runs to TSTOP");
}

/// A fuzzer finding (`fuzz/findings/pulse_breakpoints_hang.cir`): PULSE corners far denser
/// than TMAX must not stall the first step. It finishes with a complete rawfile.
#[test]
fn fuzz_breakpoint_hang_finishes_with_complete_output() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/findings");
    let deck = root.join("pulse_breakpoints_hang.cir");
    let dir = tempfile::tempdir().unwrap();
    let deck_arg = deck.to_str().unwrap();
    let out = run_with_hang_guard(
        dir.path(),
        &["run", deck_arg, "-o", "out.raw"],
        std::time::Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let time = assert_rawfile_complete(&dir.path().join("out.raw"));
    assert_eq!(time.last().copied(), Some(1e12), "runs to TSTOP");
}

/// Steps scale with the time axis: an RC decay over 10¹⁰ s (τ = 1 s) takes about as many
/// points as over 0.1 s with τ = 1 ms, and a time axis near 1e300 s ends with a clean error.
#[test]
fn steps_scale_with_the_time_axis() {
    let dir = tempfile::tempdir().unwrap();
    let points = |tran: &str| {
        write(
            dir.path(),
            "rc.cir",
            format!("rc\nC0 1 0 1 ic=1\nR1 1 0 1\n.tran {tran} uic\n.end\n").as_bytes(),
        );
        let out = run_with_hang_guard(
            dir.path(),
            &["run", "rc.cir", "-o", "rc.raw"],
            std::time::Duration::from_secs(120),
        );
        (out.status.code(), dir.path().join("rc.raw"), stderr(&out))
    };
    let (code, raw, err) = points("1e-3 1e-1");
    assert_eq!(code, Some(0), "{err}");
    let short = assert_rawfile_complete(&raw).len();
    for tran in ["1e2 1e4", "1e4 1e6", "1e8 1e10"] {
        let (code, raw, err) = points(tran);
        assert_eq!(code, Some(0), "{tran}: {err}");
        let n = assert_rawfile_complete(&raw).len();
        assert!(
            n < 4 * short,
            ".tran {tran}: {n} points, against {short} at 1e-3 1e-1"
        );
    }
    let (code, _, err) = points("5e297 1e300");
    assert!(matches!(code, Some(0) | Some(1)), "{err}");
}
