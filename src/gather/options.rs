//! What the command line asks of photon gathering (`-ap`, `-apg`, `-apc`, ..., `-ac`,
//! `-aC`): the maps to open with their bandwidths, irradiance thresholds and the block
//! cache budget. Parsing belongs to the tools; this is the engine's view, held in
//! [`crate::render::RenderParams::photon`]. The maximum search radius `-am` is
//! [`crate::render::RenderParams::photon_max_radius`].

use std::path::PathBuf;

/// RADIANCE's bandwidth when `-ap file` gives none (with a warning, as RADIANCE).
pub const DEFAULT_BANDWIDTH: usize = 50;

/// Bytes one cached photon takes in a decompressed block (the 22-byte record plus its
/// share of the group headers), to turn RADIANCE's `-aC` photon count into a byte budget.
pub const CACHED_PHOTON_BYTES: usize = 24;

/// Which map an option names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapRole {
    /// `-ap file`: whatever the file's header says.
    FromHeader,
    /// `-apg`, `-apgb`.
    Global,
    /// `-app`.
    Precomputed,
    /// `-apc`, `-apcb`.
    Caustic,
    /// `-apv`, `-apvb`.
    Volume,
}

impl MapRole {
    /// The map kind the option expects, if it names one.
    pub fn expected(self) -> Option<radphoton_storage::MapKind> {
        use radphoton_storage::MapKind;
        match self {
            MapRole::FromHeader => None,
            MapRole::Global => Some(MapKind::Global),
            MapRole::Precomputed => Some(MapKind::PrecomputedGlobal),
            MapRole::Caustic => Some(MapKind::Caustic),
            MapRole::Volume => Some(MapKind::Volume),
        }
    }
}

/// One map to gather from.
#[derive(Clone, Debug, PartialEq)]
pub struct MapSpec {
    pub path: PathBuf,
    pub role: MapRole,
    /// Photons per estimate: `(min, max)`, equal without bias compensation; `None` when the
    /// command line gave none (the default applies, with a warning).
    pub bandwidth: Option<(usize, usize)>,
    /// The option that named the map (for messages).
    pub option: String,
}

/// The block cache of the maps (`-ac`, `-aC`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CacheBudget {
    /// `-aC n`: photons cached (RADIANCE's meaning), per map.
    pub photons: Option<u64>,
    /// `-aC 64mb` (a `b` suffix): bytes of decompressed blocks, per map.
    pub bytes: Option<usize>,
    /// `-ac pagesize`: accepted; our page is the map's block, fixed when it was built.
    pub page_size: Option<f64>,
}

impl CacheBudget {
    /// The store's byte budget for one map (its default when nothing was given).
    pub fn budget_bytes(&self) -> usize {
        if let Some(b) = self.bytes {
            return b;
        }
        match self.photons {
            Some(n) => usize::try_from(n)
                .unwrap_or(usize::MAX)
                .saturating_mul(CACHED_PHOTON_BYTES),
            None => radphoton_storage::CacheOptions::default().budget_bytes,
        }
    }
}

/// Photon gathering options.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhotonOptions {
    pub maps: Vec<MapSpec>,
    /// `-apgt`: global irradiance threshold (W/m^2, 0 = none).
    pub global_threshold: f64,
    /// `-apct`: caustic irradiance threshold.
    pub caustic_threshold: f64,
    /// `-apvt`: volume irradiance threshold.
    pub volume_threshold: f64,
    pub cache: CacheBudget,
}

impl PhotonOptions {
    /// True when any photon map was asked for (photon mapping mode).
    pub fn enabled(&self) -> bool {
        !self.maps.is_empty()
    }
}
