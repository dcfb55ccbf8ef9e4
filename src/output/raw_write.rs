//! Streaming writer of ngspice rawfiles (binary or ASCII), as an [`OutputSink`].
//!
//! Layout, as ngspice 39.3 writes it:
//! ```text
//! Title: <title>
//! Date: <date>
//! Plotname: Transient Analysis
//! Flags: real
//! No. Variables: 3
//! No. Points: 4021                  <- padded field, rewritten in place
//! Variables:
//! \t0\ttime\ttime
//! \t1\tv(out)\tvoltage
//! \t2\ti(v1)\tcurrent
//! Binary:                           (or Values:)
//! ```
//! Binary data: points back to back, each `nvars` native-endian `f64`. ASCII data: per point
//! `index\t` then `\t%.15e\n` per variable (ngspice's batch `-r` layout, no blank lines).
//! A complex plot (`.ac`, `Flags: complex`) has two `f64` per variable, real then imaginary
//! part, and `\t%.15e,%.15e\n` per variable in ASCII.
//!
//! Points are buffered in memory only up to [`FLUSH_BYTES`] or [`FLUSH_INTERVAL`]; each flush
//! writes the buffer, then seeks back and rewrites the `No. Points:` field, so the file on
//! disk is a valid rawfile whose count matches its data after every flush, not only after
//! [`OutputSink::finish`]. A later `begin` appends a further plot to the same file.
//! Line breaks in titles become spaces, and blanks inside a vector name become `_`, since
//! either would break the line-oriented header.

use super::cformat::{format_c_e15, rawfile_date_now};
use super::{OutputSink, VarKind, Variable};
use crate::error::Error;
use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Buffered data is written out once it reaches this many bytes…
pub const FLUSH_BYTES: usize = 256 * 1024;
/// …or once this long has passed since the last flush.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(500);
/// Width of the `No. Points:` field: room for any `u64` count.
const COUNT_WIDTH: usize = 20;

/// How data values are encoded after the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawFormat {
    Binary,
    Ascii,
}

/// Writes rawfile plots to a file as points arrive; see the module docs.
#[derive(Debug)]
pub struct RawWriter {
    path: PathBuf,
    file: File,
    format: RawFormat,
    buffer: Vec<u8>,
    /// The open plot, if `begin` was called and `finish` not yet.
    plot: Option<OpenPlot>,
}

#[derive(Debug)]
struct OpenPlot {
    nvars: usize,
    complex: bool,
    points: u64,
    /// Byte offset of the `No. Points:` value field.
    count_offset: u64,
    last_flush: Instant,
}

impl RawWriter {
    /// Create (or replace, see [`super::replace`]) `path` now, so an unwritable destination
    /// fails before simulating.
    pub fn create(path: &Path, format: RawFormat) -> Result<Self, Error> {
        let file =
            super::replace::create(path).map_err(|e| Error::io(path.display().to_string(), e))?;
        Ok(RawWriter {
            path: path.to_path_buf(),
            file,
            format,
            buffer: Vec::with_capacity(FLUSH_BYTES + 4096),
            plot: None,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write buffered points and rewrite the point count of the open plot.
    fn flush_points(&mut self) -> io::Result<()> {
        let Some(plot) = self.plot.as_mut() else {
            return Ok(());
        };
        self.file.write_all(&self.buffer)?;
        self.buffer.clear();
        let end = self.file.stream_position()?;
        self.file.seek(SeekFrom::Start(plot.count_offset))?;
        // One write: `write!` on the unbuffered file would make a system call per padding blank.
        let count = format!("{:<width$}", plot.points, width = COUNT_WIDTH);
        self.file.write_all(count.as_bytes())?;
        self.file.seek(SeekFrom::Start(end))?;
        self.file.flush()?;
        plot.last_flush = Instant::now();
        Ok(())
    }
}

/// The values as the binary rawfile stores them: each `f64`'s native-endian bytes, in order.
fn native_bytes(values: &[f64]) -> &[u8] {
    // SAFETY: the bytes are exactly the slice's own memory (`size_of_val` of it), `u8` needs
    // no alignment, and every bit pattern of an `f64` is a valid sequence of bytes.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), size_of_val(values)) }
}

fn kind_name(kind: VarKind) -> &'static str {
    match kind {
        VarKind::Time => "time",
        VarKind::Frequency => "frequency",
        VarKind::Voltage => "voltage",
        VarKind::Current => "current",
    }
}

/// Names and titles are single header lines: a line break would corrupt the file, so each
/// becomes a space.
fn push_one_line(head: &mut String, text: &str) {
    head.extend(text.chars().map(|c| match c {
        '\n' | '\r' => ' ',
        c => c,
    }));
}

/// A vector name is one field of its line: line breaks and blanks become `_`.
fn push_field(head: &mut String, name: &str) {
    const BREAKS: [char; 4] = ['\n', '\r', '\t', ' '];
    if name.contains(BREAKS) {
        head.extend(
            name.chars()
                .map(|c| if BREAKS.contains(&c) { '_' } else { c }),
        );
    } else {
        head.push_str(name);
    }
}

/// `n` in decimal: the header has an index per vector, and `write!` costs several times more.
fn push_index(head: &mut String, n: usize) {
    let mut digits = [b'0'; 20];
    let mut rest = n;
    let mut start = digits.len();
    loop {
        start -= 1;
        digits[start] = b'0' + (rest % 10) as u8;
        rest /= 10;
        if rest == 0 {
            break;
        }
    }
    head.extend(digits[start..].iter().map(|&d| char::from(d)));
}

impl RawWriter {
    fn begin_plot(
        &mut self,
        title: &str,
        plotname: &str,
        vars: &[Variable],
        complex: bool,
    ) -> io::Result<()> {
        if self.plot.is_some() {
            self.finish()?;
        }
        if vars.is_empty() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "a rawfile plot needs at least one variable",
            ));
        }
        let names: usize = vars.iter().map(|v| v.name.len() + 24).sum();
        let mut head = String::with_capacity(names + 256);
        head.push_str("Title: ");
        push_one_line(&mut head, title);
        head.push_str("\nDate: ");
        head.push_str(&rawfile_date_now());
        head.push_str("\nPlotname: ");
        push_one_line(&mut head, plotname);
        head.push('\n');
        head.push_str(match complex {
            true => "Flags: complex\n",
            false => "Flags: real\n",
        });
        head.push_str(&format!("No. Variables: {}\n", vars.len()));
        head.push_str("No. Points: ");
        let count_field = head.len() as u64;
        head.push_str(&format!("{:<width$}\n", 0, width = COUNT_WIDTH));
        head.push_str("Variables:\n");
        for (i, var) in vars.iter().enumerate() {
            head.push('\t');
            push_index(&mut head, i);
            head.push('\t');
            push_field(&mut head, &var.name);
            head.push('\t');
            head.push_str(kind_name(var.kind));
            head.push('\n');
        }
        head.push_str(match self.format {
            RawFormat::Binary => "Binary:\n",
            RawFormat::Ascii => "Values:\n",
        });
        let start = self.file.stream_position()?;
        self.file.write_all(head.as_bytes())?;
        self.file.flush()?;
        self.plot = Some(OpenPlot {
            nvars: vars.len(),
            complex,
            points: 0,
            count_offset: start + count_field,
            last_flush: Instant::now(),
        });
        Ok(())
    }
}

impl OutputSink for RawWriter {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.begin_plot(title, plotname, vars, false)
    }

    fn begin_complex(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.begin_plot(title, plotname, vars, true)
    }

    fn push(&mut self, values: &[f64]) -> io::Result<()> {
        let Some(plot) = self.plot.as_mut() else {
            return Err(io::Error::other("rawfile: push before begin"));
        };
        let width = if plot.complex { 2 } else { 1 } * plot.nvars;
        if values.len() != width {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "rawfile: point has {} values, the plot has {width}",
                    values.len(),
                ),
            ));
        }
        // A point this wide (a complex plot of 16,384 vectors or more) goes to the file as
        // it is, after what was buffered before it: no copy into the buffer.
        let written_through = self.format == RawFormat::Binary && 8 * width >= FLUSH_BYTES;
        match self.format {
            RawFormat::Binary if written_through => {
                self.file.write_all(&self.buffer)?;
                self.buffer.clear();
                self.file.write_all(native_bytes(values))?;
            }
            RawFormat::Binary => self.buffer.extend_from_slice(native_bytes(values)),
            RawFormat::Ascii if plot.complex => {
                self.buffer
                    .extend_from_slice(format!("{}\t", plot.points).as_bytes());
                for pair in values.chunks_exact(2) {
                    let (re, im) = (format_c_e15(pair[0]), format_c_e15(pair[1]));
                    self.buffer
                        .extend_from_slice(format!("\t{re},{im}\n").as_bytes());
                }
            }
            RawFormat::Ascii => {
                self.buffer
                    .extend_from_slice(format!("{}\t", plot.points).as_bytes());
                for &v in values {
                    self.buffer
                        .extend_from_slice(format!("\t{}\n", format_c_e15(v)).as_bytes());
                }
            }
        }
        plot.points += 1;
        if written_through
            || self.buffer.len() >= FLUSH_BYTES
            || plot.last_flush.elapsed() >= FLUSH_INTERVAL
        {
            self.flush_points()?;
        }
        Ok(())
    }

    /// Writes the last points and the final count. No `fsync`: like ngspice (and our CSV
    /// writer), the file is left to the operating system's cache; durability across an OS
    /// crash is not promised, and a sync of the arterial run's 8 MB takes about 16 ms, a
    /// quarter of the run.
    fn finish(&mut self) -> io::Result<()> {
        self.flush_points()?;
        self.plot = None;
        Ok(())
    }
}
