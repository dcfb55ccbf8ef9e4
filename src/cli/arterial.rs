//! `hemospice arterial`: write the arterial-tree deck (stdout, or `-o FILE`). A thin adapter:
//! the flags map one-to-one onto [`ArterialOptions`].

use crate::arterial::stenosis::slow_run_warning;
use crate::arterial::{
    deck_text, ArterialOptions, HeartKind, Stenosis, StenosisMode, StenosisModel, ValveKind,
};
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
pub enum Heart {
    /// The paper's prescribed-pressure PWL ventricles
    Pwl,
    /// Time-varying elastance ventricles in a volume-conserving closed loop
    Elastance,
}

impl From<Heart> for HeartKind {
    fn from(heart: Heart) -> Self {
        match heart {
            Heart::Pwl => HeartKind::Pwl,
            Heart::Elastance => HeartKind::Elastance,
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Law {
    /// Narrowed R, L, C with the expansion loss linearised at the healthy peak flow
    Linear,
    /// Young & Tsai's flow-dependent drop as a B source
    YoungTsai,
}

impl From<Law> for StenosisModel {
    fn from(law: Law) -> Self {
        match law {
            Law::Linear => StenosisModel::Linear,
            Law::YoungTsai => StenosisModel::YoungTsai,
        }
    }
}

/// The model flags shared by `arterial`, `demo` and `sweep`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ModelArgs {
    /// Ventricle model
    #[arg(long, value_enum, default_value = "pwl")]
    pub heart: Heart,
    /// Pressure-flow law of a stenosed segment
    #[arg(long = "stenosis-model", value_enum, default_value = "linear")]
    pub stenosis_model: Law,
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
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub stenoses: StenosisArgs,
}

/// The stenosis flags shared by `arterial` and `impedance`.
#[derive(Debug, Clone, clap::Args)]
pub struct StenosisArgs {
    /// Stenosis KEY:PERCENT (middle segment) or KEY:SEGMENT:PERCENT; repeatable. With the
    /// linear model the healthy deck is simulated once: its peak flow through the segment
    /// sets the expansion loss
    #[arg(long = "stenosis", value_name = "KEY[:SEG]:PERCENT")]
    pub stenosis: Vec<String>,
    /// How stenosis percentages are graded
    #[arg(long = "stenosis-mode", value_enum, default_value = "diameter")]
    pub stenosis_mode: Grading,
}

impl StenosisArgs {
    /// The stenoses given; a malformed one is a usage error naming it.
    pub fn parse(&self) -> Result<Vec<Stenosis>, Error> {
        self.stenosis
            .iter()
            .map(|s| Stenosis::parse(s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(Error::Usage)
    }
}

impl Args {
    /// The library options these flags describe.
    pub fn options(&self) -> Result<ArterialOptions, Error> {
        let stenoses = self.stenoses.parse()?;
        Ok(ArterialOptions {
            cycles: self.cycles,
            heart_rate_bpm: self.heart_rate,
            valves: match self.valves {
                Valves::Shockley => ValveKind::Shockley,
                Valves::Ideal => ValveKind::Ideal,
            },
            heart: self.model.heart.into(),
            wall_motion: !self.no_wall_motion,
            stenoses,
            stenosis_mode: self.stenoses.stenosis_mode.into(),
            stenosis_model: self.model.stenosis_model.into(),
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
    let text = deck_text(&options)?;
    match &args.output {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| Error::io(path.display().to_string(), e))?
        }
        None => super::print_stdout(&text)?,
    }
    Ok(0)
}
