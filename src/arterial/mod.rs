//! The arterial-tree generator: Table 1 of Mirzaee et al. → typed AST ([`Deck`]) → (via
//! `Display`) a SPICE deck that runs unchanged in ngspice 39.3.
//!
//! Units: 1 V = 1 mmHg, 1 A = 1 ml/s, time in s (so Ω = mmHg·s/ml, F = ml/mmHg,
//! H = mmHg·s²/ml). Each of the 135 arterial segments is `R` then `L` in series from the
//! segment's input node to its output node `<key>_<k>` (via `<key>_<k>_m`), with a shunt `C`
//! from `<key>_<k>` to ground. Modules: [`data`] (Table 1, geometry, topology), [`lumped`]
//! (unit mapping, radius scaling), [`heart`] (ventricle PWL, valves), [`periphery`]
//! (windkessels, return path), [`wall_motion`], [`stenosis`], [`build`] (the deck) and
//! [`header`] (its provenance comment).

pub mod build;
mod cards;
pub mod data;
pub mod header;
pub mod heart;
pub mod lumped;
pub mod periphery;
pub mod stenosis;
pub mod wall_motion;

pub use heart::ValveKind;
pub use stenosis::{Stenosis, StenosisMode};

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
    /// Series wall-motion sources on the descending arteries.
    pub wall_motion: bool,
    pub stenoses: Vec<Stenosis>,
    pub stenosis_mode: StenosisMode,
}

impl Default for ArterialOptions {
    fn default() -> Self {
        ArterialOptions {
            cycles: 10,
            heart_rate_bpm: 75.0,
            valves: ValveKind::Shockley,
            wall_motion: true,
            stenoses: Vec::new(),
            stenosis_mode: StenosisMode::Diameter,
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

/// Build the arterial deck for `opts`; errors name the offending option.
pub fn build_deck(opts: &ArterialOptions) -> Result<Deck, String> {
    build::build(opts)
}

/// Element values and names of one arterial segment, for sweeps that edit an elaborated
/// circuit in place. Names are as written in the deck (elaboration lowercases them).
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentValues {
    pub resistor: String,
    pub inductor: String,
    pub capacitor: String,
    /// mmHg·s/ml
    pub r: f64,
    /// mmHg·s²/ml
    pub l: f64,
    /// ml/mmHg
    pub c: f64,
}

/// The R, L, C (and their element names) of segment `segment` (1-based) of vessel `key` at
/// `percent` stenosis graded by `mode`: exactly the values [`build_deck`] would emit.
pub fn stenosis_segment_values(
    key: &str,
    segment: usize,
    percent: f64,
    mode: StenosisMode,
) -> Result<SegmentValues, String> {
    let resolved = Stenosis {
        key: key.to_ascii_lowercase(),
        segment: Some(segment),
        percent,
    }
    .resolve()?;
    let vessel = data::vessel(resolved.key).ok_or_else(|| format!("unknown vessel '{key}'"))?;
    let rlc = lumped::segment_rlc(vessel, stenosis::radius_scale(percent, mode));
    let names = build::segment_names(vessel.key, resolved.segment);
    Ok(SegmentValues {
        resistor: names.resistor,
        inductor: names.inductor,
        capacitor: names.capacitor,
        r: rlc.r,
        l: rlc.l,
        c: rlc.c,
    })
}
