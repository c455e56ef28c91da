//! RADIANCE's noise functions as its current release (5.4 and later) computes them:
//! `noise3` is Perlin's improved gradient noise (SIGGRAPH 2002), its "gradient"
//! `noise3x/y/z` are backward differences of it over a fixed step, and `fnoise3` is
//! RADIANCE's fractal midpoint-subdivision noise. `hermite` is the cubic Hermite blend.
//! Values reproduce RADIANCE's bit for bit wherever its C arithmetic is defined, so
//! patterns match its renderings.

/// Step of the backward differences of `noise3x/y/z` and the finest cell of `fnoise3`
/// (RADIANCE's `EPSILON`).
const EPSILON: f64 = 0.0005;

/// Perlin's reference permutation of 0..=255 (the hash of lattice coordinates; it is
/// part of the published algorithm, so every implementation shares it).
const PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

/// `[noise3x, noise3y, noise3z, noise3]` at a point.
pub fn noise3(p: [f64; 3]) -> [f64; 4] {
    let cells = p.map(cell);
    let corners = Corners::of([cells[0].0, cells[1].0, cells[2].0]);
    let offsets = [cells[0].1, cells[1].1, cells[2].1];
    let f = corners.blend(offsets);
    let partial = |axis: usize| {
        let (index, offset) = cell(p[axis] - EPSILON);
        let back = if index == cells[axis].0 {
            // The step back stays in the cell (nearly always): the corners' hashes are
            // shared, and the arithmetic is the same as a fresh evaluation's.
            let mut o = offsets;
            o[axis] = offset;
            corners.blend(o)
        } else {
            let mut q = p;
            q[axis] -= EPSILON;
            perlin(q)
        };
        (f - back) / EPSILON
    };
    [partial(0), partial(1), partial(2), f]
}

/// Perlin's improved noise: gradients from a 12-direction set at the lattice corners,
/// blended with the quintic fade curve. Zero at every lattice point.
fn perlin(p: [f64; 3]) -> f64 {
    let cells = p.map(cell);
    Corners::of([cells[0].0, cells[1].0, cells[2].0]).blend([cells[0].1, cells[1].1, cells[2].1])
}

/// The gradient hashes of a lattice cell's eight corners, indexed x + 2y + 4z.
struct Corners([usize; 8]);

impl Corners {
    fn of([ix, iy, iz]: [usize; 3]) -> Corners {
        let a = hash(ix) + iy;
        let aa = hash(a) + iz;
        let ab = hash(a + 1) + iz;
        let b = hash(ix + 1) + iy;
        let ba = hash(b) + iz;
        let bb = hash(b + 1) + iz;
        Corners([
            hash(aa),
            hash(ba),
            hash(ab),
            hash(bb),
            hash(aa + 1),
            hash(ba + 1),
            hash(ab + 1),
            hash(bb + 1),
        ])
    }

    /// The noise at offsets (x, y, z) in the cell.
    fn blend(&self, [x, y, z]: [f64; 3]) -> f64 {
        let h = &self.0;
        let (u, v, w) = (fade(x), fade(y), fade(z));
        // The nesting order (x, then y, then z) fixes the rounding, as in RADIANCE.
        lerp(
            w,
            lerp(
                v,
                lerp(u, grad(h[0], x, y, z), grad(h[1], x - 1.0, y, z)),
                lerp(
                    u,
                    grad(h[2], x, y - 1.0, z),
                    grad(h[3], x - 1.0, y - 1.0, z),
                ),
            ),
            lerp(
                v,
                lerp(
                    u,
                    grad(h[4], x, y, z - 1.0),
                    grad(h[5], x - 1.0, y, z - 1.0),
                ),
                lerp(
                    u,
                    grad(h[6], x, y - 1.0, z - 1.0),
                    grad(h[7], x - 1.0, y - 1.0, z - 1.0),
                ),
            ),
        )
    }
}

/// The lattice cell of one coordinate (its index modulo 256) and the offset in it.
/// RADIANCE takes the cell as `trunc(x) - (x < 0)`, so a negative integer lies at
/// offset 1 of the cell below; the noise is continuous there, but the rounding follows.
fn cell(x: f64) -> (usize, f64) {
    let lower = x.trunc() - if x < 0.0 { 1.0 } else { 0.0 };
    // NaN and infinities give index 0 (and a NaN offset), never a panic.
    (lower.rem_euclid(256.0) as usize & 0xff, x - lower)
}

fn hash(i: usize) -> usize {
    PERMUTATION[i & 0xff] as usize
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// The dot product of the offset with one of 12 edge directions of the cube (16 hash
/// values, four of them repeated), chosen by the low four bits of the hash.
fn grad(hash: usize, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

fn hpoly1(t: f64) -> f64 {
    (2.0 * t - 3.0) * t * t + 1.0
}
fn hpoly2(t: f64) -> f64 {
    (-2.0 * t + 3.0) * t * t
}
fn hpoly3(t: f64) -> f64 {
    ((t - 2.0) * t + 1.0) * t
}
fn hpoly4(t: f64) -> f64 {
    (t - 1.0) * t * t
}

/// One-dimensional Hermite interpolation between p0 and p1 with tangents r0 and r1.
pub fn hermite(p0: f64, p1: f64, r0: f64, r1: f64, t: f64) -> f64 {
    p0 * hpoly1(t) + p1 * hpoly2(t) + r0 * hpoly3(t) + r1 * hpoly4(t)
}

/// RADIANCE's integer hash to (-1, 1]; 64-bit wrapping arithmetic as on LP64 builds.
fn frand(s: i64) -> f64 {
    let s = s.wrapping_shl(13) ^ s;
    let poly = s
        .wrapping_mul(s.wrapping_mul(s).wrapping_mul(15731).wrapping_add(789221))
        .wrapping_add(1376312589);
    1.0 - (poly & 0x7fff_ffff) as f64 / 1073741824.0
}

fn frand3(v: [i64; 3]) -> f64 {
    frand(
        17i64
            .wrapping_mul(v[0])
            .wrapping_add(23i64.wrapping_mul(v[1]))
            .wrapping_add(29i64.wrapping_mul(v[2])),
    )
}

/// RADIANCE's fractal noise: midpoint subdivision of the unit lattice cube down to
/// cells of `EPSILON`, each level displacing its new points by a random amount
/// proportional to the cell size (so the result lies within (-2, 2)).
pub fn fnoise3(p: [f64; 3]) -> f64 {
    let mut s: i64 = (1.0 / EPSILON) as i64;
    let mut t = [0i64; 3];
    let mut beg = [0i64; 3];
    for i in 0..3 {
        // Float-to-integer casts truncate toward zero, as C's.
        t[i] = (s as f64 * p[i]) as i64;
        beg[i] = (s as f64 * p[i].floor()) as i64;
    }
    let mut fval = [0.0f64; 8];
    for (j, fv) in fval.iter_mut().enumerate() {
        let mut v = beg;
        for (i, vi) in v.iter_mut().enumerate() {
            if j & 1 << i != 0 {
                *vi = vi.wrapping_add(s);
            }
        }
        *fv = frand3(v);
    }
    loop {
        let mut fc: f64 = fval.iter().sum::<f64>() * 0.125;
        s >>= 1;
        if s == 0 {
            return fc;
        }
        let sf = s as f64 * EPSILON;
        let mut branch = 0usize;
        let mut v = [0i64; 3];
        for i in 0..3 {
            v[i] = beg[i].wrapping_add(s);
            if t[i] > v[i] {
                branch |= 1 << i;
            }
        }
        fc += sf * frand3(v);
        fval[!branch & 7] = fc;
        for i in 0..3 {
            // face centres
            if branch & 1 << i != 0 {
                v[i] = v[i].wrapping_add(s);
            } else {
                v[i] = v[i].wrapping_sub(s);
            }
            let mut face = 0.0;
            for (j, fv) in fval.iter().enumerate() {
                if !(j ^ branch) & 1 << i != 0 {
                    face += fv;
                }
            }
            fval[!(branch ^ 1 << i) & 7] = 0.25 * face + sf * frand3(v);
            v[i] = beg[i].wrapping_add(s);
        }
        for i in 0..3 {
            // edge midpoints
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            for a in [j, k] {
                if branch & 1 << a != 0 {
                    v[a] = v[a].wrapping_add(s);
                } else {
                    v[a] = v[a].wrapping_sub(s);
                }
            }
            let edge = fval[branch & !(1 << i)] + fval[branch | 1 << i];
            fval[branch ^ 1 << i] = 0.5 * edge + sf * frand3(v);
            v[j] = beg[j].wrapping_add(s);
            v[k] = beg[k].wrapping_add(s);
        }
        for (i, b) in beg.iter_mut().enumerate() {
            if branch & 1 << i != 0 {
                *b = b.wrapping_add(s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Perlin noise written independently: the sum over the eight corners of the
    /// gradient dot product times the product of fade weights, with the gradient table
    /// spelled out instead of derived from hash bits.
    fn perlin_by_corners(p: [f64; 3]) -> f64 {
        const G: [[f64; 3]; 16] = [
            [1., 1., 0.],
            [-1., 1., 0.],
            [1., -1., 0.],
            [-1., -1., 0.],
            [1., 0., 1.],
            [-1., 0., 1.],
            [1., 0., -1.],
            [-1., 0., -1.],
            [0., 1., 1.],
            [0., -1., 1.],
            [0., 1., -1.],
            [0., -1., -1.],
            [1., 1., 0.],
            [0., -1., 1.],
            [-1., 1., 0.],
            [0., -1., -1.],
        ];
        let lo = p.map(f64::floor);
        let f = [p[0] - lo[0], p[1] - lo[1], p[2] - lo[2]];
        let wrap = |c: f64| (c.rem_euclid(256.0)) as usize;
        let perm = |i: usize| PERMUTATION[i % 256] as usize;
        let mut sum = 0.0;
        for corner in 0..8 {
            let bit = |a: usize| (corner >> a & 1) as f64;
            let c = [bit(0), bit(1), bit(2)];
            let h = perm(perm(perm(wrap(lo[0] + c[0])) + wrap(lo[1] + c[1])) + wrap(lo[2] + c[2]));
            let g = G[h & 15];
            let d = [f[0] - c[0], f[1] - c[1], f[2] - c[2]];
            let dot = g[0] * d[0] + g[1] * d[1] + g[2] * d[2];
            let weight: f64 = (0..3)
                .map(|a| {
                    if c[a] == 1.0 {
                        fade(f[a])
                    } else {
                        1.0 - fade(f[a])
                    }
                })
                .product();
            sum += weight * dot;
        }
        sum
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut seen = [false; 256];
        for &v in &PERMUTATION {
            assert!(!seen[v as usize], "{v} twice");
            seen[v as usize] = true;
        }
    }

    #[test]
    fn noise3_by_hand_and_at_lattice_points() {
        // By hand at (0.25, 0, 0): y = z = 0 so only the x edge from (0,0,0) counts.
        // Hashes p[p[p[0]]] = p[p[151]] = p[17] = 36 (grad 4: x + z) and
        // p[p[p[1]]] = p[p[160]] = p[119] = 86 (grad 6: x - z); fade(.25) = 0.103515625;
        // 0.25 + 0.103515625 * (-0.75 - 0.25) = 0.146484375 (exact in binary).
        assert_eq!(noise3([0.25, 0.0, 0.0])[3], 0.146484375);
        // Gradient noise vanishes at lattice points, negative ones included.
        for p in [[0.0, 0.0, 0.0], [3.0, -2.0, 7.0], [-1.0, -256.0, 511.0]] {
            assert_eq!(noise3(p)[3], 0.0, "{p:?}");
        }
    }

    #[test]
    fn partials_equal_fresh_backward_differences() {
        // The shared-corner shortcut must give exactly what evaluating the noise afresh
        // at the stepped-back point gives, also where the step leaves the cell.
        for p in [
            [0.3, 1.7, -2.2],
            [3.0002, -0.0001, 7.00049],
            [-1.0, 256.0, 0.0],
        ] {
            let n = noise3(p);
            for axis in 0..3 {
                let mut q = p;
                q[axis] -= EPSILON;
                assert_eq!(n[axis], (perlin(p) - perlin(q)) / EPSILON, "{p:?} {axis}");
            }
            assert_eq!(n[3], perlin(p));
        }
    }

    #[test]
    fn noise3_matches_an_independent_formula() {
        // Tolerance 1e-12: the two formulas differ only in rounding (terms of size <= 3).
        for p in [
            [0.3, 1.7, -2.2],
            [10.5, -4.25, 3.75],
            [-0.1, -0.9, -300.4],
            [255.9, 256.1, 1e4 + 0.37],
        ] {
            let (a, b) = (noise3(p)[3], perlin_by_corners(p));
            assert!((a - b).abs() < 1e-12, "{p:?}: {a} {b}");
        }
    }

    #[test]
    fn partials_are_backward_differences_near_the_derivative() {
        for p in [[0.3, 1.7, -2.2], [5.61, 0.02, 9.99]] {
            let f = noise3(p);
            for axis in 0..3 {
                // The exact partial by a central difference of the independent formula;
                // a backward difference over EPSILON is off by about EPSILON/2 times the
                // second derivative (|f''| < 40 for this noise), so 0.02.
                let h = 1e-6;
                let (mut hi, mut lo) = (p, p);
                hi[axis] += h;
                lo[axis] -= h;
                let exact = (perlin_by_corners(hi) - perlin_by_corners(lo)) / (2.0 * h);
                assert!(
                    (f[axis] - exact).abs() < 0.02,
                    "{p:?} {axis}: {} {exact}",
                    f[axis]
                );
            }
        }
    }

    #[test]
    fn noise3_is_continuous_and_bounded() {
        // Across cell faces (tolerance: a 2e-9 step times a slope below 10).
        for p in [[1.0, 0.3, 0.7], [-1.0, 0.3, 0.7], [0.4, -3.0, 0.2]] {
            let axis = if p[0] == 0.4 { 1 } else { 0 };
            let (mut a, mut b) = (p, p);
            a[axis] -= 1e-9;
            b[axis] += 1e-9;
            let (fa, fb) = (noise3(a)[3], noise3(b)[3]);
            assert!((fa - fb).abs() < 2e-8, "{p:?}: {fa} {fb}");
        }
        // Improved noise stays well inside [-1.5, 1.5]; the sample spread shows it is
        // not degenerate.
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for i in 0..2000 {
            let t = i as f64 * 0.0731;
            let v = noise3([t, 1.3 * t + 0.2, -0.7 * t + 5.1])[3];
            assert!(v.abs() < 1.5, "{v}");
            lo = lo.min(v);
            hi = hi.max(v);
        }
        assert!(lo < -0.4 && hi > 0.4, "{lo} {hi}");
    }

    #[test]
    fn non_finite_and_far_points_do_not_panic() {
        let far = [1e300, -1e300, 0.5];
        assert!(noise3(far).iter().all(|v| v.is_finite()));
        assert!(fnoise3(far).is_finite());
        let _ = (
            noise3([f64::NAN, f64::INFINITY, 0.0]),
            fnoise3([f64::NAN, 1.0, 0.0]),
        );
    }

    #[test]
    fn fnoise3_is_constant_on_its_finest_cells_and_bounded() {
        // The point enters only through its coordinates in units of EPSILON = 1/2000,
        // truncated: two points in one such unit share the value (0.3121 and 0.3124 are
        // both unit 624); points a few units apart generally differ.
        let a = fnoise3([0.31210, 0.7, 0.2]);
        assert_eq!(a, fnoise3([0.31240, 0.7, 0.2]));
        assert_ne!(a, fnoise3([0.32, 0.7, 0.2]));
        // Bound: corner values lie in (-1, 1] and level k adds at most
        // 1000 * 2^-k * EPSILON = 0.5 * 2^-k, so |fnoise3| < 2.
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for i in 0..500 {
            let t = i as f64 * 0.173;
            let v = fnoise3([t, 2.1 - t, 0.37 * t]);
            assert!(v.abs() < 2.0, "{v}");
            lo = lo.min(v);
            hi = hi.max(v);
        }
        assert!(lo < -0.3 && hi > 0.3, "{lo} {hi}");
    }

    #[test]
    fn fnoise3_at_a_lattice_point_is_its_corner_average_plus_displacements() {
        // At the origin every branch is 0: each level replaces corner 7 by the cell
        // centre. Levels s = 1000, 500, ..., 1 (11 of them) then the final average.
        // Written out independently of the loop above: only the cube [0, s]^3 matters,
        // its corners at each level follow from the previous level's values.
        let mut s: i64 = 2000;
        let mut corners = [0.0f64; 8];
        for (j, c) in corners.iter_mut().enumerate() {
            let v = [j & 1, j >> 1 & 1, j >> 2 & 1].map(|b| b as i64 * s);
            *c = frand3(v);
        }
        loop {
            let mean: f64 = corners.iter().sum::<f64>() / 8.0;
            s /= 2;
            if s == 0 {
                assert!((fnoise3([0.0, 0.0, 0.0]) - mean).abs() < 1e-12);
                break;
            }
            let d = s as f64 * EPSILON;
            let mut next = [0.0f64; 8];
            next[0] = corners[0];
            // Edge midpoints along x, y, z from the origin.
            for (axis, slot) in [(0, 1), (1, 2), (2, 4)] {
                let mut v = [0i64; 3];
                v[axis] = s;
                next[slot] = 0.5 * (corners[0] + corners[slot]) + d * frand3(v);
            }
            // Face centres touching the origin.
            for (fixed, slot) in [(2, 3), (1, 5), (0, 6)] {
                let mut v = [s; 3];
                v[fixed] = 0;
                let face: f64 = (0..8)
                    .filter(|j| j >> fixed & 1 == 0)
                    .map(|j| corners[j])
                    .sum();
                next[slot] = 0.25 * face + d * frand3(v);
            }
            next[7] = mean + d * frand3([s; 3]);
            corners = next;
        }
    }

    #[test]
    fn hermite_matches_endpoints_and_tangents() {
        assert_eq!(hermite(2.0, 5.0, 1.0, -1.0, 0.0), 2.0);
        assert_eq!(hermite(2.0, 5.0, 1.0, -1.0, 1.0), 5.0);
        // Midpoint by hand: 2*0.5 + 5*0.5 + 1*0.125 + (-1)*(-0.125) = 3.75.
        assert_eq!(hermite(2.0, 5.0, 1.0, -1.0, 0.5), 3.75);
    }

    #[test]
    fn frand_is_in_range() {
        for s in [-1000i64, -1, 0, 1, 12345, 1 << 40] {
            let v = frand(s);
            assert!((-1.0..=1.0).contains(&v), "{v}");
        }
        // Seed 0: 1 - 1376312589/2^30 (hand-computed).
        assert_eq!(frand(0), 1.0 - 1376312589.0 / 1073741824.0);
    }
}
