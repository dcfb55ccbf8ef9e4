//! AST → Circuit. SKELETON: the elaboration helper replaces this.

use super::Circuit;
use crate::error::{ElabError, Warning};
use crate::parse::ast::Deck;

/// Elaborate a parsed deck into a flat circuit, with the warnings met on the way.
pub fn elaborate(deck: &Deck) -> Result<(Circuit, Vec<Warning>), ElabError> {
    let _ = deck;
    Err(ElabError {
        message: "elaboration not implemented yet".into(),
        location: None,
    })
}
