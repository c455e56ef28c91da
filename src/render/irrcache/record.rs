//! One cached ambient value ([`Record`]) and how it is weighed and extrapolated at a
//! nearby point (Ward's weighting with RADIANCE's acceptance tests and gradients).

use crate::material::Rgb;
use glam::DVec3;

/// Weight given to a record closer than this in the combined error (avoids a division
/// by zero at the record's own position, as RADIANCE does).
const MIN_ERROR: f64 = 1e-3;

/// A cached ambient value: the mean radiance over the cosine-weighted hemisphere about
/// `normal` at `position`, with what lets it stand in for its neighbourhood.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub position: DVec3,
    /// Unit normal of the hemisphere the value integrates.
    pub normal: DVec3,
    /// Mean incoming radiance (irradiance / pi), before any reflectance.
    pub value: Rgb,
    /// Validity radius (harmonic mean distance of the hemisphere samples, clamped).
    pub radius: f64,
    /// Relative change of the value per unit of translation (in the tangent plane).
    pub pos_gradient: DVec3,
    /// Relative change of the value per radian of normal rotation: the value at normal
    /// `n` is scaled by `1 + dir_gradient . (normal x n)`.
    pub dir_gradient: DVec3,
    /// Ambient depth the record was computed at (records serve this depth and deeper).
    pub level: i32,
    /// Ray weight the record was computed for (a record serves rays of at most 1/0.9
    /// times this weight at its own level).
    pub weight: f64,
}

/// Where a lookup stands: the point, its normal, its ambient depth and ray weight.
#[derive(Clone, Copy, Debug)]
pub struct Query {
    pub position: DVec3,
    pub normal: DVec3,
    pub level: i32,
    pub weight: f64,
    /// `-aa`.
    pub accuracy: f64,
    /// The minimum radius (`-ar`): the behind test's tolerance scales with it.
    pub min_radius: f64,
    /// Uniform number in [0, 1) that jitters the acceptance limit (reduces the visible
    /// edges of record neighbourhoods, as RADIANCE's jitter does).
    pub jitter: f64,
}

impl Record {
    /// The distance from the record beyond which it is never accepted at `accuracy`.
    pub fn reach(&self, accuracy: f64) -> f64 {
        1.1 * accuracy * self.radius
    }

    /// The interpolation weight of this record at `q`, or `None` when it is not valid
    /// there: too deep, computed for a lighter ray, too far, turned away, or in front of
    /// the query point.
    pub fn weight_at(&self, q: &Query) -> Option<f64> {
        if self.level > q.level || (self.level == q.level && self.weight < 0.9 * q.weight) {
            return None;
        }
        let a2 = q.accuracy * q.accuracy * 1.21;
        let delta = self.position - q.position;
        let e1 = delta.length_squared() / (self.radius * self.radius);
        // Written to reject NaN too (a zero radius).
        if e1.is_nan() || e1 > a2 {
            return None;
        }
        let cos = self.normal.dot(q.normal);
        if cos <= 0.0 {
            return None;
        }
        let e2 = ((1.0 - cos) * q.weight).max(0.0);
        if e1 + e2 > a2 {
            return None;
        }
        // Behind test: a record lying in front of the query point (along the mean
        // normal) sees a different neighbourhood, e.g. across an inside corner.
        let ahead = (q.position - self.position).dot(self.normal + q.normal) * 0.5;
        if ahead < -q.min_radius * q.accuracy - 0.001 {
            return None;
        }
        let err = e1.sqrt() + e2.sqrt();
        if err > q.accuracy * (0.9 + 0.2 * q.jitter) {
            return None;
        }
        Some(if err <= MIN_ERROR {
            1.0 / MIN_ERROR
        } else {
            1.0 / err
        })
    }

    /// The record's value moved to `position` with normal `normal` by its gradients
    /// (`with_gradients` false: the plain value, for comparison).
    pub fn extrapolate(&self, position: DVec3, normal: DVec3, with_gradients: bool) -> Rgb {
        if !with_gradients {
            return self.value;
        }
        let d = 1.0
            + self.pos_gradient.dot(position - self.position)
            + self.dir_gradient.dot(self.normal.cross(normal));
        if d <= 0.0 {
            Rgb::BLACK
        } else {
            self.value * d
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record() -> Record {
        Record {
            position: DVec3::ZERO,
            normal: DVec3::Z,
            value: Rgb::gray(1.0),
            radius: 1.0,
            pos_gradient: DVec3::ZERO,
            dir_gradient: DVec3::ZERO,
            level: 0,
            weight: 1.0,
        }
    }

    fn query(p: DVec3, n: DVec3) -> Query {
        Query {
            position: p,
            normal: n,
            level: 0,
            weight: 1.0,
            accuracy: 0.2,
            min_radius: 0.01,
            jitter: 0.5,
        }
    }

    #[test]
    fn weight_is_ward_s_inverse_error_within_the_accuracy() {
        let r = record();
        // At 0.1 radius along the plane: error 0.1, weight 10.
        let w = r.weight_at(&query(DVec3::new(0.1, 0.0, 0.0), DVec3::Z));
        assert!((w.unwrap() - 10.0).abs() < 1e-12);
        // Beyond -aa (with jitter 0.5 the limit is exactly 0.2 radius): rejected.
        assert!(r
            .weight_at(&query(DVec3::new(0.21, 0.0, 0.0), DVec3::Z))
            .is_none());
        assert!(r
            .weight_at(&query(DVec3::new(0.19, 0.0, 0.0), DVec3::Z))
            .is_some());
        // A normal turned by 15 degrees: sqrt(1 - cos) = 0.185 < 0.2 accepted; 20
        // degrees (0.246) rejected.
        let tilt = |deg: f64| DVec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
        assert!(r.weight_at(&query(DVec3::ZERO, tilt(15.0))).is_some());
        assert!(r.weight_at(&query(DVec3::ZERO, tilt(20.0))).is_none());
        assert!(r.weight_at(&query(DVec3::ZERO, tilt(30.0))).is_none());
        // Opposite normals never mix.
        assert!(r.weight_at(&query(DVec3::ZERO, -DVec3::Z)).is_none());
    }

    #[test]
    fn deeper_records_and_lighter_records_do_not_serve() {
        let mut r = record();
        r.level = 1;
        assert!(r.weight_at(&query(DVec3::ZERO, DVec3::Z)).is_none());
        let mut q = query(DVec3::ZERO, DVec3::Z);
        q.level = 1;
        assert!(r.weight_at(&q).is_some());
        r.weight = 0.5;
        assert!(r.weight_at(&q).is_none(), "computed for a lighter ray");
    }

    #[test]
    fn records_in_front_of_the_point_are_rejected() {
        let r = record();
        // The query point lies 0.05 below the record's plane: the record is in front.
        assert!(r
            .weight_at(&query(DVec3::new(0.0, 0.0, -0.05), DVec3::Z))
            .is_none());
        assert!(r
            .weight_at(&query(DVec3::new(0.0, 0.0, 0.05), DVec3::Z))
            .is_some());
    }

    #[test]
    fn extrapolation_follows_the_gradients() {
        let mut r = record();
        r.pos_gradient = DVec3::new(0.5, 0.0, 0.0);
        r.dir_gradient = DVec3::new(0.0, 0.3, 0.0);
        let v = r.extrapolate(DVec3::new(0.1, 0.0, 0.0), DVec3::Z, true);
        assert!((v.avg() - 1.05).abs() < 1e-12);
        // Rotating the normal about +y by a small angle d: normal x n = d y.
        let d: f64 = 0.01;
        let n = DVec3::new(d.sin(), 0.0, d.cos());
        let v = r.extrapolate(DVec3::ZERO, n, true);
        assert!((v.avg() - (1.0 + 0.3 * d)).abs() < 1e-6);
        assert_eq!(r.extrapolate(DVec3::X, DVec3::Z, false), Rgb::gray(1.0));
    }
}
