//! Small constructors for the AST cards the generator emits (spans left at their default:
//! generated cards have no source position).

use crate::parse::ast::{
    Element, ElementKind, Item, ModelDef, ParamAssign, SourceSpec, Span, TranFunction, Value,
};

fn element(name: String, kind: ElementKind) -> Item {
    Item::Element(Element {
        name,
        kind,
        span: Span::default(),
    })
}

fn nodes(a: &str, b: &str) -> [String; 2] {
    [a.to_string(), b.to_string()]
}

pub fn comment(text: impl Into<String>) -> Item {
    Item::Comment(text.into())
}

/// `R<name> a b r` (ohms = mmHg·s/ml).
pub fn resistor(name: String, a: &str, b: &str, r: f64) -> Item {
    element(
        name,
        ElementKind::Resistor {
            nodes: nodes(a, b),
            value: Value::Number(r),
        },
    )
}

/// `L<name> a b l` (henries = mmHg·s²/ml).
pub fn inductor(name: String, a: &str, b: &str, l: f64) -> Item {
    element(
        name,
        ElementKind::Inductor {
            nodes: nodes(a, b),
            value: Value::Number(l),
            ic: None,
        },
    )
}

/// `C<name> a b c ic=v` (farads = ml/mmHg; `ic` in mmHg, used with UIC).
pub fn capacitor(name: String, a: &str, b: &str, c: f64, ic: f64) -> Item {
    element(
        name,
        ElementKind::Capacitor {
            nodes: nodes(a, b),
            value: Value::Number(c),
            ic: Some(Value::Number(ic)),
        },
    )
}

/// `D<name> anode cathode model`.
pub fn diode(name: String, anode: &str, cathode: &str, model: &str) -> Item {
    element(
        name,
        ElementKind::Diode {
            nodes: nodes(anode, cathode),
            model: model.to_string(),
            area: None,
            off: false,
            ic: None,
        },
    )
}

/// `A<name> anode cathode model` (XSPICE code model, here `sidiode`).
pub fn code_model(name: String, anode: &str, cathode: &str, model: &str) -> Item {
    element(
        name,
        ElementKind::CodeModel {
            nodes: vec![anode.to_string(), cathode.to_string()],
            model: model.to_string(),
        },
    )
}

/// `V<name> p n PWL(t v …) [r=repeat]`.
pub fn pwl_source(
    name: String,
    p: &str,
    n: &str,
    points: &[(f64, f64)],
    repeat: Option<f64>,
) -> Item {
    element(
        name,
        ElementKind::VSource {
            nodes: nodes(p, n),
            source: Box::new(SourceSpec {
                ac: None,
                dc: None,
                transient: Some(TranFunction::Pwl {
                    points: points
                        .iter()
                        .map(|&(t, v)| (Value::Number(t), Value::Number(v)))
                        .collect(),
                    repeat: repeat.map(Value::Number),
                    delay: None,
                }),
            }),
        },
    )
}

/// `.model name kind(p=v …)`.
pub fn model(name: &str, kind: &str, params: &[(&str, f64)]) -> Item {
    Item::Model(ModelDef {
        name: name.to_string(),
        kind: kind.to_string(),
        params: params
            .iter()
            .map(|&(p, v)| ParamAssign {
                name: p.to_string(),
                value: Value::Number(v),
            })
            .collect(),
        span: Span::default(),
    })
}

/// A card of a generated deck: an AST item, or a controlled or behavioural source (`B`, `F`)
/// kept as the text ngspice reads. [`crate::arterial::build::Generated::deck`] parses the text
/// cards with the deck parser, so the AST is what a user's hand-written card would give.
#[derive(Debug, Clone, PartialEq)]
pub enum Card {
    Item(Box<Item>),
    Text(String),
}

impl From<Item> for Card {
    fn from(item: Item) -> Self {
        Card::Item(Box::new(item))
    }
}

/// `V<name> p n DC value`.
pub fn dc_source(name: String, p: &str, n: &str, value: f64) -> Item {
    element(
        name,
        ElementKind::VSource {
            nodes: nodes(p, n),
            source: Box::new(SourceSpec {
                ac: None,
                dc: Some(Value::Number(value)),
                transient: None,
            }),
        },
    )
}
