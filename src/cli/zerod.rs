//! `hemospice zerod import|run|compare`: svZeroDSolver models as SPICE decks, simulated and
//! written in svZeroD's output layout, and compared with svZeroD's results. Adapters over
//! [`crate::zerod`].

use crate::error::Error;
use crate::output::{
    plot_panels, read_results, select_plot, Panel, PlotOptions, Units, VarKind, Variable, Waveforms,
};
use crate::zerod::{self, compare, Outcome, Table};
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
#[command(
    about = "svZeroDSolver models: import as SPICE decks, run, compare results",
    long_about = "svZeroDSolver (SimVascular's 0D solver) describes lumped cardiovascular \
models in JSON: vessels, junctions, boundary conditions, chambers, valves. `zerod import` \
writes such a model as a SPICE deck with the same equations (ngspice 39.3 runs it too); \
`zerod run` simulates it and writes the results in svZeroD's own layout; `zerod compare` \
checks a result against svZeroD's.\n\n\
Pressure is voltage and flow is current, in the units of the configuration (svZeroD's are \
usually cgs: dyn/cm^2 and ml/s).\n\n\
Supported blocks: BloodVessel (R, C, L, stenosis), BloodVesselCRL, BloodVesselRC, \
NORMAL_JUNCTION, BloodVesselJunction, FLOW, PRESSURE, RESISTANCE, RCR, CORONARY, \
CORONARY_VAR_RES, ClosedLoopRCR, ValveTanh, PiecewiseValve, ChamberElastanceInductor, \
ChamberElastanceInductorExponential, LinearElastanceChamber (activation half_cosine, \
piecewise_cosine, two_hill, wrapping_cosine). Others (ClosedLoopHeartAndPulmonary, \
ClosedLoopCoronaryLeft/Right, ChamberSphere, external coupling) are refused with the \
reason, exit 2."
)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Write the SPICE deck of an svZeroDSolver configuration
    #[command(long_about = "Write the SPICE deck of an svZeroDSolver configuration \
(stdout, or -o DECK.cir). Node and element names come from the svZeroD names; the header \
maps every block to its elements, states the units, the time settings taken from \
simulation_parameters (period from the boundary time series, cycles, svZeroD's step) and \
how the initial state is set (svZeroD's steady state, or initial_condition with UIC).\n\n\
Exit codes: 0 ok, 2 a fault in the configuration (the message gives its JSON path, e.g. \
vessels[2].zero_d_element_values.R_poiseuille) or an unsupported block.")]
    Import(ImportArgs),
    /// Simulate a configuration; write result.csv, result.json, result.png and the deck
    #[command(
        long_about = "Import and simulate an svZeroDSolver configuration and write, \
into DIR: result.csv and result.json in svZeroD's output layout (vessel-based `name, time, \
flow_in, flow_out, pressure_in, pressure_out`, or variable-based `name, time, y` with \
output_variable_based; derivatives and means as the configuration asks), on svZeroD's \
output times (the last cycle, or all cycles with output_all_cycles); result.png with the \
inlet and outlet pressures and flows; model.cir, the deck that ran.\n\n\
With use_cycle_to_cycle_error, cycles are added as svZeroD adds them. With --rawfile, \
the results of another simulator run on the imported deck are laid out instead.\n\n\
Exit codes: 0 ok, 1 the simulation failed (the points computed are written), 2 a fault in \
the configuration."
    )]
    Run(RunArgs),
    /// Compare a result with svZeroD's, per variable; exit 1 when they differ
    #[command(long_about = "Compare OURS with a reference RESULT (svZeroD's \
result_*.json, or any result.json in that layout), row by row within each name. Per series \
(a vessel's flow_in, a variable's y, ...) the error is max |ours - ref| over max |ref|; \
the series passes when it is at most --reltol.\n\n\
Exit codes: 0 all agree, 1 a series differs (or rows/variables are missing), 2 a file \
cannot be read or is not a result table.")]
    Compare(CompareArgs),
}

#[derive(Debug, clap::Args)]
pub struct ImportArgs {
    /// svZeroDSolver configuration (.json)
    pub config: PathBuf,
    /// Write the deck here (stdout when absent)
    #[arg(short, long, value_name = "DECK.cir")]
    pub output: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// svZeroDSolver configuration (.json)
    pub config: PathBuf,
    /// Output directory [default: CONFIG's name with `-results`, in the current directory]
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Do not simulate: lay out this rawfile of the imported deck instead (e.g. ngspice's
    /// `ngspice -b -r out.raw model.cir`)
    #[arg(long, value_name = "RAW")]
    pub rawfile: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Reference result (svZeroD's result_*.json)
    pub reference: PathBuf,
    /// Result to check (e.g. the result.json of `zerod run`)
    pub ours: PathBuf,
    /// Largest accepted error, relative to each series' largest magnitude
    #[arg(long, default_value_t = 1e-4)]
    pub reltol: f64,
}

pub fn execute(args: Args) -> Result<u8, Error> {
    match args.command {
        Command::Import(a) => import(a),
        Command::Run(a) => run(a),
        Command::Compare(a) => compare_files(a),
    }
}

fn source_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into(),
    )
}

fn import(args: ImportArgs) -> Result<u8, Error> {
    let config = zerod::read_config(&args.config)?;
    let imported = zerod::import(&config, &source_name(&args.config));
    match &args.output {
        Some(path) => write(path, &imported.deck)?,
        None => super::print_stdout(&imported.deck)?,
    }
    Ok(0)
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|e| Error::io(path.display().to_string(), e))
}

fn run(args: RunArgs) -> Result<u8, Error> {
    let config = zerod::read_config(&args.config)?;
    let dir = args.output.clone().unwrap_or_else(|| {
        let stem = args.config.file_stem().unwrap_or(args.config.as_os_str());
        PathBuf::from(format!("{}-results", stem.to_string_lossy()))
    });
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    let source = source_name(&args.config);
    let outcome = match &args.rawfile {
        Some(raw) => {
            let waves = select_plot(read_results(raw)?, None, raw)?;
            zerod::from_waveforms(&config, &source, waves)?
        }
        None => zerod::run(&config, &source)?,
    };
    write(&dir.join("model.cir"), &outcome.imported.deck)?;
    write(&dir.join("result.csv"), &outcome.table.to_csv())?;
    write(&dir.join("result.json"), &outcome.table.to_json())?;
    let png = dir.join("result.png");
    plot(&outcome, &png, &source_name(&args.config))?;
    eprintln!(
        "wrote {}: model.cir, result.csv, result.json ({} rows), result.png ({} cycles simulated)",
        dir.display(),
        outcome.table.rows.len(),
        outcome.imported.timing.cycles
    );
    match outcome.failure {
        Some(e) => {
            eprintln!(
                "{}: the points computed before the failure were written",
                dir.display()
            );
            Err(Error::Sim(e))
        }
        None => Ok(0),
    }
}

/// Two panels, pressures and flows at the vessels' inlets and outlets (the first four
/// vessels), over svZeroD's output window at the simulation's own time points.
fn plot(outcome: &Outcome, path: &Path, title: &str) -> Result<(), Error> {
    let layout = &outcome.imported.layout;
    let timing = &outcome.imported.timing;
    let output = timing.output();
    let (Some(&(first, label0)), Some(&(last, _))) = (output.first(), output.last()) else {
        return Ok(());
    };
    let (t0, t1) = (timing.time(first), timing.time(last));
    let sim_time = outcome.waves.data.first().cloned().unwrap_or_default();
    let mut times: Vec<f64> = sim_time
        .into_iter()
        .filter(|&t| t >= t0 && t <= t1)
        .collect();
    if times.len() < 2 {
        times = output.iter().map(|&(i, _)| timing.time(i)).collect();
    }
    let samples = layout.sample(&outcome.waves, &times);
    let shift = t0 - label0;
    let mut waves = Waveforms {
        title: title.to_string(),
        plotname: "svZeroD model".into(),
        vars: vec![Variable {
            name: "time".into(),
            kind: VarKind::Time,
        }],
        data: vec![times.iter().map(|t| t - shift).collect()],
        imag: Vec::new(),
    };
    let mut pressures = Vec::new();
    let mut flows = Vec::new();
    let picked: Vec<(String, usize, VarKind)> = if layout.vessels.is_empty() {
        layout
            .variables
            .iter()
            .enumerate()
            .filter_map(|(i, v)| {
                let kind = if v.name.starts_with("pressure:") {
                    VarKind::Voltage
                } else if v.name.starts_with("flow:") {
                    VarKind::Current
                } else {
                    return None;
                };
                Some((v.name.clone(), i, kind))
            })
            .collect()
    } else {
        layout
            .vessels
            .iter()
            .take(4)
            .flat_map(|r| {
                [
                    (
                        format!("{} pressure_in", r.name),
                        r.pressure_in,
                        VarKind::Voltage,
                    ),
                    (
                        format!("{} pressure_out", r.name),
                        r.pressure_out,
                        VarKind::Voltage,
                    ),
                    (format!("{} flow_in", r.name), r.flow_in, VarKind::Current),
                    (format!("{} flow_out", r.name), r.flow_out, VarKind::Current),
                ]
            })
            .collect()
    };
    for (name, i, kind) in picked {
        let list = if kind == VarKind::Voltage {
            &mut pressures
        } else {
            &mut flows
        };
        if list.len() >= crate::output::plot::MAX_SERIES {
            continue;
        }
        list.push(waves.vars.len());
        waves.vars.push(Variable { name, kind });
        waves.data.push(samples.values[i].clone());
    }
    let mut panels = Vec::new();
    for (title, vectors) in [("pressure", pressures), ("flow", flows)] {
        if !vectors.is_empty() {
            panels.push(Panel {
                title: title.into(),
                waves: &waves,
                vectors,
            });
        }
    }
    if panels.is_empty() {
        return Ok(());
    }
    let opts = PlotOptions {
        title: Some(title.to_string()),
        units: Units::Model,
        columns: 1,
        width: 1200,
        height: 1000,
        ..PlotOptions::default()
    };
    plot_panels(&panels, path, &opts)
}

fn read_table(path: &Path) -> Result<Table, Error> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, e))?;
    Table::from_json(&text).map_err(|m| Error::Usage(format!("{shown}: {m}")))
}

fn compare_files(args: CompareArgs) -> Result<u8, Error> {
    if !(args.reltol.is_finite() && args.reltol >= 0.0) {
        return Err(Error::Usage(format!(
            "--reltol {}: must be a non-negative number",
            args.reltol
        )));
    }
    let reference = read_table(&args.reference)?;
    let ours = read_table(&args.ours)?;
    let report = compare::compare(&reference, &ours, args.reltol);
    super::print_stdout(&format!("{report}\n"))?;
    Ok(if report.passed() { 0 } else { 1 })
}
