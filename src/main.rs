//! The `hemospice` binary: parses the command line and hands each subcommand to
//! `hemospice::cli`. Errors are printed once, here; exit codes are 0 ok, 1 simulation failure
//! (or a failed comparison), 2 usage/parse/elaboration error.

use clap::{Parser, Subcommand};
use hemospice::cli;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hemospice",
    version,
    about = "SPICE-compatible transient simulator with a lumped model of the human arterial tree",
    long_about = "hemospice reads SPICE netlists (.cir), runs transient analysis and writes \
ngspice-compatible rawfiles, CSV and PNG plots. It also generates the 135-segment arterial-tree \
deck of Mirzaee et al., with stenosis of any artery, and sweeps stenosis percentages.\n\n\
Exit codes: 0 success, 1 simulation failure (or a comparison that disagrees), \
2 usage, parse or elaboration error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a deck and write its waveforms (rawfile, CSV) and optionally a PNG plot
    Run(cli::run::Args),
    /// Parse and elaborate a deck only; print warnings and errors
    Check(cli::check::Args),
    /// Plot waveforms from a rawfile (ours or ngspice's) or CSV to PNG
    Plot(cli::plot::Args),
    /// Compare two result files on common time points; exit 1 when they disagree
    Compare(cli::compare::Args),
    /// Systolic/diastolic/mean pressure and mean flow of the last full cycle
    Metrics(cli::metrics::Args),
    /// Write the arterial-tree netlist (stdout, or -o FILE)
    Arterial(cli::arterial::Args),
    /// Generate, simulate and plot the default arterial model
    Demo(cli::demo::Args),
    /// Sweep stenosis percentages over arteries, in parallel
    Sweep(cli::sweep::Args),
    /// Input impedance of the arterial tree at the aortic root (.ac, heart removed)
    Impedance(cli::impedance::Args),
    /// svZeroDSolver models: import as SPICE decks, run, compare results
    Zerod(cli::zerod::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Run(a) => cli::run::execute(a),
        Command::Check(a) => cli::check::execute(a),
        Command::Plot(a) => cli::plot::execute(a),
        Command::Compare(a) => cli::compare::execute(a),
        Command::Metrics(a) => cli::metrics::execute(a),
        Command::Arterial(a) => cli::arterial::execute(a),
        Command::Demo(a) => cli::demo::execute(a),
        Command::Sweep(a) => cli::sweep::execute(a),
        Command::Impedance(a) => cli::impedance::execute(a),
        Command::Zerod(a) => cli::zerod::execute(a),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(e.exit_code())
        }
    }
}
