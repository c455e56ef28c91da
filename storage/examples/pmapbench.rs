//! Whole-program benchmark driver (run under `/usr/bin/time -v` by storage/benches/run.sh
//! for peak RSS). Synthetic photons lie on the six planes of a 4 × 3 × 2.5 m room.
//!
//! ```text
//! pmapbench build N OUT [raw|zstd:L|zstd:L+shuffle] BUDGET_MIB
//! pmapbench knn MAP K QUERIES THREADS CACHE_BYTES
//! pmapbench mem N K QUERIES THREADS        in-memory kd-tree baseline on the same photons
//! pmapbench sizes N DIR                    bytes/photon of each encoding
//! pmapbench digest MAP QUERIES CACHE_BYTES  fingerprint of mixed queries' full results
//! ```
//! `digest` runs kNN (k of 1 to 500, finite and infinite radii, with and without a direction
//! filter) and radius searches and hashes every result's distance and decoded photon in
//! order: two builds (or two formats) answer identically when their digests match.

#[path = "../benches/support/baseline.rs"]
mod baseline;

use std::time::Instant;

use radphoton_storage::{
    BuildOptions, CacheOptions, Compression, MapBuilder, MapKind, Neighbours, Photon, PhotonMap,
};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

const ROOM: [f64; 3] = [4.0, 3.0, 2.5];

fn room_photon(i: u64) -> Photon {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(i);
    let axis = rng.gen_range(0..3);
    let mut pos = [0, 1, 2].map(|a| rng.gen::<f64>() * ROOM[a]);
    let far = rng.gen::<bool>();
    pos[axis] = if far { ROOM[axis] } else { 0.0 };
    // Clustered: half the photons near a few bright spots (light pools on the floor).
    if rng.gen::<f64>() < 0.5 {
        let spot = rng.gen_range(0..4) as f64;
        for a in 0..3 {
            if a != axis {
                pos[a] = (ROOM[a] * (0.2 + 0.2 * spot) + rng.gen::<f64>() * 0.3).min(ROOM[a]);
            }
        }
    }
    let mut dir = [0.0f32; 3];
    dir[axis] = if far { -1.0 } else { 1.0 };
    let f = 1e-4 * (0.5 + rng.gen::<f32>());
    Photon {
        pos,
        dir,
        flux: [f, f * 0.9, f * 0.8],
        source: rng.gen_range(0..3),
        flags: rng.gen_range(0..2),
    }
}

/// Query points from the photon distribution; in random order, or with ORDER=coherent in
/// Morton order, as a renderer's neighbouring pixels gather in neighbouring places.
fn queries(n: usize) -> Vec<[f64; 3]> {
    let mut q: Vec<[f64; 3]> = (0..n as u64)
        .map(|i| room_photon(0x5eed_0000_0000 + i).pos)
        .collect();
    if std::env::var("ORDER").is_ok_and(|o| o == "coherent") {
        let kb = radphoton_storage::morton::KeyBox::new([0.0; 3], ROOM);
        q.sort_by_key(|p| kb.key(*p));
    }
    q
}

fn parse_compression(s: &str) -> Compression {
    match s.strip_prefix("zstd:") {
        None => Compression::Raw,
        Some(rest) => {
            let (level, shuffle) = match rest.strip_suffix("+shuffle") {
                Some(l) => (l, true),
                None => (rest, false),
            };
            Compression::Zstd {
                level: level.parse().expect("zstd level"),
                shuffle,
            }
        }
    }
}

fn build(n: u64, out: &str, compression: Compression, budget_mib: usize) -> f64 {
    let opts = BuildOptions {
        compression,
        memory_budget: budget_mib << 20,
        command_line: format!("pmapbench build {n} {out}"),
        bounds_hint: Some(([0.0; 3], ROOM)),
        ..Default::default()
    };
    // BLOCK and GROUP override the photons per block and per group.
    let env = |name: &str, default: usize| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let opts = BuildOptions {
        block_photons: env("BLOCK", opts.block_photons),
        group_photons: env("GROUP", opts.group_photons),
        ..opts
    };
    let t = Instant::now();
    let b = MapBuilder::new(out, MapKind::Global, opts).expect("builder");
    let threads = 2u64;
    std::thread::scope(|s| {
        for t in 0..threads {
            let mut sink = b.sink();
            s.spawn(move || {
                let mut i = t;
                while i < n {
                    sink.push(room_photon(i));
                    i += threads;
                }
            });
        }
    });
    let summary = b.finish().expect("finish");
    let secs = t.elapsed().as_secs_f64();
    println!(
        "build n={n} {} budget={budget_mib}MiB: {secs:.2} s, {:.0} photons/s, {} bytes, {:.3} bytes/photon, {} runs",
        compression.describe(),
        n as f64 / secs,
        summary.header.file_len,
        summary.header.bytes_per_photon(),
        summary.runs
    );
    summary.header.bytes_per_photon()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

/// Peak RSS, and the current RSS split into anonymous memory (heap, cache) and mapped
/// file pages (which the kernel may drop under pressure).
fn vm_hwm() -> String {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .unwrap_or("?")
            .to_string()
    };
    format!(
        "{} kB (now RssAnon {} kB, RssFile {} kB)",
        field("VmHWM"),
        field("RssAnon"),
        field("RssFile")
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = |i: usize| {
        args.get(i)
            .map(String::as_str)
            .unwrap_or_else(|| panic!("missing argument {i}; see the module doc"))
    };
    match a(0) {
        "build" => {
            build(
                a(1).parse().unwrap(),
                a(2),
                parse_compression(a(3)),
                a(4).parse().unwrap(),
            );
            println!("VmHWM {}", vm_hwm());
        }
        "knn" => {
            let (k, nq, threads, cache): (usize, usize, usize, usize) = (
                a(2).parse().unwrap(),
                a(3).parse().unwrap(),
                a(4).parse().unwrap(),
                a(5).parse().unwrap(),
            );
            let map = PhotonMap::open(
                a(1),
                CacheOptions {
                    budget_bytes: cache,
                },
            )
            .expect("open");
            let qs = queries(nq);
            // A warm-up pass over all the queries first (page faults of the mapping, block
            // cache), as a renderer's millions of gathers amortise them.
            let run = |qs: &[[f64; 3]]| {
                pool(threads).install(|| {
                    qs.par_iter()
                        .map_init(Neighbours::new, |out, &q| {
                            map.knn(q, k, f64::INFINITY, |_| true, out).expect("knn");
                            out.len()
                        })
                        .sum::<usize>()
                })
            };
            // Work per query, counted on one thread before the timed runs.
            let mut out = Neighbours::new();
            for &q in qs.iter().step_by(10) {
                map.knn(q, k, f64::INFINITY, |_| true, &mut out)
                    .expect("knn");
            }
            let st = out.stats();
            let per = |v: u64| v as f64 / st.queries.max(1) as f64;
            println!(
                "per query: {:.2} blocks entered, {:.2} fetched, {:.1} groups, {:.1} photons admitted",
                per(st.blocks),
                per(st.fetched),
                per(st.groups),
                per(st.admitted)
            );
            run(&qs);
            let t = Instant::now();
            let found = run(&qs);
            let secs = t.elapsed().as_secs_f64();
            let s = map.cache_stats();
            println!(
                "knn {} k={k} threads={threads} cache={cache}: {:.0} queries/s ({:.0}/s per thread), {found} found, cache hits {} misses {} resident {} B, VmHWM {}",
                map.header().compression.describe(),
                nq as f64 / secs,
                nq as f64 / secs / threads as f64,
                s.hits,
                s.misses,
                s.resident_bytes,
                vm_hwm()
            );
        }
        "mem" => {
            let (n, k, nq, threads): (u64, usize, usize, usize) = (
                a(1).parse().unwrap(),
                a(2).parse().unwrap(),
                a(3).parse().unwrap(),
                a(4).parse().unwrap(),
            );
            let pts: Vec<[f64; 3]> = (0..n).into_par_iter().map(|i| room_photon(i).pos).collect();
            let t = Instant::now();
            let tree = baseline::KdTree::new(pts);
            let build_s = t.elapsed().as_secs_f64();
            let qs = queries(nq);
            let run = |qs: &[[f64; 3]]| {
                pool(threads).install(|| {
                    qs.par_iter()
                        .map_init(Vec::new, |heap, &q| {
                            tree.knn(q, k, heap);
                            heap.len()
                        })
                        .sum::<usize>()
                })
            };
            run(&qs);
            let t = Instant::now();
            let found = run(&qs);
            let secs = t.elapsed().as_secs_f64();
            println!(
                "knn in-memory kd-tree n={n} k={k} threads={threads}: {:.0} queries/s ({:.0}/s per thread), {found} found, tree build {build_s:.2} s, VmHWM {}",
                nq as f64 / secs,
                nq as f64 / secs / threads as f64,
                vm_hwm()
            );
        }
        "sizes" => {
            let n: u64 = a(1).parse().unwrap();
            let dir = a(2);
            for c in [
                "raw",
                "zstd:1",
                "zstd:1+shuffle",
                "zstd:3",
                "zstd:3+shuffle",
                "zstd:9",
                "zstd:9+shuffle",
                "zstd:19",
                "zstd:19+shuffle",
            ] {
                let path = format!("{dir}/sizes.gpm");
                build(n, &path, parse_compression(c), 256);
                let _ = std::fs::remove_file(&path);
            }
        }
        "digest" => {
            let (nq, cache): (usize, usize) = (a(2).parse().unwrap(), a(3).parse().unwrap());
            let map = PhotonMap::open(
                a(1),
                CacheOptions {
                    budget_bytes: cache,
                },
            )
            .expect("open");
            let mut out = Neighbours::new();
            let mut bytes = Vec::new();
            let mut results = 0usize;
            for (i, q) in queries(nq).into_iter().enumerate() {
                let k = [1, 10, 50, 101, 500][i % 5];
                let r2 = [f64::INFINITY, 0.01, 0.0004][i % 3];
                let up = [0.0f32, 0.0, 1.0];
                match i % 7 {
                    0 => map.within_radius(q, r2.min(0.003), |_| true, &mut out),
                    1 | 2 => map.knn(
                        q,
                        k,
                        r2,
                        |p| p.dir[0] * up[0] + p.dir[1] * up[1] + p.dir[2] * up[2] > 0.0,
                        &mut out,
                    ),
                    _ => map.knn(q, k, r2, |_| true, &mut out),
                }
                .expect("query");
                results += out.len();
                for n in out.iter() {
                    let p = &n.photon;
                    bytes.extend_from_slice(&n.dist2.to_bits().to_le_bytes());
                    p.pos
                        .iter()
                        .for_each(|c| bytes.extend_from_slice(&c.to_bits().to_le_bytes()));
                    p.dir
                        .iter()
                        .for_each(|c| bytes.extend_from_slice(&c.to_bits().to_le_bytes()));
                    p.flux
                        .iter()
                        .for_each(|c| bytes.extend_from_slice(&c.to_bits().to_le_bytes()));
                    bytes.extend_from_slice(&p.source.to_le_bytes());
                    bytes.push(p.flags);
                }
            }
            println!(
                "digest {:016x} over {nq} queries, {results} results",
                radphoton_storage::checksum::checksum64(&bytes)
            );
        }
        other => panic!("unknown command {other}; see the module doc"),
    }
}
