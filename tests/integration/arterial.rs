//! Integration tests: the arterial generator. The committed `netlists/arterial.cir` is the
//! generator's default output (drift), emitted decks parse back to the same AST, and the
//! default deck simulated by our engine shows the paper's verification and the physiological
//! targets of docs/arterial-model.md ("What the model shows"), measured from the simulated
//! waveforms; a stenosis' linearised
//! expansion loss reproduces the quadratic drop at its simulated peak flow; the same deck in
//! ngspice gives the same systolic/diastolic pressures along the aorta. The default deck's
//! mean pulmonary flow balances its aortic flow, without a pulmonary-valve spike. The
//! elastance heart's closed loop meets issue 18's healthy targets in ngspice and in
//! hemospice, and a Young–Tsai stenosis deck runs in ngspice.

use crate::support::have_ngspice;
use hemospice::arterial::{
    build_deck, deck_text, ArterialOptions, HeartKind, Stenosis, StenosisMode, StenosisModel,
    ValveKind,
};
use hemospice::output::Waveforms;
use hemospice::parse::parse_str;
use std::path::Path;
use std::process::Command;

const NETLIST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/netlists/arterial.cir");

fn text_of(opts: &ArterialOptions) -> String {
    deck_text(opts).unwrap_or_else(|e| panic!("deck_text: {e}"))
}

#[test]
fn committed_netlist_is_the_default_output() {
    let committed = std::fs::read_to_string(NETLIST).unwrap_or_default();
    let generated = text_of(&ArterialOptions::default());
    assert!(
        committed == generated,
        "netlists/arterial.cir differs from `hemospice arterial`: regenerate it with \
         `cargo run -- arterial -o netlists/arterial.cir`"
    );
}

fn assert_round_trip(opts: &ArterialOptions) {
    let deck = build_deck(opts).unwrap_or_else(|e| panic!("build_deck: {e}"));
    let text = deck.to_string();
    let parsed = parse_str(&text, "arterial.cir").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(parsed.deck.title, deck.title);
    assert_eq!(parsed.deck.items.len(), deck.items.len());
    for (i, (a, b)) in parsed.deck.items.iter().zip(&deck.items).enumerate() {
        assert_eq!(a, b, "item {i} differs after parse(emit(ast))");
    }
    assert!(parsed.deck == deck);
}

#[test]
fn default_deck_parses_back_to_the_same_ast() {
    assert_round_trip(&ArterialOptions::default());
}

#[test]
fn stenosed_ideal_valve_deck_parses_back_to_the_same_ast() {
    let opts = ArterialOptions {
        valves: ValveKind::Ideal,
        heart: HeartKind::Pwl,
        wall_motion: false,
        heart_rate_bpm: 90.0,
        cycles: 4,
        stenoses: vec![
            Stenosis {
                key: "femoral_r".into(),
                segment: None,
                percent: 50.0,
            },
            Stenosis {
                key: "thoracic".into(),
                segment: Some(2),
                percent: 33.3,
            },
        ],
        stenosis_mode: StenosisMode::Area,
        stenosis_model: StenosisModel::Linear,
    };
    assert_round_trip(&opts);
}

/// The elastance heart's and a Young–Tsai stenosis' B/F cards survive parse(emit(ast)).
#[test]
fn elastance_young_tsai_deck_parses_back_to_the_same_ast() {
    assert_round_trip(&ArterialOptions {
        heart: HeartKind::Elastance,
        stenosis_model: StenosisModel::YoungTsai,
        stenoses: vec![Stenosis {
            key: "abd_lower".into(),
            segment: None,
            percent: 60.0,
        }],
        ..ArterialOptions::default()
    });
}

#[test]
fn committed_netlist_elaborates_with_the_interface_names() {
    let loaded = hemospice::load(Path::new(NETLIST)).unwrap_or_else(|e| panic!("{e}"));
    let c = &loaded.circuit;
    for node in [
        "lv",
        "rv",
        "la",
        "ra",
        "aortic_root",
        "asc_aorta_27",
        "thoracic_5",
        "femoral_r_5",
    ] {
        assert!(c.nodes.iter().any(|n| n == node), "node {node} missing");
    }
    assert!(c.vsources.iter().any(|v| v.name == "vlv"));
    assert!(c.vsources.iter().any(|v| v.name == "vrv"));
    assert_eq!(c.diodes.len(), 4, "four valves");
    // 135 arterial segments (R, L and C each) plus the return path and beds.
    let segment_inductors = c.inductors.iter().filter(|l| l.name != "lpa").count();
    assert_eq!(segment_inductors, 135);
}

const PERIOD: f64 = 0.8;

/// The aortic path of the paper's Fig. 3, heart first.
const AORTIC_PATH: [&str; 6] = [
    "v(asc_aorta_27)",
    "v(thoracic_5)",
    "v(abd_upper_2)",
    "v(abd_lower_3)",
    "v(iliac_r_6)",
    "v(femoral_r_5)",
];

/// Simulate a generated deck with our engine, in memory.
fn simulate(opts: &ArterialOptions) -> Waveforms {
    let deck = build_deck(opts).unwrap_or_else(|e| panic!("build_deck: {e}"));
    let (circuit, _) =
        hemospice::circuit::elaborate::elaborate(&deck).unwrap_or_else(|e| panic!("{e}"));
    let mut waves = Waveforms::default();
    hemospice::analysis::transient(&circuit, &mut waves).unwrap_or_else(|e| panic!("{e}"));
    waves
}

/// One cycle of a vector: (max, min, time-weighted mean).
#[derive(Debug, Clone, Copy)]
struct Cycle {
    max: f64,
    min: f64,
    mean: f64,
}

/// Statistics of `name` over the cycle ending `cycles_back` periods before the run's end.
fn cycle(waves: &Waveforms, name: &str, cycles_back: f64) -> Cycle {
    let time = &waves.data[0];
    let i = waves
        .find(name)
        .unwrap_or_else(|| panic!("{name} not saved"));
    let t1 = time.last().copied().unwrap_or(0.0) - cycles_back * PERIOD;
    // ngspice's first saved point can sit just after TSTART.
    let t0 = (t1 - PERIOD).max(time.first().copied().unwrap_or(0.0));
    let s = hemospice::metrics::cycle_stats(time, &waves.data[i], t0, t1)
        .unwrap_or_else(|| panic!("{name}: no full cycle"));
    Cycle {
        max: s.max,
        min: s.min,
        mean: s.mean,
    }
}

fn last(waves: &Waveforms, name: &str) -> Cycle {
    cycle(waves, name, 0.0)
}

/// The dicrotic notch of one cycle `[t0, t1]`: a local minimum in the falling limb after the
/// systolic peak, followed by a local maximum at least `min_rebound` mmHg above it, both
/// before the pressure falls to its diastolic value. Returns (notch time, notch pressure,
/// rebound pressure) of the deepest such pair.
fn dicrotic_notch(
    time: &[f64],
    v: &[f64],
    t0: f64,
    t1: f64,
    min_rebound: f64,
) -> Option<(f64, f64, f64)> {
    let idx: Vec<usize> = (0..time.len())
        .filter(|&i| time[i] >= t0 && time[i] <= t1)
        .collect();
    let peak = *idx.iter().max_by(|&&a, &&b| v[a].total_cmp(&v[b]))?;
    let dia = v[peak..=*idx.last()?]
        .iter()
        .copied()
        .fold(f64::MAX, f64::min);
    let mut best: Option<(f64, f64, f64)> = None;
    let mut low = peak;
    for &i in idx.iter().filter(|&&i| i > peak) {
        if v[i] < v[low] {
            low = i;
        }
        let rebound = v[i] - v[low];
        if rebound >= min_rebound && v[low] > dia + 5.0 && best.is_none_or(|b| rebound > b.2 - b.1)
        {
            best = Some((time[low], v[low], v[i]));
        }
    }
    best
}

/// The paper's verification on our engine: Fig. 13 pressures with a dicrotic notch, the
/// Fig. 3 amplification, cardiac output and a periodic steady state with margin.
#[test]
fn default_deck_passes_the_papers_verification() {
    let waves = hemospice::simulate_file(Path::new(NETLIST)).unwrap_or_else(|e| panic!("{e}"));
    let asc = last(&waves, "v(asc_aorta_27)");
    assert!(
        (115.0..=125.0).contains(&asc.max),
        "ascending SBP {}",
        asc.max
    );
    assert!(
        (63.0..=73.0).contains(&asc.min),
        "ascending DBP {}",
        asc.min
    );

    let time = &waves.data[0];
    let t1 = time.last().copied().unwrap_or(0.0);
    let v = &waves.data[waves.find("v(asc_aorta_27)").unwrap_or(0)];
    let notch = dicrotic_notch(time, v, t1 - PERIOD, t1, 2.0);
    let (t_notch, p_notch, p_rebound) = notch.unwrap_or_else(|| panic!("no dicrotic notch"));
    // The notch follows valve closure (LV falls below the aorta at ~0.30 s into the beat).
    let phase = t_notch - (t1 - PERIOD);
    assert!(
        (0.25..0.45).contains(&phase),
        "notch at {phase} s into the beat"
    );
    assert!(p_notch > asc.min + 5.0 && p_rebound < asc.max, "{notch:?}");

    let stats: Vec<Cycle> = AORTIC_PATH.iter().map(|n| last(&waves, n)).collect();
    for (w, names) in stats.windows(2).zip(AORTIC_PATH.windows(2)) {
        assert!(
            w[1].max >= w[0].max,
            "SBP falls from {} to {}: {w:?}",
            names[0],
            names[1]
        );
        assert!(
            w[1].mean <= w[0].mean,
            "MAP rises from {} to {}: {w:?}",
            names[0],
            names[1]
        );
    }
    assert!(
        stats[5].max >= stats[0].max + 10.0,
        "femoral amplification {stats:?}"
    );
    let fall = stats[0].mean - stats[5].mean;
    assert!(fall > 0.0 && fall < 10.0, "mean falls slightly: {fall}");
    // Pulse pressure grows distally.
    assert!(stats[5].max - stats[5].min > 2.0 * (stats[0].max - stats[0].min));

    let co = -last(&waves, "i(vlv)").mean * 0.06;
    assert!((4.5..=6.0).contains(&co), "cardiac output {co} L/min");

    for name in AORTIC_PATH
        .iter()
        .chain(&["v(radial_r_5)", "v(int_carotid_r_5)"])
    {
        let (a, b) = (last(&waves, name), cycle(&waves, name, 1.0));
        assert!(
            (a.max - b.max).abs() < 0.2 && (a.min - b.min).abs() < 0.2,
            "{name} not periodic: {a:?} vs {b:?}"
        );
    }
}

/// The wall-motion sources raise distal systolic pressure (and barely move the mean).
#[test]
fn wall_motion_raises_distal_systolic_pressure() {
    let with = simulate(&ArterialOptions::default());
    let without = simulate(&ArterialOptions {
        wall_motion: false,
        ..ArterialOptions::default()
    });
    for name in ["v(abd_lower_3)", "v(iliac_r_6)", "v(femoral_r_5)"] {
        let (a, b) = (last(&with, name), last(&without, name));
        assert!(
            a.max >= b.max + 2.0,
            "{name}: SBP {} with, {} without",
            a.max,
            b.max
        );
        assert!(
            (a.mean - b.mean).abs() < 1.0,
            "{name}: MAP {} vs {}",
            a.mean,
            b.mean
        );
    }
}

/// The default deck and the same deck with a 50 % thoracic stenosis (segment 3), simulated.
fn healthy_and_thoracic_50() -> (Waveforms, Waveforms) {
    let healthy = simulate(&ArterialOptions::default());
    let stenosed = simulate(&ArterialOptions {
        stenoses: vec![Stenosis {
            key: "thoracic".into(),
            segment: None,
            percent: 50.0,
        }],
        ..ArterialOptions::default()
    });
    (healthy, stenosed)
}

/// A 50 % thoracic stenosis (segment 3): pressure downstream falls below the healthy value.
#[test]
fn thoracic_stenosis_lowers_downstream_systolic_pressure() {
    let (healthy, stenosed) = healthy_and_thoracic_50();
    let (h, s) = (
        last(&healthy, "v(thoracic_3)"),
        last(&stenosed, "v(thoracic_3)"),
    );
    assert!(
        s.max < h.max - 1.0,
        "downstream SBP {} vs healthy {}",
        s.max,
        h.max
    );
    let (h, s) = (
        last(&healthy, "v(abd_lower_3)"),
        last(&stenosed, "v(abd_lower_3)"),
    );
    assert!(s.max < h.max, "distal SBP {} vs healthy {}", s.max, h.max);
}

/// A 50 % thoracic stenosis raises SBP at the node feeding it (measured: 123.27 → 124.36
/// mmHg; without the expansion loss, Poiseuille R alone, it fell to 122.33).
#[test]
fn thoracic_stenosis_raises_upstream_systolic_pressure() {
    let (healthy, stenosed) = healthy_and_thoracic_50();
    let (h, s) = (
        last(&healthy, "v(thoracic_2)"),
        last(&stenosed, "v(thoracic_2)"),
    );
    assert!(s.max > h.max, "upstream SBP {} vs healthy {}", s.max, h.max);
}

/// The linearised expansion loss is taken at the healthy run's peak flow through the segment
/// (exactly), and reproduces the quadratic Young–Tsai drop k·Q² at the peak flow of the
/// stenosed run itself within 15 % (measured: 12 % at 50 %, 5 % at 80 %), where linearising
/// at the healthy flow would be 1.4× (50 %) and 5.4× (80 %) too large.
#[test]
fn expansion_loss_matches_the_quadratic_drop_at_the_stenosed_peak_flow() {
    use hemospice::arterial::{data, expansion, stenosis::radius_scale, stenosis_segment_values};
    let opts = ArterialOptions::default();
    let healthy = simulate(&opts);
    let flow = |w: &Waveforms| last(w, "i(lthoracic_3)").max;
    let q_healthy = flow(&healthy);
    let used = expansion::healthy_peak_flows(&opts, &[("thoracic", 3)]);
    assert_eq!(used.ok(), Some(vec![q_healthy]));
    let thoracic = data::vessel("thoracic").unwrap_or_else(|| panic!("thoracic"));
    for percent in [50.0, 80.0] {
        let stenosed = simulate(&ArterialOptions {
            stenoses: vec![Stenosis {
                key: "thoracic".into(),
                segment: Some(3),
                percent,
            }],
            ..ArterialOptions::default()
        });
        let values =
            stenosis_segment_values("thoracic", 3, percent, StenosisMode::Diameter, q_healthy)
                .unwrap_or_else(|e| panic!("{e}"));
        let q = flow(&stenosed);
        let k =
            expansion::loss_coefficient(thoracic, radius_scale(percent, StenosisMode::Diameter));
        let quadratic = k * q;
        assert!(
            (values.r_loss / quadratic - 1.0).abs() < 0.15,
            "{percent}%: linearised {} vs k*Q {quadratic} (Q {q}, healthy {q_healthy})",
            values.r_loss
        );
        assert!(q < q_healthy);
    }
}

/// Run `deck` (text) in ngspice 39.3 and return its transient plot.
fn ngspice(deck: &str) -> Waveforms {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let cir = dir.path().join("deck.cir");
    std::fs::write(&cir, deck).unwrap_or_else(|e| panic!("{e}"));
    let raw = dir.path().join("deck.raw");
    let out = Command::new("ngspice")
        .args(["-n", "-b", "-r"])
        .arg(&raw)
        .arg(&cir)
        .output()
        .unwrap_or_else(|e| panic!("ngspice: {e}"));
    let log =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        !log.contains("Timestep too small") && !log.contains("singular"),
        "ngspice: {log}"
    );
    let plots = hemospice::output::read_rawfile(&raw).unwrap_or_else(|e| panic!("{e}: {log}"));
    plots
        .into_iter()
        .find(|p| p.plotname.eq_ignore_ascii_case("Transient Analysis"))
        .unwrap_or_else(|| panic!("no transient plot: {log}"))
}

/// SBP/DBP along the aorta within 1 mmHg.
fn assert_same_aortic_pressures(ours: &Waveforms, theirs: &Waveforms) {
    for name in AORTIC_PATH {
        let (a, b) = (last(ours, name), last(theirs, name));
        assert!(
            (a.max - b.max).abs() < 1.0 && (a.min - b.min).abs() < 1.0,
            "{name}: ours {a:?}, ngspice {b:?}"
        );
    }
}

/// The committed deck, unchanged, in ngspice 39.3: SBP/DBP along the aorta within 1 mmHg of
/// ours (measured: 0.02 mmHg).
#[test]
fn ngspice_gives_the_same_aortic_pressures() {
    if !have_ngspice() {
        return;
    }
    let text = std::fs::read_to_string(NETLIST).unwrap_or_else(|e| panic!("{e}"));
    let theirs = ngspice(&text);
    let ours = hemospice::simulate_file(Path::new(NETLIST)).unwrap_or_else(|e| panic!("{e}"));
    assert_same_aortic_pressures(&ours, &theirs);
}

/// Mean flow (ml/s) through a valve from its (negated) sensor current, and its peak.
fn valve_flow(waves: &Waveforms, sensor: &str) -> (f64, f64) {
    let c = last(waves, sensor);
    (-c.mean, -c.min)
}

/// The default (PWL) deck: its pulmonary values balance the loop's mean flows within 5 %
/// (measured 0.44 %: 92.74 aortic, 93.15 pulmonary ml/s), and the pulmonary valve's peak
/// flow stays below twice the aortic one (measured 598 vs 432 ml/s; 960 with 3.8 ml/mmHg
/// at the valve).
#[test]
fn default_deck_balances_its_flows() {
    let waves = hemospice::simulate_file(Path::new(NETLIST)).unwrap_or_else(|e| panic!("{e}"));
    let (aortic, aortic_peak) = valve_flow(&waves, "i(vlv)");
    let (pulmonary, pulmonary_peak) = valve_flow(&waves, "i(vrv)");
    assert!(
        (pulmonary / aortic - 1.0).abs() < 0.05,
        "mean flows: aortic {aortic}, pulmonary {pulmonary} ml/s"
    );
    assert!(
        pulmonary_peak <= 2.0 * aortic_peak,
        "peak flows: aortic {aortic_peak}, pulmonary {pulmonary_peak} ml/s"
    );
}

fn elastance() -> ArterialOptions {
    ArterialOptions {
        heart: HeartKind::Elastance,
        ..ArterialOptions::default()
    }
}

/// Issue 18's healthy targets for the elastance heart, measured on `waves` (`who` ran it).
fn assert_healthy_elastance(waves: &Waveforms, who: &str) {
    let asc = last(waves, "v(asc_aorta_27)");
    assert!(
        (115.0..=125.0).contains(&asc.max) && (65.0..=75.0).contains(&asc.min),
        "{who}: ascending aorta {asc:?}"
    );
    let (aortic, aortic_peak) = valve_flow(waves, "i(vlv)");
    let (pulmonary, pulmonary_peak) = valve_flow(waves, "i(vrv)");
    assert!(
        pulmonary_peak <= 2.0 * aortic_peak,
        "{who}: pulmonary-valve spike: peak {pulmonary_peak} vs aortic {aortic_peak} ml/s"
    );
    let co = aortic * 0.06;
    assert!(
        (4.5..=6.0).contains(&co),
        "{who}: cardiac output {co} L/min"
    );
    assert!(
        (pulmonary / aortic - 1.0).abs() < 0.01,
        "{who}: mean flows aortic {aortic}, pulmonary {pulmonary} ml/s"
    );
    let pa = last(waves, "v(pa)");
    assert!(
        (18.0..=32.0).contains(&pa.max) && (6.0..=15.0).contains(&pa.min),
        "{who}: pulmonary artery {pa:?}"
    );
    let volume = last(waves, "v(lv_vol)");
    let (edv, esv) = (volume.max, volume.min);
    let ef = (edv - esv) / edv;
    assert!((100.0..=160.0).contains(&edv), "{who}: EDV {edv} ml");
    assert!((0.5..=0.7).contains(&ef), "{who}: ejection fraction {ef}");
    for name in AORTIC_PATH.iter().chain(&["v(pa)", "v(lv)"]) {
        let (a, b) = (last(waves, name), cycle(waves, name, 1.0));
        assert!(
            (a.max - b.max).abs() < 0.05 && (a.min - b.min).abs() < 0.05,
            "{who}: {name} drifts: {a:?} vs {b:?}"
        );
    }
}

/// The generated elastance deck in ngspice 39.3 meets the healthy targets (measured:
/// 120.7/69.1 mmHg, 5.35 L/min, flows equal within 0.01 %, PA 22.0/10.5, EDV 124.9 ml,
/// EF 57 %, drift ≤ 0.008 mmHg).
#[test]
fn elastance_deck_is_physiological_in_ngspice() {
    if !have_ngspice() {
        return;
    }
    let text = text_of(&elastance());
    assert!(
        text.contains("BLOOD VOLUME:"),
        "the header states the volume"
    );
    assert_healthy_elastance(&ngspice(&text), "ngspice");
}

/// The same targets on our engine, and ngspice within 1 mmHg along the aorta.
#[test]
fn elastance_deck_is_physiological_in_hemospice_and_matches_ngspice() {
    let ours = simulate(&elastance());
    assert_healthy_elastance(&ours, "hemospice");
    if have_ngspice() {
        let text = text_of(&elastance());
        assert_same_aortic_pressures(&ours, &ngspice(&text));
    }
}

/// A Young–Tsai stenosis deck runs in ngspice 39.3 and lowers downstream SBP and pd/pa
/// against the healthy deck, while the upstream mean pressure rises.
#[test]
fn young_tsai_stenosis_deck_runs_in_ngspice() {
    if !have_ngspice() {
        return;
    }
    let stenosed = ArterialOptions {
        stenoses: vec![Stenosis {
            key: "iliac_r".into(),
            segment: None,
            percent: 70.0,
        }],
        stenosis_model: StenosisModel::YoungTsai,
        ..elastance()
    };
    let text = text_of(&stenosed);
    assert!(text.contains("\nBst_iliac_r_3 st_iliac_r_3 iliac_r_3_m V = "));
    assert!(text.contains("abstol=1e-6"));
    let healthy = ngspice(&text_of(&elastance()));
    let narrowed = ngspice(&text);
    let (up, down) = ("v(iliac_r_2)", "v(iliac_r_3)");
    let (h_up, h_down) = (last(&healthy, up), last(&healthy, down));
    let (s_up, s_down) = (last(&narrowed, up), last(&narrowed, down));
    assert!(
        s_down.max < h_down.max,
        "downstream SBP {s_down:?} vs {h_down:?}"
    );
    assert!(s_up.mean > h_up.mean, "upstream MAP {s_up:?} vs {h_up:?}");
    assert!(
        s_down.mean / s_up.mean < h_down.mean / h_up.mean,
        "pd/pa {s_down:?} {s_up:?}"
    );
}

/// `hemospice demo --out DIR` writes the deck, rawfile, metrics and two readable PNGs.
#[test]
fn demo_writes_its_files() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let out = dir.path().join("demo");
    let run = Command::new(env!("CARGO_BIN_EXE_hemospice"))
        .arg("demo")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("ascending aorta") && stdout.contains("cardiac output"));
    let deck = std::fs::read_to_string(out.join("arterial.cir")).unwrap_or_default();
    assert_eq!(deck, text_of(&ArterialOptions::default()));
    let raw = hemospice::output::read_rawfile(&out.join("arterial.raw"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(raw[0].find("v(femoral_r_5)").is_some());
    let json = std::fs::read_to_string(out.join("metrics.json")).unwrap_or_default();
    let metrics: serde_json::Value = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
    let co = metrics["cardiac_output_l_per_min"].as_f64().unwrap_or(0.0);
    assert!((4.5..=6.0).contains(&co), "{co}");
    for (png, (w, h)) in [("pressures.png", (1400, 1600)), ("flows.png", (1200, 1200))] {
        let file = std::fs::File::open(out.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        let reader = png::Decoder::new(file)
            .read_info()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((reader.info().width, reader.info().height), (w, h), "{png}");
    }
}
