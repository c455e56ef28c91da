//! Bias compensation: the bandwidth (number of nearest photons) of each density estimate
//! chosen between a minimum and a maximum, so that estimates stay sharp where the
//! illumination changes (caustic edges) and smooth where it does not.
//!
//! The operator is Schregle's (photon map manual 2.2.2; R. Schregle, "Bias Compensation for
//! Photon Maps", CGF 22(4), 2003): a binary search over the bandwidth between `min` and
//! `max`. Estimates at the bandwidths accepted so far form a history whose weighted mean is
//! the running average. At each candidate bandwidth the disc estimate
//! ([`disc_irradiance`], computed here from running flux sums) is compared with that
//! average. If the deviation is likely noise the candidate is accepted and the search
//! widens; if not, the deviation is taken for bias (an edge entered the disc) and it
//! narrows.
//!
//! Where this departs from RADIANCE's `pmapbias.c`, and why:
//! * The noise variance comes from the photons' flux (compound Poisson: the relative
//!   variance of an estimate is `sum(flux^2) / sum(flux)^2`, times `(k-1)/(k-2)` so that it
//!   is exactly `1/(k-2)` for equal fluxes), not from the scatter of the few history
//!   estimates, which is itself very noisy. The variance of the deviation accounts for the
//!   estimates being nested (a smaller disc's photons are all in the larger one):
//!   `Var(avg - E_mid) = Var(avg) - Var(E_mid)`.
//! * The decision is deterministic: noise when the likelihood `exp(-z^2/2)` of the
//!   deviation is at least `exp(-NOISE_Z^2/2)` in every channel that carries flux (a
//!   deviation in any one channel is chromatic bias). RADIANCE accepts with probability
//!   equal to the likelihood, which rejects about 30 % of pure-noise steps and so rarely
//!   reaches the maximum bandwidth even in uniform light; it also needs a random state per
//!   thread. Here the same photons always give the same estimate.
//! * The maximum bandwidth itself is a candidate (RADIANCE stops one below it), so
//!   `min == max` is exactly the fixed estimate.
//!
//! [`BiasEstimate::error`] is the chosen estimate's relative deviation from the running
//! average, the crude error figure of the manual's section 5.3, which [`BiasStats`]
//! accumulates into the `Nmin/Nmax/Navg ... Emin/Emax/Erms` report line.

use super::density::disc_irradiance;
use radphoton_storage::Neighbour;

/// The deviation, in standard deviations, below which a change of the estimate with the
/// bandwidth is taken for noise. Measured on synthetic maps (docs/gather-bias.md): at 2.0 a
/// uniform density keeps about 95 % of the maximum bandwidth (noise within 5 % of the
/// fixed estimate's) while the error near a sharp edge drops by a quarter to a half; 1.5
/// sharpens edges a little more but adds 40 % noise at 10/100, 3.0 barely narrows.
pub const NOISE_Z: f64 = 2.0;

/// The outcome of one bias-compensated estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasEstimate {
    /// Irradiance (flux per area, RGB).
    pub irradiance: [f64; 3],
    /// Photons the chosen bandwidth used.
    pub photons: usize,
    /// Estimated relative error (signed): the chosen estimate's deviation from the running
    /// average of the accepted estimates, over the channels carrying flux. 0 for a fixed
    /// bandwidth. Crude (bias cannot be told from noise without the true value): a guide to
    /// the operator's parameters, as the manual's section 5.3 says.
    pub error: f64,
}

/// The estimate from `found` (nearest first, already filtered, at most `max` photons) with a
/// bandwidth between `min` and `max` photons. Fewer photons than `min` (a short gather), or
/// `min >= max`, give the fixed estimate over `min(found.len(), max)` photons.
pub fn compensate(found: &[Neighbour], min: usize, max: usize) -> BiasEstimate {
    compensate_at(found, min, max, NOISE_Z)
}

/// [`compensate`] with the noise threshold `z` (standard deviations) as a parameter.
pub fn compensate_at(found: &[Neighbour], min: usize, max: usize, z: f64) -> BiasEstimate {
    let n = found.len().min(max);
    let fixed = || BiasEstimate {
        irradiance: disc_irradiance(&found[..n]),
        photons: n,
        error: 0.0,
    };
    // The relative variance model needs k >= 3 photons (k-1 inside the disc, k-2 > 0).
    let first = min.max(3);
    if first >= n {
        return fixed();
    }
    let mut s = Search::new(found);
    // History: the estimates at every bandwidth up to `first` (cheap: one running sum).
    for k in 3..=first {
        s.advance_to(k);
        if let Some(c) = s.candidate() {
            s.accept(c);
        }
    }
    if s.history_weight().is_none() {
        // No usable estimate among the nearest photons (all on one point, or no flux).
        return fixed();
    }
    let (mut lo, mut hi) = (first, n + 1);
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        s.rewind_to_lo();
        s.advance_to(mid);
        match s.candidate() {
            Some(c) if s.is_noise(&c, z) => {
                s.accept(c);
                lo = mid;
            }
            _ => hi = mid,
        }
    }
    s.result()
}

/// Running sums over the nearest photons: flux and squared flux of the photons inside the
/// current disc, per channel.
#[derive(Clone, Copy, Default)]
struct Sums {
    /// Photons of the estimate (the disc reaches photon `k - 1`; `k - 1` are inside).
    k: usize,
    flux: [f64; 3],
    flux2: [f64; 3],
}

/// One candidate estimate.
#[derive(Clone, Copy)]
struct Candidate {
    sums: Sums,
    irradiance: [f64; 3],
    /// Relative variance per channel (0 for a channel without flux), made non-increasing
    /// with the bandwidth.
    rel_var: [f64; 3],
}

/// The state of one search: the current sums, the accepted (lower) bandwidth's sums, and
/// the history's running weighted moments per channel.
struct Search<'a> {
    found: &'a [Neighbour],
    cur: Sums,
    lo: Option<Candidate>,
    /// Sum of weights, weighted sum of estimates, and the terms of the variance of the
    /// weighted mean of nested estimates: `sum_j w_j v_j (w_j + 2 sum_{l<j} w_l)`.
    weight: [f64; 3],
    weighted: [f64; 3],
    mean_var: [f64; 3],
    /// Photons of the first accepted estimate in which each channel carried flux.
    has_flux: [bool; 3],
}

impl<'a> Search<'a> {
    fn new(found: &'a [Neighbour]) -> Search<'a> {
        Search {
            found,
            cur: Sums {
                k: 1,
                ..Sums::default()
            },
            lo: None,
            weight: [0.0; 3],
            weighted: [0.0; 3],
            mean_var: [0.0; 3],
            has_flux: [false; 3],
        }
    }

    /// Moves the current sums back to the last accepted bandwidth.
    fn rewind_to_lo(&mut self) {
        if let Some(lo) = &self.lo {
            self.cur = lo.sums;
        }
    }

    /// Extends the current sums to `k` photons (`k >= cur.k`).
    fn advance_to(&mut self, k: usize) {
        for n in &self.found[self.cur.k - 1..k - 1] {
            for c in 0..3 {
                let f = n.photon.flux[c] as f64;
                self.cur.flux[c] += f;
                self.cur.flux2[c] += f * f;
            }
        }
        self.cur.k = k;
    }

    /// The estimate at the current sums; None when its disc has no area or no flux.
    fn candidate(&self) -> Option<Candidate> {
        let k = self.cur.k;
        let r2 = self.found[k - 1].dist2;
        let area = std::f64::consts::PI * r2;
        if !(area > 0.0 && area.is_finite()) {
            return None;
        }
        let sums = self.cur;
        if sums.flux.iter().all(|&f| f <= 0.0) {
            return None;
        }
        let scale = (k - 1) as f64 / (k - 2) as f64;
        let rel_var = std::array::from_fn(|c| {
            if sums.flux[c] <= 0.0 {
                return 0.0;
            }
            let v = scale * sums.flux2[c] / (sums.flux[c] * sums.flux[c]);
            // A larger disc holds every photon of a smaller one, so its estimate is no
            // noisier; keeping the model monotone keeps Var(avg - E_mid) >= 0.
            match &self.lo {
                Some(lo) if lo.rel_var[c] > 0.0 => v.min(lo.rel_var[c]),
                _ => v,
            }
        });
        Some(Candidate {
            sums,
            irradiance: sums.flux.map(|f| f / area),
            rel_var,
        })
    }

    /// The history's total weight, None while it is empty.
    fn history_weight(&self) -> Option<f64> {
        let w: f64 = self.weight.iter().sum();
        (w > 0.0).then_some(w)
    }

    /// The running average of channel `c`.
    fn average(&self, c: usize) -> f64 {
        if self.weight[c] > 0.0 {
            self.weighted[c] / self.weight[c]
        } else {
            0.0
        }
    }

    /// Whether the deviation of `cand` from the running average is likely noise.
    fn is_noise(&self, cand: &Candidate, z: f64) -> bool {
        let z2_max = z * z;
        for c in 0..3 {
            let e = cand.irradiance[c];
            if !self.has_flux[c] {
                if e > 0.0 {
                    // Flux in a channel the smaller discs had none of: a change of colour.
                    return false;
                }
                continue;
            }
            let avg = self.average(c);
            let w = self.weight[c];
            let rel_var = self.mean_var[c] / (w * w) - cand.rel_var[c];
            let var = avg * avg * rel_var;
            let d = e - avg;
            // Likelihood exp(-d^2 / 2 var) >= exp(-NOISE_Z^2 / 2), without the exp.
            let noise = if var > 0.0 && var.is_finite() {
                d * d <= z2_max * var
            } else {
                d == 0.0
            };
            if !noise {
                return false;
            }
        }
        true
    }

    /// Adds `cand` to the history and makes it the accepted bandwidth.
    fn accept(&mut self, cand: Candidate) {
        for c in 0..3 {
            let v = cand.rel_var[c];
            if v > 0.0 {
                // Inverse-variance weight: larger discs count more.
                let w = 1.0 / v;
                self.mean_var[c] += v * w * (w + 2.0 * self.weight[c]);
                self.weight[c] += w;
                self.weighted[c] += w * cand.irradiance[c];
                self.has_flux[c] = true;
            }
        }
        self.lo = Some(cand);
    }

    /// The accepted estimate with its error figure.
    fn result(&self) -> BiasEstimate {
        let Some(lo) = &self.lo else {
            return BiasEstimate {
                irradiance: [0.0; 3],
                photons: 0,
                error: 0.0,
            };
        };
        let (mut sum, mut n) = (0.0, 0);
        for c in 0..3 {
            let avg = self.average(c);
            if avg > 0.0 {
                sum += lo.irradiance[c] / avg - 1.0;
                n += 1;
            }
        }
        BiasEstimate {
            irradiance: lo.irradiance,
            photons: lo.sums.k,
            error: if n > 0 { sum / n as f64 } else { 0.0 },
        }
    }
}

/// The bias compensation statistics of the manual's section 5.3, accumulated over
/// estimates (merge per-thread copies with [`BiasStats::merge`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasStats {
    pub estimates: u64,
    pub min_photons: usize,
    pub max_photons: usize,
    pub total_photons: u64,
    pub min_error: f64,
    pub max_error: f64,
    pub sum_sq_error: f64,
}

impl Default for BiasStats {
    fn default() -> Self {
        BiasStats {
            estimates: 0,
            min_photons: usize::MAX,
            max_photons: 0,
            total_photons: 0,
            min_error: f64::INFINITY,
            max_error: f64::NEG_INFINITY,
            sum_sq_error: 0.0,
        }
    }
}

impl BiasStats {
    pub fn add(&mut self, e: &BiasEstimate) {
        self.estimates += 1;
        self.min_photons = self.min_photons.min(e.photons);
        self.max_photons = self.max_photons.max(e.photons);
        self.total_photons += e.photons as u64;
        self.min_error = self.min_error.min(e.error);
        self.max_error = self.max_error.max(e.error);
        self.sum_sq_error += e.error * e.error;
    }

    pub fn merge(&mut self, o: &BiasStats) {
        self.estimates += o.estimates;
        self.min_photons = self.min_photons.min(o.min_photons);
        self.max_photons = self.max_photons.max(o.max_photons);
        self.total_photons += o.total_photons;
        self.min_error = self.min_error.min(o.min_error);
        self.max_error = self.max_error.max(o.max_error);
        self.sum_sq_error += o.sum_sq_error;
    }

    /// Mean photons per estimate (0 without estimates).
    pub fn average_photons(&self) -> f64 {
        if self.estimates == 0 {
            0.0
        } else {
            self.total_photons as f64 / self.estimates as f64
        }
    }

    /// Root mean square of the estimates' errors (0 without estimates).
    pub fn rms_error(&self) -> f64 {
        if self.estimates == 0 {
            0.0
        } else {
            (self.sum_sq_error / self.estimates as f64).sqrt()
        }
    }

    /// The report line of the manual's section 5.3 for photon type `ptype` (global,
    /// caustic, volume): `Nmin/Nmax/Navg ptype photons/estimate, Emin/Emax/Erms% error`.
    pub fn summary(&self, ptype: &str) -> String {
        if self.estimates == 0 {
            return format!("0/0/0 {ptype} photons/estimate, 0.0/0.0/0.0% error");
        }
        format!(
            "{}/{}/{:.0} {ptype} photons/estimate, {:.1}/{:.1}/{:.1}% error",
            self.min_photons,
            self.max_photons,
            self.average_photons(),
            100.0 * self.min_error,
            100.0 * self.max_error,
            100.0 * self.rms_error()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radphoton_storage::Photon;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    /// Photons in the plane z = 0 around `at`, inside radius `radius`, with density
    /// `density(x, y)` (at most `peak`) and flux `flux` each: `peak * area` uniform points
    /// thinned by `density / peak`.
    fn scatter(
        rng: &mut Pcg64,
        at: [f64; 2],
        radius: f64,
        peak: f64,
        density: impl Fn(f64, f64) -> f64,
        flux: f32,
    ) -> Vec<Photon> {
        // A Poisson count (normal approximation, the means here are in the thousands) makes
        // the points a Poisson process: a fixed count would make the k-th neighbour's radius
        // less variable than in a real map.
        let mean = peak * std::f64::consts::PI * radius * radius;
        let gauss = (-2.0 * (1.0 - rng.gen::<f64>()).ln()).sqrt()
            * (std::f64::consts::TAU * rng.gen::<f64>()).cos();
        let n = (mean + mean.sqrt() * gauss).round().max(0.0) as usize;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let r = radius * rng.gen::<f64>().sqrt();
            let phi = std::f64::consts::TAU * rng.gen::<f64>();
            let (x, y) = (at[0] + r * phi.cos(), at[1] + r * phi.sin());
            if rng.gen::<f64>() * peak < density(x, y) {
                out.push(Photon {
                    pos: [x, y, 0.0],
                    dir: [0.0, 0.0, 1.0],
                    flux: [flux; 3],
                    ..Photon::default()
                });
            }
        }
        out
    }

    /// The `k` photons nearest to `at`, nearest first (what the store's kNN returns).
    fn nearest(photons: &[Photon], at: [f64; 2], k: usize) -> Vec<Neighbour> {
        let mut all: Vec<Neighbour> = photons
            .iter()
            .map(|p| Neighbour {
                dist2: (p.pos[0] - at[0]).powi(2) + (p.pos[1] - at[1]).powi(2),
                photon: *p,
            })
            .collect();
        all.sort_by(|a, b| a.dist2.total_cmp(&b.dist2));
        all.truncate(k);
        all
    }

    fn neighbour(dist2: f64, flux: f32) -> Neighbour {
        Neighbour {
            dist2,
            photon: Photon {
                flux: [flux; 3],
                ..Photon::default()
            },
        }
    }

    /// A ring of photons at increasing distances (uniform density 1/pi per unit area).
    fn uniform_ring(n: usize) -> Vec<Neighbour> {
        (0..n).map(|i| neighbour((i + 1) as f64, 1.0)).collect()
    }

    /// Uniform density: over many gathers the compensated estimate's mean is within three
    /// standard errors of the truth (the standard error of one estimate is at most
    /// `1/sqrt(k_min - 2)` relative, for the smallest bandwidth it used), and it uses
    /// nearly the maximum bandwidth (at least 85 % of `max` on average: with NOISE_Z = 2.5
    /// a wrong narrowing happens in about 1 % of the steps).
    #[test]
    fn uniform_density_is_unbiased_and_uses_near_max_photons() {
        let lambda = 1000.0;
        let flux = (1.0 / lambda) as f32;
        for (min, max, radius) in [(10, 100, 0.3), (50, 500, 0.6)] {
            let mut rng = Pcg64::seed_from_u64(7 + max as u64);
            let runs = 60;
            let (mut sum, mut photons, mut fewest) = (0.0, 0usize, usize::MAX);
            for _ in 0..runs {
                let set = photons_uniform(&mut rng, radius, lambda, flux);
                let found = nearest(&set, [0.0, 0.0], max);
                assert_eq!(found.len(), max);
                let e = compensate(&found, min, max);
                sum += e.irradiance[0];
                photons += e.photons;
                fewest = fewest.min(e.photons);
                assert!(e.error.abs() < 0.5, "error figure {}", e.error);
            }
            let mean = sum / runs as f64;
            let se = 1.0 / ((fewest - 2) as f64).sqrt() / (runs as f64).sqrt();
            assert!(
                (mean - 1.0).abs() < 3.0 * se,
                "{min}/{max}: mean {mean} vs 1 +- {se}"
            );
            let avg = photons as f64 / runs as f64;
            assert!(
                avg >= 0.85 * max as f64,
                "{min}/{max}: {avg} photons on average"
            );
        }
    }

    fn photons_uniform(rng: &mut Pcg64, radius: f64, lambda: f64, flux: f32) -> Vec<Photon> {
        scatter(rng, [0.0, 0.0], radius, lambda, |_, _| lambda, flux)
    }

    /// Mean relative error |E - E_true| / E_true at query points near a sharp edge (x = 0:
    /// density `high` for x < 0, `high / contrast` for x >= 0), fixed `max` bandwidth and
    /// compensated; and the compensated estimates' mean photon count.
    pub(super) fn edge_errors(
        min: usize,
        max: usize,
        z: f64,
        queries: usize,
        seed: u64,
    ) -> [f64; 3] {
        let high = 2000.0;
        let low = high / 10.0;
        let flux = (1.0 / high) as f32;
        // Room for `max` photons on the low side, whatever the offset.
        let radius = 1.5 * (max as f64 / (std::f64::consts::PI * low)).sqrt();
        // The fixed estimate's radius on each side: farther from the edge it is unbiased.
        let reach = |density: f64| (max as f64 / (std::f64::consts::PI * density)).sqrt();
        let mut rng = Pcg64::seed_from_u64(seed);
        let (mut fixed, mut comp, mut photons) = (0.0, 0.0, 0.0);
        for q in 0..queries {
            // Offsets up to that side's max-bandwidth radius, both sides alternately.
            let x0 = if q % 2 == 0 {
                -reach(high) * rng.gen::<f64>()
            } else {
                reach(low) * rng.gen::<f64>()
            };
            let at = [x0, 0.0];
            let set = scatter(
                &mut rng,
                at,
                radius,
                high,
                |x, _| if x < 0.0 { high } else { low },
                flux,
            );
            let found = nearest(&set, at, max);
            let truth = if x0 < 0.0 { 1.0 } else { low / high };
            let f = disc_irradiance(&found)[0];
            let c = compensate_at(&found, min, max, z);
            fixed += (f - truth).abs() / truth;
            comp += (c.irradiance[0] - truth).abs() / truth;
            photons += c.photons as f64;
        }
        let n = queries as f64;
        [fixed / n, comp / n, photons / n]
    }

    /// A sharp edge (10:1 density step), query points spread over the fixed estimate's
    /// reach on both sides: the compensated estimate's mean relative error is below 85 %
    /// (10/100) and 75 % (50/500) of the fixed max-bandwidth estimate's. The fixed error
    /// there is mostly bias (up to several times the truth on the dark side); compensation
    /// trades it for the noise of smaller bandwidths. Measured ratios over five seeds of 120
    /// queries: 0.69-0.77 and 0.50-0.61 (docs/gather-bias.md), so the bounds leave about 0.1
    /// for the scatter of this seed while failing if the search stopped narrowing (ratio 1).
    #[test]
    fn an_edge_is_sharper_with_compensation() {
        for (min, max, bound) in [(10, 100, 0.85), (50, 500, 0.75)] {
            let [fixed, comp, photons] = edge_errors(min, max, NOISE_Z, 200, 3);
            eprintln!(
                "{min}/{max}: fixed {fixed:.3}, compensated {comp:.3} ({photons:.0} photons)"
            );
            assert!(
                comp < bound * fixed,
                "{min}/{max}: compensated error {comp} vs fixed {fixed}"
            );
        }
    }

    /// The accuracy table of docs/gather-bias.md: edge error fixed vs compensated, and the
    /// noise and bandwidth in uniform light, for a few min/max pairs and noise thresholds.
    #[test]
    #[ignore = "prints the figures of docs/gather-bias.md (run with --ignored --nocapture)"]
    fn print_accuracy_figures() {
        for z in [1.5, NOISE_Z, 3.0] {
            for (min, max) in [(10, 100), (20, 200), (50, 500), (10, 500)] {
                let (mut fixed, mut comp, mut photons) = (0.0, 0.0, 0.0);
                for seed in 1..6 {
                    let [f, c, p] = edge_errors(min, max, z, 120, seed);
                    fixed += f / 5.0;
                    comp += c / 5.0;
                    photons += p / 5.0;
                }
                let [mean, used, sd] = uniform_stats(min, max, z);
                eprintln!(
                    "| {z} | {min}/{max} | {fixed:.3} | {comp:.3} | {:.2} | {photons:.0} | {mean:.3} | {sd:.3} | {:.3} | {used:.0} |",
                    comp / fixed,
                    1.0 / ((max - 2) as f64).sqrt()
                );
            }
        }
    }

    fn uniform_stats(min: usize, max: usize, z: f64) -> [f64; 3] {
        let lambda = 1000.0;
        let flux = (1.0 / lambda) as f32;
        let radius = 1.5 * (max as f64 / (std::f64::consts::PI * lambda)).sqrt();
        let mut rng = Pcg64::seed_from_u64(99);
        let runs = 200;
        let (mut s, mut s2, mut p) = (0.0, 0.0, 0.0);
        for _ in 0..runs {
            let set = photons_uniform(&mut rng, radius, lambda, flux);
            let found = nearest(&set, [0.0, 0.0], max);
            let e = compensate_at(&found, min, max, z);
            s += e.irradiance[0];
            s2 += e.irradiance[0] * e.irradiance[0];
            p += e.photons as f64;
        }
        let n = runs as f64;
        [s / n, p / n, (s2 / n - (s / n) * (s / n)).sqrt()]
    }

    #[test]
    fn degenerate_inputs_give_the_fixed_estimate() {
        let none = compensate(&[], 10, 100);
        assert_eq!(none.irradiance, [0.0; 3]);
        assert_eq!((none.photons, none.error), (0, 0.0));

        let one = compensate(&[neighbour(1.0, 1.0)], 10, 100);
        assert_eq!(one.irradiance, [0.0; 3]);
        assert_eq!(one.photons, 1);

        let piled: Vec<_> = (0..50).map(|_| neighbour(0.0, 1.0)).collect();
        let p = compensate(&piled, 10, 50);
        assert_eq!(p.irradiance, [0.0; 3]);
        assert!(p.irradiance.iter().all(|v| v.is_finite()));

        let ring = uniform_ring(100);
        let fixed = disc_irradiance(&ring);
        // min > max and min == max: the fixed estimate at max.
        for (min, max) in [(120, 100), (100, 100)] {
            let e = compensate(&ring, min, max);
            assert_eq!((e.irradiance, e.photons, e.error), (fixed, 100, 0.0));
        }
        // max below the photons found: only max are used.
        let e = compensate(&ring, 60, 60);
        assert_eq!(
            (e.irradiance, e.photons),
            (disc_irradiance(&ring[..60]), 60)
        );
        // Short gather: fewer photons than min.
        let e = compensate(&ring[..8], 10, 100);
        assert_eq!((e.irradiance, e.photons), (disc_irradiance(&ring[..8]), 8));
        // Tiny min (below the 3 photons the variance model needs) still works.
        let e = compensate(&ring, 1, 100);
        assert!(e.photons >= 3 && e.photons <= 100);
        assert!(e.irradiance.iter().all(|v| v.is_finite() && *v > 0.0));
    }

    /// The running sums give exactly the density module's estimate at every bandwidth.
    #[test]
    fn running_sums_match_the_disc_estimate() {
        let mut rng = Pcg64::seed_from_u64(1);
        let found: Vec<_> = (0..40)
            .map(|i| neighbour(i as f64 * 0.01 + rng.gen::<f64>() * 0.01, rng.gen::<f32>()))
            .collect();
        let mut s = Search::new(&found);
        for k in 3..=40 {
            s.advance_to(k);
            let c = s.candidate().expect("estimate");
            let d = disc_irradiance(&found[..k]);
            for (a, b) in c.irradiance.iter().zip(d) {
                assert!((a - b).abs() <= 1e-12 * b.abs());
            }
        }
    }

    /// On a perfectly regular ring the estimate is the same at every bandwidth (no noise,
    /// no bias), so the search must widen to max.
    #[test]
    fn a_regular_ring_widens_to_max() {
        let ring = uniform_ring(200);
        let e = compensate(&ring, 10, 200);
        assert_eq!(e.photons, 200);
        assert!(e.error.abs() < 0.2, "{}", e.error);
    }

    /// A colour change beyond the first photons is chromatic bias: the search stops before
    /// the foreign colour dominates.
    #[test]
    fn a_change_of_colour_narrows() {
        let mut found = uniform_ring(200);
        for n in &mut found[50..] {
            n.photon.flux = [0.0, 0.0, 1.0];
        }
        for n in &mut found[..50] {
            n.photon.flux = [1.0, 0.0, 0.0];
        }
        let e = compensate(&found, 10, 200);
        assert!(e.photons <= 60, "{} photons", e.photons);
    }

    #[test]
    fn statistics_line() {
        let mut a = BiasStats::default();
        assert_eq!(
            a.summary("global"),
            "0/0/0 global photons/estimate, 0.0/0.0/0.0% error"
        );
        for (photons, error) in [(10, -0.1), (30, 0.2)] {
            a.add(&BiasEstimate {
                irradiance: [1.0; 3],
                photons,
                error,
            });
        }
        let mut b = BiasStats::default();
        b.add(&BiasEstimate {
            irradiance: [1.0; 3],
            photons: 20,
            error: 0.0,
        });
        a.merge(&b);
        assert_eq!(a.estimates, 3);
        assert!((a.rms_error() - (0.05f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(
            a.summary("caustic"),
            "10/30/20 caustic photons/estimate, -10.0/20.0/12.9% error"
        );
    }
}
