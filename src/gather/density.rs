//! The disc density estimate: the irradiance at a point from the photons nearest to it.
//!
//! With the k nearest photons found, the k-th one fixes the radius r of the disc. Summing
//! only the k-1 photons strictly inside it gives an estimate without the radius bias of
//! the textbook `sum(k) / (pi r^2)`: for photons of a uniform density the disc area
//! `pi r_k^2` times the density is Gamma(k, 1) distributed, and `E[1 / Gamma(k,1)] =
//! 1 / (k - 1)`, so `(k - 1) / (pi r_k^2)` is unbiased where `k / (pi r_k^2)` is high by
//! `k / (k - 1)`.

use radphoton_storage::Neighbour;

/// Irradiance (flux per area, RGB) from `found` (nearest first): the flux of all but the
/// farthest photon over the disc reaching the farthest. Zero with fewer than two photons or
/// a zero radius (all photons on one point: no density can be told).
pub fn disc_irradiance(found: &[Neighbour]) -> [f64; 3] {
    let Some(last) = found.last() else {
        return [0.0; 3];
    };
    if found.len() < 2 || last.dist2 <= 0.0 {
        return [0.0; 3];
    }
    let mut sum = [0.0f64; 3];
    for n in &found[..found.len() - 1] {
        for (s, f) in sum.iter_mut().zip(n.photon.flux) {
            *s += f as f64;
        }
    }
    let area = std::f64::consts::PI * last.dist2;
    sum.map(|s| s / area)
}
