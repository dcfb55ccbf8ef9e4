//! An [`OutputSink`] that keeps only the vectors a sweep reads (a few of the deck's 462)
//! and, on request, the final row of every vector — the state a warm start continues from.

use crate::output::{OutputSink, Variable};
use std::io;

/// Keeps `time` and the named vectors; optionally the last full row.
#[derive(Debug, Clone, Default)]
pub struct ProbeSink {
    names: Vec<String>,
    columns: Vec<usize>,
    keep_last: bool,
    pub time: Vec<f64>,
    /// One series per requested name, in the order asked.
    pub values: Vec<Vec<f64>>,
    /// Every variable of the run (filled by `begin`).
    pub vars: Vec<Variable>,
    /// The last pushed row (all variables), when `keep_last`.
    pub last: Vec<f64>,
}

impl ProbeSink {
    /// Keep the vectors `names` (e.g. `v(thoracic_2)`, case-insensitive).
    pub fn new(names: Vec<String>, keep_last: bool) -> Self {
        ProbeSink {
            names,
            keep_last,
            ..ProbeSink::default()
        }
    }

    /// The kept series of `name`, if it was asked for.
    pub fn series(&self, name: &str) -> Option<&[f64]> {
        let k = self
            .names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(name))?;
        self.values.get(k).map(Vec::as_slice)
    }

    /// Value of variable `name` in the last row.
    pub fn last_value(&self, name: &str) -> Option<f64> {
        let k = self
            .vars
            .iter()
            .position(|v| v.name.eq_ignore_ascii_case(name))?;
        self.last.get(k).copied()
    }
}

impl OutputSink for ProbeSink {
    fn begin(&mut self, _title: &str, _plotname: &str, vars: &[Variable]) -> io::Result<()> {
        self.columns = self
            .names
            .iter()
            .map(|n| {
                vars.iter()
                    .position(|v| v.name.eq_ignore_ascii_case(n))
                    .ok_or_else(|| {
                        io::Error::new(io::ErrorKind::NotFound, format!("no vector named `{n}`"))
                    })
            })
            .collect::<io::Result<_>>()?;
        self.vars = vars.to_vec();
        self.time.clear();
        self.values = vec![Vec::new(); self.names.len()];
        self.last.clear();
        Ok(())
    }

    fn push(&mut self, row: &[f64]) -> io::Result<()> {
        self.time.push(row.first().copied().unwrap_or(f64::NAN));
        for (series, &c) in self.values.iter_mut().zip(&self.columns) {
            series.push(row.get(c).copied().unwrap_or(f64::NAN));
        }
        if self.keep_last {
            self.last.clear();
            self.last.extend_from_slice(row);
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}
