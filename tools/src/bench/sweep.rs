//! The sweeps: which knob takes which values on which scenes, and running them.
//!
//! A sweep holds every setting at its baseline but one knob. Each step builds the scene's
//! photon map once per seed with `mkpmap` (re-encoded with `pmaptool` for the compression
//! knob), reads its count, flux and size with `pmapinfo`, and renders the scene's sensors
//! with `rtrace -I` through the map. Maps are shared between steps that build them with the
//! same command line (the bandwidth sweep renders one map per seed many times).

use super::child::{parse_pmapinfo, parse_rtrace, MapInfo, Runner};
use super::stats::{mean, relative_errors, ErrorStats};
use super::suite::{sensor_input, words, MapOption, Scene};
use anyhow::{Context, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Every knob of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// `mkpmap` target photon count.
    pub photons: u64,
    /// `rtrace -ap map k`: photons per estimate (the minimum with bias compensation).
    pub bandwidth: u32,
    /// `rtrace -ap map k kmax`: bias compensation between `k` and `kmax`.
    pub bias_max: Option<u32>,
    /// `mkpmap -app map n k -apP frac`: a precomputed global map (global scenes only).
    pub precompute: Option<f64>,
    /// `rtrace -am r`: fixed maximum search radius.
    pub max_radius: Option<f64>,
    /// `rtrace -aC n`: photons cached.
    pub cache_photons: Option<u64>,
    /// `pmaptool reencode --zstd L`: zstd blocks at level L (raw otherwise).
    pub zstd: Option<i32>,
    /// `-n` of both mkpmap and rtrace.
    pub threads: usize,
    /// `rtrace -apgt/-apct t`: irradiance threshold, as a multiple of the scene's mean
    /// photon-map irradiance at the sensors.
    pub threshold: Option<f64>,
    /// `rtrace` options replacing the scene's way of reaching the map (e.g. `-ab 1 -ad 64`,
    /// a final gather, instead of `-ab -1`).
    pub gather: Option<String>,
}

impl Settings {
    pub fn baseline(photons: u64) -> Settings {
        Settings {
            photons,
            bandwidth: 50,
            bias_max: None,
            precompute: None,
            max_radius: None,
            cache_photons: None,
            zstd: None,
            threads: 1,
            threshold: None,
            gather: None,
        }
    }
}

/// One knob's sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub knob: &'static str,
    /// What the knob is, for the tables.
    pub title: &'static str,
    pub scenes: Vec<String>,
    pub steps: Vec<(String, Settings)>,
}

/// How much to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// The CI subset: small maps, few steps (seconds in a debug build).
    Quick,
    /// The published sweep (minutes in a release build).
    Full,
}

/// The global medium options (`-me r g b`, `-ma r g b`, `-mg g`) among a scene's rendering
/// options: mkpmap must trace photons through the same medium.
pub fn medium_options(options: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < options.len() {
        let values = match options[i].as_str() {
            "-me" | "-ma" => 3,
            "-mg" => 1,
            _ => 0,
        };
        if values > 0 && i + values < options.len() {
            out.extend_from_slice(&options[i..=i + values]);
            i += values;
        }
        i += 1;
    }
    out
}

fn vary(base: &Settings, f: impl Fn(&mut Settings)) -> Settings {
    let mut s = base.clone();
    f(&mut s);
    s
}

fn photon_label(n: u64) -> String {
    if n >= 1_000_000 && n / 1_000_000 * 1_000_000 == n {
        format!("{}m", n / 1_000_000)
    } else if n >= 1000 && n / 1000 * 1000 == n {
        format!("{}k", n / 1000)
    } else {
        n.to_string()
    }
}

/// The sweeps of `scale`.
pub fn plan(scale: Scale) -> Vec<Sweep> {
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut all = names(&[
        "furnace30",
        "furnace50",
        "furnace80",
        "plane",
        "mirror",
        "focus",
    ]);
    if scale == Scale::Full {
        // The focusing caustic's rims: reported (the kNN blur against N and k), not bounded.
        all.push("focusrim".into());
    }
    let furnaces = names(&["furnace30", "furnace50", "furnace80"]);
    let (base_n, counts, big): (u64, Vec<u64>, u64) = match scale {
        Scale::Quick => (5_000, vec![2_000, 8_000], 8_000),
        Scale::Full => (
            50_000,
            vec![5_000, 20_000, 50_000, 200_000, 1_000_000],
            1_000_000,
        ),
    };
    let base = Settings::baseline(base_n);
    let big_base = Settings::baseline(big);
    let mut sweeps = vec![Sweep {
        knob: "photons",
        title: "photon count (mkpmap target)",
        scenes: all.clone(),
        steps: counts
            .iter()
            .map(|&n| (photon_label(n), vary(&base, |s| s.photons = n)))
            .collect(),
    }];
    let bandwidths: &[u32] = match scale {
        Scale::Quick => &[20, 80],
        Scale::Full => &[10, 25, 50, 100, 200, 400],
    };
    sweeps.push(Sweep {
        knob: "bandwidth",
        title: "photons per estimate (rtrace -ap map k)",
        scenes: all.clone(),
        steps: bandwidths
            .iter()
            .map(|&k| (k.to_string(), vary(&base, |s| s.bandwidth = k)))
            .collect(),
    });
    let fractions: &[f64] = match scale {
        Scale::Quick => &[0.25],
        Scale::Full => &[0.05, 0.1, 0.25, 0.5, 1.0],
    };
    sweeps.push(Sweep {
        knob: "precompute",
        title: "precomputed fraction (mkpmap -app map n k -apP frac)",
        scenes: furnaces.clone(),
        steps: fractions
            .iter()
            .map(|&f| (f.to_string(), vary(&base, |s| s.precompute = Some(f))))
            .collect(),
    });
    if scale == Scale::Full {
        sweeps.push(Sweep {
            knob: "precompute-bandwidth",
            title: "bandwidth of the precomputed irradiance (mkpmap -app map n k, -apP 0.25)",
            scenes: names(&["furnace50"]),
            steps: [10u32, 25, 50, 100, 200, 400]
                .iter()
                .map(|&k| {
                    let s = vary(&base, |s| {
                        s.precompute = Some(0.25);
                        s.bandwidth = k;
                    });
                    (k.to_string(), s)
                })
                .collect(),
        });
        sweeps.push(Sweep {
            knob: "bias",
            title: "bias compensation bounds (rtrace -ap map kmin kmax)",
            scenes: names(&["furnace50", "plane", "mirror", "focus", "focusrim"]),
            steps: [
                (50u32, None),
                (25, Some(100u32)),
                (25, Some(400)),
                (50, Some(800)),
            ]
            .iter()
            .map(|&(k, m)| {
                let label = match m {
                    Some(m) => format!("{k}-{m}"),
                    None => format!("{k} (off)"),
                };
                (
                    label,
                    vary(&base, |s| {
                        s.bandwidth = k;
                        s.bias_max = m;
                    }),
                )
            })
            .collect(),
        });
        sweeps.push(Sweep {
            knob: "radius",
            title: "maximum search radius (rtrace -am r; the manual's irradiance thresholds)",
            scenes: names(&["furnace50", "plane", "mirror"]),
            steps: [0.02, 0.05, 0.1, 0.3]
                .iter()
                .map(|&r| (r.to_string(), vary(&base, |s| s.max_radius = Some(r))))
                .collect(),
        });
        sweeps.push(Sweep {
            knob: "threshold",
            title: "irradiance threshold (rtrace -apgt/-apct, times the mean map irradiance)",
            scenes: names(&["furnace50", "mirror", "focus"]),
            steps: [0.1, 1.0, 3.0, 10.0]
                .iter()
                .map(|&t| (format!("{t}x"), vary(&base, |s| s.threshold = Some(t))))
                .collect(),
        });
        sweeps.push(Sweep {
            knob: "gather",
            title: "direct visualisation (-ab -1) or final gather (-ab 1 -ad n)",
            scenes: names(&["furnace30", "furnace80"]),
            steps: [
                "-ab -1",
                "-ab 1 -ad 16",
                "-ab 1 -ad 64",
                "-ab 1 -ad 16 -dt 0",
                "-ab 1 -ad 64 -dt 0",
            ]
            .iter()
            .map(|&g| {
                (
                    g.to_string(),
                    vary(&base, |s| s.gather = Some(g.to_string())),
                )
            })
            .collect(),
        });
        sweeps.push(Sweep {
            knob: "cache",
            title:
                "photon cache budget (rtrace -aC photons; zstd 3 map: raw maps are read in place)",
            scenes: names(&["furnace50"]),
            steps: [20_000u64, 100_000, 300_000, 2_000_000]
                .iter()
                .map(|&c| {
                    let s = vary(&big_base, |s| {
                        s.cache_photons = Some(c);
                        s.zstd = Some(3);
                    });
                    (photon_label(c), s)
                })
                .collect(),
        });
        sweeps.push(Sweep {
            knob: "threads",
            title: "threads (-n of mkpmap and rtrace)",
            scenes: names(&["furnace50"]),
            steps: [1usize, 2]
                .iter()
                .map(|&t| (t.to_string(), vary(&big_base, |s| s.threads = t)))
                .collect(),
        });
    }
    let levels: &[Option<i32>] = match scale {
        Scale::Quick => &[None, Some(3)],
        Scale::Full => &[None, Some(1), Some(3), Some(9), Some(19)],
    };
    sweeps.push(Sweep {
        knob: "compression",
        title: "block compression (pmaptool reencode --zstd L)",
        scenes: names(&["furnace50"]),
        steps: levels
            .iter()
            .map(|&l| {
                let label = l.map_or("raw".to_string(), |l| format!("zstd {l}"));
                (label, vary(&big_base, |s| s.zstd = l))
            })
            .collect(),
    });
    sweeps.extend(medium_sweeps(scale));
    sweeps
}

/// The homogeneous medium's photon-count and bandwidth sweeps. Volume estimates smooth the
/// fluence over a sphere, whose bias grows as (k/N)^(2/3) (the ball average of the diffusion
/// fluence is `phi (1 + mu^2 R^2 / 10)`): measured +8.7 % at 2k photons and k = 50, so the
/// medium starts at 20k, where it is within the suite's bounds (docs/media.md).
fn medium_sweeps(scale: Scale) -> Vec<Sweep> {
    let (base_n, counts): (u64, Vec<u64>) = match scale {
        Scale::Quick => (50_000, vec![50_000, 100_000]),
        Scale::Full => (100_000, vec![20_000, 50_000, 100_000, 300_000, 1_000_000]),
    };
    let bandwidths: &[u32] = match scale {
        Scale::Quick => &[20, 80],
        Scale::Full => &[10, 25, 50, 100, 200, 400],
    };
    let base = Settings::baseline(base_n);
    let scenes = vec!["medium".to_string()];
    vec![
        Sweep {
            knob: "photons",
            title: "photon count (mkpmap target)",
            scenes: scenes.clone(),
            steps: counts
                .iter()
                .map(|&n| (photon_label(n), vary(&base, |s| s.photons = n)))
                .collect(),
        },
        Sweep {
            knob: "bandwidth",
            title: "photons per estimate (rtrace -ap map k)",
            scenes,
            steps: bandwidths
                .iter()
                .map(|&k| (k.to_string(), vary(&base, |s| s.bandwidth = k)))
                .collect(),
        },
    ]
}

/// One step's measurements, averaged over seeds.
#[derive(Debug, Clone)]
pub struct Row {
    pub scene: String,
    pub knob: String,
    pub value: String,
    pub seeds: usize,
    /// Photons per estimate (the minimum when bias compensation is on); 0 for Classic.
    pub bandwidth: u32,
    pub photons: f64,
    pub map_bytes: f64,
    /// mkpmap (+ pmaptool) wall seconds.
    pub build_s: f64,
    pub build_rss: Option<u64>,
    pub render_s: Option<f64>,
    pub render_rss: Option<u64>,
    /// The map's total flux (or, for precomputed maps, mean stored irradiance) against the
    /// analytic value.
    pub map_error: Option<ErrorStats>,
    /// The sensors' irradiance against the analytic value, relative to the map's part.
    pub irradiance: Option<ErrorStats>,
    /// "ok", or why something is missing.
    pub status: String,
}

/// A scene written out and compiled.
pub struct Prepared {
    pub scene: Scene,
    pub dir: PathBuf,
    pub octree: String,
    pub sensors: PathBuf,
}

/// Writes `scene` into `work/<name>/` and compiles its octree.
pub fn prepare(runner: &Runner, scene: &Scene, work: &Path) -> Result<Prepared> {
    let dir = work.join(&scene.name);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    std::fs::write(dir.join("scene.rad"), &scene.rad)?;
    let sensors = dir.join("sensors.txt");
    std::fs::write(&sensors, sensor_input(&scene.sensors))?;
    let out = runner.run("oconv", &words("scene.rad"), &dir, None)?;
    std::fs::write(dir.join("scene.oct"), &out.stdout)?;
    Ok(Prepared {
        scene: scene.clone(),
        dir,
        octree: "scene.oct".into(),
        sensors,
    })
}

/// Runs the Classic-renderer checks of a scene (no photon map; deterministic, one run).
pub fn classic_rows(runner: &Runner, p: &Prepared) -> Vec<Row> {
    p.scene
        .classic
        .iter()
        .map(|check| {
            let mut args = words("-h -i -aa 0");
            args.extend(check.options.iter().cloned());
            args.push(p.octree.clone());
            let mut row = empty_row(&p.scene.name, "classic", &check.options.join(" "), 1);
            if !check.bounded {
                row.status = "known issue, not bounded (docs/pmapbench.md)".into();
            }
            match runner
                .run("rtrace", &args, &p.dir, Some(&p.sensors))
                .and_then(|r| Ok((parse_rtrace(&r.stdout, p.scene.sensors.len())?, r)))
            {
                Ok((values, r)) => {
                    row.render_s = Some(r.wall);
                    row.render_rss = r.peak_rss;
                    row.irradiance = relative_errors(&[values], &check.expected);
                }
                Err(e) => row.status = format!("failed: {e}"),
            }
            row
        })
        .collect()
}

fn empty_row(scene: &str, knob: &str, value: &str, seeds: usize) -> Row {
    Row {
        scene: scene.into(),
        knob: knob.into(),
        value: value.into(),
        seeds,
        bandwidth: 0,
        photons: 0.0,
        map_bytes: 0.0,
        build_s: 0.0,
        build_rss: None,
        render_s: None,
        render_rss: None,
        map_error: None,
        irradiance: None,
        status: "ok".into(),
    }
}

/// A built map and what building it cost.
#[derive(Debug, Clone)]
struct Built {
    path: String,
    info: MapInfo,
    wall: f64,
    rss: Option<u64>,
}

/// Runs sweeps, sharing maps between steps and remembering whether `rtrace` gathers.
pub struct Bench<'a> {
    pub runner: &'a Runner,
    pub seeds: Vec<u64>,
    /// Why `rtrace -ap` failed, per kind of map: the render half is then skipped for it.
    pub gather_pending: Vec<(MapOption, String)>,
    maps: HashMap<String, Built>,
    serial: usize,
}

impl<'a> Bench<'a> {
    pub fn new(runner: &'a Runner, seeds: Vec<u64>) -> Bench<'a> {
        Bench {
            runner,
            seeds,
            gather_pending: Vec::new(),
            maps: HashMap::new(),
            serial: 0,
        }
    }

    /// Why maps of kind `map` cannot be rendered, if they cannot.
    pub fn pending(&self, map: MapOption) -> Option<&str> {
        self.gather_pending
            .iter()
            .find(|(m, _)| *m == map)
            .map(|(_, why)| why.as_str())
    }

    /// Removes the maps of the last scene (they can be large).
    pub fn forget_maps(&mut self, p: &Prepared) {
        for b in self.maps.values() {
            let _ = std::fs::remove_file(p.dir.join(&b.path));
        }
        self.maps.clear();
    }

    fn build(&mut self, p: &Prepared, s: &Settings, seed: u64) -> Result<Built> {
        let mut args = vec!["-apr".to_string(), seed.to_string()];
        args.extend(["-n".to_string(), s.threads.to_string()]);
        let option = match (s.precompute, p.scene.map) {
            (Some(_), MapOption::Global) => "-app",
            (_, m) => m.flag(),
        };
        let key = format!(
            "{option} {} {:?} {:?} {} {seed}",
            s.photons, s.precompute, s.zstd, s.threads
        );
        let key = if s.precompute.is_some() {
            format!("{key} k{}", s.bandwidth)
        } else {
            key
        };
        if let Some(b) = self.maps.get(&key) {
            return Ok(b.clone());
        }
        self.serial += 1;
        let raw = format!("map{}.pm", self.serial);
        args.extend([option.to_string(), raw.clone(), s.photons.to_string()]);
        if let Some(f) = s.precompute {
            args.extend([s.bandwidth.to_string(), "-apP".into(), f.to_string()]);
        }
        args.extend(medium_options(&p.scene.gather_options));
        args.push(p.octree.clone());
        let made = self.runner.run("mkpmap", &args, &p.dir, None)?;
        let (mut wall, rss) = (made.wall, made.peak_rss);
        let mut path = raw.clone();
        if let Some(level) = s.zstd {
            let packed = format!("map{}z.pm", self.serial);
            let r = self.runner.run(
                "pmaptool",
                &words(&format!("reencode --zstd {level} {raw} {packed}")),
                &p.dir,
                None,
            )?;
            wall += r.wall;
            let _ = std::fs::remove_file(p.dir.join(&raw));
            path = packed;
        }
        let info = parse_pmapinfo(
            &self
                .runner
                .run("pmapinfo", &[path.clone()], &p.dir, None)?
                .stdout,
        )?;
        let b = Built {
            path,
            info,
            wall,
            rss,
        };
        self.maps.insert(key, b.clone());
        Ok(b)
    }

    fn render(
        &mut self,
        p: &Prepared,
        s: &Settings,
        map: &str,
    ) -> Result<(Vec<f64>, f64, Option<u64>)> {
        let mut args = words("-h -i -aa 0");
        args.extend(["-n".to_string(), s.threads.to_string()]);
        match &s.gather {
            Some(g) => args.extend(words(g)),
            None => args.extend(p.scene.gather_options.iter().cloned()),
        }
        args.extend(["-ap".to_string(), map.to_string(), s.bandwidth.to_string()]);
        if let Some(m) = s.bias_max {
            args.push(m.to_string());
        }
        if let Some(r) = s.max_radius {
            args.extend(["-am".to_string(), r.to_string()]);
        }
        if let Some(t) = s.threshold {
            let option = match p.scene.map {
                MapOption::Caustic => "-apct",
                MapOption::Volume => "-apvt",
                _ => "-apgt",
            };
            let sensors = &p.scene.sensors;
            let level = sensors.iter().map(|x| x.component).sum::<f64>() / sensors.len() as f64;
            args.extend([option.to_string(), format!("{:e}", t * level)]);
        }
        if let Some(c) = s.cache_photons {
            args.extend(["-aC".to_string(), c.to_string()]);
        }
        args.push(p.octree.clone());
        let r = self.runner.run("rtrace", &args, &p.dir, Some(&p.sensors))?;
        let values = parse_rtrace(&r.stdout, p.scene.sensors.len())?;
        Ok((values, r.wall, r.peak_rss))
    }

    /// One step on one scene, over every seed.
    pub fn step(&mut self, p: &Prepared, knob: &str, label: &str, s: &Settings) -> Row {
        let mut row = empty_row(&p.scene.name, knob, label, self.seeds.len());
        row.bandwidth = s.bandwidth;
        let (mut infos, mut walls, mut rss) = (Vec::new(), Vec::new(), None::<u64>);
        let (mut values, mut render_walls, mut render_rss) = (Vec::new(), Vec::new(), None::<u64>);
        for seed in self.seeds.clone() {
            let built = match self.build(p, s, seed) {
                Ok(b) => b,
                Err(e) => {
                    row.status = format!("failed: {e:#}");
                    return row;
                }
            };
            infos.push(built.info);
            walls.push(built.wall);
            rss = rss.max(built.rss);
            if self.pending(p.scene.map).is_some() {
                continue;
            }
            match self.render(p, s, &built.path) {
                Ok((v, w, r)) => {
                    values.push(v);
                    render_walls.push(w);
                    render_rss = render_rss.max(r);
                }
                Err(e) => {
                    let msg = format!("{e:#}");
                    if msg.contains("-ap") || msg.contains("not yet supported") {
                        self.gather_pending.push((p.scene.map, msg));
                    } else {
                        row.status = format!("render failed: {msg}");
                    }
                }
            }
        }
        row.photons = mean(&infos.iter().map(|i| i.photons as f64).collect::<Vec<_>>());
        row.map_bytes = mean(&infos.iter().map(|i| i.bytes as f64).collect::<Vec<_>>());
        row.build_s = mean(&walls);
        row.build_rss = rss;
        // A precomputed map stores irradiance; its mean must be the wall's (furnace only).
        let (expected, measured): (f64, Vec<Vec<f64>>) = if s.precompute.is_some() {
            let e = p.scene.wall_irradiance.unwrap_or(f64::NAN);
            let m = infos.iter().map(|i| vec![i.average_flux]).collect();
            (e, m)
        } else {
            let m = infos.iter().map(|i| vec![i.total_flux()]).collect();
            (p.scene.map_flux, m)
        };
        row.map_error = relative_errors(&measured, &[(expected, expected)]);
        if !values.is_empty() {
            let expected: Vec<(f64, f64)> = p
                .scene
                .sensors
                .iter()
                .map(|x| (x.total, x.component))
                .collect();
            row.irradiance = relative_errors(&values, &expected);
            row.render_s = Some(mean(&render_walls));
            row.render_rss = render_rss;
        } else if let Some(why) = self.pending(p.scene.map) {
            if row.status == "ok" {
                row.status = format!("render pending: {why}");
            }
        }
        row
    }
}
