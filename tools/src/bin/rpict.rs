//! rpict: render a RADIANCE picture of a scene from a view, as RADIANCE's rpict.
//!
//! `rpict [options] scene.oct > picture.hdr`. Options of RADIANCE: views (`-vt? -vp -vd
//! -vu -vh -vv -vo -va -vs -vl -vf file`), `-x -y -pa` (resolution fitted to the view's
//! aspect), `-pj` jitter, `-ps -pt` adaptive sampling, `-pm -pd` (accepted; not yet
//! applied), `-o file` (else standard output), `-t secs` progress reports, `-n` threads,
//! the rendering options, and `-defaults`. Ours: `-oexr file.exr` also (or instead) writes
//! the picture as 32-bit float OpenEXR. A progress bar is drawn when standard error is a
//! terminal. The picture is the same for any `-n`.

use anyhow::{bail, Context, Result};
use radphoton::picture::exr::{write_exr, ExrPrecision};
use radphoton::picture::{Header, Picture, PictureWriter, STANDARD_PRIMARIES};
use radphoton::render::rpict::{render, PictureOptions, Progress};
use radphoton::render::RenderParams;
use radphoton::view::{View, ViewType};
use radphoton_tools::options::ArgCursor;
use radphoton_tools::render_defaults::{int9, line, render_defaults};
use radphoton_tools::render_setup::{
    copied_header_lines, load_renderer, octree_header_lines, SOFTWARE,
};
use radphoton_tools::{render_options, report};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

struct Options {
    render: RenderParams,
    view: View,
    xres: usize,
    yres: usize,
    pixel_aspect: f64,
    jitter: f64,
    motion: f64,
    depth_of_field: f64,
    sample_spacing: usize,
    threshold: f64,
    output: Option<PathBuf>,
    exr: Option<PathBuf>,
}

fn main() -> std::process::ExitCode {
    report::run("rpict", body)
}

fn body() -> Result<()> {
    let mut args = ArgCursor::from_env()?;
    let mut o = Options {
        render: RenderParams::rpict_defaults(),
        view: View::default(),
        xres: 512,
        yres: 512,
        pixel_aspect: 1.0,
        jitter: 0.67,
        motion: 0.0,
        depth_of_field: 0.0,
        sample_spacing: 4,
        threshold: 0.05,
        output: None,
        exr: None,
    };
    while let Some(opt) = args.next_option() {
        if opt == "-defaults" || opt == "-help" {
            print!("{}", defaults(&o));
            return Ok(());
        }
        if opt == "-version" {
            println!("{SOFTWARE}");
            return Ok(());
        }
        if o.view.parse_option(&opt, || args.word(&opt).ok())? {
            continue;
        }
        if !program_option(&opt, &mut args, &mut o)?
            && !render_options::apply(&opt, &mut args, &mut o.render)?
        {
            bail!("command line error at '{opt}'");
        }
    }
    let rest = args.rest();
    let octree = match rest.as_slice() {
        [] => bail!("missing octree argument"),
        [one] => PathBuf::from(one),
        [_, extra, ..] => bail!("command line error at '{extra}' (one octree expected)"),
    };
    let camera = o.view.setup()?;
    let (xres, yres, pixel_aspect) = camera.fit_resolution(o.pixel_aspect, o.xres, o.yres);
    if xres == 0 || yres == 0 {
        bail!("resolution {xres} x {yres} is empty after fitting to the view (-x, -y, -pa)");
    }
    if o.render.warnings {
        if o.motion != 0.0 {
            report::warn("rpict", "-pm (motion blur) is accepted but not yet applied");
        }
        if o.depth_of_field != 0.0 {
            report::warn(
                "rpict",
                "-pd (depth of field) is accepted but not yet applied",
            );
        }
    }
    let renderer = load_renderer("rpict", &octree, &o.render)?;
    let tracer = &renderer.tracer;

    let mut header = Header::new();
    for l in copied_header_lines(&octree_header_lines(&octree)?) {
        header.push(l.clone());
    }
    let mut command = vec!["rpict".to_string()];
    let all = args.all();
    command.extend(all[..all.len() - 1].iter().cloned());
    header.push_command(&command);
    header.push_software(SOFTWARE);
    header.push_view(&camera.view().to_string());
    if !(0.99..=1.01).contains(&pixel_aspect) {
        header.push_pixel_aspect(pixel_aspect);
    }
    header.push_capture_time(std::time::SystemTime::now());
    header.push_primaries(STANDARD_PRIMARIES);

    // RGBE to -o (or standard output unless only EXR was asked for), EXR gathered whole.
    let mut rgbe = match (&o.output, &o.exr) {
        (Some(path), _) => Some(PictureWriter::create(path, &header, xres, yres)?),
        (None, None) => Some(PictureWriter::to_stream(
            std::io::stdout(),
            "<standard output>",
            &header,
            xres,
            yres,
        )?),
        (None, Some(_)) => None,
    };
    let mut exr_picture = match &o.exr {
        Some(_) => Some(Picture::try_new(xres, yres).with_context(|| {
            format!("picture of {xres} x {yres} pixels is too large for memory")
        })?),
        None => None,
    };

    let opts = PictureOptions {
        xres,
        yres,
        jitter: o.jitter,
        sample_spacing: o.sample_spacing,
        threshold: o.threshold,
        irradiance: o.render.irradiance,
        seed: 0,
    };
    let mut reporter = Reporter::new(o.render.report_interval);
    reporter.photon_maps = renderer.photon_maps.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.render.threads)
        .build()
        .context("cannot start worker threads")?;
    let stats = pool.install(|| {
        render(
            tracer.as_ref(),
            &camera,
            &opts,
            |row, pixels| -> Result<()> {
                if let Some(w) = rgbe.as_mut() {
                    w.write_scanline(pixels)?;
                }
                if let Some(p) = exr_picture.as_mut() {
                    p.pixels[row * xres..(row + 1) * xres].copy_from_slice(pixels);
                }
                Ok(())
            },
            |p| reporter.update(p),
        )
    })?;
    reporter.finish(stats.rays);
    renderer.check_photon_lookups()?;
    renderer.save_ambient_file()?;
    if o.render.report_interval > 0.0 {
        // The photon statistics went out with the reporter's last line.
        for l in renderer.cache_report() {
            eprintln!("rpict: {l}");
        }
    }
    if let Some(w) = rgbe {
        w.finish()?;
    }
    if let (Some(path), Some(p)) = (&o.exr, &exr_picture) {
        write_exr(p, path, ExrPrecision::F32)?;
    }
    Ok(())
}

/// rpict's own options; `Ok(false)` when `opt` is not one of them.
fn program_option(opt: &str, args: &mut ArgCursor, o: &mut Options) -> Result<bool> {
    match opt {
        "-x" => o.xres = positive(opt, args.value(opt)?)?,
        "-y" => o.yres = positive(opt, args.value(opt)?)?,
        "-pa" => o.pixel_aspect = non_negative(opt, args.value(opt)?)?,
        "-pj" => o.jitter = non_negative(opt, args.value(opt)?)?.min(1.0),
        "-pm" => o.motion = non_negative(opt, args.value(opt)?)?,
        "-pd" => o.depth_of_field = non_negative(opt, args.value(opt)?)?,
        "-ps" => o.sample_spacing = positive(opt, args.value(opt)?)?,
        "-pt" => o.threshold = non_negative(opt, args.value(opt)?)?,
        "-pRGB" => {}
        "-pXYZ" => bail!("-pXYZ: XYZ output is not yet supported"),
        "-o" => o.output = Some(PathBuf::from(args.word(opt)?)),
        "-oexr" => o.exr = Some(PathBuf::from(args.word(opt)?)),
        "-r" | "-ro" | "-z" | "-S" | "-P" | "-PP" | "-e" => {
            bail!("{opt} is not yet supported")
        }
        _ => return Ok(false),
    }
    Ok(true)
}

fn positive(opt: &str, v: usize) -> Result<usize> {
    if v == 0 {
        bail!("{opt} 0: expected a positive number");
    }
    Ok(v)
}

fn non_negative(opt: &str, v: f64) -> Result<f64> {
    if !v.is_finite() || v < 0.0 {
        bail!("{opt} {v}: expected a non-negative number");
    }
    Ok(v)
}

/// Progress: RADIANCE's `-t` reports, and a bar when standard error is a terminal.
struct Reporter {
    start: Instant,
    interval: f64,
    last_report: f64,
    bar: bool,
    last: Option<Progress>,
    /// The render's photon maps, whose statistics every report ends with (manual 5.3).
    photon_maps: Option<std::sync::Arc<radphoton::gather::PhotonMaps>>,
}

impl Reporter {
    fn new(interval: f64) -> Self {
        Reporter {
            start: Instant::now(),
            interval,
            last_report: 0.0,
            bar: std::io::stderr().is_terminal(),
            last: None,
            photon_maps: None,
        }
    }

    fn update(&mut self, p: Progress) {
        let now = self.start.elapsed().as_secs_f64();
        self.last = Some(p);
        if self.interval > 0.0 && now - self.last_report >= self.interval {
            self.last_report = now;
            self.report(p.rays, p.percent(), now);
        }
        if self.bar {
            const WIDTH: usize = 40;
            let filled = (p.percent() / 100.0 * WIDTH as f64) as usize;
            eprint!(
                "\r[{}{}] {:5.1}% {} rays",
                "#".repeat(filled.min(WIDTH)),
                " ".repeat(WIDTH - filled.min(WIDTH)),
                p.percent(),
                p.rays
            );
        }
    }

    fn report(&self, rays: u64, percent: f64, seconds: f64) {
        if self.bar {
            eprint!("\r\x1b[K");
        }
        eprintln!(
            "rpict: {rays} rays, {percent:4.2}% after {:.4} hours",
            seconds / 3600.0
        );
        for l in self.photon_maps.iter().flat_map(|m| m.report_lines()) {
            eprintln!("rpict: {l}");
        }
    }

    fn finish(&mut self, rays: u64) {
        if self.bar {
            eprint!("\r\x1b[K");
        }
        if self.interval > 0.0 {
            let percent = self.last.map_or(100.0, |p| p.percent());
            self.report(rays, percent, self.start.elapsed().as_secs_f64());
        }
        let _ = std::io::stderr().flush();
    }
}

/// `rpict -defaults`, as RADIANCE 6.1 prints it.
fn defaults(o: &Options) -> String {
    let v = &o.view;
    let f = |x: f64| format!("{x:.6}");
    let f3 = |p: glam::DVec3| format!("{} {} {}", f(p.x), f(p.y), f(p.z));
    let kind = match v.kind {
        ViewType::Perspective => "perspective",
        ViewType::Parallel => "parallel",
        ViewType::Cylindrical => "cylindrical",
        ViewType::Hemispherical => "hemispherical",
        ViewType::Angular => "angular",
        ViewType::Planisphere => "planisphere",
    };
    let mut s = String::new();
    s += &line(
        &format!("-vt{}", v.kind.letter()),
        &format!("view type {kind}"),
    );
    s += &line(&format!("-vp {}", f3(v.origin)), "view point");
    s += &line(&format!("-vd {}", f3(v.direction)), "view direction");
    s += &line(&format!("-vu {}", f3(v.up)), "view up");
    s += &line(&format!("-vh {}", f(v.horiz)), "view horizontal size");
    s += &line(&format!("-vv {}", f(v.vert)), "view vertical size");
    s += &line(&format!("-vo {}", f(v.fore)), "view fore clipping plane");
    s += &line(&format!("-va {}", f(v.aft)), "view aft clipping plane");
    s += &line(&format!("-vs {}", f(v.shift)), "view shift");
    s += &line(&format!("-vl {}", f(v.lift)), "view lift");
    s += &line(&format!("-x  {}", int9(o.xres)), "x resolution");
    s += &line(&format!("-y  {}", int9(o.yres)), "y resolution");
    s += &line("-pRGB", "standard RGB color output");
    s += &line(&format!("-pa {}", f(o.pixel_aspect)), "pixel aspect ratio");
    s += &line(&format!("-pj {}", f(o.jitter)), "pixel jitter");
    s += &line(&format!("-pm {}", f(o.motion)), "pixel motion");
    s += &line(
        &format!("-pd {}", f(o.depth_of_field)),
        "pixel depth-of-field",
    );
    s += &line(&format!("-ps {}", int9(o.sample_spacing)), "pixel sample");
    s += &line(&format!("-pt {}", f(o.threshold)), "pixel threshold");
    s += &line(
        &format!("-t  {}", int9(o.render.report_interval.round() as i64)),
        "time between reports",
    );
    let w = o.render.warnings;
    s += &line(
        &format!("-w{}", if w { '+' } else { '-' }),
        &format!("warning messages {}", if w { "on" } else { "off" }),
    );
    s += &render_defaults(&o.render);
    s
}
