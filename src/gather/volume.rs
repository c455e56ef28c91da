//! The volume density estimate: in-scattered radiance in a participating medium from the
//! volume photons (`mkpmap -apv`) nearest to a point.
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
//! How the renderer should use it (the `-apv file k` option of rpict/rtrace): for each view
//! ray segment in a scattering medium, at a few stratified points `t` (`-ms` spacing), add
//! `transmittance(t) * albedo * volume_inscatter(..) * segment_length / points`. mkpmap stores
//! first interactions too (they carry the direct in-scattering, as in RADIANCE), so a renderer
//! using volume photons for all in-scattering skips the source scattering of
//! `render::medium` there; or it keeps the source scattering and gathers only photons with
//! at least one volume bounce (not recorded in the photon yet).

use glam::DVec3;
use radphoton_storage::{Neighbours, PhotonMap, Result};
use std::f64::consts::PI;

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
