//! The analyses a deck asks for, evaluated: `.ac` (its frequencies), `.dc` (its sweeps,
//! each a list of values), `.op`, `.tran`, in the order ngspice 39.3 runs them — all `.ac`
//! cards, then `.dc`, then `.op`, then the transient, the cards of one kind last first
//! (measured: a deck with `.tran`, `.ac`, `.op`, `.dc` in that order writes AC, DC,
//! operating point and transient plots in that order; two `.ac` cards, or two `.dc`, are
//! run the second first). Their `.meas` cards are [`crate::meas`]'s.
//!
//! Frequencies and sweep values are generated as ngspice generates them (`acan.c`,
//! `dctrcurv.c`): a decade sweep multiplies `fstart` by `(fstop/fstart)^(1/M)`, `M =
//! floor(N·log10(fstop/fstart))` (so it ends on `fstop` when the span is not a whole number
//! of decades; `10^(1/N)` when it is), an octave sweep by `2^(1/N)`, while the frequency
//! stays below `fstop` plus a tolerance of `RELTOL` times a step; a
//! linear one adds `(fstop − fstart)/(N − 1)`; a `.dc` sweep adds `step` to `start` while
//! it has not passed `stop` (by more than a thousandth of a step).
//!
//! A `.dc param NAME` sweep elaborates the deck once per value of the parameter (the
//! `.param` assignment replaced by the value), so every element value that depends on it
//! follows; a `.dc R1 …` sweep sets the resistor's value in a copy of the circuit per value; a `.dc temp` sweep is refused (devices are modelled at the nominal 27 °C only).

use super::Circuit;
use crate::parse::ast::{AcCard, AcSpacing, DcCard, DcTarget, Deck, Item, Span, Value};

/// One analysis, ready to run.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    Ac(AcSpec),
    Dc(DcSpec),
    Op,
    Tran,
}

impl Analysis {
    /// The name the rawfile and `.meas` use for it.
    pub fn kind(&self) -> &'static str {
        match self {
            Analysis::Ac(_) => "ac",
            Analysis::Dc(_) => "dc",
            Analysis::Op => "op",
            Analysis::Tran => "tran",
        }
    }
}

/// `.ac`: the frequencies, Hz, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct AcSpec {
    pub frequencies: Vec<f64>,
    /// Where the card is, for messages.
    pub location: String,
}

/// What a `.dc` sweep varies.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepTarget {
    /// Index into `Circuit::vsources`.
    Vsource(usize),
    /// Index into `Circuit::isources`.
    Isource(usize),
    /// A `.param`: its values are in the circuits of [`DcSpec::variants`].
    Param(String),
    /// A resistor's value (index into `Circuit::resistors`), as in the circuits of
    /// [`DcSpec::variants`].
    Resistor(usize),
}

impl SweepTarget {
    /// Whether each value is a circuit of its own ([`DcSpec::variants`]) rather than a
    /// source value set on one circuit.
    pub fn makes_variants(&self) -> bool {
        matches!(self, SweepTarget::Param(_) | SweepTarget::Resistor(_))
    }
}

/// One sweep of a `.dc` card.
#[derive(Debug, Clone, PartialEq)]
pub struct DcSweep {
    pub target: SweepTarget,
    pub values: Vec<f64>,
}

/// `.dc`: one or two sweeps, the first varying fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct DcSpec {
    pub sweeps: Vec<DcSweep>,
    /// With a parameter or resistor sweep: the circuit at each of its values (at each pair
    /// of values, the first sweep's fastest, when both sweeps are of that kind).
    pub variants: Vec<Circuit>,
    pub location: String,
}

impl DcSpec {
    /// The circuit of the point whose sweep indices are `indices` (first sweep first).
    pub fn circuit_at<'c>(&'c self, base: &'c Circuit, indices: &[usize]) -> &'c Circuit {
        let mut variant = 0;
        let mut stride = 1;
        for (sweep, &i) in self.sweeps.iter().zip(indices) {
            if sweep.target.makes_variants() {
                variant += i * stride;
                stride *= sweep.values.len();
            }
        }
        self.variants.get(variant).unwrap_or(base)
    }

    /// Number of points.
    pub fn points(&self) -> usize {
        self.sweeps.iter().map(|s| s.values.len()).product()
    }
}

/// At most this many frequencies or sweep points: a typo such as `.ac dec 1e9 1 1e9` is an
/// error, not an allocation of gigabytes.
pub const MAX_POINTS: usize = 10_000_000;

/// At most this many parameter values in a `.dc param` sweep (each one is an elaboration
/// of the whole deck).
pub const MAX_PARAM_VALUES: usize = 10_000;

/// The frequencies of an `.ac` card (see the module doc).
pub fn frequencies(
    spacing: AcSpacing,
    points: f64,
    fstart: f64,
    fstop: f64,
    reltol: f64,
) -> Result<Vec<f64>, String> {
    if !(points >= 1.0 && points.fract() == 0.0) {
        return Err(format!(
            "the number of points of .ac must be a positive integer, got {points}"
        ));
    }
    if !(fstart > 0.0 && fstop >= fstart && fstop.is_finite()) {
        return Err(format!(
            ".ac needs 0 < fstart <= fstop, got fstart = {fstart}, fstop = {fstop}"
        ));
    }
    let too_many = || format!(".ac asks for more than {MAX_POINTS} frequencies");
    let mut out = Vec::new();
    match spacing {
        AcSpacing::Dec | AcSpacing::Oct => {
            let base: f64 = if spacing == AcSpacing::Dec { 10.0 } else { 2.0 };
            if (fstop / fstart).log(base) * points > MAX_POINTS as f64 {
                return Err(too_many());
            }
            let ratio = match spacing {
                AcSpacing::Dec => {
                    let steps = ((fstop / fstart).log10().abs() * points).floor();
                    if steps == 0.0 {
                        return Ok(vec![fstart]);
                    }
                    ((fstop / fstart).ln() / steps).exp()
                }
                _ => (base.ln() / points).exp(),
            };
            let tolerance = ratio * fstop * reltol;
            let mut f = fstart;
            while f <= fstop + tolerance {
                out.push(f);
                f *= ratio;
            }
        }
        AcSpacing::Lin => {
            if points > MAX_POINTS as f64 {
                return Err(too_many());
            }
            let n = points as usize;
            let step = if n > 1 {
                (fstop - fstart) / (n - 1) as f64
            } else {
                0.0
            };
            let mut f = fstart;
            for _ in 0..n {
                out.push(f);
                f += step;
            }
        }
    }
    Ok(out)
}

/// The values of one `.dc` sweep (see the module doc).
pub fn sweep_values(start: f64, stop: f64, step: f64) -> Result<Vec<f64>, String> {
    if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
        return Err("sweep values must be finite".into());
    }
    if step == 0.0 {
        return Ok(vec![start]);
    }
    let count = (stop - start) / step;
    if count < -1e-3 {
        return Err(format!(
            "the step {step} leads away from stop {stop} (start {start}): give it the sign \
             of stop - start"
        ));
    }
    if count > MAX_POINTS as f64 {
        return Err(format!("the sweep has more than {MAX_POINTS} points"));
    }
    let mut out = Vec::new();
    let mut v = start;
    while (v - stop) * step.signum() <= 1e-3 * step.abs() {
        out.push(v);
        v += step;
    }
    Ok(out)
}

/// What elaborating the analysis cards needs of the rest of elaboration.
pub(crate) struct Env<'a> {
    pub deck: &'a Deck,
    pub circuit: &'a Circuit,
    pub eval: &'a dyn Fn(&Value) -> Result<f64, String>,
    /// Elaborate a variant of the deck (a `.dc param` value).
    pub elaborate: &'a dyn Fn(&Deck) -> Result<Circuit, crate::error::ElabError>,
}

/// A message at a card.
pub(crate) type CardError = (Span, String);

/// Every analysis of the deck, in ngspice's order.
pub(crate) fn analyses(env: &Env) -> Result<Vec<Analysis>, CardError> {
    let mut ac = Vec::new();
    let mut dc = Vec::new();
    let mut op = false;
    for item in &env.deck.items {
        match item {
            Item::Ac(card) => ac.push(Analysis::Ac(ac_spec(env, card)?)),
            Item::Dc(card) => dc.push(Analysis::Dc(dc_spec(env, card)?)),
            Item::Op(_) => op = true,
            _ => {}
        }
    }
    let mut all: Vec<Analysis> = ac.into_iter().rev().collect();
    all.extend(dc.into_iter().rev());
    if op {
        all.push(Analysis::Op);
    }
    if env.circuit.tran.is_some() {
        all.push(Analysis::Tran);
    }
    Ok(all)
}

fn ac_spec(env: &Env, card: &AcCard) -> Result<AcSpec, CardError> {
    let at = |m: String| (card.span, m);
    let value = |v: &Value, what: &str| (env.eval)(v).map_err(|e| at(format!("{what}: {e}")));
    let points = value(&card.points, "the number of points of .ac")?;
    let fstart = value(&card.fstart, "fstart of .ac")?;
    let fstop = value(&card.fstop, "fstop of .ac")?;
    let c = env.circuit;
    let excited = (c.vsources.iter().chain(&c.isources)).any(|s| s.ac.is_some());
    if !excited {
        return Err(at(
            ".ac: no source has an AC value (give one, e.g. `V1 in 0 DC 0 AC 1`)".into(),
        ));
    }
    let frequencies =
        frequencies(card.spacing, points, fstart, fstop, c.options.reltol).map_err(at)?;
    Ok(AcSpec {
        frequencies,
        location: env.deck.location(card.span),
    })
}

fn dc_spec(env: &Env, card: &DcCard) -> Result<DcSpec, CardError> {
    let at = |m: String| (card.span, m);
    let mut sweeps = Vec::new();
    let mut points: f64 = 1.0;
    for s in &card.sweeps {
        let value = |v: &Value, what: &str| (env.eval)(v).map_err(|e| at(format!("{what}: {e}")));
        let values = sweep_values(
            value(&s.start, "the start of .dc")?,
            value(&s.stop, "the stop of .dc")?,
            value(&s.step, "the step of .dc")?,
        )
        .map_err(|e| at(format!(".dc: {e}")))?;
        points *= values.len() as f64;
        let c = env.circuit;
        let target = match &s.target {
            DcTarget::Temp => {
                return Err(at(
                    ".dc temp: temperature sweeps are not supported (devices are \
                     modelled at the nominal 27 °C only); sweep a source or a .param"
                        .into(),
                ))
            }
            DcTarget::Param(name) => {
                if !top_level_param(env.deck, name) {
                    return Err(at(format!(
                        ".dc param {name}: the deck has no top-level `.param {name}=…`"
                    )));
                }
                SweepTarget::Param(name.clone())
            }
            DcTarget::Source(name) => {
                let lower = name.to_ascii_lowercase();
                if let Some(k) = c.vsources.iter().position(|v| v.name == lower) {
                    SweepTarget::Vsource(k)
                } else if let Some(k) = c.isources.iter().position(|v| v.name == lower) {
                    SweepTarget::Isource(k)
                } else if let Some(k) = c.resistors.iter().position(|r| r.name == lower) {
                    if values.contains(&0.0) {
                        return Err(at(format!(".dc {name}: a resistance of 0 is not allowed")));
                    }
                    SweepTarget::Resistor(k)
                } else {
                    return Err(at(format!(
                        ".dc {name}: no such voltage source, current source or resistor \
                         (write `.dc param NAME …` to sweep a .param)"
                    )));
                }
            }
        };
        sweeps.push(DcSweep { target, values });
    }
    if points > MAX_POINTS as f64 {
        return Err(at(format!(".dc has more than {MAX_POINTS} points")));
    }
    let varying: Vec<&DcSweep> = sweeps
        .iter()
        .filter(|s| s.target.makes_variants())
        .collect();
    let combinations: usize = varying.iter().map(|s| s.values.len()).product();
    if !varying.is_empty() && combinations > MAX_PARAM_VALUES {
        return Err(at(format!(
            ".dc sweeps more than {MAX_PARAM_VALUES} parameter or resistor values"
        )));
    }
    let mut variants = Vec::new();
    if !varying.is_empty() {
        let base = without_analyses(env.deck);
        let has_param = varying
            .iter()
            .any(|s| matches!(s.target, SweepTarget::Param(_)));
        // Without a parameter every variant is this circuit with its resistors changed.
        let unchanged = match has_param {
            true => None,
            false => Some((env.elaborate)(&base).map_err(|e| at(e.message))?),
        };
        for k in 0..combinations {
            let mut rest = k;
            let mut deck = base.clone();
            let mut resistances = Vec::new();
            for sweep in &varying {
                let value = sweep.values[rest % sweep.values.len()];
                rest /= sweep.values.len();
                match &sweep.target {
                    SweepTarget::Param(name) => set_param(&mut deck, name, value),
                    SweepTarget::Resistor(r) => resistances.push((*r, value)),
                    _ => {}
                }
            }
            let mut circuit = match &unchanged {
                Some(circuit) => circuit.clone(),
                None => (env.elaborate)(&deck).map_err(|e| {
                    at(format!(
                        ".dc param: the deck does not elaborate at this value: {}",
                        e.message
                    ))
                })?,
            };
            for (r, value) in resistances {
                if let Some(resistor) = circuit.resistors.get_mut(r) {
                    resistor.resistance = value;
                }
            }
            variants.push(circuit);
        }
    }
    Ok(DcSpec {
        sweeps,
        variants,
        location: env.deck.location(card.span),
    })
}

fn top_level_param(deck: &Deck, name: &str) -> bool {
    deck.items.iter().any(|i| match i {
        Item::Param(list, _) => list.iter().any(|a| a.name.eq_ignore_ascii_case(name)),
        _ => false,
    })
}

/// The deck without its `.dc`, `.ac` and `.meas` cards (a variant runs none of them).
fn without_analyses(deck: &Deck) -> Deck {
    let mut d = deck.clone();
    d.items
        .retain(|i| !matches!(i, Item::Dc(_) | Item::Ac(_) | Item::Meas(_)));
    d
}

fn set_param(deck: &mut Deck, name: &str, value: f64) {
    for item in &mut deck.items {
        if let Item::Param(list, _) = item {
            for a in list
                .iter_mut()
                .filter(|a| a.name.eq_ignore_ascii_case(name))
            {
                a.value = Value::Number(value);
            }
        }
    }
}

/// A `.meas` card checked by [`crate::meas::elaborate`]; re-exported for the circuit.
pub use crate::meas::Measure;

/// Every `.meas` card of the deck, checked; the vectors they read are added to a `.save`
/// list (as ngspice saves them), so the analyses write them.
pub(crate) fn measures(
    deck: &Deck,
    names: &crate::meas::Names,
    saves: &mut Vec<String>,
) -> Result<Vec<Measure>, CardError> {
    let mut out: Vec<Measure> = Vec::new();
    let mut earlier: Vec<String> = Vec::new();
    for item in &deck.items {
        let Item::Meas(card) = item else {
            continue;
        };
        let m = crate::meas::elaborate(card, names, &earlier, deck.location(card.span))?;
        if !saves.is_empty() {
            for v in m.vectors() {
                if !saves.contains(&v) {
                    saves.push(v);
                }
            }
        }
        earlier.push(m.name.clone());
        out.push(m);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decade_sweep_over_a_fractional_span_ends_on_fstop() {
        // 0.1 to 25 Hz is 2.398 decades: floor(50 · 2.398) = 119 equal steps, as ngspice
        // 39.3 writes them (120 frequencies, the last 25 Hz).
        let f = frequencies(AcSpacing::Dec, 50.0, 0.1, 25.0, 1e-3).unwrap_or_default();
        assert_eq!(f.len(), 120);
        assert!((f[119] / 25.0 - 1.0).abs() < 1e-12, "{}", f[119]);
        let ratio = (250f64.ln() / 119.0).exp();
        assert!(f
            .windows(2)
            .all(|w| (w[1] / w[0] / ratio - 1.0).abs() < 1e-12));
        // A whole number of decades keeps 10^(1/N).
        let g = frequencies(AcSpacing::Dec, 10.0, 1.0, 1e3, 1e-3).unwrap_or_default();
        assert_eq!(g.len(), 31);
        assert!((g[1] / 10f64.powf(0.1) - 1.0).abs() < 1e-12);
        // A span shorter than one step is the start frequency alone.
        assert_eq!(
            frequencies(AcSpacing::Dec, 10.0, 1.0, 1.1, 1e-3),
            Ok(vec![1.0])
        );
    }
}
