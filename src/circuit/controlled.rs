//! Flat `E`, `F`, `G`, `H` and `B` elements → the circuit's controlled and behavioural
//! sources.
//!
//! - `E`/`G`: the gain evaluated in the element's parameter scope; the controlling nodes
//!   were interned with the element's own nodes (a node read only here is still a node).
//! - `B` (and `E`/`G … VALUE=`): the expression compiled once ([`crate::expr`]) with the
//!   scope's parameters folded in; each `v(n)` slot is the flat node `n` of the element's
//!   subcircuit (a node that is not in the circuit is an error at the `v(`), each `i(x)` slot
//!   the branch current of element `x`.
//! - `F`/`H` and `i(x)`: `x` is resolved once every element exists ([`resolve_branches`]):
//!   it must own a branch current that stays a coupled unknown — a voltage source, an `E`,
//!   an `H` or a `B … V=`. An inductor's current is refused with a hint (its branch row is
//!   eliminated in a transient), as is any other element or a missing one.

use super::devices::Builder;
use super::diag::error_at;
use super::names::NameMap;
use super::subckt::Leaf;
use super::topology::{Control, ElementRef, Kind};
use super::{Behavioural, Circuit, CurrentControlled, Output, VoltageControlled};
use crate::device::breaks::TimeEvents;
use crate::error::ElabError;
use crate::expr::{self, ControlKind};
use crate::parse::ast::{ControlledOutput, Expr, Span, Value};

/// A branch current named by an element, resolved once every element exists.
pub(crate) struct PendingBranch {
    /// The element that reads it, and which of its controls (`None`: an F/H's source).
    reader: ElementRef,
    slot: Option<usize>,
    /// The flat name of the element whose current is read, and where it is written.
    name: String,
    span: Span,
}

/// A placeholder for a branch resolved later.
const UNRESOLVED: ElementRef = ElementRef {
    kind: Kind::VoltageSource,
    index: usize::MAX,
};

impl Builder<'_, '_> {
    /// `E n+ n- nc+ nc- gain` / `G n+ n- nc+ nc- gm`.
    pub(crate) fn add_voltage_controlled(
        &mut self,
        leaf: Leaf,
        output: ControlledOutput,
        gain: &Value,
        circuit: &mut Circuit,
    ) -> Result<(), ElabError> {
        let kind = match output {
            Output::Voltage => Kind::Vcvs,
            Output::Current => Kind::Vccs,
        };
        let gain = self.eval(
            &leaf,
            gain,
            format_args!("gain of {} {}", kind.noun(), leaf.name),
        )?;
        let element = VoltageControlled {
            name: leaf.name,
            nodes: leaf.nodes,
            control: leaf.control_nodes,
            gain,
        };
        match output {
            Output::Voltage => circuit.vcvs.push(element),
            Output::Current => circuit.vccs.push(element),
        }
        Ok(())
    }

    /// `F n+ n- Vctrl gain` / `H n+ n- Vctrl r`.
    pub(crate) fn add_current_controlled(
        &mut self,
        leaf: Leaf,
        output: ControlledOutput,
        source: &str,
        gain: &Value,
        circuit: &mut Circuit,
    ) -> Result<(), ElabError> {
        let (kind, family) = match output {
            Output::Current => (Kind::Cccs, &mut circuit.cccs),
            Output::Voltage => (Kind::Ccvs, &mut circuit.ccvs),
        };
        let gain = self.eval(
            &leaf,
            gain,
            format_args!("gain of {} {}", kind.noun(), leaf.name),
        )?;
        self.pending.push(PendingBranch {
            reader: ElementRef {
                kind,
                index: family.len(),
            },
            slot: None,
            name: leaf.namer.element_name(source),
            span: leaf.element.span,
        });
        family.push(CurrentControlled {
            name: leaf.name,
            nodes: leaf.nodes,
            source: UNRESOLVED,
            gain,
        });
        Ok(())
    }

    /// `B n+ n- V=expr` / `I=expr`.
    pub(crate) fn add_behavioural(
        &mut self,
        leaf: Leaf,
        output: ControlledOutput,
        written: &Expr,
        circuit: &mut Circuit,
    ) -> Result<(), ElabError> {
        let deck = self.env.deck;
        let scopes = self.env.scopes;
        let params = |name: &str| scopes.lookup(leaf.scope, name);
        let context = expr::Context {
            gmin: self.gmin,
            ..expr::Context::behavioural(&params)
        };
        let program = expr::compile(written, &context).map_err(|e| {
            let at = e.span.unwrap_or(leaf.element.span);
            error_at(
                deck,
                at,
                format!("{} {}: {e}", Kind::behavioural(output).noun(), leaf.name),
            )
        })?;
        let reader = ElementRef {
            kind: Kind::behavioural(output),
            index: circuit.behavioural.len(),
        };
        let mut controls = Vec::with_capacity(program.controls().len());
        for (slot, control) in program.controls().iter().enumerate() {
            match &control.kind {
                ControlKind::Node(written) => {
                    let flat = leaf.namer.node_name(written);
                    let node = match super::nodes::is_ground(&flat) {
                        true => None,
                        false => Some(self.nodes.get(&flat).ok_or_else(|| {
                            error_at(
                                deck,
                                control.span,
                                format!(
                                    "{} {}: v({written}) reads node {flat}, which is not in \
                                     the circuit",
                                    reader.kind.noun(),
                                    leaf.name
                                ),
                            )
                        })?),
                    };
                    controls.push(Control::Voltage(node, None));
                }
                ControlKind::Branch(written) => {
                    self.pending.push(PendingBranch {
                        reader,
                        slot: Some(slot),
                        name: leaf.namer.element_name(written),
                        span: control.span,
                    });
                    controls.push(Control::Branch(UNRESOLVED));
                }
            }
        }
        circuit.behavioural.push(Behavioural {
            name: leaf.name,
            nodes: leaf.nodes,
            output,
            events: TimeEvents::new(program.time_breakpoints()),
            program,
            controls,
        });
        Ok(())
    }
}

/// Resolve every branch current an element reads, now that every element exists.
pub(crate) fn resolve_branches(
    circuit: &mut Circuit,
    pending: &[PendingBranch],
    deck: &crate::parse::ast::Deck,
) -> Result<(), ElabError> {
    if pending.is_empty() {
        return Ok(());
    }
    let mut owners: NameMap<&str, ElementRef> = NameMap::default();
    circuit.for_each_device(&mut |element, device| {
        owners.insert(device.name(), element);
    });
    let mut resolved = Vec::with_capacity(pending.len());
    for p in pending {
        let reader = format!(
            "{} {}",
            p.reader.kind.noun(),
            circuit_name(circuit, p.reader)
        );
        let fail = |why: String| error_at(deck, p.span, format!("{reader}: {why}"));
        let owner = match owners.get(p.name.as_str()) {
            None => {
                return Err(fail(format!(
                    "it reads the current of {}, which is not in the circuit",
                    p.name
                )))
            }
            Some(&e) if e.kind == Kind::Inductor => {
                return Err(fail(format!(
                    "it reads the current of inductor {}: put a 0 V voltage source in series \
                     with it and read that source's current",
                    p.name
                )))
            }
            Some(&e) if !e.kind.owns_branch() => {
                return Err(fail(format!(
                    "it reads the current of {} {}, which has no branch current: only voltage \
                     sources, E, H and B V= sources do (put a 0 V voltage source in series)",
                    e.kind.noun(),
                    p.name
                )))
            }
            Some(&e) => e,
        };
        resolved.push(owner);
    }
    for (p, owner) in pending.iter().zip(resolved) {
        let index = p.reader.index;
        match (p.reader.kind, p.slot) {
            (Kind::Cccs, _) => circuit.cccs[index].source = owner,
            (Kind::Ccvs, _) => circuit.ccvs[index].source = owner,
            (_, Some(slot)) => circuit.behavioural[index].controls[slot] = Control::Branch(owner),
            (_, None) => {}
        }
    }
    Ok(())
}

/// The name of a controlled or behavioural element.
fn circuit_name(circuit: &Circuit, e: ElementRef) -> &str {
    match e.kind {
        Kind::Cccs => &circuit.cccs[e.index].name,
        Kind::Ccvs => &circuit.ccvs[e.index].name,
        _ => &circuit.behavioural[e.index].name,
    }
}
