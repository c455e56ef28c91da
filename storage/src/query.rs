//! Gathering: k nearest photons within a radius, and all photons within a radius.
//!
//! Both search best first over one priority queue that holds nodes of the block tree and
//! of the blocks' own group trees alike: from the nearest entry they descend along the
//! nearer child, queueing the farther one, for as long as nothing queued is nearer, and
//! stop when the nearest queued entry lies beyond the current search radius (the k-th
//! distance once k photons are held). Groups are thus searched in order of their boxes'
//! distance whatever block they are in, and the block trees are read from the mapped file,
//! so a compressed block is decompressed only when one of its groups is among the nearest.
//! Block boxes overlap (a block is a Morton range), so a per-block depth-first search would
//! fill the heap from whichever block comes first; best first, the groups of neighbouring
//! blocks are visited in one distance order (on 1e6 room photons: 140 instead of 255
//! photons admitted per k = 50 query).
//! The in-block trees store both children's boxes of a node in one record
//! ([`crate::block`]), so a level costs one read; records are depth first, so a right
//! child's record lies a subtree away: the descent prefetches it and the children's right
//! children a level ahead, and the coordinates of leaf groups two levels down. Prefetches
//! are hints only; results do not depend on them.
//! The caller owns the result buffer ([`Neighbours`]), whose scratch vectors are reused:
//! after the first few queries a search allocates nothing (on compressed maps a cache miss
//! still allocates its block).

use crate::block::{left_groups, GroupBounds, TreeRecord};
use crate::codec::{u24, PackedPhoton, RECORD_BYTES};
use crate::error::{Error, Result};
use crate::map::{BlockBytes, PhotonMap};
use crate::photon::Photon;

/// Photons of a group whose distances the leaf loop computes at once.
const CHUNK: usize = 32;

/// Asks the CPU to start loading `bytes` into its caches (a hint: no effect on results).
#[inline(always)]
fn prefetch(bytes: &[u8]) {
    #[cfg(target_arch = "x86_64")]
    for line in bytes.chunks(64) {
        // SAFETY: SSE is part of x86_64's baseline, and a prefetch of any address only
        // hints the cache (it cannot fault); this one is inside a live slice anyway.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                line.as_ptr().cast(),
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = bytes;
}

/// One photon found, with its squared distance to the query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    pub dist2: f64,
    pub photon: Photon,
}

/// A reusable result buffer; results are in increasing distance.
#[derive(Debug, Default)]
pub struct Neighbours {
    found: Vec<Neighbour>,
    heap: Vec<Candidate>,
    queue: Vec<Entry>,
    stats: QueryStats,
}

/// Work counters of the queries run with one [`Neighbours`] (cumulative; for profiling).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QueryStats {
    pub queries: u64,
    /// Blocks whose trees were entered.
    pub blocks: u64,
    /// Block payloads fetched (zero-copy for raw maps, from the cache otherwise); a block
    /// is fetched again when a query keeps more than a few open.
    pub fetched: u64,
    /// Groups whose photons were distance-tested.
    pub groups: u64,
    /// Photons within the search bound when tested (offered to the filter).
    pub admitted: u64,
}

impl Neighbours {
    pub fn new() -> Neighbours {
        Neighbours::default()
    }

    /// The photons found by the last query, nearest first.
    pub fn as_slice(&self) -> &[Neighbour] {
        &self.found
    }

    pub fn len(&self) -> usize {
        self.found.len()
    }

    pub fn is_empty(&self) -> bool {
        self.found.is_empty()
    }

    pub fn iter(&self) -> std::slice::Iter<'_, Neighbour> {
        self.found.iter()
    }

    /// Work done by the queries run with this buffer so far.
    pub fn stats(&self) -> QueryStats {
        self.stats
    }

    /// The largest squared distance found (the gathering radius²), 0 when empty.
    pub fn max_dist2(&self) -> f64 {
        self.found.last().map_or(0.0, |n| n.dist2)
    }
}

#[inline]
fn box_dist2(min: &[f64; 3], max: &[f64; 3], p: &[f64; 3]) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (min[a] - p[a]).max(p[a] - max[a]).max(0.0);
        d2 += d * d;
    }
    d2
}

#[inline]
fn centre_dist2(min: &[f64; 3], max: &[f64; 3], p: &[f64; 3]) -> f64 {
    let c = [0, 1, 2].map(|a| 0.5 * (min[a] + max[a]));
    dist2(&c, p)
}

#[inline]
fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// A kNN candidate: squared distance, block and photon index in the block. Only the k
/// survivors are decoded, at the end.
type Candidate = (f64, u32, u32);

/// A queued subtree: a block-tree node (`block == BLOCK_TREE`, `node` its index) or a node
/// of block `block`'s group tree over groups `[g0, g1)` (`node` the record of its children's
/// boxes; unused for a single group); `d2` is its box's distance.
#[derive(Debug, Clone, Copy)]
struct Entry {
    d2: f64,
    block: u32,
    node: u32,
    g0: u32,
    g1: u32,
}

const BLOCK_TREE: u32 = u32::MAX;

/// A binary min-heap of entries by distance (only `d2` is compared).
fn queue_push(q: &mut Vec<Entry>, e: Entry) {
    q.push(e);
    let mut i = q.len() - 1;
    while i > 0 {
        let parent = (i - 1) / 2;
        if q[parent].d2 <= e.d2 {
            break;
        }
        q[i] = q[parent];
        i = parent;
    }
    q[i] = e;
}

fn queue_pop(q: &mut Vec<Entry>) -> Option<Entry> {
    let top = *q.first()?;
    let Some(last) = q.pop() else {
        return Some(top);
    };
    let n = q.len();
    if n == 0 {
        return Some(top);
    }
    let mut i = 0;
    loop {
        let l = 2 * i + 1;
        if l >= n {
            break;
        }
        let r = l + 1;
        let small = if r < n && q[r].d2 < q[l].d2 { r } else { l };
        if q[small].d2 >= last.d2 {
            break;
        }
        q[i] = q[small];
        i = small;
    }
    q[i] = last;
    Some(top)
}

/// The max-heap of the k best, or the unbounded list of a radius search.
struct Collector<'a> {
    /// Radius search results.
    found: &'a mut Vec<Neighbour>,
    /// kNN: a max-heap of candidates by distance.
    heap: &'a mut Vec<Candidate>,
    /// Admitted is strictly below this: just above the caller's squared radius (so it
    /// is inclusive) until the heap is full, then the k-th's squared distance.
    limit: f64,
}

impl Collector<'_> {
    /// Whether something at `d2` could still enter the results: within the radius while
    /// the heap fills, then strictly nearer than the k-th.
    #[inline(always)]
    fn admits(&self, d2: f64) -> bool {
        d2 < self.limit
    }

    /// Adds a kNN candidate.
    #[inline(always)]
    fn insert(&mut self, k: usize, c: Candidate) {
        let h = &mut *self.heap;
        let dist2 = c.0;
        if h.len() < k {
            h.push(c);
            let mut i = h.len() - 1;
            while i > 0 {
                let parent = (i - 1) / 2;
                if h[parent].0 >= dist2 {
                    break;
                }
                h[i] = h[parent];
                i = parent;
            }
            h[i] = c;
            if h.len() >= k {
                self.limit = h[0].0;
            }
        } else {
            // Replace the root: move the hole down along the larger child, one comparison
            // per level against the new entry, writing each entry once.
            let n = h.len();
            let mut i = 0;
            loop {
                let l = 2 * i + 1;
                if l >= n {
                    break;
                }
                let r = l + 1;
                let big = if r < n && h[r].0 > h[l].0 { r } else { l };
                if h[big].0 <= dist2 {
                    break;
                }
                h[i] = h[big];
                i = big;
            }
            h[i] = c;
            self.limit = h[0].0;
        }
    }
}

/// The nearer of two boxes at squared distances `d0`, `d1` (ties: the nearer centre).
#[inline(always)]
fn first_is_nearer(
    d0: f64,
    d1: f64,
    b0: (&[f64; 3], &[f64; 3]),
    b1: (&[f64; 3], &[f64; 3]),
    at: &[f64; 3],
) -> bool {
    if d0 == d1 {
        centre_dist2(b0.0, b0.1, at) <= centre_dist2(b1.0, b1.1, at)
    } else {
        d0 < d1
    }
}

/// Blocks a query keeps open at once (their cache handles), replaced round robin.
const OPEN_BLOCKS: usize = 4;

impl PhotonMap {
    /// The `k` nearest photons to `at` within squared distance `max_dist2` (inclusive) that
    /// pass `filter`, nearest first, into `out`.
    pub fn knn<F: FnMut(&Photon) -> bool>(
        &self,
        at: [f64; 3],
        k: usize,
        max_dist2: f64,
        filter: F,
        out: &mut Neighbours,
    ) -> Result<()> {
        self.search::<true, F>(at, Some(k), max_dist2, filter, out)
    }

    /// Every photon within squared distance `max_dist2` of `at` (inclusive) that passes
    /// `filter`, nearest first, into `out`.
    pub fn within_radius<F: FnMut(&Photon) -> bool>(
        &self,
        at: [f64; 3],
        max_dist2: f64,
        filter: F,
        out: &mut Neighbours,
    ) -> Result<()> {
        self.search::<false, F>(at, None, max_dist2, filter, out)
    }

    /// `KNN` is `limit.is_some()`, as a constant so each query kind gets its own loop.
    fn search<const KNN: bool, F: FnMut(&Photon) -> bool>(
        &self,
        at: [f64; 3],
        limit: Option<usize>,
        max_dist2: f64,
        mut filter: F,
        out: &mut Neighbours,
    ) -> Result<()> {
        let Neighbours {
            found,
            heap,
            queue,
            stats,
        } = out;
        found.clear();
        heap.clear();
        queue.clear();
        stats.queries += 1;
        if !at.iter().all(|c| c.is_finite()) || max_dist2.is_nan() || max_dist2 < 0.0 {
            return Err(Error::InvalidArgument(format!(
                "photon query at {at:?} with squared radius {max_dist2}: coordinates must be finite, the radius non-negative"
            )));
        }
        if self.nodes.is_empty() || limit == Some(0) {
            return Ok(());
        }
        let k = limit.unwrap_or(usize::MAX);
        if KNN {
            let n = k.min(self.header.photon_count as usize);
            found.reserve(n);
            heap.reserve(n);
        }
        let mut c = Collector {
            found,
            heap,
            // One comparison per test: `d2 <= r2` is `d2 < next_up(r2)` (for an infinite
            // radius, every finite distance).
            limit: max_dist2.next_up(),
        };
        let group = self.header.group_photons as usize;
        let mut open: [(u32, Option<BlockBytes<'_>>); OPEN_BLOCKS] =
            std::array::from_fn(|_| (BLOCK_TREE, None));
        let mut next_open = 0;
        let mut current: (u32, &[GroupBounds], Option<&[u8]>) = (BLOCK_TREE, &[], None);
        let root = &self.nodes[0];
        queue_push(
            queue,
            Entry {
                d2: box_dist2(&root.min, &root.max, &at),
                block: BLOCK_TREE,
                node: 0,
                g0: 0,
                g1: 0,
            },
        );
        'search: while let Some(mut e) = queue_pop(queue) {
            if !c.admits(e.d2) {
                // The queue's nearest is out of reach, and so is everything behind it.
                break;
            }
            if e.block == BLOCK_TREE {
                // Down the block tree along the nearer child to a block.
                loop {
                    let node = &self.nodes[e.node as usize];
                    if node.block_count == 1 {
                        break;
                    }
                    let (l, r) = (e.node + 1, node.right);
                    let (ln, rn) = (&self.nodes[l as usize], &self.nodes[r as usize]);
                    let dl = box_dist2(&ln.min, &ln.max, &at);
                    let dr = box_dist2(&rn.min, &rn.max, &at);
                    let left_first =
                        first_is_nearer(dl, dr, (&ln.min, &ln.max), (&rn.min, &rn.max), &at);
                    let ((near, dn), (far, df)) = if left_first {
                        ((l, dl), (r, dr))
                    } else {
                        ((r, dr), (l, dl))
                    };
                    if c.admits(df) {
                        queue_push(
                            queue,
                            Entry {
                                d2: df,
                                node: far,
                                ..e
                            },
                        );
                    }
                    if !c.admits(dn) {
                        break;
                    }
                    e = Entry {
                        d2: dn,
                        node: near,
                        ..e
                    };
                    if queue.first().is_some_and(|t| t.d2 < e.d2) {
                        // Something queued is nearer: go on from there.
                        queue_push(queue, e);
                        continue 'search;
                    }
                }
                let node = &self.nodes[e.node as usize];
                if node.block_count != 1 || !c.admits(e.d2) {
                    continue;
                }
                // The block's group tree starts at its root (record 0).
                let b = node.first_block;
                let groups = self.index[b as usize].count.div_ceil(group as u32);
                e = Entry {
                    d2: e.d2,
                    block: b,
                    node: 0,
                    g0: 0,
                    g1: groups,
                };
                stats.blocks += 1;
            }
            let b = e.block as usize;
            // The tree is read from the mapped file in every encoding: blocks are
            // decompressed only where a group is reached. Consecutive entries are mostly of
            // one block: its tree and (raw) groups are looked up once per run.
            if current.0 != e.block {
                current = (e.block, self.block_tree(b)?, self.mapped_groups(b));
            }
            let nodes = current.1;
            let frame = &self.index[b].frame;
            // Raw: from the mapped file; compressed: only a block this query holds open.
            let mapped = current.2.or_else(|| {
                open.iter()
                    .find(|o| o.0 == e.block)
                    .and_then(|o| o.1.as_deref())
            });
            let count = self.index[b].count as usize;
            // A leaf group's coordinates are fetched ahead of their distance loop.
            let prefetch_group = |g: u32| {
                if let Some(m) = mapped {
                    let start = g as usize * group;
                    let n = group.min(count.saturating_sub(start));
                    if let Some(coords) = m.get(start * RECORD_BYTES..start * RECORD_BYTES + 9 * n)
                    {
                        prefetch(coords);
                    }
                }
            };
            // Down the group tree along the nearer child to a group. Each level reads one
            // record: both children's boxes side by side.
            let prefetch_record = |record: u32| {
                let at = 1 + 2 * record as usize;
                if let Some(pair) = nodes.get(at..at + 2) {
                    prefetch(bytemuck::cast_slice(pair));
                }
            };
            while e.g1 - e.g0 > 1 {
                let gl = e.g0 + left_groups((e.g1 - e.g0) as usize) as u32;
                let (lt, rt) = TreeRecord::children(e.node, e.g0, gl);
                // The right child's record lies a whole left subtree away (the left's is
                // next): it and both children's right children are fetched ahead, and
                // the photons of leaves at most two levels down.
                for (child, g0, n) in [(lt, e.g0, gl - e.g0), (rt, gl, e.g1 - gl)] {
                    if n <= 2 {
                        (g0..g0 + n).for_each(prefetch_group);
                    }
                    if n > 1 {
                        prefetch_record(child.record);
                        let nl = left_groups(n as usize) as u32;
                        if n - nl > 1 {
                            prefetch_record(child.record + nl);
                        }
                    }
                }
                let (l, r) = (lt.record, rt.record);
                let pair = &nodes[lt.slot as usize..rt.slot as usize + 1];
                let (llo, lhi) = pair[0].world_box(frame);
                let (rlo, rhi) = pair[1].world_box(frame);
                let dl = box_dist2(&llo, &lhi, &at);
                let dr = box_dist2(&rlo, &rhi, &at);
                let left = Entry {
                    d2: dl,
                    block: e.block,
                    node: l,
                    g0: e.g0,
                    g1: gl,
                };
                let right = Entry {
                    d2: dr,
                    block: e.block,
                    node: r,
                    g0: gl,
                    g1: e.g1,
                };
                let (near, far) = if first_is_nearer(dl, dr, (&llo, &lhi), (&rlo, &rhi), &at) {
                    (left, right)
                } else {
                    (right, left)
                };
                if c.admits(far.d2) {
                    queue_push(queue, far);
                }
                e = near;
                if !c.admits(e.d2) {
                    break;
                }
                if queue.first().is_some_and(|t| t.d2 < e.d2) {
                    // Groups are searched in one distance order across blocks, so a block
                    // is fetched only for a group among the nearest.
                    queue_push(queue, e);
                    continue 'search;
                }
            }
            if e.g1 - e.g0 != 1 || !c.admits(e.d2) {
                continue;
            }
            stats.groups += 1;
            let slot = match open.iter().position(|o| o.0 == e.block) {
                Some(i) => i,
                None => {
                    let i = next_open;
                    next_open = (next_open + 1) % OPEN_BLOCKS;
                    open[i] = (e.block, Some(self.block_bytes(b)?));
                    stats.fetched += 1;
                    i
                }
            };
            let Some(bytes) = &open[slot].1 else {
                continue;
            };
            let view = self.view(b, bytes)?;
            let gv = view.group(e.g0 as usize);
            // What the filter and the survivors read, fetched while the distances are
            // computed (1e6 raw photons: 4 % less time).
            prefetch(gv.fields_after_coords());
            let [xs, ys, zs] = [0, 1, 2].map(|a| gv.coord_triples(a));
            let (fluxes, dir_flags, sources) = (gv.fluxes(), gv.dir_flags(), gv.sources());
            let first = e.g0 * group as u32;
            for c0 in (0..gv.len()).step_by(CHUNK) {
                let c1 = (c0 + CHUNK).min(gv.len());
                // Distances of the chunk first, in a loop over three dense arrays of 3-byte
                // coordinates (iterated: no per-photon bounds checks); rounded exactly as
                // the decoded photon's position minus `at`.
                let mut d2s = [0f64; CHUNK];
                let (xs, ys, zs) = (&xs[c0..c1], &ys[c0..c1], &zs[c0..c1]);
                for (d2, ((x, y), z)) in d2s.iter_mut().zip(xs.iter().zip(ys).zip(zs)) {
                    let q = [u24(*x), u24(*y), u24(*z)];
                    let dx = (frame.min[0] + q[0] as f64 * frame.scale[0]) - at[0];
                    let dy = (frame.min[1] + q[1] as f64 * frame.scale[1]) - at[1];
                    let dz = (frame.min[2] + q[2] as f64 * frame.scale[2]) - at[2];
                    *d2 = dx * dx + dy * dy + dz * dz;
                }
                // The admitted photons' fields, iterated alongside (no bounds checks, so
                // what the filter does not read is never loaded once it is inlined).
                let records = xs
                    .iter()
                    .zip(ys)
                    .zip(zs)
                    .zip(&fluxes[c0..c1])
                    .zip(&dir_flags[c0..c1])
                    .zip(&sources[c0..c1]);
                for ((i, &d2), (((((x, y), z), flux), df), source)) in
                    (c0 as u32..).zip(&d2s).zip(records)
                {
                    if !c.admits(d2) {
                        continue;
                    }
                    stats.admitted += 1;
                    let packed = PackedPhoton {
                        q: [*x, *y, *z],
                        flux: *flux,
                        dir_flags: *df,
                        source: *source,
                    };
                    let photon = packed.decode(frame);
                    if !filter(&photon) {
                        continue;
                    }
                    if KNN {
                        // kNN keeps the photon's place; only the k survivors are decoded.
                        c.insert(k, (d2, e.block, first + i));
                    } else {
                        c.found.push(Neighbour { dist2: d2, photon });
                    }
                }
            }
        }
        if KNN {
            // Nearest first; ties in distance by place in the map, so the order is a
            // property of the map, not of the traversal.
            // Non-negative distances order as their bits.
            c.heap
                .sort_unstable_by_key(|&(d2, block, i)| (d2.to_bits(), block, i));
            // Consecutive survivors mostly share a block: its view is made once per run.
            let mut i_survivor = 0;
            let survivors = &c.heap[..];
            while i_survivor < survivors.len() {
                let block = survivors[i_survivor].1;
                let b = block as usize;
                let fetched;
                let bytes = match open.iter().find(|o| o.0 == block) {
                    Some((_, Some(bytes))) => bytes,
                    _ => {
                        fetched = self.block_bytes(b)?;
                        &fetched
                    }
                };
                let view = self.view(b, bytes)?;
                let frame = &self.index[b].frame;
                while let Some(&(dist2, _, i)) = survivors.get(i_survivor).filter(|s| s.1 == block)
                {
                    let gv = view.group(i as usize / group);
                    c.found.push(Neighbour {
                        dist2,
                        photon: gv.packed(i as usize % group).decode(frame),
                    });
                    i_survivor += 1;
                }
            }
        } else {
            found_sort(c.found);
        }
        Ok(())
    }
}

fn found_sort(found: &mut [Neighbour]) {
    found.sort_unstable_by(|a, b| {
        a.dist2
            .total_cmp(&b.dist2)
            .then_with(|| a.photon.pos[0].total_cmp(&b.photon.pos[0]))
            .then_with(|| a.photon.pos[1].total_cmp(&b.photon.pos[1]))
            .then_with(|| a.photon.pos[2].total_cmp(&b.photon.pos[2]))
    });
}
