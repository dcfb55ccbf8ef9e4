//! Element cards, chosen by the first letter of the name (case-insensitive):
//! `R n+ n- [model] value` (or `r=value`), `C n+ n- value [ic=v]` (their instance parameters:
//! [`super::instance`]), `L n+ n- value [ic=i]`,
//! `D n+ n- model [area] [off] [ic=v]`, `A [%d(]n+ n-[)] model` (XSPICE code model),
//! `V`/`I n+ n- …` (see [`super::source`]), `X nodes… subckt [params:] [p=v …]`, and the
//! dependent sources `B`, `E`, `F`, `G`, `H` (see [`super::controlled`]).
//! Names and nodes are kept as written; nothing is evaluated here.

use super::ast::{ControlledOutput, Element, ElementKind, ParamAssign};
use super::cards::{Card, Kind};
use super::controlled;
use super::diag::Diag;
use super::fields::{Fields, Unit, Warnings};
use super::instance::{self, Family};
use super::source;

const SUPPORTED: &str = "supported elements are R (resistor), C (capacitor), L (inductor), \
                         D (diode), A (XSPICE code model), V and I (sources), B (behavioural \
                         source), E, F, G, H (controlled sources), X (subcircuit call)";

/// How an element is written, for messages: "resistor R1 (R n+ n- value)".
pub(super) struct Form<'n> {
    pub noun: &'static str,
    pub name: &'n str,
    pub usage: &'static str,
}

/// "expected THING for resistor R1 (R n+ n- value)", formatted only when displayed (on the
/// error path).
pub(super) struct Expected<'f, 'n> {
    form: &'f Form<'n>,
    thing: &'static str,
}

impl std::fmt::Display for Expected<'_, '_> {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Form { noun, name, usage } = self.form;
        write!(out, "expected {} for {noun} {name} ({usage})", self.thing)
    }
}

impl<'n> Form<'n> {
    pub(super) fn expected(&self, thing: &'static str) -> Expected<'_, 'n> {
        Expected { form: self, thing }
    }

    fn after(&self, last: &str) -> String {
        format!("{} {} {last}", self.noun, self.name)
    }
}

/// Parse an element card (its first field is a word: the element name).
pub(crate) fn parse(card: &Card<'_>, warnings: &mut Warnings) -> Result<Element, Diag> {
    let mut f = Fields::new(card, warnings);
    let name_token = f.word("expected an element name")?;
    let name = name_token.text;
    let letter = name.chars().next().unwrap_or(' ').to_ascii_uppercase();
    let form = |noun, usage| Form { noun, name, usage };
    let kind = match letter {
        'R' => resistor_or_capacitor(
            &mut f,
            &form("resistor", "R n+ n- [model] value [m=n] [tc1=…]"),
            Family::Resistor,
        )?,
        'C' => resistor_or_capacitor(
            &mut f,
            &form("capacitor", "C n+ n- value [ic=v] [m=n]"),
            Family::Capacitor,
        )?,
        'L' => inductor(&mut f, &form("inductor", "L n+ n- value [ic=i]"))?,
        'D' => diode(&mut f, &form("diode", "D n+ n- model [area] [off] [ic=v]"))?,
        'A' => code_model(&mut f, &form("code model", "A n+ n- model"))?,
        'V' | 'I' => {
            let (noun, usage) = if letter == 'V' {
                (
                    "voltage source",
                    "V n+ n- [[DC] v] [PULSE(…)|SIN(…)|PWL(…)]",
                )
            } else {
                (
                    "current source",
                    "I n+ n- [[DC] v] [PULSE(…)|SIN(…)|PWL(…)]",
                )
            };
            let nodes = two_nodes(&mut f, &form(noun, usage))?;
            let source = source::parse(&mut f, noun, name)?;
            if letter == 'V' {
                ElementKind::VSource {
                    nodes,
                    source: Box::new(source),
                }
            } else {
                ElementKind::ISource {
                    nodes,
                    source: Box::new(source),
                }
            }
        }
        'X' => subckt_call(&mut f, &form("subcircuit call", "X nodes… subckt [p=v …]"))?,
        'B' => controlled::behavioural(
            &mut f,
            &form("behavioural source", "B n+ n- V=expr | B n+ n- I=expr"),
        )?,
        'E' => controlled::voltage_controlled(
            &mut f,
            &form(
                "voltage-controlled voltage source",
                "E n+ n- nc+ nc- gain | E n+ n- VALUE={expr}",
            ),
            ControlledOutput::Voltage,
        )?,
        'G' => controlled::voltage_controlled(
            &mut f,
            &form(
                "voltage-controlled current source",
                "G n+ n- nc+ nc- gm | G n+ n- VALUE={expr}",
            ),
            ControlledOutput::Current,
        )?,
        'F' => controlled::current_controlled(
            &mut f,
            &form("current-controlled current source", "F n+ n- Vctrl gain"),
            ControlledOutput::Current,
        )?,
        'H' => controlled::current_controlled(
            &mut f,
            &form("current-controlled voltage source", "H n+ n- Vctrl r"),
            ControlledOutput::Voltage,
        )?,
        _ => {
            let what = if let Some(device) = unsupported_device(letter) {
                format!("{device} element {name} is not supported")
            } else if letter.is_ascii_alphabetic() {
                format!("element type '{letter}' of {name} is not supported")
            } else {
                format!("'{name}' is not an element name (it must start with a letter)")
            };
            return Err(f.error_at(&name_token, format!("{what}: {SUPPORTED}")));
        }
    };
    Ok(Element {
        name: name.to_string(),
        kind,
        span: f.span(),
    })
}

/// What ngspice's element letters that hemospice lacks stand for.
fn unsupported_device(letter: char) -> Option<&'static str> {
    Some(match letter {
        'Q' => "BJT",
        'M' => "MOSFET",
        'J' => "JFET",
        'Z' => "MESFET",
        'K' => "coupled-inductor",
        'S' => "voltage-controlled switch",
        'W' => "current-controlled switch",
        'T' | 'Y' => "transmission-line",
        'O' => "lossy transmission-line",
        'U' => "uniform RC line",
        'P' => "coupled multiconductor line",
        'N' => "OSDI (Verilog-A)",
        _ => return None,
    })
}

pub(super) fn two_nodes(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<[String; 2], Diag> {
    let plus = f.word(form.expected("node n+"))?;
    let minus = f.word(form.expected("node n-"))?;
    Ok([plus.text.to_string(), minus.text.to_string()])
}

/// A field left over after the known ones: a named parameter, or a stray field.
pub(super) fn leftover(f: &Fields<'_, '_>, form: &Form<'_>, last: &str) -> Diag {
    match f.assign_ahead() {
        Some(p) => f.error_at(
            &p,
            format!(
                "unknown parameter '{}' for {} {} ({})",
                p.text, form.noun, form.name, form.usage
            ),
        ),
        None => match f.expect_end(&form.after(last)) {
            Err(e) => e,
            Ok(()) => f.error_here(form.expected("nothing more").to_string()),
        },
    }
}

/// R or C: `n+ n- [r=|c=]value [params…]`, the value multiplied out; a capacitor's `ic=`.
fn resistor_or_capacitor(
    f: &mut Fields<'_, '_>,
    form: &Form<'_>,
    family: Family,
) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    let names = match family {
        Family::Resistor => ["r", "resistance"],
        Family::Capacitor => ["c", "capacitance"],
    };
    let _ = f
        .eat_assign_of(names[0])
        .or_else(|| f.eat_assign_of(names[1]));
    let at = f.peek();
    let value = match family {
        Family::Resistor => instance::resistor_value(f, form)?,
        Family::Capacitor => f.value(form.expected("a value"), Unit::Farad)?,
    };
    if let Some(at) = at {
        instance::constant_value(f, &value, form, &at)?;
    }
    let params = instance::parameters(f, form, family)?;
    if !f.at_end() {
        return Err(leftover(f, form, "value"));
    }
    let value = instance::multiplied(value, params.multiplier, family);
    Ok(match family {
        Family::Resistor => ElementKind::Resistor { nodes, value },
        Family::Capacitor => ElementKind::Capacitor {
            nodes,
            value,
            ic: params.ic,
        },
    })
}

/// Inductor: `n+ n- value [ic=x]`.
fn inductor(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    let value = f.value(form.expected("a value"), Unit::Other)?;
    let mut ic = None;
    while !f.at_end() {
        if ic.is_none() && f.eat_assign_of("ic").is_some() {
            ic = Some(f.value(form.expected("a value after ic="), Unit::Other)?);
        } else {
            return Err(leftover(f, form, if ic.is_some() { "ic" } else { "value" }));
        }
    }
    Ok(ElementKind::Inductor { nodes, value, ic })
}

fn diode(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<ElementKind, Diag> {
    let nodes = two_nodes(f, form)?;
    let model = f.word(form.expected("a model name"))?.text.to_string();
    let (mut area, mut off, mut ic) = (None, false, None);
    while !f.at_end() {
        if area.is_none() && f.value_ahead() {
            area = Some(f.value(form.expected("an area"), Unit::Other)?);
        } else if area.is_none() && f.eat_assign_of("area").is_some() {
            area = Some(f.value(form.expected("a value after area="), Unit::Other)?);
        } else if !off && f.peek().is_some_and(|t| t.is_keyword("off")) {
            f.next();
            off = true;
        } else if ic.is_none() && f.eat_assign_of("ic").is_some() {
            ic = Some(f.value(form.expected("a value after ic="), Unit::Other)?);
        } else {
            return Err(leftover(f, form, "model"));
        }
    }
    Ok(ElementKind::Diode {
        nodes,
        model,
        area,
        off,
        ic,
    })
}

/// `A n+ n- model`, also `A %d(n+ n-) model`: port-type words (`%d`, `%gd`, …) and
/// parentheses are dropped, the last word is the model.
fn code_model(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<ElementKind, Diag> {
    let mut words = Vec::new();
    while let Some(t) = f.next() {
        match t.kind {
            Kind::Word if t.text.starts_with('%') => {}
            Kind::Word if t.text.contains(['[', ']']) => {
                return Err(f.error_at(
                    &t,
                    format!(
                        "vector ports '[…]' are not supported for code model {}",
                        form.name
                    ),
                ))
            }
            Kind::Word => words.push(t.text.to_string()),
            Kind::Punct if t.text == "(" || t.text == ")" => {}
            _ => {
                return Err(f.error_at(
                    &t,
                    format!("unexpected '{}' in code model {}", t.display(), form.name),
                ))
            }
        }
    }
    let Some(model) = words.pop() else {
        return Err(f.error_here(form.expected("nodes and a model name").to_string()));
    };
    if words.is_empty() {
        return Err(f.error_here(
            form.expected("at least one node before the model name")
                .to_string(),
        ));
    }
    Ok(ElementKind::CodeModel {
        nodes: words,
        model,
    })
}

/// `X n1 n2 … subckt [params:] [p=v …]`: the last word before the parameters is the subckt.
fn subckt_call(f: &mut Fields<'_, '_>, form: &Form<'_>) -> Result<ElementKind, Diag> {
    let mut words = Vec::new();
    while f.assign_ahead().is_none() {
        match f.peek() {
            Some(t) if t.is_keyword("params:") => {
                f.next();
                break;
            }
            Some(t) if t.is_word() => {
                f.next();
                words.push(t.text.to_string());
            }
            _ => break,
        }
    }
    let Some(subckt) = words.pop() else {
        return Err(f.expected(form.expected("a subcircuit name")));
    };
    let mut params: Vec<ParamAssign> = Vec::new();
    let owner = format!("subcircuit call {}", form.name);
    loop {
        f.skip_commas();
        if f.at_end() {
            break;
        }
        params.push(f.assignment(&owner, Unit::Other)?);
    }
    Ok(ElementKind::SubcktCall {
        nodes: words,
        subckt,
        params,
    })
}
