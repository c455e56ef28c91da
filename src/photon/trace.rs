//! One photon path: emission from a light source chosen by flux, then hits, scattering by
//! the hit material's forward sampling, and deposits, until the photon is absorbed, leaves
//! the scene, travels farther than `-ld`, or exceeds the bounce limit (a runaway photon).
//!
//! A path is a pure function of `(seed, index)`: its random numbers come from its own
//! stream, so any split of paths over threads gives the same photons.

use super::emission::{EmissionParams, EmissionPlan};
use super::port::Port;
use super::volume::{self, Flight, Interaction};
use super::Slot;
use crate::geom::{MaterialRef, Ray};
use crate::material::{ClipAction, ClipSet, Material, Medium, PhotonOutcome, Rgb, ShadeParams};
use crate::sampling::{stream, SampleRng};
use crate::world::{is_clipped, shading_frame, World};
use glam::DVec3;
use rand::Rng;

/// The sampling domain of photon paths (see [`crate::sampling::stream`]).
pub const PHOTON_DOMAIN: u64 = 0x7068_6f74;

/// Surfaces one photon may pass through (void, transfers, antimatter) between bounces.
const MAX_PASSES: usize = 256;
/// Alternate-material redirections at one hit.
const MAX_ALTERNATES: usize = 8;

/// Where a photon lands: position, the surface normal on the side it arrived from, its flux
/// relative to one emission (the mean over emissions of the first deposit is the scene's
/// total flux), the emitting source and whether the path was caustic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deposit {
    pub slot: Slot,
    pub pos: DVec3,
    pub normal: DVec3,
    pub flux: Rgb,
    pub source: u16,
    pub caustic: bool,
    /// The top-level primitive's modifier name index is not needed; the top-level material
    /// reference decides the -ae/-ai filters.
    pub material: MaterialRef,
}

/// What limits a photon's first flight: a local glow's radius, and the port it was emitted
/// through (see [`super::emission::Emitted`]).
#[derive(Clone, Copy, Debug)]
struct FirstFlight {
    /// Distance left before the flight ends (infinite: no limit).
    max_dist: f64,
    port: Option<crate::scene::ObjIndex>,
}

impl FirstFlight {
    /// After the first scattering event.
    const DONE: FirstFlight = FirstFlight {
        max_dist: f64::INFINITY,
        port: None,
    };

    /// Whether scattering from `incoming` to `outgoing` at `hit` is the photon passing
    /// straight through its own port (the port's material acts on it, but the renderer
    /// sees light through a window as direct, so it is no bounce and no caustic).
    fn crosses_port(&self, hit: &crate::geom::Hit, incoming: DVec3, outgoing: DVec3) -> bool {
        let Some(port) = self.port else {
            return false;
        };
        let own = hit.scene == 0 && hit.mesh.is_none() && hit.chain.as_slice() == [port];
        own && incoming.dot(outgoing) > 1.0 - 1e-9
    }
}

/// What ended a path (for statistics and the runaway warning).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathEnd {
    Absorbed,
    Escaped,
    TooFar,
    Runaway,
}

/// The fixed inputs of path tracing.
pub struct PathTracer<'w> {
    pub world: &'w World,
    pub seed: u64,
    pub shade: ShadeParams,
    /// `-lr`/`-apm`: most scattering events before a photon is a runaway (0: no limit).
    pub max_bounces: u64,
    /// `-ld`: most distance a photon travels (0: no limit).
    pub max_distance: f64,
    /// Which slots want photons: first hits (direct), global, caustic, volume.
    pub wants: [bool; super::SLOTS],
    /// Participating media (global medium, mists); `None` when the scene has none.
    pub volume: Option<super::volume::VolumeTracing>,
    /// Virtual receivers (`-aps`): antimatter that stores photons entering it.
    pub receivers: super::receiver::Receivers,
    /// Every emitting partition and how photons leave it.
    emission: EmissionPlan,
    offset: f64,
}

impl<'w> PathTracer<'w> {
    /// A tracer over the world's light sources, each chosen in proportion to its mean flux.
    /// `None` when no source emits anything.
    pub fn new(world: &'w World, seed: u64, shade: ShadeParams) -> Option<PathTracer<'w>> {
        PathTracer::with_ports(world, seed, shade, Vec::new())
    }

    /// As [`PathTracer::new`], distant sources emitting through `ports` when there are any
    /// (RADIANCE's default `-ds` and `-dp`).
    pub fn with_ports(
        world: &'w World,
        seed: u64,
        shade: ShadeParams,
        ports: Vec<Port>,
    ) -> Option<PathTracer<'w>> {
        let plan = EmissionPlan::build(world, &ports, &EmissionParams::default(), seed).ok()?;
        Some(PathTracer::with_plan(world, seed, shade, plan))
    }

    /// A tracer emitting as `plan` says.
    pub fn with_plan(
        world: &'w World,
        seed: u64,
        shade: ShadeParams,
        plan: EmissionPlan,
    ) -> PathTracer<'w> {
        let bounds = world.geometry.bounds();
        let diag = (bounds.max - bounds.min).length();
        let offset = if diag.is_finite() && diag > 0.0 {
            diag * 1e-9
        } else {
            1e-9
        };
        PathTracer {
            world,
            seed,
            shade,
            max_bounces: 0,
            max_distance: 0.0,
            wants: [true; super::SLOTS],
            volume: None,
            receivers: Default::default(),
            emission: plan,
            offset,
        }
    }

    /// Total flux of all sources (watts per channel).
    pub fn total_flux(&self) -> Rgb {
        self.emission.total_flux()
    }

    /// The emission plan (partitions, emitters).
    pub fn emission(&self) -> &EmissionPlan {
        &self.emission
    }

    /// Traces path `index`, handing each deposit to `deposit`.
    pub fn trace(&self, index: u64, deposit: &mut impl FnMut(Deposit)) -> PathEnd {
        let mut rng = stream(self.seed, PHOTON_DOMAIN, index);
        // Made at the path's first patterned emission or hit.
        let mut modifiers = None;
        let e = self
            .emission
            .emit(self.world, index, &mut rng, &mut modifiers);
        let mut flux = e.flux;
        if flux.avg() <= 0.0 {
            return PathEnd::Absorbed;
        }
        let mut ray = Ray::new(e.origin + e.dir * self.offset, e.dir);
        let source = u16::try_from(e.source).unwrap_or(u16::MAX);
        let first = FirstFlight {
            max_dist: e.max_dist,
            port: e.port,
        };
        self.follow(
            &mut ray,
            &mut flux,
            source,
            first,
            &mut rng,
            &mut modifiers,
            deposit,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn follow(
        &self,
        ray: &mut Ray,
        flux: &mut Rgb,
        source: u16,
        mut first: FirstFlight,
        rng: &mut SampleRng,
        modifiers: &mut Option<crate::modifier::ModifierEval<'w>>,
        deposit: &mut impl FnMut(Deposit),
    ) -> PathEnd {
        let mut bounces = 0u64;
        let mut caustic = false;
        let mut travelled = 0.0;
        let mut medium: Option<Rgb> = None;
        let mut clip = ClipSet::default();
        // The participating medium the photon is in (`volume.rs`).
        let mut in_medium = self.volume.as_ref().map(|v| v.start(self.world, ray));
        let geometry = &self.world.geometry;
        'bounce: loop {
            for _ in 0..MAX_PASSES {
                let reach = first.max_dist;
                let hit = if clip.0.is_empty() {
                    geometry.intersect(ray, reach)
                } else {
                    let c = &clip;
                    geometry.intersect_filtered(ray, reach, &|h| !is_clipped(h, c))
                };
                if let Some(m) = in_medium.as_ref() {
                    let surface = hit.as_ref().map_or(reach, |h| h.t);
                    let bounds = self.world.geometry.bounds();
                    match volume::fly(m, ray, surface, &bounds, flux, rng) {
                        Flight::Through => {}
                        Flight::Leaked => return PathEnd::Escaped,
                        Flight::Interacts { pos, dist } => {
                            travelled += dist;
                            if self.max_distance > 0.0 && travelled > self.max_distance {
                                return PathEnd::TooFar;
                            }
                            if volume::stores(m, bounces) && self.wants[Slot::Volume as usize] {
                                deposit(Deposit {
                                    slot: Slot::Volume,
                                    pos,
                                    normal: ray.dir,
                                    flux: *flux,
                                    source,
                                    caustic: false,
                                    material: MaterialRef::Void,
                                });
                            }
                            let Interaction::Scattered(dir) =
                                volume::interact(m, ray.dir, flux, rng)
                            else {
                                return PathEnd::Absorbed;
                            };
                            caustic = false;
                            first = FirstFlight::DONE;
                            bounces += 1;
                            if self.max_bounces > 0 && bounces > self.max_bounces {
                                return PathEnd::Runaway;
                            }
                            *ray = Ray::new(pos, dir);
                            continue 'bounce;
                        }
                    }
                }
                // Borrowed, not moved: a `Hit` is large and moving it out is a copy per ray.
                let Some(hit) = hit.as_ref() else {
                    return PathEnd::Escaped;
                };
                first.max_dist -= hit.t;
                travelled += hit.t;
                if self.max_distance > 0.0 && travelled > self.max_distance {
                    return PathEnd::TooFar;
                }
                if let Some(ext) = medium {
                    *flux *= ext.map(|k| (-k * hit.t).exp());
                }
                let mut frame = shading_frame(hit, ray.dir);
                let mut entry = self.world.material(hit.material);
                if !self.world.is_plain(hit.material) {
                    // Patterns and textures change the frame; a mixture's value is the
                    // probability of its foreground (RADIANCE's photon map chooses so too).
                    let ev = modifiers.get_or_insert_with(|| self.world.evaluator());
                    let b = self
                        .world
                        .resolve_hit_one(hit, &frame, travelled, rng.gen(), ev);
                    frame = b.frame;
                    entry = b.entry;
                }
                let mut outcome = PhotonOutcome::Transfer;
                let mut store = false;
                for _ in 0..MAX_ALTERNATES {
                    let Some(e) = entry else {
                        outcome = PhotonOutcome::Transfer;
                        break;
                    };
                    if let Material::Antimatter(a) = e.material {
                        match a.hit(&frame, &clip, false) {
                            ClipAction::Continue(set) => {
                                // A virtual receiver stores what enters it (receiver.rs).
                                store = self.receivers.receives(&e, frame.front());
                                clip = set;
                                outcome = PhotonOutcome::Transfer;
                                break;
                            }
                            ClipAction::ShadeWith(i) => {
                                entry = self.world.material_in(e.table, i);
                                continue;
                            }
                        }
                    }
                    if let (Material::Mist(mist), Some(m), Some(v)) =
                        (e.material, in_medium.as_mut(), self.volume.as_ref())
                    {
                        let patterned = crate::render::medium::patterned_mist(
                            self.world, mist, hit, ray.dir, travelled,
                        );
                        let mist = patterned.as_ref().unwrap_or(mist);
                        m.cross_mist(mist, &[], frame.front(), &v.global);
                    }
                    let s = e.material.scatter_photon(&frame, &self.shade, rng);
                    match s.outcome {
                        PhotonOutcome::Alternate(i) => {
                            entry = self.world.material_in(e.table, i);
                            outcome = PhotonOutcome::Transfer;
                        }
                        o => {
                            store = s.store;
                            outcome = o;
                            break;
                        }
                    }
                }
                if store {
                    let normal = if hit.front { hit.normal } else { -hit.normal };
                    let slot = if bounces == 0 {
                        Some(Slot::Direct)
                    } else if caustic && self.wants[Slot::Caustic as usize] {
                        Some(Slot::Caustic)
                    } else {
                        None
                    };
                    let mut d = Deposit {
                        slot: Slot::Global,
                        pos: hit.point,
                        normal,
                        flux: *flux,
                        source,
                        caustic,
                        material: hit.material,
                    };
                    if let Some(slot) = slot {
                        if self.wants[slot as usize] {
                            d.slot = slot;
                            deposit(d);
                        }
                    }
                    // Global photons are indirect; caustic ones go to the caustic map when
                    // there is one (RADIANCE's rule, so the two are not counted twice).
                    if bounces > 0 && self.wants[Slot::Global as usize] && slot.is_none() {
                        d.slot = Slot::Global;
                        deposit(d);
                    }
                }
                match outcome {
                    PhotonOutcome::Absorbed => return PathEnd::Absorbed,
                    PhotonOutcome::Transfer | PhotonOutcome::Alternate(_) => {
                        *ray = hit.spawn_ray(ray.dir);
                    }
                    PhotonOutcome::Scattered {
                        dir,
                        flux: f,
                        path,
                        medium: m,
                    } => {
                        *flux *= f;
                        if flux.avg() <= 0.0 {
                            return PathEnd::Absorbed;
                        }
                        if first.crosses_port(hit, ray.dir, dir) {
                            // Straight through the port (a glass window): still emission.
                            first = FirstFlight::DONE;
                            *ray = hit.spawn_ray(dir);
                            continue 'bounce;
                        }
                        first = FirstFlight::DONE;
                        caustic = path.is_caustic();
                        if let (Some(ms), Some(v)) = (in_medium.as_mut(), self.volume.as_ref()) {
                            *ms = ms.after_surface(m, &v.global);
                        }
                        match m {
                            Medium::Inherit => {}
                            Medium::Global => medium = None,
                            Medium::Absorbing(ext) => medium = Some(ext),
                        }
                        bounces += 1;
                        if self.max_bounces > 0 && bounces > self.max_bounces {
                            return PathEnd::Runaway;
                        }
                        *ray = hit.spawn_ray(dir);
                        continue 'bounce;
                    }
                }
            }
            // Too many pass-throughs without a bounce: a degenerate stack of surfaces.
            return PathEnd::Absorbed;
        }
    }
}
