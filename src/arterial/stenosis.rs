//! Stenosis: one segment of a vessel narrowed to radius `r·(1 − d)` (diameter grading, the
//! clinical default) or `r·√(1 − a)` (area grading), for a fraction `d` or `a` = percent/100.
//! The narrowed segment's R, L, C follow from `lumped::segment_rlc` (R ∝ r⁻⁴, L ∝ r⁻², C ∝ r³),
//! and its R gains the convective expansion loss of `expansion` (`build::stenosed_rlc`).
//! The default segment is the middle one, ⌈n/2⌉, matching Table 2 (one segment per vessel).

use super::data::{vessel, vessel_keys};

/// How a stenosis percentage is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StenosisMode {
    /// Percent reduction of the lumen diameter: r' = r·(1 − p/100).
    #[default]
    Diameter,
    /// Percent reduction of the lumen area: r' = r·√(1 − p/100).
    Area,
}

/// The pressure–flow law of the narrowed segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StenosisModel {
    /// R ∝ r⁻⁴ plus the expansion loss linearised at the healthy peak flow
    /// (`super::expansion`), L ∝ r⁻², C ∝ r³: a linear deck.
    #[default]
    Linear,
    /// The Young–Tsai drop as a behavioural source in place of the segment's R
    /// (`super::young_tsai`); L ∝ r⁻², C ∝ r³ as in the linear model.
    YoungTsai,
}

/// One requested stenosis, as given on the command line (`KEY:PERCENT` or `KEY:SEG:PERCENT`).
#[derive(Debug, Clone, PartialEq)]
pub struct Stenosis {
    pub key: String,
    /// 1-based segment; `None` means the middle segment ⌈n/2⌉.
    pub segment: Option<usize>,
    /// 0 ≤ percent < 100.
    pub percent: f64,
}

/// A stenosis checked against Table 1: the vessel exists, the segment is in range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedStenosis {
    pub key: &'static str,
    pub segment: usize,
    pub percent: f64,
}

impl Stenosis {
    /// Parse `KEY:PERCENT` or `KEY:SEGMENT:PERCENT` (the percent may end in `%`).
    pub fn parse(spec: &str) -> Result<Stenosis, String> {
        let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
        let (key, segment, percent) = match parts.as_slice() {
            [key, p] => (*key, None, *p),
            [key, s, p] => {
                let seg = s.parse::<usize>().map_err(|_| {
                    format!("stenosis '{spec}': segment '{s}' is not a positive whole number")
                })?;
                (*key, Some(seg), *p)
            }
            _ => {
                return Err(format!(
                    "stenosis '{spec}': expected KEY:PERCENT or KEY:SEGMENT:PERCENT"
                ))
            }
        };
        let number = percent.strip_suffix('%').unwrap_or(percent);
        let percent = number
            .parse::<f64>()
            .map_err(|_| format!("stenosis '{spec}': percent '{number}' is not a number"))?;
        Ok(Stenosis {
            key: key.to_ascii_lowercase(),
            segment,
            percent,
        })
    }

    /// Check the key, segment and percent against Table 1.
    pub fn resolve(&self) -> Result<ResolvedStenosis, String> {
        let v = vessel(&self.key).ok_or_else(|| {
            format!(
                "stenosis: unknown vessel '{}'; valid keys: {}",
                self.key,
                vessel_keys().join(", ")
            )
        })?;
        let segment = self.segment.unwrap_or(v.segments.div_ceil(2));
        if segment < 1 || segment > v.segments {
            return Err(format!(
                "stenosis: vessel '{}' has segments 1..={}, not {segment}",
                v.key, v.segments
            ));
        }
        if !(self.percent.is_finite() && (0.0..100.0).contains(&self.percent)) {
            return Err(format!(
                "stenosis: percent must satisfy 0 <= percent < 100, got {} for '{}'",
                self.percent, v.key
            ));
        }
        Ok(ResolvedStenosis {
            key: v.key,
            segment,
            percent: self.percent,
        })
    }
}

/// Below this radius scale r'/r (99.5 % by diameter) the narrowed segment's compliance
/// (∝ r³) and the next segment's inductance form a fast, almost undamped LC mode that both
/// simulators resolve with microsecond steps. Measured on the default deck, thoracic:
/// 99.5 % runs in 0.24 s, 99.8 % in 35 s (2.7 M points); at 99.9 %, 0.05 s of simulated
/// time takes 9 s (ngspice 39.3: 37 s).
pub const SLOW_RADIUS_SCALE: f64 = 0.005;

/// A warning for a stenosis of `key` at `percent` that will make the run very slow.
pub fn slow_run_warning(key: &str, percent: f64, mode: StenosisMode) -> Option<String> {
    let scale = radius_scale(percent, mode);
    (scale < SLOW_RADIUS_SCALE).then(|| {
        format!(
            "warning: stenosis {key}:{percent} leaves {:.3}% of the radius: the segment's \
             compliance (∝ r³) forms a fast LC mode with its neighbour, so the run takes \
             microsecond steps (seconds to minutes per cycle); up to 99.5 % by diameter runs at \
             full speed",
            scale * 100.0
        )
    })
}

/// The radius scale r'/r of a stenosed segment.
pub fn radius_scale(percent: f64, mode: StenosisMode) -> f64 {
    let fraction = percent / 100.0;
    match mode {
        StenosisMode::Diameter => 1.0 - fraction,
        StenosisMode::Area => (1.0 - fraction).sqrt(),
    }
}

/// Resolve a list of stenoses, rejecting two on the same segment.
pub fn resolve_all(list: &[Stenosis]) -> Result<Vec<ResolvedStenosis>, String> {
    let mut out: Vec<ResolvedStenosis> = Vec::with_capacity(list.len());
    for s in list {
        let r = s.resolve()?;
        if out.iter().any(|o| o.key == r.key && o.segment == r.segment) {
            return Err(format!(
                "stenosis: segment {} of '{}' is given twice",
                r.segment, r.key
            ));
        }
        out.push(r);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_forms() {
        let a = Stenosis::parse("thoracic:50");
        assert_eq!(
            a,
            Ok(Stenosis {
                key: "thoracic".into(),
                segment: None,
                percent: 50.0
            })
        );
        let b = Stenosis::parse("Femoral_R:2:30%");
        assert_eq!(
            b,
            Ok(Stenosis {
                key: "femoral_r".into(),
                segment: Some(2),
                percent: 30.0
            })
        );
    }

    #[test]
    fn only_near_occlusions_warn_about_slow_runs() {
        let warns = |p: f64, mode| slow_run_warning("thoracic", p, mode).is_some();
        assert!(!warns(99.5, StenosisMode::Diameter));
        assert!(warns(99.8, StenosisMode::Diameter));
        // By area, 99.99 % leaves 1 % of the radius.
        assert!(!warns(99.99, StenosisMode::Area));
    }

    #[test]
    fn default_segment_is_the_middle_one() {
        let mid = |k: &str| {
            Stenosis::parse(&format!("{k}:40"))
                .and_then(|s| s.resolve())
                .map(|r| r.segment)
        };
        assert_eq!(mid("thoracic"), Ok(3));
        assert_eq!(mid("abd_upper"), Ok(1));
        assert_eq!(mid("abd_lower"), Ok(2));
        assert_eq!(mid("iliac_r"), Ok(3));
        assert_eq!(mid("femoral_r"), Ok(3));
    }

    #[test]
    fn rejects_bad_specs_with_helpful_messages() {
        let err = |s: &str| {
            Stenosis::parse(s)
                .and_then(|s| s.resolve())
                .err()
                .unwrap_or_default()
        };
        let unknown = err("aorta:50");
        assert!(unknown.contains("unknown vessel 'aorta'"), "{unknown}");
        assert!(unknown.contains("thoracic") && unknown.contains("femoral_r"));
        assert!(err("thoracic:6:50").contains("segments 1..=5"));
        assert!(err("thoracic:0:50").contains("segments 1..=5"));
        assert!(err("thoracic:100").contains("0 <= percent < 100"));
        assert!(err("thoracic:-1").contains("0 <= percent < 100"));
        assert!(err("thoracic:x").contains("not a number"));
        assert!(err("thoracic:a:5").contains("not a positive whole number"));
        assert!(err("thoracic").contains("expected KEY:PERCENT"));
        let twice = resolve_all(&[
            Stenosis::parse("thoracic:3:10").unwrap_or_else(|e| panic!("{e}")),
            Stenosis::parse("thoracic:20").unwrap_or_else(|e| panic!("{e}")),
        ]);
        assert!(twice.is_err_and(|e| e.contains("given twice")));
    }

    #[test]
    fn area_grading_narrows_less_than_diameter_grading() {
        for p in [10.0, 50.0, 80.0] {
            assert!(radius_scale(p, StenosisMode::Area) > radius_scale(p, StenosisMode::Diameter));
        }
        assert_eq!(radius_scale(50.0, StenosisMode::Diameter), 0.5);
        assert!((radius_scale(75.0, StenosisMode::Area) - 0.5).abs() < 1e-15);
    }
}
