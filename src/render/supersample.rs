//! Ambient super-sampling (`-as`), RADIANCE's idea for our Monte Carlo ambient (`-aa 0`):
//! after the stratified pass over the `-ad` divisions, the extra samples go to the
//! divisions whose value differs most from their neighbours', where the integrand changes
//! fastest (a bright window's edge, a small glowing patch).
//!
//! Allocation: each division's score is the spread of its four neighbours' brightness
//! (wrapping around in azimuth), standing in for its own variance; the `-as` samples (scaled
//! by the ray's weight as `-ad` is) are shared out as RADIANCE's `ambsupersamp` converges
//! to, Neyman's rule: a division's total samples in proportion to its standard deviation
//! (the square root of the score, not the score: shares in proportion to variances pile the
//! samples on a few divisions, and a noisy hemisphere, a photon-map furnace, say, then
//! ends up with more per-point error than without `-as`), each score pulled halfway to the
//! mean since a spread of three or four single samples is a poor estimate.
//!
//! The count is spent exactly, never more (as RADIANCE spends at most its count): the
//! proportion is a water level, found so that the divisions that ask for more than their
//! one sample share exactly the extra samples between them (the others get none), and the
//! shares are rounded systematically, one random offset along their running sum. (The
//! level used to be each division's `n + extra` share of the total score, and the shares
//! clamped at zero were not given back: 1.6 times the count on the Cornell box.)
//!
//! Nearly unbiased: a division is estimated by the mean of its first sample and its extra
//! ones, which is unbiased as long as the number of extra samples does not depend on that
//! first sample. A division's score looks only at its neighbours, so its share depends on
//! its own value only through the water level, one hemisphere-wide number of which its
//! value moves four scores out of `nt np`. (RADIANCE's scores include the division's own
//! sample, and a division whose sample missed a small bright feature then tends to get
//! no extra samples: its estimate is biased low.)

use super::trace::{RayState, Tracer};
use crate::geom::Hit;
use crate::material::{AmbientLobe, Rgb};
use crate::sampling::{stratified_cosine, SampleRng};
use rand::Rng;

/// The stratified pass's result, one entry per division (row-major: `i * np + j`).
#[derive(Clone)]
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
            aft: f64::INFINITY,
            eye_dist: st.eye_dist,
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

/// Spread (sum of squared deviations from their mean) of the values of `k`'s neighbours
/// (not `k`'s own: see the module docs), leaving out division `skip`.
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

/// Weight of the hemisphere's mean spread in a division's score: the spread of a few single
/// samples is itself very noisy (a chi-square of two or three degrees of freedom), so each
/// score is pulled halfway toward the mean. Measured on synthetic hemispheres (the tests):
/// without it, pure noise gets uneven shares and 40 % more variance than uniform extras.
const SHRINK: f64 = 0.5;

/// How many extra samples each division gets (see the module docs): Neyman's allocation,
/// each division's total samples (its first one included) in proportion to its estimated
/// standard deviation where that asks for more than the one it has, at a water level such
/// that the extra samples come to `extra`; the level of each division is found as if its
/// own value were unknown. The shares are rounded systematically (one random offset along
/// their running sum) and never exceed `extra` in all.
pub(crate) fn allocate<R: Rng + ?Sized>(strata: &Strata, extra: usize, rng: &mut R) -> Vec<usize> {
    let (nt, np) = (strata.nt, strata.np);
    let n = strata.values.len();
    let mut shares = vec![0usize; n];
    if extra == 0 || n == 0 {
        return shares;
    }
    let b: Vec<f64> = strata.values.iter().map(|v| v.bright()).collect();
    let none = usize::MAX;
    let sigma: Vec<f64> = (0..n).map(|k| spread(&b, k, nt, np, none).sqrt()).collect();
    if !sigma.iter().any(|&s| s > 0.0) || !sigma.iter().all(|s| s.is_finite()) {
        return shares;
    }
    let total: f64 = sigma.iter().sum();
    let water = WaterLevel::new(&sigma, extra as f64);
    // Each division's level differs from the hemisphere's in four scores: Newton's
    // method from the hemisphere's level takes a step or two.
    let start = water.solve(SHRINK * total / n as f64, &[], 1.0);
    let mut wanted = vec![0.0; n];
    for (k, want) in wanted.iter_mut().enumerate() {
        // The scores of k's neighbours as they would be without k's value.
        let mut changed = [(0.0, 0.0); 4];
        let mut count = 0;
        let mut t = total;
        for m in neighbours(k, nt, np) {
            let without = spread(&b, m, nt, np, k).sqrt();
            t += without - sigma[m];
            changed[count] = (sigma[m], without);
            count += 1;
        }
        if t <= 0.0 {
            continue;
        }
        let floor = SHRINK * t / n as f64;
        let level = water.solve(floor, &changed[..count], start);
        if level.is_finite() && level > 0.0 {
            *want = (level * ((1.0 - SHRINK) * sigma[k] + floor) - 1.0).max(0.0);
        }
    }
    // Each division's own level may leave the sum a little off `extra`; scale down any
    // excess (the scale depends on every value, but only through that small excess).
    let sum: f64 = wanted.iter().sum();
    let scale = if sum > extra as f64 {
        extra as f64 / sum
    } else {
        1.0
    };
    let mut cumulative = rng.gen::<f64>();
    let mut given = 0usize;
    for (k, &x) in wanted.iter().enumerate() {
        cumulative += x * scale;
        let upto = (cumulative as usize).min(extra);
        shares[k] = upto - given;
        given = upto;
    }
    shares
}

/// Neyman's water level over a hemisphere's standard deviations `sigma`: the `level` at
/// which `sum max(0, level w - 1) = extra`, with scores `w = (1 - SHRINK) sigma + floor`
/// (a division's total samples are `level w` where that exceeds its one sample). The
/// deviations are sorted once; each division's level then takes a few Newton steps with
/// its neighbours' deviations replaced.
struct WaterLevel {
    /// `sigma`, largest first, and the sums of its first `c` entries.
    sorted: Vec<f64>,
    prefix: Vec<f64>,
    extra: f64,
}

impl WaterLevel {
    fn new(sigma: &[f64], extra: f64) -> WaterLevel {
        let mut sorted = sigma.to_vec();
        sorted.sort_by(|x, y| y.total_cmp(x));
        let mut prefix = Vec::with_capacity(sorted.len() + 1);
        prefix.push(0.0);
        let mut acc = 0.0;
        for &x in &sorted {
            acc += x;
            prefix.push(acc);
        }
        WaterLevel {
            sorted,
            prefix,
            extra,
        }
    }

    /// The excess `sum max(0, level w - 1) - extra` and its slope in `level`, with the
    /// deviations in `changed` (`(sigma, instead)` pairs) replaced.
    fn excess(&self, level: f64, floor: f64, changed: &[(f64, f64)]) -> (f64, f64) {
        let a = 1.0 - SHRINK;
        let c = self
            .sorted
            .partition_point(|&s| level * (a * s + floor) > 1.0);
        let mut slope = a * self.prefix[c] + c as f64 * floor;
        let mut value = level * slope - c as f64;
        for &(old, new) in changed {
            for (s, sign) in [(old, -1.0), (new, 1.0)] {
                let w = a * s + floor;
                if level * w > 1.0 {
                    value += sign * (level * w - 1.0);
                    slope += sign * w;
                }
            }
        }
        (value - self.extra, slope)
    }

    /// The level for `floor` and `changed`, by Newton's method from `start` (the sum is
    /// convex and piecewise linear in the level, so the steps end on the exact root after
    /// a few pieces).
    fn solve(&self, floor: f64, changed: &[(f64, f64)], start: f64) -> f64 {
        let a = 1.0 - SHRINK;
        let top = self
            .sorted
            .first()
            .copied()
            .into_iter()
            .chain(changed.iter().map(|c| c.1))
            .fold(0.0f64, f64::max);
        let lowest = 1.0 / (a * top + floor);
        let mut level = start.max(lowest);
        for _ in 0..200 {
            let (f, slope) = self.excess(level, floor, changed);
            if slope <= 0.0 {
                // Nobody takes part yet (the largest score may be one replaced): go up.
                level *= 2.0;
                continue;
            }
            let next = level - f / slope;
            if (next - level).abs() <= 1e-12 * level {
                return next;
            }
            level = next.max(lowest);
        }
        level
    }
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
                // Equal scores: 10 each, give or take the rounding of the running sum.
                assert!((9..=11).contains(n), "division {k}: {shares:?}");
            } else {
                assert_eq!(*n, 0, "division {k}");
            }
        }
        // Exactly the count, as RADIANCE spends at most its count.
        assert_eq!(shares.iter().sum::<usize>(), 40);
        // Whatever the hemisphere: random ones, one bright division or many.
        for seed in 0..50 {
            let mut r = rand_pcg::Pcg64::seed_from_u64(seed);
            let values: Vec<Rgb> = (0..48)
                .map(|_| Rgb::gray(r.gen::<f64>().powi(4) * 10.0))
                .collect();
            let noisy = Strata {
                values,
                ..strata.clone()
            };
            for extra in [1, 7, 40, 128, 1000] {
                let got: usize = allocate(&noisy, extra, &mut r).iter().sum();
                assert_eq!(got, extra, "seed {seed}, -as {extra}");
            }
        }
        // A flat hemisphere gets none.
        let flat = Strata {
            values: vec![Rgb::WHITE; 48],
            ..strata
        };
        assert_eq!(allocate(&flat, 40, &mut rng).iter().sum::<usize>(), 0);
    }

    #[test]
    fn water_levels_spend_exactly_the_count_with_scores_replaced() {
        // The level with some deviations replaced (the largest among them, as next to a
        // bright division) against a direct bisection of the same sum; tolerance 1e-9
        // relative (the bisection's own precision is far finer).
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for case in 0..300 {
            let n = 5 + case % 40;
            let mut sigma: Vec<f64> = (0..n).map(|_| rng.gen::<f64>().powi(3)).collect();
            sigma[case % n] *= 50.0;
            let extra = 1.0 + (case % 7) as f64 * 20.0;
            let water = WaterLevel::new(&sigma, extra);
            let floor = SHRINK * 0.3 * sigma.iter().sum::<f64>() / n as f64;
            let replaced: Vec<usize> = (0..(case % 5)).map(|i| (case + 3 * i) % n).collect();
            let mut changed = Vec::new();
            let mut direct = sigma.clone();
            for &m in &replaced {
                if changed.len() < 4 && !changed.iter().any(|&(o, _)| o == sigma[m]) {
                    let new = if case % 2 == 0 {
                        0.0
                    } else {
                        sigma[m] * rng.gen::<f64>()
                    };
                    changed.push((sigma[m], new));
                    direct[m] = new;
                }
            }
            let a = 1.0 - SHRINK;
            let total = |level: f64| -> f64 {
                direct
                    .iter()
                    .map(|&s| (level * (a * s + floor) - 1.0).max(0.0))
                    .sum()
            };
            let (mut lo, mut hi) = (0.0, 1.0);
            while total(hi) < extra {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if total(mid) < extra {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            // From above and from below the root (as the previous division's level may be).
            for start in [1e-12, 1.0, 1e6] {
                let got = water.solve(floor, &changed, start);
                assert!(
                    (got - hi).abs() <= 1e-9 * hi,
                    "case {case}, start {start}: level {got} vs {hi}"
                );
            }
        }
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

    /// The variance over `reps` hemispheres of the estimate with `extra` super-samples
    /// allocated by `allocate`, or uniformly when `uniform`; and the mean rays per estimate.
    fn hemisphere_variance(
        sample: &dyn Fn(usize, &mut rand_pcg::Pcg64) -> f64,
        extra: usize,
        uniform: bool,
        reps: usize,
    ) -> (f64, f64) {
        let (nt, np) = (3, 9);
        let n = nt * np;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let (mut sum, mut sum2, mut rays) = (0.0, 0.0, 0usize);
        for _ in 0..reps {
            let values: Vec<Rgb> = (0..n).map(|k| Rgb::gray(sample(k, &mut rng))).collect();
            let strata = Strata {
                nt,
                np,
                values,
                child_weight: 0.01,
            };
            let shares = if uniform {
                (0..n)
                    .map(|_| (extra as f64 / n as f64 + rng.gen::<f64>()) as usize)
                    .collect()
            } else {
                allocate(&strata, extra, &mut rng)
            };
            let mut est = 0.0;
            for (k, &share) in shares.iter().enumerate() {
                let mut v = strata.values[k].r;
                for _ in 0..share {
                    v += sample(k, &mut rng);
                }
                est += v / (share + 1) as f64 / n as f64;
                rays += share + 1;
            }
            sum += est;
            sum2 += est * est;
        }
        let m = sum / reps as f64;
        (
            (sum2 / reps as f64 - m * m) * reps as f64 / (reps - 1) as f64,
            rays as f64 / reps as f64,
        )
    }

    #[test]
    fn super_samples_on_noise_do_about_as_well_as_uniform_ones() {
        // A furnace seen through a noisy estimate (photon-map gathers): every division the
        // same mean, independent noise. Uniform extra samples are the best one can do, and
        // equal more divisions at the same number of rays. The old allocation (shares in
        // proportion to the spread) had 2.5 times their variance at -ad 32 -as 512 (a few
        // pmapbench sensors 3-4 % off); ours is within 11 % of it (measured), held to 25 %
        // (the variance estimates over 3000 hemispheres are good to about 5 %).
        let noise = |_: usize, rng: &mut rand_pcg::Pcg64| 1.0 + 0.3 * (rng.gen::<f64>() - 0.5);
        for extra in [53, 512] {
            let (v, rays) = hemisphere_variance(&noise, extra, false, 3000);
            let (vu, rays_u) = hemisphere_variance(&noise, extra, true, 3000);
            assert!(
                v <= 1.25 * vu * rays_u / rays.min(rays_u),
                "-as {extra}: variance {v} ({rays} rays) vs uniform {vu} ({rays_u} rays)"
            );
        }
    }

    #[test]
    fn super_samples_follow_an_edge_better_than_uniform_ones() {
        // A bright quarter of the azimuth (10 against 1) whose edges cut two columns of
        // divisions: their neighbours' spread finds them. Measured: variance 0.027 against
        // 0.050 for uniform extras at -as 53 (Monte Carlo model of the hemisphere).
        let window = |k: usize, rng: &mut rand_pcg::Pcg64| {
            let phi = ((k % 9) as f64 + rng.gen::<f64>()) / 9.0;
            if phi > 0.25 && phi < 0.5 {
                10.0
            } else {
                1.0
            }
        };
        let (v, rays) = hemisphere_variance(&window, 53, false, 3000);
        let (vu, rays_u) = hemisphere_variance(&window, 53, true, 3000);
        assert!(
            v * rays < 0.8 * vu * rays_u,
            "variance {v} ({rays} rays) vs uniform {vu} ({rays_u} rays)"
        );
    }
}
