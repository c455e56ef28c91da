//! Gathering statistics (`-t`): photons per estimate, short gathers and the estimated
//! relative error, counted per thread without contention and merged when reported.
//!
//! Each thread registers one slot per map the first time it gathers from it; a slot's
//! mutex is only ever contended by the reporter, so the hot loop takes an uncontended lock.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Counters of one map's estimates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GatherStats {
    /// Density estimates made.
    pub estimates: u64,
    /// Estimates that found fewer photons than their bandwidth within the search radius.
    pub short: u64,
    /// Estimates that found no photon at all.
    pub empty: u64,
    pub photons_min: u64,
    pub photons_max: u64,
    pub photons_sum: u64,
    /// Estimated relative error of the estimates (see [`GatherStats::record`]): with bias
    /// compensation the operator's signed deviation from its running average
    /// ([`super::bias::BiasEstimate::error`]), with a fixed bandwidth the estimate's
    /// relative noise `1/sqrt(k-1)`.
    pub error_min: f64,
    pub error_max: f64,
    pub error_sum_sq: f64,
}

impl GatherStats {
    /// Counts one estimate of `photons` photons with `error` its estimated relative error.
    pub fn record(&mut self, photons: usize, short: bool, error: f64) {
        let n = photons as u64;
        if self.estimates == 0 {
            self.photons_min = n;
            self.photons_max = n;
            self.error_min = error;
            self.error_max = error;
        } else {
            self.photons_min = self.photons_min.min(n);
            self.photons_max = self.photons_max.max(n);
            self.error_min = self.error_min.min(error);
            self.error_max = self.error_max.max(error);
        }
        self.estimates += 1;
        self.photons_sum += n;
        self.short += short as u64;
        self.empty += (photons == 0) as u64;
        self.error_sum_sq += error * error;
    }

    /// Adds another thread's counters.
    pub fn merge(&mut self, o: &GatherStats) {
        if o.estimates == 0 {
            return;
        }
        if self.estimates == 0 {
            *self = *o;
            return;
        }
        self.estimates += o.estimates;
        self.short += o.short;
        self.empty += o.empty;
        self.photons_min = self.photons_min.min(o.photons_min);
        self.photons_max = self.photons_max.max(o.photons_max);
        self.photons_sum += o.photons_sum;
        self.error_min = self.error_min.min(o.error_min);
        self.error_max = self.error_max.max(o.error_max);
        self.error_sum_sq += o.error_sum_sq;
    }

    pub fn photons_avg(&self) -> f64 {
        if self.estimates == 0 {
            0.0
        } else {
            self.photons_sum as f64 / self.estimates as f64
        }
    }

    pub fn error_rms(&self) -> f64 {
        if self.estimates == 0 {
            0.0
        } else {
            (self.error_sum_sq / self.estimates as f64).sqrt()
        }
    }

    /// The photon map manual's section 5.3 line (`kind` is `global`, `caustic`, ...):
    /// `Nmin/Nmax/Navg kind photons/estimate, Emin/Emax/Erms% error`, with our counts of
    /// estimates and short gathers after it.
    pub fn line(&self, kind: &str) -> String {
        format!(
            "{}/{}/{:.1} {kind} photons/estimate, {:.2}/{:.2}/{:.2}% error ({} estimates, {} short, {} empty)",
            self.photons_min,
            self.photons_max,
            self.photons_avg(),
            100.0 * self.error_min,
            100.0 * self.error_max,
            100.0 * self.error_rms(),
            self.estimates,
            self.short,
            self.empty,
        )
    }
}

type Slot = Arc<Mutex<GatherStats>>;

/// The per-thread slots of one map.
pub struct StatsRegistry {
    id: u64,
    slots: Mutex<Vec<Slot>>,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

thread_local! {
    /// This thread's slots, by registry id (a render has at most a few maps).
    static LOCAL: RefCell<Vec<(u64, Slot)>> = const { RefCell::new(Vec::new()) };
}

impl Default for StatsRegistry {
    fn default() -> Self {
        StatsRegistry::new()
    }
}

impl StatsRegistry {
    pub fn new() -> StatsRegistry {
        StatsRegistry {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            slots: Mutex::new(Vec::new()),
        }
    }

    /// Runs `f` on this thread's counters.
    pub fn with(&self, f: impl FnOnce(&mut GatherStats)) {
        let slot = LOCAL.with(|local| {
            let mut local = local.borrow_mut();
            if let Some((_, s)) = local.iter().find(|(id, _)| *id == self.id) {
                return s.clone();
            }
            let s: Slot = Arc::default();
            self.slots
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(s.clone());
            // Forget slots of registries that are gone (only this thread still holds them).
            local.retain(|(_, s)| Arc::strong_count(s) > 1);
            local.push((self.id, s.clone()));
            s
        });
        f(&mut slot.lock().unwrap_or_else(|e| e.into_inner()));
    }

    /// All threads' counters merged.
    pub fn total(&self) -> GatherStats {
        let mut t = GatherStats::default();
        for s in self.slots.lock().unwrap_or_else(|e| e.into_inner()).iter() {
            t.merge(&s.lock().unwrap_or_else(|e| e.into_inner()));
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_merge_across_threads() {
        let reg = StatsRegistry::new();
        std::thread::scope(|s| {
            for t in 0..3 {
                let reg = &reg;
                s.spawn(move || {
                    for i in 0..10 {
                        reg.with(|st| st.record(10 + t * 10 + i, i == 0, 0.1));
                    }
                });
            }
        });
        let t = reg.total();
        assert_eq!(t.estimates, 30);
        assert_eq!(t.short, 3);
        assert_eq!(t.photons_min, 10);
        assert_eq!(t.photons_max, 39);
        assert!((t.photons_avg() - 24.5).abs() < 1e-12);
        assert!((t.error_rms() - 0.1).abs() < 1e-12);
        assert!(t
            .line("global")
            .starts_with("10/39/24.5 global photons/estimate"));
    }
}
