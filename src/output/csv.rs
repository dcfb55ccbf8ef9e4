//! CSV output and input: a header row `time,v(n1),…,i(v1)`, then one row per point.
//!
//! Values are written with Rust's `{:e}` (shortest digits that parse back to the same `f64`,
//! e.g. `1.2345e-5`), so a CSV round trip is exact. Names containing a comma or quote are
//! quoted (RFC 4180). The writer streams through a `BufWriter`; `finish` flushes it.
//! A complex plot (`.ac`) is written as magnitude and phase: `frequency`, then per vector
//! `mag(v(out))` and `phase(v(out))`, the phase in degrees (`atan2(im, re)`, in
//! (−180°, 180°]), which is what a Bode plot reads; the rawfile keeps real and imaginary
//! parts.
//! CSV carries no title or plot name: the reader names the plot after the file and infers
//! each vector's kind from its name (`time`; `i(…)` current; anything else voltage).
//! A file holds one plot; a run of several analyses writes one file per plot
//! ([`CsvPlots`]: `out.csv` → `out.ac.csv`, `out.tran.csv`, …).

use super::{OutputSink, VarKind, Variable, Waveforms};
use crate::error::Error;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Streams points to a CSV file.
#[derive(Debug)]
pub struct CsvWriter {
    out: BufWriter<File>,
    columns: Option<usize>,
    /// The open plot is complex: points come as (re, im) pairs, the scale's first.
    complex: bool,
}

impl CsvWriter {
    /// Create (or replace, see [`super::replace`]) `path` now, so an unwritable destination
    /// fails before simulating.
    pub fn create(path: &Path) -> Result<Self, Error> {
        let file =
            super::replace::create(path).map_err(|e| Error::io(path.display().to_string(), e))?;
        Ok(CsvWriter {
            out: BufWriter::new(file),
            columns: None,
            complex: false,
        })
    }
}

fn quote_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

impl OutputSink for CsvWriter {
    fn begin(&mut self, _title: &str, _plotname: &str, vars: &[Variable]) -> io::Result<()> {
        if self.columns.is_some() {
            return Err(io::Error::other(
                "CSV holds a single plot: begin called twice",
            ));
        }
        let header: Vec<String> = vars.iter().map(|v| quote_field(&v.name)).collect();
        writeln!(self.out, "{}", header.join(","))?;
        self.columns = Some(vars.len());
        Ok(())
    }

    fn begin_complex(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        let mut columns: Vec<Variable> = vars.iter().take(1).cloned().collect();
        for v in vars.iter().skip(1) {
            for part in ["mag", "phase"] {
                columns.push(Variable {
                    name: format!("{part}({})", v.name),
                    kind: v.kind,
                });
            }
        }
        self.begin(title, plotname, &columns)?;
        self.complex = true;
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> io::Result<()> {
        if self.complex {
            let mut row = Vec::with_capacity(values.len());
            let mut pairs = values.chunks_exact(2);
            row.extend(pairs.next().map(|scale| scale[0]));
            for pair in pairs {
                row.push(pair[0].hypot(pair[1]));
                row.push(pair[1].atan2(pair[0]).to_degrees());
            }
            return self.push_row(&row);
        }
        self.push_row(values)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

impl CsvWriter {
    fn push_row(&mut self, values: &[f64]) -> io::Result<()> {
        let Some(columns) = self.columns else {
            return Err(io::Error::other("CSV: push before begin"));
        };
        if values.len() != columns {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "CSV: point has {} values, header has {columns}",
                    values.len()
                ),
            ));
        }
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.out.write_all(b",")?;
            }
            write!(self.out, "{v:e}")?;
        }
        self.out.write_all(b"\n")
    }
}

/// Read a CSV results file written by [`CsvWriter`] (or any CSV of the same shape).
pub fn read_csv(path: &Path) -> Result<Waveforms, Error> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&shown, e))?;
    let title = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    parse_csv(&text, title)
        .map_err(|msg| Error::io(shown, io::Error::new(io::ErrorKind::InvalidData, msg)))
}

/// Parse CSV text; the error is a message with the line number but without the path.
pub fn parse_csv(text: &str, title: String) -> Result<Waveforms, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or("empty CSV file: no header row")?;
    let names = split_fields(header).map_err(|m| format!("line 1: {m}"))?;
    let vars: Vec<Variable> = names
        .iter()
        .map(|name| Variable {
            kind: kind_from_name(name),
            name: name.clone(),
        })
        .collect();
    let mut data = vec![Vec::new(); vars.len()];
    for (index, line) in lines {
        let fields = split_fields(line).map_err(|m| format!("line {}: {m}", index + 1))?;
        if fields.len() != vars.len() {
            return Err(format!(
                "line {}: {} fields, the header has {}",
                index + 1,
                fields.len(),
                vars.len()
            ));
        }
        for (column, field) in data.iter_mut().zip(&fields) {
            let value: f64 = field
                .trim()
                .parse()
                .map_err(|_| format!("line {}: `{}` is not a number", index + 1, field.trim()))?;
            column.push(value);
        }
    }
    let plotname = match vars.first() {
        Some(v) if v.kind == VarKind::Time => "Transient Analysis",
        _ => "Unknown",
    };
    Ok(Waveforms {
        title,
        plotname: plotname.into(),
        vars,
        data,
        imag: Vec::new(),
    })
}

fn kind_from_name(name: &str) -> VarKind {
    let lower = name.trim().to_ascii_lowercase();
    if lower == "time" {
        VarKind::Time
    } else if lower == "frequency" {
        VarKind::Frequency
    } else if lower.starts_with("i(") {
        VarKind::Current
    } else {
        VarKind::Voltage
    }
}

/// Split one CSV row into fields, honouring `"…"` quoting with `""` as an escaped quote.
fn split_fields(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', true) => quoted = false,
            ('"', false) if field.trim().is_empty() => {
                field.clear();
                quoted = true;
            }
            (',', false) => fields.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    fields.push(field);
    Ok(fields.into_iter().map(|f| f.trim().to_string()).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_split_back() {
        let header = ["time", "v(a,b)", "say \"hi\""].map(quote_field).join(",");
        assert_eq!(
            split_fields(&header),
            Ok(vec!["time".into(), "v(a,b)".into(), "say \"hi\"".into()])
        );
        assert!(split_fields("\"open").is_err());
    }

    #[test]
    fn ragged_rows_are_errors_with_line_numbers() {
        let err = parse_csv("time,v(a)\n0,1\n1\n", "t".into());
        assert_eq!(
            err.err().as_deref(),
            Some("line 3: 1 fields, the header has 2")
        );
    }
}

/// One CSV file per plot, in the order the plots begin: for output `dir/out.csv` and plots
/// of kinds `ac, dc, tran`, the files `dir/out.ac.csv`, `dir/out.dc.csv`, `dir/out.tran.csv`
/// (a kind that repeats is numbered from its second plot: `out.ac2.csv`). All are created
/// at once, so an unwritable destination fails before simulating.
#[derive(Debug)]
pub struct CsvPlots {
    files: Vec<CsvWriter>,
    /// Index of the open plot's file (`None` before the first plot).
    open: Option<usize>,
}

impl CsvPlots {
    /// The file names for `kinds` (e.g. `["ac", "tran"]`) next to `path`.
    pub fn paths(path: &Path, kinds: &[&str]) -> Vec<PathBuf> {
        let stem = path.with_extension("");
        kinds
            .iter()
            .enumerate()
            .map(|(i, kind)| {
                let nth = kinds[..i].iter().filter(|k| *k == kind).count();
                let suffix = match nth {
                    0 => kind.to_string(),
                    n => format!("{kind}{}", n + 1),
                };
                let mut name = stem.clone().into_os_string();
                name.push(format!(".{suffix}.csv"));
                PathBuf::from(name)
            })
            .collect()
    }

    pub fn create(path: &Path, kinds: &[&str]) -> Result<Self, Error> {
        let files = Self::paths(path, kinds)
            .iter()
            .map(|p| CsvWriter::create(p))
            .collect::<Result<_, _>>()?;
        Ok(CsvPlots { files, open: None })
    }

    /// Move to the next plot's file.
    fn next(&mut self) -> io::Result<&mut CsvWriter> {
        let index = self.open.map_or(0, |i| i + 1);
        self.open = Some(index);
        self.files
            .get_mut(index)
            .ok_or_else(|| io::Error::other("CSV: more plots than analyses"))
    }

    fn current(&mut self) -> io::Result<&mut CsvWriter> {
        self.open
            .and_then(|i| self.files.get_mut(i))
            .ok_or_else(|| io::Error::other("CSV: push before begin"))
    }
}

impl OutputSink for CsvPlots {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.next()?.begin(title, plotname, vars)
    }

    fn begin_complex(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.next()?.begin_complex(title, plotname, vars)
    }

    fn push(&mut self, values: &[f64]) -> io::Result<()> {
        self.current()?.push(values)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.current()?.finish()
    }
}
