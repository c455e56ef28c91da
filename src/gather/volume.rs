//! The volume density estimate: in-scattered radiance in a participating medium from the
//! volume photons (`mkpmap -apv`) nearest to a point, and [`VolumeGatherer`], the renderer's
//! view of one volume map (`rpict/rtrace -apv file k`, `-apvb file min max`, `-apvt`).
//!
//! Volume photons are stored at interactions, with the flux arriving there and their
//! incident (propagation) direction. Interactions happen at rate `sigma_t` per unit length,
//! so `sum(flux) / V` over a sphere of volume `V` estimates `sigma_t` times the fluence, and
//! the radiance scattered toward a viewer per unit length of the view ray is
//!
//! ```text
//! dL/ds = albedo * sum_p flux_p * HG(g, cos_p) / (4 pi) / V,   cos_p = dot(dir_p, -view)
//! ```
//!
//! [`volume_inscatter`] returns the sum without the albedo (the caller knows the medium at the
//! point). As in `density.rs`, the k-th photon only fixes the radius: the `k - 1` inside are
//! summed over the sphere reaching it, which is unbiased for a uniform density
//! (`E[1 / Gamma(k, 1)] = 1 / (k - 1)`).
//!
//! No double counting: mkpmap stores only interactions of photons that have scattered at
//! least once before (RADIANCE's `photonParticipate` stores at `rlvl > 0`), so the photons
//! carry multiple scattering and single scattering of light that reached the medium via a
//! surface; single scattering straight from the sources stays with the renderer's source
//! scattering (`render::medium`), whose `-av` term the photons replace (as RADIANCE's
//! `rayparticipate` drops it when volume photons are loaded).
//!
//! Bias compensation (`-apvb`) is the surface operator of `bias.rs` applied to the volume
//! estimate: each photon's flux is weighted by the phase function and each distance mapped
//! so that the "disc" of the operator is the sphere (`pi d'^2 = 4/3 pi r^3`). The operator
//! only sees the sequence of fluxes and areas, so it decides exactly as it would for a
//! surface density with those numbers.

use super::bias;
use super::density::disc_irradiance;
use super::stats::{GatherStats, StatsRegistry};
use glam::DVec3;
use radphoton_storage::{Neighbour, Neighbours, PhotonMap, Result};
use std::cell::RefCell;
use std::f64::consts::PI;

/// The automatic search radius is this many times the radius of a sphere holding `k + 1`
/// photons at the map's mean density (about the surface gatherer's factor of 10).
const AUTO_RADIUS_FACTOR: f64 = 10.0;

thread_local! {
    /// Per-thread buffers: the query result and its phase-weighted copy.
    static BUFFERS: RefCell<(Neighbours, Vec<Neighbour>)> =
        RefCell::new((Neighbours::new(), Vec::new()));
}

/// Estimates from one volume map.
pub struct VolumeGatherer {
    map: PhotonMap,
    min: usize,
    max: usize,
    radius2: f64,
    stats: StatsRegistry,
}

impl VolumeGatherer {
    /// A gatherer of bandwidth `min..=max` photons (equal: no bias compensation), search
    /// radius `max_radius` (0 = automatic: see [`AUTO_RADIUS_FACTOR`]) and threshold
    /// `threshold` (`-apvt`, W/m^3/sr; 0 = none): the radius is capped where `max` photons
    /// of the map's mean flux give that in-scattering density.
    pub fn new(
        map: PhotonMap,
        min: usize,
        max: usize,
        max_radius: f64,
        threshold: f64,
    ) -> VolumeGatherer {
        let h = map.header();
        let max = max.max(2);
        let min = min.clamp(2, max);
        let mut radius2 = if max_radius > 0.0 {
            max_radius * max_radius
        } else if h.photon_count == 0 {
            f64::INFINITY
        } else {
            // The photons' spread d (RMS distance from their centre) as a sphere's radius:
            // k + 1 photons at mean density fill a sphere of radius d ((k+1)/N)^(1/3).
            let r = AUTO_RADIUS_FACTOR
                * h.mean_distance
                * ((max + 1) as f64 / h.photon_count as f64).cbrt();
            r * r
        };
        if radius2.is_nan() || radius2 <= 0.0 {
            radius2 = f64::INFINITY;
        }
        let flux = h.average_flux_grey();
        if threshold > 0.0 && flux > 0.0 {
            let r3 = 3.0 * max as f64 * flux / (4.0 * PI * 4.0 * PI * threshold);
            radius2 = radius2.min(r3.cbrt().powi(2));
        }
        VolumeGatherer {
            map,
            min,
            max,
            radius2,
            stats: StatsRegistry::new(),
        }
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

    /// `sum(flux * HG / (4 pi)) / V` (RGB; multiply by the albedo for the in-scattered
    /// radiance per unit length) at `point` for a view ray along unit `view_dir`, in a
    /// medium of eccentricity `g`. A short gather (fewer than `max + 1` photons within the
    /// search radius) divides what it found by the sphere of the search radius.
    pub fn inscatter(&self, point: DVec3, view_dir: DVec3, g: f64) -> Result<[f64; 3]> {
        BUFFERS.with(|cell| {
            let (found, weighted) = &mut *cell.borrow_mut();
            self.map.knn(
                point.to_array(),
                self.max + 1,
                self.radius2,
                |_| true,
                found,
            )?;
            phase_weighted(found.as_slice(), view_dir, g, weighted);
            let (e, photons, short, error) = if weighted.len() <= self.max {
                let e = if self.radius2.is_finite() {
                    let v = 4.0 / 3.0 * PI * self.radius2 * self.radius2.sqrt();
                    let mut sum = [0.0f64; 3];
                    for n in weighted.iter() {
                        for (s, f) in sum.iter_mut().zip(n.photon.flux) {
                            *s += f as f64;
                        }
                    }
                    sum.map(|s| s / v)
                } else {
                    disc_irradiance(weighted)
                };
                (e, weighted.len(), true, 0.0)
            } else if self.min == self.max {
                (disc_irradiance(weighted), self.max, false, 0.0)
            } else {
                let b = bias::compensate(weighted, self.min + 1, self.max + 1);
                (b.irradiance, b.photons.saturating_sub(1), false, b.error)
            };
            let error = if self.min == self.max || short {
                1.0 / ((photons.max(2) - 1) as f64).sqrt()
            } else {
                error
            };
            self.stats.with(|s| s.record(photons, short, error));
            Ok(e)
        })
    }
}

/// `found` with each flux weighted by `HG(g, cos) / (4 pi)` toward the viewer and each
/// squared distance mapped to `4/3 r^3`, so that the disc estimate over the result
/// (`sum / (pi d'^2)`) is the volume estimate `sum / (4/3 pi r^3)`.
fn phase_weighted(found: &[Neighbour], view_dir: DVec3, g: f64, out: &mut Vec<Neighbour>) {
    out.clear();
    let toward_eye = -view_dir;
    out.extend(found.iter().map(|n| {
        let d = DVec3::from_array(n.photon.dir.map(f64::from)).normalize_or_zero();
        let phase = henyey_greenstein(g, d.dot(toward_eye)) / (4.0 * PI);
        let mut photon = n.photon;
        photon.flux = photon.flux.map(|f| (f as f64 * phase) as f32);
        Neighbour {
            dist2: 4.0 / 3.0 * n.dist2 * n.dist2.sqrt(),
            photon,
        }
    }));
}

/// `sum(flux * HG(g, cos) / (4 pi)) / V` (RGB, per unit volume and solid angle) over the `k`
/// volume photons of `map` nearest to `point` within `max_dist2` (squared), for a view ray
/// travelling along `view_dir` (unit, away from the eye). Zero with fewer than two photons.
pub fn volume_inscatter(
    map: &PhotonMap,
    point: DVec3,
    view_dir: DVec3,
    k: usize,
    max_dist2: f64,
    eccentricity: f64,
    found: &mut Neighbours,
) -> Result<[f64; 3]> {
    map.knn(point.to_array(), k.max(2), max_dist2, |_| true, found)?;
    Ok(estimate(found, view_dir, eccentricity))
}

/// The estimate over photons already found (nearest first).
pub fn estimate(found: &Neighbours, view_dir: DVec3, eccentricity: f64) -> [f64; 3] {
    let all = found.as_slice();
    let Some(last) = all.last() else {
        return [0.0; 3];
    };
    if all.len() < 2 || last.dist2 <= 0.0 {
        return [0.0; 3];
    }
    let toward_eye = -view_dir;
    let mut sum = [0.0f64; 3];
    for n in &all[..all.len() - 1] {
        let d = DVec3::from_array(n.photon.dir.map(f64::from)).normalize_or_zero();
        let phase = henyey_greenstein(eccentricity, d.dot(toward_eye)) / (4.0 * PI);
        for (s, f) in sum.iter_mut().zip(n.photon.flux) {
            *s += f as f64 * phase;
        }
    }
    let volume = 4.0 / 3.0 * PI * last.dist2 * last.dist2.sqrt();
    sum.map(|s| s / volume)
}

/// Henyey-Greenstein times 4 pi (1 when isotropic), as `render::medium` and RADIANCE use it.
fn henyey_greenstein(g: f64, cos: f64) -> f64 {
    if g.abs() <= 1e-6 {
        return 1.0;
    }
    let d = 1.0 + g * g - 2.0 * g * cos;
    (1.0 - g * g) / (d * d.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use radphoton_storage::{BuildOptions, CacheOptions, MapBuilder, MapKind, Photon, PhotonFlags};
    use rand::Rng;

    /// `n` photons of flux `f`, uniform in the unit cube, all travelling along +Z.
    fn uniform_map(dir: &std::path::Path, n: usize, f: f32) -> PhotonMap {
        let path = dir.join("v.pm");
        let b = MapBuilder::new(&path, MapKind::Volume, BuildOptions::default()).unwrap();
        {
            let mut sink = b.sink();
            let mut rng = crate::sampling::stream(3, 1, 4);
            for _ in 0..n {
                sink.push(Photon {
                    pos: [rng.gen(), rng.gen(), rng.gen()],
                    dir: [0.0, 0.0, 1.0],
                    flux: [f, f, f],
                    source: 0,
                    flags: PhotonFlags::VOLUME,
                });
            }
        }
        b.finish().unwrap();
        PhotonMap::open(&path, CacheOptions { budget_bytes: 0 }).unwrap()
    }

    #[test]
    fn uniform_cloud_gives_its_density_and_the_phase_function() {
        let dir = tempfile::tempdir().unwrap();
        let (n, f) = (100_000, 0.01f32);
        let map = uniform_map(dir.path(), n, f);
        let mut found = Neighbours::new();
        // Isotropic: density n f per unit volume over 4 pi. k = 1000: the estimate's relative
        // standard deviation is 1/sqrt(k - 2) = 3.2 %; tolerance 12 %.
        let v = volume_inscatter(
            &map,
            DVec3::splat(0.5),
            -DVec3::Z,
            1000,
            1.0,
            0.0,
            &mut found,
        )
        .unwrap();
        let expect = n as f64 * f as f64 / (4.0 * PI);
        assert!((v[1] / expect - 1.0).abs() < 0.12, "{v:?} vs {expect}");
        // Forward scattering toward a viewer looking against the photons' travel, back
        // scattering for one looking along it: the same photons, the ratio of HG exactly
        // (up to the stored direction's quantisation).
        let g = 0.8;
        let forward =
            volume_inscatter(&map, DVec3::splat(0.5), -DVec3::Z, 200, 1.0, g, &mut found).unwrap();
        let back =
            volume_inscatter(&map, DVec3::splat(0.5), DVec3::Z, 200, 1.0, g, &mut found).unwrap();
        let ratio = henyey_greenstein(g, 1.0) / henyey_greenstein(g, -1.0);
        assert!((forward[0] / back[0] / ratio - 1.0).abs() < 0.01);
    }

    #[test]
    fn too_few_photons_give_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let map = uniform_map(dir.path(), 1, 1.0);
        let mut found = Neighbours::new();
        let v = volume_inscatter(&map, DVec3::ZERO, DVec3::X, 10, 10.0, 0.0, &mut found).unwrap();
        assert_eq!(v, [0.0; 3]);
    }
}
