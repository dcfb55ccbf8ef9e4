//! Command-line behaviour of the `hemospice` binary: exit codes and messages for bad usage
//! (missing files, unknown vectors, unwritable outputs, decks without `.tran`).

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_hemospice");

const RC: &str =
    "rc\nV1 in 0 PULSE(0 1 0 1u 1u 1m 2m)\nR1 in out 1k\nC1 out 0 1u\n.tran 10u 1m\n.end\n";

/// Run the binary in `dir`: its exit code and standard error.
pub fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out: Output = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hemospice");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn missing_deck_file_exits_2_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = run_in(dir.path(), &["check", "nope.cir"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("nope.cir"), "{err}");
    assert!(err.contains("cannot read file"), "{err}");
}

#[test]
fn unknown_subcommand_and_missing_argument_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(run_in(dir.path(), &["frobnicate"]).0, Some(2));
    assert_eq!(run_in(dir.path(), &["run"]).0, Some(2));
}

#[test]
fn run_without_an_analysis_exits_2_with_advice() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("op.cir"), "op\nV1 1 0 1\nR1 1 0 1k\n.end\n").unwrap();
    let (code, err) = run_in(dir.path(), &["run", "op.cir"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no analysis card"), "{err}");
}

#[test]
fn unwritable_output_exits_2_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc.cir"), RC).unwrap();
    let (code, err) = run_in(dir.path(), &["run", "rc.cir", "-o", "no/such/dir/x.raw"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no/such/dir/x.raw"), "{err}");
}

#[test]
fn unknown_probe_exits_2_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc.cir"), RC).unwrap();
    let args = [
        "run",
        "rc.cir",
        "-o",
        "x.raw",
        "--plot",
        "x.png",
        "--probe",
        "v(nowhere)",
    ];
    let (code, err) = run_in(dir.path(), &args);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("v(nowhere)"), "{err}");
}

#[test]
fn good_deck_runs_with_exit_0() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc.cir"), RC).unwrap();
    let (code, err) = run_in(dir.path(), &["run", "rc.cir", "-o", "x.raw"]);
    assert_eq!(code, Some(0), "{err}");
    let plots = hemospice::output::read_rawfile(&dir.path().join("x.raw")).unwrap();
    let last = *plots[0].data[0].last().unwrap();
    assert!((last - 1e-3).abs() < 1e-12, "ended at {last}");
}

/// A reader that goes away (`| head -1`) ends the output quietly: exit 0, no panic.
#[test]
fn closed_stdout_pipe_is_a_normal_end() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rc.cir"), RC).unwrap();
    let (code, err) = run_in(dir.path(), &["run", "rc.cir", "-o", "rc.raw"]);
    assert_eq!(code, Some(0), "{err}");
    for args in [
        &["compare", "rc.raw", "rc.raw"][..],
        &["metrics", "rc.raw", "--period", "0.0005"][..],
        &["check", "rc.cir"][..],
        &["arterial"][..],
    ] {
        let mut child = Command::new(BIN)
            .args(args)
            .current_dir(dir.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Close the read end before the child writes (if it wrote first, the pipe took it).
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
