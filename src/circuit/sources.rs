//! Independent sources: a [`SourceSpec`] evaluated into the DC value and the transient
//! [`Waveform`] (built by the waveform constructors of `crate::device::source`, which own
//! the defaults and checks of PULSE/SIN/PWL arguments).
//!
//! `AC mag [phase]`: the small-signal excitation, phase in degrees (0 when not written).
//!
//! DC value, as ngspice 39.3 does (checked: `.op` on `V1 p 0 PULSE(3 5 …)` gives 3 V):
//! the `DC` value when written; otherwise the waveform's value at t = 0; otherwise 0, with a
//! warning.

use super::params::EvalError;
use super::TranSpec;
use crate::device::source::Waveform;
use crate::parse::ast::{SourceSpec, TranFunction, Value};

/// An evaluated source.
pub(crate) struct SourceValue {
    pub dc: f64,
    pub waveform: Option<Waveform>,
    /// Neither a DC value nor a waveform was written (DC 0 assumed).
    pub no_value: bool,
    pub ac: Option<super::AcValue>,
}

/// Evaluate a source; `what` names it in messages ("voltage source v1"), `eval` evaluates
/// values in the element's scope.
pub(crate) fn evaluate(
    spec: &SourceSpec,
    what: &str,
    eval: &dyn Fn(&Value) -> Result<f64, EvalError>,
    tran: Option<&TranSpec>,
) -> Result<SourceValue, String> {
    let value =
        |v: &Value, field: &str| eval(v).map_err(|e| e.describe(&format!("{field} of {what}")));
    let (tstep, tstop) = tran.map_or((0.0, 0.0), |t| (t.tstep, t.tstop));
    let waveform = match &spec.transient {
        None => None,
        Some(TranFunction::Pulse(args)) => {
            let args = args
                .iter()
                .map(|a| value(a, "a PULSE argument"))
                .collect::<Result<Vec<_>, _>>()?;
            Some(Waveform::pulse(&args, tstep, tstop).map_err(|e| format!("{what}: PULSE: {e}"))?)
        }
        Some(TranFunction::Sin(args)) => {
            let args = args
                .iter()
                .map(|a| value(a, "a SIN argument"))
                .collect::<Result<Vec<_>, _>>()?;
            Some(Waveform::sin(&args, tstep, tstop).map_err(|e| format!("{what}: SIN: {e}"))?)
        }
        Some(TranFunction::Pwl {
            points,
            repeat,
            delay,
        }) => {
            let points = points
                .iter()
                .map(|(t, v)| Ok((value(t, "a PWL time")?, value(v, "a PWL value")?)))
                .collect::<Result<Vec<_>, String>>()?;
            let repeat = repeat.as_ref().map(|r| value(r, "r=")).transpose()?;
            let delay = delay.as_ref().map(|d| value(d, "td=")).transpose()?;
            Some(Waveform::pwl(&points, repeat, delay).map_err(|e| format!("{what}: PWL: {e}"))?)
        }
    };
    let dc = match (&spec.dc, &waveform) {
        (Some(v), _) => value(v, "the DC value")?,
        (None, Some(w)) => w.value(0.0),
        (None, None) => 0.0,
    };
    let ac = match &spec.ac {
        None => None,
        Some(ac) => Some(super::AcValue {
            magnitude: value(&ac.magnitude, "the AC magnitude")?,
            phase_degrees: match &ac.phase {
                Some(p) => value(p, "the AC phase")?,
                None => 0.0,
            },
        }),
    };
    Ok(SourceValue {
        ac,
        dc,
        no_value: spec.dc.is_none() && waveform.is_none(),
        waveform,
    })
}
