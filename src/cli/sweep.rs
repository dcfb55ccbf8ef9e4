//! `hemospice sweep`: stenosis sweeps of the arterial model (the paper's Figs 15–19 by
//! default), in parallel, optionally as one shard of many; `hemospice sweep merge DIR…`
//! joins shards. A thin adapter over [`crate::sweep`].

use crate::arterial::stenosis::slow_run_warning;
use crate::arterial::{HeartKind, StenosisMode, StenosisModel};
use crate::cli::arterial::{Grading, ModelArgs};
use crate::error::Error;
use crate::sweep::chart::write_charts;
use crate::sweep::engine::simulation_count;
use crate::sweep::plan::{
    default_percents, heart_name, mode_name, model_name, parse_percents, vessel_sweep,
    DEFAULT_VESSELS,
};
use crate::sweep::report::{read_result, write_tables};
use crate::sweep::{merge, run_sweep, Shard, Start, SweepResult, SweepSettings};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Join shard outputs (each DIR holds a sweep.json from `--shard I/N`) into full outputs
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard output directories (or their sweep.json files)
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged sweep.csv, sweep.json and PNGs
    #[arg(long, default_value = "sweep", value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Output directory for sweep.csv, sweep.json and the PNGs
    #[arg(long, default_value = "sweep", value_name = "DIR")]
    pub out: PathBuf,
    /// Vessel to sweep (repeatable; default: thoracic abd_upper abd_lower iliac_r femoral_r)
    #[arg(long = "vessel", value_name = "KEY")]
    pub vessels: Vec<String>,
    /// Percentages: a list 30,40,50 or a range FROM:TO:STEP (default: 30:80:10, femoral 10:70:10)
    #[arg(long, value_name = "LIST|A:B:STEP")]
    pub percents: Option<String>,
    /// How percentages are graded
    #[arg(long = "stenosis-mode", value_enum, default_value = "diameter")]
    pub stenosis_mode: Grading,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Stenosed segment, 1-based from the heart (default: each vessel's middle segment)
    #[arg(long, value_name = "K")]
    pub segment: Option<usize>,
    /// Parallel simulations (default: the number of CPUs)
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only slice I of N of the points and write a partial result (see `sweep merge`)
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Cardiac cycles per run, from the deck's initial conditions (the last one is reported)
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub cycles: u32,
    /// Start each stenosed point from the healthy run's final state and run N cycles
    /// instead (faster for small N, but not converged: see docs/sweeps.md, "How the points run")
    #[arg(long = "warm-cycles", value_name = "N")]
    pub warm_cycles: Option<u32>,
}

impl RunArgs {
    /// The settings these flags describe.
    pub fn settings(&self) -> Result<SweepSettings, Error> {
        let mode = StenosisMode::from(self.stenosis_mode);
        let keys: Vec<String> = if self.vessels.is_empty() {
            DEFAULT_VESSELS.iter().map(|k| k.to_string()).collect()
        } else {
            self.vessels.clone()
        };
        let given = self.percents.as_deref().map(parse_percents).transpose();
        let given = given.map_err(Error::Usage)?;
        let vessels = keys
            .iter()
            .map(|key| {
                let percents = given.clone().unwrap_or_else(|| default_percents(key));
                vessel_sweep(key, self.segment, &percents)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Error::Usage(format!("sweep: {e}")))?;
        let settings = SweepSettings {
            vessels,
            stenosis_mode: mode_name(mode).into(),
            heart: heart_name(HeartKind::from(self.model.heart)).into(),
            stenosis_model: model_name(StenosisModel::from(self.model.stenosis_model)).into(),
            baseline_cycles: self.cycles,
            start: match self.warm_cycles {
                Some(cycles) => Start::Warm { cycles },
                None => Start::Cold,
            },
        };
        settings
            .validate()
            .map_err(|e| Error::Usage(format!("sweep: {e}")))?;
        Ok(settings)
    }
}

pub fn execute(args: Args) -> Result<u8, Error> {
    match args.command {
        Some(Command::Merge(m)) => execute_merge(&m),
        None => execute_run(&args.run),
    }
}

fn execute_run(args: &RunArgs) -> Result<u8, Error> {
    let settings = args.settings()?;
    let mode = StenosisMode::from(args.stenosis_mode);
    for v in &settings.vessels {
        let slowest = v.percents.iter().copied().fold(0.0, f64::max);
        if let Some(warning) = slow_run_warning(&v.key, slowest, mode) {
            eprintln!("{warning}");
        }
    }
    let shard = args.shard.as_deref().map(Shard::parse).transpose();
    let shard = shard.map_err(Error::Usage)?;
    let jobs = match args.jobs {
        Some(0) => return Err(Error::Usage("--jobs must be at least 1".into())),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let total = simulation_count(&settings, shard) as u64;
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "sweep {bar:40} {pos}/{len} simulations, {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let result = run_sweep(&settings, shard, jobs, &|| bar.inc(1));
    bar.finish_and_clear();
    let result = result?;
    eprintln!(
        "sweep: {total} simulations on {jobs} thread(s) in {:.2} s",
        started.elapsed().as_secs_f64()
    );
    write_outputs(&result, &args.out)?;
    Ok(0)
}

fn execute_merge(args: &MergeArgs) -> Result<u8, Error> {
    let parts = args
        .dirs
        .iter()
        .map(|d| Ok((d.display().to_string(), read_result(d)?)))
        .collect::<Result<Vec<_>, Error>>()?;
    let merged = merge(&parts)?;
    write_outputs(&merged, &args.out)?;
    Ok(0)
}

/// Tables always; charts only for a complete sweep.
fn write_outputs(result: &SweepResult, dir: &Path) -> Result<(), Error> {
    write_tables(result, dir)?;
    let shown = dir.display();
    match result.shard {
        Some(s) => eprintln!(
            "wrote shard {}/{} ({} rows) to {shown}/sweep.json and sweep.csv; join with `hemospice sweep merge`",
            s.index,
            s.count,
            result.rows.len()
        ),
        None => {
            let grading = result.settings.stenosis_mode.clone();
            let charts = write_charts(result, dir, &grading)?;
            eprintln!(
                "wrote {shown}/sweep.csv, {shown}/sweep.json and {} PNGs",
                charts.len()
            );
            super::print_stdout(&summary(result))?;
        }
    }
    Ok(())
}

/// Upstream / downstream SBP and MAP, pd/pa and convergence per vessel and percent.
fn summary(result: &SweepResult) -> String {
    let mut out = String::from(
        "vessel        seg  percent  SBP up  SBP down  MAP up  MAP down  pd/pa  LV peak  (mmHg)\n",
    );
    let mut flagged = 0;
    for v in &result.settings.vessels {
        for r in result.curve(&v.key) {
            flagged += usize::from(!r.converged);
            out.push_str(&format!(
                "{:<13} {:>3}  {:>7}  {:>6.1}  {:>8.1}  {:>6.1}  {:>8.1}  {:>5.3}  {:>7.1}{}\n",
                v.key,
                v.segment,
                r.percent,
                r.upstream.sbp_mmhg,
                r.downstream.sbp_mmhg,
                r.upstream.map_mmhg,
                r.downstream.map_mmhg,
                r.pd_pa,
                r.lv_peak_mmhg.value,
                if r.converged { "" } else { "  NOT CONVERGED" }
            ));
        }
    }
    if flagged > 0 {
        out.push_str(&format!(
            "{flagged} point(s) changed by more than {} mmHg from the cycle before the reported \
             one: run more --cycles\n",
            crate::sweep::report::CONVERGENCE_LIMIT_MMHG
        ));
    }
    out
}
