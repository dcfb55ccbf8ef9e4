//! `hemospice impedance`: its input resistance against the resistive network read from the
//! deck it writes (capacitors open, inductors shorts: solved here by nodal analysis, not by
//! the engine), its |Z| against ngspice 39.3 running the same deck, and its usage errors.

use super::support::have_ngspice;
use hemospice::output::{read_csv, read_rawfile};
use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};
use std::sync::OnceLock;

fn hemospice(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("hemospice: {e}"))
}

/// One run of `hemospice impedance -o out` on the default model: its directory and stdout.
fn default_run() -> &'static (tempfile::TempDir, String) {
    static RUN: OnceLock<(tempfile::TempDir, String)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = hemospice(dir.path(), &["impedance", "--heart-removed", "-o", "out"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (dir, String::from_utf8_lossy(&out.stdout).into_owned())
    })
}

/// The number after `label` on its line of the report (the mmHg·s/ml column).
fn reported(stdout: &str, label: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with(label))
        .unwrap_or_else(|| panic!("no `{label}` in\n{stdout}"));
    line[line.find(label).unwrap_or(0) + label.len()..]
        .split_whitespace()
        .next()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("no number in `{line}`"))
}

/// An element value: the generator writes plain numbers (no SPICE scale suffix).
fn value(token: &str) -> f64 {
    token
        .parse()
        .unwrap_or_else(|_| panic!("`{token}` is not a plain number"))
}

/// Input resistance between `input` and ground of the deck's DC network: inductors short
/// their nodes together, capacitors and current sources are open, resistors conduct.
fn dc_input_resistance(deck: &str, input: &str) -> f64 {
    let cards: Vec<Vec<String>> = deck
        .lines()
        .filter(|l| !l.starts_with('*') && !l.starts_with('.') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split_whitespace().map(str::to_ascii_lowercase).collect())
        .collect();
    // Union-find over node names; inductors merge their nodes.
    let mut parent: HashMap<String, String> = HashMap::new();
    fn root(parent: &mut HashMap<String, String>, n: &str) -> String {
        let mut n = n.to_string();
        while let Some(p) = parent.get(&n).cloned() {
            if p == n {
                break;
            }
            n = p;
        }
        n
    }
    for c in &cards {
        for n in &c[1..3] {
            parent.entry(n.clone()).or_insert_with(|| n.clone());
        }
    }
    for c in cards.iter().filter(|c| c[0].starts_with('l')) {
        let (a, b) = (root(&mut parent, &c[1]), root(&mut parent, &c[2]));
        if a != b {
            // Keep ground as the representative of its class.
            if b == "0" {
                parent.insert(a, b);
            } else {
                parent.insert(b, a);
            }
        }
    }
    let ground = root(&mut parent, "0");
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut edges = Vec::new();
    for c in cards.iter().filter(|c| c[0].starts_with('r')) {
        let (a, b) = (root(&mut parent, &c[1]), root(&mut parent, &c[2]));
        if a == b {
            continue; // shorted by an inductor (the ascending aorta's damping resistors)
        }
        let mut slot = |n: String| {
            (n != ground).then(|| {
                let next = index.len();
                *index.entry(n).or_insert(next)
            })
        };
        edges.push((slot(a), slot(b), 1.0 / value(&c[3])));
    }
    let n = index.len();
    let mut g = vec![vec![0.0f64; n + 1]; n];
    for &(a, b, y) in &edges {
        if let Some(a) = a {
            g[a][a] += y;
        }
        if let Some(b) = b {
            g[b][b] += y;
        }
        if let (Some(a), Some(b)) = (a, b) {
            g[a][b] -= y;
            g[b][a] -= y;
        }
    }
    let k = index[&root(&mut parent, input)];
    g[k][n] = 1.0; // 1 A injected at the input
                   // Gaussian elimination with partial pivoting on the augmented matrix.
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| g[i][col].abs().total_cmp(&g[j][col].abs()))
            .unwrap();
        g.swap(col, pivot);
        let pivot_row = g[col].clone();
        for row in g.iter_mut().skip(col + 1) {
            let f = row[col] / pivot_row[col];
            if f != 0.0 {
                for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let mut v = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|c| g[row][c] * v[c]).sum();
        v[row] = (g[row][n] - s) / g[row][row];
    }
    v[k]
}

#[test]
fn input_resistance_is_the_resistive_networks_input_resistance() {
    let (dir, stdout) = default_run();
    let deck = std::fs::read_to_string(dir.path().join("out/impedance.cir")).unwrap();
    let expected = dc_input_resistance(&deck, "aortic_root");
    let got = reported(stdout, "input resistance Z(0)");
    assert!(
        (got / expected - 1.0).abs() < 0.01,
        "Z(0) = {got}, network {expected}"
    );
    // The dyn·s/cm^5 column is the same figure times 1333.22.
    assert!(stdout.contains("dyn·s/cm^5"));
    // |Z| at the sweep's lowest frequency approaches Z(0) from below.
    let csv = read_csv(&dir.path().join("out/impedance.csv")).unwrap();
    let low = csv.data[1][0];
    assert!(
        low < expected && low > 0.5 * expected,
        "{low} vs {expected}"
    );
}

#[test]
fn modulus_agrees_with_ngspice_at_every_frequency() {
    if !have_ngspice() {
        return;
    }
    let (dir, _) = default_run();
    let out = dir.path().join("out");
    let run = Command::new("ngspice")
        .args(["-n", "-b", "-r", "n.raw", "impedance.cir"])
        .current_dir(&out)
        .output()
        .unwrap();
    let plots = read_rawfile(&out.join("n.raw"))
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&run.stdout)));
    let ac = plots
        .iter()
        .find(|p| p.plotname == "AC Analysis")
        .expect("an AC plot");
    let k = ac.find("v(aortic_root)").expect("v(aortic_root)");
    let ours = read_csv(&out.join("impedance.csv")).unwrap();
    assert_eq!(ours.vars[1].name, "mag(z)");
    assert_eq!(ours.len(), ac.len());
    assert!(ac.len() > 100, "{} frequencies", ac.len());
    for i in 0..ac.len() {
        let f = ac.data[0][i];
        assert!((ours.data[0][i] / f - 1.0).abs() < 1e-12, "frequency {i}");
        let theirs = ac.data[k][i].hypot(ac.imag[k][i]);
        let mine = ours.data[1][i];
        assert!(
            (mine / theirs - 1.0).abs() < 1e-6,
            "|Z({f} Hz)|: ours {mine}, ngspice {theirs}"
        );
    }
}

#[test]
fn report_png_and_figures_are_physiological_in_shape() {
    let (dir, stdout) = default_run();
    let png = std::fs::read(dir.path().join("out/impedance.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let r0 = reported(stdout, "input resistance Z(0)");
    let zc = reported(stdout, "characteristic impedance (2-12 Hz)");
    // The characteristic impedance is a small fraction of the peripheral resistance.
    assert!(zc > 0.0 && zc < 0.2 * r0, "Zc {zc}, R {r0}");
    let csv = read_csv(&dir.path().join("out/impedance.csv")).unwrap();
    let (f, m, p) = (&csv.data[0], &csv.data[1], &csv.data[2]);
    // The mean over 2-12 Hz lies between the band's extreme moduli.
    let band = || (0..f.len()).filter(|&i| (2.0..=12.0).contains(&f[i]));
    let lo = band().map(|i| m[i]).fold(f64::INFINITY, f64::min);
    let hi = band().map(|i| m[i]).fold(0.0, f64::max);
    assert!(lo <= zc * 1.0001 && zc <= hi * 1.0001, "{lo} {zc} {hi}");
    // The phase starts negative (compliance dominates at low frequency).
    assert!(p[0] < 0.0, "phase at {} Hz: {}", f[0], p[0]);
    assert!(stdout.contains("first minimum of |Z|") && stdout.contains("phase first crosses"));
}

#[test]
fn bad_options_exit_2_naming_the_option() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (&["impedance", "--points", "0"][..], "points per decade"),
        (&["impedance", "--fstart", "0"][..], "start frequency"),
        (&["impedance", "--fstop", "0.01"][..], "stop frequency"),
        (&["impedance", "--heart-rate", "10"][..], "heart rate"),
        (&["impedance", "--stenosis", "aorta:50"][..], "valid keys"),
        (&["impedance", "--stenosis", "thoracic:150"][..], "stenosis"),
        (&["impedance", "--points", "many"][..], "invalid value"),
    ] {
        let out = hemospice(dir.path(), args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
    assert!(!dir.path().join("impedance-output").exists());
}
