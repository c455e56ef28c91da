//! Contribution photon maps (`mkpmap -apC file n`): the distribution that gives every light
//! source about the same number of photons, as RADIANCE's `distribPhotonContrib`, stored as
//! a map of kind [`MapKind::Contribution`] whose photons carry their source's index.
//!
//! In RADIANCE the map feeds `rcontrib` (contributions binned per source and direction);
//! `rcontrib` is not part of radphoton. `rpict`/`rtrace` read a contribution map as a global
//! map (the cumulative contribution of all sources), which is what this module's photons
//! are: indirect diffuse hits (after at least one bounce), their flux in watts.
//!
//! How: the ordinary emission plan chooses each path's source by flux, stratified over the
//! path index (`EmissionPlan::partition_of`). For source `k`, the paths of an index range
//! `0..M` whose emission belongs to `k` are traced and the rest skipped (an emission costs a
//! hash and one sample, no ray). The deposits of those paths, scaled by `1/M`, carry `k`'s
//! share of the flux exactly as an ordinary map of `M` emissions would. A prepass of doubling
//! ranges measures `k`'s storage rate per index; `M` is then chosen so that `k` stores
//! `n / sources` photons. Sources no path of a census of the index space belongs to (zero or
//! negligible flux) are skipped with a warning.

use super::distribute::{DistribError, DistribParams, DistribReport, MapOutcome};
use super::trace::{Deposit, PathEnd, PathTracer, PHOTON_DOMAIN};
use super::{MapRequest, Slot, SLOTS};
use crate::sampling::stream;
use crate::world::World;
use radphoton_storage::{MapBuilder, MapKind, Photon, PhotonFlags};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Paths per parallel work item.
const CHUNK: u64 = 4096;
/// Emissions looked at to find which sources emit at all.
const CENSUS: u64 = 1 << 18;
/// A source's prepass stops once it stored this many photons (or its whole target).
const PREPASS_FLOOR: u64 = 2000;
/// Doublings of a source's prepass range before it is given up as storing nothing.
const MAX_DOUBLINGS: u32 = 24;

/// Builds the contribution map `request` asks for.
pub fn run(
    world: &World,
    params: &DistribParams,
    request: &MapRequest,
    log: &(dyn Fn(&str) + Sync),
) -> Result<DistribReport, DistribError> {
    let start = Instant::now();
    if request.target == 0 {
        return Err(DistribError::ZeroTarget("contribution"));
    }
    if request.path.exists() && !params.overwrite {
        return Err(DistribError::Exists(request.path.clone()));
    }
    let mut wants = [false; SLOTS];
    wants[Slot::Global as usize] = true;
    let (tracer, pool) = super::distribute::prepare(world, params, wants, log, start)?;
    pool.install(|| distribute(world, params, request, &tracer, log, start))
}

fn distribute(
    world: &World,
    params: &DistribParams,
    request: &MapRequest,
    tracer: &PathTracer<'_>,
    log: &(dyn Fn(&str) + Sync),
    start: Instant,
) -> Result<DistribReport, DistribError> {
    let sources = tracer.emission().sources();
    let census = source_of_range(tracer, 0, CENSUS);
    let emitting: Vec<usize> = (0..sources.len()).filter(|&k| census[k] > 0).collect();
    for k in (0..sources.len()).filter(|k| census[*k] == 0) {
        log(&format!(
            "warning - light source {} emits no photons (no flux, or under 1/{CENSUS} of the total): no contributions from it",
            world.scene.get(sources[k].prim).name
        ));
    }
    if emitting.is_empty() {
        return Err(DistribError::NoFlux);
    }
    let per_source = request.target.div_ceil(emitting.len() as u64).max(1);
    let mut opts = params.build.clone();
    opts.command_line = params.command_line.clone();
    let b = world.geometry.bounds();
    if b.min.is_finite() && b.max.is_finite() {
        opts.bounds_hint = Some((b.min.to_array(), b.max.to_array()));
    }
    let builder = MapBuilder::new(&request.path, MapKind::Contribution, opts)?;
    let (mut stored, mut scanned, mut traced, mut prepass) = (0u64, 0u64, 0u64, 0u64);
    let runaways = AtomicU64::new(0);
    let c = Ctx {
        params,
        tracer,
        runaways: &runaways,
    };
    for &k in &emitting {
        // Prepass: doubling ranges until the source stores enough to estimate its rate.
        let mut range = (per_source as f64 * params.predistrib)
            .ceil()
            .max(CHUNK as f64) as u64;
        let mut doublings = 0;
        let count = loop {
            let got = trace_source(&c, k, range, None);
            if got.0 >= PREPASS_FLOOR.min(per_source) || doublings >= MAX_DOUBLINGS {
                break got;
            }
            range *= 2;
            doublings += 1;
        };
        prepass += range;
        if count.0 == 0 {
            return Err(DistribError::NothingStored {
                slot: "contribution",
                prepasses: doublings + 1,
                emitted: range,
            });
        }
        let m = ((per_source as f64 * range as f64 / count.0 as f64).ceil() as u64).max(1);
        let (n, paths) = trace_source(&c, k, m, Some(&builder));
        stored += n;
        scanned += m;
        traced += paths;
        if params.report_interval > 0.0 {
            log(&format!(
                "source {}: {n} photons from {paths} paths ({m} emissions scanned)",
                world.scene.get(sources[k].prim).name
            ));
        }
        if params
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            return Err(DistribError::Interrupted);
        }
    }
    builder.finish()?;
    let off = stored as f64 / request.target as f64 - 1.0;
    if off.abs() > super::TARGET_TOLERANCE {
        log(&format!(
            "warning - contribution photon map: {stored} photons stored for a target of {}",
            request.target
        ));
    }
    Ok(DistribReport {
        maps: vec![MapOutcome {
            kind: MapKind::Contribution,
            path: request.path.clone(),
            target: request.target,
            stored,
            emitted: scanned,
            passes: 1,
        }],
        prepass_emitted: prepass,
        traced,
        runaways: runaways.load(Ordering::Relaxed),
        elapsed: start.elapsed(),
    })
}

/// What tracing one source's paths needs.
struct Ctx<'a> {
    params: &'a DistribParams,
    tracer: &'a PathTracer<'a>,
    runaways: &'a AtomicU64,
}

/// The source each emission of `from..to` belongs to, counted per source.
fn source_of_range(tracer: &PathTracer<'_>, from: u64, to: u64) -> Vec<u64> {
    let n = tracer.emission().sources().len();
    let chunks = (to - from).div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut counts = vec![0u64; n];
            let lo = from + c * CHUNK;
            for i in lo..(lo + CHUNK).min(to) {
                if let Some(s) = source_of(tracer, i) {
                    counts[s] += 1;
                }
            }
            counts
        })
        .reduce(
            || vec![0u64; n],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                a
            },
        )
}

/// The source path `i` is emitted from (the same draw `PathTracer::trace` makes).
fn source_of(tracer: &PathTracer<'_>, i: u64) -> Option<usize> {
    let mut rng = stream(tracer.seed, PHOTON_DOMAIN, i);
    let e = tracer.emission().emit(tracer.world, i, &mut rng, &mut None);
    (e.flux.avg() > 0.0).then_some(e.source)
}

/// Traces the paths of source `k` among emissions `0..m`: photons stored (into `builder`,
/// scaled by `1/m`, when given) and paths traced.
fn trace_source(c: &Ctx<'_>, k: usize, m: u64, builder: Option<&MapBuilder>) -> (u64, u64) {
    let scale = 1.0 / m as f64;
    let chunks = m.div_ceil(CHUNK);
    (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut sink = builder.map(MapBuilder::sink);
            let (lo, hi) = (chunk * CHUNK, ((chunk + 1) * CHUNK).min(m));
            let (mut n, mut paths) = (0u64, 0u64);
            for i in lo..hi {
                if source_of(c.tracer, i) != Some(k) {
                    continue;
                }
                paths += 1;
                let end = c.tracer.trace(i, &mut |d: Deposit| {
                    if d.slot != Slot::Global || !accepts(c.params, c.tracer, &d) {
                        return;
                    }
                    n += 1;
                    if let Some(s) = sink.as_mut() {
                        s.push(photon(&d, scale));
                    }
                });
                if end == PathEnd::Runaway {
                    c.runaways.fetch_add(1, Ordering::Relaxed);
                }
            }
            (n, paths)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// The region of interest and the modifier filters, as for every map.
fn accepts(params: &DistribParams, tracer: &PathTracer<'_>, d: &Deposit) -> bool {
    if let Some(region) = &params.region {
        if !region.contains(d.pos) {
            return false;
        }
    }
    if let Some(f) = &params.filter {
        let name = tracer.world.modifier_name(d.material);
        if f.names.iter().any(|n| n == name) != f.include {
            return false;
        }
    }
    true
}

fn photon(d: &Deposit, scale: f64) -> Photon {
    let f = d.flux * scale;
    Photon {
        pos: d.pos.to_array(),
        dir: d.normal.as_vec3().to_array(),
        flux: [f.r as f32, f.g as f32, f.b as f32],
        source: d.source,
        flags: if d.caustic { PhotonFlags::CAUSTIC } else { 0 },
    }
}
