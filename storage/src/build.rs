//! Streaming, bounded-memory map building: per-thread sinks, writer threads, sorted runs,
//! external k-way merge, blocks, and the final file.
//!
//! Design (the bounding box is known only at the end):
//! 1. Tracing threads push into their own [`PhotonSink`] (a buffer of `chunk_photons`);
//!    full chunks travel over a bounded crossbeam channel (backpressure: a tracer blocks
//!    while the writers are behind) to the writer thread(s).
//! 2. A writer gathers chunks into a run of about half the memory budget. When the caller
//!    gave a bounding-box hint (the scene's extent, known to mkpmap), the run is sorted by
//!    63-bit Morton key in that box and spilled sorted; otherwise it is spilled unsorted.
//!    A writer's last run is not spilled: it stays in memory (where it already is) and is
//!    sorted at the end by all the build's threads, so a map that fits in one run never
//!    touches the disk before its blocks are written.
//! 3. At [`MapBuilder::finish`] the real box is known. The key box is the hint if every
//!    photon fell inside it, else the tight box; runs keyed in another box (or unsorted)
//!    are re-sorted one at a time (memory: one run). Sorting uses the full order of
//!    [`crate::spill::SpillRec::full_cmp`], so the file does not depend on push order.
//!    The in-memory runs are keyed and sorted in parallel on the caller's rayon pool.
//! 4. A k-way merge of the runs (on disk and in memory) streams photons in final order into
//!    blocks of
//!    `block_photons`, compressed in parallel batches and written to a spill file; the
//!    index and tree are built from the block bounds (memory: ~200 bytes per block).
//! 5. The final file is assembled beside the destination and renamed into place. The spill
//!    directory is a temporary directory removed on drop, on error and on panic, and so is
//!    the temporary map file; a program that exits on a signal without unwinding calls
//!    [`crate::cleanup::remove_temporary_files`] first (both are registered there).
//!
//! Memory: `memory_budget` is split 1/8 to chunks in flight, 1/2 to the writers' runs and
//! 1/4 to merge read buffers; each live sink holds another `chunk_photons × 48` bytes.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use crossbeam::channel::{bounded, Receiver, Sender};
use rayon::prelude::*;

use crate::block::{encode_block, Compression, EncodedBlock};
use crate::checksum::checksum64;
use crate::cleanup::Registered;
use crate::codec::{dir_flags, rgbe_decode, rgbe_encode_dithered};
use crate::error::{io_err, Error, Result};
use crate::format::{assemble, IndexEntry, MapHeader, VERSION};
use crate::morton::KeyBox;
use crate::photon::{MapKind, Photon};
use crate::spill::{
    key_and_sort, read_run, remove_run, spill_dir, write_run, Run, RunReader, SpillRec,
};

/// How a map is built.
#[derive(Debug, Clone)]
pub struct BuildOptions {
    /// Photons each sink buffers before handing a chunk to the writers.
    pub chunk_photons: usize,
    /// Bytes the build may use for chunks in flight, runs and merge buffers.
    pub memory_budget: usize,
    pub compression: Compression,
    /// Photons per block (the unit of compression and caching).
    pub block_photons: usize,
    /// Photons per group (the unit of pruning inside a block).
    pub group_photons: usize,
    /// The producing command line, shown by pmapinfo.
    pub command_line: String,
    /// A box expected to hold every photon (e.g. the scene's), so runs can be sorted as
    /// they are spilled. Photons outside it are still stored correctly, at the cost of a
    /// re-sort pass.
    pub bounds_hint: Option<([f64; 3], [f64; 3])>,
    /// Where spill files go (default: the destination's directory).
    pub spill_dir: Option<PathBuf>,
    pub writer_threads: usize,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            chunk_photons: 4096,
            memory_budget: 256 << 20,
            compression: Compression::Raw,
            block_photons: 32768,
            group_photons: 32,
            command_line: String::new(),
            bounds_hint: None,
            spill_dir: None,
            writer_threads: 1,
        }
    }
}

/// What a finished build produced.
#[derive(Debug, Clone)]
pub struct MapSummary {
    pub path: PathBuf,
    pub header: MapHeader,
    /// Photons dropped because their position was not finite.
    pub rejected: u64,
    /// Sorted runs merged: spilled to disk, and the writers' last runs kept in memory.
    pub runs: usize,
    /// Whether runs had to be re-sorted at the end (no hint, or photons outside it).
    pub resorted: bool,
}

struct SinkShared {
    tx: Sender<Vec<SpillRec>>,
    chunk: usize,
    rejected: AtomicU64,
}

/// A tracing thread's handle for pushing photons. Clone one per thread (each clone has its
/// own buffer); dropping it flushes its photons. All sinks must be dropped before
/// [`MapBuilder::finish`].
pub struct PhotonSink {
    buf: Vec<SpillRec>,
    shared: Arc<SinkShared>,
}

impl PhotonSink {
    /// Stores a photon (blocks while the writers are behind). Photons with a non-finite
    /// position are counted in [`MapSummary::rejected`] and dropped.
    pub fn push(&mut self, p: Photon) {
        if !p.pos.iter().all(|c| c.is_finite()) {
            self.shared.rejected.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.buf.push(SpillRec {
            key: 0,
            pos: p.pos,
            // Seeded by the photon's position (not its arrival order): deterministic.
            flux: rgbe_encode_dithered(
                p.flux,
                p.pos[0].to_bits()
                    ^ p.pos[1].to_bits().rotate_left(21)
                    ^ p.pos[2].to_bits().rotate_left(42),
            ),
            dir_flags: dir_flags(p.dir, p.flags),
            source: p.source,
        });
        if self.buf.len() >= self.shared.chunk {
            self.flush();
        }
    }

    /// Hands the buffered photons to the writers now.
    pub fn flush(&mut self) {
        if self.buf.is_empty() {
            return;
        }
        let chunk = std::mem::replace(&mut self.buf, Vec::with_capacity(self.shared.chunk));
        // A send fails only when the writers have stopped on an error, which finish reports.
        let _ = self.shared.tx.send(chunk);
    }
}

impl Clone for PhotonSink {
    fn clone(&self) -> Self {
        PhotonSink {
            buf: Vec::with_capacity(self.shared.chunk),
            shared: self.shared.clone(),
        }
    }
}

impl Drop for PhotonSink {
    fn drop(&mut self) {
        self.flush();
    }
}

struct WriterOut {
    runs: Vec<Run>,
    /// The last run, never spilled: unsorted.
    tail: Vec<SpillRec>,
    count: u64,
    min: [f64; 3],
    max: [f64; 3],
}

/// Builds one photon map file from photons pushed by any number of threads.
pub struct MapBuilder {
    path: PathBuf,
    kind: MapKind,
    opts: BuildOptions,
    shared: Option<Arc<SinkShared>>,
    writers: Vec<JoinHandle<Result<WriterOut>>>,
    spill: tempfile::TempDir,
    /// Lists the spill directory in [`crate::cleanup`] while the build lives.
    _registered: Registered,
}

/// An abandoned build stops its writers before the spill directory goes, so no run is
/// being written into it while it is removed. With sinks still alive elsewhere the writers
/// cannot stop; they are left to fail on the removed directory.
impl Drop for MapBuilder {
    fn drop(&mut self) {
        let Some(shared) = self.shared.take() else {
            return;
        };
        if Arc::strong_count(&shared) > 1 {
            return;
        }
        drop(shared); // closes the channel
        for w in std::mem::take(&mut self.writers) {
            let _ = w.join();
        }
    }
}

const REC_MEM: usize = std::mem::size_of::<SpillRec>();

impl MapBuilder {
    /// Starts a build of `path` (written only by `finish`).
    pub fn new(path: impl AsRef<Path>, kind: MapKind, opts: BuildOptions) -> Result<MapBuilder> {
        let path = path.as_ref().to_path_buf();
        let bad = |m: String| Err(Error::InvalidArgument(m));
        if opts.chunk_photons == 0 || opts.writer_threads == 0 {
            return bad("chunk_photons and writer_threads must be at least 1".into());
        }
        if opts.block_photons == 0 || opts.block_photons > 1 << 24 {
            return bad(format!(
                "block_photons {} is not in 1..=16777216",
                opts.block_photons
            ));
        }
        if opts.group_photons == 0 || opts.group_photons > opts.block_photons {
            return bad(format!(
                "group_photons {} is not in 1..=block_photons",
                opts.group_photons
            ));
        }
        if let Compression::Zstd { level, .. } = opts.compression {
            if !(-7..=22).contains(&level) {
                return bad(format!("zstd level {level} is not in -7..=22"));
            }
        }
        let dir = match (&opts.spill_dir, path.parent()) {
            (Some(d), _) => d.clone(),
            (None, Some(p)) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let spill = spill_dir(&dir)?;
        let in_flight = (opts.memory_budget / 8 / (opts.chunk_photons * REC_MEM)).max(1);
        let (tx, rx) = bounded::<Vec<SpillRec>>(in_flight);
        let run_cap =
            (opts.memory_budget / 2 / opts.writer_threads / REC_MEM).max(opts.chunk_photons);
        let key_box = opts.bounds_hint.map(|(lo, hi)| KeyBox::new(lo, hi));
        let writers = (0..opts.writer_threads)
            .map(|id| {
                let rx = rx.clone();
                let dir = spill.path().to_path_buf();
                let chunk = opts.chunk_photons;
                std::thread::Builder::new()
                    .name(format!("pmap-writer-{id}"))
                    .spawn(move || writer_loop(rx, dir, id, run_cap, chunk, key_box))
                    .map_err(io_err(spill.path(), "cannot start a writer thread"))
            })
            .collect::<Result<Vec<_>>>()?;
        let chunk = opts.chunk_photons;
        Ok(MapBuilder {
            path,
            kind,
            opts,
            shared: Some(Arc::new(SinkShared {
                tx,
                chunk,
                rejected: AtomicU64::new(0),
            })),
            writers,
            _registered: Registered::new(spill.path()),
            spill,
        })
    }

    /// A new sink for one tracing thread.
    pub fn sink(&self) -> PhotonSink {
        let shared = self.shared.clone().expect("builder is live until finish");
        PhotonSink {
            buf: Vec::with_capacity(shared.chunk),
            shared,
        }
    }

    /// The directory holding this build's spill files (removed when the build ends).
    pub fn spill_path(&self) -> &Path {
        self.spill.path()
    }

    /// Sorts, merges and writes the map; every sink must have been dropped.
    pub fn finish(mut self) -> Result<MapSummary> {
        let shared = self.shared.take().expect("finish runs once");
        let live = Arc::strong_count(&shared) - 1;
        if live > 0 {
            self.shared = Some(shared);
            return Err(Error::SinksAlive { live });
        }
        let rejected = shared.rejected.load(Ordering::Relaxed);
        drop(shared); // closes the channel: writers spill their last run and return
        let mut runs = Vec::new();
        let mut tails: Vec<Vec<SpillRec>> = Vec::new();
        let (mut count, mut min, mut max) = (0u64, [f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut first_err = None;
        for w in std::mem::take(&mut self.writers) {
            match w.join() {
                Ok(Ok(out)) => {
                    runs.extend(out.runs);
                    if !out.tail.is_empty() {
                        tails.push(out.tail);
                    }
                    count += out.count;
                    for a in 0..3 {
                        min[a] = min[a].min(out.min[a]);
                        max[a] = max[a].max(out.max[a]);
                    }
                }
                Ok(Err(e)) => first_err = first_err.or(Some(e)),
                Err(_) => first_err = first_err.or(Some(Error::WriterPanicked)),
            }
        }
        if let Some(e) = first_err {
            return Err(e);
        }
        if count == 0 {
            (min, max) = ([0.0; 3], [0.0; 3]);
        }
        let key_box = match self.opts.bounds_hint {
            Some((lo, hi)) if (0..3).all(|a| lo[a] <= min[a] && max[a] <= hi[a]) => {
                KeyBox::new(lo, hi)
            }
            _ => KeyBox::new(min, max),
        };
        let mut resorted = false;
        let mut buf = Vec::new();
        for (i, run) in runs.iter_mut().enumerate() {
            if run.keyed_on != Some(key_box) {
                resorted = true;
                read_run(run, &mut buf)?;
                key_and_sort(&mut buf, &key_box);
                let path = self.spill.path().join(format!("resorted-{i}.run"));
                let new = write_run(path, &buf, Some(key_box))?;
                remove_run(run);
                *run = new;
            }
        }
        drop(buf);
        if !tails.is_empty()
            && self.opts.bounds_hint.map(|(lo, hi)| KeyBox::new(lo, hi)) != Some(key_box)
        {
            // Without a usable hint the writers could not have sorted these either.
            resorted = true;
        }
        for tail in &mut tails {
            par_key_and_sort(tail, &key_box);
        }
        let merged = runs.len() + tails.len();
        let header = self.merge_and_write(&runs, tails, key_box, count, min, max)?;
        Ok(MapSummary {
            path: self.path.clone(),
            header,
            rejected,
            runs: merged,
            resorted,
        })
    }

    fn merge_and_write(
        &self,
        runs: &[Run],
        tails: Vec<Vec<SpillRec>>,
        key_box: KeyBox,
        count: u64,
        min: [f64; 3],
        max: [f64; 3],
    ) -> Result<MapHeader> {
        let blocks_path = self.spill.path().join("blocks.tmp");
        let mut blocks = File::options()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&blocks_path)
            .map_err(io_err(&blocks_path, "cannot create block spill file"))?;
        let read_buf = (self.opts.memory_budget / 4 / runs.len().max(1)).clamp(16 << 10, 4 << 20);
        let mut readers = runs
            .iter()
            .map(|r| RunReader::open(r, key_box, read_buf).map(Source::Disk))
            .collect::<Result<Vec<_>>>()?;
        readers.extend(tails.into_iter().map(|t| Source::Memory(t.into_iter())));
        let centre = [0, 1, 2].map(|a| 0.5 * (min[a] + max[a]));
        let mut out = BlockSink {
            opts: &self.opts,
            file: &mut blocks,
            path: &blocks_path,
            pending: Vec::new(),
            current: Vec::with_capacity(self.opts.block_photons),
            index: Vec::new(),
            offset: 0,
            centre,
            sum_flux: [0.0; 3],
            sum_d: [0.0; 3],
            sum_d2: 0.0,
        };
        if let [only] = &mut readers[..] {
            // One run: already in final order.
            while let Some(rec) = only.next_rec()? {
                out.push(rec)?;
            }
        } else {
            let mut heap = std::collections::BinaryHeap::with_capacity(readers.len());
            for (i, r) in readers.iter_mut().enumerate() {
                if let Some(rec) = r.next_rec()? {
                    heap.push(Head { rec, run: i });
                }
            }
            while let Some(Head { rec, run }) = heap.pop() {
                out.push(rec)?;
                if let Some(next) = readers[run].next_rec()? {
                    heap.push(Head { rec: next, run });
                }
            }
        }
        out.finish_blocks()?;
        let n = count.max(1) as f64;
        let mean_d = out.sum_d.map(|s| s / n);
        let cog = [0, 1, 2].map(|a| centre[a] + mean_d[a]);
        let var = out.sum_d2 / n - mean_d.iter().map(|d| d * d).sum::<f64>();
        let header = MapHeader {
            kind: self.kind,
            command_line: self.opts.command_line.clone(),
            photon_count: count,
            block_count: out.index.len(),
            block_photons: self.opts.block_photons as u32,
            group_photons: self.opts.group_photons as u32,
            compression: self.opts.compression,
            average_flux: out.sum_flux.map(|s| s / n),
            bounds_min: min,
            bounds_max: max,
            centre_of_gravity: if count == 0 { [0.0; 3] } else { cog },
            mean_distance: var.max(0.0).sqrt(),
            format_version: VERSION,
            file_len: 0,
            blocks_len: out.offset,
        };
        let (index, blocks_len) = (std::mem::take(&mut out.index), out.offset);
        drop(out);
        assemble(&self.path, &header, &index, &mut blocks, blocks_len)?;
        let file_len = std::fs::metadata(&self.path)
            .map_err(io_err(&self.path, "cannot stat the written map"))?
            .len();
        Ok(MapHeader { file_len, ..header })
    }
}

/// Where the merge reads a sorted run from.
enum Source {
    Disk(RunReader),
    Memory(std::vec::IntoIter<SpillRec>),
}

impl Source {
    fn next_rec(&mut self) -> Result<Option<SpillRec>> {
        match self {
            Source::Disk(r) => r.next_rec(),
            Source::Memory(it) => Ok(it.next()),
        }
    }
}

/// [`key_and_sort`] on the current rayon pool (the same order: a total one).
fn par_key_and_sort(recs: &mut [SpillRec], key_box: &KeyBox) {
    recs.par_iter_mut()
        .with_min_len(4096)
        .for_each(|r| r.key = key_box.key(r.pos));
    crate::spill::par_sort_full_order(recs);
}

/// The smallest record of a run, ordered for a min-heap.
struct Head {
    rec: SpillRec,
    run: usize,
}

impl PartialEq for Head {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Head {}
impl PartialOrd for Head {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Head {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.rec.full_cmp(&self.rec).then_with(|| o.run.cmp(&self.run))
    }
}

/// Cuts the merged stream into blocks, compresses batches in parallel and appends them.
struct BlockSink<'a> {
    opts: &'a BuildOptions,
    file: &'a mut File,
    path: &'a Path,
    pending: Vec<Vec<SpillRec>>,
    current: Vec<SpillRec>,
    index: Vec<IndexEntry>,
    offset: u64,
    centre: [f64; 3],
    sum_flux: [f64; 3],
    sum_d: [f64; 3],
    sum_d2: f64,
}

impl BlockSink<'_> {
    fn push(&mut self, r: SpillRec) -> Result<()> {
        let f = rgbe_decode(r.flux);
        let mut d2 = 0.0;
        for (a, fa) in f.iter().enumerate() {
            self.sum_flux[a] += *fa as f64;
            let d = r.pos[a] - self.centre[a];
            self.sum_d[a] += d;
            d2 += d * d;
        }
        self.sum_d2 += d2;
        self.current.push(r);
        if self.current.len() == self.opts.block_photons {
            // Cut the block where its Morton range crosses its coarsest cell boundary, so
            // that a block does not span two distant cells (a box over both would overlap
            // many others); the rest starts the next block. Keys are sorted, so the first
            // photon has a 0 at the highest bit where first and last differ.
            let first = self.current[0].key;
            let last = self.current[self.current.len() - 1].key;
            let mut cut = self.current.len();
            if first != last {
                let h = 63 - (first ^ last).leading_zeros();
                let split = self.current.partition_point(|r| r.key >> h == first >> h);
                if split >= self.opts.block_photons / 4 {
                    cut = split;
                }
            }
            let rest = self.current.split_off(cut);
            let mut next = Vec::with_capacity(self.opts.block_photons);
            next.extend_from_slice(&rest);
            let full = std::mem::replace(&mut self.current, next);
            self.pending.push(full);
            if self.pending.len() >= 2 * rayon::current_num_threads() {
                self.write_pending()?;
            }
        }
        Ok(())
    }

    fn finish_blocks(&mut self) -> Result<()> {
        if !self.current.is_empty() {
            let last = std::mem::take(&mut self.current);
            self.pending.push(last);
        }
        self.write_pending()?;
        self.file
            .flush()
            .map_err(io_err(self.path, "cannot write block spill file"))
    }

    fn write_pending(&mut self) -> Result<()> {
        let (group, compression) = (self.opts.group_photons, self.opts.compression);
        let encoded: Vec<EncodedBlock> = self
            .pending
            .par_iter()
            .map(|recs| encode_block(recs, group, compression))
            .collect::<Result<_>>()?;
        self.pending.clear();
        for b in encoded {
            self.file
                .write_all(&b.stored)
                .map_err(io_err(self.path, "cannot write block spill file"))?;
            self.index.push(IndexEntry {
                offset: self.offset,
                stored_len: b.stored.len() as u32,
                payload_len: b.payload_len as u32,
                count: b.count as u32,
                checksum: checksum64(&b.stored),
                frame: b.frame,
                min: b.min,
                max: b.max,
            });
            self.offset += b.stored.len() as u64;
        }
        Ok(())
    }
}

fn writer_loop(
    rx: Receiver<Vec<SpillRec>>,
    dir: PathBuf,
    id: usize,
    run_cap: usize,
    chunk: usize,
    key_box: Option<KeyBox>,
) -> Result<WriterOut> {
    let mut out = WriterOut {
        runs: Vec::new(),
        tail: Vec::new(),
        count: 0,
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };
    let mut buf: Vec<SpillRec> = Vec::with_capacity(run_cap + chunk);
    let spill = |buf: &mut Vec<SpillRec>, out: &mut WriterOut| -> Result<()> {
        if let Some(kb) = &key_box {
            key_and_sort(buf, kb);
        }
        let path = dir.join(format!("w{id}-{}.run", out.runs.len()));
        out.runs.push(write_run(path, buf, key_box)?);
        buf.clear();
        Ok(())
    };
    for c in rx {
        out.count += c.len() as u64;
        for r in &c {
            for a in 0..3 {
                out.min[a] = out.min[a].min(r.pos[a]);
                out.max[a] = out.max[a].max(r.pos[a]);
            }
        }
        buf.extend_from_slice(&c);
        if buf.len() >= run_cap {
            spill(&mut buf, &mut out)?;
        }
    }
    // The last run stays in memory: finish sorts it with every thread of the build.
    out.tail = buf;
    Ok(out)
}
