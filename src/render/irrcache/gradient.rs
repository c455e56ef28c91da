//! From a stratified hemisphere of samples to a record's value, radius and gradients
//! (Ward & Heckbert, "Irradiance Gradients", 1992, derived here for the mean radiance
//! over the cosine-weighted hemisphere that the ambient calculation returns).
//!
//! The hemisphere about normal `n` (tangents `u`, `v` from [`crate::sampling::basis`]) is
//! cut into `nt` strata of equal `sin^2(theta)` by `np` strata of `phi`, as
//! [`crate::sampling::stratified_cosine`] samples it; each cell has one value and the
//! distance its sample travelled. With `L` the brightness of a cell:
//!
//! * rotation: `G_r = 1/(nt np) sum L tan(theta) (n x t(phi))`, the derivative of the
//!   mean when the normal turns (the cosine weight tilts; the horizon adds nothing), with
//!   `tan(theta)` averaged over the stratum and `phi` at its centre;
//! * translation: moving the point shifts the cell boundaries over the scene. A boundary
//!   of constant theta between cells `i-1` and `i` (azimuth width `2 pi / np`) adds
//!   `t(phi) (L_i - L_{i-1}) sin(theta) cos^2(theta) (2 / np) / r`; a boundary of
//!   constant phi between cells `j-1` and `j` adds
//!   `w(phi) (L_j - L_{j-1}) (sin(theta+) - sin(theta-)) / (pi r)`, with `r` the nearer of
//!   the two cells' distances (an occluding edge moves with the nearer surface) and `w`
//!   the azimuthal direction at the boundary.
//!
//! Both gradients are returned relative to the mean's brightness, as records keep them.

use crate::material::{Rgb, FTINY};
use crate::sampling::basis;
use glam::DVec3;
use std::f64::consts::PI;

/// One stratified hemisphere: `values[i * np + j]` and `distances[i * np + j]` for
/// theta stratum `i` and phi stratum `j` (distances infinite for escaping rays).
pub struct Hemisphere<'a> {
    pub normal: DVec3,
    pub nt: usize,
    pub np: usize,
    pub values: &'a [Rgb],
    pub distances: &'a [f64],
}

/// What a hemisphere gives a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Mean radiance over the cells.
    pub mean: Rgb,
    /// Harmonic mean of the sample distances (infinite when every ray escaped).
    pub harmonic_distance: f64,
    /// Relative translational and rotational gradients.
    pub pos_gradient: DVec3,
    pub dir_gradient: DVec3,
}

/// The hemisphere's mean, harmonic mean distance and relative gradients.
pub fn estimate(h: &Hemisphere<'_>) -> Estimate {
    let (nt, np) = (h.nt, h.np);
    let cells = (nt * np).max(1);
    let mean = h.values.iter().fold(Rgb::BLACK, |s, v| s + *v) / cells as f64;
    let inverse_sum: f64 = h
        .distances
        .iter()
        .map(|&d| {
            if d > FTINY && d.is_finite() {
                1.0 / d
            } else {
                0.0
            }
        })
        .sum();
    let harmonic_distance = if inverse_sum > 0.0 {
        cells as f64 / inverse_sum
    } else {
        f64::INFINITY
    };
    let b = mean.bright();
    if b <= FTINY || nt == 0 || np == 0 {
        return Estimate {
            mean,
            harmonic_distance,
            pos_gradient: DVec3::ZERO,
            dir_gradient: DVec3::ZERO,
        };
    }
    let (u, v) = basis(h.normal);
    let n = h.normal;
    let at = |i: usize, j: usize| h.values[i * np + j].bright();
    let dist = |i: usize, j: usize| h.distances[i * np + j];
    let near = |a: f64, b: f64| {
        let r = a.min(b);
        if r > FTINY {
            r
        } else {
            FTINY
        }
    };
    // sin(theta) at the start of stratum i: sin^2 = i / nt.
    let sin_edge = |i: usize| (i as f64 / nt as f64).sqrt();
    let dir_of = |phi: f64| u * phi.cos() + v * phi.sin();
    // tan(theta) averaged over each stratum (it diverges at the horizon, where a midpoint
    // value would fall short): the integral of sqrt(s / (1 - s)) over s = sin^2(theta) is
    // asin(sqrt(s)) - sqrt(s (1 - s)).
    let tan_integral = |s: f64| s.sqrt().asin() - (s * (1.0 - s)).max(0.0).sqrt();
    let tan_mean: Vec<f64> = (0..nt)
        .map(|i| {
            let (a, b) = (i as f64 / nt as f64, (i + 1) as f64 / nt as f64);
            (tan_integral(b) - tan_integral(a)) * nt as f64
        })
        .collect();
    let mut rot = DVec3::ZERO;
    let mut trans = DVec3::ZERO;
    for j in 0..np {
        let phi_c = 2.0 * PI * (j as f64 + 0.5) / np as f64;
        let t = dir_of(phi_c);
        let mut rot_sum = 0.0;
        let mut theta_sum = 0.0;
        for (i, tan) in tan_mean.iter().enumerate() {
            rot_sum += at(i, j) * tan;
            if i > 0 {
                let s = sin_edge(i);
                let c2 = 1.0 - s * s;
                theta_sum += (at(i, j) - at(i - 1, j)) * s * c2 / near(dist(i, j), dist(i - 1, j));
            }
        }
        rot += n.cross(t) * rot_sum;
        trans += t * (theta_sum * 2.0 / np as f64);
        if np > 1 {
            // The boundary at the start of phi stratum j, between j-1 and j.
            let jm = (j + np - 1) % np;
            let phi_b = 2.0 * PI * j as f64 / np as f64;
            let w = dir_of(phi_b + 0.5 * PI);
            let mut phi_sum = 0.0;
            for i in 0..nt {
                let width = sin_edge(i + 1) - sin_edge(i);
                phi_sum += (at(i, j) - at(i, jm)) * width / near(dist(i, j), dist(i, jm));
            }
            trans += w * (phi_sum / PI);
        }
    }
    rot /= cells as f64;
    Estimate {
        mean,
        harmonic_distance,
        pos_gradient: trans / b,
        dir_gradient: rot / b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::stratified_cosine;

    /// A hemisphere sampled at cell centres of a scene given as radiance and distance
    /// per direction.
    fn sample(
        normal: DVec3,
        nt: usize,
        np: usize,
        scene: impl Fn(DVec3) -> (f64, f64),
    ) -> (Vec<Rgb>, Vec<f64>) {
        let mut values = Vec::new();
        let mut distances = Vec::new();
        for i in 0..nt {
            for j in 0..np {
                let d = stratified_cosine(normal, i, j, nt, np, 0.5, 0.5);
                let (l, r) = scene(d);
                values.push(Rgb::gray(l));
                distances.push(r);
            }
        }
        (values, distances)
    }

    #[test]
    fn uniform_sky_has_no_gradient() {
        let (values, distances) = sample(DVec3::Z, 8, 25, |_| (2.0, f64::INFINITY));
        let e = estimate(&Hemisphere {
            normal: DVec3::Z,
            nt: 8,
            np: 25,
            values: &values,
            distances: &distances,
        });
        assert!((e.mean.avg() - 2.0).abs() < 1e-12);
        assert!(e.pos_gradient.length() < 1e-12 && e.dir_gradient.length() < 1e-12);
        assert_eq!(e.harmonic_distance, f64::INFINITY);
    }

    #[test]
    fn rotational_gradient_of_a_linear_sky() {
        // L(w) = 1 + g . w: the cosine-weighted mean about n is 1 + (2/3) g . n, so turning
        // n about axis a changes it at (2/3) g . (a x n), i.e. G_r = (2/3) (n x g).
        // Tolerance: stratified midpoint quadrature of tan(theta)-weighted terms with 16 x
        // 50 cells; 3% of |G_r| covers its discretisation.
        let g = DVec3::new(0.3, -0.2, 0.1);
        let (values, distances) = sample(DVec3::Z, 16, 50, |w| (1.0 + g.dot(w), 1.0));
        let e = estimate(&Hemisphere {
            normal: DVec3::Z,
            nt: 16,
            np: 50,
            values: &values,
            distances: &distances,
        });
        let expect = DVec3::Z.cross(g) * (2.0 / 3.0) / e.mean.bright();
        assert!(
            (e.dir_gradient - expect).length() < 0.03 * expect.length(),
            "{:?} vs {expect:?}",
            e.dir_gradient
        );
    }

    #[test]
    fn translational_gradient_under_a_linear_ceiling() {
        // A ceiling at height h whose radiance grows linearly along x, L = a + b x: the
        // mean radiance seen from (x0, 0, 0) is a + b x0 (the offsets average out), so the
        // relative gradient is (b / a, 0, 0) at x0 = 0. Tolerance 10%: the estimator
        // differentiates cell boundaries with midpoint distances on 12 x 38 cells.
        let (a, b, h) = (1.0, 0.4, 0.5);
        let (values, distances) = sample(DVec3::Z, 12, 38, |w| {
            let r = h / w.z;
            (a + b * (r * w.x), r)
        });
        let e = estimate(&Hemisphere {
            normal: DVec3::Z,
            nt: 12,
            np: 38,
            values: &values,
            distances: &distances,
        });
        let expect = DVec3::new(b / a, 0.0, 0.0);
        assert!(
            (e.pos_gradient - expect).length() < 0.1 * expect.length(),
            "{:?} vs {expect:?}",
            e.pos_gradient
        );
    }
}
