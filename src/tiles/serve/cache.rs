//! An in-memory least-recently-used cache bounded in bytes (not entries), for rendered tiles
//! (a 512 px tile weighs ~4× a 256 px one, so an entry count would not bound memory) and glide
//! tables (`http::glide_tables`).
//!
//! Lookups and inserts are O(log n): a hash map from key to (value, last-use tick) plus an
//! ordered map from tick to key for eviction. Values are shared (`Arc`), so a hit is a pointer
//! copy. Not internally synchronised: wrap it in a `Mutex` to share it.

use std::collections::{BTreeMap, HashMap};
use std::hash::Hash;
use std::sync::Arc;

/// What a cached value weighs against the cache's capacity.
pub trait Weigh {
    /// Bytes the value holds.
    fn weight_bytes(&self) -> usize;
}

impl Weigh for [u8] {
    fn weight_bytes(&self) -> usize {
        self.len()
    }
}

/// A byte-bounded LRU cache of shared values (byte blobs unless told otherwise).
#[derive(Debug)]
pub struct ByteLru<K, V: ?Sized = [u8]> {
    capacity_bytes: usize,
    used_bytes: usize,
    tick: u64,
    entries: HashMap<K, (Arc<V>, u64)>,
    by_age: BTreeMap<u64, K>,
}

impl<K: Clone + Eq + Hash, V: Weigh + ?Sized> ByteLru<K, V> {
    /// An empty cache holding at most `capacity_bytes` bytes of values.
    pub fn new(capacity_bytes: usize) -> Self {
        ByteLru {
            capacity_bytes,
            used_bytes: 0,
            tick: 0,
            entries: HashMap::new(),
            by_age: BTreeMap::new(),
        }
    }

    /// The value for `key`, marking it most recently used.
    pub fn get(&mut self, key: &K) -> Option<Arc<V>> {
        self.tick += 1;
        let tick = self.tick;
        let (value, last) = self.entries.get_mut(key)?;
        self.by_age.remove(last);
        *last = tick;
        self.by_age.insert(tick, key.clone());
        Some(value.clone())
    }

    /// Store `value` under `key`, evicting least recently used entries until it fits. A value
    /// larger than the whole capacity is not stored.
    pub fn insert(&mut self, key: K, value: Arc<V>) {
        self.remove(&key);
        let weight = value.weight_bytes();
        if weight > self.capacity_bytes {
            return;
        }
        while self.used_bytes + weight > self.capacity_bytes {
            let Some((_, oldest)) = self.by_age.pop_first() else {
                break;
            };
            if let Some((v, _)) = self.entries.remove(&oldest) {
                self.used_bytes -= v.weight_bytes();
            }
        }
        self.tick += 1;
        self.used_bytes += weight;
        self.by_age.insert(self.tick, key.clone());
        self.entries.insert(key, (value, self.tick));
    }

    /// The value for `key`, leaving its age as it is.
    pub fn peek(&self, key: &K) -> Option<&Arc<V>> {
        self.entries.get(key).map(|(v, _)| v)
    }

    /// Swap the value of a present `key` for `value`, keeping its age; no-op when absent. A
    /// heavier value evicts older entries as [`ByteLru::insert`] does.
    pub fn replace(&mut self, key: K, value: Arc<V>) {
        let Some(tick) = self.entries.get(&key).map(|(_, t)| *t) else {
            return;
        };
        self.insert(key.clone(), value);
        if let Some(now) = self.entries.get_mut(&key) {
            self.by_age.remove(&now.1);
            now.1 = tick;
            self.by_age.insert(tick, key);
        }
    }

    /// Drop `key` if present.
    pub fn remove(&mut self, key: &K) {
        if let Some((v, tick)) = self.entries.remove(key) {
            self.by_age.remove(&tick);
            self.used_bytes -= v.weight_bytes();
        }
    }

    /// Drop every entry whose key `keep` refuses.
    pub fn retain(&mut self, keep: impl Fn(&K) -> bool) {
        let gone: Vec<K> = self.entries.keys().filter(|k| !keep(k)).cloned().collect();
        for k in gone {
            self.remove(&k);
        }
    }

    /// The capacity, bytes.
    pub fn capacity_bytes(&self) -> usize {
        self.capacity_bytes
    }

    /// Bytes currently held.
    pub fn used_bytes(&self) -> usize {
        self.used_bytes
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the cache is empty.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn blob(n: usize) -> Arc<[u8]> {
        vec![0u8; n].into()
    }

    #[test]
    fn evicts_the_least_recently_used_first() {
        let mut c = ByteLru::new(100);
        c.insert("a", blob(40));
        c.insert("b", blob(40));
        assert!(c.get(&"a").is_some()); // b is now the oldest
        c.insert("c", blob(40));
        assert!(c.get(&"b").is_none());
        assert!(c.get(&"a").is_some() && c.get(&"c").is_some());
        assert_eq!(c.used_bytes(), 80);
    }

    #[test]
    fn oversized_values_are_not_stored_and_replacing_updates_the_size() {
        let mut c = ByteLru::new(10);
        c.insert(1, blob(11));
        assert!(c.is_empty());
        c.insert(1, blob(6));
        c.insert(1, blob(4));
        assert_eq!((c.len(), c.used_bytes()), (1, 4));
    }

    #[test]
    fn a_replaced_value_keeps_its_age_and_an_absent_key_is_not_added() {
        let mut c = ByteLru::new(100);
        c.insert("a", blob(40));
        c.insert("b", blob(40));
        c.replace("a", blob(10));
        assert_eq!(c.used_bytes(), 50);
        assert_eq!(c.peek(&"a").map(|v| v.len()), Some(10));
        c.replace("z", blob(10));
        assert!(c.peek(&"z").is_none());
        // "a" is still the oldest (peek does not touch): the next insert that needs room evicts it.
        c.insert("c", blob(55));
        assert!(c.peek(&"a").is_none() && c.peek(&"b").is_some());
        assert_eq!(c.used_bytes(), 95);
    }

    #[test]
    fn retain_drops_the_refused_keys_and_their_bytes() {
        let mut c = ByteLru::new(100);
        for (k, n) in [(1, 10), (2, 20), (3, 30)] {
            c.insert(k, blob(n));
        }
        c.retain(|k| *k != 2);
        assert_eq!((c.len(), c.used_bytes()), (2, 40));
        assert!(c.get(&2).is_none() && c.get(&3).is_some());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(6), ..ProptestConfig::default() })]
        #[test]
        fn never_exceeds_capacity(ops in proptest::collection::vec((0u8..20, 0usize..70), 1..200)) {
            let mut c = ByteLru::new(200);
            for (k, n) in ops {
                if n % 3 == 0 { let _ = c.get(&k); } else { c.insert(k, blob(n)); }
                prop_assert!(c.used_bytes() <= 200);
                let sum: usize = c.entries.values().map(|(v, _)| v.len()).sum();
                prop_assert_eq!(sum, c.used_bytes());
                prop_assert_eq!(c.entries.len(), c.by_age.len());
            }
        }
    }
}
