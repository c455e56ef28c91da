//! `polygon`: any number of vertices, convex or not, holes by seams. As in RADIANCE, the
//! polygon is a plane (normal from the vertex order by the right-hand rule, offset averaged
//! over the vertices) and a crossing-number test in the projection that drops the normal's
//! largest axis.

use super::{Ray, ShapeSetupError, SurfacePoint, Warnings};
use crate::accel::Aabb;
use glam::DVec3;

/// A polygon's vertices: up to four stored inline (triangles and quads, nearly every polygon
/// of real scenes, then need no second memory access), more on the heap.
#[derive(Clone, Debug, PartialEq)]
pub enum Vertices {
    Inline { points: [DVec3; 4], len: u8 },
    Heap(Box<[DVec3]>),
}

impl Vertices {
    pub fn new(points: Vec<DVec3>) -> Vertices {
        if points.len() <= 4 {
            let mut inline = [DVec3::ZERO; 4];
            inline[..points.len()].copy_from_slice(&points);
            Vertices::Inline {
                points: inline,
                len: points.len() as u8,
            }
        } else {
            Vertices::Heap(points.into_boxed_slice())
        }
    }
}

impl std::ops::Deref for Vertices {
    type Target = [DVec3];
    #[inline(always)]
    fn deref(&self) -> &[DVec3] {
        match self {
            Vertices::Inline { points, len } => &points[..*len as usize],
            Vertices::Heap(v) => v,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    pub vertices: Vertices,
    /// Unit normal: counter-clockwise vertex order seen from the front.
    pub normal: DVec3,
    /// Plane offset: `dot(normal, p)` for points on the plane.
    pub offset: f64,
    /// The axis dropped for the 2D inside test.
    axis: usize,
    extent: f64,
    /// The vertices' bounds: a plane hit outside them (most misses) skips the edge loops.
    lo: DVec3,
    hi: DVec3,
}

/// Relative non-planarity above which RADIANCE warns (it uses an absolute 1e-4; relative to
/// the polygon's size keeps the warning meaningful at every scale, and equal at unit size).
const PLANARITY_TOLERANCE: f64 = 1e-4;

/// Distance from an edge, relative to the polygon's size, within which a point counts as on it.
const EDGE_TOLERANCE: f64 = 1e-12;

impl Polygon {
    pub fn from_args(reals: &[f64], warn: &mut Warnings) -> Result<Polygon, ShapeSetupError> {
        if reals.len() < 9 || !reals.len().is_multiple_of(3) {
            return Err(ShapeSetupError::ArgCount {
                expected: "a multiple of 3 real arguments, at least 9",
                got: reals.len(),
            });
        }
        let vertices: Vec<DVec3> = reals
            .chunks_exact(3)
            .map(|v| DVec3::new(v[0], v[1], v[2]))
            .collect();
        Polygon::new(Vertices::new(vertices), warn)
    }

    pub fn new(vertices: Vertices, warn: &mut Warnings) -> Result<Polygon, ShapeSetupError> {
        let v0 = vertices[0];
        // Sum of the fan's cross products: twice the vector area, exact for any simple polygon.
        let mut area_vec = DVec3::ZERO;
        for w in vertices[1..].windows(2) {
            area_vec += (w[0] - v0).cross(w[1] - v0);
        }
        let bounds = Aabb::from_points(vertices.iter().copied());
        let extent = bounds.diagonal().max_element();
        let twice_area = area_vec.length();
        if twice_area.is_nan() || twice_area <= extent * extent * 1e-24 {
            warn.push("zero area");
            return Err(ShapeSetupError::Degenerate("zero area"));
        }
        let normal = area_vec / twice_area;
        let mut offset = 0.0;
        let mut bad_vertex = false;
        for (i, v) in vertices.iter().enumerate() {
            let d = normal.dot(*v);
            if i > 0 && (d - offset / i as f64).abs() > PLANARITY_TOLERANCE * extent {
                bad_vertex = true;
            }
            offset += d;
        }
        offset /= vertices.len() as f64;
        if bad_vertex {
            warn.push("non-planar vertex");
        }
        let a = normal.abs();
        let axis = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        Ok(Polygon {
            vertices,
            normal,
            offset,
            axis,
            extent,
            lo: bounds.min,
            hi: bounds.max,
        })
    }

    pub fn bounds(&self) -> Aabb {
        let b = Aabb::from_points(self.vertices.iter().copied());
        // Non-planar polygons are hit on their mean plane, which can leave the vertex box.
        b.padded(self.extent * PLANARITY_TOLERANCE + b.magnitude() * 1e-14)
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<f64> {
        let denom = self.normal.dot(ray.dir);
        if denom == 0.0 {
            return None;
        }
        let t = (self.offset - self.normal.dot(ray.origin)) / denom;
        if !(t > ray.t_min && t < t_max) {
            return None;
        }
        let p = ray.at(t);
        (self.contains(p) || self.on_boundary(p)).then_some(t)
    }

    /// True if `p` lies within rounding distance of an edge. RADIANCE's half-open crossing
    /// test is exact only within one projection: two faces of a box meeting at an edge use
    /// different projections, and a ray aimed at the edge could miss both. Counting the
    /// boundary (to 1e-12 of the polygon's size or position, far above f64 rounding of the hit
    /// point, far below any visible feature) closes such seams.
    fn on_boundary(&self, p: DVec3) -> bool {
        let tol = EDGE_TOLERANCE * self.extent.max(p.abs().max_element());
        // Every edge lies in the vertex box: a point farther than the tolerance from it (by
        // a factor of 2, far beyond the rounding of the distances below) is on none.
        let margin = DVec3::splat(2.0 * tol);
        if p.cmplt(self.lo - margin).any() || p.cmpgt(self.hi + margin).any() {
            return false;
        }
        let tol2 = tol * tol;
        let mut prev = self.vertices[self.vertices.len() - 1];
        for &cur in self.vertices.iter() {
            let e = cur - prev;
            let len2 = e.length_squared();
            let s = if len2 > 0.0 {
                ((p - prev).dot(e) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            if (p - prev - e * s).length_squared() <= tol2 {
                return true;
            }
            prev = cur;
        }
        false
    }

    /// Crossing-number test of a point on the plane: edges are half-open (a vertex or edge
    /// on the test line counts on one side only), so polygons sharing an edge in the same
    /// projection never both miss a point on it.
    pub fn contains(&self, p: DVec3) -> bool {
        // The projection drops `axis`: x is axis + 1, y is axis + 2 (mod 3). One loop per
        // projection, so the coordinates are read by field rather than by a runtime index.
        match self.axis {
            0 => self.crossings(p, |v| (v.y, v.z)),
            1 => self.crossings(p, |v| (v.z, v.x)),
            _ => self.crossings(p, |v| (v.x, v.y)),
        }
    }

    #[inline(always)]
    fn crossings(&self, p: DVec3, project: impl Fn(DVec3) -> (f64, f64)) -> bool {
        let (x, y) = project(p);
        // Above or below every vertex no edge straddles y (the same comparisons as below).
        if y > project(self.hi).1 || y < project(self.lo).1 {
            return false;
        }
        let mut inside = false;
        let (mut x0, mut y0) = project(self.vertices[self.vertices.len() - 1]);
        for &cur in self.vertices.iter() {
            let (x1, y1) = project(cur);
            if (y0 > y) != (y1 > y) {
                // x of the edge at height y, compared without dividing.
                let lhs = (x1 - x0) * (y - y0);
                let rhs = (x - x0) * (y1 - y0);
                let crosses = if y1 > y0 { lhs > rhs } else { lhs < rhs };
                if crosses {
                    inside = !inside;
                }
            }
            (x0, y0) = (x1, y1);
        }
        inside
    }

    pub fn surface(&self, ray: &Ray, t: f64) -> SurfacePoint {
        let p = ray.at(t);
        SurfacePoint {
            // Back onto the plane, so the offset of spawned rays is measured from it.
            point: p - self.normal * (self.normal.dot(p) - self.offset),
            normal: self.normal,
            extent: self.extent,
        }
    }
}
