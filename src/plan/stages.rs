//! Prepared stages kept between calls. A [`Stage`] depends only on the
//! model (robot, gait, terrain, sampling), and preparing one costs more than
//! evaluating a hip on it, so repeated `evaluate` calls on one model share
//! it. The cache is bounded and drops the least recently used stage.

use crate::model::Model;
use crate::plan::evaluate::Stage;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// Stages kept by [`shared`].
pub const CAPACITY: usize = 64;

/// A bounded map from a model to its prepared stage.
#[derive(Debug)]
pub struct StageCache {
    capacity: usize,
    entries: Mutex<Entries>,
    hits: AtomicU64,
    misses: AtomicU64,
}

#[derive(Debug, Default)]
struct Entries {
    /// Key: [`key`] of the model.
    map: HashMap<Vec<u8>, (Arc<Stage>, u64)>,
    clock: u64,
}

impl StageCache {
    pub fn new(capacity: usize) -> StageCache {
        StageCache {
            capacity: capacity.max(1),
            entries: Mutex::default(),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// The stage of `model`, prepared now unless it is kept.
    pub fn stage(&self, model: &Model) -> Arc<Stage> {
        let key = key(model);
        if let Some(stage) = self.lookup(&key) {
            return stage;
        }
        // Prepared outside the lock: other calls go on meanwhile.
        self.misses.fetch_add(1, Ordering::Relaxed);
        let stage = Arc::new(Stage::new(model));
        let mut e = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        if e.map.len() >= self.capacity && !e.map.contains_key(&key) {
            let oldest = e
                .map
                .iter()
                .min_by_key(|(_, (_, used))| *used)
                .map(|(k, _)| k.clone());
            if let Some(k) = oldest {
                e.map.remove(&k);
            }
        }
        let now = e.clock;
        e.map.insert(key, (Arc::clone(&stage), now));
        stage
    }

    /// The stage of `model` if it is kept (a hit), else `None` and nothing
    /// counted: the caller prepares it with [`Self::stage`].
    pub fn kept(&self, model: &Model) -> Option<Arc<Stage>> {
        self.lookup(&key(model))
    }

    fn lookup(&self, key: &[u8]) -> Option<Arc<Stage>> {
        let mut e = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        e.clock += 1;
        let now = e.clock;
        let (stage, used) = e.map.get_mut(key)?;
        *used = now;
        self.hits.fetch_add(1, Ordering::Relaxed);
        Some(Arc::clone(stage))
    }

    /// `(hits, misses)` so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }

    /// How many stages are kept.
    pub fn len(&self) -> usize {
        self.entries
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .map
            .len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The cache key of `model`: the whole model in CBOR, which writes each
/// f64 in the shortest form that reads back to the same bits (the sign of
/// a zero included), about a quarter of the cost of its `Debug` text.
fn key(model: &Model) -> Vec<u8> {
    let mut out = Vec::with_capacity(1024);
    ciborium::into_writer(model, &mut out).expect("a model writes to memory");
    out
}

/// The process' cache, shared by every transport and the CLI.
pub fn shared() -> &'static StageCache {
    static CACHE: OnceLock<StageCache> = OnceLock::new();
    CACHE.get_or_init(|| StageCache::new(CAPACITY))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Preset, Robot, Sampling};

    #[test]
    fn keeps_stages_per_model_and_drops_the_least_recently_used() {
        let model = |preset: Preset, dt: f64| {
            let s = Sampling {
                dt,
                ..Sampling::default()
            };
            Model::new(Robot::default(), preset.gait(), s).unwrap()
        };
        let cache = StageCache::new(2);
        let (a, b, c) = (
            model(Preset::PaperFig7, 0.005),
            model(Preset::PaperFig8, 0.005),
            model(Preset::PaperFig7, 0.01),
        );
        let first = cache.stage(&a);
        assert!(Arc::ptr_eq(&first, &cache.stage(&a)));
        cache.stage(&b);
        assert_eq!(cache.counts(), (1, 2));
        // `b` is newer than `a`, so `c` drops `a`.
        cache.stage(&c);
        assert_eq!(cache.len(), 2);
        assert!(!Arc::ptr_eq(&first, &cache.stage(&a)));
        assert_eq!(cache.counts(), (1, 4));
        // A model differing in the sign of a zero is another model.
        let mut d = a;
        d.ground.rise = -0.0;
        assert_eq!(a.ground.rise.to_bits(), 0);
        assert_ne!(key(&a), key(&d));
        // The kept stage is the one a fresh preparation gives.
        assert_eq!(
            format!("{:?}", cache.stage(&b)),
            format!("{:?}", Stage::new(&b))
        );
    }
}
