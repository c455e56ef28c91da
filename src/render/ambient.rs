//! Indirect diffuse light (RADIANCE's ambient calculation without its irradiance cache):
//! the hemisphere of each ambient lobe is sampled by cosine-weighted rays, one in each
//! division of a square grid mapped onto it as RADIANCE 5+ divides it
//! (`sampling::square_cosine`); each division draws from a stream of its own, so where
//! the rays cannot reach the irradiance cache the rows are traced in parallel with the
//! same result. A primary ray's hit takes about `-ad` rays;
//! deeper hits take `-ad` times the shaded ray's weight, and each sample ray carries the
//! lobe's coefficient divided by the number of samples, so `-lw` ends deep bounces as in
//! RADIANCE (`-aa 0`). Beyond `-ab` bounces, or when every sample falls below the weight
//! limit, the ambient value `-av` stands in.
//!
//! With photon maps (RADIANCE's photon mapping mode, `crate::gather`): a hit reached
//! through an ambient ray (ambient depth > 0), or any hit with `-ab` < 0 (direct
//! visualisation), takes its ambient value from the global map (the precomputed one when
//! loaded) with no further sampling; a primary hit with `-ab` >= 1 samples the hemisphere
//! once, and those rays end at global photon lookups (final gather). The caustic map is
//! looked up at hits of ambient depth 0 (primary rays and their specular children), or at
//! every depth when no global map is loaded, and added. As in RADIANCE, caustic light
//! reaching a surface seen only through an ambient ray is not counted when a global map
//! is loaded (the global map holds no caustic photons when a caustic map was built
//! beside it). Photon irradiance is divided by pi: this returns radiance.
//!
//! With `-aa` > 0 (`super::irrcache`), the value at an ambient depth below `-ab` comes
//! from the irradiance cache: interpolated from valid records, or computed by the same
//! stratified sampling and stored (RADIANCE's `multambient`). As in RADIANCE, a cached
//! value's sample rays carry the weight of the ray times the assumed average reflectance
//! (not divided by the sample count, since the value serves many rays), the record's
//! weight halves per ambient level, and at least 4 x 13 divisions are taken. In photon
//! mapping mode only the final gather at depth 0 is cached; the global lookups beyond it
//! are not. Where no value can be computed (excluded, beyond `-ab`, every sample cut),
//! `-av` stands in, averaged with the cached values by `-aw`.
//!
//! Ambient super-sampling (`-as`) is in `supersample.rs`.

use super::counter::{add_rays, count_rays};
use super::irrcache::{
    estimate, mesh_terms, occluded_sectors, Hemisphere, IrradianceCache, Made, MadeKey, Record,
    SampleMesh, SampleRing, AVERAGE_REFLECTANCE,
};
use super::supersample::Strata;
use super::trace::{RayState, Tracer};
use super::tracer::RayTracer;
use crate::geom::Hit;
use crate::material::{AmbientLobe, Material, Rgb, ShadowHit, FTINY};
use crate::sampling::{basis, square_cosine_in, stream, SampleRng};
use glam::DVec3;
use rand::Rng;
use rayon::prelude::*;
use std::f64::consts::PI;

impl Tracer {
    /// Mean radiance arriving over the cosine-weighted hemisphere of `lobe` (irradiance
    /// divided by pi), which the lobe's weight multiplies.
    pub(crate) fn ambient(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        excluded: bool,
        rng: &mut SampleRng,
    ) -> Rgb {
        let a = &self.params().ambient;
        if let (Some(maps), false) = (self.photon_maps(), excluded) {
            let pos = hit.point.to_array();
            let normal = lobe.normal.to_array();
            let global = maps.has_global();
            let mut value = Rgb::BLACK;
            if maps.has_caustic() && (st.ambient_depth == 0 || !global) {
                value += Rgb::from_slice(&maps.caustic_irradiance(pos, normal)) / PI;
            }
            if global && (st.ambient_depth > 0 || a.bounces < 0) {
                return value + Rgb::from_slice(&maps.global_irradiance(pos, normal)) / PI;
            }
            return value + self.diffuse_ambient(hit, lobe, st, excluded, rng);
        }
        self.diffuse_ambient(hit, lobe, st, excluded, rng)
    }

    /// RADIANCE Classic's ambient value: cached when there is a cache, else the
    /// stratified hemisphere estimate.
    fn diffuse_ambient(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        excluded: bool,
        rng: &mut SampleRng,
    ) -> Rgb {
        if excluded || self.ambient_ends_at(st.ambient_depth) {
            return self.ambient_fallback();
        }
        let Some(cache) = self.irradiance_cache() else {
            return self
                .sampled_ambient(hit, lobe, st, rng)
                .unwrap_or_else(|| self.ambient_fallback());
        };
        let blocked = |target| self.opaque_between(hit, target);
        let found = cache.lookup(
            hit.point,
            lobe.normal,
            st.ambient_depth,
            st.weight,
            &blocked,
        );
        if let Some(v) = found {
            return v;
        }
        self.new_record(cache, hit, lobe, st, rng)
            .unwrap_or_else(|| self.ambient_fallback())
    }

    /// Whether an opaque surface stands between `hit` and `target`: a cache record that
    /// may leak to the hit is not used then (`irrcache`'s occluded sectors). Surfaces that
    /// let light through (glass, trans, antimatter, mist boundaries) do not count, as in
    /// RADIANCE. Counted as a ray.
    fn opaque_between(&self, hit: &Hit, target: DVec3) -> bool {
        super::counter::count_ray();
        let world = self.world();
        let (ray, reach) = hit.spawn_ray_to(target);
        let opaque = |h: &Hit| {
            let Some(entry) = world.material_plain(h.material).0 else {
                return false;
            };
            let frame = crate::world::shading_frame(h, ray.dir);
            matches!(entry.material.shadow(&frame), ShadowHit::Blocked)
                || matches!(entry.material, Material::Emitter(_))
        };
        world.geometry.occluded_filtered(&ray, reach, &opaque)
    }

    /// `-av`, averaged with the cached values by `-aw`.
    fn ambient_fallback(&self) -> Rgb {
        let a = &self.params().ambient;
        let av = Rgb::from_slice(&a.value);
        match self.irradiance_cache() {
            Some(c) => c.average_value(av, a.value_weight),
            None => av,
        }
    }

    /// Computes a new cached value at the hit (RADIANCE's `makeambient`), stores its
    /// record and returns the value; `None` when every sample was cut.
    fn new_record(
        &self,
        cache: &IrradianceCache,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        rng: &mut SampleRng,
    ) -> Option<Rgb> {
        let a = &self.params().ambient;
        let mut record_weight = AVERAGE_REFLECTANCE.powi(st.ambient_depth);
        if st.weight < 0.1 * record_weight {
            record_weight = 1.25 * st.weight;
        }
        // RADIANCE's division count: a side of sqrt(ad w) divisions, at least 7 for a
        // record (it serves many rays, so it must not be one of a few samples).
        let ns =
            (((a.divisions as f64 * record_weight).sqrt() + 0.5) as usize).max(MIN_CACHED_SIDE);
        // A value whose rays cannot reach the cache is the same function of this key in
        // a unit's first attempt and in its rerun (irrcache's `replay`): a rerun pixel
        // starts its stream afresh, so it arrives with the same stream state until some
        // lookup goes otherwise.
        let independent = self.samples_are_independent(st);
        let key = independent.then(|| MadeKey {
            position: hit.point,
            normal: lobe.normal,
            ambient_depth: st.ambient_depth,
            level: st.level,
            weight: st.weight,
            rng: rng.clone(),
        });
        if let Some(made) = key.as_ref().and_then(|k| cache.take_made(k)) {
            *rng = made.rng_after;
            add_rays(made.rays);
            if let Some(r) = made.record {
                cache.insert(r);
            }
            return made.value;
        }
        let (computed, rays) =
            count_rays(|| self.compute_record(cache, hit, lobe, st, ns, record_weight, rng));
        add_rays(rays);
        let (value, record) = match computed {
            Some((v, r)) => (Some(v), r),
            None => (None, None),
        };
        if let Some(r) = &record {
            cache.insert(r.clone());
        }
        if let Some(key) = key.filter(|_| cache.keeps_made()) {
            cache.keep_made(Made {
                key,
                value,
                record,
                rng_after: rng.clone(),
                rays,
            });
        }
        value
    }

    /// The hemisphere of a new record with `ns` x `ns` divisions: its value, and the
    /// record when one can be made; `None` when every sample was cut.
    #[allow(clippy::too_many_arguments)]
    fn compute_record(
        &self,
        cache: &IrradianceCache,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        ns: usize,
        record_weight: f64,
        rng: &mut SampleRng,
    ) -> Option<(Rgb, Option<Record>)> {
        let a = &self.params().ambient;
        let child_weight = st.weight * AVERAGE_REFLECTANCE;
        let mut pass = self.hemisphere_pass(hit, lobe, st, ns, child_weight, rng)?;
        let extra = (a.super_samples.max(0) as f64 * record_weight + 0.5) as usize;
        self.ambient_super_sample(hit, lobe, st, &mut pass.strata, extra, rng);
        let e = estimate(&Hemisphere {
            normal: lobe.normal,
            values: &pass.strata.values,
            directions: &pass.directions,
        });
        // As RADIANCE, only a complete hemisphere makes a record (its mesh needs every
        // hit point).
        let mut record = None;
        if pass.complete && e.mean.to_array().iter().all(|v| v.is_finite()) {
            let settings = cache.settings();
            let far = 10.0 * settings.size + 1000.0;
            let points: Vec<_> = (pass.directions.iter().zip(&pass.distances))
                .map(|(d, &t)| hit.point + *d * t.min(far))
                .collect();
            let brightness: Vec<f64> = pass.strata.values.iter().map(|v| v.bright()).collect();
            let terms = mesh_terms(&SampleMesh {
                origin: hit.point,
                normal: lobe.normal,
                ns,
                points: &points,
                brightness: &brightness,
                distances: &pass.distances,
            });
            let (radii, u, pos_gradient) = settings.radii(
                terms.principal,
                lobe.normal,
                terms.pos_gradient,
                record_weight,
            );
            if radii[0] > FTINY && radii.iter().all(|r| r.is_finite()) {
                let occluded = occluded_sectors(&SampleRing {
                    origin: hit.point,
                    u,
                    v: lobe.normal.cross(u),
                    radii,
                    accuracy: settings.accuracy,
                    ns,
                    points: &points,
                    distances: &pass.distances,
                });
                record = Some(Record {
                    position: hit.point,
                    normal: lobe.normal,
                    value: e.mean,
                    radii,
                    u,
                    pos_gradient,
                    dir_gradient: e.dir_gradient,
                    level: st.ambient_depth,
                    weight: record_weight,
                    occluded,
                });
            }
        }
        Some((e.mean, record))
    }

    /// The Monte Carlo estimate (`-aa 0`); `None` when every sample was cut.
    fn sampled_ambient(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        rng: &mut SampleRng,
    ) -> Option<Rgb> {
        let a = &self.params().ambient;
        // RADIANCE's division count: a side of sqrt(ad w) divisions, w the weight of the
        // ray being shaded (1 for a primary ray), limited so that the sample rays keep a
        // weight above -lw.
        let coef = lobe.weight.bright().abs();
        let lw = self.params().limit_weight;
        let mut w = st.weight;
        if lw > 0.0 {
            w = w.min(0.8 * coef * st.weight / (a.divisions as f64 * lw));
        }
        let ns = (((a.divisions as f64 * w).sqrt() + 0.5) as usize).max(1);
        // Each sample ray carries its share of the lobe's coefficient.
        let child_weight = st.weight * coef / (ns * ns) as f64;
        let mut strata = self
            .hemisphere_pass(hit, lobe, st, ns, child_weight, rng)?
            .strata;
        let mut sum = strata.values.iter().fold(Rgb::BLACK, |s, v| s + *v);
        // -as: extra samples where the divisions differ most (supersample.rs), scaled by
        // the ray's weight as the divisions are and rounded as RADIANCE rounds them.
        let extra = (a.super_samples.max(0) as f64 * w + 0.5) as usize;
        if self.ambient_super_sample(hit, lobe, st, &mut strata, extra, rng) > 0 {
            sum = strata.values.iter().fold(Rgb::BLACK, |s, v| s + *v);
        }
        Some(sum / (ns * ns) as f64)
    }

    /// One stratified pass over `ns` x `ns` divisions, each sample ray of weight
    /// `child_weight`: the divisions' values, directions and the distances their rays
    /// travelled (infinite where cut or escaping); `None` when every sample was cut
    /// (RADIANCE then falls back on `-av`).
    fn hemisphere_pass(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        ns: usize,
        child_weight: f64,
        rng: &mut SampleRng,
    ) -> Option<HemispherePass> {
        let n = ns * ns;
        let mut strata = Strata {
            ns,
            values: vec![Rgb::BLACK; n],
            child_weight,
        };
        let mut distances = vec![f64::INFINITY; n];
        let mut directions = vec![lobe.normal; n];
        let tangents = basis(lobe.normal);
        // Each division draws from its own stream, so the rows may be traced in any order
        // and on any thread with the same result. A row fills its slices of the outputs
        // and returns the samples it took and the rays it traced.
        let seed: u64 = rng.gen();
        let row = |(i, ((values, distances), directions)): (usize, RowSlices<'_>)| {
            count_rays(|| {
                let mut taken = 0usize;
                for j in 0..ns {
                    let mut rng = stream(seed, HEMISPHERE_DOMAIN, (i * ns + j) as u64);
                    let cell = (i, j, ns);
                    if let Some((v, length, dir)) =
                        self.ambient_sample(hit, lobe, st, tangents, cell, child_weight, &mut rng)
                    {
                        (values[j], distances[j], directions[j]) = (v, length, dir);
                        taken += 1;
                    }
                }
                taken
            })
        };
        let (taken_rays, parallel) = (
            |(t, r): (usize, u64), (t2, r2): (usize, u64)| (t + t2, r + r2),
            n >= MIN_PARALLEL_DIVISIONS && self.samples_are_independent(st),
        );
        let (taken, rays) = if parallel {
            (strata.values.par_chunks_mut(ns))
                .zip(distances.par_chunks_mut(ns))
                .zip(directions.par_chunks_mut(ns))
                .enumerate()
                .map(row)
                .reduce(|| (0, 0), taken_rays)
        } else {
            (strata.values.chunks_mut(ns))
                .zip(distances.chunks_mut(ns))
                .zip(directions.chunks_mut(ns))
                .enumerate()
                .map(row)
                .fold((0, 0), taken_rays)
        };
        add_rays(rays);
        (taken > 0).then_some(HemispherePass {
            strata,
            distances,
            directions,
            complete: taken == n,
        })
    }
}

impl Tracer {
    /// Whether hits at ambient depth `depth` take `-av` instead of sampling (beyond
    /// `-ab`, or no divisions at all).
    pub(super) fn ambient_ends_at(&self, depth: i32) -> bool {
        let a = &self.params().ambient;
        depth >= a.bounces || a.divisions <= 0
    }

    /// Whether the sample rays of a hemisphere at `st` can be traced side by side: no
    /// irradiance cache, or one their hits cannot reach (they end beyond `-ab`, or at the
    /// global photon map's lookups) and `-aw` does not read.
    pub(super) fn samples_are_independent(&self, st: &RayState) -> bool {
        let a = &self.params().ambient;
        if self.irradiance_cache().is_none() {
            return true;
        }
        let beyond = self.ambient_ends_at(st.ambient_depth + 1)
            || self.photon_maps().is_some_and(|m| m.has_global());
        beyond && a.value_weight <= 0
    }

    /// One sample ray in division `(i, j)` of the `ns` x `ns` grid about `lobe.normal`
    /// (`tangents` its `basis`), of weight `child_weight`: its value scaled by roulette,
    /// the distance it travelled and its direction; `None` when the weight limit cuts it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn ambient_sample(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        tangents: (glam::DVec3, glam::DVec3),
        (i, j, ns): (usize, usize, usize),
        child_weight: f64,
        rng: &mut SampleRng,
    ) -> Option<(Rgb, f64, glam::DVec3)> {
        let scale = self.admit(st.level + 1, child_weight, rng)?;
        let dir = square_cosine_in(tangents, lobe.normal, i, j, ns, rng.gen(), rng.gen());
        let child = RayState {
            level: st.level + 1,
            weight: child_weight * scale,
            ambient_depth: st.ambient_depth + 1,
            indirect: true,
            primary: false,
            irradiance: false,
            clip: st.clip.clone(),
            medium: st.medium.clone(),
            aft: f64::INFINITY,
            eye_dist: st.eye_dist,
        };
        let (v, length) = self.radiance_leaving(hit, dir, &child, rng);
        Some((v * scale, length, dir))
    }
}

/// One row's slices of a pass's values, distances and directions.
type RowSlices<'a> = ((&'a mut [Rgb], &'a mut [f64]), &'a mut [glam::DVec3]);

/// What one stratified pass over a hemisphere found.
struct HemispherePass {
    strata: Strata,
    distances: Vec<f64>,
    directions: Vec<glam::DVec3>,
    /// Every division was sampled (none cut by the weight limit).
    complete: bool,
}

/// Sample-stream domain of the hemisphere's divisions.
const HEMISPHERE_DOMAIN: u64 = 0x6865_6d69;

/// Fewest divisions worth tracing in parallel (below it, a row is a few rays).
const MIN_PARALLEL_DIVISIONS: usize = 16;

/// Fewest divisions along a side of a cached value's grid (RADIANCE's `MINADIV`: a record
/// serves many rays, so it must not be one of a few samples).
const MIN_CACHED_SIDE: usize = 7;
