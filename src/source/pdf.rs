//! Emission distributions over directions (`mkpmap -dp`): the radiance a source partition
//! (or a port partition) sends into each direction of its aperture, sampled on a grid of
//! `-dp` cells per steradian, integrated to the partition's flux and inverted to draw photon
//! directions in proportion to it, as RADIANCE's `initPhotonEmission`/`emitPhoton` do.
//!
//! The aperture is a cone about an axis; its cells are uniform in cos(theta) and phi about
//! the axis (equal solid angles). Each cell is evaluated once at a jittered direction;
//! photons pick a cell with probability proportional to its value (channel mean) and a
//! direction uniform in it, so bright parts of a sky emit more photons of equal flux.

use crate::material::Rgb;
use glam::DVec3;
use std::f64::consts::PI;

/// Most cells of one distribution (bounds memory and set-up time for extreme `-dp`).
pub const MAX_CELLS: usize = 1 << 20;

/// A cone of directions: unit axis and the cosine of its half angle (0: a hemisphere,
/// -1: the whole sphere).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aperture {
    pub axis: DVec3,
    pub cos_max: f64,
}

impl Aperture {
    /// Solid angle of the cone.
    pub fn solid_angle(&self) -> f64 {
        2.0 * PI * (1.0 - self.cos_max.clamp(-1.0, 1.0))
    }
}

#[derive(Clone, Copy, Debug)]
struct PdfCell {
    theta: u32,
    phi: u32,
    /// The value (single precision: a photon's colour needs no more).
    value: [f32; 3],
    /// Cumulative channel mean of values up to and including this cell.
    cdf: f64,
}

impl PdfCell {
    fn value(&self) -> Rgb {
        Rgb::new(
            self.value[0] as f64,
            self.value[1] as f64,
            self.value[2] as f64,
        )
    }
}

/// A sampled emission distribution over an aperture.
#[derive(Clone, Debug)]
pub struct DirectionPdf {
    aperture: Aperture,
    frame: (DVec3, DVec3),
    n_theta: u32,
    n_phi: u32,
    /// Cells with a nonzero value only.
    cells: Vec<PdfCell>,
    /// Integral of the value over the aperture.
    integral: Rgb,
}

/// Grid size for `samples_per_sr` cells per steradian over `aperture` (RADIANCE's: theta
/// and phi counts in the ratio 1 : pi, at least one each).
pub fn grid(aperture: &Aperture, samples_per_sr: f64) -> (u32, u32) {
    let scale = 1.0 - aperture.cos_max.clamp(-1.0, 1.0);
    let du = (samples_per_sr.max(0.0) * 2.0 * scale).sqrt();
    let mut nt = ((du + 0.5) as u32).max(1);
    let mut np = ((PI * du + 0.5) as u32).max(1);
    while (nt as usize) * (np as usize) > MAX_CELLS {
        nt = (nt / 2).max(1);
        np = (np / 2).max(1);
    }
    (nt, np)
}

impl DirectionPdf {
    /// Evaluates `value(direction)` once per cell, at the cell position `jitter(cell)` in
    /// [0, 1)^2 (RADIANCE jitters; (0.5, 0.5) gives cell centres). Values are clamped to be
    /// non-negative; cells of zero value are never sampled.
    pub fn build(
        aperture: Aperture,
        samples_per_sr: f64,
        mut jitter: impl FnMut() -> (f64, f64),
        mut value: impl FnMut(DVec3) -> Rgb,
    ) -> DirectionPdf {
        let (n_theta, n_phi) = grid(&aperture, samples_per_sr);
        let frame = crate::sampling::basis(aperture.axis);
        let mut pdf = DirectionPdf {
            aperture,
            frame,
            n_theta,
            n_phi,
            cells: Vec::new(),
            integral: Rgb::BLACK,
        };
        let mut acc = 0.0;
        let mut sum = Rgb::BLACK;
        for t in 0..n_theta {
            for p in 0..n_phi {
                let (a, b) = jitter();
                let d = pdf.direction(t, p, a, b);
                let v = value(d).map(|c| if c.is_finite() { c.max(0.0) } else { 0.0 });
                if v.avg() > 0.0 {
                    acc += v.avg();
                    sum += v;
                    pdf.cells.push(PdfCell {
                        theta: t,
                        phi: p,
                        value: [v.r as f32, v.g as f32, v.b as f32],
                        cdf: acc,
                    });
                }
            }
        }
        let d_omega = aperture.solid_angle() / (n_theta as f64 * n_phi as f64);
        pdf.integral = sum * d_omega;
        pdf
    }

    /// The integral of the value over the aperture (radiance times cosine: the flux per
    /// unit area of an emitting partition).
    pub fn integral(&self) -> Rgb {
        self.integral
    }

    /// Cells per (theta, phi).
    pub fn resolution(&self) -> (u32, u32) {
        (self.n_theta, self.n_phi)
    }

    /// A direction drawn in proportion to the value, with the value of its cell; `None`
    /// when everything is zero. `u` are three uniform numbers in [0, 1).
    pub fn sample(&self, u: [f64; 3]) -> Option<(DVec3, Rgb)> {
        let total = self.cells.last()?.cdf;
        let x = u[0] * total;
        let k = self.cells.partition_point(|c| c.cdf <= x);
        let c = self.cells[k.min(self.cells.len() - 1)];
        Some((self.direction(c.theta, c.phi, u[1], u[2]), c.value()))
    }

    /// Number of cells with a nonzero value.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The direction at the centre of nonzero cell `k`.
    pub fn cell_direction(&self, k: usize) -> DVec3 {
        let c = self.cells[k];
        self.direction(c.theta, c.phi, 0.5, 0.5)
    }

    /// This distribution with only the nonzero cells `keep` accepts (by their index among
    /// the nonzero cells): e.g. the directions a port partition sees the source along.
    pub fn masked(&self, mut keep: impl FnMut(usize) -> bool) -> DirectionPdf {
        let mut cells = Vec::new();
        let mut acc = 0.0;
        let mut sum = Rgb::BLACK;
        for (k, c) in self.cells.iter().enumerate() {
            if keep(k) {
                let v = c.value();
                acc += v.avg();
                sum += v;
                cells.push(PdfCell { cdf: acc, ..*c });
            }
        }
        let d_omega = self.aperture.solid_angle() / (self.n_theta as f64 * self.n_phi as f64);
        DirectionPdf {
            cells,
            integral: sum * d_omega,
            ..*self
        }
    }

    fn direction(&self, t: u32, p: u32, a: f64, b: f64) -> DVec3 {
        let scale = 1.0 - self.aperture.cos_max.clamp(-1.0, 1.0);
        let cos_t = 1.0 - (t as f64 + a) * scale / self.n_theta as f64;
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * PI * (p as f64 + b) / self.n_phi as f64;
        let (e1, e2) = self.frame;
        (self.aperture.axis * cos_t + (e1 * phi.cos() + e2 * phi.sin()) * sin_t).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_over_a_hemisphere_integrates_to_pi() {
        let a = Aperture {
            axis: DVec3::Z,
            cos_max: 0.0,
        };
        let pdf = DirectionPdf::build(a, 1000.0, || (0.5, 0.5), |d| Rgb::gray(d.z));
        // RADIANCE's grid for 1000/sr over 2 pi sr: 45 x 140 cells.
        assert_eq!(pdf.resolution(), (45, 140));
        // Midpoint rule in cos(theta) of a linear integrand: exact up to rounding.
        assert!(
            (pdf.integral().avg() - PI).abs() < 1e-9,
            "{:?}",
            pdf.integral()
        );
        // Samples follow the cosine: the mean of cos is 2/3 for a cosine distribution.
        let mut rng = crate::sampling::stream(3, 0, 0);
        let n = 20000;
        let mut sum = 0.0;
        for _ in 0..n {
            use rand::Rng;
            let (d, _) = pdf.sample([rng.gen(), rng.gen(), rng.gen()]).unwrap();
            assert!(d.z >= -1e-12);
            sum += d.z;
        }
        // Standard deviation of cos under the cosine law is 0.236: 4 sigma / sqrt(n) < 0.007.
        assert!((sum / n as f64 - 2.0 / 3.0).abs() < 0.007);
    }

    #[test]
    fn tiny_cones_get_one_cell_and_zero_values_none() {
        let a = Aperture {
            axis: DVec3::X,
            cos_max: 0.25f64.to_radians().cos(),
        };
        let pdf = DirectionPdf::build(a, 1000.0, || (0.5, 0.5), |_| Rgb::gray(2.0));
        assert_eq!(pdf.resolution(), (1, 1));
        assert!((pdf.integral().avg() - 2.0 * a.solid_angle()).abs() < 1e-15);
        let (d, v) = pdf.sample([0.1, 0.2, 0.3]).unwrap();
        assert!(d.x >= a.cos_max && v.avg() == 2.0);
        let dark = DirectionPdf::build(a, 10.0, || (0.5, 0.5), |_| Rgb::BLACK);
        assert!(dark.sample([0.5; 3]).is_none() && dark.integral().avg() == 0.0);
    }
}
