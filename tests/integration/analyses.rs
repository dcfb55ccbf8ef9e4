//! `.op`, `.dc` and `.ac` against ngspice 39.3 run on the same deck (every plot, every
//! vector both write, real and imaginary parts), `.meas` against the values ngspice prints,
//! and the errors of malformed analysis cards.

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

/// Every plot of `deck` from hemospice and from ngspice, and hemospice's stdout.
fn both(deck: &str) -> (Vec<Waveforms>, Vec<Waveforms>, String) {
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
    let theirs = run(dir.path(), "ngspice", &["-n", "-b", "-r", "n.raw", "d.cir"]);
    let n = read_rawfile(&dir.path().join("n.raw"))
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&theirs.stdout)));
    let h = read_rawfile(&dir.path().join("h.raw")).unwrap();
    (h, n, String::from_utf8_lossy(&ours.stdout).into_owned())
}

/// Each ngspice plot has a hemospice plot of the same name, order and length whose shared
/// vectors agree within `rel` of the vector's largest magnitude.
fn assert_plots_agree(ours: &[Waveforms], reference: &[Waveforms], rel: f64) {
    let names = |p: &[Waveforms]| p.iter().map(|w| w.plotname.clone()).collect::<Vec<_>>();
    assert_eq!(names(ours), names(reference));
    for (h, n) in ours.iter().zip(reference) {
        assert_eq!(h.len(), n.len(), "{}", n.plotname);
        assert_eq!(h.is_complex(), n.is_complex(), "{}", n.plotname);
        let mut shared = 0;
        for (k, var) in n.vars.iter().enumerate() {
            let Some(j) = h.find(&var.name) else { continue };
            shared += 1;
            let parts = |w: &Waveforms, c: usize| {
                let im = w.imag.get(c).cloned().unwrap_or_else(|| vec![0.0; w.len()]);
                w.data[c].iter().copied().zip(im).collect::<Vec<_>>()
            };
            let (mut a, mut b) = (parts(h, j), parts(n, k));
            if k == 0 {
                // The scale is real (ngspice leaves the imaginary part of `frequency` unset).
                a.iter_mut().chain(b.iter_mut()).for_each(|p| p.1 = 0.0);
            }
            let peak = b.iter().map(|(r, i)| r.hypot(*i)).fold(0.0, f64::max);
            for (i, ((ar, ai), (br, bi))) in a.iter().zip(&b).enumerate() {
                let err = (ar - br).hypot(ai - bi);
                assert!(
                    err <= rel * peak + 1e-15,
                    "{} {} point {i}: ({ar}, {ai}) vs ngspice ({br}, {bi})",
                    n.plotname,
                    var.name
                );
            }
        }
        assert!(
            shared + 1 >= n.vars.len(),
            "{}: vectors missing",
            n.plotname
        );
    }
}

/// Relative agreement of a nonlinear operating point: both Newtons stop once an iterate
/// moves by less than RELTOL·|x| + VNTOL, so their last iterates differ in the 8th digit
/// (pinned by `op_of_a_diode_bridge_with_a_b_source_matches_ngspice`).
const NEWTON: f64 = 1e-6;

#[test]
fn op_of_a_diode_bridge_with_a_b_source_matches_ngspice() {
    let deck = "bridge\nV1 in 0 5\nR0 in p 10\nD1 p a dm\nD2 0 a dm\nD3 b p dm\nD4 b 0 dm\n\
                Rl a b 1k\nB1 c 0 V=0.5*V(a,b)*V(a,b)\nR2 c 0 1k\n\
                .model dm D(is=1e-14 n=1.2 rs=0.5)\n.op\n.end\n";
    let (h, n, stdout) = both(deck);
    assert_plots_agree(&h, &n, NEWTON);
    assert!(stdout.contains("v1#branch"), "{stdout}");
}

#[test]
fn nested_dc_sweep_of_a_diode_matches_ngspice() {
    let deck = "dc\nV1 a 0 0\nR1 a b 100\nD1 b 0 dm\nI1 0 b 0\n\
                .model dm D(is=1e-14 n=1.5)\n.dc V1 -1 2 0.05 I1 0 2m 0.5m\n.end\n";
    let (h, n, _) = both(deck);
    assert_plots_agree(&h, &n, NEWTON);
}

#[test]
fn ac_of_an_rlc_ladder_matches_ngspice() {
    let deck = "ladder\nV1 in 0 DC 0 AC 1 30\nR1 in a 10\nL1 a b 1m\nC1 b 0 1u\n\
                R2 b c 5\nL2 c d 2m\nC2 d 0 0.5u\nR3 d 0 1k\n.ac dec 20 10 1meg\n.end\n";
    let (h, n, _) = both(deck);
    assert_plots_agree(&h, &n, 1e-9);
}

#[test]
fn ac_of_a_biased_diode_matches_ngspice() {
    let deck = "diode ac\nV1 in 0 DC 0.7 AC 1\nR1 in a 100\nD1 a 0 dm\n\
                .model dm D(is=1e-14 n=1.1 cjo=10p vj=0.7 m=0.4 tt=1n rs=2)\n\
                .ac oct 4 1k 1g\n.end\n";
    let (h, n, _) = both(deck);
    assert_plots_agree(&h, &n, NEWTON);
}

#[test]
fn ac_of_controlled_sources_matches_ngspice() {
    let deck = "eg\nI1 0 in DC 1m AC 1m\nR1 in 0 1k\nE1 a 0 in 0 10\nR2 a b 1k\nC1 b 0 1n\n\
                G1 0 c b 0 2m\nR3 c 0 500\nL1 c 0 10m\nVs c d 0\nR4 d 0 1k\nF1 0 e Vs 3\n\
                R5 e 0 100\nH1 f 0 Vs 50\nR6 f 0 1k\n.ac lin 50 100 100k\n.end\n";
    let (h, n, _) = both(deck);
    assert_plots_agree(&h, &n, 1e-9);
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

/// The `name = value` lines ngspice prints for the deck's measures (run without `-r`).
fn ngspice_measures(deck: &str) -> Vec<(String, f64, f64)> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("d.cir"), deck).unwrap();
    let out = run(dir.path(), "ngspice", &["-n", "-b", "d.cir"]);
    let names: Vec<String> = deck
        .lines()
        .filter(|l| l.to_lowercase().starts_with(".meas"))
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_lowercase))
        .collect();
    let mut all = parse_measures(&String::from_utf8_lossy(&out.stdout));
    all.retain(|(n, _, _)| names.contains(n));
    all
}

/// Half a unit of the last digit of a printed `d.ddddde±xx`: what rounding to print loses.
fn printed_half_digit(text: &str) -> f64 {
    let (mantissa, exponent) = text.split_once(['e', 'E']).unwrap_or((text, "0"));
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    0.5 * 10f64.powi(exponent.parse::<i32>().unwrap_or(0) - decimals)
}

fn parse_measures(text: &str) -> Vec<(String, f64, f64)> {
    text.lines()
        .filter_map(|l| {
            let (name, rest) = l.split_once('=')?;
            let name = name.trim();
            let value = rest.split_whitespace().next()?;
            if name.contains(' ') || name.is_empty() {
                return None;
            }
            Some((
                name.to_string(),
                value.parse().ok()?,
                printed_half_digit(value),
            ))
        })
        .collect()
}

fn our_measures(deck: &str) -> (Vec<(String, f64, f64)>, String) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("d.cir"), deck).unwrap();
    let out = run(
        dir.path(),
        env!("CARGO_BIN_EXE_hemospice"),
        &["run", "d.cir", "-o", "h.raw"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = std::fs::read_to_string(dir.path().join("h.meas.json")).unwrap();
    (parse_measures(&String::from_utf8_lossy(&out.stdout)), json)
}

#[test]
fn ac_measures_match_ngspice() {
    let deck = "acmeas\nV1 in 0 DC 0 AC 1\nR1 in a 10\nL1 a b 1m\nC1 b 0 1u\nR2 b 0 1k\n\
                .save v(b)\n.ac dec 50 100 100k\n\
                .meas ac peak MAX vm(b)\n.meas ac low MIN vdb(b)\n\
                .meas ac fhalf WHEN vm(b)=0.5 FALL=1\n.meas ac g1k FIND vdb(b) AT=1k\n\
                .meas ac f3 WHEN vdb(b)=-3 FALL=1\n.meas ac ph FIND vp(b) AT=10k\n\
                .meas ac bw TRIG vdb(b) VAL=0 RISE=1 TARG vdb(b) VAL=0 FALL=1\n\
                .meas ac avg AVG vm(b) FROM=1k TO=10k\n.meas ac ratio PARAM='peak/2'\n.end\n";
    let (ours, json) = our_measures(deck);
    let theirs = ngspice_measures(deck);
    assert_measures_agree(&ours, &theirs, 1e-6);
    assert!(json.contains("\"fhalf\""), "{json}");
}

#[test]
fn tran_measures_match_ngspice() {
    let deck = "tranmeas\nV1 in 0 SIN(0 1 1k)\nR1 in a 1k\nC1 a 0 100n\n.tran 1u 3m\n\
                .meas tran vmax MAX v(a) FROM=1m TO=3m\n.meas tran vmin MIN v(a)\n\
                .meas tran vpp PP v(a)\n.meas tran vavg AVG v(a) FROM=1m TO=2m\n\
                .meas tran vrms RMS v(a) FROM=1m TO=3m\n.meas tran q INTEG i(v1) FROM=1m TO=2m\n\
                .meas tran va FIND v(a) AT=1.5m\n.meas tran tc WHEN v(a)=0.2 RISE=2\n\
                .meas tran vw FIND v(in) WHEN v(a)=0.3 CROSS=3\n\
                .meas tran dt TRIG v(a) VAL=0.1 RISE=1 TARG v(a) VAL=0.1 FALL=1\n\
                .meas tran td1 TRIG v(in) VAL=0.5 TD=1m RISE=1 TARG v(a) VAL=0.5 RISE=1\n\
                .meas tran slope DERIV v(a) AT=1.2m\n.meas tran last WHEN v(a)=0 CROSS=LAST\n\
                .meas tran twice PARAM='2*vpp'\n.end\n";
    let (ours, _) = our_measures(deck);
    let theirs = ngspice_measures(deck);
    // Both interpolate the same way, but each on its own time points.
    assert_measures_agree(&ours, &theirs, 2e-3);
}

fn assert_measures_agree(ours: &[(String, f64, f64)], theirs: &[(String, f64, f64)], rel: f64) {
    assert!(!theirs.is_empty());
    for (name, want, printed) in theirs {
        let got = ours.iter().find(|(n, _, _)| n == name);
        let Some((_, got, ours_printed)) = got else {
            panic!("{name}: not measured; ours: {ours:?}")
        };
        let tolerance = (rel * want.abs()).max(printed + ours_printed);
        assert!(
            (got - want).abs() <= tolerance,
            "{name}: {got} vs ngspice {want}"
        );
    }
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
