//! Sweep results on disk: `sweep.csv` (one row per point), `sweep.json` (the same rows
//! with the settings and, for a shard, which slice it is), and merging shards.
//!
//! Each row is what a clinician reads off one stenosis grade: systolic, diastolic and mean
//! pressure upstream (the node feeding the stenosed segment), downstream (its output node)
//! and at two fixed probes; the translesional gradient p_up(t) − p_down(t), its cycle mean
//! and systolic peak; `pd_pa` = MAP_down / MAP_up (the quantity of fractional flow reserve,
//! 0.80 the clinical threshold); the LV peak pressure, stroke volume and cardiac output.
//! Every pressure comes with its change from the cycle before; a row whose largest change
//! exceeds [`CONVERGENCE_LIMIT_MMHG`] (or cannot be measured) has `converged = false`.
//!
//! Numbers are written in Rust's shortest round-trip form in both files, so reading a
//! shard's JSON back and writing it again reproduces the unsharded files byte for byte.

use super::plan::{Shard, SweepSettings};
use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Identifies the JSON layout.
pub const FORMAT: &str = "hemospice-sweep/2";

/// A point is converged when no reported pressure changed by more than this from the
/// cycle before the reported one, mmHg.
pub const CONVERGENCE_LIMIT_MMHG: f64 = 0.05;

/// The clinical threshold of `pd_pa` (fractional flow reserve) drawn on the charts.
pub const PD_PA_THRESHOLD: f64 = 0.80;

/// Pressures at one probe over the last full cycle, and their change from the cycle before
/// (absent when the output holds only one cycle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Site {
    /// The vector read, e.g. `v(thoracic_2)`.
    pub probe: String,
    pub sbp_mmhg: f64,
    pub dbp_mmhg: f64,
    pub map_mmhg: f64,
    pub sbp_change_mmhg: Option<f64>,
    pub dbp_change_mmhg: Option<f64>,
    pub map_change_mmhg: Option<f64>,
}

/// A value over the last cycle and its change from the cycle before.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tracked {
    pub value: f64,
    pub change: Option<f64>,
}

/// One point of a sweep (0 % = the healthy baseline).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub vessel: String,
    pub segment: usize,
    pub percent: f64,
    pub upstream: Site,
    pub downstream: Site,
    pub femoral: Site,
    pub radial: Site,
    /// Cycle mean of p_up − p_down, mmHg.
    pub mean_gradient_mmhg: Tracked,
    /// Cycle maximum of p_up − p_down (systolic), mmHg.
    pub peak_gradient_mmhg: Tracked,
    /// MAP_down / MAP_up.
    pub pd_pa: f64,
    /// Maximum of v(lv), mmHg.
    pub lv_peak_mmhg: Tracked,
    /// Aortic-valve volume over the cycle, ml.
    pub stroke_volume_ml: f64,
    /// Mean aortic-valve flow, L/min.
    pub cardiac_output_l_per_min: f64,
    /// The largest |change| of the pressures above, mmHg (absent when any is unknown).
    pub max_change_mmhg: Option<f64>,
    /// `max_change_mmhg` is known and at most [`CONVERGENCE_LIMIT_MMHG`].
    pub converged: bool,
}

impl Row {
    /// The four probes in `LOCATIONS` order.
    pub fn sites(&self) -> [&Site; 4] {
        [
            &self.upstream,
            &self.downstream,
            &self.femoral,
            &self.radial,
        ]
    }

    /// The probe at `location` (`upstream`, `downstream`, `femoral`, `radial`).
    pub fn site(&self, location: &str) -> Option<&Site> {
        LOCATIONS
            .iter()
            .position(|l| *l == location)
            .map(|i| self.sites()[i])
    }

    /// Every reported pressure's change, in a fixed order (absent ones as `None`).
    pub fn changes(&self) -> Vec<Option<f64>> {
        let mut out: Vec<Option<f64>> = self
            .sites()
            .iter()
            .flat_map(|s| [s.sbp_change_mmhg, s.dbp_change_mmhg, s.map_change_mmhg])
            .collect();
        out.extend([
            self.mean_gradient_mmhg.change,
            self.peak_gradient_mmhg.change,
            self.lv_peak_mmhg.change,
        ]);
        out
    }

    /// Set `max_change_mmhg` and `converged` from the changes.
    pub fn judge_convergence(&mut self) {
        let changes: Option<Vec<f64>> = self.changes().into_iter().collect();
        self.max_change_mmhg = changes.map(|c| c.iter().fold(0.0_f64, |m, x| m.max(x.abs())));
        self.converged = self
            .max_change_mmhg
            .is_some_and(|m| m <= CONVERGENCE_LIMIT_MMHG);
    }
}

/// The probe locations of a row, in column order.
pub const LOCATIONS: [&str; 4] = ["upstream", "downstream", "femoral", "radial"];

/// A whole sweep, or one shard of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    pub format: String,
    pub settings: SweepSettings,
    /// `None` for a complete sweep.
    pub shard: Option<Shard>,
    /// Points in the whole sweep (baseline included).
    pub points_total: usize,
    pub rows: Vec<Row>,
}

impl SweepResult {
    /// Rows of `vessel`, in percent order.
    pub fn curve(&self, vessel: &str) -> Vec<&Row> {
        self.rows.iter().filter(|r| r.vessel == vessel).collect()
    }
}

/// Canonical row order: vessel as in the settings, then percent.
pub fn sort_rows(settings: &SweepSettings, rows: &mut [Row]) {
    let vessel = |r: &Row| settings.vessels.iter().position(|v| v.key == r.vessel);
    rows.sort_by(|a, b| {
        vessel(a)
            .cmp(&vessel(b))
            .then(a.percent.total_cmp(&b.percent))
    });
}

fn optional(x: Option<f64>) -> String {
    x.map(|c| c.to_string()).unwrap_or_default()
}

/// The CSV header line (no newline).
pub fn csv_header() -> String {
    let mut columns: Vec<String> = ["vessel", "segment", "percent"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for l in LOCATIONS {
        for field in [
            "probe",
            "sbp_mmhg",
            "dbp_mmhg",
            "map_mmhg",
            "sbp_change_mmhg",
            "dbp_change_mmhg",
            "map_change_mmhg",
        ] {
            columns.push(format!("{l}_{field}"));
        }
    }
    for field in [
        "mean_gradient_mmhg",
        "mean_gradient_change_mmhg",
        "peak_gradient_mmhg",
        "peak_gradient_change_mmhg",
        "pd_pa",
        "lv_peak_mmhg",
        "lv_peak_change_mmhg",
        "stroke_volume_ml",
        "cardiac_output_l_per_min",
        "max_change_mmhg",
        "converged",
    ] {
        columns.push(field.to_string());
    }
    columns.join(",")
}

/// The CSV text of `rows`.
pub fn csv_text(rows: &[Row]) -> String {
    let mut out = csv_header() + "\n";
    for r in rows {
        let mut fields = vec![
            r.vessel.clone(),
            r.segment.to_string(),
            r.percent.to_string(),
        ];
        for s in r.sites() {
            fields.extend([
                s.probe.clone(),
                s.sbp_mmhg.to_string(),
                s.dbp_mmhg.to_string(),
                s.map_mmhg.to_string(),
                optional(s.sbp_change_mmhg),
                optional(s.dbp_change_mmhg),
                optional(s.map_change_mmhg),
            ]);
        }
        fields.extend([
            r.mean_gradient_mmhg.value.to_string(),
            optional(r.mean_gradient_mmhg.change),
            r.peak_gradient_mmhg.value.to_string(),
            optional(r.peak_gradient_mmhg.change),
            r.pd_pa.to_string(),
            r.lv_peak_mmhg.value.to_string(),
            optional(r.lv_peak_mmhg.change),
            r.stroke_volume_ml.to_string(),
            r.cardiac_output_l_per_min.to_string(),
            optional(r.max_change_mmhg),
            r.converged.to_string(),
        ]);
        let _ = writeln!(out, "{}", fields.join(","));
    }
    out
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|e| Error::io(path.display().to_string(), e))
}

/// Write `sweep.csv` and `sweep.json` into `dir` (created if needed).
pub fn write_tables(result: &SweepResult, dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display().to_string(), e))?;
    write(&dir.join("sweep.csv"), &csv_text(&result.rows))?;
    let json = serde_json::to_string_pretty(result)
        .map_err(|e| Error::Usage(format!("sweep: JSON output failed: {e}")))?;
    write(&dir.join("sweep.json"), &(json + "\n"))
}

/// Read `DIR/sweep.json` (or the file itself when given one).
pub fn read_result(path: &Path) -> Result<SweepResult, Error> {
    let file = if path.is_dir() {
        path.join("sweep.json")
    } else {
        path.to_path_buf()
    };
    let shown = file.display().to_string();
    let text = std::fs::read_to_string(&file).map_err(|e| Error::io(&shown, e))?;
    let result: SweepResult = serde_json::from_str(&text).map_err(|e| {
        Error::Usage(format!(
            "{shown}:{}:{}: not a sweep result: {e}",
            e.line(),
            e.column()
        ))
    })?;
    if result.format != FORMAT {
        return Err(Error::Usage(format!(
            "{shown}: format '{}', expected '{FORMAT}'",
            result.format
        )));
    }
    result
        .settings
        .validate()
        .map_err(|e| Error::Usage(format!("{shown}: {e}")))?;
    Ok(result)
}

/// Join the shards `parts` (each read from its own file, named in errors) into the complete
/// result: same settings, one shard count N, each of 1..=N exactly once.
pub fn merge(parts: &[(String, SweepResult)]) -> Result<SweepResult, Error> {
    let Some((first_name, first)) = parts.first() else {
        return Err(Error::Usage("sweep merge: no shards given".into()));
    };
    let count = first.shard.map_or(1, |s| s.count);
    let mut seen = vec![false; count as usize];
    let mut rows = Vec::new();
    for (name, part) in parts {
        if part.settings != first.settings || part.points_total != first.points_total {
            return Err(Error::Usage(format!(
                "sweep merge: {name} was run with other settings than {first_name}"
            )));
        }
        let shard = part.shard.unwrap_or(Shard { index: 1, count: 1 });
        if shard.count != count {
            return Err(Error::Usage(format!(
                "sweep merge: {name} is shard {}/{}, but {first_name} is one of {count}",
                shard.index, shard.count
            )));
        }
        let slot = &mut seen[(shard.index - 1) as usize];
        if *slot {
            return Err(Error::Usage(format!(
                "sweep merge: shard {}/{count} given twice ({name})",
                shard.index
            )));
        }
        *slot = true;
        rows.extend(part.rows.iter().cloned());
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen[(*i - 1) as usize])
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Usage(format!(
            "sweep merge: missing shard(s) {}",
            missing.join(", ")
        )));
    }
    sort_rows(&first.settings, &mut rows);
    Ok(SweepResult {
        format: FORMAT.into(),
        settings: first.settings.clone(),
        shard: None,
        points_total: first.points_total,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn site(change: Option<f64>) -> Site {
        Site {
            probe: "v(a)".into(),
            sbp_mmhg: 120.0,
            dbp_mmhg: 70.0,
            map_mmhg: 90.0,
            sbp_change_mmhg: change,
            dbp_change_mmhg: change.map(|c| -c / 2.0),
            map_change_mmhg: Some(0.0),
        }
    }

    fn row(change: Option<f64>, lv_change: Option<f64>) -> Row {
        let tracked = |c| Tracked {
            value: 1.0,
            change: c,
        };
        let mut r = Row {
            vessel: "thoracic".into(),
            segment: 3,
            percent: 50.0,
            upstream: site(change),
            downstream: site(Some(0.01)),
            femoral: site(Some(0.0)),
            radial: site(Some(0.0)),
            mean_gradient_mmhg: tracked(Some(0.0)),
            peak_gradient_mmhg: tracked(Some(0.0)),
            pd_pa: 1.0,
            lv_peak_mmhg: tracked(lv_change),
            stroke_volume_ml: 70.0,
            cardiac_output_l_per_min: 5.25,
            max_change_mmhg: None,
            converged: false,
        };
        r.judge_convergence();
        r
    }

    #[test]
    fn a_point_is_converged_only_when_every_change_is_known_and_small() {
        let small = row(Some(-0.04), Some(0.02));
        assert_eq!(small.max_change_mmhg, Some(0.04));
        assert!(small.converged);
        let large = row(Some(0.03), Some(-0.06));
        assert_eq!(large.max_change_mmhg, Some(0.06));
        assert!(!large.converged);
        let unknown = row(None, Some(0.0));
        assert_eq!(unknown.max_change_mmhg, None);
        assert!(!unknown.converged);
    }

    #[test]
    fn csv_rows_have_one_field_per_header_column() {
        let text = csv_text(&[row(Some(0.01), None), row(None, Some(0.2))]);
        let columns = csv_header().split(',').count();
        assert_eq!(text.lines().count(), 3);
        assert!(text.lines().all(|l| l.split(',').count() == columns));
        let header = csv_header();
        let line = text.lines().nth(1).unwrap_or_default();
        let field = |name: &str| {
            header
                .split(',')
                .position(|h| h == name)
                .and_then(|i| line.split(',').nth(i))
        };
        assert_eq!(field("upstream_sbp_change_mmhg"), Some("0.01"));
        assert_eq!(field("lv_peak_change_mmhg"), Some(""));
        assert_eq!(field("converged"), Some("false"));
    }
}
