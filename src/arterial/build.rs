//! Assemble the deck: header, heart and valves, the 36 vessels (grouped, parents first), the
//! peripheral beds, the venous/pulmonary return, models and analysis cards.
//!
//! Segment k of vessel `key`: `R<key>_<k>` from the input node to `<key>_<k>_m`, `L<key>_<k>`
//! from there to the output node `<key>_<k>`, `C<key>_<k>` from the output node to ground.
//! Segment 1's input is the parent's attachment node (or `<key>_in` behind a wall-motion
//! source); segment k > 1 starts at `<key>_<k-1>`.

use super::cards::{capacitor, comment, inductor, pwl_source, resistor};
use super::damping::{damping_name, damping_resistance};
use super::data::{Attach, Vessel, VESSELS};
use super::expansion::loss_resistance;
use super::heart::{self, LV_PRESSURE, RV_PRESSURE};
use super::lumped::{round_sig, segment_rlc, Rlc, SIGNIFICANT_DIGITS};
use super::periphery::{self as p, initial};
use super::stenosis::{radius_scale, resolve_all, ResolvedStenosis};
use super::{header, wall_motion, ArterialOptions};
use crate::parse::ast::{Deck, Item, OptionEntry, OptionValue, Span, TranCard, Value};
use crate::parse::emit::number;

/// Names of one segment's elements and nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentNames {
    pub resistor: String,
    pub inductor: String,
    pub capacitor: String,
    /// R–L junction node.
    pub mid_node: String,
    /// Output node `<key>_<k>`.
    pub out_node: String,
}

/// Element and node names of segment `k` of vessel `key`.
pub fn segment_names(key: &str, k: usize) -> SegmentNames {
    SegmentNames {
        resistor: format!("R{key}_{k}"),
        inductor: format!("L{key}_{k}"),
        capacitor: format!("C{key}_{k}"),
        mid_node: format!("{key}_{k}_m"),
        out_node: format!("{key}_{k}"),
    }
}

/// The node a vessel's inlet hangs on.
pub fn attach_node(attach: Attach) -> String {
    match attach {
        Attach::AorticRoot => "aortic_root".to_string(),
        Attach::End(parent) => {
            let n = super::data::vessel(parent).map_or(0, |v| v.segments);
            format!("{parent}_{n}")
        }
        Attach::After(parent, k) => format!("{parent}_{k}"),
    }
}

/// Output node of a vessel's last segment.
pub fn end_node(v: &Vessel) -> String {
    format!("{}_{}", v.key, v.segments)
}

/// A stenosed segment's values and the expansion-loss part of its resistance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StenosedRlc {
    /// R = Poiseuille (∝ r⁻⁴) + `r_loss`, L ∝ r⁻², C ∝ r³; rounded like every value.
    pub rlc: Rlc,
    /// Linearised Young–Tsai expansion loss, mmHg·s/ml.
    pub r_loss: f64,
}

/// The values of one segment of `v` narrowed to `radius_scale`, its expansion loss linearised
/// at the healthy peak flow `healthy_peak_flow` (ml/s).
pub fn stenosed_rlc(v: &Vessel, radius_scale: f64, healthy_peak_flow: f64) -> StenosedRlc {
    let poiseuille = segment_rlc(v, radius_scale);
    let r_loss = round_sig(
        loss_resistance(v, radius_scale, healthy_peak_flow),
        SIGNIFICANT_DIGITS,
    );
    StenosedRlc {
        rlc: Rlc {
            r: round_sig(poiseuille.r + r_loss, SIGNIFICANT_DIGITS),
            ..poiseuille
        },
        r_loss,
    }
}

/// A resolved stenosis with the healthy peak flow through its segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedStenosis {
    pub stenosis: ResolvedStenosis,
    /// ml/s, from the healthy run.
    pub healthy_peak_flow: f64,
}

/// Build the deck for `opts`; `healthy_peak_flows` holds one flow per stenosis of `opts`, in
/// order (see [`super::expansion::healthy_peak_flows`]).
pub fn build(opts: &ArterialOptions, healthy_peak_flows: &[f64]) -> Result<Deck, String> {
    opts.validate()?;
    let resolved = resolve_all(&opts.stenoses)?;
    if resolved.len() != healthy_peak_flows.len() {
        return Err(format!(
            "{} stenoses but {} healthy peak flows",
            resolved.len(),
            healthy_peak_flows.len()
        ));
    }
    let stenoses: Vec<PlacedStenosis> = resolved
        .into_iter()
        .zip(healthy_peak_flows)
        .map(|(stenosis, &healthy_peak_flow)| PlacedStenosis {
            stenosis,
            healthy_peak_flow,
        })
        .collect();
    let period = opts.period();
    let mut items = header::header(opts, &stenoses);
    items.extend(heart_items(opts, period));
    for v in &VESSELS {
        items.extend(vessel_items(v, opts, &stenoses, period)?);
    }
    items.extend(bed_items());
    items.extend(return_items());
    items.extend(analysis_items(opts, period));
    Ok(Deck {
        title: "hemospice arterial tree: Mirzaee et al. Table 1, 135 RLC segments, closed loop"
            .to_string(),
        items,
        files: Vec::new(),
    })
}

fn section(title: &str) -> Item {
    comment(format!(" ==== {title} ===="))
}

fn heart_items(opts: &ArterialOptions, period: f64) -> Vec<Item> {
    let kind = opts.valves;
    vec![
        section("heart: ventricles (PWL pressure sources) and valves"),
        comment(" Vlv feeds the aortic valve, Vlv_fill takes the mitral flow (same waveform)"),
        heart::ventricle("lv", "lv", &LV_PRESSURE, period),
        heart::ventricle("lv_fill", "lv_fill", &LV_PRESSURE, period),
        heart::ventricle("rv", "rv", &RV_PRESSURE, period),
        heart::ventricle("rv_fill", "rv_fill", &RV_PRESSURE, period),
        heart::valve("aortic", "lv", "aortic_root", kind),
        heart::valve("mitral", "la", "lv_fill", kind),
        heart::valve("pulmonary", "rv", "pa", kind),
        heart::valve("tricuspid", "ra", "rv_fill", kind),
        comment(" aortic root compliance (a closed valve must not face an inductor alone)"),
        capacitor(
            "Caortic_root".into(),
            "aortic_root",
            "0",
            p::AORTIC_ROOT_COMPLIANCE,
            initial::ARTERIAL,
        ),
    ]
}

fn vessel_items(
    v: &Vessel,
    opts: &ArterialOptions,
    stenoses: &[PlacedStenosis],
    period: f64,
) -> Result<Vec<Item>, String> {
    let healthy = segment_rlc(v, 1.0);
    let mut items = vec![
        section(&format!("{} ({})", v.key, v.name)),
        comment(format!(
            " Table 1 row {}: n={} segments of {} cm, r={} cm",
            v.row, v.segments, v.segment_length_cm, v.radius_cm
        )),
        comment(format!(
            " per segment R={} L={} C={}",
            number(healthy.r),
            number(healthy.l),
            number(healthy.c)
        )),
    ];
    if let Some(r) = damping_resistance(v) {
        items.push(comment(format!(
            " damping: Rdamp_{}_<k> = sqrt(L/C) = {} in parallel with each L (see header)",
            v.key,
            number(r)
        )));
    }
    let mut input = attach_node(v.attach);
    let amplitude = wall_motion::SOURCES
        .iter()
        .find(|(k, _)| *k == v.key)
        .map(|(_, a)| *a);
    if let (true, Some(amplitude)) = (opts.wall_motion, amplitude) {
        let delay = wall_motion::delay(v.key).unwrap_or(0.0);
        let wave = wall_motion::waveform(amplitude, delay, period)?;
        let inlet = format!("{}_in", v.key);
        items.push(comment(format!(
            " wall motion: +{amplitude} mmHg peak, pulse-wave delay {:.4} s",
            delay
        )));
        items.push(pwl_source(
            format!("Vwm_{}", v.key),
            &inlet,
            &input,
            &wave,
            Some(0.0),
        ));
        input = inlet;
    }
    for k in 1..=v.segments {
        let names = segment_names(v.key, k);
        let stenosis = stenoses
            .iter()
            .find(|s| s.stenosis.key == v.key && s.stenosis.segment == k);
        let rlc = match stenosis {
            Some(s) => {
                let scale = radius_scale(s.stenosis.percent, opts.stenosis_mode);
                let narrowed = stenosed_rlc(v, scale, s.healthy_peak_flow);
                items.push(comment(format!(
                    " stenosis {}% ({:?} grading): radius x{}",
                    s.stenosis.percent,
                    opts.stenosis_mode,
                    round_sig(scale, 6),
                )));
                items.push(comment(format!(
                    " R = Poiseuille {} + expansion loss {} (healthy peak flow {} ml/s)",
                    number(segment_rlc(v, scale).r),
                    number(narrowed.r_loss),
                    number(round_sig(s.healthy_peak_flow, 6))
                )));
                narrowed.rlc
            }
            None => healthy,
        };
        items.push(resistor(names.resistor, &input, &names.mid_node, rlc.r));
        items.push(inductor(
            names.inductor,
            &names.mid_node,
            &names.out_node,
            rlc.l,
        ));
        if let Some(r) = damping_resistance(v) {
            items.push(resistor(
                damping_name(v.key, k),
                &names.mid_node,
                &names.out_node,
                r,
            ));
        }
        items.push(capacitor(
            names.capacitor,
            &names.out_node,
            "0",
            rlc.c,
            initial::ARTERIAL,
        ));
        input = names.out_node;
    }
    Ok(items)
}

fn bed_items() -> Vec<Item> {
    let mut items = vec![section(
        "peripheral beds: 3-element windkessels to the venous node (paper: Vcc3)",
    )];
    for bed in &p::BEDS {
        let (rp, c, rd) = p::windkessel(bed);
        let from = super::data::vessel(bed.vessel).map_or_else(String::new, end_node);
        let wk = format!("{}_wk", bed.name);
        items.push(comment(format!(
            " {}: {}% of cardiac output (before normalisation)",
            bed.name, bed.share_percent
        )));
        items.push(resistor(format!("Rprox_{}", bed.name), &from, &wk, rp));
        items.push(capacitor(
            format!("Cwk_{}", bed.name),
            &wk,
            "0",
            c,
            initial::BED,
        ));
        items.push(resistor(format!("Rdist_{}", bed.name), &wk, "venous", rd));
    }
    items
}

fn return_items() -> Vec<Item> {
    vec![
        section("venous return, right atrium"),
        capacitor(
            "Cvenous".into(),
            "venous",
            "0",
            p::VENOUS_C,
            initial::VENOUS,
        ),
        resistor("Rvenous".into(), "venous", "ra", p::VENOUS_R),
        capacitor(
            "Cra".into(),
            "ra",
            "0",
            p::ATRIAL_COMPLIANCE,
            initial::RIGHT_ATRIUM,
        ),
        section("pulmonary circulation, left atrium"),
        capacitor("Cpa".into(), "pa", "0", p::PULM_ART_C, initial::PULM_ARTERY),
        resistor("Rpa".into(), "pa", "pa_m", p::PULM_ART_R),
        inductor("Lpa".into(), "pa_m", "pa_out", p::PULM_ART_L),
        resistor(
            "Rpulm_arteriole".into(),
            "pa_out",
            "pcap",
            p::PULM_ARTERIOLE_R,
        ),
        resistor("Rpulm_capillary".into(), "pcap", "pv", p::PULM_CAPILLARY_R),
        capacitor("Cpv".into(), "pv", "0", p::PULM_VEIN_C, initial::PULM_VEIN),
        resistor("Rpv".into(), "pv", "la", p::PULM_VEIN_R),
        capacitor(
            "Cla".into(),
            "la",
            "0",
            p::ATRIAL_COMPLIANCE,
            initial::LEFT_ATRIUM,
        ),
    ]
}

/// Simulated span: `cycles` beats; the last two are saved.
pub fn tran_card(opts: &ArterialOptions, period: f64) -> TranCard {
    let r = |x: f64| round_sig(x, 9);
    TranCard {
        tstep: Value::Number(1e-3),
        tstop: Value::Number(r(opts.cycles as f64 * period)),
        tstart: Some(Value::Number(r(
            opts.cycles.saturating_sub(2) as f64 * period
        ))),
        tmax: Some(Value::Number(1e-3)),
        uic: true,
        span: Span::default(),
    }
}

fn analysis_items(opts: &ArterialOptions, period: f64) -> Vec<Item> {
    vec![
        section("models and analysis"),
        heart::valve_model(opts.valves),
        Item::Options(
            vec![OptionEntry {
                name: "reltol".into(),
                value: OptionValue::Number(Value::Number(1e-4)),
            }],
            Span::default(),
        ),
        Item::Tran(tran_card(opts, period)),
    ]
}
