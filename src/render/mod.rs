//! The renderer shared by `rpict` and `rtrace`.
//!
//! * [`params`]: the rendering options with RADIANCE 6.1's defaults.
//! * [`tracer`]: the [`RayTracer`] interface the drivers call, and what a ray returns.
//! * [`trace`]: [`Tracer`], the RADIANCE Classic implementation of it over a
//!   [`crate::world::World`]; `direct` (source sampling, shadow rays) and `ambient`
//!   (hemisphere sampling) are its parts.
//! * [`rtrace`]: the `rtrace` loop (rays from a stream, results in input order).
//! * [`rpict`]: the `rpict` loop (a view's pixels with adaptive sampling, rows top down).
//! * [`medium`]: participating media (`-me -ma -mg -ms`, `mist`) along ray segments.
//! * [`analytic`]: a closed-form tracer for testing and benchmarking the drivers.
//! * `relay`: virtual sources through planar mirrors and prisms (`-dr`, `-dp`).
//! * `patterned`: patterns, textures and mixtures applied at hits.
//! * `supersample`: ambient super-sampling (`-as`).
//! * `mirrored`: the mirrored/unmirrored split of `rtrace -o r x R X`.
//! * [`counter`]: the count of rays traced (RADIANCE's `nrays`, for the `-t` reports).
//! * [`irrcache`]: the irradiance cache (`-aa -ar -af -aw`) and the waves of work units
//!   that keep it deterministic.
//!

mod ambient;
pub mod analytic;
pub mod counter;
mod direct;
pub mod irrcache;
pub mod medium;
mod mirrored;
pub mod params;
mod patterned;
mod relay;
pub mod rpict;
pub mod rtrace;
mod supersample;
pub mod trace;
pub mod tracer;

#[cfg(test)]
mod tests;

pub use params::RenderParams;
pub use trace::Tracer;
pub use tracer::{HitSummary, MirrorSplit, RayResult, RayTracer, TraceRequest};
