//! [`PhotonMaps`]: the photon maps a render opened, one [`Gatherer`] each, shared by all
//! threads, with the estimates the ambient calculation asks for.
//!
//! Opening checks each file (missing, corrupt, wrong type: an error naming the file) and
//! warns when the octree is newer than a map. A later map of a kind replaces an earlier one,
//! as in RADIANCE.

use super::estimate::Gatherer;
use super::options::{PhotonOptions, DEFAULT_BANDWIDTH};
use super::stats::GatherStats;
use super::volume::VolumeGatherer;
use radphoton_storage::{CacheOptions, MapKind, PhotonMap};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why the photon maps of a render cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum GatherError {
    /// Missing, unreadable or corrupt file (the store's message names the file).
    #[error("{option}: {source}")]
    Open {
        option: String,
        #[source]
        source: radphoton_storage::Error,
    },
    /// The option names one kind of map and the file holds another.
    #[error("{option} {}: is a {found} photon map, not a {expected} one (use -ap to take the file's own type)", path.display())]
    WrongType {
        option: String,
        path: PathBuf,
        expected: &'static str,
        found: &'static str,
    },
    /// A kind of map rendering cannot use yet.
    #[error("{option} {}: {kind} photon maps are not yet supported in rendering", path.display())]
    Unsupported {
        option: String,
        path: PathBuf,
        kind: &'static str,
    },
    /// A bandwidth that cannot give an estimate.
    #[error("{option} {}: bandwidth {min} {max}: need 1 <= min <= max photons", path.display())]
    Bandwidth {
        option: String,
        path: PathBuf,
        min: usize,
        max: usize,
    },
    /// A query failed while rendering (a block of a map turned out corrupt).
    #[error("photon lookup failed: {0}")]
    Lookup(radphoton_storage::Error),
}

/// The maps of one render.
pub struct PhotonMaps {
    global: Option<Gatherer>,
    precomputed: Option<Gatherer>,
    caustic: Option<Gatherer>,
    /// `mkpmap -apd` photons: replace source sampling (`super::direct`).
    pub(super) direct: Option<Gatherer>,
    /// `-apv`: in-scattering in media (`super::volume`).
    volume: Option<VolumeGatherer>,
    /// The first query error (reported after the render: a lookup cannot fail the ray).
    failure: Mutex<Option<radphoton_storage::Error>>,
}

/// What opening the maps found worth telling the user.
pub type Warnings = Vec<String>;

impl PhotonMaps {
    /// Opens the maps `opts` names. `max_radius` is `-am` (0 = automatic); `octree` is the
    /// scene file to compare modification times with.
    pub fn open(
        opts: &PhotonOptions,
        max_radius: f64,
        octree: Option<&Path>,
    ) -> Result<(PhotonMaps, Warnings), GatherError> {
        let mut maps = PhotonMaps {
            global: None,
            precomputed: None,
            caustic: None,
            direct: None,
            volume: None,
            failure: Mutex::new(None),
        };
        let mut warnings = Vec::new();
        let octree_time = octree
            .and_then(|o| std::fs::metadata(o).ok())
            .and_then(|m| m.modified().ok());
        let cache = CacheOptions {
            budget_bytes: opts.cache.budget_bytes(),
        };
        for spec in &opts.maps {
            let map = PhotonMap::open(&spec.path, cache).map_err(|source| GatherError::Open {
                option: spec.option.clone(),
                source,
            })?;
            let kind = map.header().kind;
            if let Some(expected) = spec.role.expected() {
                if expected != kind {
                    return Err(GatherError::WrongType {
                        option: spec.option.clone(),
                        path: spec.path.clone(),
                        expected: expected.name(),
                        found: kind.name(),
                    });
                }
            }
            if let (Some(t), Some(m)) = (
                octree_time,
                std::fs::metadata(&spec.path)
                    .ok()
                    .and_then(|m| m.modified().ok()),
            ) {
                if t > m {
                    warnings.push(format!(
                        "octree {} is newer than photon map {}: rebuild the map if the scene changed",
                        octree.map(|o| o.display().to_string()).unwrap_or_default(),
                        spec.path.display()
                    ));
                }
            }
            let (min, max) = match spec.bandwidth {
                Some(b) => b,
                None if kind == MapKind::PrecomputedGlobal => (1, 1),
                None => {
                    warnings.push(format!(
                        "{} {}: no bandwidth given, using {DEFAULT_BANDWIDTH} photons",
                        spec.option,
                        spec.path.display()
                    ));
                    (DEFAULT_BANDWIDTH, DEFAULT_BANDWIDTH)
                }
            };
            if min == 0 || min > max {
                return Err(GatherError::Bandwidth {
                    option: spec.option.clone(),
                    path: spec.path.clone(),
                    min,
                    max,
                });
            }
            if kind == MapKind::PrecomputedGlobal && min != max {
                warnings.push(format!(
                    "{} {}: bias compensation does not apply to precomputed photons (the nearest is used)",
                    spec.option,
                    spec.path.display()
                ));
            }
            if !map.is_empty() && max as u64 > map.len() && kind != MapKind::PrecomputedGlobal {
                warnings.push(format!(
                    "{} {}: bandwidth {max} exceeds the map's {} photons",
                    spec.option,
                    spec.path.display(),
                    map.len()
                ));
            }
            if map.is_empty() {
                warnings.push(format!(
                    "{} {}: the photon map is empty",
                    spec.option,
                    spec.path.display()
                ));
            }
            if kind == MapKind::Volume {
                if maps.volume.is_some() {
                    warnings.push(format!(
                        "{} {}: replaces the volume photon map given before",
                        spec.option,
                        spec.path.display()
                    ));
                }
                maps.volume = Some(VolumeGatherer::new(
                    map,
                    min,
                    max,
                    max_radius,
                    opts.volume_threshold,
                ));
                continue;
            }
            let threshold = match kind {
                MapKind::Caustic => opts.caustic_threshold,
                _ => opts.global_threshold,
            };
            let g = Gatherer::new(map, min, max, max_radius, threshold);
            let slot = match kind {
                // A contribution map renders as the global map it also is (RADIANCE).
                MapKind::Global | MapKind::Contribution => &mut maps.global,
                MapKind::PrecomputedGlobal => &mut maps.precomputed,
                MapKind::Direct => &mut maps.direct,
                _ => &mut maps.caustic,
            };
            if slot.is_some() {
                warnings.push(format!(
                    "{} {}: replaces the {} photon map given before",
                    spec.option,
                    spec.path.display(),
                    kind.name()
                ));
            }
            *slot = Some(g);
        }
        Ok((maps, warnings))
    }

    /// A global or precomputed map is loaded (its irradiance ends ambient rays).
    pub fn has_global(&self) -> bool {
        self.global.is_some() || self.precomputed.is_some()
    }

    pub fn has_caustic(&self) -> bool {
        self.caustic.is_some()
    }

    /// A volume map is loaded (media in-scattering comes from it, `render::medium`).
    pub fn has_volume(&self) -> bool {
        self.volume.is_some()
    }

    /// The volume photons' in-scattering density at `point` for a view ray along
    /// `view_dir` in a medium of eccentricity `g` (times the albedo: radiance per unit
    /// length; see `super::volume`); zero without a volume map.
    pub fn volume_inscatter(&self, point: glam::DVec3, view_dir: glam::DVec3, g: f64) -> [f64; 3] {
        self.volume
            .as_ref()
            .map_or([0.0; 3], |v| self.checked(v.inscatter(point, view_dir, g)))
    }

    /// The global irradiance (W/m^2, RGB) at `pos` on a surface facing `normal`: from the
    /// precomputed map when there is one, else from the global map; zero without either.
    pub fn global_irradiance(&self, pos: [f64; 3], normal: [f64; 3]) -> [f64; 3] {
        let g = self.precomputed.as_ref().or(self.global.as_ref());
        g.map_or([0.0; 3], |g| self.checked(g.irradiance(pos, normal)))
    }

    /// The caustic irradiance at `pos` facing `normal` (zero without a caustic map).
    pub fn caustic_irradiance(&self, pos: [f64; 3], normal: [f64; 3]) -> [f64; 3] {
        self.caustic
            .as_ref()
            .map_or([0.0; 3], |g| self.checked(g.irradiance(pos, normal)))
    }

    pub(super) fn checked(&self, r: radphoton_storage::Result<[f64; 3]>) -> [f64; 3] {
        match r {
            Ok(e) => e,
            Err(e) => {
                let mut f = self.failure.lock().unwrap_or_else(|e| e.into_inner());
                f.get_or_insert(e);
                [0.0; 3]
            }
        }
    }

    /// The first lookup error of the render, if any (the tools fail with it at the end).
    pub fn take_failure(&self) -> Option<GatherError> {
        self.failure
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .map(GatherError::Lookup)
    }

    /// Each loaded map's kind and statistics so far.
    pub fn statistics(&self) -> Vec<(&'static str, GatherStats)> {
        let mut all: Vec<_> = [&self.global, &self.precomputed, &self.caustic, &self.direct]
            .into_iter()
            .flatten()
            .map(|g| (g.kind().name(), g.stats()))
            .collect();
        all.extend(
            self.volume
                .as_ref()
                .map(|v| (MapKind::Volume.name(), v.stats())),
        );
        all
    }

    /// The `-t` lines: one per map, and one per compressed map's block cache.
    pub fn report_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        for g in self.gatherers() {
            let kind = g.kind().name();
            lines.push(g.stats().line(kind));
            if g.map().header().compression != radphoton_storage::Compression::Raw {
                let c = g.map().cache_stats();
                lines.push(format!(
                    "{kind} photon cache: {} hits, {} misses, {} blocks ({:.1} MiB) resident",
                    c.hits,
                    c.misses,
                    c.resident_blocks,
                    c.resident_bytes as f64 / (1 << 20) as f64
                ));
            }
        }
        if let Some(v) = &self.volume {
            lines.push(v.stats().line(MapKind::Volume.name()));
        }
        lines
    }

    /// The loaded gatherers (global, precomputed, caustic, direct; for tests and benchmarks).
    pub fn gatherers(&self) -> impl Iterator<Item = &Gatherer> {
        [&self.global, &self.precomputed, &self.caustic, &self.direct]
            .into_iter()
            .flatten()
    }
}
