//! `hemospice plot RESULTS -o PNG`: draw vectors of a rawfile (ours or ngspice's, ASCII or
//! binary) or CSV against time; a complex (`.ac`) plot as a Bode plot (magnitude in dB or
//! linear, phase in degrees, against a log frequency axis).

use crate::error::Error;
use crate::output::plot::default_vectors;
use crate::output::{
    bode_png, plot_png, read_results, select_plot, BodeOptions, Magnitude, PlotOptions, Units,
};
use std::path::PathBuf;

/// Magnitude axis of a Bode plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MagnitudeArg {
    /// 20·log10|x|
    Db,
    /// |x| in the vector's unit
    Linear,
}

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
    /// Plot number in a multi-plot rawfile, from 1 (default: the first transient plot,
    /// else the first plot). An `.ac` plot is drawn as a Bode plot
    #[arg(long, value_name = "N")]
    pub plot: Option<usize>,
    /// Image width in pixels
    #[arg(long, default_value_t = 1200, value_name = "PX")]
    pub width: u32,
    /// Image height in pixels
    #[arg(long, default_value_t = 800, value_name = "PX")]
    pub height: u32,
    /// Magnitude axis of a Bode plot (`.ac` results): `db` (20·log10|x|) or `linear`
    #[arg(long, value_enum, default_value = "db")]
    pub magnitude: MagnitudeArg,
}

/// Smallest and largest image side, pixels.
const SIDE: std::ops::RangeInclusive<u32> = 200..=10_000;

pub fn execute(args: Args) -> Result<u8, Error> {
    for (name, px) in [("--width", args.width), ("--height", args.height)] {
        if !SIDE.contains(&px) {
            return Err(Error::Usage(format!(
                "{name} {px}: must be between {} and {} pixels",
                SIDE.start(),
                SIDE.end()
            )));
        }
    }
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
    let units = match args.units {
        UnitsArg::Si => Units::Si,
        UnitsArg::Mmhg => Units::Arterial,
    };
    if waves.is_complex() {
        if args.last.is_some() {
            return Err(Error::Usage(
                "--last applies to time plots; this is an .ac plot".into(),
            ));
        }
        let opts = BodeOptions {
            title: args.title,
            magnitude: match args.magnitude {
                MagnitudeArg::Db => Magnitude::Db,
                MagnitudeArg::Linear => Magnitude::Linear,
            },
            units,
            width: args.width,
            height: args.height,
            ..BodeOptions::default()
        };
        bode_png(&waves, &vectors, &args.output, &opts)?;
        return Ok(0);
    }
    let opts = PlotOptions {
        title: args.title,
        last_seconds: args.last,
        units,
        width: args.width,
        height: args.height,
        ..PlotOptions::default()
    };
    plot_png(&waves, &vectors, &args.output, &opts)?;
    Ok(0)
}
