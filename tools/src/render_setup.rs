//! What `rpict` and `rtrace` share before tracing: the one call that turns an octree and
//! the rendering options into a [`RayTracer`], and the octree's header lines, which both
//! programs copy into their output headers as RADIANCE does.

use crate::report;
use anyhow::{bail, Context, Result};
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

/// Loads the scene of `octree` and makes the ray tracer the drivers call. Warnings (from
/// the scene files and from preparing the world) go to standard error as `program`'s,
/// unless `-w-` turned them off.
pub fn load_tracer(
    program: &'static str,
    octree: &Path,
    params: &RenderParams,
) -> Result<Box<dyn RayTracer>> {
    let quiet = !params.warnings;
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
    let tracer = Tracer::new(Arc::new(world), params.clone());
    if !quiet {
        for w in tracer.relay_warnings() {
            report::warn(program, w);
        }
    }
    Ok(Box::new(tracer))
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
