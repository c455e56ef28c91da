//! Random numbers and sample patterns that do not depend on thread scheduling.
//!
//! Photon tracing and rendering must be deterministic for a given seed whatever the thread
//! count. So randomness is never drawn from a shared generator: every unit of work (a pixel,
//! a sensor point, a photon path) gets its own PCG stream, derived by hashing the user's seed
//! with the work item's index. Work can then be split across threads in any way.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::f64::consts::PI;

/// The generator used everywhere in the engine.
pub type SampleRng = Pcg64Mcg;

/// A per-work-item generator: the same `(seed, domain, index)` always gives the same stream.
/// `domain` separates uses (pixels vs. photons vs. prepass) so their streams never coincide.
pub fn stream(seed: u64, domain: u64, index: u64) -> SampleRng {
    let a = mix64(seed ^ 0x9E37_79B9_7F4A_7C15);
    let b = mix64(a ^ domain.wrapping_mul(0xD1B5_4A32_D192_ED03));
    let c = mix64(b ^ index.wrapping_mul(0xA24B_AED4_963E_E407));
    let d = mix64(c ^ 0x5851_F42D_4C95_7F2D);
    SampleRng::from_seed((((c as u128) << 64) | d as u128).to_le_bytes())
}

/// SplitMix64's finaliser: a bijective hash with good avalanche.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1).
pub fn uniform(rng: &mut SampleRng) -> f64 {
    rng.gen::<f64>()
}

/// An orthonormal basis `(u, v)` perpendicular to unit vector `n`, continuous almost
/// everywhere (Duff et al. 2017, "Building an orthonormal basis, revisited").
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let u = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let v = DVec3::new(b, sign + n.y * n.y * a, -n.y);
    (u, v)
}

/// A cosine-weighted direction about unit normal `n` from two uniform numbers in [0, 1).
/// Its density is cos(theta)/pi per steradian.
pub fn cosine_hemisphere(n: DVec3, u1: f64, u2: f64) -> DVec3 {
    let (u, v) = basis(n);
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let z = (1.0 - u1).max(0.0).sqrt();
    (u * (r * phi.cos()) + v * (r * phi.sin()) + n * z).normalize()
}

/// A uniform direction on the sphere.
pub fn uniform_sphere(u1: f64, u2: f64) -> DVec3 {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Shirley and Chiu's area-preserving map of the unit square onto the unit disc (the
/// square's centre goes to the disc's centre).
pub fn concentric_disc(s: f64, t: f64) -> (f64, f64) {
    let (a, b) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, PI / 4.0 * (b / a))
    } else {
        (b, PI / 2.0 - PI / 4.0 * (a / b))
    };
    (r * phi.cos(), r * phi.sin())
}

/// [`concentric_disc`] with the sine and cosine of its eighth-turn angles from
/// [`sin_cos_eighth`] (the hemisphere's samples; the sources keep the library's).
fn concentric_disc_poly(s: f64, t: f64) -> (f64, f64) {
    let (a, b) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    if a.abs() > b.abs() {
        let (sin, cos) = sin_cos_eighth(PI / 4.0 * (b / a));
        (a * cos, a * sin)
    } else {
        // The angle is pi/2 - x: its cosine is sin x and its sine cos x.
        let (sin, cos) = sin_cos_eighth(PI / 4.0 * (a / b));
        (b * sin, b * cos)
    }
}

/// `(sin x, cos x)` for `|x| <= pi/4`, the range the concentric map's angles are reduced
/// to: their Taylor series to the terms in `x^15` and `x^16`, whose remainders there are
/// below 5e-17 and 2e-18; with rounding, within 1e-15 of `f64::sin_cos` (tested), in
/// a quarter of libm's instructions.
#[inline]
pub fn sin_cos_eighth(x: f64) -> (f64, f64) {
    const S3: f64 = -1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    const S7: f64 = -1.0 / 5040.0;
    const S9: f64 = 1.0 / 362_880.0;
    const S11: f64 = -1.0 / 39_916_800.0;
    const S13: f64 = 1.0 / 6_227_020_800.0;
    const S15: f64 = -1.0 / 1_307_674_368_000.0;
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = -1.0 / 720.0;
    const C8: f64 = 1.0 / 40_320.0;
    const C10: f64 = -1.0 / 3_628_800.0;
    const C12: f64 = 1.0 / 479_001_600.0;
    const C14: f64 = -1.0 / 87_178_291_200.0;
    const C16: f64 = 1.0 / 20_922_789_888_000.0;
    let z = x * x;
    let sin = x + x * z * (S3 + z * (S5 + z * (S7 + z * (S9 + z * (S11 + z * (S13 + z * S15))))));
    let cos = 1.0 - 0.5 * z
        + z * z * (C4 + z * (C6 + z * (C8 + z * (C10 + z * (C12 + z * (C14 + z * C16))))));
    (sin, cos)
}

/// `(sin, cos)` of `2 pi t`: `t` is cut to the nearest quarter turn, exactly, and the rest
/// (within an eighth turn) goes to [`sin_cos_eighth`]. Within 1e-15 of `f64::sin_cos` of
/// `2 pi t` for `t` in [0, 1] (tested; rounding `2 pi t` alone moves it by up to 4e-16).
#[inline]
pub fn sin_cos_turn(t: f64) -> (f64, f64) {
    let quarters = 4.0 * t;
    // The nearest quarter as floor(quarters + 1/2), by truncation and a step down for
    // negative turns (`f64::round` and `floor` are libm calls on baseline x86-64).
    let mut q = (quarters + 0.5) as i64;
    if q as f64 > quarters + 0.5 {
        q -= 1;
    }
    let (sin, cos) = sin_cos_eighth((quarters - q as f64) * (PI / 2.0));
    match q & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// The cosine-weighted direction of division `(i, j)` of an `ns` x `ns` grid, jittered by
/// `(u1, u2)` within the cell, as RADIANCE 5+ divides an ambient hemisphere: the unit
/// square goes onto the unit disc by Shirley and Chiu's concentric map (column `j` along
/// the first tangent of [`basis`], row `i` along the second) and the disc up onto the
/// hemisphere. No cell is a sliver: the zenith is a cell's interior, not a pole where all
/// the divisions of the first ring meet.
pub fn square_cosine(n: DVec3, i: usize, j: usize, ns: usize, u1: f64, u2: f64) -> DVec3 {
    square_cosine_in(basis(n), n, i, j, ns, u1, u2)
}

/// [`square_cosine`] with the tangents `basis(n)` given (a hemisphere's samples share
/// them).
pub fn square_cosine_in(
    (u, v): (DVec3, DVec3),
    n: DVec3,
    i: usize,
    j: usize,
    ns: usize,
    u1: f64,
    u2: f64,
) -> DVec3 {
    let size = ns as f64;
    let (x, y) = concentric_disc_poly((j as f64 + u1) / size, (i as f64 + u2) / size);
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    (u * x + v * y + n * z).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let draw = |mut r: SampleRng| -> Vec<u64> { (0..4).map(|_| r.next_u64()).collect() };
        let a = draw(stream(7, 1, 42));
        assert_eq!(a, draw(stream(7, 1, 42)));
        assert_ne!(stream(7, 1, 43).next_u64(), a[0]);
        assert_ne!(stream(7, 2, 42).next_u64(), a[0]);
        assert_ne!(stream(8, 1, 42).next_u64(), a[0]);
    }

    #[test]
    fn polynomial_sines_and_cosines_are_within_1e_15() {
        // The tolerance the hemisphere's and the Ward lobe's samples are allowed: 1e-15
        // absolute against the library, over the whole reduced range, its ends included.
        let mut rng = stream(5, 0, 0);
        let eighth = PI / 4.0;
        let ends = [-eighth, eighth, 0.0, -0.0, 1e-300, 0.5];
        let points = (0..200_000).map(|_| (2.0 * uniform(&mut rng) - 1.0) * eighth);
        for x in ends.into_iter().chain(points) {
            let (s, c) = sin_cos_eighth(x);
            let (ws, wc) = x.sin_cos();
            assert!(
                (s - ws).abs() < 1e-15 && (c - wc).abs() < 1e-15,
                "{x}: {s} {c}"
            );
        }
        let ends = [
            0.0,
            0.125,
            0.25,
            0.375,
            0.5,
            0.75,
            1.0 - 1e-16,
            1.0,
            -0.3,
            -0.875,
            -1.0,
        ];
        let points = (0..200_000).map(|_| uniform(&mut rng));
        for t in ends.into_iter().chain(points) {
            let (s, c) = sin_cos_turn(t);
            let (ws, wc) = (2.0 * PI * t).sin_cos();
            assert!(
                (s - ws).abs() < 1e-15 && (c - wc).abs() < 1e-15,
                "{t}: {s} {c}"
            );
        }
    }

    #[test]
    fn the_hemisphere_map_is_the_concentric_map() {
        // The polynomial variant against the library's: the same point to rounding
        // (1e-15 in sine and cosine, times a radius of at most one).
        let mut rng = stream(6, 0, 0);
        for _ in 0..100_000 {
            let (s, t) = (uniform(&mut rng), uniform(&mut rng));
            let (x, y) = concentric_disc_poly(s, t);
            let (wx, wy) = concentric_disc(s, t);
            assert!((x - wx).abs() < 2e-15 && (y - wy).abs() < 2e-15, "{s} {t}");
        }
        assert_eq!(concentric_disc_poly(0.5, 0.5), (0.0, 0.0));
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            DVec3::new(1.0, -2.0, 0.5).normalize(),
        ] {
            let (u, v) = basis(n);
            // Tolerance: double rounding on unit vectors.
            assert!(u.dot(v).abs() < 1e-12 && u.dot(n).abs() < 1e-12 && v.dot(n).abs() < 1e-12);
            assert!((u.length() - 1.0).abs() < 1e-12 && (v.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn cosine_sampling_has_the_right_mean() {
        // E[cos theta] under a cos/pi density is 2/3. With 40000 samples the standard error
        // is sqrt(Var/N) = sqrt((1/2 - 4/9)/40000) ~ 0.0012; allow 4 sigma.
        let n = DVec3::new(0.3, 0.4, 0.866).normalize();
        let mut rng = stream(1, 0, 0);
        let count = 40_000;
        let mean: f64 = (0..count)
            .map(|_| cosine_hemisphere(n, uniform(&mut rng), uniform(&mut rng)).dot(n))
            .sum::<f64>()
            / count as f64;
        assert!((mean - 2.0 / 3.0).abs() < 4.0 * 0.0012, "{mean}");
    }
}
