//! The focusing caustic of the suite: a linear Fresnel concentrator (flat mirror strips,
//! each tilted to throw the sun onto one receiver strip overhead) and its irradiance profile
//! across the receiver in closed form.
//!
//! Geometry (metres; the scene is invariant along y over the strips' length). The sun
//! (angular radius `alpha`) stands at the zenith. `2 n` mirror strips lie along y with their
//! centres at `x = +-c_j`, z = 0; strip j is tilted about its axis by
//! `delta_j = atan(c_j / F) / 2` so that the sun's centre reflects from its centre to the
//! receiver's axis (0, F). A strip's half width `h_j = (W/2) cos(2 delta_j) / cos(delta_j)`
//! makes its geometric band on the receiver exactly `|x| <= W/2` (a point `s` along the strip
//! lands at `x = s cos(delta) / cos(2 delta)`), so every band shares the same edges and the
//! profile is a plateau of `2 n` overlapping bands with rims the sun's disc blurs.
//!
//! The receiver (height `F`, facing down) at `x` sees strip j's edges along the directions
//! of travel `psi_-`, `psi_+` (angles in the x-z plane), and the reflected sun as a disc of
//! radius `alpha` about `psi_r = pi/2 + 2 delta_j`. The irradiance is the mirror's
//! reflectance times the radiance over the part of the disc between the two edges, weighted
//! by the incidence cosine `sin(psi)`; with `u = psi - psi_r`, `t = u / alpha`:
//!
//! `E_j(x) = rho E_n [sin(psi_r) (G(t_hi) - G(t_lo)) + alpha cos(psi_r) (H(t_hi) - H(t_lo))]`
//!
//! where `E_n` is the sun's normal irradiance, `G(t) = (t sqrt(1-t^2) + asin t) / pi` (the
//! share of a unit disc below the chord at `t`) and `H(t) = -2 (1-t^2)^(3/2) / (3 pi)` (its
//! first moment), t clamped to [-1, 1]. The small-angle steps (the disc flat in (psi, y)
//! coordinates, `sin u = u`, `cos u = 1`) are exact to `O(alpha^2)`, 8e-5 at 0.5 degrees;
//! the unit tests compare it with a brute-force integration over the sun's disc. On the
//! plateau it is `rho E_n sum_j cos(2 delta_j)`.

use std::f64::consts::PI;

/// One mirror strip: centre `x`, tilt about y (positive tips the normal towards -x) and half
/// width across the strip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    pub centre: f64,
    pub tilt: f64,
    pub half_width: f64,
}

impl Strip {
    /// The strip's two edges in the x-z plane, lower `s` first.
    pub fn edges(&self) -> [[f64; 2]; 2] {
        let (s, c) = self.tilt.sin_cos();
        let h = self.half_width;
        [[self.centre - h * c, -h * s], [self.centre + h * c, h * s]]
    }

    /// Unit normal (x, z), facing up.
    pub fn normal(&self) -> [f64; 2] {
        [-self.tilt.sin(), self.tilt.cos()]
    }
}

/// The concentrator of the `focus` scenes.
#[derive(Debug, Clone, PartialEq)]
pub struct Concentrator {
    /// Receiver height `F`.
    pub height: f64,
    /// Width `W` of every strip's geometric band on the receiver.
    pub band: f64,
    /// The sun's angular radius (radians).
    pub alpha: f64,
    /// The sun's radiance (W/sr/m^2, every channel).
    pub sun_radiance: f64,
    /// The strips' reflectance.
    pub rho: f64,
    /// Strip centres on the +x side (mirrored to -x).
    pub centres: Vec<f64>,
    /// The strips' length along y (centred on y = 0).
    pub length: f64,
    /// The receiver's half width in x (wider than the band and its rims).
    pub receiver_half: f64,
    /// How far the receiver reaches beyond the strips' ends in y (so that nothing spills).
    pub receiver_overhang: f64,
    /// The receiver's reflectance (nearly black: its light reflected back by the strips
    /// would be a caustic too).
    pub receiver_rho: f64,
}

/// The fraction of a unit disc below the chord at `t` (clamped), less 1/2.
fn chord_share(t: f64) -> f64 {
    let t = t.clamp(-1.0, 1.0);
    (t * (1.0 - t * t).sqrt() + t.asin()) / PI
}

/// The first moment (`integral of t` over the disc below the chord at `t`, per disc area).
fn chord_moment(t: f64) -> f64 {
    let t = t.clamp(-1.0, 1.0);
    -2.0 * (1.0 - t * t).powf(1.5) / (3.0 * PI)
}

impl Concentrator {
    /// The suite's concentrator: F = 1.5, W = 0.3, a sun of 1 degree diameter and radiance
    /// 1000, 3 x 2 strips of reflectance 0.9 centred at 0.45, 0.8 and 1.15, 0.6 long. The
    /// centres leave gaps that no sun ray or reflected ray crosses another strip in (the
    /// unit tests check it), and the innermost clears the receiver's shadow.
    pub fn standard() -> Concentrator {
        Concentrator {
            height: 1.5,
            band: 0.3,
            alpha: 0.5f64.to_radians(),
            sun_radiance: 1000.0,
            rho: 0.9,
            centres: vec![0.45, 0.8, 1.15],
            length: 0.6,
            receiver_half: 0.2,
            receiver_overhang: 0.05,
            receiver_rho: 0.001,
        }
    }

    /// Every strip, -x side first.
    pub fn strips(&self) -> Vec<Strip> {
        let mut all: Vec<f64> = self.centres.iter().rev().map(|c| -c).collect();
        all.extend(self.centres.iter().copied());
        all.into_iter()
            .map(|c| {
                let tilt = (c / self.height).atan() / 2.0;
                Strip {
                    centre: c,
                    tilt,
                    half_width: self.band / 2.0 * (2.0 * tilt).cos() / tilt.cos(),
                }
            })
            .collect()
    }

    /// The sun's irradiance on a surface facing it (`L Omega`).
    pub fn sun_normal_irradiance(&self) -> f64 {
        self.sun_radiance * 2.0 * PI * (1.0 - self.alpha.cos())
    }

    /// Caustic irradiance on the receiver's underside at `x` (away from the strips' ends).
    pub fn caustic(&self, x: f64) -> f64 {
        let f = self.height;
        let sum: f64 = self
            .strips()
            .iter()
            .map(|s| {
                let psi_r = PI / 2.0 + 2.0 * s.tilt;
                let [a, b] = s.edges().map(|q| (f - q[1]).atan2(x - q[0]));
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                let (t_lo, t_hi) = ((lo - psi_r) / self.alpha, (hi - psi_r) / self.alpha);
                psi_r.sin() * (chord_share(t_hi) - chord_share(t_lo))
                    + self.alpha * psi_r.cos() * (chord_moment(t_hi) - chord_moment(t_lo))
            })
            .sum();
        self.rho * self.sun_normal_irradiance() * sum
    }

    /// The plateau's irradiance, where every strip's reflected sun is seen whole.
    pub fn plateau(&self) -> f64 {
        let cosines: f64 = self.strips().iter().map(|s| (2.0 * s.tilt).cos()).sum();
        self.rho * self.sun_normal_irradiance() * cosines
    }

    /// Half width of one strip's rim on the receiver: the sun's disc seen over the slant
    /// distance `l = F / cos(2 delta)`, projected at elevation `pi/2 - 2 delta`.
    pub fn rim_half_width(&self, s: &Strip) -> f64 {
        let c2 = (2.0 * s.tilt).cos();
        self.alpha * self.height / c2 / c2
    }

    /// Half width of the plateau (every band's inner rim edge).
    pub fn plateau_half_width(&self) -> f64 {
        let widest = self
            .strips()
            .iter()
            .map(|s| self.rim_half_width(s))
            .fold(0.0, f64::max);
        self.band / 2.0 - widest
    }

    /// Half width of the lit part of the receiver (every band's outer rim edge).
    pub fn lit_half_width(&self) -> f64 {
        self.band - self.plateau_half_width()
    }

    /// Flux the strips reflect (all of it reaches the receiver's underside): the sun's
    /// normal irradiance times `cos(delta)` on each tilted strip, over its area.
    pub fn reflected_flux(&self) -> f64 {
        let e_n = self.sun_normal_irradiance();
        self.strips()
            .iter()
            .map(|s| self.rho * e_n * s.tilt.cos() * 2.0 * s.half_width * self.length)
            .sum()
    }

    /// The scene as RADIANCE text: the sun, the strips, the receiver (facing down).
    pub fn rad(&self) -> String {
        let mut rad = format!(
            "void light sunlum\n0\n0\n3 {l} {l} {l}\n\nsunlum source sun\n0\n0\n4 0 0 1 {}\n\n",
            2.0 * self.alpha.to_degrees(),
            l = self.sun_radiance
        );
        let rho = self.rho;
        rad += &format!("void mirror strip_mirror\n0\n0\n3 {rho} {rho} {rho}\n\n");
        let y = self.length / 2.0;
        for (k, s) in self.strips().iter().enumerate() {
            let [a, b] = s.edges();
            // Counter-clockwise seen from above: the normal faces up.
            rad += &format!(
                "strip_mirror polygon strip{k}\n0\n0\n12 {} {} {} {} {} {} {} {} {} {} {} {}\n\n",
                a[0], -y, a[1], b[0], -y, b[1], b[0], y, b[1], a[0], y, a[1]
            );
        }
        let r = self.receiver_rho;
        rad += &format!("void plastic receiver_mat\n0\n0\n5 {r} {r} {r} 0 0\n\n");
        let (x, y, z) = (self.receiver_half, y + self.receiver_overhang, self.height);
        // Clockwise seen from above: the normal faces the strips.
        rad += &format!(
            "receiver_mat polygon receiver\n0\n0\n12 {m} {my} {z} {m} {y} {z} {x} {y} {z} {x} {my} {z}\n\n",
            m = -x,
            my = -y
        );
        rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether the ray `p + s d` (s > 0) crosses the segment `a`-`b`.
    fn crosses(p: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[1] * e[0] - d[0] * e[1];
        if den.abs() < 1e-15 {
            return false;
        }
        let r = [a[0] - p[0], a[1] - p[1]];
        let s = (r[1] * e[0] - r[0] * e[1]) / den;
        let u = (d[0] * r[1] - d[1] * r[0]) / den;
        s > 1e-9 && (0.0..=1.0).contains(&u)
    }

    #[test]
    fn no_strip_shades_or_blocks_another_and_every_band_lands_on_the_receiver() {
        let c = Concentrator::standard();
        let strips = c.strips();
        let f = c.height;
        for (i, s) in strips.iter().enumerate() {
            let [a, b] = s.edges();
            for k in 0..=100 {
                let w = k as f64 / 100.0;
                let q = [a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w];
                for j in -4..=4 {
                    let u = c.alpha * j as f64 / 4.0;
                    // Back towards the sun, and along the reflected ray.
                    let to_sun = [-u.sin(), u.cos()];
                    let psi = PI / 2.0 + 2.0 * s.tilt + u;
                    let out = [psi.cos(), psi.sin()];
                    for (m, o) in strips.iter().enumerate() {
                        if m != i {
                            let [oa, ob] = o.edges();
                            assert!(!crosses(q, to_sun, oa, ob), "strip {m} shades {i}");
                            assert!(!crosses(q, out, oa, ob), "strip {m} blocks {i}");
                        }
                    }
                    // The receiver's shadow misses the strip; the reflected ray lands on it
                    // within the lit half width.
                    let shadow = q[0] + (f - q[1]) * to_sun[0] / to_sun[1];
                    assert!(shadow.abs() > c.receiver_half, "strip {i} in the shadow");
                    let land = q[0] + (f - q[1]) * out[0] / out[1];
                    assert!(land.abs() <= c.lit_half_width() + 1e-3, "{land}");
                }
            }
        }
        assert!(c.lit_half_width() < c.receiver_half);
        // Along y the disc spreads a strip's light by at most l alpha: under the overhang.
        let l_max = strips
            .iter()
            .map(|s| f / (2.0 * s.tilt).cos())
            .fold(0.0, f64::max);
        assert!(l_max * c.alpha < c.receiver_overhang);
    }

    #[test]
    fn every_band_spans_the_same_width() {
        let c = Concentrator::standard();
        for s in c.strips() {
            // The centre of the sun reflected from each edge lands at +-W/2.
            let psi = PI / 2.0 + 2.0 * s.tilt;
            let mut lands: Vec<f64> = s
                .edges()
                .iter()
                .map(|q| q[0] + (c.height - q[1]) * psi.cos() / psi.sin())
                .collect();
            lands.sort_by(f64::total_cmp);
            assert!((lands[0] + c.band / 2.0).abs() < 1e-12, "{lands:?}");
            assert!((lands[1] - c.band / 2.0).abs() < 1e-12, "{lands:?}");
        }
    }

    /// The receiver's irradiance at (x, 0, F) by brute force: the sun's disc sampled on an
    /// `n x n` grid of directions, each reflected by each strip in 3-D and traced back from
    /// the receiver point to the strip's rectangle, weighted by its incidence cosine.
    fn brute_force(c: &Concentrator, x: f64, n: usize) -> f64 {
        let (mut inside, mut sum) = (0usize, 0.0);
        let strips = c.strips();
        let tan_a = c.alpha.tan();
        for i in 0..n {
            for j in 0..n {
                let a = tan_a * (2.0 * (i as f64 + 0.5) / n as f64 - 1.0);
                let b = tan_a * (2.0 * (j as f64 + 0.5) / n as f64 - 1.0);
                if a * a + b * b > tan_a * tan_a {
                    continue;
                }
                inside += 1;
                let len = (a * a + b * b + 1.0).sqrt();
                let travel = [-a / len, -b / len, -1.0 / len];
                for s in &strips {
                    let [nx, nz] = s.normal();
                    let dn = travel[0] * nx + travel[2] * nz;
                    let r = [
                        travel[0] - 2.0 * dn * nx,
                        travel[1],
                        travel[2] - 2.0 * dn * nz,
                    ];
                    // Back from (x, 0, F) along -r to the strip's plane.
                    let p = [x - s.centre, 0.0, c.height];
                    let t = (p[0] * nx + p[2] * nz) / (r[0] * nx + r[2] * nz);
                    let q = [p[0] - t * r[0], -t * r[1], p[2] - t * r[2]];
                    let along = q[0] * s.tilt.cos() + q[2] * s.tilt.sin();
                    if t > 0.0 && along.abs() <= s.half_width && q[1].abs() <= c.length / 2.0 {
                        sum += r[2];
                    }
                }
            }
        }
        c.rho * c.sun_normal_irradiance() * sum / inside as f64
    }

    #[test]
    fn closed_form_matches_a_brute_force_integration_over_the_sun() {
        // Grid of 400 x 400 directions: the disc's rim is resolved to 1/400 of its diameter,
        // so a cut through a band's rim is good to about 0.3 % of one band (0.06 % of the
        // plateau); the closed form's own small-angle error is alpha^2 ~ 1e-4.
        let c = Concentrator::standard();
        let plateau = c.plateau();
        let lit = c.lit_half_width();
        for x in [
            0.0,
            0.05,
            0.12,
            0.135,
            0.14,
            0.15,
            0.155,
            0.16,
            lit,
            lit + 0.01,
        ] {
            let exact = c.caustic(x);
            let brute = brute_force(&c, x, 400);
            assert!(
                (exact - brute).abs() < 2e-3 * plateau,
                "x = {x}: closed form {exact}, brute force {brute}"
            );
        }
    }

    #[test]
    fn profile_is_a_plateau_with_symmetric_rims() {
        let c = Concentrator::standard();
        let p = c.plateau();
        // rho E_n sum cos(2 delta) = 0.9 x 0.2392 x 5.268 (3 cosines each side).
        assert!((p / (c.rho * c.sun_normal_irradiance()) - 5.2676).abs() < 1e-3);
        // The rim half widths are first order in alpha: 1 mm inside them the plateau holds.
        for x in [0.0, 0.07, c.plateau_half_width() - 1e-3] {
            assert!(
                (c.caustic(x) / p - 1.0).abs() < 1e-12,
                "{x}: {}",
                c.caustic(x) / p
            );
            assert!((c.caustic(-x) / p - 1.0).abs() < 1e-12, "{x}");
        }
        // At the band's edge W/2 each disc is cut through its centre: half of each strip
        // (to first order in alpha: the cosine moment shifts it slightly).
        assert!((c.caustic(c.band / 2.0) / p - 0.5).abs() < 0.02);
        assert!((c.caustic(c.band / 2.0) - c.caustic(-c.band / 2.0)).abs() < 1e-9 * p);
        assert_eq!(c.caustic(c.lit_half_width() + 1e-3), 0.0);
        // Monotone across the rim.
        let mut last = p;
        for k in 0..=100 {
            let x = c.plateau_half_width()
                + (c.lit_half_width() - c.plateau_half_width()) * k as f64 / 100.0;
            let e = c.caustic(x);
            assert!(e <= last + 1e-12, "{x}");
            last = e;
        }
    }

    #[test]
    fn reflected_flux_is_the_profile_integrated_over_the_receiver() {
        // Integrating E(x) over x (midpoint, 20000 steps over the lit width) times the strip
        // length gives the reflected flux, up to the cosine spread over the disc (alpha^2).
        let c = Concentrator::standard();
        let lit = c.lit_half_width();
        let n = 20_000;
        let dx = 2.0 * lit / n as f64;
        let integral: f64 = (0..n)
            .map(|i| c.caustic(-lit + (i as f64 + 0.5) * dx) * dx)
            .sum::<f64>()
            * c.length;
        let flux = c.reflected_flux();
        assert!((integral / flux - 1.0).abs() < 1e-3, "{integral} vs {flux}");
    }

    #[test]
    fn scene_text_holds_the_sun_strips_and_receiver() {
        let c = Concentrator::standard();
        let rad = c.rad();
        assert!(rad.contains("sunlum source sun\n0\n0\n4 0 0 1 1"));
        assert_eq!(rad.matches("strip_mirror polygon").count(), 6);
        assert_eq!(rad.matches("receiver_mat polygon receiver").count(), 1);
    }
}
