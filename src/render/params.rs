//! The rendering parameters shared by `rpict` and `rtrace`, with RADIANCE 6.1's defaults.
//!
//! Each field carries the RADIANCE option that sets it. The two programs differ only in some
//! defaults (RADIANCE tunes `rtrace` for accuracy at single points), so there is one struct
//! and two constructors. Option *parsing* belongs to the tools; this is the engine's view.

/// Direct lighting (source sampling) parameters: `-dt -dc -dj -ds -dr -dp -dv`.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectParams {
    /// `-dt`: direct threshold (fraction below which shadow tests may be skipped).
    pub threshold: f64,
    /// `-dc`: direct certainty.
    pub certainty: f64,
    /// `-dj`: source jitter (0 = sample source centres).
    pub jitter: f64,
    /// `-ds`: source subdivision size ratio.
    pub sampling: f64,
    /// `-dr`: relays through virtual sources (mirrors).
    pub relays: i32,
    /// `-dp`: secondary-source pretest density.
    pub pretest_density: i32,
    /// `-dv`: light sources visible to primary rays.
    pub visibility: bool,
}

/// Ambient (indirect diffuse) parameters: `-ab -ad -as -aa -ar -av -aw` and include/exclude.
#[derive(Clone, Debug, PartialEq)]
pub struct AmbientParams {
    /// `-ab`: ambient bounces (negative with photon maps: visualise the map directly).
    pub bounces: i32,
    /// `-ad`: ambient divisions (hemisphere samples at the first bounce).
    pub divisions: i32,
    /// `-as`: ambient super-samples.
    pub super_samples: i32,
    /// `-aa`: ambient accuracy (irradiance cache; 0 disables the cache).
    pub accuracy: f64,
    /// `-ar`: ambient resolution (irradiance cache).
    pub resolution: i32,
    /// `-av`: ambient value (the constant beyond the last bounce).
    pub value: [f64; 3],
    /// `-aw`: weight of the ambient value in the running average.
    pub value_weight: i32,
    /// `-ae`/`-ai` (and `-aE`/`-aI` files, already read): excluded or included modifiers.
    pub exclude: Vec<String>,
    pub include: Vec<String>,
    /// `-af`: the irradiance cache file records are loaded from and saved to.
    pub cache_file: Option<std::path::PathBuf>,
}

/// The global participating medium: `-me -ma -mg -ms`.
#[derive(Clone, Debug, PartialEq)]
pub struct MediumParams {
    /// `-me`: extinction coefficient per unit distance, RGB.
    pub extinction: [f64; 3],
    /// `-ma`: scattering albedo, RGB.
    pub albedo: [f64; 3],
    /// `-mg`: Henyey-Greenstein eccentricity.
    pub eccentricity: f64,
    /// `-ms`: sampling distance.
    pub sampling_distance: f64,
}

/// All rendering parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderParams {
    pub direct: DirectParams,
    pub ambient: AmbientParams,
    pub medium: MediumParams,
    /// `-ss`: specular sampling.
    pub specular_sampling: f64,
    /// `-st`: specular threshold.
    pub specular_threshold: f64,
    /// `-lr`: limit reflection (negative: Russian roulette beyond |lr|).
    pub limit_reflections: i32,
    /// `-lw`: limit weight.
    pub limit_weight: f64,
    /// `-bv`: back faces visible.
    pub backface_visible: bool,
    /// `-i`: irradiance instead of radiance.
    pub irradiance: bool,
    /// `-u`: uncorrelated (pure) Monte Carlo sampling.
    pub uncorrelated: bool,
    /// `-am`: maximum photon search radius (0 = automatic).
    pub photon_max_radius: f64,
    /// `-ap`, `-apg`, `-apc`, ...: photon maps to gather from (see [`crate::gather`]).
    pub photon: crate::gather::PhotonOptions,
    /// `-n`: worker threads.
    pub threads: usize,
    /// `-w`: warnings printed.
    pub warnings: bool,
    /// `-t`: seconds between progress reports (0 = none).
    pub report_interval: f64,
}

impl RenderParams {
    /// `rpict -defaults` of RADIANCE 6.1.
    pub fn rpict_defaults() -> RenderParams {
        RenderParams {
            direct: DirectParams {
                threshold: 0.05,
                certainty: 0.5,
                jitter: 0.0,
                sampling: 0.25,
                relays: 1,
                pretest_density: 512,
                visibility: true,
            },
            ambient: AmbientParams {
                bounces: 0,
                divisions: 512,
                super_samples: 128,
                accuracy: 0.2,
                resolution: 64,
                value: [0.0; 3],
                value_weight: 0,
                exclude: Vec::new(),
                include: Vec::new(),
                cache_file: None,
            },
            medium: MediumParams {
                extinction: [0.0; 3],
                albedo: [0.0; 3],
                eccentricity: 0.0,
                sampling_distance: 0.0,
            },
            specular_sampling: 1.0,
            specular_threshold: 0.15,
            limit_reflections: 7,
            limit_weight: 1e-4,
            backface_visible: true,
            irradiance: false,
            uncorrelated: false,
            photon_max_radius: 0.0,
            photon: crate::gather::PhotonOptions::default(),
            threads: 1,
            warnings: true,
            report_interval: 0.0,
        }
    }

    /// `rtrace -defaults` of RADIANCE 6.1.
    pub fn rtrace_defaults() -> RenderParams {
        let mut p = RenderParams::rpict_defaults();
        p.direct.threshold = 0.03;
        p.direct.certainty = 0.75;
        p.direct.sampling = 0.2;
        p.direct.relays = 2;
        p.ambient.accuracy = 0.1;
        p.ambient.resolution = 256;
        p.ambient.divisions = 1024;
        p.ambient.super_samples = 512;
        p.limit_reflections = -10;
        p.uncorrelated = true;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_differ_where_radiance_differs() {
        let pict = RenderParams::rpict_defaults();
        let trace = RenderParams::rtrace_defaults();
        assert_eq!(pict.direct.relays, 1);
        assert_eq!(trace.direct.relays, 2);
        assert_eq!(pict.limit_reflections, 7);
        assert_eq!(trace.limit_reflections, -10);
        assert!(!pict.uncorrelated && trace.uncorrelated);
        assert_eq!(pict.medium, trace.medium);
    }
}
