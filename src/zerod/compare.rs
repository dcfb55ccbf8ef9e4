//! Per-variable comparison of two result tables in svZeroDSolver's layout.
//!
//! Rows are paired in order within each name (as svZeroD's own tests pair them, by row), so
//! both must come from the same output settings. For each series — a (name, column) pair,
//! e.g. (`branch0_seg0`, `pressure_in`) or (`flow:INFLOW:branch0_seg0`, `y`) — the error is
//!
//! `max_k |ours_k − ref_k| / max_k |ref_k|`
//!
//! relative to the series' largest magnitude (absolute when the reference is identically
//! 0): a pointwise relative error is meaningless where a flow crosses zero. A series passes
//! when that is at most `reltol`. Time labels are compared too and reported when they
//! differ (svZeroD relabels the cycles it adds to settle).

use super::results::Table;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct SeriesError {
    pub name: String,
    pub column: String,
    pub points: usize,
    /// Max |error| over the reference's max |value|.
    pub relative: f64,
    pub max_abs: f64,
    /// Reference time label where the error is largest.
    pub at: Option<f64>,
    pub passed: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub series: Vec<SeriesError>,
    /// Names or columns one table has and the other lacks, and row-count mismatches.
    pub problems: Vec<String>,
    /// Largest difference of time labels between paired rows.
    pub max_time_difference: f64,
    pub reltol: f64,
}

impl Comparison {
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && !self.series.is_empty() && self.series.iter().all(|s| s.passed)
    }

    /// Worst relative error of the series whose column or name says `pressure` / `flow`.
    pub fn worst(&self, quantity: &str) -> Option<f64> {
        self.series
            .iter()
            .filter(|s| {
                let key = if s.column == "y" || s.column == "ydot" {
                    s.name.split(':').next().unwrap_or("")
                } else {
                    s.column.as_str()
                };
                key.contains(quantity)
            })
            .map(|s| s.relative)
            .reduce(f64::max)
    }
}

/// Compare `ours` against `reference`.
pub fn compare(reference: &Table, ours: &Table, reltol: f64) -> Comparison {
    let mut problems = Vec::new();
    let mut series = Vec::new();
    let mut max_dt: f64 = 0.0;
    let names = |t: &Table| {
        let mut n: Vec<String> = Vec::new();
        for r in &t.rows {
            if !n.contains(&r.name) {
                n.push(r.name.clone());
            }
        }
        n
    };
    let ours_names = names(ours);
    for c in &reference.columns {
        if !ours.columns.contains(c) {
            problems.push(format!("column {c}: missing from ours"));
        }
    }
    for name in names(reference) {
        if !ours_names.contains(&name) {
            problems.push(format!("{name}: missing from ours"));
            continue;
        }
        let r_rows: Vec<_> = reference.rows.iter().filter(|r| r.name == name).collect();
        let o_rows: Vec<_> = ours.rows.iter().filter(|r| r.name == name).collect();
        if r_rows.len() != o_rows.len() {
            problems.push(format!(
                "{name}: {} rows in the reference, {} in ours",
                r_rows.len(),
                o_rows.len()
            ));
            continue;
        }
        for (r, o) in r_rows.iter().zip(&o_rows) {
            if let (Some(a), Some(b)) = (r.time, o.time) {
                max_dt = max_dt.max((a - b).abs());
            }
        }
        for (ci, column) in reference.columns.iter().enumerate() {
            let Some(oi) = ours.columns.iter().position(|c| c == column) else {
                continue;
            };
            let scale = r_rows
                .iter()
                .map(|r| r.values[ci].abs())
                .fold(0.0, f64::max);
            let mut worst = (0.0f64, None);
            for (r, o) in r_rows.iter().zip(&o_rows) {
                let e = (o.values[oi] - r.values[ci]).abs();
                if e > worst.0 || (e.is_nan() && !worst.0.is_nan()) {
                    worst = (e, r.time);
                }
            }
            let relative = if scale > 0.0 {
                worst.0 / scale
            } else {
                worst.0
            };
            series.push(SeriesError {
                name: name.clone(),
                column: column.clone(),
                points: r_rows.len(),
                relative,
                max_abs: worst.0,
                at: worst.1,
                passed: relative <= reltol,
            });
        }
    }
    for name in ours_names {
        if !reference.rows.iter().any(|r| r.name == name) {
            problems.push(format!("{name}: not in the reference"));
        }
    }
    Comparison {
        series,
        problems,
        max_time_difference: max_dt,
        reltol,
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .series
            .iter()
            .map(|s| s.name.len() + s.column.len() + 1)
            .max()
            .unwrap_or(8)
            .max(8);
        writeln!(
            f,
            "{:<width$}  {:>6}  {:>11}  {:>11}  {:>10}  result",
            "variable", "points", "rel. error", "max |error|", "at time"
        )?;
        for s in &self.series {
            let label = format!("{}.{}", s.name, s.column);
            let at = s.at.map_or("-".to_string(), |t| format!("{t:.6}"));
            writeln!(
                f,
                "{label:<width$}  {:>6}  {:>11.3e}  {:>11.3e}  {at:>10}  {}",
                s.points,
                s.relative,
                s.max_abs,
                if s.passed { "ok" } else { "DIFFERS" }
            )?;
        }
        for p in &self.problems {
            writeln!(f, "problem: {p}")?;
        }
        if self.max_time_difference > 0.0 {
            writeln!(
                f,
                "note: paired rows' time labels differ by up to {:.3e} s",
                self.max_time_difference
            )?;
        }
        let worst = self.series.iter().map(|s| s.relative).fold(0.0, f64::max);
        write!(
            f,
            "{}: {} series, worst relative error {worst:.3e} (tolerance {:.1e})",
            if self.passed() { "agree" } else { "DIFFER" },
            self.series.len(),
            self.reltol
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zerod::results::Row;

    fn table(values: &[f64]) -> Table {
        Table {
            columns: vec!["pressure_in".into()],
            rows: values
                .iter()
                .enumerate()
                .map(|(i, &v)| Row {
                    name: "v".into(),
                    time: Some(i as f64),
                    values: vec![v],
                })
                .collect(),
        }
    }

    #[test]
    fn error_is_relative_to_the_largest_value() {
        let c = compare(
            &table(&[100.0, 50.0, 0.0]),
            &table(&[100.0, 50.5, 0.2]),
            1e-2,
        );
        assert_eq!(c.series.len(), 1);
        assert!((c.series[0].relative - 0.005).abs() < 1e-12);
        assert_eq!(c.series[0].at, Some(1.0));
        assert!(c.passed());
        let c = compare(&table(&[100.0, 50.0]), &table(&[100.0, 52.0]), 1e-2);
        assert!(!c.passed());
    }

    #[test]
    fn missing_rows_fail() {
        let c = compare(&table(&[1.0, 2.0]), &table(&[1.0]), 1.0);
        assert!(!c.passed());
        assert!(c.problems[0].contains("rows"));
    }
}
