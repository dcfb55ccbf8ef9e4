//! Reader of ngspice rawfiles: ASCII (`Values:`) and binary (`Binary:`), real and complex
//! (`Flags: complex`: two values per variable, `re,im` in ASCII) data, any number of plots
//! per file; ngspice's own files and [`RawWriter`](super::RawWriter)'s.
//!
//! Every defect (truncated data, a header line that does not parse) is an
//! [`Error::Io`] naming the file and what is wrong; nothing here panics on bad input.
//! Variable types other than `time`/`voltage`/`current` are read as voltages unless the name
//! looks like a current (`i(…)` or `…#branch`).

use super::{VarKind, Variable, Waveforms};
use crate::error::Error;
use std::io;
use std::path::Path;

/// Every plot in a rawfile, in file order.
pub fn read_rawfile(path: &Path) -> Result<Vec<Waveforms>, Error> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::io(&shown, e))?;
    parse_rawfile(&bytes)
        .map_err(|msg| Error::io(shown, io::Error::new(io::ErrorKind::InvalidData, msg)))
}

/// Parse rawfile bytes; the error is a message without the path.
pub fn parse_rawfile(bytes: &[u8]) -> Result<Vec<Waveforms>, String> {
    let mut cursor = Cursor {
        bytes,
        pos: 0,
        line: 0,
    };
    let mut plots = Vec::new();
    loop {
        cursor.skip_blank_lines();
        if cursor.at_end() {
            break;
        }
        let header = read_header(&mut cursor, plots.len() + 1)?;
        let mut data = match header.encoding {
            Encoding::Binary => read_binary(&mut cursor, &header)?,
            Encoding::Ascii => read_ascii(&mut cursor, &header)?,
        };
        // A complex plot was read as (re, im) columns side by side.
        let imag = match header.complex {
            true => {
                let mut columns = std::mem::take(&mut data).into_iter();
                let mut imag = Vec::with_capacity(header.vars.len());
                while let (Some(re), Some(im)) = (columns.next(), columns.next()) {
                    data.push(re);
                    imag.push(im);
                }
                imag
            }
            false => Vec::new(),
        };
        plots.push(Waveforms {
            title: header.title,
            plotname: header.plotname,
            vars: header.vars,
            data,
            imag,
        });
    }
    if plots.is_empty() {
        return Err("empty file: no rawfile plot found".into());
    }
    Ok(plots)
}

#[derive(Debug, Clone, Copy)]
enum Encoding {
    Binary,
    Ascii,
}

#[derive(Debug)]
struct Header {
    title: String,
    plotname: String,
    vars: Vec<Variable>,
    points: usize,
    encoding: Encoding,
    complex: bool,
    /// 1-based plot number, for messages.
    number: usize,
}

struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// Lines consumed so far (so the next line is `line + 1`).
    line: usize,
}

impl Cursor<'_> {
    fn at_end(&self) -> bool {
        self.pos >= self.bytes.len()
    }

    /// The next line without its `\n` (and `\r`), or `None` at end of file.
    fn next_line(&mut self) -> Option<String> {
        if self.at_end() {
            return None;
        }
        let rest = self.bytes.get(self.pos..).unwrap_or_default();
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let line = rest.get(..len).unwrap_or_default();
        self.pos += (len + 1).min(rest.len());
        self.line += 1;
        let text = String::from_utf8_lossy(line);
        Some(text.trim_end_matches('\r').to_string())
    }

    fn skip_blank_lines(&mut self) {
        while let Some(rest) = self.bytes.get(self.pos..) {
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let blank = rest
                .get(..len)
                .is_some_and(|l| l.iter().all(u8::is_ascii_whitespace));
            if !blank || rest.is_empty() {
                return;
            }
            self.pos += (len + 1).min(rest.len());
            self.line += 1;
        }
    }
}

fn read_header(cursor: &mut Cursor<'_>, number: usize) -> Result<Header, String> {
    let mut title = String::new();
    let mut plotname = String::new();
    let mut nvars: Option<usize> = None;
    let mut points: Option<usize> = None;
    let mut vars = Vec::new();
    let mut complex = false;
    let first_line = cursor.line + 1;
    loop {
        let Some(line) = cursor.next_line() else {
            return Err(format!(
                "plot {number}: header starting at line {first_line} ends before `Values:` or `Binary:` (truncated file?)"
            ));
        };
        let at = cursor.line;
        let (key, value) = line.split_once(':').unwrap_or((line.as_str(), ""));
        let value = value.trim();
        match key.trim().to_ascii_lowercase().as_str() {
            "title" => title = value.to_string(),
            "plotname" => plotname = value.to_string(),
            "flags" => complex = value.to_ascii_lowercase().contains("complex"),
            "no. variables" => nvars = Some(parse_count(value, at, "No. Variables")?),
            "no. points" => points = Some(parse_count(value, at, "No. Points")?),
            "variables" => {
                let n = nvars.ok_or(format!("line {at}: `Variables:` before `No. Variables:`"))?;
                if n == 0 {
                    return Err(format!("line {at}: a plot with no variables"));
                }
                vars = read_variables(cursor, n)?;
            }
            "values" | "binary" => {
                let encoding = if key.trim().eq_ignore_ascii_case("binary") {
                    Encoding::Binary
                } else {
                    Encoding::Ascii
                };
                if vars.is_empty() {
                    return Err(format!("line {at}: data section before `Variables:`"));
                }
                let points =
                    points.ok_or(format!("line {at}: data section before `No. Points:`"))?;
                return Ok(Header {
                    title,
                    plotname,
                    vars,
                    points,
                    encoding,
                    complex,
                    number,
                });
            }
            // `Date:`, `Command:`, `Option:` and others carry nothing we need.
            _ if line.contains(':') => {}
            _ => {
                return Err(format!(
                    "line {at}: expected a rawfile header line (`Key: value`), found `{}`",
                    truncate_for_message(&line)
                ))
            }
        }
    }
}

fn parse_count(value: &str, line: usize, what: &str) -> Result<usize, String> {
    value
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .ok_or(format!("line {line}: `{what}: {value}` is not a count"))
}

fn read_variables(cursor: &mut Cursor<'_>, n: usize) -> Result<Vec<Variable>, String> {
    // Header counts are user input: never reserve more than the file could hold.
    let mut vars = Vec::with_capacity(n.min(cursor.bytes.len() / 4));
    for i in 0..n {
        let line = cursor.next_line().ok_or(format!(
            "file ends inside `Variables:` after {i} of {n} variables"
        ))?;
        let fields: Vec<&str> = line.split_whitespace().collect();
        let (Some(index), Some(name), Some(kind)) = (fields.first(), fields.get(1), fields.get(2))
        else {
            return Err(format!(
                "line {}: expected `index name type`, found `{}`",
                cursor.line,
                truncate_for_message(&line)
            ));
        };
        if index.parse::<usize>().ok() != Some(i) {
            return Err(format!(
                "line {}: variable index `{index}`, expected {i}",
                cursor.line
            ));
        }
        vars.push(Variable {
            name: name.to_string(),
            kind: var_kind(kind, name),
        });
    }
    Ok(vars)
}

fn var_kind(kind: &str, name: &str) -> VarKind {
    let lower = name.to_ascii_lowercase();
    match kind.to_ascii_lowercase().as_str() {
        "time" => VarKind::Time,
        "frequency" => VarKind::Frequency,
        "current" => VarKind::Current,
        "voltage" => VarKind::Voltage,
        _ if lower.starts_with("i(") || lower.ends_with("#branch") => VarKind::Current,
        _ => VarKind::Voltage,
    }
}

/// Values per point: one per variable, two in a complex plot.
fn width(header: &Header) -> usize {
    header.vars.len() * if header.complex { 2 } else { 1 }
}

fn read_binary(cursor: &mut Cursor<'_>, header: &Header) -> Result<Vec<Vec<f64>>, String> {
    let nvars = width(header);
    let point_bytes = nvars * 8;
    let available = cursor.bytes.len().saturating_sub(cursor.pos);
    let need = header.points.saturating_mul(point_bytes);
    if available < need {
        return Err(format!(
            "truncated: plot {} ('{}') declares {} points of {} variables ({} bytes), but only {} complete points follow",
            header.number,
            header.plotname,
            header.points,
            nvars,
            need,
            available / point_bytes
        ));
    }
    let block = cursor
        .bytes
        .get(cursor.pos..cursor.pos + need)
        .unwrap_or_default();
    let mut data = vec![Vec::with_capacity(header.points); nvars];
    for point in block.chunks_exact(point_bytes) {
        for (column, raw) in data.iter_mut().zip(point.chunks_exact(8)) {
            let mut word = [0u8; 8];
            word.copy_from_slice(raw);
            column.push(f64::from_ne_bytes(word));
        }
    }
    cursor.pos += need;
    Ok(data)
}

fn read_ascii(cursor: &mut Cursor<'_>, header: &Header) -> Result<Vec<Vec<f64>>, String> {
    let nvars = width(header);
    // At least two bytes per value ("0\n"): reserve no more than the rest of the file holds.
    let room = cursor.bytes.len().saturating_sub(cursor.pos) / (2 * nvars + 2);
    let mut data = vec![Vec::with_capacity(header.points.min(room)); nvars];
    // Tokens of one point: its index, then `nvars` values, over any number of lines.
    let mut pending: Vec<String> = Vec::with_capacity(nvars + 1);
    let mut point = 0usize;
    while point < header.points {
        let Some(line) = cursor.next_line() else {
            return Err(format!(
                "truncated: plot {} ('{}') declares {} points, but the file ends after {point}",
                header.number, header.plotname, header.points
            ));
        };
        let tokens = line.split_whitespace();
        match header.complex {
            // `re,im`; the point index has no comma.
            true => pending.extend(tokens.flat_map(|t| t.split(',')).map(str::to_string)),
            false => pending.extend(tokens.map(str::to_string)),
        }
        while pending.len() > nvars {
            let index = pending.first().map(String::as_str).unwrap_or_default();
            if index.parse::<usize>().ok() != Some(point) {
                return Err(format!(
                    "line {}: expected point index {point}, found `{}`",
                    cursor.line,
                    truncate_for_message(index)
                ));
            }
            for (column, token) in data.iter_mut().zip(pending.iter().skip(1)) {
                let value = parse_value(token).ok_or(format!(
                    "line {}: `{}` is not a real number (point {point})",
                    cursor.line,
                    truncate_for_message(token)
                ))?;
                column.push(value);
            }
            pending.drain(..=nvars);
            point += 1;
            if point == header.points {
                break;
            }
        }
    }
    if !pending.is_empty() {
        return Err(format!(
            "line {}: unexpected `{}` after the last point of plot {}",
            cursor.line,
            truncate_for_message(&pending.join(" ")),
            header.number
        ));
    }
    Ok(data)
}

fn parse_value(token: &str) -> Option<f64> {
    token.parse().ok()
}

fn truncate_for_message(text: &str) -> String {
    const MAX: usize = 60;
    if text.chars().count() <= MAX {
        text.to_string()
    } else {
        let head: String = text.chars().take(MAX).collect();
        format!("{head}…")
    }
}
