//! The `-af` file: our own small binary format for saved records (not RADIANCE's
//! ambient file, whose records pack normals and gradients differently).
//!
//! Layout, little-endian:
//!
//! | bytes | content |
//! |-------|---------|
//! | 8     | magic `RPIRRCAC` |
//! | 4     | format version (`3`; version 2 lacked the occluded sectors, version 1 held the classic one-radius records) |
//! | 4     | header length `h` |
//! | h     | header text (UTF-8; the options the records were made with, informative) |
//! | 8     | record count `n` |
//! | 176 n | records: position, normal, value (RGB), radii (2), `u` direction, translational and rotational gradient, weight (21 `f64`), level (`i32`), occluded sectors (`u32` mask) |
//! | 8     | FNV-1a 64 checksum of every byte before it |
//!
//! Files are written beside their destination and renamed into place.

use super::record::Record;
use crate::material::Rgb;
use glam::DVec3;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"RPIRRCAC";
const VERSION: u32 = 3;
const REALS: usize = 21;
const RECORD_BYTES: usize = REALS * 8 + 8;
/// Longest header text accepted (a guard against reading a wrong file as a header).
const MAX_HEADER: usize = 1 << 20;

/// Errors reading or writing an `-af` file; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum CacheFileError {
    #[error("ambient file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("ambient file {path}: not an irradiance cache file (bad magic number)")]
    NotACache { path: PathBuf },
    #[error("ambient file {path}: format version {found} (this program reads version {VERSION})")]
    Version { path: PathBuf, found: u32 },
    #[error(
        "ambient file {path}: written by an older version of this program (format {found}; \
         this program reads version {VERSION}): delete it to start afresh"
    )]
    OlderVersion { path: PathBuf, found: u32 },
    #[error("ambient file {path}: truncated ({found} bytes, expected {expected})")]
    Truncated {
        path: PathBuf,
        found: usize,
        expected: usize,
    },
    #[error("ambient file {path}: checksum mismatch (the file is corrupt)")]
    Checksum { path: PathBuf },
    #[error("ambient file {path}: record {index} is invalid (non-finite value or radius)")]
    BadRecord { path: PathBuf, index: usize },
}

/// FNV-1a, 64 bits.
fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Encodes `records` with `header` as a complete file image.
pub fn encode(header: &str, records: &[Record]) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 + header.len() + records.len() * RECORD_BYTES);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&(records.len() as u64).to_le_bytes());
    for r in records {
        let v = r.value.to_array();
        let reals = [
            r.position.x,
            r.position.y,
            r.position.z,
            r.normal.x,
            r.normal.y,
            r.normal.z,
            v[0],
            v[1],
            v[2],
            r.radii[0],
            r.radii[1],
            r.u.x,
            r.u.y,
            r.u.z,
            r.pos_gradient.x,
            r.pos_gradient.y,
            r.pos_gradient.z,
            r.dir_gradient.x,
            r.dir_gradient.y,
            r.dir_gradient.z,
            r.weight,
        ];
        for x in reals {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&r.level.to_le_bytes());
        out.extend_from_slice(&r.occluded.to_le_bytes());
    }
    let sum = checksum(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Decodes a file image (`path` only names it in errors).
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Vec<Record>, CacheFileError> {
    let p = || path.to_path_buf();
    let truncated = |expected: usize| CacheFileError::Truncated {
        path: p(),
        found: bytes.len(),
        expected,
    };
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(CacheFileError::NotACache { path: p() });
    }
    let u32_at = |o: usize| -> Option<u32> {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let u64_at = |o: usize| -> Option<u64> {
        bytes.get(o..o + 8).map(|b| {
            let mut a = [0u8; 8];
            a.copy_from_slice(b);
            u64::from_le_bytes(a)
        })
    };
    let version = u32_at(8).ok_or_else(|| truncated(16))?;
    if version < VERSION {
        return Err(CacheFileError::OlderVersion {
            path: p(),
            found: version,
        });
    }
    if version != VERSION {
        return Err(CacheFileError::Version {
            path: p(),
            found: version,
        });
    }
    let header_len = u32_at(12).ok_or_else(|| truncated(16))? as usize;
    if header_len > MAX_HEADER {
        return Err(CacheFileError::NotACache { path: p() });
    }
    let count_at = 16 + header_len;
    let count = u64_at(count_at).ok_or_else(|| truncated(count_at + 16))? as usize;
    let body = count_at + 8;
    let expected = count
        .checked_mul(RECORD_BYTES)
        .and_then(|n| n.checked_add(body + 8))
        .ok_or(CacheFileError::NotACache { path: p() })?;
    if bytes.len() != expected {
        return Err(truncated(expected));
    }
    let sum_at = expected - 8;
    if u64_at(sum_at) != Some(checksum(&bytes[..sum_at])) {
        return Err(CacheFileError::Checksum { path: p() });
    }
    let f64_at = |o: usize| f64::from_bits(u64_at(o).unwrap_or(0));
    let mut records = Vec::with_capacity(count);
    for index in 0..count {
        let o = body + index * RECORD_BYTES;
        let x: Vec<f64> = (0..REALS).map(|k| f64_at(o + 8 * k)).collect();
        let level = u32_at(o + REALS * 8).unwrap_or(0) as i32;
        let occluded = u32_at(o + REALS * 8 + 4).unwrap_or(0);
        let r = Record {
            position: DVec3::new(x[0], x[1], x[2]),
            normal: DVec3::new(x[3], x[4], x[5]),
            value: Rgb::new(x[6], x[7], x[8]),
            radii: [x[9], x[10]],
            u: DVec3::new(x[11], x[12], x[13]),
            pos_gradient: DVec3::new(x[14], x[15], x[16]),
            dir_gradient: DVec3::new(x[17], x[18], x[19]),
            level,
            weight: x[20],
            occluded,
        };
        let finite = x.iter().all(|v| v.is_finite());
        if !finite || r.radii[0] <= 0.0 || r.radii[1] <= 0.0 || level < 0 {
            return Err(CacheFileError::BadRecord { path: p(), index });
        }
        records.push(r);
    }
    Ok(records)
}

pub fn read(path: &Path) -> Result<Vec<Record>, CacheFileError> {
    let bytes = std::fs::read(path).map_err(|source| CacheFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode(path, &bytes)
}

/// Writes the file beside `path` and renames it into place.
pub fn write(path: &Path, header: &str, records: &[Record]) -> Result<(), CacheFileError> {
    let io = |source| CacheFileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, encode(header, records)).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}
