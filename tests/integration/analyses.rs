//! A deck with every analysis against ngspice 39.3 run on it (the plots in ngspice's order,
//! every vector both write, real and imaginary parts) and the errors of malformed analysis
//! cards. Each analysis and measure kind on its own is judged against the goldens
//! (`golden_analyses.rs`).

use super::golden_analyses::assert_plots_agree;
use hemospice::output::{read_rawfile, Waveforms};
use std::path::Path;
use std::process::{Command, Output};

fn run(dir: &Path, program: &str, args: &[&str]) -> Output {
    Command::new(program)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"))
}

/// `deck` as `d.cir` in a new directory, run there by hemospice (`-o h.raw`, which must
/// succeed) and by ngspice with `ngspice_args` before the deck.
fn run_both(deck: &str, ngspice_args: &[&str]) -> (tempfile::TempDir, Output, Output) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("d.cir"), deck).unwrap();
    let ours = run(
        dir.path(),
        env!("CARGO_BIN_EXE_hemospice"),
        &["run", "d.cir", "-o", "h.raw"],
    );
    assert!(
        ours.status.success(),
        "{}",
        String::from_utf8_lossy(&ours.stderr)
    );
    let theirs = run(dir.path(), "ngspice", &[ngspice_args, &["d.cir"]].concat());
    (dir, ours, theirs)
}

/// Every plot of `deck` from hemospice and from ngspice, and hemospice's stdout.
fn both(deck: &str) -> (Vec<Waveforms>, Vec<Waveforms>, String) {
    let (dir, ours, theirs) = run_both(deck, &["-n", "-b", "-r", "n.raw"]);
    let n = read_rawfile(&dir.path().join("n.raw"))
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&theirs.stdout)));
    let h = read_rawfile(&dir.path().join("h.raw")).unwrap();
    (h, n, String::from_utf8_lossy(&ours.stdout).into_owned())
}

#[test]
fn analyses_run_in_ngspice_order_each_in_its_own_plot() {
    let deck = "order\nV1 a 0 DC 1 AC 1\nR1 a b 1k\nC1 b 0 1u\n.tran 10u 1m\n.ac dec 5 1 1k\n\
                .op\n.dc V1 0 1 0.25\n.end\n";
    let (h, n, _) = both(deck);
    let names: Vec<&str> = h.iter().map(|w| w.plotname.as_str()).collect();
    assert_eq!(
        names,
        [
            "AC Analysis",
            "DC transfer characteristic",
            "Operating Point",
            "Transient Analysis"
        ]
    );
    assert_plots_agree(&h[..3], &n[..3], 1e-9);
}

/// Two cards of one kind run the last first, as in ngspice 39.3.
#[test]
fn repeated_analyses_run_in_ngspice_order() {
    let deck = "repeat\nV1 in 0 DC 1 AC 1\nR1 in out 1k\nC1 out 0 1u\n.ac lin 3 1 10\n\
                .ac lin 5 1 10\n.dc V1 0 1 0.5\n.dc V1 0 1 0.25\n.end\n";
    let (h, n, _) = both(deck);
    let points: Vec<usize> = h.iter().map(|w| w.len()).collect();
    assert_eq!(points, [5, 3, 5, 3]);
    assert_plots_agree(&h, &n, 1e-9);
}

/// The numbers of a printed measure line `name = value [key= value]…`: the value, then each
/// key's value by name.
fn measure_line(stdout: &str, name: &str) -> Vec<(String, f64)> {
    let line = (stdout.lines())
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no measure {name} in:\n{stdout}"));
    let (_, rest) = line.split_once('=').unwrap();
    let mut words = rest.split_whitespace();
    let mut fields = vec![("value".to_string(), words.next().unwrap().parse().unwrap())];
    while let (Some(key), Some(v)) = (words.next(), words.next()) {
        fields.push((key.trim_end_matches('=').to_string(), v.parse().unwrap()));
    }
    fields
}

/// `AVG` over a `.dc` sweep, windowed and whole: ngspice's value and the `from=`/`to=` it
/// prints (`to=` is where its scan stopped, the sweep's last point), from the same sweep
/// points.
#[test]
fn dc_average_prints_what_ngspice_prints() {
    let deck = "avg\nV1 a 0 1\nR1 a b 1k\nD1 b 0 dd\n.model dd d is=1e-14\n.dc V1 0 2 0.1\n\
                .meas dc win AVG i(v1) FROM=0.45 TO=1.23\n.meas dc whole AVG i(v1)\n.end\n";
    let (_dir, ours, theirs) = run_both(deck, &["-n", "-b"]);
    let (ours, theirs) = (
        String::from_utf8_lossy(&ours.stdout),
        String::from_utf8_lossy(&theirs.stdout),
    );
    for name in ["win", "whole"] {
        let (h, n) = (measure_line(&ours, name), measure_line(&theirs, name));
        assert_eq!(h.len(), n.len(), "{name}: {h:?} vs {n:?}");
        for ((key, a), (their_key, b)) in h.iter().zip(&n) {
            assert_eq!(key, their_key, "{name}");
            assert!((a - b).abs() <= 1e-6 * b.abs(), "{name} {key}: {a} vs {b}");
        }
    }
}

/// `.dc` of a resistor's value (ngspice's `res-sweep` scale), alone and nested with a source
/// sweep, through a diode with a series resistance: every point at ngspice's iterate.
#[test]
fn dc_sweep_of_a_resistor_matches_ngspice() {
    let diode = "V1 in 0 DC 1\nR1 in out 1k\nD1 out 0 dm\n.model dm d(is=1e-14 rs=5)\n";
    let (h, n, _) = both(&format!("resistor\n{diode}.dc R1 500 2k 500\n.end\n"));
    assert_eq!(h[0].vars[0].name, "res-sweep");
    assert_plots_agree(&h, &n, 1e-9);
    let (h, n, _) = both(&format!(
        "nested\n{diode}.dc R1 500 2k 500 V1 0.5 1 0.25\n.end\n"
    ));
    assert_plots_agree(&h, &n, 1e-9);
}

fn exit_and_stderr(deck: &str) -> (Option<i32>, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("d.cir"), deck).unwrap();
    let out = run(
        dir.path(),
        env!("CARGO_BIN_EXE_hemospice"),
        &["run", "d.cir"],
    );
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn malformed_analysis_cards_exit_2_at_their_line() {
    for (deck, line, what) in [
        ("t\nV1 a 0 1\nR1 a 0 1\n.ac dec 10 1 1k\n.end\n", 4, "AC"),
        ("t\nV1 a 0 1\nR1 a 0 1\n.dc V9 0 1 0.1\n.end\n", 4, "v9"),
        (
            "t\nV1 a 0 1\nR1 a 0 1\n.dc temp 0 100 10\n.end\n",
            4,
            "temp",
        ),
        (
            "t\nV1 a 0 1\nR1 a 0 1\n.tran 1u 1m\n.meas tran x MAX v(zz)\n.end\n",
            5,
            "v(zz)",
        ),
        (
            "t\nV1 a 0 1\nR1 a 0 1\n.tran 1u 1m\n.meas tran x FIND v(a) AT\n.end\n",
            5,
            "AT",
        ),
        // A multi-byte first letter of the vector function (a fuzz finding).
        (
            "t\nV1 a 0 AC 1\nR1 a 0 1\n.ac dec 1 1 10\n.meas ac x MAX \u{b5}(a)\n.end\n",
            5,
            "\u{b5}(a)",
        ),
    ] {
        let (code, err) = exit_and_stderr(deck);
        assert_eq!(code, Some(2), "{deck}: {err}");
        assert!(err.contains(&format!("d.cir:{line}:")), "{deck}: {err}");
        assert!(
            err.to_lowercase().contains(&what.to_lowercase()),
            "{deck}: {err}"
        );
    }
}
