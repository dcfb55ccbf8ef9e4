//! What a sweep runs: the vessels, their stenosed segment and percentages, how each point
//! starts, and the deterministic order of points that shards slice.
//!
//! Point 0 is the healthy baseline (it supplies every vessel's 0 % rows); points 1.. are
//! the stenosed cases, vessel by vessel in the order given, percentages in the order given.
//! Shard `I/N` owns the points whose index `p` satisfies `p mod N = I − 1`, so N shards
//! cover every point exactly once whatever the machine or thread count.

use crate::arterial::data::vessel;
use crate::arterial::{HeartKind, Stenosis, StenosisMode, StenosisModel};
use serde::{Deserialize, Serialize};

/// One vessel's sweep: segment `segment` (1-based) of vessel `key` at each percentage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VesselSweep {
    pub key: String,
    pub segment: usize,
    pub percents: Vec<f64>,
}

/// How each stenosed point's transient starts. Cold is the default: a stenosis shifts a slow
/// mode of the closed loop, so a warm restart is still 1.1 mmHg off downstream after 4 cycles
/// at 80 % (abd_lower; 0.2 after 8: little saved over a cold run), while cold runs of 10 and
/// 20 cycles agree within 0.05 mmHg (docs/sweeps.md, "How the points run").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// From the healthy run's final (periodic) state, for `cycles` cardiac cycles; metrics
    /// are those of the last one.
    Warm { cycles: u32 },
    /// From the deck's own initial conditions for its full cycle count, as
    /// `hemospice arterial --stenosis … | hemospice run` would.
    Cold,
}

/// Everything that determines a sweep's numbers (written into `sweep.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSettings {
    pub vessels: Vec<VesselSweep>,
    /// `diameter` or `area` (see [`StenosisMode`]).
    pub stenosis_mode: String,
    /// `pwl` or `elastance` (see [`HeartKind`]).
    pub heart: String,
    /// `linear` or `young-tsai` (see [`StenosisModel`]).
    pub stenosis_model: String,
    /// Cycles of the healthy baseline (and of cold points): the deck's TSTOP / period.
    pub baseline_cycles: u32,
    pub start: Start,
}

/// The paper's five sweeps (Figs 15–19): 30–80 % for the aorta and iliac, 10–70 % for the
/// femoral, in steps of 10, each at the vessel's middle segment.
pub const DEFAULT_VESSELS: [&str; 5] =
    ["thoracic", "abd_upper", "abd_lower", "iliac_r", "femoral_r"];

/// The paper's percentages for `key`: 10–70 % for femoral arteries, 30–80 % otherwise.
pub fn default_percents(key: &str) -> Vec<f64> {
    let (from, to) = if key.starts_with("femoral") {
        (10.0, 70.0)
    } else {
        (30.0, 80.0)
    };
    percent_range(from, to, 10.0).unwrap_or_default()
}

/// `from, from+step, …` up to `to` inclusive (within 1e-9 of a step).
fn percent_range(from: f64, to: f64, step: f64) -> Result<Vec<f64>, String> {
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Err(format!(
            "percent range {from}:{to}:{step}: need FROM <= TO and STEP > 0"
        ));
    }
    let count = ((to - from) / step + 1e-9).floor() as usize + 1;
    if count > 10_000 {
        return Err(format!(
            "percent range {from}:{to}:{step} has {count} points"
        ));
    }
    // Round to 1e-9 so that 0.1-steps print as typed.
    Ok((0..count)
        .map(|k| ((from + k as f64 * step) * 1e9).round() / 1e9)
        .collect())
}

/// Parse `--percents`: a comma list (`30,50,70`) or a range `FROM:TO:STEP` (inclusive).
pub fn parse_percents(text: &str) -> Result<Vec<f64>, String> {
    let number = |s: &str| {
        let s = s.trim();
        s.strip_suffix('%')
            .unwrap_or(s)
            .parse::<f64>()
            .map_err(|_| format!("--percents '{text}': '{s}' is not a number"))
    };
    let parts: Vec<&str> = text.split(':').collect();
    let list = match parts.as_slice() {
        [from, to, step] => percent_range(number(from)?, number(to)?, number(step)?)
            .map_err(|e| format!("--percents '{text}': {e}"))?,
        [_] => text.split(',').map(number).collect::<Result<_, _>>()?,
        _ => {
            return Err(format!(
                "--percents '{text}': expected a list like 30,40,50 or a range FROM:TO:STEP"
            ))
        }
    };
    if list.is_empty() {
        return Err(format!("--percents '{text}': no percentages"));
    }
    Ok(list)
}

/// Resolve `key` (and an optional segment, default the middle one) against Table 1 and check
/// every percentage (0 ≤ p < 100). 0 % is the baseline, so it is dropped from the points.
pub fn vessel_sweep(
    key: &str,
    segment: Option<usize>,
    percents: &[f64],
) -> Result<VesselSweep, String> {
    let mut resolved = None;
    for &percent in percents {
        let r = Stenosis {
            key: key.to_ascii_lowercase(),
            segment,
            percent,
        }
        .resolve()?;
        resolved = Some(r.segment);
    }
    let segment = match resolved {
        Some(s) => s,
        None => return Err(format!("vessel '{key}': no percentages to sweep")),
    };
    let key = vessel(&key.to_ascii_lowercase())
        .map(|v| v.key.to_string())
        .ok_or_else(|| format!("unknown vessel '{key}'"))?;
    let mut kept: Vec<f64> = Vec::new();
    for &p in percents.iter().filter(|&&p| p > 0.0) {
        if !kept.contains(&p) {
            kept.push(p);
        }
    }
    Ok(VesselSweep {
        key,
        segment,
        percents: kept,
    })
}

impl SweepSettings {
    /// The paper's five sweeps with `mode` grading, cold starts, 10 cycles, on the paper's
    /// model (PWL heart, linear stenosis).
    pub fn paper(mode: StenosisMode) -> SweepSettings {
        SweepSettings::five_sweeps(mode, HeartKind::Pwl, StenosisModel::Linear)
    }

    /// The paper's five sweeps with `mode` grading, cold starts, 10 cycles, on `heart` and
    /// `model`.
    pub fn five_sweeps(
        mode: StenosisMode,
        heart: HeartKind,
        model: StenosisModel,
    ) -> SweepSettings {
        let vessels = DEFAULT_VESSELS
            .iter()
            .filter_map(|k| vessel_sweep(k, None, &default_percents(k)).ok())
            .collect();
        SweepSettings {
            vessels,
            stenosis_mode: mode_name(mode).into(),
            heart: heart_name(heart).into(),
            stenosis_model: model_name(model).into(),
            baseline_cycles: 10,
            start: Start::Cold,
        }
    }

    pub fn mode(&self) -> Result<StenosisMode, String> {
        parse_mode(&self.stenosis_mode)
    }

    pub fn heart_kind(&self) -> Result<HeartKind, String> {
        match self.heart.as_str() {
            "pwl" => Ok(HeartKind::Pwl),
            "elastance" => Ok(HeartKind::Elastance),
            other => Err(format!("heart '{other}': expected 'pwl' or 'elastance'")),
        }
    }

    pub fn model(&self) -> Result<StenosisModel, String> {
        match self.stenosis_model.as_str() {
            "linear" => Ok(StenosisModel::Linear),
            "young-tsai" => Ok(StenosisModel::YoungTsai),
            other => Err(format!(
                "stenosis model '{other}': expected 'linear' or 'young-tsai'"
            )),
        }
    }

    /// Every point in order (see the module docs).
    pub fn points(&self) -> Vec<Point> {
        let mut points = vec![Point::Baseline];
        for (vessel, sweep) in self.vessels.iter().enumerate() {
            for &percent in &sweep.percents {
                points.push(Point::Stenosed { vessel, percent });
            }
        }
        points
    }

    /// Check the settings against Table 1 (for ones read back from a file).
    pub fn validate(&self) -> Result<(), String> {
        self.mode()?;
        self.heart_kind()?;
        let model = self.model()?;
        if model == StenosisModel::YoungTsai && matches!(self.start, Start::Warm { .. }) {
            return Err(
                "a warm start needs the linear stenosis model (a Young-Tsai point is a new \
                 circuit, with nodes the healthy run does not have)"
                    .into(),
            );
        }
        if self.vessels.is_empty() {
            return Err("the sweep has no vessels".into());
        }
        if !(2..=1000).contains(&self.baseline_cycles) {
            return Err(format!(
                "baseline cycles must be 2..=1000, got {}",
                self.baseline_cycles
            ));
        }
        if let Start::Warm { cycles } = self.start {
            if !(1..=1000).contains(&cycles) {
                return Err(format!("warm cycles must be 1..=1000, got {cycles}"));
            }
        }
        for v in &self.vessels {
            let again = vessel_sweep(&v.key, Some(v.segment), &v.percents)?;
            if again != *v {
                return Err(format!(
                    "vessel '{}': percentages must be positive and distinct",
                    v.key
                ));
            }
        }
        Ok(())
    }
}

/// One simulation of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Point {
    Baseline,
    /// `vessel` indexes [`SweepSettings::vessels`].
    Stenosed {
        vessel: usize,
        percent: f64,
    },
}

/// Slice `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// Parse `I/N` with 1 ≤ I ≤ N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard '{text}': expected I/N with 1 <= I <= N, e.g. 2/8");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Does this shard own point number `p`?
    pub fn owns(&self, p: usize) -> bool {
        p % self.count as usize == (self.index - 1) as usize
    }
}

pub fn mode_name(mode: StenosisMode) -> &'static str {
    match mode {
        StenosisMode::Diameter => "diameter",
        StenosisMode::Area => "area",
    }
}

pub fn heart_name(heart: HeartKind) -> &'static str {
    match heart {
        HeartKind::Pwl => "pwl",
        HeartKind::Elastance => "elastance",
    }
}

pub fn model_name(model: StenosisModel) -> &'static str {
    match model {
        StenosisModel::Linear => "linear",
        StenosisModel::YoungTsai => "young-tsai",
    }
}

pub fn parse_mode(name: &str) -> Result<StenosisMode, String> {
    match name {
        "diameter" => Ok(StenosisMode::Diameter),
        "area" => Ok(StenosisMode::Area),
        other => Err(format!(
            "stenosis mode '{other}': expected 'diameter' or 'area'"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percents_parse_as_lists_and_inclusive_ranges() {
        assert_eq!(
            parse_percents("30:80:10"),
            Ok(vec![30.0, 40.0, 50.0, 60.0, 70.0, 80.0])
        );
        assert_eq!(parse_percents("10, 25%,40"), Ok(vec![10.0, 25.0, 40.0]));
        assert_eq!(parse_percents("0:0.3:0.1"), Ok(vec![0.0, 0.1, 0.2, 0.3]));
        assert!(parse_percents("80:30:10").is_err());
        assert!(parse_percents("30:80:0").is_err());
        assert!(parse_percents("a,b").is_err());
        assert!(parse_percents("1:2").is_err());
    }

    #[test]
    fn paper_settings_are_the_five_sweeps_at_middle_segments() {
        let s = SweepSettings::paper(StenosisMode::Diameter);
        let got: Vec<(&str, usize, usize)> = s
            .vessels
            .iter()
            .map(|v| (v.key.as_str(), v.segment, v.percents.len()))
            .collect();
        assert_eq!(
            got,
            [
                ("thoracic", 3, 6),
                ("abd_upper", 1, 6),
                ("abd_lower", 2, 6),
                ("iliac_r", 3, 6),
                ("femoral_r", 3, 7)
            ]
        );
        assert_eq!(s.points().len(), 32);
        assert_eq!(s.validate(), Ok(()));
    }

    #[test]
    fn shards_partition_the_points() {
        for n in 1..6u32 {
            for p in 0..40 {
                let owners = (1..=n)
                    .filter(|&i| Shard { index: i, count: n }.owns(p))
                    .count();
                assert_eq!(owners, 1);
            }
        }
        assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err());
        assert_eq!(Shard::parse("2/3"), Ok(Shard { index: 2, count: 3 }));
    }

    #[test]
    fn bad_vessels_and_percents_are_rejected() {
        assert!(vessel_sweep("aorta", None, &[50.0]).is_err_and(|e| e.contains("unknown vessel")));
        assert!(vessel_sweep("thoracic", Some(9), &[50.0]).is_err());
        assert!(vessel_sweep("thoracic", None, &[100.0]).is_err());
        let v = vessel_sweep("Thoracic", None, &[0.0, 50.0, 50.0]);
        assert_eq!(v.map(|v| v.percents), Ok(vec![50.0]));
    }
}
