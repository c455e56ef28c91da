//! The precomputed global photon map (`-app`, `-appb`, `-apP`, `-appt`): a deterministic
//! fraction of the global photons keeps, instead of its flux, the irradiance estimated from
//! its nearest photons facing the same way, so the renderer's final gather looks up one
//! photon instead of gathering many.
//!
//! Bandwidths count photons as the renderer's gathers do ([`crate::gather`]): bandwidth
//! `bw` gathers `bw + 1` photons and divides the flux of the `bw` inner ones by the disc
//! reaching the last ([`crate::gather::density::disc_irradiance`], unbiased for a uniform
//! density; RADIANCE sums all it gathers and is high by `bw / (bw - 1)`).
//!
//! * `-app file n bw`: that estimate at bandwidth `bw`.
//! * `-appb file n min max`: bias compensation ([`compensate`]) between `min` and `max`;
//!   the run reports the section 5.3 statistics (photons per estimate, error).
//! * `-appt thresh`: the manual's irradiance threshold (2.2.3), the lowest irradiance the
//!   map needs to show. It bounds the search radius: with `bw` photons of mean flux `phi`
//!   (the global map's mean over the channels), an estimate reaching beyond
//!   `r_max^2 = bw phi / (pi thresh)` would be below `thresh`, so no photon beyond `r_max`
//!   is searched. Gathers that find fewer photons there ("short" gathers) use the photons
//!   found (noisier, as the manual warns); a photon with fewer than two in reach (itself
//!   included) keeps zero irradiance (the omission of light below the threshold the manual
//!   describes). RADIANCE 6.1 no longer has the option (its `mkpmap` rejects it), so this is
//!   the manual's description, not a port.
//!
//! The global photons are first built into a temporary map beside the destination, which is
//! read block by block (bounded memory) and removed afterwards.

use super::distribute::DistribError;
use super::PrecomputeSpec;
use crate::gather::bias::{compensate, BiasEstimate, BiasStats};
use crate::sampling::mix64;
use radphoton_storage::{BuildOptions, CacheOptions, MapBuilder, MapKind, Neighbours, PhotonMap};
use rayon::prelude::*;
use std::path::Path;
use std::sync::Mutex;

/// Block cache for the neighbour queries.
const CACHE_BYTES: usize = 64 << 20;

/// Builds `dest` from the global map at `global`; returns the photons stored.
pub fn build(
    global: &Path,
    dest: &Path,
    spec: &PrecomputeSpec,
    opts: &BuildOptions,
    seed: u64,
    log: &(dyn Fn(&str) + Sync),
) -> Result<u64, DistribError> {
    let map = PhotonMap::open(
        global,
        CacheOptions {
            budget_bytes: CACHE_BYTES,
        },
    )?;
    let builder = MapBuilder::new(dest, MapKind::PrecomputedGlobal, opts.clone())?;
    // Photons gathered: the bandwidth's inner photons plus the one fixing the disc.
    let bandwidth = spec.bandwidth.max(1);
    let k = bandwidth + 1;
    let min = spec.min_bandwidth.map_or(k, |m| m.clamp(1, bandwidth) + 1);
    let reach2 = search_reach2(spec, bandwidth, map.header().average_flux_grey());
    let started = std::time::Instant::now();
    let fraction = spec.fraction.clamp(0.0, 1.0);
    let first_error = Mutex::new(None);
    let blocks = map.block_count();
    // The photon index of each block's first photon, for a selection independent of threads.
    let mut starts = Vec::with_capacity(blocks);
    let mut scratch = Vec::new();
    let mut acc = 0u64;
    for b in 0..blocks {
        starts.push(acc);
        map.block_photons(b, &mut scratch)?;
        acc += scratch.len() as u64;
    }
    let tally = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let mut sink = builder.sink();
            let mut photons = Vec::new();
            let mut found = Neighbours::new();
            let mut t = Tally::default();
            let mut run = || -> radphoton_storage::Result<()> {
                map.block_photons(b, &mut photons)?;
                for (j, p) in photons.iter().enumerate() {
                    let h = mix64(seed ^ mix64(starts[b] + j as u64 + 1));
                    let u = (h >> 11) as f64 / (1u64 << 53) as f64;
                    if u >= fraction {
                        continue;
                    }
                    let nd = p.dir;
                    map.knn(
                        p.pos,
                        k,
                        reach2,
                        |q| q.dir[0] * nd[0] + q.dir[1] * nd[1] + q.dir[2] * nd[2] > 0.0,
                        &mut found,
                    )?;
                    let irradiance = if found.len() < 2 || found.max_dist2() <= 0.0 {
                        if reach2.is_finite() {
                            // Nothing in reach: below the threshold.
                            t.short += 1;
                            [0.0; 3]
                        } else {
                            // Photons on one point: no density can be told.
                            continue;
                        }
                    } else {
                        if reach2.is_finite() && found.len() < k {
                            t.short += 1;
                        }
                        let e = compensate(found.as_slice(), min, k);
                        if min < k {
                            // Reported as bandwidths (inner photons), as the renderer does.
                            t.bias.add(&BiasEstimate {
                                photons: e.photons.saturating_sub(1),
                                ..e
                            });
                        }
                        e.irradiance
                    };
                    let mut out = *p;
                    out.flux = irradiance.map(|v| v as f32);
                    sink.push(out);
                    t.stored += 1;
                }
                Ok(())
            };
            match run() {
                Ok(()) => t,
                Err(e) => {
                    let mut slot = first_error.lock().unwrap_or_else(|e| e.into_inner());
                    slot.get_or_insert(e);
                    Tally::default()
                }
            }
        })
        .reduce(Tally::default, Tally::merge);
    if let Some(e) = first_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e.into());
    }
    builder.finish()?;
    let stored = tally.stored;
    let hours = started.elapsed().as_secs_f64() / 3600.0;
    if min < k {
        log(&format!(
            "{stored} precomputed global photons, {}, 100.0% after {hours:.3} hours",
            tally.bias.summary("global")
        ));
    } else {
        // The manual's report (section 3.4).
        log(&format!(
            "{stored} precomputed global photons, 100.0% after {hours:.3} hours"
        ));
    }
    if tally.short > 0 {
        log(&format!(
            "{} of {stored} precomputed photons had short gathers (fewer than {bandwidth}+1 photons within the -appt reach)",
            tally.short
        ));
    }
    Ok(stored)
}

/// The squared search radius `-appt` allows (infinite without a threshold): `bandwidth`
/// photons of mean flux `mean_flux` spread over a larger disc would give less than the
/// threshold.
pub fn search_reach2(spec: &PrecomputeSpec, bandwidth: usize, mean_flux: f64) -> f64 {
    match spec.threshold {
        Some(t) if t > 0.0 && mean_flux > 0.0 => {
            bandwidth as f64 * mean_flux / (std::f64::consts::PI * t)
        }
        _ => f64::INFINITY,
    }
}

/// Per-block counts, merged over the blocks.
#[derive(Default)]
struct Tally {
    stored: u64,
    /// Gathers that found fewer photons than the bandwidth within the threshold's reach.
    short: u64,
    bias: BiasStats,
}

impl Tally {
    fn merge(mut self, o: Tally) -> Tally {
        self.stored += o.stored;
        self.short += o.short;
        self.bias.merge(&o.bias);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use radphoton_storage::Photon;
    use rand::{Rng, SeedableRng};
    use std::path::PathBuf;

    /// Flux of each synthetic photon, and the densities (per m^2) either side of x = 0: the
    /// irradiance is 1 W/m^2 for x < 0 and 0.1 W/m^2 for x >= 0.
    const FLUX: f32 = 1e-4;
    const HIGH: f64 = 1e4;
    const LOW: f64 = 1e3;

    /// A global map of photons on the square [-1,1]^2 of the plane z = 0 facing +z, with
    /// the density step at x = 0.
    fn global_map(dir: &Path) -> PathBuf {
        let path = dir.join("g.gpm");
        let builder = MapBuilder::new(&path, MapKind::Global, BuildOptions::default()).unwrap();
        let mut sink = builder.sink();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for _ in 0..(4.0 * HIGH) as usize {
            let (x, y) = (rng.gen::<f64>() * 2.0 - 1.0, rng.gen::<f64>() * 2.0 - 1.0);
            if x < 0.0 || rng.gen::<f64>() < LOW / HIGH {
                sink.push(Photon {
                    pos: [x, y, 0.0],
                    dir: [0.0, 0.0, 1.0],
                    flux: [FLUX; 3],
                    ..Photon::default()
                });
            }
        }
        drop(sink);
        builder.finish().unwrap();
        path
    }

    fn spec(bandwidth: usize, min: Option<usize>, threshold: Option<f64>) -> PrecomputeSpec {
        PrecomputeSpec {
            bandwidth,
            min_bandwidth: min,
            fraction: 0.25,
            threshold,
        }
    }

    /// Builds the precomputed map; returns its photons and the log lines.
    fn precompute(dir: &Path, global: &Path, s: &PrecomputeSpec) -> (Vec<Photon>, Vec<String>) {
        let dest = dir.join("p.gpm");
        let _ = std::fs::remove_file(&dest);
        let lines = Mutex::new(Vec::new());
        let log = |l: &str| lines.lock().unwrap().push(l.to_string());
        let n = build(global, &dest, s, &BuildOptions::default(), 9, &log).unwrap();
        let map = PhotonMap::open(&dest, CacheOptions { budget_bytes: 0 }).unwrap();
        assert_eq!(map.header().kind, MapKind::PrecomputedGlobal);
        assert_eq!(map.len(), n);
        let mut all = Vec::new();
        let mut block = Vec::new();
        for b in 0..map.block_count() {
            map.block_photons(b, &mut block).unwrap();
            all.extend_from_slice(&block);
        }
        (all, lines.into_inner().unwrap())
    }

    fn truth(p: &Photon) -> f64 {
        if p.pos[0] < 0.0 {
            HIGH * FLUX as f64
        } else {
            LOW * FLUX as f64
        }
    }

    /// Mean of the estimates of photons with x in `xs` and |y| < 0.6 (away from the square's
    /// own border), and their mean relative error.
    fn mean_in(photons: &[Photon], xs: std::ops::Range<f64>) -> (f64, f64) {
        let sel: Vec<_> = photons
            .iter()
            .filter(|p| xs.contains(&p.pos[0]) && p.pos[1].abs() < 0.6)
            .collect();
        assert!(sel.len() > 30, "{} photons in {xs:?}", sel.len());
        let n = sel.len() as f64;
        let mean = sel.iter().map(|p| p.flux[0] as f64).sum::<f64>() / n;
        let err = sel
            .iter()
            .map(|p| (p.flux[0] as f64 - truth(p)).abs() / truth(p))
            .sum::<f64>()
            / n;
        (mean, err)
    }

    /// `-appb` builds a map: a quarter of the photons (binomial, 5.5e3 of 2.2e4 +- 1.2 %,
    /// so within 5 %), unbiased in uniform light (the mean of ~1200 overlapping estimates, about
    /// 50 independent ones of 10 % noise each: 1.4 % standard error, plus < 0.5 % of RGBE
    /// rounding; 5 % allowed), sharper than the fixed `-app` at the density step (mean
    /// relative error at the photons within the fixed reach of the step below 90 % of the
    /// fixed one's; the synthetic measurement of gather::bias gives about 72 %), and the
    /// section 5.3 statistics in the report.
    #[test]
    fn bias_compensated_precomputation() {
        let dir = tempfile::tempdir().unwrap();
        let global = global_map(dir.path());
        let (fixed, _) = precompute(dir.path(), &global, &spec(100, None, None));
        let (comp, log) = precompute(dir.path(), &global, &spec(100, Some(10), None));
        // 4e4 photons drawn, 2e4 + 2e3 kept in the map, a quarter precomputed.
        assert!(
            (comp.len() as f64 / 5.5e3 - 1.0).abs() < 0.05,
            "{}",
            comp.len()
        );
        assert_eq!(comp.len(), fixed.len());
        let (mean, _) = mean_in(&comp, -0.6..-0.2);
        assert!((mean - 1.0).abs() < 0.05, "uniform mean {mean}");
        let reach = |d: f64| (100.0 / (std::f64::consts::PI * d)).sqrt();
        let edge = -reach(HIGH)..reach(LOW);
        let (_, err_fixed) = mean_in(&fixed, edge.clone());
        let (_, err_comp) = mean_in(&comp, edge);
        assert!(
            err_comp < 0.9 * err_fixed,
            "edge error {err_comp} compensated vs {err_fixed} fixed"
        );
        let line = log
            .iter()
            .find(|l| l.contains("precomputed global photons"));
        let line = line.expect("a report line");
        assert!(
            line.contains("global photons/estimate") && line.contains("% error"),
            "{line}"
        );
    }

    /// `-appt 0.3` (between the two sides' 1 and 0.1 W/m^2): the bright side's estimates
    /// are those without the threshold (its 100 photons are well within the reach), the
    /// dark side's come from short gathers (the reach, r = 0.10, holds ~33 of its photons)
    /// and stay near the truth: within 15 % of 0.1 over x in [0.3, 0.85] (about 20
    /// independent discs of 18 % noise: 4 % standard error; and +3 % because the query
    /// point is itself a photon, counted inside its own disc); a threshold far above every
    /// irradiance leaves the estimates at zero (the light below it omitted).
    #[test]
    fn the_threshold_bounds_the_search() {
        let dir = tempfile::tempdir().unwrap();
        let global = global_map(dir.path());
        let (free, _) = precompute(dir.path(), &global, &spec(100, None, None));
        let (bounded, log) = precompute(dir.path(), &global, &spec(100, None, Some(0.3)));
        assert_eq!(free.len(), bounded.len());
        let (a, _) = mean_in(&free, -0.6..-0.2);
        let (b, _) = mean_in(&bounded, -0.6..-0.2);
        assert!((a - b).abs() <= 1e-6 * a, "bright side {a} vs {b}");
        let (dark, _) = mean_in(&bounded, 0.3..0.85);
        assert!((dark / 0.1 - 1.0).abs() < 0.15, "dark side {dark}");
        assert!(log.iter().any(|l| l.contains("short gathers")), "{log:?}");

        // Reach 1.8e-4: a bright-side photon has another within it with probability 1e-3.
        let (none, _) = precompute(dir.path(), &global, &spec(100, None, Some(1e5)));
        assert_eq!(none.len(), free.len());
        let zeros = none.iter().filter(|p| p.flux == [0.0; 3]).count();
        assert!(
            zeros as f64 >= 0.99 * none.len() as f64,
            "{zeros} of {}",
            none.len()
        );
    }

    #[test]
    fn reach_from_the_threshold() {
        assert_eq!(search_reach2(&spec(50, None, None), 50, 1.0), f64::INFINITY);
        assert_eq!(
            search_reach2(&spec(50, None, Some(0.0)), 50, 1.0),
            f64::INFINITY
        );
        let r2 = search_reach2(&spec(50, None, Some(2.0)), 50, 0.1);
        // 50 photons of 0.1 W over pi r^2 give exactly the threshold.
        assert!((50.0 * 0.1 / (std::f64::consts::PI * r2) - 2.0).abs() < 1e-12);
    }
}
