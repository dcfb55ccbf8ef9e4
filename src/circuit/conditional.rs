//! `.if`/`.elseif`/`.else`/`.endif` blocks resolved before the circuit is built: each block is
//! replaced by the items of its first branch whose condition is nonzero (or of its `.else`,
//! or by nothing). Conditions are evaluated with the global `.param`s that stand outside any
//! block, so a condition inside a subcircuit cannot depend on the subcircuit's parameters
//! (refused, naming the parameter). Nested blocks are resolved from the outside in.

use super::diag::error_at;
use super::params::{Scopes, GLOBAL};
use crate::error::ElabError;
use crate::parse::ast::{Deck, Item};
use std::borrow::Cow;

/// The deck with its conditional blocks resolved (borrowed as it is when it has none).
/// `scopes` must hold the global parameters defined outside the blocks.
pub(crate) fn select<'d>(deck: &'d Deck, scopes: &Scopes) -> Result<Cow<'d, Deck>, ElabError> {
    if !has_blocks(&deck.items) {
        return Ok(Cow::Borrowed(deck));
    }
    let mut selected = deck.clone();
    selected.items = resolve(deck, deck.items.clone(), scopes)?;
    Ok(Cow::Owned(selected))
}

fn has_blocks(items: &[Item]) -> bool {
    items.iter().any(|i| match i {
        Item::If(_) => true,
        Item::Subckt(s) => has_blocks(&s.items),
        _ => false,
    })
}

/// `items` with each block replaced by its chosen branch, resolved in turn (an explicit
/// work list: the branch's items are processed next, in order).
fn resolve(deck: &Deck, items: Vec<Item>, scopes: &Scopes) -> Result<Vec<Item>, ElabError> {
    let mut out = Vec::with_capacity(items.len());
    let mut pending: Vec<std::vec::IntoIter<Item>> = vec![items.into_iter()];
    while let Some(list) = pending.last_mut() {
        let Some(item) = list.next() else {
            pending.pop();
            continue;
        };
        match item {
            Item::If(block) => {
                let mut chosen = None;
                for (condition, branch) in block.branches {
                    let holds = match &condition {
                        None => true,
                        Some(c) => {
                            let v = scopes.eval(GLOBAL, c).map_err(|e| {
                                error_at(deck, block.span, e.describe("the .if condition"))
                            })?;
                            v != 0.0
                        }
                    };
                    if holds {
                        chosen = Some(branch);
                        break;
                    }
                }
                if let Some(branch) = chosen {
                    pending.push(branch.into_iter());
                }
            }
            Item::Subckt(mut s) => {
                s.items = resolve(deck, std::mem::take(&mut s.items), scopes)?;
                out.push(Item::Subckt(s));
            }
            other => out.push(other),
        }
    }
    Ok(out)
}
