//! [`Gatherer`]: irradiance estimates from one photon map at surface points.
//!
//! An estimate of bandwidth k gathers the k+1 nearest photons whose stored normal faces
//! the query normal (and, in a caustic map, that are caustic) within the search radius, and
//! divides the flux of the k inner ones by the disc reaching the (k+1)-th: unbiased for a
//! uniform density (see [`super::density`]), with relative standard deviation
//! `1/sqrt(k-1)`. A *short* gather (fewer photons within the search radius) divides all it
//! found by the disc of the search radius, the unbiased fixed-radius estimate. Precomputed
//! maps give the irradiance of the nearest photon facing the same way.
//!
//! The search radius: `-am` when given; else 100 (k+1) d^2 / N as RADIANCE derives it, d
//! the RMS photon distance from the map's centre of gravity and N its photons (about ten
//! times the radius of an estimate at mean density). RADIANCE then adapts it as lookups go
//! (shrinking after runs of full lookups); ours stays fixed, so an estimate does not depend
//! on the order or thread of earlier lookups. An irradiance threshold (`-apgt`, `-apct`)
//! caps it at the radius where k photons of the map's mean flux give that irradiance.

use super::bias;
use super::density::disc_irradiance;
use super::stats::{GatherStats, StatsRegistry};
use radphoton_storage::{MapKind, Neighbours, Photon, PhotonFlags, PhotonMap};
use std::cell::RefCell;
use std::f64::consts::PI;

/// A photon counts for a query when its normal is within about 75 degrees of the query's
/// (the back of a thin surface and the walls meeting at a corner do not count).
pub const NORMAL_MIN_COS: f64 = 0.25;

/// RADIANCE's factor of the automatic search radius (squared, per photon of bandwidth).
const AUTO_RADIUS_FACTOR: f64 = 100.0;

thread_local! {
    /// One result buffer per thread, shared by every map (a gather holds it briefly).
    static FOUND: RefCell<Neighbours> = RefCell::new(Neighbours::new());
}

/// Estimates from one map.
pub struct Gatherer {
    map: PhotonMap,
    kind: MapKind,
    min: usize,
    max: usize,
    radius2: f64,
    stats: StatsRegistry,
}

impl Gatherer {
    /// A gatherer of bandwidth `min..=max` photons (equal: no bias compensation), search
    /// radius `max_radius` (0 = automatic) and irradiance threshold `threshold` (0 = none).
    pub fn new(
        map: PhotonMap,
        min: usize,
        max: usize,
        max_radius: f64,
        threshold: f64,
    ) -> Gatherer {
        let h = map.header();
        let kind = h.kind;
        let max = max.max(1);
        let min = min.clamp(1, max);
        let mut radius2 = if max_radius > 0.0 {
            max_radius * max_radius
        } else if kind == MapKind::PrecomputedGlobal || h.photon_count == 0 {
            f64::INFINITY
        } else {
            AUTO_RADIUS_FACTOR * (max + 1) as f64 * h.mean_distance * h.mean_distance
                / h.photon_count as f64
        };
        if radius2.is_nan() || radius2 <= 0.0 {
            // A map of photons all on one point: no radius can be derived.
            radius2 = f64::INFINITY;
        }
        let flux = h.average_flux_grey();
        if threshold > 0.0 && flux > 0.0 && kind != MapKind::PrecomputedGlobal {
            radius2 = radius2.min(max as f64 * flux / (PI * threshold));
        }
        Gatherer {
            map,
            kind,
            min,
            max,
            radius2,
            stats: StatsRegistry::new(),
        }
    }

    pub fn kind(&self) -> MapKind {
        self.kind
    }

    pub fn map(&self) -> &PhotonMap {
        &self.map
    }

    /// `(min, max)` photons per estimate.
    pub fn bandwidth(&self) -> (usize, usize) {
        (self.min, self.max)
    }

    /// The search radius (infinite when unlimited).
    pub fn search_radius(&self) -> f64 {
        self.radius2.sqrt()
    }

    /// The statistics of the estimates so far, all threads merged.
    pub fn stats(&self) -> GatherStats {
        self.stats.total()
    }

    /// Irradiance (W/m^2, RGB) at `pos` on a surface facing unit `normal`.
    pub fn irradiance(
        &self,
        pos: [f64; 3],
        normal: [f64; 3],
    ) -> radphoton_storage::Result<[f64; 3]> {
        let caustic_only = self.kind == MapKind::Caustic;
        let filter = |p: &Photon| {
            let d = p.dir[0] as f64 * normal[0]
                + p.dir[1] as f64 * normal[1]
                + p.dir[2] as f64 * normal[2];
            d > NORMAL_MIN_COS && (!caustic_only || p.flags & PhotonFlags::CAUSTIC != 0)
        };
        FOUND.with(|cell| {
            let mut found = cell.borrow_mut();
            if self.kind == MapKind::PrecomputedGlobal {
                self.map.knn(pos, 1, self.radius2, filter, &mut found)?;
                let e = found
                    .as_slice()
                    .first()
                    .map_or([0.0; 3], |n| n.photon.flux.map(f64::from));
                let n = found.len();
                self.stats.with(|s| s.record(n, n == 0, 0.0));
                return Ok(e);
            }
            // k inner photons and the one fixing the radius.
            self.map
                .knn(pos, self.max + 1, self.radius2, filter, &mut found)?;
            let (e, photons, short) = self.estimate(found.as_slice());
            let error = 1.0 / ((photons.max(2) - 1) as f64).sqrt();
            self.stats.with(|s| s.record(photons, short, error));
            Ok(e)
        })
    }

    /// The estimate from `found` (nearest first): irradiance, photons whose flux it used,
    /// and whether the gather was short.
    fn estimate(&self, found: &[radphoton_storage::Neighbour]) -> ([f64; 3], usize, bool) {
        if found.len() <= self.max {
            // Short: every photon within the search radius over its disc. Without a finite
            // radius (fewer photons in the whole map), the disc of the farthest one.
            if self.radius2.is_finite() {
                let mut sum = [0.0f64; 3];
                for n in found {
                    for (s, f) in sum.iter_mut().zip(n.photon.flux) {
                        *s += f as f64;
                    }
                }
                let area = PI * self.radius2;
                return (sum.map(|s| s / area), found.len(), true);
            }
            return (disc_irradiance(found), found.len().saturating_sub(1), true);
        }
        if self.min == self.max {
            return (disc_irradiance(found), self.max, false);
        }
        let b = bias::compensate(found, self.min + 1, self.max + 1);
        (b.irradiance, b.photons.saturating_sub(1), false)
    }
}
