//! `hemospice plot RESULTS -o PNG`: draw vectors of a rawfile (ours or ngspice's, ASCII or
//! binary) or CSV against time.

use crate::error::Error;
use crate::output::plot::default_vectors;
use crate::output::{plot_png, read_results, select_plot, PlotOptions, Units};
use std::path::PathBuf;

/// y-axis units: SI (V, A) or the arterial model's (mmHg, ml/s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UnitsArg {
    Si,
    Mmhg,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Results file: rawfile (.raw, ASCII or binary) or CSV
    pub results: PathBuf,
    /// PNG file to write
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// Vector to plot, e.g. `v(out)` (repeatable; default: the first 6 node voltages)
    #[arg(long = "probe", value_name = "VEC")]
    pub probes: Vec<String>,
    /// Plot only the last SECONDS of the run
    #[arg(long, value_name = "SECONDS")]
    pub last: Option<f64>,
    /// Figure title (default: the deck's title)
    #[arg(long)]
    pub title: Option<String>,
    /// Axis units: `si` (V, A) or `mmhg` (mmHg, ml/s: the arterial netlist's units)
    #[arg(long, value_enum, default_value = "si")]
    pub units: UnitsArg,
    /// Plot number in a multi-plot rawfile, from 1 (default: the first transient plot)
    #[arg(long, value_name = "N")]
    pub plot: Option<usize>,
}

pub fn execute(args: Args) -> Result<u8, Error> {
    if let Some(last) = args.last {
        if !(last.is_finite() && last > 0.0) {
            return Err(Error::Usage(format!(
                "--last {last}: must be a positive number of seconds"
            )));
        }
    }
    let waves = select_plot(read_results(&args.results)?, args.plot, &args.results)?;
    let vectors = if args.probes.is_empty() {
        default_vectors(&waves)
    } else {
        args.probes
            .iter()
            .map(|p| {
                waves.find(p).ok_or_else(|| {
                    Error::Usage(format!("{}: no vector named `{p}`", args.results.display()))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let opts = PlotOptions {
        title: args.title,
        last_seconds: args.last,
        units: match args.units {
            UnitsArg::Si => Units::Si,
            UnitsArg::Mmhg => Units::Arterial,
        },
        ..PlotOptions::default()
    };
    plot_png(&waves, &vectors, &args.output, &opts)?;
    Ok(0)
}
