//! Cards → [`Deck`] items: dispatches each card to the element or directive grammar and keeps
//! the stack of open `.subckt` definitions, so items land in the innermost open definition
//! (nesting allowed) and `.ends` closes it; `.if` … `.endif` blocks nest the same way (a block
//! must close in the definition it opened in).

use super::ast::{Conditional, Item, Span, SubcktDef, Value};
use super::cards::{Card, CardSink, Kind};
use super::diag::Diag;
use super::directive::{self, Directive};
use super::element;
use super::fields::Warnings;

#[derive(Debug, Default)]
pub(crate) struct DeckBuilder {
    items: Vec<Item>,
    open: Vec<SubcktDef>,
    /// Open `.if` blocks, each with the number of `.subckt`s open when it began.
    conditions: Vec<(Conditional, usize)>,
    pub warnings: Warnings,
}

impl DeckBuilder {
    /// A builder with room for as many items as `text` has lines that can start a card
    /// (not blank, not a `+` continuation), so a large deck's items are not copied at each
    /// doubling of their vector. The room is only reserved if the allocator grants it.
    pub(crate) fn for_text(text: &str) -> Self {
        let starts_card = |line: &&[u8]| !matches!(line.first(), None | Some(b'+' | b'\r'));
        let cards = text
            .as_bytes()
            .split(|&b| b == b'\n')
            .filter(starts_card)
            .count();
        let mut items = Vec::new();
        // Reserving is an optimisation: without the room the items still grow as needed.
        let _ = items.try_reserve_exact(cards);
        DeckBuilder {
            items,
            ..DeckBuilder::default()
        }
    }

    fn push(&mut self, item: Item) {
        if let Some((block, depth)) = self.conditions.last_mut() {
            if *depth == self.open.len() {
                if let Some((_, items)) = block.branches.last_mut() {
                    items.push(item);
                    return;
                }
            }
        }
        match self.open.last_mut() {
            Some(def) => def.items.push(item),
            None => self.items.push(item),
        }
    }

    /// The innermost open `.if` block, when nothing opened after it is still open.
    fn open_condition(&mut self, card: &str, span: Span) -> Result<&mut Conditional, Diag> {
        match self.conditions.last_mut() {
            Some((block, depth)) if *depth == self.open.len() => Ok(block),
            _ => Err(Diag::new(
                span.file,
                span.line,
                span.col,
                format!("{card} without a matching .if"),
            )),
        }
    }

    /// A new branch of the open block (`.elseif` with its condition, `.else` without); none
    /// may follow an `.else`.
    fn branch(&mut self, card: &str, condition: Option<Value>, span: Span) -> Result<(), Diag> {
        let block = self.open_condition(card, span)?;
        if block.branches.last().is_some_and(|(c, _)| c.is_none()) {
            return Err(Diag::new(
                span.file,
                span.line,
                span.col,
                format!("{card} after .else"),
            ));
        }
        block.branches.push((condition, Vec::new()));
        Ok(())
    }

    fn condition_card(&mut self, directive: Directive) -> Result<(), Diag> {
        match directive {
            Directive::If(condition, span) => {
                let block = Conditional {
                    branches: vec![(Some(condition), Vec::new())],
                    span,
                };
                self.conditions.push((block, self.open.len()));
            }
            Directive::ElseIf(condition, span) => {
                self.branch(".elseif", Some(condition), span)?;
            }
            Directive::Else(span) => self.branch(".else", None, span)?,
            Directive::EndIf(span) => {
                self.open_condition(".endif", span)?;
                if let Some((block, _)) = self.conditions.pop() {
                    self.push(Item::If(block));
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The top-level items, or an error at the first `.subckt` left open.
    pub fn finish(mut self) -> Result<(Vec<Item>, Warnings), Diag> {
        if let Some((block, _)) = self.conditions.first() {
            let span = block.span;
            return Err(Diag::new(
                span.file,
                span.line,
                span.col,
                format!(
                    "unterminated .if (opened at line {}): missing .endif",
                    span.line
                ),
            ));
        }
        if let Some(def) = self.open.drain(..).next() {
            return Err(Diag::new(
                def.span.file,
                def.span.line,
                def.span.col,
                format!(
                    "unterminated .subckt {} (opened at line {}): missing .ends",
                    def.name, def.span.line
                ),
            ));
        }
        Ok((self.items, self.warnings))
    }

    fn close(&mut self, name: Option<String>, span: Span) -> Result<(), Diag> {
        let at = |message: String| Diag::new(span.file, span.line, span.col, message);
        if self
            .conditions
            .last()
            .is_some_and(|(_, depth)| *depth == self.open.len())
        {
            return Err(at(
                ".ends inside an .if block that is still open (missing .endif)".into(),
            ));
        }
        let Some(def) = self.open.pop() else {
            return Err(at(".ends without a matching .subckt".into()));
        };
        if let Some(name) = name.filter(|n| !n.eq_ignore_ascii_case(&def.name)) {
            return Err(at(format!(
                "'.ends {name}' does not match the open .subckt {} (opened at line {})",
                def.name, def.span.line
            )));
        }
        self.push(Item::Subckt(def));
        Ok(())
    }
}

impl CardSink for DeckBuilder {
    fn card(&mut self, card: &Card<'_>) -> Result<(), Diag> {
        let Some(head) = card.tokens.first() else {
            return Ok(());
        };
        if head.kind != Kind::Word {
            return Err(Diag::new(
                card.file,
                head.line,
                head.col,
                format!(
                    "expected an element name or a dot card at the start of the line, found '{}'",
                    head.display()
                ),
            ));
        }
        if head.text.starts_with('.') {
            match directive::parse(card, &mut self.warnings)? {
                Directive::Item(item) => self.push(*item),
                Directive::SubcktStart(def) => self.open.push(def),
                Directive::Ends { name, span } => self.close(name, span)?,
                Directive::Ignored => {}
                other => self.condition_card(other)?,
            }
        } else {
            let element = element::parse(card, &mut self.warnings)?;
            self.push(Item::Element(element));
        }
        Ok(())
    }

    fn comment(&mut self, text: &str, _span: Span) {
        self.push(Item::Comment(text.to_string()));
    }

    fn warn(&mut self, span: Span, message: String) {
        self.warnings.push((span, message));
    }
}
