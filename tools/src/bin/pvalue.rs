//! pvalue: convert a RADIANCE picture to pixel values, or values back to a picture.
//!
//! Forward (default): one pixel per line, `x y r g b` with x from the left and y from
//! the bottom, in file order. Options (RADIANCE's): `-h` no header, `-H` no resolution
//! string, `-o` original values (undo EXPOSURE and COLORCORR), `-u` unique values only,
//! `-b` brightness only, `-R` blue-green-red order, `-g gamma`, `-d` (`-da`) data only,
//! `-di` integers 0..255+, `-db` bytes, `-dw` 16-bit words, `-df` floats, `-dd`
//! doubles (native byte order; `-dW`, `-dF`, `-dD` byte-swapped).
//! Reverse (`-r`): reads such values (with `-h` and `-H` as above; the resolution from
//! the input or `-y N +x M`) and writes a picture.

use anyhow::{bail, Context, Result};
use radphoton::cfmt::format_e;
use radphoton::picture::header::MAGIC;
use radphoton::picture::{Header, PictureReader, PictureWriter, Resolution};
use radphoton_tools::report;
use std::io::{self, BufRead, BufReader, Read, Write};

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Int,
    Byte,
    Float,
    Double,
    /// 16-bit words, 0 to 65535.
    Word,
}

impl Format {
    fn id(self, brightness: bool, data_only: bool) -> &'static str {
        match self {
            Format::Ascii | Format::Int => "ascii",
            Format::Byte if data_only && brightness => "8-bit_grey",
            Format::Byte if data_only => "24-bit_rgb",
            Format::Byte => "byte",
            Format::Float => "float",
            Format::Double => "double",
            Format::Word if brightness => "16-bit_grey",
            Format::Word => "16-bit_rgb",
        }
    }
}

/// A resolution from `-x`/`-y`: each axis as (decreasing, pixels), and whether `-y`
/// came first (scanlines run along x).
type GivenSize = (Option<(bool, usize)>, Option<(bool, usize)>, bool);

struct Options {
    header: bool,
    resolution: bool,
    unique: bool,
    original: bool,
    brightness: bool,
    bgr: bool,
    reverse: bool,
    data_only: bool,
    format: Format,
    /// Binary values byte-swapped (`-dF`, `-dD`, `-dW`).
    swap: bool,
    gamma: f64,
    size: GivenSize,
    input: Option<String>,
    command: Vec<String>,
}

fn main() -> std::process::ExitCode {
    report::run("pvalue", || {
        let args: Vec<String> = std::env::args().collect();
        let o = parse_args(&args)?;
        let input: Box<dyn BufRead> = match &o.input {
            Some(n) => Box::new(BufReader::new(
                std::fs::File::open(n).with_context(|| format!("can't open file \"{n}\""))?,
            )),
            None => Box::new(BufReader::new(io::stdin().lock())),
        };
        let name = o.input.clone().unwrap_or_else(|| "<stdin>".into());
        report::quiet_broken_pipe(if o.reverse {
            values_to_picture(input, &name, &o)
        } else {
            picture_to_values(input, &name, &o)
        })
    })
}

fn parse_args(args: &[String]) -> Result<Options> {
    let mut o = Options {
        header: true,
        resolution: true,
        unique: false,
        original: false,
        brightness: false,
        bgr: false,
        reverse: false,
        data_only: false,
        format: Format::Ascii,
        swap: false,
        gamma: 1.0,
        size: (None, None, false),
        input: None,
        command: command_line(args),
    };
    let mut i = 1;
    while i < args.len()
        && args[i].len() > 1
        && (args[i].starts_with('-') || args[i].starts_with('+'))
    {
        let a = &args[i];
        let minus = a.starts_with('-');
        let mut value = || -> Result<String> {
            i += 1;
            args.get(i)
                .cloned()
                .with_context(|| format!("missing value for option {a}"))
        };
        match &a[1..] {
            "h" => o.header = !minus,
            "H" => o.resolution = !minus,
            "u" => o.unique = minus,
            "o" => o.original = minus,
            "b" => o.brightness = minus,
            "R" => o.bgr = minus,
            "r" => o.reverse = minus,
            "g" => {
                let v = value()?;
                let g: f64 = v.parse().with_context(|| format!("bad gamma \"{v}\""))?;
                o.gamma = if minus { g } else { 1.0 / g };
            }
            d if d.starts_with('d') => {
                o.data_only = minus;
                o.format = match &d[1..] {
                    "" | "a" => Format::Ascii,
                    "i" => Format::Int,
                    "b" => Format::Byte,
                    "f" | "F" => Format::Float,
                    "d" | "D" => Format::Double,
                    "w" | "W" => Format::Word,
                    _ => bail!("unknown option: {a}"),
                };
                o.swap = matches!(&d[1..], "F" | "D" | "W");
                if !matches!(o.format, Format::Ascii | Format::Int) {
                    o.data_only = true;
                }
            }
            "x" | "y" => {
                let v = value()?;
                let n: usize = v
                    .parse()
                    .with_context(|| format!("bad resolution \"{v}\" for {a}"))?;
                o.resolution = false;
                if &a[1..] == "x" {
                    o.size.0 = Some((minus, n));
                } else {
                    if o.size.0.is_none() {
                        o.size.2 = true; // y given first: scanlines run along x
                    }
                    o.size.1 = Some((minus, n));
                }
            }
            _ => bail!("unknown option: {a}"),
        }
        i += 1;
    }
    match args.len() - i {
        0 => {}
        1 => o.input = Some(args[i].clone()),
        _ => bail!("bad # file arguments"),
    }
    Ok(o)
}

fn brightness(c: [f64; 3]) -> f64 {
    0.265074126 * c[0] + 0.670114631 * c[1] + 0.064811243 * c[2]
}

fn picture_to_values(input: Box<dyn BufRead>, name: &str, o: &Options) -> Result<()> {
    let mut r = PictureReader::new(input, name)?;
    let res = r.resolution;
    let mut scale = [1.0f64; 3];
    if o.original {
        let e = r.header.exposure();
        let cc = r.header.color_correction();
        for i in 0..3 {
            scale[i] = 1.0 / (e * cc[i]);
        }
    }
    let stdout = io::stdout();
    let mut out = io::BufWriter::new(stdout.lock());
    if o.header {
        writeln!(out, "{MAGIC}")?;
        for l in &r.header.lines {
            let consumed = o.original && (l.starts_with("EXPOSURE") || l.starts_with("COLORCORR"));
            if !consumed {
                writeln!(out, "{l}")?;
            }
        }
        writeln!(out, "{}", o.command.join(" "))?;
        writeln!(out, "FORMAT={}\n", o.format.id(o.brightness, o.data_only))?;
    }
    if o.resolution {
        writeln!(out, "{res}")?;
    }
    let order = if o.bgr { [2, 1, 0] } else { [0, 1, 2] };
    let mut line = vec![[0f32; 3]; res.scan_len()];
    let mut last: Option<[f32; 3]> = None;
    for s in 0..res.num_scans() {
        r.read_scanline(&mut line)?;
        for (p, px) in line.iter().enumerate() {
            if o.unique {
                if last == Some(*px) {
                    continue;
                }
                last = Some(*px);
            }
            let mut c = [0f64; 3];
            for i in 0..3 {
                c[i] = px[i] as f64 * scale[i];
                if o.gamma != 1.0 {
                    c[i] = c[i].max(0.0).powf(1.0 / o.gamma);
                }
            }
            if !o.data_only {
                // Position in image coordinates: x from the left, y from the bottom.
                let (x, row) = res.to_image(s, p);
                write!(out, "{:7} {:7} ", x, res.yres - 1 - row)?;
            }
            let vals: Vec<f64> = if o.brightness {
                vec![brightness(c)]
            } else {
                order.iter().map(|&k| c[k]).collect()
            };
            write_values(&mut out, &vals, o.format, o.swap)?;
        }
    }
    out.flush()?;
    Ok(())
}

/// Native-order bytes, reversed when `swap`.
fn ordered<const N: usize>(mut b: [u8; N], swap: bool) -> [u8; N] {
    if swap {
        b.reverse();
    }
    b
}

fn write_values(out: &mut impl Write, vals: &[f64], format: Format, swap: bool) -> io::Result<()> {
    match format {
        Format::Ascii => {
            let s: Vec<String> = vals
                .iter()
                .map(|v| format!("{:>15}", format_e(*v, 3)))
                .collect();
            writeln!(out, "{}", s.join(" "))
        }
        Format::Int => {
            let s: Vec<String> = vals
                .iter()
                .map(|v| ((v * 256.0) as i64).to_string())
                .collect();
            writeln!(out, "{}", s.join(" "))
        }
        Format::Byte => {
            let b: Vec<u8> = vals
                .iter()
                .map(|v| ((v * 256.0) as i64).clamp(0, 255) as u8)
                .collect();
            out.write_all(&b)
        }
        Format::Float => {
            for v in vals {
                out.write_all(&ordered((*v as f32).to_ne_bytes(), swap))?;
            }
            Ok(())
        }
        Format::Double => {
            for v in vals {
                out.write_all(&ordered(v.to_ne_bytes(), swap))?;
            }
            Ok(())
        }
        Format::Word => {
            for v in vals {
                let w = ((v * 65536.0) as i64).clamp(0, 65535) as u16;
                out.write_all(&ordered(w.to_ne_bytes(), swap))?;
            }
            Ok(())
        }
    }
}

/// Reads header lines up to the blank line.
fn read_text_header(r: &mut impl BufRead) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    loop {
        let mut l = String::new();
        if r.read_line(&mut l)? == 0 {
            bail!("header has no end");
        }
        let l = l.trim_end_matches('\n');
        if l.is_empty() {
            return Ok(lines);
        }
        lines.push(l.to_string());
    }
}

fn values_to_picture(mut input: Box<dyn BufRead>, name: &str, o: &Options) -> Result<()> {
    let mut header = Header::new();
    if o.header {
        let lines = read_text_header(&mut input).with_context(|| format!("reading {name}"))?;
        let want = o.format.id(o.brightness, o.data_only);
        for l in lines.into_iter().filter(|l| !l.starts_with("#?")) {
            match l.strip_prefix("FORMAT=") {
                Some(f) if f.trim() != want => {
                    bail!("wrong input format \"{}\" (expected {want})", f.trim())
                }
                Some(_) => {}
                None => header.push(l),
            }
        }
    }
    let res = if o.resolution {
        let mut l = String::new();
        input.read_line(&mut l)?;
        Resolution::parse(l.trim_end()).context("missing resolution")?
    } else {
        let ((xd, x), (yd, y)) = match o.size {
            (Some(x), Some(y), _) => (x, y),
            _ => bail!("missing resolution (give -y N +x M)"),
        };
        Resolution {
            xres: x,
            yres: y,
            y_major: o.size.2,
            x_decreasing: xd,
            y_decreasing: yd,
        }
    };
    if res.xres == 0 || res.yres == 0 {
        bail!("missing resolution (sizes must be positive)");
    }
    header.push_command(&o.command);
    // Values arrive in file order: stream them out scanline by scanline, in the
    // orientation given.
    let mut w = PictureWriter::to_stream_oriented(io::stdout(), "<stdout>", &header, res)?;
    let order = if o.bgr { [2, 1, 0] } else { [0, 1, 2] };
    let mut text = String::new();
    if matches!(o.format, Format::Ascii | Format::Int) {
        input.read_to_string(&mut text)?;
    }
    let mut words = text.split_whitespace();
    let per_pixel = if o.brightness { 1 } else { 3 };
    let mut line = vec![[0f32; 3]; res.scan_len()];
    for s in 0..res.num_scans() {
        for c in line.iter_mut() {
            let mut v = [0f64; 3];
            if matches!(o.format, Format::Ascii | Format::Int) && !o.data_only {
                words.next();
                words.next();
            }
            for k in v.iter_mut().take(per_pixel) {
                *k = read_value(&mut input, &mut words, o.format, o.swap)
                    .with_context(|| format!("{name}: values end at scanline {s}"))?;
            }
            if o.brightness {
                v = [v[0]; 3];
            }
            for i in 0..3 {
                let mut x = v[order[i]];
                if o.gamma != 1.0 {
                    x = x.max(0.0).powf(o.gamma);
                }
                c[i] = x as f32;
            }
        }
        w.write_scanline(&line)?;
    }
    w.finish()?;
    Ok(())
}

fn read_value<'a>(
    input: &mut impl Read,
    words: &mut impl Iterator<Item = &'a str>,
    format: Format,
    swap: bool,
) -> Result<f64> {
    Ok(match format {
        Format::Ascii => words.next().context("missing value")?.parse()?,
        Format::Int => {
            (words.next().context("missing value")?.parse::<i64>()? as f64 + 0.5) / 256.0
        }
        Format::Byte => {
            let mut b = [0u8; 1];
            input.read_exact(&mut b)?;
            (b[0] as f64 + 0.5) / 256.0
        }
        Format::Float => {
            let mut b = [0u8; 4];
            input.read_exact(&mut b)?;
            f32::from_ne_bytes(ordered(b, swap)) as f64
        }
        Format::Double => {
            let mut b = [0u8; 8];
            input.read_exact(&mut b)?;
            f64::from_ne_bytes(ordered(b, swap))
        }
        Format::Word => {
            let mut b = [0u8; 2];
            input.read_exact(&mut b)?;
            (u16::from_ne_bytes(ordered(b, swap)) as f64 + 0.5) / 65536.0
        }
    })
}

/// The command line as RADIANCE records it in headers: the program without its
/// directory, then the arguments.
fn command_line(args: &[String]) -> Vec<String> {
    let mut c = args.to_vec();
    if let Some(first) = c.first_mut() {
        if let Some(base) = std::path::Path::new(first.as_str()).file_name() {
            *first = base.to_string_lossy().into_owned();
        }
    }
    c
}
