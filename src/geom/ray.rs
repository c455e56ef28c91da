//! Rays, and the scale-relative epsilons that keep secondary rays off their own surface.

use glam::DVec3;

/// A ray with a unit direction. Hits count for `t > t_min` (and below the caller's `t_max`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    /// Unit length: distances along the ray are world distances, as in RADIANCE.
    pub dir: DVec3,
    /// Hits at or before this distance are ignored. Rays spawned by [`crate::geom::Hit::spawn_ray`]
    /// already start off the surface and use 0.
    pub t_min: f64,
}

impl Ray {
    /// A ray from `origin` along `dir` (normalised here).
    pub fn new(origin: DVec3, dir: DVec3) -> Ray {
        Ray {
            origin,
            dir: dir.normalize(),
            t_min: 0.0,
        }
    }

    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }
}

/// Relative size of the offset that moves a spawned ray's origin off its surface, as a
/// fraction of the magnitude of the hit point (or of the surface's own size, if larger).
///
/// Why this value: every hit point is recomputed (re-projected onto its surface) in f64, so its
/// error is a few ulps of its magnitude (~1e-15 relative), growing with each instance/mesh
/// transform (a handful of matrix products). 1e-9 leaves a margin of a million over that, and
/// stays far below any feature a scene can usefully hold at that scale.
pub const OFFSET_RELATIVE: f64 = 1e-9;

/// The offset distance for a hit point `p` on a surface of size `extent`.
#[inline]
pub fn offset_distance(p: DVec3, extent: f64) -> f64 {
    // Plain comparisons: `f64::max`'s NaN rules cost a dozen instructions on every
    // spawned ray, and a NaN point gives a NaN origin whichever maximum is taken.
    let larger = |a: f64, b: f64| if b > a { b } else { a };
    OFFSET_RELATIVE * larger(larger(larger(p.x.abs(), p.y.abs()), p.z.abs()), extent)
}
