//! Waveform data and where it goes: ngspice rawfiles (read/write, ASCII/binary), CSV, PNG plots
//! (time plots, and Bode plots of `.ac` results).
//!
//! Simulations stream points into an [`OutputSink`]; readers return [`Waveforms`].
//! [`open_sink`] picks a writer by file extension, [`read_results`] a reader by content;
//! [`BackgroundSink`] runs a writer on its own thread; [`replace::create`] opens an output
//! file over an old one without waiting for the old one to be freed.

pub mod background;
pub mod bode;
pub mod cformat;
pub mod compare;
pub mod csv;
pub mod plot;
pub mod raw_read;
pub mod raw_write;
pub mod replace;

pub use background::BackgroundSink;
pub use bode::{bode_png, BodeOptions, Magnitude};
pub use compare::{compare, CompareOptions, CompareReport, Grid};
pub use csv::{read_csv, CsvWriter};
pub use plot::{plot_panels, plot_png, Panel, PlotOptions, Units};
pub use raw_read::read_rawfile;
pub use raw_write::{RawFormat, RawWriter};

use crate::error::Error;
use std::path::Path;

/// What a vector measures (rawfile `type` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarKind {
    Time,
    /// The scale of a small-signal (`.ac`) plot, Hz.
    Frequency,
    Voltage,
    Current,
}

/// One output vector: its name as ngspice writes it (`time`, `v(n1)`, `i(v1)`) and kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub kind: VarKind,
}

/// A whole plot held in memory: `data[var][point]`, variable 0 is the scale (time,
/// frequency, the swept value). A complex plot (`.ac`) keeps the real parts in `data` and
/// the imaginary parts in `imag`, laid out alike; a real plot's `imag` is empty.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Waveforms {
    pub title: String,
    pub plotname: String,
    pub vars: Vec<Variable>,
    pub data: Vec<Vec<f64>>,
    pub imag: Vec<Vec<f64>>,
}

/// Receives a simulation's output as it is computed, one point at a time.
///
/// `finish` must leave a complete, valid file even after a failure part-way; it is called on
/// success, on simulation failure and on interruption.
pub trait OutputSink {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()>;
    /// One point: `values[0]` is time, then one value per variable, in `begin`'s order.
    /// In a complex plot, two values per variable: real and imaginary part.
    fn push(&mut self, values: &[f64]) -> std::io::Result<()>;
    fn finish(&mut self) -> std::io::Result<()>;
    /// Begin a complex plot (`.ac`): each point then carries `(re, im)` per variable.
    fn begin_complex(
        &mut self,
        _title: &str,
        plotname: &str,
        _vars: &[Variable],
    ) -> std::io::Result<()> {
        Err(std::io::Error::new(
            std::io::ErrorKind::Unsupported,
            format!("this output cannot hold the complex plot '{plotname}'"),
        ))
    }
}

impl OutputSink for Waveforms {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()> {
        self.title = title.to_string();
        self.plotname = plotname.to_string();
        self.vars = vars.to_vec();
        self.data = vec![Vec::new(); vars.len()];
        self.imag = Vec::new();
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        if self.is_complex() {
            let pairs = values.chunks_exact(2);
            for ((re, im), pair) in self.data.iter_mut().zip(&mut self.imag).zip(pairs) {
                re.push(pair[0]);
                im.push(pair[1]);
            }
            return Ok(());
        }
        for (column, &v) in self.data.iter_mut().zip(values) {
            column.push(v);
        }
        Ok(())
    }

    fn begin_complex(
        &mut self,
        title: &str,
        plotname: &str,
        vars: &[Variable],
    ) -> std::io::Result<()> {
        self.begin(title, plotname, vars)?;
        self.imag = vec![Vec::new(); vars.len()];
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Waveforms {
    /// Index of a vector by name, case-insensitive (`V(Out)` finds `v(out)`).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.vars
            .iter()
            .position(|v| v.name.eq_ignore_ascii_case(name))
    }

    pub fn len(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the plot holds complex values (`imag` laid out like `data`).
    pub fn is_complex(&self) -> bool {
        !self.imag.is_empty()
    }
}

/// The lowercase extension of `path` (`""` when it has none).
fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// A writer for `path` chosen by its extension: `.raw` → rawfile (ASCII when `ascii`, else
/// binary), `.csv` → CSV. Any other extension is a usage error. The file is created now.
pub fn open_sink(path: &Path, ascii: bool) -> Result<Box<dyn OutputSink + Send>, Error> {
    match extension(path).as_str() {
        "raw" => {
            let format = if ascii {
                RawFormat::Ascii
            } else {
                RawFormat::Binary
            };
            Ok(Box::new(RawWriter::create(path, format)?))
        }
        "csv" => Ok(Box::new(CsvWriter::create(path)?)),
        other => Err(Error::Usage(format!(
            "{}: unknown output format `.{other}` (use .raw for a rawfile or .csv)",
            path.display()
        ))),
    }
}

/// Whether the plots of a run whose analyses are `kinds` go to one CSV file each: a CSV
/// output of several plots.
fn csv_per_plot(path: &Path, kinds: &[&str]) -> bool {
    kinds.len() > 1 && extension(path) == "csv"
}

/// The files a run writing `kinds` (`ac`, `dc`, `op`, `tran`, in run order) to `path`
/// creates: `path` itself, or one CSV file per plot ([`csv::CsvPlots::paths`]).
pub fn plot_files(path: &Path, kinds: &[&str]) -> Vec<std::path::PathBuf> {
    match csv_per_plot(path, kinds) {
        true => csv::CsvPlots::paths(path, kinds),
        false => vec![path.to_path_buf()],
    }
}

/// A writer for the plots of a run whose analyses are `kinds`: as [`open_sink`], except
/// that a CSV output of several plots is one file per plot ([`csv::CsvPlots`]).
pub fn open_plots_sink(
    path: &Path,
    ascii: bool,
    kinds: &[&str],
) -> Result<Box<dyn OutputSink + Send>, Error> {
    match csv_per_plot(path, kinds) {
        true => Ok(Box::new(csv::CsvPlots::create(path, kinds)?)),
        false => open_sink(path, ascii),
    }
}

/// Read a results file, ours or ngspice's: a rawfile when it starts with `Title:` (any
/// extension), CSV when its extension is `.csv` or its first line holds commas. One entry per
/// plot (a CSV file holds one).
pub fn read_results(path: &Path) -> Result<Vec<Waveforms>, Error> {
    use std::io::Read;
    let shown = path.display().to_string();
    let mut head = [0u8; 256];
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(&shown, e))?;
    let n = file.read(&mut head).map_err(|e| Error::io(&shown, e))?;
    let head = String::from_utf8_lossy(head.get(..n).unwrap_or_default());
    let first_line = head.lines().next().unwrap_or_default();
    if first_line
        .trim_start()
        .to_ascii_lowercase()
        .starts_with("title:")
    {
        read_rawfile(path)
    } else if extension(path) == "csv" || first_line.contains(',') {
        Ok(vec![read_csv(path)?])
    } else if extension(path) == "raw" {
        // Let the rawfile reader say what is wrong with it.
        read_rawfile(path)
    } else {
        Err(Error::io(
            shown,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "neither a rawfile (no `Title:` line) nor CSV",
            ),
        ))
    }
}

/// The plot to work on from a results file's plots: `index` (1-based, file order) when
/// given, else the first transient plot (time scale first), else the first plot.
pub fn select_plot(
    mut plots: Vec<Waveforms>,
    index: Option<usize>,
    path: &Path,
) -> Result<Waveforms, Error> {
    let count = plots.len();
    let chosen = match index {
        Some(n) if n >= 1 && n <= count => n - 1,
        Some(n) => {
            return Err(Error::Usage(format!(
                "{}: no plot {n} (the file holds {count}; plots are numbered from 1)",
                path.display()
            )))
        }
        None => plots
            .iter()
            .position(|p| p.vars.first().is_some_and(|v| v.kind == VarKind::Time))
            .unwrap_or(0),
    };
    if chosen < count {
        Ok(plots.swap_remove(chosen))
    } else {
        Err(Error::Usage(format!("{}: holds no plot", path.display())))
    }
}
