//! Waves of work units: how drivers keep the cache deterministic on any thread count.
//!
//! A unit's records live in a thread-local stack of stores while the unit runs (a stack,
//! so a unit that rayon nests inside another while it waits keeps its own), and are
//! handed back with the unit's results; [`run_units`] merges them into the global cache
//! after each wave, in unit order.

use super::store::Store;
use super::IrradianceCache;
use rayon::prelude::*;
use std::cell::RefCell;

thread_local! {
    /// The running units on this thread: (cache id, the unit's new records).
    static UNITS: RefCell<Vec<(u64, Store)>> = const { RefCell::new(Vec::new()) };
}

/// Calls `f` with the store of the innermost running unit of cache `id`, if the
/// innermost unit on this thread belongs to it.
pub(super) fn with_unit_store(id: u64, f: impl FnOnce(&mut Store)) {
    UNITS.with(|u| {
        if let Some((uid, store)) = u.borrow_mut().last_mut() {
            if *uid == id {
                f(store);
            }
        }
    });
}

/// Runs `f` as one unit of `cache`: returns its result and the records it made.
fn in_unit<T>(cache: &IrradianceCache, f: impl FnOnce() -> T) -> (T, Store) {
    UNITS.with(|u| u.borrow_mut().push((cache.id, cache.unit_store())));
    let out = f();
    let store = UNITS
        .with(|u| u.borrow_mut().pop())
        .map(|(_, s)| s)
        .unwrap_or_else(|| cache.unit_store());
    (out, store)
}

/// Maps `f` over `items` in parallel, results in item order. With a cache, the items are
/// cut into units of `unit` items (traced in order within a unit) and waves of
/// `units_per_wave` units; neither depends on the thread count, so neither does the
/// result. Without a cache this is a plain parallel map.
pub fn run_units<I, T, F>(
    cache: Option<&IrradianceCache>,
    items: &[I],
    unit: usize,
    units_per_wave: usize,
    f: F,
) -> Vec<T>
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
{
    let Some(cache) = cache else {
        return items.par_iter().map(&f).collect();
    };
    let unit = unit.max(1);
    let wave = unit.saturating_mul(units_per_wave.max(1));
    let mut out = Vec::with_capacity(items.len());
    for wave_items in items.chunks(wave) {
        let done: Vec<(Vec<T>, Store)> = wave_items
            .par_chunks(unit)
            .map(|u| in_unit(cache, || u.iter().map(&f).collect()))
            .collect();
        let mut stores = Vec::with_capacity(done.len());
        for (results, store) in done {
            out.extend(results);
            stores.push(store);
        }
        cache.merge(stores);
    }
    out
}
