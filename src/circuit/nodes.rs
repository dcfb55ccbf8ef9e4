//! Node interning: lowercase node names → dense indices, in order of first appearance.
//! Ground (`0`, alias `gnd`) is not interned: it is `None`. `00` is an ordinary node.

use super::Node;
use std::collections::HashMap;

/// True for the names that mean ground (the name must already be lowercase).
pub(crate) fn is_ground(lower: &str) -> bool {
    lower == "0" || lower == "gnd"
}

/// Interned node names; index = node number.
#[derive(Debug, Default)]
pub(crate) struct NodeTable {
    names: Vec<String>,
    index: HashMap<String, usize>,
}

impl NodeTable {
    /// The node for a flat lowercase name, created on first use.
    pub(crate) fn intern(&mut self, lower: &str) -> Node {
        if is_ground(lower) {
            return None;
        }
        if let Some(&i) = self.index.get(lower) {
            return Some(i);
        }
        let i = self.names.len();
        self.names.push(lower.to_string());
        self.index.insert(lower.to_string(), i);
        Some(i)
    }

    /// The node index of an existing, non-ground node.
    pub(crate) fn get(&self, lower: &str) -> Option<usize> {
        self.index.get(lower).copied()
    }

    pub(crate) fn into_names(self) -> Vec<String> {
        self.names
    }
}
