//! The value part of independent sources (`V`, `I`), after the two nodes:
//! `[DC[=]] v`, then at most one of `PULSE(V1 V2 [TD TR TF PW PER NP])`,
//! `SIN(VO VA [FREQ TD THETA PHASE])` (or `SINE(…)`), `PWL(t1 v1 t2 v2 …) [r=t] [td=t]`.
//! Parentheses and commas are optional, `r=`/`td=` may sit inside or after the PWL's
//! parentheses, a PWL may be written in groups `PWL (t1 v1) (t2 v2)`, and every number may be
//! a `{…}` expression. `DC` with no value is DC 0 (`DC PWL(…)`, as in ngspice). SPICE2's
//! parenthesised parts (`0v (PULSE 0 1 …) (AC 1v)`) are read as the same parts unbracketed.
//! `AC[=] [mag [phase]]` (phase in degrees; a bare `AC` is a magnitude of 1) may stand anywhere
//! among them; `DISTOF1`/`DISTOF2 …` are accepted and ignored with a warning (there is no
//! distortion analysis).

use super::ast::{AcSource, SourceSpec, TranFunction, Value};
use super::cards::{Kind, Token};
use super::diag::Diag;
use super::fields::{Fields, Unit};
use super::number;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Function {
    Pulse,
    Sin,
    Pwl,
}

impl Function {
    fn of(token: &Token<'_>) -> Option<Self> {
        [
            ("pulse", Self::Pulse),
            ("sin", Self::Sin),
            ("sine", Self::Sin),
            ("pwl", Self::Pwl),
        ]
        .into_iter()
        .find(|(k, _)| token.is_keyword(k))
        .map(|(_, f)| f)
    }

    fn label(self) -> &'static str {
        match self {
            Self::Pulse => "PULSE",
            Self::Sin => "SIN",
            Self::Pwl => "PWL",
        }
    }
}

const UNSUPPORTED: [&str; 7] = ["exp", "sffm", "am", "trnoise", "trrandom", "ext", "file"];

/// Parse what follows a source's nodes; `noun` and `name` ("voltage source", "V1") are for
/// messages.
pub(crate) fn parse(f: &mut Fields<'_, '_>, noun: &str, name: &str) -> Result<SourceSpec, Diag> {
    let who = format!("{noun} {name}");
    let mut spec = SourceSpec::default();
    let mut distof_warned = false;
    // SPICE2 writes each part in parentheses: `0v (PULSE 0 1 …) (AC 1)`.
    let mut brackets = Vec::new();
    loop {
        f.skip_commas();
        let Some(t) = f.peek() else {
            return match brackets.pop() {
                Some(open) => Err(f.error_at(&open, format!("unclosed '(' in {who}"))),
                None => Ok(spec),
            };
        };
        if t.is_punct('(') && f.peek_at(1).is_some_and(|k| k.is_word()) {
            f.next();
            brackets.push(t);
        } else if t.is_punct(')') && brackets.pop().is_some() {
            f.next();
        } else if t.is_keyword("dc") {
            f.next();
            f.eat_punct('=');
            if spec.dc.is_some() {
                return Err(f.error_at(&t, format!("DC value given twice for {who}")));
            }
            // `DC PWL(…)`: a DC keyword without a value is DC 0 in ngspice.
            spec.dc = Some(if f.value_ahead() {
                f.value("expected a value after DC", Unit::Other)?
            } else {
                Value::Number(0.0)
            });
        } else if ["ac", "distof1", "distof2"].iter().any(|k| t.is_keyword(k)) {
            f.next();
            f.eat_punct('=');
            if t.is_keyword("ac") {
                if spec.ac.is_some() {
                    return Err(f.error_at(&t, format!("AC value given twice for {who}")));
                }
                f.skip_commas();
                let magnitude = match f.value_ahead() {
                    true => f.value("expected an AC magnitude", Unit::Other)?,
                    // ngspice: `AC` alone is a magnitude of 1.
                    false => Value::Number(1.0),
                };
                f.skip_commas();
                let phase = match f.value_ahead() {
                    true => Some(f.value("expected an AC phase (degrees)", Unit::Other)?),
                    false => None,
                };
                spec.ac = Some(Box::new(AcSource { magnitude, phase }));
                continue;
            }
            for _ in 0..2 {
                f.skip_commas();
                if f.value_ahead() {
                    f.value("expected a DISTOF value", Unit::Other)?;
                }
            }
            if !distof_warned {
                f.warn(
                    &t,
                    format!(
                        "{} specification of {name} ignored (distortion analysis is not \
                         supported)",
                        t.text.to_ascii_uppercase()
                    ),
                );
                distof_warned = true;
            }
        } else if t.is_keyword("portnum") {
            return Err(f.error_at(
                &t,
                format!("{who}: an S-parameter port (portnum) is not supported"),
            ));
        } else if let Some(function) = Function::of(&t) {
            if spec.transient.is_some() {
                return Err(f.error_at(&t, format!("{who} has more than one transient function")));
            }
            f.next();
            spec.transient = Some(transient(f, function, &t, &who)?);
        } else if UNSUPPORTED.iter().any(|k| t.is_keyword(k)) {
            return Err(f.error_at(
                &t,
                format!(
                    "source function {} of {who} is not supported (supported: DC, PULSE, SIN, \
                     PWL)",
                    t.text.to_ascii_uppercase()
                ),
            ));
        } else if let Some(key) = f
            .assign_ahead()
            .filter(|k| k.is_keyword("r") || k.is_keyword("td"))
        {
            let Some(TranFunction::Pwl { repeat, delay, .. }) = spec.transient.as_mut() else {
                return Err(f.error_at(
                    &key,
                    format!("'{}=' applies to a PWL waveform only ({who})", key.text),
                ));
            };
            pwl_option(f, &key, repeat, delay, &who)?;
        } else if f.value_ahead() && spec.dc.is_none() && spec.transient.is_none() {
            spec.dc = Some(f.value("expected a value", Unit::Other)?);
        } else if let Some(key) = f.assign_ahead() {
            return Err(f.error_at(&key, format!("unknown parameter '{}' for {who}", key.text)));
        } else {
            return Err(f.error_at(
                &t,
                format!(
                    "extra field '{}' in {who} (expected [[DC] v] [PULSE(…)|SIN(…)|PWL(…)])",
                    t.display()
                ),
            ));
        }
    }
}

/// `r=` or `td=` after (or inside) a PWL: consumes `key = value`.
fn pwl_option(
    f: &mut Fields<'_, '_>,
    key: &Token<'_>,
    repeat: &mut Option<Value>,
    delay: &mut Option<Value>,
    who: &str,
) -> Result<(), Diag> {
    let slot = if key.is_keyword("r") { repeat } else { delay };
    if slot.is_some() {
        return Err(f.error_at(key, format!("'{}=' given twice for {who}", key.text)));
    }
    f.next();
    f.next();
    *slot = Some(f.value(
        format_args!("expected a time after '{}=' for {who}", key.text),
        Unit::Other,
    )?);
    Ok(())
}

fn transient(
    f: &mut Fields<'_, '_>,
    function: Function,
    head: &Token<'_>,
    who: &str,
) -> Result<TranFunction, Diag> {
    let label = function.label();
    let mut values = Vec::new();
    let (mut repeat, mut delay) = (None, None);
    // `PWL (t1 v1) (t2 v2) …`: a PWL may go on in further groups of values.
    let mut groups = 0;
    while let Some(open) = f.peek().filter(|t| t.is_punct('(')) {
        let more_pairs = function == Function::Pwl
            && f.peek_at(1)
                .is_some_and(|t| t.kind != Kind::Word || number::looks_numeric(t.text));
        if groups > 0 && !more_pairs {
            break;
        }
        groups += 1;
        f.next();
        loop {
            f.skip_commas();
            let Some(t) = f.peek() else {
                return Err(f.error_at(&open, format!("unclosed '(' in {label} of {who}")));
            };
            if t.is_punct(')') {
                f.next();
                break;
            }
            let option = f
                .assign_ahead()
                .filter(|k| k.is_keyword("r") || k.is_keyword("td"));
            match option {
                Some(key) if function == Function::Pwl => {
                    pwl_option(f, &key, &mut repeat, &mut delay, who)?
                }
                _ => values.push(f.value(
                    format_args!("expected a value in {label}(…) of {who}"),
                    Unit::Other,
                )?),
            }
        }
    }
    if groups == 0 {
        loop {
            f.skip_commas();
            if !f.value_ahead() {
                break;
            }
            values.push(f.value("expected a value", Unit::Other)?);
        }
    }
    let count = values.len();
    let bad_count = |message: String| Err(f.error_at(head, format!("{message} ({who})")));
    match function {
        Function::Pulse if !(2..=8).contains(&count) => bad_count(format!(
            "PULSE takes 2 to 8 values (V1 V2 [TD TR TF PW PER NP]), got {count}"
        )),
        Function::Sin if !(2..=6).contains(&count) => bad_count(format!(
            "SIN takes 2 to 6 values (VO VA [FREQ TD THETA PHASE]), got {count}"
        )),
        Function::Pwl if count == 0 => bad_count("PWL needs at least one time value pair".into()),
        Function::Pwl if count % 2 == 1 => bad_count(format!(
            "PWL needs an even number of values (time value pairs), got {count}"
        )),
        Function::Pulse => Ok(TranFunction::Pulse(values)),
        Function::Sin => Ok(TranFunction::Sin(values)),
        Function::Pwl => {
            let mut it = values.into_iter();
            let mut points = Vec::with_capacity(count / 2);
            while let (Some(t), Some(v)) = (it.next(), it.next()) {
                points.push((t, v));
            }
            Ok(TranFunction::Pwl {
                points,
                repeat,
                delay,
            })
        }
    }
}
