//! The irradiance cache (RADIANCE's `-aa -ar -af -aw`): ambient values computed by
//! hemisphere sampling are kept as [`Record`]s (value, validity radius, gradients) and
//! interpolated at nearby points, as RADIANCE 5+ does it (`ambient.c`, `ambcomp.c`):
//! each record has two radii and their directions from the Hessian of its hemisphere
//! (`hessian`), is valid inside the ellipse of those radii times `-aa` and within an
//! angle of its normal, weighs by hat functions of both, and is extrapolated by its
//! translational and rotational gradients; radii are clamped between the `-ar` minimum
//! (`cube / ar`) and maximum (`64` times that, at most a fifth of the cube), the larger at
//! most twice the smaller.
//!
//! * [`IrradianceCache`]: the global records behind a lock, with the `-aw` running
//!   average; `lookup` and `insert` are what the ambient calculation calls.
//! * Determinism ([`run_units`]): drivers split their work into fixed *units* (a few
//!   pixels or rays) and run a *wave* of units in parallel. During a wave the global
//!   cache is frozen: each unit sees it plus the records it made itself, and after the
//!   wave the units' records are merged in unit order. Outside a unit (a single caller)
//!   records go straight to the global cache. Threads do not wait for a wave to end:
//!   units of later waves start early and are validated or rerun (`wave`'s doc).
//! * `record`: a record's weight and extrapolation; `store`: records in an octree;
//!   `gradient`: a hemisphere of samples to value and gradients; `hessian`: its hit
//!   points to the two radii; `file`: the `-af` file format.

mod file;
mod gradient;
mod hessian;
mod occluders;
mod record;
mod replay;
mod store;
mod wave;

pub use file::CacheFileError;
pub(crate) use gradient::{estimate, Hemisphere};
pub use hessian::{mesh_terms, HessianRadii, MeshTerms, SampleMesh};
pub use occluders::{occluded_sectors, SampleRing};
pub use record::{Query, Record};
pub use replay::{Made, MadeKey};
#[cfg(test)]
pub(crate) use wave::run_units_forcing_speculation;

/// Replayed records taken on this thread so far (tests).
#[cfg(test)]
pub(crate) fn replay_taken() -> u64 {
    replay::TAKEN.with(|t| t.get())
}
pub use wave::{run_stages, run_units, wave_stats, WaveStats};

use crate::material::{Rgb, FTINY};
use glam::DVec3;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::RwLock;
use store::Store;

/// RADIANCE's assumed average reflectance (`AVGREFL`): the coefficient sample rays of a
/// cached value carry, and the factor by which record weights fall per ambient level.
pub const AVERAGE_REFLECTANCE: f64 = 0.5;

/// The radii and accuracy the cache works with (RADIANCE's `setambres`, `setambacc`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheSettings {
    /// `-aa`.
    pub accuracy: f64,
    /// `cube / -ar` (a tiny positive length with `-ar 0`).
    pub min_radius: f64,
    /// `64 * min_radius`, at most a fifth of the cube.
    pub max_radius: f64,
    /// The cube the octree covers.
    pub origin: DVec3,
    pub size: f64,
}

impl CacheSettings {
    /// Settings for `-aa accuracy -ar resolution` over the scene bounds.
    pub fn new(accuracy: f64, resolution: i32, min: DVec3, max: DVec3) -> CacheSettings {
        let extent = max - min;
        let mut size = extent.max_element();
        if !(size.is_finite() && size > 0.0) {
            size = 1.0;
        }
        let centre = if (min + max).is_finite() {
            (min + max) * 0.5
        } else {
            DVec3::ZERO
        };
        // A little margin so that points on the bounds lie inside the cube.
        size *= 1.0 + 1e-6;
        let origin = centre - DVec3::splat(size * 0.5);
        let (mut min_radius, mut max_radius) = if resolution <= 0 {
            (0.0, size * 0.2)
        } else {
            let m = size / resolution as f64;
            (m, (64.0 * m).min(size * 0.2))
        };
        if min_radius <= FTINY {
            min_radius = 10.0 * FTINY;
        }
        if max_radius <= min_radius {
            max_radius = 64.0 * min_radius;
        }
        CacheSettings {
            accuracy: accuracy.max(0.0),
            min_radius,
            max_radius,
            origin,
            size,
        }
    }

    /// A record's radii, `u` direction and (capped) translational gradient for a record
    /// of `weight`, from its hemisphere's principal radii (`None`: flat, the largest
    /// radius) and gradient (RADIANCE's rules): a radius shrinks to `1/|g|` where the
    /// gradient along it is steep, the smaller radius is at least the minimum, lighter
    /// records reach further (`1/sqrt(weight)`), the larger radius is at most twice the
    /// smaller and both at most the maximum; the gradient is then capped so that it
    /// changes the value by at most 100 % across the ellipse.
    pub fn radii(
        &self,
        principal: Option<HessianRadii>,
        normal: DVec3,
        gradient: DVec3,
        weight: f64,
    ) -> ([f64; 2], DVec3, DVec3) {
        let (mut r, u) = match principal {
            Some(p) if p.radii.iter().all(|x| x.is_finite()) => (p.radii, p.u),
            _ => ([self.max_radius; 2], crate::sampling::basis(normal).0),
        };
        let v = normal.cross(u);
        let (gu, gv) = (gradient.dot(u).abs(), gradient.dot(v).abs());
        if r[0] * gu > 1.0 {
            r[0] = 1.0 / gu;
        }
        if r[1] * gv > 1.0 {
            r[1] = 1.0 / gv;
        }
        r[0] = r[0].min(r[1]);
        if r[0] < self.min_radius {
            r[0] = self.min_radius;
            r[1] = r[1].max(self.min_radius);
        }
        let scale = 1.0 / weight.max(FTINY).sqrt();
        r[0] *= scale;
        r[1] = (r[1] * scale).min(2.0 * r[0]);
        if r[1] > self.max_radius {
            r[1] = self.max_radius;
            r[0] = r[0].min(self.max_radius);
        }
        let mut gradient = gradient;
        let spread = gu * gu * r[0] * r[0] + gv * gv * r[1] * r[1];
        if spread > 1.0 {
            gradient /= spread.sqrt();
        }
        (r, u, gradient)
    }
}

/// Counts of what the cache did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheStats {
    /// Records read from the `-af` file.
    pub loaded: u64,
    /// Records computed in this run.
    pub created: u64,
    /// Lookups answered by interpolation.
    pub interpolated: u64,
    /// Records in the cache now.
    pub records: u64,
}

/// The irradiance cache of one render.
pub struct IrradianceCache {
    settings: CacheSettings,
    global: RwLock<Store>,
    /// Tells this cache's unit scopes from another's on the same thread.
    id: u64,
    loaded: AtomicU64,
    created: AtomicU64,
    interpolated: AtomicU64,
    /// Set once a unit read every record (`-aw`): units stop starting early (`wave`).
    speculation_off: AtomicBool,
    /// How many waves a unit may start ahead ([`wave::LOOKAHEAD_WAVES`], or more where
    /// reruns replay their first attempts' records).
    lookahead: usize,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

impl IrradianceCache {
    /// The cache `params` ask for over the scene bounds: `-aa` above zero with ambient
    /// bounces to cache (`None` otherwise: the ambient calculation is then Monte Carlo).
    pub fn for_params(
        params: &crate::render::RenderParams,
        min: DVec3,
        max: DVec3,
    ) -> Option<IrradianceCache> {
        let a = &params.ambient;
        if !(a.accuracy > FTINY && a.bounces > 0 && a.divisions > 0) {
            return None;
        }
        let settings = CacheSettings::new(a.accuracy, a.resolution, min, max);
        // At one bounce every record's rays end beyond the cache.
        let replayed = a.bounces == 1 && a.value_weight <= 0;
        Some(IrradianceCache::new(settings).with_replayed_reruns(replayed))
    }

    pub fn new(settings: CacheSettings) -> IrradianceCache {
        IrradianceCache {
            global: RwLock::new(Store::new(
                settings.origin,
                settings.size,
                settings.accuracy,
            )),
            settings,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            loaded: AtomicU64::new(0),
            created: AtomicU64::new(0),
            interpolated: AtomicU64::new(0),
            speculation_off: AtomicBool::new(false),
            lookahead: wave::LOOKAHEAD_WAVES,
        }
    }

    /// The cache of a tracer whose every record's rays end beyond the cache (one ambient
    /// bounce, no `-aw` average): a rerun unit replays its first attempt's records, so
    /// units may run further ahead ([`wave::LOOKAHEAD_WAVES_REPLAYED`]).
    pub fn with_replayed_reruns(mut self, replayed: bool) -> IrradianceCache {
        if replayed {
            self.lookahead = wave::LOOKAHEAD_WAVES_REPLAYED;
        }
        self
    }

    pub(crate) fn lookahead(&self) -> usize {
        self.lookahead
    }

    pub fn settings(&self) -> &CacheSettings {
        &self.settings
    }

    pub fn stats(&self) -> CacheStats {
        CacheStats {
            loaded: self.loaded.load(Ordering::Relaxed),
            created: self.created.load(Ordering::Relaxed),
            interpolated: self.interpolated.load(Ordering::Relaxed),
            records: self.read().len() as u64,
        }
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, Store> {
        self.global.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, Store> {
        self.global.write().unwrap_or_else(|e| e.into_inner())
    }

    /// The interpolated value at `position` (unit `normal`) for a ray of ambient depth
    /// `level` and `weight`, or `None` when no record is valid there. `blocked(target)`:
    /// whether the way from `position` to `target` is blocked, for records that may leak
    /// (see `occluders`).
    pub fn lookup(
        &self,
        position: DVec3,
        normal: DVec3,
        level: i32,
        weight: f64,
        blocked: &dyn Fn(DVec3) -> bool,
    ) -> Option<Rgb> {
        let q = Query::new(
            position,
            normal,
            level,
            weight,
            self.settings.accuracy,
            self.settings.min_radius,
        );
        let global = self.read();
        let mut sum = global.sum(&q, true, blocked);
        // Inside a unit: its own records, its lookup log and counters (see `wave`).
        let in_unit = wave::with_unit(self.id, |unit| {
            if !unit.note_lookup(&q, global.records()) {
                return false; // doomed: the unit will be rerun
            }
            let s = unit.store.sum(&q, true, blocked);
            sum.value += s.value;
            sum.weight += s.weight;
            unit.interpolated += (sum.weight > FTINY) as u64;
            true
        });
        drop(global);
        if in_unit == Some(false) {
            return Some(Rgb::BLACK);
        }
        (sum.weight > FTINY).then(|| {
            if in_unit.is_none() {
                self.interpolated.fetch_add(1, Ordering::Relaxed);
            }
            sum.value / sum.weight
        })
    }

    /// Whether the running unit is speculative: what it computes may be wanted by its
    /// rerun (see `replay`).
    pub fn keeps_made(&self) -> bool {
        wave::with_unit(self.id, |unit| unit.log.is_some()).unwrap_or(false)
    }

    /// Keeps a computed value for the running unit's rerun, should it fail.
    pub fn keep_made(&self, made: Made) {
        let mut made = Some(made);
        wave::with_unit(self.id, |unit| {
            if let (Some(m), true) = (made.take(), unit.log.is_some()) {
                unit.made.push(m);
            }
        });
    }

    /// What the running unit's failed first attempt computed under `key`, if anything.
    pub fn take_made(&self, key: &MadeKey) -> Option<Made> {
        wave::with_unit(self.id, |unit| replay::take(&mut unit.replay, key)).flatten()
    }

    /// Stores a new record: in the current unit's list inside a wave, else globally.
    pub fn insert(&self, record: Record) {
        let mut record = Some(record);
        wave::with_unit(self.id, |unit| {
            if let Some(r) = record.take() {
                unit.created += 1;
                unit.store.insert(r);
            }
        });
        if let Some(r) = record {
            self.created.fetch_add(1, Ordering::Relaxed);
            self.write().insert(r);
        }
    }

    /// The `-av` value averaged with the cache's values for `-aw weight` (RADIANCE's
    /// log average: `exp((w ln|av| + sum ln|v|) / (w + n))`, in the colour of `-av`, or
    /// grey when `-av` is black).
    pub fn average_value(&self, av: Rgb, weight: i32) -> Rgb {
        if weight <= 0 {
            return av;
        }
        let (mut sum, mut n) = self.read().log_average();
        wave::with_unit(self.id, |unit| {
            unit.note_full_read();
            let (s, c) = unit.store.log_average();
            sum += s;
            n += c;
        });
        if n == 0 {
            return av;
        }
        let l = av.bright();
        if l > FTINY {
            let mean = ((l.ln() * weight as f64 + sum) / (weight as f64 + n as f64)).exp();
            av * (mean / l)
        } else {
            Rgb::gray((sum / n as f64).exp())
        }
    }

    /// Adds the records of an `-af` file (see `file.rs`); returns how many.
    pub fn load_file(&self, path: &Path) -> Result<u64, CacheFileError> {
        let records = file::read(path)?;
        let n = records.len() as u64;
        let mut g = self.write();
        for r in records {
            g.insert(r);
        }
        self.loaded.fetch_add(n, Ordering::Relaxed);
        Ok(n)
    }

    /// Writes every record (loaded and new) to `path`, beside and renamed into place.
    pub fn save_file(&self, path: &Path, header: &str) -> Result<(), CacheFileError> {
        let g = self.read();
        file::write(path, header, g.records())
    }

    /// Merges the records of finished units, in unit order.
    fn merge(&self, units: Vec<Store>) {
        if units.iter().all(|u| u.len() == 0) {
            return;
        }
        let mut g = self.write();
        for u in units {
            for r in u.records() {
                g.insert(r.clone());
            }
        }
    }

    fn unit_store(&self) -> Store {
        self.read().empty_like()
    }
}

#[cfg(test)]
mod tests;
