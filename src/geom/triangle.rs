//! The watertight ray-triangle test of Woop, Benthin and Wald (JCGT 2013), in f64.
//!
//! Watertight: a triangle's edge test depends only on the edge's two vertices and the ray, and
//! is exactly antisymmetric between the two triangles sharing it, with points on the edge
//! accepted by both; so a ray can not slip between neighbouring triangles.

use glam::DVec3;

/// A ray transformed for the test: the axis permutation that makes the direction's largest
/// component z, and the shear that maps the direction onto +z.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    k: [usize; 3],
    shear: [f64; 3],
    org: DVec3,
    t_min: f64,
}

impl WatertightRay {
    pub fn new(origin: DVec3, dir: DVec3, t_min: f64) -> WatertightRay {
        let kz = super::largest_axis(dir);
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding (and so the sign of the determinant) independent of the permutation.
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        WatertightRay {
            k: [kx, ky, kz],
            shear: [dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]],
            org: origin,
            t_min,
        }
    }

    /// Distance and barycentric weights (of `v[0]`, `v[1]`, `v[2]`) of a hit in
    /// `(t_min, t_max)`.
    #[inline(always)]
    pub fn hit(&self, v: &[DVec3; 3], t_max: f64) -> Option<(f64, [f64; 3])> {
        self.hit_arrays(&v.map(|p| p.to_array()), t_max)
    }

    /// [`WatertightRay::hit`] on plain coordinate arrays (as the mesh stores its triangles):
    /// the same arithmetic, with the axis permutation done by array indexing.
    #[inline(always)]
    pub fn hit_arrays(&self, v: &[[f64; 3]; 3], t_max: f64) -> Option<(f64, [f64; 3])> {
        let [kx, ky, kz] = self.k;
        // Never taken (`new` sets axes 0..=2); stated once so the indexing below needs no checks.
        if kx > 2 || ky > 2 || kz > 2 {
            return None;
        }
        let [sx, sy, sz] = self.shear;
        let o = self.org.to_array();
        let rel = |p: &[f64; 3], k: usize| p[k] - o[k];
        let (a, b, c) = (&v[0], &v[1], &v[2]);
        let (akz, bkz, ckz) = (rel(a, kz), rel(b, kz), rel(c, kz));
        let ax = rel(a, kx) - sx * akz;
        let ay = rel(a, ky) - sy * akz;
        let bx = rel(b, kx) - sx * bkz;
        let by = rel(b, ky) - sy * bkz;
        let cx = rel(c, kx) - sx * ckz;
        let cy = rel(c, ky) - sy * ckz;
        let u = cx * by - cy * bx;
        let vv = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || vv < 0.0 || w < 0.0) && (u > 0.0 || vv > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + vv + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = u * (sz * akz) + vv * (sz * bkz) + w * (sz * ckz);
        let t = t_scaled / det;
        if !(t > self.t_min && t < t_max) {
            return None;
        }
        Some((t, [u / det, vv / det, w / det]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn no_ray_slips_through_a_shared_edge() {
        // A unit square split on its diagonal; rays aimed exactly at the diagonal must hit at
        // least one half.
        let q = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let t1 = [q[0], q[1], q[2]];
        let t2 = [q[0], q[2], q[3]];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for _ in 0..5000 {
            let s: f64 = rng.gen_range(0.01..0.99);
            let target = DVec3::new(s, s, 0.0);
            let origin = DVec3::new(rng.gen(), rng.gen(), rng.gen::<f64>() + 0.5) * 3.0;
            let dir = (target - origin).normalize();
            let ray = WatertightRay::new(origin, dir, 0.0);
            assert!(
                ray.hit(&t1, 100.0).is_some() || ray.hit(&t2, 100.0).is_some(),
                "ray through the diagonal at {s} missed both halves"
            );
        }
    }

    #[test]
    fn distance_and_weights() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let r = WatertightRay::new(DVec3::new(0.25, 0.25, 2.0), -DVec3::Z, 0.0);
        let (t, w) = r.hit(&p, 10.0).unwrap();
        // Exact in binary: every value is a small dyadic fraction.
        assert_eq!(t, 2.0);
        assert_eq!(w, [0.5, 0.25, 0.25]);
        assert!(r.hit(&p, 1.5).is_none(), "beyond t_max");
        // Seen from below: still hit (both sides count).
        let r = WatertightRay::new(DVec3::new(0.25, 0.25, -2.0), DVec3::Z, 0.0);
        assert!(r.hit(&p, 10.0).is_some());
    }
}
