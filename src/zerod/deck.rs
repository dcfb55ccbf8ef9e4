//! A small SPICE deck builder: nodes by name, the standard elements (R C L V I, B, F, G),
//! `.ic`, directives and comments, printed as ngspice 39.3 reads them.
//!
//! Names are sanitised to `[a-z0-9_]` (SPICE is case-insensitive; anything else becomes
//! `_`) and made unique with a numeric suffix, so any svZeroD name gives a valid deck.

use std::collections::BTreeSet;
use std::fmt::Write;

/// Index of a node; 0 is ground.
pub type NodeId = usize;
pub const GROUND: NodeId = 0;

/// A source waveform: constant, or PWL corner points `(t, value)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Wave {
    Dc(f64),
    Pwl(Vec<(f64, f64)>),
}

#[derive(Debug, Clone, PartialEq)]
enum Card {
    Comment(String),
    /// A two-terminal element: `NAME a b REST`.
    Element {
        name: String,
        a: NodeId,
        b: NodeId,
        rest: String,
    },
    /// A behavioural source `B a b V={expr}` / `I={expr}`; `{n<id>}` in the expression is
    /// replaced by node `id`'s name.
    Behavioural {
        name: String,
        a: NodeId,
        b: NodeId,
        current: bool,
        expr: String,
    },
    /// `G a b ca cb gm`.
    Vccs {
        name: String,
        a: NodeId,
        b: NodeId,
        ca: NodeId,
        cb: NodeId,
        gm: f64,
    },
}

/// How strongly a node name is wanted when nodes are merged: the highest wins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Naming {
    /// A block's own internal or port node (`branch0_seg0_c`).
    Block = 0,
    /// A connection `A:B` (`a__b`).
    Connection = 1,
    /// A junction (`j0`).
    Junction = 2,
}

/// A deck under construction. Nodes can be merged ([`Deck::merge`]) until [`Deck::name_nodes`]
/// fixes their names; a merged node takes its most wanted name.
#[derive(Debug, Clone, Default)]
pub struct Deck {
    /// Union-find parent of each node.
    parent: Vec<NodeId>,
    /// The wanted names of each node, with their strength.
    wanted: Vec<(Naming, String)>,
    /// Final names, by node (after `name_nodes`).
    node_names: Vec<String>,
    element_names: BTreeSet<String>,
    cards: Vec<Card>,
    ics: Vec<(NodeId, f64)>,
}

impl Deck {
    pub fn new() -> Deck {
        Deck {
            parent: vec![GROUND],
            wanted: vec![(Naming::Junction, "0".into())],
            ..Deck::default()
        }
    }

    /// A new node, to be named after `wanted` (sanitised, made unique) unless it is merged
    /// with a node whose name is wanted more.
    pub fn node(&mut self, naming: Naming, wanted: &str) -> NodeId {
        self.parent.push(self.parent.len());
        self.wanted.push((naming, wanted.to_string()));
        self.parent.len() - 1
    }

    /// The node `id` was merged into.
    pub fn root(&self, mut id: NodeId) -> NodeId {
        while self.parent[id] != id {
            id = self.parent[id];
        }
        id
    }

    /// Make `a` and `b` one node (a zero resistance, a connection). Ground absorbs.
    pub fn merge(&mut self, a: NodeId, b: NodeId) {
        let (ra, rb) = (self.root(a), self.root(b));
        if ra == rb {
            return;
        }
        let (keep, gone) =
            if ra == GROUND || (rb != GROUND && self.wanted[ra].0 >= self.wanted[rb].0) {
                (ra, rb)
            } else {
                (rb, ra)
            };
        self.parent[gone] = keep;
    }

    /// Ask for a stronger name for `id`'s node.
    pub fn rename(&mut self, id: NodeId, naming: Naming, wanted: &str) {
        let r = self.root(id);
        if r != GROUND && naming > self.wanted[r].0 {
            self.wanted[r] = (naming, wanted.to_string());
        }
    }

    /// Fix every node's name (in creation order of the merged nodes).
    pub fn name_nodes(&mut self) {
        let mut used = BTreeSet::new();
        let mut by_root = vec![String::new(); self.parent.len()];
        by_root[GROUND] = "0".into();
        used.insert("0".to_string());
        for (id, name) in by_root.iter_mut().enumerate().skip(1) {
            if self.root(id) == id {
                *name = unique_in(&mut used, &self.wanted[id].1);
            }
        }
        self.node_names = (0..self.parent.len())
            .map(|id| by_root[self.root(id)].clone())
            .collect();
    }

    /// The final name of a node (after [`Deck::name_nodes`]).
    pub fn node_name(&self, id: NodeId) -> &str {
        &self.node_names[id]
    }

    /// `v(node)` as the output vector is named (after [`Deck::name_nodes`]).
    pub fn voltage(&self, id: NodeId) -> String {
        format!("v({})", self.node_names[id])
    }

    /// A unique sanitised element name (the type letter is part of `wanted`).
    pub fn unique(&mut self, wanted: &str) -> String {
        unique_in(&mut self.element_names, wanted)
    }

    pub fn comment(&mut self, text: impl Into<String>) {
        self.cards.push(Card::Comment(text.into()));
    }

    fn element(&mut self, wanted: &str, a: NodeId, b: NodeId, rest: String) -> String {
        let name = self.unique(wanted);
        self.cards.push(Card::Element {
            name: name.clone(),
            a,
            b,
            rest,
        });
        name
    }

    pub fn resistor(&mut self, wanted: &str, a: NodeId, b: NodeId, ohms: f64) -> String {
        self.element(wanted, a, b, num(ohms))
    }

    pub fn capacitor(
        &mut self,
        wanted: &str,
        a: NodeId,
        b: NodeId,
        farads: f64,
        ic: Option<f64>,
    ) -> String {
        self.element(wanted, a, b, with_ic(farads, ic))
    }

    pub fn inductor(
        &mut self,
        wanted: &str,
        a: NodeId,
        b: NodeId,
        henries: f64,
        ic: Option<f64>,
    ) -> String {
        self.element(wanted, a, b, with_ic(henries, ic))
    }

    pub fn voltage_source(&mut self, wanted: &str, a: NodeId, b: NodeId, wave: &Wave) -> String {
        self.element(wanted, a, b, wave_text(wave))
    }

    /// A voltage source under a name already taken with [`Deck::unique`].
    pub fn voltage_source_named(&mut self, name: &str, a: NodeId, b: NodeId, wave: &Wave) {
        self.cards.push(Card::Element {
            name: name.to_string(),
            a,
            b,
            rest: wave_text(wave),
        });
    }

    /// How many cards there are (a mark for [`Deck::elements_since`]).
    pub fn card_count(&self) -> usize {
        self.cards.len()
    }

    /// Names of the elements added since mark `first`.
    pub fn elements_since(&self, first: usize) -> Vec<String> {
        self.cards[first.min(self.cards.len())..]
            .iter()
            .filter_map(|c| match c {
                Card::Comment(_) => None,
                Card::Element { name, .. }
                | Card::Behavioural { name, .. }
                | Card::Vccs { name, .. } => Some(name.clone()),
            })
            .collect()
    }

    pub fn current_source(&mut self, wanted: &str, a: NodeId, b: NodeId, wave: &Wave) -> String {
        self.element(wanted, a, b, wave_text(wave))
    }

    /// `F a b vctrl gain`: a current `gain·i(vctrl)` from `a` through the source to `b`.
    pub fn cccs(&mut self, wanted: &str, a: NodeId, b: NodeId, vctrl: &str, gain: f64) -> String {
        self.element(wanted, a, b, format!("{vctrl} {}", num(gain)))
    }

    /// `G a b ca cb gm`: a current `gm·v(ca, cb)` from `a` through the source to `b`.
    pub fn vccs(
        &mut self,
        wanted: &str,
        (a, b): (NodeId, NodeId),
        (ca, cb): (NodeId, NodeId),
        gm: f64,
    ) -> String {
        let name = self.unique(wanted);
        self.cards.push(Card::Vccs {
            name: name.clone(),
            a,
            b,
            ca,
            cb,
            gm,
        });
        name
    }

    /// A behavioural source; write `{n<id>}` for node `id` in `expr` (see [`Deck::v`]).
    pub fn behavioural(
        &mut self,
        wanted: &str,
        a: NodeId,
        b: NodeId,
        current: bool,
        expr: String,
    ) -> String {
        let name = self.unique(wanted);
        self.cards.push(Card::Behavioural {
            name: name.clone(),
            a,
            b,
            current,
            expr,
        });
        name
    }

    /// `.ic v(node)=value`.
    pub fn initial(&mut self, node: NodeId, value: f64) {
        self.ics.push((node, value));
    }

    /// The deck text: `title`, then `header` comment lines, the cards, the `.ic` card and
    /// `directives` (after [`Deck::name_nodes`]).
    pub fn render(&self, title: &str, header: &[String], directives: &[String]) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{title}");
        for line in header {
            if line.is_empty() {
                out.push_str("*\n");
            } else {
                let _ = writeln!(out, "* {line}");
            }
        }
        let n = |id: NodeId| self.node_names[id].as_str();
        for card in &self.cards {
            let _ = match card {
                Card::Comment(text) => writeln!(out, "* {text}"),
                Card::Element { name, a, b, rest } => {
                    let line = format!("{name} {} {} {rest}", n(*a), n(*b));
                    write_wrapped(&mut out, &line);
                    Ok(())
                }
                Card::Behavioural {
                    name,
                    a,
                    b,
                    current,
                    expr,
                } => {
                    let kind = if *current { "I" } else { "V" };
                    writeln!(
                        out,
                        "{name} {} {} {kind}={{{}}}",
                        n(*a),
                        n(*b),
                        self.substitute(expr)
                    )
                }
                Card::Vccs {
                    name,
                    a,
                    b,
                    ca,
                    cb,
                    gm,
                } => writeln!(
                    out,
                    "{name} {} {} {} {} {}",
                    n(*a),
                    n(*b),
                    n(*ca),
                    n(*cb),
                    num(*gm)
                ),
            };
        }
        if !self.ics.is_empty() {
            let parts: Vec<String> = self
                .ics
                .iter()
                .map(|(id, v)| format!("v({})={}", n(*id), num(*v)))
                .collect();
            write_wrapped(&mut out, &format!(".ic {}", parts.join(" ")));
        }
        for d in directives {
            let _ = writeln!(out, "{d}");
        }
        out.push_str(".end\n");
        out
    }

    /// `{n<id>}` → node name.
    fn substitute(&self, expr: &str) -> String {
        let mut out = String::with_capacity(expr.len());
        let mut rest = expr;
        while let Some(i) = rest.find("{n") {
            out.push_str(&rest[..i]);
            let tail = &rest[i + 2..];
            match tail.find('}') {
                Some(j) => match tail[..j].parse::<usize>() {
                    Ok(id) if id < self.node_names.len() => {
                        out.push_str(&self.node_names[id]);
                        rest = &tail[j + 1..];
                    }
                    _ => {
                        out.push_str("{n");
                        rest = tail;
                    }
                },
                None => {
                    out.push_str("{n");
                    rest = tail;
                }
            }
        }
        out.push_str(rest);
        out
    }
}

fn unique_in(used: &mut BTreeSet<String>, wanted: &str) -> String {
    let base = sanitise(wanted);
    let mut name = base.clone();
    let mut k = 2;
    while used.contains(&name) {
        name = format!("{base}_{k}");
        k += 1;
    }
    used.insert(name.clone());
    name
}

/// `{n<id>}`, the placeholder for a node's name in a behavioural expression.
pub fn v(id: NodeId) -> String {
    if id == GROUND {
        "0".into()
    } else {
        format!("v({{n{id}}})")
    }
}

/// A long card (a PWL list) broken into `+` continuation lines of about 100 characters.
fn write_wrapped(out: &mut String, line: &str) {
    let mut width = 0;
    for (i, word) in line.split(' ').enumerate() {
        if i > 0 {
            if width + word.len() + 1 > 100 {
                out.push_str("\n+ ");
                width = 2;
            } else {
                out.push(' ');
                width += 1;
            }
        }
        out.push_str(word);
        width += word.len();
    }
    out.push('\n');
}

/// `value` or `value ic=x`.
fn with_ic(value: f64, ic: Option<f64>) -> String {
    match ic {
        Some(x) => format!("{} ic={}", num(value), num(x)),
        None => num(value),
    }
}

fn wave_text(wave: &Wave) -> String {
    match wave {
        Wave::Dc(v) => format!("DC {}", num(*v)),
        Wave::Pwl(points) => {
            let body: Vec<String> = points
                .iter()
                .map(|(t, v)| format!("{} {}", num(*t), num(*v)))
                .collect();
            format!("PWL({})", body.join(" "))
        }
    }
}

/// `[a-z0-9_]` only, lowercase; a leading digit is fine for nodes, and element names carry
/// their type letter first.
pub fn sanitise(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "_".into()
    } else {
        s
    }
}

/// A number as the deck writes it: the shortest decimal that reads back to the same `f64`
/// (exponent form outside 1e-4 … 1e7, where plain decimals get long).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// [`num`] for use inside an expression: a negative number is parenthesised, so `a-{x}`
/// never reads as `a--1`.
pub fn term(x: f64) -> String {
    if x < 0.0 {
        format!("({})", num(x))
    } else {
        num(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [
            1.0,
            100.0,
            1e-5,
            0.000351787,
            -2.5e-12,
            6.283185306,
            1e9,
            1.0 / 3.0,
        ] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x, "{x}");
        }
        assert_eq!(term(-1.5), "(-1.5)");
    }

    #[test]
    fn names_are_sanitised_and_unique() {
        let mut d = Deck::new();
        let a = d.node(Naming::Block, "Branch0:Seg0");
        let b = d.node(Naming::Block, "branch0_seg0");
        d.name_nodes();
        assert_eq!(d.node_name(a), "branch0_seg0");
        assert_eq!(d.node_name(b), "branch0_seg0_2");
    }

    #[test]
    fn merged_nodes_take_the_most_wanted_name() {
        let mut d = Deck::new();
        let a = d.node(Naming::Block, "v_out");
        let b = d.node(Naming::Junction, "J0");
        let c = d.node(Naming::Block, "w_in");
        d.merge(a, b);
        d.merge(c, a);
        d.rename(c, Naming::Connection, "v__j0");
        d.name_nodes();
        assert_eq!([d.node_name(a), d.node_name(b), d.node_name(c)], ["j0"; 3]);
        let g = d.node(Naming::Junction, "x");
        d.merge(g, GROUND);
        d.name_nodes();
        assert_eq!(d.node_name(g), "0");
    }

    #[test]
    fn expressions_name_their_nodes() {
        let mut d = Deck::new();
        let a = d.node(Naming::Block, "in");
        d.behavioural("b1", a, GROUND, false, format!("2*{}", v(a)));
        d.name_nodes();
        let text = d.render("t", &[], &[]);
        assert!(text.contains("b1 in 0 V={2*v(in)}"), "{text}");
    }
}
