//! `hemospice demo [--out DIR] [--heart pwl|elastance]`: the README's quick start. Generates the
//! arterial deck (the default model, or the elastance heart),
//! simulates it with our engine and writes `arterial.cir`, `arterial.raw`, `metrics.json`,
//! `pressures.png` (one panel per site, like the paper's Figs 5–13) and `flows.png` (valve
//! and aortic flows) to DIR, then prints SBP/DBP/MAP per site and the cardiac output.
//!
//! The result is two cycles of the periodic state, solved to 1e-3 mmHg
//! ([`crate::analysis::periodic`]); `--cycles N` runs N plain cycles from the deck's initial
//! state instead. A result not converged to the tolerance (or not checked: plain cycles) is
//! said so in the table, `metrics.json` and the plots' titles.

use super::periodic::{Convergence, DEFAULT_MAX_PERIODS, DEFAULT_TOLERANCE};
use crate::analysis::periodic::{sources, PeriodicSpec};
use crate::analysis::EngineOptions;
use crate::arterial::{build_deck, ArterialOptions};
use crate::error::Error;
use crate::metrics::{waveform_metrics, VectorMetrics};
use crate::output::{
    plot_panels, OutputSink, Panel, PlotOptions, RawFormat, RawWriter, Units, VarKind, Variable,
    Waveforms,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for the deck, rawfile, metrics and plots (created if missing)
    #[arg(long, value_name = "DIR", default_value = "demo-output")]
    pub out: PathBuf,
    /// Ventricle model
    #[arg(long, value_enum, default_value = "pwl")]
    pub heart: super::arterial::Heart,
    /// Run N plain cycles from the deck's initial state instead of solving for the periodic
    /// state (two cycles of it, to 1e-3 mmHg)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..))]
    pub cycles: Option<u32>,
}

/// Cycles of the periodic state the demo writes: the last one and the change from the one
/// before it.
const WRITTEN_CYCLES: usize = 2;

/// Pressure panels: title and the node voltages drawn in it.
const PRESSURE_PANELS: [(&str, &[&str]); 8] = [
    ("Left and right ventricle", &["v(lv)", "v(rv)"]),
    ("Ascending aorta", &["v(asc_aorta_27)"]),
    ("Thoracic aorta", &["v(thoracic_5)"]),
    ("Abdominal aorta", &["v(abd_upper_2)", "v(abd_lower_3)"]),
    ("Right common iliac", &["v(iliac_r_6)"]),
    ("Right femoral", &["v(femoral_r_5)"]),
    ("Right radial", &["v(radial_r_5)"]),
    ("Right internal carotid", &["v(int_carotid_r_5)"]),
];

/// Sites of the printed table: label and vector.
const SITES: [(&str, &str); 10] = [
    ("left ventricle", "v(lv)"),
    ("right ventricle", "v(rv)"),
    ("ascending aorta", "v(asc_aorta_27)"),
    ("thoracic aorta", "v(thoracic_5)"),
    ("abdominal aorta (upper)", "v(abd_upper_2)"),
    ("abdominal aorta (lower)", "v(abd_lower_3)"),
    ("common iliac (R)", "v(iliac_r_6)"),
    ("femoral (R)", "v(femoral_r_5)"),
    ("radial (R)", "v(radial_r_5)"),
    ("internal carotid (R)", "v(int_carotid_r_5)"),
];

/// Flows into a vessel or through a valve: label and the source current, whose sign is
/// reversed (a source's current runs from its + node through it, i.e. against the flow).
const FLOWS: [(&str, &str); 6] = [
    ("aortic valve", "i(vlv)"),
    ("pulmonary valve", "i(vrv)"),
    ("thoracic aorta inlet", "i(vwm_thoracic)"),
    ("lower abdominal inlet", "i(vwm_abd_lower)"),
    ("R iliac inlet", "i(vwm_iliac_r)"),
    ("R femoral inlet", "i(vwm_femoral_r)"),
];

#[derive(Serialize)]
struct Report<'a> {
    period_s: f64,
    /// How far the result is from the periodic state.
    convergence: &'a Convergence,
    /// Mean aortic-valve flow over the last cycle.
    cardiac_output_l_per_min: f64,
    /// Last-cycle metrics of every site and flow vector (flows as the source currents).
    vectors: &'a [VectorMetrics],
}

pub fn execute(args: Args) -> Result<u8, Error> {
    let defaults = ArterialOptions::default();
    let opts = ArterialOptions {
        heart: args.heart.into(),
        cycles: args.cycles.unwrap_or(defaults.cycles),
        ..defaults
    };
    let deck = build_deck(&opts)?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    let deck_path = dir.join("arterial.cir");
    write(&deck_path, deck.to_string().as_bytes())?;
    let (circuit, _warnings) = crate::circuit::elaborate::elaborate(&deck)?;
    let period = opts.period();
    let mut waves = Waveforms::default();
    let convergence = match args.cycles {
        Some(n) => {
            eprintln!("simulating {n} plain cycles of the model ...");
            crate::analysis::transient(&circuit, &mut waves)?;
            Convergence::plain(n as usize)
        }
        None => solve_periodic(&circuit, period, &mut waves)?,
    };
    let flag = convergence.describe("mmHg");
    let raw_path = dir.join("arterial.raw");
    write_raw(&waves, &raw_path)?;

    let probes: Vec<String> = SITES
        .iter()
        .map(|s| s.1)
        .chain(FLOWS.iter().map(|f| f.1))
        .map(String::from)
        .collect();
    let vectors = waveform_metrics(&waves, &probes, period).map_err(Error::Usage)?;
    let find = |name: &str| vectors.iter().find(|v| v.name.eq_ignore_ascii_case(name));
    let co = find("i(vlv)")
        .and_then(|v| v.mean_l_per_min)
        .map_or(f64::NAN, |x| -x);
    let report = Report {
        period_s: period,
        convergence: &convergence,
        cardiac_output_l_per_min: co,
        vectors: &vectors,
    };
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::Usage(format!("metrics.json: {e}")))?;
    write(&dir.join("metrics.json"), json.as_bytes())?;

    plot_pressures(&waves, &dir.join("pressures.png"), &flag)?;
    plot_flows(&waves, &dir.join("flows.png"), &flag)?;

    let mut text = format!(
        "last cycle of {} (period {period} s; {flag}):\n",
        deck_path.display()
    );
    let _ = writeln!(
        text,
        "{:<26}{:>9}{:>9}{:>9}{:>10}",
        "site", "SBP", "DBP", "MAP", "ΔSBP"
    );
    for (label, name) in SITES {
        if let Some(v) = find(name) {
            let c = &v.cycles;
            let _ = writeln!(
                text,
                "{label:<26}{:>9.1}{:>9.1}{:>9.1}{:>10.3}",
                c.last.max,
                c.last.min,
                c.last.mean,
                c.change.map_or(f64::NAN, |d| d.max)
            );
        }
    }
    let _ = writeln!(
        text,
        "cardiac output {co:.2} L/min (mean aortic-valve flow); pressures in mmHg"
    );
    for f in ["arterial.raw", "metrics.json", "pressures.png", "flows.png"] {
        let _ = writeln!(text, "wrote {}", dir.join(f).display());
    }
    super::print_stdout(&text)?;
    Ok(
        match convergence.method == "periodic" && !convergence.converged {
            true => 1,
            false => 0,
        },
    )
}

/// Two cycles of the periodic state into `waves`, the solve's report printed.
fn solve_periodic(
    circuit: &crate::circuit::Circuit,
    period: f64,
    waves: &mut Waveforms,
) -> Result<Convergence, Error> {
    let spec = PeriodicSpec {
        period,
        tolerance: DEFAULT_TOLERANCE,
        cycles: WRITTEN_CYCLES,
        max_periods: DEFAULT_MAX_PERIODS,
        accelerate: true,
    };
    let drive = sources::drive(circuit, period).map_err(Error::Usage)?;
    eprintln!("solving for the periodic state of the model ...");
    let stop = std::sync::atomic::AtomicBool::new(false);
    let outcome =
        crate::analysis::periodic_with(circuit, &EngineOptions::ALL, &spec, drive, waves, &stop)?;
    let units = super::periodic::StateUnits::ARTERIAL;
    eprint!("{}", super::periodic::report(&outcome, &spec, units));
    Ok(Convergence::periodic(&outcome, &spec))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    std::fs::write(path, bytes).map_err(|e| Error::io(path.display().to_string(), e))
}

fn write_raw(waves: &Waveforms, path: &Path) -> Result<(), Error> {
    let mut raw = RawWriter::create(path, RawFormat::Binary)?;
    let io = |e| Error::io(path.display().to_string(), e);
    raw.begin(&waves.title, &waves.plotname, &waves.vars)
        .map_err(io)?;
    let mut point = vec![0.0; waves.vars.len()];
    for i in 0..waves.len() {
        for (slot, column) in point.iter_mut().zip(&waves.data) {
            *slot = column[i];
        }
        raw.push(&point).map_err(io)?;
    }
    raw.finish().map_err(io)
}

fn indices(waves: &Waveforms, names: &[&str]) -> Result<Vec<usize>, Error> {
    names
        .iter()
        .map(|n| {
            waves
                .find(n)
                .ok_or_else(|| Error::Usage(format!("demo: the run saved no vector {n}")))
        })
        .collect()
}

fn plot_pressures(waves: &Waveforms, path: &Path, flag: &str) -> Result<(), Error> {
    let panels = PRESSURE_PANELS
        .iter()
        .map(|(title, names)| {
            Ok(Panel {
                title: title.to_string(),
                waves,
                vectors: indices(waves, names)?,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let opts = PlotOptions {
        title: Some(format!("Arterial pressures, last two cycles: {flag}")),
        units: Units::Arterial,
        width: 1400,
        height: 1600,
        columns: 2,
        ..PlotOptions::default()
    };
    plot_panels(&panels, path, &opts)
}

/// Flows as positive-forward vectors named after the site, then one panel per pair.
fn plot_flows(waves: &Waveforms, path: &Path, flag: &str) -> Result<(), Error> {
    let time = waves.data.first().cloned().unwrap_or_default();
    let mut flows = Waveforms {
        title: waves.title.clone(),
        plotname: waves.plotname.clone(),
        vars: vec![Variable {
            name: "time".into(),
            kind: VarKind::Time,
        }],
        data: vec![time],
        imag: Vec::new(),
    };
    for (label, name) in FLOWS {
        let i = indices(waves, &[name])?[0];
        flows.vars.push(Variable {
            name: label.to_string(),
            kind: VarKind::Current,
        });
        flows.data.push(waves.data[i].iter().map(|x| -x).collect());
    }
    let panels = [
        ("Valve flows", vec![1, 2]),
        ("Aortic flows", vec![3, 4]),
        ("Leg flows (right)", vec![5, 6]),
    ]
    .into_iter()
    .map(|(title, vectors)| Panel {
        title: title.to_string(),
        waves: &flows,
        vectors,
    })
    .collect::<Vec<_>>();
    let opts = PlotOptions {
        title: Some(format!("Flows, last two cycles: {flag}")),
        units: Units::Arterial,
        width: 1200,
        height: 1200,
        columns: 1,
        ..PlotOptions::default()
    };
    plot_panels(&panels, path, &opts)
}
