//! The angle `atan2(y, x)` for `y >= 0` (an edge's angle as the receiving point sees it),
//! in about a third of libm's instructions and within 1e-15 relative of it (tested).
//!
//! The ratio of the smaller to the larger of `y` and `|x|`, `t` in [0, 1], is split at the
//! nearest eighth `c = k / 8`: `atan t = atan c + atan w` with `w = (t - c) / (1 + t c)`,
//! `|w| <= 1/16`, where the Taylor series to `w^13` leaves a remainder below 1e-19. The
//! quadrant follows from which was larger and the sign of `x`.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `atan(k / 8)` for `k` = 0..=8, rounded to the nearest double.
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    FRAC_PI_4,
];

/// `atan2(y, x)` for `y >= 0`, in [0, pi]; NaN in, NaN out.
#[inline]
pub(super) fn atan2_upper(y: f64, x: f64) -> f64 {
    let ax = x.abs();
    let steep = y > ax;
    let t = if steep { ax / y } else { y / ax };
    let r = atan_unit(t);
    let r = if steep { FRAC_PI_2 - r } else { r };
    if x < 0.0 {
        PI - r
    } else {
        r
    }
}

/// `atan t` for `t` in [0, 1].
#[inline]
fn atan_unit(t: f64) -> f64 {
    // The nearest eighth, by truncation (`t >= 0`; `f64::round` is a libm call on
    // baseline x86-64); a NaN becomes 0 and stays NaN below.
    let k = (t * 8.0 + 0.5) as usize;
    let c = k as f64 * 0.125;
    let w = (t - c) / (1.0 + t * c);
    let z = w * w;
    let series = w
        * (1.0
            + z * (-1.0 / 3.0
                + z * (1.0 / 5.0
                    + z * (-1.0 / 7.0 + z * (1.0 / 9.0 + z * (-1.0 / 11.0 + z * (1.0 / 13.0)))))));
    // `k` is in 0..=8 for `t` in [0, 1].
    ATAN_EIGHTHS.get(k).copied().unwrap_or(f64::NAN) + series
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn agrees_with_libm_to_1e_15_relative() {
        // Every quadrant of the upper half plane, ratios from 1e-9 to 1e9, the axes and
        // the eighths themselves: within 1e-15 of the angle (a few roundings of 1.1e-16).
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut cases = vec![
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (1.0, 1.0),
            (1.0, -1.0),
            (1e-300, 1.0),
            (f64::INFINITY, 3.0),
        ];
        cases.extend((0..=8).map(|k| (k as f64, 8.0)));
        for _ in 0..200_000 {
            let y = 10f64.powf(rng.gen_range(-9.0..9.0));
            let x = 10f64.powf(rng.gen_range(-9.0..9.0)) * if rng.gen() { 1.0 } else { -1.0 };
            cases.push((y, x));
        }
        for (y, x) in cases {
            let (got, want) = (atan2_upper(y, x), y.atan2(x));
            assert!(
                (got - want).abs() <= 1e-15 * want.abs(),
                "atan2({y}, {x}): {got} vs {want}"
            );
        }
        assert!(atan2_upper(1.0, f64::NAN).is_nan());
    }
}
