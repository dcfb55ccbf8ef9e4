//! Diagnostics helpers for elaboration: build an [`ElabError`] or [`Warning`] located at the
//! `file:line:col` of a card's [`Span`].

use crate::error::{ElabError, Warning};
use crate::parse::ast::{Deck, Span};

/// An error at a card.
pub(crate) fn error_at(deck: &Deck, span: Span, message: impl Into<String>) -> ElabError {
    ElabError {
        message: message.into(),
        location: Some(deck.location(span)),
    }
}

/// A warning at a card.
pub(crate) fn warning_at(deck: &Deck, span: Span, message: impl Into<String>) -> Warning {
    Warning {
        message: message.into(),
        location: Some(deck.location(span)),
    }
}
