//! A record's two radii, their direction and its translational gradient, all from the mesh
//! of its hemisphere's sample points (RADIANCE 5+, after Schwarzhaupt, Jensen and Jarosz,
//! "Practical Hessian-based error control for irradiance caching", 2012).
//!
//! The sample rays' hit points, joined as the square grid of divisions joins them (each
//! cell of four neighbouring samples cut into two triangles; the grid's border lies near
//! the horizon), form a mesh the point sees. Each triangle shines with the relative
//! brightness of its farthest vertex (the background of an occluding edge). The
//! irradiance at a point `x` moved in the tangent plane, the triangles held fixed in
//! space, is Lambert's contour sum
//!
//! `E(x) = 1/(2 pi) sum_edges (L_left - L_right) angle(a, b) n . (a x b) / |a x b|`
//!
//! with `a`, `b` the edge's end points relative to `x` and `L_left`, `L_right` the
//! triangles on either side (zero beyond the border). Its first and second derivatives in
//! the tangent plane, taken edge by edge in closed form ([`edge_terms_local`], one arc
//! tangent per edge, as RADIANCE's `ambcomp.c`), give the translational gradient and the 2 x 2
//! Hessian; an eigenvalue `l` gives the radius `(4 / |l|)^(1/4)` along its eigenvector, as
//! RADIANCE takes it.
//!
//! Brightness is normalised to a mean of 1 (99 % from the samples, plus 1 % everywhere so
//! that the mesh's geometry always counts); a black hemisphere is all geometry and has no
//! gradient.

mod arctan;

use crate::material::FTINY;
use crate::sampling::basis;
use glam::DVec3;
use std::f64::consts::PI;

/// The mesh of one hemisphere: `points[i * ns + j]` is the hit point of division row `i`,
/// column `j` of the `ns` x `ns` grid (escaping rays at a far but finite distance), with
/// its brightness and the distance its ray travelled.
pub struct SampleMesh<'a> {
    pub origin: DVec3,
    pub normal: DVec3,
    pub ns: usize,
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

/// What the mesh gives a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTerms {
    /// `None` where the Hessian is flat (the record then takes the largest radius).
    pub principal: Option<HessianRadii>,
    /// Relative translational gradient in the tangent plane (zero for a black hemisphere).
    pub pos_gradient: DVec3,
}

/// The tangent-plane Hessian of the relative irradiance `[[uu, uv], [uv, vv]]` and its
/// gradient `[u, v]` in the hemisphere's `basis(normal)` axes; the gradient is zero when
/// the hemisphere is black.
pub fn hessian(mesh: &SampleMesh<'_>) -> Option<([f64; 3], [f64; 2])> {
    hessian_with(mesh, edge_terms_local)
}

/// [`hessian`] with the edge terms from `edge` (the tests' reference takes the global
/// frame's).
fn hessian_with(
    mesh: &SampleMesh<'_>,
    edge: impl Fn(&MeshPoint, &MeshPoint) -> ([f64; 2], [f64; 3]),
) -> Option<([f64; 3], [f64; 2])> {
    let ns = mesh.ns;
    let n = ns * ns;
    if ns < 2 || mesh.points.len() != n || mesh.brightness.len() != n {
        return None;
    }
    let (u, v) = basis(mesh.normal);
    let rel: Vec<MeshPoint> = (mesh.points.iter())
        .map(|p| MeshPoint::new(*p - mesh.origin, u, v, mesh.normal))
        .collect();
    let nearest = rel.iter().map(|r| r.p.sqrt()).fold(f64::INFINITY, f64::min);
    if !(nearest.is_finite() && nearest > FTINY) {
        return None;
    }
    let total: f64 = mesh.brightness.iter().sum();
    let lit = total > FTINY;
    let level: Vec<f64> = if lit {
        let k = 0.99 * n as f64 / total;
        mesh.brightness.iter().map(|b| b * k + 0.01).collect()
    } else {
        vec![1.0; n]
    };
    let at = |i: usize, j: usize| i * ns + j;
    let dist = |k: usize| mesh.distances.get(k).copied().unwrap_or(f64::INFINITY);
    let farthest = |ks: [usize; 3]| {
        let mut best = ks[0];
        for &k in &ks[1..] {
            if dist(k) > dist(best) {
                best = k;
            }
        }
        level[best]
    };
    // Cell (i, j): `first` holds (i,j), (i,j+1), (i+1,j); `second` (i,j+1), (i+1,j+1),
    // (i+1,j), each traversed in that order; zero outside the grid.
    // Cell (i, j)'s two triangles: the first holds (i,j), (i,j+1), (i+1,j), the second
    // (i,j+1), (i+1,j+1), (i+1,j), each traversed in that order; zero outside the grid.
    let cells = ns - 1;
    let mut first = vec![0.0; cells * cells];
    let mut second = vec![0.0; cells * cells];
    for i in 0..cells {
        for j in 0..cells {
            first[i * cells + j] = farthest([at(i, j), at(i, j + 1), at(i + 1, j)]);
            second[i * cells + j] = farthest([at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    let tri = |t: &[f64], i: usize, j: usize| {
        if i < cells && j < cells {
            t[i * cells + j]
        } else {
            0.0
        }
    };
    let mut hess = [0.0; 3];
    let mut grad = [0.0; 2];
    let mut add = |a: usize, b: usize, coef: f64| {
        if coef == 0.0 {
            return;
        }
        let (g, h) = edge(&rel[a], &rel[b]);
        for k in 0..3 {
            hess[k] += coef * h[k];
        }
        grad[0] += coef * g[0];
        grad[1] += coef * g[1];
    };
    // Every edge once with the value of the triangle that traverses it forwards minus the
    // one that traverses it backwards: rows (i,j) -> (i,j+1), columns (i,j) -> (i+1,j),
    // diagonals (i,j+1) -> (i+1,j).
    for i in 0..ns {
        for j in 0..ns {
            if j < cells {
                let above = if i > 0 { tri(&second, i - 1, j) } else { 0.0 };
                add(at(i, j), at(i, j + 1), tri(&first, i, j) - above);
            }
            if i < cells {
                let before = if j > 0 { tri(&second, i, j - 1) } else { 0.0 };
                add(at(i, j), at(i + 1, j), before - tri(&first, i, j));
                if j < cells {
                    add(
                        at(i, j + 1),
                        at(i + 1, j),
                        tri(&first, i, j) - tri(&second, i, j),
                    );
                }
            }
        }
    }
    // (The triangles as listed are traversed clockwise as the point sees them, the
    // orientation of Lambert's sum: the uniform-ceiling test checks the sign.)
    if !lit {
        grad = [0.0; 2];
    }
    (hess.iter().chain(&grad).all(|x| x.is_finite())).then_some((hess, grad))
}

/// [`edge_terms_local`] of the edge from `a` to `b` (relative to the receiving point).
#[cfg(test)]
fn edge_terms(a: DVec3, b: DVec3, normal: DVec3, u: DVec3, v: DVec3) -> ([f64; 2], [f64; 3]) {
    let (pa, pb) = (
        MeshPoint::new(a, u, v, normal),
        MeshPoint::new(b, u, v, normal),
    );
    edge_terms_local(&pa, &pb)
}

/// A mesh vertex relative to the receiving point, in the hemisphere's frame (`basis`'s
/// `u`, `v` and the normal, a right-handed frame), with what each of the edges through
/// it needs of it alone (a vertex ends three to six edges).
#[derive(Clone, Copy)]
struct MeshPoint {
    /// The vertex in the world's axes (the reference edge terms' input).
    #[cfg(test)]
    world: DVec3,
    /// The vertex in the frame's: `(a . u, a . v, a . n)`.
    a: DVec3,
    /// `|a|^2`, its square, `0.5 / |a|^2` and `0.25 / |a|^4`.
    p: f64,
    p_sq: f64,
    half_inv: f64,
    quarter_inv_sq: f64,
}

impl MeshPoint {
    fn new(world: DVec3, u: DVec3, v: DVec3, n: DVec3) -> MeshPoint {
        let a = DVec3::new(world.dot(u), world.dot(v), world.dot(n));
        let p = a.length_squared();
        let p_sq = p * p;
        MeshPoint {
            #[cfg(test)]
            world,
            a,
            p,
            p_sq,
            half_inv: 0.5 / p,
            quarter_inv_sq: 0.25 / p_sq,
        }
    }
}

/// The tangent-plane first derivatives `[u, v]` and second derivatives `[uu, uv, vv]` of
/// one edge's term of Lambert's formula, `f(x) = n . (a x b) I / (2 pi)` with `a = A - x`, `b = B - x` and
/// `I = integral over t in [0, 1] of |a + t e|^-2` (`e = B - A`), at `x = 0`; in closed
/// form, one `atan2` per edge (the angle that gives `I`), where central differences of
/// `f` took seven.
///
/// With `L = n . (a x e)` (linear in `x`, gradient `n x e`) and `Q(t) = |a + t e|^2`:
/// `grad I = 2 integral (a + t e) Q^-2`, `hess I = -2 Id integral Q^-2 + 8 integral
/// (a + t e)(a + t e)^T Q^-3`, and `hess f = (grad L grad I^T + grad I grad L^T +
/// L hess I) / (2 pi)`, `grad f = (I grad L + L grad I) / (2 pi)`. The integrals of `t^k Q^-m` follow from `I` by the usual
/// reduction formulas for a quadratic `Q = s t^2 + 2 q t + p` of discriminant
/// `D = p s - q^2 = |a x e|^2`.
///
/// Computed in the hemisphere's frame, where the normal is the third axis: `n . (a x b)`
/// is the cross product's third component, `n x e` is `(-e_v, e_u, 0)` and the tangent
/// components are the first two. The angle's arc tangent is
/// [`arctan::atan2_upper`]. Against the world-frame form with libm's `atan2` (the
/// session 7 code, kept as the tests' reference) a whole hemisphere's Hessian agrees to
/// about 1e-12 of its largest entry (tested: 1.1e-12 at worst over hemispheres with near
/// occluders, where the rounding of the frame's coordinates is amplified).
fn edge_terms_local(va: &MeshPoint, vb: &MeshPoint) -> ([f64; 2], [f64; 3]) {
    let (a, b) = (va.a, vb.a);
    let e = b - a;
    let c = a.cross(b);
    let d = c.length_squared();
    let (p, q, s) = (va.p, a.dot(e), e.length_squared());
    // A (nearly) degenerate edge, in line with the point, subtends nothing; below this
    // the reduction formulas would lose every digit to cancellation.
    if d.is_nan() || d <= 1e-12 * p * s || s <= 0.0 {
        return ([0.0; 2], [0.0; 3]);
    }
    let pb = vb.p; // Q(1)
    let root = d.sqrt();
    let i1 = arctan::atan2_upper(root, a.dot(b)) / root;
    let rd = 1.0 / d;
    // Integrals over t in [0, 1] of Q^-2, Q^-3, t Q^-2, t Q^-3 and t^2 Q^-3.
    let p2 = 0.5 * rd * ((s + q) / pb - q / p + s * i1);
    let p3 = 0.25 * rd * ((s + q) / vb.p_sq - q / va.p_sq + 3.0 * s * p2);
    let t2 = (va.half_inv - vb.half_inv - q * p2) / s;
    let t3 = (va.quarter_inv_sq - vb.quarter_inv_sq - q * p3) / s;
    let u3 = (p2 - 2.0 * q * t3 - p * p3) / s;
    let l = c.z;
    let (au, av) = (a.x, a.y);
    let (eu, ev) = (e.x, e.y);
    let (lu, lv) = (-e.y, e.x);
    let iu = 2.0 * (au * p2 + eu * t2);
    let iv = 2.0 * (av * p2 + ev * t2);
    let second = |x1: f64, y1: f64, x2: f64, y2: f64, diagonal: f64| {
        -2.0 * p2 * diagonal + 8.0 * (x1 * x2 * p3 + (x1 * y2 + y1 * x2) * t3 + y1 * y2 * u3)
    };
    let huu = second(au, eu, au, eu, 1.0);
    let hvv = second(av, ev, av, ev, 1.0);
    let huv = second(au, eu, av, ev, 0.0);
    let k = 1.0 / (2.0 * PI);
    (
        [k * (lu * i1 + l * iu), k * (lv * i1 + l * iv)],
        [
            k * (2.0 * lu * iu + l * huu),
            k * (lu * iv + iu * lv + l * huv),
            k * (2.0 * lv * iv + l * hvv),
        ],
    )
}

/// The edge terms as session 7 computed them, in the world's axes with libm's `atan2`:
/// the reference [`edge_terms_local`] is held to.
#[cfg(test)]
fn edge_terms_reference(
    va: &MeshPoint,
    vb: &MeshPoint,
    normal: DVec3,
    u: DVec3,
    v: DVec3,
) -> ([f64; 2], [f64; 3]) {
    let (a, b) = (va.world, vb.world);
    let e = b - a;
    let c = a.cross(b);
    let d = c.length_squared();
    let (p, q, s) = (a.length_squared(), a.dot(e), e.length_squared());
    if d.is_nan() || d <= 1e-12 * p * s || s <= 0.0 {
        return ([0.0; 2], [0.0; 3]);
    }
    let pb = b.length_squared();
    let root = d.sqrt();
    let i1 = root.atan2(a.dot(b)) / root;
    let rd = 1.0 / d;
    let p2 = 0.5 * rd * ((s + q) / pb - q / p + s * i1);
    let p3 = 0.25 * rd * ((s + q) / (pb * pb) - q / (p * p) + 3.0 * s * p2);
    let t2 = (0.5 / p - 0.5 / pb - q * p2) / s;
    let t3 = (0.25 / (p * p) - 0.25 / (pb * pb) - q * p3) / s;
    let u3 = (p2 - 2.0 * q * t3 - p * p3) / s;
    let l = normal.dot(c);
    let grad_l = normal.cross(e);
    let (au, av) = (a.dot(u), a.dot(v));
    let (eu, ev) = (e.dot(u), e.dot(v));
    let (lu, lv) = (grad_l.dot(u), grad_l.dot(v));
    let iu = 2.0 * (au * p2 + eu * t2);
    let iv = 2.0 * (av * p2 + ev * t2);
    let second = |x1: f64, y1: f64, x2: f64, y2: f64, diagonal: f64| {
        -2.0 * p2 * diagonal + 8.0 * (x1 * x2 * p3 + (x1 * y2 + y1 * x2) * t3 + y1 * y2 * u3)
    };
    let huu = second(au, eu, au, eu, 1.0);
    let hvv = second(av, ev, av, ev, 1.0);
    let huv = second(au, eu, av, ev, 0.0);
    let k = 1.0 / (2.0 * PI);
    (
        [k * (lu * i1 + l * iu), k * (lv * i1 + l * iv)],
        [
            k * (2.0 * lu * iu + l * huu),
            k * (lu * iv + iu * lv + l * huv),
            k * (2.0 * lv * iv + l * hvv),
        ],
    )
}

/// The principal radii of the mesh's Hessian and its translational gradient.
pub fn mesh_terms(mesh: &SampleMesh<'_>) -> MeshTerms {
    let Some(([uu, uv, vv], [gu, gv])) = hessian(mesh) else {
        return MeshTerms {
            principal: None,
            pos_gradient: DVec3::ZERO,
        };
    };
    let (tu, tv) = basis(mesh.normal);
    MeshTerms {
        principal: principal_radii([uu, uv, vv], tu, tv),
        pos_gradient: tu * gu + tv * gv,
    }
}

/// The principal radii of a tangent-plane Hessian in the axes `tu`, `tv`, `None` where it
/// is flat.
fn principal_radii([uu, uv, vv]: [f64; 3], tu: DVec3, tv: DVec3) -> Option<HessianRadii> {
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
    use crate::sampling::square_cosine;

    /// A hemisphere about +z whose rays (cell centres) hit the plane z = `height`, each
    /// hit shining `shade(hit point)`.
    fn ceiling(ns: usize, height: f64, shade: impl Fn(DVec3) -> f64) -> Vec<(DVec3, f64, f64)> {
        let mut out = Vec::new();
        for i in 0..ns {
            for j in 0..ns {
                let d = square_cosine(DVec3::Z, i, j, ns, 0.5, 0.5);
                let t = height / d.z;
                let p = d * t;
                out.push((p, shade(p), t));
            }
        }
        out
    }

    fn mesh_of<'a>(
        s: &'a [(DVec3, f64, f64)],
        ns: usize,
        store: &'a mut (Vec<DVec3>, Vec<f64>, Vec<f64>),
    ) -> SampleMesh<'a> {
        store.0 = s.iter().map(|x| x.0).collect();
        store.1 = s.iter().map(|x| x.1).collect();
        store.2 = s.iter().map(|x| x.2).collect();
        SampleMesh {
            origin: DVec3::ZERO,
            normal: DVec3::Z,
            ns,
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

    /// One edge's term of Lambert's formula (end points relative to the receiving
    /// point), as `hessian` once evaluated it seven times per edge.
    fn edge_term(a: DVec3, b: DVec3, normal: DVec3) -> f64 {
        let c = a.cross(b);
        let s = c.length();
        s.atan2(a.dot(b)) * normal.dot(c) / (s * 2.0 * PI)
    }

    #[test]
    fn closed_form_edge_terms_match_central_differences() {
        // Edges as a hemisphere's mesh makes them: short and long, near and far, one end
        // much nearer than the other (an occluding edge), in every orientation. Central
        // differences of the exact term with step h (relative 1e-3 of the nearer end)
        // are good to about (h / r)^2 = 1e-6 of the term's scale; rounding adds
        // 1e-16 / h^2 relative, far less. Tolerance 1e-4 of the largest entry.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let n = DVec3::Z;
        let (u, v) = basis(n);
        for case in 0..200 {
            let dir = |rng: &mut rand_pcg::Pcg64| square_cosine(n, 0, 0, 1, rng.gen(), rng.gen());
            let a = dir(&mut rng) * (0.05 + 5.0 * rng.gen::<f64>());
            let b = if case % 2 == 0 {
                // A neighbouring sample: a small turn of a's direction.
                let turn = DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5;
                let d = (a.normalize() + turn * 0.3).normalize();
                if d.z <= 0.01 {
                    continue;
                }
                d * (0.05 + 5.0 * rng.gen::<f64>())
            } else {
                dir(&mut rng) * (0.05 + 50.0 * rng.gen::<f64>())
            };
            let (grad, got) = edge_terms(a, b, n, u, v);
            let h = 1e-3 * a.length().min(b.length());
            let f = |d: DVec3| edge_term(a - d, b - d, n);
            let (f0, fu, fv) = (f(DVec3::ZERO), f(u * h), f(v * h));
            let (fmu, fmv) = (f(-u * h), f(-v * h));
            let (fuv, fmuv) = (f((u + v) * h), f(-(u + v) * h));
            let h2 = h * h;
            let want = [
                (fu - 2.0 * f0 + fmu) / h2,
                (fuv - fu - fv + 2.0 * f0 - fmu - fmv + fmuv) / (2.0 * h2),
                (fv - 2.0 * f0 + fmv) / h2,
            ];
            let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() <= 1e-4 * scale + 1e-12,
                    "case {case}, entry {k}: {got:?} vs {want:?} (a {a:?}, b {b:?})"
                );
            }
            let want = [(fu - fmu) / (2.0 * h), (fv - fmv) / (2.0 * h)];
            let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for k in 0..2 {
                assert!(
                    (grad[k] - want[k]).abs() <= 1e-4 * scale + 1e-12,
                    "case {case}, gradient {k}: {grad:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn frame_and_arc_tangent_keep_the_reference_hessian_to_1e_12() {
        // Hemispheres about tilted normals over a bumpy, occluded surround with random
        // brightness: the frame's edge terms with the polynomial arc tangent against the
        // world frame's with libm's, summed over the whole mesh. Measured: within 1.1e-12
        // of the largest entry at worst, 1e-13 typically (the frame's coordinates are
        // rounded once, which an edge nearly in line with the point amplifies; the arc
        // tangent alone moves nothing above 1e-15). Held to 3e-12.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        for case in 0..40 {
            let ns = [8, 11, 16, 23, 32][case % 5];
            let normal = DVec3::new(
                rng.gen::<f64>() - 0.5,
                rng.gen::<f64>() - 0.5,
                rng.gen::<f64>() - 0.5,
            )
            .normalize();
            let origin = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
            let (mut points, mut brightness, mut distances) = (vec![], vec![], vec![]);
            for i in 0..ns {
                for j in 0..ns {
                    let d = square_cosine(normal, i, j, ns, rng.gen(), rng.gen());
                    let t = if rng.gen::<f64>() < 0.2 {
                        0.05 + rng.gen::<f64>()
                    } else {
                        2.0 + (3.0 * d.x).sin()
                    };
                    points.push(origin + d * t);
                    brightness.push(if rng.gen::<f64>() < 0.1 {
                        20.0
                    } else {
                        rng.gen()
                    });
                    distances.push(t);
                }
            }
            let mesh = SampleMesh {
                origin,
                normal,
                ns,
                points: &points,
                brightness: &brightness,
                distances: &distances,
            };
            let (u, v) = basis(normal);
            let (hess, grad) = hessian(&mesh).unwrap();
            let reference = |a: &MeshPoint, b: &MeshPoint| edge_terms_reference(a, b, normal, u, v);
            let (want_h, want_g) = hessian_with(&mesh, reference).unwrap();
            let big = |x: &[f64]| x.iter().fold(0.0f64, |m, y| m.max(y.abs()));
            for (got, want) in [(&hess[..], &want_h[..]), (&grad[..], &want_g[..])] {
                let scale = big(want);
                assert!(scale > 0.0);
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (g - w).abs() <= 3e-12 * scale,
                        "case {case}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_uniform_ceiling_has_the_curvature_of_its_disk() {
        // Uniform brightness: only the grid's border (its outermost cells' centres lie on
        // one circle of the concentric map, a 4 (ns - 1)-gon on the ceiling) counts, so
        // the Hessian is that of the form factor of a disk of that radius, isotropic, and
        // there is no gradient. Tolerance 3 %: the polygon's area is 0.4 % short of the
        // disk's and its edges bend the curvature a little more; the central differences
        // are far finer (relative step 1e-3).
        let (ns, h) = (23, 0.7);
        let s = ceiling(ns, h, |_| 1.0);
        let ring = s[0].0.truncate().length();
        assert!((s[ns - 1].0.truncate().length() - ring).abs() < 1e-9 * ring);
        let mut store = Default::default();
        let ([uu, uv, vv], [gu, gv]) = hessian(&mesh_of(&s, ns, &mut store)).unwrap();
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
        assert!(gu.abs() < 1e-9 && gv.abs() < 1e-9, "{gu} {gv}");
    }

    #[test]
    fn translational_gradient_under_a_linear_ceiling() {
        // A ceiling at height h whose radiance grows linearly along x, L = a + b x: the
        // mean radiance seen from (x0, 0, 0) is a + b x0 (the offsets average out), so the
        // relative gradient is (b / a, 0, 0) at x0 = 0, less the 1 % of the normalisation
        // that does not vary. Tolerance 10 %: the mesh's triangles are lit by one vertex
        // each, on 16 x 16 cells.
        let (a, b, h) = (1.0, 0.4, 0.5);
        let ns = 16;
        let s = ceiling(ns, h, |p| (a + b * p.x).max(0.0));
        let mut store = Default::default();
        let terms = mesh_terms(&mesh_of(&s, ns, &mut store));
        let expect = DVec3::new(0.99 * b / a, 0.0, 0.0);
        assert!(
            (terms.pos_gradient - expect).length() < 0.1 * expect.length(),
            "{:?} vs {expect:?}",
            terms.pos_gradient
        );
        // Turned to y, the gradient turns with it.
        let s = ceiling(ns, h, |p| (a + b * p.y).max(0.0));
        let terms = mesh_terms(&mesh_of(&s, ns, &mut store));
        let expect = DVec3::new(0.0, 0.99 * b / a, 0.0);
        assert!(
            (terms.pos_gradient - expect).length() < 0.1 * expect.length(),
            "{:?} vs {expect:?}",
            terms.pos_gradient
        );
    }

    #[test]
    fn a_bright_band_gives_the_small_radius_across_it() {
        // A ceiling with a bright band along y (|x| < 0.3): the irradiance changes fast
        // across the band and slowly along it, so the smaller radius points along x and
        // is clearly smaller (the band's two edges run along y).
        let ns = 23;
        let s = ceiling(ns, 1.0, |p| if p.x.abs() < 0.3 { 10.0 } else { 1.0 });
        let mut store = Default::default();
        let r = mesh_terms(&mesh_of(&s, ns, &mut store)).principal.unwrap();
        assert!(r.u.x.abs() > 0.95, "u {:?}", r.u);
        assert!(r.radii[0] < 0.8 * r.radii[1], "radii {:?}", r.radii);
        // Turning the band by 90 degrees turns u with it.
        let s = ceiling(ns, 1.0, |p| if p.y.abs() < 0.3 { 10.0 } else { 1.0 });
        let r = mesh_terms(&mesh_of(&s, ns, &mut store)).principal.unwrap();
        assert!(r.u.y.abs() > 0.95, "u {:?}", r.u);
    }

    #[test]
    fn a_nearer_ceiling_gives_smaller_radii() {
        // The form factor's curvature grows as 1/h^2, and a radius is (4/|l|)^(1/4), so
        // halving the height shrinks the radii by sqrt(2) (RADIANCE's radii are not scale
        // free: they go as the square root of the scene's lengths).
        let ns = 14;
        let mut store = Default::default();
        let far = mesh_terms(&mesh_of(&ceiling(ns, 2.0, |_| 1.0), ns, &mut store))
            .principal
            .unwrap();
        let near = mesh_terms(&mesh_of(&ceiling(ns, 1.0, |_| 1.0), ns, &mut store))
            .principal
            .unwrap();
        let ratio = far.radii[0] / near.radii[0];
        assert!((ratio - 2f64.sqrt()).abs() < 1e-6, "{ratio}");
    }
}
