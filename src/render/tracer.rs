//! The interface between the ray tracer and the programs that drive it (`rtrace`, `rpict`).
//!
//! The drivers turn their input (rays read from stdin, view rays for pixels) into
//! [`Ray`]s and ask a [`RayTracer`] for a [`RayResult`]; they never look at scenes or
//! materials themselves. Everything `rtrace -o` can print is in the result, so one trace
//! answers any output specification.

use crate::geom::Ray;
use crate::material::Rgb;
use glam::DVec3;

/// What a traced ray gives back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RayResult {
    /// Radiance (or irradiance with `-i`/`-I`) along the ray, RADIANCE's `v` output.
    pub value: Rgb,
    /// The first surface hit, if any (`rtrace -o p n N s m M L c`).
    pub hit: Option<HitSummary>,
    /// RADIANCE's effective length (`rtrace -o l`): the distance weighted through the ray
    /// tree, infinite when the ray leaves the scene.
    pub effective_length: f64,
}

/// The first intersection of a ray, as `rtrace`'s output options need it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HitSummary {
    /// Distance to the intersection (`L`).
    pub distance: f64,
    /// World point (`p`).
    pub point: DVec3,
    /// Perturbed (shading) normal, flipped to face the ray (`n`).
    pub normal: DVec3,
    /// Unperturbed geometric normal, flipped to face the ray (`N`).
    pub geometric_normal: DVec3,
    /// Local surface coordinates (`c`): mesh uv, else 0.
    pub uv: [f64; 2],
    /// Surface identifier (`s`), modifier name (`m`) and material name after aliases (`M`).
    pub surface: String,
    pub modifier: String,
    pub material: String,
}

/// RADIANCE's split of a ray's value into what came by mirror reflection and the rest
/// (`rtrace -o r x R X`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MirrorSplit {
    /// The mirrored contribution (`r`); the unmirrored one (`x`) is the value minus it.
    pub mirrored: Rgb,
    /// Mirrored ray length (`R`): infinite when nothing is mirrored.
    pub mirrored_length: f64,
    /// Unmirrored ray length (`X`): infinite when the ray hits nothing.
    pub unmirrored_length: f64,
}

impl Default for MirrorSplit {
    fn default() -> Self {
        MirrorSplit {
            mirrored: Rgb::BLACK,
            mirrored_length: f64::INFINITY,
            unmirrored_length: f64::INFINITY,
        }
    }
}

/// How a ray is to be evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRequest {
    /// Compute irradiance at the first hit (`-i`) instead of radiance.
    pub irradiance_at_hit: bool,
    /// Work item index: seeds the ray's random stream (see [`crate::sampling::stream`]), so
    /// results do not depend on how work is split across threads.
    pub sample_index: u64,
}

/// A ray tracer the drivers can call from many threads.
pub trait RayTracer: Sync {
    /// Traces one primary ray.
    fn trace(&self, ray: &Ray, request: &TraceRequest) -> RayResult;

    /// Traces a primary ray that sees nothing beyond distance `aft` (a view's aft clipping
    /// plane: RADIANCE gives black where nothing is hit before it). Tracers that cannot
    /// limit the distance blacken results whose first hit lies beyond.
    fn trace_within(&self, ray: &Ray, request: &TraceRequest, aft: f64) -> RayResult {
        let result = self.trace(ray, request);
        match &result.hit {
            Some(h) if h.distance < aft => result,
            _ => RayResult {
                value: Rgb::BLACK,
                hit: None,
                effective_length: f64::INFINITY,
            },
        }
    }

    /// The mirrored part of a primary ray's value and the two lengths (`rtrace -o r x R
    /// X`); `None` from tracers that cannot tell (nothing is then mirrored).
    fn mirror_split(&self, _ray: &Ray, _request: &TraceRequest) -> Option<MirrorSplit> {
        None
    }

    /// Irradiance arriving at `point` from the hemisphere around unit `normal`, as `rtrace
    /// -I` computes it for sensor points (no surface needed at the point).
    fn irradiance(&self, point: DVec3, normal: DVec3, request: &TraceRequest) -> Rgb;

    /// The irradiance cache the tracer fills (`-aa` > 0), which drivers run in waves of
    /// units (see [`super::irrcache::run_units`]); `None` for tracers without one.
    fn irradiance_cache(&self) -> Option<&super::irrcache::IrradianceCache> {
        None
    }
}
