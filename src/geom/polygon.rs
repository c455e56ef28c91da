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
    /// Largest distance of a vertex from the mean plane (0 up to rounding for planar ones).
    deviation: f64,
    /// Set when the projection is an axis-aligned rectangle (most walls, floors, windows).
    rect: Option<Rect>,
}

/// An axis-aligned rectangle in a polygon's projection: `[u0, u1] x [v0, v1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    u0: f64,
    u1: f64,
    v0: f64,
    v1: f64,
}

impl Rect {
    /// The rectangle that the four projected points outline, if they do: each edge runs
    /// along one axis, and the edges alternate between the axes.
    fn of(points: [(f64, f64); 4]) -> Option<Rect> {
        let mut along_u = [false; 4];
        for i in 0..4 {
            let (a, b) = (points[i], points[(i + 1) % 4]);
            match (a.0 == b.0, a.1 == b.1) {
                (false, true) => along_u[i] = true,
                (true, false) => {}
                _ => return None,
            }
        }
        if along_u[0] == along_u[1] || along_u[1] == along_u[2] || along_u[2] == along_u[3] {
            return None;
        }
        let (us, vs) = (points.map(|p| p.0), points.map(|p| p.1));
        let fold =
            |xs: [f64; 4], f: fn(f64, f64) -> f64| xs[1..].iter().fold(xs[0], |m, &x| f(m, x));
        let r = Rect {
            u0: fold(us, f64::min),
            u1: fold(us, f64::max),
            v0: fold(vs, f64::min),
            v1: fold(vs, f64::max),
        };
        let finite = [r.u0, r.u1, r.v0, r.v1].iter().all(|x| x.is_finite());
        finite.then_some(r)
    }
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
        let deviation = vertices
            .iter()
            .map(|v| (normal.dot(*v) - offset).abs())
            .fold(0.0, f64::max);
        if bad_vertex {
            warn.push("non-planar vertex");
        }
        let axis = super::largest_axis(normal);
        let rect = match *vertices {
            [a, b, c, d] => Rect::of([a, b, c, d].map(|v| project_dropping(axis, v))),
            _ => None,
        };
        Ok(Polygon {
            vertices,
            normal,
            offset,
            axis,
            extent,
            lo: bounds.min,
            hi: bounds.max,
            deviation,
            rect,
        })
    }

    /// The polygon's box as the scene's bounds report it: the vertex box padded by the
    /// planarity tolerance (the size the scene's offsets and caches were tuned with), grown
    /// to [`Polygon::cull_bounds`] if a polygon far from planar needs more.
    pub fn bounds(&self) -> Aabb {
        let b = Aabb::from_points(self.vertices.iter().copied());
        b.padded(self.extent * PLANARITY_TOLERANCE + b.magnitude() * 1e-14)
            .union(self.cull_bounds())
    }

    /// The tightest box around every point [`Polygon::intersect`] can report (hits are on
    /// the mean plane, inside the outline or within the edge tolerance of it), for culling:
    /// a ray leaving a planar wall then misses the wall's own box.
    pub fn cull_bounds(&self) -> Aabb {
        let b = Aabb {
            min: self.lo,
            max: self.hi,
        };
        // Points of the mean plane over the outline are within `deviation / |normal[axis]|`
        // (at most sqrt(3) deviation) of the vertex box; boundary hits within the edge
        // tolerance (`on_boundary`'s, doubled); the rest covers rounding.
        let mag = b.magnitude();
        b.padded(
            2.0 * self.deviation
                + 4.0 * EDGE_TOLERANCE * self.extent.max(mag)
                + (mag + self.extent) * 1e-14,
        )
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
        if let Some(r) = &self.rect {
            // Strictly inside or outside the rectangle, the crossing test's answer is known
            // (its products with an axis-aligned edge are exact); on the edges it decides.
            let (x, y) = project_dropping(self.axis, p);
            if x > r.u0 && x < r.u1 && y > r.v0 && y < r.v1 {
                return true;
            }
            if x < r.u0 || x > r.u1 || y < r.v0 || y > r.v1 {
                return false;
            }
        }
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

/// The 2-D coordinates [`Polygon::contains`] works in: `axis` dropped, the others in cyclic order.
#[inline(always)]
fn project_dropping(axis: usize, v: DVec3) -> (f64, f64) {
    match axis {
        0 => (v.y, v.z),
        1 => (v.z, v.x),
        _ => (v.x, v.y),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn polygon(points: &[[f64; 3]]) -> Polygon {
        let v = points.iter().map(|&p| DVec3::from(p)).collect();
        Polygon::new(Vertices::new(v), &mut Warnings::default()).expect("valid polygon")
    }

    #[test]
    fn rectangles_are_recognised_in_their_projection() {
        let floor = polygon(&[[0., 0., 0.], [2., 0., 0.], [2., 3., 0.], [0., 3., 0.]]);
        assert!(floor.rect.is_some());
        // A sloped roof: its projection along the normal's largest axis is a rectangle.
        let roof = polygon(&[[0., 0., 0.], [2., 0., 0.], [2., 3., 1.], [0., 3., 1.]]);
        assert!(roof.rect.is_some());
        let diamond = polygon(&[[1., 0., 0.], [2., 1., 0.], [1., 2., 0.], [0., 1., 0.]]);
        assert!(diamond.rect.is_none());
        let triangle = polygon(&[[0., 0., 0.], [2., 0., 0.], [0., 3., 0.]]);
        assert!(triangle.rect.is_none());
        // Four vertices with two on one side: a triangle with a vertex mid-edge.
        let degenerate = polygon(&[[0., 0., 0.], [1., 0., 0.], [2., 0., 0.], [0., 3., 0.]]);
        assert!(degenerate.rect.is_none());
    }

    #[test]
    fn rectangle_fast_path_answers_as_the_crossing_test_everywhere() {
        // Points on a grid that includes the edges and vertices exactly, and both sides.
        for p in [
            polygon(&[[0., 0., 0.], [2., 0., 0.], [2., 3., 0.], [0., 3., 0.]]),
            polygon(&[[0., 3., 0.], [2., 3., 0.], [2., 0., 0.], [0., 0., 0.]]),
            polygon(&[[0., 0., 0.], [0., 0., 2.], [0., 3., 2.], [0., 3., 0.]]),
            polygon(&[[0., 0., 0.], [2., 0., 0.], [2., 3., 1.], [0., 3., 1.]]),
        ] {
            let mut general = p.clone();
            general.rect = None;
            let coords = [-0.5, 0.0, 1e-300, 0.7, 1.0, 2.0 - 1e-15, 2.0, 2.5, 3.0, 3.5];
            for &a in &coords {
                for &b in &coords {
                    for &c in &[0.0, 0.5, 1.0] {
                        let q = DVec3::new(a, b, c);
                        let qs = [q, DVec3::new(c, a, b), DVec3::new(b, c, a)];
                        for q in qs {
                            assert_eq!(p.contains(q), general.contains(q), "{q} in {p:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn every_reported_hit_lies_in_the_cull_box() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let shapes = [
            // Planar, axis-aligned: the cull box is the vertex box plus rounding.
            polygon(&[[0., 0., 0.], [5.5, 0., 0.], [5.5, 5.5, 0.], [0., 5.5, 0.]]),
            // Far from planar (warned about, still hit on the mean plane).
            polygon(&[[0., 0., 0.], [1., 0., 0.4], [1., 1., 0.], [0., 1., 0.3]]),
            // Small and far from the origin.
            polygon(&[
                [1e3, 1e3, 1e3],
                [1e3 + 1e-3, 1e3, 1e3],
                [1e3, 1e3 + 1e-3, 1e3],
            ]),
        ];
        for p in &shapes {
            let cull = p.cull_bounds();
            assert!(
                cull.union(p.bounds()) == p.bounds(),
                "bounds contain the cull box"
            );
            let (lo, hi) = (p.lo, p.hi);
            let mut hits = 0;
            for _ in 0..4000 {
                let target = lo + (hi - lo) * DVec3::new(rng.gen(), rng.gen(), rng.gen());
                let target = target + (hi - lo) * 0.1 * DVec3::new(rng.gen(), rng.gen(), 0.0);
                let from = target
                    + p.normal * (1.0 + p.extent)
                    + DVec3::new(rng.gen(), rng.gen(), rng.gen()) * p.extent;
                let ray = Ray::new(from, target - from);
                if let Some(t) = p.intersect(&ray, f64::INFINITY) {
                    hits += 1;
                    let q = ray.at(t);
                    assert!(
                        q.cmpge(cull.min).all() && q.cmple(cull.max).all(),
                        "hit {q} outside {cull:?}"
                    );
                }
            }
            assert!(hits > 100, "{hits} hits");
        }
    }
}
