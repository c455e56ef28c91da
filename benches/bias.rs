//! Cost of one bias-compensated density estimate (`gather::bias::compensate`) against the
//! fixed-bandwidth disc estimate, for min/max 10/100 and 50/500, on nearest-photon sets of
//! uniform density and of a sharp 10:1 edge (where the search narrows). The kNN search that
//! fills the set is not included: this is the estimate's own cost.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use radphoton::gather::bias::compensate;
use radphoton::gather::density::disc_irradiance;
use radphoton_storage::{Neighbour, Photon};
use rand::{Rng, SeedableRng};

/// `sets` nearest-photon lists of `max` photons around the origin: density 1 for x < 0
/// and `right` for x >= 0, the query point at x uniform in [-0.1, 0.1] times the radius.
fn sets(max: usize, right: f64, count: usize) -> Vec<Vec<Neighbour>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(max as u64);
    let radius = 2.0 * (max as f64 / (std::f64::consts::PI * right.min(1.0))).sqrt();
    (0..count)
        .map(|_| {
            let x0 = (rng.gen::<f64>() - 0.5) * 0.2 * radius;
            let n = (std::f64::consts::PI * radius * radius) as usize;
            let mut all: Vec<Neighbour> = (0..n)
                .filter_map(|_| {
                    let r = radius * rng.gen::<f64>().sqrt();
                    let phi = std::f64::consts::TAU * rng.gen::<f64>();
                    let (x, y) = (x0 + r * phi.cos(), r * phi.sin());
                    let keep = x < 0.0 || rng.gen::<f64>() < right;
                    keep.then(|| Neighbour {
                        dist2: (x - x0).powi(2) + y * y,
                        photon: Photon {
                            pos: [x, y, 0.0],
                            flux: [1.0; 3],
                            ..Photon::default()
                        },
                    })
                })
                .collect();
            all.sort_by(|a, b| a.dist2.total_cmp(&b.dist2));
            all.truncate(max);
            all
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for (min, max) in [(10, 100), (50, 500)] {
        for (scene, right) in [("uniform", 1.0), ("edge", 0.1)] {
            let sets = sets(max, right, 64);
            let mut i = 0;
            c.bench_function(&format!("bias/fixed/{max}/{scene}"), |b| {
                b.iter(|| {
                    i = (i + 1) % sets.len();
                    black_box(disc_irradiance(black_box(&sets[i])))
                })
            });
            c.bench_function(&format!("bias/compensate/{min}-{max}/{scene}"), |b| {
                b.iter(|| {
                    i = (i + 1) % sets.len();
                    black_box(compensate(black_box(&sets[i]), min, max))
                })
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
