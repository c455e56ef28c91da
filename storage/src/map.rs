//! An open photon map: the mapped file, its checked header, tree and index, and block access.

use std::cell::RefCell;
use std::fs::File;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;
use zstd::bulk::Decompressor;

use crate::block::{tree_bytes, untransform, BlockView, Compression, GroupBounds};
use crate::cache::{BlockCache, CacheOptions, CacheStats};
use crate::checksum::checksum64;
use crate::error::{io_err, Error, Result};
use crate::format::{parse, IndexEntry, MapHeader, Node};
use crate::photon::Photon;

/// A photon map opened for queries. `Sync`: share one across rayon threads.
pub struct PhotonMap {
    path: PathBuf,
    mmap: Option<Mmap>,
    pub(crate) header: MapHeader,
    pub(crate) nodes: Vec<Node>,
    pub(crate) index: Vec<IndexEntry>,
    blocks_offset: usize,
    blocks_digest: u64,
    cache: BlockCache,
}

/// What `verify` checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VerifyReport {
    pub blocks: usize,
    pub photons: u64,
    pub stored_bytes: u64,
}

/// A block's payload: borrowed from the mapped file (raw) or shared from the cache.
pub enum BlockBytes<'a> {
    Mapped(&'a [u8]),
    Cached(Arc<[u8]>),
}

impl Deref for BlockBytes<'_> {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            BlockBytes::Mapped(b) => b,
            BlockBytes::Cached(b) => b,
        }
    }
}

impl PhotonMap {
    /// Opens and checks a map: footer, header, tree and index (not the blocks; see `verify`).
    pub fn open(path: impl AsRef<Path>, cache: CacheOptions) -> Result<PhotonMap> {
        let path = path.as_ref().to_path_buf();
        let file = File::open(&path).map_err(io_err(&path, "cannot open photon map"))?;
        let len = file
            .metadata()
            .map_err(io_err(&path, "cannot stat photon map"))?
            .len();
        let mmap = if len == 0 {
            None
        } else {
            // SAFETY: the map is read-only; the file is ours to read and must not be
            // truncated by another process while open (as with any mmap'd data file).
            Some(unsafe { Mmap::map(&file) }.map_err(io_err(&path, "cannot map photon map"))?)
        };
        let bytes: &[u8] = mmap.as_deref().unwrap_or(&[]);
        let parsed = parse(&path, bytes)?;
        let typical = parsed
            .index
            .iter()
            .map(|e| e.payload_len as usize)
            .max()
            .unwrap_or(1);
        Ok(PhotonMap {
            cache: BlockCache::new(cache.budget_bytes, typical),
            header: parsed.header,
            nodes: parsed.nodes,
            index: parsed.index,
            blocks_offset: parsed.blocks_offset as usize,
            blocks_digest: parsed.blocks_digest,
            mmap,
            path,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What the header says.
    pub fn header(&self) -> &MapHeader {
        &self.header
    }

    /// Photons in the map.
    pub fn len(&self) -> u64 {
        self.header.photon_count
    }

    /// True for a map without photons.
    pub fn is_empty(&self) -> bool {
        self.header.photon_count == 0
    }

    /// Number of blocks.
    pub fn block_count(&self) -> usize {
        self.index.len()
    }

    /// Counters of the block cache.
    pub fn cache_stats(&self) -> CacheStats {
        self.cache.stats()
    }

    fn stored(&self, block: usize) -> &[u8] {
        let e = &self.index[block];
        let start = self.blocks_offset + e.offset as usize;
        // In range: parse checked every entry against the blocks section.
        &self.mmap.as_deref().unwrap_or(&[])[start..start + e.stored_len as usize]
    }

    /// Checks every block's checksum (and that compressed blocks decompress).
    pub fn verify(&self) -> Result<VerifyReport> {
        let mut digest = Vec::with_capacity(self.index.len() * 8);
        let mut stored_bytes = 0;
        for (i, e) in self.index.iter().enumerate() {
            let s = self.stored(i);
            if checksum64(s) != e.checksum {
                return Err(Error::ChecksumMismatch {
                    path: self.path.clone(),
                    part: format!("block {i}"),
                });
            }
            if self.header.compression != Compression::Raw {
                self.decompress(i)?;
            }
            digest.extend_from_slice(&e.checksum.to_le_bytes());
            stored_bytes += s.len() as u64;
        }
        if checksum64(&digest) != self.blocks_digest {
            return Err(Error::ChecksumMismatch {
                path: self.path.clone(),
                part: "block checksum list".into(),
            });
        }
        Ok(VerifyReport {
            blocks: self.index.len(),
            photons: self.header.photon_count,
            stored_bytes,
        })
    }

    /// Decompresses block `block`'s groups (after checking its checksum).
    fn decompress(&self, block: usize) -> Result<Vec<u8>> {
        let e = &self.index[block];
        let whole = self.stored(block);
        if checksum64(whole) != e.checksum {
            return Err(Error::ChecksumMismatch {
                path: self.path.clone(),
                part: format!("block {block}"),
            });
        }
        let fail = |detail: String| Error::Decompress {
            path: self.path.clone(),
            block,
            detail,
        };
        let (count, group) = (e.count as usize, self.header.group_photons as usize);
        let tree = tree_bytes(count, group);
        let stored = &whole[tree..];
        let len = e.payload_len as usize - tree;
        let shuffled = matches!(
            self.header.compression,
            Compression::Zstd { shuffle: true, .. }
        );
        // One decompression context and scratch buffer per thread: creating a context costs
        // about as much as decompressing a small block.
        thread_local! {
            static SCRATCH: RefCell<(Option<Decompressor<'static>>, Vec<u8>)> =
                const { RefCell::new((None, Vec::new())) };
        }
        SCRATCH.with(|cell| {
            let (ctx, scratch) = &mut *cell.borrow_mut();
            if ctx.is_none() {
                *ctx = Some(Decompressor::new().map_err(|e| fail(e.to_string()))?);
            }
            let Some(ctx) = ctx.as_mut() else {
                return Err(fail("no zstd context".into()));
            };
            let out = if shuffled {
                scratch.clear();
                scratch.reserve(len);
                ctx.decompress_to_buffer(stored, scratch)
                    .map_err(|e| fail(e.to_string()))?;
                scratch
            } else {
                &mut ctx
                    .decompress(stored, len)
                    .map_err(|e| fail(e.to_string()))?
            };
            if out.len() != len {
                return Err(fail(format!("{} bytes instead of {len}", out.len())));
            }
            if !shuffled {
                return Ok(std::mem::take(out));
            }
            let nodes: &[GroupBounds] = bytemuck::try_cast_slice(&whole[..tree])
                .map_err(|_| fail("the block's tree is misaligned".into()))?;
            untransform(nodes, out, count, group)
                .ok_or_else(|| fail("the block's layout does not match its index entry".into()))
        })
    }

    /// A block's photon groups, field by field (zero-copy for raw maps, decompressed
    /// through the cache otherwise).
    pub fn block_bytes(&self, block: usize) -> Result<BlockBytes<'_>> {
        match self.header.compression {
            Compression::Raw => Ok(BlockBytes::Mapped(
                &self.stored(block)[self.tree_len(block)..],
            )),
            Compression::Zstd { .. } => Ok(BlockBytes::Cached(
                self.cache
                    .get_or_load(block as u32, || self.decompress(block))?,
            )),
        }
    }

    /// A raw map's block `block` groups, straight from the mapped file (what a query
    /// prefetches before it reads them); `None` for compressed maps.
    pub(crate) fn mapped_groups(&self, block: usize) -> Option<&[u8]> {
        match self.header.compression {
            Compression::Raw => Some(&self.stored(block)[self.tree_len(block)..]),
            Compression::Zstd { .. } => None,
        }
    }

    fn tree_len(&self, block: usize) -> usize {
        tree_bytes(
            self.index[block].count as usize,
            self.header.group_photons as usize,
        )
    }

    /// A block's tree, read from the mapped file (stored uncompressed in every encoding).
    pub(crate) fn block_tree(&self, block: usize) -> Result<&[GroupBounds]> {
        bytemuck::try_cast_slice(&self.stored(block)[..self.tree_len(block)]).map_err(|_| {
            Error::Corrupt {
                path: self.path.clone(),
                detail: format!("block {block}'s tree is misaligned"),
            }
        })
    }

    /// The view of block `block` with its groups `groups` (from [`Self::block_bytes`]).
    pub(crate) fn view<'b>(&'b self, block: usize, groups: &'b [u8]) -> Result<BlockView<'b>> {
        let e = &self.index[block];
        BlockView::from_parts(
            &self.stored(block)[..self.tree_len(block)],
            groups,
            e.count as usize,
            self.header.group_photons as usize,
        )
        .ok_or_else(|| Error::Corrupt {
            path: self.path.clone(),
            detail: format!("block {block} has the wrong size"),
        })
    }

    /// Decodes block `block`'s photons into `out` (cleared first), in stored order.
    pub fn block_photons(&self, block: usize, out: &mut Vec<Photon>) -> Result<()> {
        out.clear();
        let bytes = self.block_bytes(block)?;
        let view = self.view(block, &bytes)?;
        let frame = self.index[block].frame;
        for g in 0..view.groups() {
            let gv = view.group(g);
            out.extend((0..gv.len()).map(|i| gv.packed(i).decode(&frame)));
        }
        Ok(())
    }

    /// Calls `f` on every photon, block by block in Morton order.
    pub fn for_each_photon(&self, mut f: impl FnMut(&Photon)) -> Result<()> {
        let mut buf = Vec::new();
        for b in 0..self.index.len() {
            self.block_photons(b, &mut buf)?;
            buf.iter().for_each(&mut f);
        }
        Ok(())
    }
}
