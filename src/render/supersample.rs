//! Ambient super-sampling (`-as`), as RADIANCE 5+ does it: after the stratified pass over
//! the `-ad` divisions, the extra samples go to the divisions whose value differs most from
//! their neighbours', where the integrand changes fastest (a bright window's edge, the
//! light's reflection in a metal sphere).
//!
//! Score: each division's squared differences from its up to eight neighbours in the square
//! grid, each taken relative to the pair's sum, `(b - b')^2 / (b + b')`, and scaled to
//! eight neighbours along the grid's border (by 8/5, and 8/3 at its corners).
//! Allocation: the divisions in order each take their score's part of the count still left
//! (`score / remaining score * remaining count`, rounded down after adding a uniform random
//! number), so the count is spent exactly. A division's value is then the mean of all its
//! samples.
//! Each neighbour pair's term is computed once for both divisions ([`score_all`], the same
//! bits as one division at a time), in buffers each thread reuses.
//!
//! Biased, as RADIANCE says of its own: a division's score includes its own first sample,
//! so one whose sample caught a small bright feature gets more samples and is pulled back
//! toward its stratum's mean, while one that missed it stays low. In exchange the variance
//! falls much more than with an unbiased rule (a score from the neighbours alone, which
//! these builds used until session 6): at four points of the Cornell box, `rtrace -I -ab 1
//! -aa 0 -ad 512 -as 128` has 1.9-3.4 % relative standard deviation and means 0.5-1.6 %
//! below the converged value, as RADIANCE 6.0a's 2.1-3.3 % and 0.5-1.8 % there, where the
//! neighbour-only rule had 3.9-7.1 % (docs/irrcache.md, "Super-sampling, session 6").
//!
//! Thresholds as RADIANCE's: no super-samples for a count of 8 or less, or for a hemisphere
//! of at most 7 x 7 divisions.
//!
//! This needs RADIANCE's grid too (`sampling::square_cosine`): on a grid of `sin^2 theta`
//! rings every division of the first ring is a sliver from the zenith, so a small source
//! overhead cuts all of them, each then a coin toss that the rule pulls down (a glowing
//! disc overhead came out 17 % low with 6 x 19 divisions; RADIANCE's 11 x 11 squares and
//! ours now, under 1 %).

use super::counter::{add_rays, count_rays};
use super::trace::{RayState, Tracer};
use crate::geom::Hit;
use crate::material::{AmbientLobe, Rgb};
use crate::sampling::{basis, stream, SampleRng};
use rand::Rng;
use rayon::prelude::*;

/// The stratified pass's result, one entry per division of the `ns` x `ns` grid
/// (row-major: `i * ns + j`).
#[derive(Clone)]
pub(crate) struct Strata {
    pub ns: usize,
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
        if extra <= MIN_SUPER_SAMPLES || strata.values.len() <= MIN_DIVISIONS {
            return 0;
        }
        // The scratch is taken out of the thread's slot for the whole call: the parallel
        // resampling below may run another record's super-sampling on this thread, which
        // then finds the slot empty and makes its own.
        let mut scratch = SCRATCH.take();
        let mut cells = std::mem::take(&mut scratch.cells);
        allocate_into(strata, extra, rng, &mut scratch, &mut cells);
        let tangents = basis(lobe.normal);
        // As in the stratified pass: a stream per division, so the divisions may be
        // sampled side by side.
        let seed: u64 = rng.gen();
        let ns = strata.ns;
        let values = &strata.values;
        let resample = |cell: &mut Resample| {
            let k = cell.division;
            let n = cell.count;
            let (value, rays) = count_rays(|| {
                let mut rng = stream(seed, SUPER_SAMPLE_DOMAIN, k as u64);
                let mut sum = values[k];
                let at = (k / ns, k % ns, ns);
                for _ in 0..n {
                    if let Some((v, _, _)) = self.ambient_sample(
                        hit,
                        lobe,
                        st,
                        tangents,
                        at,
                        strata.child_weight,
                        &mut rng,
                    ) {
                        sum += v;
                    }
                }
                sum / (n + 1) as f64
            });
            (cell.value, cell.rays) = (value, rays);
        };
        if self.samples_are_independent(st) {
            cells.par_iter_mut().for_each(resample);
        } else {
            cells.iter_mut().for_each(resample);
        }
        let mut rays = 0;
        let mut traced = 0;
        for cell in &cells {
            strata.values[cell.division] = cell.value;
            rays += cell.rays;
            traced += cell.count;
        }
        add_rays(rays);
        scratch.cells = cells;
        SCRATCH.set(scratch);
        traced
    }
}

/// Sample-stream domain of the super-samples.
const SUPER_SAMPLE_DOMAIN: u64 = 0x7375_7065;

/// The count at or below which RADIANCE does not super-sample.
const MIN_SUPER_SAMPLES: usize = 8;

/// The division count at or below which RADIANCE does not super-sample (7 x 7).
const MIN_DIVISIONS: usize = 49;

/// One division that gets super-samples: how many, and (once traced) its new value and
/// the rays that took.
#[derive(Clone, Copy)]
struct Resample {
    division: usize,
    count: usize,
    value: Rgb,
    rays: u64,
}

/// Buffers a thread reuses from one hemisphere to the next, so that scoring and
/// allocating make no heap allocations once they have grown to the largest grid seen.
#[derive(Default)]
struct Scratch {
    /// Each division's brightness, clamped at zero.
    brightness: Vec<f64>,
    /// Each division's score.
    scores: Vec<f64>,
    /// Pair terms of one row with the next (see [`score_all`]).
    below: PairRow,
    /// The same for the row before.
    above: PairRow,
    /// Pair terms within the current row: `(i, j)` with `(i, j + 1)` at `j`.
    beside: Vec<f64>,
    /// The divisions that get super-samples.
    cells: Vec<Resample>,
}

/// The pair terms of row `i` with row `i + 1`, indexed by column `j` of row `i`.
#[derive(Default)]
struct PairRow {
    /// `(i, j)` with `(i + 1, j - 1)`.
    down_left: Vec<f64>,
    /// `(i, j)` with `(i + 1, j)`.
    down: Vec<f64>,
    /// `(i, j)` with `(i + 1, j + 1)`.
    down_right: Vec<f64>,
}

impl PairRow {
    fn fill(&mut self, row: &[f64], next: &[f64]) {
        let ns = row.len();
        for buffer in [&mut self.down_left, &mut self.down, &mut self.down_right] {
            buffer.clear();
            buffer.resize(ns, 0.0);
        }
        for (t, (&x, &y)) in self.down.iter_mut().zip(row.iter().zip(next)) {
            *t = pair_term(x, y);
        }
        for (t, (&x, &y)) in self.down_right.iter_mut().zip(row.iter().zip(&next[1..])) {
            *t = pair_term(x, y);
        }
        for (t, (&x, &y)) in self.down_left[1..]
            .iter_mut()
            .zip(row[1..].iter().zip(next))
        {
            *t = pair_term(x, y);
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

/// One neighbour pair's part of both their scores: the squared difference relative to the
/// pair's sum (nothing for two black divisions). Symmetric to the bit: `x - y` is exactly
/// `-(y - x)` and addition commutes.
#[inline]
fn pair_term(x: f64, y: f64) -> f64 {
    let pair = x + y;
    if pair > 0.0 {
        let d = x - y;
        d * d / pair
    } else {
        0.0
    }
}

/// Division `k`'s score (see the module docs): the relative squared differences from its
/// neighbours in the `ns` x `ns` grid, scaled to eight neighbours. The reference for
/// [`score_all`], which gives the same bits.
#[cfg(test)]
fn score(b: &[f64], k: usize, ns: usize) -> f64 {
    let (i, j) = (k / ns, k % ns);
    let mut sum = 0.0;
    let mut count = 0;
    for row in i.saturating_sub(1)..(i + 2).min(ns) {
        for col in j.saturating_sub(1)..(j + 2).min(ns) {
            let m = row * ns + col;
            if m == k {
                continue;
            }
            count += 1;
            let pair = b[k] + b[m];
            if pair > 0.0 {
                let d = b[k] - b[m];
                sum += d * d / pair;
            }
        }
    }
    if count == 0 {
        0.0
    } else {
        sum * 8.0 / count as f64
    }
}

/// Every division's score into `scratch.scores`, from `scratch.brightness` (`ns` x `ns`,
/// `ns >= 2`). Each pair's term is computed once, for both its divisions, and each
/// division adds its neighbours' terms in the order [`score`] takes them (row by row,
/// left to right), so the sums are the same to the bit.
fn score_all(scratch: &mut Scratch, ns: usize) {
    let Scratch {
        brightness: b,
        scores,
        below,
        above,
        beside,
        ..
    } = scratch;
    scores.clear();
    scores.reserve(ns * ns);
    beside.clear();
    beside.resize(ns, 0.0);
    for i in 0..ns {
        let row = &b[i * ns..(i + 1) * ns];
        std::mem::swap(above, below);
        let has_below = i + 1 < ns;
        if has_below {
            below.fill(row, &b[(i + 1) * ns..(i + 2) * ns]);
        }
        for (t, (&x, &y)) in beside.iter_mut().zip(row.iter().zip(&row[1..])) {
            *t = pair_term(x, y);
        }
        let has_above = i > 0;
        let rows = 1 + has_above as usize + has_below as usize;
        // The general sum, for every division of the first and last rows and columns.
        let border = |j: usize| {
            let (left, right) = (j > 0, j + 1 < ns);
            let mut sum = 0.0;
            if has_above {
                if left {
                    sum += above.down_right[j - 1];
                }
                sum += above.down[j];
                if right {
                    sum += above.down_left[j + 1];
                }
            }
            if left {
                sum += beside[j - 1];
            }
            if right {
                sum += beside[j];
            }
            if has_below {
                if left {
                    sum += below.down_left[j];
                }
                sum += below.down[j];
                if right {
                    sum += below.down_right[j];
                }
            }
            let count = rows * (1 + left as usize + right as usize) - 1;
            sum * 8.0 / count as f64
        };
        scores.push(border(0));
        if has_above && has_below {
            // Inside: all eight neighbours, as straight-line sums over slices of one
            // length (the first term added to zero is itself, as in `score`).
            let m = ns - 2;
            let (ul, u, ur) = (
                &above.down_right[..m],
                &above.down[1..m + 1],
                &above.down_left[2..m + 2],
            );
            let (l, r) = (&beside[..m], &beside[1..m + 1]);
            let (dl, d, dr) = (
                &below.down_left[1..m + 1],
                &below.down[1..m + 1],
                &below.down_right[1..m + 1],
            );
            for j in 0..m {
                let sum = ul[j] + u[j] + ur[j] + l[j] + r[j] + dl[j] + d[j] + dr[j];
                scores.push(sum * 8.0 / 8.0);
            }
        } else {
            scores.extend((1..ns - 1).map(border));
        }
        scores.push(border(ns - 1));
    }
}

/// How many extra samples each division gets (see the module docs): the divisions in order
/// take their score's part of what is left, rounded down after adding a uniform random
/// number; the last scored division takes the rest, so the shares add up to `extra`
/// (none when every score is zero). Only the divisions that get some are listed in
/// `cells`, in order.
fn allocate_into<R: Rng + ?Sized>(
    strata: &Strata,
    extra: usize,
    rng: &mut R,
    scratch: &mut Scratch,
    cells: &mut Vec<Resample>,
) {
    cells.clear();
    let ns = strata.ns;
    let n = strata.values.len();
    if extra == 0 || n == 0 || ns * ns != n {
        return;
    }
    if ns == 1 {
        // A lone division has no neighbours and so no score.
        return;
    }
    scratch.brightness.clear();
    (scratch.brightness).extend(strata.values.iter().map(|v| v.bright().max(0.0)));
    score_all(scratch, ns);
    let scores = &scratch.scores;
    if !scores.iter().all(|s| s.is_finite()) {
        return;
    }
    let Some(last) = scores.iter().rposition(|&s| s > 0.0) else {
        return;
    };
    let mut remaining: f64 = scores.iter().sum();
    let mut left = extra;
    let mut give = |division: usize, count: usize| {
        if count > 0 {
            cells.push(Resample {
                division,
                count,
                value: Rgb::BLACK,
                rays: 0,
            });
        }
    };
    for (k, &s) in scores.iter().enumerate().take(last) {
        if left == 0 {
            break;
        }
        if s > 0.0 {
            let want = (s / remaining * left as f64 + rng.gen::<f64>()) as usize;
            let share = want.min(left);
            give(k, share);
            left -= share;
            remaining -= s;
        }
    }
    give(last, left);
}

/// [`allocate_into`] as one share per division.
#[cfg(test)]
pub(crate) fn allocate<R: Rng + ?Sized>(strata: &Strata, extra: usize, rng: &mut R) -> Vec<usize> {
    let mut shares = vec![0usize; strata.values.len()];
    let mut cells = Vec::new();
    allocate_into(strata, extra, rng, &mut Scratch::default(), &mut cells);
    for cell in cells {
        shares[cell.division] = cell.count;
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
        // A 10 x 10 hemisphere, dark but for one bright division: its score holds eight
        // differences, each neighbour's one, so it takes half of the count and its eight
        // neighbours share the rest (1/16 each, give or take the rounding); nobody else
        // gets any.
        let ns = 10;
        let mut values = vec![Rgb::BLACK; ns * ns];
        let bright = 3 * ns + 5;
        values[bright] = Rgb::WHITE * 10.0;
        let strata = Strata {
            ns,
            values,
            child_weight: 0.01,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let shares = allocate(&strata, 160, &mut rng);
        let near: Vec<usize> = [2 * ns, 3 * ns, 4 * ns]
            .iter()
            .flat_map(|row| [row + 4, row + 5, row + 6])
            .filter(|&m| m != bright)
            .collect();
        assert!((79..=81).contains(&shares[bright]), "{shares:?}");
        for (k, n) in shares.iter().enumerate() {
            if near.contains(&k) {
                assert!((9..=11).contains(n), "division {k}: {shares:?}");
            } else if k != bright {
                assert_eq!(*n, 0, "division {k}");
            }
        }
        // Exactly the count, as RADIANCE spends it.
        assert_eq!(shares.iter().sum::<usize>(), 160);
        // Whatever the hemisphere: random ones, one bright division or many.
        for seed in 0..50 {
            let mut r = rand_pcg::Pcg64::seed_from_u64(seed);
            let values: Vec<Rgb> = (0..ns * ns)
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
            values: vec![Rgb::WHITE; ns * ns],
            ..strata
        };
        assert_eq!(allocate(&flat, 40, &mut rng).iter().sum::<usize>(), 0);
    }

    #[test]
    fn border_scores_are_scaled_to_eight_neighbours() {
        // One bright division at a corner: its three neighbours' differences scaled by
        // 8/3 give the same score as eight inside; a border neighbour's one difference is
        // scaled by 8/5, an inner neighbour's by 1. Nothing wraps around.
        let ns = 5;
        let mut b = vec![0.0; ns * ns];
        b[0] = 1.0;
        assert!((score(&b, 0, ns) - 8.0).abs() < 1e-12);
        assert!((score(&b, 1, ns) - 8.0 / 5.0).abs() < 1e-12);
        assert!((score(&b, ns, ns) - 8.0 / 5.0).abs() < 1e-12);
        assert!((score(&b, ns + 1, ns) - 1.0).abs() < 1e-12);
        assert_eq!(score(&b, ns - 1, ns), 0.0);
        assert_eq!(score(&b, ns * ns - 1, ns), 0.0);
    }

    #[test]
    fn pair_sums_give_each_division_the_bits_of_its_own_score() {
        // Random grids with black divisions and ties, every side from 2 up: the scores
        // from shared pair terms equal the per-division reference to the bit.
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for ns in 2..20 {
            let b: Vec<f64> = (0..ns * ns)
                .map(|_| match rng.gen_range(0..4) {
                    0 => 0.0,
                    1 => 0.5,
                    _ => rng.gen::<f64>().powi(3) * 7.0,
                })
                .collect();
            let mut scratch = Scratch {
                brightness: b.clone(),
                ..Scratch::default()
            };
            score_all(&mut scratch, ns);
            for k in 0..ns * ns {
                assert_eq!(
                    scratch.scores[k].to_bits(),
                    score(&b, k, ns).to_bits(),
                    "side {ns}, division {k}"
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
    fn super_samples_cut_the_variance_at_a_small_bias() {
        let want = PI * 10.0 * 0.09 / 1.09;
        let n = 400;
        // -ad 128 gives 11 x 11 = 121 divisions; -as 128 about doubles the rays.
        let (m0, v0) = mean_var(&disc_tracer(128, 0), n);
        let (m1, v1) = mean_var(&disc_tracer(128, 128), n);
        // Without super-samples the estimate is unbiased: 4 standard errors.
        let se0 = (v0 / n as f64).sqrt();
        assert!(
            (m0 - want).abs() < 4.0 * se0,
            "-as 0: mean {m0}, want {want}, se {se0}"
        );
        // With them it is biased low, as RADIANCE's (module docs). Measured: -1.1 % here;
        // RADIANCE 6.0a on the same disc and options (rtrace -I, 2,000 rays) -0.7 %.
        // Held to 2 % plus 4 standard errors.
        let se1 = (v1 / n as f64).sqrt();
        assert!(
            (m1 - want).abs() < 0.02 * want + 4.0 * se1,
            "-as 128: mean {m1}, want {want}, se {se1}"
        );
        // The variance falls fivefold (measured 0.051 -> 0.010; RADIANCE 0.059 -> 0.011);
        // the streams are fixed, so this is deterministic. Held to a factor of three.
        assert!(3.0 * v1 < v0, "variance with -as {v1} vs without {v0}");
    }

    /// The variance over `reps` hemispheres of the estimate with `extra` super-samples
    /// allocated by `allocate`, or uniformly when `uniform`; and the mean rays per estimate.
    fn hemisphere_variance(
        sample: &dyn Fn(usize, &mut rand_pcg::Pcg64) -> f64,
        extra: usize,
        uniform: bool,
        reps: usize,
    ) -> (f64, f64) {
        let ns = 8;
        let n = ns * ns;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let (mut sum, mut sum2, mut rays) = (0.0, 0.0, 0usize);
        for _ in 0..reps {
            let values: Vec<Rgb> = (0..n).map(|k| Rgb::gray(sample(k, &mut rng))).collect();
            let strata = Strata {
                ns,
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
    fn super_samples_on_noise_cost_a_bounded_variance() {
        // A furnace seen through a noisy estimate (photon-map gathers): every division the
        // same mean, independent noise. Uniform extra samples are the best one can do.
        // RADIANCE's rule chases the noise's differences too: measured 1.35 and 1.53 times
        // the uniform extras' variance at -as 53 and 512 on 8 x 8 divisions (RADIANCE's
        // own trade); held to 1.6 (the variance estimates over 3000 hemispheres are good
        // to 5 %, so a worse rule fails).
        let noise = |_: usize, rng: &mut rand_pcg::Pcg64| 1.0 + 0.3 * (rng.gen::<f64>() - 0.5);
        for extra in [53, 512] {
            let (v, rays) = hemisphere_variance(&noise, extra, false, 3000);
            let (vu, rays_u) = hemisphere_variance(&noise, extra, true, 3000);
            assert!(
                v <= 1.6 * vu * rays_u / rays.min(rays_u),
                "-as {extra}: variance {v} ({rays} rays) vs uniform {vu} ({rays_u} rays)"
            );
        }
    }

    #[test]
    fn super_samples_follow_an_edge_better_than_uniform_ones() {
        // A bright band (10 against 1) whose edges cut two columns of divisions: their
        // differences from their neighbours find them. Measured: variance 0.031 against
        // 0.044 for uniform extras at -as 53 on 8 x 8 divisions (Monte Carlo model of the
        // hemisphere).
        let window = |k: usize, rng: &mut rand_pcg::Pcg64| {
            let x = ((k % 8) as f64 + rng.gen::<f64>()) / 8.0;
            if x > 0.3 && x < 0.55 {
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
