//! Photon blocks: a run of photons in Morton order, quantised in the block's own frame,
//! with the bounds of each group of consecutive photons for pruning inside the block.
//!
//! Inside a block the photons are reordered into the leaves of a median-split kd-tree, each
//! leaf a group of `group_photons` consecutive photons; inside a group they are sorted
//! along the group's widest axis (of its stored bounds), so the order is canonical and
//! the sorted coordinate delta-codes well.
//!
//! Payload (what raw blocks store and the cache holds): the block's kd-tree, `2·groups − 1`
//! boxes of [`GroupBounds`] (12 bytes: the high 16 of the 24 bits of the minimum and
//! maximum quantised coordinates under a node, u16 LE), then the groups, each of `n`
//! photons as fields one after another: `n` 24-bit x, `n` y, `n` z, `n` RGBE fluxes, `n`
//! direction+flags words, `n` sources (19 bytes per photon, the fields of
//! [`PackedPhoton`]). A query's distance loop reads three dense coordinate arrays.
//!
//! The tree's boxes are stored by *sibling pairs*: box 0 is the root's, then one 24-byte
//! record per inner node holding its left child's box and its right child's box, so a
//! descent reads one record per level and decides near and far from it. A node over
//! groups `[g0, g1)` splits at `gl = g0 + (g1−g0)/2` ([`left_groups`]); records are numbered
//! depth first: the root's is record 0, the left child's (when it is an inner node)
//! record `r + 1`, the right child's record `r + (gl − g0)` (after the left subtree's
//! `gl − g0 − 1` records). Record `r` is boxes `1 + 2r` (left) and `2 + 2r` (right)
//! ([`TreeRecord`]). Format version 2 stored the same boxes one node after another depth
//! first, so a right child lay a whole subtree away from its sibling.
//!
//! A compressed block stores its tree uncompressed, then one zstd frame of the groups, so a
//! query prunes inside a block from the mapped file and decompresses (through the cache)
//! only blocks where it reaches a group. With `shuffle` the groups are transformed first: in each group the sorted
//! axis is stored as differences from the previous photon (the first from the group's
//! lower bound) and the other two axes relative to the group's lower bound, so their high
//! bytes are mostly zero; then every byte of the 19 is gathered into its own plane over
//! the whole block (all x byte 0s, then all x byte 1s, ...).

use bytemuck::{Pod, Zeroable};

use crate::codec::{pack, u24, u24_bytes, Frame, PackedPhoton, Q_BITS, Q_LIMIT, RECORD_BYTES};
use crate::error::{Error, Result};
use crate::spill::SpillRec;

/// Bytes of one group's bounds.
pub const GROUP_BYTES: usize = 12;

/// Low bits of a quantised coordinate below the 16 a [`GroupBounds`] keeps.
const BOUND_SHIFT: u32 = Q_BITS - 16;

/// How blocks are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// Uncompressed: read zero-copy from the mapped file.
    Raw,
    /// A zstd frame per block at `level` (1..=22), optionally delta-coded and byte-plane
    /// shuffled first.
    Zstd { level: i32, shuffle: bool },
}

impl Compression {
    /// "raw", "zstd:3" or "zstd:3+shuffle".
    pub fn describe(&self) -> String {
        match self {
            Compression::Raw => "raw".into(),
            Compression::Zstd { level, shuffle } => {
                format!("zstd:{level}{}", if *shuffle { "+shuffle" } else { "" })
            }
        }
    }
}

/// Conservative bounds of a group in quantised space (high 16 of each coordinate's 24 bits).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct GroupBounds {
    pub lo: [[u8; 2]; 3],
    pub hi: [[u8; 2]; 3],
}

impl GroupBounds {
    /// The world box holding every decoded photon of the group (exact: dequantisation is
    /// monotone).
    #[inline(always)]
    pub fn world_box(&self, frame: &Frame) -> ([f64; 3], [f64; 3]) {
        (frame.dequantise(self.q_lo()), frame.dequantise(self.q_hi()))
    }

    /// The lowest quantised coordinates the bounds allow.
    #[inline(always)]
    pub fn q_lo(&self) -> [u32; 3] {
        let v = |a: usize| (u16::from_le_bytes(self.lo[a]) as u32) << BOUND_SHIFT;
        [v(0), v(1), v(2)]
    }

    /// The highest quantised coordinates the bounds allow.
    #[inline(always)]
    pub fn q_hi(&self) -> [u32; 3] {
        let v = |a: usize| {
            ((u16::from_le_bytes(self.hi[a]) as u32) << BOUND_SHIFT) | ((1 << BOUND_SHIFT) - 1)
        };
        [v(0), v(1), v(2)]
    }

    /// The axis a group's photons are sorted along: the widest (the lowest on ties).
    pub fn sort_axis(&self) -> usize {
        let w = [0, 1, 2].map(|a| u16::from_le_bytes(self.hi[a]) - u16::from_le_bytes(self.lo[a]));
        let mut axis = 0;
        for a in 1..3 {
            if w[a] > w[axis] {
                axis = a;
            }
        }
        axis
    }

    fn of(lo: [u32; 3], hi: [u32; 3]) -> GroupBounds {
        GroupBounds {
            lo: lo.map(|v| ((v >> BOUND_SHIFT) as u16).to_le_bytes()),
            hi: hi.map(|v| ((v >> BOUND_SHIFT) as u16).to_le_bytes()),
        }
    }
}

/// A block ready to be written.
pub struct EncodedBlock {
    pub stored: Vec<u8>,
    pub payload_len: usize,
    pub count: usize,
    pub frame: Frame,
    /// Bounds of the decoded positions.
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// Payload bytes of a block of `count` photons in groups of `group`.
pub fn payload_len(count: usize, group: usize) -> usize {
    tree_nodes(count, group) * GROUP_BYTES + count * RECORD_BYTES
}

/// Bytes of the in-block tree of `count` photons in groups of `group`.
pub fn tree_bytes(count: usize, group: usize) -> usize {
    tree_nodes(count, group) * GROUP_BYTES
}

/// Nodes of the in-block tree of `count` photons in groups of `group`.
pub fn tree_nodes(count: usize, group: usize) -> usize {
    (2 * count.div_ceil(group)).saturating_sub(1)
}

/// Groups in the left subtree of a node over `groups` groups (matches [`kd_order`]).
#[inline]
pub fn left_groups(groups: usize) -> usize {
    groups / 2
}

/// Encodes sorted records as one block.
pub fn encode_block(
    recs: &[SpillRec],
    group: usize,
    compression: Compression,
) -> Result<EncodedBlock> {
    let recs = kd_ordered(recs, group);
    let recs = &recs[..];
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for r in recs {
        for a in 0..3 {
            min[a] = min[a].min(r.pos[a]);
            max[a] = max[a].max(r.pos[a]);
        }
    }
    let frame = Frame::spanning(min, max);
    let mut packed: Vec<PackedPhoton> = recs
        .iter()
        .map(|r| pack(&frame, r.pos, r.flux, r.dir_flags, r.source))
        .collect();
    let mut payload = Vec::with_capacity(payload_len(recs.len(), group));
    let leaves: Vec<([u32; 3], [u32; 3])> = packed
        .chunks(group)
        .map(|g| {
            let (mut lo, mut hi) = ([Q_LIMIT; 3], [0u32; 3]);
            for p in g {
                let q = p.quantised();
                for a in 0..3 {
                    lo[a] = lo[a].min(q[a]);
                    hi[a] = hi[a].max(q[a]);
                }
            }
            (lo, hi)
        })
        .collect();
    let (qlo_all, qhi_all) = if leaves.is_empty() {
        ([0; 3], [0; 3])
    } else {
        emit_tree(&leaves, &mut payload)
    };
    for (members, &(lo, hi)) in packed.chunks_mut(group).zip(&leaves) {
        let axis = GroupBounds::of(lo, hi).sort_axis();
        members.sort_unstable_by(|x, y| {
            (x.quantised()[axis], bytemuck::bytes_of(x))
                .cmp(&(y.quantised()[axis], bytemuck::bytes_of(y)))
        });
        write_group(members, &mut payload);
    }
    let stored = match compression {
        Compression::Raw => payload,
        Compression::Zstd { level, shuffle } => {
            let tree = tree_bytes(recs.len(), group);
            let (nodes, groups) = payload.split_at(tree);
            let transformed;
            let input = if shuffle {
                let nodes: &[GroupBounds] = bytemuck::cast_slice(nodes);
                transformed = transform(nodes, groups, recs.len(), group);
                &transformed[..]
            } else {
                groups
            };
            let mut stored = nodes.to_vec();
            stored.extend_from_slice(
                &zstd::bulk::compress(input, level)
                    .map_err(|e| Error::InvalidArgument(format!("zstd level {level}: {e}")))?,
            );
            stored
        }
    };
    Ok(EncodedBlock {
        stored,
        payload_len: payload_len(recs.len(), group),
        count: recs.len(),
        frame,
        min: frame.dequantise(qlo_all),
        max: frame.dequantise(qhi_all),
    })
}

/// Appends a group's photons field by field.
fn write_group(members: &[PackedPhoton], out: &mut Vec<u8>) {
    for a in 0..3 {
        members.iter().for_each(|p| out.extend_from_slice(&p.q[a]));
    }
    members.iter().for_each(|p| out.extend_from_slice(&p.flux));
    members
        .iter()
        .for_each(|p| out.extend_from_slice(&p.dir_flags));
    members
        .iter()
        .for_each(|p| out.extend_from_slice(&p.source));
}

/// Where each group's own box is stored in the tree (its index in the block's boxes), in
/// group order.
fn leaf_slots(groups: usize) -> Vec<u32> {
    fn rec(slot: u32, record: u32, g0: u32, g1: u32, out: &mut Vec<u32>) {
        if g1 - g0 == 1 {
            out.push(slot);
        } else {
            let gl = g0 + left_groups((g1 - g0) as usize) as u32;
            let (left, right) = TreeRecord::children(record, g0, gl);
            rec(left.slot, left.record, g0, gl, out);
            rec(right.slot, right.record, gl, g1, out);
        }
    }
    let mut out = Vec::with_capacity(groups);
    if groups > 0 {
        rec(0, 0, 0, groups as u32, &mut out);
    }
    out
}

/// A node of a block's tree as a descent holds it: where its own box is stored (`slot`)
/// and, for an inner node, the record holding its children's boxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeRecord {
    pub slot: u32,
    pub record: u32,
}

impl TreeRecord {
    /// The root: box 0, record 0.
    pub const ROOT: TreeRecord = TreeRecord { slot: 0, record: 0 };

    /// The children of the inner node with record `record` over groups `[g0, g1)` split at
    /// `gl`: (left, right). A child over one group has no record of its own (its `record`
    /// is then meaningless).
    #[inline(always)]
    pub fn children(record: u32, g0: u32, gl: u32) -> (TreeRecord, TreeRecord) {
        (
            TreeRecord {
                slot: 1 + 2 * record,
                record: record + 1,
            },
            TreeRecord {
                slot: 2 + 2 * record,
                record: record + (gl - g0),
            },
        )
    }
}

/// The delta-coded, byte-plane shuffled form of a block's groups (see the module doc).
fn transform(nodes: &[GroupBounds], groups: &[u8], count: usize, group: usize) -> Vec<u8> {
    let view = BlockView {
        nodes,
        data: groups,
        count,
        group,
    };
    let mut planes = vec![0u8; groups.len()];
    let leaves = leaf_slots(view.groups());
    for (g, &leaf) in leaves.iter().enumerate() {
        let bounds = &view.nodes[leaf as usize];
        let (lo, axis) = (bounds.q_lo(), bounds.sort_axis());
        let gv = view.group(g);
        let mut prev = lo[axis];
        for i in 0..gv.len() {
            let at = g * group + i;
            let mut q = gv.quantised(i);
            for (a, v) in q.iter_mut().enumerate() {
                let base = if a == axis { prev } else { lo[a] };
                if a == axis {
                    prev = *v;
                }
                *v = v.wrapping_sub(base) & Q_LIMIT;
            }
            let p = gv.packed(i);
            let mut rec = [0u8; RECORD_BYTES];
            for a in 0..3 {
                rec[3 * a..3 * a + 3].copy_from_slice(&u24_bytes(q[a]));
            }
            rec[9..13].copy_from_slice(&p.flux);
            rec[13..17].copy_from_slice(&p.dir_flags);
            rec[17..19].copy_from_slice(&p.source);
            for (plane, &byte) in rec.iter().enumerate() {
                planes[plane * count + at] = byte;
            }
        }
    }
    planes
}

/// Undoes [`transform`]: the groups of a block with tree `nodes`; `None` when the
/// lengths do not match.
pub fn untransform(
    nodes: &[GroupBounds],
    planes: &[u8],
    count: usize,
    group: usize,
) -> Option<Vec<u8>> {
    if group == 0 || planes.len() != count * RECORD_BYTES || nodes.len() != tree_nodes(count, group)
    {
        return None;
    }
    // Written straight into each group's fields: planes are read sequentially.
    let mut out = vec![0u8; planes.len()];
    let plane = |p: usize| &planes[p * count..(p + 1) * count];
    for (g, &leaf) in leaf_slots(count.div_ceil(group)).iter().enumerate() {
        let bounds = nodes.get(leaf as usize)?;
        let (lo, axis) = (bounds.q_lo(), bounds.sort_axis());
        let start = g * group;
        let m = group.min(count - start);
        let dst = &mut out[start * RECORD_BYTES..(start + m) * RECORD_BYTES];
        for (a, base) in lo.into_iter().enumerate() {
            let (b0, b1, b2) = (plane(3 * a), plane(3 * a + 1), plane(3 * a + 2));
            let coords = &mut dst[3 * a * m..3 * (a + 1) * m];
            let mut prev = base;
            for (i, c) in coords.chunks_exact_mut(3).enumerate() {
                let at = start + i;
                let d = u24([b0[at], b1[at], b2[at]]);
                let v = if a == axis {
                    prev = prev.wrapping_add(d) & Q_LIMIT;
                    prev
                } else {
                    base.wrapping_add(d) & Q_LIMIT
                };
                c.copy_from_slice(&u24_bytes(v));
            }
        }
        // Flux, direction+flags and source: bytes 9..19 of each record.
        for (offset, width) in [(9usize, 4usize), (13, 4), (17, 2)] {
            let field = &mut dst[offset * m..(offset + width) * m];
            for j in 0..width {
                let src = &plane(offset + j)[start..start + m];
                for (i, &byte) in src.iter().enumerate() {
                    field[width * i + j] = byte;
                }
            }
        }
    }
    Some(out)
}

/// Appends the tree over `leaves` (sibling-pair records, see the module doc) and returns
/// the bounds of them all.
fn emit_tree(leaves: &[([u32; 3], [u32; 3])], out: &mut Vec<u8>) -> ([u32; 3], [u32; 3]) {
    fn rec(
        leaves: &[([u32; 3], [u32; 3])],
        at: TreeRecord,
        boxes: &mut [GroupBounds],
    ) -> ([u32; 3], [u32; 3]) {
        let (lo, hi) = if leaves.len() == 1 {
            leaves[0]
        } else {
            let split = left_groups(leaves.len());
            let (l, r) = leaves.split_at(split);
            let (left, right) = TreeRecord::children(at.record, 0, split as u32);
            let (llo, lhi) = rec(l, left, boxes);
            let (rlo, rhi) = rec(r, right, boxes);
            (
                [0, 1, 2].map(|a| llo[a].min(rlo[a])),
                [0, 1, 2].map(|a| lhi[a].max(rhi[a])),
            )
        };
        boxes[at.slot as usize] = GroupBounds::of(lo, hi);
        (lo, hi)
    }
    let mut boxes = vec![GroupBounds::zeroed(); 2 * leaves.len() - 1];
    let all = rec(leaves, TreeRecord::ROOT, &mut boxes);
    out.extend_from_slice(bytemuck::cast_slice(&boxes));
    all
}

/// A block's photons reordered so that each run of `group` is a leaf of a median-split
/// kd-tree (widest axis first): compact, barely overlapping group boxes, where consecutive
/// photons of a Morton range can jump across a cell boundary. Deterministic: ties are broken
/// by the full photon order, so each leaf holds the same photons whatever the selection
/// algorithm (their order inside a group is set later, canonically).
fn kd_ordered(recs: &[SpillRec], group: usize) -> Vec<SpillRec> {
    // Selection moves 16-byte (coordinate, index) pairs, not 48-byte records.
    let mut keys: Vec<(f64, u32)> = (0..recs.len() as u32).map(|i| (0.0, i)).collect();
    kd_order(recs, &mut keys, group);
    keys.iter().map(|&(_, i)| recs[i as usize]).collect()
}

fn kd_order(recs: &[SpillRec], keys: &mut [(f64, u32)], group: usize) {
    if keys.len() <= group {
        return;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &(_, i) in keys.iter() {
        let p = recs[i as usize].pos;
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a)))
        .unwrap_or(0);
    for k in keys.iter_mut() {
        k.0 = recs[k.1 as usize].pos[axis];
    }
    let mid = left_groups(keys.len().div_ceil(group)) * group;
    keys.select_nth_unstable_by(mid, |x, y| {
        x.0.total_cmp(&y.0)
            .then_with(|| recs[x.1 as usize].full_cmp(&recs[y.1 as usize]))
    });
    let (left, right) = keys.split_at_mut(mid);
    kd_order(recs, left, group);
    kd_order(recs, right, group);
}

/// The view of a block payload.
#[derive(Clone, Copy)]
pub struct BlockView<'a> {
    /// The in-block kd-tree's boxes, by sibling pairs (see the module doc).
    pub nodes: &'a [GroupBounds],
    /// The groups, field by field.
    data: &'a [u8],
    count: usize,
    group: usize,
}

impl<'a> BlockView<'a> {
    /// Splits a payload of `count` photons; `None` when the length does not match.
    pub fn new(payload: &'a [u8], count: usize, group: usize) -> Option<BlockView<'a>> {
        if group == 0 || payload.len() != payload_len(count, group) {
            return None;
        }
        let (tree, groups) = payload.split_at(tree_bytes(count, group));
        BlockView::from_parts(tree, groups, count, group)
    }

    /// The view of a block's tree and groups held apart; `None` when the lengths do not
    /// match.
    pub fn from_parts(
        tree: &'a [u8],
        groups: &'a [u8],
        count: usize,
        group: usize,
    ) -> Option<BlockView<'a>> {
        if group == 0
            || tree.len() != tree_bytes(count, group)
            || groups.len() != count * RECORD_BYTES
        {
            return None;
        }
        Some(BlockView {
            nodes: bytemuck::try_cast_slice(tree).ok()?,
            data: groups,
            count,
            group,
        })
    }

    /// Photons in the block.
    pub fn len(&self) -> usize {
        self.count
    }

    /// True for a block without photons.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Groups in the block.
    pub fn groups(&self) -> usize {
        self.count.div_ceil(self.group)
    }

    /// Group `g` (< `groups()`).
    #[inline]
    pub fn group(&self, g: usize) -> GroupView<'a> {
        let start = g * self.group;
        let n = self.group.min(self.count - start);
        GroupView {
            n,
            bytes: &self.data[start * RECORD_BYTES..(start + n) * RECORD_BYTES],
        }
    }
}

/// One group's photons, field by field.
#[derive(Clone, Copy)]
pub struct GroupView<'a> {
    n: usize,
    bytes: &'a [u8],
}

impl<'a> GroupView<'a> {
    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The 24-bit coordinates of axis `a`, 3 bytes per photon.
    #[inline]
    pub fn coords(&self, a: usize) -> &'a [u8] {
        &self.bytes[3 * a * self.n..3 * (a + 1) * self.n]
    }

    /// The fluxes, directions and sources (what is read of the group's admitted photons).
    #[inline]
    pub fn fields_after_coords(&self) -> &'a [u8] {
        &self.bytes[9 * self.n..]
    }

    /// Axis `a`'s coordinates and one byte more (of the next field), so each can be read
    /// as 4 bytes.
    #[inline]
    pub fn coords_padded(&self, a: usize) -> &'a [u8] {
        &self.bytes[3 * a * self.n..3 * (a + 1) * self.n + 1]
    }

    /// Axis `a`'s coordinates, one 3-byte array per photon.
    #[inline]
    pub fn coord_triples(&self, a: usize) -> &'a [[u8; 3]] {
        bytemuck::cast_slice(self.coords(a))
    }

    /// The photons' RGBE fluxes.
    #[inline]
    pub fn fluxes(&self) -> &'a [[u8; 4]] {
        bytemuck::cast_slice(&self.bytes[9 * self.n..13 * self.n])
    }

    /// The photons' direction + flags words.
    #[inline]
    pub fn dir_flags(&self) -> &'a [[u8; 4]] {
        bytemuck::cast_slice(&self.bytes[13 * self.n..17 * self.n])
    }

    /// The photons' source indices.
    #[inline]
    pub fn sources(&self) -> &'a [[u8; 2]] {
        bytemuck::cast_slice(&self.bytes[17 * self.n..19 * self.n])
    }

    /// Photon `i`'s quantised position.
    #[inline]
    pub fn quantised(&self, i: usize) -> [u32; 3] {
        [0, 1, 2].map(|a| {
            let c = &self.coords(a)[3 * i..3 * i + 3];
            u24([c[0], c[1], c[2]])
        })
    }

    /// Photon `i`'s record.
    #[inline(always)]
    pub fn packed(&self, i: usize) -> PackedPhoton {
        PackedPhoton {
            q: [
                self.coord_triples(0)[i],
                self.coord_triples(1)[i],
                self.coord_triples(2)[i],
            ],
            flux: self.fluxes()[i],
            dir_flags: self.dir_flags()[i],
            source: self.sources()[i],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{dir_flags, rgbe_encode};

    fn recs(n: usize) -> Vec<SpillRec> {
        (0..n)
            .map(|i| {
                let t = i as f64;
                SpillRec {
                    key: i as u64,
                    pos: [(t * 0.37).sin() * 3.0, (t * 0.11).cos(), (t * 0.05) % 1.0],
                    flux: rgbe_encode([t as f32, 1.0, 0.5]),
                    dir_flags: dir_flags([0.0, (t * 0.3).sin() as f32, 1.0], (i % 16) as u8),
                    source: (i % 300) as u16,
                }
            })
            .collect()
    }

    /// Every encoding stores the same payload: the transform and its inverse are exact,
    /// including a last group shorter than the others, and the tree is stored uncompressed.
    #[test]
    fn zstd_transform_round_trips_to_the_raw_payload() {
        for (n, group) in [(1, 8), (7, 8), (100, 8), (1000, 32), (1000, 1000)] {
            let raw = encode_block(&recs(n), group, Compression::Raw).unwrap();
            assert_eq!(raw.stored.len(), payload_len(n, group));
            let tree = tree_bytes(n, group);
            for shuffle in [false, true] {
                let z =
                    encode_block(&recs(n), group, Compression::Zstd { level: 3, shuffle }).unwrap();
                assert_eq!(z.stored[..tree], raw.stored[..tree], "tree stored as is");
                let groups = zstd::bulk::decompress(&z.stored[tree..], n * RECORD_BYTES).unwrap();
                let groups = if shuffle {
                    let nodes: &[GroupBounds] = bytemuck::cast_slice(&z.stored[..tree]);
                    untransform(nodes, &groups, n, group).unwrap()
                } else {
                    groups
                };
                assert_eq!(
                    groups,
                    raw.stored[tree..],
                    "n={n} group={group} shuffle={shuffle}"
                );
            }
            // Photons inside a group are sorted along its widest axis.
            let view = BlockView::new(&raw.stored, n, group).unwrap();
            for (g, &leaf) in leaf_slots(view.groups()).iter().enumerate() {
                let axis = view.nodes[leaf as usize].sort_axis();
                let gv = view.group(g);
                assert!((1..gv.len()).all(|i| gv.quantised(i - 1)[axis] <= gv.quantised(i)[axis]));
            }
        }
        // A stream of the wrong length is refused, not misread.
        assert!(untransform(&[], &[0; 5], 1, 8).is_none());
    }

    /// The sibling-pair layout: walking the tree from the root through
    /// [`TreeRecord::children`] visits every stored box exactly once, each box covers its
    /// children's, and a leaf's box is its group's photons' bounds.
    #[test]
    fn sibling_pair_records_cover_their_subtrees() {
        for (n, group) in [(1, 8), (9, 8), (100, 8), (1000, 32), (777, 5)] {
            let raw = encode_block(&recs(n), group, Compression::Raw).unwrap();
            let view = BlockView::new(&raw.stored, n, group).unwrap();
            let mut seen = vec![0u32; view.nodes.len()];
            let within = |inner: &GroupBounds, outer: &GroupBounds| {
                (0..3).all(|a| {
                    outer.q_lo()[a] <= inner.q_lo()[a] && inner.q_hi()[a] <= outer.q_hi()[a]
                })
            };
            let mut stack = vec![(TreeRecord::ROOT, 0u32, view.groups() as u32)];
            while let Some((at, g0, g1)) = stack.pop() {
                seen[at.slot as usize] += 1;
                let bounds = view.nodes[at.slot as usize];
                if g1 - g0 == 1 {
                    let gv = view.group(g0 as usize);
                    for i in 0..gv.len() {
                        let q = gv.quantised(i);
                        assert!(
                            (0..3).all(|a| bounds.q_lo()[a] <= q[a] && q[a] <= bounds.q_hi()[a])
                        );
                    }
                    continue;
                }
                let gl = g0 + left_groups((g1 - g0) as usize) as u32;
                let (l, r) = TreeRecord::children(at.record, g0, gl);
                assert_eq!(r.slot, l.slot + 1, "siblings are stored side by side");
                assert!(within(&view.nodes[l.slot as usize], &bounds));
                assert!(within(&view.nodes[r.slot as usize], &bounds));
                stack.push((l, g0, gl));
                stack.push((r, gl, g1));
            }
            assert!(
                seen.iter().all(|&c| c == 1),
                "n={n} group={group}: {seen:?}"
            );
        }
    }
}
