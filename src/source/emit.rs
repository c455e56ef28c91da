//! The photon tracer's view of a light source: its total emitted flux, and emission rays
//! drawn so that the mean of their flux is that total.
//!
//! Local sources emit from a uniform point of their surface, cosine-weighted about the
//! surface normal (spotlights: uniformly inside the cone, weighted by the cosine). Distant
//! sources emit from a disc just outside the scene's bounding sphere, facing the source,
//! toward the scene: their flux is what crosses that disc. (mkpmap's photons come from
//! `photon::emission`, which partitions sources and follows their patterns.)

use super::shape::{cone_direction, mean_cosine_in_cone, SourceShape};
use super::LightSource;
use crate::accel::Aabb;
use crate::material::Rgb;
use crate::sampling::concentric_disc;
use glam::DVec3;
use std::f64::consts::PI;

/// One emitted photon ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emission {
    pub origin: DVec3,
    /// Unit direction of travel.
    pub dir: DVec3,
    /// Flux this sample stands for: its mean over many samples is [`LightSource::flux`].
    pub flux: Rgb,
}

/// Each source's share of the total emitted flux (channel means), in source order: the
/// probabilities with which a photon tracer picks the source that emits the next photon.
/// All zero when nothing emits.
pub fn emission_shares(sources: &[LightSource], bounds: &Aabb) -> Vec<f64> {
    let fluxes: Vec<f64> = sources
        .iter()
        .map(|s| s.flux(bounds).avg().max(0.0))
        .collect();
    let total: f64 = fluxes.iter().sum();
    if total > 0.0 {
        fluxes.into_iter().map(|f| f / total).collect()
    } else {
        vec![0.0; fluxes.len()]
    }
}

/// Quadrature size per dimension for a spotlight's cone integral.
const CONE_QUADRATURE: usize = 64;

impl LightSource {
    /// Total flux in watts per channel. `bounds` sizes distant sources' emitting disc.
    pub fn flux(&self, bounds: &Aabb) -> Rgb {
        self.emitter.radiance * self.flux_factor(bounds)
    }

    /// Flux divided by radiance: area times the projected solid angle of emission.
    fn flux_factor(&self, bounds: &Aabb) -> f64 {
        match &self.shape {
            SourceShape::Distant { solid_angle, .. } => {
                let (_, r) = bounding_sphere(bounds);
                solid_angle * PI * r * r
            }
            shape => {
                let area = shape.area();
                match self.emitter.spot() {
                    None => area * PI,
                    // The cone's projected solid angle about the normal at a sample point
                    // (flat shapes: one normal; curved: the average is approximated by it).
                    Some(spot) => area * spot.solid_angle * self.spot_mean_cosine,
                }
            }
        }
    }

    /// An emission ray from four uniform numbers in [0, 1).
    pub fn sample_emission(&self, u: [f64; 4], bounds: &Aabb) -> Emission {
        let flux = self.flux(bounds);
        match &self.shape {
            SourceShape::Distant {
                direction,
                half_angle,
                ..
            } => {
                let (centre, r) = bounding_sphere(bounds);
                let incoming = -cone_direction(*direction, half_angle.cos(), u[2], u[3]);
                let (e1, e2) = crate::sampling::basis(*direction);
                let (x, y) = concentric_disc(u[0], u[1]);
                let origin = centre + *direction * (2.0 * r) + (e1 * x + e2 * y) * r;
                Emission {
                    origin,
                    dir: incoming,
                    flux,
                }
            }
            shape => {
                let (origin, normal) = surface_point(shape, u[0], u[1]);
                match self.emitter.spot() {
                    None => Emission {
                        origin,
                        dir: crate::sampling::cosine_hemisphere(normal, u[2], u[3]),
                        flux,
                    },
                    Some(spot) => {
                        let cos_max = 1.0 - spot.solid_angle / (2.0 * PI);
                        let dir = cone_direction(spot.aim, cos_max, u[2], u[3]);
                        // Uniform in the cone: weight by this direction's cosine over the
                        // mean the flux was computed with.
                        let mean = self.spot_mean_cosine;
                        let w = if mean > 0.0 {
                            dir.dot(normal).max(0.0) / mean
                        } else {
                            0.0
                        };
                        Emission {
                            origin,
                            dir,
                            flux: flux * w,
                        }
                    }
                }
            }
        }
    }
}

fn bounding_sphere(b: &Aabb) -> (DVec3, f64) {
    let (lo, hi) = (b.min, b.max);
    if !(lo.is_finite() && hi.is_finite()) || lo.cmpgt(hi).any() {
        return (DVec3::ZERO, 1.0);
    }
    ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-6))
}

/// A point uniform over the emitting surface, and the outward (emitting) normal there:
/// the partition parametrisation ([`super::partition::surface_point`]), with polygons'
/// points outside the polygon rejected, driven by a hash of `(s, t)` so the result stays a
/// function of the given numbers.
fn surface_point(shape: &SourceShape, s: f64, t: f64) -> (DVec3, DVec3) {
    let SourceShape::Polygon {
        polygon, centroid, ..
    } = shape
    else {
        return super::partition::surface_point(shape, s, t);
    };
    let (mut a, mut b) = (s, t);
    for k in 0..64u64 {
        let (p, n) = super::partition::surface_point(shape, a, b);
        if polygon.contains(p) {
            return (p, n);
        }
        let h = crate::sampling::mix64(a.to_bits() ^ b.to_bits().rotate_left(17) ^ k);
        a = (h >> 11) as f64 / (1u64 << 53) as f64;
        b = (crate::sampling::mix64(h) >> 11) as f64 / (1u64 << 53) as f64;
    }
    (*centroid, polygon.normal)
}

/// Mean of max(0, cos(normal, d)) over directions d uniform in a spotlight's cone about
/// `aim` of solid angle `solid_angle`, by midpoint quadrature. Curved shapes (spheres,
/// cylinders) have some part facing every direction of the cone: their `normal` is `aim`.
pub(crate) fn spot_mean_cosine(shape: &SourceShape, aim: DVec3, solid_angle: f64) -> f64 {
    let cos_max = 1.0 - solid_angle / (2.0 * PI);
    let normal = match shape {
        SourceShape::Polygon { polygon, .. } => polygon.normal,
        SourceShape::Ring { normal, .. } => *normal,
        _ => aim,
    };
    mean_cosine_in_cone(aim, cos_max, normal, CONE_QUADRATURE)
}
