//! The `rpict` loop: a view's pixels traced in parallel, with RADIANCE's adaptive sampling,
//! and handed out as finished scanlines, top row first.
//!
//! Sampling (`-ps`, `-pt`) follows RADIANCE's scheme: pixels are traced on a grid of
//! spacing `-ps` (rows 0, s, 2s, ... from the top, and the last row; the same for columns).
//! Between two traced neighbours, first along each traced row and then down each column,
//! the gap is filled by linear interpolation unless the two values differ by more than the
//! threshold `-pt` in some channel (RADIANCE's `bigdiff`: |a - b| > t * the other), in
//! which case the middle pixel is traced and both halves are treated the same way. With
//! `-ps 1` every pixel is traced.
//!
//! Every pixel's randomness (jitter, and the tracer's stream through
//! [`TraceRequest::sample_index`]) is keyed by the pixel index, and which pixels are traced
//! depends only on traced values, so the picture does not depend on the thread count.
//! The parallel steps (a traced row's grid pixels, the gaps refined along it, the columns
//! filled between two traced rows) are the stages of one pipeline
//! ([`super::irrcache::run_stages`]), each run as waves of `WAVE_UNITS` units of
//! [`UNIT_PIXELS`], so with an irradiance cache the cache, too, fills the same way on any
//! thread count. The steps come one row ahead ([`StageOrder::Pipelined`]): each needs the
//! results of the step two before it only, so threads go on with the next step while one
//! finishes.

use super::counter::count_rays;
use super::irrcache::run_stages;
use super::tracer::{RayTracer, TraceRequest};
use crate::geom::Ray;
use crate::material::Rgb;
use crate::sampling::{stream, uniform};
use crate::view::{pixel_position, Camera};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};

/// Sample-stream domain of pixel jitter.
const JITTER_DOMAIN: u64 = 0x6a69_7474;

/// Pixels (or columns, or gaps) traced in order by one unit of a cache wave.
pub const UNIT_PIXELS: usize = 4;
/// Units per cache wave: units of one wave cannot use each other's new records, so
/// larger waves duplicate records (the second ambient level's, spread over the scene),
/// smaller ones leave the threads less to balance (measured in docs/irrcache.md).
const WAVE_UNITS: usize = 8;

/// How to sample the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PictureOptions {
    /// Resolution after fitting to the view (see [`Camera::fit_resolution`]).
    pub xres: usize,
    pub yres: usize,
    /// `-pj`: pixel jitter, 0 (pixel centres) to 1 (anywhere in the pixel).
    pub jitter: f64,
    /// `-ps`: sample spacing in pixels (1: trace every pixel).
    pub sample_spacing: usize,
    /// `-pt`: relative difference above which a gap is sampled rather than interpolated.
    pub threshold: f64,
    /// `-i`: irradiance at the surfaces seen.
    pub irradiance: bool,
    /// Seed of the jitter streams.
    pub seed: u64,
}

impl Default for PictureOptions {
    /// `rpict -defaults` (512 x 512, -pj 0.67, -ps 4, -pt 0.05).
    fn default() -> Self {
        PictureOptions {
            xres: 512,
            yres: 512,
            jitter: 0.67,
            sample_spacing: 4,
            threshold: 0.05,
            irradiance: false,
            seed: 0,
        }
    }
}

/// Progress after a band of rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Rows handed to the sink so far.
    pub rows_done: usize,
    pub rows: usize,
    /// Rays traced so far: primary, shadow, ambient and specular (RADIANCE's count).
    pub rays: u64,
}

impl Progress {
    /// Percentage done, as rpict's reports give it.
    pub fn percent(&self) -> f64 {
        if self.rows == 0 {
            100.0
        } else {
            100.0 * self.rows_done as f64 / self.rows as f64
        }
    }
}

/// What a render did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Rays traced (every ray sent into the scene, as RADIANCE counts them; at least one
    /// per pixel sampled).
    pub rays: u64,
}

/// Renders the picture: `emit(row_from_top, pixels)` receives each finished row in order,
/// `progress` is called after each band. Runs on the current rayon pool.
pub fn render<E>(
    tracer: &dyn RayTracer,
    camera: &Camera,
    opts: &PictureOptions,
    emit: impl FnMut(usize, &[[f32; 3]]) -> Result<(), E>,
    progress: impl FnMut(Progress),
) -> Result<RenderStats, E> {
    render_in_order(tracer, camera, opts, STAGE_ORDER, emit, progress)
}

/// [`render`] with the parallel steps in `order`.
fn render_in_order<E>(
    tracer: &dyn RayTracer,
    camera: &Camera,
    opts: &PictureOptions,
    order: StageOrder,
    mut emit: impl FnMut(usize, &[[f32; 3]]) -> Result<(), E>,
    mut progress: impl FnMut(Progress),
) -> Result<RenderStats, E> {
    let (xres, yres) = (opts.xres, opts.yres);
    let sampler = Sampler {
        tracer,
        camera,
        opts,
        rays: AtomicU64::new(0),
    };
    if xres == 0 || yres == 0 {
        return Ok(RenderStats::default());
    }
    let step = opts.sample_spacing.max(1);
    let mut bands = Bands::new(xres, yres, step, order);
    let mut sink = Sink {
        out: vec![[0f32; 3]; xres],
        emit: &mut emit,
        failure: None,
    };
    let source = |done: Option<Vec<(Vec<Rgb>, u64)>>| {
        if let Some(results) = done {
            sampler.count(results.iter().map(|r| r.1));
            if bands.commit(results, &mut |row, line| sink.deliver(row, line)) {
                progress(Progress {
                    rows_done: bands.rows_done,
                    rows: yres,
                    rays: sampler.rays.load(Ordering::Relaxed),
                });
            }
        }
        if sink.failure.is_some() {
            return Vec::new(); // finish what runs, start nothing more
        }
        bands.next_stages()
    };
    run_stages(
        tracer.irradiance_cache(),
        UNIT_PIXELS,
        WAVE_UNITS,
        source,
        |job: &Job| sampler.job(job),
    );
    bands.finish(&mut |row, line| sink.deliver(row, line));
    if let Some(e) = sink.failure {
        return Err(e);
    }
    let rays = sampler.rays.load(Ordering::Relaxed);
    progress(Progress {
        rows_done: bands.rows_done,
        rows: yres,
        rays,
    });
    Ok(RenderStats { rays })
}

/// Where finished rows go: the caller's `emit`, and its first error.
struct Sink<'a, E, W> {
    out: Vec<[f32; 3]>,
    emit: &'a mut W,
    failure: Option<E>,
}

impl<E, W: FnMut(usize, &[[f32; 3]]) -> Result<(), E>> Sink<'_, E, W> {
    fn deliver(&mut self, row: usize, line: &[Rgb]) {
        if self.failure.is_some() {
            return;
        }
        for (o, c) in self.out.iter_mut().zip(line) {
            *o = [c.r as f32, c.g as f32, c.b as f32];
        }
        if let Err(e) = (self.emit)(row, &self.out) {
            self.failure = Some(e);
        }
    }
}

/// The order of the parallel steps of the adaptive sampler, which the cache's fill (and
/// so the picture, within noise) depends on; see [`Bands`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StageOrder {
    /// Row by row: traced row `i`'s grid pixels, its gaps, then the columns between rows
    /// `i - 1` and `i` (sessions 1-5).
    RowByRow,
    /// One row ahead: traced row `i`'s grid pixels, the columns between rows `i - 2` and
    /// `i - 1`, row `i`'s gaps. Every step then depends on the results of the step two
    /// before it, not the one just before, so threads never wait at a step's end.
    Pipelined,
}

/// The order rpict uses.
pub const STAGE_ORDER: StageOrder = StageOrder::Pipelined;

/// One job of a parallel step: a grid pixel, a gap along a traced row, or a column
/// between two traced rows (with the known values at its ends).
#[derive(Clone, Copy, Debug)]
enum Job {
    Pixel {
        x: usize,
        row: usize,
    },
    Gap {
        row: usize,
        a: usize,
        b: usize,
        ends: [Rgb; 2],
    },
    Column {
        x: usize,
        top: usize,
        gap: usize,
        ends: [Rgb; 2],
    },
}

/// A parallel step, by traced row index (`Columns(i)`: between traced rows `i - 1` and `i`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Grid(usize),
    Gaps(usize),
    Columns(usize),
}

/// The adaptive sampler's bookkeeping between parallel steps: which steps come in which
/// order, which may start (their inputs known), the traced rows so far, and the rows
/// handed out.
struct Bands {
    xres: usize,
    /// Traced rows, top down.
    rows: Vec<usize>,
    grid_columns: Vec<usize>,
    /// Every step in the definition's order, the next one to give, those given.
    order: Vec<Step>,
    next: usize,
    given: VecDeque<Step>,
    /// Per traced row: its line (grid pixels, then the gaps), and which steps are done.
    lines: Vec<Option<Vec<Rgb>>>,
    grid_done: Vec<bool>,
    gaps_done: Vec<bool>,
    /// The next traced row to hand out, and rows handed out.
    emitted: usize,
    rows_done: usize,
}

impl Bands {
    fn new(xres: usize, yres: usize, step: usize, order: StageOrder) -> Bands {
        let rows = grid(yres, step);
        let n = rows.len();
        let gaps = step > 1;
        let mut steps = Vec::with_capacity(3 * n);
        match order {
            StageOrder::RowByRow => {
                for i in 0..n {
                    steps.push(Step::Grid(i));
                    if gaps {
                        steps.push(Step::Gaps(i));
                    }
                    if i > 0 {
                        steps.push(Step::Columns(i));
                    }
                }
            }
            StageOrder::Pipelined => {
                // G0 G1 P0 P1, then G(i) C(i-1) P(i) for each further row, then the last
                // columns: each step two after the one it needs (the last excepted).
                let first = n.min(2);
                steps.extend((0..first).map(Step::Grid));
                if gaps {
                    steps.extend((0..first).map(Step::Gaps));
                }
                for i in 2..n {
                    steps.push(Step::Grid(i));
                    steps.push(Step::Columns(i - 1));
                    if gaps {
                        steps.push(Step::Gaps(i));
                    }
                }
                if n >= 2 {
                    steps.push(Step::Columns(n - 1));
                }
            }
        }
        Bands {
            xres,
            grid_columns: grid(xres, step),
            order: steps,
            next: 0,
            given: VecDeque::new(),
            lines: vec![None; n],
            grid_done: vec![false; n],
            gaps_done: vec![!gaps; n],
            rows,
            emitted: 0,
            rows_done: 0,
        }
    }

    fn line_done(&self, i: usize) -> bool {
        self.grid_done[i] && self.gaps_done[i]
    }

    fn ready(&self, s: Step) -> bool {
        match s {
            Step::Grid(_) => true,
            Step::Gaps(i) => self.grid_done[i],
            Step::Columns(i) => self.line_done(i - 1) && self.line_done(i),
        }
    }

    /// The steps that may be given now, in order (none past one that may not).
    fn next_stages(&mut self) -> Vec<Vec<Job>> {
        let mut stages = Vec::new();
        while let Some(&s) = self.order.get(self.next) {
            if !self.ready(s) {
                break;
            }
            self.next += 1;
            self.given.push_back(s);
            stages.push(self.jobs(s));
        }
        stages
    }

    fn jobs(&self, s: Step) -> Vec<Job> {
        match s {
            Step::Grid(i) => {
                let row = self.rows[i];
                let xs = &self.grid_columns;
                xs.iter().map(|&x| Job::Pixel { x, row }).collect()
            }
            Step::Gaps(i) => {
                let row = self.rows[i];
                let line = self.lines[i].as_deref().unwrap_or_default();
                self.grid_columns
                    .windows(2)
                    .map(|w| Job::Gap {
                        row,
                        a: w[0],
                        b: w[1],
                        ends: [line[w[0]], line[w[1]]],
                    })
                    .collect()
            }
            Step::Columns(i) => {
                let (top, bottom) = (self.rows[i - 1], self.rows[i]);
                let gap = bottom - top;
                if gap <= 1 {
                    return Vec::new();
                }
                let above = self.lines[i - 1].as_deref().unwrap_or_default();
                let below = self.lines[i].as_deref().unwrap_or_default();
                (0..self.xres.min(above.len()).min(below.len()))
                    .map(|x| Job::Column {
                        x,
                        top,
                        gap,
                        ends: [above[x], below[x]],
                    })
                    .collect()
            }
        }
    }

    /// Takes the results of the oldest given step; hands out the rows it completes.
    /// Returns whether it completed a band (a traced row and the rows below it).
    fn commit(
        &mut self,
        results: Vec<(Vec<Rgb>, u64)>,
        deliver: &mut impl FnMut(usize, &[Rgb]),
    ) -> bool {
        let Some(s) = self.given.pop_front() else {
            return false;
        };
        match s {
            Step::Grid(i) => {
                let mut line = vec![Rgb::BLACK; self.xres];
                for (&x, (v, _)) in self.grid_columns.iter().zip(&results) {
                    line[x] = v.first().copied().unwrap_or(Rgb::BLACK);
                }
                self.lines[i] = Some(line);
                self.grid_done[i] = true;
                false
            }
            Step::Gaps(i) => {
                if let Some(line) = self.lines[i].as_mut() {
                    for (w, (seg, _)) in self.grid_columns.windows(2).zip(&results) {
                        line[w[0]..=w[1]].copy_from_slice(seg);
                    }
                }
                self.gaps_done[i] = true;
                false
            }
            Step::Columns(i) => {
                let top = self.rows[i - 1];
                self.emit_traced(i - 1, deliver);
                let gap = self.rows[i] - top;
                let mut between = vec![Rgb::BLACK; self.xres];
                for k in 1..gap {
                    for (b, (col, _)) in between.iter_mut().zip(&results) {
                        *b = col[k];
                    }
                    deliver(top + k, &between);
                    self.rows_done += 1;
                }
                true
            }
        }
    }

    /// Hands out traced row `i` (and drops its line, no longer needed).
    fn emit_traced(&mut self, i: usize, deliver: &mut impl FnMut(usize, &[Rgb])) {
        if let Some(line) = self.lines[i].take() {
            deliver(self.rows[i], &line);
            self.rows_done += 1;
        }
        self.emitted = i + 1;
    }

    /// Hands out the last traced row once everything is done.
    fn finish(&mut self, deliver: &mut impl FnMut(usize, &[Rgb])) {
        if let Some(last) = self.rows.len().checked_sub(1) {
            if self.emitted == last && self.next == self.order.len() && self.given.is_empty() {
                self.emit_traced(last, deliver);
            }
        }
    }
}

/// Grid positions 0, step, 2 step, ... and always the last index `n - 1`.
fn grid(n: usize, step: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(step).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// RADIANCE's `bigdiff`: some channel of `a` and `b` differs by more than `t` times the
/// other's value.
pub fn big_difference(a: Rgb, b: Rgb, t: f64) -> bool {
    let (a, b) = (a.to_array(), b.to_array());
    (0..3).any(|i| a[i] - b[i] > t * b[i] || b[i] - a[i] > t * a[i])
}

struct Sampler<'a> {
    tracer: &'a dyn RayTracer,
    camera: &'a Camera,
    opts: &'a PictureOptions,
    /// Rays of the committed work (every ray, as RADIANCE's `nrays`): units count theirs in
    /// their results, since a speculative unit may run twice (see `irrcache::run_units`).
    rays: AtomicU64,
}

impl Sampler<'_> {
    fn count(&self, rays: impl Iterator<Item = u64>) {
        self.rays.fetch_add(rays.sum(), Ordering::Relaxed);
    }

    /// Traces pixel (`x`, `row` from the top), adding the rays it sent to `rays`.
    fn pixel(&self, x: usize, row: usize, rays: &mut u64) -> Rgb {
        let o = self.opts;
        let index = (row * o.xres + x) as u64;
        let jitter = if o.jitter > 0.0 {
            let mut rng = stream(o.seed, JITTER_DOMAIN, index);
            let mut j = || 0.5 + o.jitter * (uniform(&mut rng) - 0.5);
            (j(), j())
        } else {
            (0.5, 0.5)
        };
        let (px, py) = pixel_position(x, row, o.xres, o.yres, jitter);
        let Some(view_ray) = self.camera.ray(px, py) else {
            return Rgb::BLACK; // outside a fisheye's circle
        };
        let request = TraceRequest {
            irradiance_at_hit: o.irradiance,
            sample_index: index,
        };
        let ray = Ray::new(view_ray.origin, view_ray.direction);
        // The aft clipping plane: nothing beyond it is seen (black where nothing is nearer).
        // Every ray the pixel sends counts (RADIANCE's `nrays`), at least the primary one
        // (tracers that do not count report none).
        let (value, traced) = count_rays(|| match view_ray.max_distance {
            Some(aft) => self.tracer.trace_within(&ray, &request, aft).value,
            None => self.tracer.trace(&ray, &request).value,
        });
        *rays += traced.max(1);
        value
    }

    /// One job of a parallel step: its pixels (the grid pixel; the gap or column with its
    /// ends) and the rays it traced.
    fn job(&self, job: &Job) -> (Vec<Rgb>, u64) {
        let mut rays = 0;
        let values = match *job {
            Job::Pixel { x, row } => vec![self.pixel(x, row, &mut rays)],
            Job::Gap { row, a, b, ends } => {
                let mut seg = vec![Rgb::BLACK; b - a + 1];
                seg[0] = ends[0];
                seg[b - a] = ends[1];
                self.fill(&mut seg, 0, b - a, |i| (a + i, row), &mut rays);
                seg
            }
            Job::Column { x, top, gap, ends } => {
                let mut col = vec![Rgb::BLACK; gap + 1];
                col[0] = ends[0];
                col[gap] = ends[1];
                self.fill(&mut col, 0, gap, |i| (x, top + i), &mut rays);
                col
            }
        };
        (values, rays)
    }

    /// Fills `seg[lo+1..hi]` from the known ends `seg[lo]`, `seg[hi]`: interpolated, or,
    /// where the ends differ too much, by tracing the middle and recursing.
    /// `at(i)` is the pixel (column, row from top) of segment position `i`; primary rays
    /// are added to `rays`.
    fn fill(
        &self,
        seg: &mut [Rgb],
        lo: usize,
        hi: usize,
        at: impl Fn(usize) -> (usize, usize) + Copy,
        rays: &mut u64,
    ) {
        if hi - lo <= 1 {
            return;
        }
        let (a, b) = (seg[lo], seg[hi]);
        if big_difference(a, b, self.opts.threshold) {
            let mid = (lo + hi) / 2;
            let (x, y) = at(mid);
            seg[mid] = self.pixel(x, y, rays);
            self.fill(seg, lo, mid, at, rays);
            self.fill(seg, mid, hi, at, rays);
        } else {
            let n = (hi - lo) as f64;
            for (k, v) in seg[lo + 1..hi].iter_mut().enumerate() {
                let t = (k + 1) as f64 / n;
                *v = a * (1.0 - t) + b * t;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::analytic::AnalyticTracer;
    use crate::view::View;

    fn picture(opts: &PictureOptions, threads: usize, noise: f64) -> (Vec<[f32; 3]>, RenderStats) {
        picture_in_order(opts, threads, noise, STAGE_ORDER)
    }

    fn picture_in_order(
        opts: &PictureOptions,
        threads: usize,
        noise: f64,
        order: StageOrder,
    ) -> (Vec<[f32; 3]>, RenderStats) {
        let camera = View::parse("-vp 0 0 1 -vd 0 1 -0.2 -vh 60 -vv 45")
            .unwrap()
            .setup()
            .unwrap();
        let tracer = AnalyticTracer {
            noise,
            ..AnalyticTracer::default()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut pixels = Vec::new();
        let mut next_row = 0;
        let stats = pool
            .install(|| {
                render_in_order::<()>(
                    &tracer,
                    &camera,
                    opts,
                    order,
                    |row, line| {
                        assert_eq!(row, next_row, "rows arrive top down");
                        next_row += 1;
                        pixels.extend_from_slice(line);
                        Ok(())
                    },
                    |_| {},
                )
            })
            .unwrap();
        assert_eq!(next_row, opts.yres);
        (pixels, stats)
    }

    #[test]
    fn full_sampling_traces_every_pixel() {
        let opts = PictureOptions {
            xres: 37,
            yres: 23,
            sample_spacing: 1,
            ..PictureOptions::default()
        };
        let (px, stats) = picture(&opts, 1, 0.05);
        assert_eq!(px.len(), 37 * 23);
        assert_eq!(stats.rays, 37 * 23);
    }

    #[test]
    fn adaptive_sampling_traces_fewer_and_refines_edges() {
        let base = PictureOptions {
            xres: 64,
            yres: 48,
            jitter: 0.0,
            ..PictureOptions::default()
        };
        let full = picture(
            &PictureOptions {
                sample_spacing: 1,
                ..base
            },
            1,
            0.0,
        );
        let coarse = picture(
            &PictureOptions {
                sample_spacing: 8,
                threshold: 1e9,
                ..base
            },
            1,
            0.0,
        );
        let refined = picture(
            &PictureOptions {
                sample_spacing: 8,
                threshold: 0.05,
                ..base
            },
            1,
            0.0,
        );
        // Grid alone: 9 x 7 traced samples (every 8th plus the last row and column).
        assert_eq!(coarse.1.rays, 9 * 7);
        assert!(refined.1.rays > coarse.1.rays && refined.1.rays < full.1.rays);
        // Traced samples are exact: the grid pixels agree with full sampling.
        for &y in &grid(48, 8) {
            for &x in &grid(64, 8) {
                assert_eq!(coarse.0[y * 64 + x], full.0[y * 64 + x]);
            }
        }
        // Refinement brings the picture closer to the full one.
        let err = |p: &[[f32; 3]]| -> f64 {
            p.iter()
                .zip(&full.0)
                .map(|(a, b)| (a[0] - b[0]).abs() as f64)
                .sum()
        };
        assert!(err(&refined.0) < err(&coarse.0));
    }

    #[test]
    fn same_picture_on_one_and_two_threads() {
        let opts = PictureOptions {
            xres: 40,
            yres: 30,
            ..PictureOptions::default()
        };
        assert_eq!(picture(&opts, 1, 0.05), picture(&opts, 2, 0.05));
    }

    #[test]
    fn bigdiff_is_relative_to_the_other_value() {
        assert!(!big_difference(Rgb::gray(1.0), Rgb::gray(1.04), 0.05));
        assert!(big_difference(Rgb::gray(1.0), Rgb::gray(1.06), 0.05));
        assert!(big_difference(Rgb::gray(0.0), Rgb::gray(1e-3), 0.05));
    }

    #[test]
    fn both_step_orders_sample_the_same_pixels() {
        // Without a cache the order of the steps changes nothing: the same pixels traced,
        // the same rows handed out, for grids with and without gaps, a last row or column
        // off the grid, and one traced row only.
        for (xres, yres, spacing) in [(40, 30, 4), (37, 23, 8), (9, 1, 4), (1, 9, 4), (13, 7, 1)] {
            let opts = PictureOptions {
                xres,
                yres,
                sample_spacing: spacing,
                ..PictureOptions::default()
            };
            let want = picture_in_order(&opts, 1, 0.05, StageOrder::RowByRow);
            for threads in [1, 2] {
                let got = picture_in_order(&opts, threads, 0.05, StageOrder::Pipelined);
                assert_eq!(
                    got, want,
                    "{xres} x {yres}, -ps {spacing}, {threads} threads"
                );
            }
        }
    }

    #[test]
    fn a_failed_write_stops_the_render() {
        let camera = View::parse("-vp 0 0 1 -vd 0 1 -0.2 -vh 60 -vv 45")
            .unwrap()
            .setup()
            .unwrap();
        let tracer = AnalyticTracer::default();
        let opts = PictureOptions {
            xres: 16,
            yres: 64,
            ..PictureOptions::default()
        };
        let mut rows = 0;
        let r = render(
            &tracer,
            &camera,
            &opts,
            |_, _| {
                rows += 1;
                if rows == 3 {
                    Err("disk full")
                } else {
                    Ok(())
                }
            },
            |_| {},
        );
        assert_eq!(r, Err("disk full"));
        assert_eq!(rows, 3, "nothing emitted after the error");
    }
}
