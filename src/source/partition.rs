//! Emission partitions (`mkpmap -ds`): an emitting surface cut into cells of at most `ds`
//! times the scene cube's size per dimension, as RADIANCE's `photonPartition` does, so that
//! photon emission is stratified over the surface and a modified source (or a partly
//! occluded port) gets its own emission distribution per cell.
//!
//! Every shape has an area-preserving parametrisation over the unit square
//! ([`surface_point`]): a cell is a rectangle of that square, and a point uniform in the
//! rectangle is uniform over the cell's area. Polygons are parametrised over their bounding
//! rectangle; a cell's area is the part of its rectangle inside the polygon (estimated on a
//! grid, then all cells rescaled to the exact polygon area) and its points are found by
//! rejection.

use super::shape::SourceShape;
use crate::sampling::mix64;
use glam::DVec3;
use std::f64::consts::PI;

/// Most partitions per dimension of one surface (RADIANCE caps its partition tree too).
pub const MAX_CELLS_PER_DIM: usize = 64;
/// Grid per dimension that estimates how much of a polygon cell lies inside the polygon.
const COVERAGE_GRID: usize = 8;
/// Rejection attempts for a point inside a polygon cell.
const REJECTION_TRIES: u64 = 64;

/// One partition: a rectangle of the shape's parameter square and its area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub s0: f64,
    pub s1: f64,
    pub t0: f64,
    pub t1: f64,
    /// Surface area of the cell (m^2).
    pub area: f64,
}

impl Cell {
    /// A point of the cell (uniform over its area for uniform `a`, `b`), and the emitting
    /// normal there.
    pub fn point(&self, shape: &SourceShape, a: f64, b: f64) -> (DVec3, DVec3) {
        let (mut x, mut y) = (a, b);
        let polygon = match shape {
            SourceShape::Polygon { polygon, .. } => Some(polygon),
            _ => None,
        };
        for k in 0..REJECTION_TRIES {
            let s = self.s0 + x * (self.s1 - self.s0);
            let t = self.t0 + y * (self.t1 - self.t0);
            let (p, n) = surface_point(shape, s, t);
            match polygon {
                Some(poly) if !poly.contains(p) => {
                    // Next candidate from a hash of the last, so the point stays a function
                    // of (a, b).
                    let h = mix64(x.to_bits() ^ y.to_bits().rotate_left(17) ^ k);
                    x = unit(h);
                    y = unit(mix64(h));
                }
                _ => return (p, n),
            }
        }
        surface_point(shape, 0.5 * (self.s0 + self.s1), 0.5 * (self.t0 + self.t1))
    }

    /// The cell's centre point (inside the polygon when the centre of its rectangle is not,
    /// if any grid point is) and the normal there.
    pub fn centre(&self, shape: &SourceShape) -> (DVec3, DVec3) {
        self.point(shape, 0.5, 0.5)
    }

    /// Whether [`Cell::point`] must test its candidates against the polygon: false for
    /// curved shapes and for a polygon cell that lies wholly inside the polygon, farther
    /// from every edge than rounding could matter (then its first candidate always passes).
    pub fn needs_inside_test(&self, shape: &SourceShape) -> bool {
        match shape {
            SourceShape::Polygon { polygon, .. } => !self.clear_of_edges(shape, polygon),
            _ => false,
        }
    }

    /// [`Cell::point`] for a cell whose [`Cell::needs_inside_test`] is false: the same point,
    /// without the inside test.
    #[inline]
    pub fn point_untested(&self, shape: &SourceShape, a: f64, b: f64) -> (DVec3, DVec3) {
        let s = self.s0 + a * (self.s1 - self.s0);
        let t = self.t0 + b * (self.t1 - self.t0);
        surface_point(shape, s, t)
    }

    /// The cell's centre is inside `polygon` and the cell's parallelogram, in the projection
    /// the polygon's inside test uses, is separated from every edge by more than a margin
    /// far above rounding, so the test gives the same answer everywhere in the cell.
    fn clear_of_edges(&self, shape: &SourceShape, polygon: &crate::geom::Polygon) -> bool {
        let mid = surface_point(shape, 0.5 * (self.s0 + self.s1), 0.5 * (self.t0 + self.t1)).0;
        if !polygon.contains(mid) {
            return false;
        }
        let project = inside_test_projection(polygon.normal);
        let corners = [
            (self.s0, self.t0),
            (self.s1, self.t0),
            (self.s1, self.t1),
            (self.s0, self.t1),
        ]
        .map(|(s, t)| project(surface_point(shape, s, t).0));
        let vertices: Vec<[f64; 2]> = polygon.vertices.iter().map(|&v| project(v)).collect();
        let scale = vertices
            .iter()
            .chain(corners.iter())
            .flat_map(|p| p.iter())
            .fold(0.0f64, |m, c| m.max(c.abs()));
        // Rounding in the inside test and in the cell's points is ~1e-16 of the coordinates.
        let margin = 1e-7 * scale.max(f64::MIN_POSITIVE);
        let n = vertices.len();
        (0..n).all(|k| {
            let edge = [vertices[k], vertices[(k + 1) % n]];
            separated(&corners, &edge, margin)
        })
    }
}

/// The 2D projection `Polygon::contains` uses: drop the normal's largest axis (ties as it
/// breaks them), keep the next two in cyclic order.
fn inside_test_projection(normal: DVec3) -> impl Fn(DVec3) -> [f64; 2] {
    let axis = crate::geom::largest_axis(normal);
    move |p: DVec3| [p[(axis + 1) % 3], p[(axis + 2) % 3]]
}

/// Whether the convex quadrilateral `quad` and the segment `edge` are apart by more than
/// `margin` along one of the separating-axis candidates (the quadrilateral's edge normals
/// and the segment's normal). Conservative: `false` may still mean apart.
fn separated(quad: &[[f64; 2]; 4], edge: &[[f64; 2]; 2], margin: f64) -> bool {
    let mut axes: Vec<[f64; 2]> = (0..4)
        .map(|k| {
            let (p, q) = (quad[k], quad[(k + 1) % 4]);
            [q[1] - p[1], p[0] - q[0]]
        })
        .collect();
    axes.push([edge[1][1] - edge[0][1], edge[0][0] - edge[1][0]]);
    axes.iter().any(|&[x, y]| {
        let len = (x * x + y * y).sqrt();
        if len.is_nan() || len <= 0.0 {
            return false;
        }
        let along = |p: &[f64; 2]| (p[0] * x + p[1] * y) / len;
        let (qmin, qmax) = quad
            .iter()
            .map(along)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let (emin, emax) = edge
            .iter()
            .map(along)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        emin > qmax + margin || qmin > emax + margin
    })
}

fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Cuts `shape` into cells no larger than `size` per dimension (at most
/// [`MAX_CELLS_PER_DIM`] per dimension; one cell when `size` is not positive). Distant
/// sources have no surface: no cells.
pub fn partition(shape: &SourceShape, size: f64) -> Vec<Cell> {
    let count = |extent: f64| -> usize {
        if !(size > 0.0 && extent > 0.0) {
            return 1;
        }
        let n = (extent / size).ceil();
        if n.is_finite() {
            (n as usize).clamp(1, MAX_CELLS_PER_DIM)
        } else {
            MAX_CELLS_PER_DIM
        }
    };
    let (ns, nt) = match shape {
        SourceShape::Polygon {
            umin,
            umax,
            vmin,
            vmax,
            ..
        } => (count(umax - umin), count(vmax - vmin)),
        SourceShape::Sphere { radius, .. } => (count(PI * radius), count(2.0 * PI * radius)),
        SourceShape::Ring { inner, outer, .. } => (count(outer - inner), count(2.0 * PI * outer)),
        SourceShape::Cylinder { length, radius, .. } => (count(*length), count(2.0 * PI * radius)),
        SourceShape::Distant { .. } => return Vec::new(),
    };
    let total = shape.area();
    let mut cells = Vec::with_capacity(ns * nt);
    for i in 0..ns {
        for j in 0..nt {
            let cell = Cell {
                s0: i as f64 / ns as f64,
                s1: (i + 1) as f64 / ns as f64,
                t0: j as f64 / nt as f64,
                t1: (j + 1) as f64 / nt as f64,
                area: total / (ns * nt) as f64,
            };
            cells.push(cell);
        }
    }
    if let SourceShape::Polygon {
        polygon,
        umin,
        umax,
        vmin,
        vmax,
        ..
    } = shape
    {
        // The parameter square covers the bounding rectangle: keep the part inside.
        let rect = (umax - umin) * (vmax - vmin);
        let g = COVERAGE_GRID;
        for c in &mut cells {
            let mut inside = 0;
            for a in 0..g {
                for b in 0..g {
                    let s = c.s0 + (a as f64 + 0.5) / g as f64 * (c.s1 - c.s0);
                    let t = c.t0 + (b as f64 + 0.5) / g as f64 * (c.t1 - c.t0);
                    if polygon.contains(surface_point(shape, s, t).0) {
                        inside += 1;
                    }
                }
            }
            c.area = rect / (ns * nt) as f64 * inside as f64 / (g * g) as f64;
        }
        cells.retain(|c| c.area > 0.0);
        let sum: f64 = cells.iter().map(|c| c.area).sum();
        if sum > 0.0 {
            for c in &mut cells {
                c.area *= total / sum;
            }
        }
    }
    cells
}

/// The area-preserving parametrisation of a shape over the unit square: the point at
/// `(s, t)` and the emitting (outward) normal there. Polygons map the square onto their
/// bounding rectangle (points outside the polygon are the caller's to reject).
pub fn surface_point(shape: &SourceShape, s: f64, t: f64) -> (DVec3, DVec3) {
    match shape {
        SourceShape::Polygon {
            polygon,
            centroid,
            u,
            v,
            umin,
            umax,
            vmin,
            vmax,
            ..
        } => (
            *centroid + *u * (umin + s * (umax - umin)) + *v * (vmin + t * (vmax - vmin)),
            polygon.normal,
        ),
        SourceShape::Sphere { centre, radius } => {
            let n = crate::sampling::uniform_sphere(s, t);
            (*centre + n * *radius, n)
        }
        SourceShape::Ring {
            centre,
            normal,
            inner,
            outer,
        } => {
            let r = (inner * inner + s * (outer * outer - inner * inner)).sqrt();
            let phi = 2.0 * PI * t;
            let (e1, e2) = crate::sampling::basis(*normal);
            (*centre + (e1 * phi.cos() + e2 * phi.sin()) * r, *normal)
        }
        SourceShape::Cylinder {
            base,
            axis,
            length,
            radius,
            inward,
        } => {
            let phi = 2.0 * PI * t;
            let (e1, e2) = crate::sampling::basis(*axis);
            let radial = e1 * phi.cos() + e2 * phi.sin();
            let n = if *inward { -radial } else { radial };
            (*base + *axis * (s * length) + radial * *radius, n)
        }
        SourceShape::Distant { direction, .. } => (DVec3::ZERO, -*direction),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Polygon, Warnings};

    fn polygon(coords: &[f64]) -> SourceShape {
        SourceShape::polygon(Polygon::from_args(coords, &mut Warnings::default()).unwrap())
    }

    #[test]
    fn cells_cover_the_area_at_the_requested_size() {
        // A 2 x 1 rectangle at size 0.25: 8 x 4 cells of 1/16 m^2 each (exact).
        let s = polygon(&[0., 0., 0., 2., 0., 0., 2., 1., 0., 0., 1., 0.]);
        let cells = partition(&s, 0.25);
        assert_eq!(cells.len(), 32);
        for c in &cells {
            assert!((c.area - 1.0 / 16.0).abs() < 1e-12, "{}", c.area);
        }
        // A triangle: cells outside are dropped, the areas add up to the exact area.
        let t = polygon(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
        let cells = partition(&t, 0.1);
        let sum: f64 = cells.iter().map(|c| c.area).sum();
        assert!((sum - 0.5).abs() < 1e-12);
        assert!(cells.len() < 100 && cells.len() > 50);
        // Points drawn in a cell stay in the cell's rectangle and in the triangle.
        for c in &cells {
            let (p, n) = c.point(&t, 0.3, 0.7);
            assert!(p.x + p.y <= 1.0 + 1e-9 && n.z.abs() > 0.99);
        }
    }

    #[test]
    fn untested_cells_give_the_tested_points() {
        // A square light (Cornell box) at 24 x 24 cells: the 22 x 22 inner ones are clear of
        // the edges; the border cells touch an edge and keep the test.
        let sq = polygon(&[
            2.1, 2.1, 5.49, 2.1, 3.4, 5.49, 3.4, 3.4, 5.49, 3.4, 2.1, 5.49,
        ]);
        let cells = partition(&sq, 1.3 / 24.0);
        assert_eq!(cells.len(), 24 * 24);
        let untested = cells.iter().filter(|c| !c.needs_inside_test(&sq)).count();
        assert_eq!(untested, 22 * 22);
        // A triangle and a concave L (cells in its notch are outside, cells along the
        // notch's edges need the test): wherever the test is skipped the point is the one
        // the tested path gives, for corners and interior parameters alike.
        let tri = polygon(&[0., 0., 0., 1., 0.3, 0.2, 0.2, 1., 0.1]);
        let ell = polygon(&[
            0., 0., 0., 2., 0., 0., 2., 1., 0., 1., 1., 0., 1., 2., 0., 0., 2., 0.,
        ]);
        for shape in [&sq, &tri, &ell] {
            let cells = partition(shape, 0.07);
            let mut skipped = 0;
            for c in cells.iter().filter(|c| !c.needs_inside_test(shape)) {
                skipped += 1;
                for (a, b) in [(0.0, 0.0), (0.999_999, 0.999_999), (0.3, 0.8), (0.0, 0.5)] {
                    assert_eq!(c.point(shape, a, b), c.point_untested(shape, a, b));
                }
            }
            assert!(skipped > cells.len() / 2, "{skipped} of {}", cells.len());
            assert!(skipped < cells.len());
        }
        // Curved shapes never test.
        let sphere = SourceShape::Sphere {
            centre: DVec3::ZERO,
            radius: 1.0,
        };
        assert!(partition(&sphere, 0.5)
            .iter()
            .all(|c| !c.needs_inside_test(&sphere)));
    }

    #[test]
    fn curved_shapes_split_into_equal_areas() {
        let sphere = SourceShape::Sphere {
            centre: DVec3::ZERO,
            radius: 1.0,
        };
        let cells = partition(&sphere, 0.5);
        // ceil(pi / 0.5) = 7 bands by ceil(2 pi / 0.5) = 13 sectors, equal areas (Archimedes).
        assert_eq!(cells.len(), 7 * 13);
        let sum: f64 = cells.iter().map(|c| c.area).sum();
        assert!((sum - 4.0 * PI).abs() < 1e-9);
        assert_eq!(partition(&sphere, 0.0).len(), 1);
        assert_eq!(partition(&sphere, 1e-9).len(), MAX_CELLS_PER_DIM.pow(2));
    }
}
