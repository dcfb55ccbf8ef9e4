//! The periodic problem a deck poses: every independent source must repeat with a period
//! that divides the requested one, from some time on (its onset: a PULSE's TD, a SIN's TD, a
//! repeating PWL's `td + r`); a source that settles to a constant (DC, a PWL without `r=`, a
//! PULSE with NP pulses) repeats with any period once it has settled. The period map is taken
//! over `[k·T, (k+1)·T]`, k·T at or after the latest onset, so that period boundaries are
//! multiples of T from t = 0, where [`crate::metrics`] puts its cycles.

use crate::circuit::Circuit;
use crate::device::source::{Repetition, Waveform};

/// Relative slack with which a period must be a whole multiple of a source's.
const MULTIPLE_RELTOL: f64 = 1e-9;

/// What the sources allow: the first period boundary at which the period map is the same
/// map every period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// The first multiple of the period at or after every source's onset.
    pub first_boundary: f64,
}

/// Check the deck's sources against `period` (positive, finite): an error message naming
/// the source when one does not repeat with it, or when none repeats at all.
pub fn drive(circuit: &Circuit, period: f64) -> Result<Drive, String> {
    let sources = (circuit.vsources.iter().map(|s| (&s.name, &s.waveform)))
        .chain(circuit.isources.iter().map(|s| (&s.name, &s.waveform)));
    let mut onset: f64 = 0.0;
    let mut periodic = 0;
    for (name, waveform) in sources {
        let Some(waveform) = waveform else { continue };
        match waveform.repetition() {
            Repetition::Aperiodic => {
                return Err(format!(
                    "--periodic: source {name} never repeats (a damped SIN)"
                ))
            }
            Repetition::Periodic { period: None, from } => onset = onset.max(from),
            Repetition::Periodic {
                period: Some(own),
                from,
            } => {
                if !is_multiple(period, own) {
                    return Err(format!(
                        "--periodic {period}: not a whole number of periods of {name} \
                         ({own} s; use {own} or a multiple of it)"
                    ));
                }
                onset = onset.max(from);
                periodic += 1;
            }
        }
    }
    if periodic == 0 {
        return Err(format!(
            "--periodic: the deck has no periodic source (a PULSE, an undamped SIN or a PWL \
             with r=): {}",
            described(circuit)
        ));
    }
    let boundaries = (onset / period * (1.0 - MULTIPLE_RELTOL)).ceil();
    Ok(Drive {
        first_boundary: boundaries * period,
    })
}

/// Whether `period` is a whole number (at least one) of `own`.
fn is_multiple(period: f64, own: f64) -> bool {
    let ratio = period / own;
    let whole = ratio.round();
    whole >= 1.0 && (ratio - whole).abs() <= MULTIPLE_RELTOL * ratio
}

/// What the deck's sources are instead, for the error message.
fn described(circuit: &Circuit) -> String {
    let waveforms = (circuit.vsources.iter().map(|s| &s.waveform))
        .chain(circuit.isources.iter().map(|s| &s.waveform))
        .flatten()
        .filter(|w| !matches!(w, Waveform::Dc(_)))
        .count();
    match waveforms {
        0 => "its sources are DC only".to_string(),
        n => format!("its {n} time-varying sources settle to constants"),
    }
}
