//! Light sources as RADIANCE's direct calculation sees them (its `source.c`, `srcsamp.c`,
//! `srcsupp.c`): every top-scene surface whose material is `light`, `illum`, `spotlight`, or
//! `glow` with a positive radius, for the shapes RADIANCE makes sources of (polygon, sphere,
//! ring, cylinder), and every distant `source`.
//!
//! * [`LightSource::samples`]: the source cut into partitions no larger than `-ds` times
//!   their distance, one point per partition (jittered by `-dj`), each with its solid angle.
//! * [`LightSource::flux`], [`LightSource::sample_emission`] and [`emission_shares`]
//!   ([`emit`]): a source's unpatterned flux and a simple emission ray (one disc for distant
//!   sources). mkpmap emits through `photon::emission` instead, from:
//! * [`partition`]: emitting surfaces cut into `-ds` cells, and [`pdf`]: emission
//!   distributions over directions at `-dp` resolution;
//! * [`photon_emitters`]: the sources plus the distant glows (skies) that only photons
//!   come from.
//!
//! Sources inside instances and meshes are not sources (as in RADIANCE, which only looks at
//! the top scene); they still glow when seen.

pub mod emit;
pub mod partition;
pub mod pdf;
pub mod shape;
pub mod r#virtual;

pub use emit::{emission_shares, Emission};
pub use shape::{SourceSample, SourceShape};

use crate::geom::{Cone, Hit, Polygon, Ring, Sphere, Warnings};
use crate::material::{Emitter, EmitterKind, Material, Rgb};
use crate::scene::{ObjIndex, PrimType};
use crate::world::{TableId, World};
use glam::DVec3;
use rand::Rng;

/// One light source.
#[derive(Clone, Debug)]
pub struct LightSource {
    /// The surface (or `source`) primitive in the top scene.
    pub prim: ObjIndex,
    pub name: String,
    /// The material primitive (after patterns), in the top scene.
    pub material: ObjIndex,
    pub emitter: Emitter,
    pub shape: SourceShape,
    /// Spotlights: mean cosine of the cone about the emitting normal (photon flux).
    pub(crate) spot_mean_cosine: f64,
}

impl LightSource {
    /// The source is distant (a `source` primitive).
    pub fn is_distant(&self) -> bool {
        matches!(self.shape, SourceShape::Distant { .. })
    }

    /// A ray that hit `hit` has reached this source.
    pub fn is_hit_by(&self, hit: &Hit) -> bool {
        hit.scene == 0 && hit.mesh.is_none() && hit.chain.as_slice() == [self.prim]
    }

    /// The sample points the direct calculation uses at `point` (see [`shape`]), with
    /// RADIANCE's glow radius and spotlight cone applied: `out` gets only samples that can
    /// light `point`.
    pub fn samples<R: Rng + ?Sized>(
        &self,
        point: DVec3,
        ds: f64,
        jitter: f64,
        rng: &mut R,
        out: &mut Vec<SourceSample>,
    ) {
        if let EmitterKind::Glow { max_radius } = self.emitter.kind {
            if max_radius <= 0.0 || (point - self.shape.centre()).length() > max_radius {
                return;
            }
        }
        let start = out.len();
        self.shape.samples(point, ds, jitter, rng, out);
        if let Some(spot) = self.emitter.spot() {
            let mut k = start;
            while k < out.len() {
                // Light leaving the source toward the point is opposite the sample direction.
                if spot.outside(-out[k].dir) {
                    out.swap_remove(k);
                    continue;
                }
                // The beam spreads from the focus behind the source (ray.html): the solid
                // angle is that of the partition seen from the focus distance further.
                let d = out[k].dist;
                if d.is_finite() && d > 0.0 {
                    let r = d / (d + spot.focal_length);
                    out[k].omega *= r * r;
                }
                k += 1;
            }
        }
    }

    /// Radiance the source sends along a sample (pattern-free: patterns are not yet applied).
    pub fn radiance(&self) -> Rgb {
        self.emitter.radiance
    }
}

/// The light sources of a world, and warnings about surfaces that cannot be sources.
pub fn collect(world: &World) -> (Vec<LightSource>, Vec<String>) {
    collect_with(world, false)
}

/// What emits photons: the world's light sources (same indices), then the distant glows
/// (gensky's sky and ground `source`s), which the direct calculation leaves to the
/// indirect one but RADIANCE's photon map emits from.
pub fn photon_emitters(world: &World) -> Vec<LightSource> {
    let mut all = world.sources.clone();
    let (with_glows, _) = collect_with(world, true);
    all.extend(
        with_glows
            .into_iter()
            .filter(|s| s.is_distant() && matches!(s.emitter.kind, EmitterKind::Glow { .. })),
    );
    all
}

fn collect_with(world: &World, distant_glows: bool) -> (Vec<LightSource>, Vec<String>) {
    let scene = &world.scene;
    let mut sources = Vec::new();
    let mut warnings = Vec::new();
    for (i, prim) in scene.prims.iter().enumerate() {
        let index = i as ObjIndex;
        if !prim.kind.is_surface() {
            continue;
        }
        let crate::scene::Modifier::Index(m) = prim.modifier else {
            continue;
        };
        let Some(entry) = world.material_in(TableId::Scene(0), m) else {
            continue;
        };
        let Material::Emitter(emitter) = entry.material else {
            continue;
        };
        // Distant glows (skies) are left to the indirect calculation, as RADIANCE skips them.
        let glow = matches!(emitter.kind, EmitterKind::Glow { .. });
        let distant_glow = glow && prim.kind == PrimType::Source;
        if distant_glow {
            if !distant_glows {
                continue;
            }
        } else if !emitter.is_direct_source() {
            continue;
        }
        let mut w = Warnings::default();
        let r = &prim.args.reals;
        let shape = match prim.kind {
            PrimType::Polygon => Polygon::from_args(r, &mut w).ok().map(SourceShape::polygon),
            PrimType::Sphere => {
                Sphere::from_args(r, false, &mut w)
                    .ok()
                    .map(|s| SourceShape::Sphere {
                        centre: s.center,
                        radius: s.radius,
                    })
            }
            PrimType::Ring => Ring::from_args(r, &mut w).ok().map(|g| SourceShape::Ring {
                centre: g.center,
                normal: g.normal,
                inner: g.inner,
                outer: g.outer,
            }),
            PrimType::Cylinder | PrimType::Tube => {
                Cone::cylinder_from_args(r, prim.kind == PrimType::Tube, &mut w)
                    .ok()
                    .map(|c| SourceShape::Cylinder {
                        base: c.p0,
                        axis: c.axis,
                        length: c.length,
                        radius: c.r0,
                        inward: c.inward,
                    })
            }
            PrimType::Source => crate::geom::DistantSource::from_args(index, r)
                .ok()
                .map(|d| SourceShape::Distant {
                    direction: d.direction,
                    half_angle: d.half_angle,
                    solid_angle: d.solid_angle,
                }),
            _ => {
                warnings.push(format!(
                    "{}: {} \"{}\": not a supported light source shape, it only glows",
                    prim.pos
                        .as_ref()
                        .map_or_else(|| "frozen octree".to_string(), |p| p.to_string()),
                    prim.kind,
                    prim.name
                ));
                None
            }
        };
        if let Some(shape) = shape {
            if emitter.spot().is_some() && matches!(shape, SourceShape::Distant { .. }) {
                warnings.push(format!(
                    "source \"{}\": a spotlight cannot be distant; treated as light",
                    prim.name
                ));
            }
            let spot_mean_cosine = emitter.spot().map_or(0.0, |spot| {
                emit::spot_mean_cosine(&shape, spot.aim, spot.solid_angle)
            });
            sources.push(LightSource {
                prim: index,
                name: prim.name.clone(),
                material: entry.index,
                emitter: *emitter,
                shape,
                spot_mean_cosine,
            });
        }
    }
    (sources, warnings)
}

#[cfg(test)]
mod tests;
