//! Integration tests: output formats (rawfile, CSV), plots, comparison and cycle metrics.
//!
//! ngspice-based tests run ngspice 39.3 on small decks with analytic answers; they skip when
//! `ngspice` is not on PATH, unless `REQUIRE_NGSPICE=1`, which makes its absence a failure.

use crate::support::have_ngspice;
use hemospice::error::Error;
use hemospice::metrics::{cycle_metrics, detect_period, ml_per_s_to_l_per_min};
use hemospice::output::raw_write::FLUSH_INTERVAL;
use hemospice::output::{
    compare, open_sink, plot_panels, plot_png, read_csv, read_rawfile, read_results, select_plot,
    CompareOptions, CsvWriter, OutputSink, Panel, PlotOptions, RawFormat, RawWriter, Units,
    VarKind, Variable, Waveforms,
};
use std::path::{Path, PathBuf};
use std::process::Command;

fn var(name: &str, kind: VarKind) -> Variable {
    Variable {
        name: name.into(),
        kind,
    }
}

/// A plot with awkward values: tiny, huge, negative, irrational, an exact zero.
fn sample_waves(points: usize) -> Waveforms {
    let vars = vec![
        var("time", VarKind::Time),
        var("v(out)", VarKind::Voltage),
        var("i(v1)", VarKind::Current),
    ];
    let time: Vec<f64> = (0..points).map(|k| k as f64 * 1e-4 / 3.0).collect();
    let v: Vec<f64> = time
        .iter()
        .map(|t| (t * 1e4).sin() * 1e3 + 1e-300)
        .collect();
    let i: Vec<f64> = time.iter().map(|t| -(t * 7e3).cos() / 7.0).collect();
    Waveforms {
        title: "sample deck".into(),
        plotname: "Transient Analysis".into(),
        vars,
        data: vec![time, v, i],
        imag: Vec::new(),
    }
}

fn stream_into(sink: &mut dyn OutputSink, waves: &Waveforms) {
    sink.begin(&waves.title, &waves.plotname, &waves.vars)
        .unwrap();
    for k in 0..waves.len() {
        let point: Vec<f64> = waves.data.iter().map(|c| c[k]).collect();
        sink.push(&point).unwrap();
    }
    sink.finish().unwrap();
}

fn temp_path(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

#[test]
fn binary_rawfile_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "x.raw");
    let waves = sample_waves(5000);
    let mut writer = RawWriter::create(&path, RawFormat::Binary).unwrap();
    stream_into(&mut writer, &waves);
    let plots = read_rawfile(&path).unwrap();
    assert_eq!(plots, vec![waves]);
}

#[test]
fn ascii_rawfile_round_trips_to_sixteen_digits() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "x.raw");
    let waves = sample_waves(300);
    let mut writer = RawWriter::create(&path, RawFormat::Ascii).unwrap();
    stream_into(&mut writer, &waves);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(
        text.contains("\nValues:\n0\t\t0.000000000000000e+00\n"),
        "{text:.400}"
    );
    let back = read_rawfile(&path).unwrap();
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].vars, waves.vars);
    assert_eq!(back[0].title, waves.title);
    for (a, b) in back[0]
        .data
        .iter()
        .flatten()
        .zip(waves.data.iter().flatten())
    {
        // %.15e keeps 16 significant digits: relative error at most 5e-16.
        assert!((a - b).abs() <= 6e-16 * b.abs(), "{a} vs {b}");
    }
}

#[test]
fn header_has_ngspice_fields_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "x.raw");
    let mut writer = RawWriter::create(&path, RawFormat::Binary).unwrap();
    stream_into(&mut writer, &sample_waves(3));
    let bytes = std::fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    let keys: Vec<&str> = text
        .lines()
        .take(8)
        .map(|l| l.split(':').next().unwrap())
        .collect();
    assert_eq!(
        keys,
        [
            "Title",
            "Date",
            "Plotname",
            "Flags",
            "No. Variables",
            "No. Points",
            "Variables",
            "\t0\ttime\ttime"
        ]
    );
    assert!(text.contains("Flags: real\nNo. Variables: 3\nNo. Points: 3 "));
    assert!(text.contains("\t1\tv(out)\tvoltage\n\t2\ti(v1)\tcurrent\nBinary:\n"));
    let data_start = text.find("Binary:\n").unwrap() + "Binary:\n".len();
    assert_eq!(bytes.len() - data_start, 3 * 3 * 8);
}

#[test]
fn several_plots_in_one_file_read_back_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "two.raw");
    let first = sample_waves(10);
    let mut second = sample_waves(4);
    second.plotname = "Second".into();
    for format in [RawFormat::Binary, RawFormat::Ascii] {
        let mut writer = RawWriter::create(&path, format).unwrap();
        stream_into(&mut writer, &first);
        stream_into(&mut writer, &second);
        let plots = read_rawfile(&path).unwrap();
        assert_eq!(plots.len(), 2);
        assert_eq!(plots[0].len(), 10);
        assert_eq!(plots[1].len(), 4);
        assert_eq!(plots[1].plotname, "Second");
    }
}

#[test]
fn failed_run_finished_early_has_matching_point_count() {
    let dir = tempfile::tempdir().unwrap();
    for format in [RawFormat::Binary, RawFormat::Ascii] {
        let path = temp_path(&dir, "failed.raw");
        let waves = sample_waves(100);
        let mut writer = RawWriter::create(&path, format).unwrap();
        writer
            .begin("t", "Transient Analysis", &waves.vars)
            .unwrap();
        for k in 0..7 {
            writer
                .push(&[waves.data[0][k], waves.data[1][k], waves.data[2][k]])
                .unwrap();
        }
        writer.finish().unwrap();
        let back = read_rawfile(&path).unwrap();
        assert_eq!(back[0].len(), 7);
        assert_eq!(back[0].data[1][6], waves.data[1][6]);
    }
}

#[test]
fn killed_run_leaves_a_valid_file_up_to_the_last_flush() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "killed.raw");
    let vars = [var("time", VarKind::Time), var("v(a)", VarKind::Voltage)];
    let mut writer = RawWriter::create(&path, RawFormat::Binary).unwrap();
    writer.begin("t", "Transient Analysis", &vars).unwrap();
    writer.push(&[0.0, 1.0]).unwrap();
    writer.push(&[1.0, 2.0]).unwrap();
    std::thread::sleep(FLUSH_INTERVAL + std::time::Duration::from_millis(50));
    writer.push(&[2.0, 3.0]).unwrap(); // past the flush interval: everything so far hits disk
    writer.push(&[3.0, 4.0]).unwrap(); // still buffered
                                       // No finish: read the file as a crash would leave it.
    let back = read_rawfile(&path).unwrap();
    assert_eq!(back[0].data, vec![vec![0.0, 1.0, 2.0], vec![1.0, 2.0, 3.0]]);
    drop(writer);
}

#[test]
fn truncated_rawfiles_are_errors_naming_the_file_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    for format in [RawFormat::Binary, RawFormat::Ascii] {
        let path = temp_path(&dir, "full.raw");
        let mut writer = RawWriter::create(&path, format).unwrap();
        stream_into(&mut writer, &sample_waves(6));
        let bytes = std::fs::read(&path).unwrap();
        let cut = temp_path(&dir, "cut.raw");
        for len in 0..bytes.len() {
            std::fs::write(&cut, &bytes[..len]).unwrap();
            match read_rawfile(&cut) {
                Ok(plots) => {
                    // Only an ASCII cut inside the last value's digits can still parse.
                    assert_eq!(format, RawFormat::Ascii, "cut at {len} read as {plots:?}");
                    assert_eq!(plots[0].len(), 6);
                }
                Err(e) => assert!(e.to_string().contains("cut.raw"), "{e}"),
            }
        }
        std::fs::write(&cut, &bytes[..bytes.len() - 3]).unwrap();
        let message = read_rawfile(&cut).unwrap_err().to_string();
        assert!(
            message.contains("truncated") || message.contains("not a real number"),
            "{message}"
        );
    }
}

#[test]
fn absurd_header_counts_are_errors_not_aborts() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "huge.raw");
    for (vars, points, data) in [
        ("99999999999999", "1", "Values:\n"),
        ("2", "18446744073709551615", "Values:\n"),
        ("2", "18446744073709551615", "Binary:\n"),
    ] {
        let text = format!(
            "Title: t\nPlotname: p\nFlags: real\nNo. Variables: {vars}\nNo. Points: {points}\n\
             Variables:\n\t0\ttime\ttime\n\t1\tv(a)\tvoltage\n{data}0\t0\n\t1\n"
        );
        std::fs::write(&path, text).unwrap();
        let message = read_rawfile(&path).unwrap_err().to_string();
        assert!(message.contains("huge.raw"), "{message}");
    }
}

#[test]
fn complex_rawfiles_are_read_as_real_and_imaginary_parts() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "ac.raw");
    std::fs::write(
        &path,
        "Title: ac\nDate: x\nPlotname: AC Analysis\nFlags: complex\nNo. Variables: 2\n\
         No. Points: 1\nVariables:\n\t0\tfrequency\tfrequency\n\t1\tv(a)\tvoltage\n\
         Values:\n0\t1.0,0.0\n\t0.5,-0.25\n",
    )
    .unwrap();
    let plots = read_rawfile(&path).unwrap();
    let w = &plots[0];
    assert!(w.is_complex());
    assert_eq!((w.data[0][0], w.imag[0][0]), (1.0, 0.0));
    assert_eq!((w.data[1][0], w.imag[1][0]), (0.5, -0.25));
}

#[test]
fn csv_round_trips_exactly_and_streams_a_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "x.csv");
    let mut waves = sample_waves(200);
    waves.data[1][3] = -0.0;
    waves.data[2][4] = f64::MIN_POSITIVE / 8.0; // subnormal
    let mut writer = CsvWriter::create(&path).unwrap();
    stream_into(&mut writer, &waves);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("time,v(out),i(v1)\n"));
    let back = read_csv(&path).unwrap();
    assert_eq!(back.vars, waves.vars);
    assert_eq!(back.data, waves.data);
    assert!(back.data[1][3].is_sign_negative());
}

#[test]
fn open_sink_picks_the_writer_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    let waves = sample_waves(20);
    for (name, ascii) in [("a.raw", false), ("b.RAW", true), ("c.csv", false)] {
        let path = temp_path(&dir, name);
        let mut sink = open_sink(&path, ascii).unwrap();
        stream_into(sink.as_mut(), &waves);
        let back = read_results(&path).unwrap();
        assert_eq!(back[0].len(), 20, "{name}");
        assert_eq!(back[0].vars, waves.vars, "{name}");
    }
    let ascii = std::fs::read(temp_path(&dir, "b.RAW")).unwrap();
    assert!(String::from_utf8_lossy(&ascii).contains("\nValues:\n"));
    match open_sink(&temp_path(&dir, "d.txt"), false) {
        Err(Error::Usage(m)) => assert!(m.contains(".txt"), "{m}"),
        other => panic!("expected a usage error, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn read_results_detects_rawfiles_by_content() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "results.dat");
    let mut writer = RawWriter::create(&path, RawFormat::Binary).unwrap();
    stream_into(&mut writer, &sample_waves(5));
    assert_eq!(read_results(&path).unwrap()[0].len(), 5);
    let junk = temp_path(&dir, "junk.dat");
    std::fs::write(&junk, "hello world\n").unwrap();
    assert!(read_results(&junk)
        .unwrap_err()
        .to_string()
        .contains("junk.dat"));
}

// ---- ngspice references ----

fn run_ngspice(dir: &Path, deck: &str, raw: &str, ascii: bool) -> PathBuf {
    let cir = dir.join("deck.cir");
    std::fs::write(&cir, deck).unwrap();
    let out = dir.join(raw);
    let mut cmd = Command::new("ngspice");
    cmd.arg("-n")
        .arg("-b")
        .arg("-r")
        .arg(&out)
        .arg(&cir)
        .current_dir(dir);
    if ascii {
        cmd.env("SPICE_ASCIIRAWFILE", "1");
    } else {
        cmd.env_remove("SPICE_ASCIIRAWFILE");
    }
    let result = cmd.output().unwrap();
    assert!(
        out.exists(),
        "ngspice wrote no rawfile: {}",
        String::from_utf8_lossy(&result.stdout)
    );
    out
}

/// RC low-pass driven by a 1 V step (1 ns rise): v(out) = 1 − exp(−t/RC), RC = 1 ms.
const RC_DECK: &str = "RC step: v(out) = 1 - exp(-t/1ms)\n\
V1 in 0 PULSE(0 1 0 1n 1n 1 2)\nR1 in out 1k\nC1 out 0 1u\n.tran 10u 5m\n.end\n";

fn check_rc_step(plot: &Waveforms) {
    assert_eq!(plot.plotname, "Transient Analysis");
    assert_eq!(plot.vars[0].kind, VarKind::Time);
    let out = plot.find("V(OUT)").expect("v(out)");
    let current = plot.find("i(v1)").expect("i(v1)");
    assert_eq!(plot.vars[current].kind, VarKind::Current);
    assert!(plot.len() > 100);
    assert!((plot.data[0].last().unwrap() - 5e-3).abs() < 1e-12);
    for k in 0..plot.len() {
        let t = plot.data[0][k];
        // The step is half-way up at 0.5 ns; shift the analytic answer by that.
        let expected = if t > 0.0 {
            1.0 - (-(t - 0.5e-9).max(0.0) / 1e-3).exp()
        } else {
            0.0
        };
        let v = plot.data[out][k];
        assert!(
            (v - expected).abs() < 1e-4,
            "t={t}: v(out)={v}, expected {expected}"
        );
        if t > 1e-8 {
            // The source delivers (1 − v(out))/R, so i(v1) is negative.
            let i = plot.data[current][k];
            assert!((i + (1.0 - v) / 1e3).abs() < 1e-9, "t={t}: i(v1)={i}");
        }
    }
}

#[test]
fn reads_ngspice_binary_and_ascii_rawfiles() {
    if !have_ngspice() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let binary = read_rawfile(&run_ngspice(dir.path(), RC_DECK, "b.raw", false)).unwrap();
    let ascii = read_rawfile(&run_ngspice(dir.path(), RC_DECK, "a.raw", true)).unwrap();
    assert_eq!(binary.len(), 1);
    assert_eq!(ascii.len(), 1);
    check_rc_step(&binary[0]);
    check_rc_step(&ascii[0]);
    assert_eq!(binary[0].title, "rc step: v(out) = 1 - exp(-t/1ms)");
    // The command line plots ngspice's files too.
    let png = dir.path().join("rc.png");
    let raw = dir.path().join("a.raw");
    let (code, text) = hemospice(&[
        Path::new("plot"),
        &raw,
        Path::new("-o"),
        &png,
        Path::new("--probe"),
        Path::new("v(out)"),
    ]);
    assert_eq!(code, 0, "{text}");
    let (_, _, pixels) = decode_png(&png);
    assert!(count_colour(&pixels, [0, 114, 178]) > 300);
    let report = compare(&binary[0], &ascii[0], &CompareOptions::default());
    assert!(report.passed(), "{report}");
    assert!(
        report.vectors.iter().all(|v| v.max_abs_error < 1e-14),
        "{report}"
    );
}

#[test]
fn reads_ngspice_multi_plot_files_and_selects_the_transient() {
    if !have_ngspice() {
        return;
    }
    let deck = "op then tran\nV1 in 0 DC 2\nR1 in out 1k\nR2 out 0 3k\nC1 out 0 1u\n.op\n.tran 1m 2m\n.end\n";
    let dir = tempfile::tempdir().unwrap();
    for ascii in [false, true] {
        let path = run_ngspice(dir.path(), deck, "m.raw", ascii);
        let plots = read_rawfile(&path).unwrap();
        assert_eq!(plots.len(), 2);
        assert_eq!(plots[0].plotname, "Operating Point");
        // Divider: v(out) = 2 V · 3k/4k = 1.5 V, in the OP and (from the OP) throughout.
        let op_out = plots[0].find("v(out)").unwrap();
        assert!((plots[0].data[op_out][0] - 1.5).abs() < 1e-9);
        let tran = select_plot(plots, None, &path).unwrap();
        assert_eq!(tran.plotname, "Transient Analysis");
        let out = tran.find("v(out)").unwrap();
        assert!(tran.data[out].iter().all(|v| (v - 1.5).abs() < 1e-6));
    }
}

#[test]
fn ngspice_loads_our_rawfiles() {
    if !have_ngspice() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for format in [RawFormat::Binary, RawFormat::Ascii] {
        let raw = dir.path().join("ours.raw");
        let vars = [var("time", VarKind::Time), var("v(a)", VarKind::Voltage)];
        let mut writer = RawWriter::create(&raw, format).unwrap();
        writer.begin("ours", "Transient Analysis", &vars).unwrap();
        for k in 0..7 {
            writer
                .push(&[k as f64 * 1e-3, (k * k) as f64 + 0.25])
                .unwrap();
        }
        writer.finish().unwrap();
        let deck =
            "load ours\n.control\nload ours.raw\nprint length(time)\nprint v(a)[6]\n.endc\n.end\n";
        std::fs::write(dir.path().join("load.cir"), deck).unwrap();
        let out = Command::new("ngspice")
            .args(["-n", "-b", "load.cir"])
            .current_dir(dir.path())
            .output()
            .unwrap();
        let log = String::from_utf8_lossy(&out.stdout);
        assert!(
            log.contains("length(time) = 7.000000e+00"),
            "{format:?}: {log}"
        );
        assert!(log.contains("v(a)[6] = 3.625000e+01"), "{format:?}: {log}");
    }
}

// ---- plots ----

/// Decode a PNG; return (width, height, RGB pixels).
fn decode_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "colour image expected");
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, pixels)
}

fn count_colour(pixels: &[[u8; 3]], rgb: [u8; 3]) -> usize {
    pixels.iter().filter(|p| **p == rgb).count()
}

#[test]
fn plot_png_draws_series_in_their_colours() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_path(&dir, "plot.png");
    let waves = sines(2000, 0.0, 1.0);
    let opts = PlotOptions {
        width: 640,
        height: 400,
        ..PlotOptions::default()
    };
    plot_png(&waves, &[1, 2], &path, &opts).unwrap();
    let (w, h, pixels) = decode_png(&path);
    assert_eq!((w, h), (640, 400));
    let white = count_colour(&pixels, [255, 255, 255]);
    assert!(white > pixels.len() / 2, "mostly white background");
    assert!(white < pixels.len() * 98 / 100, "something is drawn");
    // First and second series colours (Okabe–Ito blue and vermillion) appear as lines.
    assert!(count_colour(&pixels, [0, 114, 178]) > 500);
    assert!(count_colour(&pixels, [213, 94, 0]) > 500);
}

#[test]
fn plot_time_window_and_panels() {
    let dir = tempfile::tempdir().unwrap();
    let waves = sines(3000, 0.0, 1.0);
    let path = temp_path(&dir, "panels.png");
    let panels: Vec<Panel> = ["LV", "aorta", "femoral"]
        .iter()
        .map(|t| Panel {
            title: t.to_string(),
            waves: &waves,
            vectors: vec![1],
        })
        .collect();
    let opts = PlotOptions {
        last_seconds: Some(0.02),
        units: Units::Arterial,
        width: 800,
        height: 900,
        ..PlotOptions::default()
    };
    plot_panels(&panels, &path, &opts).unwrap();
    let (w, h, pixels) = decode_png(&path);
    assert_eq!((w, h), (800, 900));
    // Three charts of one blue series each.
    assert!(count_colour(&pixels, [0, 114, 178]) > 3 * 300);
    // A request past the colour budget is refused, not silently cut.
    let nine = vec![1; 9];
    assert!(plot_png(&waves, &nine, &path, &opts).is_err());
    assert!(plot_png(&waves, &[7], &path, &opts).is_err());
}

// ---- compare ----

/// v(a) = sin(2π·50 t), v(b) = 3 + cos(2π·50 t) on `n` points over [t0, t0 + 0.04].
fn sines(n: usize, t0: f64, gain: f64) -> Waveforms {
    let time: Vec<f64> = (0..n)
        .map(|k| t0 + 0.04 * k as f64 / (n - 1) as f64)
        .collect();
    let w = 2.0 * std::f64::consts::PI * 50.0;
    let a = time.iter().map(|t| gain * (w * t).sin()).collect();
    let b = time.iter().map(|t| gain * (3.0 + (w * t).cos())).collect();
    Waveforms {
        title: "sines".into(),
        plotname: "Transient Analysis".into(),
        vars: vec![
            var("time", VarKind::Time),
            var("v(a)", VarKind::Voltage),
            var("V(B)", VarKind::Voltage),
        ],
        data: vec![time, a, b],
        imag: Vec::new(),
    }
}

#[test]
fn compare_identical_passes_and_scaled_fails() {
    let reference = sines(400, 0.0, 1.0);
    let same = compare(&reference, &reference, &CompareOptions::default());
    assert!(same.passed(), "{same}");
    assert_eq!(
        same.vectors.len(),
        2,
        "v(b) matches V(B) case-insensitively"
    );
    assert!(same.vectors.iter().all(|v| v.max_abs_error == 0.0));

    let scaled = compare(
        &reference,
        &sines(400, 0.0, 1.02),
        &CompareOptions::default(),
    );
    assert!(!scaled.passed(), "{scaled}");
    let b = &scaled.vectors[1];
    // Error of v(b) peaks at 0.02·4 = 0.08 where cos = 1 (t = 0, 0.02, 0.04).
    assert!((b.max_abs_error - 0.08).abs() < 1e-9, "{scaled}");
    assert!(b.time_of_max.abs() < 1e-12 || (b.time_of_max - 0.02).abs() < 1e-4);
    assert!(scaled.to_string().contains("FAIL"));
}

#[test]
fn compare_interpolates_between_shifted_grids() {
    // Other: a finer grid shifted by a non-grid offset, starting later and ending later.
    let reference = sines(201, 0.0, 1.0);
    let other = sines(4001, 0.003_3, 1.0);
    let report = compare(&reference, &other, &CompareOptions::default());
    let (start, end) = report.common_range.unwrap();
    assert!((start - 0.003_3).abs() < 1e-15 && (end - 0.04).abs() < 1e-15);
    // Linear interpolation error ≤ h²/8 · max|f''| = (1e-5)²/8 · (2π·50)² ≈ 1.2e-6.
    for v in &report.vectors {
        assert!(v.max_abs_error < 1.3e-6, "{report}");
        assert!(v.points < 201 && v.points > 160);
    }
    assert!(report.passed(), "{report}");
}

#[test]
fn compare_reports_missing_vectors_and_fails_on_missing_probes() {
    let reference = sines(100, 0.0, 1.0);
    let mut other = reference.clone();
    other.vars[2].name = "v(c)".into();
    let report = compare(&reference, &other, &CompareOptions::default());
    assert_eq!(report.only_in_reference, vec!["V(B)".to_string()]);
    assert_eq!(report.only_in_other, vec!["v(c)".to_string()]);
    assert!(
        report.passed(),
        "unprobed extras are reported, not failures: {report}"
    );
    assert!(report.to_string().contains("only in reference: V(B)"));

    let probed = CompareOptions {
        probes: vec!["v(A)".into(), "v(b)".into(), "v(zz)".into()],
        ..CompareOptions::default()
    };
    let report = compare(&reference, &other, &probed);
    assert!(!report.passed());
    assert_eq!(report.vectors.len(), 1);
    assert_eq!(
        report.failed_probes,
        vec!["v(b)".to_string(), "v(zz)".to_string()]
    );
    assert_eq!(report.missing_probes, vec!["v(zz)".to_string()]);
}

#[test]
fn compare_with_no_time_overlap_fails() {
    let report = compare(
        &sines(50, 0.0, 1.0),
        &sines(50, 1.0, 1.0),
        &CompareOptions::default(),
    );
    assert!(!report.passed());
    assert!(!report.problems.is_empty());
}

// ---- metrics ----

/// A non-uniform time grid over [0, 8] s (steps of 0.4–1.6 ms) that hits every quarter of
/// a 0.8 s period, so the sine's extremes and the triangle's corners are samples.
fn uneven_grid() -> Vec<f64> {
    let mut t = vec![0.0];
    let mut k = 0u64;
    while *t.last().unwrap() < 8.0 - 1e-12 {
        let step: f64 = if k.is_multiple_of(3) { 1.6e-3 } else { 0.4e-3 };
        k += 1;
        t.push((*t.last().unwrap() + step).min(8.0));
    }
    for q in 0..=40 {
        t.push(q as f64 * 0.2);
    }
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    t
}

#[test]
fn sine_pressure_has_known_systolic_diastolic_mean() {
    let t = uneven_grid();
    let w = 2.0 * std::f64::consts::PI / 0.8;
    let p: Vec<f64> = t.iter().map(|t| 93.0 + 27.0 * (w * t).sin()).collect();
    let m = cycle_metrics(&t, &p, 0.8).unwrap();
    assert!((m.last.start - 7.2).abs() < 1e-12 && (m.last.end - 8.0).abs() < 1e-12);
    assert!((m.last.max - 120.0).abs() < 1e-9, "{m:?}");
    assert!((m.last.min - 66.0).abs() < 1e-9, "{m:?}");
    assert!((m.last.pulse - 54.0).abs() < 1e-9);
    assert!((m.last.time_of_max - 7.4).abs() < 1e-9);
    // Trapezoidal mean of a sine over a whole period: 93 up to O(h²) ≈ 27·(wh)²/12 ≈ 1e-4.
    assert!((m.last.mean - 93.0).abs() < 2e-4, "{}", m.last.mean);
    let change = m.change.unwrap();
    assert!(change.mean.abs() < 2e-4 && change.max.abs() < 1e-9);
    assert!((m.previous.unwrap().start - 6.4).abs() < 1e-12);
}

#[test]
fn triangle_flow_mean_is_exact_and_converts_to_litres_per_minute() {
    // Triangle 0 → 500 ml/s → 0 over the first half of each 0.8 s period, then 0: mean is
    // 500/4 = 125 ml/s = 7.5 L/min; the trapezoidal rule is exact on piecewise-linear data
    // sampled at its corners.
    let t = uneven_grid();
    let q: Vec<f64> = t
        .iter()
        .map(|t| {
            let phase = (t / 0.8).fract() * 0.8;
            let phase = if phase > 0.8 - 1e-12 { 0.0 } else { phase };
            if phase <= 0.2 {
                2500.0 * phase
            } else if phase <= 0.4 {
                2500.0 * (0.4 - phase)
            } else {
                0.0
            }
        })
        .collect();
    let m = cycle_metrics(&t, &q, 0.8).unwrap();
    assert!((m.last.mean - 125.0).abs() < 1e-6, "{m:?}");
    assert!((m.last.max - 500.0).abs() < 1e-6);
    assert!(m.last.min.abs() < 1e-9);
    assert!((ml_per_s_to_l_per_min(m.last.mean) - 7.5).abs() < 1e-6);
}

#[test]
fn last_full_cycle_ignores_a_partial_tail_and_needs_one_cycle() {
    // Data to 7.9 s: the last full cycle is [6.4, 7.2].
    let t: Vec<f64> = (0..=7900).map(|k| k as f64 * 1e-3).collect();
    let v: Vec<f64> = t.clone();
    let m = cycle_metrics(&t, &v, 0.8).unwrap();
    assert!((m.last.start - 6.4).abs() < 1e-9 && (m.last.end - 7.2).abs() < 1e-9);
    assert!(
        (m.last.mean - 6.8).abs() < 1e-9,
        "mean of a ramp is its midpoint"
    );
    assert!((m.change.unwrap().mean - 0.8).abs() < 1e-9);
    assert!(cycle_metrics(&t[..700], &v[..700], 0.8).is_none());
}

#[test]
fn detects_the_dominant_period() {
    let t = uneven_grid();
    let w = 2.0 * std::f64::consts::PI / 0.8;
    let p: Vec<f64> = t
        .iter()
        .map(|t| 90.0 + 20.0 * (w * t).sin() + 5.0 * (3.0 * w * t).sin())
        .collect();
    let period = detect_period(&t, &p).unwrap();
    assert!((period - 0.8).abs() < 1e-4, "{period}");
    // Five periods in the data: 1.6 s and 2.4 s correlate as well, 0.8 s must win.
    let short: Vec<usize> = (0..t.len()).filter(|&k| t[k] <= 4.0).collect();
    let t5: Vec<f64> = short.iter().map(|&k| t[k]).collect();
    let p5: Vec<f64> = short.iter().map(|&k| p[k]).collect();
    let period = detect_period(&t5, &p5).unwrap();
    assert!((period - 0.8).abs() < 1e-4, "{period}");
    let flat = vec![1.0; t.len()];
    assert!(detect_period(&t, &flat).is_none());
}

// ---- command line ----

fn hemospice(args: &[&Path]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap_or(-1), text)
}

#[test]
fn compare_command_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, waves: &Waveforms| {
        let path = temp_path(&dir, name);
        let mut sink = open_sink(&path, false).unwrap();
        stream_into(sink.as_mut(), waves);
        path
    };
    let reference = write("ref.raw", &sines(300, 0.0, 1.0));
    let same = write("same.csv", &sines(300, 0.0, 1.0));
    let off = write("off.raw", &sines(300, 0.0, 1.02));
    let p = Path::new;
    let (code, text) = hemospice(&[p("compare"), &reference, &same]);
    assert_eq!(code, 0, "{text}");
    let (code, text) = hemospice(&[p("compare"), &reference, &off]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("FAIL"));
    let (code, text) = hemospice(&[p("compare"), &reference, &temp_path(&dir, "absent.raw")]);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("absent.raw"));
}

#[test]
fn plot_and_metrics_commands_run_on_results() {
    let dir = tempfile::tempdir().unwrap();
    let t = uneven_grid();
    let w = 2.0 * std::f64::consts::PI / 0.8;
    let waves = Waveforms {
        title: "beat".into(),
        plotname: "Transient Analysis".into(),
        vars: vec![
            var("time", VarKind::Time),
            var("v(aorta)", VarKind::Voltage),
            var("i(vlv)", VarKind::Current),
        ],
        data: vec![
            t.clone(),
            t.iter().map(|t| 93.0 + 27.0 * (w * t).sin()).collect(),
            t.iter().map(|t| 100.0 + 50.0 * (w * t).cos()).collect(),
        ],
        imag: Vec::new(),
    };
    let results = temp_path(&dir, "beat.raw");
    let mut sink = open_sink(&results, true).unwrap();
    stream_into(sink.as_mut(), &waves);
    let png = temp_path(&dir, "beat.png");
    let p = Path::new;
    let (code, text) = hemospice(&[
        p("plot"),
        &results,
        p("-o"),
        &png,
        p("--last"),
        p("1.6"),
        p("--units"),
        p("mmhg"),
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(decode_png(&png).0 > 0);
    let (code, text) = hemospice(&[p("metrics"), &results, p("--json")]);
    assert_eq!(code, 0, "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let aorta = &json["vectors"][0]["cycles"]["last"];
    assert!(
        (aorta["max"].as_f64().unwrap() - 120.0).abs() < 1e-6,
        "{json}"
    );
    let flow = json["vectors"][1]["mean_l_per_min"].as_f64().unwrap();
    assert!((flow - 6.0).abs() < 1e-3, "100 ml/s = 6 L/min: {json}");
    let (code, text) = hemospice(&[p("metrics"), &results, p("--period"), p("auto")]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("v(aorta)"));
    let (code, _) = hemospice(&[p("metrics"), &results, p("--probe"), p("v(nowhere)")]);
    assert_eq!(code, 2);
}
