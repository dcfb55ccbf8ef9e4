//! Assemble the deck: header, heart and valves, the 36 vessels (grouped, parents first), the
//! peripheral beds, the venous/pulmonary return, models and analysis cards.
//!
//! Segment k of vessel `key`: `R<key>_<k>` from the input node to `<key>_<k>_m`, `L<key>_<k>`
//! from there to the output node `<key>_<k>`, `C<key>_<k>` from the output node to ground.
//! Segment 1's input is the parent's attachment node (or `<key>_in` behind a wall-motion
//! source); segment k > 1 starts at `<key>_<k-1>`. With the Young–Tsai stenosis model the
//! stenosed segment's resistor is replaced by a sensor and a drop source
//! ([`super::young_tsai`]).
//!
//! The cards come out as a [`Generated`] list: AST items, and the `B`/`F` cards as text
//! ([`Card`]); [`Generated::text`] is the deck ngspice reads, [`Generated::deck`] its AST.

use super::cards::{capacitor, comment, inductor, pwl_source, resistor, Card};
use super::damping::{damping_name, damping_resistance};
use super::data::{Attach, Vessel, VESSELS};
use super::expansion::loss_resistance;
use super::heart::{self, HeartKind, LV_PRESSURE, RV_PRESSURE};
use super::lumped::{round_sig, segment_rlc, Rlc, SIGNIFICANT_DIGITS};
use super::periphery::{self as p, InitialState};
use super::stenosis::{radius_scale, resolve_all, ResolvedStenosis, StenosisModel};
use super::{elastance, header, wall_motion, young_tsai, ArterialOptions};
use crate::parse::ast::{Deck, Item, OptionEntry, OptionValue, Span, TranCard, Value};
use crate::parse::emit::number;

/// A generated deck: its title and cards in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    pub title: String,
    pub cards: Vec<Card>,
}

impl Generated {
    /// The deck text: the title, every card, `.end` (for a deck without text cards,
    /// exactly `self.deck()?.to_string()`).
    pub fn text(&self) -> String {
        let mut out = format!("{}\n", self.title);
        for card in &self.cards {
            match card {
                Card::Item(item) => out.push_str(&item.to_string()),
                Card::Text(text) => {
                    out.push_str(text);
                    out.push('\n');
                }
            }
        }
        out.push_str(".end\n");
        out
    }

    /// The AST: items as built, text cards as the deck parser reads them. Errors name the
    /// card the parser refused.
    pub fn deck(&self) -> Result<Deck, String> {
        let texts: Vec<&str> = self
            .cards
            .iter()
            .filter_map(|c| match c {
                Card::Text(t) => Some(t.as_str()),
                Card::Item(_) => None,
            })
            .collect();
        let mut parsed = if texts.is_empty() {
            Vec::new()
        } else {
            let source = format!("generated cards\n{}\n.end\n", texts.join("\n"));
            crate::parse::parse_str(&source, "<generated>")
                .map_err(|e| format!("the generated B/F cards do not parse: {e}"))?
                .deck
                .items
        }
        .into_iter();
        let mut items = Vec::with_capacity(self.cards.len());
        for card in &self.cards {
            match card {
                Card::Item(item) => items.push((**item).clone()),
                Card::Text(text) => items.push(
                    parsed
                        .next()
                        .ok_or_else(|| format!("the generated card `{text}` did not parse"))?,
                ),
            }
        }
        Ok(Deck {
            title: self.title.clone(),
            items,
            files: Vec::new(),
        })
    }
}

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
/// order, for the linear stenosis model (see [`super::expansion::healthy_peak_flows`]), and
/// is empty for the Young–Tsai model.
pub fn build(opts: &ArterialOptions, healthy_peak_flows: &[f64]) -> Result<Generated, String> {
    let stenoses = place_stenoses(opts, healthy_peak_flows)?;
    let period = opts.period();
    let init = initial_state(opts.heart);
    let mut cards: Vec<Card> = heart_cards(opts, period, &init);
    for v in &VESSELS {
        cards.extend(vessel_cards(v, opts, &stenoses, period, &init)?);
    }
    cards.extend(bed_items(&init, "venous").into_iter().map(Card::from));
    cards.extend(return_items(&init).into_iter().map(Card::from));
    cards.extend(analysis_items(opts, period).into_iter().map(Card::from));
    let volume = elastance::circuit_volume(&cards);
    let mut all: Vec<Card> = header::header(opts, &stenoses, volume)
        .into_iter()
        .map(Card::from)
        .collect();
    all.extend(cards);
    Ok(Generated {
        title: "hemospice arterial tree: Mirzaee et al. Table 1, 135 RLC segments, closed loop"
            .to_string(),
        cards: all,
    })
}

/// `opts`' stenoses, checked and resolved, each with its healthy peak flow (see [`build`]).
pub(super) fn place_stenoses(
    opts: &ArterialOptions,
    healthy_peak_flows: &[f64],
) -> Result<Vec<PlacedStenosis>, String> {
    opts.validate()?;
    let resolved = resolve_all(&opts.stenoses)?;
    let flows_needed = match opts.stenosis_model {
        StenosisModel::Linear => resolved.len(),
        StenosisModel::YoungTsai => 0,
    };
    if flows_needed != healthy_peak_flows.len() {
        return Err(format!(
            "{flows_needed} stenoses need a healthy peak flow, but {} were given",
            healthy_peak_flows.len()
        ));
    }
    Ok(resolved
        .into_iter()
        .enumerate()
        .map(|(i, stenosis)| PlacedStenosis {
            stenosis,
            healthy_peak_flow: healthy_peak_flows.get(i).copied().unwrap_or(f64::NAN),
        })
        .collect())
}

/// The initial capacitor voltages of the deck for `heart`.
pub fn initial_state(heart: HeartKind) -> InitialState {
    match heart {
        HeartKind::Pwl => p::INITIAL_PWL,
        HeartKind::Elastance => p::INITIAL_ELASTANCE,
    }
}

fn section(title: &str) -> Item {
    comment(format!(" ==== {title} ===="))
}

fn heart_cards(opts: &ArterialOptions, period: f64, init: &InitialState) -> Vec<Card> {
    let kind = opts.valves;
    let mut cards: Vec<Card> = match opts.heart {
        HeartKind::Pwl => vec![
            section("heart: ventricles (PWL pressure sources) and valves").into(),
            comment(" Vlv feeds the aortic valve, Vlv_fill takes the mitral flow (same waveform)")
                .into(),
            heart::ventricle("lv", "lv", &LV_PRESSURE, period).into(),
            heart::ventricle("lv_fill", "lv_fill", &LV_PRESSURE, period).into(),
            heart::ventricle("rv", "rv", &RV_PRESSURE, period).into(),
            heart::ventricle("rv_fill", "rv_fill", &RV_PRESSURE, period).into(),
        ],
        HeartKind::Elastance => {
            let mut cards: Vec<Card> = vec![
                section("heart: time-varying elastance ventricles and valves").into(),
                comment(" normalised cycle time and double-Hill activation (both ventricles)")
                    .into(),
            ];
            cards.extend(elastance::activation_cards(period));
            for chamber in [&elastance::LEFT, &elastance::RIGHT] {
                cards.push(
                    comment(format!(
                        " {}: P = (Emin + (Emax-Emin)*act)*(V - V0); V = v({}_vol) ml",
                        chamber.name, chamber.name
                    ))
                    .into(),
                );
                cards.extend(elastance::chamber_cards(chamber));
            }
            cards
        }
    };
    cards.extend(
        [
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
                init.arterial,
            ),
        ]
        .into_iter()
        .map(Card::from),
    );
    cards
}

/// The cards of vessel `v`: its segments (with any stenosis of `stenoses`) and, when
/// `opts.wall_motion` says so, its wall-motion source.
pub(super) fn vessel_cards(
    v: &Vessel,
    opts: &ArterialOptions,
    stenoses: &[PlacedStenosis],
    period: f64,
    init: &InitialState,
) -> Result<Vec<Card>, String> {
    let healthy = segment_rlc(v, 1.0);
    let mut items: Vec<Card> = vec![
        section(&format!("{} ({})", v.key, v.name)).into(),
        comment(format!(
            " Table 1 row {}: n={} segments of {} cm, r={} cm",
            v.row, v.segments, v.segment_length_cm, v.radius_cm
        ))
        .into(),
        comment(format!(
            " per segment R={} L={} C={}",
            number(healthy.r),
            number(healthy.l),
            number(healthy.c)
        ))
        .into(),
    ];
    if let Some(r) = damping_resistance(v) {
        items.push(
            comment(format!(
                " damping: Rdamp_{}_<k> = sqrt(L/C) = {} in parallel with each L (see header)",
                v.key,
                number(r)
            ))
            .into(),
        );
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
        items.push(
            comment(format!(
                " wall motion: +{amplitude} mmHg peak, pulse-wave delay {:.4} s",
                delay
            ))
            .into(),
        );
        items.push(pwl_source(format!("Vwm_{}", v.key), &inlet, &input, &wave, Some(0.0)).into());
        input = inlet;
    }
    for k in 1..=v.segments {
        let names = segment_names(v.key, k);
        let stenosis = stenoses
            .iter()
            .find(|s| s.stenosis.key == v.key && s.stenosis.segment == k);
        let rlc = match stenosis {
            Some(s) => {
                let (rlc, cards) = stenosed_cards(v, s, opts, &input, &names.mid_node);
                items.extend(cards);
                rlc
            }
            None => {
                items.push(resistor(names.resistor, &input, &names.mid_node, healthy.r).into());
                healthy
            }
        };
        items.push(inductor(names.inductor, &names.mid_node, &names.out_node, rlc.l).into());
        if let Some(r) = damping_resistance(v) {
            items
                .push(resistor(damping_name(v.key, k), &names.mid_node, &names.out_node, r).into());
        }
        items.push(capacitor(names.capacitor, &names.out_node, "0", rlc.c, init.arterial).into());
        input = names.out_node;
    }
    Ok(items)
}

/// The cards of a stenosed segment from `input` to its mid node, and its R, L, C (R unused
/// by the Young–Tsai model, whose drop source replaces the resistor).
fn stenosed_cards(
    v: &Vessel,
    s: &PlacedStenosis,
    opts: &ArterialOptions,
    input: &str,
    mid: &str,
) -> (Rlc, Vec<Card>) {
    let k = s.stenosis.segment;
    let scale = radius_scale(s.stenosis.percent, opts.stenosis_mode);
    let mut cards: Vec<Card> = vec![comment(format!(
        " stenosis {}% ({:?} grading): radius x{}",
        s.stenosis.percent,
        opts.stenosis_mode,
        round_sig(scale, 6),
    ))
    .into()];
    match opts.stenosis_model {
        StenosisModel::Linear => {
            let narrowed = stenosed_rlc(v, scale, s.healthy_peak_flow);
            cards.push(
                comment(format!(
                    " R = Poiseuille {} + expansion loss {} (healthy peak flow {} ml/s)",
                    number(segment_rlc(v, scale).r),
                    number(narrowed.r_loss),
                    number(round_sig(s.healthy_peak_flow, 6))
                ))
                .into(),
            );
            let names = segment_names(v.key, k);
            cards.push(resistor(names.resistor, input, mid, narrowed.rlc.r).into());
            (narrowed.rlc, cards)
        }
        StenosisModel::YoungTsai => {
            let c = young_tsai::coefficients(v, scale);
            cards.push(
                comment(format!(
                    " Young-Tsai drop in place of R: dP = {}*Q + {}*|Q|*Q (Q = i({}))",
                    number(c.rv),
                    number(c.kt),
                    young_tsai::sensor_name(v.key, k)
                ))
                .into(),
            );
            cards.extend(young_tsai::cards(v.key, k, input, mid, c));
            (segment_rlc(v, scale), cards)
        }
    }
}

/// The 23 windkessel beds, their distal resistors ending at `venous`.
pub(super) fn bed_items(init: &InitialState, venous: &str) -> Vec<Item> {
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
            init.bed,
        ));
        items.push(resistor(format!("Rdist_{}", bed.name), &wk, venous, rd));
    }
    items
}

fn return_items(init: &InitialState) -> Vec<Item> {
    vec![
        section("venous return, right atrium"),
        capacitor("Cvenous".into(), "venous", "0", p::VENOUS_C, init.venous),
        resistor("Rvenous".into(), "venous", "ra", p::VENOUS_R),
        capacitor(
            "Cra".into(),
            "ra",
            "0",
            p::ATRIAL_COMPLIANCE,
            init.right_atrium,
        ),
        section("pulmonary circulation, left atrium"),
        capacitor("Cpa".into(), "pa", "0", p::PULM_ART_C, init.pulm_artery),
        resistor("Rpa".into(), "pa", "pa_m", p::PULM_ART_R),
        inductor("Lpa".into(), "pa_m", "pp", p::PULM_ART_L),
        capacitor(
            "Cpp".into(),
            "pp",
            "0",
            p::PULM_PERIPHERAL_C,
            init.pulm_peripheral,
        ),
        resistor("Rpp".into(), "pp", "pv", p::PULM_PERIPHERAL_R),
        capacitor("Cpv".into(), "pv", "0", p::PULM_VEIN_C, init.pulm_vein),
        resistor("Rpv".into(), "pv", "la", p::PULM_VEIN_R),
        capacitor(
            "Cla".into(),
            "la",
            "0",
            p::ATRIAL_COMPLIANCE,
            init.left_atrium,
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
    let option = |name: &str, x: f64| OptionEntry {
        name: name.into(),
        value: OptionValue::Number(Value::Number(x)),
    };
    let mut options = vec![option("reltol", 1e-4)];
    if opts.stenosis_model == StenosisModel::YoungTsai && !opts.stenoses.is_empty() {
        options.push(option("abstol", young_tsai::ABSTOL));
    }
    vec![
        section("models and analysis"),
        heart::valve_model(opts.valves),
        Item::Options(options, Span::default()),
        Item::Tran(tran_card(opts, period)),
    ]
}
