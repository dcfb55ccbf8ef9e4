//! `hemospice metrics RESULTS`: per vector, max/min/mean/pulse of the last full cycle and the
//! change from the cycle before (see [`crate::metrics`]), as a table or JSON.

use crate::error::Error;
use crate::metrics::{detect_period, waveform_metrics, VectorMetrics, DEFAULT_PERIOD_S};
use crate::output::{read_results, select_plot, VarKind, Waveforms};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Results file: rawfile (ours or ngspice's) or CSV
    pub results: PathBuf,
    /// Cycle period in seconds, or `auto` to detect it from the first voltage vector
    #[arg(long, default_value_t = DEFAULT_PERIOD_S.to_string())]
    pub period: String,
    /// Vector to report (repeatable; default: every voltage and current)
    #[arg(long = "probe", value_name = "VEC")]
    pub probes: Vec<String>,
    /// Print JSON instead of a table
    #[arg(long)]
    pub json: bool,
    /// Plot number in a multi-plot rawfile, from 1 (default: the first transient plot)
    #[arg(long, value_name = "N")]
    pub plot: Option<usize>,
}

#[derive(Serialize)]
struct Report<'a> {
    title: &'a str,
    period_s: f64,
    vectors: &'a [VectorMetrics],
}

pub fn execute(args: Args) -> Result<u8, Error> {
    let waves = select_plot(read_results(&args.results)?, args.plot, &args.results)?;
    let period = resolve_period(&args.period, &waves)?;
    let vectors = waveform_metrics(&waves, &args.probes, period)
        .map_err(|m| Error::Usage(format!("{}: {m}", args.results.display())))?;
    if vectors.is_empty() {
        return Err(Error::Usage(format!(
            "{}: no vector spans a full {period} s cycle (the run is too short, or --period is wrong)",
            args.results.display()
        )));
    }
    if args.json {
        let report = Report {
            title: &waves.title,
            period_s: period,
            vectors: &vectors,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::Usage(format!("JSON output failed: {e}")))?;
        super::print_stdout(&format!("{text}\n"))?;
    } else {
        super::print_stdout(&table(&vectors, period))?;
    }
    Ok(0)
}

fn resolve_period(text: &str, waves: &Waveforms) -> Result<f64, Error> {
    if text.eq_ignore_ascii_case("auto") {
        let time = waves.data.first().map(Vec::as_slice).unwrap_or_default();
        let first_voltage = waves
            .vars
            .iter()
            .position(|v| v.kind == VarKind::Voltage)
            .and_then(|i| waves.data.get(i))
            .ok_or_else(|| Error::Usage("--period auto: the results hold no voltage".into()))?;
        return detect_period(time, first_voltage).ok_or_else(|| {
            Error::Usage("--period auto: no dominant period found (give --period S)".into())
        });
    }
    match text.parse::<f64>() {
        Ok(p) if p.is_finite() && p > 0.0 => Ok(p),
        _ => Err(Error::Usage(format!(
            "--period {text}: expected a positive number of seconds or `auto`"
        ))),
    }
}

/// The text table: last full cycle, then its change from the previous cycle.
fn table(vectors: &[VectorMetrics], period: f64) -> String {
    let width = vectors
        .iter()
        .map(|v| v.name.len())
        .max()
        .unwrap_or(0)
        .max(6);
    let mut out = format!(
        "last full cycle of period {period} s (max = systolic, min = diastolic; Δ = change from the previous cycle)\n"
    );
    out.push_str(&format!(
        "{:<width$}  {:>11}  {:>11}  {:>11}  {:>11}  {:>10}  {:>10}  {:>10}  {:>9}\n",
        "vector", "max", "min", "mean", "pulse", "Δmax", "Δmin", "Δmean", "L/min"
    ));
    for v in vectors {
        let c = &v.cycles;
        let delta = |f: fn(&crate::metrics::CycleChange) -> f64| {
            c.change
                .as_ref()
                .map_or("-".to_string(), |d| format!("{:+.3e}", f(d)))
        };
        out.push_str(&format!(
            "{:<width$}  {:>11}  {:>11}  {:>11}  {:>11}  {:>10}  {:>10}  {:>10}  {:>9}\n",
            v.name,
            number(c.last.max),
            number(c.last.min),
            number(c.last.mean),
            number(c.last.pulse),
            delta(|d| d.max),
            delta(|d| d.min),
            delta(|d| d.mean),
            v.mean_l_per_min
                .map_or("-".to_string(), |f| format!("{f:.4}")),
        ));
    }
    out
}

/// Fixed-point for everyday magnitudes (mmHg, ml/s), scientific for tiny or huge ones (A, V
/// of ordinary circuits), so the table is readable in both domains.
fn number(x: f64) -> String {
    if x == 0.0 || (1e-2..1e5).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}
