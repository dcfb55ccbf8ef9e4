//! The input-impedance deck of the arterial tree: the tree of `hemospice arterial` driven by
//! a 1 ml/s AC flow source at the aortic root, with an `.ac` sweep.
//!
//! Left out: the heart (ventricle sources), its four valves, the wall-motion sources (an
//! `.ac` short either way) and the venous, atrial and pulmonary return. The 23 windkessel
//! beds' distal resistors end at ground instead of the venous node: the venous pressure is
//! the reference, as in the peripheral resistance (mean arterial − venous pressure)/flow.
//! Kept card for card: the aortic-root compliance, the 135 segments (with any stenosis as
//! `arterial` builds it) and the beds. `Iin 0 aortic_root DC 0 AC 1` drives 1 ml/s into the
//! root, so `v(aortic_root)` is the input impedance `Z(jω)` in mmHg·s/ml (1 mmHg·s/ml =
//! [`DYN_S_PER_CM5`] dyn·s/cm⁵).

use super::build::{self, Generated};
use super::cards::{capacitor, comment, Card};
use super::data::VESSELS;
use super::periphery as p;
use super::ArterialOptions;
use crate::error::Error;
use crate::parse::ast::{
    AcCard, AcSource, AcSpacing, Element, ElementKind, Item, SourceSpec, Span, Value,
};

/// The driven node; its voltage is the impedance.
pub const NODE: &str = "aortic_root";
/// The vector holding `Z(jω)`.
pub const VECTOR: &str = "v(aortic_root)";
/// dyn·s/cm⁵ per mmHg·s/ml: 1 mmHg = 133.322 Pa = 1333.22 dyn/cm², 1 ml = 1 cm³.
pub const DYN_S_PER_CM5: f64 = 1333.22;

/// The `.ac` sweep: `points_per_decade` frequencies per decade from `fstart` to `fstop` Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcSweep {
    pub points_per_decade: u32,
    pub fstart: f64,
    pub fstop: f64,
}

impl Default for AcSweep {
    fn default() -> Self {
        AcSweep {
            points_per_decade: 50,
            fstart: 0.1,
            fstop: 25.0,
        }
    }
}

/// At most this many points per decade (10 000 frequencies over the default 0.1–25 Hz span).
pub const MAX_POINTS_PER_DECADE: u32 = 4000;

impl AcSweep {
    /// Check the sweep; the message names the offending value.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=MAX_POINTS_PER_DECADE).contains(&self.points_per_decade) {
            return Err(format!(
                "points per decade must be between 1 and {MAX_POINTS_PER_DECADE}, got {}",
                self.points_per_decade
            ));
        }
        if !(self.fstart.is_finite() && self.fstart > 0.0) {
            return Err(format!(
                "the start frequency must be a positive number of Hz, got {}",
                self.fstart
            ));
        }
        if !(self.fstop.is_finite() && self.fstop > self.fstart && self.fstop <= 1e6) {
            return Err(format!(
                "the stop frequency must be above the start ({} Hz) and at most 1 MHz, got {}",
                self.fstart, self.fstop
            ));
        }
        Ok(())
    }
}

/// The impedance deck for `opts` and `sweep`. A linear-model stenosis needs the healthy
/// model's peak flow, so this simulates the full healthy deck once (see
/// [`super::generate`]); `opts.heart`, `valves`, `wall_motion` and `cycles` shape only that
/// run.
pub fn generate(opts: &ArterialOptions, sweep: &AcSweep) -> Result<Generated, Error> {
    sweep.validate().map_err(Error::Usage)?;
    let flows = super::stenosis_flows(opts)?;
    build(opts, sweep, &flows).map_err(Error::Usage)
}

/// The impedance deck, given the healthy peak flows as [`build::build`] takes them.
pub fn build(
    opts: &ArterialOptions,
    sweep: &AcSweep,
    healthy_peak_flows: &[f64],
) -> Result<Generated, String> {
    let stenoses = build::place_stenoses(opts, healthy_peak_flows)?;
    let tree = ArterialOptions {
        wall_motion: false,
        ..opts.clone()
    };
    let init = build::initial_state(opts.heart);
    let mut cards: Vec<Card> = header(opts, sweep).into_iter().map(Card::from).collect();
    cards.extend(
        [
            comment(" ==== input: 1 ml/s AC flow into the aortic root ===="),
            flow_source(),
            comment(" aortic root compliance, as in the full deck"),
            capacitor(
                "Caortic_root".into(),
                NODE,
                "0",
                p::AORTIC_ROOT_COMPLIANCE,
                init.arterial,
            ),
        ]
        .into_iter()
        .map(Card::from),
    );
    for v in &VESSELS {
        cards.extend(build::vessel_cards(
            v,
            &tree,
            &stenoses,
            opts.period(),
            &init,
        )?);
    }
    cards.extend(build::bed_items(&init, "0").into_iter().map(Card::from));
    cards.push(comment(" ==== analysis ====").into());
    cards.push(Item::Ac(Box::new(ac_card(sweep))).into());
    Ok(Generated {
        title:
            "hemospice arterial tree input impedance: 1 ml/s AC at the aortic root, heart removed"
                .to_string(),
        cards,
    })
}

fn header(opts: &ArterialOptions, sweep: &AcSweep) -> Vec<Item> {
    let stenoses = if opts.stenoses.is_empty() {
        "none".to_string()
    } else {
        opts.stenoses
            .iter()
            .map(|s| match s.segment {
                Some(k) => format!("{}:{k}:{}", s.key, s.percent),
                None => format!("{}:{}", s.key, s.percent),
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    [
        " Written by `hemospice impedance`; runs unchanged in ngspice 39.3 (ngspice -b -r).",
        " UNITS: 1 V = 1 mmHg, 1 A = 1 ml/s, so v(aortic_root) = Z(jw) in mmHg*s/ml",
        " (x1333.22 for dyn*s/cm^5).",
        " The arterial tree of `hemospice arterial` without the heart, its valves, the",
        " wall-motion sources and the venous/pulmonary return: the beds' distal resistors end",
        " at ground (venous pressure as the reference), and Iin drives 1 ml/s AC into the root.",
    ]
    .into_iter()
    .map(comment)
    .chain([
        comment(format!(
            " .ac dec {} {} {} Hz; stenoses: {stenoses} ({:?} grading, {:?} law)",
            sweep.points_per_decade,
            sweep.fstart,
            sweep.fstop,
            opts.stenosis_mode,
            opts.stenosis_model
        )),
        comment(""),
    ])
    .collect()
}

/// `Iin 0 aortic_root DC 0 AC 1`: 1 ml/s from ground into the root.
fn flow_source() -> Item {
    Item::Element(Element {
        name: "Iin".into(),
        kind: ElementKind::ISource {
            nodes: ["0".to_string(), NODE.to_string()],
            source: Box::new(SourceSpec {
                dc: Some(Value::Number(0.0)),
                transient: None,
                ac: Some(Box::new(AcSource {
                    magnitude: Value::Number(1.0),
                    phase: None,
                })),
            }),
        },
        span: Span::default(),
    })
}

fn ac_card(sweep: &AcSweep) -> AcCard {
    AcCard {
        spacing: AcSpacing::Dec,
        points: Value::Number(sweep.points_per_decade as f64),
        fstart: Value::Number(sweep.fstart),
        fstop: Value::Number(sweep.fstop),
        span: Span::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deck_has_the_source_the_tree_and_no_heart() {
        let g = build(&ArterialOptions::default(), &AcSweep::default(), &[])
            .unwrap_or_else(|e| panic!("{e}"));
        let text = g.text();
        assert!(text.contains("\nIin 0 aortic_root DC 0 AC 1\n"), "{text}");
        assert!(text.contains("\n.ac dec 50 0.1 25\n"));
        for gone in [
            "\nVlv",
            "\nDaortic",
            "\nVwm_",
            "\nCvenous",
            "\nRpa",
            "\nCla",
        ] {
            assert!(!text.contains(gone), "{gone} left in");
        }
        let cards = || text.lines().filter(|l| !l.starts_with('*'));
        assert!(
            cards().all(|l| !l.contains("venous")),
            "venous node left in"
        );
        let full =
            super::super::deck_text(&ArterialOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let count = |t: &str, p: &str| t.lines().filter(|l| l.starts_with(p)).count();
        assert_eq!(count(&text, "L"), count(&full, "L") - 1, "all but Lpa");
        assert_eq!(count(&text, "Rdist_"), 23);
        assert!(text.lines().all(|l| l.len() <= 100), "long line");
        assert!(g.deck().is_ok());
    }

    #[test]
    fn bad_sweeps_name_the_value() {
        let bad = |s: AcSweep| s.validate().err().unwrap_or_default();
        let d = AcSweep::default();
        assert!(bad(AcSweep {
            points_per_decade: 0,
            ..d
        })
        .contains("points per decade"));
        assert!(bad(AcSweep { fstart: 0.0, ..d }).contains("start frequency"));
        assert!(bad(AcSweep { fstop: 0.05, ..d }).contains("stop frequency"));
        assert!(bad(AcSweep {
            fstop: f64::NAN,
            ..d
        })
        .contains("stop frequency"));
    }
}
