//! One photon path: emission from a light source chosen by flux, then hits, scattering by
//! the hit material's forward sampling, and deposits, until the photon is absorbed, leaves
//! the scene, travels farther than `-ld`, or exceeds the bounce limit (a runaway photon).
//!
//! A path is a pure function of `(seed, index)`: its random numbers come from its own
//! stream, so any split of paths over threads gives the same photons.

use super::port::Port;
use super::Slot;
use crate::accel::Aabb;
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
    /// Which slots want photons: first hits (direct), global, caustic.
    pub wants: [bool; 3],
    /// Emitters with their flux and cumulative mean flux (the selection CDF).
    emitters: Vec<(Emitter, Rgb, f64)>,
    ports: Vec<Port>,
    total_flux: Rgb,
    bounds: Aabb,
    offset: f64,
}

/// What emits a photon: a light source, or a distant source through a port side.
#[derive(Clone, Copy, Debug)]
enum Emitter {
    Source(usize),
    Port {
        source: usize,
        port: usize,
        mean_cos: f64,
    },
}

impl<'w> PathTracer<'w> {
    /// A tracer over the world's light sources, each chosen in proportion to its mean flux.
    /// `None` when no source emits anything.
    pub fn new(world: &'w World, seed: u64, shade: ShadeParams) -> Option<PathTracer<'w>> {
        PathTracer::with_ports(world, seed, shade, Vec::new())
    }

    /// As [`PathTracer::new`], distant sources emitting through `ports` when there are any.
    pub fn with_ports(
        world: &'w World,
        seed: u64,
        shade: ShadeParams,
        ports: Vec<Port>,
    ) -> Option<PathTracer<'w>> {
        let bounds = world.geometry.bounds();
        let mut total = Rgb::BLACK;
        let mut cdf = Vec::new();
        let mut acc = 0.0;
        let mut add = |e: Emitter, f: Rgb| {
            if f.avg() > 0.0 && f.avg().is_finite() {
                total += f;
                acc += f.avg();
                cdf.push((e, f, acc));
            }
        };
        for (i, s) in world.sources.iter().enumerate() {
            if s.is_distant() && !ports.is_empty() {
                for (j, p) in ports.iter().enumerate() {
                    let (f, mean_cos) = p.flux(s);
                    let e = Emitter::Port {
                        source: i,
                        port: j,
                        mean_cos,
                    };
                    add(e, f);
                }
            } else {
                add(Emitter::Source(i), s.flux(&bounds));
            }
        }
        if cdf.is_empty() {
            return None;
        }
        let diag = (bounds.max - bounds.min).length();
        let offset = if diag.is_finite() && diag > 0.0 {
            diag * 1e-9
        } else {
            1e-9
        };
        Some(PathTracer {
            world,
            seed,
            shade,
            max_bounces: 0,
            max_distance: 0.0,
            wants: [true; 3],
            emitters: cdf,
            ports,
            total_flux: total,
            bounds,
            offset,
        })
    }

    /// Total flux of all sources (watts per channel).
    pub fn total_flux(&self) -> Rgb {
        self.total_flux
    }

    /// Traces path `index`, handing each deposit to `deposit`.
    pub fn trace(&self, index: u64, deposit: &mut impl FnMut(Deposit)) -> PathEnd {
        let mut rng = stream(self.seed, PHOTON_DOMAIN, index);
        let x = rng.gen::<f64>() * self.emitters.last().map_or(0.0, |e| e.2);
        let k = self.emitters.partition_point(|e| e.2 <= x);
        let (emitter, e_flux, _) = self.emitters[k.min(self.emitters.len() - 1)];
        let u: [f64; 4] = [rng.gen(), rng.gen(), rng.gen(), rng.gen()];
        let (si, origin, dir, mut flux) = match emitter {
            Emitter::Source(i) => {
                let em = self.world.sources[i].sample_emission(u, &self.bounds);
                (i, em.origin, em.dir, em.flux)
            }
            Emitter::Port {
                source,
                port,
                mean_cos,
            } => {
                let p = &self.ports[port];
                let (o, d, w) = p.sample(&self.world.sources[source], mean_cos, u);
                (source, o + p.normal * self.offset, d, e_flux * w)
            }
        };
        // Relative to one emission: choosing this emitter had probability its flux / total.
        flux *= self.total_flux.avg() / e_flux.avg();
        if self.world.source_is_patterned(si) {
            // A luminaire's distribution or a sky's brightness modulates the emission.
            let mut ev = self.world.evaluator();
            flux *= self.world.emission_pattern(si, origin, dir, &mut ev);
        }
        let mut ray = Ray::new(origin + dir * self.offset, dir);
        let source = u16::try_from(si).unwrap_or(u16::MAX);
        self.follow(&mut ray, &mut flux, source, &mut rng, deposit)
    }

    fn follow(
        &self,
        ray: &mut Ray,
        flux: &mut Rgb,
        source: u16,
        rng: &mut SampleRng,
        deposit: &mut impl FnMut(Deposit),
    ) -> PathEnd {
        let mut bounces = 0u64;
        let mut caustic = false;
        let mut travelled = 0.0;
        let mut medium: Option<Rgb> = None;
        let mut clip = ClipSet::default();
        // Made at the path's first patterned hit.
        let mut modifiers = None;
        let geometry = &self.world.geometry;
        'bounce: loop {
            for _ in 0..MAX_PASSES {
                let hit = if clip.0.is_empty() {
                    geometry.intersect(ray, f64::INFINITY)
                } else {
                    let c = &clip;
                    geometry.intersect_filtered(ray, f64::INFINITY, &|h| !is_clipped(h, c))
                };
                let Some(hit) = hit else {
                    return PathEnd::Escaped;
                };
                travelled += hit.t;
                if self.max_distance > 0.0 && travelled > self.max_distance {
                    return PathEnd::TooFar;
                }
                if let Some(ext) = medium {
                    *flux *= ext.map(|k| (-k * hit.t).exp());
                }
                let mut frame = shading_frame(&hit, ray.dir);
                let mut entry = self.world.material(hit.material);
                if !self.world.is_plain(hit.material) {
                    // Patterns and textures change the frame; a mixture's value is the
                    // probability of its foreground (RADIANCE's photon map chooses so too).
                    let ev = modifiers.get_or_insert_with(|| self.world.evaluator());
                    let b = self
                        .world
                        .resolve_hit_one(&hit, &frame, travelled, rng.gen(), ev);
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
                        caustic = path.is_caustic();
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
