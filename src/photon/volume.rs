//! Photons in participating media (RADIANCE's `photonParticipate`): inside the global medium
//! (`mkpmap -me -ma -mg`) or a `mist`, a photon flies a free path drawn from the mean
//! extinction, `d = -ln(u) / mean(sigma_t)`. If that ends before the next surface, the photon
//! interacts there: it is stored as a volume photon (position, *incident* direction, flux)
//! when the albedo is not zero and the photon has scattered before (at a surface or in the
//! medium: RADIANCE's `rlvl > 0`; the first interaction of a photon straight from its
//! source is the single scattering the renderer computes from the sources, so storing it
//! would count it twice), survives Russian roulette with the mean albedo, takes the albedo's colour normalised to
//! mean one, and leaves in a direction drawn from the Henyey-Greenstein phase function.
//! Along every flight its colour is tinted by `exp(-sigma_t d)` normalised to mean one (the
//! free-path sampling accounts for the magnitude), so flux is conserved on average.
//!
//! The medium itself is the renderer's [`MediumState`] (mist crossings change it the same
//! way); a photon emitted inside mists starts in them ([`VolumeTracing::start`] looks along
//! the emission ray for mist boundaries met from behind first). Interactions beyond the
//! scene's bounds count as leaving the scene, as in RADIANCE.

use crate::accel::Aabb;
use crate::geom::Ray;
use crate::material::{tangent_basis, Material, Rgb, FTINY};
use crate::render::medium::MediumState;
use crate::render::params::MediumParams;
use crate::world::{shading_frame, World};
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

/// Most surfaces looked through for the mists around an emission point.
const MAX_START_PASSES: usize = 64;

/// Volume photon tracing for a scene: the global medium, and whether there are mists.
#[derive(Clone, Debug)]
pub struct VolumeTracing {
    pub global: MediumParams,
    has_mist: bool,
}

/// What a flight through a medium ends in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Flight {
    /// It reaches the surface (or leaves the scene) without interacting.
    Through,
    /// It interacts at `pos`, after `dist`.
    Interacts { pos: DVec3, dist: f64 },
    /// It would interact outside the scene: it has left.
    Leaked,
}

/// What an interaction does to the photon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interaction {
    Absorbed,
    Scattered(DVec3),
}

impl VolumeTracing {
    /// `None` when the scene has neither a global medium nor any mist: nothing to do.
    pub fn new(world: &World, global: &MediumParams) -> Option<VolumeTracing> {
        let has_mist = world_has_mist(world);
        let clear = MediumState::global(global).is_clear();
        (has_mist || !clear).then(|| VolumeTracing {
            global: global.clone(),
            has_mist,
        })
    }

    /// The medium at the start of `ray` (an emission): the global one plus every mist whose
    /// boundary the ray meets from behind before meeting it from the front.
    pub fn start(&self, world: &World, ray: &Ray) -> MediumState {
        let mut m = MediumState::global(&self.global);
        if !self.has_mist {
            return m;
        }
        let mut seen: Vec<(crate::world::TableId, crate::scene::ObjIndex)> = Vec::new();
        let mut r = *ray;
        for _ in 0..MAX_START_PASSES {
            let Some(hit) = world.geometry.intersect(&r, f64::INFINITY) else {
                break;
            };
            if let Some(e) = world.material(hit.material) {
                if let Material::Mist(mist) = e.material {
                    let key = (e.table, e.index);
                    if !seen.contains(&key) {
                        seen.push(key);
                        let front = shading_frame(&hit, r.dir).front();
                        if !front {
                            let patterned = crate::render::medium::patterned_mist(
                                world, mist, &hit, r.dir, hit.t,
                            );
                            m.cross_mist(mist_or(&patterned, mist), &[], true, &self.global);
                        }
                    }
                }
            }
            r = hit.spawn_ray(r.dir);
        }
        m
    }
}

fn mist_or<'a>(
    patterned: &'a Option<crate::material::Mist>,
    mist: &'a crate::material::Mist,
) -> &'a crate::material::Mist {
    patterned.as_ref().unwrap_or(mist)
}

/// Whether any compiled material of the top scene is a mist.
pub fn world_has_mist(world: &World) -> bool {
    (0..world.scene.len()).any(|i| {
        world
            .material_in(crate::world::TableId::Scene(0), i as crate::scene::ObjIndex)
            .is_some_and(|e| matches!(e.material, Material::Mist(_)))
    })
}

/// Flies a photon along `ray` toward a surface at `surface` (infinite when none) through
/// `medium`, tinting `flux` by the extinction over the distance flown.
pub fn fly<R: Rng + ?Sized>(
    medium: &MediumState,
    ray: &Ray,
    surface: f64,
    bounds: &Aabb,
    flux: &mut Rgb,
    rng: &mut R,
) -> Flight {
    let mean = medium.extinction.avg();
    if mean <= FTINY {
        return Flight::Through;
    }
    let u: f64 = rng.gen();
    let dist = -(1.0 - u).ln() / mean;
    if dist >= surface {
        if surface.is_finite() {
            tint(flux, medium, surface);
        }
        return Flight::Through;
    }
    let pos = ray.origin + ray.dir * dist;
    if !surface.is_finite() && !inside(bounds, pos) {
        return Flight::Leaked;
    }
    tint(flux, medium, dist);
    Flight::Interacts { pos, dist }
}

/// Russian roulette on the albedo and a new direction from the phase function; `flux`
/// takes the albedo's colour (normalised to mean one).
pub fn interact<R: Rng + ?Sized>(
    medium: &MediumState,
    dir: DVec3,
    flux: &mut Rgb,
    rng: &mut R,
) -> Interaction {
    let albedo = medium.albedo.avg();
    if albedo <= FTINY || rng.gen::<f64>() >= albedo {
        return Interaction::Absorbed;
    }
    *flux = *flux * medium.albedo / albedo;
    Interaction::Scattered(sample_henyey_greenstein(
        medium.eccentricity,
        dir,
        rng.gen(),
        rng.gen(),
    ))
}

/// Whether an interaction stores a photon: in a scattering medium, after at least one
/// earlier scattering event (`bounces`, surface or volume) of the photon's path.
pub fn stores(medium: &MediumState, bounces: u64) -> bool {
    bounces > 0 && medium.albedo.avg() > FTINY
}

/// A direction scattered from `dir` with the Henyey-Greenstein distribution of
/// eccentricity `g`, from two uniform numbers.
pub fn sample_henyey_greenstein(g: f64, dir: DVec3, u1: f64, u2: f64) -> DVec3 {
    let cos = if g.abs() <= FTINY {
        2.0 * u1 - 1.0
    } else {
        let s = (1.0 - g * g) / (1.0 + g * (2.0 * u1 - 1.0));
        ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
    };
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    let (u, v) = tangent_basis(dir);
    (u * (sin * phi.cos()) + v * (sin * phi.sin()) + dir * cos).normalize()
}

fn tint(flux: &mut Rgb, medium: &MediumState, dist: f64) {
    let t = medium.extinction.map(|k| (-k * dist).exp());
    let mean = t.avg();
    if mean > 0.0 && mean.is_finite() {
        *flux = *flux * t / mean;
    }
}

fn inside(b: &Aabb, p: DVec3) -> bool {
    p.cmpge(b.min).all() && p.cmple(b.max).all()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::medium::henyey_greenstein;
    use crate::sampling::stream;

    fn medium(ext: f64, albedo: f64, g: f64) -> MediumState {
        MediumState::global(&MediumParams {
            extinction: [ext; 3],
            albedo: [albedo; 3],
            eccentricity: g,
            sampling_distance: 0.0,
        })
    }

    #[test]
    fn hg_sampling_has_the_mean_cosine_g() {
        // E[cos] of HG is g; 200000 samples: standard error below 0.002, tolerance 0.01.
        let mut rng = stream(1, 2, 3);
        for g in [0.0, 0.3, 0.7, -0.4] {
            let n = 200_000;
            let mean: f64 = (0..n)
                .map(|_| sample_henyey_greenstein(g, DVec3::Z, rng.gen(), rng.gen()).z)
                .sum::<f64>()
                / n as f64;
            assert!((mean - g).abs() < 0.01, "g {g}: mean cosine {mean}");
        }
        // And its density is the phase function: the share of samples with cos > 0.9.
        let g = 0.5;
        let n = 200_000;
        let share = (0..n)
            .filter(|_| sample_henyey_greenstein(g, DVec3::X, rng.gen(), rng.gen()).x > 0.9)
            .count() as f64
            / n as f64;
        let steps = 10_000;
        let expect: f64 = (0..steps)
            .map(|k| {
                let c = 0.9 + (k as f64 + 0.5) * 0.1 / steps as f64;
                henyey_greenstein(g, c) / 2.0 * 0.1 / steps as f64
            })
            .sum();
        assert!((share - expect).abs() < 0.005, "{share} vs {expect}");
    }

    #[test]
    fn free_paths_are_exponential() {
        // Mean free path 1/sigma = 2; 100000 flights: standard error 0.006, tolerance 0.03.
        let m = medium(0.5, 1.0, 0.0);
        let b = Aabb {
            min: DVec3::splat(-1e9),
            max: DVec3::splat(1e9),
        };
        let ray = Ray::new(DVec3::ZERO, DVec3::X);
        let mut rng = stream(4, 5, 6);
        let n = 100_000;
        let mut sum = 0.0;
        let mut through = 0;
        for _ in 0..n {
            let mut f = Rgb::WHITE;
            match fly(&m, &ray, f64::INFINITY, &b, &mut f, &mut rng) {
                Flight::Interacts { dist, .. } => sum += dist,
                _ => unreachable!("an infinite medium always interacts"),
            }
            let mut f = Rgb::WHITE;
            if fly(&m, &ray, 2.0, &b, &mut f, &mut rng) == Flight::Through {
                through += 1;
            }
        }
        assert!((sum / n as f64 - 2.0).abs() < 0.03);
        // P(no interaction over 2) = exp(-1); binomial standard error 0.0015.
        assert!((through as f64 / n as f64 - (-1.0f64).exp()).abs() < 0.007);
    }

    #[test]
    fn energy_balance_in_an_unbounded_medium() {
        // A photon in an unbounded medium of albedo a interacts 1/(1-a) times on average and
        // every interaction but the first stores its (unit-mean) flux, so stored flux per
        // emitted photon is 1/(1-a) - 1 = a/(1-a). 50000 walks: the count's standard
        // deviation per walk is below sqrt(a)/(1-a), so the standard error is below 0.01 for
        // a = 0.6; tolerance 0.04.
        for (albedo, g) in [(0.6, 0.0), (0.3, 0.8)] {
            let m = medium(1.0, albedo, g);
            let b = Aabb {
                min: DVec3::splat(-1e9),
                max: DVec3::splat(1e9),
            };
            let mut rng = stream(7, 8, 9);
            let n = 50_000;
            let mut stored = 0.0;
            for _ in 0..n {
                let mut ray = Ray::new(DVec3::ZERO, DVec3::Z);
                let mut flux = Rgb::WHITE;
                let mut bounces = 0;
                loop {
                    let Flight::Interacts { pos, .. } =
                        fly(&m, &ray, f64::INFINITY, &b, &mut flux, &mut rng)
                    else {
                        unreachable!("unbounded medium")
                    };
                    if stores(&m, bounces) {
                        stored += flux.avg();
                    }
                    match interact(&m, ray.dir, &mut flux, &mut rng) {
                        Interaction::Absorbed => break,
                        Interaction::Scattered(d) => ray = Ray::new(pos, d),
                    }
                    bounces += 1;
                }
            }
            let per = stored / n as f64;
            assert!(
                (per - albedo / (1.0 - albedo)).abs() < 0.04,
                "a {albedo}: {per}"
            );
        }
    }

    #[test]
    fn colour_follows_albedo_and_extinction_at_mean_one() {
        let mut m = medium(1.0, 0.5, 0.0);
        m.albedo = Rgb::new(0.2, 0.5, 0.8);
        m.extinction = Rgb::new(0.5, 1.0, 1.5);
        let mut rng = stream(1, 1, 1);
        let mut flux = Rgb::WHITE;
        loop {
            if let Interaction::Scattered(_) = interact(&m, DVec3::Z, &mut flux, &mut rng) {
                break;
            }
            flux = Rgb::WHITE;
        }
        assert!((flux.avg() - 1.0).abs() < 1e-12 && flux.r < flux.b);
        let mut f = Rgb::WHITE;
        tint(&mut f, &m, 1.0);
        assert!((f.avg() - 1.0).abs() < 1e-12 && f.r > f.b);
    }
}
