//! RADIANCE's mirrored and unmirrored contributions (`rtrace -o r x R X`): how much of a
//! ray's value arrived by mirror reflection at the first surface it shades, and how far
//! the mirrored and unmirrored paths go.
//!
//! As RADIANCE's materials set them (`mcol`, `rmt`, `rxt`): a miss mirrors nothing and both
//! lengths are infinite; a surface shaded sets the unmirrored length to its distance; its
//! mirror rays (`mirror`, the pure reflection of a smooth `plastic`/`metal`, the reflection
//! of `glass` and `dielectric`) make the mirrored value (their coefficient times their
//! value) and the mirrored length (the distance, plus, on flat surfaces, the length beyond
//! of the reflected ray: its mirrored length if more than half of its value is mirrored,
//! else its unmirrored length); a dominant straight transmission extends the unmirrored
//! length the same way, and a fully transparent or invisible surface passes the split of
//! the ray beyond it on, its distance added.
//!
//! The mirror rays are traced again here, on their own random stream, so with sampled
//! light beyond a mirror (ambient bounces, jittered sources) `r` carries its own noise and
//! `x` = `v - r` the difference; with deterministic sampling the two agree exactly.

use super::trace::{RayState, Tracer, RENDER_DOMAIN};
use super::tracer::{MirrorSplit, TraceRequest};
use crate::geom::Ray;
use crate::material::{Rgb, Shade, SpawnKind};
use crate::sampling::SampleRng;
use crate::scene::PrimType;

/// A stream of its own for the split's rays.
const SPLIT_DOMAIN: u64 = RENDER_DOMAIN ^ 0x6d69_7272;
/// Most pass-through surfaces and nested mirror rays followed.
const MAX_PASSES: usize = 256;
const MAX_DEPTH: i32 = 32;

impl Tracer {
    /// The split of a primary ray (see the module docs).
    pub(crate) fn mirror_split_of(&self, ray: &Ray, request: &TraceRequest) -> MirrorSplit {
        let mut rng = crate::sampling::stream(self.seed(), SPLIT_DOMAIN, request.sample_index);
        if request.irradiance_at_hit || self.params().irradiance {
            // -i: the first surface is a white Lambertian, which mirrors nothing.
            let hit = self.world().geometry.intersect(ray, f64::INFINITY);
            return MirrorSplit {
                unmirrored_length: hit.map_or(f64::INFINITY, |h| h.t),
                ..MirrorSplit::default()
            };
        }
        self.split(
            *ray,
            &RayState::primary(false, &self.params().medium),
            &mut rng,
            0,
        )
    }

    fn split(&self, ray: Ray, st: &RayState, rng: &mut SampleRng, depth: i32) -> MirrorSplit {
        let world = self.world();
        let mut ray = ray;
        let mut travelled = 0.0;
        for _ in 0..MAX_PASSES {
            let Some(hit) = world.geometry.intersect(&ray, f64::INFINITY) else {
                return MirrorSplit::default();
            };
            let frame = crate::world::shading_frame(&hit, ray.dir);
            let mut entry = world.material(hit.material);
            let mut shade = Shade::PassThrough;
            for _ in 0..8 {
                let Some(e) = entry else {
                    shade = Shade::PassThrough;
                    break;
                };
                shade = e.material.shade(&frame, self.shade_params());
                match shade {
                    Shade::Alternate(i) => entry = world.material_in(e.table, i),
                    _ => break,
                }
            }
            let t = travelled + hit.t;
            let here = MirrorSplit {
                unmirrored_length: t,
                ..MirrorSplit::default()
            };
            match shade {
                Shade::PassThrough | Shade::Antimatter | Shade::Alternate(_) => {
                    travelled = t;
                    ray = hit.spawn_ray(ray.dir);
                    continue;
                }
                Shade::Black | Shade::Emit(_) => return here,
                _ => {}
            }
            if depth >= MAX_DEPTH {
                return here;
            }
            let flat = matches!(
                hit.kind,
                PrimType::Polygon | PrimType::Ring | PrimType::Mesh
            );
            let mut out = here;
            let mut reflected = 0.0;
            let mut transmitted: Option<(f64, MirrorSplit, Rgb)> = None;
            for r in shade.specular_rays(self.shade_params(), st.weight, rng) {
                let mut child = st.clone();
                child.level += 1;
                child.weight = st.weight * r.weight.bright().abs();
                child.primary = false;
                let child_ray = hit.spawn_ray(r.dir);
                match r.kind {
                    SpawnKind::Reflected => {
                        let (v, _) = self.radiance(child_ray, &child, rng);
                        let inner = self.split(child_ray, &child, rng, depth + 1);
                        out.mirrored += r.weight * v;
                        reflected += r.weight.bright();
                        out.mirrored_length = if flat { t + ray_distance(&inner, v) } else { t };
                    }
                    SpawnKind::Transmitted | SpawnKind::Refracted => {
                        let (v, _) = self.radiance(child_ray, &child, rng);
                        let inner = self.split(child_ray, &child, rng, depth + 1);
                        transmitted = Some((r.weight.bright(), inner, v));
                        if (r.weight.r + r.weight.g + r.weight.b) / 3.0 >= 0.999
                            && r.kind == SpawnKind::Transmitted
                        {
                            // Completely transparent: the split beyond is passed on.
                            out.mirrored += r.weight * inner.mirrored;
                            out.mirrored_length = t + inner.mirrored_length;
                            out.unmirrored_length = t + inner.unmirrored_length;
                            transmitted = None;
                        }
                    }
                    SpawnKind::SampledReflection | SpawnKind::SampledTransmission => {}
                }
            }
            if let Some((w, inner, v)) = transmitted {
                if w > shade.diffuse_reflectance().bright() + reflected {
                    out.unmirrored_length = t + ray_distance(&inner, v);
                }
            }
            return out;
        }
        MirrorSplit::default()
    }
}

/// RADIANCE's length of a ray beyond its start: the mirrored length when more than half of
/// the value is mirrored, else the unmirrored length.
fn ray_distance(s: &MirrorSplit, value: Rgb) -> f64 {
    if s.mirrored.bright() > 0.5 * value.bright() {
        s.mirrored_length
    } else {
        s.unmirrored_length
    }
}
