//! The `rtrace` loop: rays read from a stream, traced in parallel, results written in input
//! order as RADIANCE's `rtrace` writes them.
//!
//! Input is six numbers a ray (origin, direction) in ASCII (`-fa`), native `float` (`-ff`)
//! or `double` (`-fd`). Each ray's output is the fields of an [`OutputSpec`] (`-o`), in
//! ASCII (`%e` and a tab per value, a newline per ray), binary float/double, or 4-byte RGBE
//! (`-fc`, value only). Rays are gathered into chunks of bounded size, each traced in
//! parallel as one stage of [`run_stages`] while the next is read, so memory stays bounded
//! and output order is the input order whatever the thread count. A zero direction writes
//! an empty record and (as RADIANCE does) flushes the output if anything was written since
//! the last flush; `-x`/`-y` set the flush interval
//! and the number of records to read. A flush writes the rays read so far at once, so a
//! program feeding rays one at a time with `-x 1` (or zero directions) gets each answer
//! before it sends the next.

use super::irrcache::run_stages;
use super::tracer::{HitSummary, MirrorSplit, RayResult, RayTracer, TraceRequest};
use crate::geom::Ray;
use crate::material::Rgb;
use crate::picture::cfmt::format_e;
use crate::picture::to_rgbe;
use glam::DVec3;
use std::collections::VecDeque;
use std::io::{self, BufRead, Write};

/// RADIANCE's "infinite" distance, printed for rays that leave the scene (`FHUGE`).
pub const FHUGE: f64 = 1e10;

/// Rays traced together before their results are written (unless a flush comes first).
pub const DEFAULT_CHUNK: usize = 4096;

/// Rays traced in order by one unit of an irradiance-cache wave, and units per wave.
/// Units are taken spread over the chunk (`irrcache::wave`), so a wave's units rarely
/// want the same record; on a 10,000-point grid, units of 2 made 9 % fewer records
/// than units of 4 (1,673 against 1,839) and ran 10 % faster, at an error still below
/// RADIANCE's (docs/irrcache.md, "Session 8").
const UNIT_RAYS: usize = 2;
const WAVE_UNITS: usize = 16;

/// How far RADIANCE moves a sensor point (`-I`) along its normal before sampling.
const SENSOR_OFFSET: f64 = 1.1e-4;

/// The distance RADIANCE pretends a sensor ray (`-I`) travelled to its surface.
const SENSOR_DISTANCE: f64 = 1e-5;

/// Errors of the rtrace loop. Input errors name the line (ASCII) or ray (binary).
#[derive(Debug, thiserror::Error)]
pub enum RtraceError {
    #[error("input line {line}: bad ray value \"{word}\" (expected a number)")]
    BadNumber { line: usize, word: String },
    #[error("input line {line}: input ends in the middle of a ray ({got} of 6 values)")]
    PartialAsciiRay { line: usize, got: usize },
    #[error("input ray {ray}: input ends in the middle of a ray ({got} of {expected} bytes)")]
    PartialBinaryRay {
        ray: u64,
        got: usize,
        expected: usize,
    },
    #[error("unexpected EOF on input ({missing} of {expected} records missing)")]
    UnexpectedEof { missing: u64, expected: u64 },
    #[error("output value '{0}' is not yet supported (the tracer does not report it)")]
    UnsupportedOutput(char),
    #[error("trace output (-o...{0}...) is not yet supported")]
    TraceMode(char),
    #[error("unknown output value '{0}' in -o (expected some of o d v V w W l L c p n N s m M ~)")]
    UnknownOutput(char),
    #[error("color format with value output only (-fc needs -ov)")]
    ColorNeedsValue,
    #[error("reading rays: {0}")]
    Read(#[source] io::Error),
    #[error("write error: {0}")]
    Write(#[source] io::Error),
}

/// Input number format (`-f?`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFormat {
    Ascii,
    Float,
    Double,
}

/// Output format (`-f?o`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    Ascii,
    Float,
    Double,
    /// 4-byte RGBE pixels (value only).
    Color,
}

impl InputFormat {
    /// The format for a `-f` letter.
    pub fn from_letter(c: char) -> Option<Self> {
        Some(match c {
            'a' => InputFormat::Ascii,
            'f' => InputFormat::Float,
            'd' => InputFormat::Double,
            _ => return None,
        })
    }

    pub fn letter(self) -> char {
        match self {
            InputFormat::Ascii => 'a',
            InputFormat::Float => 'f',
            InputFormat::Double => 'd',
        }
    }

    /// RADIANCE's name for the format (`FORMAT=` and `-defaults`).
    pub fn name(self) -> &'static str {
        OutputFormat::from(self).name()
    }
}

impl From<InputFormat> for OutputFormat {
    fn from(f: InputFormat) -> Self {
        match f {
            InputFormat::Ascii => OutputFormat::Ascii,
            InputFormat::Float => OutputFormat::Float,
            InputFormat::Double => OutputFormat::Double,
        }
    }
}

impl OutputFormat {
    /// The format for an output letter of `-f`.
    pub fn from_letter(c: char) -> Option<Self> {
        Some(match c {
            'c' => OutputFormat::Color,
            c => InputFormat::from_letter(c)?.into(),
        })
    }

    pub fn letter(self) -> char {
        match self {
            OutputFormat::Ascii => 'a',
            OutputFormat::Float => 'f',
            OutputFormat::Double => 'd',
            OutputFormat::Color => 'c',
        }
    }

    /// RADIANCE's name for the format, as the `FORMAT=` header line gives it.
    pub fn name(self) -> &'static str {
        match self {
            OutputFormat::Ascii => "ascii",
            OutputFormat::Float => "float",
            OutputFormat::Double => "double",
            OutputFormat::Color => "32-bit_rle_rgbe",
        }
    }
}

/// One value of `-o`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputField {
    /// `o`: ray origin.
    Origin,
    /// `d`: unit direction.
    Direction,
    /// `v`: value (radiance or irradiance).
    Value,
    /// `V`: contribution (value times coefficient; the value itself for primary rays).
    Contribution,
    /// `w`: ray weight (1 for primary rays).
    Weight,
    /// `W`: colour coefficient (1 1 1 for primary rays).
    Coefficient,
    /// `l`: effective length.
    EffectiveLength,
    /// `L`: distance to the first intersection.
    Distance,
    /// `c`: local (u, v) coordinates.
    LocalCoords,
    /// `p`: intersection point.
    Point,
    /// `n`: perturbed normal.
    Normal,
    /// `N`: unperturbed normal.
    GeometricNormal,
    /// `s`: surface name.
    Surface,
    /// `m`: modifier name.
    Modifier,
    /// `M`: material name.
    Material,
    /// `r`: mirrored value contribution.
    Mirrored,
    /// `x`: unmirrored value contribution.
    Unmirrored,
    /// `R`: mirrored ray length.
    MirroredLength,
    /// `X`: unmirrored ray length.
    UnmirroredLength,
    /// `~`: a tilde and a tab.
    Tilde,
}

impl OutputField {
    /// The field for a `-o` letter, or the error explaining why there is none.
    pub fn from_letter(c: char) -> Result<Self, RtraceError> {
        use OutputField::*;
        Ok(match c {
            'o' => Origin,
            'd' => Direction,
            'v' => Value,
            'V' => Contribution,
            'w' => Weight,
            'W' => Coefficient,
            'l' => EffectiveLength,
            'L' => Distance,
            'c' => LocalCoords,
            'p' => Point,
            'n' => Normal,
            'N' => GeometricNormal,
            's' => Surface,
            'm' => Modifier,
            'M' => Material,
            '~' => Tilde,
            'r' => Mirrored,
            'x' => Unmirrored,
            'R' => MirroredLength,
            'X' => UnmirroredLength,
            't' | 'T' => return Err(RtraceError::TraceMode(c)),
            c => return Err(RtraceError::UnknownOutput(c)),
        })
    }

    /// The word RADIANCE's `-defaults` prints for the field.
    pub fn description(self) -> &'static str {
        use OutputField::*;
        match self {
            Origin => "origin",
            Direction => "direction",
            Value => "value",
            Contribution => "contribution",
            Weight => "weight",
            Coefficient => "coefficient",
            EffectiveLength => "length",
            Distance => "first_length",
            LocalCoords => "local",
            Point => "point",
            Normal => "normal",
            GeometricNormal => "unperturbed_normal",
            Surface => "surface",
            Modifier => "modifier",
            Material => "material",
            Mirrored => "mirrored",
            Unmirrored => "unmirrored",
            MirroredLength => "mirrored_length",
            UnmirroredLength => "unmirrored_length",
            Tilde => "tilde",
        }
    }
}

/// A parsed `-o` specification.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSpec {
    pub text: String,
    pub fields: Vec<OutputField>,
}

impl OutputSpec {
    /// Parses the letters after `-o`.
    pub fn parse(spec: &str) -> Result<Self, RtraceError> {
        let fields = spec
            .chars()
            .map(OutputField::from_letter)
            .collect::<Result<_, _>>()?;
        Ok(OutputSpec {
            text: spec.to_string(),
            fields,
        })
    }

    /// True when a ray needs tracing (not only its origin and direction printed).
    fn needs_trace(&self) -> bool {
        self.fields
            .iter()
            .any(|f| !matches!(f, OutputField::Origin | OutputField::Direction))
    }

    /// True when `r x R X` are asked for.
    fn needs_mirror_split(&self) -> bool {
        self.fields.iter().any(|f| {
            use OutputField::*;
            matches!(f, Mirrored | Unmirrored | MirroredLength | UnmirroredLength)
        })
    }
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            text: "v".into(),
            fields: vec![OutputField::Value],
        }
    }
}

/// Everything the loop needs besides the tracer and streams.
#[derive(Debug, Clone)]
pub struct RtraceOptions {
    pub input: InputFormat,
    pub output: OutputFormat,
    pub spec: OutputSpec,
    /// `-I`: rays are sensor points and normals; the value is the irradiance there.
    pub sensor_irradiance: bool,
    /// `-i`: irradiance at the first surface hit.
    pub irradiance_at_hit: bool,
    /// `-x`: flush interval (records per scanline).
    pub xres: u64,
    /// `-y`: scanlines to read before stopping (0: to the end of input).
    pub yres: u64,
    /// Rays traced per parallel batch.
    pub chunk: usize,
    /// Flush after every record, as C's line-buffered standard output does on a terminal
    /// (the binary sets it when its output is one).
    pub flush_each: bool,
}

impl Default for RtraceOptions {
    fn default() -> Self {
        RtraceOptions {
            input: InputFormat::Ascii,
            output: OutputFormat::Ascii,
            spec: OutputSpec::default(),
            sensor_irradiance: false,
            irradiance_at_hit: false,
            xres: 0,
            yres: 0,
            chunk: DEFAULT_CHUNK,
            flush_each: false,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RtraceStats {
    /// Records written (traced rays and empty records).
    pub records: u64,
    /// Rays traced.
    pub traced: u64,
    /// Every ray sent into the scene for them (shadow, ambient, specular too: RADIANCE's
    /// count; at least one per traced ray).
    pub rays: u64,
}

/// One input ray: origin and direction as given (not normalised).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputRay {
    pub origin: DVec3,
    pub direction: DVec3,
}

/// Reads rays in one of rtrace's input formats.
pub struct RayReader<R: BufRead> {
    reader: R,
    format: InputFormat,
    /// Line number of the last line read (ASCII).
    line: usize,
    /// Words of the current line not yet used (reversed, so `pop` takes the next one).
    words: Vec<String>,
    rays: u64,
}

impl<R: BufRead> RayReader<R> {
    pub fn new(reader: R, format: InputFormat) -> Self {
        RayReader {
            reader,
            format,
            line: 0,
            words: Vec::new(),
            rays: 0,
        }
    }

    /// The next ray, `None` at the end of input.
    pub fn next_ray(&mut self) -> Result<Option<InputRay>, RtraceError> {
        let v = match self.format {
            InputFormat::Ascii => self.next_ascii()?,
            InputFormat::Float => self.next_binary::<4>(|b| f32::from_ne_bytes(b) as f64)?,
            InputFormat::Double => self.next_binary::<8>(f64::from_ne_bytes)?,
        };
        Ok(v.map(|v| {
            self.rays += 1;
            InputRay {
                origin: DVec3::new(v[0], v[1], v[2]),
                direction: DVec3::new(v[3], v[4], v[5]),
            }
        }))
    }

    fn next_word(&mut self) -> Result<Option<String>, RtraceError> {
        loop {
            if let Some(w) = self.words.pop() {
                return Ok(Some(w));
            }
            let mut text = String::new();
            let n = self
                .reader
                .read_line(&mut text)
                .map_err(RtraceError::Read)?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            self.words = text.split_whitespace().rev().map(String::from).collect();
        }
    }

    fn next_ascii(&mut self) -> Result<Option<[f64; 6]>, RtraceError> {
        let mut v = [0.0; 6];
        for (i, slot) in v.iter_mut().enumerate() {
            let Some(word) = self.next_word()? else {
                if i == 0 {
                    return Ok(None);
                }
                return Err(RtraceError::PartialAsciiRay {
                    line: self.line,
                    got: i,
                });
            };
            *slot = word.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or(
                RtraceError::BadNumber {
                    line: self.line,
                    word,
                },
            )?;
        }
        Ok(Some(v))
    }

    fn next_binary<const N: usize>(
        &mut self,
        decode: impl Fn([u8; N]) -> f64,
    ) -> Result<Option<[f64; 6]>, RtraceError> {
        let mut bytes = vec![0u8; 6 * N];
        let mut got = 0;
        while got < bytes.len() {
            match self.reader.read(&mut bytes[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(RtraceError::Read(e)),
            }
        }
        if got == 0 {
            return Ok(None);
        }
        if got < bytes.len() {
            return Err(RtraceError::PartialBinaryRay {
                ray: self.rays + 1,
                got,
                expected: bytes.len(),
            });
        }
        let mut v = [0.0; 6];
        for (slot, c) in v.iter_mut().zip(bytes.chunks_exact(N)) {
            let mut word = [0u8; N];
            word.copy_from_slice(c);
            *slot = decode(word);
        }
        Ok(Some(v))
    }
}

/// A record waiting to be computed: a ray (with its input index) or an empty record.
#[derive(Clone, Copy)]
enum Pending {
    Ray { ray: InputRay, index: u64 },
    Empty,
}

/// Runs rtrace: reads every ray from `input`, writes results to `output` (after whatever
/// header the caller wrote). Uses the current rayon pool.
///
/// The input is read in chunks of at most `opts.chunk` records, each traced as one stage of
/// [`run_stages`] (waves of units within it, so with an irradiance cache the results do not
/// depend on the thread count); the next chunk is read while one is traced, except after a
/// flush point, whose answers must be out before more input is read.
pub fn run(
    tracer: &dyn RayTracer,
    opts: &RtraceOptions,
    input: impl BufRead,
    mut output: impl Write,
) -> Result<RtraceStats, RtraceError> {
    if opts.output == OutputFormat::Color && opts.spec.fields != [OutputField::Value] {
        return Err(RtraceError::ColorNeedsValue);
    }
    let (x, y) = (opts.xres, opts.yres);
    if x > 0 && y > 0 {
        writeln!(output, "-Y {y} +X {x}").map_err(RtraceError::Write)?;
        output.flush().map_err(RtraceError::Write)?;
    }
    let mut chunks = Chunks::new(RayReader::new(input, opts.input), opts);
    let mut failure = None;
    // Chunks read and not yet written, and whether each ends at a flush point.
    let mut in_flight: VecDeque<bool> = VecDeque::new();
    let source = |done: Option<Vec<(Vec<u8>, u64)>>| {
        if let Some(records) = done {
            let flush = in_flight.pop_front().unwrap_or(false);
            let written = records.iter().try_for_each(|(r, n)| {
                chunks.stats.rays += n;
                output.write_all(r)
            });
            let flushed = written.and_then(|()| if flush { output.flush() } else { Ok(()) });
            if let Err(e) = flushed {
                failure.get_or_insert(RtraceError::Write(e));
            }
        }
        let mut stages = Vec::new();
        // Two chunks in flight keep the threads busy across a chunk's end.
        while failure.is_none() && in_flight.len() < 2 && !in_flight.back().is_some_and(|&f| f) {
            match chunks.next_chunk() {
                Ok(Some((pending, flush))) => {
                    in_flight.push_back(flush);
                    stages.push(pending);
                }
                Ok(None) => break,
                Err(e) => failure = Some(e),
            }
        }
        stages
    };
    run_stages(
        tracer.irradiance_cache(),
        UNIT_RAYS,
        WAVE_UNITS,
        source,
        |p: &Pending| {
            // Each record keeps its own ray count, so only committed work is counted.
            let (record, rays) = super::counter::count_rays(|| compute(tracer, opts, p));
            let rays = match p {
                Pending::Ray { .. } => rays.max(1),
                Pending::Empty => 0,
            };
            let mut buf = Vec::with_capacity(64);
            format_record(&record, opts, &mut buf);
            (buf, rays)
        },
    );
    if let Some(e) = failure {
        return Err(e);
    }
    output.flush().map_err(RtraceError::Write)?;
    if chunks.remaining > 0 {
        return Err(RtraceError::UnexpectedEof {
            missing: chunks.remaining,
            expected: chunks.expected,
        });
    }
    Ok(chunks.stats)
}

/// The input cut into chunks: at most `opts.chunk` records, and a chunk ends at each flush
/// point (after which its output is flushed) and at the last record expected.
struct Chunks<'a, R: BufRead> {
    reader: RayReader<R>,
    opts: &'a RtraceOptions,
    stats: RtraceStats,
    // RADIANCE 6.1's flush bookkeeping (rtrace.c): `expected` records in all (0:
    // unlimited); a countdown of traced rays to the next flush, every `-x` rays (`-x 1`:
    // every ray), none while it is below zero (`-x 0`, or `-x` > 1 with `-y`); and a zero
    // direction flushes whatever was written since the last flush, then restarts the
    // countdown.
    expected: u64,
    remaining: u64,
    restart: i64,
    next_flush: i64,
    unflushed: bool,
    ended: bool,
}

impl<'a, R: BufRead> Chunks<'a, R> {
    fn new(reader: RayReader<R>, opts: &'a RtraceOptions) -> Self {
        let (x, y) = (opts.xres, opts.yres);
        let expected = if x > 1 { x * y } else { y };
        let restart = if y > 0 && x > 1 { 0 } else { x as i64 };
        Chunks {
            reader,
            opts,
            stats: RtraceStats::default(),
            expected,
            remaining: expected,
            restart,
            next_flush: restart,
            unflushed: false,
            ended: false,
        }
    }

    /// The next chunk and whether the output is flushed after it; `None` at the end.
    fn next_chunk(&mut self) -> Result<Option<(Vec<Pending>, bool)>, RtraceError> {
        if self.ended {
            return Ok(None);
        }
        let chunk = self.opts.chunk.max(1);
        let mut pending = Vec::with_capacity(chunk.min(DEFAULT_CHUNK));
        let x = self.opts.xres;
        while let Some(ray) = self.reader.next_ray()? {
            let mut flush_now = false;
            if ray.direction.length_squared() == 0.0 {
                pending.push(Pending::Empty);
                if self.unflushed {
                    flush_now = true;
                    self.next_flush = self.restart;
                    self.unflushed = false;
                }
            } else {
                pending.push(Pending::Ray {
                    ray,
                    index: self.stats.traced,
                });
                self.stats.traced += 1;
                self.next_flush -= 1;
                if self.next_flush == 0 {
                    flush_now = true;
                    self.next_flush = x as i64;
                } else {
                    self.unflushed = true;
                }
            }
            flush_now |= self.opts.flush_each;
            self.stats.records += 1;
            let done = self.remaining > 0 && {
                self.remaining -= 1;
                self.remaining == 0
            };
            self.ended = done;
            if flush_now || done || pending.len() >= chunk {
                return Ok(Some((pending, flush_now)));
            }
        }
        self.ended = true;
        Ok((!pending.is_empty()).then_some((pending, false)))
    }
}

/// A computed record: the ray as RADIANCE reports it and its result.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    pub origin: DVec3,
    pub direction: DVec3,
    pub result: RayResult,
    /// The mirrored split, when `-o` asks for `r x R X` (`None`: nothing mirrored).
    pub mirrored: Option<MirrorSplit>,
}

fn compute(tracer: &dyn RayTracer, opts: &RtraceOptions, p: &Pending) -> Record {
    let Pending::Ray { ray, index } = *p else {
        // RADIANCE's empty record: a zero ray that hit nothing.
        return Record {
            result: RayResult {
                effective_length: f64::INFINITY,
                ..RayResult::default()
            },
            ..Record::default()
        };
    };
    let dir = ray.direction.normalize();
    let request = TraceRequest {
        irradiance_at_hit: opts.irradiance_at_hit,
        sample_index: index,
    };
    if opts.sensor_irradiance {
        // As RADIANCE: the reported ray starts just off the sensor and looks back at it.
        let origin = ray.origin + SENSOR_OFFSET * dir;
        let value = tracer.irradiance(ray.origin, dir, &request);
        return Record {
            origin,
            direction: -dir,
            result: RayResult {
                value,
                hit: Some(HitSummary {
                    distance: SENSOR_DISTANCE,
                    point: origin - SENSOR_DISTANCE * dir,
                    normal: dir,
                    geometric_normal: dir,
                    ..HitSummary::default()
                }),
                effective_length: SENSOR_DISTANCE,
            },
            // As RADIANCE's rayirrad: nothing mirrored, the sensor ray's length unmirrored.
            mirrored: Some(MirrorSplit {
                unmirrored_length: SENSOR_DISTANCE,
                ..MirrorSplit::default()
            }),
        };
    }
    let result = if opts.spec.needs_trace() || opts.output == OutputFormat::Color {
        tracer.trace(&Ray::new(ray.origin, dir), &request)
    } else {
        RayResult::default()
    };
    let mirrored = if opts.spec.needs_mirror_split() {
        // Its second trace is bookkeeping, not rays RADIANCE would count: a scope of its
        // own keeps it out of the record's count.
        super::counter::count_rays(|| tracer.mirror_split(&Ray::new(ray.origin, dir), &request)).0
    } else {
        None
    };
    Record {
        origin: ray.origin,
        direction: dir,
        result,
        mirrored,
    }
}

/// Appends one record in the output format.
pub fn format_record(record: &Record, opts: &RtraceOptions, out: &mut Vec<u8>) {
    let r = &record.result;
    if opts.output == OutputFormat::Color {
        let v = r.value;
        out.extend_from_slice(&to_rgbe([v.r as f32, v.g as f32, v.b as f32]));
        return;
    }
    let vec3 = |v: DVec3| [v.x, v.y, v.z];
    let rgb = |c: Rgb| [c.r, c.g, c.b];
    let hit = r.hit.as_ref();
    let name = |f: fn(&HitSummary) -> &String| -> String {
        match hit {
            Some(h) if !f(h).is_empty() => f(h).clone(),
            _ => "*".to_string(),
        }
    };
    let split = record.mirrored.unwrap_or_default();
    let huge = |x: f64| if x.is_finite() { x } else { FHUGE };
    for field in &opts.spec.fields {
        use OutputField::*;
        match field {
            Origin => put_reals(out, opts.output, &vec3(record.origin)),
            Direction => put_reals(out, opts.output, &vec3(record.direction)),
            Value | Contribution => put_reals(out, opts.output, &rgb(r.value)),
            Weight => put_reals(out, opts.output, &[1.0]),
            Coefficient => put_reals(out, opts.output, &[1.0; 3]),
            EffectiveLength => {
                let l = if r.effective_length.is_finite() {
                    r.effective_length
                } else {
                    FHUGE
                };
                put_reals(out, opts.output, &[l])
            }
            Distance => put_reals(out, opts.output, &[hit.map_or(FHUGE, |h| h.distance)]),
            LocalCoords => put_reals(out, opts.output, &hit.map_or([0.0; 2], |h| h.uv)),
            Point => put_reals(
                out,
                opts.output,
                &vec3(hit.map_or(DVec3::ZERO, |h| h.point)),
            ),
            Normal => put_reals(
                out,
                opts.output,
                &vec3(hit.map_or(DVec3::ZERO, |h| h.normal)),
            ),
            GeometricNormal => put_reals(
                out,
                opts.output,
                &vec3(hit.map_or(DVec3::ZERO, |h| h.geometric_normal)),
            ),
            Surface => put_word(out, &name(|h| &h.surface)),
            Modifier => put_word(out, &name(|h| &h.modifier)),
            Material => put_word(out, &name(|h| &h.material)),
            Mirrored => put_reals(out, opts.output, &rgb(split.mirrored)),
            Unmirrored => put_reals(out, opts.output, &rgb(r.value - split.mirrored)),
            MirroredLength => put_reals(out, opts.output, &[huge(split.mirrored_length)]),
            UnmirroredLength => {
                // Tracers that cannot split report the first hit's distance unmirrored.
                let x = match record.mirrored {
                    Some(s) => s.unmirrored_length,
                    None => hit.map_or(f64::INFINITY, |h| h.distance),
                };
                put_reals(out, opts.output, &[huge(x)])
            }
            Tilde => put_word(out, "~"),
        }
    }
    if opts.output == OutputFormat::Ascii {
        out.push(b'\n');
    }
}

/// Numbers as RADIANCE writes them: `%e` and a tab each, or native binary.
fn put_reals(out: &mut Vec<u8>, format: OutputFormat, v: &[f64]) {
    for &x in v {
        match format {
            OutputFormat::Ascii => {
                out.extend_from_slice(format_e(x, 6).as_bytes());
                out.push(b'\t');
            }
            OutputFormat::Float => out.extend_from_slice(&(x as f32).to_ne_bytes()),
            OutputFormat::Double => out.extend_from_slice(&x.to_ne_bytes()),
            OutputFormat::Color => {}
        }
    }
}

/// Names are written as text and a tab in every format, as RADIANCE does.
fn put_word(out: &mut Vec<u8>, w: &str) {
    out.extend_from_slice(w.as_bytes());
    out.push(b'\t');
}

/// The information header rtrace writes (`-h+`): `#?RADIANCE`, the octree's header lines,
/// the command line (without the octree), SOFTWARE, the time, and FORMAT.
pub fn header_text(
    octree_lines: &[String],
    command: &[String],
    software: &str,
    time: std::time::SystemTime,
    format: OutputFormat,
) -> String {
    let mut h = crate::picture::Header::new();
    for l in octree_lines {
        if !l.starts_with("#?") && !l.starts_with("FORMAT=") {
            h.push(l.clone());
        }
    }
    h.push_command(command);
    h.push_software(software);
    h.push_capture_time(time);
    let mut s = String::from(crate::picture::header::MAGIC);
    s.push('\n');
    for l in &h.lines {
        s.push_str(l);
        s.push('\n');
    }
    s.push_str("FORMAT=");
    s.push_str(format.name());
    s.push_str("\n\n");
    s
}

#[cfg(test)]
mod tests;
