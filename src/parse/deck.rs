//! Cards → [`Deck`] items: dispatches each card to the element or directive grammar and keeps
//! the stack of open `.subckt` definitions, so items land in the innermost open definition
//! (nesting allowed) and `.ends` closes it.

use super::ast::{Item, Span, SubcktDef};
use super::cards::{Card, CardSink, Kind};
use super::diag::Diag;
use super::directive::{self, Directive};
use super::element;
use super::fields::Warnings;

#[derive(Debug, Default)]
pub(crate) struct DeckBuilder {
    items: Vec<Item>,
    open: Vec<SubcktDef>,
    pub warnings: Warnings,
}

impl DeckBuilder {
    fn push(&mut self, item: Item) {
        match self.open.last_mut() {
            Some(def) => def.items.push(item),
            None => self.items.push(item),
        }
    }

    /// The top-level items, or an error at the first `.subckt` left open.
    pub fn finish(mut self) -> Result<(Vec<Item>, Warnings), Diag> {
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
