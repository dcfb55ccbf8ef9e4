//! Output of complex (`.ac`) plots: the CSV's magnitude/phase columns against the rawfile's
//! complex values, an RC low-pass's −3 dB point at 1/(2πRC) read from the CSV, and the Bode
//! PNG of `hemospice plot`.

use hemospice::output::{read_csv, read_rawfile};
use std::path::Path;
use std::process::{Command, Output};

const R: f64 = 1e3;
const C: f64 = 1e-6;

fn rc_deck() -> String {
    format!(
        "rc low-pass\nV1 in 0 DC 0 AC 1\nR1 in out {R}\nC1 out 0 {C}\n.ac dec 100 1 100k\n.end\n"
    )
}

fn hemospice(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("hemospice: {e}"));
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn rc_results() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc.cir"), rc_deck()).unwrap();
    hemospice(dir.path(), &["run", "rc.cir", "-o", "rc.csv"]);
    hemospice(dir.path(), &["run", "rc.cir", "-o", "rc.raw"]);
    dir
}

#[test]
fn csv_columns_are_modulus_and_phase_of_the_rawfile_values() {
    let dir = rc_results();
    let csv = read_csv(&dir.path().join("rc.csv")).unwrap();
    let raw = read_rawfile(&dir.path().join("rc.raw")).unwrap();
    let ac = &raw[0];
    assert!(ac.is_complex());
    assert_eq!(csv.vars[0].name, "frequency");
    assert_eq!(csv.len(), ac.len());
    for name in ["v(in)", "v(out)"] {
        let k = ac.find(name).unwrap();
        let m = csv.find(&format!("mag({name})")).unwrap();
        let p = csv.find(&format!("phase({name})")).unwrap();
        for i in 0..ac.len() {
            let (re, im) = (ac.data[k][i], ac.imag[k][i]);
            assert_eq!(csv.data[0][i], ac.data[0][i]);
            assert_eq!(csv.data[m][i], re.hypot(im), "{name} at {i}");
            assert_eq!(csv.data[p][i], im.atan2(re).to_degrees(), "{name} at {i}");
        }
    }
}

#[test]
fn rc_low_pass_is_3db_down_at_its_corner_frequency() {
    let dir = rc_results();
    let csv = read_csv(&dir.path().join("rc.csv")).unwrap();
    let f = &csv.data[0];
    let m = &csv.data[csv.find("mag(v(out))").unwrap()];
    let p = &csv.data[csv.find("phase(v(out))").unwrap()];
    let half_power = std::f64::consts::FRAC_1_SQRT_2;
    let i = m.iter().position(|&x| x < half_power).unwrap();
    // Interpolate the crossing linearly in log f.
    let t = (m[i - 1] - half_power) / (m[i - 1] - m[i]);
    let corner = (f[i - 1].ln() + t * (f[i].ln() - f[i - 1].ln())).exp();
    let exact = 1.0 / (2.0 * std::f64::consts::PI * R * C);
    assert!((corner / exact - 1.0).abs() < 1e-3, "{corner} vs {exact}");
    let phase = p[i - 1] + t * (p[i] - p[i - 1]);
    assert!((phase + 45.0).abs() < 0.1, "{phase}");
    // Every point against |H| = 1/sqrt(1 + (f/fc)²), arg H = −atan(f/fc).
    for j in 0..f.len() {
        let x = f[j] / exact;
        assert!(
            (m[j] * (1.0 + x * x).sqrt() - 1.0).abs() < 1e-9,
            "at {} Hz",
            f[j]
        );
        assert!(
            (p[j] + x.atan().to_degrees()).abs() < 1e-7,
            "at {} Hz",
            f[j]
        );
    }
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let word =
        |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    (word(16), word(20))
}

#[test]
fn plot_of_an_ac_rawfile_is_a_bode_png() {
    let dir = rc_results();
    hemospice(dir.path(), &["plot", "rc.raw", "-o", "db.png"]);
    hemospice(
        dir.path(),
        &[
            "plot",
            "rc.raw",
            "-o",
            "lin.png",
            "--magnitude",
            "linear",
            "--probe",
            "v(out)",
            "--width",
            "800",
            "--height",
            "600",
        ],
    );
    assert_eq!(png_size(&dir.path().join("db.png")), (1200, 800));
    assert_eq!(png_size(&dir.path().join("lin.png")), (800, 600));
    let out = Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .args(["plot", "rc.raw", "-o", "x.png", "--last", "1"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--last"));
}

/// A deck with `.op`, `.dc`, `.ac` and `.tran` written to CSV: one file per plot, named by
/// its analysis, each holding the values of the matching plot of the rawfile.
#[test]
fn csv_of_several_analyses_is_one_file_per_plot() {
    let dir = tempfile::tempdir().unwrap();
    let deck = format!(
        "all analyses\nV1 in 0 DC 1 AC 1 PULSE(0 1 0 1u 1u 0.5m 1m)\nR1 in out {R}\n\
         C1 out 0 {C}\n.tran 10u 2m\n.op\n.dc V1 0 2 0.5\n.ac dec 5 10 100k\n.end\n"
    );
    std::fs::write(dir.path().join("all.cir"), deck).unwrap();
    hemospice(dir.path(), &["run", "all.cir", "-o", "all.csv"]);
    hemospice(dir.path(), &["run", "all.cir", "-o", "all.raw"]);
    assert!(!dir.path().join("all.csv").exists());
    let raw = read_rawfile(&dir.path().join("all.raw")).unwrap();
    let kinds = ["ac", "dc", "op", "tran"];
    assert_eq!(raw.len(), kinds.len());
    for (plot, kind) in raw.iter().zip(kinds) {
        let csv = read_csv(&dir.path().join(format!("all.{kind}.csv"))).unwrap();
        assert_eq!(csv.len(), plot.len(), "{kind}");
        for (name, column) in plot.vars.iter().zip(&plot.data).skip(1) {
            let expected: Vec<f64> = match plot.is_complex() {
                true => {
                    let k = plot.find(&name.name).unwrap();
                    (0..plot.len())
                        .map(|i| plot.data[k][i].hypot(plot.imag[k][i]))
                        .collect()
                }
                false => column.clone(),
            };
            let header = match plot.is_complex() {
                true => format!("mag({})", name.name),
                false => name.name.clone(),
            };
            let c = csv
                .find(&header)
                .unwrap_or_else(|| panic!("{kind}: {header}"));
            assert_eq!(csv.data[c], expected, "{kind}: {header}");
        }
    }
}
