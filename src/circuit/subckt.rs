//! Subcircuit flattening: expands every `X` instance into flat elements, named exactly as
//! ngspice 39.3 prints them (checked with `listing expand` and the rawfile's vector names):
//!
//! | written inside instance `x1` of a subckt, itself inside `x2` | flat name      |
//! |-------------------------------------------------------------|----------------|
//! | element `V1`                                                 | `v.x2.x1.v1`   |
//! | internal node `n1`                                           | `x2.x1.n1`     |
//! | port node                                                    | the caller's actual node |
//! | node `0` / `gnd`                                             | ground         |
//! | a `.global` node `vdd`                                       | `vdd`          |
//!
//! Top-level names are only lowercased. The walk uses an explicit stack of frames (no
//! recursion), bounded at [`MAX_DEPTH`] levels; a subckt that (indirectly) instantiates
//! itself is reported with its chain, and the expansion is capped at [`MAX_FLAT_NAMES`]
//! elements and instances. Definitions (`.subckt`, `.model`) and parameters are
//! looked up from the innermost instance outwards, as ngspice does.

use super::diag::error_at;
use super::names::{lowercase, NameMap};
use super::nodes::{is_ground, NodeTable};
use super::params::{ParamDef, ScopeId, Scopes, GLOBAL};
use super::Node;
use crate::error::{ElabError, Warning};
use crate::parse::ast::{Deck, Element, ElementKind, Item, ModelDef, ParamAssign, Span, SubcktDef};
use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::rc::Rc;

/// Deepest allowed subcircuit nesting.
pub(crate) const MAX_DEPTH: usize = 100;

/// Most flat elements plus instances one deck may expand to: a few nested subckts that each
/// instantiate the previous one ten times would otherwise expand exponentially (a "subckt
/// bomb") and exhaust memory instead of failing.
pub(crate) const MAX_FLAT_NAMES: usize = 5_000_000;

/// One flat element, ready to be turned into a device.
pub(crate) struct Leaf<'d> {
    /// Flat lowercase name (`r1`, `r.x1.r1`).
    pub name: String,
    pub element: &'d Element,
    /// Its first two nodes (`None` past the last one): every element has two, and a code
    /// model written with another count is refused when it is built.
    pub nodes: [Node; 2],
    /// The controlling nodes of an `E`/`G` (`[None, None]` for other elements).
    pub control_nodes: [Node; 2],
    /// How the names written in its subcircuit map to flat names (a behavioural source's
    /// `v(…)` and `i(…)`, a current-controlled source's controlling source).
    pub namer: Rc<Namer>,
    /// Parameter scope its values are evaluated in.
    pub scope: ScopeId,
    /// Definition scope its model names are looked up in.
    pub defs: usize,
}

/// `.subckt` and `.model` definitions visible at one level.
struct DefScope<'d> {
    subckts: NameMap<String, &'d SubcktDef>,
    models: NameMap<String, &'d ModelDef>,
    parent: Option<usize>,
    /// Parameter scope of the instance that owns these definitions (GLOBAL at top level).
    params: ScopeId,
    /// Instance path (`x1.x2`, empty at top level).
    path: String,
}

/// All definition scopes; index 0 is the deck's top level.
#[derive(Default)]
pub(crate) struct Definitions<'d> {
    scopes: Vec<DefScope<'d>>,
}

impl<'d> Definitions<'d> {
    /// The model visible from `scope` by lowercase name, with the scope that defines it.
    pub(crate) fn model(&self, scope: usize, name: &str) -> Option<(usize, &'d ModelDef)> {
        let mut current = Some(scope);
        while let Some(id) = current {
            let s = self.scopes.get(id)?;
            if let Some(m) = s.models.get(name) {
                return Some((id, *m));
            }
            current = s.parent;
        }
        None
    }

    fn subckt(&self, scope: usize, name: &str) -> Option<&'d SubcktDef> {
        let mut current = Some(scope);
        while let Some(id) = current {
            let s = self.scopes.get(id)?;
            if let Some(d) = s.subckts.get(name) {
                return Some(*d);
            }
            current = s.parent;
        }
        None
    }

    /// Parameter scope in which models defined in `scope` are evaluated.
    pub(crate) fn params_of(&self, scope: usize) -> ScopeId {
        self.scopes.get(scope).map_or(GLOBAL, |s| s.params)
    }

    /// Name of a model defined in `scope` (`dmod`, or `x1.dmod` for a model local to `x1`).
    pub(crate) fn qualified(&self, scope: usize, model: &str) -> String {
        match self.scopes.get(scope) {
            Some(s) if !s.path.is_empty() => format!("{}.{model}", s.path),
            _ => model.to_string(),
        }
    }

    /// Register the definitions among `items` as a new scope, if there are any (or `always`).
    fn collect(
        &mut self,
        deck: &Deck,
        items: &'d [Item],
        parent: Option<usize>,
        params: ScopeId,
        path: &str,
        always: bool,
    ) -> Result<Option<usize>, ElabError> {
        let mut scope = DefScope {
            subckts: NameMap::default(),
            models: NameMap::default(),
            parent,
            params,
            path: path.to_string(),
        };
        for item in items {
            match item {
                Item::Subckt(def) => {
                    if let Some(prev) = scope.subckts.insert(def.name.to_lowercase(), def) {
                        return Err(error_at(
                            deck,
                            def.span,
                            format!(
                                "subckt {} is defined twice (first at {})",
                                def.name.to_lowercase(),
                                deck.location(prev.span)
                            ),
                        ));
                    }
                }
                Item::Model(def) => {
                    if let Some(prev) = scope.models.insert(def.name.to_lowercase(), def) {
                        return Err(error_at(
                            deck,
                            def.span,
                            format!(
                                "model {} is defined twice (first at {})",
                                def.name.to_lowercase(),
                                deck.location(prev.span)
                            ),
                        ));
                    }
                }
                _ => {}
            }
        }
        if !always && scope.subckts.is_empty() && scope.models.is_empty() {
            return Ok(None);
        }
        self.scopes.push(scope);
        Ok(Some(self.scopes.len() - 1))
    }
}

/// The flattened deck.
pub(crate) struct Flat<'d> {
    pub leaves: Vec<Leaf<'d>>,
    pub defs: Definitions<'d>,
    pub nodes: NodeTable,
    /// Every flat element and instance name, with the card that defined it.
    pub names: NameMap<String, Span>,
}

/// How names written inside one subcircuit instance (or at the top level) map to flat names.
#[derive(Debug, Default)]
pub(crate) struct Namer {
    /// Instance path, empty at top level.
    path: String,
    /// Port name (lowercase) → the caller's flat node name.
    ports: NameMap<String, String>,
    /// `.global` nodes (lowercase): the same node in every instance.
    globals: Rc<HashSet<String>>,
}

struct Frame<'d> {
    items: &'d [Item],
    next: usize,
    namer: Rc<Namer>,
    scope: ScopeId,
    defs: usize,
    subckt: Option<&'d SubcktDef>,
}

impl Namer {
    /// Flat name of a node as written here ("0" for ground).
    pub(crate) fn node_name<'a>(&'a self, written: &'a str) -> Cow<'a, str> {
        let lower = lowercase(written);
        if is_ground(&lower) {
            return Cow::Borrowed("0");
        }
        if self.path.is_empty() {
            return lower;
        }
        match self.ports.get(lower.as_ref()) {
            Some(actual) => Cow::Borrowed(actual),
            None if self.globals.contains(lower.as_ref()) => lower,
            None => Cow::Owned(format!("{}.{lower}", self.path)),
        }
    }

    /// Flat element name: `r1` at top level, `r.x1.r1` inside `x1` (ngspice's scheme).
    pub(crate) fn element_name(&self, written: &str) -> String {
        let lower = lowercase(written);
        match lower.chars().next() {
            Some(first) if !self.path.is_empty() => format!("{first}.{}.{lower}", self.path),
            _ => lower.into_owned(),
        }
    }

    fn instance_path(&self, written: &str) -> String {
        let lower = written.to_lowercase();
        if self.path.is_empty() {
            lower
        } else {
            format!("{}.{lower}", self.path)
        }
    }
}

/// The nodes an element card lists (none for subckt calls, handled separately).
fn element_nodes(kind: &ElementKind) -> &[String] {
    match kind {
        ElementKind::Resistor { nodes, .. }
        | ElementKind::Capacitor { nodes, .. }
        | ElementKind::Inductor { nodes, .. }
        | ElementKind::Diode { nodes, .. }
        | ElementKind::VSource { nodes, .. }
        | ElementKind::ISource { nodes, .. }
        | ElementKind::VoltageControlled { nodes, .. }
        | ElementKind::CurrentControlled { nodes, .. }
        | ElementKind::Behavioural { nodes, .. } => nodes,
        ElementKind::CodeModel { nodes, .. } => nodes,
        ElementKind::SubcktCall { .. } => &[],
    }
}

fn card_name(item: &Item) -> Option<(&'static str, Span)> {
    match item {
        Item::Tran(t) => Some((".tran", t.span)),
        Item::Ic(_, s) => Some((".ic", *s)),
        Item::Options(_, s) => Some((".options", *s)),
        Item::Op(s) => Some((".op", *s)),
        Item::Save(_, s) => Some((".save", *s)),
        Item::Print { span, .. } => Some((".print", *span)),
        _ => None,
    }
}

/// The `.global` nodes of the top level, lowercase.
fn global_nodes(items: &[Item]) -> HashSet<String> {
    items
        .iter()
        .filter_map(|i| match i {
            Item::Global(nodes, _) => Some(nodes),
            _ => None,
        })
        .flatten()
        .map(|n| n.to_lowercase())
        .collect()
}

/// Flatten the deck; `scopes` must already hold the global parameters.
pub(crate) fn flatten<'d>(
    deck: &'d Deck,
    scopes: &mut Scopes,
    warnings: &mut Vec<Warning>,
) -> Result<Flat<'d>, ElabError> {
    let mut defs = Definitions::default();
    let top_defs = defs
        .collect(deck, &deck.items, None, GLOBAL, "", true)?
        .unwrap_or(0);
    // Room for the top level's elements (the usual bulk of a deck) from the start.
    let top_elements = deck
        .items
        .iter()
        .filter(|i| matches!(i, Item::Element(_)))
        .count();
    let mut flat = Flat {
        leaves: Vec::with_capacity(top_elements),
        defs: Definitions::default(),
        nodes: NodeTable::default(),
        names: NameMap::with_capacity_and_hasher(top_elements, Default::default()),
    };
    let mut stack = vec![Frame {
        items: &deck.items,
        next: 0,
        namer: Rc::new(Namer {
            globals: Rc::new(global_nodes(&deck.items)),
            ..Namer::default()
        }),
        scope: GLOBAL,
        defs: top_defs,
        subckt: None,
    }];
    while let Some(frame) = stack.last_mut() {
        let Some(item) = frame.items.get(frame.next) else {
            stack.pop();
            continue;
        };
        frame.next += 1;
        let frame = &*frame;
        let element = match item {
            Item::Element(e) => e,
            other => {
                if let (Some(def), Some((card, span))) = (frame.subckt, card_name(other)) {
                    warnings.push(super::diag::warning_at(
                        deck,
                        span,
                        format!(
                            "{card} inside .subckt {} is ignored",
                            def.name.to_lowercase()
                        ),
                    ));
                }
                continue;
            }
        };
        if let ElementKind::SubcktCall {
            nodes,
            subckt,
            params,
        } = &element.kind
        {
            let call = Call {
                element,
                nodes,
                subckt,
                params,
            };
            let child = instantiate(deck, &stack, &call, scopes, &mut defs, &mut flat.names)?;
            stack.push(child);
            continue;
        }
        let name = frame.namer.element_name(&element.name);
        if name.is_empty() {
            return Err(error_at(deck, element.span, "element with an empty name"));
        }
        let namer = &frame.namer;
        let mut nodes = [None; 2];
        for (i, written) in element_nodes(&element.kind).iter().enumerate() {
            let node = flat.nodes.intern(&namer.node_name(written));
            if let Some(slot) = nodes.get_mut(i) {
                *slot = node;
            }
        }
        let control_nodes = match &element.kind {
            ElementKind::VoltageControlled { control, .. } => control
                .each_ref()
                .map(|c| flat.nodes.intern(&namer.node_name(c))),
            _ => [None; 2],
        };
        register(deck, &mut flat.names, &name, element.span, "element")?;
        flat.leaves.push(Leaf {
            name,
            element,
            nodes,
            control_nodes,
            namer: Rc::clone(namer),
            scope: frame.scope,
            defs: frame.defs,
        });
    }
    flat.defs = defs;
    Ok(flat)
}

fn register(
    deck: &Deck,
    names: &mut NameMap<String, Span>,
    name: &str,
    span: Span,
    what: &str,
) -> Result<(), ElabError> {
    if names.len() >= MAX_FLAT_NAMES {
        return Err(error_at(
            deck,
            span,
            format!(
                "{what} {name}: the deck expands to more than {MAX_FLAT_NAMES} elements and \
                 subckt instances (nested subckts multiply their contents)"
            ),
        ));
    }
    if let Some(prev) = names.insert(name.to_string(), span) {
        return Err(error_at(
            deck,
            span,
            format!(
                "duplicate {what} name {name} (first defined at {})",
                deck.location(prev)
            ),
        ));
    }
    Ok(())
}

struct Call<'d> {
    element: &'d Element,
    nodes: &'d [String],
    subckt: &'d str,
    params: &'d [ParamAssign],
}

/// Build the frame for one `X` instance called from the top of `stack`.
fn instantiate<'d>(
    deck: &'d Deck,
    stack: &[Frame<'d>],
    call: &Call<'d>,
    scopes: &mut Scopes,
    defs: &mut Definitions<'d>,
    names: &mut NameMap<String, Span>,
) -> Result<Frame<'d>, ElabError> {
    let span = call.element.span;
    let Some(caller) = stack.last() else {
        return Err(error_at(deck, span, "instance outside any scope"));
    };
    let path = caller.namer.instance_path(&call.element.name);
    register(deck, names, &path, span, "instance")?;
    let subckt_name = call.subckt.to_lowercase();
    let Some(def) = defs.subckt(caller.defs, &subckt_name) else {
        return Err(error_at(
            deck,
            span,
            format!("instance {path} refers to unknown subckt {subckt_name}"),
        ));
    };
    if call.nodes.len() != def.ports.len() {
        return Err(error_at(
            deck,
            span,
            format!(
                "instance {path} connects {} nodes but subckt {subckt_name} has {} ports ({})",
                call.nodes.len(),
                def.ports.len(),
                def.ports.join(" ").to_lowercase()
            ),
        ));
    }
    if stack.len() > MAX_DEPTH {
        return Err(error_at(
            deck,
            span,
            format!("instance {path}: subckt nesting deeper than {MAX_DEPTH} levels"),
        ));
    }
    if let Some(start) = stack
        .iter()
        .position(|f| f.subckt.is_some_and(|s| std::ptr::eq(s, def)))
    {
        let mut chain: Vec<String> = stack[start..]
            .iter()
            .filter_map(|f| f.subckt.map(|s| s.name.to_lowercase()))
            .collect();
        chain.push(subckt_name.clone());
        return Err(error_at(
            deck,
            span,
            format!(
                "instance {path}: subckt {subckt_name} instantiates itself ({})",
                chain.join(" -> ")
            ),
        ));
    }

    // Instance overrides, evaluated where the instance is written. As in ngspice, an
    // instance may also set a `.param` of the body (its value then wins).
    let mut fixed = HashMap::new();
    let body_params = || {
        def.items.iter().flat_map(|i| match i {
            Item::Param(assigns, _) => assigns.as_slice(),
            _ => &[],
        })
    };
    for assign in call.params {
        let name = assign.name.to_lowercase();
        if !def
            .params
            .iter()
            .chain(body_params())
            .any(|p| p.name.eq_ignore_ascii_case(&name))
        {
            return Err(error_at(
                deck,
                span,
                format!(
                    "instance {path} sets parameter {name}, which subckt {subckt_name} does not declare"
                ),
            ));
        }
        let v = scopes.eval(caller.scope, &assign.value).map_err(|e| {
            error_at(
                deck,
                span,
                e.describe(&format!("parameter {name} of instance {path}")),
            )
        })?;
        fixed.insert(name, v);
    }
    // Defaults and the body's `.param`s, order-independent, over the overrides.
    let mut param_defs = Vec::new();
    let mut param_spans = Vec::new();
    for p in &def.params {
        param_defs.push(ParamDef {
            name: p.name.to_lowercase(),
            value: &p.value,
        });
        param_spans.push(def.span);
    }
    for item in &def.items {
        if let Item::Param(assigns, s) = item {
            for p in assigns {
                param_defs.push(ParamDef {
                    name: p.name.to_lowercase(),
                    value: &p.value,
                });
                param_spans.push(*s);
            }
        }
    }
    let scope = scopes
        .define_child(fixed, &param_defs, caller.scope)
        .map_err(|e| {
            let at = param_spans.get(e.def).copied().unwrap_or(def.span);
            error_at(deck, at, format!("{} (in instance {path})", e.message))
        })?;

    let mut ports = NameMap::default();
    for (formal, actual) in def.ports.iter().zip(call.nodes) {
        let formal = formal.to_lowercase();
        if ports
            .insert(formal.clone(), caller.namer.node_name(actual).into_owned())
            .is_some()
        {
            return Err(error_at(
                deck,
                def.span,
                format!("subckt {subckt_name} lists port {formal} twice"),
            ));
        }
    }
    let local_defs = defs
        .collect(deck, &def.items, Some(caller.defs), scope, &path, false)?
        .unwrap_or(caller.defs);
    Ok(Frame {
        items: &def.items,
        next: 0,
        namer: Rc::new(Namer {
            path,
            ports,
            globals: caller.namer.globals.clone(),
        }),
        scope,
        defs: local_defs,
        subckt: Some(def),
    })
}
