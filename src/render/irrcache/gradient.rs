//! From a hemisphere of samples to a record's value and rotational gradient (the
//! translational gradient comes from the mesh of the sample points, `hessian.rs`, as in
//! RADIANCE 5+).
//!
//! Rotation: turning the normal tilts the cosine weight. For the mean radiance over the
//! cosine-weighted hemisphere, estimated by `N` samples of brightness `L_k` in directions
//! `d_k`, the derivative is `G_r = 1/N sum L_k (n x d_k) / (n . d_k)`, each sample's
//! `tan(theta)` times its azimuthal direction turned by 90 degrees (RADIANCE's
//! `ambdirgrad`). It is returned relative to the mean's brightness, as records keep it.

use crate::material::{Rgb, FTINY};
use glam::DVec3;

/// One hemisphere of samples: `values[k]` seen in unit direction `directions[k]`.
pub struct Hemisphere<'a> {
    pub normal: DVec3,
    pub values: &'a [Rgb],
    pub directions: &'a [DVec3],
}

/// What a hemisphere's values give a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Mean radiance over the divisions.
    pub mean: Rgb,
    /// Relative rotational gradient.
    pub dir_gradient: DVec3,
}

/// The hemisphere's mean and relative rotational gradient.
pub fn estimate(h: &Hemisphere<'_>) -> Estimate {
    let cells = h.values.len().max(1) as f64;
    let mean = h.values.iter().fold(Rgb::BLACK, |s, v| s + *v) / cells;
    let b = mean.bright();
    if b <= FTINY || h.directions.len() != h.values.len() {
        return Estimate {
            mean,
            dir_gradient: DVec3::ZERO,
        };
    }
    let n = h.normal;
    let mut rot = DVec3::ZERO;
    for (v, d) in h.values.iter().zip(h.directions) {
        let cos = n.dot(*d);
        if cos > FTINY {
            rot += n.cross(*d) * (v.bright() / cos);
        }
    }
    Estimate {
        mean,
        dir_gradient: rot / (cells * b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::square_cosine;

    /// A hemisphere sampled once per cell, at the cell's centre or jittered by `rng`, of
    /// a scene given as radiance per direction.
    fn sample(
        normal: DVec3,
        ns: usize,
        scene: impl Fn(DVec3) -> f64,
        mut rng: Option<&mut rand_pcg::Pcg64>,
    ) -> (Vec<Rgb>, Vec<DVec3>) {
        use rand::Rng;
        let mut values = Vec::new();
        let mut directions = Vec::new();
        for i in 0..ns {
            for j in 0..ns {
                let (u1, u2) = match rng.as_deref_mut() {
                    Some(r) => (r.gen(), r.gen()),
                    None => (0.5, 0.5),
                };
                let d = square_cosine(normal, i, j, ns, u1, u2);
                values.push(Rgb::gray(scene(d)));
                directions.push(d);
            }
        }
        (values, directions)
    }

    #[test]
    fn uniform_sky_has_no_gradient() {
        let (values, directions) = sample(DVec3::Z, 14, |_| 2.0, None);
        let e = estimate(&Hemisphere {
            normal: DVec3::Z,
            values: &values,
            directions: &directions,
        });
        assert!((e.mean.avg() - 2.0).abs() < 1e-12);
        assert!(e.dir_gradient.length() < 1e-12);
    }

    #[test]
    fn rotational_gradient_of_a_linear_sky() {
        // L(w) = 1 + g . w: the cosine-weighted mean about n is 1 + (2/3) g . n, so turning
        // n about axis a changes it at (2/3) g . (a x n), i.e. G_r = (2/3) (n x g). The
        // estimator is unbiased for jittered samples (tan(theta) against the cosine
        // density), so the mean of 400 jittered 10 x 10 hemispheres must fall within 4
        // standard errors (from their own spread) of it.
        use rand::SeedableRng;
        let g = DVec3::new(0.3, -0.2, 0.1);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let reps = 400;
        let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
        let mean = 1.0 + (2.0 / 3.0) * g.z;
        for _ in 0..reps {
            let (values, directions) = sample(DVec3::Z, 10, |w| 1.0 + g.dot(w), Some(&mut rng));
            let e = estimate(&Hemisphere {
                normal: DVec3::Z,
                values: &values,
                directions: &directions,
            });
            // Back to absolute units: the relative gradient times the hemisphere's mean.
            let x = e.dir_gradient * e.mean.bright();
            sum += x;
            sum2 += x * x;
        }
        let m = sum / reps as f64;
        let se = ((sum2 / reps as f64 - m * m) / (reps - 1) as f64).max(DVec3::ZERO);
        let se = DVec3::new(se.x.sqrt(), se.y.sqrt(), se.z.sqrt());
        let expect = DVec3::Z.cross(g) * (2.0 / 3.0);
        for k in 0..2 {
            assert!(
                (m[k] - expect[k]).abs() < 4.0 * se[k] + 1e-12,
                "{m:?} vs {expect:?} (standard errors {se:?}, mean {mean})"
            );
        }
        assert!(
            se.x < 0.05 * expect.length(),
            "the test must be able to fail"
        );
    }
}
