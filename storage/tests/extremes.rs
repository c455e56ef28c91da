//! Numerical extremes of the store (issue 9): degenerate sets, photons on split planes and
//! block boundaries, scene scales from 1e-3 to 1e5 and far from the origin, fluxes from
//! 1e-6 to 1e9, on raw and zstd maps.

use std::path::Path;

use radphoton_storage::{
    BuildOptions, CacheOptions, Compression, MapBuilder, MapKind, Neighbours, Photon, PhotonMap,
};
use rand::{Rng, SeedableRng};

const ENCODINGS: [Compression; 2] = [
    Compression::Raw,
    Compression::Zstd {
        level: 3,
        shuffle: true,
    },
];

fn opts(compression: Compression) -> BuildOptions {
    BuildOptions {
        chunk_photons: 64,
        block_photons: 256,
        group_photons: 8,
        compression,
        ..Default::default()
    }
}

fn build(path: &Path, photons: &[Photon], compression: Compression) -> PhotonMap {
    let b = MapBuilder::new(path, MapKind::Global, opts(compression)).unwrap();
    let mut sink = b.sink();
    photons.iter().for_each(|p| sink.push(*p));
    drop(sink);
    b.finish().unwrap();
    // A small cache, so zstd maps also evict while queried.
    PhotonMap::open(
        path,
        CacheOptions {
            budget_bytes: 20_000,
        },
    )
    .unwrap()
}

fn at(pos: [f64; 3], source: u16) -> Photon {
    Photon {
        pos,
        dir: [0.0, 0.0, 1.0],
        flux: [1.0; 3],
        source,
        flags: 0,
    }
}

fn decoded(map: &PhotonMap) -> Vec<Photon> {
    let mut v = Vec::new();
    map.for_each_photon(|p| v.push(*p)).unwrap();
    v
}

#[test]
fn all_photons_on_one_point() {
    let dir = tempfile::tempdir().unwrap();
    // 3000 photons on one point fill 12 blocks with identical zero-extent boxes.
    let photons: Vec<Photon> = (0..3000).map(|i| at([-7.5, 1e5, 3.25], i as u16)).collect();
    for (i, c) in ENCODINGS.into_iter().enumerate() {
        let map = build(&dir.path().join(format!("p{i}.gpm")), &photons, c);
        let mut out = Neighbours::new();
        for k in [1, 50, 2999, 3000, 5000] {
            map.knn([-7.5, 1e5, 3.25], k, 0.0, |_| true, &mut out)
                .unwrap();
            assert_eq!(out.len(), k.min(3000));
            assert!(out
                .iter()
                .all(|n| n.dist2 == 0.0 && n.photon.pos == [-7.5, 1e5, 3.25]));
        }
        // From elsewhere every distance is the same finite value.
        map.knn([0.0; 3], 100, f64::INFINITY, |_| true, &mut out)
            .unwrap();
        let d = out.as_slice()[0].dist2;
        assert!(d.is_finite() && out.iter().all(|n| n.dist2 == d));
        map.within_radius([-7.5, 1e5, 3.25], 0.0, |_| true, &mut out)
            .unwrap();
        assert_eq!(out.len(), 3000);
        let mut sources: Vec<u16> = out.iter().map(|n| n.photon.source).collect();
        sources.sort();
        assert_eq!(
            sources,
            (0..3000).collect::<Vec<u16>>(),
            "each photon exactly once"
        );
    }
}

#[test]
fn a_single_photon_and_k_beyond_the_map() {
    let dir = tempfile::tempdir().unwrap();
    for (i, c) in ENCODINGS.into_iter().enumerate() {
        let map = build(
            &dir.path().join(format!("s{i}.gpm")),
            &[at([1.0, 2.0, 3.0], 9)],
            c,
        );
        assert_eq!(map.len(), 1);
        map.verify().unwrap();
        let mut out = Neighbours::new();
        map.knn(
            [1.0, 2.0, 4.0],
            1_000_000,
            f64::INFINITY,
            |_| true,
            &mut out,
        )
        .unwrap();
        assert_eq!(out.len(), 1);
        assert_eq!(out.as_slice()[0].photon.pos, [1.0, 2.0, 3.0]);
        assert_eq!(out.as_slice()[0].dist2, 1.0);
        map.knn([1.0, 2.0, 4.0], 1, 0.999, |_| true, &mut out)
            .unwrap();
        assert!(out.is_empty(), "outside the radius");
        map.knn([1.0, 2.0, 4.0], 1, 1.0, |_| true, &mut out)
            .unwrap();
        assert_eq!(out.len(), 1, "the radius is inclusive");
    }
}

/// A lattice whose coordinates repeat, so median splits and block cuts fall on planes of
/// photons: a radius search over everything finds each exactly once, and kNN from lattice
/// points matches brute force.
#[test]
fn photons_on_split_planes_are_found_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let mut photons = Vec::new();
    for x in 0..16 {
        for y in 0..16 {
            for z in 0..8 {
                let id = photons.len() as u16;
                photons.push(at([x as f64 * 0.5, y as f64 * 0.25, z as f64], id));
            }
        }
    }
    for (i, c) in ENCODINGS.into_iter().enumerate() {
        let map = build(&dir.path().join(format!("l{i}.gpm")), &photons, c);
        assert!(map.block_count() > 4);
        let mut out = Neighbours::new();
        map.within_radius([3.0, 2.0, 3.0], f64::INFINITY, |_| true, &mut out)
            .unwrap();
        let mut ids: Vec<u16> = out.iter().map(|n| n.photon.source).collect();
        ids.sort();
        assert_eq!(ids, (0..photons.len() as u16).collect::<Vec<_>>());
        // Lattice positions are exact in the block frames (multiples of the steps).
        for n in out.iter() {
            assert_eq!(n.photon.pos, photons[n.photon.source as usize].pos);
        }
        let all = decoded(&map);
        for p in photons.iter().step_by(37) {
            for k in [1, 7, 27, 100] {
                map.knn(p.pos, k, f64::INFINITY, |_| true, &mut out)
                    .unwrap();
                let got: Vec<f64> = out.iter().map(|n| n.dist2).collect();
                let mut want: Vec<f64> = all
                    .iter()
                    .map(|q| (0..3).map(|a| (q.pos[a] - p.pos[a]).powi(2)).sum())
                    .collect();
                want.sort_by(f64::total_cmp);
                want.truncate(k);
                assert_eq!(got, want, "k={k} at {:?}", p.pos);
            }
        }
    }
}

/// Positions keep their precision at every scale: the error is at most half a 24-bit step
/// of the block's extent (extent · 2⁻²⁵, the block no larger than the map) plus the
/// rounding of `min + q·step` (4 ulps of the coordinate's magnitude).
#[test]
fn precision_at_every_scene_scale() {
    let dir = tempfile::tempdir().unwrap();
    // (origin, extent): millimetre and 100 km scenes, and a 1e-3 scene 1e6 from the origin.
    for (s, &(origin, extent)) in [(0.0, 1e-3), (-5e4, 1e5), (1e6, 1e-3), (-1e6, 1e-3)]
        .iter()
        .enumerate()
    {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(s as u64);
        let photons: Vec<Photon> = (0..2000)
            .map(|i| {
                at(
                    [0, 1, 2].map(|_| origin + rng.gen::<f64>() * extent),
                    i as u16,
                )
            })
            .collect();
        for (i, c) in ENCODINGS.into_iter().enumerate() {
            let map = build(&dir.path().join(format!("x{s}{i}.gpm")), &photons, c);
            let bound = extent * 2f64.powi(-25) * (1.0 + 1e-9)
                + 4.0 * f64::EPSILON * (origin.abs() + extent);
            let mut worst = 0.0f64;
            for p in decoded(&map) {
                let orig = photons[p.source as usize].pos;
                for (got, want) in p.pos.iter().zip(orig) {
                    worst = worst.max((got - want).abs());
                }
            }
            assert!(
                worst <= bound,
                "scale {extent} at {origin}: error {worst} > {bound}"
            );
            // The relative precision achieved (docs/storage.md quotes these).
            eprintln!(
                "origin {origin:e} extent {extent:e}: worst error {worst:e} (bound {bound:e})"
            );
            let mut out = Neighbours::new();
            let q = photons[17].pos;
            map.knn(q, 5, f64::INFINITY, |_| true, &mut out).unwrap();
            assert_eq!(out.as_slice()[0].photon.source, 17);
            assert!(out.iter().all(|n| n.dist2.is_finite()));
        }
    }
}

/// Fluxes from 1e-6 to 1e9 W in one map: RGBE (dithered rounding: within one mantissa step) keeps each within 1/127.75 of its largest
/// channel, nothing overflows to infinity or NaN, and the header's average flux is the
/// mean of the stored fluxes.
#[test]
fn fluxes_from_1e_minus_6_to_1e9() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(99);
    let photons: Vec<Photon> = (0..3000)
        .map(|i| {
            let e = rng.gen_range(-6.0..9.0f64);
            let f = 10f64.powf(e) as f32;
            Photon {
                flux: [f, f * rng.gen_range(0.0..1.0f32), f * 1e-3],
                ..at([rng.gen(), rng.gen(), rng.gen()], i as u16)
            }
        })
        .collect();
    for (i, c) in ENCODINGS.into_iter().enumerate() {
        let map = build(&dir.path().join(format!("f{i}.gpm")), &photons, c);
        let mut sum = [0f64; 3];
        let mut worst = 0f64;
        for p in decoded(&map) {
            let orig = photons[p.source as usize].flux;
            let max = orig.iter().cloned().fold(0.0f32, f32::max) as f64;
            for a in 0..3 {
                assert!(p.flux[a].is_finite() && p.flux[a] >= 0.0);
                worst = worst.max((p.flux[a] as f64 - orig[a] as f64).abs() / max);
                sum[a] += p.flux[a] as f64;
            }
        }
        assert!(
            worst <= 1.0 / 127.75 * 1.00001,
            "relative flux error {worst}"
        );
        let avg = map.header().average_flux;
        for a in 0..3 {
            // Blue, at 1e-3 of red, is below RGBE's 2^-8 resolution: stored as 0.
            let mean = sum[a] / photons.len() as f64;
            assert!(
                avg[a].is_finite() && (avg[a] - mean).abs() <= 1e-9 * mean,
                "{avg:?}"
            );
        }
    }
    // Beyond RGBE's range: saturates at its largest value, never infinite; tiny is zero.
    let map = build(
        &dir.path().join("range.gpm"),
        &[
            Photon {
                flux: [3e38, f32::INFINITY, 1.0],
                ..at([0.0; 3], 0)
            },
            Photon {
                flux: [1e-39, 0.0, 0.0],
                ..at([1.0; 3], 1)
            },
        ],
        Compression::Raw,
    );
    for p in decoded(&map) {
        assert!(p.flux.iter().all(|f| f.is_finite() && *f >= 0.0), "{p:?}");
        if p.source == 1 {
            assert_eq!(p.flux, [0.0; 3]);
        }
    }
}
