//! `hemospice check DECK`: parse and elaborate only, print every warning, and a one-line
//! summary of the circuit. Exit 0 when the deck is usable, 2 otherwise.

use crate::error::Error;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The netlist to check (.cir)
    pub deck: PathBuf,
}

pub fn execute(args: Args) -> Result<u8, Error> {
    let loaded = crate::load(&args.deck)?;
    for w in &loaded.warnings {
        eprintln!("{w}");
    }
    let c = &loaded.circuit;
    super::print_stdout(&format!(
        "{}: ok — {} nodes, {} R, {} C, {} L, {} V, {} I, {} D, {} ideal diodes{}\n",
        args.deck.display(),
        c.nodes.len(),
        c.resistors.len(),
        c.capacitors.len(),
        c.inductors.len(),
        c.vsources.len(),
        c.isources.len(),
        c.diodes.len(),
        c.ideal_diodes.len(),
        match &c.tran {
            Some(t) => format!("; .tran {:e} s to {:e} s", t.tstep, t.tstop),
            None => "; no .tran".into(),
        }
    ))?;
    Ok(0)
}
