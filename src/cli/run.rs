//! `hemospice run DECK`: parse, elaborate and simulate a deck; stream the waveforms to a
//! rawfile (binary, or ASCII with `--ascii`) or CSV, and optionally draw a PNG. Every analysis
//! of the deck runs, in ngspice's order ([`super::analyses`]); `.meas` results also go to
//! `OUTPUT.meas.json`.
//!
//! A failed or interrupted (Ctrl-C) run still leaves a complete, valid file with every point
//! computed so far, and its plot; the exit code is then 1.

use crate::analysis::EngineOptions;
use crate::cli::plot::UnitsArg;
use crate::error::Error;
use crate::output::plot::default_vectors;
use crate::output::{
    open_sink, plot_png, BackgroundSink, OutputSink, PlotOptions, Units, Variable, Waveforms,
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
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.deck));
    // Written on a thread of its own, beside the simulation.
    let mut file = BackgroundSink::new(open_sink(&output, args.ascii)?);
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
    drop(file);
    if !circuit.measures.is_empty() {
        let json = output.with_extension("meas.json");
        std::fs::write(&json, crate::meas::to_json(&outcome.measures))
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
        Ok(()) => {
            eprintln!("wrote {}: {}", output.display(), outcome.summary.join("; "));
            Ok(0)
        }
        Err(e) => {
            eprintln!(
                "{}: the points computed before the failure were written",
                output.display()
            );
            Err(Error::Sim(e))
        }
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
