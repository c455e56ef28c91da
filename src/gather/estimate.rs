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
            let (e, photons, short, error) = self.estimate(found.as_slice());
            self.stats.with(|s| s.record(photons, short, error));
            Ok(e)
        })
    }

    /// The estimate from `found` (nearest first): irradiance, photons whose flux it used,
    /// whether the gather was short, and the error figure of the `-t` statistics.
    ///
    /// The error figure: with bias compensation (`min < max`) the operator's own
    /// ([`bias::BiasEstimate::error`], the signed deviation from its running average, which
    /// section 5.3 of the manual reports; 0 for a short gather, which is not compensated).
    /// With a fixed bandwidth there is no such deviation, so it is the estimate's relative
    /// standard deviation `1/sqrt(k-1)` (k the photons used) for uniform density.
    fn estimate(&self, found: &[radphoton_storage::Neighbour]) -> ([f64; 3], usize, bool, f64) {
        let noise = |photons: usize| 1.0 / ((photons.max(2) - 1) as f64).sqrt();
        let compensated = self.min < self.max;
        let short_error = |photons: usize| if compensated { 0.0 } else { noise(photons) };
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
                let n = found.len();
                return (sum.map(|s| s / area), n, true, short_error(n));
            }
            let n = found.len().saturating_sub(1);
            return (disc_irradiance(found), n, true, short_error(n));
        }
        if !compensated {
            return (disc_irradiance(found), self.max, false, noise(self.max));
        }
        let b = bias::compensate(found, self.min + 1, self.max + 1);
        let n = b.photons.saturating_sub(1);
        (b.irradiance, n, false, b.error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radphoton_storage::{BuildOptions, CacheOptions, MapBuilder, Neighbours};

    /// A 10:1 step of photon density at x = 0.5 on the unit square (a caustic's rim).
    fn step_map(dir: &std::path::Path) -> PhotonMap {
        let path = dir.join("step.gpm");
        let builder = MapBuilder::new(&path, MapKind::Global, BuildOptions::default()).unwrap();
        {
            let mut sink = builder.sink();
            let mut state = 12345u64;
            let mut next = || {
                // A small LCG is enough for scattered positions.
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            for i in 0..6000 {
                let x = if i < 5000 {
                    0.5 * next()
                } else {
                    0.5 + 0.5 * next()
                };
                sink.push(Photon {
                    pos: [x, next(), 0.0],
                    dir: [0.0, 0.0, 1.0],
                    flux: [1.0; 3],
                    source: 0,
                    flags: 0,
                });
            }
        }
        builder.finish().unwrap();
        PhotonMap::open(&path, CacheOptions::default()).unwrap()
    }

    #[test]
    fn compensated_estimates_report_the_operators_error() {
        let dir = tempfile::tempdir().unwrap();
        let map = step_map(dir.path());
        let (pos, normal) = ([0.48, 0.5, 0.0], [0.0, 0.0, 1.0]);
        let g = Gatherer::new(map, 10, 100, 0.0, 0.0);
        g.irradiance(pos, normal).unwrap();
        // The same photons through the operator directly.
        let mut found = Neighbours::new();
        g.map()
            .knn(pos, 101, g.radius2, |_| true, &mut found)
            .unwrap();
        let b = bias::compensate(found.as_slice(), 11, 101);
        assert!(b.error != 0.0, "an edge within reach gives a deviation");
        let s = g.stats();
        assert_eq!((s.error_min, s.error_max), (b.error, b.error));
        assert_eq!(s.photons_max as usize, b.photons - 1);

        // A fixed bandwidth reports the estimate's relative noise, 1/sqrt(k-1).
        let fixed = Gatherer::new(step_map(dir.path()), 50, 50, 0.0, 0.0);
        fixed.irradiance(pos, normal).unwrap();
        let s = fixed.stats();
        assert_eq!(s.error_max, 1.0 / 49f64.sqrt());
    }
}
