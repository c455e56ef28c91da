//! Bias compensation: the bandwidth (number of nearest photons) of each density estimate
//! chosen between a minimum and a maximum, so that estimates stay sharp where the
//! illumination changes (caustic edges) and smooth where it does not.
//!
//! Not yet implemented: the maximum bandwidth is used (placeholder for the binary search
//! of the photon map manual, section 5.3).

use super::density::disc_irradiance;
use radphoton_storage::Neighbour;

/// The outcome of one bias-compensated estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasEstimate {
    /// Irradiance (flux per area, RGB).
    pub irradiance: [f64; 3],
    /// Photons the chosen bandwidth used.
    pub photons: usize,
}

/// The estimate from `found` (nearest first, already filtered, at most `max` photons) with a
/// bandwidth between `min` and `max` photons.
pub fn compensate(found: &[Neighbour], min: usize, max: usize) -> BiasEstimate {
    let _ = min;
    let n = found.len().min(max.max(1));
    BiasEstimate {
        irradiance: disc_irradiance(&found[..n]),
        photons: n,
    }
}
