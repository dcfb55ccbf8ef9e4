//! Waveform data and where it goes: ngspice rawfiles (read/write, ASCII/binary), CSV, PNG plots.
//!
//! Simulations stream points into an [`OutputSink`]; readers return [`Waveforms`].

/// What a vector measures (rawfile `type` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarKind {
    Time,
    Voltage,
    Current,
}

/// One output vector: its name as ngspice writes it (`time`, `v(n1)`, `i(v1)`) and kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub kind: VarKind,
}

/// A whole plot held in memory: `data[var][point]`, variable 0 is the scale (time).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Waveforms {
    pub title: String,
    pub plotname: String,
    pub vars: Vec<Variable>,
    pub data: Vec<Vec<f64>>,
}

/// Receives a simulation's output as it is computed, one point at a time.
///
/// `finish` must leave a complete, valid file even after a failure part-way; it is called on
/// success, on simulation failure and on interruption.
pub trait OutputSink {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()>;
    /// One point: `values[0]` is time, then one value per variable, in `begin`'s order.
    fn push(&mut self, values: &[f64]) -> std::io::Result<()>;
    fn finish(&mut self) -> std::io::Result<()>;
}

impl OutputSink for Waveforms {
    fn begin(&mut self, title: &str, plotname: &str, vars: &[Variable]) -> std::io::Result<()> {
        self.title = title.to_string();
        self.plotname = plotname.to_string();
        self.vars = vars.to_vec();
        self.data = vec![Vec::new(); vars.len()];
        Ok(())
    }

    fn push(&mut self, values: &[f64]) -> std::io::Result<()> {
        for (column, &v) in self.data.iter_mut().zip(values) {
            column.push(v);
        }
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
}
