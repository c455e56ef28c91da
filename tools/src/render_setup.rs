//! What `rpict` and `rtrace` share before tracing: the one call that turns an octree and
//! the rendering options into a [`RayTracer`] (opening the photon maps the options name),
//! and the octree's header lines, which both programs copy into their output headers as
//! RADIANCE does.

use crate::report;
use anyhow::{bail, Context, Result};
use radphoton::gather::PhotonMaps;
use radphoton::render::{RayTracer, RenderParams, Tracer};
use radphoton::scene::{LoadOptions, Warning};
use radphoton::world::{World, WorldOptions};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The `SOFTWARE=` value of our headers.
pub const SOFTWARE: &str = concat!("radphoton ", env!("CARGO_PKG_VERSION"));

/// Longest octree header read (a guard against a file that is not an octree).
const MAX_HEADER: u64 = 1 << 20;

/// A ray tracer ready to render, with the photon maps it gathers from (for `-t`).
pub struct Renderer {
    pub tracer: Box<dyn RayTracer>,
    pub photon_maps: Option<Arc<PhotonMaps>>,
    /// The `-af` file the irradiance cache was loaded from and is saved to, with the
    /// header text saved with it.
    pub ambient_file: Option<(PathBuf, String)>,
}

impl Renderer {
    /// Saves the irradiance cache to its `-af` file (loaded records and new ones), if
    /// there is one.
    pub fn save_ambient_file(&self) -> Result<()> {
        if let (Some((path, header)), Some(cache)) =
            (&self.ambient_file, self.tracer.irradiance_cache())
        {
            cache.save_file(path, header)?;
        }
        Ok(())
    }

    /// The irradiance cache's line of `-t` (none without a cache).
    pub fn cache_report(&self) -> Vec<String> {
        self.tracer
            .irradiance_cache()
            .map(|c| {
                let s = c.stats();
                let w = radphoton::render::irrcache::wave_stats();
                let mut lines = vec![format!(
                    "irradiance cache: {} records ({} loaded, {} computed), {} interpolations",
                    s.records, s.loaded, s.created, s.interpolated
                )];
                // Threads started units ahead of their wave: how many, and how many
                // were rerun (their first run's work spent for nothing).
                if w.speculative > 0 {
                    lines.push(format!(
                        "cache waves: {} units, {} started early, {} rerun",
                        w.units, w.speculative, w.reruns
                    ));
                }
                lines
            })
            .unwrap_or_default()
    }

    /// The photon statistics lines of `-t` (none without photon maps).
    pub fn photon_report(&self) -> Vec<String> {
        self.photon_maps
            .as_ref()
            .map(|m| m.report_lines())
            .unwrap_or_default()
    }

    /// Fails with the first photon lookup error of the render (a corrupt block found
    /// while rendering), if there was one.
    pub fn check_photon_lookups(&self) -> Result<()> {
        if let Some(e) = self.photon_maps.as_ref().and_then(|m| m.take_failure()) {
            return Err(e.into());
        }
        Ok(())
    }
}

/// Loads the scene of `octree` and makes the ray tracer the drivers call. Warnings (from
/// the scene files and from preparing the world) go to standard error as `program`'s,
/// unless `-w-` turned them off.
pub fn load_tracer(
    program: &'static str,
    octree: &Path,
    params: &RenderParams,
) -> Result<Box<dyn RayTracer>> {
    Ok(load_renderer(program, octree, params)?.tracer)
}

/// As [`load_tracer`], keeping the photon maps at hand. The maps are opened (and checked:
/// missing, corrupt or wrong-type maps are errors naming the file) before the scene is
/// loaded. In photon mapping mode, as RADIANCE: `-ab 0` with a global map means one
/// bounce (the final gather), and a caustic map turns virtual sources off (`-dr 0`), since
/// its photons already carry that light.
pub fn load_renderer(
    program: &'static str,
    octree: &Path,
    params: &RenderParams,
) -> Result<Renderer> {
    let quiet = !params.warnings;
    let mut params = params.clone();
    let photon_maps = if params.photon.enabled() {
        let (maps, warnings) =
            PhotonMaps::open(&params.photon, params.photon_max_radius, Some(octree))?;
        if !quiet {
            for w in &warnings {
                report::warn(program, w);
            }
        }
        if maps.has_global() && params.ambient.bounces == 0 {
            params.ambient.bounces = 1;
        }
        if maps.has_caustic() {
            params.direct.relays = 0;
        }
        Some(Arc::new(maps))
    } else {
        None
    };
    let mut load = LoadOptions::default();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(PathBuf::from))
    {
        load.tool_dirs.push(dir);
    }
    load.on_warning = Some(Arc::new(move |w: &Warning| {
        if !quiet {
            report::warn(program, w);
        }
    }));
    let world = World::load(
        octree,
        &WorldOptions {
            load,
            scene_dir: None,
        },
    )?;
    if !quiet {
        for w in &world.warnings {
            report::warn(program, w);
        }
    }
    let mut tracer = Tracer::new(Arc::new(world), params);
    if !quiet {
        for w in tracer.relay_warnings() {
            report::warn(program, w);
        }
    }
    if let Some(m) = &photon_maps {
        tracer = tracer.with_photon_maps(m.clone());
    }
    let ambient_file = open_ambient_file(program, octree, &tracer)?;
    Ok(Renderer {
        tracer: Box::new(tracer),
        photon_maps,
        ambient_file,
    })
}

/// Loads the `-af` file into the tracer's irradiance cache when the file exists (it is
/// written after the render otherwise). As RADIANCE, `-aa 0` leaves the file alone, with
/// a warning.
fn open_ambient_file(
    program: &'static str,
    octree: &Path,
    tracer: &Tracer,
) -> Result<Option<(PathBuf, String)>> {
    let params = tracer.params();
    let a = &params.ambient;
    let Some(path) = &a.cache_file else {
        return Ok(None);
    };
    let Some(cache) = tracer.irradiance_cache() else {
        if a.accuracy <= 0.0 && params.warnings {
            report::warn(
                program,
                format!("zero ambient accuracy so \"{}\" not opened", path.display()),
            );
        }
        return Ok(None);
    };
    if path.exists() {
        cache.load_file(path)?;
    }
    let header = format!(
        "{program} -av {} {} {} -aw {} -ab {} -aa {} -ad {} -as {} -ar {} {}",
        a.value[0],
        a.value[1],
        a.value[2],
        a.value_weight,
        a.bounces,
        a.accuracy,
        a.divisions,
        a.super_samples,
        a.resolution,
        octree.display()
    );
    Ok(Some((path.clone(), header)))
}

/// The information header of an octree file, one entry a line (with its `#?RADIANCE`
/// identifier and `FORMAT=` line, which the callers drop).
pub fn octree_header_lines(octree: &Path) -> Result<Vec<String>> {
    let file = std::fs::File::open(octree)
        .with_context(|| format!("cannot open octree {}", octree.display()))?;
    let mut reader = BufReader::new(file).take(MAX_HEADER);
    let mut lines = Vec::new();
    loop {
        let mut buf = Vec::new();
        let n = reader
            .read_until(b'\n', &mut buf)
            .with_context(|| format!("cannot read octree {}", octree.display()))?;
        if n == 0 {
            bail!("{}: octree header ends early", octree.display());
        }
        let line = String::from_utf8_lossy(&buf);
        let line = line.trim_end_matches(['\n', '\r']);
        if lines.is_empty() && !line.starts_with("#?") {
            bail!("{}: not an octree (no header)", octree.display());
        }
        if line.is_empty() {
            return Ok(lines);
        }
        lines.push(line.to_string());
    }
}

/// The lines of a header worth copying into another: all but the identifier and FORMAT.
pub fn copied_header_lines(lines: &[String]) -> impl Iterator<Item = &String> {
    lines
        .iter()
        .filter(|l| !l.starts_with("#?") && !l.starts_with("FORMAT="))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_lines_of_an_octree() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.oct");
        std::fs::write(
            &p,
            b"#?RADIANCE\noconv a.rad\nFORMAT=Radiance_octree\n\n\x03\x01",
        )
        .unwrap();
        let lines = octree_header_lines(&p).unwrap();
        assert_eq!(
            lines,
            ["#?RADIANCE", "oconv a.rad", "FORMAT=Radiance_octree"]
        );
        let copied: Vec<&String> = copied_header_lines(&lines).collect();
        assert_eq!(copied, ["oconv a.rad"]);
        std::fs::write(&p, b"not an octree\n\n").unwrap();
        assert!(octree_header_lines(&p).is_err());
    }
}
