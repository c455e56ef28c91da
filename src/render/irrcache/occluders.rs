//! Occluded directions of a record: where a nearby surface cuts its validity region.
//!
//! A record's ellipse of validity is made from the curvature of what its hemisphere saw,
//! and says nothing of where that geometry stands. A record just inside a closed sphere,
//! or beside a wall's edge, would otherwise be used on the far side of that surface, where
//! the light is different (a point outside a metal sphere taking the darkness inside it).
//! RADIANCE 5+ guards against this ("corralling" a record): a hemisphere sample near the
//! horizon that hits a surface inside the ellipse marks its direction, and lookups lying
//! in a marked direction from the record do not use it.
//!
//! Here the tangent plane around the record's normal is cut into [`SECTORS`] equal
//! sectors of azimuth, measured from the record's `u` towards `v`. The samples that look
//! near the horizon are the outer ring of the square grid (the concentric map puts the
//! grid's border on the disc's rim: elevations below about `asin(2 / ns)`). Each such
//! sample whose hit point lies inside the validity ellipse at `-aa` marks the sectors
//! within one ring spacing of its azimuth either side: the samples are that far apart, so
//! a surface seen by one of them may reach that far before the next sample misses it.
//!
//! As in RADIANCE, two cases mark nothing: a coarse hemisphere (under 8 divisions a
//! side, too few to say where an edge is), and a ceiling lower than the ellipse is wide
//! (the harmonic mean distance of the central quarter of the samples below the smaller
//! reach: the record is boxed in anyway, and its radii already say so). RADIANCE also
//! leaves out hits nearer than `-aa` times the minimum radius; here they count, since
//! a mark costs only a test ray at the lookups it covers (a sensor 3 mm outside a closed
//! sphere would otherwise take the darkness of a record 3 mm inside: `render::tests`).

use glam::DVec3;
use std::f64::consts::PI;

/// Sectors of azimuth around a record's normal (one bit each of a `u32`).
pub const SECTORS: u32 = 32;

/// Fewest divisions a side for which a hemisphere marks occluders.
const MIN_SIDE: usize = 8;

/// The grid of a record's hemisphere: which samples saw what.
pub struct SampleRing<'a> {
    pub origin: DVec3,
    pub u: DVec3,
    pub v: DVec3,
    /// The validity radii along `u` and `v` and `-aa`: the ellipse a lookup must lie in.
    pub radii: [f64; 2],
    pub accuracy: f64,
    /// Divisions per side; `points` and `distances` are `ns * ns`, row-major.
    pub ns: usize,
    pub points: &'a [DVec3],
    /// Hit distance per division (infinite where the ray escaped).
    pub distances: &'a [f64],
}

/// The mask of sectors an occluder cuts (bit `k`: azimuths `k` to `k + 1` times
/// `2 pi / SECTORS`); zero when nothing near the horizon is inside the ellipse.
pub fn occluded_sectors(ring: &SampleRing<'_>) -> u32 {
    let ns = ring.ns;
    if ns < MIN_SIDE || ring.points.len() < ns * ns || ring.distances.len() < ns * ns {
        return 0;
    }
    let (ax, ay) = (ring.accuracy * ring.radii[0], ring.accuracy * ring.radii[1]);
    if !(ax > 0.0 && ay > 0.0) {
        return 0;
    }
    // The ceiling: mean inverse distance over the central quarter (a miss adds zero).
    let centre = ns / 4..ns - ns / 4;
    let mut inverse = 0.0;
    let mut count = 0usize;
    for i in centre.clone() {
        for j in centre.clone() {
            let t = ring.distances[i * ns + j];
            inverse += if t > 0.0 { 1.0 / t } else { 0.0 };
            count += 1;
        }
    }
    let inverse = inverse / count.max(1) as f64;
    if inverse * ax.min(ay) >= 1.0 {
        return 0;
    }
    // Azimuthal spacing of the outer ring's 4 (ns - 1) samples.
    let spacing = 2.0 * PI / (4 * (ns - 1)) as f64;
    let mut mask = 0u32;
    let mut mark = |k: usize| {
        let t = ring.distances[k];
        if !t.is_finite() || t <= 0.0 {
            return;
        }
        let offset = ring.points[k] - ring.origin;
        let (du, dv) = (offset.dot(ring.u), offset.dot(ring.v));
        if (du / ax) * (du / ax) + (dv / ay) * (dv / ay) >= 1.0 {
            return;
        }
        let azimuth = dv.atan2(du);
        mask |= sectors_between(azimuth - spacing, azimuth + spacing);
    };
    for j in 0..ns {
        mark(j);
        mark((ns - 1) * ns + j);
    }
    for i in 1..ns - 1 {
        mark(i * ns);
        mark(i * ns + ns - 1);
    }
    mask
}

/// The sector (bit index) of azimuth `atan2(dv, du)`.
pub fn sector_of(du: f64, dv: f64) -> u32 {
    sector_at(dv.atan2(du))
}

fn sector_at(azimuth: f64) -> u32 {
    let turns = azimuth / (2.0 * PI);
    let k = ((turns - turns.floor()) * SECTORS as f64) as u32;
    k.min(SECTORS - 1)
}

/// Every sector that the azimuths from `a` to `b` (`b - a` below a full turn) touch.
fn sectors_between(a: f64, b: f64) -> u32 {
    let width = 2.0 * PI / SECTORS as f64;
    let steps = (((b - a) / width).ceil() as u32).min(SECTORS);
    let mut mask = 0u32;
    for s in 0..=steps {
        let at = (a + s as f64 * width).min(b);
        mask |= 1 << sector_at(at);
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sectors_count_from_u_towards_v() {
        assert_eq!(sector_of(1.0, 1e-9), 0);
        assert_eq!(sector_of(1.0, -1e-9), SECTORS - 1);
        assert_eq!(sector_of(0.0, 1.0), SECTORS / 4);
        assert_eq!(sector_of(-1.0, 1e-12), SECTORS / 2 - 1);
        assert_eq!(sector_of(-1.0, -1e-12), SECTORS / 2);
    }

    #[test]
    fn a_span_marks_every_sector_it_touches_across_the_seam() {
        let width = 2.0 * PI / SECTORS as f64;
        // From just below azimuth 0 to 1.5 sectors: the last sector, 0 and 1.
        let m = sectors_between(-0.1 * width, 1.5 * width);
        assert_eq!(m, 1 | 2 | 1 << (SECTORS - 1));
        assert_eq!(sectors_between(0.2 * width, 0.3 * width), 1);
    }

    /// A ring of `ns` samples per side at the origin facing +z whose outer samples hit
    /// at `hit(azimuth)` (`None`: escaped); the inner ones escape.
    fn ring_mask(ns: usize, radii: [f64; 2], hit: impl Fn(f64) -> Option<DVec3>) -> u32 {
        let n = ns * ns;
        let mut points = vec![DVec3::ZERO; n];
        let mut distances = vec![f64::INFINITY; n];
        for i in 0..ns {
            for j in 0..ns {
                if i == 0 || j == 0 || i == ns - 1 || j == ns - 1 {
                    // The border cell's centre, on the square around the origin.
                    let (x, y) = (
                        j as f64 + 0.5 - ns as f64 / 2.0,
                        i as f64 + 0.5 - ns as f64 / 2.0,
                    );
                    if let Some(p) = hit(y.atan2(x)) {
                        points[i * ns + j] = p;
                        distances[i * ns + j] = p.length();
                    }
                }
            }
        }
        occluded_sectors(&SampleRing {
            origin: DVec3::ZERO,
            u: DVec3::X,
            v: DVec3::Y,
            radii,
            accuracy: 0.5,
            ns,
            points: &points,
            distances: &distances,
        })
    }

    #[test]
    fn a_wall_inside_the_ellipse_marks_its_side_only() {
        // A wall at x = 0.3 (inside the ellipse of reach 0.5 along u): the samples looking
        // towards +x see it, at azimuths within +-59 degrees.
        let wall = |az: f64| (az.cos() > 0.5).then(|| DVec3::new(0.3, 0.3 * az.tan(), 0.01));
        let m = ring_mask(16, [1.0, 1.0], wall);
        assert!(m & 1 != 0 && m & (1 << (SECTORS - 1)) != 0, "{m:#x}");
        assert_eq!(m & (1 << (SECTORS / 2)), 0, "the far side is clear: {m:#x}");
        let beyond = DVec3::new(0.4, 0.0, 0.0);
        assert!(m & (1 << sector_of(beyond.x, beyond.y)) != 0);
        // The same wall beyond the reach marks nothing.
        let far = |az: f64| (az.cos() > 0.5).then(|| DVec3::new(0.6, 0.6 * az.tan(), 0.01));
        assert_eq!(ring_mask(16, [1.0, 1.0], far), 0);
        // Nothing hit, nothing marked.
        assert_eq!(ring_mask(16, [1.0, 1.0], |_| None), 0);
        // A wall touching the record counts; a coarse hemisphere marks nothing.
        let touching = |az: f64| (az.cos() > 0.5).then(|| DVec3::new(0.004, 0.0, 0.0));
        assert!(ring_mask(16, [1.0, 1.0], touching) & 1 != 0);
        assert_eq!(ring_mask(7, [1.0, 1.0], wall), 0);
    }

    #[test]
    fn under_a_low_ceiling_nothing_is_marked() {
        let ns = 16;
        let wall = |az: f64| (az.cos() > 0.5).then(|| DVec3::new(0.3, 0.3 * az.tan(), 0.01));
        let mask_under = |height: f64| {
            let mut points = vec![DVec3::ZERO; ns * ns];
            let mut distances = vec![height; ns * ns];
            for i in 0..ns {
                for j in 0..ns {
                    let k = i * ns + j;
                    points[k] = DVec3::new(0.0, 0.0, height);
                    if i == 0 || j == 0 || i == ns - 1 || j == ns - 1 {
                        let (x, y) = (j as f64 + 0.5 - 8.0, i as f64 + 0.5 - 8.0);
                        match wall(y.atan2(x)) {
                            Some(p) => (points[k], distances[k]) = (p, p.length()),
                            None => distances[k] = f64::INFINITY,
                        }
                    }
                }
            }
            occluded_sectors(&SampleRing {
                origin: DVec3::ZERO,
                u: DVec3::X,
                v: DVec3::Y,
                radii: [1.0, 1.0],
                accuracy: 0.5,
                ns,
                points: &points,
                distances: &distances,
            })
        };
        // Reach 0.5: a ceiling at 2 leaves the wall's mark, one at 0.4 removes it.
        assert_ne!(mask_under(2.0), 0);
        assert_eq!(mask_under(0.4), 0);
    }

    #[test]
    fn the_ellipse_is_measured_along_each_radius() {
        // Radius 0.2 along u (reach 0.1) and 2 along v (reach 1): a hit 0.3 along u is
        // outside, one 0.3 along v inside.
        let along_u = |az: f64| (az.cos() > 0.9).then(|| DVec3::new(0.3, 0.0, 0.0));
        assert_eq!(ring_mask(16, [0.2, 2.0], along_u), 0);
        let along_v = |az: f64| (az.sin() > 0.9).then(|| DVec3::new(0.0, 0.3, 0.0));
        let m = ring_mask(16, [0.2, 2.0], along_v);
        assert!(m & (1 << (SECTORS / 4)) != 0, "{m:#x}");
    }
}
