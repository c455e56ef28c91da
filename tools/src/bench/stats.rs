//! Error statistics over repeated seeds, so that noise and bias are told apart.
//!
//! Every value is a relative error `e = (measured - expected) / scale` (the scale being the
//! part of the answer under test). Over `S` seeds and `N` sensors:
//! * `rms`: root mean square of all `S N` errors (what a user sees in one render, on
//!   average);
//! * `max`: the largest `|e|`;
//! * `bias`: the mean signed error (noise averages out over seeds and sensors; bias does not);
//! * `worst_bias`: the largest `|mean over seeds|` of one sensor (local bias, e.g. the
//!   kNN blur of a steep gradient, which a global mean can hide);
//! * `noise`: the root mean over sensors of the seed-to-seed sample variance (needs 2 seeds).

/// Summary of relative errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    pub rms: f64,
    pub max: f64,
    pub bias: f64,
    pub worst_bias: f64,
    /// `None` with a single seed.
    pub noise: Option<f64>,
    pub samples: usize,
}

/// `measured[seed][sensor]` against `expected[sensor] = (value, scale)`.
pub fn relative_errors(measured: &[Vec<f64>], expected: &[(f64, f64)]) -> Option<ErrorStats> {
    let n = expected.len();
    if measured.is_empty() || n == 0 || measured.iter().any(|m| m.len() != n) {
        return None;
    }
    let seeds = measured.len();
    let err = |s: usize, i: usize| (measured[s][i] - expected[i].0) / expected[i].1;
    let (mut sum, mut sum2, mut max) = (0.0, 0.0, 0.0f64);
    let (mut worst_bias, mut var_sum) = (0.0f64, 0.0);
    for i in 0..n {
        let mean_i = (0..seeds).map(|s| err(s, i)).sum::<f64>() / seeds as f64;
        worst_bias = worst_bias.max(mean_i.abs());
        for s in 0..seeds {
            let e = err(s, i);
            sum += e;
            sum2 += e * e;
            max = max.max(e.abs());
            var_sum += (e - mean_i).powi(2);
        }
    }
    let count = (seeds * n) as f64;
    let noise = (seeds > 1).then(|| (var_sum / ((seeds - 1) * n) as f64).sqrt());
    Some(ErrorStats {
        rms: (sum2 / count).sqrt(),
        max,
        bias: sum / count,
        worst_bias,
        noise,
        samples: seeds * n,
    })
}

/// Mean of a non-empty slice (0 when empty).
pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_bias_has_no_noise() {
        // Every seed 10 % high: bias 0.1, rms 0.1, noise 0.
        let m = vec![vec![1.1, 2.2]; 3];
        let s = relative_errors(&m, &[(1.0, 1.0), (2.0, 2.0)]).unwrap();
        assert!((s.bias - 0.1).abs() < 1e-12);
        assert!((s.rms - 0.1).abs() < 1e-12);
        assert!((s.worst_bias - 0.1).abs() < 1e-12);
        assert!(s.noise.unwrap() < 1e-12);
    }

    #[test]
    fn pure_noise_has_no_bias() {
        // +-10 % alternating over seeds: bias 0, rms 0.1, sample std 0.1 * sqrt(2).
        let m = vec![vec![1.1], vec![0.9]];
        let s = relative_errors(&m, &[(1.0, 1.0)]).unwrap();
        assert!(s.bias.abs() < 1e-12);
        assert!((s.rms - 0.1).abs() < 1e-12);
        assert!((s.noise.unwrap() - 0.1 * 2f64.sqrt()).abs() < 1e-12);
        assert!((s.max - 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_scale_is_the_component_under_test() {
        // Measured 10.5 against 10 whose photon part is 1: a 50 % error of the photons.
        let s = relative_errors(&[vec![10.5]], &[(10.0, 1.0)]).unwrap();
        assert!((s.rms - 0.5).abs() < 1e-12);
        assert_eq!(s.noise, None);
        assert!(relative_errors(&[vec![1.0, 2.0]], &[(1.0, 1.0)]).is_none());
    }
}
