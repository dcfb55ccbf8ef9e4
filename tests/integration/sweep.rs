//! Integration tests: stenosis sweeps. The paper's trends on the default sweep (downstream SBP
//! non-increasing with percent for every default vessel), issue 18's trends on the
//! elastance heart with Young–Tsai stenoses (upstream SBP and MAP rising, pd/pa falling
//! below 0.80), a sweep point equal to the generated stenosed deck,
//! diameter grading narrowing more than area grading, shard + merge reproducing the
//! unsharded output files byte for byte, and the command line's errors and quiet piping.

use hemospice::arterial::{
    build_deck, stenosis_segment_values, ArterialOptions, HeartKind, Stenosis, StenosisMode,
    StenosisModel,
};
use hemospice::circuit::elaborate::elaborate;
use hemospice::metrics::cycle_metrics;
use hemospice::output::Waveforms;
use hemospice::sweep::plan::vessel_sweep;
use hemospice::sweep::report::{csv_text, CONVERGENCE_LIMIT_MMHG, PD_PA_THRESHOLD};
use hemospice::sweep::{run_sweep, Row, Start, SweepResult, SweepSettings};
use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

fn sweep(settings: &SweepSettings) -> SweepResult {
    run_sweep(settings, None, 2, &|| ()).unwrap_or_else(|e| panic!("sweep failed: {e}"))
}

/// The paper's default sweep, run once for every test that needs it.
fn default_sweep() -> &'static SweepResult {
    static RESULT: OnceLock<SweepResult> = OnceLock::new();
    RESULT.get_or_init(|| sweep(&SweepSettings::paper(StenosisMode::Diameter)))
}

/// The elastance heart with Young–Tsai stenoses on the paper's five sweeps, run once.
fn physiology_sweep() -> &'static SweepResult {
    static RESULT: OnceLock<SweepResult> = OnceLock::new();
    RESULT.get_or_init(|| {
        sweep(&SweepSettings::five_sweeps(
            StenosisMode::Diameter,
            HeartKind::Elastance,
            StenosisModel::YoungTsai,
        ))
    })
}

/// How far upstream MAP may fall between grades: the largest dip measured in ngspice is
/// 0.12 mmHg (abd_upper 0 → 30 %); the issue asks for 0.05.
const MILD_MAP_DIP_MMHG: f64 = 0.15;

fn by_percent(rows: &[&Row], f: fn(&Row) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.percent, f(r))).collect()
}

#[test]
fn default_sweep_covers_the_papers_five_vessels_with_a_baseline() {
    let result = default_sweep();
    let expected = [
        ("thoracic", "v(thoracic_2)", "v(thoracic_3)", 7),
        ("abd_upper", "v(abd_upper_in)", "v(abd_upper_1)", 7),
        ("abd_lower", "v(abd_lower_1)", "v(abd_lower_2)", 7),
        ("iliac_r", "v(iliac_r_2)", "v(iliac_r_3)", 7),
        ("femoral_r", "v(femoral_r_2)", "v(femoral_r_3)", 8),
    ];
    for (key, up, down, n) in expected {
        let rows = result.curve(key);
        assert_eq!(rows.len(), n, "{key}: percents incl. 0 %");
        assert!(
            rows.iter().all(|r| r.upstream.probe == up),
            "{key} upstream probe"
        );
        assert!(
            rows.iter().all(|r| r.downstream.probe == down),
            "{key} downstream probe"
        );
        assert_eq!(rows.first().map(|r| r.percent), Some(0.0));
        for r in &rows {
            // Every run is periodic in its reported cycles (spec §5: < 0.5 mmHg), and the
            // flag says whether it is within the sweep's 0.05 mmHg.
            let change = r.max_change_mmhg.unwrap_or(f64::NAN);
            assert!(change < 0.5, "{key} {}%: changed {change} mmHg", r.percent);
            assert_eq!(r.converged, change <= CONVERGENCE_LIMIT_MMHG);
            for s in r.sites() {
                assert!(s.sbp_mmhg > s.map_mmhg && s.map_mmhg > s.dbp_mmhg, "{s:?}");
            }
            // The gradient's mean is the difference of the means; its peak is at least the
            // difference of the peaks.
            let mean = r.upstream.map_mmhg - r.downstream.map_mmhg;
            assert!((r.mean_gradient_mmhg.value - mean).abs() < 1e-9 * mean.abs().max(1.0));
            assert!(r.peak_gradient_mmhg.value >= r.upstream.sbp_mmhg - r.downstream.sbp_mmhg);
            assert!((r.pd_pa - r.downstream.map_mmhg / r.upstream.map_mmhg).abs() < 1e-15);
            // The PWL heart's LV source peaks at the paper's 120 mmHg.
            assert!((r.lv_peak_mmhg.value - 120.0).abs() < 1e-6);
            let co = r.stroke_volume_ml * 60.0 / 0.8 / 1000.0;
            assert!((co - r.cardiac_output_l_per_min).abs() < 1e-9);
            if r.percent == 0.0 {
                assert!((4.5..=6.0).contains(&co), "{key}: healthy CO {co}");
            }
        }
    }
    // The baseline is one healthy run: the femoral probe reads the same at 0 % everywhere.
    let femoral: Vec<f64> = result
        .rows
        .iter()
        .filter(|r| r.percent == 0.0)
        .map(|r| r.femoral.sbp_mmhg)
        .collect();
    assert_eq!(femoral.len(), 5);
    assert!(femoral.windows(2).all(|w| w[0] == w[1]));
}

/// Downstream SBP does not rise with percent in any default sweep (paper, Figs 15–19), and
/// pd/pa falls.
#[test]
fn downstream_sbp_falls_with_percent() {
    let result = default_sweep();
    for v in &result.settings.vessels {
        let rows = result.curve(&v.key);
        let down = by_percent(&rows, |r| r.downstream.sbp_mmhg);
        assert!(
            down.windows(2).all(|w| w[1].1 <= w[0].1),
            "{} downstream SBP not non-increasing: {down:.2?}",
            v.key
        );
        let ratio = by_percent(&rows, |r| r.pd_pa);
        assert!(
            ratio.windows(2).all(|w| w[1].1 < w[0].1),
            "{} pd/pa not falling: {ratio:.3?}",
            v.key
        );
    }
}

/// Issue 18's trends on the elastance heart with Young–Tsai stenoses, in every default
/// sweep: downstream SBP non-increasing; upstream MAP non-decreasing; upstream SBP at the top
/// percent above the healthy one; LV peak non-decreasing at severe grades; pd/pa falling and
/// below 0.80 at the top percent. Two tolerances differ from the issue's, at the
/// mild-grade effects docs/physiology.md explains (measured on the same decks in ngspice 39.3,
/// `golden/research/ngspice_sweep.py`): upstream MAP may dip by [`MILD_MAP_DIP_MMHG`]
/// (abd_upper 0 → 30 %: 91.93 → 91.81, cardiac output −0.8 %), and the LV peak is
/// non-decreasing from 60 % on (iliac_r 50 → 60 %: 122.74 → 122.61). On the paper's PWL
/// heart with linear stenoses upstream SBP is not monotone: `downstream_sbp_falls_with_percent`
/// holds there.
#[test]
fn upstream_sbp_rises_with_percent() {
    let result = physiology_sweep();
    let mut failures = Vec::new();
    for v in &result.settings.vessels {
        let rows = result.curve(&v.key);
        let mut check = |what: &str, ok: bool, values: Vec<(f64, f64)>| {
            if !ok {
                failures.push(format!("{} {what}: {values:.3?}", v.key));
            }
        };
        let down = by_percent(&rows, |r| r.downstream.sbp_mmhg);
        let ok = down.windows(2).all(|w| w[1].1 <= w[0].1);
        check("downstream SBP rises", ok, down);
        let map = by_percent(&rows, |r| r.upstream.map_mmhg);
        let ok = map.windows(2).all(|w| w[1].1 >= w[0].1 - MILD_MAP_DIP_MMHG);
        check("upstream MAP falls", ok, map);
        let up = by_percent(&rows, |r| r.upstream.sbp_mmhg);
        let ok = up.last().map(|l| l.1) > up.first().map(|f| f.1);
        check("upstream SBP at the top not above healthy", ok, up);
        let lv: Vec<(f64, f64)> = by_percent(&rows, |r| r.lv_peak_mmhg.value)
            .into_iter()
            .filter(|p| p.0 >= 60.0)
            .collect();
        let ok = lv.windows(2).all(|w| w[1].1 >= w[0].1);
        check("LV peak falls from 60 %", ok, lv);
        let ratio = by_percent(&rows, |r| r.pd_pa);
        let ok = ratio.windows(2).all(|w| w[1].1 < w[0].1)
            && ratio.last().is_some_and(|l| l.1 < PD_PA_THRESHOLD);
        check("pd/pa not falling below 0.80", ok, ratio);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A cold sweep point is the generated deck: `hemospice arterial --stenosis` and the sweep
/// linearise the expansion loss at the same healthy peak flow, so they give the same numbers.
#[test]
fn a_sweep_point_equals_the_generated_stenosed_deck() {
    let result = sweep(&short(&[("thoracic", &[60.0])], "diameter"));
    let opts = ArterialOptions {
        cycles: 3,
        stenoses: vec![Stenosis {
            key: "thoracic".into(),
            segment: None,
            percent: 60.0,
        }],
        ..ArterialOptions::default()
    };
    let deck = build_deck(&opts).unwrap_or_else(|e| panic!("{e}"));
    let (circuit, _) = elaborate(&deck).unwrap_or_else(|e| panic!("{e}"));
    let mut waves = Waveforms::default();
    hemospice::analysis::transient(&circuit, &mut waves).unwrap_or_else(|e| panic!("{e}"));
    let time = &waves.data[0];
    for (location, probe) in [
        ("upstream", "v(thoracic_2)"),
        ("downstream", "v(thoracic_3)"),
    ] {
        let column = waves.find(probe).unwrap_or_else(|| panic!("{probe}"));
        let sbp = cycle_metrics(time, &waves.data[column], 0.8).map_or(f64::NAN, |m| m.last.max);
        let at = result
            .curve("thoracic")
            .iter()
            .find(|r| r.percent == 60.0)
            .and_then(|r| r.site(location))
            .map_or(f64::NAN, |s| s.sbp_mmhg);
        assert!(
            (sbp - at).abs() < 1e-9,
            "{location}: deck {sbp}, sweep {at}"
        );
    }
}

fn short(vessels: &[(&str, &[f64])], mode: &str) -> SweepSettings {
    SweepSettings {
        vessels: vessels
            .iter()
            .map(|(k, p)| vessel_sweep(k, None, p).unwrap_or_else(|e| panic!("{e}")))
            .collect(),
        stenosis_mode: mode.into(),
        heart: "pwl".into(),
        stenosis_model: "linear".into(),
        baseline_cycles: 3,
        start: Start::Cold,
    }
}

/// Each point's result is a function of its element values only, whatever the worker ran
/// before it: one thread and two threads give the same numbers to the last bit.
#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let settings = short(
        &[("thoracic", &[40.0, 80.0]), ("iliac_r", &[50.0])],
        "diameter",
    );
    let run = |jobs| {
        run_sweep(&settings, None, jobs, &|| ()).unwrap_or_else(|e| panic!("sweep failed: {e}"))
    };
    let (one, two) = (run(1), run(2));
    // A 0 % row per vessel and the three stenosed points.
    assert_eq!(one.rows.len(), 5);
    assert!(
        csv_text(&one.rows) == csv_text(&two.rows),
        "CSV differs between 1 and 2 threads"
    );
}

/// The same on the Young–Tsai path, which builds a deck per point.
#[test]
fn young_tsai_results_do_not_depend_on_the_number_of_threads() {
    let settings = SweepSettings {
        heart: "elastance".into(),
        stenosis_model: "young-tsai".into(),
        ..short(
            &[("thoracic", &[40.0, 80.0]), ("iliac_r", &[50.0])],
            "diameter",
        )
    };
    let run = |jobs| {
        run_sweep(&settings, None, jobs, &|| ()).unwrap_or_else(|e| panic!("sweep failed: {e}"))
    };
    assert!(csv_text(&run(1).rows) == csv_text(&run(2).rows));
}

#[test]
fn diameter_grading_narrows_more_than_area_grading() {
    let percents: &[f64] = &[50.0, 70.0];
    let diameter = sweep(&short(&[("femoral_r", percents)], "diameter"));
    let area = sweep(&short(&[("femoral_r", percents)], "area"));
    for &p in percents {
        let d = stenosis_segment_values("femoral_r", 3, p, StenosisMode::Diameter, 15.0);
        let a = stenosis_segment_values("femoral_r", 3, p, StenosisMode::Area, 15.0);
        let (d, a) = (
            d.unwrap_or_else(|e| panic!("{e}")),
            a.unwrap_or_else(|e| panic!("{e}")),
        );
        assert!(
            d.r > a.r && d.l > a.l && d.c < a.c,
            "{p}%: narrower radius by diameter"
        );
        let down = |r: &SweepResult| {
            r.curve("femoral_r")
                .iter()
                .find(|row| row.percent == p)
                .map_or(f64::NAN, |row| row.downstream.sbp_mmhg)
        };
        assert!(
            down(&diameter) < down(&area),
            "{p}%: downstream SBP by diameter {} should be below area {}",
            down(&diameter),
            down(&area)
        );
    }
    // 75 % of the area is 50 % of the diameter: the same segment values, the same numbers.
    let by_area = sweep(&short(&[("femoral_r", &[75.0])], "area"));
    let by_diameter = sweep(&short(&[("femoral_r", &[50.0])], "diameter"));
    let at = |r: &SweepResult, p: f64| {
        r.curve("femoral_r")
            .iter()
            .find(|row| row.percent == p)
            .map_or(f64::NAN, |row| row.downstream.sbp_mmhg)
    };
    assert!((at(&by_area, 75.0) - at(&by_diameter, 50.0)).abs() < 1e-6);
}

fn hemospice(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run hemospice: {e}"))
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn shards_merged_equal_the_unsharded_run_exactly() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = |name: &str| dir.path().join(name).display().to_string();
    let common = [
        "sweep",
        "--vessel",
        "thoracic",
        "--vessel",
        "femoral_r",
        "--percents",
        "40,70",
        "--cycles",
        "3",
    ];
    let whole = hemospice(&[&common[..], &["--out", &path("whole"), "--jobs", "2"]].concat());
    assert_eq!(
        whole.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&whole.stderr)
    );
    let stderr = String::from_utf8_lossy(&whole.stderr);
    assert!(
        !stderr.contains('\r') && !stderr.contains("eta"),
        "progress bar when piped: {stderr}"
    );
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let out = hemospice(
            &[
                &common[..],
                &[
                    "--out",
                    &path(&format!("s{i}")),
                    "--jobs",
                    "1",
                    "--shard",
                    &shard,
                ],
            ]
            .concat(),
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let merged = hemospice(&[
        "sweep",
        "merge",
        &path("s3"),
        &path("s1"),
        &path("s2"),
        "--out",
        &path("merged"),
    ]);
    assert_eq!(
        merged.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&merged.stderr)
    );
    for file in ["sweep.csv", "sweep.json"] {
        let a = read(&dir.path().join("whole").join(file));
        let b = read(&dir.path().join("merged").join(file));
        assert!(
            a == b,
            "{file}: merged shards differ from the unsharded run"
        );
    }
    let csv = String::from_utf8_lossy(&read(&dir.path().join("whole/sweep.csv"))).to_string();
    assert!(csv.starts_with("vessel,segment,percent,upstream_probe,upstream_sbp_mmhg,"));
    assert!(csv.lines().next().is_some_and(|h| h.ends_with(
        ",pd_pa,lv_peak_mmhg,lv_peak_change_mmhg,stroke_volume_ml,cardiac_output_l_per_min,\
         max_change_mmhg,converged"
    )));
    // A 0 % row per vessel + 2 vessels × 2 percents.
    assert_eq!(csv.lines().count(), 1 + 2 + 4);
    for png in ["sbp_thoracic.png", "sbp_femoral_r.png", "sbp_overview.png"] {
        let decoder = png::Decoder::new(std::io::Cursor::new(read(
            &dir.path().join("whole").join(png),
        )));
        let info = decoder.read_info().unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(
            info.info().width >= 600 && info.info().height >= 400,
            "{png} size"
        );
    }
    // A missing shard is named.
    let partial = hemospice(&[
        "sweep",
        "merge",
        &path("s1"),
        &path("s3"),
        "--out",
        &path("bad"),
    ]);
    assert_eq!(partial.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&partial.stderr).contains("missing shard(s) 2/3"));
}

#[test]
fn bad_sweep_arguments_exit_2_with_the_reason() {
    let cases: [(&[&str], &str); 5] = [
        (&["sweep", "--vessel", "aorta"], "unknown vessel 'aorta'"),
        (
            &["sweep", "--vessel", "thoracic", "--segment", "9"],
            "segments 1..=5",
        ),
        (&["sweep", "--percents", "80:30:10"], "FROM <= TO"),
        (&["sweep", "--shard", "4/3"], "1 <= I <= N"),
        (&["sweep", "--jobs", "0"], "--jobs"),
    ];
    for (args, message) in cases {
        let out = hemospice(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
    }
}
