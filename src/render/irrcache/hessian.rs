//! A record's two radii and their direction from the Hessian of its hemisphere
//! (RADIANCE 5+, after Schwarzhaupt, Jensen and Jarosz, "Practical Hessian-based error
//! control for irradiance caching", 2012).
//!
//! The sample rays' hit points, joined as the stratified grid joins them (`nt` rings of
//! `np` points about the normal; each cell between two rings cut into two triangles; the
//! innermost ring closes a cap), form a mesh the point sees. Each polygon shines with
//! the relative brightness of its farthest vertex (the background of an occluding edge).
//! The irradiance at a point `x` moved in the tangent plane, the polygons held fixed in
//! space, is Lambert's contour sum
//!
//! `E(x) = 1/(2 pi) sum_edges (L_left - L_right) angle(a, b) n . (a x b) / |a x b|`
//!
//! with `a`, `b` the edge's end points relative to `x` and `L_left`, `L_right` the
//! polygons on either side (zero beyond the outermost ring). Its second derivatives in the
//! tangent plane (taken here by central differences of that exact sum, with a step of a
//! thousandth of the nearest hit's distance) form the 2 x 2 Hessian; an eigenvalue `l`
//! gives the radius `(4 / |l|)^(1/4)` along its eigenvector, as RADIANCE takes it.
//!
//! Brightness is normalised to a mean of 1 (99 % from the samples, plus 1 % everywhere so
//! that the mesh's geometry always counts; a black hemisphere is all geometry).

use crate::material::FTINY;
use crate::sampling::basis;
use glam::DVec3;
use std::f64::consts::PI;

/// The mesh of one hemisphere: `points[i * np + j]` is the hit point of theta stratum
/// `i`, phi stratum `j` (escaping rays at a far but finite distance), with its
/// brightness and the distance its ray travelled.
pub struct SampleMesh<'a> {
    pub origin: DVec3,
    pub normal: DVec3,
    pub nt: usize,
    pub np: usize,
    pub points: &'a [DVec3],
    pub brightness: &'a [f64],
    pub distances: &'a [f64],
}

/// Principal radii of a hemisphere: `radii[0] <= radii[1]`, the smaller along `u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HessianRadii {
    pub u: DVec3,
    pub radii: [f64; 2],
}

/// The tangent-plane Hessian of the relative irradiance `[[uu, uv], [uv, vv]]` in the
/// hemisphere's `basis(normal)` axes.
pub fn hessian(mesh: &SampleMesh<'_>) -> Option<[f64; 3]> {
    let (nt, np) = (mesh.nt, mesh.np);
    let n = nt * np;
    if nt == 0 || np < 3 || mesh.points.len() != n || mesh.brightness.len() != n {
        return None;
    }
    let rel: Vec<DVec3> = mesh.points.iter().map(|p| *p - mesh.origin).collect();
    let nearest = rel.iter().map(|r| r.length()).fold(f64::INFINITY, f64::min);
    if !(nearest.is_finite() && nearest > FTINY) {
        return None;
    }
    let total: f64 = mesh.brightness.iter().sum();
    let level: Vec<f64> = if total > FTINY {
        let k = 0.99 * n as f64 / total;
        mesh.brightness.iter().map(|b| b * k + 0.01).collect()
    } else {
        vec![1.0; n]
    };
    let at = |i: usize, j: usize| i * np + j % np;
    let dist = |k: usize| mesh.distances.get(k).copied().unwrap_or(f64::INFINITY);
    let farthest = |ks: &[usize]| {
        let mut best = ks[0];
        for &k in &ks[1..] {
            if dist(k) > dist(best) {
                best = k;
            }
        }
        level[best]
    };
    // Cell (i, j) between rings i and i+1: `upper` holds (i,j), (i,j+1), (i+1,j); `lower`
    // (i,j+1), (i+1,j+1), (i+1,j).
    let upper = |i: usize, j: usize| farthest(&[at(i, j), at(i, j + 1), at(i + 1, j)]);
    let lower = |i: usize, j: usize| farthest(&[at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
    let cap = farthest(&(0..np).collect::<Vec<_>>());
    // Every edge once, oriented so that `coef` is (left - right) polygon value.
    let mut edges: Vec<(usize, usize, f64)> = Vec::with_capacity(3 * n);
    for i in 0..nt {
        for j in 0..np {
            // Ring edge in increasing phi: left is the polygon inside the ring.
            let left = if i == 0 { cap } else { lower(i - 1, j) };
            let right = if i + 1 < nt { upper(i, j) } else { 0.0 };
            edges.push((at(i, j), at(i, j + 1), left - right));
            if i + 1 < nt {
                // Radial edge outward: left is this cell's upper triangle.
                let before = lower(i, (j + np - 1) % np);
                edges.push((at(i, j), at(i + 1, j), upper(i, j) - before));
                // Diagonal from (i+1, j) to (i, j+1).
                edges.push((at(i + 1, j), at(i, j + 1), upper(i, j) - lower(i, j)));
            }
        }
    }
    edges.retain(|e| e.2 != 0.0);
    let (u, v) = basis(mesh.normal);
    let h = 1e-3 * nearest;
    let offsets = [
        DVec3::ZERO,
        u * h,
        -u * h,
        v * h,
        -v * h,
        (u + v) * h,
        -(u + v) * h,
    ];
    let mut e = [0.0; 7];
    for &(a, b, coef) in &edges {
        for (k, d) in offsets.iter().enumerate() {
            e[k] += coef * edge_term(rel[a] - *d, rel[b] - *d, mesh.normal);
        }
    }
    let h2 = h * h;
    let uu = (e[1] - 2.0 * e[0] + e[2]) / h2;
    let vv = (e[3] - 2.0 * e[0] + e[4]) / h2;
    let uv = (e[5] - e[1] - e[3] + 2.0 * e[0] - e[2] - e[4] + e[6]) / (2.0 * h2);
    let out = [uu, uv, vv];
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// One edge's term of Lambert's formula for the form factor (end points relative to the
/// receiving point).
fn edge_term(a: DVec3, b: DVec3, normal: DVec3) -> f64 {
    let c = a.cross(b);
    let s = c.length();
    if s <= 1e-300 {
        return 0.0;
    }
    s.atan2(a.dot(b)) * normal.dot(c) / (s * 2.0 * PI)
}

/// The principal radii of the mesh's Hessian, `None` where it is flat (the record then
/// takes the largest radius).
pub fn principal_radii(mesh: &SampleMesh<'_>) -> Option<HessianRadii> {
    let [uu, uv, vv] = hessian(mesh)?;
    let mean = 0.5 * (uu + vv);
    let spread = (0.25 * (uu - vv) * (uu - vv) + uv * uv).sqrt();
    let (l1, l2) = (mean + spread, mean - spread);
    // The steeper curvature (larger |l|) gives the smaller radius.
    let (steep, flat) = if l1.abs() >= l2.abs() {
        (l1, l2)
    } else {
        (l2, l1)
    };
    let tiny = FTINY * FTINY;
    if steep.abs() <= tiny || flat.abs() <= tiny {
        return None;
    }
    let (tu, tv) = basis(mesh.normal);
    // Eigenvector of `steep`: (uv, steep - uu) or (steep - vv, uv), whichever is longer.
    let (x, y) = if (steep - uu).abs() + uv.abs() >= (steep - vv).abs() + uv.abs() {
        (uv, steep - uu)
    } else {
        (steep - vv, uv)
    };
    let dir = tu * x + tv * y;
    let u = if dir.length_squared() > 1e-30 {
        dir.normalize()
    } else if uu.abs() >= vv.abs() {
        tu
    } else {
        tv
    };
    let radius = |l: f64| (4.0 / l.abs()).sqrt().sqrt();
    Some(HessianRadii {
        u,
        radii: [radius(steep), radius(flat)],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stratified_cosine;

    /// A hemisphere about +z whose rays hit the plane z = `height`, each hit shining
    /// `shade(hit point)`.
    fn ceiling(
        nt: usize,
        np: usize,
        height: f64,
        shade: impl Fn(DVec3) -> f64,
    ) -> Vec<(DVec3, f64, f64)> {
        let mut out = Vec::new();
        for i in 0..nt {
            for j in 0..np {
                let d = stratified_cosine(DVec3::Z, i, j, nt, np, 0.5, 0.5);
                let t = height / d.z;
                let p = d * t;
                out.push((p, shade(p), t));
            }
        }
        out
    }

    fn mesh_of<'a>(
        s: &'a [(DVec3, f64, f64)],
        nt: usize,
        np: usize,
        store: &'a mut (Vec<DVec3>, Vec<f64>, Vec<f64>),
    ) -> SampleMesh<'a> {
        store.0 = s.iter().map(|x| x.0).collect();
        store.1 = s.iter().map(|x| x.1).collect();
        store.2 = s.iter().map(|x| x.2).collect();
        SampleMesh {
            origin: DVec3::ZERO,
            normal: DVec3::Z,
            nt,
            np,
            points: &store.0,
            brightness: &store.1,
            distances: &store.2,
        }
    }

    /// Form factor from a point offset by `s` in its plane to a parallel disk of radius
    /// `r` at height `h` centred above the origin (closed form).
    fn disk_form_factor(s: f64, r: f64, h: f64) -> f64 {
        let a = h * h + s * s + r * r;
        0.5 * (1.0 - (h * h + s * s - r * r) / (a * a - 4.0 * s * s * r * r).sqrt())
    }

    #[test]
    fn a_uniform_ceiling_has_the_curvature_of_its_disk() {
        // Uniform brightness: only the outermost ring (a 41-gon on the ceiling) counts, so
        // the Hessian is that of the form factor of a disk of the ring's radius,
        // isotropic. Tolerance 3 %: the polygon's area is 0.4 % short of the disk's and
        // its edges bend the curvature a little more; the central differences are far
        // finer (relative step 1e-3).
        let (nt, np, h) = (13, 41, 0.7);
        let s = ceiling(nt, np, h, |_| 1.0);
        let ring = s[(nt - 1) * np].0.truncate().length();
        let mut store = Default::default();
        let [uu, uv, vv] = hessian(&mesh_of(&s, nt, np, &mut store)).unwrap();
        let d = 1e-3;
        let expect = (disk_form_factor(d, ring, h) - 2.0 * disk_form_factor(0.0, ring, h)
            + disk_form_factor(-d, ring, h))
            / (d * d);
        assert!(
            expect < 0.0,
            "the disk's form factor peaks above its centre"
        );
        for got in [uu, vv] {
            assert!(
                (got - expect).abs() < 0.03 * expect.abs(),
                "{got} vs {expect}"
            );
        }
        assert!(uv.abs() < 0.03 * expect.abs());
    }

    #[test]
    fn a_bright_band_gives_the_small_radius_across_it() {
        // A ceiling with a bright band along y (|x| < 0.3): the irradiance changes fast
        // across the band and slowly along it, so the smaller radius points along x and
        // is clearly smaller (the band's two edges run along y).
        let (nt, np) = (13, 41);
        let s = ceiling(nt, np, 1.0, |p| if p.x.abs() < 0.3 { 10.0 } else { 1.0 });
        let mut store = Default::default();
        let r = principal_radii(&mesh_of(&s, nt, np, &mut store)).unwrap();
        assert!(r.u.x.abs() > 0.95, "u {:?}", r.u);
        assert!(r.radii[0] < 0.8 * r.radii[1], "radii {:?}", r.radii);
        // Turning the band by 90 degrees turns u with it.
        let s = ceiling(nt, np, 1.0, |p| if p.y.abs() < 0.3 { 10.0 } else { 1.0 });
        let r = principal_radii(&mesh_of(&s, nt, np, &mut store)).unwrap();
        assert!(r.u.y.abs() > 0.95, "u {:?}", r.u);
    }

    #[test]
    fn a_nearer_ceiling_gives_smaller_radii() {
        // The form factor's curvature grows as 1/h^2, and a radius is (4/|l|)^(1/4), so
        // halving the height shrinks the radii by sqrt(2) (RADIANCE's radii are not scale
        // free: they go as the square root of the scene's lengths).
        let (nt, np) = (8, 25);
        let mut store = Default::default();
        let far =
            principal_radii(&mesh_of(&ceiling(nt, np, 2.0, |_| 1.0), nt, np, &mut store)).unwrap();
        let near =
            principal_radii(&mesh_of(&ceiling(nt, np, 1.0, |_| 1.0), nt, np, &mut store)).unwrap();
        let ratio = far.radii[0] / near.radii[0];
        assert!((ratio - 2f64.sqrt()).abs() < 1e-6, "{ratio}");
    }
}
