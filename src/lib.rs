//! radphoton: a reimplementation of RADIANCE's photon map that scales out of core.
//!
//! This crate is the engine. Data flows through its modules in one direction:
//!
//! * [`scene`]: the RADIANCE scene language, parsed into a flat list of primitives.
//! * [`mesh`]: RADIANCE triangle-mesh files (`obj2mesh` output) and OBJ input.
//! * [`octree`]: RADIANCE octree files, read and written (`oconv`), for interchange.
//! * [`geom`]: ray intersection with every surface type; [`accel`]: the BVH over them.
//! * [`material`]: RADIANCE's materials, shaded backward (renderer) and sampled forward (photons).
//! * [`modifier`]: patterns, textures and mixtures evaluated at ray hits.
//! * [`func`]: RADIANCE's function-file language (`.cal`), compiled once per scene.
//! * [`cfmt`]: C `printf` number formatting, so what we print reads as RADIANCE prints it.
//! * [`transform`]: RADIANCE transform arguments (`-t -rx -s ...`) as similarity matrices.
//! * [`picture`]: RADIANCE pictures (RGBE, RLE) and OpenEXR; [`view`]: views and camera rays.
//! * [`render`]: the renderer of `rpict` and `rtrace` (parameters with RADIANCE defaults).
//! * [`world`]: a scene ready to render (BVH, compiled materials, [`source`] light sources).
//! * [`gather`]: photon estimates for the renderer (density, bias compensation).
//! * [`photon`]: photon distribution (`mkpmap`): forward tracing from the sources into the store.
//! * [`sampling`]: per-work-item random streams (determinism at any thread count) and sample patterns.
//!
//! The out-of-core photon store is the separate crate `radphoton-storage`.

pub mod accel;
pub mod cfmt;
pub mod func;
pub mod gather;
pub mod geom;
pub mod material;
pub mod mesh;
pub mod modifier;
pub mod octree;
pub mod photon;
pub mod picture;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod source;
pub mod transform;
pub mod view;
pub mod world;
