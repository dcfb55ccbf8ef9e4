//! `hemospice impedance [-o DIR]`: the arterial tree's input impedance at the aortic root.
//! Builds the impedance deck ([`crate::arterial::impedance`]: heart, valves, wall motion and
//! venous return removed, 1 ml/s AC into the root), solves it ([`crate::arterial::spectrum`])
//! and writes to DIR `impedance.cir` (the deck, for ngspice), `impedance.csv`
//! (`frequency,mag(z),phase(z)`: Hz, mmHg·s/ml, degrees) and `impedance.png` (modulus and
//! phase, the first 10 harmonics of the heart rate marked); then prints the input resistance,
//! the characteristic impedance, the first minimum of |Z| and the phase's first zero
//! crossing, in mmHg·s/ml and dyn·s/cm⁵.

use super::arterial::{ModelArgs, StenosisArgs};
use crate::arterial::impedance::{self, AcSweep, DYN_S_PER_CM5};
use crate::arterial::spectrum::{self, Figures, Spectrum, CHARACTERISTIC_BAND};
use crate::arterial::ArterialOptions;
use crate::error::Error;
use crate::output::{
    bode_png, BodeOptions, CsvWriter, Magnitude, OutputSink, Units, VarKind, Variable, Waveforms,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Harmonics of the heart rate marked on the plot.
const HARMONICS: u32 = 10;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for impedance.cir, impedance.csv and impedance.png (created if missing)
    #[arg(
        short = 'o',
        long = "out",
        value_name = "DIR",
        default_value = "impedance-output"
    )]
    pub out: PathBuf,
    /// The heart is replaced by a 1 ml/s AC flow source at the aortic root (valves,
    /// wall-motion sources and venous return removed). This is the only mode; the flag
    /// states it
    #[arg(long = "heart-removed")]
    pub heart_removed: bool,
    /// Heart rate in beats per minute: its first 10 harmonics are marked on the plot
    #[arg(long = "heart-rate", default_value_t = 75.0, value_name = "BPM")]
    pub heart_rate: f64,
    /// Frequencies per decade of the .ac sweep
    #[arg(long, default_value_t = 50, value_name = "N")]
    pub points: u32,
    /// Start of the sweep, Hz
    #[arg(long, default_value_t = 0.1, value_name = "HZ")]
    pub fstart: f64,
    /// End of the sweep, Hz
    #[arg(long, default_value_t = 25.0, value_name = "HZ")]
    pub fstop: f64,
    /// --heart shapes only the healthy run that linearises a linear-model stenosis
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub stenoses: StenosisArgs,
}

impl Args {
    fn options(&self) -> Result<(ArterialOptions, AcSweep), Error> {
        let stenoses = self.stenoses.parse()?;
        let opts = ArterialOptions {
            heart_rate_bpm: self.heart_rate,
            heart: self.model.heart.into(),
            stenoses,
            stenosis_mode: self.stenoses.stenosis_mode.into(),
            stenosis_model: self.model.stenosis_model.into(),
            ..ArterialOptions::default()
        };
        let sweep = AcSweep {
            points_per_decade: self.points,
            fstart: self.fstart,
            fstop: self.fstop,
        };
        opts.validate().map_err(Error::Usage)?;
        sweep.validate().map_err(Error::Usage)?;
        Ok((opts, sweep))
    }
}

pub fn execute(args: Args) -> Result<u8, Error> {
    let (opts, sweep) = args.options()?;
    let generated = impedance::generate(&opts, &sweep)?;
    let deck = generated.deck().map_err(Error::Usage)?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(args.out.display().to_string(), e))?;
    let cir = args.out.join("impedance.cir");
    std::fs::write(&cir, generated.text()).map_err(|e| Error::io(cir.display().to_string(), e))?;
    let solved = spectrum::solve(&deck)?;
    let z = impedance_plot(&solved);
    write_csv(&z, &args.out.join("impedance.csv"))?;
    let hz = opts.heart_rate_bpm / 60.0;
    let plot = BodeOptions {
        title: Some(format!(
            "Input impedance at the aortic root (heart removed, {} bpm harmonics marked)",
            opts.heart_rate_bpm
        )),
        magnitude: Magnitude::Linear,
        units: Units::Arterial,
        magnitude_label: Some("|Z| (mmHg·s/ml)".into()),
        markers: (1..=HARMONICS).map(|k| f64::from(k) * hz).collect(),
        markers_label: format!("harmonics 1-{HARMONICS} of {hz:.4} Hz"),
        ..BodeOptions::default()
    };
    bode_png(&z, &[1], &args.out.join("impedance.png"), &plot)?;
    super::print_stdout(&report(&spectrum::figures(&solved), &solved, &args.out))?;
    Ok(0)
}

/// A complex plot of `frequency` and `z` alone.
fn impedance_plot(s: &Spectrum) -> Waveforms {
    let n = s.frequency.len();
    Waveforms {
        title: "hemospice arterial tree input impedance".into(),
        plotname: "AC Analysis".into(),
        vars: vec![
            Variable {
                name: "frequency".into(),
                kind: VarKind::Frequency,
            },
            Variable {
                name: "z".into(),
                kind: VarKind::Voltage,
            },
        ],
        data: vec![s.frequency.clone(), s.z.iter().map(|p| p.0).collect()],
        imag: vec![vec![0.0; n], s.z.iter().map(|p| p.1).collect()],
    }
}

/// `frequency,mag(z),phase(z)` through the CSV writer's magnitude/phase columns.
fn write_csv(z: &Waveforms, path: &Path) -> Result<(), Error> {
    let io = |e| Error::io(path.display().to_string(), e);
    let mut csv = CsvWriter::create(path)?;
    csv.begin_complex(&z.title, &z.plotname, &z.vars)
        .map_err(io)?;
    for i in 0..z.len() {
        csv.push(&[z.data[0][i], 0.0, z.data[1][i], z.imag[1][i]])
            .map_err(io)?;
    }
    csv.finish().map_err(io)
}

fn report(f: &Figures, s: &Spectrum, out: &Path) -> String {
    let (lo, hi) = (
        s.frequency.first().copied().unwrap_or(f64::NAN),
        s.frequency.last().copied().unwrap_or(f64::NAN),
    );
    let mut text = format!(
        "Input impedance at the aortic root (1 ml/s AC, heart removed): {} frequencies, \
         {lo:.4}-{hi:.4} Hz\n\n",
        s.frequency.len()
    );
    let both = |z: f64| format!("{z:.4} mmHg·s/ml = {:.1} dyn·s/cm^5", z * DYN_S_PER_CM5);
    let hz = |x: Option<f64>| x.map_or("none in the sweep".to_string(), |f| format!("{f:.3} Hz"));
    let (a, b) = CHARACTERISTIC_BAND;
    let rows = [
        (
            "input resistance Z(0)".to_string(),
            both(f.input_resistance),
        ),
        (
            format!("characteristic impedance ({a}-{b} Hz)"),
            f.characteristic_impedance.map_or(
                "not computed: the sweep does not cover the band".to_string(),
                both,
            ),
        ),
        ("first minimum of |Z|".to_string(), hz(f.first_minimum)),
        ("phase first crosses zero".to_string(), hz(f.phase_zero)),
    ];
    for (label, value) in rows {
        let _ = writeln!(text, "  {label:<36} {value}");
    }
    let _ = writeln!(
        text,
        "\nWrote {0}/impedance.cir, {0}/impedance.csv, {0}/impedance.png",
        out.display()
    );
    text
}
