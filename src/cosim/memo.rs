//! Results kept between the runs of one process, by key: the one memo rehabsim keeps (see
//! `ARCHITECTURE.md`). A robot declares one as a `static` and keys it by everything the kept
//! result depends on (Rust's `Debug` prints every number so that it reads back exactly, so a
//! `Debug` rendering of the settings is an exact key).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// The last `capacity` results put in, by key.
pub struct Memo<V: ?Sized> {
    capacity: usize,
    entries: Mutex<VecDeque<(String, Arc<V>)>>,
}

impl<V: ?Sized> Memo<V> {
    /// An empty memo keeping at most `capacity` results.
    pub const fn new(capacity: usize) -> Self {
        Self {
            capacity,
            entries: Mutex::new(VecDeque::new()),
        }
    }

    /// How many results it keeps at most.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The result kept under `key`, if any.
    pub fn get(&self, key: &str) -> Option<Arc<V>> {
        let entries = self.entries.lock().ok()?;
        entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| Arc::clone(v))
    }

    /// Keeps `value` under `key` (once), forgetting the oldest beyond the capacity.
    pub fn put(&self, key: String, value: Arc<V>) {
        if let Ok(mut entries) = self.entries.lock() {
            if entries.iter().any(|(k, _)| *k == key) {
                return;
            }
            entries.push_back((key, value));
            while entries.len() > self.capacity {
                entries.pop_front();
            }
        }
    }

    /// How many results are kept now.
    pub fn len(&self) -> usize {
        self.entries.lock().map(|e| e.len()).unwrap_or(0)
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Forgets everything.
    pub fn clear(&self) {
        if let Ok(mut entries) = self.entries.lock() {
            entries.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_up_to_its_capacity() {
        let m: Memo<[f64]> = Memo::new(2);
        for k in 0..3 {
            m.put(format!("k{k}"), Arc::from(vec![k as f64]));
        }
        assert_eq!(m.len(), 2);
        assert!(m.get("k0").is_none());
        assert_eq!(m.get("k2").map(|v| v[0]), Some(2.0));
        m.clear();
        assert!(m.is_empty());
    }
}
