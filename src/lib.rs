//! hemospice: a SPICE-compatible netlist engine, with a lumped-parameter model of the human
//! arterial tree as its flagship deck.
//!
//! ```text
//! .cir text ──parse──▶ ast::Deck ──elaborate──▶ Circuit ──analysis──▶ OutputSink
//!                         ▲                                            (rawfile, CSV, memory)
//!  arterial generator ────┘ (builds the AST directly; `emit` prints it)
//! ```

pub mod analysis;
pub mod arterial;
pub mod circuit;
pub mod cli;
pub mod device;
pub mod error;
pub mod expr;
pub mod meas;
pub mod metrics;
pub mod mna;
pub mod output;
pub mod parse;
pub mod sweep;
pub mod zerod;

use std::path::Path;

/// A deck read from disk and elaborated, with every warning met on the way.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub circuit: circuit::Circuit,
    pub warnings: Vec<error::Warning>,
}

/// Parse and elaborate a deck file.
pub fn load(path: &Path) -> Result<Loaded, error::Error> {
    let parsed = parse::parse_file(path)?;
    let (circuit, mut warnings) = circuit::elaborate::elaborate(&parsed.deck)?;
    let mut all = parsed.warnings;
    all.append(&mut warnings);
    Ok(Loaded {
        circuit,
        warnings: all,
    })
}

/// Parse, elaborate and run the transient analysis of a deck file, in memory.
pub fn simulate_file(path: &Path) -> Result<output::Waveforms, error::Error> {
    let loaded = load(path)?;
    let mut waves = output::Waveforms::default();
    analysis::transient(&loaded.circuit, &mut waves)?;
    Ok(waves)
}
