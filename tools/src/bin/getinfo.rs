//! getinfo: print the information header of RADIANCE files (pictures, octrees, ...).
//!
//! `getinfo [-d|+d] [file ..]` prints each header (or with `-d` the dimensions: the
//! resolution string of a picture, the bounding cube of an octree; `+d` both);
//! `getinfo [-d] -` copies standard input without its header (and with `-d` without
//! the resolution string); `getinfo -a line ..` adds header lines to standard input.

use anyhow::{bail, Context, Result};
use radphoton_tools::report;
use std::io::{self, BufRead, BufReader, Read, Write};

/// What to print for each file.
#[derive(Clone, Copy, PartialEq)]
enum Show {
    Header,
    Dimensions,
    Both,
}

fn main() -> std::process::ExitCode {
    report::run("getinfo", || report::quiet_broken_pipe(body()))
}

fn body() -> Result<()> {
    {
        let args: Vec<String> = std::env::args().skip(1).collect();
        let mut show = Show::Header;
        let mut i = 0;
        while i < args.len() {
            match args[i].as_str() {
                "-d" => show = Show::Dimensions,
                "+d" => show = Show::Both,
                "-a" => return add_lines(&args[i + 1..]),
                "-" => return strip_header(show == Show::Dimensions),
                a if a.starts_with('-') && a.len() > 1 => {
                    bail!("unknown option {a} (expected -d, +d, -a or -)")
                }
                _ => break,
            }
            i += 1;
        }
        let stdout = io::stdout();
        let mut out = io::BufWriter::new(stdout.lock());
        if i == args.len() {
            let stdin = io::stdin();
            print_file(&mut stdin.lock(), None, show, &mut out)?;
        }
        for name in &args[i..] {
            let f = std::fs::File::open(name).with_context(|| format!("cannot open {name}"))?;
            print_file(&mut BufReader::new(f), Some(name), show, &mut out)
                .with_context(|| format!("reading {name}"))?;
        }
        out.flush()?;
        Ok(())
    }
}

/// Reads header lines up to the blank line (or end of input).
fn read_header(r: &mut impl BufRead) -> Result<(Vec<String>, bool)> {
    let mut lines = Vec::new();
    loop {
        let mut buf = Vec::new();
        if r.read_until(b'\n', &mut buf)? == 0 {
            return Ok((lines, false));
        }
        if buf.last() == Some(&b'\n') {
            buf.pop();
        }
        if buf.is_empty() {
            return Ok((lines, true));
        }
        lines.push(String::from_utf8_lossy(&buf).into_owned());
        if lines.len() > 1_000_000 {
            bail!("header too long; not a RADIANCE file?");
        }
    }
}

fn print_file(
    r: &mut impl BufRead,
    name: Option<&str>,
    show: Show,
    out: &mut impl Write,
) -> Result<()> {
    let (lines, complete) = read_header(r)?;
    if show != Show::Dimensions {
        if let Some(n) = name {
            writeln!(out, "{n}:")?;
        }
        for l in &lines {
            match name {
                Some(_) => writeln!(out, "\t{l}")?,
                None => writeln!(out, "{l}")?,
            }
        }
        writeln!(out)?;
    }
    if show != Show::Header {
        if !complete {
            bail!("header has no end");
        }
        let dims = dimensions(r, &lines)?;
        match name {
            Some(n) => writeln!(out, "{n}: {dims}")?,
            None => writeln!(out, "{dims}")?,
        }
    }
    Ok(())
}

/// The picture's resolution string or the octree's bounding cube.
fn dimensions(r: &mut impl BufRead, header: &[String]) -> Result<String> {
    let format = header
        .iter()
        .rev()
        .find_map(|l| l.strip_prefix("FORMAT="))
        .map(str::trim)
        .unwrap_or("");
    if format == "Radiance_octree" {
        let mut magic = [0u8; 2];
        r.read_exact(&mut magic)
            .context("octree ends before its magic number")?;
        let mut words = Vec::new();
        for _ in 0..4 {
            let mut w = Vec::new();
            r.read_until(0, &mut w)?;
            if w.pop() != Some(0) {
                bail!("octree ends inside its bounding cube");
            }
            words.push(String::from_utf8_lossy(&w).into_owned());
        }
        return Ok(words.join(" "));
    }
    let mut line = String::new();
    r.take(256).read_line(&mut line)?;
    let res = radphoton::picture::Resolution::parse(line.trim_end())
        .with_context(|| format!("no resolution string (format \"{format}\")"))?;
    Ok(res.to_string())
}

/// `getinfo -`: copies standard input without its header (and resolution string).
fn strip_header(drop_resolution: bool) -> Result<()> {
    let stdin = io::stdin();
    let mut r = stdin.lock();
    let (_, complete) = read_header(&mut r)?;
    if !complete {
        bail!("standard input: header has no end");
    }
    if drop_resolution {
        let mut line = Vec::new();
        r.read_until(b'\n', &mut line)?;
    }
    io::copy(&mut r, &mut io::stdout().lock())?;
    Ok(())
}

/// `getinfo -a line ..`: copies standard input with lines added to its header.
fn add_lines(extra: &[String]) -> Result<()> {
    let stdin = io::stdin();
    let mut r = stdin.lock();
    let (lines, complete) = read_header(&mut r)?;
    if !complete {
        bail!("standard input: header has no end");
    }
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    for l in lines.iter().chain(extra) {
        writeln!(out, "{l}")?;
    }
    writeln!(out)?;
    io::copy(&mut r, &mut out)?;
    out.flush()?;
    Ok(())
}
