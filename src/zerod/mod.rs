//! svZeroDSolver interoperability: its JSON models (vessels, junctions, boundary conditions,
//! chambers, valves) imported as SPICE decks with the same equations, simulated, and written
//! in its output layout; results compared with its own.
//!
//! ```text
//! config.json ──config::parse──▶ Config ──emit::build──▶ deck text + Layout
//!                                                          │ (hemospice or ngspice)
//!                                   Waveforms ◀──simulate──┘
//!                                       │ layout.sample at svZeroD's output times
//!                                       ▼
//!                   results::Table ──▶ result.csv / result.json ──compare──▶ per-variable errors
//! ```
//!
//! Units are those of the configuration (svZeroD models are usually cgs: dyn/cm², ml/s):
//! pressure is voltage and flow is current, one unit for one unit.

pub mod activation;
pub mod compare;
pub mod config;
pub mod deck;
pub mod emit;
pub mod json;
pub mod layout;
pub mod results;
pub mod series;
pub mod timing;

use crate::error::{Error, SimError};
use crate::output::Waveforms;
use std::path::Path;

pub use config::Config;
pub use emit::Imported;
pub use results::Table;

/// Read and check a configuration file; faults name the file and the JSON path.
pub fn read_config(path: &Path) -> Result<Config, Error> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::io(&shown, e))?;
    let text = String::from_utf8(bytes)
        .map_err(|_| Error::Usage(format!("{shown}: not UTF-8 text (a JSON file is)")))?;
    config::parse(&text).map_err(|e| Error::Usage(format!("{shown}: {e}")))
}

/// The deck for a configuration, with svZeroD's number of cycles.
pub fn import(config: &Config, source: &str) -> Imported {
    emit::build(config, &timing::Timing::new(config), source)
}

/// Parse, elaborate and simulate a deck held in memory. A simulation that fails part-way
/// returns what it computed with the failure.
pub fn simulate(deck: &str, name: &str) -> Result<(Waveforms, Option<SimError>), Error> {
    let parsed = crate::parse::parse_str(deck, name)?;
    let (circuit, _warnings) = crate::circuit::elaborate::elaborate(&parsed.deck)?;
    let mut waves = Waveforms::default();
    let failure = crate::analysis::transient(&circuit, &mut waves).err();
    Ok((waves, failure))
}

/// A configuration simulated: the deck that ran, its waveforms and the result table.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub imported: Imported,
    pub waves: Waveforms,
    pub table: Table,
    /// Set when the simulation stopped early; `table` then holds the points computed.
    pub failure: Option<SimError>,
}

/// At most this many times the configured cycles are run while waiting for the cap flows and
/// pressures to settle (svZeroD's `use_cycle_to_cycle_error` without an RCR).
const SETTLE_LIMIT: usize = 50;

/// Import and simulate a configuration as svZeroD would run it (adding cycles until it
/// settles when asked to) and lay out the results.
pub fn run(config: &Config, source: &str) -> Result<Outcome, Error> {
    run_with(config, source, timing::Accuracy::for_config(config))
}

/// [`run`] with the deck's tolerances given (a convergence study runs it tighter).
pub fn run_with(
    config: &Config,
    source: &str,
    accuracy: timing::Accuracy,
) -> Result<Outcome, Error> {
    let mut t = timing::Timing::new(config);
    t.accuracy = accuracy;
    loop {
        let imported = emit::build(config, &t, source);
        let (waves, failure) = simulate(&imported.deck, &format!("{source} (imported)"))?;
        if failure.is_none() {
            if let Some(eps) = t.settle {
                match settled_at(&imported, &waves, eps) {
                    Some(c) if c == t.cycles => {}
                    Some(c) => {
                        t.cycles = c;
                        continue;
                    }
                    None if t.cycles < SETTLE_LIMIT * t.base_cycles => {
                        t.cycles = (2 * t.cycles).min(SETTLE_LIMIT * t.base_cycles);
                        continue;
                    }
                    None => {
                        return Err(Error::Sim(SimError {
                            message: format!(
                                "{source}: the cap flows and pressures did not settle to \
                                 {}% within {} cycles",
                                eps * 100.0,
                                t.cycles
                            ),
                            time: None,
                            step: None,
                            element: None,
                        }))
                    }
                }
            }
        }
        let missing = imported.layout.missing(&waves);
        if !missing.is_empty() {
            return Err(Error::Usage(format!(
                "{source}: the simulation lacks vectors {} (an imported deck must save every \
                 node and source current)",
                missing.join(", ")
            )));
        }
        let table = results::table(&imported, &waves, &config.sim);
        return Ok(Outcome {
            imported,
            waves,
            table,
            failure,
        });
    }
}

/// Lay out the waveforms of an imported deck simulated elsewhere (ngspice's rawfile, say):
/// svZeroD's output times of as many whole cycles as the waveforms span.
pub fn from_waveforms(config: &Config, source: &str, waves: Waveforms) -> Result<Outcome, Error> {
    let mut t = timing::Timing::new(config);
    let end = waves
        .data
        .first()
        .and_then(|c| c.last())
        .copied()
        .unwrap_or(0.0);
    let cycles = (end / t.period + 1e-9).floor() as usize;
    if cycles < t.base_cycles {
        return Err(Error::Usage(format!(
            "{source}: the results end at {end} s, before the {} cycles of the configuration \
             ({} s)",
            t.base_cycles,
            t.base_cycles as f64 * t.period
        )));
    }
    if t.settle.is_some() {
        t.cycles = cycles;
    }
    let imported = emit::build(config, &t, source);
    let missing = imported.layout.missing(&waves);
    if !missing.is_empty() {
        return Err(Error::Usage(format!(
            "{source}: the results lack vectors {} (are they from this configuration's deck?)",
            missing.join(", ")
        )));
    }
    let table = results::table(&imported, &waves, &config.sim);
    Ok(Outcome {
        imported,
        waves,
        table,
        failure: None,
    })
}

/// The first cycle count from the configured one on at which svZeroD's settling test passes
/// in this simulation, if any.
fn settled_at(imported: &Imported, waves: &Waveforms, eps: f64) -> Option<usize> {
    let t = &imported.timing;
    let pts = t.pts_per_cycle;
    let vars: Vec<usize> = imported
        .layout
        .caps
        .iter()
        .flat_map(|&(q, p)| [q, p])
        .collect();
    (t.base_cycles.max(2)..=t.cycles).find(|&c| {
        let first = t.steps(c - 2);
        let times: Vec<f64> = (first..=t.steps(c)).map(|i| t.time(i)).collect();
        let samples = imported.layout.sample(waves, &times);
        let series: Vec<Vec<f64>> = vars.iter().map(|&v| samples.values[v].clone()).collect();
        timing::cap_converged(&series, pts, eps)
    })
}
