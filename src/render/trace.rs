//! [`Tracer`]: RADIANCE Classic's ray evaluation over a [`World`]. A ray finds its hit, the
//! hit's material gives a [`Shade`], and the value is the sum of the direct light
//! (`direct.rs`), the specular rays the material spawns (recursively, within `-lr` and
//! `-lw`), and the indirect diffuse light (`ambient.rs`).
//!
//! Ray bookkeeping follows RADIANCE: each ray has a level (children are one deeper), a
//! weight (the product of the coefficients above it), an ambient depth, and whether it
//! descends from an ambient or sampled-specular ray (such rays do not count light sources,
//! which the direct calculation already covered). Randomness comes from one stream per work
//! item, so results do not depend on threads.

use super::medium::{MediumState, Segment};
use super::params::RenderParams;
use super::tracer::{HitSummary, MirrorSplit, RayResult, RayTracer, TraceRequest};
use crate::geom::{Hit, IndexChain, MaterialRef, Ray};
use crate::material::{
    ClipAction, ClipSet, Material, Medium, Normal, Rgb, Shade, ShadeParams, ShadingFrame, SpawnKind,
};
use crate::sampling::SampleRng;
use crate::scene::{Args, Modifier, ObjIndex, PrimType, Primitive};
use crate::world::{is_clipped, shading_frame, MaterialEntry, TableId, World};
use glam::DVec3;
use rand::Rng;
use std::collections::HashSet;
use std::f64::consts::PI;
use std::sync::Arc;

/// The sampling domain of renderer streams (see [`crate::sampling::stream`]).
pub const RENDER_DOMAIN: u64 = 0x7265_6e64;
/// Irradiance queries (`rtrace -I`) draw from their own domain.
pub const IRRADIANCE_DOMAIN: u64 = 0x6972_7264;

/// Most surfaces one ray passes through (void, invisible backs, antimatter) before giving up.
const MAX_PASSES: usize = 256;
/// Deepest ray tree whatever `-lr` says (`-lr 0` in a closed mirror box would otherwise
/// recurse until the stack overflows, which RADIANCE's manual warns of).
const MAX_LEVEL: i32 = 100;
/// Most alternate-material redirections at one hit (illum/mirror alternates).
pub(super) const MAX_ALTERNATES: usize = 8;

/// The state a ray carries down the ray tree.
#[derive(Clone, Debug)]
pub(crate) struct RayState {
    pub level: i32,
    pub weight: f64,
    pub ambient_depth: i32,
    /// Descends from an ambient or sampled-specular ray.
    pub indirect: bool,
    /// No reflection yet (only straight transmission): the first hit for `-i`.
    pub primary: bool,
    /// `-i` requested for this trace.
    pub irradiance: bool,
    pub clip: ClipSet,
    /// The participating medium the ray starts in (`medium.rs`).
    pub medium: MediumState,
    /// How far the view's aft plane (`-va`) lies along the ray; infinite for none. Straight
    /// continuations (transmitted, refracted, passing) keep the rest of it, as RADIANCE's
    /// `rmax`, so the plane clips the whole straight path.
    pub aft: f64,
    /// Distance along the ray tree from the eye: to the ray's origin while it is traced, to
    /// the hit while that is shaded (RADIANCE's `raydist(r, PRIMARY)`, the `T` of function
    /// files).
    pub eye_dist: f64,
}

impl RayState {
    pub(crate) fn primary(irradiance: bool, medium: &super::params::MediumParams) -> RayState {
        RayState {
            level: 0,
            weight: 1.0,
            ambient_depth: 0,
            indirect: false,
            primary: true,
            irradiance,
            clip: ClipSet::default(),
            medium: MediumState::global(medium),
            aft: f64::INFINITY,
            eye_dist: 0.0,
        }
    }
}

/// RADIANCE's ray tracer over a world.
pub struct Tracer {
    world: Arc<World>,
    params: RenderParams,
    seed: u64,
    shade_params: ShadeParams,
    /// The white Lambertian `-i` and `-I` shade with (RADIANCE's `Lamb`).
    lamb: Material,
    /// Top-scene primitives that are direct light sources.
    source_prims: HashSet<ObjIndex>,
    /// Diagonal of the scene bounds (sensor ray offsets).
    scene_size: f64,
    /// Photon maps the ambient calculation gathers from (see `ambient.rs`).
    photon_maps: Option<Arc<crate::gather::PhotonMaps>>,
    /// Virtual sources through mirrors (`-dr`), built with the tracer.
    relays: super::relay::Relays,
    /// The irradiance cache (`-aa` > 0 with ambient bounces; see `irrcache`).
    irrcache: Option<super::irrcache::IrradianceCache>,
    /// The scene has mists: shadow rays look for their boundaries (`medium.rs`).
    pub(crate) has_mist: bool,
    /// The ambient value past the last bounce is exactly zero (`-av 0 0 0`, no `-aw`
    /// averaging): hits there need no ambient lobes at all.
    zero_ambient_fallback: bool,
}

impl Tracer {
    pub fn new(world: Arc<World>, params: RenderParams) -> Tracer {
        let shade_params = ShadeParams {
            backface_visible: params.backface_visible,
            spec_threshold: params.specular_threshold,
            spec_jitter: params.specular_sampling,
            min_weight: params.limit_weight,
        };
        let lamb_prim = Primitive {
            modifier: Modifier::Void,
            kind: PrimType::Plastic,
            name: "Lambertian".into(),
            args: Args {
                strings: Vec::new(),
                ints: Vec::new(),
                reals: vec![1.0, 1.0, 1.0, 0.0, 0.0],
            },
            pos: None,
        };
        let lamb = Normal::parse(&lamb_prim)
            .map(Material::Normal)
            .unwrap_or(Material::Normal(Normal {
                kind: crate::material::NormalKind::Plastic,
                color: Rgb::WHITE,
                spec: 0.0,
                rough: 0.0,
                trans: 0.0,
                tspec: 0.0,
            }));
        let source_prims = world.sources.iter().map(|s| s.prim).collect();
        let b = world.geometry.bounds();
        let diagonal = (b.max - b.min).length();
        let scene_size = if diagonal.is_finite() { diagonal } else { 0.0 };
        let irrcache = super::irrcache::IrradianceCache::for_params(&params, b.min, b.max);
        let has_mist = crate::photon::volume::world_has_mist(&world);
        let a = &params.ambient;
        let zero_ambient_fallback =
            a.value.iter().all(|v| *v == 0.0 && v.is_sign_positive()) && a.value_weight <= 0;
        let mut tracer = Tracer {
            world,
            params,
            seed: 0,
            shade_params,
            lamb,
            source_prims,
            scene_size,
            photon_maps: None,
            relays: Default::default(),
            irrcache,
            has_mist,
            zero_ambient_fallback,
        };
        tracer.relays = tracer.build_relays();
        tracer
    }

    /// The virtual sources (`-dr`) and the relay mirrors that make them.
    pub(crate) fn relays(&self) -> &super::relay::Relays {
        &self.relays
    }

    /// Warnings from building the virtual sources (surfaces that cannot relay).
    pub fn relay_warnings(&self) -> &[String] {
        &self.relays.warnings
    }

    /// Number of virtual sources (`-dr` images) kept after the `-dp` pretest.
    pub fn virtual_source_count(&self) -> usize {
        self.relays.images.len()
    }

    pub(crate) fn seed(&self) -> u64 {
        self.seed
    }

    /// Renders with photon maps (RADIANCE's photon mapping mode, see `ambient.rs`).
    pub fn with_photon_maps(mut self, maps: Arc<crate::gather::PhotonMaps>) -> Tracer {
        self.photon_maps = Some(maps);
        self
    }

    /// The photon maps the tracer gathers from, if any.
    pub fn photon_maps(&self) -> Option<&Arc<crate::gather::PhotonMaps>> {
        self.photon_maps.as_ref()
    }

    pub(crate) fn shade_params(&self) -> &ShadeParams {
        &self.shade_params
    }

    /// The seed of every random stream (default 0).
    pub fn with_seed(mut self, seed: u64) -> Tracer {
        self.seed = seed;
        self
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The shared world (to build another tracer over it).
    pub fn world_arc(&self) -> Arc<World> {
        self.world.clone()
    }

    pub fn params(&self) -> &RenderParams {
        &self.params
    }

    /// Whether a ray of `level` and `weight` is traced, and the factor its value is scaled
    /// by (Russian roulette survivors are promoted). `-lr N > 0`: hard limit on level and
    /// weight; `N <= 0`: roulette below `-lw`, and `N < 0` still caps the level at `|N|`
    /// (rtrace.1).
    pub(crate) fn admit(&self, level: i32, weight: f64, rng: &mut SampleRng) -> Option<f64> {
        let lr = self.params.limit_reflections;
        let lw = self.params.limit_weight;
        if level > MAX_LEVEL {
            return None;
        }
        if lr > 0 {
            return (level <= lr && weight >= lw).then_some(1.0);
        }
        if lr < 0 && level > -lr {
            return None;
        }
        if lw <= 0.0 || weight >= lw {
            return Some(1.0);
        }
        (rng.gen::<f64>() < weight / lw).then(|| lw / weight.max(f64::MIN_POSITIVE))
    }

    /// Radiance along `ray` and its effective length.
    pub(crate) fn radiance(&self, ray: Ray, st: &RayState, rng: &mut SampleRng) -> (Rgb, f64) {
        self.radiance_within(ray, st, rng, st.aft)
    }

    /// [`Tracer::radiance`] of the ray leaving `hit` along `dir` (spawned off it): the
    /// polygon it leaves, which it cannot meet again, is not tested.
    pub(crate) fn radiance_leaving(
        &self,
        hit: &Hit,
        dir: DVec3,
        st: &RayState,
        rng: &mut SampleRng,
    ) -> (Rgb, f64) {
        self.radiance_from(hit.spawn_ray(dir), st, rng, st.aft, hit.flat_top_surface())
    }

    /// [`Tracer::radiance`] seeing nothing beyond `aft` along the ray and the surfaces it
    /// passes straight through (the view's aft clipping plane, RADIANCE's `rmax`): black
    /// when nothing is hit before it.
    pub(crate) fn radiance_within(
        &self,
        ray: Ray,
        st: &RayState,
        rng: &mut SampleRng,
        aft: f64,
    ) -> (Rgb, f64) {
        self.radiance_from(ray, st, rng, aft, None)
    }

    /// [`Tracer::radiance_within`] of a ray spawned off the polygon `leaving` (see
    /// [`Hit::flat_top_surface`]), which its first intersection passes over.
    fn radiance_from(
        &self,
        ray: Ray,
        st: &RayState,
        rng: &mut SampleRng,
        aft: f64,
        mut leaving: Option<ObjIndex>,
    ) -> (Rgb, f64) {
        let mut ray = ray;
        let mut travelled = 0.0;
        let mut clip = Clipping {
            set: st.clip.clone(),
            inside: 0,
        };
        // The medium along the ray, and the segments travelled in a medium (folded into
        // the value once it is known, `medium.rs`).
        let mut medium = st.medium.clone();
        // Only crossing a mist changes the medium: until then it is the state's, and the
        // comparison below (seven floats) can be skipped.
        let mut medium_changed = false;
        let mut segments: Vec<Segment> = Vec::new();
        for _ in 0..MAX_PASSES {
            super::counter::count_ray();
            // Borrowed, not moved out: a hit is a few hundred bytes.
            let found = (self.world.geometry).intersect_except(&ray, aft - travelled, leaving);
            let Some(hit) = found.as_ref() else {
                if aft.is_finite() {
                    // Nothing nearer than the aft plane: black, seen through the medium.
                    self.push_segment(&mut segments, &ray, aft - travelled, &medium);
                    return (
                        self.fold_segments(Rgb::BLACK, &segments, rng),
                        f64::INFINITY,
                    );
                }
                let v = self.escape(ray.dir, st);
                self.push_segment(&mut segments, &ray, f64::INFINITY, &medium);
                return (self.fold_segments(v, &segments, rng), f64::INFINITY);
            };
            if is_clipped(hit, &clip.set) {
                clip.inside += if hit.front { 1 } else { -1 };
                travelled += hit.t;
                self.push_segment(&mut segments, &ray, hit.t, &medium);
                ray = hit.spawn_ray(ray.dir);
                leaving = hit.flat_top_surface();
                continue;
            }
            let frame = shading_frame(hit, ray.dir);
            // What is shaded here sees the rest of the aft distance beyond the hit, and
            // the distance from the eye to the hit.
            let st_hit = RayState {
                aft: if aft.is_finite() {
                    aft - travelled - hit.t
                } else {
                    aft
                },
                eye_dist: st.eye_dist + travelled + hit.t,
                ..st.clone()
            };
            let st = &st_hit;
            let (plain_entry, plain) = self.world.material_plain(hit.material);
            if let Some(e) = plain_entry {
                if let Material::Mist(mist) = e.material {
                    let patterned =
                        super::medium::patterned_mist(&self.world, mist, hit, ray.dir, st.eye_dist);
                    let mist = patterned.as_ref().unwrap_or(mist);
                    let before = medium.clone();
                    let fixed = self.cross_mist(&mut medium, mist, frame.front());
                    medium_changed = true;
                    self.push_segment(&mut segments, &ray, hit.t, &fixed.unwrap_or(before));
                    travelled += hit.t;
                    ray = hit.spawn_ray(ray.dir);
                    leaving = hit.flat_top_surface();
                    continue;
                }
            }
            // Patterns, textures and mixtures (patterned.rs); plain hits go on below.
            let modified =
                (!plain).then(|| self.shade_modified(hit, &frame, st.eye_dist, st, rng, &mut clip));
            let mut entry = match modified {
                Some(_) => None,
                None => plain_entry,
            };
            let mut outcome = Outcome::Pass;
            for _ in 0..MAX_ALTERNATES {
                let Some(e) = entry else {
                    outcome = Outcome::Pass;
                    break;
                };
                // Rays spawned here inherit the clip set the ray has reached.
                let here =
                    (clip.set != st.clip || (medium_changed && medium != st.medium)).then(|| {
                        RayState {
                            clip: clip.set.clone(),
                            medium: medium.clone(),
                            ..st.clone()
                        }
                    });
                let st_here = here.as_ref().unwrap_or(st);
                match self.shade_entry(e, hit, &frame, st_here, rng, &mut clip) {
                    Outcome::Alternate(i) => {
                        entry = self.world.material_in(e.table, i);
                        outcome = Outcome::Pass;
                    }
                    o => {
                        outcome = o;
                        break;
                    }
                }
            }
            let outcome = modified.unwrap_or(outcome);
            self.push_segment(&mut segments, &ray, hit.t, &medium);
            match outcome {
                Outcome::Value(v, extra) => {
                    // No medium travelled (nearly every ray): nothing to fold.
                    let v = if segments.is_empty() {
                        v
                    } else {
                        self.fold_segments(v, &segments, rng)
                    };
                    return (v, travelled + hit.t + extra);
                }
                Outcome::Pass | Outcome::Alternate(_) => {
                    travelled += hit.t;
                    ray = hit.spawn_ray(ray.dir);
                    leaving = hit.flat_top_surface();
                }
            }
        }
        (self.fold_segments(Rgb::BLACK, &segments, rng), travelled)
    }

    /// A ray that leaves the scene: the distant source in its direction, as RADIANCE's
    /// `sourcehit` picks it (the first light-source `source` containing the direction that
    /// is a direct source, else the last such glow).
    pub(crate) fn escape(&self, dir: DVec3, st: &RayState) -> Rgb {
        let mut found: Option<&crate::material::Emitter> = None;
        let mut found_prim = None;
        for s in self.world.geometry.sources() {
            if !s.contains_direction(dir) {
                continue;
            }
            let Modifier::Index(m) = self.world.scene.get(s.prim).modifier else {
                continue;
            };
            let Some(Material::Emitter(e)) = self
                .world
                .material_in(TableId::Scene(0), m)
                .map(|e| e.material)
            else {
                continue;
            };
            found = Some(e);
            found_prim = Some(s.prim);
            if self.source_prims.contains(&s.prim) {
                break;
            }
        }
        let Some(e) = found else {
            return Rgb::BLACK;
        };
        let mut frame = ShadingFrame::new(dir, -dir);
        if !self.emitter_visible(e, &frame, f64::INFINITY, st) {
            return Rgb::BLACK;
        }
        if let Some(prim) = found_prim.filter(|&p| self.world.prim_is_patterned(p)) {
            // A sky's skyfunc on its glow: evaluated for the escaping direction.
            let mut ev = self.world.evaluator();
            let far = dir * 1e10;
            frame.pattern = self.world.prim_pattern(prim, far, -dir, dir, 1e10, &mut ev);
        }
        e.emission(&frame)
    }

    /// RADIANCE's rules for a ray (not a shadow ray) seeing an emitter at `distance`:
    /// rays descending from ambient or sampled-specular rays do not count light sources
    /// the direct calculation covers (`badcomponent`), and with `-dv` off sources are black
    /// (`srcignore`); glows beyond their radius count in both cases.
    fn emitter_visible(
        &self,
        e: &crate::material::Emitter,
        frame: &ShadingFrame,
        distance: f64,
        st: &RayState,
    ) -> bool {
        if st.indirect && !e.counts_for_indirect(frame, distance) {
            return false;
        }
        let far_glow = matches!(
            e.kind,
            crate::material::EmitterKind::Glow { max_radius }
                if max_radius >= -crate::material::FTINY && distance > max_radius
        );
        self.params.direct.visibility || far_glow
    }

    /// Shades one hit with one material.
    pub(super) fn shade_entry(
        &self,
        entry: MaterialEntry<'_>,
        hit: &Hit,
        frame: &ShadingFrame,
        st: &RayState,
        rng: &mut SampleRng,
        clip: &mut Clipping,
    ) -> Outcome {
        let material = entry.material;
        if let Material::Antimatter(a) = material {
            // Leaving the antimatter inside a clipped solid shows the cut face in the first
            // modifier's material. (Rays starting inside a clipped solid are not detected.)
            match a.hit(frame, &clip.set, clip.inside > 0) {
                ClipAction::Continue(set) => {
                    if frame.front() {
                        clip.inside = 0;
                    }
                    clip.set = set;
                }
                ClipAction::ShadeWith(i) => return Outcome::Alternate(i),
            }
            return Outcome::Pass;
        }
        if st.irradiance && st.primary && material.emitter().is_none() {
            let shade = self.lamb.shade(frame, &self.shade_params);
            let mut child = st.clone();
            child.irradiance = false;
            child.primary = false;
            let v = self.surface_value(&shade, hit, &child, rng, entry);
            return Outcome::Value(v.0 * PI, 0.0);
        }
        let shade = material.shade_in(
            frame,
            &self.shade_params,
            &crate::modifier::ray_vars(hit, frame.dir, st.eye_dist),
            &self
                .world
                .hit_modifiers(entry.table, hit, frame.dir, st.eye_dist),
        );
        match shade {
            Shade::PassThrough => Outcome::Pass,
            Shade::Alternate(i) => Outcome::Alternate(i),
            Shade::Black => Outcome::Value(Rgb::BLACK, 0.0),
            Shade::Antimatter => Outcome::Pass,
            Shade::Emit(c) => match material.emitter() {
                Some(e) if !self.emitter_visible(e, frame, hit.t, st) => {
                    Outcome::Value(Rgb::BLACK, 0.0)
                }
                _ => Outcome::Value(c, 0.0),
            },
            _ => {
                let (mut v, extra) = self.surface_value(&shade, hit, st, rng, entry);
                if let Some(Medium::Absorbing(ext)) = shade.incident_medium() {
                    v *= ext.map(|k| (-k * hit.t).exp());
                }
                Outcome::Value(v, extra)
            }
        }
    }

    /// Direct + specular + ambient at a surface; with the effective length beyond it.
    fn surface_value(
        &self,
        shade: &Shade,
        hit: &Hit,
        st: &RayState,
        rng: &mut SampleRng,
        entry: MaterialEntry<'_>,
    ) -> (Rgb, f64) {
        let mut value = Rgb::BLACK;
        let mut extra = 0.0;
        let mut strongest = shade.diffuse_reflectance().bright();
        let mut rays = crate::material::SpecularRays::new();
        shade.push_specular_rays(&self.shade_params, st.weight, rng, &mut rays);
        for r in rays.iter() {
            let w = st.weight * r.weight.bright().abs();
            let Some(scale) = self.admit(st.level + 1, w, rng) else {
                continue;
            };
            let child = RayState {
                level: st.level + 1,
                weight: w * scale,
                ambient_depth: st.ambient_depth,
                indirect: st.indirect || r.kind.is_sampled(),
                primary: st.primary && r.kind == SpawnKind::Transmitted,
                irradiance: st.irradiance,
                clip: st.clip.clone(),
                medium: st.medium.after_surface(r.medium, &self.params.medium),
                aft: match r.kind {
                    SpawnKind::Transmitted | SpawnKind::Refracted => st.aft,
                    _ => f64::INFINITY,
                },
                eye_dist: st.eye_dist,
            };
            let (v, len) = self.radiance_leaving(hit, r.dir, &child, rng);
            value += v * r.weight * (r.adjust * scale);
            if !r.kind.is_sampled() && r.weight.bright() > strongest {
                strongest = r.weight.bright();
                extra = len;
            }
        }
        // Past the last bounce (and without photon maps) the ambient value is the `-av`
        // fallback; when that is zero, adding it would change nothing, so the lobes are not
        // even made (a tenth of the shading of every ambient ray's hit).
        let past_bounces = self.ambient_ends_at(st.ambient_depth);
        let lobes = if past_bounces && self.zero_ambient_fallback && self.photon_maps.is_none() {
            Default::default()
        } else {
            shade.ambient()
        };
        if !lobes.is_empty() {
            let excluded = self.ambient_excluded(hit, entry);
            for lobe in lobes.iter() {
                value += lobe.weight * self.ambient(hit, lobe, st, excluded, rng);
            }
        }
        // Direct last: its -dt threshold is relative to what the ray has so far.
        if shade.wants_direct() {
            // Shadow rays see no medium outside a direct calculation, so a clear medium
            // needs no guard.
            let _absorbing =
                (!st.medium.is_clear()).then(|| super::medium::ShadowMedium::set(&st.medium));
            value += self.direct(hit, shade, st.weight, value, st.medium.is_clear(), rng);
        }
        (value, extra)
    }

    fn ambient_excluded(&self, hit: &Hit, entry: MaterialEntry<'_>) -> bool {
        let a = &self.params.ambient;
        if a.exclude.is_empty() && a.include.is_empty() {
            return false;
        }
        let names = [
            self.world.modifier_name(hit.material),
            self.world.name_in(entry.table, entry.index),
        ];
        let listed = |list: &[String]| names.iter().any(|n| list.iter().any(|l| l == n));
        if !a.include.is_empty() {
            !listed(&a.include)
        } else {
            listed(&a.exclude)
        }
    }

    /// What `rtrace -o` reports about the first hit.
    fn summary(&self, ray: &Ray) -> Option<HitSummary> {
        let hit = self.world.geometry.intersect(ray, f64::INFINITY)?;
        let flip = |n: DVec3| if n.dot(ray.dir) > 0.0 { -n } else { n };
        let chain = hit.chain.as_slice();
        let surface = match (hit.mesh, self.world.scene_of(hit.scene)) {
            (Some(_), Some(s)) if chain.len() >= 2 => s
                .prims
                .get(chain[chain.len() - 2] as usize)
                .map(|p| p.name.clone()),
            (None, Some(s)) => s
                .prims
                .get(hit.inner_index() as usize)
                .map(|p| p.name.clone()),
            _ => None,
        }
        .unwrap_or_default();
        let material = self
            .world
            .material(hit.material)
            .map(|e| self.world.name_in(e.table, e.index).to_string())
            .unwrap_or_else(|| "void".to_string());
        Some(HitSummary {
            distance: hit.t,
            point: hit.point,
            normal: flip(self.perturbed_normal(&hit, ray.dir)),
            geometric_normal: flip(hit.normal),
            uv: hit.uv,
            surface,
            modifier: self.world.modifier_name(hit.material).to_string(),
            material,
        })
    }
}

/// A ray's antimatter state along its path.
pub(super) struct Clipping {
    pub(super) set: ClipSet,
    /// Crossings of clipped surfaces since the ray entered antimatter: front +1, back -1.
    pub(super) inside: i32,
}

/// What shading one material at a hit gives.
pub(super) enum Outcome {
    Value(Rgb, f64),
    /// Continue the ray past the surface.
    Pass,
    /// Shade with this modifier of the same table instead.
    Alternate(ObjIndex),
}

impl RayTracer for Tracer {
    fn trace(&self, ray: &Ray, request: &TraceRequest) -> RayResult {
        let mut rng = crate::sampling::stream(self.seed, RENDER_DOMAIN, request.sample_index);
        let st = RayState::primary(
            request.irradiance_at_hit || self.params.irradiance,
            &self.params.medium,
        );
        let (value, effective_length) = self.radiance(*ray, &st, &mut rng);
        RayResult {
            value,
            hit: self.summary(ray),
            effective_length,
        }
    }

    fn trace_within(&self, ray: &Ray, request: &TraceRequest, aft: f64) -> RayResult {
        let mut rng = crate::sampling::stream(self.seed, RENDER_DOMAIN, request.sample_index);
        let st = RayState::primary(
            request.irradiance_at_hit || self.params.irradiance,
            &self.params.medium,
        );
        let (value, effective_length) = self.radiance_within(*ray, &st, &mut rng, aft);
        RayResult {
            value,
            hit: self.summary(ray).filter(|h| h.distance < aft),
            effective_length,
        }
    }

    fn mirror_split(&self, ray: &Ray, request: &TraceRequest) -> Option<MirrorSplit> {
        Some(self.mirror_split_of(ray, request))
    }

    fn irradiance_cache(&self) -> Option<&super::irrcache::IrradianceCache> {
        self.irrcache.as_ref()
    }

    fn irradiance(&self, point: DVec3, normal: DVec3, request: &TraceRequest) -> Rgb {
        let mut rng = crate::sampling::stream(self.seed, IRRADIANCE_DOMAIN, request.sample_index);
        let n = normal.normalize_or_zero();
        if n == DVec3::ZERO {
            return Rgb::BLACK;
        }
        // A white Lambertian sensor at the point, facing `normal`, hit by no primitive.
        let hit = Hit {
            t: 0.0,
            point,
            normal: n,
            shading_normal: n,
            front: true,
            uv: [0.0; 2],
            object_to_world: None,
            chain: IndexChain::single(u32::MAX),
            scene: u32::MAX,
            mesh: None,
            kind: PrimType::Polygon,
            material: MaterialRef::Void,
            // Rays leave a sensor by an offset relative to the scene's size, so a sensor
            // placed on a surface (at the origin, say) does not see that surface.
            extent: self.scene_size,
        };
        let frame = ShadingFrame::new(-n, n).with_flat(true);
        let shade = self.lamb.shade(&frame, &self.shade_params);
        let st = RayState {
            primary: false,
            ..RayState::primary(false, &self.params.medium)
        };
        let mut value = Rgb::BLACK;
        for lobe in shade.ambient() {
            value += lobe.weight * self.ambient(&hit, &lobe, &st, false, &mut rng);
        }
        if shade.wants_direct() {
            // No shadow medium is set for a sensor (as before: clear).
            value += self.direct(&hit, &shade, 1.0, value, true, &mut rng);
        }
        value * PI
    }
}

#[cfg(test)]
mod ray_count_tests {
    //! Every ray sent into the scene is counted once (RADIANCE's `nrays`), and the drivers'
    //! totals do not depend on the thread count.
    use super::super::counter::count_rays;
    use super::super::rpict::{render, PictureOptions};
    use super::*;
    use crate::scene::{load_str, LoadOptions};

    const SCENE: &str = "void plastic grey 0 0 5 .5 .5 .5 0 0\n\
        grey polygon floor 0 0 12  -50 -50 0  50 -50 0  50 50 0  -50 50 0\n\
        void light bulb 0 0 3 1000 1000 1000\n\
        bulb sphere b1 0 0 4 0 0 1 0.01\n";

    fn tracer(extra: &str, bounces: i32) -> Tracer {
        let text = format!("{SCENE}{extra}");
        let scene = load_str(&text, "test", &LoadOptions::default()).expect("scene parses");
        let world = Arc::new(World::from_scene(scene).expect("world builds"));
        let mut p = RenderParams::rtrace_defaults();
        p.direct.threshold = 0.0; // every sample tested
        p.direct.sampling = 0.0; // one sample per source
        p.ambient.accuracy = 0.0;
        p.ambient.bounces = bounces;
        p.ambient.divisions = 16;
        p.ambient.super_samples = 0;
        Tracer::new(world, p)
    }

    fn rays_of(t: &Tracer, origin: DVec3, dir: DVec3) -> u64 {
        let request = TraceRequest {
            irradiance_at_hit: false,
            sample_index: 7,
        };
        count_rays(|| t.trace(&Ray::new(origin, dir), &request)).1
    }

    #[test]
    fn a_hit_counts_its_primary_and_shadow_rays_and_a_miss_one() {
        let t = tracer("", 0);
        let down = rays_of(&t, DVec3::new(0.3, 0.0, 0.5), -DVec3::Z);
        assert_eq!(down, 2, "the view ray and one shadow ray to the bulb");
        let up = rays_of(&t, DVec3::new(3.0, 0.0, 0.5), DVec3::Z);
        assert_eq!(up, 1, "a ray leaving the scene");
        let two = tracer("bulb sphere b2 0 0 4 2 0 1 0.01\n", 0);
        let down = rays_of(&two, DVec3::new(0.3, 0.0, 0.5), -DVec3::Z);
        assert_eq!(down, 3, "one shadow ray per source");
    }

    #[test]
    fn ambient_rays_count_too() {
        // -ad 16 at weight 1: RADIANCE's division count, a side of sqrt(16) + 1/2 -> 4
        // divisions, each sample ray leaving the scene or hitting the bulb (a source the
        // direct calculation covered: no rays of its own).
        let t = tracer("", 1);
        let down = rays_of(&t, DVec3::new(0.3, 0.0, 0.5), -DVec3::Z);
        assert_eq!(down, 1 + 1 + 16);
    }

    #[test]
    fn rpict_counts_every_ray_the_same_on_any_thread_count() {
        let t = tracer("", 1);
        let camera = crate::view::View::parse("-vp 0 -3 2 -vd 0 1 -0.6 -vh 50 -vv 50")
            .unwrap()
            .setup()
            .unwrap();
        let opts = PictureOptions {
            xres: 16,
            yres: 16,
            sample_spacing: 1,
            ..PictureOptions::default()
        };
        let count = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| render::<()>(&t, &camera, &opts, |_, _| Ok(()), |_| {}))
                .unwrap()
                .rays
        };
        let one = count(1);
        // 256 pixels, nearly all on the floor with a view ray, a shadow ray and 12 ambient
        // rays each (counting view rays alone would give 256).
        assert!(one > 256 * 10, "{one} rays");
        assert_eq!(count(3), one);
    }
}
