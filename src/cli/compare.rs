//! `hemospice compare REF OTHER`: compare two results files on the reference's time points;
//! exit 0 when every vector agrees, 1 when not, 2 when an input cannot be read.
//! Tolerances and their defaults are explained in [`crate::output::compare`].

use crate::error::Error;
use crate::output::{compare, read_results, select_plot, CompareOptions, Grid};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Reference results (rawfile or CSV), e.g. from ngspice
    pub reference: PathBuf,
    /// Results to check against the reference
    pub other: PathBuf,
    /// Vector to compare (repeatable; default: every vector the two share)
    #[arg(long = "probe", value_name = "VEC")]
    pub probes: Vec<String>,
    /// Relative tolerance, of each reference vector's peak-to-peak
    #[arg(long, default_value_t = 1e-3)]
    pub reltol: f64,
    /// Absolute tolerance, in the vector's unit
    #[arg(long, default_value_t = 1e-6)]
    pub abstol: f64,
    /// Plot number in multi-plot rawfiles, from 1 (default: the first transient plot)
    #[arg(long, value_name = "N")]
    pub plot: Option<usize>,
    /// Whose time points to measure at: `reference` (OTHER is interpolated) or `other`
    /// (REF is interpolated; right when REF is a much denser, tight-tolerance run)
    #[arg(long, value_enum, default_value = "reference")]
    pub grid: GridArg,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GridArg {
    Reference,
    Other,
}

pub fn execute(args: Args) -> Result<u8, Error> {
    for (name, value) in [("--reltol", args.reltol), ("--abstol", args.abstol)] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::Usage(format!(
                "{name} {value}: must be a non-negative number"
            )));
        }
    }
    let reference = select_plot(read_results(&args.reference)?, args.plot, &args.reference)?;
    let other = select_plot(read_results(&args.other)?, args.plot, &args.other)?;
    let opts = CompareOptions {
        probes: args.probes,
        reltol: args.reltol,
        abstol: args.abstol,
        grid: match args.grid {
            GridArg::Reference => Grid::Reference,
            GridArg::Other => Grid::Other,
        },
    };
    let report = compare(&reference, &other, &opts);
    super::print_stdout(&format!("{report}\n"))?;
    Ok(if report.passed() { 0 } else { 1 })
}
