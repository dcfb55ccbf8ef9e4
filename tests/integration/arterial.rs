//! Integration tests: the arterial generator. The committed `netlists/arterial.cir` is the
//! generator's default output (drift), emitted decks parse back to the same AST, and the
//! default deck simulated by our engine shows the physiology of spec §5.

use hemospice::arterial::{build_deck, ArterialOptions, Stenosis, StenosisMode, ValveKind};
use hemospice::parse::parse_str;
use std::path::Path;

const NETLIST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/netlists/arterial.cir");

fn deck_text(opts: &ArterialOptions) -> String {
    match build_deck(opts) {
        Ok(deck) => deck.to_string(),
        Err(e) => panic!("build_deck: {e}"),
    }
}

#[test]
fn committed_netlist_is_the_default_output() {
    let committed = std::fs::read_to_string(NETLIST).unwrap_or_default();
    let generated = deck_text(&ArterialOptions::default());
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
    };
    assert_round_trip(&opts);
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

/// (max, min, mean) of a vector over [t0, t1].
fn cycle_stats(time: &[f64], v: &[f64], t0: f64, t1: f64) -> (f64, f64, f64) {
    let mut max = f64::MIN;
    let mut min = f64::MAX;
    let mut area = 0.0;
    for i in 1..time.len() {
        if time[i] < t0 || time[i - 1] > t1 {
            continue;
        }
        max = max.max(v[i]);
        min = min.min(v[i]);
        area += (time[i] - time[i - 1]) * (v[i] + v[i - 1]) / 2.0;
    }
    (max, min, area / (t1 - t0))
}

/// Spec §5 on our engine: 120/68-ish aorta, distal amplification, cardiac output, periodicity.
#[test]
fn default_deck_shows_the_target_physiology() {
    let waves = hemospice::simulate_file(Path::new(NETLIST)).unwrap_or_else(|e| panic!("{e}"));
    let time = &waves.data[0];
    let t_end = *time.last().unwrap_or(&0.0);
    let period = 0.8;
    let get = |name: &str| {
        let i = waves
            .find(name)
            .unwrap_or_else(|| panic!("{name} not saved"));
        &waves.data[i]
    };
    let last = |name: &str| cycle_stats(time, get(name), t_end - period, t_end);
    let previous = |name: &str| cycle_stats(time, get(name), t_end - 2.0 * period, t_end - period);

    let asc = last("v(asc_aorta_27)");
    assert!((110.0..=125.0).contains(&asc.0), "ascending SBP {}", asc.0);
    assert!((60.0..=76.0).contains(&asc.1), "ascending DBP {}", asc.1);
    let path = [
        "v(asc_aorta_27)",
        "v(thoracic_5)",
        "v(abd_upper_2)",
        "v(abd_lower_3)",
        "v(iliac_r_6)",
        "v(femoral_r_5)",
    ];
    let stats: Vec<_> = path.iter().map(|n| last(n)).collect();
    for (w, names) in stats.windows(2).zip(path.windows(2)) {
        assert!(
            w[1].0 >= w[0].0 - 0.05,
            "SBP falls from {} to {}",
            names[0],
            names[1]
        );
        assert!(
            w[1].2 <= w[0].2 + 0.05,
            "MAP rises from {} to {}",
            names[0],
            names[1]
        );
    }
    assert!(
        stats[5].0 >= stats[0].0 + 10.0,
        "femoral amplification {:?}",
        stats
    );
    assert!(stats[0].2 - stats[5].2 < 10.0, "mean falls only slightly");
    let co = cycle_stats(
        time,
        &get("i(vlv)").iter().map(|i| -i).collect::<Vec<_>>(),
        t_end - period,
        t_end,
    )
    .2 * 0.06;
    assert!((4.5..=6.0).contains(&co), "cardiac output {co} L/min");
    for name in path {
        let (a, b) = (last(name), previous(name));
        assert!(
            (a.0 - b.0).abs() < 0.5 && (a.1 - b.1).abs() < 0.5,
            "{name} not periodic"
        );
    }
}
