//! Ambient super-sampling (`-as`), RADIANCE's idea for our Monte Carlo ambient (`-aa 0`):
//! after the stratified pass over the `-ad` divisions, the extra samples go to the
//! divisions whose value differs most from their neighbours', where the integrand changes
//! fastest (a bright window's edge, a small glowing patch).
//!
//! Allocation: each division's score is the spread of its four neighbours' brightness
//! (wrapping around in azimuth); the `-as` samples (scaled by the ray's weight as `-ad` is)
//! are shared out in proportion to the scores, rounded at random.
//!
//! Unbiased by construction: a division is estimated by the mean of its first sample and
//! its extra ones, which is unbiased as long as the number of extra samples does not
//! depend on that first sample. So a division's score looks only at its neighbours, and
//! its share is normalised by the total score computed as if its own value were unknown.
//! (RADIANCE's scores include the division's own sample, and a division whose sample
//! missed a small bright feature then tends to get no extra samples: its estimate is
//! biased low. Ours, like RADIANCE's, spends about `-as` samples, not exactly.)

use super::trace::{RayState, Tracer};
use crate::geom::Hit;
use crate::material::{AmbientLobe, Rgb};
use crate::sampling::{stratified_cosine, SampleRng};
use rand::Rng;

/// The stratified pass's result, one entry per division (row-major: `i * np + j`).
pub(crate) struct Strata {
    pub nt: usize,
    pub np: usize,
    /// Each division's value (already scaled by roulette; black if the sample was cut).
    pub values: Vec<Rgb>,
    /// Weight of each sample ray (the lobe's share, as the stratified pass used).
    pub child_weight: f64,
}

impl Tracer {
    /// Re-estimates the divisions of `strata` that differ most from their neighbours with
    /// `extra` new samples in all (see the module docs); returns how many were traced.
    pub(crate) fn ambient_super_sample(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        strata: &mut Strata,
        extra: usize,
        rng: &mut SampleRng,
    ) -> usize {
        if extra == 0 || strata.values.len() < 2 {
            return 0;
        }
        let shares = allocate(strata, extra, rng);
        let mut traced = 0;
        for (k, &n) in shares.iter().enumerate() {
            if n == 0 {
                continue;
            }
            let (i, j) = (k / strata.np, k % strata.np);
            let mut sum = strata.values[k];
            for _ in 0..n {
                sum += self.ambient_sample(hit, lobe, st, strata, i, j, rng);
            }
            strata.values[k] = sum / (n + 1) as f64;
            traced += n;
        }
        traced
    }

    /// One sample ray in division (`i`, `j`), its value scaled by roulette.
    #[allow(clippy::too_many_arguments)]
    fn ambient_sample(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        strata: &Strata,
        i: usize,
        j: usize,
        rng: &mut SampleRng,
    ) -> Rgb {
        let Some(scale) = self.admit(st.level + 1, strata.child_weight, rng) else {
            return Rgb::BLACK;
        };
        let dir = stratified_cosine(
            lobe.normal,
            i,
            j,
            strata.nt,
            strata.np,
            rng.gen(),
            rng.gen(),
        );
        let child = RayState {
            level: st.level + 1,
            weight: strata.child_weight * scale,
            ambient_depth: st.ambient_depth + 1,
            indirect: true,
            primary: false,
            irradiance: false,
            clip: st.clip.clone(),
            medium: st.medium.clone(),
        };
        let (v, _) = self.radiance(hit.spawn_ray(dir), &child, rng);
        v * scale
    }
}

/// The divisions next to `k` (wrapping around in azimuth).
fn neighbours(k: usize, nt: usize, np: usize) -> impl Iterator<Item = usize> {
    let (i, j) = (k / np, k % np);
    let mut out = [usize::MAX; 4];
    if np > 1 {
        out[0] = i * np + (j + 1) % np;
        out[1] = i * np + (j + np - 1) % np;
        if np == 2 {
            out[1] = usize::MAX;
        }
    }
    if i + 1 < nt {
        out[2] = k + np;
    }
    if i > 0 {
        out[3] = k - np;
    }
    out.into_iter().filter(|&m| m != usize::MAX)
}

/// Spread (sum of squared deviations from their mean) of the values of `k`'s neighbours,
/// leaving out division `skip`.
fn spread(b: &[f64], k: usize, nt: usize, np: usize, skip: usize) -> f64 {
    let (mut n, mut sum, mut sum2) = (0.0, 0.0, 0.0);
    for m in neighbours(k, nt, np).filter(|&m| m != skip) {
        n += 1.0;
        sum += b[m];
        sum2 += b[m] * b[m];
    }
    if n < 2.0 {
        return 0.0;
    }
    (sum2 - sum * sum / n).max(0.0)
}

/// How many extra samples each division gets (see the module docs): about `extra` in all,
/// in proportion to the spread of each division's neighbours, randomly rounded.
pub(crate) fn allocate<R: Rng + ?Sized>(strata: &Strata, extra: usize, rng: &mut R) -> Vec<usize> {
    let (nt, np) = (strata.nt, strata.np);
    let b: Vec<f64> = strata.values.iter().map(|v| v.bright()).collect();
    let none = usize::MAX;
    let score: Vec<f64> = (0..b.len()).map(|k| spread(&b, k, nt, np, none)).collect();
    let total: f64 = score.iter().sum();
    let mut shares = vec![0usize; b.len()];
    if !(total > 0.0 && total.is_finite()) {
        return shares;
    }
    for k in 0..b.len() {
        if score[k] <= 0.0 {
            continue;
        }
        // The total as it would be without division k's own value, so that its share does
        // not depend on it.
        let mut without = total;
        for m in neighbours(k, nt, np) {
            without += spread(&b, m, nt, np, k) - score[m];
        }
        if without <= 0.0 {
            continue;
        }
        let x = extra as f64 * score[k] / without;
        shares[k] = (x + rng.gen::<f64>()) as usize;
    }
    shares
}

#[cfg(test)]
mod tests {
    use super::super::params::RenderParams;
    use super::super::trace::Tracer;
    use super::super::tracer::{RayTracer, TraceRequest};
    use super::*;
    use crate::scene::{load_str, LoadOptions};
    use crate::world::World;
    use glam::DVec3;
    use rand::SeedableRng;
    use std::f64::consts::PI;
    use std::sync::Arc;

    #[test]
    fn allocation_follows_the_differences() {
        // A 4 x 12 hemisphere, dark but for one bright division: its four neighbours see
        // a spread and share the samples; it does not (its own value may not count), nor
        // does any other division.
        let mut values = vec![Rgb::BLACK; 48];
        let bright = 2 * 12 + 5;
        values[bright] = Rgb::WHITE * 10.0;
        let strata = Strata {
            nt: 4,
            np: 12,
            values,
            child_weight: 0.01,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let shares = allocate(&strata, 40, &mut rng);
        let near = [2 * 12 + 4, 2 * 12 + 6, 12 + 5, 3 * 12 + 5];
        for (k, n) in shares.iter().enumerate() {
            if near.contains(&k) {
                // Equal scores: 10 each, rounded at random.
                assert!((10..=11).contains(n), "division {k}: {shares:?}");
            } else {
                assert_eq!(*n, 0, "division {k}");
            }
        }
        // A flat hemisphere gets none.
        let flat = Strata {
            values: vec![Rgb::WHITE; 48],
            ..strata
        };
        assert_eq!(allocate(&flat, 40, &mut rng).iter().sum::<usize>(), 0);
    }

    /// A glowing disc (radius 0.3, radiance 10, not a direct source) 1 above a sensor
    /// facing it: E = pi L a^2 / (h^2 + a^2), reached only by ambient rays.
    fn disc_tracer(ad: i32, as_: i32) -> Tracer {
        let text = "void glow patch 0 0 4 10 10 10 0\npatch ring disc 0 0 8 0 0 1 0 0 -1 0 0.3\n";
        let scene = load_str(text, "test", &LoadOptions::default()).expect("scene parses");
        let world = Arc::new(World::from_scene(scene).expect("world builds"));
        let mut p = RenderParams::rtrace_defaults();
        p.ambient.bounces = 1;
        p.ambient.divisions = ad;
        p.ambient.super_samples = as_;
        p.ambient.accuracy = 0.0;
        p.limit_weight = 1e-6;
        Tracer::new(world, p)
    }

    fn mean_var(t: &Tracer, n: u64) -> (f64, f64) {
        let v: Vec<f64> = (0..n)
            .map(|i| {
                let req = TraceRequest {
                    irradiance_at_hit: false,
                    sample_index: i,
                };
                t.irradiance(DVec3::ZERO, DVec3::Z, &req).r
            })
            .collect();
        let m = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
        (m, var)
    }

    #[test]
    fn super_samples_stay_unbiased_and_cut_the_variance() {
        let want = PI * 10.0 * 0.09 / 1.09;
        let n = 400;
        // -ad 32 gives 3 x 9 = 27 divisions; -as 53 brings the rays to about 80.
        let (m0, v0) = mean_var(&disc_tracer(32, 0), n);
        let (m1, v1) = mean_var(&disc_tracer(32, 53), n);
        // Tolerance: 4 standard errors of each mean (sqrt(var / n)).
        for (m, v, what) in [(m0, v0, "-as 0"), (m1, v1, "-as 53")] {
            let se = (v / n as f64).sqrt();
            assert!(
                (m - want).abs() < 4.0 * se,
                "{what}: mean {m}, want {want}, se {se}"
            );
        }
        // The disc's edge crosses the first row of divisions: the extra samples there must
        // lower the variance (measured: 1.88 -> 1.50 with these streams; the streams are
        // fixed, so this is deterministic). At equal ray count, -ad 64 (80 divisions,
        // variance 0.60) does better still on this scene: see docs/render.md.
        assert!(v1 < v0, "variance with -as {v1} vs without {v0}");
    }
}
