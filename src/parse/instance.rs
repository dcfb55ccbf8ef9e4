//! Instance parameters of resistors and capacitors after their value, as ngspice 39 reads them
//! (`tc1=`, `tc2=`, `tc=`, `m=`, `ac=`, `temp=`, `dtemp=`, `noisy=`, `ic=` for C), and the
//! value forms around them: a resistor written with a model name (`r1 a b rmod [value]`).
//!
//! Semantics at the one temperature hemospice simulates, the nominal 27 °C:
//! - `tc1`, `tc2`, `tc`: R(T) = R·(1 + tc1·(T−Tnom) + tc2·(T−Tnom)²) is R at T = Tnom, so they
//!   change nothing (ngspice gives the same); so does `tce` (R·1.01^(tce·(T−Tnom)));
//! - `l`, `w`: the geometry of a resistor whose model computes R from `rsh`; with a value
//!   given they do not matter, without one the model is refused
//!   (`crate::circuit::resistor_model`);
//! - `m` (multiplicity, m devices in parallel): resistance R/m, capacitance C·m, folded into the
//!   value as an expression so it may itself be one;
//! - `ac` (a resistor's AC resistance) and `noisy` concern AC and noise analyses only: ignored;
//! - `temp` other than 27 and `dtemp` other than 0 are refused (another temperature is not
//!   simulated), as is either written as an expression.

use super::ast::{BinOp, Expr, UnaryOp, Value};
use super::cards::{Kind, Token};
use super::diag::Diag;
use super::element::Form;
use super::fields::{Fields, Unit};
use super::number;

/// The nominal temperature, °C (ngspice's TNOM default and the only one simulated here).
pub(crate) const NOMINAL_CELSIUS: f64 = 27.0;

/// Which element the parameters belong to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Family {
    Resistor,
    Capacitor,
}

/// The parameters that change what is simulated.
#[derive(Debug, Default)]
pub(super) struct Instance {
    pub multiplier: Option<Value>,
    pub ic: Option<Value>,
}

/// A resistor's value field: a value, or a model name (followed by a value or not). A model
/// name alone stands for the model's resistance; it is kept as a name, resolved against the
/// parameters and then the `R` models when the circuit is built.
pub(super) fn resistor_value(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<Value, Diag> {
    match f.peek() {
        Some(t)
            if t.kind == Kind::Word
                && !number::looks_numeric(t.text)
                && f.assign_ahead().is_none() =>
        {
            f.value_of(&t, Unit::Other)?;
            f.next();
            if f.value_ahead() {
                f.value(form.expected("a value"), Unit::Other)
            } else {
                Ok(Value::expr(Expr::Name(t.text.to_string())))
            }
        }
        _ => f.value(form.expected("a value"), Unit::Other),
    }
}

/// Refuse a value that reads node voltages or branch currents (`r={V(x)}`): ngspice makes a
/// behavioural resistor or capacitor of it, which hemospice does not have.
pub(super) fn constant_value(
    f: &Fields<'_, '_>,
    value: &Value,
    form: &Form<'_>,
    at: &Token<'_>,
) -> Result<(), Diag> {
    let Value::Expr(e) = value else {
        return Ok(());
    };
    let mut pending = vec![&**e];
    while let Some(e) = pending.pop() {
        match e {
            Expr::Voltage { .. } | Expr::Current { .. } => {
                return Err(f.error_at(
                    at,
                    format!(
                        "{} {}: a value that depends on node voltages or currents (a \
                         behavioural {}) is not supported",
                        form.noun, form.name, form.noun
                    ),
                ))
            }
            Expr::Number(_) | Expr::Name(_) => {}
            Expr::Unary(_, a) => pending.push(a),
            Expr::Binary(_, a, b) => pending.extend([&**a, &**b]),
            Expr::Ternary(c, a, b) => pending.extend([&**c, &**a, &**b]),
            Expr::Call { args, .. } => pending.extend(args.iter()),
        }
    }
    Ok(())
}

/// The `name=value` parameters after the value, up to the end of the card.
pub(super) fn parameters(
    f: &mut Fields<'_, '_>,
    form: &Form<'_>,
    family: Family,
) -> Result<Instance, Diag> {
    let mut instance = Instance::default();
    while let Some(key) = f.assign_ahead() {
        let lower = key.text.to_ascii_lowercase();
        let known = matches!(
            (lower.as_str(), family),
            ("tc1" | "tc2" | "tc" | "temp" | "dtemp" | "m" | "scale", _)
                | ("ac" | "noisy" | "tce" | "l" | "w", Family::Resistor)
                | ("ic", Family::Capacitor)
        );
        if !known {
            break;
        }
        f.next();
        f.next();
        let value = f.value(
            format_args!(
                "expected a value after '{}=' for {} {}",
                key.text, form.noun, form.name
            ),
            Unit::Other,
        )?;
        let twice = |f: &Fields<'_, '_>| {
            f.error_at(
                &key,
                format!(
                    "'{}=' given twice for {} {}",
                    key.text, form.noun, form.name
                ),
            )
        };
        match lower.as_str() {
            "m" if instance.multiplier.is_some() => return Err(twice(f)),
            "m" => instance.multiplier = Some(value),
            "ic" if instance.ic.is_some() => return Err(twice(f)),
            "ic" => instance.ic = Some(value),
            "temp" | "dtemp" => {
                let nominal = if lower == "temp" {
                    NOMINAL_CELSIUS
                } else {
                    0.0
                };
                if value != Value::Number(nominal) {
                    return Err(f.error_at(
                        &key,
                        format!(
                            "{}= of {} {}: a device temperature other than the nominal 27 °C \
                             is not supported",
                            key.text, form.noun, form.name
                        ),
                    ));
                }
            }
            "scale" if value != Value::Number(1.0) => {
                return Err(f.error_at(
                    &key,
                    format!(
                        "scale= of {} {} other than 1 is not supported",
                        form.noun, form.name
                    ),
                ))
            }
            _ => {}
        }
    }
    Ok(instance)
}

/// The value of `m` devices in parallel: `value / m` for a resistor, `value · m` for a
/// capacitor.
pub(super) fn multiplied(value: Value, multiplier: Option<Value>, family: Family) -> Value {
    let Some(m) = multiplier else {
        return value;
    };
    let op = match family {
        Family::Resistor => BinOp::Div,
        Family::Capacitor => BinOp::Mul,
    };
    // A literal in an expression is never negative (`-2` is a negation of 2).
    let expr = |v: Value| match v {
        Value::Number(x) if x < 0.0 => Expr::Unary(UnaryOp::Neg, Box::new(Expr::Number(-x))),
        Value::Number(x) => Expr::Number(x),
        Value::Expr(e) => *e,
    };
    Value::expr(Expr::Binary(op, Box::new(expr(value)), Box::new(expr(m))))
}
