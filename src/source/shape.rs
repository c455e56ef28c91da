//! The shapes of light sources and how the direct calculation samples them.
//!
//! As RADIANCE does, a source is cut into partitions whose size is at most `-ds` times their
//! distance from the point being lit (at most [`MAX_DIVISIONS`] per dimension), and one
//! point is taken in each: its centre with `-dj 0`, jittered over `dj` of the partition
//! otherwise. Each sample carries the solid angle of its partition seen from the point, so
//! the sum over samples of `radiance * omega * brdf * cos` is the direct contribution.
//!
//! Partitions: polygons over a grid of their bounding rectangle (cells whose point falls
//! outside the polygon carry nothing; with `-dj 0` the rest are rescaled so the total area
//! is exact); discs, rings and spheres over an area-preserving square-to-disc map (spheres
//! as the cone they subtend, so the total solid angle is exact); cylinders over length and
//! angle; distant sources over their cone, cut by `-ds` as an angle.

use crate::geom::Polygon;
use crate::sampling::concentric_disc;
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

/// Most partitions per dimension (RADIANCE caps the partitions of one source similarly).
pub const MAX_DIVISIONS: usize = 8;

// One per light source: the polygon variant's size (its vertex box included) costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum SourceShape {
    Polygon {
        polygon: Polygon,
        centroid: DVec3,
        area: f64,
        /// In-plane axes and the bounding rectangle, relative to the centroid.
        u: DVec3,
        v: DVec3,
        umin: f64,
        umax: f64,
        vmin: f64,
        vmax: f64,
        /// A rectangle filling its bounding rectangle: every cell point is inside, so the
        /// samples skip the point-in-polygon test (most light panels).
        fills_box: bool,
    },
    Sphere {
        centre: DVec3,
        radius: f64,
    },
    /// A disc or ring (`ring` with inner radius).
    Ring {
        centre: DVec3,
        normal: DVec3,
        inner: f64,
        outer: f64,
    },
    /// A cylinder (outward) or tube (inward) lateral surface.
    Cylinder {
        base: DVec3,
        axis: DVec3,
        length: f64,
        radius: f64,
        inward: bool,
    },
    /// A `source`: unit direction toward it, its half angle and solid angle.
    Distant {
        direction: DVec3,
        half_angle: f64,
        solid_angle: f64,
    },
}

/// One sample of a source as seen from a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SourceSample {
    /// Unit direction from the point toward the sample.
    pub dir: DVec3,
    /// Distance to the sample point (infinite for distant sources).
    pub dist: f64,
    /// Solid angle of the partition this sample stands for.
    pub omega: f64,
}

impl SourceShape {
    pub fn polygon(polygon: Polygon) -> SourceShape {
        let vs = &polygon.vertices;
        let n = vs.len();
        let mut twice = DVec3::ZERO;
        let mut centroid = DVec3::ZERO;
        let mut weight = 0.0;
        for k in 1..n.saturating_sub(1) {
            // Fan triangles from vertex 0: area-weighted centroid.
            let c = (vs[k] - vs[0]).cross(vs[k + 1] - vs[0]);
            let a = c.dot(polygon.normal);
            twice += c;
            centroid += (vs[0] + vs[k] + vs[k + 1]) / 3.0 * a;
            weight += a;
        }
        let area = 0.5 * twice.length();
        let centroid = if weight.abs() > 0.0 {
            centroid / weight
        } else {
            vs.iter().copied().sum::<DVec3>() / n.max(1) as f64
        };
        // Axes along the longest edge, so rectangles fill their grid exactly.
        let mut u = DVec3::X;
        let mut best = -1.0;
        for k in 0..n {
            let e = vs[(k + 1) % n] - vs[k];
            if e.length_squared() > best {
                best = e.length_squared();
                u = e;
            }
        }
        let u = (u - polygon.normal * u.dot(polygon.normal)).normalize();
        let v = polygon.normal.cross(u);
        let (mut umin, mut umax, mut vmin, mut vmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in vs.iter() {
            let d = *p - centroid;
            umin = umin.min(d.dot(u));
            umax = umax.max(d.dot(u));
            vmin = vmin.min(d.dot(v));
            vmax = vmax.max(d.dot(v));
        }
        // Four vertices covering the whole box (to rounding) make a rectangle along u, v.
        let box_area = (umax - umin) * (vmax - vmin);
        let fills_box = n == 4 && box_area > 0.0 && (area - box_area).abs() <= 1e-12 * box_area;
        SourceShape::Polygon {
            polygon,
            centroid,
            area,
            u,
            v,
            umin,
            umax,
            vmin,
            vmax,
            fills_box,
        }
    }

    /// The source's centre (its direction, far away, for distant sources).
    pub fn centre(&self) -> DVec3 {
        match self {
            SourceShape::Polygon { centroid, .. } => *centroid,
            SourceShape::Sphere { centre, .. } | SourceShape::Ring { centre, .. } => *centre,
            SourceShape::Cylinder {
                base, axis, length, ..
            } => *base + *axis * (0.5 * length),
            SourceShape::Distant { direction, .. } => *direction * f64::MAX.sqrt(),
        }
    }

    /// Emitting surface area (zero for distant sources).
    pub fn area(&self) -> f64 {
        match self {
            SourceShape::Polygon { area, .. } => *area,
            SourceShape::Sphere { radius, .. } => 4.0 * PI * radius * radius,
            SourceShape::Ring { inner, outer, .. } => PI * (outer * outer - inner * inner),
            SourceShape::Cylinder { length, radius, .. } => 2.0 * PI * radius * length,
            SourceShape::Distant { .. } => 0.0,
        }
    }

    /// Appends the samples of this shape seen from `point` (see the module docs).
    pub fn samples<R: Rng + ?Sized>(
        &self,
        point: DVec3,
        ds: f64,
        jitter: f64,
        rng: &mut R,
        out: &mut Vec<SourceSample>,
    ) {
        let jitter = jitter.clamp(0.0, 1.0);
        let cell = |rng: &mut R| 0.5 + jitter * (rng.gen::<f64>() - 0.5);
        match self {
            SourceShape::Polygon {
                polygon,
                centroid,
                area,
                u,
                v,
                umin,
                umax,
                vmin,
                vmax,
                fills_box,
            } => {
                let normal = polygon.normal;
                if (point - *centroid).dot(normal) <= 0.0 {
                    return;
                }
                let d = (*centroid - point).length();
                let nu = divisions(umax - umin, d, ds);
                let nv = divisions(vmax - vmin, d, ds);
                let (cu, cv) = ((umax - umin) / nu as f64, (vmax - vmin) / nv as f64);
                let start = out.len();
                for i in 0..nu {
                    for j in 0..nv {
                        let su = umin + (i as f64 + cell(rng)) * cu;
                        let sv = vmin + (j as f64 + cell(rng)) * cv;
                        let p = *centroid + *u * su + *v * sv;
                        if !*fills_box && !polygon.contains(p) {
                            continue;
                        }
                        push_area_sample(point, p, normal, cu * cv, out);
                    }
                }
                if jitter == 0.0 {
                    // Centre sampling: rescale so the cells inside carry the whole area.
                    let inside = (out.len() - start) as f64 * cu * cv;
                    if inside > 0.0 {
                        for s in &mut out[start..] {
                            s.omega *= area / inside;
                        }
                    }
                }
            }
            SourceShape::Sphere { centre, radius } => {
                let to = *centre - point;
                let d = to.length();
                if d <= *radius {
                    return;
                }
                let axis = to / d;
                let sin_max = radius / d;
                let cos_max = (1.0 - sin_max * sin_max).max(0.0).sqrt();
                let n = divisions(2.0 * radius, d, ds);
                let omega = 2.0 * PI * (1.0 - cos_max) / (n * n) as f64;
                for i in 0..n {
                    for j in 0..n {
                        let (s, t) = (
                            (i as f64 + cell(rng)) / n as f64,
                            (j as f64 + cell(rng)) / n as f64,
                        );
                        let dir = cone_direction(axis, cos_max, s, t);
                        // Distance to the near side of the sphere along dir.
                        let b = dir.dot(to);
                        let disc = (radius * radius - (d * d - b * b)).max(0.0);
                        out.push(SourceSample {
                            dir,
                            dist: b - disc.sqrt(),
                            omega,
                        });
                    }
                }
            }
            SourceShape::Ring {
                centre,
                normal,
                inner,
                outer,
            } => {
                if (point - *centre).dot(*normal) <= 0.0 {
                    return;
                }
                let d = (*centre - point).length();
                let n = divisions(2.0 * outer, d, ds);
                let cell_area = PI * (outer * outer - inner * inner) / (n * n) as f64;
                let (e1, e2) = crate::sampling::basis(*normal);
                for i in 0..n {
                    for j in 0..n {
                        let (s, t) = (
                            (i as f64 + cell(rng)) / n as f64,
                            (j as f64 + cell(rng)) / n as f64,
                        );
                        let (x, y) = concentric_disc(s, t);
                        let rho2 = x * x + y * y;
                        let r = (inner * inner + rho2 * (outer * outer - inner * inner)).sqrt();
                        let radial = if rho2 > 0.0 {
                            (e1 * x + e2 * y) / rho2.sqrt()
                        } else {
                            e1
                        };
                        push_area_sample(point, *centre + radial * r, *normal, cell_area, out);
                    }
                }
            }
            SourceShape::Cylinder {
                base,
                axis,
                length,
                radius,
                inward,
            } => {
                let mid = *base + *axis * (0.5 * length);
                let d = (mid - point).length();
                let nl = divisions(*length, d, ds);
                let np = 2 * divisions(2.0 * radius, d, ds);
                let cell_area = 2.0 * PI * radius * length / (nl * np) as f64;
                let (e1, e2) = crate::sampling::basis(*axis);
                for i in 0..nl {
                    for j in 0..np {
                        let h = (i as f64 + cell(rng)) / nl as f64 * length;
                        let phi = 2.0 * PI * (j as f64 + cell(rng)) / np as f64;
                        let radial = e1 * phi.cos() + e2 * phi.sin();
                        let normal = if *inward { -radial } else { radial };
                        let p = *base + *axis * h + radial * *radius;
                        push_area_sample(point, p, normal, cell_area, out);
                    }
                }
            }
            SourceShape::Distant {
                direction,
                half_angle,
                solid_angle,
            } => {
                let n = divisions(2.0 * half_angle, 1.0, ds);
                let cos_max = half_angle.cos();
                let omega = solid_angle / (n * n) as f64;
                for i in 0..n {
                    for j in 0..n {
                        let (s, t) = (
                            (i as f64 + cell(rng)) / n as f64,
                            (j as f64 + cell(rng)) / n as f64,
                        );
                        out.push(SourceSample {
                            dir: cone_direction(*direction, cos_max, s, t),
                            dist: f64::INFINITY,
                            omega,
                        });
                    }
                }
            }
        }
    }
}

/// A sample of an emitting surface element at `p` (unit normal `normal`, area `area`) seen
/// from `point`; nothing when the element faces away.
fn push_area_sample(point: DVec3, p: DVec3, normal: DVec3, area: f64, out: &mut Vec<SourceSample>) {
    let to = p - point;
    let dist = to.length();
    if dist <= 0.0 {
        return;
    }
    let dir = to / dist;
    let cos_src = -dir.dot(normal);
    if cos_src <= 0.0 {
        return;
    }
    out.push(SourceSample {
        dir,
        dist,
        omega: area * cos_src / (dist * dist),
    });
}

/// Partitions along one dimension of size `size` at distance `dist` for `-ds` ratio `ds`.
pub fn divisions(size: f64, dist: f64, ds: f64) -> usize {
    let all_positive = ds > 0.0 && dist > 0.0 && size > 0.0;
    if !all_positive {
        return 1;
    }
    let q = size / (ds * dist);
    if q <= 1.0 {
        // One partition covers it (a weak ray's coarse cut): the same 1 the ceiling and
        // clamp below give, without the software `ceil` of baseline x86-64.
        return 1;
    }
    let n = q.ceil();
    if n.is_finite() {
        (n as usize).clamp(1, MAX_DIVISIONS)
    } else {
        MAX_DIVISIONS
    }
}

/// Mean of max(0, d . normal) over directions d uniform in the cone about unit `axis` with
/// cosine `cos_max`, by `n` x `n` midpoint quadrature of [`cone_direction`]'s parameters.
pub fn mean_cosine_in_cone(axis: DVec3, cos_max: f64, normal: DVec3, n: usize) -> f64 {
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let d = cone_direction(
                axis,
                cos_max,
                (i as f64 + 0.5) / n as f64,
                (j as f64 + 0.5) / n as f64,
            );
            sum += d.dot(normal).max(0.0);
        }
    }
    sum / (n * n) as f64
}

/// A direction in the cone of cosine `cos_max` about `axis`, uniform in solid angle over
/// the square `(s, t)` (the square's centre gives the axis).
pub fn cone_direction(axis: DVec3, cos_max: f64, s: f64, t: f64) -> DVec3 {
    let (x, y) = concentric_disc(s, t);
    let rho2 = x * x + y * y;
    let cos_t = 1.0 - rho2 * (1.0 - cos_max);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    if rho2 <= 0.0 {
        return axis;
    }
    let (e1, e2) = crate::sampling::basis(axis);
    let rho = rho2.sqrt();
    (axis * cos_t + (e1 * (x / rho) + e2 * (y / rho)) * sin_t).normalize()
}
