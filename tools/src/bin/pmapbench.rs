//! `pmapbench`: the speed/accuracy harness. It writes a suite of scenes with analytic answers
//! into a work folder, runs `oconv`, `mkpmap`, `pmaptool`, `pmapinfo` and `rtrace -I` on
//! them as child processes (the programs beside its own executable), sweeps the knobs that
//! trade speed for accuracy and writes CSV, Markdown tables and SVG plots (docs/pmapbench.md).
//!
//! `pmapbench` runs the full sweep into docs/bench/; `pmapbench --quick --check` is the CI
//! subset, failing when an error bound of docs/pmapbench.md is broken.

use anyhow::{bail, Context, Result};
use clap::Parser;
use radphoton_tools::bench::child::Runner;
use radphoton_tools::bench::output::{csv, markdown, plots, write_atomic};
use radphoton_tools::bench::sweep::{classic_rows, plan, prepare, Bench, Row, Scale};
use radphoton_tools::bench::{check, suite};
use radphoton_tools::report;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "pmapbench",
    about = "Measure radphoton's photon-map speed/accuracy trade on scenes with analytic answers"
)]
struct Cli {
    /// The CI subset: small maps, two steps per knob, two seeds.
    #[arg(long)]
    quick: bool,
    /// Seeds per step (mkpmap -apr); default 3, or 2 with --quick.
    #[arg(long)]
    seeds: Option<u64>,
    /// Where the CSV, Markdown and SVG files go.
    #[arg(long, default_value = "docs/bench")]
    out: PathBuf,
    /// Sensor rays per scene (default 1000, or 200 with --quick).
    #[arg(long)]
    sensors: Option<usize>,
    /// Work folder for scenes and maps (default: a fresh folder under the system's temp).
    #[arg(long)]
    work: Option<PathBuf>,
    /// Keep the work folder.
    #[arg(long)]
    keep: bool,
    /// Run only these knobs (photons, bandwidth, precompute, precompute-bandwidth, bias,
    /// radius, cache, threads, compression, classic).
    #[arg(long = "knob")]
    knobs: Vec<String>,
    /// Run only these scenes (furnace30, furnace50, furnace80, plane, mirror, focus, focusrim,
    /// medium).
    #[arg(long = "scene")]
    scenes: Vec<String>,
    /// Folder of the programs (default: beside this executable).
    #[arg(long)]
    bin_dir: Option<PathBuf>,
    /// Exit non-zero when an error bound of docs/pmapbench.md is broken.
    #[arg(long)]
    check: bool,
}

fn shell_line(cmd: &str, args: &[&str]) -> String {
    Command::new(cmd)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kib| kib.parse::<f64>().ok())
        })
        .map_or("unknown memory".into(), |kib| {
            format!("{:.0} GiB", kib / (1u64 << 20) as f64)
        });
    format!("{cores} cores, {mem}")
}

fn main() -> std::process::ExitCode {
    report::run("pmapbench", body)
}

fn body() -> Result<()> {
    let cli = Cli::parse();
    let scale = if cli.quick { Scale::Quick } else { Scale::Full };
    let seeds: Vec<u64> = (1..=cli.seeds.unwrap_or(if cli.quick { 2 } else { 3 })).collect();
    let runner = match &cli.bin_dir {
        Some(d) => Runner::new(d.clone()),
        None => Runner::beside(&std::env::current_exe().context("cannot find pmapbench itself")?)?,
    };
    runner.check()?;
    let work = match &cli.work {
        Some(w) => w.clone(),
        None => std::env::temp_dir().join(format!("pmapbench-{}", std::process::id())),
    };
    std::fs::create_dir_all(&work).with_context(|| format!("cannot create {}", work.display()))?;
    std::fs::create_dir_all(&cli.out)
        .with_context(|| format!("cannot create {}", cli.out.display()))?;
    let wanted_knob = |k: &str| cli.knobs.is_empty() || cli.knobs.iter().any(|w| w == k);
    let wanted_scene = |s: &str| cli.scenes.is_empty() || cli.scenes.iter().any(|w| w == s);
    let started = shell_line("date", &["-u"]);
    let load_before = shell_line("uptime", &[]);
    let clock = Instant::now();

    let scenes: Vec<_> = suite::all(cli.sensors.unwrap_or(if cli.quick { 200 } else { 1000 }))
        .into_iter()
        .filter(|s| wanted_scene(&s.name))
        .collect();
    let sweeps: Vec<_> = plan(scale)
        .into_iter()
        .filter(|s| wanted_knob(s.knob))
        .collect();
    let mut rows: Vec<Row> = Vec::new();
    let mut bench = Bench::new(&runner, seeds.clone());
    for scene in &scenes {
        let prepared = prepare(&runner, scene, &work)?;
        if wanted_knob("classic") {
            for r in classic_rows(&runner, &prepared) {
                eprintln!("pmapbench: {} classic {}: {}", r.scene, r.value, r.status);
                rows.push(r);
            }
        }
        for sweep in sweeps.iter().filter(|s| s.scenes.contains(&scene.name)) {
            for (label, settings) in &sweep.steps {
                let row = bench.step(&prepared, sweep.knob, label, settings);
                eprintln!(
                    "pmapbench: {} {}={}: {:.2} s build, map error {}, irradiance error {} ({})",
                    row.scene,
                    row.knob,
                    row.value,
                    row.build_s,
                    row.map_error
                        .map_or("-".into(), |e| format!("{:.2} %", 100.0 * e.rms)),
                    row.irradiance
                        .map_or("-".into(), |e| format!("{:.2} %", 100.0 * e.rms)),
                    row.status
                );
                rows.push(row);
            }
            bench.forget_maps(&prepared);
        }
    }
    // Rows are in scene order; the tables want knob order.
    let knob_order: Vec<&str> = std::iter::once("classic")
        .chain(sweeps.iter().map(|s| s.knob))
        .collect();
    rows.sort_by_key(|r| knob_order.iter().position(|k| *k == r.knob));
    let elapsed = clock.elapsed().as_secs_f64();
    let load_after = shell_line("uptime", &[]);

    let mut titles: Vec<(String, String)> = Vec::new();
    // One entry per knob: the medium's photon-count and bandwidth sweeps share their
    // knobs with the other scenes' (and would list each plot twice).
    for s in &sweeps {
        if !titles.iter().any(|(k, _)| k == s.knob) {
            titles.push((s.knob.to_string(), s.title.to_string()));
        }
    }
    titles.push((
        "classic".into(),
        "Classic renderer (no photon map) on the analytic answers".into(),
    ));
    let profile = runner
        .bin_dir
        .file_name()
        .map_or("?".into(), |n| n.to_string_lossy().into_owned());
    let mut md = format!(
        "# pmapbench results\n\nGenerated by `pmapbench{}` (see docs/pmapbench.md).\n\n\
         - started: {started}\n- machine: {} (shared sandbox)\n- programs: `{}` build\n\
         - seeds per step: {}\n- load before: `{load_before}`\n- load after: `{load_after}`\n\
         - run time: {elapsed:.0} s\n- photon gathering in rtrace: {}\n\n\
         Errors are relative to the part of the answer the photon map supplies; `map err` is \
         the map's total flux (precomputed maps: mean stored irradiance) against the analytic \
         value. Times are wall seconds averaged over seeds; RSS is the peak over seeds.\n\n",
        if cli.quick { " --quick" } else { "" },
        machine(),
        profile,
        seeds.len(),
        if bench.gather_pending.is_empty() {
            "yes".to_string()
        } else {
            let why: Vec<String> = bench
                .gather_pending
                .iter()
                .map(|(m, w)| format!("{} maps pending ({w})", m.flag()))
                .collect();
            format!("yes, except: {}", why.join("; "))
        },
    );
    md += &markdown(&rows, &titles);
    let mut figures = Vec::new();
    for (knob, title) in &titles {
        let (irr, map) = plots(&rows, knob, title);
        if let Some(svg) = irr {
            let f = format!("{knob}.svg");
            write_atomic(&cli.out.join(&f), &svg)?;
            figures.push(f);
        }
        if let Some(svg) = map {
            let f = format!("{knob}-map.svg");
            write_atomic(&cli.out.join(&f), &svg)?;
            figures.push(f);
        }
    }
    if !figures.is_empty() {
        md += "## Plots\n\n";
        for f in &figures {
            md += &format!("![{f}]({f})\n\n");
        }
    }
    write_atomic(&cli.out.join("pmapbench.csv"), &csv(&rows))?;
    write_atomic(&cli.out.join("results.md"), &md)?;
    eprintln!(
        "pmapbench: {} rows in {elapsed:.0} s; wrote {}",
        rows.len(),
        cli.out.join("results.md").display()
    );
    if cli.work.is_none() && !cli.keep {
        let _ = std::fs::remove_dir_all(&work);
    }
    if cli.check {
        let broken = check(&rows);
        if !broken.is_empty() {
            bail!(
                "{} error bound(s) broken:\n  {}",
                broken.len(),
                broken.join("\n  ")
            );
        }
        eprintln!("pmapbench: every error bound holds");
    }
    Ok(())
}
