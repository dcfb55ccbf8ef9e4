//! The `.op`/`.dc`/`.ac`/`.meas` goldens of `golden/analyses.json`: rawfiles and printed
//! measure values of ngspice 39.3 on the decks `golden/analyses/*.cir`, with the command,
//! version and deck sha256 that made them (`golden/regen.py`).
//!
//! - Every plot hemospice writes for a deck has ngspice's name and length, and every vector
//!   both write agrees at every point within [`NEWTON`] of the vector's largest magnitude
//!   (real and imaginary parts of `.ac` alike).
//! - Measures: hemospice's measure code on ngspice's own plot (the reference rawfile) gives
//!   ngspice's printed values within 1e-6 relative or the half unit of the last printed digit
//!   (both interpolate the same samples the same way), and prints as many decimals. On its
//!   own simulation an `.ac` deck agrees as closely (same frequencies); a transient deck to
//!   [`TRAN_MEASURE`], the distance of two simulators' time points. DERIV, which ngspice 39.3
//!   refuses, is judged against the slope of ngspice's waveform that regen.py recorded.

use super::golden::root;
use hemospice::meas::{self, MeasResult};
use hemospice::output::{read_rawfile, Waveforms};
use hemospice::parse::measure::MeasAnalysis;
use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::process::Command;

/// Agreement of two Newtons that take the same limited steps and stop on the same test at
/// the same iterate (each point as ngspice's iteration ends it; measured: at most 1.2e-13,
/// on the bridge). A Newton that stops at another iterate inside RELTOL is far outside it:
/// 2e-7 to 5e-4 on the `.dc` decks through diodes with rs.
const NEWTON: f64 = 1e-9;
/// Relative agreement of transient measures computed on different time points (measured
/// worst: `q`, the integral of i(v1), 1.9e-3).
const TRAN_MEASURE: f64 = 3e-3;
/// Relative agreement of two implementations interpolating the same samples.
const SAME_SAMPLES: f64 = 1e-6;

#[derive(Debug, Deserialize)]
struct Manifest {
    cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
struct Case {
    name: String,
    netlist: String,
    netlist_sha256: String,
    reference: String,
    plots: Vec<String>,
    #[serde(default)]
    measures: BTreeMap<String, Printed>,
    #[serde(default)]
    derived_measures: BTreeMap<String, Derived>,
}

#[derive(Debug, Deserialize)]
struct Printed {
    value: f64,
    printed: String,
}

#[derive(Debug, Deserialize)]
struct Derived {
    value: f64,
}

fn manifest() -> Manifest {
    let path = root().join("golden/analyses.json");
    let text = std::fs::read_to_string(&path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn case(name: &str) -> Case {
    let case = (manifest().cases.into_iter())
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("{name} is not in golden/analyses.json"));
    let bytes = std::fs::read(root().join(&case.netlist)).unwrap();
    let sha: String = Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        sha, case.netlist_sha256,
        "{}: the deck changed since its golden was made (python3 golden/regen.py {name})",
        case.netlist
    );
    case
}

/// hemospice's plots of the case's deck and the `name = value` lines it printed.
fn run(case: &Case) -> (Vec<Waveforms>, String) {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("h.raw");
    let out = Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .arg("run")
        .arg(root().join(&case.netlist))
        .arg("-o")
        .arg(&raw)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plots = read_rawfile(&raw).unwrap();
    (plots, String::from_utf8_lossy(&out.stdout).into_owned())
}

fn reference(case: &Case) -> Vec<Waveforms> {
    let plots = read_rawfile(&root().join(&case.reference)).unwrap();
    let names: Vec<&str> = plots.iter().map(|p| p.plotname.as_str()).collect();
    assert_eq!(names, case.plots, "{}", case.reference);
    plots
}

/// Each reference plot has a hemospice plot of the same name, order and length whose shared
/// vectors agree within `rel` of the vector's largest magnitude at every point.
pub(crate) fn assert_plots_agree(ours: &[Waveforms], reference: &[Waveforms], rel: f64) {
    assert_eq!(ours.len(), reference.len());
    for (h, n) in ours.iter().zip(reference) {
        assert_eq!(h.plotname, n.plotname);
        assert_eq!(h.len(), n.len(), "{}", n.plotname);
        assert_eq!(h.is_complex(), n.is_complex(), "{}", n.plotname);
        let mut shared = 0;
        for (k, var) in n.vars.iter().enumerate() {
            let Some(j) = h.find(&var.name) else { continue };
            shared += 1;
            let im = |w: &Waveforms, c: usize, i: usize| w.imag.get(c).map_or(0.0, |v| v[i]);
            let peak = (0..n.len())
                .map(|i| n.data[k][i].hypot(im(n, k, i)))
                .fold(0.0, f64::max);
            for i in 0..n.len() {
                let (hr, nr) = (h.data[j][i], n.data[k][i]);
                // The scale is real (ngspice leaves the imaginary part of `frequency` unset).
                let (hi, ni) = match k {
                    0 => (0.0, 0.0),
                    _ => (im(h, j, i), im(n, k, i)),
                };
                let err = (hr - nr).hypot(hi - ni);
                assert!(
                    err <= rel * peak + 1e-15,
                    "{} {} point {i}: ({hr}, {hi}) vs ngspice ({nr}, {ni})",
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

fn check_plots(name: &str, rel: f64) {
    let case = case(name);
    let (ours, _) = run(&case);
    assert_plots_agree(&ours, &reference(&case), rel);
}

#[test]
fn op_of_a_diode_bridge_with_a_b_source_matches_the_golden() {
    check_plots("an_op_bridge", NEWTON);
}

#[test]
fn nested_dc_of_a_diode_matches_the_golden() {
    check_plots("an_dc_nested_diode", NEWTON);
}

/// Limiting acts along the sweep (large steps into forward conduction), and a second
/// junction has n = 1.8.
#[test]
fn nested_dc_through_diodes_with_rs_matches_the_golden() {
    check_plots("an_dc_nested_rs_diodes", NEWTON);
}

/// Each point of a resistor sweep starts from the last; each stepped source restarts from
/// the critical voltage, so the operating point's own Newton decides every first point.
#[test]
fn dc_of_a_resistor_through_a_diode_with_rs_matches_the_golden() {
    check_plots("an_dc_resistor_rs_diode", NEWTON);
}

#[test]
fn ac_of_an_rlc_ladder_matches_the_golden() {
    check_plots("an_ac_rlc_ladder", NEWTON);
}

#[test]
fn ac_of_a_biased_diode_matches_the_golden() {
    check_plots("an_ac_biased_diode", NEWTON);
}

#[test]
fn ac_of_controlled_sources_matches_the_golden() {
    check_plots("an_ac_controlled", NEWTON);
}

/// Decimals of a printed `d.ddddde±xx` mantissa.
fn decimals(text: &str) -> usize {
    let mantissa = text.split(['e', 'E']).next().unwrap_or(text);
    mantissa.split_once('.').map_or(0, |(_, d)| d.len())
}

/// Half a unit of the last digit of a printed `d.ddddde±xx`.
fn half_digit(text: &str) -> f64 {
    let exponent = text
        .split_once(['e', 'E'])
        .map_or(0, |(_, e)| e.parse().unwrap_or(0));
    0.5 * 10f64.powi(exponent - decimals(text) as i32)
}

/// `got` against ngspice's printed value within `rel` or what printing it lost.
fn assert_measure(name: &str, got: f64, want: &Printed, rel: f64, what: &str) {
    let tolerance = (rel * want.value.abs()).max(2.0 * half_digit(&want.printed));
    assert!(
        (got - want.value).abs() <= tolerance,
        "{name} ({what}): {got} vs ngspice {}",
        want.printed
    );
}

/// The measures of `analysis` in the case's deck, computed by hemospice on ngspice's plot.
fn measures_on_reference(case: &Case, analysis: MeasAnalysis) -> Vec<MeasResult> {
    let loaded = hemospice::load(&root().join(&case.netlist)).unwrap();
    let plot = (reference(case).into_iter())
        .find(|p| !p.plotname.starts_with("Operating"))
        .unwrap();
    let mut out = Vec::new();
    meas::evaluate(&loaded.circuit.measures, analysis, &plot, &mut out);
    out
}

/// hemospice's printed `name = value` lines: name → value text.
fn printed(stdout: &str) -> BTreeMap<String, String> {
    (stdout.lines())
        .filter_map(|l| {
            let (name, rest) = l.split_once('=')?;
            let name = name.trim();
            let value = rest.split_whitespace().next()?;
            (!name.is_empty() && !name.contains(' ')).then(|| (name.to_string(), value.to_string()))
        })
        .collect()
}

fn check_measures(name: &str, analysis: MeasAnalysis, own_run: f64) {
    let case = case(name);
    assert!(
        case.measures.len() >= 12,
        "{name}: too few measures recorded"
    );
    let on_reference = measures_on_reference(&case, analysis);
    let (_, stdout) = run(&case);
    let ours = printed(&stdout);
    let value = |results: &[MeasResult], m: &str| {
        (results.iter().find(|r| r.name == m))
            .and_then(|r| r.value)
            .unwrap_or_else(|| panic!("{m}: not measured"))
    };
    for (m, want) in &case.measures {
        let text = ours.get(m).unwrap_or_else(|| panic!("{m}: not printed"));
        assert_eq!(
            decimals(text),
            decimals(&want.printed),
            "{m}: printed {text}, ngspice {}",
            want.printed
        );
        let got: f64 = text.parse().unwrap();
        assert_measure(
            m,
            value(&on_reference, m),
            want,
            SAME_SAMPLES,
            "on ngspice's plot",
        );
        assert_measure(m, got, want, own_run, "on hemospice's run");
    }
    assert!(
        !case.derived_measures.is_empty(),
        "{name}: no DERIV reference"
    );
    for (m, want) in &case.derived_measures {
        let got = value(&on_reference, m);
        assert!(
            (got - want.value).abs() <= SAME_SAMPLES * want.value.abs(),
            "{m}: {got} vs the slope of ngspice's waveform {}",
            want.value
        );
    }
}

#[test]
fn tran_measures_match_the_golden() {
    check_measures("an_meas_tran", MeasAnalysis::Tran, TRAN_MEASURE);
}

#[test]
fn ac_measures_match_the_golden() {
    check_measures("an_meas_ac", MeasAnalysis::Ac, SAME_SAMPLES);
}
