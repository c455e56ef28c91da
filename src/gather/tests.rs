//! Estimates on synthetic maps with known irradiance.

use super::estimate::Gatherer;
use radphoton_storage::{
    BuildOptions, CacheOptions, MapBuilder, MapKind, Photon, PhotonFlags, PhotonMap,
};
use rand::{Rng, SeedableRng};
use std::path::Path;

fn build(dir: &Path, name: &str, kind: MapKind, photons: &[Photon]) -> PhotonMap {
    let path = dir.join(name);
    let builder = MapBuilder::new(&path, kind, BuildOptions::default()).unwrap();
    {
        let mut sink = builder.sink();
        for p in photons {
            sink.push(*p);
        }
    }
    builder.finish().unwrap();
    PhotonMap::open(&path, CacheOptions::default()).unwrap()
}

fn photon(pos: [f64; 3], dir: [f32; 3], flux: f32) -> Photon {
    Photon {
        pos,
        dir,
        flux: [flux; 3],
        source: 0,
        flags: 0,
    }
}

/// `n` photons uniform (Poisson) on the unit square of z = 0 facing +z, carrying `flux`
/// each, plus as many facing -z with ten times the flux (the back of the surface, which
/// must not count).
fn plane(n: usize, flux: f32, seed: u64) -> Vec<Photon> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut v = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let pos = [rng.gen::<f64>(), rng.gen::<f64>(), 0.0];
        v.push(photon(pos, [0.0, 0.0, 1.0], flux));
        let pos = [rng.gen::<f64>(), rng.gen::<f64>(), 0.0];
        v.push(photon(pos, [0.0, 0.0, -1.0], 10.0 * flux));
    }
    v
}

#[test]
fn uniform_plane_gives_its_irradiance_without_bias() {
    let dir = tempfile::tempdir().unwrap();
    let n = 100_000;
    let flux = 1e-3f32;
    let map = build(dir.path(), "g.gpm", MapKind::Global, &plane(n, flux, 7));
    let k = 50;
    let g = Gatherer::new(map, k, k, 0.0, 0.0);
    // E = n * flux over the unit area. Estimates at a 30 x 30 grid 0.03 apart: the disc of
    // k+1 photons has radius sqrt(51 / (pi n)) = 0.013, so the estimates are independent,
    // each with relative sd 1/sqrt(k-1) = 0.143: the mean's sd is 0.143/30 = 0.48 %. The
    // tolerance is 3 sd (1.4 %); the textbook k/(pi r_k^2) would sit about k/(k-1) - 1 = 2 %
    // high, and the photons facing away would multiply the value by 11.
    let expected = n as f64 * flux as f64;
    let mut sum = 0.0;
    let m = 30;
    for i in 0..m {
        for j in 0..m {
            let p = [0.05 + 0.03 * i as f64, 0.05 + 0.03 * j as f64, 0.0];
            let e = g.irradiance(p, [0.0, 0.0, 1.0]).unwrap();
            assert_eq!(e[0], e[1]);
            sum += e[0];
        }
    }
    let mean = sum / (m * m) as f64;
    let rel = mean / expected - 1.0;
    assert!(rel.abs() < 3.0 * 0.143 / m as f64, "relative error {rel}");
    let s = g.stats();
    assert_eq!(s.estimates, (m * m) as u64);
    assert_eq!(
        (s.photons_min, s.photons_max, s.short),
        (k as u64, k as u64, 0)
    );
    assert!(s
        .line("global")
        .starts_with("50/50/50.0 global photons/estimate"));
}

#[test]
fn photons_on_one_point_give_no_density() {
    let dir = tempfile::tempdir().unwrap();
    let photons: Vec<Photon> = (0..100)
        .map(|_| photon([0.5, 0.5, 0.0], [0.0, 0.0, 1.0], 1.0))
        .collect();
    let map = build(dir.path(), "g.gpm", MapKind::Global, &photons);
    let g = Gatherer::new(map, 10, 10, 0.0, 0.0);
    // No spread: the automatic radius is unlimited and the disc has no area.
    assert!(g.search_radius().is_infinite());
    assert_eq!(
        g.irradiance([0.5, 0.5, 0.0], [0.0, 0.0, 1.0]).unwrap(),
        [0.0; 3]
    );
    // From a distance d the photons span the disc of radius d: 10 of them over pi d^2.
    let e = g.irradiance([0.5, 0.6, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let expected = 10.0 / (std::f64::consts::PI * 0.01);
    assert!((e[0] / expected - 1.0).abs() < 1e-3, "{e:?}");
}

#[test]
fn short_gathers_use_the_search_disc_and_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    // 10 photons within 0.1 of the origin, more beyond the 0.5 search radius.
    let mut photons: Vec<Photon> = (0..10)
        .map(|i| {
            let a = i as f64 * 0.6;
            photon([0.1 * a.cos(), 0.1 * a.sin(), 0.0], [0.0, 0.0, 1.0], 2.0)
        })
        .collect();
    photons
        .extend((0..100).map(|i| photon([5.0 + i as f64 * 0.01, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0)));
    let map = build(dir.path(), "g.gpm", MapKind::Global, &photons);
    let g = Gatherer::new(map, 50, 50, 0.5, 0.0);
    let e = g.irradiance([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    let expected = 20.0 / (std::f64::consts::PI * 0.25);
    assert!((e[0] / expected - 1.0).abs() < 1e-5, "{e:?}");
    // Nothing in reach at all.
    assert_eq!(
        g.irradiance([2.0, 2.0, 0.0], [0.0, 0.0, 1.0]).unwrap(),
        [0.0; 3]
    );
    let s = g.stats();
    assert_eq!((s.estimates, s.short, s.empty), (2, 2, 1));
    assert_eq!((s.photons_min, s.photons_max), (0, 10));
}

#[test]
fn an_empty_map_gives_zero() {
    let dir = tempfile::tempdir().unwrap();
    let map = build(dir.path(), "g.gpm", MapKind::Global, &[]);
    let g = Gatherer::new(map, 50, 50, 0.0, 0.0);
    assert_eq!(g.irradiance([0.0; 3], [0.0, 0.0, 1.0]).unwrap(), [0.0; 3]);
    assert_eq!(g.stats().empty, 1);
}

#[test]
fn caustic_maps_count_only_caustic_photons() {
    let dir = tempfile::tempdir().unwrap();
    let mut photons = plane(20_000, 1e-3, 3);
    for (i, p) in photons.iter_mut().enumerate() {
        if i % 4 == 0 {
            p.flags = PhotonFlags::CAUSTIC;
        }
    }
    let caustic: Vec<Photon> = photons.iter().filter(|p| p.flags != 0).copied().collect();
    let map = build(dir.path(), "c.cpm", MapKind::Caustic, &photons);
    let only = build(dir.path(), "only.cpm", MapKind::Caustic, &caustic);
    let g = Gatherer::new(map, 20, 20, 0.0, 0.0);
    let h = Gatherer::new(only, 20, 20, 0.0, 0.0);
    let q = [0.5, 0.5, 0.0];
    // The same photons (to the position quantisation of their blocks).
    let a = g.irradiance(q, [0.0, 0.0, 1.0]).unwrap()[0];
    let b = h.irradiance(q, [0.0, 0.0, 1.0]).unwrap()[0];
    assert!(a > 0.0 && (a / b - 1.0).abs() < 1e-6, "{a} {b}");
}

#[test]
fn threshold_caps_the_search_radius() {
    let dir = tempfile::tempdir().unwrap();
    let map = build(dir.path(), "g.gpm", MapKind::Global, &plane(1000, 0.5, 1));
    let flux = map.header().average_flux_grey();
    let g = Gatherer::new(map, 20, 20, 10.0, 2.0);
    // k photons of the mean flux over pi r^2 give the threshold irradiance at r.
    let r2 = 20.0 * flux / (std::f64::consts::PI * 2.0);
    assert!((g.search_radius() - r2.sqrt()).abs() < 1e-12);
}

#[test]
fn precomputed_maps_give_the_nearest_photon_facing_the_same_way() {
    let dir = tempfile::tempdir().unwrap();
    let photons = [
        photon([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 9.0),
        photon([0.1, 0.0, 0.0], [0.0, 0.0, 1.0], 3.0),
        photon([0.3, 0.0, 0.0], [0.0, 0.0, 1.0], 5.0),
    ];
    let map = build(dir.path(), "p.ppm", MapKind::PrecomputedGlobal, &photons);
    let g = Gatherer::new(map, 1, 1, 0.0, 0.0);
    let e = g.irradiance([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
    assert!((e[0] - 3.0).abs() < 1e-2, "{e:?}");
    let e = g.irradiance([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]).unwrap();
    assert!((e[0] - 9.0).abs() < 1e-2, "{e:?}");
}
