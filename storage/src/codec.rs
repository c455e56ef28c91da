//! The stored photon record and its encodings (explicit little-endian, alignment 1).
//!
//! [`PackedPhoton`] is 19 bytes (RADIANCE: 27 bytes on disk, 24 in memory):
//!
//! | bytes | field | encoding |
//! |-------|-------|----------|
//! | 0..9 | position | 3 × 24-bit LE, quantised in the block's frame: `p = min + q·scale`, `scale = extent / (2²⁴−1)` |
//! | 9..13 | flux | RGBE: three 8-bit mantissas sharing an 8-bit exponent (RADIANCE's COLR range) |
//! | 13..17 | direction + flags | u32 LE: bits 0..14 and 14..28 are the octahedral code of the normal (or incident direction), bits 28..32 the flags |
//! | 17..19 | source | u16 LE emitting source index |
//!
//! In a block the records are stored as groups of fields (see [`crate::block`]); this
//! struct is the record of one photon as a query carries it.
//!
//! Error bounds (tested below): position ≤ `scale/2` per axis plus a few ulps of the
//! coordinate's magnitude, i.e. 3.0e-8 of the block's extent whatever the scene's scale
//! (format version 1 kept 32 bits, 1.2e-10: the 8 extra bits per axis were incompressible
//! noise, 2 of its 11.5 bytes per photon compressed, and finer than f32 world coordinates
//! wherever a block is smaller than its distance from the origin); flux < 1/127.75 ≈ 2⁻⁷ of the largest channel, rounded up or down at random with the probability of the fraction so a map of equal-flux photons carries no systematic error (RGBE was chosen over three f16: 4 bytes instead
//! of 6 and RADIANCE's full exponent range, where f16 would underflow per-photon fluxes below
//! 6e-8 W); direction ≤ 4e-4 rad (0.023°).

use bytemuck::{Pod, Zeroable};

use crate::photon::{Photon, PhotonFlags};

/// Bytes of one stored photon.
pub const RECORD_BYTES: usize = 19;

/// Bits of a quantised coordinate.
pub const Q_BITS: u32 = 24;

/// The largest quantised coordinate.
pub const Q_LIMIT: u32 = (1 << Q_BITS) - 1;

/// The largest quantised coordinate, as a float.
pub const Q_MAX: f64 = Q_LIMIT as f64;

const OCT_BITS: u32 = 14;
// Even, so that 0 (and with it the axes) is exactly representable.
const OCT_MAX: u32 = (1 << OCT_BITS) - 2;
const OCT_MASK: u32 = (1 << OCT_BITS) - 1;

/// One photon as stored in a block. All fields are byte arrays, so a block's bytes can be
/// viewed as `&[PackedPhoton]` at any alignment.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct PackedPhoton {
    pub q: [[u8; 3]; 3],
    pub flux: [u8; 4],
    pub dir_flags: [u8; 4],
    pub source: [u8; 2],
}

const _: () = assert!(std::mem::size_of::<PackedPhoton>() == RECORD_BYTES);

impl PackedPhoton {
    /// The quantised position.
    #[inline]
    pub fn quantised(&self) -> [u32; 3] {
        self.q.map(u24)
    }

    /// The full photon, given the block's frame.
    #[inline]
    pub fn decode(&self, frame: &Frame) -> Photon {
        let dir_flags = u32::from_le_bytes(self.dir_flags);
        Photon {
            pos: frame.dequantise(self.quantised()),
            dir: oct_decode(dir_flags & ((1 << (2 * OCT_BITS)) - 1)),
            flux: rgbe_decode(self.flux),
            source: u16::from_le_bytes(self.source),
            flags: (dir_flags >> 28) as u8,
        }
    }
}

/// A 24-bit little-endian value.
#[inline(always)]
pub fn u24(b: [u8; 3]) -> u32 {
    b[0] as u32 | (b[1] as u32) << 8 | (b[2] as u32) << 16
}

/// The 3 low bytes of `v`, little-endian.
#[inline(always)]
pub fn u24_bytes(v: u32) -> [u8; 3] {
    let b = v.to_le_bytes();
    [b[0], b[1], b[2]]
}

/// The quantisation frame of a block: origin and step per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Frame {
    pub min: [f64; 3],
    pub scale: [f64; 3],
}

impl Frame {
    /// The frame spanning `[min, max]` (componentwise; finite inputs).
    pub fn spanning(min: [f64; 3], max: [f64; 3]) -> Frame {
        let mut scale = [0.0; 3];
        for a in 0..3 {
            let s = (max[a] - min[a]) / Q_MAX;
            scale[a] = if s.is_finite() && s > 0.0 { s } else { 0.0 };
        }
        Frame { min, scale }
    }

    /// The quantised coordinates of `p` (clamped into the frame).
    #[inline]
    pub fn quantise(&self, p: [f64; 3]) -> [u32; 3] {
        let mut q = [0u32; 3];
        for a in 0..3 {
            if self.scale[a] > 0.0 {
                q[a] = ((p[a] - self.min[a]) / self.scale[a])
                    .round()
                    .clamp(0.0, Q_MAX) as u32;
            }
        }
        q
    }

    /// The position of quantised coordinates. Monotone in each `q`, so the decoded
    /// positions of a group lie in the box decoded from the group's quantised bounds.
    #[inline]
    pub fn dequantise(&self, q: [u32; 3]) -> [f64; 3] {
        [
            self.min[0] + q[0] as f64 * self.scale[0],
            self.min[1] + q[1] as f64 * self.scale[1],
            self.min[2] + q[2] as f64 * self.scale[2],
        ]
    }
}

/// Encodes a photon in `frame`.
pub fn pack(
    frame: &Frame,
    pos: [f64; 3],
    flux: [u8; 4],
    dir_flags: u32,
    source: u16,
) -> PackedPhoton {
    let q = frame.quantise(pos);
    PackedPhoton {
        q: q.map(u24_bytes),
        flux,
        dir_flags: dir_flags.to_le_bytes(),
        source: source.to_le_bytes(),
    }
}

/// The direction and flags word of a photon.
pub fn dir_flags(dir: [f32; 3], flags: u8) -> u32 {
    oct_encode(dir) | (((flags & PhotonFlags::STORED) as u32) << 28)
}

/// RGBE encoding with rounding to nearest (RADIANCE truncates): non-finite or negative
/// channels are 0. Deterministic rounding gives every photon of equal flux the same error,
/// which then adds up instead of averaging out: the photon store uses
/// [`rgbe_encode_dithered`].
pub fn rgbe_encode(c: [f32; 3]) -> [u8; 4] {
    rgbe_encode_with(c, 0.5)
}

/// RGBE encoding whose mantissas are rounded up with probability equal to their fraction,
/// decided by `seed` (a hash of the photon, so the result does not depend on threads):
/// the decoded flux is then unbiased over many photons. A map of equal-flux photons (what
/// mkpmap makes) otherwise carries one systematic rounding error, up to 0.39 %, in every
/// density estimate.
pub fn rgbe_encode_dithered(c: [f32; 3], seed: u64) -> [u8; 4] {
    // Top 53 bits of a SplitMix64 finaliser as a uniform number in [0, 1).
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    rgbe_encode_with(c, (z >> 11) as f64 / (1u64 << 53) as f64)
}

/// RGBE with mantissas `floor(v * scale + offset)`: 0.5 rounds to nearest, a uniform
/// `offset` in [0, 1) rounds stochastically.
fn rgbe_encode_with(c: [f32; 3], offset: f64) -> [u8; 4] {
    let c = c.map(|v| {
        if v.is_finite() && v > 0.0 {
            v as f64
        } else {
            0.0
        }
    });
    let m = c[0].max(c[1]).max(c[2]);
    if m < 1e-38 {
        return [0; 4];
    }
    // m = mant * 2^e with mant in [0.5, 1): read e from the f64 exponent bits (m is normal).
    let mut e = ((m.to_bits() >> 52) & 0x7ff) as i32 - 1022;
    let mut scale = 2f64.powi(8 - e);
    if (m * scale + offset).floor() >= 256.0 {
        // Rounds up to the next power of two: one exponent higher, where 256 is 128.
        e += 1;
        scale *= 0.5;
    }
    if e > 127 {
        return [255, 255, 255, 255];
    }
    if e < -127 {
        return [0; 4];
    }
    let b = c.map(|v| (v * scale + offset).floor().min(255.0) as u8);
    [b[0], b[1], b[2], (e + 128) as u8]
}

/// Decodes RGBE (exact: every stored value is representable in f32 range up to 2^127).
#[inline]
pub fn rgbe_decode(b: [u8; 4]) -> [f32; 3] {
    if b[3] == 0 {
        return [0.0; 3];
    }
    // 2^(e-136) built from its exponent bits (always a normal f64).
    let f = f64::from_bits(((b[3] as u64 + 1023) - 136) << 52);
    [
        (b[0] as f64 * f) as f32,
        (b[1] as f64 * f) as f32,
        (b[2] as f64 * f) as f32,
    ]
}

fn sign_not_zero(v: f64) -> f64 {
    if v < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Octahedral code of a direction: two 14-bit components in the low 28 bits.
pub fn oct_encode(d: [f32; 3]) -> u32 {
    let [x, y, z] = d.map(|v| v as f64);
    let l1 = x.abs() + y.abs() + z.abs();
    let (mut u, mut v) = if l1 > 0.0 && l1.is_finite() {
        (x / l1, y / l1)
    } else {
        (0.0, 0.0)
    };
    if l1.is_finite() && l1 > 0.0 && z < 0.0 {
        let (pu, pv) = (u, v);
        u = (1.0 - pv.abs()) * sign_not_zero(pu);
        v = (1.0 - pu.abs()) * sign_not_zero(pv);
    }
    let quant = |t: f64| {
        ((t * 0.5 + 0.5) * OCT_MAX as f64)
            .round()
            .clamp(0.0, OCT_MAX as f64) as u32
    };
    quant(u) | (quant(v) << OCT_BITS)
}

/// Unit direction of an octahedral code.
#[inline]
pub fn oct_decode(code: u32) -> [f32; 3] {
    // f32 throughout: its rounding (~1e-7) is far below the code's step (1.2e-4).
    const STEP: f32 = 2.0 / OCT_MAX as f32;
    let deq = |c: u32| (c & OCT_MASK).min(OCT_MAX) as f32 * STEP - 1.0;
    let (mut u, mut v) = (deq(code), deq(code >> OCT_BITS));
    let z = 1.0 - u.abs() - v.abs();
    if z < 0.0 {
        let (pu, pv) = (u, v);
        u = (1.0 - pv.abs()).copysign(pu);
        v = (1.0 - pu.abs()).copysign(pv);
    }
    let inv = 1.0 / (u * u + v * v + z * z).sqrt();
    [u * inv, v * inv, z * inv]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn record_is_19_bytes_align_1() {
        assert_eq!(std::mem::size_of::<PackedPhoton>(), 19);
        assert_eq!(std::mem::align_of::<PackedPhoton>(), 1);
    }

    #[test]
    fn dithered_rgbe_is_unbiased_over_many_photons() {
        // Equal fluxes halfway between two mantissa steps: rounding to nearest is off by
        // the same amount for all; dithered, the mean error over n photons has standard
        // error 0.5 step / sqrt(n) (a step is 1/256..1/128 of the value).
        let v = [153.5f32 / 512.0, 0.2, 0.1];
        let n = 20_000u64;
        let mut sum = [0f64; 3];
        for i in 0..n {
            let d = rgbe_decode(rgbe_encode_dithered(v, i));
            for k in 0..3 {
                sum[k] += d[k] as f64;
            }
        }
        for k in 0..3 {
            let mean = sum[k] / n as f64;
            let rel = (mean / v[k] as f64 - 1.0).abs();
            // 5 standard errors of 0.5/128/sqrt(n) relative.
            assert!(
                rel < 5.0 * 0.5 / 128.0 / (n as f64).sqrt(),
                "channel {k}: {rel}"
            );
        }
        let nearest = rgbe_decode(rgbe_encode(v));
        assert!((nearest[0] as f64 / v[0] as f64 - 1.0).abs() > 1e-3);
        // Every dithered code decodes to a neighbour of the value: within one step.
        for i in 0..1000 {
            let d = rgbe_decode(rgbe_encode_dithered([255.9, 1.0, 0.0], i));
            assert!((d[0] - 255.9).abs() <= 1.0 + 1e-3, "{d:?}");
        }
    }

    #[test]
    fn rgbe_error_within_2_pow_minus_8_of_max_channel() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            let e: i32 = rng.gen_range(-100..100);
            let base = 2f64.powi(e);
            let c = [0, 1, 2].map(|_| (rng.gen::<f64>() * base) as f32);
            let d = rgbe_decode(rgbe_encode(c));
            let m = c.iter().cloned().fold(0.0f32, f32::max) as f64;
            for a in 0..3 {
                let err = (d[a] as f64 - c[a] as f64).abs() / m;
                worst = worst.max(err);
            }
        }
        // The max channel's mantissa is in [127.75, 256) (127.75 when rounding carried into
        // the exponent): half a step is at most 0.5/127.75 of it.
        assert!(worst <= 0.5 / 127.75 * 1.00001, "worst {worst}");
        assert_eq!(rgbe_decode(rgbe_encode([0.0, -1.0, f32::NAN])), [0.0; 3]);
        // Encoding a decoded value is exact (merging maps does not drift).
        let c = rgbe_decode(rgbe_encode([0.3, 0.2, 0.1]));
        assert_eq!(rgbe_decode(rgbe_encode(c)), c);
    }

    #[test]
    fn oct_error_below_4e_4_rad() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut worst = 0.0f64;
        for _ in 0..100_000 {
            let d = [0, 1, 2].map(|_| rng.gen_range(-1.0f32..1.0));
            let n = d.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
            if n < 1e-3 {
                continue;
            }
            let r = oct_decode(oct_encode(d)).map(|c| c as f64);
            // atan2(|a×b|, a·b) is accurate for tiny angles, where acos(a·b) is not.
            let a = d.map(|c| c as f64 / n);
            let cross = [
                a[1] * r[2] - a[2] * r[1],
                a[2] * r[0] - a[0] * r[2],
                a[0] * r[1] - a[1] * r[0],
            ];
            let sin = cross.iter().map(|c| c * c).sum::<f64>().sqrt();
            let cos: f64 = (0..3).map(|i| a[i] * r[i]).sum();
            worst = worst.max(sin.atan2(cos));
        }
        assert!(worst < 4e-4, "worst angle {worst}");
        for axis in [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]] {
            let r = oct_decode(oct_encode(axis));
            assert!(
                (0..3).all(|a| (r[a] - axis[a]).abs() < 1e-6),
                "{axis:?} -> {r:?}"
            );
        }
        assert_eq!(oct_decode(oct_encode([0.0; 3])), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn quantisation_error_bounded_at_every_scale() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for &(centre, extent) in &[
            (0.0, 1.0),
            (1e6, 1e6),
            (1e6, 1e-3),
            (-1e-6, 1e-6),
            (3.0, 0.0),
        ] {
            let min = [centre; 3];
            let max = [centre + extent; 3];
            let f = Frame::spanning(min, max);
            for _ in 0..10_000 {
                let p = [0, 1, 2].map(|_| centre + rng.gen::<f64>() * extent);
                let r = f.dequantise(f.quantise(p));
                let magnitude = f64::max(min[0].abs(), max[0].abs());
                // Half a quantisation step plus the rounding of min + q*scale.
                let bound = f.scale[0] * 0.5 + 4.0 * f64::EPSILON * magnitude;
                for a in 0..3 {
                    assert!((r[a] - p[a]).abs() <= bound, "{p:?} -> {r:?} bound {bound}");
                    assert!(r[a] >= f.min[a] && r[a] <= f.dequantise([Q_LIMIT; 3])[a]);
                }
            }
        }
    }
}
