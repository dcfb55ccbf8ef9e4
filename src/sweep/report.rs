//! Sweep results on disk: `sweep.csv` (one row per point and probe), `sweep.json` (the same
//! rows with the settings and, for a shard, which slice it is), and merging shards.
//!
//! Numbers are written in Rust's shortest round-trip form in both files, so reading a
//! shard's JSON back and writing it again reproduces the unsharded files byte for byte.

use super::engine::LOCATIONS;
use super::plan::{Shard, SweepSettings};
use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Identifies the JSON layout.
pub const FORMAT: &str = "hemospice-sweep/1";

/// CSV header, in column order.
pub const CSV_HEADER: &str =
    "vessel,segment,percent,location,probe,sbp_mmhg,dbp_mmhg,map_mmhg,pp_mmhg,sbp_change_mmhg";

/// Pressures of one probe over the last full cycle of one point (0 % = healthy baseline).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub vessel: String,
    pub segment: usize,
    pub percent: f64,
    /// `upstream` (node feeding the stenosed segment), `downstream` (its output node), or a
    /// fixed probe (`femoral`, `radial`).
    pub location: String,
    /// The vector read, e.g. `v(thoracic_2)`.
    pub probe: String,
    pub sbp_mmhg: f64,
    pub dbp_mmhg: f64,
    pub map_mmhg: f64,
    pub pp_mmhg: f64,
    /// SBP of the last cycle minus the one before: how close to periodic the run is (absent
    /// when the output holds only one cycle; an empty CSV field).
    pub sbp_change_mmhg: Option<f64>,
}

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
    /// Rows of `vessel` at `location`, in percent order.
    pub fn curve(&self, vessel: &str, location: &str) -> Vec<&Row> {
        self.rows
            .iter()
            .filter(|r| r.vessel == vessel && r.location == location)
            .collect()
    }
}

/// Canonical row order: vessel as in the settings, then percent, then location.
pub fn sort_rows(settings: &SweepSettings, rows: &mut [Row]) {
    let vessel = |r: &Row| settings.vessels.iter().position(|v| v.key == r.vessel);
    let location = |r: &Row| LOCATIONS.iter().position(|l| *l == r.location);
    rows.sort_by(|a, b| {
        vessel(a)
            .cmp(&vessel(b))
            .then(a.percent.total_cmp(&b.percent))
            .then(location(a).cmp(&location(b)))
    });
}

/// The CSV text of `rows`.
pub fn csv_text(rows: &[Row]) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for r in rows {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{}",
            r.vessel,
            r.segment,
            r.percent,
            r.location,
            r.probe,
            r.sbp_mmhg,
            r.dbp_mmhg,
            r.map_mmhg,
            r.pp_mmhg,
            r.sbp_change_mmhg.map(|c| c.to_string()).unwrap_or_default()
        );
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
