//! Photon estimates for the renderer (`rpict`/`rtrace` with photon maps): the maps a render
//! opened, density estimates over their nearest photons, bias compensation, and the
//! statistics `-t` reports. How the ambient calculation uses them is in
//! `crate::render::ambient` (and docs/gather.md).
//!
//! * [`options`]: what the command line asks for (maps, bandwidths, thresholds, cache).
//! * [`maps`]: [`PhotonMaps`], the opened maps of a render (errors, warnings, lookups).
//! * [`estimate`]: [`Gatherer`], the estimate from one map (search radius, short gathers).
//! * [`density`]: the disc density estimate over the k nearest photons.
//! * [`direct`]: direct photon maps (`mkpmap -apd`) standing in for source sampling.
//! * [`bias`]: bias compensation (`-apgb`, `-apcb`, `-ap file min max`, `mkpmap -appb`):
//!   the bandwidth chosen per estimate between a minimum and a maximum.
//! * [`volume`]: the volume density estimate (in-scattering from `-apv` volume photons).
//! * [`stats`]: per-thread counters of photons per estimate, merged for `-t`.
//!
//! ```text
//! let (maps, warnings) = PhotonMaps::open(&params.photon, params.photon_max_radius, Some(octree))?;
//! let tracer = Tracer::new(world, params).with_photon_maps(Arc::new(maps));
//! ```

pub mod bias;
pub mod density;
pub mod direct;
pub mod estimate;
pub mod maps;
pub mod options;
pub mod stats;
pub mod volume;

pub use estimate::Gatherer;
pub use maps::{GatherError, PhotonMaps};
pub use options::{CacheBudget, MapRole, MapSpec, PhotonOptions};
pub use stats::GatherStats;

#[cfg(test)]
mod tests;
