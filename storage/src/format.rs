//! The photon map file: layout, writing ([`assemble`]) and checked parsing ([`parse`]).
//!
//! ```text
//! #?RADIANCE                                  text header, so getinfo and head work
//! mkpmap -apg global.gpm 1m scene.oct         the producing command line
//! FORMAT=Radphoton_Global_Photon_Map          (RADIANCE's own maps say Radiance_...)
//! PHOTON_MAP_TYPE=global
//! PHOTON_COUNT=1000000
//! AVERAGE_FLUX=r g b                          mean photon flux per channel
//! BOUNDING_BOX=xmin ymin zmin xmax ymax zmax
//! CENTRE_OF_GRAVITY=x y z
//! MEAN_DISTANCE=d                             RMS distance of photons from the centre of gravity
//! COMPRESSION=raw | zstd:L | zstd:L+shuffle
//! BLOCKS=n
//! RADPHOTON_PMAP_VERSION=3
//! <empty line>
//! preamble   192 bytes  "RPHOTMAP", version u32, kind u8, compression u8, zstd level i8,
//!                       shuffle u8, photon count u64, block count u64, photons per block u32,
//!                       photons per group u32, node count u64, offsets of nodes, index and
//!                       blocks u64, blocks length u64, average flux 3×f64, bounds 6×f64,
//!                       centre of gravity 3×f64, mean distance f64, reserved u64
//! nodes      64 bytes each: bounds 6×f64, first block u32, block count u32, right child u32,
//!                       reserved u32. A balanced tree over the Morton-ordered blocks (each
//!                       split halves the block range), in depth-first order: the left child
//!                       of node i is i+1, so a descent walks forward through memory.
//! index      128 bytes per block: offset (from the first block) u64, stored length u32,
//!                       payload length u32, photon count u32, reserved u32, checksum u64,
//!                       frame origin 3×f64, frame step 3×f64, decoded bounds 6×f64
//! blocks     stored block bytes, back to back (see `block`: the in-block tree by sibling
//!                       pairs, then the groups field by field, zstd-compressed or not)
//! footer     64 bytes: "RPHOTEND", version u32, reserved u32, preamble offset u64,
//!                       file length u64, checksum of text header + preamble u64, checksum
//!                       of nodes + index u64, checksum of the block checksums u64,
//!                       checksum of the footer's first 56 bytes u64
//! ```
//! All integers and floats are little-endian. `open` checks the footer, the header and the
//! nodes + index (small); each block's checksum is checked by `verify`, and by the cache
//! whenever a compressed block is loaded.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use crate::block::{payload_len, tree_bytes, Compression};
use crate::checksum::checksum64;
use crate::codec::Frame;
use crate::error::{io_err, Error, Result};
use crate::photon::MapKind;

/// The format version this build writes and reads.
///
/// Version 3 (session 5) stores each in-block tree by sibling pairs (see [`crate::block`]);
/// version 2 had the same boxes node by node. Other versions are refused with
/// [`Error::UnsupportedVersion`], which tells the user to rebuild the map with mkpmap.
pub const VERSION: u32 = 3;
const PREAMBLE_MAGIC: &[u8; 8] = b"RPHOTMAP";
const FOOTER_MAGIC: &[u8; 8] = b"RPHOTEND";
pub const PREAMBLE_BYTES: usize = 192;
pub const NODE_BYTES: usize = 64;
pub const INDEX_BYTES: usize = 128;
pub const FOOTER_BYTES: usize = 64;
const HEADER_START: &[u8] = b"#?RADIANCE\n";
const MAX_HEADER_BYTES: usize = 1 << 20;

/// What the header says about a map.
#[derive(Debug, Clone, PartialEq)]
pub struct MapHeader {
    pub kind: MapKind,
    pub command_line: String,
    pub photon_count: u64,
    pub block_count: usize,
    pub block_photons: u32,
    pub group_photons: u32,
    pub compression: Compression,
    /// Mean flux per RGB channel.
    pub average_flux: [f64; 3],
    pub bounds_min: [f64; 3],
    pub bounds_max: [f64; 3],
    pub centre_of_gravity: [f64; 3],
    /// RMS distance of the photons from the centre of gravity.
    pub mean_distance: f64,
    pub format_version: u32,
    /// Total file size in bytes.
    pub file_len: u64,
    /// Bytes of the stored blocks.
    pub blocks_len: u64,
}

impl MapHeader {
    /// Mean flux over the RGB channels, as RADIANCE's pmapinfo reports it.
    pub fn average_flux_grey(&self) -> f64 {
        self.average_flux.iter().sum::<f64>() / 3.0
    }

    /// File bytes per photon (0 for an empty map).
    pub fn bytes_per_photon(&self) -> f64 {
        if self.photon_count == 0 {
            0.0
        } else {
            self.file_len as f64 / self.photon_count as f64
        }
    }
}

/// One block's entry in the index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexEntry {
    pub offset: u64,
    pub stored_len: u32,
    pub payload_len: u32,
    pub count: u32,
    pub checksum: u64,
    pub frame: Frame,
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// A tree node: the bounds of a range of blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub first_block: u32,
    pub block_count: u32,
    /// Index of the right child (the left is the next node); unused in leaves.
    pub right: u32,
}

/// Builds the depth-first tree over `index` (nodes are about two per block).
pub fn build_tree(index: &[IndexEntry]) -> Vec<Node> {
    fn rec(index: &[IndexEntry], lo: usize, hi: usize, out: &mut Vec<Node>) {
        let me = out.len();
        let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for e in &index[lo..hi] {
            for a in 0..3 {
                min[a] = min[a].min(e.min[a]);
                max[a] = max[a].max(e.max[a]);
            }
        }
        out.push(Node {
            min,
            max,
            first_block: lo as u32,
            block_count: (hi - lo) as u32,
            right: 0,
        });
        if hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            rec(index, lo, mid, out);
            out[me].right = out.len() as u32;
            rec(index, mid, hi, out);
        }
    }
    let mut out = Vec::with_capacity(index.len() * 2);
    if !index.is_empty() {
        rec(index, 0, index.len(), &mut out);
    }
    out
}

struct Put(Vec<u8>);

impl Put {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
}

fn get_u32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn get_u64(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}
fn get_f64s<const N: usize>(b: &[u8], at: usize) -> [f64; N] {
    std::array::from_fn(|i| f64::from_bits(get_u64(b, at + 8 * i)))
}

fn text_header(h: &MapHeader) -> Vec<u8> {
    let cmd = if h.command_line.trim().is_empty() {
        "(unknown command)".to_string()
    } else {
        h.command_line.replace(['\n', '\r'], " ")
    };
    let v = |x: &[f64]| {
        x.iter()
            .map(|c| format!("{c:e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut s = String::new();
    s.push_str("#?RADIANCE\n");
    s.push_str(&cmd);
    s.push('\n');
    s.push_str(&format!("FORMAT={}\n", h.kind.format_name()));
    s.push_str(&format!("PHOTON_MAP_TYPE={}\n", h.kind.name()));
    s.push_str(&format!("PHOTON_COUNT={}\n", h.photon_count));
    s.push_str(&format!("AVERAGE_FLUX={}\n", v(&h.average_flux)));
    s.push_str(&format!(
        "BOUNDING_BOX={} {}\n",
        v(&h.bounds_min),
        v(&h.bounds_max)
    ));
    s.push_str(&format!("CENTRE_OF_GRAVITY={}\n", v(&h.centre_of_gravity)));
    s.push_str(&format!("MEAN_DISTANCE={:e}\n", h.mean_distance));
    s.push_str(&format!("COMPRESSION={}\n", h.compression.describe()));
    s.push_str(&format!("BLOCKS={}\n", h.block_count));
    s.push_str(&format!("RADPHOTON_PMAP_VERSION={VERSION}\n\n"));
    s.into_bytes()
}

/// Writes the map at `path` (beside it, then renamed into place): header, preamble, nodes
/// and index from memory, then the stored blocks copied from `blocks`.
pub fn assemble(
    path: &Path,
    header: &MapHeader,
    index: &[IndexEntry],
    blocks: &mut File,
    blocks_len: u64,
) -> Result<()> {
    let Sections {
        head, meta, footer, ..
    } = sections(header, index, blocks_len);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".radphoton-map-")
        .permissions(output_permissions())
        .tempfile_in(dir)
        .map_err(io_err(dir, "cannot create temporary map file"))?;
    let tmp_path = tmp.path().to_path_buf();
    let _registered = crate::cleanup::Registered::new(&tmp_path);
    let mut write = |tmp: &mut tempfile::NamedTempFile| -> std::io::Result<()> {
        let file = tmp.as_file_mut();
        file.write_all(&head)?;
        file.write_all(&meta)?;
        std::io::Seek::seek(blocks, std::io::SeekFrom::Start(0))?;
        let copied = std::io::copy(&mut std::io::Read::take(&mut *blocks, blocks_len), file)?;
        if copied != blocks_len {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                "block spill file is short",
            ));
        }
        file.write_all(&footer)?;
        file.sync_all()
    };
    // On any error the temporary file is removed when `tmp` drops.
    write(&mut tmp).map_err(io_err(&tmp_path, "cannot write temporary map file"))?;
    tmp.persist(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        what: "cannot rename the finished map into place",
        source: e.error,
    })?;
    Ok(())
}

/// The bytes of a map file around its blocks.
struct Sections {
    /// Text header and preamble.
    head: Vec<u8>,
    /// Tree nodes and block index.
    meta: Vec<u8>,
    footer: Vec<u8>,
    /// Where the blocks start in the file.
    #[cfg_attr(not(test), allow(dead_code))]
    blocks_offset: u64,
}

/// Lays out a map of `index` over `blocks_len` bytes of blocks (64-bit offsets throughout).
fn sections(header: &MapHeader, index: &[IndexEntry], blocks_len: u64) -> Sections {
    let nodes = build_tree(index);
    let mut head = text_header(header);
    let preamble_offset = head.len() as u64;
    let nodes_offset = preamble_offset + PREAMBLE_BYTES as u64;
    let index_offset = nodes_offset + (nodes.len() * NODE_BYTES) as u64;
    let blocks_offset = index_offset + (index.len() * INDEX_BYTES) as u64;
    let file_len = blocks_offset + blocks_len + FOOTER_BYTES as u64;

    let mut p = Put(Vec::with_capacity(PREAMBLE_BYTES));
    p.0.extend_from_slice(PREAMBLE_MAGIC);
    p.u32(VERSION);
    p.u8(header.kind.code());
    match header.compression {
        Compression::Raw => p.0.extend_from_slice(&[0, 0, 0]),
        Compression::Zstd { level, shuffle } => {
            p.0.extend_from_slice(&[1, level.clamp(-128, 127) as i8 as u8, shuffle as u8])
        }
    }
    p.u64(header.photon_count);
    p.u64(index.len() as u64);
    p.u32(header.block_photons);
    p.u32(header.group_photons);
    p.u64(nodes.len() as u64);
    p.u64(nodes_offset);
    p.u64(index_offset);
    p.u64(blocks_offset);
    p.u64(blocks_len);
    p.f64s(&header.average_flux);
    p.f64s(&header.bounds_min);
    p.f64s(&header.bounds_max);
    p.f64s(&header.centre_of_gravity);
    p.f64s(&[header.mean_distance]);
    p.u64(0);
    debug_assert_eq!(p.0.len(), PREAMBLE_BYTES);
    head.extend_from_slice(&p.0);
    let head_checksum = checksum64(&head);

    let mut meta = Put(Vec::with_capacity(
        nodes.len() * NODE_BYTES + index.len() * INDEX_BYTES,
    ));
    for n in &nodes {
        meta.f64s(&n.min);
        meta.f64s(&n.max);
        meta.u32(n.first_block);
        meta.u32(n.block_count);
        meta.u32(n.right);
        meta.u32(0);
    }
    let mut digest = Vec::with_capacity(index.len() * 8);
    for e in index {
        meta.u64(e.offset);
        meta.u32(e.stored_len);
        meta.u32(e.payload_len);
        meta.u32(e.count);
        meta.u32(0);
        meta.u64(e.checksum);
        meta.f64s(&e.frame.min);
        meta.f64s(&e.frame.scale);
        meta.f64s(&e.min);
        meta.f64s(&e.max);
        digest.extend_from_slice(&e.checksum.to_le_bytes());
    }
    let meta_checksum = checksum64(&meta.0);

    let mut f = Put(Vec::with_capacity(FOOTER_BYTES));
    f.0.extend_from_slice(FOOTER_MAGIC);
    f.u32(VERSION);
    f.u32(0);
    f.u64(preamble_offset);
    f.u64(file_len);
    f.u64(head_checksum);
    f.u64(meta_checksum);
    f.u64(checksum64(&digest));
    let footer_checksum = checksum64(&f.0);
    f.u64(footer_checksum);
    Sections {
        head,
        meta: meta.0,
        footer: f.0,
        blocks_offset,
    }
}

/// A parsed and checked map file (everything but the blocks' own checksums).
pub struct Parsed {
    pub header: MapHeader,
    pub nodes: Vec<Node>,
    pub index: Vec<IndexEntry>,
    pub blocks_offset: u64,
    pub blocks_digest: u64,
}

/// Parses the mapped bytes of `path`, checking the footer first.
pub fn parse(path: &Path, b: &[u8]) -> Result<Parsed> {
    let not_a_map = |reason: &str| Error::NotAMap {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let corrupt = |detail: String| Error::Corrupt {
        path: path.to_path_buf(),
        detail,
    };
    if !b.starts_with(HEADER_START) {
        if HEADER_START.starts_with(b) {
            return Err(Error::Truncated {
                path: path.to_path_buf(),
                detail: format!("only {} bytes", b.len()),
            });
        }
        return Err(not_a_map("it does not start with #?RADIANCE"));
    }
    let scan = &b[..b.len().min(MAX_HEADER_BYTES)];
    let header_end = scan.windows(2).position(|w| w == b"\n\n").map(|i| i + 2);
    let text = std::str::from_utf8(&scan[..header_end.unwrap_or(scan.len())]).unwrap_or("");
    let format = text.lines().find_map(|l| l.strip_prefix("FORMAT="));
    match format {
        Some(f) if f.starts_with("Radiance_") => {
            return Err(Error::RadianceMap {
                path: path.to_path_buf(),
                format: f.to_string(),
            })
        }
        Some(f) if f.starts_with("Radphoton_") => {}
        Some(f) => return Err(not_a_map(&format!("its FORMAT is {f}"))),
        None if header_end.is_some() => return Err(not_a_map("its header has no FORMAT line")),
        None => {}
    }
    let Some(header_end) = header_end else {
        return Err(Error::Truncated {
            path: path.to_path_buf(),
            detail: "the text header does not end".into(),
        });
    };

    // The footer, checked before anything binary is trusted.
    let len = b.len() as u64;
    if b.len() < header_end + PREAMBLE_BYTES + FOOTER_BYTES {
        return Err(Error::Truncated {
            path: path.to_path_buf(),
            detail: format!("{len} bytes is too short for preamble and footer"),
        });
    }
    let foot = &b[b.len() - FOOTER_BYTES..];
    if &foot[..8] != FOOTER_MAGIC {
        return Err(Error::Truncated {
            path: path.to_path_buf(),
            detail: "no footer at the end of the file".into(),
        });
    }
    if checksum64(&foot[..56]) != get_u64(foot, 56) {
        return Err(Error::ChecksumMismatch {
            path: path.to_path_buf(),
            part: "footer".into(),
        });
    }
    let version = get_u32(foot, 8);
    if version != VERSION {
        return Err(Error::UnsupportedVersion {
            path: path.to_path_buf(),
            found: version,
            supported: VERSION,
        });
    }
    let file_len = get_u64(foot, 24);
    if file_len != len {
        return Err(corrupt(format!(
            "footer says {file_len} bytes but the file has {len}"
        )));
    }
    let preamble_offset = get_u64(foot, 16);
    if preamble_offset != header_end as u64 {
        return Err(corrupt(format!(
            "footer puts the binary part at byte {preamble_offset}, the header ends at {header_end}"
        )));
    }

    // Preamble.
    let pre = &b[header_end..header_end + PREAMBLE_BYTES];
    if &pre[..8] != PREAMBLE_MAGIC {
        return Err(not_a_map("no binary preamble after the header"));
    }
    let nodes_offset = get_u64(pre, 48);
    if nodes_offset != (header_end + PREAMBLE_BYTES) as u64 {
        return Err(corrupt("node offset does not follow the preamble".into()));
    }
    if checksum64(&b[..nodes_offset as usize]) != get_u64(foot, 32) {
        return Err(Error::ChecksumMismatch {
            path: path.to_path_buf(),
            part: "text header and preamble".into(),
        });
    }
    let pre_version = get_u32(pre, 8);
    if pre_version != VERSION {
        return Err(Error::UnsupportedVersion {
            path: path.to_path_buf(),
            found: pre_version,
            supported: VERSION,
        });
    }
    let kind = MapKind::from_code(pre[12])
        .ok_or_else(|| corrupt(format!("unknown map type code {}", pre[12])))?;
    let compression = match pre[13] {
        0 => Compression::Raw,
        1 => Compression::Zstd {
            level: pre[14] as i8 as i32,
            shuffle: pre[15] != 0,
        },
        c => return Err(corrupt(format!("unknown compression code {c}"))),
    };
    let photon_count = get_u64(pre, 16);
    let block_count = get_u64(pre, 24);
    let block_photons = get_u32(pre, 32);
    let group_photons = get_u32(pre, 36);
    let node_count = get_u64(pre, 40);
    let index_offset = get_u64(pre, 56);
    let blocks_offset = get_u64(pre, 64);
    let blocks_len = get_u64(pre, 72);
    let expect_nodes = if block_count == 0 {
        0
    } else {
        2 * block_count - 1
    };
    if block_count > len / INDEX_BYTES as u64 || node_count != expect_nodes {
        return Err(corrupt(format!(
            "{block_count} blocks with {node_count} nodes"
        )));
    }
    if index_offset != nodes_offset + node_count * NODE_BYTES as u64
        || blocks_offset != index_offset + block_count * INDEX_BYTES as u64
        || blocks_offset
            .checked_add(blocks_len)
            .and_then(|v| v.checked_add(FOOTER_BYTES as u64))
            != Some(len)
    {
        return Err(corrupt(
            "section offsets do not add up to the file size".into(),
        ));
    }
    if checksum64(&b[nodes_offset as usize..blocks_offset as usize]) != get_u64(foot, 40) {
        return Err(Error::ChecksumMismatch {
            path: path.to_path_buf(),
            part: "kd-tree nodes and block index".into(),
        });
    }
    if block_count > 0 && (block_photons == 0 || group_photons == 0) {
        return Err(corrupt("zero photons per block or group".into()));
    }

    let command_line = text.lines().nth(1).unwrap_or("").to_string();
    let header = MapHeader {
        kind,
        command_line,
        photon_count,
        block_count: block_count as usize,
        block_photons,
        group_photons,
        compression,
        average_flux: get_f64s(pre, 80),
        bounds_min: get_f64s(pre, 104),
        bounds_max: get_f64s(pre, 128),
        centre_of_gravity: get_f64s(pre, 152),
        mean_distance: f64::from_bits(get_u64(pre, 176)),
        format_version: VERSION,
        file_len: len,
        blocks_len,
    };

    let mut nodes = Vec::with_capacity(node_count as usize);
    for i in 0..node_count as usize {
        let at = nodes_offset as usize + i * NODE_BYTES;
        nodes.push(Node {
            min: get_f64s(b, at),
            max: get_f64s(b, at + 24),
            first_block: get_u32(b, at + 48),
            block_count: get_u32(b, at + 52),
            right: get_u32(b, at + 56),
        });
    }
    check_tree(&nodes, block_count as usize).map_err(corrupt)?;

    let mut index = Vec::with_capacity(block_count as usize);
    let mut total = 0u64;
    for i in 0..block_count as usize {
        let at = index_offset as usize + i * INDEX_BYTES;
        let e = IndexEntry {
            offset: get_u64(b, at),
            stored_len: get_u32(b, at + 8),
            payload_len: get_u32(b, at + 12),
            count: get_u32(b, at + 16),
            checksum: get_u64(b, at + 24),
            frame: Frame {
                min: get_f64s(b, at + 32),
                scale: get_f64s(b, at + 56),
            },
            min: get_f64s(b, at + 80),
            max: get_f64s(b, at + 104),
        };
        let end = e.offset.checked_add(e.stored_len as u64);
        if !matches!(end, Some(end) if end <= blocks_len)
            || e.count == 0
            || e.count > block_photons
            || e.payload_len as usize != payload_len(e.count as usize, group_photons as usize)
            || (compression == Compression::Raw && e.stored_len != e.payload_len)
            || (e.stored_len as usize) < tree_bytes(e.count as usize, group_photons as usize)
        {
            return Err(corrupt(format!(
                "block {i} has an inconsistent index entry"
            )));
        }
        total += e.count as u64;
        index.push(e);
    }
    if total != photon_count {
        return Err(corrupt(format!(
            "blocks hold {total} photons, the header says {photon_count}"
        )));
    }
    Ok(Parsed {
        header,
        nodes,
        index,
        blocks_offset,
        blocks_digest: get_u64(foot, 48),
    })
}

/// Checks that every node's children partition its block range and come after it, so a
/// traversal terminates and never indexes out of range.
fn check_tree(nodes: &[Node], blocks: usize) -> std::result::Result<(), String> {
    if let Some(root) = nodes.first() {
        if root.first_block != 0 || root.block_count as usize != blocks {
            return Err("the tree root does not cover every block".into());
        }
    }
    for (i, n) in nodes.iter().enumerate() {
        let end = n.first_block as usize + n.block_count as usize;
        if n.block_count == 0 || end > blocks {
            return Err(format!("tree node {i} has an invalid block range"));
        }
        if n.block_count > 1 {
            let (l, r) = (i + 1, n.right as usize);
            if r <= l || r >= nodes.len() || l >= nodes.len() {
                return Err(format!("tree node {i} has invalid children"));
            }
            let (ln, rn) = (&nodes[l], &nodes[r]);
            if ln.first_block != n.first_block
                || rn.first_block != n.first_block + ln.block_count
                || ln.block_count + rn.block_count != n.block_count
            {
                return Err(format!("tree node {i}'s children do not split its blocks"));
            }
        }
    }
    Ok(())
}

/// The mode of a finished output file: what `File::create` gives (0666 less the umask), not
/// the private 0600 of a temporary file, since it is renamed into place for others to read.
fn output_permissions() -> std::fs::Permissions {
    // radphoton targets Unix (its machines are Linux).
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o666)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::encode_block;
    use crate::codec::{dir_flags, rgbe_encode};
    use crate::spill::SpillRec;
    use crate::{CacheOptions, Neighbours, PhotonMap};
    use std::io::{Seek, SeekFrom};

    /// A map of 2³² + 100 photons whose last block lies beyond byte 2³² of the blocks: 256
    /// index entries claim 2²⁴ photons each (their bytes are a sparse hole, far from the
    /// query), the last is a real block. Counts, offsets and the tree are 64-bit clean if the
    /// header adds up and a query finds the real block's photons.
    #[test]
    fn counts_and_offsets_beyond_32_bits() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.gpm");
        let (group, big) = (4096usize, 1u32 << 24);
        let recs: Vec<SpillRec> = (0..100)
            .map(|i| SpillRec {
                key: i,
                pos: [i as f64 * 0.01, 0.5, 0.25],
                flux: rgbe_encode([1.0, 2.0, 3.0]),
                dir_flags: dir_flags([0.0, 0.0, 1.0], 0),
                source: i as u16,
            })
            .collect();
        let real = encode_block(
            &recs,
            group,
            Compression::Zstd {
                level: 1,
                shuffle: true,
            },
        )
        .unwrap();
        // Each claimed block is its (zero) tree and 64 zero bytes of "zstd frame".
        let hole = vec![0u8; tree_bytes(big as usize, group) + 64];
        let mut index: Vec<IndexEntry> = (0..256u64)
            .map(|i| IndexEntry {
                offset: i * hole.len() as u64,
                stored_len: hole.len() as u32,
                payload_len: payload_len(big as usize, group) as u32,
                count: big,
                checksum: checksum64(&hole),
                frame: Frame {
                    min: [1e6 + i as f64; 3],
                    scale: [0.0; 3],
                },
                min: [1e6 + i as f64; 3],
                max: [1e6 + i as f64 + 0.5; 3],
            })
            .collect();
        let real_offset = (1u64 << 32) + 12_345;
        assert!(256 * hole.len() as u64 <= real_offset);
        index.push(IndexEntry {
            offset: real_offset,
            stored_len: real.stored.len() as u32,
            payload_len: real.payload_len as u32,
            count: real.count as u32,
            checksum: checksum64(&real.stored),
            frame: real.frame,
            min: real.min,
            max: real.max,
        });
        let count = 256 * big as u64 + 100;
        let blocks_len = real_offset + real.stored.len() as u64;
        let header = MapHeader {
            kind: MapKind::Global,
            command_line: "synthetic".into(),
            photon_count: count,
            block_count: index.len(),
            block_photons: big,
            group_photons: group as u32,
            compression: Compression::Zstd {
                level: 1,
                shuffle: true,
            },
            average_flux: [1.0, 2.0, 3.0],
            bounds_min: [0.0; 3],
            bounds_max: [1e6 + 256.0; 3],
            centre_of_gravity: [0.0; 3],
            mean_distance: 0.0,
            format_version: VERSION,
            file_len: 0,
            blocks_len,
        };
        let s = sections(&header, &index, blocks_len);
        let mut f = File::create(&path).unwrap();
        f.write_all(&s.head).unwrap();
        f.write_all(&s.meta).unwrap();
        let end = s.blocks_offset + blocks_len;
        // A sparse file: only the real block and the footer are written.
        f.set_len(end).unwrap();
        {
            use std::os::unix::fs::MetadataExt;
            let allocated = f.metadata().unwrap().blocks() * 512;
            if allocated > 1 << 30 {
                drop(f);
                std::fs::remove_file(&path).unwrap();
                eprintln!("skipped: this file system does not make sparse files");
                return;
            }
        }
        f.seek(SeekFrom::Start(s.blocks_offset + real_offset))
            .unwrap();
        f.write_all(&real.stored).unwrap();
        f.write_all(&s.footer).unwrap();
        drop(f);

        let map = PhotonMap::open(&path, CacheOptions::default()).unwrap();
        assert_eq!(map.len(), count);
        assert!(map.len() > u32::MAX as u64);
        assert_eq!(map.block_count(), 257);
        assert_eq!(map.header().file_len, end + FOOTER_BYTES as u64);
        let mut out = Neighbours::new();
        map.knn([0.5, 0.5, 0.25], 3, 1.0, |_| true, &mut out)
            .unwrap();
        let found: Vec<u16> = out.iter().map(|n| n.photon.source).collect();
        assert_eq!(found.len(), 3);
        let mut sorted = found.clone();
        sorted.sort();
        assert_eq!(sorted, vec![49, 50, 51], "{found:?}");
        assert!(out.iter().all(|n| n.photon.flux == [1.0, 2.0, 3.0]));
        // A claimed block whose bytes are a hole is an error, not a panic.
        let e = map
            .knn([1e6 + 3.2; 3], 1, 1.0, |_| true, &mut out)
            .unwrap_err()
            .to_string();
        assert!(e.contains("block 3 does not decompress"), "{e}");
    }
}
