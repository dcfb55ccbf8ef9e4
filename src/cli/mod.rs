//! Command-line subcommands: each module holds one subcommand's clap arguments and a short
//! adapter over the library. `execute` returns the exit code on success paths (0, or 1 for a
//! failed comparison) and an [`Error`](crate::error::Error) otherwise.

use crate::error::Error;
use std::io::Write;

pub mod analyses;
pub mod arterial;
pub mod check;
pub mod compare;
pub mod demo;
pub mod impedance;
pub mod metrics;
pub mod periodic;
pub mod plot;
pub mod run;
pub mod sweep;
pub mod zerod;

/// Write `text` to stdout. A closed pipe (`hemospice compare … | head -1`) is a normal end,
/// not an error (and never a panic, as `println!` would).
pub(crate) fn print_stdout(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::io("<stdout>", e)),
    }
}
