//! Shading a hit whose modifier chain has patterns, textures or mixtures (RADIANCE's
//! `rayshade` with `raytexture` and `raymixture`): the world resolves the chain into
//! weighted branches ([`World::resolve_hit`](crate::world::World::resolve_hit)), each
//! shaded with its material and its frame (pattern colour, perturbed normal), and the
//! values summed by weight. A branch without a material (the `void` side of a mixture)
//! continues the ray, weighted, as RADIANCE's `raytrans`.
//!
//! The function evaluator is made per patterned hit: it is two arrays the size of the
//! function program (docs/modifiers.md has its cost), and so needs no per-thread state
//! and cannot depend on how work is split over threads.

use super::trace::{Clipping, Outcome, RayState, Tracer, MAX_ALTERNATES};
use crate::geom::Hit;
use crate::material::{Rgb, ShadingFrame, FTINY};
use crate::sampling::SampleRng;
use crate::world::MaterialEntry;

impl Tracer {
    /// The outcome of a hit with a patterned, textured or mixed modifier chain.
    /// `dist_from_eye` is RADIANCE's `T`: the distance along the ray tree from the eye.
    pub(super) fn shade_modified(
        &self,
        hit: &Hit,
        frame: &ShadingFrame,
        dist_from_eye: f64,
        st: &RayState,
        rng: &mut SampleRng,
        clip: &mut Clipping,
    ) -> Outcome {
        let world = self.world();
        let branches = {
            let mut ev = world.evaluator();
            world.resolve_hit(hit, frame, dist_from_eye, &mut ev)
        };
        let mut value = Rgb::BLACK;
        let mut shaded = false;
        let mut extra = 0.0;
        let mut strongest = 0.0;
        let mut passing = 0.0;
        for b in &branches {
            // Each side of a mixture is a ray of its share of the weight (RADIANCE's
            // `raymixture` scales `rweight`), which -lw sees.
            let scaled = (b.weight < 1.0).then(|| RayState {
                weight: st.weight * b.weight,
                ..st.clone()
            });
            let st_b = scaled.as_ref().unwrap_or(st);
            match self.shade_branch(b.entry, hit, &b.frame, st_b, rng, clip) {
                Outcome::Value(v, e) => {
                    value += v * b.weight;
                    shaded = true;
                    if b.weight > strongest {
                        strongest = b.weight;
                        extra = e;
                    }
                }
                Outcome::Pass | Outcome::Alternate(_) => passing += b.weight,
            }
        }
        if !shaded {
            return Outcome::Pass;
        }
        if passing > FTINY {
            let child = RayState {
                weight: st.weight * passing,
                clip: clip.set.clone(),
                ..st.clone()
            };
            let (v, _) = self.radiance(hit.spawn_ray(frame.dir), &child, rng);
            value += v * passing;
        }
        Outcome::Value(value, extra)
    }

    /// What a shadow ray does at a patterned or mixed surface: each branch as the plain
    /// material would, its transmission tinted by the branch's pattern (a patterned `trans`
    /// or `glass`), weighted by the branch's share; `None` when every branch blocks.
    pub(super) fn shadow_modified(
        &self,
        hit: &Hit,
        frame: &ShadingFrame,
        target: &crate::source::LightSource,
    ) -> Option<(Rgb, glam::DVec3)> {
        let world = self.world();
        let branches = {
            let mut ev = world.evaluator();
            world.resolve_hit(hit, frame, hit.t, &mut ev)
        };
        let mut trans = Rgb::BLACK;
        let mut dir = None;
        for b in &branches {
            if let Some((w, d)) = self.shadow_at(b.entry, hit, &b.frame, target) {
                trans += w * b.weight;
                dir.get_or_insert(d);
            }
        }
        dir.map(|d| (trans, d))
    }

    /// The shading normal with the hit's texture perturbation (`rtrace -on`), unflipped.
    /// With a mixture, the perturbation is the branches' weighted mean.
    pub(super) fn perturbed_normal(&self, hit: &Hit, dir: glam::DVec3) -> glam::DVec3 {
        let world = self.world();
        if world.is_plain(hit.material) {
            return hit.shading_normal;
        }
        let frame = crate::world::shading_frame(hit, dir);
        let mut ev = world.evaluator();
        let pert: glam::DVec3 = world
            .resolve_hit(hit, &frame, hit.t, &mut ev)
            .iter()
            .map(|b| b.frame.pert * b.weight)
            .sum();
        (hit.normal + pert).try_normalize().unwrap_or(hit.normal)
    }

    /// One branch: its material (and alternates) shaded with its frame.
    fn shade_branch(
        &self,
        entry: Option<MaterialEntry<'_>>,
        hit: &Hit,
        frame: &ShadingFrame,
        st: &RayState,
        rng: &mut SampleRng,
        clip: &mut Clipping,
    ) -> Outcome {
        let mut entry = entry;
        for _ in 0..MAX_ALTERNATES {
            let Some(e) = entry else {
                return Outcome::Pass;
            };
            // Rays spawned here inherit the clip set the ray has reached.
            let here = (clip.set != st.clip).then(|| RayState {
                clip: clip.set.clone(),
                ..st.clone()
            });
            let st_here = here.as_ref().unwrap_or(st);
            match self.shade_entry(e, hit, frame, st_here, rng, clip) {
                Outcome::Alternate(i) => entry = self.world().material_in(e.table, i),
                o => return o,
            }
        }
        Outcome::Pass
    }
}
