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
        1 => "its time-varying source settles to a constant".to_string(),
        n => format!("its {n} time-varying sources settle to constants"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::circuit::elaborate::elaborate;
    use crate::parse::parse_str;

    fn circuit(sources: &str) -> Circuit {
        let text = format!("t\n{sources}R1 a 0 1k\nC1 a 0 1u\n.tran 1u 10m\n.end\n");
        let parsed = parse_str(&text, "t.cir").unwrap_or_else(|e| panic!("{e}"));
        elaborate(&parsed.deck).unwrap_or_else(|e| panic!("{e}")).0
    }

    #[test]
    fn boundaries_start_at_the_latest_onset() {
        let c = circuit("V1 a 0 PULSE(0 1 0.25m 1u 1u 0.1m 1m)\nI1 0 a SIN(0 1m 500 1.1m)\n");
        assert_eq!(
            drive(&c, 2e-3),
            Ok(Drive {
                first_boundary: 2e-3
            })
        );
        let c = circuit("V1 a 0 PWL(0 0 1m 1 2m 0 3m 1) r=1m td=0.5m\n");
        assert_eq!(
            drive(&c, 2e-3),
            Ok(Drive {
                first_boundary: 2e-3
            })
        );
        assert!(drive(&c, 4e-3).is_ok());
        let c = circuit("V1 a 0 PULSE(0 1 0 1u 1u 0.1m 1m)\nV2 b 0 PWL(0 0 3m 1)\nR2 b 0 1\n");
        assert_eq!(
            drive(&c, 1e-3),
            Ok(Drive {
                first_boundary: 3e-3
            })
        );
    }

    #[test]
    fn a_period_must_be_a_whole_number_of_each_source_period() {
        let c = circuit("V1 a 0 PULSE(0 1 0 1u 1u 0.1m 1m)\nI1 0 a SIN(0 1m 500)\n");
        assert!(drive(&c, 2e-3).is_ok());
        let e = drive(&c, 1e-3).unwrap_err();
        assert!(e.contains("i1") && e.contains("0.002"), "{e}");
        let e = drive(&c, 3e-3).unwrap_err();
        assert!(e.contains("not a whole number"), "{e}");
    }

    #[test]
    fn decks_without_a_repeating_source_are_refused() {
        let e = drive(&circuit("V1 a 0 1\n"), 1e-3).unwrap_err();
        assert!(
            e.contains("no periodic source") && e.contains("DC only"),
            "{e}"
        );
        let e = drive(&circuit("V1 a 0 PWL(0 0 1m 1)\n"), 1e-3).unwrap_err();
        assert!(e.contains("source settles to a constant"), "{e}");
        let e = drive(&circuit("V1 a 0 SIN(0 1 1k 0 10)\n"), 1e-3).unwrap_err();
        assert!(e.contains("never repeats"), "{e}");
    }
}
