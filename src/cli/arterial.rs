//! `hemospice arterial`: write the arterial-tree deck (stdout, or `-o FILE`). A thin adapter:
//! the flags map one-to-one onto [`ArterialOptions`].

use crate::arterial::stenosis::slow_run_warning;
use crate::arterial::{build_deck, ArterialOptions, Stenosis, StenosisMode, ValveKind};
use crate::error::Error;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Valves {
    /// Standard `D` diode with a `.model` (IS, N, RS)
    Shockley,
    /// XSPICE `sidiode` (Ron, Roff, Vfwd, Vrev)
    Ideal,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Grading {
    /// Percent of lumen diameter
    Diameter,
    /// Percent of lumen area
    Area,
}

impl From<Grading> for StenosisMode {
    fn from(grading: Grading) -> Self {
        match grading {
            Grading::Diameter => StenosisMode::Diameter,
            Grading::Area => StenosisMode::Area,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output file (stdout when absent)
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Cardiac cycles to simulate (the last two are saved)
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub cycles: u32,
    /// Heart rate in beats per minute
    #[arg(long = "heart-rate", default_value_t = 75.0, value_name = "BPM")]
    pub heart_rate: f64,
    /// Valve model
    #[arg(long, value_enum, default_value = "shockley")]
    pub valves: Valves,
    /// Leave out the wall-motion sources of the descending arteries
    #[arg(long = "no-wall-motion")]
    pub no_wall_motion: bool,
    /// Stenosis KEY:PERCENT (middle segment) or KEY:SEGMENT:PERCENT; repeatable. The healthy
    /// deck is simulated once: its peak flow through the segment sets the expansion loss
    #[arg(long = "stenosis", value_name = "KEY[:SEG]:PERCENT")]
    pub stenosis: Vec<String>,
    /// How stenosis percentages are graded
    #[arg(long = "stenosis-mode", value_enum, default_value = "diameter")]
    pub stenosis_mode: Grading,
}

impl Args {
    /// The library options these flags describe.
    pub fn options(&self) -> Result<ArterialOptions, Error> {
        let stenoses = self
            .stenosis
            .iter()
            .map(|s| Stenosis::parse(s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(Error::Usage)?;
        Ok(ArterialOptions {
            cycles: self.cycles,
            heart_rate_bpm: self.heart_rate,
            valves: match self.valves {
                Valves::Shockley => ValveKind::Shockley,
                Valves::Ideal => ValveKind::Ideal,
            },
            wall_motion: !self.no_wall_motion,
            stenoses,
            stenosis_mode: self.stenosis_mode.into(),
        })
    }
}

pub fn execute(args: Args) -> Result<u8, Error> {
    let options = args.options()?;
    for s in &options.stenoses {
        if let Some(warning) = slow_run_warning(&s.key, s.percent, options.stenosis_mode) {
            eprintln!("{warning}");
        }
    }
    let deck = build_deck(&options)?;
    let text = deck.to_string();
    match &args.output {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| Error::io(path.display().to_string(), e))?
        }
        None => super::print_stdout(&text)?,
    }
    Ok(0)
}
