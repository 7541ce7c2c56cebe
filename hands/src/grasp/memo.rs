//! Simulation results remembered for the process: a simulation that starts from a reset state
//! is deterministic, so the same scene text and the same input bits give the same result.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// A scene's MJCF hash and the exact bits of the simulation's input.
pub(super) type Key = (u64, Vec<u64>);

/// Results by [`Key`], shared by every scene and thread of the process.
pub(super) struct Memo<V>(OnceLock<Mutex<HashMap<Key, V>>>);

impl<V: Clone> Memo<V> {
    pub(super) const fn new() -> Self {
        Self(OnceLock::new())
    }

    /// The result kept for `key`, or `simulate`'s, kept. The lock is not held while it runs,
    /// so two threads may simulate the same key once each (with the same result).
    pub(super) fn get_or(&self, key: Key, simulate: impl FnOnce() -> V) -> V {
        let map = self.0.get_or_init(Default::default);
        if let Some(v) = map.lock().ok().and_then(|m| m.get(&key).cloned()) {
            return v;
        }
        let v = simulate();
        if let Ok(mut m) = map.lock() {
            m.insert(key, v.clone());
        }
        v
    }
}
