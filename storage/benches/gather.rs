//! Criterion benches: build throughput and kNN gathering (k = 50, 500) on a raw map, a zstd
//! map with 10 % and 100 % cache budgets, and the in-memory kd-tree baseline, in one run.
//! Sizes are small so a run takes a few minutes; the large figures come from
//! `examples/pmapbench.rs` via `benches/run.sh`.

#[path = "support/baseline.rs"]
mod baseline;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use radphoton_storage::{
    BuildOptions, CacheOptions, Compression, MapBuilder, MapKind, Neighbours, Photon, PhotonMap,
};
use rand::{Rng, SeedableRng};

const N: u64 = 200_000;

fn photon(i: u64) -> Photon {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(i);
    let axis = rng.gen_range(0..3);
    let room = [4.0, 3.0, 2.5];
    let mut pos = [0, 1, 2].map(|a| rng.gen::<f64>() * room[a]);
    pos[axis] = if rng.gen() { room[axis] } else { 0.0 };
    Photon {
        pos,
        dir: [0.0, 0.0, 1.0],
        flux: [1e-4; 3],
        ..Default::default()
    }
}

fn build(path: &std::path::Path, compression: Compression) {
    let b = MapBuilder::new(
        path,
        MapKind::Global,
        BuildOptions {
            compression,
            ..Default::default()
        },
    )
    .unwrap();
    let mut s = b.sink();
    (0..N).for_each(|i| s.push(photon(i)));
    drop(s);
    b.finish().unwrap();
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("build");
    g.sample_size(10).throughput(Throughput::Elements(N));
    g.bench_function("raw_2e5", |b| {
        b.iter(|| build(&dir.path().join("b.gpm"), Compression::Raw))
    });
    g.finish();

    let raw_path = dir.path().join("raw.gpm");
    let z_path = dir.path().join("z.gpm");
    build(&raw_path, Compression::Raw);
    build(
        &z_path,
        Compression::Zstd {
            level: 3,
            shuffle: true,
        },
    );
    let raw = PhotonMap::open(&raw_path, CacheOptions::default()).unwrap();
    let payload = N as usize * 20;
    let z10 = PhotonMap::open(
        &z_path,
        CacheOptions {
            budget_bytes: payload / 10,
        },
    )
    .unwrap();
    let z100 = PhotonMap::open(
        &z_path,
        CacheOptions {
            budget_bytes: payload * 2,
        },
    )
    .unwrap();
    let tree = baseline::KdTree::new((0..N).map(|i| photon(i).pos).collect());
    let queries: Vec<[f64; 3]> = (0..1000u64).map(|i| photon(1 << 40 | i).pos).collect();

    // The baseline must agree with the map before its speed means anything. Stored positions
    // are within 3.0e-8 of their block's extent per axis (format 2), at most 4 m here, so a
    // squared distance d^2 (d below 0.5 m for k = 50) differs by at most 2 d sqrt(3) 1.2e-7
    // + (sqrt(3) 1.2e-7)^2 < 2.1e-7.
    let (mut out, mut heap) = (Neighbours::new(), Vec::new());
    for &q in &queries[..20] {
        raw.knn(q, 50, f64::INFINITY, |_| true, &mut out).unwrap();
        tree.knn(q, 50, &mut heap);
        let d: Vec<f64> = out.iter().map(|n| n.dist2).collect();
        let e: Vec<f64> = heap.iter().map(|h| h.0).collect();
        let worst = d
            .iter()
            .zip(&e)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            d.len() == e.len() && worst < 2.1e-7,
            "baseline disagrees at {q:?}: {worst} {:?} {:?}",
            &d[..3],
            &e[..3]
        );
    }

    let mut g = c.benchmark_group("knn");
    g.throughput(Throughput::Elements(queries.len() as u64));
    for k in [50usize, 500] {
        for (name, map) in [
            ("raw", &raw),
            ("zstd3_cache10", &z10),
            ("zstd3_cache100", &z100),
        ] {
            g.bench_with_input(BenchmarkId::new(name, k), &k, |b, &k| {
                b.iter(|| {
                    for &q in &queries {
                        map.knn(q, k, f64::INFINITY, |_| true, &mut out).unwrap();
                    }
                })
            });
        }
        g.bench_with_input(BenchmarkId::new("in_memory_kdtree", k), &k, |b, &k| {
            b.iter(|| {
                for &q in &queries {
                    tree.knn(q, k, &mut heap);
                }
            })
        });
    }
    g.finish();
}

criterion_group!(gather, benches);
criterion_main!(gather);
