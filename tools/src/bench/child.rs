//! Running one of the suite's programs as a child process, as a user would, and measuring
//! it: wall time (our clock around the child) and peak resident set size.
//!
//! Peak RSS comes from GNU time (`/usr/bin/time -f %M`, the kernel's `ru_maxrss` of the
//! child as `wait4` reports it) when it is installed; without it the figure is left out
//! rather than guessed.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const GNU_TIME: &str = "/usr/bin/time";

/// Where the programs are and how to run them.
#[derive(Debug, Clone)]
pub struct Runner {
    /// Folder holding oconv, mkpmap, rtrace, pmapinfo, pmaptool.
    pub bin_dir: PathBuf,
    /// Measure peak RSS through GNU time.
    pub gnu_time: bool,
}

/// What one run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub stdout: Vec<u8>,
    pub stderr: String,
    pub wall: f64,
    /// Peak resident set size, bytes.
    pub peak_rss: Option<u64>,
}

impl Runner {
    /// Programs beside `exe` (the bench's own executable: they share the target folder).
    pub fn beside(exe: &Path) -> Result<Runner> {
        let bin_dir = exe
            .parent()
            .context("cannot tell the folder of the running executable")?
            .to_path_buf();
        Ok(Runner::new(bin_dir))
    }

    pub fn new(bin_dir: PathBuf) -> Runner {
        let gnu_time = Command::new(GNU_TIME)
            .args(["-f", "%M", "true"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        Runner { bin_dir, gnu_time }
    }

    pub fn program(&self, name: &str) -> PathBuf {
        self.bin_dir
            .join(format!("{name}{}", std::env::consts::EXE_SUFFIX))
    }

    /// Checks that every program the suite drives is present.
    pub fn check(&self) -> Result<()> {
        for p in ["oconv", "mkpmap", "rtrace", "pmapinfo", "pmaptool"] {
            let path = self.program(p);
            if !path.is_file() {
                bail!(
                    "{}: not found (build the tools first: cargo build --release -p radphoton-tools --bins)",
                    path.display()
                );
            }
        }
        Ok(())
    }

    /// Runs `prog args` in `dir`, stdin from `input` (or nothing); fails with the child's
    /// error message when it exits non-zero.
    pub fn run(
        &self,
        prog: &str,
        args: &[String],
        dir: &Path,
        input: Option<&Path>,
    ) -> Result<RunResult> {
        let exe = self.program(prog);
        let rss_file = dir.join(format!(".{prog}.rss"));
        let mut cmd = if self.gnu_time {
            let mut c = Command::new(GNU_TIME);
            c.arg("-f").arg("%M").arg("-o").arg(&rss_file).arg(&exe);
            c
        } else {
            Command::new(&exe)
        };
        cmd.args(args).current_dir(dir);
        match input {
            Some(p) => {
                let f = std::fs::File::open(p)
                    .with_context(|| format!("cannot open {}", p.display()))?;
                cmd.stdin(f);
            }
            None => {
                cmd.stdin(Stdio::null());
            }
        }
        let start = Instant::now();
        let out = cmd
            .output()
            .with_context(|| format!("cannot start {}", exe.display()))?;
        let wall = start.elapsed().as_secs_f64();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let peak_rss = if self.gnu_time {
            let text = std::fs::read_to_string(&rss_file).unwrap_or_default();
            let _ = std::fs::remove_file(&rss_file);
            // GNU time adds "Command exited with non-zero status" lines before the figure.
            text.lines()
                .last()
                .and_then(|l| l.trim().parse::<u64>().ok())
                .map(|kib| kib * 1024)
        } else {
            None
        };
        if !out.status.success() {
            let first = stderr
                .lines()
                .find(|l| !l.starts_with("Command exited"))
                .unwrap_or("");
            bail!("{prog} {} failed: {}", args.join(" "), first.trim());
        }
        Ok(RunResult {
            stdout: out.stdout,
            stderr,
            wall,
            peak_rss,
        })
    }
}

/// `rtrace -h` output: one line of three numbers per ray; the grey value is their mean.
pub fn parse_rtrace(stdout: &[u8], expected: usize) -> Result<Vec<f64>> {
    let text = String::from_utf8_lossy(stdout);
    let mut values = Vec::with_capacity(expected);
    for (n, line) in text.lines().enumerate() {
        let nums: Vec<f64> = line
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("rtrace output line {}: not numbers: {line}", n + 1))?;
        if nums.len() != 3 {
            bail!(
                "rtrace output line {}: expected 3 values, got {}",
                n + 1,
                nums.len()
            );
        }
        values.push((nums[0] + nums[1] + nums[2]) / 3.0);
    }
    if values.len() != expected {
        bail!("rtrace gave {} values for {expected} sensors", values.len());
    }
    Ok(values)
}

/// What `pmapinfo` says about a map: stored photons, average flux (per channel mean) and
/// file size.
#[derive(Debug, Clone, Copy, Default)]
pub struct MapInfo {
    pub photons: u64,
    pub average_flux: f64,
    pub bytes: u64,
}

impl MapInfo {
    pub fn total_flux(&self) -> f64 {
        self.photons as f64 * self.average_flux
    }
}

pub fn parse_pmapinfo(stdout: &[u8]) -> Result<MapInfo> {
    let text = String::from_utf8_lossy(stdout);
    let mut info = MapInfo::default();
    let mut seen = 0;
    for line in text.lines() {
        let Some((key, value)) = line.trim().split_once(':') else {
            continue;
        };
        let first = value.split_whitespace().next().unwrap_or("");
        match key {
            "Photons" => {
                info.photons = first.parse().context("pmapinfo: bad photon count")?;
                seen += 1;
            }
            "Average flux" => {
                info.average_flux = first.parse().context("pmapinfo: bad average flux")?;
                seen += 1;
            }
            "File size" => {
                info.bytes = first.parse().context("pmapinfo: bad file size")?;
                seen += 1;
            }
            _ => {}
        }
    }
    if seen != 3 {
        bail!("pmapinfo output lacks the photon count, average flux or file size:\n{text}");
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rtrace_lines_average_their_channels() {
        let v = parse_rtrace(b"1 2 3\t\n4.5e-1\t4.5e-1\t4.5e-1\t\n", 2).unwrap();
        assert_eq!(v, vec![2.0, 0.45]);
        assert!(parse_rtrace(b"1 2\n", 1).is_err());
        assert!(parse_rtrace(b"1 2 3\n", 2).is_err());
        assert!(parse_rtrace(b"1 x 3\n", 1).is_err());
    }

    #[test]
    fn pmapinfo_fields_are_read() {
        let text = b"g.pm:\n\tType:              Radphoton_Global_Photon_Map\n\tPhotons:           19723\n\tAverage flux:      2e-5\n\tFile size:         449667 bytes\n";
        let i = parse_pmapinfo(text).unwrap();
        assert_eq!(i.photons, 19723);
        assert_eq!(i.bytes, 449667);
        assert!((i.total_flux() - 19723.0 * 2e-5).abs() < 1e-15);
        assert!(parse_pmapinfo(b"Photons: 3\n").is_err());
    }
}
