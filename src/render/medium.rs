//! Participating media in the renderer (RADIANCE's `rayparticipate`, `srcscatter` and
//! `m_mist`): the medium a ray travels in, and what it does to the light along one segment.
//!
//! * [`MediumState`]: extinction, albedo, Henyey-Greenstein eccentricity and the light
//!   sources that scatter into the ray, carried down the ray tree in `RayState`. It starts
//!   as the global medium (`-me -ma -mg`, no scattering sources: as in RADIANCE, only a
//!   `mist` naming a source makes that source scatter) and changes where the ray crosses a
//!   `mist` boundary ([`MediumState::cross_mist`]) or enters a dielectric
//!   ([`MediumState::after_surface`]).
//! * [`Tracer::participate`]: one segment of length `d` turns the radiance `L` arriving from
//!   its far end into `L exp(-sigma_t d) + albedo * av * (1 - exp(-sigma_t d))` (the `-av`
//!   ambient in-scattering) plus single scattering from the state's sources, sampled at
//!   stratified points every `-ms` (one per source when `-ms 0`, at most 16), each with a
//!   shadow ray and the HG phase function. A ray that leaves the scene travels an infinite
//!   distance: it is extinguished entirely and gathers no source scattering (RADIANCE's
//!   `FHUGE` length does the same).
//! * Shadow rays see only absorption, `exp(-sigma_t (1 - albedo) d)` (RADIANCE's choice:
//!   light scattered out of a shadow ray is assumed to be made up by light scattered in).
//!
//! * Shadow rays change medium at the mist boundaries they cross
//!   ([`Tracer::shadow_absorption`]).
//! * Relayed source names (`mirror>source`) name virtual sources (`-dr`), numbered after the
//!   real ones ([`Tracer::scattering_sources`]).
//! * With a volume photon map, [`Tracer::participate`] takes the photons' in-scattering in
//!   place of the `-av` term (`gather::volume`).
//!
//! * A mist's patterns scale its extinction where a ray crosses it ([`patterned_mist`]).
//!
//! Departure, documented in docs/media.md: the weight reduction RADIANCE applies to rays
//! spawned after a long extinction is not applied.

use super::trace::Tracer;
use crate::geom::{Hit, IndexChain, MaterialRef};
use crate::material::{Material, Medium, Mist, Rgb, FTINY, MAX_SCATTER_SOURCES};
use crate::sampling::SampleRng;
use crate::scene::PrimType;
use crate::world::World;
use glam::DVec3;
use rand::Rng;
use std::f64::consts::PI;

use super::params::MediumParams;

/// Most scattering samples along one segment, per source (RADIANCE's `MAXSSAMP`).
pub const MAX_SCATTER_SAMPLES: usize = 16;
/// Optical depth beyond which light is taken as fully extinguished (RADIANCE's cut-off).
const OPAQUE_DEPTH: f64 = 92.0;

/// The medium a ray travels in.
#[derive(Debug)]
pub struct MediumState {
    /// Extinction (absorption plus scattering) per unit length.
    pub extinction: Rgb,
    /// Scattering albedo (scattering over extinction).
    pub albedo: Rgb,
    /// Henyey-Greenstein eccentricity.
    pub eccentricity: f64,
    /// Indices into `World::sources` of the sources scattering into the ray.
    pub sources: Vec<usize>,
}

/// Cloned into every ray spawned; the source list is almost always empty, which
/// `Vec::clone` would still take its general path for.
impl Clone for MediumState {
    fn clone(&self) -> MediumState {
        MediumState {
            extinction: self.extinction,
            albedo: self.albedo,
            eccentricity: self.eccentricity,
            sources: if self.sources.is_empty() {
                Vec::new()
            } else {
                self.sources.clone()
            },
        }
    }
}

/// Compared for every ray that is shaded; the source lists are almost always empty, which
/// the derived comparison would still hand to `memcmp`.
impl PartialEq for MediumState {
    fn eq(&self, other: &MediumState) -> bool {
        self.extinction == other.extinction
            && self.albedo == other.albedo
            && self.eccentricity == other.eccentricity
            && self.sources.len() == other.sources.len()
            && (self.sources.is_empty() || self.sources == other.sources)
    }
}

impl MediumState {
    /// The global medium of `-me -ma -mg`.
    pub fn global(p: &MediumParams) -> MediumState {
        MediumState {
            extinction: Rgb::new(p.extinction[0], p.extinction[1], p.extinction[2]),
            albedo: Rgb::new(p.albedo[0], p.albedo[1], p.albedo[2]),
            eccentricity: p.eccentricity,
            sources: Vec::new(),
        }
    }

    /// A clear medium (no extinction), keeping the global eccentricity.
    pub fn clear(p: &MediumParams) -> MediumState {
        MediumState {
            extinction: Rgb::BLACK,
            albedo: Rgb::BLACK,
            ..MediumState::global(p)
        }
    }

    /// No medium at all (RADIANCE skips participation below `1/FHUGE`).
    pub fn is_clear(&self) -> bool {
        self.extinction.avg() <= 1e-10
    }

    /// Transmittance over `d` (infinite `d` gives black unless the medium is clear).
    pub fn transmittance(&self, d: f64) -> Rgb {
        optical(self.extinction, d)
    }

    /// What a shadow ray keeps over `d`: absorption only.
    pub fn shadow_transmittance(&self, d: f64) -> Rgb {
        let absorb = Rgb::new(
            self.extinction.r * (1.0 - self.albedo.r),
            self.extinction.g * (1.0 - self.albedo.g),
            self.extinction.b * (1.0 - self.albedo.b),
        );
        optical(absorb, d)
    }

    /// The medium beyond a mist boundary crossed `entering` (at its front) or leaving it.
    /// `sources` are the mist's sources resolved in the world. Returns the medium of the
    /// segment just travelled when it turns out the ray started inside this mist (it leaves
    /// a mist whose sources it did not have: RADIANCE then fixes the old segment), so the
    /// caller can apply that instead.
    pub fn cross_mist(
        &mut self,
        mist: &Mist,
        sources: &[usize],
        entering: bool,
        global: &MediumParams,
    ) -> Option<MediumState> {
        if entering {
            self.enter(mist, sources);
            return None;
        }
        let before = self.sources.len();
        self.sources.retain(|s| !sources.contains(s));
        let mut fixed = None;
        if !sources.is_empty() && before - self.sources.len() < sources.len() {
            let mut old = self.clone();
            old.sources = self.sources.clone();
            // The segment was inside: the sources it lacked and the mist's medium apply.
            old.enter(mist, sources);
            fixed = Some(old);
        }
        let g = MediumState::global(global);
        // Started inside: the mist's extinction was never added, so nothing comes off.
        let off = if fixed.is_some() {
            Rgb::BLACK
        } else {
            mist.extinction
        };
        self.extinction = Rgb::new(
            (self.extinction.r - off.r).max(g.extinction.r),
            (self.extinction.g - off.g).max(g.extinction.g),
            (self.extinction.b - off.b).max(g.extinction.b),
        );
        if mist.albedo.is_some() {
            self.albedo = g.albedo;
        }
        if mist.eccentricity.is_some() {
            self.eccentricity = g.eccentricity;
        }
        fixed
    }

    fn enter(&mut self, mist: &Mist, sources: &[usize]) {
        self.extinction += mist.extinction;
        if let Some(a) = mist.albedo {
            self.albedo = a;
        }
        if let Some(g) = mist.eccentricity {
            self.eccentricity = g;
        }
        for &s in sources {
            if !self.sources.contains(&s) && self.sources.len() < MAX_SCATTER_SOURCES {
                self.sources.push(s);
            }
        }
    }

    /// The medium of a ray a material spawned with `medium`: a dielectric's interior absorbs
    /// (the material applies that absorption itself, so the participating medium is clear
    /// there, albedo zero), its exterior is the global medium again; sources stay.
    pub fn after_surface(&self, medium: Medium, global: &MediumParams) -> MediumState {
        match medium {
            Medium::Inherit => self.clone(),
            Medium::Absorbing(_) => MediumState {
                extinction: Rgb::BLACK,
                albedo: Rgb::BLACK,
                eccentricity: self.eccentricity,
                sources: self.sources.clone(),
            },
            Medium::Global => MediumState {
                sources: self.sources.clone(),
                ..MediumState::global(global)
            },
        }
    }
}

fn optical(k: Rgb, d: f64) -> Rgb {
    k.map(|k| {
        let tau = k * d;
        if k <= 0.0 || tau <= FTINY {
            1.0
        } else if tau > OPAQUE_DEPTH || tau.is_nan() {
            0.0
        } else {
            (-tau).exp()
        }
    })
}

/// The Henyey-Greenstein phase function times 4 pi (1 for isotropic scattering), for the
/// cosine between the propagation directions before and after scattering.
pub fn henyey_greenstein(g: f64, cos_theta: f64) -> f64 {
    if g.abs() <= FTINY {
        return 1.0;
    }
    let d = 1.0 + g * g - 2.0 * g * cos_theta;
    (1.0 - g * g) / (d * d.sqrt())
}

/// Samples along a segment of `length` at `-ms` spacing `ms` (RADIANCE's rule).
pub fn scatter_sample_count(length: f64, ms: f64) -> usize {
    if ms <= FTINY || !length.is_finite() {
        return 1;
    }
    let n = (length / ms + 0.5).floor();
    if n < 1.0 {
        1
    } else {
        (n as usize).min(MAX_SCATTER_SAMPLES)
    }
}

/// The world's sources a mist names (the last source of each name; unknown names and
/// relayed names are skipped: [`Tracer::scattering_sources`] adds those).
pub fn mist_sources(world: &World, mist: &Mist) -> Vec<usize> {
    let mut out = Vec::new();
    for name in &mist.sources {
        if let Some(i) = world.sources.iter().rposition(|s| &s.name == name) {
            if !out.contains(&i) {
                out.push(i);
            }
        }
    }
    out
}

/// The mist a ray crossing its boundary at `hit` (along `dir`, `dist` from the eye) sees
/// when the mist has patterns: its extinction times their colour there (RADIANCE's `m_mist`
/// applies `raytexture` to the extinction; the pattern is meant to give the line integral of
/// extinction). `None`: no patterns, use the mist as it is.
pub fn patterned_mist(
    world: &World,
    mist: &Mist,
    hit: &Hit,
    dir: DVec3,
    dist: f64,
) -> Option<Mist> {
    if world.is_plain(hit.material) {
        return None;
    }
    let mut ev = world.evaluator();
    let rv = crate::modifier::ray_vars(hit, dir, dist);
    let b = world.modifiers.resolve_one(
        hit.material,
        &rv,
        hit.object_to_world.as_ref(),
        0.0,
        &mut ev,
    );
    Some(Mist {
        extinction: mist.extinction * b.pattern,
        ..mist.clone()
    })
}

/// Whether a relayed name (`mirror>source`, `m2>m1>source`: the relay nearest the lit
/// point first, as RADIANCE's `srcmatch` reads it) names the image reflecting `root` off
/// the relays `path` (mirror names, nearest the lit point first).
fn relay_name_matches(name: &str, path: &[&str], root: &str) -> bool {
    let mut parts: Vec<&str> = name.split(RELAY_DELIMITER).collect();
    let Some(source) = parts.pop() else {
        return false;
    };
    !parts.is_empty() && source == root && parts == path
}

/// The separator of relayed source names in a mist's list (RADIANCE's `RELAYDELIM`).
const RELAY_DELIMITER: char = '>';

/// How far from `origin` along `dir` the ray leaves `bounds` (0 when it misses them).
fn exit_distance(bounds: &crate::accel::Aabb, origin: DVec3, dir: DVec3) -> f64 {
    let mut far = f64::INFINITY;
    for a in 0..3 {
        let (o, d) = (origin[a], dir[a]);
        if d.abs() <= 1e-300 {
            if o < bounds.min[a] || o > bounds.max[a] {
                return 0.0;
            }
            continue;
        }
        let t = ((if d > 0.0 {
            bounds.max[a]
        } else {
            bounds.min[a]
        }) - o)
            / d;
        far = far.min(t);
    }
    if far.is_finite() {
        far.max(0.0)
    } else {
        0.0
    }
}

/// One straight stretch of a ray through one medium.
#[derive(Clone, Debug)]
pub(crate) struct Segment {
    pub origin: DVec3,
    pub dir: DVec3,
    /// Infinite for a ray leaving the scene.
    pub length: f64,
    pub medium: MediumState,
}

/// The absorption shadow rays of the direct calculation see: the medium of the surface
/// being shaded, set around the call (the direct calculation has no ray state).
pub(crate) struct ShadowMedium {
    previous: Option<MediumState>,
}

thread_local! {
    static SHADOW_MEDIUM: std::cell::RefCell<Option<MediumState>> =
        const { std::cell::RefCell::new(None) };
}

impl ShadowMedium {
    /// Shadow rays on this thread see `medium` until the guard is dropped.
    pub(crate) fn set(medium: &MediumState) -> ShadowMedium {
        let next = (!medium.is_clear()).then(|| medium.clone());
        ShadowMedium {
            previous: SHADOW_MEDIUM.with(|m| m.replace(next)),
        }
    }

    /// What a shadow ray of length `dist` keeps in the current medium (no boundaries).
    pub(crate) fn transmittance(dist: f64) -> Rgb {
        SHADOW_MEDIUM.with(|m| {
            m.borrow()
                .as_ref()
                .map_or(Rgb::WHITE, |m| m.shadow_transmittance(dist))
        })
    }

    /// The current medium (clear when none was set).
    fn current() -> Option<MediumState> {
        SHADOW_MEDIUM.with(|m| m.borrow().clone())
    }
}

impl Drop for ShadowMedium {
    fn drop(&mut self) {
        let previous = self.previous.take();
        SHADOW_MEDIUM.with(|m| *m.borrow_mut() = previous);
    }
}

/// Most mist boundaries a shadow ray is followed through.
const MAX_SHADOW_BOUNDARIES: usize = 64;

impl Tracer {
    /// What a shadow ray of the direct calculation from `origin` along `dir` over `dist`
    /// keeps through the media: absorption in the shading point's medium ([`ShadowMedium`]),
    /// changed at each mist boundary the ray crosses ([`Self::shadow_absorption`]).
    pub(crate) fn shadow_medium(&self, origin: DVec3, dir: DVec3, dist: f64) -> Rgb {
        if !self.has_mist {
            return ShadowMedium::transmittance(dist);
        }
        let start =
            ShadowMedium::current().unwrap_or_else(|| MediumState::clear(&self.params().medium));
        self.shadow_absorption(&start, origin, dir, dist)
    }

    /// Absorption along a shadow ray starting in `medium`: each stretch between mist
    /// boundaries loses `exp(-sigma_t (1 - albedo) d)` of the medium it is in, and a mist
    /// boundary changes the medium as it does for view rays (a ray leaving a mist it did not
    /// know it was in was inside it: that stretch takes the mist's medium). Without mists
    /// this is one stretch (RADIANCE applies the shadow ray's starting medium throughout
    /// instead; its `m_mist` changes the medium of shadow rays too, which this follows).
    pub(crate) fn shadow_absorption(
        &self,
        start: &MediumState,
        origin: DVec3,
        dir: DVec3,
        dist: f64,
    ) -> Rgb {
        if !self.has_mist {
            return start.shadow_transmittance(dist);
        }
        let mut medium = start.clone();
        let world = self.world();
        let mut out = Rgb::WHITE;
        let mut ray = crate::geom::Ray::new(origin, dir);
        let mut left = dist;
        for _ in 0..MAX_SHADOW_BOUNDARIES {
            let Some(h) = world.geometry.intersect(&ray, left) else {
                break;
            };
            if let Some(Material::Mist(mist)) = world.material(h.material).map(|e| e.material) {
                let patterned = patterned_mist(world, mist, &h, ray.dir, dist - left + h.t);
                let mist = patterned.as_ref().unwrap_or(mist);
                let front = crate::world::shading_frame(&h, ray.dir).front();
                let before = medium.clone();
                let fixed = self.cross_mist(&mut medium, mist, front);
                let travelled = fixed.as_ref().unwrap_or(&before);
                out *= travelled.shadow_transmittance(h.t);
                if out.max() <= FTINY {
                    return Rgb::BLACK;
                }
            } else {
                out *= medium.shadow_transmittance(h.t);
            }
            left -= h.t;
            if left <= 0.0 {
                return out;
            }
            ray = h.spawn_ray(ray.dir);
        }
        out * medium.shadow_transmittance(left.max(0.0))
    }

    /// Records a stretch of `ray` of `length` in `medium` (nothing when it is clear).
    pub(crate) fn push_segment(
        &self,
        segments: &mut Vec<Segment>,
        ray: &crate::geom::Ray,
        length: f64,
        medium: &MediumState,
    ) {
        if !medium.is_clear() {
            segments.push(Segment {
                origin: ray.origin,
                dir: ray.dir,
                length,
                medium: medium.clone(),
            });
        }
    }

    /// The value at a ray's origin, given the value `far` at the end of its segments.
    pub(crate) fn fold_segments(&self, far: Rgb, segments: &[Segment], rng: &mut SampleRng) -> Rgb {
        segments
            .iter()
            .rev()
            .fold(far, |v, seg| self.participate(v, seg, rng))
    }

    /// A ray crosses a mist boundary (front: entering). Returns the medium of the segment
    /// just travelled if it differs from what the ray thought (it started inside).
    pub(crate) fn cross_mist(
        &self,
        medium: &mut MediumState,
        mist: &Mist,
        entering: bool,
    ) -> Option<MediumState> {
        let sources = self.scattering_sources(mist);
        medium.cross_mist(mist, &sources, entering, &self.params().medium)
    }

    /// The sources a mist makes scatter: real ones by name ([`mist_sources`]) and, with
    /// `-dr`, virtual ones by relayed name (`mirror>source`), numbered after the real ones
    /// (`World::sources.len() + image`, as the direct calculation numbers them). The last
    /// image of a name is used, as for real sources.
    pub(crate) fn scattering_sources(&self, mist: &Mist) -> Vec<usize> {
        let world = self.world();
        let mut out = mist_sources(world, mist);
        let relays = self.relays();
        if relays.images.is_empty() {
            return out;
        }
        let real = world.sources.len();
        for name in mist.sources.iter().filter(|n| n.contains(RELAY_DELIMITER)) {
            let found = relays.images.iter().rposition(|v| {
                let path: Vec<&str> = v
                    .path
                    .iter()
                    .map(|&m| relays.mirrors.get(m).map_or("", |m| m.name.as_str()))
                    .collect();
                let root = world.sources.get(v.root).map_or("", |s| s.name.as_str());
                relay_name_matches(name, &path, root)
            });
            if let Some(k) = found {
                if !out.contains(&(real + k)) {
                    out.push(real + k);
                }
            }
        }
        out
    }

    /// The radiance `arriving` from the far end of `seg`, as seen from its origin.
    pub(crate) fn participate(&self, arriving: Rgb, seg: &Segment, rng: &mut SampleRng) -> Rgb {
        let m = &seg.medium;
        if m.is_clear() {
            return arriving;
        }
        let t = m.transmittance(seg.length);
        let mut v = arriving * t;
        if m.albedo.max() <= FTINY {
            return v;
        }
        match self.photon_maps().filter(|p| p.has_volume()) {
            // The photons replace the -av term (RADIANCE's rayparticipate does the same).
            // Their points reuse the source scattering's jitter (a copy of the generator,
            // as RADIANCE looks up at srcscatter's points), so loading a volume map leaves
            // every other random choice of the render as it was.
            Some(maps) => v += self.photon_scattering(seg, maps, &mut rng.clone()),
            None => {
                let av = self.params().ambient.value;
                v += m.albedo * Rgb::new(av[0], av[1], av[2]) * (Rgb::WHITE - t);
            }
        }
        v + self.source_scattering(seg, rng)
    }

    /// In-scattering into `seg` from the volume photons (`gather::volume`): the same
    /// stratified points as source scattering (`-ms`), each `T(t) albedo estimate d / n`.
    /// A segment leaving the scene is cut where it leaves the scene's bounds (no photon is
    /// stored beyond them).
    fn photon_scattering(
        &self,
        seg: &Segment,
        maps: &crate::gather::PhotonMaps,
        rng: &mut SampleRng,
    ) -> Rgb {
        let m = &seg.medium;
        let length = if seg.length.is_finite() {
            seg.length
        } else {
            exit_distance(&self.world().geometry.bounds(), seg.origin, seg.dir)
        };
        if length <= 0.0 {
            return Rgb::BLACK;
        }
        let n = scatter_sample_count(length, self.params().medium.sampling_distance);
        let mut out = Rgb::BLACK;
        for j in 0..n {
            let t = length * (j as f64 + rng.gen::<f64>()) / n as f64;
            let reach = m.transmittance(t);
            if reach.avg() <= FTINY {
                break;
            }
            let e = maps.volume_inscatter(seg.origin + seg.dir * t, seg.dir, m.eccentricity);
            out += Rgb::new(e[0], e[1], e[2]) * m.albedo * reach * (length / n as f64);
        }
        out
    }

    /// Single scattering into `seg` from its medium's sources.
    fn source_scattering(&self, seg: &Segment, rng: &mut SampleRng) -> Rgb {
        let m = &seg.medium;
        if m.sources.is_empty() || m.eccentricity >= 1.0 - FTINY || !seg.length.is_finite() {
            return Rgb::BLACK;
        }
        let n = scatter_sample_count(seg.length, self.params().medium.sampling_distance);
        let world = self.world();
        let jitter = self.params().direct.jitter;
        let mut out = Rgb::BLACK;
        let mut samples = Vec::new();
        for &si in &m.sources {
            let Some(src) = world.sources.get(si) else {
                out += self.relay_scattering(seg, si - world.sources.len(), n, rng);
                continue;
            };
            for j in 0..n {
                let t = seg.length * (j as f64 + rng.gen::<f64>()) / n as f64;
                let reach = m.transmittance(t);
                if reach.avg() <= FTINY {
                    break;
                }
                let point = seg.origin + seg.dir * t;
                samples.clear();
                // One sample over the whole source (`-ds 0`), as RADIANCE's `nopart`.
                src.samples(point, 0.0, jitter, rng, &mut samples);
                let Some(s) = samples.first() else { continue };
                let lit = self.shadow(&self.point_hit(point, s.dir), s, src);
                let lit = lit * self.shadow_absorption(m, point, s.dir, s.dist) * src.radiance();
                if lit.bright() <= FTINY {
                    continue;
                }
                let phase = henyey_greenstein(m.eccentricity, seg.dir.dot(s.dir));
                let scale = phase * s.omega * seg.length / (4.0 * PI * n as f64);
                out += lit * m.extinction * m.albedo * reach * scale;
            }
        }
        out
    }

    /// Single scattering into `seg` from virtual source `k` (a mist naming `mirror>source`),
    /// at `n` stratified points; every sample of the image counts (its partitions with
    /// `-ds`), each with its relays' reflectance and the shadow path off them.
    fn relay_scattering(&self, seg: &Segment, k: usize, n: usize, rng: &mut SampleRng) -> Rgb {
        let m = &seg.medium;
        let Some(v) = self.relays().images.get(k) else {
            return Rgb::BLACK;
        };
        let radiance = v.radiance() * v.coefficient;
        let mut out = Rgb::BLACK;
        let mut samples = Vec::new();
        for j in 0..n {
            let t = seg.length * (j as f64 + rng.gen::<f64>()) / n as f64;
            let reach = m.transmittance(t);
            if reach.avg() <= FTINY {
                break;
            }
            let point = seg.origin + seg.dir * t;
            samples.clear();
            self.relay_samples(k, point, rng, &mut samples);
            for s in &samples {
                let lit = self.relay_shadow(&self.point_hit(point, s.dir), s, k)
                    * self.shadow_absorption(m, point, s.dir, s.dist)
                    * radiance;
                if lit.bright() <= FTINY {
                    continue;
                }
                let phase = henyey_greenstein(m.eccentricity, seg.dir.dot(s.dir));
                let scale = phase * s.omega * seg.length / (4.0 * PI * n as f64);
                out += lit * m.extinction * m.albedo * reach * scale;
            }
        }
        out
    }

    /// A stand-in hit at a point in space, for shadow rays from inside a medium.
    fn point_hit(&self, point: DVec3, toward: DVec3) -> Hit {
        Hit {
            t: 0.0,
            point,
            normal: toward,
            shading_normal: toward,
            front: true,
            uv: [0.0; 2],
            object_to_world: None,
            chain: IndexChain::single(u32::MAX),
            scene: u32::MAX,
            mesh: None,
            kind: PrimType::Sphere,
            material: MaterialRef::Void,
            extent: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(ext: f64, alb: f64, g: f64) -> MediumParams {
        MediumParams {
            extinction: [ext; 3],
            albedo: [alb; 3],
            eccentricity: g,
            sampling_distance: 0.0,
        }
    }

    #[test]
    fn hg_is_normalised_over_the_sphere() {
        // Integral of P/(4 pi) over the sphere = 1, by the midpoint rule in cos (1e-4 from
        // 20000 intervals on a smooth integrand).
        for g in [0.0, 0.3, -0.5, 0.8] {
            let n = 20000;
            let sum: f64 = (0..n)
                .map(|k| {
                    let c = -1.0 + (k as f64 + 0.5) * 2.0 / n as f64;
                    henyey_greenstein(g, c) * 2.0 / n as f64
                })
                .sum();
            assert!((sum / 2.0 - 1.0).abs() < 1e-4, "g {g}: {sum}");
        }
        assert!(henyey_greenstein(0.5, 1.0) > henyey_greenstein(0.5, -1.0));
    }

    #[test]
    fn transmittance_and_cutoffs() {
        let m = MediumState::global(&params(0.5, 0.4, 0.0));
        let t = m.transmittance(2.0);
        assert!((t.r - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(m.transmittance(f64::INFINITY), Rgb::BLACK);
        let s = m.shadow_transmittance(2.0);
        assert!((s.g - (-0.6f64).exp()).abs() < 1e-15);
        let clear = MediumState::global(&params(0.0, 0.0, 0.0));
        assert!(clear.is_clear());
        assert_eq!(clear.transmittance(f64::INFINITY), Rgb::WHITE);
    }

    #[test]
    fn sample_counts_follow_ms() {
        assert_eq!(scatter_sample_count(10.0, 0.0), 1);
        assert_eq!(scatter_sample_count(10.0, 4.0), 3);
        assert_eq!(scatter_sample_count(0.1, 4.0), 1);
        assert_eq!(scatter_sample_count(1e6, 0.1), MAX_SCATTER_SAMPLES);
    }

    #[test]
    fn mist_crossings_add_and_restore() {
        let global = params(0.01, 0.5, 0.1);
        let mist = Mist {
            sources: vec!["lamp".into()],
            extinction: Rgb::gray(0.2),
            albedo: Some(Rgb::gray(0.9)),
            eccentricity: Some(0.6),
        };
        let mut m = MediumState::global(&global);
        assert_eq!(m.cross_mist(&mist, &[3], true, &global), None);
        assert!((m.extinction.r - 0.21).abs() < 1e-12);
        assert_eq!(
            (m.albedo, m.eccentricity, m.sources.clone()),
            (Rgb::gray(0.9), 0.6, vec![3])
        );
        assert_eq!(m.cross_mist(&mist, &[3], false, &global), None);
        let g = MediumState::global(&global);
        assert!((m.extinction.r - g.extinction.r).abs() < 1e-12);
        assert_eq!(
            (m.albedo, m.eccentricity, m.sources.len()),
            (g.albedo, 0.1, 0)
        );
        // A ray starting inside: leaving fixes the segment it travelled.
        let mut m = MediumState::global(&global);
        let fixed = m
            .cross_mist(&mist, &[3], false, &global)
            .expect("started inside");
        assert!((fixed.extinction.r - 0.21).abs() < 1e-12);
        assert_eq!(fixed.sources, vec![3]);
        assert_eq!(m, MediumState::global(&global));
    }

    #[test]
    fn relayed_names_read_nearest_relay_first() {
        assert!(relay_name_matches("m>lamp", &["m"], "lamp"));
        assert!(relay_name_matches("m2>m1>lamp", &["m2", "m1"], "lamp"));
        assert!(!relay_name_matches("m1>m2>lamp", &["m2", "m1"], "lamp"));
        assert!(!relay_name_matches("m>lamp", &["m"], "bulb"));
        assert!(!relay_name_matches("lamp", &[], "lamp"));
        assert!(!relay_name_matches("m>lamp", &["m", "n"], "lamp"));
    }

    #[test]
    fn dielectric_interiors_clear_the_medium() {
        let global = params(0.1, 0.5, 0.0);
        let mut m = MediumState::global(&global);
        m.sources.push(1);
        let inside = m.after_surface(Medium::Absorbing(Rgb::gray(2.0)), &global);
        assert!(inside.is_clear() && inside.sources == vec![1]);
        let out = inside.after_surface(Medium::Global, &global);
        assert_eq!(out, m);
    }
}
