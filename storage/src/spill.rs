//! Spill records and sorted runs: the temporary files of a build, in their own directory.
//!
//! A spill record keeps the position at full f64 precision (it is quantised only when its
//! final block is known) and the flux, direction and flags already in their stored encoding
//! (encoded by the tracing thread that pushed it). On disk a record is 34 bytes LE.

use std::cmp::Ordering;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{io_err, Result};
use crate::morton::KeyBox;

/// Bytes of a spill record on disk.
pub const SPILL_BYTES: usize = 34;

/// A photon between push and final block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpillRec {
    /// Morton key in the run's key box (0 until keyed).
    pub key: u64,
    pub pos: [f64; 3],
    pub flux: [u8; 4],
    pub dir_flags: u32,
    pub source: u16,
}

impl SpillRec {
    /// The total order of the final file: Morton key, then every stored bit, so the same
    /// set of photons gives the same file whatever order threads pushed them in.
    #[inline]
    pub fn full_cmp(&self, other: &SpillRec) -> Ordering {
        self.key
            .cmp(&other.key)
            .then_with(|| self.pos[0].total_cmp(&other.pos[0]))
            .then_with(|| self.pos[1].total_cmp(&other.pos[1]))
            .then_with(|| self.pos[2].total_cmp(&other.pos[2]))
            .then_with(|| self.flux.cmp(&other.flux))
            .then_with(|| self.dir_flags.cmp(&other.dir_flags))
            .then_with(|| self.source.cmp(&other.source))
    }

    fn to_bytes(self) -> [u8; SPILL_BYTES] {
        let mut b = [0u8; SPILL_BYTES];
        for a in 0..3 {
            b[a * 8..a * 8 + 8].copy_from_slice(&self.pos[a].to_le_bytes());
        }
        b[24..28].copy_from_slice(&self.flux);
        b[28..32].copy_from_slice(&self.dir_flags.to_le_bytes());
        b[32..34].copy_from_slice(&self.source.to_le_bytes());
        b
    }

    fn from_bytes(b: &[u8; SPILL_BYTES]) -> SpillRec {
        let f = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap_or([0; 8]));
        SpillRec {
            key: 0,
            pos: [f(0), f(8), f(16)],
            flux: [b[24], b[25], b[26], b[27]],
            dir_flags: u32::from_le_bytes([b[28], b[29], b[30], b[31]]),
            source: u16::from_le_bytes([b[32], b[33]]),
        }
    }
}

/// Keys and sorts records in `key_box`.
pub fn key_and_sort(recs: &mut [SpillRec], key_box: &KeyBox) {
    for r in recs.iter_mut() {
        r.key = key_box.key(r.pos);
    }
    sort_full_order(recs);
}

/// Buckets this small are finished by comparison sorting.
const RADIX_SMALL: usize = 64;

/// Sorts keyed records into [`SpillRec::full_cmp`] order: an in-place most-significant-digit
/// radix sort on the Morton key (8 bits a level, no extra memory), comparison sorting only
/// small buckets and runs of equal keys. The order is total and records equal under it are
/// identical, so the result is the comparison sort's, at a fraction of its comparisons.
pub fn sort_full_order(recs: &mut [SpillRec]) {
    radix_level(recs, 56);
}

/// [`sort_full_order`] with the top level's buckets sorted on the current rayon pool.
pub fn par_sort_full_order(recs: &mut [SpillRec]) {
    use rayon::prelude::*;
    if recs.len() <= RADIX_SMALL {
        recs.sort_unstable_by(SpillRec::full_cmp);
        return;
    }
    let bounds = partition_by_digit(recs, 56);
    let mut buckets = Vec::with_capacity(256);
    let mut rest = recs;
    for &(start, end) in bounds.iter() {
        let (bucket, tail) = std::mem::take(&mut rest).split_at_mut(end - start);
        buckets.push(bucket);
        rest = tail;
    }
    buckets.into_par_iter().for_each(|b| radix_level(b, 48));
}

fn radix_level(recs: &mut [SpillRec], shift: u32) {
    if recs.len() <= RADIX_SMALL {
        recs.sort_unstable_by(SpillRec::full_cmp);
        return;
    }
    let bounds = partition_by_digit(recs, shift);
    for &(start, end) in bounds.iter() {
        let bucket = &mut recs[start..end];
        if shift == 0 {
            // Equal keys: the rest of the order decides.
            bucket.sort_unstable_by(SpillRec::full_cmp);
        } else {
            radix_level(bucket, shift - 8);
        }
    }
}

/// Permutes `recs` in place into buckets by the key's byte at `shift` (American flag
/// sort); returns each bucket's range.
fn partition_by_digit(recs: &mut [SpillRec], shift: u32) -> [(usize, usize); 256] {
    let digit = |r: &SpillRec| ((r.key >> shift) & 0xff) as usize;
    let mut counts = [0usize; 256];
    for r in recs.iter() {
        counts[digit(r)] += 1;
    }
    let mut bounds = [(0usize, 0usize); 256];
    let mut acc = 0;
    for (b, &c) in bounds.iter_mut().zip(counts.iter()) {
        *b = (acc, acc + c);
        acc += c;
    }
    let mut next: [usize; 256] = std::array::from_fn(|d| bounds[d].0);
    for d in 0..256 {
        let end = bounds[d].1;
        while next[d] < end {
            let b = digit(&recs[next[d]]);
            if b == d {
                next[d] += 1;
            } else {
                recs.swap(next[d], next[b]);
                next[b] += 1;
            }
        }
    }
    bounds
}

/// A run on disk: sorted in `keyed_on`, or unsorted when `None`.
#[derive(Debug)]
pub struct Run {
    pub path: PathBuf,
    pub count: u64,
    pub keyed_on: Option<KeyBox>,
}

/// Writes `recs` as a run file.
pub fn write_run(path: PathBuf, recs: &[SpillRec], keyed_on: Option<KeyBox>) -> Result<Run> {
    let file = File::create(&path).map_err(io_err(&path, "cannot create spill file"))?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    for r in recs {
        w.write_all(&r.to_bytes())
            .map_err(io_err(&path, "cannot write spill file"))?;
    }
    w.flush()
        .map_err(io_err(&path, "cannot write spill file"))?;
    Ok(Run {
        path,
        count: recs.len() as u64,
        keyed_on,
    })
}

/// Reads a run back in order, keying each record in `key_box`.
pub struct RunReader {
    reader: BufReader<File>,
    remaining: u64,
    key_box: KeyBox,
    path: PathBuf,
}

impl RunReader {
    pub fn open(run: &Run, key_box: KeyBox, buffer_bytes: usize) -> Result<RunReader> {
        let file = File::open(&run.path).map_err(io_err(&run.path, "cannot open spill file"))?;
        Ok(RunReader {
            reader: BufReader::with_capacity(buffer_bytes.max(SPILL_BYTES), file),
            remaining: run.count,
            key_box,
            path: run.path.clone(),
        })
    }

    pub fn next_rec(&mut self) -> Result<Option<SpillRec>> {
        if self.remaining == 0 {
            return Ok(None);
        }
        let mut b = [0u8; SPILL_BYTES];
        self.reader
            .read_exact(&mut b)
            .map_err(io_err(&self.path, "cannot read spill file"))?;
        self.remaining -= 1;
        let mut r = SpillRec::from_bytes(&b);
        r.key = self.key_box.key(r.pos);
        Ok(Some(r))
    }
}

/// Reads a whole run into `out` (for re-sorting in a new key box).
pub fn read_run(run: &Run, out: &mut Vec<SpillRec>) -> Result<()> {
    out.clear();
    let mut rd = RunReader::open(run, KeyBox::new([0.0; 3], [0.0; 3]), 1 << 20)?;
    while let Some(r) = rd.next_rec()? {
        out.push(r);
    }
    Ok(())
}

/// Removes a run file (best effort: the spill directory is removed on drop anyway).
pub fn remove_run(run: &Run) {
    let _ = std::fs::remove_file(&run.path);
}

/// A fresh spill directory beside `near` (or in `dir` when given); removed with its
/// contents when dropped, which covers errors and panics.
pub fn spill_dir(dir: &Path) -> Result<tempfile::TempDir> {
    tempfile::Builder::new()
        .prefix(".radphoton-spill-")
        .tempdir_in(dir)
        .map_err(io_err(dir, "cannot create spill directory"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn records(n: usize, seed: u64, coarse: bool) -> Vec<SpillRec> {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                // Coarse positions collide in key and often in everything.
                let c = |r: &mut rand_pcg::Pcg64Mcg| {
                    if coarse {
                        r.gen_range(0..4) as f64 * 0.25
                    } else {
                        r.gen::<f64>()
                    }
                };
                SpillRec {
                    key: 0,
                    pos: [c(&mut rng), c(&mut rng), c(&mut rng)],
                    flux: [rng.gen_range(0..3), 1, 2, 128],
                    dir_flags: rng.gen_range(0..3),
                    source: rng.gen_range(0..2),
                }
            })
            .collect()
    }

    #[test]
    fn radix_order_is_the_comparison_order() {
        let kb = KeyBox::new([0.0; 3], [1.0; 3]);
        for (n, coarse) in [
            (0, false),
            (1, false),
            (63, false),
            (64, true),
            (65, false),
            (3000, true),
            (20_000, false),
            (20_000, true),
        ] {
            let mut a = records(n, n as u64 + 1, coarse);
            for r in a.iter_mut() {
                r.key = kb.key(r.pos);
            }
            let mut b = a.clone();
            let mut c = a.clone();
            b.sort_unstable_by(SpillRec::full_cmp);
            sort_full_order(&mut a);
            par_sort_full_order(&mut c);
            assert_eq!(a, b, "{n} {coarse}");
            assert_eq!(c, b, "{n} {coarse}");
        }
        // Keys that differ only in their lowest byte, and the highest bit pattern.
        let mut d: Vec<SpillRec> = (0..500u64)
            .map(|i| SpillRec {
                key: (u64::MAX >> 1) - (i * 7919) % 256,
                pos: [i as f64, 0.0, 0.0],
                flux: [0; 4],
                dir_flags: 0,
                source: 0,
            })
            .collect();
        let mut e = d.clone();
        e.sort_unstable_by(SpillRec::full_cmp);
        sort_full_order(&mut d);
        assert_eq!(d, e);
    }
}
