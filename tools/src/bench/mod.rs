//! The speed/accuracy harness behind `pmapbench`: a suite of scenes with analytic answers
//! ([`suite`]), run through the real programs as child processes ([`child`]), over sweeps of
//! the knobs that trade speed for accuracy ([`sweep`]), summarised as errors over repeated
//! seeds ([`stats`]) and written as CSV, Markdown and SVG plots ([`output`], [`svg`]).
//!
//! [`check`] holds the error bounds docs/pmapbench.md states; the CI subset
//! (`pmapbench --quick --check`, tests/integration/pmapbench.rs) fails when one is broken.

pub mod child;
pub mod output;
pub mod stats;
pub mod suite;
pub mod svg;
pub mod sweep;

use sweep::Row;

/// Largest relative error of a map's total flux in any one run (the quick run's maps hold
/// 2k-8k photons: the count's Poisson noise alone is 1-2 % there, so 6 % is over 3 sigma).
pub const MAP_FLUX_MAX: f64 = 0.06;
/// Largest |mean error| of a precomputed map's stored irradiance at bandwidth 50 (the
/// estimate is known to run about k/(k-2) high, 4 %, see docs/pmapbench.md).
pub const PRECOMPUTED_BIAS_MAX: f64 = 0.10;
/// Largest error of the Classic renderer on its analytic checks (the furnace truncated at
/// `-ab` bounces, the plane's direct light): deterministic sampling of uniform radiance, so
/// only the sphere-source sampling remains.
pub const CLASSIC_MAX: f64 = 0.002;
/// Largest relative RMS error of the photon estimate at the sensors, at the quick run's
/// settings (thousands of photons, bandwidth 20-80).
pub const GATHER_RMS_MAX: f64 = 0.30;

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
            match r.irradiance {
                Some(e) if e.max <= CLASSIC_MAX => {}
                Some(e) => broken.push(format!(
                    "{}: Classic error {:.3} % above {:.1} %",
                    name(r),
                    100.0 * e.max,
                    100.0 * CLASSIC_MAX
                )),
                None => broken.push(format!("{}: no Classic result", name(r))),
            }
            continue;
        }
        let precomputed = r.knob.starts_with("precompute");
        match r.map_error {
            Some(e) if precomputed => {
                if e.bias.abs() > PRECOMPUTED_BIAS_MAX {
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
        if let Some(e) = r.irradiance {
            if !precomputed && e.rms > GATHER_RMS_MAX {
                broken.push(format!(
                    "{}: sensor irradiance RMS error {:.2} % (bound {:.0} %)",
                    name(r),
                    100.0 * e.rms,
                    100.0 * GATHER_RMS_MAX
                ));
            }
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

    fn row(knob: &str, map: Option<ErrorStats>, irr: Option<ErrorStats>, status: &str) -> Row {
        Row {
            scene: "furnace50".into(),
            knob: knob.into(),
            value: "v".into(),
            seeds: 1,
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
            check(&[row("photons", stats(0.1, 0.1), None, "ok")]).len(),
            1
        );
        // Precomputed maps are held to their bias, not to the flux bound.
        assert!(check(&[row("precompute", stats(0.08, 0.08), None, "ok")]).is_empty());
        assert_eq!(
            check(&[row("precompute", stats(0.2, 0.2), None, "ok")]).len(),
            1
        );
        assert_eq!(
            check(&[row("bandwidth", stats(0.01, 0.0), stats(0.5, 0.0), "ok")]).len(),
            1
        );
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
