//! Waves of work units: how drivers keep the cache deterministic on any thread count, and
//! keep every thread busy while they do.
//!
//! # The definition
//!
//! [`run_units`] cuts the items into *units* (a few pixels or rays, traced in order),
//! takes the units in a spread-out order ([`spread_units`]: neighbours in the input go
//! to different waves) and cuts that order into *waves*. A unit of wave `w` sees the
//! global cache as it stands after the waves before `w` (nothing of its own wave's other
//! units) plus the records it makes itself; after wave `w` its units' records are merged
//! in unit order. Unit and wave sizes and the order do not depend on the thread count,
//! so neither do the records, the pixels or the statistics. That is what "the result"
//! means below.
//!
//! # Speculation with validation
//!
//! A barrier after each wave would leave a thread idle whenever one unit of the wave makes
//! records (expensive) and the rest interpolate (cheap). So threads do not wait: a unit of
//! a later wave starts early against the records it can see, *speculatively*, and logs
//! every cache lookup it makes ([`Query`] and how many global records existed then). When
//! the wave before it has been merged, the unit is exact if none of the records it could
//! not see is valid at any of its logged lookups (the record's own validity test,
//! [`Record::weight_at`]); otherwise it is rerun, now exactly. Why an exact speculative
//! unit computed the same bits:
//!
//! * `Store::sum` adds a term only for a record whose `weight_at` is `Some` (the check here
//!   is that, or stricter), and the store's octree appends a record to one node's list and
//!   never moves it, so the terms of the records the unit saw are added in the same order
//!   with or without the later ones: the sums are bit-identical, so are the lookups, and a
//!   unit's work depends on the cache through its lookups only.
//! * The one other reader, `average_value` (`-aw` > 0), reads every record: a speculative
//!   unit that calls it is marked unverifiable and rerun, and the cache stops speculating.
//!
//! Scheduling: each thread takes the next unit in order (reruns first) as long as its wave
//! is at most the cache's lookahead ([`LOOKAHEAD_WAVES`], [`LOOKAHEAD_WAVES_REPLAYED`])
//! past the oldest unmerged one, and the thread that finishes a unit validates and merges
//! every wave that is complete. No thread ever blocks:
//! a worker with nothing to take returns, and the one that unblocks work spawns workers
//! again, so a unit that rayon nests inside another (while it waits) cannot deadlock. On
//! one thread every unit starts with the waves before it merged, so nothing is speculative.
//!
//! # Stages
//!
//! [`run_stages`] runs a pipeline of such calls: each *stage* is cut into units and waves
//! as above (no wave spans two stages), wave numbers run on across stages, and a wave sees
//! the records of every wave before it, so the result is that of one [`run_units`] call
//! per stage in the same order. The stages come from a driver closure on the calling
//! thread, handed each stage's results once it is merged; since threads take units of any
//! stage given (within the lookahead), they go on with the next stages while one ends.
//! The calling thread runs units too; when it has neither a stage to hand back nor a unit
//! it may start, it helps with the pool's other work (a unit's hemisphere rows, traced in
//! parallel) and else waits on a condition variable, waking now and then to look for such
//! work; spawned workers never wait.
//!
//! A unit's new records and counters (records made, lookups interpolated) live in a
//! thread-local stack of [`UnitScope`]s while it runs (a stack, so a unit nested inside
//! another keeps its own) and are committed with its wave: a rerun unit's first attempt
//! counts nothing, and the cache's statistics stay those of the definition. Drivers that
//! count work of their own (rpict's rays) return it in their results for the same reason.

use super::record::{Query, Record};
use super::replay::Made;
use super::store::Store;
use super::IrradianceCache;
use rayon::prelude::*;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

/// How many waves past the oldest unmerged one a unit may start. More lets a thread run
/// further ahead of a slow unit, but a unit that starts earlier misses more records and
/// is rerun more often (docs/irrcache.md, "Session 8").
pub const LOOKAHEAD_WAVES: usize = 2;
/// The lookahead where reruns are cheap: every record's rays end beyond the cache (`-ab
/// 1`), so a rerun takes its first attempt's records over (`replay`). There 8 waves kept
/// the threads busier than 2 (rpict `-ab 1` 88 % -> 92 % of the time in units, rtrace
/// 98 % -> 99 %); at `-ab 2` the extra reruns cost more than the waiting they save.
pub const LOOKAHEAD_WAVES_REPLAYED: usize = 8;

/// How long the caller sleeps, at most, before it looks for pool work again while it
/// waits for a unit (a hemisphere's rows take tens of microseconds each).
const CALLER_POLL: std::time::Duration = std::time::Duration::from_micros(200);

/// A running unit's private state.
pub(super) struct UnitScope {
    cache_id: u64,
    /// The unit's new records.
    pub store: Store,
    /// For a speculative unit: every lookup, and the global record count it saw.
    pub(super) log: Option<Vec<(Query, usize)>>,
    /// Every logged lookup has been checked against the global records before this.
    checked: usize,
    /// A record merged since the unit started is valid at one of its lookups: it will be
    /// rerun, so the rest of this run may answer anything (cheaply).
    doomed: bool,
    /// The unit read every record (`-aw`), which no log can validate.
    full_read: bool,
    /// Records made and lookups interpolated, counted when the unit is committed.
    pub created: u64,
    pub interpolated: u64,
    /// A speculative unit's records that a rerun may take over (`replay`).
    pub made: Vec<Made>,
    /// A rerun's: what its failed first attempt made.
    pub replay: Vec<Made>,
}

impl UnitScope {
    /// Notes a lookup of `q` that sees `global` (the records merged so far). Returns
    /// false when the unit is doomed: its results will be thrown away, and the caller
    /// should answer the lookup at once (any value) rather than compute a record.
    ///
    /// A speculative unit checks its earlier lookups against the records merged since its
    /// last check, so that one that will fail stops spending time as soon as it can.
    pub fn note_lookup(&mut self, q: &Query, global: &[Record]) -> bool {
        let Some(log) = &mut self.log else {
            return true;
        };
        if !self.doomed && global.len() > self.checked {
            self.doomed = !log_is_exact(log, global, self.checked);
            self.checked = global.len();
        }
        log.push((*q, global.len()));
        !self.doomed
    }

    /// Notes a read of every record (the `-aw` average).
    pub fn note_full_read(&mut self) {
        if self.log.is_some() {
            self.full_read = true;
        }
    }

    /// Whether the unit would have computed the same with `records` (the global records
    /// of the waves before its own) in the cache.
    fn is_exact(&self, records: &[Record]) -> bool {
        !self.doomed
            && !self.full_read
            && self
                .log
                .as_deref()
                .is_none_or(|l| log_is_exact(l, records, self.checked))
    }
}

/// Whether no record a logged lookup did not see (`records[seen..]`, but from `checked`
/// on: those before were checked already) is valid at it.
pub(super) fn log_is_exact(log: &[(Query, usize)], records: &[Record], checked: usize) -> bool {
    log.iter().all(|(q, seen)| {
        records
            .get((*seen).max(checked)..)
            .is_none_or(|unseen| unseen.iter().all(|r| r.weight_at(q).is_none()))
    })
}

thread_local! {
    /// The running units on this thread, innermost last.
    static UNITS: RefCell<Vec<UnitScope>> = const { RefCell::new(Vec::new()) };
}

/// Calls `f` with the innermost running unit on this thread if it belongs to cache `id`;
/// `None` (without calling `f`) otherwise.
pub(super) fn with_unit<R>(id: u64, f: impl FnOnce(&mut UnitScope) -> R) -> Option<R> {
    UNITS.with(|u| match u.borrow_mut().last_mut() {
        Some(scope) if scope.cache_id == id => Some(f(scope)),
        _ => None,
    })
}

/// Pops the unit pushed by [`in_unit`] if its work panics, so that the thread's stack
/// stays right for whatever rayon runs on it next.
struct PopOnUnwind;

impl Drop for PopOnUnwind {
    fn drop(&mut self) {
        UNITS.with(|u| u.borrow_mut().pop());
    }
}

/// Runs `f` as one unit of `cache`: returns its result and its scope.
fn in_unit<T>(
    cache: &IrradianceCache,
    speculative: bool,
    replay: Vec<Made>,
    f: impl FnOnce() -> T,
) -> (T, UnitScope) {
    let mut replay = Some(replay);
    let mut fresh = || UnitScope {
        cache_id: cache.id,
        store: cache.unit_store(),
        log: speculative.then(Vec::new),
        checked: 0,
        doomed: false,
        full_read: false,
        created: 0,
        interpolated: 0,
        made: Vec::new(),
        replay: replay.take().unwrap_or_default(),
    };
    UNITS.with(|u| u.borrow_mut().push(fresh()));
    let guard = PopOnUnwind;
    let out = f();
    std::mem::forget(guard);
    let scope = UNITS.with(|u| u.borrow_mut().pop()).unwrap_or_else(fresh);
    (out, scope)
}

/// What the wave scheduler did (over the whole process): units committed, of which
/// speculative, and speculative runs that had to be rerun.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WaveStats {
    pub units: u64,
    pub speculative: u64,
    pub reruns: u64,
}

static UNITS_RUN: AtomicU64 = AtomicU64::new(0);
static SPECULATIVE: AtomicU64 = AtomicU64::new(0);
static RERUNS: AtomicU64 = AtomicU64::new(0);

/// The scheduler's counts so far in this process (for measurements; they depend on
/// timing, unlike everything else here).
pub fn wave_stats() -> WaveStats {
    WaveStats {
        units: UNITS_RUN.load(Ordering::Relaxed),
        speculative: SPECULATIVE.load(Ordering::Relaxed),
        reruns: RERUNS.load(Ordering::Relaxed),
    }
}

/// Maps `f` over `items` in parallel, results in item order. With a cache, the items are
/// cut into units of `unit` items (traced in order within a unit) and waves of
/// `units_per_wave` units, run as the module doc says; neither size depends on the thread
/// count, so neither does the result. Without a cache this is a plain parallel map.
pub fn run_units<I, T, F>(
    cache: Option<&IrradianceCache>,
    items: &[I],
    unit: usize,
    units_per_wave: usize,
    f: F,
) -> Vec<T>
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
{
    let Some(cache) = cache else {
        return items.par_iter().map(&f).collect();
    };
    let plan = Plan::new(unit, units_per_wave, cache.lookahead());
    schedule(cache, items, plan, Order::InOrder, &f).0
}

/// Runs a pipeline of *stages* in parallel: each stage a list of items mapped by `f`, cut
/// into units and waves as [`run_units`] does (waves never span two stages), the stages
/// one after another in the order `source` gives them. The cache sees exactly what it
/// would see if each stage were one `run_units` call after the one before: a wave sees the
/// records of every wave of the earlier stages. What the pipeline adds is that threads
/// need not wait at the end of a stage: the units of the next stages already given start
/// (speculatively, as within a stage) while the last units of a stage finish.
///
/// `source` runs on the calling thread only (it may read input and write output that are
/// not `Send`): first with `None`, then once with the results of each stage, in stage
/// order, as soon as that stage is committed. It returns the stages to append (possibly
/// none); a stage whose items depend on an earlier stage's results can only be given once
/// that stage's results have come back, so a driver keeps threads busy by giving stages
/// that do not depend on the stage just before. The pipeline ends when every stage given
/// has been handed back and the last call gave nothing.
///
/// Without a cache the units run in the same way, all exact (nothing to validate).
pub fn run_stages<I, T, F, S>(
    cache: Option<&IrradianceCache>,
    unit: usize,
    units_per_wave: usize,
    source: S,
    f: F,
) where
    I: Send + Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
    S: FnMut(Option<Vec<T>>) -> Vec<Vec<I>>,
{
    let lookahead = if let Some(c) = cache {
        c.lookahead()
    } else {
        usize::MAX / 4
    };
    let plan = Plan::new(unit, units_per_wave, lookahead);
    pipeline(cache, plan, Order::InOrder, source, &f);
}

/// How items divide into units and waves, and how far units may run ahead.
#[derive(Clone, Copy, Debug)]
struct Plan {
    unit: usize,
    per_wave: usize,
    lookahead: usize,
}

impl Plan {
    fn new(unit: usize, per_wave: usize, lookahead: usize) -> Plan {
        Plan {
            unit: unit.max(1),
            per_wave: per_wave.max(1),
            lookahead,
        }
    }
}

/// Which startable unit a thread takes: the next in order, or (to force speculation in
/// tests, on one thread) the last one the lookahead allows.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Order {
    InOrder,
    #[cfg(test)]
    FurthestFirst,
}

/// The order a stage's `units` groups of items are taken in: bit-reversed, the last
/// (perhaps partial) group last. Drivers give items in spatial order (a row of pixels, a
/// sensor grid), and neighbouring units of one wave, which cannot see each other's
/// records, would each make a record for the same spot. Spread out, a wave's units stand
/// apart, and the later waves fill in between records already made, coarse to fine.
/// Measured on rtrace's 10,000-point grid: 19 % fewer records and rays at the same
/// error (docs/irrcache.md, "Session 8").
fn spread_units(units: usize) -> Vec<usize> {
    let spread = units.saturating_sub(1);
    let slots = spread.next_power_of_two();
    let bits = slots.trailing_zeros();
    let mut order: Vec<usize> = (0..slots)
        .map(|k| {
            if bits == 0 {
                k
            } else {
                k.reverse_bits() >> (usize::BITS - bits)
            }
        })
        .filter(|&g| g < spread)
        .collect();
    if units > 0 {
        order.push(units - 1);
    }
    order
}

/// A finished, uncommitted unit.
struct Finished<T> {
    results: Vec<T>,
    /// `None` without a cache.
    scope: Option<UnitScope>,
    /// Exact: not speculative, or validated.
    exact: bool,
}

/// A stage given and not yet handed back: its items, where its units and waves lie in the
/// pipeline's numbering, and its units' state.
struct Stage<I, T> {
    items: Arc<Vec<I>>,
    /// Which items each unit traces, in unit order: unit `k` takes group `groups[k]` of
    /// `plan.unit` consecutive items ([`spread_units`]).
    groups: Vec<usize>,
    first_unit: usize,
    units: usize,
    first_wave: usize,
    waves: usize,
    finished: Vec<Option<Finished<T>>>,
    /// Committed results, by unit.
    results: Vec<Option<Vec<T>>>,
}

impl<I, T> Stage<I, T> {
    fn has_unit(&self, u: usize) -> bool {
        (self.first_unit..self.first_unit + self.units).contains(&u)
    }

    fn has_wave(&self, w: usize) -> bool {
        (self.first_wave..self.first_wave + self.waves).contains(&w)
    }
}

/// The scheduler's state, behind one mutex (held only between units).
struct State<I, T> {
    /// Waves merged into the global cache (counted over all stages).
    committed: usize,
    /// Units never started: `next..units`, except those in `skipped` (`FurthestFirst`).
    next: usize,
    skipped: Vec<usize>,
    /// Units of wave `committed` whose speculation failed.
    retry: VecDeque<usize>,
    /// What those units' first attempts made, for their reruns.
    replays: std::collections::HashMap<usize, Vec<Made>>,
    /// Units and waves of all stages given so far.
    units: usize,
    waves: usize,
    stages: VecDeque<Stage<I, T>>,
    /// Threads running units: spawned workers not yet returned, and the caller.
    workers: usize,
    /// A unit panicked (it will never finish): the caller stops waiting for it.
    panicked: bool,
    /// The caller waits on `changed`: only then does a finished unit signal it (a
    /// signal is a system call, and most units finish with nobody waiting).
    caller_waits: bool,
    stats: WaveStats,
}

impl<I, T> State<I, T> {
    fn stage_of_unit(&self, u: usize) -> Option<&Stage<I, T>> {
        self.stages.iter().find(|s| s.has_unit(u))
    }

    fn stage_of_unit_mut(&mut self, u: usize) -> Option<&mut Stage<I, T>> {
        self.stages.iter_mut().find(|s| s.has_unit(u))
    }

    fn wave(&self, plan: &Plan, u: usize) -> Option<usize> {
        self.stage_of_unit(u)
            .map(|s| s.first_wave + (u - s.first_unit) / plan.per_wave)
    }

    fn append(&mut self, plan: &Plan, items: Vec<I>) {
        let units = items.len().div_ceil(plan.unit);
        let waves = units.div_ceil(plan.per_wave);
        self.stages.push_back(Stage {
            items: Arc::new(items),
            groups: spread_units(units),
            first_unit: self.units,
            units,
            first_wave: self.waves,
            waves,
            finished: (0..units).map(|_| None).collect(),
            results: (0..units).map(|_| None).collect(),
        });
        self.units += units;
        self.waves += waves;
    }

    /// The oldest stage's results, once all its waves are merged.
    fn take_committed_stage(&mut self) -> Option<Vec<T>> {
        let s = self.stages.front()?;
        if self.committed < s.first_wave + s.waves {
            return None;
        }
        let s = self.stages.pop_front()?;
        // Back into item order.
        let mut by_group: Vec<Option<Vec<T>>> = (0..s.units).map(|_| None).collect();
        for (&g, r) in s.groups.iter().zip(s.results) {
            by_group[g] = r;
        }
        Some(by_group.into_iter().flatten().flatten().collect())
    }
}

struct Shared<'a, I, F, T> {
    cache: Option<&'a IrradianceCache>,
    plan: Plan,
    order: Order,
    threads: usize,
    f: &'a F,
    state: Mutex<State<I, T>>,
    /// Signalled whenever a unit finishes (the caller waits on it when it has nothing to
    /// run and nothing to hand back), or panics.
    changed: Condvar,
}

/// The single-stage pipeline: [`run_units`] with a cache, any plan and order.
fn schedule<I, T, F>(
    cache: &IrradianceCache,
    items: &[I],
    plan: Plan,
    order: Order,
    f: &F,
) -> (Vec<T>, WaveStats)
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
{
    let mut out = Vec::new();
    let mut given = false;
    let source = |done: Option<Vec<T>>| {
        if let Some(r) = done {
            out = r;
        }
        if std::mem::replace(&mut given, true) {
            Vec::new()
        } else {
            vec![items.iter().collect::<Vec<&I>>()]
        }
    };
    let stats = pipeline(Some(cache), plan, order, source, &|i: &&I| f(i));
    (out, stats)
}

fn pipeline<I, T, F, S>(
    cache: Option<&IrradianceCache>,
    plan: Plan,
    order: Order,
    mut source: S,
    f: &F,
) -> WaveStats
where
    I: Send + Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
    S: FnMut(Option<Vec<T>>) -> Vec<Vec<I>>,
{
    let threads = rayon::current_num_threads().max(1);
    let shared = Shared {
        cache,
        plan,
        order,
        threads,
        f,
        state: Mutex::new(State {
            committed: 0,
            next: 0,
            skipped: Vec::new(),
            retry: VecDeque::new(),
            replays: std::collections::HashMap::new(),
            units: 0,
            waves: 0,
            stages: VecDeque::new(),
            workers: 1,
            panicked: false,
            caller_waits: false,
            stats: WaveStats::default(),
        }),
        changed: Condvar::new(),
    };
    // In place: `source` stays on this thread (it need not be `Send`).
    rayon::in_place_scope(|s| shared.drive(&mut source, s));
    let st = shared.state.into_inner().unwrap_or_else(|e| e.into_inner());
    UNITS_RUN.fetch_add(st.stats.units, Ordering::Relaxed);
    SPECULATIVE.fetch_add(st.stats.speculative, Ordering::Relaxed);
    RERUNS.fetch_add(st.stats.reruns, Ordering::Relaxed);
    st.stats
}

impl<'a, I, F, T> Shared<'a, I, F, T>
where
    I: Send + Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
{
    fn lock(&self) -> MutexGuard<'_, State<I, T>> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn lookahead(&self) -> usize {
        match self.cache {
            Some(c) if c.speculation_off.load(Ordering::Relaxed) => 0,
            _ => self.plan.lookahead,
        }
    }

    /// The caller's loop: hands committed stages back to `source` and appends what it
    /// gives, runs units itself in between, and waits only when there is neither.
    fn drive<'s, S>(&'s self, source: &mut S, s: &rayon::Scope<'s>)
    where
        'a: 's,
        S: FnMut(Option<Vec<T>>) -> Vec<Vec<I>>,
    {
        let mut feed = Some(None);
        loop {
            if let Some(done) = feed.take() {
                let stages = source(done);
                let mut st = self.lock();
                for items in stages {
                    st.append(&self.plan, items);
                }
                // An empty stage, or one whose waves all ran ahead, may be complete now.
                self.advance(&mut st);
                self.spawn_workers(&mut st, s);
            }
            let mut st = self.lock();
            if let Some(results) = st.take_committed_stage() {
                feed = Some(Some(results));
                continue;
            }
            if st.stages.is_empty() {
                return; // everything handed back, and the last call gave nothing
            }
            if let Some(picked) = self.pick(&mut st) {
                drop(st);
                let mut st = self.run(picked);
                self.spawn_workers(&mut st, s);
                continue;
            }
            if st.panicked {
                return; // the scope passes the worker's panic on
            }
            // Nothing to run or hand back: help with other work of the pool first (the
            // rows of a unit's hemisphere, traced in parallel), else sleep until a unit
            // finishes, waking now and then to look for such work again.
            drop(st);
            if rayon::yield_now() == Some(rayon::Yield::Executed) {
                continue;
            }
            let mut st = self.lock();
            // (A unit may have finished meanwhile, with nobody waiting to be told.)
            let stage_done = |st: &State<I, T>| {
                (st.stages.front()).is_none_or(|s| st.committed >= s.first_wave + s.waves)
            };
            if self.has_work(&st) || st.panicked || stage_done(&st) {
                continue;
            }
            st.caller_waits = true;
            let (mut st, _) = self
                .changed
                .wait_timeout(st, CALLER_POLL)
                .unwrap_or_else(|e| e.into_inner());
            st.caller_waits = false;
        }
    }

    /// The next unit to run and whether it is speculative, if any may start now.
    fn pick(&self, st: &mut State<I, T>) -> Option<(usize, bool)> {
        if let Some(u) = st.retry.pop_front() {
            return Some((u, false));
        }
        let limit = st.committed.saturating_add(self.lookahead());
        let startable =
            |st: &State<I, T>, u: usize| st.wave(&self.plan, u).is_some_and(|w| w <= limit);
        let u = match self.order {
            Order::InOrder => {
                let u = st.next;
                if !startable(st, u) {
                    return None;
                }
                st.next += 1;
                u
            }
            #[cfg(test)]
            Order::FurthestFirst => {
                // Skipped units lie before `next`: the furthest startable unit is the last
                // one the window allows past `next`, else the last skipped.
                if startable(st, st.next) {
                    let mut u = st.next;
                    while startable(st, u + 1) {
                        u += 1;
                    }
                    st.skipped.extend(st.next..u);
                    st.next = u + 1;
                    u
                } else {
                    st.skipped.pop()?
                }
            }
        };
        let wave = st.wave(&self.plan, u)?;
        Some((u, self.cache.is_some() && wave > st.committed))
    }

    fn has_work(&self, st: &State<I, T>) -> bool {
        let limit = st.committed.saturating_add(self.lookahead());
        !st.retry.is_empty()
            || !st.skipped.is_empty()
            || st.wave(&self.plan, st.next).is_some_and(|w| w <= limit)
    }

    fn spawn_workers<'s>(&'s self, st: &mut State<I, T>, s: &rayon::Scope<'s>)
    where
        'a: 's,
    {
        while st.workers < self.threads && self.has_work(st) {
            st.workers += 1;
            s.spawn(move |s| self.work(s));
        }
    }

    /// Runs unit `u`, records it as finished and merges what it completes; returns with
    /// the lock held.
    fn run(&self, (u, speculative): (usize, bool)) -> MutexGuard<'_, State<I, T>> {
        let (items, range, replay) = {
            let mut st = self.lock();
            let replay = st.replays.remove(&u).unwrap_or_default();
            // Picked units belong to a stage still held (stages leave only once merged).
            let Some(stage) = st.stage_of_unit(u) else {
                return st;
            };
            let group = stage.groups[u - stage.first_unit];
            let end = ((group + 1) * self.plan.unit).min(stage.items.len());
            (stage.items.clone(), group * self.plan.unit..end, replay)
        };
        // A unit that panics never finishes: tell the caller, who would wait for it.
        struct Unwinding<'g, I, T>(&'g Mutex<State<I, T>>, &'g Condvar);
        impl<I, T> Drop for Unwinding<'_, I, T> {
            fn drop(&mut self) {
                if std::thread::panicking() {
                    self.0.lock().unwrap_or_else(|e| e.into_inner()).panicked = true;
                    self.1.notify_all();
                }
            }
        }
        let _unwinding = Unwinding(&self.state, &self.changed);
        let map = || items[range].iter().map(self.f).collect::<Vec<T>>();
        let (results, scope) = match self.cache {
            Some(cache) => {
                let (r, scope) = in_unit(cache, speculative, replay, map);
                (r, Some(scope))
            }
            None => (map(), None),
        };
        let mut st = self.lock();
        if let Some(stage) = st.stage_of_unit_mut(u) {
            stage.finished[u - stage.first_unit] = Some(Finished {
                results,
                scope,
                exact: !speculative,
            });
        }
        self.advance(&mut st);
        if st.caller_waits {
            self.changed.notify_all();
        }
        st
    }

    /// A spawned worker: runs units until none may start.
    fn work<'s>(&'s self, s: &rayon::Scope<'s>)
    where
        'a: 's,
    {
        let mut st = self.lock();
        while let Some(picked) = self.pick(&mut st) {
            drop(st);
            st = self.run(picked);
            self.spawn_workers(&mut st, s);
        }
        st.workers -= 1;
    }

    /// Validates the finished units of the oldest unmerged wave (every record they could
    /// not see is merged by then), queueing failures for rerun at once, and merges the
    /// wave when all its units are exact; then the next wave, and so on.
    fn advance(&self, st: &mut State<I, T>) {
        let per_wave = self.plan.per_wave;
        while st.committed < st.waves {
            let wave = st.committed;
            let Some(si) = st.stages.iter().position(|s| s.has_wave(wave)) else {
                return;
            };
            let stage = &mut st.stages[si];
            let local = wave - stage.first_wave;
            let units = local * per_wave..((local + 1) * per_wave).min(stage.units);
            let mut failed = Vec::new();
            if let Some(cache) = self.cache {
                let global = cache.read();
                for u in units.clone() {
                    let Some(done) = stage.finished[u].as_mut().filter(|f| !f.exact) else {
                        continue;
                    };
                    let Some(scope) = &done.scope else {
                        done.exact = true;
                        continue;
                    };
                    if scope.is_exact(global.records()) {
                        done.exact = true;
                        continue;
                    }
                    if scope.full_read {
                        cache.speculation_off.store(true, Ordering::Relaxed);
                    }
                    let made = stage.finished[u]
                        .take()
                        .and_then(|f| f.scope)
                        .map(|s| s.made)
                        .unwrap_or_default();
                    failed.push((stage.first_unit + u, made));
                }
            }
            let incomplete = units.clone().any(|u| stage.finished[u].is_none());
            let mut stores = Vec::with_capacity(units.len());
            let (mut created, mut interpolated, mut speculative) = (0, 0, 0);
            if !incomplete {
                for u in units.clone() {
                    let Some(done) = stage.finished[u].take() else {
                        continue;
                    };
                    if let Some(scope) = done.scope {
                        speculative += scope.log.is_some() as u64;
                        created += scope.created;
                        interpolated += scope.interpolated;
                        stores.push(scope.store);
                    }
                    stage.results[u] = Some(done.results);
                }
            }
            st.stats.reruns += failed.len() as u64;
            for (u, made) in failed {
                if !made.is_empty() {
                    st.replays.insert(u, made);
                }
                st.retry.push_back(u);
            }
            if incomplete {
                return;
            }
            st.stats.units += units.len() as u64;
            st.stats.speculative += speculative;
            if let Some(cache) = self.cache {
                cache.merge(stores);
                cache.created.fetch_add(created, Ordering::Relaxed);
                cache
                    .interpolated
                    .fetch_add(interpolated, Ordering::Relaxed);
            }
            st.committed += 1;
        }
    }
}

/// [`run_units`] on one thread in the order that speculates most: always the furthest unit
/// the `lookahead` allows, so that later waves run before the earlier ones are merged.
#[cfg(test)]
pub(crate) fn run_units_forcing_speculation<I, T, F>(
    cache: &IrradianceCache,
    items: &[I],
    unit: usize,
    units_per_wave: usize,
    lookahead: usize,
    f: F,
) -> (Vec<T>, WaveStats)
where
    I: Sync,
    T: Send,
    F: Fn(&I) -> T + Sync + Send,
{
    let plan = Plan::new(unit, units_per_wave, lookahead);
    schedule(cache, items, plan, Order::FurthestFirst, &f)
}

#[cfg(test)]
mod tests {
    use super::super::{CacheSettings, Rgb};
    use super::*;
    use glam::DVec3;

    /// A rayon pool of `threads` threads.
    fn thread_pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    fn cache() -> IrradianceCache {
        IrradianceCache::new(CacheSettings::new(0.2, 64, DVec3::ZERO, DVec3::splat(10.0)))
    }

    /// Valid within 0.2 of `p` (radius 1 at -aa 0.2), facing +z.
    fn record(p: DVec3, v: f64) -> Record {
        Record {
            position: p,
            normal: DVec3::Z,
            value: Rgb::gray(v),
            radii: [1.0, 1.0],
            u: DVec3::X,
            pos_gradient: DVec3::new(0.01, 0.0, 0.0),
            dir_gradient: DVec3::ZERO,
            level: 0,
            weight: 1.0,
            occluded: 0,
        }
    }

    fn query(p: DVec3) -> Query {
        Query::new(p, DVec3::Z, 0, 1.0, 0.2, 0.1)
    }

    #[test]
    fn units_are_taken_spread_out_and_the_last_one_last() {
        assert_eq!(spread_units(0), Vec::<usize>::new());
        assert_eq!(spread_units(1), [0]);
        assert_eq!(spread_units(2), [0, 1]);
        // 10 full groups over 16 slots bit-reversed (slots 12, 10, ... are past them),
        // then the last group.
        assert_eq!(spread_units(11), [0, 8, 4, 2, 6, 1, 9, 5, 3, 7, 10]);
        let mut all = spread_units(1000);
        all.sort_unstable();
        assert_eq!(all, (0..1000).collect::<Vec<_>>());
    }
    #[test]
    fn validation_fails_exactly_when_an_unseen_record_is_valid() {
        let near = DVec3::new(1.0, 1.0, 1.0);
        let far = DVec3::new(5.0, 5.0, 1.0);
        let records = vec![record(near, 1.0), record(far, 2.0)];
        // Saw neither: the record at `near` is valid at a query 0.1 from it.
        let q = query(near + DVec3::new(0.1, 0.0, 0.0));
        assert!(!log_is_exact(&[(q, 0)], &records, 0));
        // Saw the first record: the unseen one is far away.
        assert!(log_is_exact(&[(q, 1)], &records, 0));
        // Saw both, or a count past the end (records of its own wave are not yet there).
        assert!(log_is_exact(&[(q, 2), (q, 5)], &records, 0));
        // Just outside the ellipse (0.2 at radius 1), or facing away: not valid, exact.
        let outside = query(near + DVec3::new(0.21, 0.0, 0.0));
        let mut away = query(near);
        away.normal = -DVec3::Z;
        assert!(log_is_exact(&[(outside, 0), (away, 0)], &records, 0));
        // One bad entry fails the whole log.
        assert!(!log_is_exact(&[(outside, 0), (q, 1), (q, 0)], &records, 0));
        // A deeper record does not serve a shallower lookup.
        let mut deep = records.clone();
        deep[0].level = 1;
        assert!(log_is_exact(&[(q, 0)], &deep[..1], 0));
        // Records before `checked` were checked already.
        assert!(log_is_exact(&[(q, 0)], &records, 1));
    }

    #[test]
    fn a_speculative_unit_is_doomed_by_the_first_merged_record_valid_at_its_lookups() {
        let c = cache();
        let (_, mut scope) = in_unit(&c, true, Vec::new(), || ());
        let near = DVec3::new(1.0, 1.0, 1.0);
        let mut global = vec![record(DVec3::splat(5.0), 1.0)];
        assert!(scope.note_lookup(&query(near), &global));
        // A far record merged: still fine. Then one valid at the first lookup.
        global.push(record(DVec3::new(8.0, 8.0, 1.0), 1.0));
        assert!(scope.note_lookup(&query(DVec3::splat(3.0)), &global));
        global.push(record(near, 2.0));
        assert!(!scope.note_lookup(&query(DVec3::splat(3.0)), &global));
        assert!(!scope.is_exact(&global));
        // Not speculative: nothing is logged, never doomed.
        let (_, mut exact) = in_unit(&c, false, Vec::new(), || ());
        assert!(exact.note_lookup(&query(near), &global));
        assert!(exact.is_exact(&global));
    }

    /// A unit's work: 50 places visited 4 times each in a scrambled order, so that a
    /// record made in one wave serves lookups one or two waves later; with `aw`, where
    /// nothing is cached the `-aw` average is taken.
    fn work(cache: &IrradianceCache, i: usize, aw: bool) -> f64 {
        let k = (i * 7) % 50;
        let p = DVec3::new(
            (k % 10) as f64 * 0.4 + 1.0,
            (k / 10) as f64 * 0.4 + 1.0,
            1.0,
        );
        match cache.lookup(p, DVec3::Z, 0, 1.0, &|_| false) {
            Some(v) => v.avg(),
            None if aw && i.is_multiple_of(3) => cache.average_value(Rgb::gray(0.5), 4).avg(),
            None => {
                cache.insert(record(p, i as f64));
                i as f64
            }
        }
    }

    type Outcome = (Vec<f64>, Vec<Record>, (u64, u64, u64));

    fn outcome(cache: &IrradianceCache, out: Vec<f64>) -> Outcome {
        let s = cache.stats();
        let records = cache.read().records().to_vec();
        (out, records, (s.created, s.interpolated, s.records))
    }

    /// The definition: one thread, units in order (nothing speculative).
    fn reference(items: &[usize], aw: bool) -> Outcome {
        let c = cache();
        let pool = thread_pool(1);
        let out = pool.install(|| run_units(Some(&c), items, 4, 8, |&i| work(&c, i, aw)));
        outcome(&c, out)
    }

    #[test]
    fn forced_speculation_reruns_conflicts_and_changes_nothing() {
        let items: Vec<usize> = (0..200).collect();
        let want = reference(&items, false);
        assert!(want.1.len() < 200, "later waves interpolate");
        for lookahead in 1..=3 {
            let c = cache();
            let (out, stats) =
                run_units_forcing_speculation(&c, &items, 4, 8, lookahead, |&i| work(&c, i, false));
            assert_eq!(outcome(&c, out), want, "lookahead {lookahead}");
            assert_eq!(stats.units, 50);
            assert!(stats.speculative > 0, "{stats:?}");
            assert!(
                stats.reruns > 0 && stats.reruns < stats.units,
                "some but not all speculation fails: {stats:?}"
            );
        }
    }

    #[test]
    fn a_unit_reading_every_record_is_rerun_and_stops_speculation() {
        let items: Vec<usize> = (0..200).collect();
        let want = reference(&items, true);
        let c = cache();
        let (out, stats) =
            run_units_forcing_speculation(&c, &items, 4, 8, 2, |&i| work(&c, i, true));
        assert_eq!(outcome(&c, out), want);
        assert!(stats.reruns > 0, "{stats:?}");
        assert!(c.speculation_off.load(Ordering::Relaxed));
    }

    #[test]
    fn parallel_speculation_matches_the_definition_on_any_thread_count() {
        // Uneven units (every fifth one slow) so that threads run ahead of each other.
        let items: Vec<usize> = (0..400).collect();
        let slow = |i: usize| {
            if (i / 4).is_multiple_of(5) {
                std::thread::sleep(std::time::Duration::from_micros(300));
            }
        };
        let want = {
            let c = cache();
            let pool = thread_pool(1);
            let out = pool.install(|| {
                let (out, stats) = schedule(
                    &c,
                    &items,
                    Plan::new(4, 8, 0),
                    Order::InOrder,
                    &|&i: &usize| work(&c, i, false),
                );
                assert_eq!(stats.speculative, 0);
                out
            });
            outcome(&c, out)
        };
        for threads in [1, 2, 3] {
            let c = cache();
            let pool = thread_pool(threads);
            let out = pool.install(|| {
                run_units(Some(&c), &items, 4, 8, |&i| {
                    slow(i);
                    work(&c, i, false)
                })
            });
            assert_eq!(outcome(&c, out), want, "{threads} threads");
        }
    }

    #[test]
    fn one_thread_never_speculates() {
        let items: Vec<usize> = (0..100).collect();
        let c = cache();
        let pool = thread_pool(1);
        let stats = pool.install(|| {
            schedule(
                &c,
                &items,
                Plan::new(4, 8, LOOKAHEAD_WAVES),
                Order::InOrder,
                &|&i: &usize| work(&c, i, false),
            )
            .1
        });
        assert_eq!(
            stats,
            WaveStats {
                units: 25,
                speculative: 0,
                reruns: 0
            }
        );
    }

    /// A pipeline of stages whose items depend on earlier stages' results: stage `k` is
    /// given once stage `k - 2` is back (its items shifted by that stage's first result),
    /// with an empty stage among them. Returns every stage's results, in order.
    fn staged(cache: Option<&IrradianceCache>, order: Order, lookahead: usize) -> Vec<Vec<f64>> {
        let sizes = [37usize, 50, 0, 64, 9, 41, 70];
        let mut back: Vec<Vec<f64>> = Vec::new();
        let mut given = 0;
        let source = |done: Option<Vec<f64>>| {
            back.extend(done);
            let mut stages = Vec::new();
            // Stage k needs stage k - 2's results.
            while given < sizes.len() && given < back.len() + 2 {
                let shift = given
                    .checked_sub(2)
                    .map_or(0, |k| back[k].first().map_or(0, |&v| v as usize % 7));
                stages.push((0..sizes[given]).map(|i| given * 100 + i + shift).collect());
                given += 1;
            }
            stages
        };
        let work = |&i: &usize| match cache {
            Some(c) => work(c, i, false),
            None => i as f64 * 0.5,
        };
        let plan = Plan::new(4, 8, lookahead);
        pipeline(cache, plan, order, source, &work);
        back
    }

    /// The definition of a pipeline: each stage one `run_units` call after the other.
    fn staged_reference(cache: Option<&IrradianceCache>) -> Vec<Vec<f64>> {
        let sizes = [37usize, 50, 0, 64, 9, 41, 70];
        let mut back: Vec<Vec<f64>> = Vec::new();
        for (k, &n) in sizes.iter().enumerate() {
            let shift = k
                .checked_sub(2)
                .map_or(0, |j| back[j].first().map_or(0, |&v| v as usize % 7));
            let items: Vec<usize> = (0..n).map(|i| k * 100 + i + shift).collect();
            back.push(run_units(cache, &items, 4, 8, |&i| match cache {
                Some(c) => work(c, i, false),
                None => i as f64 * 0.5,
            }));
        }
        back
    }

    #[test]
    fn stages_match_one_call_after_another_on_any_thread_count() {
        let one = thread_pool(1);
        let c = cache();
        let want = one.install(|| staged_reference(Some(&c)));
        let want = (want, outcome(&c, Vec::new()));
        assert!(want.1 .1.len() > 5, "records made");
        for threads in [1, 2, 3] {
            let pool = thread_pool(threads);
            let c = cache();
            let got = pool.install(|| staged(Some(&c), Order::InOrder, LOOKAHEAD_WAVES));
            assert_eq!((got, outcome(&c, Vec::new())), want, "{threads} threads");
        }
        // Forced speculation across stage ends: later stages' units run first.
        for lookahead in 1..=3 {
            let c = cache();
            let got = one.install(|| staged(Some(&c), Order::FurthestFirst, lookahead));
            assert_eq!(
                (got, outcome(&c, Vec::new())),
                want,
                "lookahead {lookahead}"
            );
        }
        // Without a cache: the plain map, stage by stage.
        let plain = one.install(|| staged_reference(None));
        assert_eq!(plain.iter().map(Vec::len).sum::<usize>(), 271);
        for threads in [1, 2, 3] {
            let pool = thread_pool(threads);
            assert_eq!(
                pool.install(|| staged(None, Order::InOrder, usize::MAX / 4)),
                plain
            );
        }
    }

    #[test]
    fn a_source_that_gives_nothing_ends_the_pipeline() {
        let mut calls = 0;
        run_stages::<usize, (), _, _>(
            None,
            4,
            8,
            |_| {
                calls += 1;
                Vec::new()
            },
            |_| (),
        );
        assert_eq!(calls, 1);
        // Empty stages come back too, in order.
        let mut back = Vec::new();
        let mut given = false;
        run_stages(
            None,
            4,
            8,
            |done: Option<Vec<usize>>| {
                back.extend(done);
                if std::mem::replace(&mut given, true) {
                    Vec::new()
                } else {
                    vec![vec![], vec![1, 2, 3], vec![]]
                }
            },
            |&i: &usize| i * 2,
        );
        assert_eq!(back, vec![vec![], vec![2, 4, 6], vec![]]);
    }

    #[test]
    fn a_panicking_unit_reaches_the_caller_on_any_thread_count() {
        let items: Vec<usize> = (0..200).collect();
        for threads in [1, 2, 3] {
            let pool = thread_pool(threads);
            // Slow units beside the one that panics, so that the caller is waiting for it.
            let c = cache();
            let run = std::panic::AssertUnwindSafe(|| {
                pool.install(|| {
                    run_units(Some(&c), &items, 4, 8, |&i| {
                        assert!(i != 37, "unit 9 fails");
                        std::thread::sleep(std::time::Duration::from_micros(50));
                        i
                    })
                })
            });
            assert!(std::panic::catch_unwind(run).is_err(), "{threads} threads");
        }
    }
}
