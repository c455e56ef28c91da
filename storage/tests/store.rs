//! End-to-end tests of the store: build, open, verify, gather, corrupt.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use radphoton_storage::{
    BuildOptions, CacheOptions, Compression, Error, MapBuilder, MapKind, Neighbours, Photon,
    PhotonFlags, PhotonMap,
};
use rand::{Rng, SeedableRng};

fn small_opts() -> BuildOptions {
    BuildOptions {
        chunk_photons: 64,
        block_photons: 64,
        group_photons: 8,
        command_line: "mkpmap -apg test.gpm 1k test.oct".into(),
        ..Default::default()
    }
}

/// Builds a map from `photons` pushed by `threads` threads.
fn build(
    path: &Path,
    photons: &[Photon],
    threads: usize,
    opts: BuildOptions,
) -> radphoton_storage::MapSummary {
    let b = MapBuilder::new(path, MapKind::Global, opts).unwrap();
    std::thread::scope(|s| {
        for part in photons.chunks(photons.len().div_ceil(threads).max(1)) {
            let mut sink = b.sink();
            s.spawn(move || part.iter().for_each(|p| sink.push(*p)));
        }
    });
    b.finish().unwrap()
}

fn random_photons(n: usize, seed: u64, origin: f64, extent: f64) -> Vec<Photon> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|i| Photon {
            pos: [0, 1, 2].map(|_| origin + rng.gen::<f64>() * extent),
            dir: [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), 1.0],
            flux: [rng.gen_range(0.0..1.0), 0.5, 0.25],
            source: (i % 7) as u16,
            flags: if i % 3 == 0 { PhotonFlags::CAUSTIC } else { 0 },
        })
        .collect()
}

/// Photons on the six planes of a room (the benchmark's distribution).
fn room_photons(n: usize, seed: u64) -> Vec<Photon> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let axis = rng.gen_range(0..3);
            let mut pos = [
                rng.gen::<f64>() * 4.0,
                rng.gen::<f64>() * 3.0,
                rng.gen::<f64>() * 2.5,
            ];
            pos[axis] = if rng.gen() {
                0.0
            } else {
                [4.0, 3.0, 2.5][axis]
            };
            let mut dir = [0.0; 3];
            dir[axis] = 1.0;
            Photon {
                pos,
                dir,
                flux: [0.01, 0.01, 0.01],
                ..Default::default()
            }
        })
        .collect()
}

fn brute(map: &PhotonMap, at: [f64; 3], k: usize, max_dist2: f64, caustic_only: bool) -> Vec<f64> {
    let mut d: Vec<f64> = Vec::new();
    map.for_each_photon(|p| {
        let d2 = (0..3).map(|a| (p.pos[a] - at[a]).powi(2)).sum::<f64>();
        if d2 <= max_dist2 && (!caustic_only || p.flags & PhotonFlags::CAUSTIC != 0) {
            d.push(d2);
        }
    })
    .unwrap();
    d.sort_by(f64::total_cmp);
    d.truncate(k);
    d
}

fn knn_d2(
    map: &PhotonMap,
    at: [f64; 3],
    k: usize,
    max_dist2: f64,
    caustic_only: bool,
    out: &mut Neighbours,
) -> Vec<f64> {
    map.knn(
        at,
        k,
        max_dist2,
        |p| !caustic_only || p.flags & PhotonFlags::CAUSTIC != 0,
        out,
    )
    .unwrap();
    out.iter().map(|n| n.dist2).collect()
}

fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn round_trip_keeps_every_photon_within_its_encoding_bounds() {
    let dir = temp();
    let photons = random_photons(5000, 1, -2.0, 5.0);
    for (name, compression) in [
        ("raw", Compression::Raw),
        (
            "z",
            Compression::Zstd {
                level: 3,
                shuffle: true,
            },
        ),
    ] {
        let path = dir.path().join(format!("{name}.gpm"));
        let summary = build(
            &path,
            &photons,
            3,
            BuildOptions {
                compression,
                memory_budget: 1 << 16,
                ..small_opts()
            },
        );
        assert!(summary.runs > 1, "a small budget must spill several runs");
        let map = PhotonMap::open(&path, CacheOptions::default()).unwrap();
        assert_eq!(map.len(), 5000);
        assert_eq!(map.header().kind, MapKind::Global);
        assert_eq!(
            map.header().command_line,
            "mkpmap -apg test.gpm 1k test.oct"
        );
        map.verify().unwrap();
        let mut out = Neighbours::new();
        for p in &photons {
            map.knn(p.pos, 1, f64::INFINITY, |_| true, &mut out)
                .unwrap();
            let q = out.as_slice()[0].photon;
            // Block extent <= 5: quantisation error <= 5 * 2^-25 = 1.5e-7 per axis + ulps,
            // so the distance is below 3e-7 (squared 9e-14).
            assert!(out.as_slice()[0].dist2 < 9e-14, "{p:?} -> {q:?}");
            assert_eq!((q.source, q.flags), (p.source, p.flags));
            for a in 0..3 {
                // Dithered RGBE rounding: within one mantissa step.
                assert!((q.flux[a] - p.flux[a]).abs() <= 1.0 / 127.75 * 1.0001);
            }
        }
        // Average flux is the mean of the stored (RGBE) fluxes: green and blue are exact.
        let avg = map.header().average_flux;
        assert!(
            (avg[1] - 0.5).abs() < 1e-12 && (avg[2] - 0.25).abs() < 1e-12,
            "{avg:?}"
        );
    }
}

#[test]
fn file_does_not_depend_on_push_order_threads_or_budget() {
    let dir = temp();
    let photons = room_photons(3000, 2);
    let a = dir.path().join("a.gpm");
    build(&a, &photons, 1, small_opts());
    let mut shuffled = photons.clone();
    shuffled.reverse();
    shuffled.swap(10, 2000);
    let b = dir.path().join("b.gpm");
    let summary = build(
        &b,
        &shuffled,
        4,
        BuildOptions {
            chunk_photons: 7,
            memory_budget: 30_000,
            ..small_opts()
        },
    );
    assert!(summary.runs > 2);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn bounds_hint_sorts_while_spilling_and_falls_back_when_wrong() {
    let dir = temp();
    let photons = room_photons(2000, 3);
    let good = dir.path().join("good.gpm");
    let s = build(
        &good,
        &photons,
        2,
        BuildOptions {
            bounds_hint: Some(([-1.0; 3], [5.0; 3])),
            memory_budget: 40_000,
            ..small_opts()
        },
    );
    assert!(!s.resorted && s.runs > 1);
    let bad = dir.path().join("bad.gpm");
    let s = build(
        &bad,
        &photons,
        2,
        BuildOptions {
            bounds_hint: Some(([0.0; 3], [1.0; 3])),
            ..small_opts()
        },
    );
    assert!(s.resorted);
    for path in [&good, &bad] {
        let map = PhotonMap::open(path, CacheOptions::default()).unwrap();
        let mut out = Neighbours::new();
        for at in [[0.0, 0.0, 0.0], [2.0, 1.5, 0.0], [4.0, 3.0, 2.5]] {
            assert_eq!(
                knn_d2(&map, at, 20, 1.0, false, &mut out),
                brute(&map, at, 20, 1.0, false)
            );
        }
    }
}

#[test]
fn degenerate_maps_answer_sensibly() {
    let dir = temp();
    let mut out = Neighbours::new();
    // All photons on one point: the frame has zero extent.
    let same: Vec<Photon> = (0..500)
        .map(|_| Photon {
            pos: [1.0, 2.0, 3.0],
            ..Default::default()
        })
        .collect();
    let p = dir.path().join("same.gpm");
    build(&p, &same, 2, small_opts());
    let map = PhotonMap::open(&p, CacheOptions::default()).unwrap();
    map.knn([1.0, 2.0, 3.0], 50, 0.0, |_| true, &mut out)
        .unwrap();
    assert_eq!(out.len(), 50);
    assert!(out
        .iter()
        .all(|n| n.dist2 == 0.0 && n.photon.pos == [1.0, 2.0, 3.0]));
    // k larger than the map.
    map.knn([0.0; 3], 10_000, f64::INFINITY, |_| true, &mut out)
        .unwrap();
    assert_eq!(out.len(), 500);
    // Far outside: everything is beyond a finite radius, the nearest within an infinite one.
    map.knn([1e12, -1e12, 0.0], 5, 1e6, |_| true, &mut out)
        .unwrap();
    assert!(out.is_empty());
    map.knn([1e12, -1e12, 0.0], 5, f64::INFINITY, |_| true, &mut out)
        .unwrap();
    assert_eq!(out.len(), 5);
    // Bad queries are errors, not panics or garbage.
    assert!(matches!(
        map.knn([f64::NAN, 0.0, 0.0], 5, 1.0, |_| true, &mut out),
        Err(Error::InvalidArgument(_))
    ));
    assert!(map
        .within_radius([0.0; 3], -1.0, |_| true, &mut out)
        .is_err());
    // Empty map.
    let e = dir.path().join("empty.gpm");
    let s = build(&e, &[], 1, small_opts());
    assert_eq!(s.header.photon_count, 0);
    let map = PhotonMap::open(&e, CacheOptions::default()).unwrap();
    map.verify().unwrap();
    map.knn([0.0; 3], 5, f64::INFINITY, |_| true, &mut out)
        .unwrap();
    assert!(out.is_empty());
    map.within_radius([0.0; 3], f64::INFINITY, |_| true, &mut out)
        .unwrap();
    assert!(out.is_empty());
}

#[test]
fn tiny_and_huge_scales_match_brute_force() {
    let dir = temp();
    let mut out = Neighbours::new();
    for (i, &(origin, extent)) in [(0.0, 1e-6), (-5e5, 1e6), (1e6, 1e-6), (1e-6, 1e-6)]
        .iter()
        .enumerate()
    {
        let photons = random_photons(800, 10 + i as u64, origin, extent);
        let p = dir.path().join(format!("s{i}.gpm"));
        build(&p, &photons, 2, small_opts());
        let map = PhotonMap::open(&p, CacheOptions::default()).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(i as u64);
        for _ in 0..30 {
            let at = [0, 1, 2].map(|_| origin + rng.gen_range(-0.2..1.2) * extent);
            let r2 = (extent * 0.2).powi(2);
            assert_eq!(
                knn_d2(&map, at, 10, r2, false, &mut out),
                brute(&map, at, 10, r2, false)
            );
        }
        // Decoded positions stay within the quantisation bound of the pushed ones.
        map.knn(photons[0].pos, 1, f64::INFINITY, |_| true, &mut out)
            .unwrap();
        let bound = extent * 2f64.powi(-24) + 8.0 * f64::EPSILON * (origin.abs() + extent);
        assert!(
            out.as_slice()[0].dist2.sqrt() <= bound * 3f64.sqrt(),
            "{} > {bound}",
            out.as_slice()[0].dist2.sqrt()
        );
    }
}

#[test]
fn radius_search_matches_brute_force_and_zstd_matches_raw_under_a_tiny_cache() {
    let dir = temp();
    let photons = room_photons(4000, 5);
    let raw = dir.path().join("raw.gpm");
    build(&raw, &photons, 2, small_opts());
    let z = dir.path().join("z.gpm");
    build(
        &z,
        &photons,
        2,
        BuildOptions {
            compression: Compression::Zstd {
                level: 1,
                shuffle: true,
            },
            ..small_opts()
        },
    );
    let raw = PhotonMap::open(&raw, CacheOptions::default()).unwrap();
    let budget = 3000; // about two blocks of 64 photons
    let z = PhotonMap::open(
        &z,
        CacheOptions {
            budget_bytes: budget,
        },
    )
    .unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(6);
    let (mut a, mut b) = (Neighbours::new(), Neighbours::new());
    for _ in 0..200 {
        let at = [
            rng.gen::<f64>() * 4.0,
            rng.gen::<f64>() * 3.0,
            rng.gen::<f64>() * 2.5,
        ];
        raw.within_radius(at, 0.09, |_| true, &mut a).unwrap();
        let d: Vec<f64> = a.iter().map(|n| n.dist2).collect();
        assert_eq!(d, brute(&raw, at, usize::MAX, 0.09, false));
        z.within_radius(at, 0.09, |_| true, &mut b).unwrap();
        assert_eq!(a.as_slice(), b.as_slice());
        assert!(z.cache_stats().resident_bytes <= budget);
    }
    // Shared by rayon threads, the cache still gives the same answers.
    use rayon::prelude::*;
    let queries: Vec<[f64; 3]> = (0..200).map(|i| [i as f64 * 0.02, 1.5, 1.0]).collect();
    let par: Vec<Vec<f64>> = queries
        .par_iter()
        .map_init(Neighbours::new, |out, &at| {
            knn_d2(&z, at, 30, 0.25, false, out)
        })
        .collect();
    for (at, got) in queries.iter().zip(par) {
        assert_eq!(got, brute(&raw, *at, 30, 0.25, false));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn knn_matches_brute_force(
        seed in 0u64..1000,
        n in 0usize..400,
        clustered in any::<bool>(),
        k in 1usize..60,
        r2 in prop_oneof![Just(f64::INFINITY), 0.0f64..0.5],
        caustic_only in any::<bool>(),
        queries in proptest::collection::vec((-0.5f64..1.5, -0.5f64..1.5, -0.5f64..1.5), 1..8),
    ) {
        let dir = temp();
        let mut photons = random_photons(n, seed, 0.0, 1.0);
        if clustered {
            // Many exact duplicates and coplanar photons: ties everywhere.
            for (i, p) in photons.iter_mut().enumerate() {
                p.pos = [(i % 5) as f64 * 0.25, 0.5, ((i / 5) % 3) as f64 * 0.1];
            }
        }
        let path = dir.path().join("p.gpm");
        build(&path, &photons, 2, BuildOptions { block_photons: 16, group_photons: 4, ..small_opts() });
        let map = PhotonMap::open(&path, CacheOptions::default()).unwrap();
        let mut out = Neighbours::new();
        for (x, y, z) in queries {
            let at = [x, y, z];
            prop_assert_eq!(knn_d2(&map, at, k, r2, caustic_only, &mut out), brute(&map, at, k, r2, caustic_only));
            prop_assert!(out.iter().all(|n| !caustic_only || n.photon.flags & PhotonFlags::CAUSTIC != 0));
        }
    }
}

// ---- Failure modes -------------------------------------------------------------------

fn sample_map(dir: &Path, compression: Compression) -> PathBuf {
    let path = dir.join("c.gpm");
    build(
        &path,
        &room_photons(1000, 7),
        1,
        BuildOptions {
            compression,
            ..small_opts()
        },
    );
    path
}

fn open_err(path: &Path) -> String {
    match PhotonMap::open(path, CacheOptions::default()) {
        Ok(_) => panic!("{} opened", path.display()),
        Err(e) => e.to_string().replace(&path.display().to_string(), "MAP"),
    }
}

fn header_len(bytes: &[u8]) -> usize {
    bytes.windows(2).position(|w| w == b"\n\n").unwrap() + 2
}

#[test]
fn truncated_files_are_reported_as_truncated() {
    let dir = temp();
    let path = sample_map(dir.path(), Compression::Raw);
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.gpm");
    for len in [
        0,
        5,
        40,
        header_len(&bytes),
        header_len(&bytes) + 300,
        bytes.len() / 2,
        bytes.len() - 1,
    ] {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        let e = open_err(&cut);
        assert!(e.starts_with("MAP: truncated photon map ("), "{len}: {e}");
        assert!(
            e.ends_with("the build was interrupted or the copy is incomplete: rebuild the map"),
            "{e}"
        );
    }
    std::fs::write(&cut, &bytes[..bytes.len() - 1]).unwrap();
    assert_eq!(
        open_err(&cut),
        "MAP: truncated photon map (no footer at the end of the file); the build was interrupted or the copy is incomplete: rebuild the map"
    );
}

#[test]
fn corrupt_bytes_are_found_where_they_are() {
    let dir = temp();
    for compression in [
        Compression::Raw,
        Compression::Zstd {
            level: 3,
            shuffle: false,
        },
    ] {
        let path = sample_map(dir.path(), compression);
        let good = std::fs::read(&path).unwrap();
        let flip = |at: usize| {
            let mut b = good.clone();
            b[at] ^= 0x10;
            std::fs::write(&path, &b).unwrap();
        };
        let h = header_len(&good);
        let mismatch = |part: &str| {
            format!("MAP: checksum mismatch in {part}; the file is corrupt: rebuild the map or restore a good copy")
        };
        flip(20); // the command line
        assert_eq!(open_err(&path), mismatch("text header and preamble"));
        flip(h + 20); // photon count in the preamble
        assert_eq!(open_err(&path), mismatch("text header and preamble"));
        flip(h + 192 + 10); // a tree node
        assert_eq!(open_err(&path), mismatch("kd-tree nodes and block index"));
        flip(good.len() - 30); // the footer
        assert_eq!(open_err(&path), mismatch("footer"));
        // A block: open is cheap and does not see it; verify does, and so does a query on a
        // compressed map.
        flip(good.len() - 64 - 5);
        let map = PhotonMap::open(&path, CacheOptions::default()).unwrap();
        let last = map.block_count() - 1;
        let e = map
            .verify()
            .unwrap_err()
            .to_string()
            .replace(&path.display().to_string(), "MAP");
        assert_eq!(e, mismatch(&format!("block {last}")));
        if compression != Compression::Raw {
            let mut out = Neighbours::new();
            let err = map
                .within_radius([0.0; 3], f64::INFINITY, |_| true, &mut out)
                .unwrap_err();
            assert!(matches!(err, Error::ChecksumMismatch { .. }), "{err}");
        }
    }
}

#[test]
fn foreign_and_future_files_are_refused_with_a_reason() {
    let dir = temp();
    let other = dir.path().join("other.gpm");
    std::fs::write(&other, b"P6\n1 1\n255\n...").unwrap();
    assert_eq!(
        open_err(&other),
        "MAP: not a radphoton photon map (it does not start with #?RADIANCE)"
    );
    std::fs::write(
        &other,
        b"#?RADIANCE\nmkpmap -apg x 10\nFORMAT=Radiance_Global_Photon_Map\n\n\x02\x00binary",
    )
    .unwrap();
    assert_eq!(
        open_err(&other),
        "MAP: is a RADIANCE photon map (Radiance_Global_Photon_Map); rebuild it with radphoton's mkpmap"
    );
    std::fs::write(&other, b"#?RADIANCE\noconv\nFORMAT=Radiance_octree\n\nxx").unwrap();
    assert_eq!(
        open_err(&other),
        "MAP: is a RADIANCE photon map (Radiance_octree); rebuild it with radphoton's mkpmap"
    );
    std::fs::write(&other, b"#?RADIANCE\npcomb\nFORMAT=32-bit_rle_rgbe\n\nxx").unwrap();
    assert_eq!(
        open_err(&other),
        "MAP: not a radphoton photon map (its FORMAT is 32-bit_rle_rgbe)"
    );
    // Maps of format version 1 (before the 19-byte record) and 2 (before the sibling-pair
    // trees) and a future version: the footer rewritten with a valid checksum, as such a
    // file's own would be.
    let path = sample_map(dir.path(), Compression::Raw);
    let good = std::fs::read(&path).unwrap();
    for version in [1u32, 2, 4] {
        let mut b = good.clone();
        let f = b.len() - 64;
        b[f + 8..f + 12].copy_from_slice(&version.to_le_bytes());
        let sum = radphoton_storage::checksum::checksum64(&b[f..f + 56]);
        b[f + 56..].copy_from_slice(&sum.to_le_bytes());
        std::fs::write(&path, &b).unwrap();
        assert_eq!(
            open_err(&path),
            format!("MAP: photon map format version {version} is not supported (this build reads version 3); rebuild the map with this mkpmap")
        );
    }
}

#[test]
fn spill_files_vanish_and_no_partial_map_is_left() {
    let dir = temp();
    let path = dir.path().join("m.gpm");
    let photons = room_photons(3000, 8);
    // Abandoned build: spill directory removed, no map.
    let b = MapBuilder::new(
        &path,
        MapKind::Caustic,
        BuildOptions {
            memory_budget: 20_000,
            ..small_opts()
        },
    )
    .unwrap();
    let spill = b.spill_path().to_path_buf();
    {
        let mut s = b.sink();
        photons.iter().for_each(|p| s.push(*p));
    }
    assert!(
        std::fs::read_dir(&spill).unwrap().count() > 1,
        "runs were spilled"
    );
    drop(b);
    assert!(!spill.exists());
    assert!(!path.exists());
    // Finishing with a live sink is refused.
    let b = MapBuilder::new(&path, MapKind::Caustic, small_opts()).unwrap();
    let s = b.sink();
    assert!(matches!(b.finish(), Err(Error::SinksAlive { live: 1 })));
    drop(s);
    assert!(!path.exists());
    // A finished build leaves exactly the map.
    let s = build(
        &path,
        &photons,
        2,
        BuildOptions {
            memory_budget: 20_000,
            ..small_opts()
        },
    );
    assert!(s.runs > 2);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("m.gpm")]);
    // Bad options are refused up front.
    for opts in [
        BuildOptions {
            block_photons: 0,
            ..small_opts()
        },
        BuildOptions {
            group_photons: 100,
            ..small_opts()
        },
        BuildOptions {
            compression: Compression::Zstd {
                level: 40,
                shuffle: false,
            },
            ..small_opts()
        },
    ] {
        assert!(matches!(
            MapBuilder::new(&path, MapKind::Global, opts),
            Err(Error::InvalidArgument(_))
        ));
    }
}

#[test]
fn header_is_radiance_style_text() {
    let dir = temp();
    let path = sample_map(
        dir.path(),
        Compression::Zstd {
            level: 3,
            shuffle: true,
        },
    );
    let bytes = std::fs::read(&path).unwrap();
    let text = std::str::from_utf8(&bytes[..header_len(&bytes)]).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "#?RADIANCE");
    assert_eq!(lines[1], "mkpmap -apg test.gpm 1k test.oct");
    assert!(lines.contains(&"FORMAT=Radphoton_Global_Photon_Map"));
    assert!(lines.contains(&"PHOTON_COUNT=1000"));
    assert!(lines.contains(&"COMPRESSION=zstd:3+shuffle"));
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("BOUNDING_BOX=0e0 0e0 0e0 4e0 3e0 2.5e0")),
        "{text}"
    );
    let map = PhotonMap::open(&path, CacheOptions::default()).unwrap();
    let h = map.header();
    assert_eq!((h.bounds_min, h.bounds_max), ([0.0; 3], [4.0, 3.0, 2.5]));
    assert!(h.centre_of_gravity.iter().all(|c| c.is_finite()) && h.mean_distance > 0.5);
}
