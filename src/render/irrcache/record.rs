//! One cached ambient value ([`Record`]) and how it is weighed and extrapolated at a
//! nearby point (RADIANCE 5+'s anisotropic records: an ellipse of validity from the
//! hemisphere's Hessian, hat-function weights, gradient extrapolation).

use super::occluders::sector_of;
use crate::material::Rgb;
use glam::DVec3;
use std::f64::consts::PI;

/// Extrapolation factors are clamped to this range; a record whose gradients would scale
/// its value down to the minimum is not used there (RADIANCE's limits).
const MIN_SCALE: f64 = 0.05;
const MAX_SCALE: f64 = 20.0;

/// A cached ambient value: the mean radiance over the cosine-weighted hemisphere about
/// `normal` at `position`, with what lets it stand in for its neighbourhood.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub position: DVec3,
    /// Unit normal of the hemisphere the value integrates.
    pub normal: DVec3,
    /// Mean incoming radiance (irradiance / pi), before any reflectance.
    pub value: Rgb,
    /// Validity radii: `radii[0]` along `u`, `radii[1]` (at least as large) along
    /// `normal x u`.
    pub radii: [f64; 2],
    /// Unit tangent of the smaller radius (the direction of fastest change).
    pub u: DVec3,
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
    /// Sectors of azimuth (from `u` towards `v`) cut by a surface inside the ellipse: a
    /// lookup lying in one of them from the record does not use it (see `occluders`).
    pub occluded: u32,
}

/// Where a lookup stands: the point, its normal, its ambient depth and ray weight.
#[derive(Clone, Copy, Debug)]
pub struct Query {
    pub position: DVec3,
    pub normal: DVec3,
    pub level: i32,
    /// The ray weight and `-aa` are set once, by [`Query::new`], with the angle limit
    /// they make.
    weight: f64,
    accuracy: f64,
    /// The minimum radius (`-ar`): the behind test's tolerance scales with it.
    pub min_radius: f64,
    /// [`Query::max_angle`], computed once: every record a lookup weighs needs it.
    max_angle: f64,
}

impl Query {
    pub fn new(
        position: DVec3,
        normal: DVec3,
        level: i32,
        weight: f64,
        accuracy: f64,
        min_radius: f64,
    ) -> Query {
        Query {
            position,
            normal,
            level,
            weight,
            accuracy,
            min_radius,
            max_angle: max_angle(accuracy, weight),
        }
    }

    /// Largest angle between a record's normal and the query's (radians): 10 degrees
    /// plus `-aa`, opened towards 90 degrees for light rays (RADIANCE's rule).
    pub fn max_angle(&self) -> f64 {
        self.max_angle
    }

    pub fn accuracy(&self) -> f64 {
        self.accuracy
    }
}

fn max_angle(accuracy: f64, weight: f64) -> f64 {
    let a = 10f64.to_radians() + accuracy;
    if weight < 0.6 {
        (a - 0.5 * PI) * weight.max(0.0).powf(0.13) + 0.5 * PI
    } else {
        a
    }
}

/// Relative slack of the distance pre-test in [`Record::weight_at`]: far above the
/// rounding of the exact test, far below anything that would let it pass a record the
/// exact test would reject.
const PRETEST_SLACK: f64 = 1e-6;

/// `tan(20 degrees)`: the climb of a leak test ray (see [`Record::leak_target`]).
const LEAK_TEST_SLOPE: f64 = 0.363_970_234_266_202_4;

impl Record {
    /// The `v` tangent, along the larger radius.
    pub fn v(&self) -> DVec3 {
        self.normal.cross(self.u)
    }

    /// The distance from the record beyond which it is never accepted at `accuracy`:
    /// `accuracy` times the larger radius (the elliptical distance of [`Record::weight_at`]
    /// is at least the plain distance over it).
    pub fn reach(&self, accuracy: f64) -> f64 {
        accuracy * self.radii[0].max(self.radii[1])
    }

    /// The interpolation weight of this record at `q`, or `None` when it is not valid
    /// there: too deep, computed for a lighter ray, turned away, in front of the query
    /// point, or outside its ellipse at `-aa`. The weight is the product of two hat
    /// functions, of the normals' angle and of the elliptical distance.
    pub fn weight_at(&self, q: &Query) -> Option<f64> {
        if self.level > q.level || (self.level == q.level && self.weight < 0.9 * q.weight) {
            return None;
        }
        let delta = q.position - self.position;
        // Most records a lookup meets are too far: beyond the reach (u, v and the normal
        // are orthonormal) the exact test below rejects them too, at a few times the cost.
        let far = self.reach(q.accuracy);
        if delta.length_squared() > far * far * (1.0 + PRETEST_SLACK) {
            return None;
        }
        let cos = self.normal.dot(q.normal);
        if cos <= 0.0 {
            return None;
        }
        let max_angle = q.max_angle();
        let angle2 = 2.0 - 2.0 * cos;
        if angle2 >= max_angle * max_angle {
            return None;
        }
        // Behind test: a record lying in front of the query point (along its normal)
        // sees a different neighbourhood, e.g. across an inside corner.
        let ahead = delta.dot(self.normal);
        if ahead < -q.min_radius * q.accuracy - 0.001 {
            return None;
        }
        let a2 = q.accuracy * q.accuracy;
        let (r0, r1) = (self.radii[0], self.radii[1]);
        let mut dist2 = (ahead / r0) * (ahead / r0);
        // Written to reject NaN too (a zero radius).
        if dist2.is_nan() || dist2 >= a2 {
            return None;
        }
        let du = delta.dot(self.u) / r0;
        let dv = delta.dot(self.v()) / r1;
        dist2 += du * du + dv * dv;
        if dist2.is_nan() || dist2 >= a2 {
            return None;
        }
        let w = (1.0 - angle2.sqrt() / max_angle) * (1.0 - dist2.sqrt() / q.accuracy);
        Some(w)
    }

    /// Whether `q` lies in one of the record's occluded sectors: then the record serves it
    /// only if nothing opaque stands between them ([`Record::leak_target`]).
    pub fn may_leak_to(&self, q: &Query) -> bool {
        if self.occluded == 0 {
            return false;
        }
        let delta = q.position - self.position;
        self.occluded & (1 << sector_of(delta.dot(self.u), delta.dot(self.v()))) != 0
    }

    /// Where the test ray of a possible leak from a lookup at `position` aims: above the
    /// record, so that the ray climbs at 20 degrees over the record's plane and clears
    /// the small things near it (the test is for walls, not for the clutter the
    /// record's value already includes).
    pub fn leak_target(&self, position: DVec3) -> DVec3 {
        let delta = self.position - position;
        let ahead = (-delta.dot(self.normal)).max(0.0);
        let across = (delta - self.normal * delta.dot(self.normal)).length();
        self.position + self.normal * (ahead + across * LEAK_TEST_SLOPE)
    }

    /// The record's value moved to `position` with normal `normal` by its gradients
    /// (`with_gradients` false: the plain value, for comparison); `None` where the
    /// gradients would scale it to (nearly) nothing.
    pub fn extrapolate(&self, position: DVec3, normal: DVec3, with_gradients: bool) -> Option<Rgb> {
        if !with_gradients {
            return Some(self.value);
        }
        let d = 1.0
            + self.pos_gradient.dot(position - self.position)
            + self.dir_gradient.dot(self.normal.cross(normal));
        if d.is_nan() || d <= MIN_SCALE {
            return None;
        }
        Some(self.value * d.min(MAX_SCALE))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record at the origin facing +z, radius 1 along x and 2 along y.
    fn record() -> Record {
        Record {
            position: DVec3::ZERO,
            normal: DVec3::Z,
            value: Rgb::gray(1.0),
            radii: [1.0, 2.0],
            u: DVec3::X,
            pos_gradient: DVec3::ZERO,
            dir_gradient: DVec3::ZERO,
            level: 0,
            weight: 1.0,
            occluded: 0,
        }
    }

    fn query(p: DVec3, n: DVec3) -> Query {
        Query::new(p, n, 0, 1.0, 0.2, 0.01)
    }

    fn at(x: f64, y: f64) -> Option<f64> {
        record().weight_at(&query(DVec3::new(x, y, 0.0), DVec3::Z))
    }

    #[test]
    fn validity_is_an_ellipse_with_a_hat_weight() {
        // Elliptical distance 0.1 of -aa 0.2: weight 1 - 0.1/0.2 = 0.5, along either axis.
        assert!((at(0.1, 0.0).unwrap() - 0.5).abs() < 1e-12);
        assert!((at(0.0, 0.2).unwrap() - 0.5).abs() < 1e-12);
        assert!((at(0.0, 0.0).unwrap() - 1.0).abs() < 1e-12);
        // The ellipse's edge: 0.2 along u, 0.4 along v.
        assert!(at(0.19, 0.0).is_some() && at(0.21, 0.0).is_none());
        assert!(at(0.0, 0.39).is_some() && at(0.0, 0.41).is_none());
        assert!(
            at(0.15, 0.3).is_none(),
            "inside both axes, outside the ellipse"
        );
    }

    #[test]
    fn normals_must_agree_within_the_angle_limit() {
        // Limit: 10 degrees + 0.2 radians = 21.5 degrees; the angle weighs like distance.
        let tilt = |deg: f64| DVec3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
        let r = record();
        assert!(r.weight_at(&query(DVec3::ZERO, tilt(15.0))).is_some());
        assert!(r.weight_at(&query(DVec3::ZERO, tilt(25.0))).is_none());
        let w = r.weight_at(&query(DVec3::ZERO, tilt(10.0))).unwrap();
        let limit = 10f64.to_radians() + 0.2;
        let angle = (2.0 - 2.0 * 10f64.to_radians().cos()).sqrt();
        assert!((w - (1.0 - angle / limit)).abs() < 1e-12);
        assert!(r.weight_at(&query(DVec3::ZERO, -DVec3::Z)).is_none());
        // Light rays accept wider angles.
        let q = Query::new(DVec3::ZERO, tilt(25.0), 1, 0.1, 0.2, 0.01);
        assert!(q.max_angle() > 30f64.to_radians());
        assert!(r.weight_at(&q).is_some());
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
    fn extrapolation_follows_the_gradients_within_limits() {
        let mut r = record();
        r.pos_gradient = DVec3::new(0.5, 0.0, 0.0);
        r.dir_gradient = DVec3::new(0.0, 0.3, 0.0);
        let v = r
            .extrapolate(DVec3::new(0.1, 0.0, 0.0), DVec3::Z, true)
            .unwrap();
        assert!((v.avg() - 1.05).abs() < 1e-12);
        // Rotating the normal about +y by a small angle d: normal x n = d y.
        let d: f64 = 0.01;
        let n = DVec3::new(d.sin(), 0.0, d.cos());
        let v = r.extrapolate(DVec3::ZERO, n, true).unwrap();
        assert!((v.avg() - (1.0 + 0.3 * d)).abs() < 1e-6);
        assert_eq!(
            r.extrapolate(DVec3::X, DVec3::Z, false),
            Some(Rgb::gray(1.0))
        );
        // Scaled to nothing: not used; scaled far up: clamped at 20.
        assert!(r
            .extrapolate(DVec3::new(-1.95, 0.0, 0.0), DVec3::Z, true)
            .is_none());
        let v = r
            .extrapolate(DVec3::new(100.0, 0.0, 0.0), DVec3::Z, true)
            .unwrap();
        assert_eq!(v.avg(), 20.0);
    }
}
