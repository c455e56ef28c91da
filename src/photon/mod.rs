//! Photon distribution (`mkpmap`): photons traced forward from the light sources through
//! the materials' forward sampling, deposited on diffuse surfaces, and streamed into the
//! out-of-core store (`radphoton-storage`).
//!
//! * [`check`]: the material check of the photon map manual (section 3.1), before tracing.
//! * [`trace`]: one photon path, a pure function of `(seed, index)`.
//! * [`distribute`]: the passes. A prepass counts what a few emissions store, the main pass
//!   emits as many photons as each map needs to reach its target, and further passes redo a
//!   map whose count still misses its target by more than [`TARGET_TOLERANCE`].
//! * [`contribution`]: contribution maps (`-apC`): the same photon count from every source.
//! * [`port`]: photon ports (`-apo`): distant sources emitting through windows.
//! * [`precompute`]: the precomputed global map (irradiance from the nearest photons).
//! * [`receiver`]: virtual receivers (`-aps`, `-apS`): antimatter that stores photons.
//! * [`replay`]: the prepass's deposits, kept so the first storing pass need not trace
//!   its first paths again.
//!
//! ```text
//! let world = World::load(octree, &WorldOptions::default())?;
//! check::materials(&world, &requests)?;
//! let report = distribute::run(&world, &params, &requests, &mut log)?;
//! ```

pub mod check;
pub mod contribution;
pub mod distribute;
pub mod emission;
pub mod port;
pub mod precompute;
pub mod receiver;
pub mod replay;
pub mod trace;
pub mod volume;

pub use distribute::{run, DistribError, DistribParams, DistribReport, MapOutcome};
pub use trace::{Deposit, PathEnd, PathTracer};

use radphoton_storage::MapKind;
use std::path::PathBuf;

/// Stored counts must land within this fraction of their targets.
pub const TARGET_TOLERANCE: f64 = 0.10;

/// How many tracer slots there are.
pub const SLOTS: usize = 4;

/// The maps the tracer fills (a precomputed global map is built from the global slot).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    /// First hits from a source (the direct map, `-apd file n`).
    Direct = 0,
    /// Indirect diffuse hits.
    Global = 1,
    /// Diffuse hits after a specular bounce.
    Caustic = 2,
    /// Interactions inside participating media (`-apv`, [`volume`]).
    Volume = 3,
}

impl Slot {
    pub const ALL: [Slot; SLOTS] = [Slot::Direct, Slot::Global, Slot::Caustic, Slot::Volume];

    pub fn name(self) -> &'static str {
        match self {
            Slot::Direct => "direct",
            Slot::Global => "global",
            Slot::Caustic => "caustic",
            Slot::Volume => "volume",
        }
    }
}

/// Precomputed global photons (`-app file n bwidth`, `-appb file n min max`).
#[derive(Clone, Debug, PartialEq)]
pub struct PrecomputeSpec {
    /// Nearest photons for each irradiance estimate (the maximum with bias compensation).
    pub bandwidth: usize,
    /// `-appb`'s minimum bandwidth (bias compensation); None for `-app`.
    pub min_bandwidth: Option<usize>,
    /// `-apP`/`-apf`: the fraction of global photons that is precomputed and kept.
    pub fraction: f64,
    /// `-appt`: the irradiance threshold bounding the search radius (see
    /// [`precompute`]); None for no bound.
    pub threshold: Option<f64>,
}

/// One map to build: its kind, file and target photon count.
#[derive(Clone, Debug, PartialEq)]
pub struct MapRequest {
    pub kind: MapKind,
    pub path: PathBuf,
    pub target: u64,
    pub precompute: Option<PrecomputeSpec>,
}

impl MapRequest {
    /// The tracer slot that feeds this map.
    pub fn slot(&self) -> Option<Slot> {
        match self.kind {
            MapKind::Global | MapKind::PrecomputedGlobal => Some(Slot::Global),
            MapKind::Caustic => Some(Slot::Caustic),
            MapKind::Direct => Some(Slot::Direct),
            MapKind::Volume => Some(Slot::Volume),
            MapKind::Contribution => None,
        }
    }
}

#[cfg(test)]
mod tests;
