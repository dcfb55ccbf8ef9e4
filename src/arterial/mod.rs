//! The arterial-tree generator: Table 1 of Mirzaee et al. → typed AST ([`Deck`]) → (via
//! `Display`) a SPICE deck that runs unchanged in ngspice 39.3.
//!
//! Units: 1 V = 1 mmHg, 1 A = 1 ml/s, time in s (so Ω = mmHg·s/ml, F = ml/mmHg,
//! H = mmHg·s²/ml). Each of the 135 arterial segments is `R` then `L` in series from the
//! segment's input node to its output node `<key>_<k>` (via `<key>_<k>_m`), with a shunt `C`
//! from `<key>_<k>` to ground. Modules: [`data`] (Table 1, geometry, topology), [`lumped`]
//! (unit mapping, radius scaling), [`damping`] (ascending-aorta R ∥ L), [`heart`] (ventricle
//! PWL, valves), [`elastance`] (the time-varying-elastance ventricles), [`periphery`]
//! (windkessels, return path), [`wall_motion`], [`stenosis`], [`expansion`] (a stenosis'
//! linearised convective loss), [`young_tsai`] (the flow-dependent stenosis drop as a B
//! source), [`build`] (the deck) and [`header`] (its provenance comment); [`impedance`] builds
//! the tree's input-impedance deck (heart removed, 1 ml/s AC at the aortic root) and
//! [`spectrum`] solves it and gives its characteristic figures.
//!
//! Two hearts: the paper's prescribed-pressure PWL ventricles (the default) and
//! time-varying elastances in a closed loop that conserves blood volume
//! ([`HeartKind`]). Two stenosis laws: the narrowed segment's R, L, C with a linearised
//! expansion loss (the default), or the Young–Tsai drop as a behavioural source
//! ([`StenosisModel`]). The elastance ventricles and the Young–Tsai drop are B/F cards,
//! which the generator writes as text ([`cards::Card`]): [`deck_text`] gives the deck
//! ngspice reads, [`build_deck`] its AST.
//!
//! A linear-model stenosed deck needs the healthy model's peak flow through each stenosed
//! segment (see [`expansion`]): [`build_deck`] runs the healthy deck once for it when
//! `stenoses` is not empty; a healthy or Young–Tsai deck is built without simulating.

pub mod build;
mod cards;
pub mod damping;
pub mod data;
pub mod elastance;
pub mod expansion;
pub mod header;
pub mod heart;
pub mod impedance;
pub mod lumped;
pub mod periphery;
pub mod spectrum;
pub mod stenosis;
pub mod wall_motion;
pub mod young_tsai;

pub use heart::{HeartKind, ValveKind};
pub use stenosis::{Stenosis, StenosisMode, StenosisModel};

use crate::error::Error;
use crate::parse::ast::Deck;

/// Everything the generator can vary. `Default` is the committed `netlists/arterial.cir`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArterialOptions {
    /// Cardiac cycles simulated (≥ 2): TSTOP = cycles·period, and the last two cycles are
    /// saved (TSTART = (cycles − 2)·period) so periodicity can be checked from the output.
    pub cycles: u32,
    /// Heart rate, beats per minute (period = 60/bpm; scales the heart waveforms' time axis
    /// and the wall-motion pulse, not the pulse-wave delays).
    pub heart_rate_bpm: f64,
    pub valves: ValveKind,
    pub heart: HeartKind,
    /// Series wall-motion sources on the descending arteries.
    pub wall_motion: bool,
    pub stenoses: Vec<Stenosis>,
    pub stenosis_mode: StenosisMode,
    pub stenosis_model: StenosisModel,
}

impl Default for ArterialOptions {
    fn default() -> Self {
        ArterialOptions {
            cycles: 10,
            heart_rate_bpm: 75.0,
            valves: ValveKind::Shockley,
            heart: HeartKind::Pwl,
            wall_motion: true,
            stenoses: Vec::new(),
            stenosis_mode: StenosisMode::Diameter,
            stenosis_model: StenosisModel::Linear,
        }
    }
}

impl ArterialOptions {
    /// Cardiac period, s.
    pub fn period(&self) -> f64 {
        60.0 / self.heart_rate_bpm
    }

    /// Check the scalar options (stenoses are checked by [`stenosis::resolve_all`]).
    pub fn validate(&self) -> Result<(), String> {
        if self.cycles < 2 || self.cycles > 1000 {
            return Err(format!(
                "cycles must be between 2 and 1000, got {}",
                self.cycles
            ));
        }
        if !(self.heart_rate_bpm.is_finite() && (30.0..=240.0).contains(&self.heart_rate_bpm)) {
            return Err(format!(
                "heart rate must be between 30 and 240 bpm, got {}",
                self.heart_rate_bpm
            ));
        }
        Ok(())
    }
}

/// The generated cards for `opts`. With linear-model stenoses this simulates the healthy
/// deck once (their expansion loss is linearised at its peak flows). Errors:
/// [`Error::Usage`] naming the offending option, or [`Error::Sim`] if that healthy run fails.
pub fn generate(opts: &ArterialOptions) -> Result<build::Generated, Error> {
    let flows = stenosis_flows(opts)?;
    build::build(opts, &flows).map_err(Error::Usage)
}

/// The healthy peak flow through each of `opts`' stenosed segments when the linear model
/// needs it (one simulation of the healthy deck), else none.
fn stenosis_flows(opts: &ArterialOptions) -> Result<Vec<f64>, Error> {
    opts.validate().map_err(Error::Usage)?;
    let stenoses = stenosis::resolve_all(&opts.stenoses).map_err(Error::Usage)?;
    if stenoses.is_empty() || opts.stenosis_model == StenosisModel::YoungTsai {
        return Ok(Vec::new());
    }
    let segments: Vec<(&str, usize)> = stenoses.iter().map(|s| (s.key, s.segment)).collect();
    expansion::healthy_peak_flows(opts, &segments)
}

/// The deck text for `opts`, as ngspice 39.3 reads it (what `hemospice arterial` writes).
pub fn deck_text(opts: &ArterialOptions) -> Result<String, Error> {
    Ok(generate(opts)?.text())
}

/// The deck for `opts` as an AST, ready to elaborate (see [`generate`]).
pub fn build_deck(opts: &ArterialOptions) -> Result<Deck, Error> {
    generate(opts)?.deck().map_err(Error::Usage)
}

/// Element values and names of one arterial segment, for sweeps that edit an elaborated
/// circuit in place. Names are as written in the deck (elaboration lowercases them).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentValues {
    pub resistor: String,
    pub inductor: String,
    pub capacitor: String,
    /// mmHg·s/ml: Poiseuille part plus the linearised expansion loss.
    pub r: f64,
    /// The expansion-loss part of `r`, mmHg·s/ml.
    pub r_loss: f64,
    /// mmHg·s²/ml
    pub l: f64,
    /// ml/mmHg
    pub c: f64,
}

/// The R, L, C (and their element names) of segment `segment` (1-based) of vessel `key` at
/// `percent` stenosis graded by `mode`, its expansion loss linearised for the healthy peak
/// flow `healthy_peak_flow` (ml/s): exactly the values [`build_deck`] emits when the healthy
/// run gives that flow.
pub fn stenosis_segment_values(
    key: &str,
    segment: usize,
    percent: f64,
    mode: StenosisMode,
    healthy_peak_flow: f64,
) -> Result<SegmentValues, String> {
    let resolved = Stenosis {
        key: key.to_ascii_lowercase(),
        segment: Some(segment),
        percent,
    }
    .resolve()?;
    let vessel = data::vessel(resolved.key).ok_or_else(|| format!("unknown vessel '{key}'"))?;
    let stenosed = build::stenosed_rlc(
        vessel,
        stenosis::radius_scale(percent, mode),
        healthy_peak_flow,
    );
    let names = build::segment_names(vessel.key, resolved.segment);
    Ok(SegmentValues {
        resistor: names.resistor,
        inductor: names.inductor,
        capacitor: names.capacitor,
        r: stenosed.rlc.r,
        r_loss: stenosed.r_loss,
        l: stenosed.rlc.l,
        c: stenosed.rlc.c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse::ast::{ElementKind, Item, Value};

    fn deck(opts: &ArterialOptions) -> Deck {
        build_deck(opts).unwrap_or_else(|e| panic!("{e}"))
    }

    fn elements(d: &Deck) -> impl Iterator<Item = &crate::parse::ast::Element> {
        d.items.iter().filter_map(|i| match i {
            Item::Element(e) => Some(e),
            _ => None,
        })
    }

    fn value_of(d: &Deck, name: &str) -> Option<f64> {
        elements(d)
            .find(|e| e.name == name)
            .and_then(|e| match &e.kind {
                ElementKind::Resistor {
                    value: Value::Number(x),
                    ..
                }
                | ElementKind::Capacitor {
                    value: Value::Number(x),
                    ..
                }
                | ElementKind::Inductor {
                    value: Value::Number(x),
                    ..
                } => Some(*x),
                _ => None,
            })
    }

    #[test]
    fn default_deck_has_135_segments_and_the_interface_names() {
        let d = deck(&ArterialOptions::default());
        let segment_inductors = elements(&d)
            .filter(|e| matches!(e.kind, ElementKind::Inductor { .. }) && e.name != "Lpa")
            .count();
        assert_eq!(segment_inductors, 135);
        let text = d.to_string();
        for node in [
            " lv ",
            " rv ",
            " la ",
            " ra ",
            " aortic_root ",
            " asc_aorta_27 ",
            " thoracic_5 ",
            " abd_upper_2 ",
            " abd_lower_3 ",
            " iliac_r_6 ",
            " femoral_r_5 ",
            " radial_r_5 ",
        ] {
            assert!(text.contains(node), "node{node}missing");
        }
        assert!(text.contains("\nVlv lv 0 PWL(") && text.contains("\nVrv rv 0 PWL("));
        let spec = build::segment_names("thoracic", 5);
        assert_eq!(value_of(&d, &spec.resistor), Some(1.88679e-4));
        assert_eq!(
            elements(&d).filter(|e| e.name.starts_with("Vwm_")).count(),
            7
        );
        assert!(text.lines().all(|l| l.len() <= 100), "long line");
    }

    #[test]
    fn stenosis_scales_only_its_segment_and_adds_the_expansion_loss() {
        let opts = ArterialOptions {
            stenoses: vec![Stenosis {
                key: "thoracic".into(),
                segment: None,
                percent: 50.0,
            }],
            ..ArterialOptions::default()
        };
        // A given healthy peak flow instead of a simulated one (see `build_deck`).
        let q = 250.0;
        let d = build::build(&opts, &[q])
            .and_then(|g| g.deck())
            .unwrap_or_else(|e| panic!("{e}"));
        let healthy = deck(&ArterialOptions::default());
        let ratio = |name: &str| {
            value_of(&d, name).unwrap_or(f64::NAN) / value_of(&healthy, name).unwrap_or(f64::NAN)
        };
        let sweep = stenosis_segment_values("thoracic", 3, 50.0, StenosisMode::Diameter, q);
        let sweep = sweep.unwrap_or_else(|e| panic!("{e}"));
        let thoracic = data::vessel("thoracic").unwrap_or_else(|| panic!("thoracic"));
        let loss = expansion::loss_resistance(thoracic, 0.5, q);
        assert!(
            (sweep.r_loss / loss - 1.0).abs() < 1e-5,
            "{} vs {loss}",
            sweep.r_loss
        );
        let r_healthy = value_of(&healthy, "Rthoracic_3").unwrap_or(f64::NAN);
        // Both parts are rounded to 6 significant digits.
        let poiseuille = sweep.r - sweep.r_loss;
        assert!(
            (poiseuille - 16.0 * r_healthy).abs() < 1e-6 * sweep.r,
            "{poiseuille}"
        );
        assert!((ratio("Lthoracic_3") - 4.0).abs() < 1e-4);
        assert!((ratio("Cthoracic_3") - 0.125).abs() < 1e-4);
        assert_eq!(ratio("Rthoracic_2"), 1.0);
        assert_eq!(ratio("Rthoracic_4"), 1.0);
        assert_eq!(Some(sweep.r), value_of(&d, &sweep.resistor));
        assert_eq!(Some(sweep.l), value_of(&d, &sweep.inductor));
        assert_eq!(Some(sweep.c), value_of(&d, &sweep.capacitor));
        let area = stenosis_segment_values("thoracic", 3, 50.0, StenosisMode::Area, q);
        assert!(area.is_ok_and(|a| a.r < sweep.r && a.r > r_healthy));
        let text = d.to_string();
        assert!(text.contains("expansion loss") && text.contains("Young-Tsai"));
        assert!(text.lines().all(|l| l.len() <= 100), "long line");
        assert!(build::build(&opts, &[]).is_err());
    }

    #[test]
    fn elastance_and_young_tsai_cards_are_written_as_documented() {
        let opts = ArterialOptions {
            heart: HeartKind::Elastance,
            stenoses: vec![Stenosis {
                key: "iliac_r".into(),
                segment: None,
                percent: 80.0,
            }],
            stenosis_model: StenosisModel::YoungTsai,
            ..ArterialOptions::default()
        };
        // A Young–Tsai deck needs no healthy run (an elastance one could not run here yet).
        let generated = generate(&opts).unwrap_or_else(|e| panic!("{e}"));
        let text = generated.text();
        for card in [
            "\nVlv lv lv_p DC 0\n",
            "\nVlv_fill lv_fill lv_p DC 0\n",
            "\nFlv_out 0 lv_vol Vlv 1\n",
            "\nFrv_in 0 rv_vol Vrv_fill 1\n",
            "\nDaortic lv aortic_root valve\n",
            "\nVst_iliac_r_3 iliac_r_2 st_iliac_r_3 DC 0\n",
        ] {
            assert!(text.contains(card), "missing {card:?}");
        }
        assert!(
            !text.contains("\nRiliac_r_3 "),
            "the drop source replaces R"
        );
        let iliac = data::vessel("iliac_r").unwrap_or_else(|| panic!("iliac_r"));
        let c = young_tsai::coefficients(iliac, 0.2);
        let drop = format!(
            "\nBst_iliac_r_3 st_iliac_r_3 iliac_r_3_m V = {}*i(Vst_iliac_r_3)+{}*abs(",
            crate::parse::emit::number(c.rv),
            crate::parse::emit::number(c.kt)
        );
        assert!(text.contains(&drop), "{drop}");
        let narrowed = lumped::segment_rlc(iliac, 0.2);
        let inductor = format!(
            "\nLiliac_r_3 iliac_r_3_m iliac_r_3 {}\n",
            crate::parse::emit::number(narrowed.l)
        );
        assert!(text.contains(&inductor));
        let volume = elastance::circuit_volume(&generated.cards);
        assert!(text.contains(&format!("BLOOD VOLUME: {volume:.1} ml")));
        assert!(text.contains(".options reltol=1e-4 abstol=1e-6"));
        // Without text cards the text is the AST's emission.
        let pwl = generate(&ArterialOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let deck = pwl.deck().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(pwl.text(), deck.to_string());
    }

    #[test]
    fn invalid_options_are_rejected_with_the_reason() {
        let with = |f: &dyn Fn(&mut ArterialOptions)| {
            let mut o = ArterialOptions::default();
            f(&mut o);
            build_deck(&o)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default()
        };
        assert!(with(&|o| o.cycles = 1).contains("cycles"));
        assert!(with(&|o| o.heart_rate_bpm = 0.0).contains("heart rate"));
        assert!(with(&|o| o.heart_rate_bpm = f64::NAN).contains("heart rate"));
        let bad = with(&|o| {
            o.stenoses = vec![Stenosis {
                key: "aorta".into(),
                segment: None,
                percent: 10.0,
            }]
        });
        assert!(
            bad.contains("valid keys") && bad.contains("abd_lower"),
            "{bad}"
        );
        let at = |seg: usize, p: f64| {
            stenosis_segment_values("femoral_r", seg, p, StenosisMode::Diameter, 15.0)
        };
        assert!(at(6, 10.0).is_err());
        assert!(at(5, 100.0).is_err());
    }

    #[test]
    fn options_change_the_deck_as_documented() {
        let no_wm = deck(&ArterialOptions {
            wall_motion: false,
            ..ArterialOptions::default()
        });
        assert_eq!(
            elements(&no_wm)
                .filter(|e| e.name.starts_with("Vwm_"))
                .count(),
            0
        );
        let ideal = deck(&ArterialOptions {
            valves: ValveKind::Ideal,
            ..ArterialOptions::default()
        })
        .to_string();
        assert!(ideal.contains("\nAaortic lv aortic_root valve_ideal\n"));
        assert!(ideal.contains(".model valve_ideal sidiode("));
        let fast = deck(&ArterialOptions {
            heart_rate_bpm: 120.0,
            cycles: 6,
            ..ArterialOptions::default()
        })
        .to_string();
        // period 0.5 s: the LV waveform ends at 0.5, 6 cycles to 3 s, last two saved.
        assert!(fast.contains(" 0.5 11) r=0"));
        assert!(fast.contains("\n.tran 0.001 3 2 0.001 uic\n"));
    }
}
