//! radphoton-storage: the out-of-core photon store.
//!
//! It knows photons, Morton keys, files and caches, and nothing of scenes or materials.
//! Maps larger than memory are built with bounded memory (sorted runs spilled to disk, an
//! external merge) and queried through a memory-mapped file: raw blocks are read in place,
//! zstd blocks through a shared cache with a byte budget.
//!
//! # Building (mkpmap)
//! ```no_run
//! use radphoton_storage::{BuildOptions, MapBuilder, MapKind, Photon};
//! let opts = BuildOptions { command_line: "mkpmap -apg g.gpm 1m scene.oct".into(), ..Default::default() };
//! let builder = MapBuilder::new("g.gpm", MapKind::Global, opts)?;
//! std::thread::scope(|s| {
//!     for _ in 0..2 {
//!         let mut sink = builder.sink(); // one per tracing thread; Send
//!         s.spawn(move || sink.push(Photon { pos: [0.0, 1.0, 2.0], ..Default::default() }));
//!     }
//! }); // sinks flush when dropped
//! let summary = builder.finish()?;
//! # Ok::<(), radphoton_storage::Error>(())
//! ```
//!
//! # Gathering (rpict, rtrace)
//! ```no_run
//! use radphoton_storage::{CacheOptions, Neighbours, PhotonMap};
//! let map = PhotonMap::open("g.gpm", CacheOptions { budget_bytes: 64 << 20 })?;
//! let mut found = Neighbours::new(); // reuse per thread: no allocation after warm-up
//! let normal = [0.0f32, 0.0, 1.0];
//! map.knn([0.5, 0.5, 0.0], 50, 0.01, |p| {
//!     p.dir[0] * normal[0] + p.dir[1] * normal[1] + p.dir[2] * normal[2] > 0.0
//! }, &mut found)?;
//! for n in found.iter() { let _ = (n.dist2, n.photon.flux); }
//! # Ok::<(), radphoton_storage::Error>(())
//! ```
//!
//! The file layout is documented in [`format`], the photon record in [`codec`], the block
//! layout in [`block`], the build pipeline in [`build`], and what a program exiting on a
//! signal must call to leave no temporary files in [`cleanup`].

pub mod block;
pub mod build;
pub mod cache;
pub mod checksum;
pub mod cleanup;
pub mod codec;
pub mod error;
pub mod format;
pub mod map;
pub mod morton;
pub mod photon;
pub mod query;
pub mod spill;

pub use block::Compression;
pub use build::{BuildOptions, MapBuilder, MapSummary, PhotonSink};
pub use cache::{CacheOptions, CacheStats};
pub use error::{Error, Result};
pub use format::MapHeader;
pub use map::{PhotonMap, VerifyReport};
pub use photon::{MapKind, Photon, PhotonFlags};
pub use query::{Neighbour, Neighbours, QueryStats};
