//! The distribution passes, RADIANCE's algorithm made to hold its targets.
//!
//! 1. Prepass: `-apD` times the smallest target photons are emitted and what each map
//!    would store is counted (nothing is stored). Until every map has counted enough photons
//!    for a fair rate (a few thousand, or its target) the emission doubles, up to `-apM`
//!    prepasses; a map that still has none is an error
//!    (a light that sees no geometry, an excluded modifier), never an endless loop.
//! 2. Main pass: map `m` stores the photons of paths `0..E_m`, with `E_m` scaled from the
//!    prepass so that its count meets its target `T_m`; each photon carries `1/E_m` of the
//!    flux of one emission, so the map is an unbiased estimate whatever `E_m` is.
//! 3. Further passes: a map whose count misses its target by more than half of
//!    [`TARGET_TOLERANCE`] is rebuilt with `E_m` rescaled by what was missing (its first
//!    build is discarded; paths are deterministic, so no photon is lost or duplicated).
//!
//! Paths are split into chunks over a rayon pool; the store sorts its photons, so the files
//! are identical for any thread count.

use super::emission::{EmissionError, EmissionParams, EmissionPlan};
use super::precompute;
use super::replay::{Recorded, RecordedChunk};
use super::trace::{Deposit, PathEnd, PathTracer};
use super::{MapRequest, Slot, SLOTS, TARGET_TOLERANCE};
use crate::material::ShadeParams;
use crate::world::World;
use glam::DVec3;
use radphoton_storage::{BuildOptions, MapBuilder, MapKind, Photon, PhotonFlags, PhotonSink};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Paths per parallel work item.
const CHUNK_PATHS: u64 = 2048;
/// Prepass counts below this give too rough an estimate: keep doubling (within `-apM`).
const PREPASS_FLOOR: u64 = 4000;
/// A map further than this from its target is rebuilt: half the promised tolerance, since
/// heavy-tailed scenes (caustics off several curved specular surfaces) can make the
/// prepass's estimate of the storage rate several percent off.
const REBUILD_TOLERANCE: f64 = 0.5 * TARGET_TOLERANCE;
/// Rebuilds of a map that misses its target.
const MAX_FURTHER_PASSES: u32 = 4;

/// A region of interest (`-api`, `-apI`): photons are stored only inside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    Box { min: DVec3, max: DVec3 },
    Sphere { centre: DVec3, radius: f64 },
}

impl Region {
    pub fn contains(&self, p: DVec3) -> bool {
        match *self {
            Region::Box { min, max } => p.cmpge(min).all() && p.cmple(max).all(),
            Region::Sphere { centre, radius } => (p - centre).length_squared() <= radius * radius,
        }
    }
}

/// `-ae/-aE` (exclude) or `-ai/-aI` (include): surfaces whose modifier is named store
/// photons (include) or do not (exclude).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModifierFilter {
    pub names: Vec<String>,
    pub include: bool,
}

/// How photons are distributed.
#[derive(Clone, Debug)]
pub struct DistribParams {
    /// `-apr`.
    pub seed: u64,
    /// `-bv -st -sj`.
    pub shade: ShadeParams,
    /// `-lr`/`-apm` (0: no limit).
    pub max_bounces: u64,
    /// `-ld` (0: no limit).
    pub max_distance: f64,
    /// `-apD`/`-apd frac`.
    pub predistrib: f64,
    /// `-apM`.
    pub max_prepasses: u32,
    /// `-n`.
    pub threads: usize,
    /// `-t` seconds between progress reports (0: none).
    pub report_interval: f64,
    pub region: Option<Region>,
    pub filter: Option<ModifierFilter>,
    /// `-fo+`.
    pub overwrite: bool,
    /// Recorded in each map's header.
    pub command_line: String,
    /// Spill directory, memory budget, compression of the maps.
    pub build: BuildOptions,
    /// `-apo`/`-apO` port modifiers.
    pub ports: Vec<super::port::PortSpec>,
    /// `-ds`, `-dp`: emission partitions and distributions.
    pub emission: EmissionParams,
    /// Set (e.g. by a signal handler) to stop: the run ends with [`DistribError::Interrupted`]
    /// and leaves no map behind.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Called about ten times a second with the progress (a terminal progress bar).
    pub on_progress: Option<ProgressHook>,
    /// `-me -ma -mg`: the global participating medium (volume photons, [`super::volume`]).
    pub medium: crate::render::params::MediumParams,
    /// `-aps`/`-apS`: virtual receivers, resolved against the world.
    pub receivers: super::receiver::Receivers,
}

/// A progress callback (see [`DistribParams::on_progress`]).
#[derive(Clone)]
pub struct ProgressHook(pub Arc<dyn Fn(&ProgressSnapshot) + Send + Sync>);

impl std::fmt::Debug for ProgressHook {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ProgressHook")
    }
}

/// Where a distribution is, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgressSnapshot {
    /// Paths traced in the current pass, and planned for it.
    pub emitted: u64,
    pub planned: u64,
    /// Photons stored in the current pass: global, caustic, direct.
    pub stored: [u64; 3],
    /// 0 while prepasses run, then the storing pass number.
    pub pass: u32,
    pub elapsed: Duration,
}

impl Default for DistribParams {
    fn default() -> DistribParams {
        DistribParams {
            seed: 0,
            shade: ShadeParams {
                backface_visible: true,
                spec_threshold: 0.15,
                spec_jitter: 1.0,
                min_weight: 0.0,
            },
            max_bounces: 5000,
            max_distance: 0.0,
            predistrib: 0.25,
            max_prepasses: 4,
            threads: 1,
            report_interval: 0.0,
            region: None,
            filter: None,
            overwrite: false,
            command_line: String::new(),
            build: BuildOptions::default(),
            ports: Vec::new(),
            emission: EmissionParams::default(),
            cancel: None,
            on_progress: None,
            medium: crate::render::params::MediumParams {
                extinction: [0.0; 3],
                albedo: [0.0; 3],
                eccentricity: 0.0,
                sampling_distance: 0.0,
            },
            receivers: Default::default(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum DistribError {
    #[error("{0}: photon map exists; remove it or give -fo+ to overwrite")]
    Exists(PathBuf),
    #[error("{0}: given for two photon maps")]
    SamePath(PathBuf),
    #[error("no photon map requested (-apg, -apc, -app, -apd file n ...): nothing to do")]
    NoMaps,
    #[error("a global and a precomputed global photon map cannot both be built in one run")]
    TwoGlobal,
    #[error("{0} photon map: target of 0 photons")]
    ZeroTarget(&'static str),
    #[error("the light sources emit no flux")]
    NoFlux,
    #[error("no flux passes the photon ports: check which side they emit to (-apo+ along the normal, -apo- against it, -apo0 both)")]
    NoPortFlux,
    #[error("no {slot} photons stored after {prepasses} prepass(es) emitting {emitted} photons: the light sources may see no geometry that can receive them (or -ae/-ai/-api exclude it)")]
    NothingStored {
        slot: &'static str,
        prepasses: u32,
        emitted: u64,
    },
    #[error("{0}")]
    Port(#[from] super::port::PortError),
    #[error("{0}")]
    Emission(EmissionError),
    #[error("interrupted: no photon map written")]
    Interrupted,
    #[error("{0}")]
    Storage(#[from] radphoton_storage::Error),
    #[error("cannot build the thread pool: {0}")]
    Pool(String),
}

/// What one map came to.
#[derive(Clone, Debug, PartialEq)]
pub struct MapOutcome {
    pub kind: MapKind,
    pub path: PathBuf,
    pub target: u64,
    pub stored: u64,
    /// Photons emitted for this map (its flux is the sources' over this many).
    pub emitted: u64,
    /// Passes that stored photons for it (1 when the main pass met the target).
    pub passes: u32,
}

impl MapOutcome {
    /// Relative deviation of the stored count from the target.
    pub fn deviation(&self) -> f64 {
        self.stored as f64 / self.target.max(1) as f64 - 1.0
    }
}

/// The distribution's results.
#[derive(Clone, Debug)]
pub struct DistribReport {
    pub maps: Vec<MapOutcome>,
    /// Paths traced in the prepasses (not stored).
    pub prepass_emitted: u64,
    /// Paths traced in the storing passes.
    pub traced: u64,
    pub runaways: u64,
    pub elapsed: Duration,
}

/// Progress shared by the workers and the reporter.
struct Progress {
    emitted: AtomicU64,
    stored: [AtomicU64; SLOTS],
    planned: AtomicU64,
    runaways: AtomicU64,
    warned: AtomicBool,
    pass: std::sync::atomic::AtomicU32,
    /// The counts of the last progress line written (no line repeats them).
    reported: Mutex<(u64, [u64; SLOTS])>,
}

impl Progress {
    /// Paths emitted in this pass and photons stored per slot.
    fn counts(&self) -> (u64, [u64; SLOTS]) {
        (
            self.emitted.load(Ordering::Relaxed),
            std::array::from_fn(|k| self.stored[k].load(Ordering::Relaxed)),
        )
    }

    /// Writes the progress line unless its counts are those of the last one written
    /// (nothing new while the maps are sorted and written, or at the end).
    fn report(&self, start: Instant, log: &(dyn Fn(&str) + Sync)) {
        let now = self.counts();
        let mut last = self.reported.lock().unwrap_or_else(|e| e.into_inner());
        if *last != now {
            *last = now;
            log(&self.line(start));
        }
    }

    fn line(&self, start: Instant) -> String {
        let e = self.emitted.load(Ordering::Relaxed);
        let p = self.planned.load(Ordering::Relaxed).max(1);
        let s = |k: Slot| self.stored[k as usize].load(Ordering::Relaxed);
        format!(
            "{} emitted, {}/{}/{} stored, {:.1}% after {:.3} hours",
            e,
            s(Slot::Global),
            s(Slot::Caustic),
            s(Slot::Volume),
            100.0 * (e as f64 / p as f64).min(1.0),
            start.elapsed().as_secs_f64() / 3600.0
        )
    }
}

/// What every distribution starts from: the emission plan (ports, partitions; its warnings
/// logged), a path tracer with the transport limits, media and receivers of `params` that
/// stores only the slots `wants` names, and the thread pool of `-n`.
pub(super) fn prepare<'w>(
    world: &'w World,
    params: &DistribParams,
    wants: [bool; SLOTS],
    log: &(dyn Fn(&str) + Sync),
    start: Instant,
) -> Result<(PathTracer<'w>, rayon::ThreadPool), DistribError> {
    let ports = super::port::collect(world, &params.ports)?;
    let plan =
        EmissionPlan::build(world, &ports, &params.emission, params.seed).map_err(|e| match e {
            EmissionError::NoFlux => DistribError::NoFlux,
            EmissionError::NoPortFlux => DistribError::NoPortFlux,
            e => DistribError::Emission(e),
        })?;
    for w in plan.warnings() {
        log(&format!("warning - {w}"));
    }
    if params.report_interval > 0.0 {
        log(&format!(
            "{} emitting partition(s) of {} source(s) set up in {:.2} s",
            plan.partitions(),
            plan.sources().len(),
            start.elapsed().as_secs_f64()
        ));
    }
    let mut tracer = PathTracer::with_plan(world, params.seed, params.shade, plan);
    tracer.max_bounces = params.max_bounces;
    tracer.max_distance = params.max_distance;
    tracer.wants = wants;
    tracer.volume = super::volume::VolumeTracing::new(world, &params.medium);
    tracer.receivers = params.receivers.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(params.threads.max(1))
        .build()
        .map_err(|e| DistribError::Pool(e.to_string()))?;
    Ok((tracer, pool))
}

/// Builds the requested maps. `log` receives progress lines and warnings.
pub fn run(
    world: &World,
    params: &DistribParams,
    requests: &[MapRequest],
    log: &(dyn Fn(&str) + Sync),
) -> Result<DistribReport, DistribError> {
    let start = Instant::now();
    let slots = slot_requests(requests)?;
    for r in requests {
        if r.path.exists() && !params.overwrite {
            return Err(DistribError::Exists(r.path.clone()));
        }
    }
    let mut wants = [false; SLOTS];
    for s in Slot::ALL {
        wants[s as usize] = slots[s as usize].is_some();
    }
    let (tracer, pool) = prepare(world, params, wants, log, start)?;
    let progress = Progress {
        emitted: AtomicU64::new(0),
        stored: Default::default(),
        planned: AtomicU64::new(0),
        runaways: AtomicU64::new(0),
        warned: AtomicBool::new(false),
        pass: Default::default(),
        reported: Mutex::new((0, [0; SLOTS])),
    };
    let ctx = Ctx {
        tracer: &tracer,
        world,
        params,
        progress: &progress,
        log,
    };
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| {
        if params.report_interval > 0.0 || params.on_progress.is_some() {
            let (p, d) = (&progress, &done);
            scope.spawn(move || reporter(p, d, params, start, log));
        }
        let r = pool.install(|| distribute(&ctx, &slots, start));
        done.store(true, Ordering::Relaxed);
        r
    })
}

fn reporter(
    progress: &Progress,
    done: &AtomicBool,
    params: &DistribParams,
    start: Instant,
    log: &(dyn Fn(&str) + Sync),
) {
    let interval = params.report_interval;
    let mut next = interval;
    let mut ticks = 0u64;
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        ticks += 1;
        if let (Some(hook), true) = (&params.on_progress, ticks % 2 == 1) {
            (hook.0)(&progress.snapshot(start));
        }
        if interval > 0.0 && start.elapsed().as_secs_f64() >= next {
            progress.report(start, log);
            next += interval;
        }
    }
}

impl Progress {
    fn snapshot(&self, start: Instant) -> ProgressSnapshot {
        let s = |k: Slot| self.stored[k as usize].load(Ordering::Relaxed);
        ProgressSnapshot {
            emitted: self.emitted.load(Ordering::Relaxed),
            planned: self.planned.load(Ordering::Relaxed),
            stored: [s(Slot::Global), s(Slot::Caustic), s(Slot::Direct)],
            pass: self.pass.load(Ordering::Relaxed),
            elapsed: start.elapsed(),
        }
    }
}

impl Ctx<'_> {
    /// A stop was asked for (Ctrl-C, SIGTERM).
    fn cancelled(&self) -> bool {
        self.params
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

struct Ctx<'a> {
    tracer: &'a PathTracer<'a>,
    world: &'a World,
    params: &'a DistribParams,
    progress: &'a Progress,
    log: &'a (dyn Fn(&str) + Sync),
}

/// For each slot, the request it feeds.
fn slot_requests(requests: &[MapRequest]) -> Result<[Option<&MapRequest>; SLOTS], DistribError> {
    let mut slots: [Option<&MapRequest>; SLOTS] = [None; SLOTS];
    for (i, r) in requests.iter().enumerate() {
        if requests[..i].iter().any(|o| o.path == r.path) {
            return Err(DistribError::SamePath(r.path.clone()));
        }
        let Some(s) = r.slot() else { continue };
        if r.target == 0 {
            return Err(DistribError::ZeroTarget(r.kind.name()));
        }
        if slots[s as usize].is_some() {
            return Err(DistribError::TwoGlobal);
        }
        slots[s as usize] = Some(r);
    }
    if slots.iter().all(Option::is_none) {
        return Err(DistribError::NoMaps);
    }
    Ok(slots)
}

fn distribute(
    ctx: &Ctx<'_>,
    slots: &[Option<&MapRequest>; SLOTS],
    start: Instant,
) -> Result<DistribReport, DistribError> {
    let params = ctx.params;
    let targets: Vec<(Slot, u64)> = Slot::ALL
        .iter()
        .filter_map(|&s| slots[s as usize].map(|r| (s, r.target)))
        .collect();
    let min_target = targets.iter().map(|t| t.1).min().unwrap_or(1);

    // Prepasses: count only.
    let mut emitted = ((params.predistrib * min_target as f64).ceil() as u64).max(1);
    let mut counts = [0u64; SLOTS];
    let mut counted = 0u64;
    let mut prepasses = 0;
    let max_prepasses = params.max_prepasses.max(1);
    // The prepass's deposits, replayed by the first storing pass (replay.rs).
    let mut recorded = Recorded::default();
    while prepasses < max_prepasses {
        prepasses += 1;
        ctx.progress.planned.store(emitted, Ordering::Relaxed);
        let c = count_range(ctx, counted, emitted, &recorded);
        if ctx.cancelled() {
            return Err(DistribError::Interrupted);
        }
        for s in 0..SLOTS {
            counts[s] += c[s];
        }
        counted = emitted;
        let enough = targets
            .iter()
            .all(|&(s, t)| counts[s as usize] >= PREPASS_FLOOR.min(t));
        if enough {
            break;
        }
        if prepasses < max_prepasses {
            emitted *= 2;
        }
    }
    if let Some(&(s, _)) = targets.iter().find(|&&(s, _)| counts[s as usize] == 0) {
        return Err(DistribError::NothingStored {
            slot: s.name(),
            prepasses,
            emitted: counted,
        });
    }
    let prepass_emitted = counted;
    recorded.seal();
    let mut recorded = Some(recorded);

    // Emissions per slot, from the prepass rate.
    let mut emit = [0u64; SLOTS];
    for &(s, t) in &targets {
        let rate = counts[s as usize] as f64 / counted as f64;
        emit[s as usize] = ((t as f64 / rate).ceil() as u64).max(1);
    }
    let mut pending: Vec<Slot> = targets.iter().map(|t| t.0).collect();
    let mut outcomes: Vec<MapOutcome> = Vec::new();
    let mut traced = 0u64;
    let mut pass = 0u32;
    while !pending.is_empty() {
        pass += 1;
        ctx.progress.pass.store(pass, Ordering::Relaxed);
        let planned = pending.iter().map(|&s| emit[s as usize]).max().unwrap_or(0);
        // Only the first pass replays: later ones are rare rebuilds, traced afresh.
        let verdicts = store_pass(ctx, slots, &pending, &emit, pass, recorded.take());
        let mut still = Vec::new();
        let mut failed = None;
        for (s, v) in verdicts {
            match v {
                Ok(Verdict::Finished(o)) => outcomes.push(o),
                Ok(Verdict::Retry { count }) => {
                    let r = slots[s as usize].expect("pending slots have requests");
                    let e = emit[s as usize] as f64 * r.target as f64 / count as f64;
                    emit[s as usize] = (e.ceil() as u64).max(1);
                    still.push(s);
                }
                Ok(Verdict::Dropped) => {}
                Err(e) => failed = failed.or(Some(e)),
            }
        }
        if failed.is_some() || ctx.cancelled() {
            // Maps written before the failure or the stop are taken back.
            for o in &outcomes {
                let _ = std::fs::remove_file(&o.path);
            }
            return Err(failed.unwrap_or(DistribError::Interrupted));
        }
        traced += planned;
        pending = still;
    }
    if ctx.cancelled() {
        // Stopped while the last maps were being written: take them back.
        for o in &outcomes {
            let _ = std::fs::remove_file(&o.path);
        }
        return Err(DistribError::Interrupted);
    }
    if params.report_interval > 0.0 {
        ctx.progress.report(start, ctx.log);
    }
    // Precomputed maps report the precomputed count.
    for o in &mut outcomes {
        if o.kind == MapKind::PrecomputedGlobal {
            if let Ok(m) = radphoton_storage::PhotonMap::open(
                &o.path,
                radphoton_storage::CacheOptions { budget_bytes: 0 },
            ) {
                o.stored = m.len();
            }
        }
    }
    Ok(DistribReport {
        maps: outcomes,
        prepass_emitted,
        traced,
        runaways: ctx.progress.runaways.load(Ordering::Relaxed),
        elapsed: start.elapsed(),
    })
}

/// Builds a finished slot's map (a precomputed map from a temporary global one).
fn finish(ctx: &Ctx<'_>, r: &MapRequest, builder: MapBuilder) -> Result<(), DistribError> {
    match &r.precompute {
        None => {
            builder.finish()?;
        }
        Some(spec) => {
            let summary = builder.finish()?;
            let result = precompute::build(
                &summary.path,
                &r.path,
                spec,
                &build_options(ctx, MapKind::PrecomputedGlobal),
                ctx.params.seed,
                ctx.log,
            );
            let _ = std::fs::remove_file(&summary.path);
            result?;
        }
    }
    Ok(())
}

fn build_options(ctx: &Ctx<'_>, _kind: MapKind) -> BuildOptions {
    let b = ctx.world.geometry.bounds();
    let mut o = ctx.params.build.clone();
    o.command_line = ctx.params.command_line.clone();
    if b.min.is_finite() && b.max.is_finite() {
        o.bounds_hint = Some((b.min.to_array(), b.max.to_array()));
    }
    o
}

/// Where a slot's photons are built: the map itself, or beside it for a precomputed map.
fn build_path(r: &MapRequest) -> PathBuf {
    match r.precompute {
        None => r.path.clone(),
        Some(_) => sibling(&r.path, ".global-tmp"),
    }
}

fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    path.with_file_name(name)
}

/// Counts what paths `from..to` would store per slot, offering their accepted deposits to
/// `record`.
fn count_range(ctx: &Ctx<'_>, from: u64, to: u64, record: &Recorded) -> [u64; SLOTS] {
    let chunks = (to - from).div_ceil(CHUNK_PATHS);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let lo = from + c * CHUNK_PATHS;
            let hi = (lo + CHUNK_PATHS).min(to);
            let mut n = [0u64; SLOTS];
            if ctx.cancelled() {
                return n;
            }
            let mut chunk = RecordedChunk::new(lo);
            for i in lo..hi {
                let end = ctx.tracer.trace(i, &mut |d: Deposit| {
                    if accepts(ctx, &d) {
                        n[d.slot as usize] += 1;
                        chunk.deposit(d);
                    }
                });
                chunk.end_path(end);
                note_end(ctx, end);
            }
            record.offer(chunk);
            ctx.progress.emitted.fetch_add(hi - lo, Ordering::Relaxed);
            n
        })
        .reduce(|| [0; SLOTS], |a, b| std::array::from_fn(|s| a[s] + b[s]))
}

fn note_end(ctx: &Ctx<'_>, end: PathEnd) {
    if end == PathEnd::Runaway {
        ctx.progress.runaways.fetch_add(1, Ordering::Relaxed);
        if !ctx.progress.warned.swap(true, Ordering::Relaxed) {
            (ctx.log)(&format!(
                "warning - runaway photon(s) terminated after {} bounces (-lr/-apm); the scene may trap photons (e.g. total internal reflection)",
                ctx.params.max_bounces
            ));
        }
    }
}

/// The store filters: region of interest and modifier include/exclude lists.
fn accepts(ctx: &Ctx<'_>, d: &Deposit) -> bool {
    if let Some(region) = &ctx.params.region {
        if !region.contains(d.pos) {
            return false;
        }
    }
    // Modifier filters concern surfaces; volume photons have none.
    if let (Some(f), false) = (&ctx.params.filter, d.slot == Slot::Volume) {
        let name = ctx.world.modifier_name(d.material);
        if f.names.iter().any(|n| n == name) != f.include {
            return false;
        }
    }
    true
}

/// What became of a slot's build at the end of its part of a pass.
enum Verdict {
    /// Written: the map is done.
    Finished(MapOutcome),
    /// Discarded: `count` photons missed the target; emit again, rescaled.
    Retry { count: u64 },
    /// Discarded unfinished (the run was stopped).
    Dropped,
}

/// A slot whose paths are all traced, with its count and unfinished build.
type Ended = (Slot, u64, MapBuilder);

/// One storing pass over the pending slots; returns what became of each. Paths found in
/// `replay` are not traced again (it is freed once the pass is past them).
///
/// Paths run in segments that end where some slot's emission ends (`emit`), so a map whose
/// paths are all traced is settled (written, or discarded for a rebuild) on the pool while
/// the next segment traces the maps that need more paths: a global map's sort and write
/// overlap the caustic map's tracing.
fn store_pass(
    ctx: &Ctx<'_>,
    slots: &[Option<&MapRequest>; SLOTS],
    pending: &[Slot],
    emit: &[u64; SLOTS],
    pass: u32,
    mut replay: Option<Recorded>,
) -> Vec<(Slot, Result<Verdict, DistribError>)> {
    let mut verdicts = Vec::new();
    let mut builders: Vec<Option<MapBuilder>> = (0..SLOTS).map(|_| None).collect();
    for &s in pending {
        let r = slots[s as usize].expect("pending slots have requests");
        let kind = if r.precompute.is_some() {
            MapKind::Global
        } else {
            r.kind
        };
        match MapBuilder::new(build_path(r), kind, build_options(ctx, kind)) {
            Ok(b) => builders[s as usize] = Some(b),
            Err(e) => verdicts.push((s, Err(e.into()))),
        }
    }
    if !verdicts.is_empty() {
        return verdicts;
    }
    let total = pending.iter().map(|&s| emit[s as usize]).max().unwrap_or(0);
    ctx.progress.planned.store(total, Ordering::Relaxed);
    ctx.progress.emitted.store(0, Ordering::Relaxed);
    // Maps finished in earlier passes keep their counts in the reports.
    for &s in pending {
        ctx.progress.stored[s as usize].store(0, Ordering::Relaxed);
    }
    let mut ends: Vec<u64> = pending.iter().map(|&s| emit[s as usize]).collect();
    ends.sort_unstable();
    ends.dedup();
    let mut counts = [0u64; SLOTS];
    let mut ended: Vec<Ended> = Vec::new();
    let mut from = 0;
    for to in ends {
        let (settled, traced) = rayon::join(
            || settle_all(ctx, slots, std::mem::take(&mut ended), emit, pass),
            || trace_segment(ctx, &builders, from, to, emit, replay.as_ref()),
        );
        if replay.as_ref().is_some_and(|r| to >= r.end()) {
            replay = None;
        }
        verdicts.extend(settled);
        for (c, t) in counts.iter_mut().zip(traced) {
            *c += t;
        }
        for &s in pending {
            if emit[s as usize] == to {
                if let Some(b) = builders[s as usize].take() {
                    ended.push((s, counts[s as usize], b));
                }
            }
        }
        from = to;
    }
    verdicts.extend(settle_all(ctx, slots, ended, emit, pass));
    verdicts
}

/// Traces paths `from..to` (or replays them from `replay`) into the builders of the slots
/// that want them.
fn trace_segment(
    ctx: &Ctx<'_>,
    builders: &[Option<MapBuilder>],
    from: u64,
    to: u64,
    emit: &[u64; SLOTS],
    replay: Option<&Recorded>,
) -> [u64; SLOTS] {
    let scale: [f64; SLOTS] = std::array::from_fn(|s| 1.0 / emit[s].max(1) as f64);
    let chunks = (to - from).div_ceil(CHUNK_PATHS);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut n = [0u64; SLOTS];
            if ctx.cancelled() {
                return n;
            }
            let mut sinks: [Option<PhotonSink>; SLOTS] =
                std::array::from_fn(|s| builders[s].as_ref().map(MapBuilder::sink));
            let lo = from + c * CHUNK_PATHS;
            let hi = (lo + CHUNK_PATHS).min(to);
            for i in lo..hi {
                let mut store = |d: Deposit| {
                    let s = d.slot as usize;
                    if i >= emit[s] || !accepts(ctx, &d) {
                        return;
                    }
                    if let Some(sink) = sinks[s].as_mut() {
                        sink.push(photon(&d, scale[s]));
                        n[s] += 1;
                    }
                };
                let end = match replay.and_then(|r| r.replay(i, &mut store)) {
                    Some(end) => end,
                    None => ctx.tracer.trace(i, &mut store),
                };
                note_end(ctx, end);
            }
            ctx.progress.emitted.fetch_add(hi - lo, Ordering::Relaxed);
            for (stored, k) in ctx.progress.stored.iter().zip(n) {
                stored.fetch_add(k, Ordering::Relaxed);
            }
            n
        })
        .reduce(|| [0; SLOTS], |a, b| std::array::from_fn(|s| a[s] + b[s]))
}

fn settle_all(
    ctx: &Ctx<'_>,
    slots: &[Option<&MapRequest>; SLOTS],
    ended: Vec<Ended>,
    emit: &[u64; SLOTS],
    pass: u32,
) -> Vec<(Slot, Result<Verdict, DistribError>)> {
    ended
        .into_iter()
        .map(|(s, count, builder)| {
            let r = slots[s as usize].expect("pending slots have requests");
            (s, settle(ctx, r, s, count, emit[s as usize], builder, pass))
        })
        .collect()
}

/// Writes a slot's map, or discards it for a rebuild when its count is off its target.
fn settle(
    ctx: &Ctx<'_>,
    r: &MapRequest,
    s: Slot,
    count: u64,
    emitted: u64,
    builder: MapBuilder,
    pass: u32,
) -> Result<Verdict, DistribError> {
    if ctx.cancelled() {
        // Dropping the unfinished build removes its temporary files.
        return Ok(Verdict::Dropped);
    }
    let off = (count as f64 / r.target as f64 - 1.0).abs();
    if off > REBUILD_TOLERANCE && pass <= MAX_FURTHER_PASSES && count > 0 {
        // Discard this build (its temporary files go with it) and aim again.
        return Ok(Verdict::Retry { count });
    }
    if off > TARGET_TOLERANCE {
        (ctx.log)(&format!(
            "warning - {} photon map: {} photons stored for a target of {} after {} passes",
            s.name(),
            count,
            r.target,
            pass
        ));
    }
    finish(ctx, r, builder)?;
    Ok(Verdict::Finished(MapOutcome {
        kind: r.kind,
        path: r.path.clone(),
        // A precomputed map keeps -apP of its global photons (man page, -app).
        target: r.precompute.as_ref().map_or(r.target, |p| {
            ((r.target as f64 * p.fraction.clamp(0.0, 1.0)).round() as u64).max(1)
        }),
        stored: count,
        emitted,
        passes: pass,
    }))
}

fn photon(d: &Deposit, scale: f64) -> Photon {
    let f = d.flux * scale;
    Photon {
        pos: d.pos.to_array(),
        dir: d.normal.as_vec3().to_array(),
        flux: [f.r as f32, f.g as f32, f.b as f32],
        source: d.source,
        flags: match (d.slot, d.caustic) {
            (Slot::Volume, _) => PhotonFlags::VOLUME,
            (_, true) => PhotonFlags::CAUSTIC,
            _ => 0,
        },
    }
}
