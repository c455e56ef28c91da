//! `mkpmap`: photon distribution. `mkpmap [options] octree` traces photons from the scene's
//! light sources and writes each requested photon map (RADIANCE's options, both the photon
//! map manual's spellings and the current man page's; see docs/mkpmap.md).

use anyhow::{bail, Context, Result};
use glam::DVec3;
use radphoton::photon::distribute::{ModifierFilter, Region};
use radphoton::photon::distribute::{ProgressHook, ProgressSnapshot};
use radphoton::photon::port::{PortSide, PortSpec};
use radphoton::photon::receiver::Receivers;
use radphoton::photon::{check, DistribParams, MapRequest, PrecomputeSpec};
use radphoton::world::{World, WorldOptions};
use radphoton_storage::MapKind;
use radphoton_tools::options::{bool_option, ArgCursor};
use radphoton_tools::progress_bar::{short_count, ProgressBar};
use radphoton_tools::report;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

const PROG: &str = "mkpmap";

/// Everything the command line says.
#[derive(Debug)]
struct Options {
    maps: Vec<MapRequest>,
    params: DistribParams,
    /// -apP / -apf.
    precompute_fraction: f64,
    /// -appt (None: no threshold).
    precompute_threshold: Option<f64>,
    /// Virtual sensors (-aps, -apS).
    sensors: Vec<String>,
    /// -e: diagnostics file.
    diagnostics: Option<PathBuf>,
    /// -ma -me -mg.
    extinction: [f64; 3],
    verbose: bool,
    show_defaults: bool,
    octree: Option<String>,
}

fn defaults() -> Options {
    Options {
        maps: Vec::new(),
        params: DistribParams::default(),
        precompute_fraction: 0.25,
        precompute_threshold: None,
        sensors: Vec::new(),
        diagnostics: None,
        extinction: [0.0; 3],
        verbose: false,
        show_defaults: false,
        octree: None,
    }
}

fn positive_fraction(v: f64, option: &str) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!("bad value {v} for option {option}: expected a positive number");
    }
    Ok(v)
}

fn map(args: &mut ArgCursor, option: &str, kind: MapKind) -> Result<MapRequest> {
    let path = PathBuf::from(args.word(option)?);
    let target = args.count(option)?;
    Ok(MapRequest {
        kind,
        path,
        target,
        precompute: None,
    })
}

fn modifier_list(args: &mut ArgCursor, option: &str, file: bool) -> Result<Vec<String>> {
    let w = args.word(option)?;
    if !file {
        return Ok(vec![w]);
    }
    let text = std::fs::read_to_string(&w)
        .with_context(|| format!("cannot read modifier file {w} given to {option}"))?;
    Ok(text.split_whitespace().map(str::to_string).collect())
}

fn parse(args: &mut ArgCursor) -> Result<Options> {
    let mut o = defaults();
    let mut include: Vec<String> = Vec::new();
    let mut exclude: Vec<String> = Vec::new();
    while let Some(opt) = args.next_option() {
        let p = &mut o.params;
        if let Some(v) = bool_option(&opt, "bv", p.shade.backface_visible) {
            p.shade.backface_visible = v;
            continue;
        }
        if let Some(v) = bool_option(&opt, "fo", p.overwrite) {
            p.overwrite = v;
            continue;
        }
        if let Some(v) = bool_option(&opt, "v", o.verbose) {
            o.verbose = v;
            continue;
        }
        match opt.as_str() {
            "-defaults" => o.show_defaults = true,
            "-apg" => o.maps.push(map(args, &opt, MapKind::Global)?),
            "-apc" => o.maps.push(map(args, &opt, MapKind::Caustic)?),
            "-apv" => o.maps.push(map(args, &opt, MapKind::Volume)?),
            "-apC" => o.maps.push(map(args, &opt, MapKind::Contribution)?),
            "-app" | "-appb" => {
                let mut m = map(args, &opt, MapKind::PrecomputedGlobal)?;
                let first = args.count(&opt)? as usize;
                let (min, max) = if opt == "-appb" {
                    let max = args.count(&opt)? as usize;
                    if max < first {
                        bail!("bad values for option -appb: the maximum bandwidth {max} is below the minimum {first}");
                    }
                    (Some(first), max)
                } else {
                    (None, first)
                };
                if max == 0 {
                    bail!("bad value 0 for option {opt}: the bandwidth must be at least 1");
                }
                m.precompute = Some(PrecomputeSpec {
                    bandwidth: max,
                    min_bandwidth: min,
                    fraction: 0.0,
                    threshold: None,
                });
                o.maps.push(m);
            }
            "-appt" => {
                let v: f64 = args.value(&opt)?;
                if !(v >= 0.0 && v.is_finite()) {
                    bail!("bad value {v} for option -appt: expected an irradiance >= 0 (0: no threshold)");
                }
                o.precompute_threshold = (v > 0.0).then_some(v);
            }
            // The manual's `-apd frac` (prepass fraction) or the current `-apd file n`
            // (direct photons): a number can only be the former.
            "-apd" => {
                let w = args.word(&opt)?;
                match w.parse::<f64>() {
                    Ok(v) => p.predistrib = positive_fraction(v, &opt)?,
                    Err(_) => {
                        let target = args.count(&opt)?;
                        o.maps.push(MapRequest {
                            kind: MapKind::Direct,
                            path: PathBuf::from(w),
                            target,
                            precompute: None,
                        });
                    }
                }
            }
            "-apD" => p.predistrib = positive_fraction(args.value(&opt)?, &opt)?,
            "-apP" | "-apf" => {
                let v: f64 = args.value(&opt)?;
                if !(v > 0.0 && v <= 1.0) {
                    bail!("bad value {v} for option {opt}: expected a fraction in (0, 1]");
                }
                o.precompute_fraction = v;
            }
            "-apM" => p.max_prepasses = args.value(&opt)?,
            "-apm" | "-lr" => {
                let v: i64 = args.value(&opt)?;
                p.max_bounces = v.max(0) as u64;
            }
            "-apr" => p.seed = args.value(&opt)?,
            "-apo" | "-apo+" | "-apo-" | "-apo0" | "-apO" | "-apO+" | "-apO-" | "-apO0" => {
                let side = match opt.as_bytes()[opt.len() - 1] {
                    b'-' => PortSide::Back,
                    b'0' => PortSide::Both,
                    _ => PortSide::Front,
                };
                let file = opt.starts_with("-apO");
                for modifier in modifier_list(args, &opt, file)? {
                    p.ports.push(PortSpec { modifier, side });
                }
            }
            "-aps" => o.sensors.push(args.word(&opt)?),
            "-apS" => o.sensors.extend(modifier_list(args, &opt, true)?),
            "-api" => {
                let [x0, y0, z0, x1, y1, z1] = args.reals::<6>(&opt)?;
                p.region = Some(Region::Box {
                    min: DVec3::new(x0, y0, z0).min(DVec3::new(x1, y1, z1)),
                    max: DVec3::new(x0, y0, z0).max(DVec3::new(x1, y1, z1)),
                });
            }
            "-apI" => {
                let [x, y, z, r] = args.reals::<4>(&opt)?;
                if r.is_nan() || r <= 0.0 {
                    bail!("bad value {r} for option -apI: the radius must be positive");
                }
                p.region = Some(Region::Sphere {
                    centre: DVec3::new(x, y, z),
                    radius: r,
                });
            }
            "-ae" => exclude.extend(modifier_list(args, &opt, false)?),
            "-aE" => exclude.extend(modifier_list(args, &opt, true)?),
            "-ai" => include.extend(modifier_list(args, &opt, false)?),
            "-aI" => include.extend(modifier_list(args, &opt, true)?),
            "-dp" => {
                let v: f64 = args.value(&opt)?;
                if !(v.is_finite() && v >= 0.0) {
                    bail!("bad value {v} for option -dp: expected samples per steradian >= 0");
                }
                p.emission.pdf_samples = v;
            }
            "-ds" => {
                let v: f64 = args.value(&opt)?;
                if !v.is_finite() {
                    bail!("bad value {v} for option -ds: expected a partition size ratio");
                }
                p.emission.partition = v;
            }
            "-e" => o.diagnostics = Some(PathBuf::from(args.word(&opt)?)),
            "-i" => {
                // The manual's photon heap increment: the store grows as it needs.
                let _ = args.count(&opt)?;
            }
            "-ma" => p.medium.albedo = args.reals::<3>(&opt)?,
            "-me" => {
                o.extinction = args.reals::<3>(&opt)?;
                p.medium.extinction = o.extinction;
            }
            "-mg" => p.medium.eccentricity = args.value(&opt)?,
            "-sj" => p.shade.spec_jitter = args.value(&opt)?,
            "-st" => p.shade.spec_threshold = args.value(&opt)?,
            "-t" => {
                let v: f64 = args.value(&opt)?;
                p.report_interval = v.max(0.0);
            }
            "-ld" => {
                let v: f64 = args.value(&opt)?;
                p.max_distance = v.max(0.0);
            }
            "-n" => {
                let n: usize = args.value(&opt)?;
                if n == 0 {
                    bail!("bad value 0 for option -n: expected at least 1 thread");
                }
                p.threads = n;
            }
            _ => bail!("unknown option {opt} (see mkpmap -defaults)"),
        }
    }
    if !include.is_empty() && !exclude.is_empty() {
        bail!("-ai/-aI and -ae/-aE cannot be combined");
    }
    if !include.is_empty() || !exclude.is_empty() {
        o.params.filter = Some(ModifierFilter {
            include: !include.is_empty(),
            names: if include.is_empty() { exclude } else { include },
        });
    }
    for m in &mut o.maps {
        if let Some(spec) = &mut m.precompute {
            spec.fraction = o.precompute_fraction;
            spec.threshold = o.precompute_threshold;
        }
    }
    let rest = args.rest();
    match rest.len() {
        0 => {}
        1 => o.octree = Some(rest[0].clone()),
        _ => bail!(
            "expected one octree after the options, got {} words: {}",
            rest.len(),
            rest.join(" ")
        ),
    }
    Ok(o)
}

/// The defaults in the layout of RADIANCE's `mkpmap -defaults`.
fn print_defaults(o: &Options) {
    let p = &o.params;
    let b = |v: bool| if v { '+' } else { '-' };
    let lines = [
        "-ae  mod\t\t\t\t# exclude modifier".to_string(),
        "-aE  file\t\t\t\t# exclude modifiers from file".into(),
        "-ai  mod\t\t\t\t# include modifier".into(),
        "-aI  file\t\t\t\t# include modifiers from file".into(),
        "-api xmin ymin zmin xmax ymax zmax\t# rectangular region of interest".into(),
        "-apI xpos ypos zpos radius\t\t# spherical region of interest".into(),
        "-apg file nPhotons\t\t\t# global photon map".into(),
        "-apc file nPhotons\t\t\t# caustic photon map".into(),
        "-apd file nPhotons\t\t\t# direct photon map".into(),
        "-app file nPhotons bwidth\t\t# precomputed global photon map".into(),
        "-apv file nPhotons\t\t\t# volume photon map".into(),
        "-apC file nPhotons\t\t\t# contribution photon map".into(),
        format!("-apD {:.6}\t\t\t\t# predistribution factor", p.predistrib),
        format!("-apM {}\t\t\t\t\t# max predistrib passes", p.max_prepasses),
        format!("-apm {}\t\t\t\t\t# limit photon bounces", p.max_bounces),
        "-apo+ mod\t\t\t\t# photon port modifier".into(),
        "-apO+ file\t\t\t\t# photon ports from file".into(),
        format!(
            "-apP {:.6}\t\t\t\t# precomputation factor",
            o.precompute_fraction
        ),
        format!("-apr {}\t\t\t\t\t# random seed", p.seed),
        "-aps mod\t\t\t\t# antimatter sensor modifier".into(),
        "-apS file\t\t\t\t# antimatter sensors from file".into(),
        format!(
            "-bv{}\t\t\t\t\t# back face visibility {}",
            b(p.shade.backface_visible),
            if p.shade.backface_visible {
                "on"
            } else {
                "off"
            }
        ),
        format!(
            "-dp  {:.1}\t\t\t\t# PDF samples / sr",
            p.emission.pdf_samples
        ),
        format!(
            "-ds  {:.6}\t\t\t\t# source partition size ratio",
            p.emission.partition
        ),
        "-e   (null)\t\t\t\t# diagnostics output file".into(),
        format!(
            "-fo{}\t\t\t\t\t# {}",
            b(p.overwrite),
            if p.overwrite {
                "overwrite"
            } else {
                "do not overwrite"
            }
        ),
        format!("-ld {:.1}\t\t\t\t# limit photon distance", p.max_distance),
        format!("-lr {}\t\t\t\t\t# limit photon bounces", p.max_bounces),
        format!(
            "-ma  {:.2} {:.2} {:.2}\t\t\t# scattering albedo",
            p.medium.albedo[0], p.medium.albedo[1], p.medium.albedo[2]
        ),
        format!(
            "-me  {:.2e} {:.2e} {:.2e}\t\t# extinction coefficient",
            o.extinction[0], o.extinction[1], o.extinction[2]
        ),
        format!(
            "-mg  {:.2}\t\t\t\t# scattering eccentricity",
            p.medium.eccentricity
        ),
        format!("-n   {}\t\t\t\t\t# number of parallel processes", p.threads),
        format!(
            "-t   {}        \t\t\t\t# time between reports",
            p.report_interval
        ),
        format!(
            "-v{}\t\t\t\t\t# {} console output",
            b(o.verbose),
            if o.verbose { "verbose" } else { "terse" }
        ),
    ];
    for l in lines {
        println!("{l}");
    }
}

/// Exit status after Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
const INTERRUPTED: u8 = 130;

fn main() -> ExitCode {
    // Ctrl-C / SIGTERM set this; the distribution stops at its next chunk, drops its
    // unfinished builds (their spill files go with them) and writes no map.
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = Arc::clone(&cancel);
        if let Err(e) = ctrlc::set_handler(move || c.store(true, Ordering::SeqCst)) {
            report::warn(PROG, format!("cannot catch interrupts: {e}"));
        }
    }
    let code = run(Arc::clone(&cancel));
    if cancel.load(Ordering::SeqCst) {
        return ExitCode::from(INTERRUPTED);
    }
    code
}

fn run(cancel: Arc<AtomicBool>) -> ExitCode {
    report::run(PROG, || {
        let mut args = ArgCursor::from_env()?;
        let command_line = std::iter::once(PROG.to_string())
            .chain(args.all().iter().cloned())
            .collect::<Vec<_>>()
            .join(" ");
        let mut o = parse(&mut args)?;
        if o.show_defaults {
            print_defaults(&o);
            return Ok(());
        }
        let Some(octree) = o.octree.clone() else {
            bail!("missing octree: usage: mkpmap [options] octree");
        };
        if o.maps.is_empty() {
            bail!("no photon map requested: give at least one of -apg, -apc, -app, -apd file n");
        }
        // A contribution map is built alone (its own distribution); the man page ignores
        // the other maps of the command line.
        if let Some(i) = o.maps.iter().rposition(|m| m.kind == MapKind::Contribution) {
            if o.maps.len() > 1 {
                report::warn(
                    PROG,
                    "-apC builds a contribution map alone: the other photon maps requested are ignored",
                );
            }
            let m = o.maps.swap_remove(i);
            o.maps = vec![m];
        }
        // No-clobber before the (possibly long) scene load.
        for m in &o.maps {
            if m.path.exists() && !o.params.overwrite {
                bail!(
                    "{}: photon map exists; remove it or give -fo+ to overwrite",
                    m.path.display()
                );
            }
        }
        o.params.command_line = command_line;
        // The world's errors name the file and carry their causes in their message.
        let world = World::load(std::path::Path::new(&octree), &WorldOptions::default())
            .map_err(|e| anyhow::anyhow!("cannot load octree {octree}: {e}"))?;
        for w in &world.warnings {
            report::warn(PROG, w);
        }
        check::materials(&world, &o.maps)?;
        o.params.receivers = Receivers::resolve(&world, &o.sensors)?;
        check::media(&world, &o.maps, &o.params.medium)?;
        let diag: Option<Mutex<std::fs::File>> = match &o.diagnostics {
            Some(p) => Some(Mutex::new(std::fs::File::create(p).with_context(|| {
                format!("cannot create diagnostics file {}", p.display())
            })?)),
            None => None,
        };
        let bar = Arc::new(ProgressBar::stderr());
        let log = |line: &str| match &diag {
            Some(f) => {
                let mut f = f.lock().unwrap_or_else(|e| e.into_inner());
                let _ = writeln!(f, "{PROG}: {line}");
            }
            None => bar.println(&format!("{PROG}: {line}")),
        };
        o.params.cancel = Some(cancel);
        if bar.enabled() {
            let b = Arc::clone(&bar);
            o.params.on_progress = Some(ProgressHook(Arc::new(move |p: &ProgressSnapshot| {
                let f = p.emitted as f64 / p.planned.max(1) as f64;
                let what = if p.pass == 0 {
                    "prepass".to_string()
                } else {
                    format!("pass {}", p.pass)
                };
                b.draw(
                    f,
                    &format!(
                        "{what}: {}/{} photons emitted, {} stored, {:.0} s",
                        short_count(p.emitted),
                        short_count(p.planned),
                        short_count(p.stored.iter().sum()),
                        p.elapsed.as_secs_f64()
                    ),
                );
            })));
        }
        let r = match o.maps.first() {
            Some(m) if m.kind == MapKind::Contribution => {
                radphoton::photon::contribution::run(&world, &o.params, m, &log)
            }
            _ => radphoton::photon::run(&world, &o.params, &o.maps, &log),
        };
        bar.clear();
        let r = r?;
        if o.verbose || o.params.report_interval > 0.0 {
            for m in &r.maps {
                log(&format!(
                    "{} photon map {}: {} photons stored (target {}, {:+.1}%), {} emitted",
                    m.kind.name(),
                    m.path.display(),
                    m.stored,
                    m.target,
                    100.0 * m.deviation(),
                    m.emitted
                ));
            }
            log(&format!(
                "{} prepass + {} photon paths in {:.2} s",
                r.prepass_emitted,
                r.traced,
                r.elapsed.as_secs_f64()
            ));
        }
        Ok(())
    })
}
