//! The speed/accuracy harness behind `pmapbench`: a suite of scenes with analytic answers
//! ([`suite`]; the focusing caustic's geometry and closed form in [`concentrator`]), run
//! through the real programs as child processes ([`child`]), over sweeps of the knobs that
//! trade speed for accuracy ([`sweep`]), summarised as errors over repeated seeds ([`stats`])
//! and written as CSV, Markdown and SVG plots ([`output`], [`svg`]).
//!
//! [`check`] holds the error bounds docs/pmapbench.md states; the CI subset
//! (`pmapbench --quick --check`, tests/integration/pmapbench.rs) fails when one is broken.

pub mod child;
pub mod concentrator;
pub mod output;
pub mod stats;
pub mod suite;
pub mod svg;
pub mod sweep;

use sweep::Row;

/// Largest relative error of a map's total flux in any one run. A furnace path stores a
/// geometric number of photons (mean rho/(1-rho), variance rho/(1-rho)^2), so a map of N
/// photons has a relative flux noise of 1/sqrt((1-rho) N): 5 % for rho = 0.8 at the quick
/// run's 2k photons, and 16 % is over 3 sigma there.
pub const MAP_FLUX_MAX: f64 = 0.16;
/// Largest |mean error| of a precomputed map's stored irradiance at bandwidths of 50 and
/// more (the estimate is known to run about k/(k-2) high, 4 % at 50, 25 % at 10: see
/// docs/pmapbench.md; smaller bandwidths are reported, not bounded).
pub const PRECOMPUTED_BIAS_MAX: f64 = 0.10;
/// Largest relative RMS and largest single error of the Classic renderer on its analytic
/// checks (the furnace truncated at `-ab` bounces, the plane's direct light): the wall's
/// radiance is uniform, so only the sampling of the sphere source remains (measured: RMS
/// 5e-4, max 5e-3 over 200 sensors). A sensor whose hemisphere holds the small lamp may
/// also be off by one ambient stratum's share (a stratum's one sample hits the lamp or
/// misses it), so the largest single error allowed is `CLASSIC_MAX` plus that share
/// ([`classic_max`]): 3.7 % at `-ad 32` (27 strata), 0.4 % at `-ad 256`.
pub const CLASSIC_RMS_MAX: f64 = 0.002;
pub const CLASSIC_MAX: f64 = 0.01;

/// The largest single Classic error allowed for the options `value` (see [`CLASSIC_MAX`]).
pub fn classic_max(value: &str) -> f64 {
    let words: Vec<&str> = value.split_whitespace().collect();
    let divisions = words
        .windows(2)
        .find(|w| w[0] == "-ad")
        .and_then(|w| w[1].parse::<f64>().ok());
    match divisions {
        // RADIANCE's stratification: sqrt(ad / pi) rows by pi times as many columns.
        Some(ad) if ad >= 1.0 => {
            let rows = ((ad / std::f64::consts::PI).sqrt() + 0.5).floor().max(1.0);
            let cols = (std::f64::consts::PI * rows + 0.5).floor().max(1.0);
            CLASSIC_MAX + 1.0 / (rows * cols)
        }
        _ => CLASSIC_MAX,
    }
}
/// Largest relative RMS error of a k-photon estimate at the sensors, as a multiple of
/// `1/sqrt(k)`: the disc estimate over k photons of a uniform density has a relative standard
/// deviation of `1/sqrt(k-1)` (measured: 0.7-1.0 x `1/sqrt(k)` at k = 20..800, the map's
/// own noise included). Applies where every lookup is full (photon count, bandwidth,
/// compression, cache, threads).
pub const GATHER_RMS_FACTOR: f64 = 1.5;
/// Largest |mean signed error| of the sensors over seeds (noise averages out over the
/// hundreds of sensors; measured below 2 % for k >= 20). Not applied to precomputed maps
/// (which run k/(k-2) high, bounded by [`PRECOMPUTED_BIAS_MAX`]) nor to the final gather
/// (`gather` knob), which is not bounded yet (docs/pmapbench.md).
pub const GATHER_BIAS_MAX: f64 = 0.05;

/// Scenes whose sensor errors are reported but not bounded: the focusing caustic's rims,
/// where the error is the kNN disc's blur of an edge (it depends on the radius, i.e. on N
/// and k; tests/integration/focus_caustic.rs checks the rims against bias compensation).
const SENSORS_UNBOUNDED: [&str; 1] = ["focusrim"];

/// Knobs whose lookups are all full k-photon estimates.
const FULL_LOOKUP_KNOBS: [&str; 5] = ["photons", "bandwidth", "compression", "cache", "threads"];

/// The bounds broken by `rows`, one message each (empty when every bound holds). Rows whose
/// render is pending (no gathering in this build) are checked on their maps only.
pub fn check(rows: &[Row]) -> Vec<String> {
    let mut broken = Vec::new();
    let name = |r: &Row| format!("{} {}={}", r.scene, r.knob, r.value);
    for r in rows {
        if r.status.starts_with("failed") || r.status.starts_with("render failed") {
            broken.push(format!("{}: {}", name(r), r.status));
            continue;
        }
        if r.knob == "classic" {
            if r.status.starts_with("known issue") {
                continue;
            }
            let max_bound = classic_max(&r.value);
            match r.irradiance {
                Some(e) if e.rms <= CLASSIC_RMS_MAX && e.max <= max_bound => {}
                Some(e) => broken.push(format!(
                    "{}: Classic error {:.3} % RMS, {:.3} % max (bounds {:.1} %, {:.1} %)",
                    name(r),
                    100.0 * e.rms,
                    100.0 * e.max,
                    100.0 * CLASSIC_RMS_MAX,
                    100.0 * max_bound
                )),
                None => broken.push(format!("{}: no Classic result", name(r))),
            }
            continue;
        }
        let precomputed = r.knob.starts_with("precompute");
        match r.map_error {
            Some(e) if precomputed => {
                if r.bandwidth >= 50 && e.bias.abs() > PRECOMPUTED_BIAS_MAX {
                    broken.push(format!(
                        "{}: precomputed irradiance off by {:+.2} % (bound {:.0} %)",
                        name(r),
                        100.0 * e.bias,
                        100.0 * PRECOMPUTED_BIAS_MAX
                    ));
                }
            }
            Some(e) => {
                if e.max > MAP_FLUX_MAX {
                    broken.push(format!(
                        "{}: map flux off by up to {:.2} % (bound {:.0} %)",
                        name(r),
                        100.0 * e.max,
                        100.0 * MAP_FLUX_MAX
                    ));
                }
            }
            None => broken.push(format!("{}: no map measured", name(r))),
        }
        let Some(e) = r.irradiance else {
            continue;
        };
        if precomputed || r.knob == "gather" || SENSORS_UNBOUNDED.contains(&r.scene.as_str()) {
            continue;
        }
        let rms_max = GATHER_RMS_FACTOR / f64::from(r.bandwidth.max(1)).sqrt();
        if FULL_LOOKUP_KNOBS.contains(&r.knob.as_str()) && e.rms > rms_max {
            broken.push(format!(
                "{}: sensor irradiance RMS error {:.2} % (bound {:.1} % = {GATHER_RMS_FACTOR}/sqrt({}))",
                name(r),
                100.0 * e.rms,
                100.0 * rms_max,
                r.bandwidth
            ));
        }
        if e.bias.abs() > GATHER_BIAS_MAX {
            broken.push(format!(
                "{}: sensor irradiance biased by {:+.2} % (bound {:.0} %)",
                name(r),
                100.0 * e.bias,
                100.0 * GATHER_BIAS_MAX
            ));
        }
    }
    broken
}

#[cfg(test)]
mod tests {
    use super::stats::ErrorStats;
    use super::*;

    fn stats(rms: f64, bias: f64) -> Option<ErrorStats> {
        Some(ErrorStats {
            rms,
            max: rms.max(bias.abs()),
            bias,
            worst_bias: bias.abs(),
            noise: None,
            samples: 1,
        })
    }

    #[test]
    fn classic_max_allows_one_ambient_stratum() {
        // -ad 32: 3 rows x 9 columns; -ad 256: 9 x 28; no -ad: the plain bound.
        assert!((classic_max("-ab 2 -ad 32 -as 0") - (CLASSIC_MAX + 1.0 / 27.0)).abs() < 1e-12);
        assert!((classic_max("-ab 2 -ad 256") - (CLASSIC_MAX + 1.0 / 252.0)).abs() < 1e-12);
        assert_eq!(classic_max("-ab 0"), CLASSIC_MAX);
    }

    fn row(knob: &str, map: Option<ErrorStats>, irr: Option<ErrorStats>, status: &str) -> Row {
        Row {
            scene: "furnace50".into(),
            knob: knob.into(),
            value: "v".into(),
            seeds: 1,
            bandwidth: 50,
            photons: 1.0,
            map_bytes: 1.0,
            build_s: 0.0,
            build_rss: None,
            render_s: None,
            render_rss: None,
            map_error: map,
            irradiance: irr,
            status: status.into(),
        }
    }

    #[test]
    fn bounds_catch_each_kind_of_error() {
        assert!(check(&[row("photons", stats(0.01, 0.01), None, "ok")]).is_empty());
        assert_eq!(
            check(&[row("photons", stats(0.2, 0.2), None, "ok")]).len(),
            1
        );
        // Precomputed maps are held to their bias, not to the flux bound.
        assert!(check(&[row("precompute", stats(0.08, 0.08), None, "ok")]).is_empty());
        assert_eq!(
            check(&[row("precompute", stats(0.2, 0.2), None, "ok")]).len(),
            1
        );
        // k = 50: RMS bound 1.5 / sqrt(50) = 21 %; bias bound 5 %.
        let ok = stats(0.01, 0.0);
        assert!(check(&[row("bandwidth", ok, stats(0.15, 0.01), "ok")]).is_empty());
        assert_eq!(
            check(&[row("bandwidth", ok, stats(0.25, 0.0), "ok")]).len(),
            1
        );
        assert_eq!(
            check(&[row("bandwidth", ok, stats(0.1, 0.08), "ok")]).len(),
            1
        );
        // Short lookups (radius) are held to the bias only; the final gather to neither.
        assert!(check(&[row("radius", ok, stats(0.5, 0.0), "ok")]).is_empty());
        assert!(check(&[row("gather", ok, stats(0.2, -0.12), "ok")]).is_empty());
        assert_eq!(
            check(&[row("classic", None, stats(0.01, 0.0), "ok")]).len(),
            1
        );
        assert!(check(&[row("classic", None, stats(0.01, 0.0), "known issue")]).is_empty());
        assert_eq!(
            check(&[row("photons", None, None, "failed: mkpmap")]).len(),
            1
        );
    }
}
