//! rtrace: trace rays read from standard input through a scene, as RADIANCE's rtrace.
//!
//! `rtrace [options] scene.oct < rays`: each input ray is an origin and a direction (six
//! numbers); the output for each is the values named by `-o` (default `-ov`). Options of
//! RADIANCE: `-f{a,f,d}[a,f,d,c]` input/output formats, `-o spec`, `-I` (sensor irradiance
//! at the point, facing the direction), `-i` (irradiance at the surface hit), `-h` (header,
//! on by default), `-x`/`-y` (flush interval and record count), `-n` threads, `-ld-`, the
//! rendering options of rpict, and `-defaults`. Results come out in input order.
//! Not yet supported: trace output (`-o...t/T`), `-ld+`, `-te/-ti`.

use anyhow::{bail, Context, Result};
use radphoton::render::rtrace::{self, InputFormat, OutputFormat, OutputSpec, RtraceOptions};
use radphoton::render::RenderParams;
use radphoton_tools::options::{bool_option, ArgCursor};
use radphoton_tools::render_defaults::{int9, line, render_defaults};
use radphoton_tools::render_setup::{load_renderer, octree_header_lines, SOFTWARE};
use radphoton_tools::{render_options, report};
use std::io::{self, BufReader, Write};
use std::path::PathBuf;

struct Options {
    render: RenderParams,
    trace: RtraceOptions,
    header: bool,
    limit_distance: bool,
}

fn main() -> std::process::ExitCode {
    report::run("rtrace", body)
}

fn body() -> Result<()> {
    let mut args = ArgCursor::from_env()?;
    let mut o = Options {
        render: RenderParams::rtrace_defaults(),
        trace: RtraceOptions::default(),
        header: true,
        limit_distance: false,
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
    if o.limit_distance {
        bail!("-ld+ (distance limited by the direction's length) is not yet supported");
    }
    o.trace.irradiance_at_hit = o.render.irradiance;
    let renderer = load_renderer("rtrace", &octree, &o.render)?;
    let tracer = &renderer.tracer;

    // Unlocked handles: the loop runs on a worker thread of the pool.
    let mut out = io::BufWriter::with_capacity(1 << 16, io::stdout());
    if o.header {
        let octree_lines = octree_header_lines(&octree)?;
        let mut command = vec!["rtrace".to_string()];
        let all = args.all();
        command.extend(all[..all.len() - 1].iter().cloned());
        let text = rtrace::header_text(
            &octree_lines,
            &command,
            SOFTWARE,
            std::time::SystemTime::now(),
            o.trace.output,
        );
        out.write_all(text.as_bytes()).context("write error")?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.render.threads)
        .build()
        .context("cannot start worker threads")?;
    // A terminal gets each result as it is computed (C's line buffering there).
    o.trace.flush_each = io::IsTerminal::is_terminal(&io::stdout());
    let input = BufReader::with_capacity(1 << 16, io::stdin());
    let stats = pool.install(|| rtrace::run(tracer.as_ref(), &o.trace, input, &mut out))?;
    out.flush().context("write error")?;
    renderer.check_photon_lookups()?;
    renderer.save_ambient_file()?;
    if o.render.report_interval > 0.0 {
        // Every ray sent into the scene, as rpict's report counts them.
        eprintln!("rtrace: {} rays", stats.rays);
        for l in renderer
            .cache_report()
            .into_iter()
            .chain(renderer.photon_report())
        {
            eprintln!("rtrace: {l}");
        }
    }
    Ok(())
}

/// rtrace's own options; `Ok(false)` when `opt` is not one of them.
fn program_option(opt: &str, args: &mut ArgCursor, o: &mut Options) -> Result<bool> {
    let t = &mut o.trace;
    match opt {
        "-x" => t.xres = args.value(opt)?,
        "-y" => t.yres = args.value(opt)?,
        _ if opt.starts_with("-f") && opt.len() >= 3 => {
            let mut letters = opt[2..].chars();
            let input = letters
                .next()
                .and_then(InputFormat::from_letter)
                .with_context(|| bad_format(opt))?;
            let output = match letters.next() {
                None => input.into(),
                Some(c) => OutputFormat::from_letter(c).with_context(|| bad_format(opt))?,
            };
            if letters.next().is_some() {
                bail!(bad_format(opt));
            }
            t.input = input;
            t.output = output;
        }
        _ if opt.starts_with("-o") => {
            t.spec = OutputSpec::parse(&opt[2..]).map_err(|e| anyhow::anyhow!("{opt}: {e}"))?;
        }
        _ => {
            if let Some(v) = bool_option(opt, "h", o.header) {
                o.header = v;
            } else if let Some(v) = bool_option(opt, "I", t.sensor_irradiance) {
                t.sensor_irradiance = v;
            } else if let Some(v) = bool_option(opt, "ld", o.limit_distance) {
                o.limit_distance = v;
            } else if opt.starts_with("-t") && opt.len() == 3 && "eiEI".contains(&opt[2..]) {
                bail!("{opt}: trace lists are not yet supported (nor is trace output)");
            } else {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

fn bad_format(opt: &str) -> String {
    format!(
        "command line error at '{opt}' (expected -f followed by an input format a, f or d \
         and optionally an output format a, f, d or c)"
    )
}

/// `rtrace -defaults`, as RADIANCE 6.1 prints it.
fn defaults(o: &Options) -> String {
    let t = &o.trace;
    let mut s = String::new();
    if t.sensor_irradiance {
        s += &line("-I+", "immediate irradiance on");
    }
    let onoff = |v: bool| if v { '+' } else { '-' };
    s += &line(
        &format!("-w{}", onoff(o.render.warnings)),
        &format!(
            "warning messages {}",
            if o.render.warnings { "on" } else { "off" }
        ),
    );
    s += &line(
        &format!("-n {:<2}", o.render.threads),
        "number of rendering processes",
    );
    let what = if t.xres > 0 && t.yres > 0 {
        "x resolution"
    } else {
        "flush interval"
    };
    s += &line(&format!("-x {}", int9(t.xres)), what);
    s += &line(&format!("-y {}", int9(t.yres)), "y resolution");
    s += &line(
        &format!("-ld{}", onoff(o.limit_distance)),
        &format!(
            "limit distance {}",
            if o.limit_distance { "on" } else { "off" }
        ),
    );
    s += &line(
        &format!("-h{}", onoff(o.header)),
        if o.header {
            "output header"
        } else {
            "no header"
        },
    );
    s += &line(
        &format!("-f{}{}", t.input.letter(), t.output.letter()),
        &format!(
            "format input/output = {}/{}",
            t.input.name(),
            t.output.name()
        ),
    );
    let words: Vec<&str> = t.spec.fields.iter().map(|f| f.description()).collect();
    s += &line(
        &format!("-o{:<9}", t.spec.text),
        &format!("output {}", words.join(" ")),
    );
    s += &line("-pRGB", "standard RGB color output");
    s += &render_defaults(&o.render);
    s
}
