//! Helpers for the name maps of elaboration, which touch every element and node name:
//!
//! - [`lowercase`]: `str::to_lowercase`, but without allocating when the name is already
//!   lowercase ASCII (the common case), and with an ASCII-only fast path otherwise;
//! - [`NameMap`] / [`NameSet`]: `HashMap` / `HashSet` with an FxHash-style hasher
//!   ([`FastHash`]), several times cheaper than the default SipHash on short names.
//!
//! The default hasher is randomly keyed to resist hash flooding (an attacker choosing keys
//! that all collide). The keys here come from the user's own netlist, so flooding would only
//! slow down the user's own run: a fast unkeyed hash is the better trade. No result depends on
//! the iteration order of these maps (it would be random with the default hasher too).

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// `name.to_lowercase()`, borrowed when that would not change it.
pub(crate) fn lowercase(name: &str) -> Cow<'_, str> {
    // One pass for the common case: ASCII without an uppercase letter.
    if name
        .bytes()
        .all(|b| b.is_ascii() && !b.is_ascii_uppercase())
    {
        Cow::Borrowed(name)
    } else if name.is_ascii() {
        Cow::Owned(name.to_ascii_lowercase())
    } else {
        // Full Unicode case mapping (`İ`, final sigma, …): only `to_lowercase` gets it right.
        Cow::Owned(name.to_lowercase())
    }
}

/// A `HashMap` keyed by names, with [`FastHash`].
pub(crate) type NameMap<K, V> = HashMap<K, V, BuildHasherDefault<FastHash>>;

/// A `HashSet` of names, with [`FastHash`].
pub(crate) type NameSet<T> = HashSet<T, BuildHasherDefault<FastHash>>;

/// FxHash (the multiply-rotate hash of rustc and Firefox), eight bytes at a time, with
/// rustc-hash 2's final rotation: not keyed,
/// not collision resistant (see the module documentation for why that is fine here).
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct FastHash {
    hash: u64,
}

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl FastHash {
    fn add(&mut self, word: u64) {
        self.hash = (self.hash.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for FastHash {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for chunk in &mut chunks {
            let mut word = [0u8; 8];
            word.copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut word = [0u8; 8];
            word[..rest.len()].copy_from_slice(rest);
            // The length keeps "a" and "a\0" apart.
            self.add(u64::from_le_bytes(word) ^ ((rest.len() as u64) << 59));
        }
    }

    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }

    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }

    fn finish(&self) -> u64 {
        // The low bits of a product depend only on the low bits of its factors, and the table
        // picks buckets with the low bits: rotate the well-mixed high bits down (as
        // rustc-hash 2 does), or names differing only past their first bytes collide.
        self.hash.rotate_left(26)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::BuildHasher;

    #[test]
    fn lowercase_equals_to_lowercase() {
        for name in [
            "",
            "r1",
            "R1",
            "n0",
            "Rload",
            "X1.N2",
            "l.x1.l1",
            "gnd",
            "GND",
            "a_B-c",
            "µ1",
            "Ärm",
            "ÉCOLE",
            "İstanbul",
            "ΣΑΣ",
            "straße",
            "ǅ",
            "ﬃ",
            "n\u{301}",
        ] {
            assert_eq!(lowercase(name), name.to_lowercase(), "{name}");
        }
    }

    #[test]
    fn lowercase_borrows_only_when_nothing_changes() {
        assert!(matches!(lowercase("n1.x2"), Cow::Borrowed("n1.x2")));
        assert!(matches!(lowercase("N1"), Cow::Owned(_)));
        assert!(matches!(lowercase("é"), Cow::Owned(_)));
    }

    #[test]
    fn hash_separates_names_and_maps_work() {
        let hash = |s: &str| BuildHasherDefault::<FastHash>::default().hash_one(s);
        let names = [
            "",
            "a",
            "b",
            "a\0",
            "ab",
            "ba",
            "n1",
            "n10",
            "n100000",
            "m99999",
            "abcdefgh",
            "abcdefghi",
            "abcdefgh\0",
        ];
        for (i, a) in names.iter().enumerate() {
            assert_eq!(hash(a), hash(a));
            for b in &names[i + 1..] {
                assert_ne!(hash(a), hash(b), "{a:?} vs {b:?}");
            }
        }
        // Buckets come from the low bits: 65536 names like those of a ladder deck must fill
        // about as many of 65536 buckets as random hashes would (1 - 1/e: 41427).
        let buckets: NameSet<u64> = (0..65_536)
            .map(|i| hash(&format!("n{i}")) & 0xffff)
            .collect();
        assert!(buckets.len() > 40_000, "{} buckets", buckets.len());
        let mut map: NameMap<String, usize> = NameMap::default();
        for i in 0..10_000 {
            map.insert(format!("n{i}"), i);
        }
        assert_eq!(map.len(), 10_000);
        assert!((0..10_000).all(|i| map.get(format!("n{i}").as_str()) == Some(&i)));
        assert_eq!(map.get("n10000"), None);
    }
}
