//! Node interning: lowercase node names → dense indices, in order of first appearance.
//! Ground (`0`, alias `gnd`) is not interned: it is `None`. `00` is an ordinary node.

use super::names::NameMap;
use super::Node;

/// True for the names that mean ground (the name must already be lowercase).
pub(crate) fn is_ground(lower: &str) -> bool {
    lower == "0" || lower == "gnd"
}

/// Interned node names; the map's value is the node number.
#[derive(Debug, Default)]
pub(crate) struct NodeTable {
    index: NameMap<String, usize>,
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
        let i = self.index.len();
        self.index.insert(lower.to_string(), i);
        Some(i)
    }

    /// The node index of an existing, non-ground node.
    pub(crate) fn get(&self, lower: &str) -> Option<usize> {
        self.index.get(lower).copied()
    }

    /// The names, index = node number.
    pub(crate) fn into_names(self) -> Vec<String> {
        let mut names = vec![String::new(); self.index.len()];
        for (name, i) in self.index {
            if let Some(slot) = names.get_mut(i) {
                *slot = name;
            }
        }
        names
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_in_order_of_first_use() {
        let mut t = NodeTable::default();
        let seen: Vec<Node> = ["b", "a", "0", "b", "gnd", "00", "a"]
            .iter()
            .map(|n| t.intern(n))
            .collect();
        assert_eq!(
            seen,
            [Some(0), Some(1), None, Some(0), None, Some(2), Some(1)]
        );
        assert_eq!(t.get("00"), Some(2));
        assert_eq!(t.get("0"), None);
        assert_eq!(t.into_names(), ["b", "a", "00"]);
    }
}
