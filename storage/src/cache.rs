//! A bounded, concurrent cache of decompressed blocks, shared by all query threads.
//!
//! Sharded mutex-protected maps with least-recently-used eviction by a global tick. The
//! byte budget counts resident payloads over all shards (a shard holding more than its
//! share is fine while the total fits: blocks do not hash evenly); an insertion that would
//! exceed it evicts from its own shard (an empty shard still keeps one block, so the total
//! may exceed the budget by one block per shard, at most 1/8 of it). Blocks a query is still reading stay alive through
//! their `Arc` after eviction, so the true peak is the budget plus a few blocks per thread.
//! Two threads missing the same block at once may both decompress it; one copy is kept.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use crate::error::Result;

/// Options of a map's block cache.
#[derive(Debug, Clone, Copy)]
pub struct CacheOptions {
    /// Bytes of decompressed blocks kept resident (raw maps do not use the cache).
    pub budget_bytes: usize,
}

impl Default for CacheOptions {
    fn default() -> Self {
        CacheOptions {
            budget_bytes: 256 << 20,
        }
    }
}

/// Counters of a cache.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheStats {
    pub hits: u64,
    pub misses: u64,
    pub resident_bytes: usize,
    pub resident_blocks: usize,
}

struct Slot {
    data: Arc<[u8]>,
    last_use: u64,
}

#[derive(Default)]
struct Shard {
    slots: HashMap<u32, Slot>,
    bytes: usize,
}

/// The cache.
pub struct BlockCache {
    shards: Box<[Mutex<Shard>]>,
    budget: usize,
    /// Bytes resident over all shards.
    total: AtomicUsize,
    tick: AtomicU64,
    hits: AtomicU64,
    misses: AtomicU64,
}

impl BlockCache {
    /// A cache of `budget` bytes for blocks of about `typical_block` bytes.
    pub fn new(budget: usize, typical_block: usize) -> BlockCache {
        // Enough blocks per shard that sharding does not waste the budget.
        let shards = (budget / typical_block.max(1) / 8).clamp(1, 16);
        BlockCache {
            shards: (0..shards).map(|_| Mutex::new(Shard::default())).collect(),
            budget,
            total: AtomicUsize::new(0),
            tick: AtomicU64::new(0),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    fn shard(&self, block: u32) -> MutexGuard<'_, Shard> {
        let m = &self.shards[block as usize % self.shards.len()];
        // A panic while holding the lock leaves the map consistent (no partial updates).
        m.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The cached block, or `load`ed and inserted (evicting least recently used blocks).
    pub fn get_or_load(
        &self,
        block: u32,
        load: impl FnOnce() -> Result<Vec<u8>>,
    ) -> Result<Arc<[u8]>> {
        let now = self.tick.fetch_add(1, Ordering::Relaxed);
        if let Some(slot) = self.shard(block).slots.get_mut(&block) {
            slot.last_use = now;
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok(slot.data.clone());
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let data: Arc<[u8]> = load()?.into();
        if data.len() > self.budget {
            return Ok(data);
        }
        let mut shard = self.shard(block);
        if let Some(slot) = shard.slots.get(&block) {
            return Ok(slot.data.clone());
        }
        while self.total.load(Ordering::Relaxed) + data.len() > self.budget {
            let Some((&victim, _)) = shard.slots.iter().min_by_key(|(_, s)| s.last_use) else {
                // An empty shard still keeps one block, so no shard starves: the total
                // exceeds the budget by at most a block per shard (shards are chosen so
                // that is at most 1/8 of the budget).
                break;
            };
            if let Some(s) = shard.slots.remove(&victim) {
                shard.bytes -= s.data.len();
                self.total.fetch_sub(s.data.len(), Ordering::Relaxed);
            }
        }
        shard.bytes += data.len();
        self.total.fetch_add(data.len(), Ordering::Relaxed);
        shard.slots.insert(
            block,
            Slot {
                data: data.clone(),
                last_use: now,
            },
        );
        Ok(data)
    }

    /// Current counters.
    pub fn stats(&self) -> CacheStats {
        let mut s = CacheStats {
            hits: self.hits.load(Ordering::Relaxed),
            misses: self.misses.load(Ordering::Relaxed),
            ..Default::default()
        };
        for i in 0..self.shards.len() {
            let sh = self.shards[i].lock().unwrap_or_else(|e| e.into_inner());
            s.resident_bytes += sh.bytes;
            s.resident_blocks += sh.slots.len();
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budget_is_respected_and_lru_evicted() {
        let c = BlockCache::new(1000, 100);
        for b in 0..50u32 {
            let d = c.get_or_load(b, || Ok(vec![b as u8; 100])).unwrap();
            assert_eq!(d[0], b as u8);
            assert!(c.stats().resident_bytes <= 1000);
        }
        let s = c.stats();
        assert_eq!((s.misses, s.hits), (50, 0));
        assert!(s.resident_blocks >= 8, "{s:?}");
        // The most recent block is resident, the first long gone.
        c.get_or_load(49, || panic!("49 must be cached")).unwrap();
        let mut reloaded = false;
        c.get_or_load(0, || {
            reloaded = true;
            Ok(vec![0; 100])
        })
        .unwrap();
        assert!(reloaded);
        // A zero budget caches nothing but still serves.
        let z = BlockCache::new(0, 100);
        assert_eq!(z.get_or_load(1, || Ok(vec![7; 10])).unwrap()[0], 7);
        assert_eq!(z.stats().resident_bytes, 0);
    }
}
