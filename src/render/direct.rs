//! The direct calculation (RADIANCE `direct()` in `source.c`): every source is sampled
//! ([`crate::source`]), the unshadowed contributions are sorted, and shadow rays test them
//! from the largest down. Past the first `n^dc` tests (`-dc`), testing stops once what is
//! left is below `-dt` of the total; the rest is added scaled by the fraction of tested
//! contribution that was lit (RADIANCE scales by a hit rate similarly). `-dt 0` tests every
//! sample and is unbiased.
//!
//! Shadow rays pass through what [`Material::shadow`] lets through (trans, glass,
//! dielectric, void and illum alternates), taking its colour, and count when they reach the
//! source they were aimed at.

use super::trace::Tracer;
use crate::geom::{Hit, MaterialRef};
use crate::material::{
    Alternate, ClipAction, ClipSet, EmitterKind, Material, Rgb, Shade, ShadowHit,
};
use crate::sampling::SampleRng;
use crate::source::{LightSource, SourceSample};
use crate::world::MaterialEntry;

/// Most surfaces a shadow ray passes through.
const MAX_SHADOW_PASSES: usize = 64;

/// One sample's unshadowed contribution.
#[derive(Clone, Copy)]
struct Candidate {
    value: Rgb,
    brightness: f64,
    /// Potential of this candidate and every one after it in the sorted order (RADIANCE
    /// accumulates the same tail sums).
    tail: f64,
    source: usize,
    sample: SourceSample,
}

/// One direct calculation's inputs.
#[derive(Clone, Copy)]
struct DirectCall<'a> {
    hit: &'a Hit,
    shade: &'a Shade,
    ray_weight: f64,
    base: Rgb,
    /// Shadow rays may lose light to a medium (a mist in the scene, or the point's own).
    absorbing: bool,
}

/// The buffers one direct calculation fills, kept per thread so that no shading point
/// allocates (they grow to the largest source partition seen and stay).
#[derive(Default)]
struct Scratch {
    samples: Vec<SourceSample>,
    cands: Vec<Candidate>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = const {
        std::cell::RefCell::new(Scratch {
            samples: Vec::new(),
            cands: Vec::new(),
        })
    };
}

impl Tracer {
    /// Direct light reflected by `shade` at `hit` toward the ray (radiance). `base` is the
    /// value the ray already has (specular and ambient), which `-dt` is relative to, and
    /// `ray_weight` the ray's weight (weaker rays test fewer shadows, as in RADIANCE).
    /// `clear_medium`: the point is in a clear medium (no absorption along shadow rays
    /// unless they cross a mist).
    pub(crate) fn direct(
        &self,
        hit: &Hit,
        shade: &Shade,
        ray_weight: f64,
        base: Rgb,
        clear_medium: bool,
        rng: &mut SampleRng,
    ) -> Rgb {
        // A direct photon map replaces source sampling (crate::gather::direct).
        if let Some(v) = crate::gather::direct::photon_direct(self.photon_maps(), hit, shade) {
            return v;
        }
        let call = DirectCall {
            hit,
            shade,
            ray_weight,
            base,
            absorbing: self.has_mist || !clear_medium,
        };
        SCRATCH.with(|s| match s.try_borrow_mut() {
            Ok(mut scratch) => self.direct_with(&call, rng, &mut scratch),
            // A nested call (none today) gets buffers of its own.
            Err(_) => self.direct_with(&call, rng, &mut Scratch::default()),
        })
    }

    fn direct_with(
        &self,
        call: &DirectCall<'_>,
        rng: &mut SampleRng,
        scratch: &mut Scratch,
    ) -> Rgb {
        let DirectCall {
            hit,
            shade,
            ray_weight,
            base,
            absorbing,
        } = *call;
        let world = self.world();
        let d = &self.params().direct;
        let Scratch { samples, cands } = scratch;
        cands.clear();
        // Made when a source has patterns (a luminaire's distribution, a sky's skyfunc).
        let mut ev = None;
        // RADIANCE scales the -ds partition size by the ray's weight (srcsamp.c's
        // flatpart): a weak ray, an ambient sample say, cuts sources coarser.
        let sampling = d.sampling / ray_weight.clamp(f64::MIN_POSITIVE, 1.0);
        for (k, src) in world.sources.iter().enumerate() {
            samples.clear();
            src.samples(hit.point, sampling, d.jitter, rng, samples);
            let patterned = world.source_is_patterned(k);
            for s in samples.iter() {
                let mut value = shade.eval(s.dir, s.omega) * src.radiance();
                if patterned && value.bright() > 0.0 {
                    let ev = ev.get_or_insert_with(|| world.evaluator());
                    value *= world.source_pattern(k, hit.point, s, ev);
                }
                push_candidate(cands, value, k, s);
            }
        }
        // Virtual sources (-dr) follow the real ones, numbered after them.
        let real = world.sources.len();
        for k in 0..self.relays().images.len() {
            samples.clear();
            self.relay_samples(k, hit.point, rng, samples);
            let v = &self.relays().images[k];
            for s in samples.iter() {
                let value = shade.eval(s.dir, s.omega) * v.radiance() * v.coefficient;
                push_candidate(cands, value, real + k, s);
            }
        }
        if cands.is_empty() {
            return Rgb::BLACK;
        }
        let n = cands.len();
        if n > 1 {
            cands.sort_by(|a, b| b.brightness.total_cmp(&a.brightness));
        }
        let mut tail = 0.0;
        for c in cands.iter_mut().rev() {
            tail += c.brightness;
            c.tail = tail;
        }
        let tail_at = |k: usize| if k < n { cands[k].tail } else { 0.0 };
        // -dc: how many candidates ahead the stopping test looks (1 for a single sample,
        // so the power is only taken when there is a choice).
        let window = if n > 1 {
            ((n as f64).powf(d.certainty.clamp(0.0, 1.0)) + 0.5) as usize
        } else {
            1
        };
        let threshold = d.threshold / ray_weight.max(f64::MIN_POSITIVE);
        let mut running = base.bright();
        let mut out = Rgb::BLACK;
        let mut hits = 0usize;
        let mut next = 0;
        while next < n {
            // Stop when the next `window` candidates could not change the value by -dt, but
            // test at least one: the untested ones are scaled by the tested ones' hit rate,
            // and with none tested RADIANCE's fixed guess of 1/2 halves the direct light of
            // every low-weight ray (ambient samples), which a furnace test shows as a 30 %
            // deficit at -ab 2.
            if next > 0 {
                let ahead = tail_at(next) - tail_at((next + window).min(n));
                if ahead < threshold * running {
                    break;
                }
            }
            let c = &cands[next];
            let mut t = match world.sources.get(c.source) {
                Some(src) => self.shadow(hit, &c.sample, src),
                None => self.relay_shadow(hit, &c.sample, c.source - real),
            };
            // A clear medium would multiply by exactly one.
            if absorbing {
                t *= self.shadow_medium(hit.point, c.sample.dir, c.sample.dist);
            }
            if t.bright() > 1e-6 {
                let v = c.value * t;
                out += v;
                running += v.bright();
                hits += 1;
            }
            next += 1;
        }
        if next < n {
            // Untested: scaled by the hit rate of the tested ones (RADIANCE also weighs in
            // each source's history, which would make results depend on ray order).
            let rate = hits as f64 / next as f64;
            for c in &cands[next..] {
                out += c.value * rate;
            }
        }
        out
    }

    /// Transmission of a shadow ray from `hit` toward a source sample (black if blocked).
    pub(crate) fn shadow(&self, hit: &Hit, sample: &SourceSample, src: &LightSource) -> Rgb {
        let world = self.world();
        let mut ray = hit.spawn_ray(sample.dir);
        let mut reach = if sample.dist.is_finite() {
            // A little beyond the sample point, so the source itself is found.
            sample.dist * (1.0 + 1e-6) + 1e-9
        } else {
            f64::INFINITY
        };
        // Most shadow rays reach their source unobstructed: one any-hit query that skips
        // the source settles them without building the source's hit. Anything else in the
        // way (even past the source, within the reach) takes the full walk below. The
        // polygon the ray leaves is skipped too: spawned off its plane, the ray cannot
        // meet it (see `Hit::spawn_ray`).
        let origin = hit.flat_top_surface();
        if !world
            .geometry
            .occluded_except(&ray, reach, src.prim, origin)
        {
            super::counter::count_ray();
            return Rgb::WHITE;
        }
        let mut trans = Rgb::WHITE;
        let mut clip = ClipSet::default();
        for pass in 0..MAX_SHADOW_PASSES {
            super::counter::count_ray();
            let found = world.geometry.intersect(&ray, reach);
            let Some(h) = found.as_ref() else {
                // Distant: escaped toward it. Local: reached the sample point (grazing).
                return trans;
            };
            if src.is_hit_by(h) {
                return trans;
            }
            let frame = crate::world::shading_frame(h, ray.dir);
            let (entry, plain) = world.material_plain(h.material);
            let clipped = !clip.0.is_empty()
                && matches!(h.material, MaterialRef::Scene { scene: 0, index } if clip.contains(index));
            let outcome = match entry.map(|e| e.material) {
                _ if clipped => Some((Rgb::WHITE, ray.dir)),
                _ if !plain => self.shadow_modified(h, &frame, src),
                Some(Material::Antimatter(a)) => {
                    if let ClipAction::Continue(set) = a.hit(&frame, &clip, false) {
                        clip = set;
                    }
                    Some((Rgb::WHITE, ray.dir))
                }
                _ => self.shadow_at(entry, h, &frame, src),
            };
            match outcome {
                None => return Rgb::BLACK,
                Some((weight, dir)) => {
                    trans *= weight;
                    if trans.max() < 1e-6 {
                        return Rgb::BLACK;
                    }
                    ray = h.spawn_ray(dir);
                    reach -= h.t;
                    if reach <= 0.0 {
                        return trans;
                    }
                    // Out of a solid (the far side of a glass ball) or through a polygon,
                    // most rays see only their source from here: the any-hit query of the
                    // first leg settles them without the walk's hit; anything else in reach
                    // takes the walk as before. (Entering a solid, the far side is always
                    // in the way, so the query is not tried.)
                    let leaving = h.flat_top_surface();
                    let exit = !h.front || leaving.is_some();
                    if exit
                        && pass + 1 < MAX_SHADOW_PASSES
                        && !world
                            .geometry
                            .occluded_except(&ray, reach, src.prim, leaving)
                    {
                        super::counter::count_ray();
                        return trans;
                    }
                }
            }
        }
        Rgb::BLACK
    }

    /// What a shadow ray does at one surface: `None` blocks, else its colour and onward
    /// direction.
    pub(crate) fn shadow_at(
        &self,
        entry: Option<MaterialEntry<'_>>,
        hit: &Hit,
        frame: &crate::material::ShadingFrame,
        target: &LightSource,
    ) -> Option<(Rgb, glam::DVec3)> {
        // An illum does not pass light on to another illum or glow source's rays from its
        // front (that would count the light twice), as RADIANCE's `illumblock`.
        let weak_target = matches!(
            target.emitter.kind,
            EmitterKind::Illum { .. } | EmitterKind::Glow { .. }
        );
        let mut entry = entry;
        for _ in 0..8 {
            let Some(e) = entry else {
                return Some((Rgb::WHITE, frame.dir));
            };
            // With -bv off the back of an opaque surface lets light through, as it does
            // view rays.
            let opaque_back = !frame.front()
                && !self.params().backface_visible
                && matches!(e.material, Material::Normal(_) | Material::Aniso(_));
            if opaque_back {
                return Some((Rgb::WHITE, frame.dir));
            }
            // WGMDfunc evaluates its component modifiers at the hit.
            let frames = self.world().hit_modifiers(e.table, hit, frame.dir, hit.t);
            let ray = crate::modifier::ray_vars(hit, frame.dir, hit.t);
            let params = self.shade_params();
            match e.material.shadow_in(frame, params, &ray, &frames) {
                ShadowHit::Blocked => return None,
                ShadowHit::Through(r) => return Some((r.weight, r.dir)),
                ShadowHit::PassThrough | ShadowHit::Antimatter => {
                    return Some((Rgb::WHITE, frame.dir))
                }
                ShadowHit::Alternate(i) => entry = self.world().material_in(e.table, i),
                ShadowHit::Emitter => match e.material {
                    Material::Emitter(em) => match em.kind {
                        EmitterKind::Illum { .. } if weak_target && frame.front() => return None,
                        // An illum not aimed at is its alternate for shadow rays.
                        EmitterKind::Illum {
                            alternate: Alternate::Void,
                        } => return Some((Rgb::WHITE, frame.dir)),
                        EmitterKind::Illum {
                            alternate: Alternate::Material(i),
                        } => entry = self.world().material_in(e.table, i),
                        _ => return None,
                    },
                    _ => return None,
                },
            }
        }
        None
    }
}

/// Keeps a sample that could add light.
#[inline]
fn push_candidate(cands: &mut Vec<Candidate>, value: Rgb, source: usize, sample: &SourceSample) {
    let brightness = value.bright();
    if brightness > 0.0 {
        cands.push(Candidate {
            value,
            brightness,
            tail: 0.0,
            source,
            sample: *sample,
        });
    }
}
