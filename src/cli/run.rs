//! `hemospice run DECK`: parse, elaborate and simulate a deck; stream the waveforms to a
//! rawfile (binary, or ASCII with `--ascii`) or CSV, and optionally draw a PNG. Every analysis
//! of the deck runs, in ngspice's order ([`super::analyses`]); `.meas` results also go to
//! `OUTPUT.meas.json`.
//!
//! A failed or interrupted (Ctrl-C) run still leaves a complete, valid file with every point
//! computed so far, and its plot; the exit code is then 1.

use crate::analysis::periodic::{sources::Drive, PeriodicSpec};
use crate::analysis::EngineOptions;
use crate::cli::periodic::{self, StateUnits, DEFAULT_MAX_PERIODS};
use crate::cli::plot::UnitsArg;
use crate::error::Error;
use crate::error::SimError;
use crate::output::plot::default_vectors;
use crate::output::{
    open_plots_sink, plot_files, plot_png, BackgroundSink, OutputSink, PlotOptions, Units,
    Variable, Waveforms,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The netlist to simulate (.cir)
    pub deck: PathBuf,
    /// Output file: `.raw` (ngspice rawfile) or `.csv` [default: DECK's name with .raw, in
    /// the current directory]
    ///
    /// A rawfile holds one plot per analysis, as ngspice writes it. A CSV file holds one
    /// plot: with several analyses, `out.csv` becomes one file per plot (`out.ac.csv`,
    /// `out.dc.csv`, `out.op.csv`, `out.tran.csv`); an `.ac` plot's columns are `frequency`,
    /// then `mag(V)` and `phase(V)` (degrees) per vector.
    ///
    /// An existing file is replaced by a new one with the same permissions (a symlink is
    /// written through, a file with other hard links truncated in place).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Write the rawfile as ASCII instead of binary
    #[arg(long)]
    pub ascii: bool,
    /// Also draw the waveforms to this PNG
    #[arg(long, value_name = "PNG")]
    pub plot: Option<PathBuf>,
    /// Vector to plot, e.g. `v(out)` or `i(v1)` (repeatable; default: the first 6 node
    /// voltages). The output file always holds every saved vector.
    #[arg(long = "probe", value_name = "VEC")]
    pub probes: Vec<String>,
    /// Plot axis units: `si` (V, A) or `mmhg` (mmHg, ml/s: the arterial netlist's units)
    #[arg(long, value_enum, default_value = "si")]
    pub units: UnitsArg,
    /// Plot only the last SECONDS of the run
    #[arg(long, value_name = "SECONDS")]
    pub last: Option<f64>,
    /// Switch off every fast path of the engine (series-node and inductor-branch
    /// elimination, junction-space Newton, breakpoint restart classification, the ringing
    /// and snap-off guards): the plain SPICE methods, slower, to cross-check a result
    #[arg(long)]
    pub no_fast_paths: bool,
    /// Solve for the periodic steady state and write its converged cycle instead of the
    /// run from the deck's start; PERIOD in seconds, TOL in the deck's voltage unit
    /// (mmHg in the arterial deck) [default TOL: 1e-3]
    ///
    /// PERIOD must be a whole number of every source's period (e.g. 0.8 for the arterial
    /// deck at 75 beats/min). From the deck's initial state, each period is integrated as in
    /// the plain run, and Anderson acceleration corrects the states (capacitor voltages,
    /// inductor currents) at every period boundary. It stops when both ends of the last
    /// period are estimated to lie within TOL of the periodic state, in every capacitor
    /// voltage (a deck without capacitors: every inductor current, in the deck's current
    /// unit), and prints the periods and time steps it took and the residual
    /// |Φ(x0) − x0| of that period per kind (voltages, currents). That period is written,
    /// then --write-cycles − 1 more, continued plainly, with times shifted by a whole number
    /// of periods so that they end at the last period boundary at or before TSTOP (TSTART
    /// is not used). Not converged within --max-periods: the last period is written and
    /// the exit code is 1.
    #[arg(long, value_name = "PERIOD[:TOL]")]
    pub periodic: Option<String>,
    /// With --periodic: the converged cycles written
    #[arg(long, value_name = "N", default_value_t = 1, requires = "periodic",
          value_parser = clap::value_parser!(u32).range(1..))]
    pub write_cycles: u32,
    /// With --periodic: the periods integrated at most
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_PERIODS as u32,
          requires = "periodic", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_periods: u32,
}

/// Set by Ctrl-C: the transient stops at its next step and the output is finished.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub fn execute(args: Args) -> Result<u8, Error> {
    let loaded = crate::load(&args.deck)?;
    for w in &loaded.warnings {
        eprintln!("{w}");
    }
    let circuit = &loaded.circuit;
    if circuit.analyses.is_empty() {
        return Err(Error::Usage(format!(
            "{}: the deck has no analysis card; add e.g. `.tran 1u 1m`, `.op`, `.dc V1 0 1 0.1` \
             or `.ac dec 10 1 1meg` (use `hemospice check` to only validate a deck)",
            args.deck.display()
        )));
    }
    let periodic = match &args.periodic {
        Some(text) => Some(periodic::spec_for(
            circuit,
            text,
            args.write_cycles as usize,
            args.max_periods as usize,
        )?),
        None => None,
    };
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.deck));
    let kinds: Vec<&str> = match periodic {
        Some(_) => vec!["tran"],
        None => circuit.analyses.iter().map(|a| a.kind()).collect(),
    };
    // Written on a thread of its own, beside the simulation.
    let mut file = BackgroundSink::new(open_plots_sink(&output, args.ascii, &kinds)?);
    let shown = plot_files(&output, &kinds)
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let mut recorder = args
        .plot
        .as_ref()
        .map(|_| Recorder::new(args.probes.clone()));
    // A second handler cannot be installed (e.g. in tests); the first one serves.
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    INTERRUPTED.store(false, Ordering::SeqCst);
    let engine = match args.no_fast_paths {
        true => EngineOptions::NONE,
        false => EngineOptions::ALL,
    };
    let (measures, result) = match &periodic {
        Some((spec, drive)) => {
            let mut tee = Tee {
                first: &mut file,
                second: recorder.as_mut().map(|r| r as &mut dyn OutputSink),
            };
            let units = state_units(&args);
            let written = run_periodic(circuit, &engine, (spec, *drive), &mut tee, units);
            (None, written)
        }
        None => {
            let (outcome, result) = super::analyses::run_all(
                circuit,
                &engine,
                &mut file,
                recorder.as_mut().map(|r| r as &mut dyn OutputSink),
                &INTERRUPTED,
                &mut |text| {
                    let _ = super::print_stdout(text);
                },
            );
            let written = result.map(|()| outcome.summary.join("; "));
            (Some(outcome.measures), written)
        }
    };
    drop(file);
    if let Some(measures) = measures.filter(|_| !circuit.measures.is_empty()) {
        let json = output.with_extension("meas.json");
        std::fs::write(&json, crate::meas::to_json(&measures))
            .map_err(|e| Error::io(json.display().to_string(), e))?;
    }
    if let (Some(png), Some(recorder)) = (&args.plot, &recorder) {
        if let Some(missing) = &recorder.missing {
            return Err(Error::Usage(format!(
                "--probe {missing}: no such vector (vectors look like v(node) or i(vsource))"
            )));
        }
        if recorder.waves.len() > 1 {
            let opts = PlotOptions {
                last_seconds: args.last,
                units: match args.units {
                    UnitsArg::Si => Units::Si,
                    UnitsArg::Mmhg => Units::Arterial,
                },
                ..PlotOptions::default()
            };
            plot_png(&recorder.waves, &recorder.plotted(), png, &opts)?;
        }
    }
    match result {
        Ok(written) => {
            eprintln!("wrote {shown}: {written}");
            Ok(0)
        }
        Err(e) => {
            eprintln!("{shown}: the points computed before the failure were written");
            Err(Error::Sim(e))
        }
    }
}

fn state_units(args: &Args) -> StateUnits {
    match args.units {
        UnitsArg::Si => StateUnits::SI,
        UnitsArg::Mmhg => StateUnits::ARTERIAL,
    }
}

/// The periodic solve, its report printed; what was written, or, for a solve that missed
/// its tolerance, a simulation failure (its last period written).
fn run_periodic(
    circuit: &crate::circuit::Circuit,
    engine: &EngineOptions,
    (spec, drive): (&PeriodicSpec, Drive),
    sink: &mut dyn OutputSink,
    units: StateUnits,
) -> Result<String, SimError> {
    let outcome = crate::analysis::periodic_with(circuit, engine, spec, drive, sink, &INTERRUPTED)?;
    eprint!("{}", periodic::report(&outcome, spec, units));
    match outcome.converged {
        true => Ok(format!(
            "{} cycle{} of the periodic state from t = {} s ({} time points)",
            spec.cycles,
            if spec.cycles == 1 { "" } else { "s" },
            outcome.written_from,
            outcome.written_points
        )),
        false => Err(periodic::not_converged(&outcome, spec, units)),
    }
}

/// `deck.cir` → `deck.raw` in the current directory.
fn default_output(deck: &Path) -> PathBuf {
    let stem = deck.file_stem().unwrap_or(deck.as_os_str());
    PathBuf::from(stem).with_extension("raw")
}

/// Forwards every call to two sinks.
pub(super) struct Tee<'a, 'b, 'c> {
    pub first: &'a mut (dyn OutputSink + 'b),
    pub second: Option<&'a mut (dyn OutputSink + 'c)>,
}

impl OutputSink for Tee<'_, '_, '_> {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()> {
        self.first.begin(title, plotname, vars)?;
        match &mut self.second {
            Some(s) => s.begin(title, plotname, vars),
            None => Ok(()),
        }
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        self.first.push(values)?;
        match &mut self.second {
            Some(s) => s.push(values),
            None => Ok(()),
        }
    }

    fn begin_complex(
        &mut self,
        title: &str,
        plotname: &str,
        vars: &[Variable],
    ) -> std::io::Result<()> {
        self.first.begin_complex(title, plotname, vars)?;
        match &mut self.second {
            Some(s) => s.begin_complex(title, plotname, vars),
            None => Ok(()),
        }
    }

    fn finish(&mut self) -> std::io::Result<()> {
        let a = self.first.finish();
        let b = match &mut self.second {
            Some(s) => s.finish(),
            None => Ok(()),
        };
        a.and(b)
    }
}

/// Keeps in memory only the vectors a plot needs.
struct Recorder {
    probes: Vec<String>,
    /// Indices of the kept vectors in the simulation's variable list (time first).
    picked: Vec<usize>,
    waves: Waveforms,
    /// A probe that names no vector.
    missing: Option<String>,
}

impl Recorder {
    fn new(probes: Vec<String>) -> Self {
        Recorder {
            probes,
            picked: Vec::new(),
            waves: Waveforms::default(),
            missing: None,
        }
    }

    /// Indices into `waves` of the plotted vectors (all but time).
    fn plotted(&self) -> Vec<usize> {
        (1..self.waves.vars.len()).collect()
    }
}

impl OutputSink for Recorder {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()> {
        let all = Waveforms {
            vars: vars.to_vec(),
            ..Waveforms::default()
        };
        self.picked = vec![0];
        if self.probes.is_empty() {
            self.picked.extend(default_vectors(&all));
        } else {
            for p in &self.probes {
                match all.find(p) {
                    Some(i) => self.picked.push(i),
                    None => self.missing = Some(p.clone()),
                }
            }
        }
        let kept: Vec<Variable> = self.picked.iter().map(|&i| vars[i].clone()).collect();
        self.waves.begin(title, plotname, &kept)
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        for (column, &i) in self.waves.data.iter_mut().zip(&self.picked) {
            column.push(values[i]);
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
