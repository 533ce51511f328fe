//! In-memory caches of the request path, each an LRU bounded in bytes:
//! finished PNGs (a repeated request costs nothing) and parsed structures
//! (a structure rendered again at a new viewport — the interactive and
//! animation case — skips parsing).

use std::sync::{Arc, Mutex};

use lru::LruCache;

use crate::structure::Structure;

/// What an entry costs in memory, roughly.
pub trait Weigh {
    fn bytes(&self) -> usize;
}

impl Weigh for Arc<Structure> {
    fn bytes(&self) -> usize {
        self.frames.iter().map(|f| f.bytes()).sum::<usize>() + 1024
    }
}

/// An LRU keyed by a sha256, holding at most `max_bytes` of values.
pub struct BoundedLru<V> {
    inner: Mutex<(LruCache<[u8; 32], V>, usize)>,
    max_bytes: usize,
}

impl<V: Clone + Weigh> BoundedLru<V> {
    pub fn new(max_bytes: usize) -> BoundedLru<V> {
        BoundedLru {
            inner: Mutex::new((LruCache::unbounded(), 0)),
            max_bytes,
        }
    }

    pub fn get(&self, key: &[u8; 32]) -> Option<V> {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        g.0.get(key).cloned()
    }

    pub fn put(&self, key: [u8; 32], value: V) {
        let size = value.bytes();
        if size > self.max_bytes {
            return;
        }
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(old) = g.0.put(key, value) {
            g.1 -= old.bytes();
        }
        g.1 += size;
        while g.1 > self.max_bytes {
            match g.0.pop_lru() {
                Some((_, v)) => g.1 -= v.bytes(),
                None => break,
            }
        }
    }

    /// Bytes held now.
    pub fn held(&self) -> usize {
        self.inner.lock().unwrap_or_else(|p| p.into_inner()).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone)]
    struct Blob(usize);
    impl Weigh for Blob {
        fn bytes(&self) -> usize {
            self.0
        }
    }

    #[test]
    fn evicts_least_recently_used_to_stay_within_bytes() {
        let c = BoundedLru::new(100);
        c.put([1; 32], Blob(40));
        c.put([2; 32], Blob(40));
        assert!(c.get(&[1; 32]).is_some()); // 1 is now the most recent
        c.put([3; 32], Blob(40));
        assert!(c.get(&[2; 32]).is_none(), "2 was least recently used");
        assert!(c.get(&[1; 32]).is_some() && c.get(&[3; 32]).is_some());
        assert_eq!(c.held(), 80);
        c.put([4; 32], Blob(101)); // larger than the whole cache: not kept
        assert!(c.get(&[4; 32]).is_none());
        c.put([3; 32], Blob(10)); // replacing an entry re-weighs it
        assert_eq!(c.held(), 50);
    }
}
