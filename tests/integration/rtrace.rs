//! rtrace on small scenes: option errors, input formats, every -o letter, binary and RGBE
//! output, the header, -defaults against RADIANCE's, and determinism over thread counts.

use crate::common::shared_dir;
use radphoton::picture::Picture;
use std::path::Path;
use std::process::{Command, Output};

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// A glowing floor (radiance 1 2 3) at z = 0 with a grey plastic wall at x = 5.
const SCENE: &str = "\
void glow floor_glow 0 0 4 1 2 3 0
floor_glow polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
void plastic grey 0 0 5 .5 .5 .5 0 0
grey polygon wall 0 0 12 5 -10 0 5 10 0 5 10 10 5 -10 10
";

pub use crate::common::scene_octree;

fn rtrace(args: &[&str], input: &[u8], dir: &Path) -> Output {
    crate::common::run_tool_with_input(RTRACE, args, input, dir)
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "rtrace failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn fails_with(o: Output, message: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure, got {err}");
    assert!(err.contains(message), "expected \"{message}\" in: {err}");
}

#[test]
fn option_errors_are_clear() {
    let (dir, _) = scene_octree(SCENE);
    let d = dir.path();
    fails_with(
        rtrace(&["-zz", "scene.oct"], b"", d),
        "command line error at '-zz'",
    );
    fails_with(rtrace(&[], b"", d), "missing octree argument");
    fails_with(rtrace(&["-fq", "scene.oct"], b"", d), "-fq");
    fails_with(rtrace(&["-ovt", "scene.oct"], b"", d), "trace output");
    fails_with(rtrace(&["-ab", "two", "scene.oct"], b"", d), "-ab");
    fails_with(rtrace(&["-aF", "x.amb", "scene.oct"], b"", d), "-aF");
    fails_with(
        rtrace(&["-ffc", "-ovL", "scene.oct"], b"", d),
        "value output only",
    );
    fails_with(rtrace(&["no.oct"], b"", d), "no.oct");
}

#[test]
fn malformed_rays_name_the_line() {
    let (dir, _) = scene_octree(SCENE);
    let out = rtrace(
        &["-h", "scene.oct"],
        b"0 0 1 0 0 -1\n0 0 1 0 0 oops\n",
        dir.path(),
    );
    fails_with(out, "input line 2: bad ray value \"oops\"");
}

#[test]
fn header_and_every_output_letter() {
    let (dir, _) = scene_octree(SCENE);
    let out = ok(rtrace(
        &["-odvVwWlLcpnNsmM", "scene.oct"],
        b"1 2 3 0 0 -2\n",
        dir.path(),
    ));
    let text = String::from_utf8(out.stdout).unwrap();
    let (header, body) = text
        .split_once("\n\n")
        .expect("header ends in a blank line");
    let lines: Vec<&str> = header.lines().collect();
    assert_eq!(lines[0], "#?RADIANCE");
    assert_eq!(lines[1], "oconv scene.rad", "the octree's header is copied");
    assert_eq!(lines[2], "rtrace -odvVwWlLcpnNsmM");
    assert!(lines[3].starts_with("SOFTWARE= radphoton"));
    assert_eq!(*lines.last().unwrap(), "FORMAT=ascii");
    let f: Vec<&str> = body.trim_end_matches('\n').split('\t').collect();
    let num = |i: usize| f[i].parse::<f64>().unwrap();
    // d, v (the glow's radiance), V = v, w = 1, W = 1, l and L (3 to the floor),
    // p, n, N; then names.
    assert_eq!((num(0), num(1), num(2)), (0.0, 0.0, -1.0));
    assert_eq!((num(3), num(4), num(5)), (1.0, 2.0, 3.0));
    assert_eq!((num(6), num(7), num(8)), (1.0, 2.0, 3.0));
    assert_eq!((num(9), num(10), num(11), num(12)), (1.0, 1.0, 1.0, 1.0));
    assert_eq!((num(13), num(14)), (3.0, 3.0));
    assert_eq!((num(17), num(18), num(19)), (1.0, 2.0, 0.0));
    assert_eq!((num(20), num(21), num(22)), (0.0, 0.0, 1.0));
    assert_eq!((num(23), num(24), num(25)), (0.0, 0.0, 1.0));
    assert_eq!(&f[26..29], ["floor", "floor_glow", "floor_glow"]);
}

#[test]
fn misses_and_flushes() {
    let (dir, _) = scene_octree(SCENE);
    // Up into nothing, then a zero direction (an empty record).
    let out = ok(rtrace(
        &["-h-", "-ovLs", "scene.oct"],
        b"0 0 1 0 0 1\n0 0 1 0 0 0\n",
        dir.path(),
    ));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    let zero = "0.000000e+00";
    assert_eq!(
        lines[0],
        format!("{zero}\t{zero}\t{zero}\t1.000000e+10\t*\t")
    );
    assert_eq!(lines[1], lines[0]);
}

#[test]
fn binary_input_and_output() {
    let (dir, _) = scene_octree(SCENE);
    let mut input = Vec::new();
    for v in [1.0f32, 2.0, 3.0, 0.0, 0.0, -1.0] {
        input.extend_from_slice(&v.to_ne_bytes());
    }
    let out = ok(rtrace(
        &["-h", "-ffd", "-ovL", "scene.oct"],
        &input,
        dir.path(),
    ));
    let vals: Vec<f64> = out
        .stdout
        .chunks_exact(8)
        .map(|c| f64::from_ne_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(vals, [1.0, 2.0, 3.0, 3.0]);
    // Half a ray is an error naming the ray.
    fails_with(
        rtrace(&["-h", "-ff", "scene.oct"], &input[..20], dir.path()),
        "input ray 1",
    );
}

#[test]
fn color_output_is_a_picture() {
    let (dir, _) = scene_octree(SCENE);
    let rays = "0 0 1 0 0 -1\n".repeat(6);
    let out = ok(rtrace(
        &["-fac", "-x", "3", "-y", "2", "scene.oct"],
        rays.as_bytes(),
        dir.path(),
    ));
    let pic = Picture::read_from(&out.stdout[..], "rtrace output").unwrap();
    assert_eq!((pic.width, pic.height), (3, 2));
    assert!(pic.header.lines.iter().any(|l| l == "oconv scene.rad"));
    // RGBE keeps 8 mantissa bits: within 1% of (1, 2, 3).
    for p in &pic.pixels {
        for (got, want) in p.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 0.01 * want, "{p:?}");
        }
    }
}

#[test]
fn sensor_grid_is_deterministic_over_threads() {
    let (dir, _) = scene_octree(SCENE);
    // Sensors 1 above the floor facing the wall side; -ab 1 samples the glowing floor.
    let mut grid = String::new();
    for i in 0..40 {
        grid.push_str(&format!("{} 0 1 1 0 -1\n", i as f64 * 0.1));
    }
    let args = |n: &'static str| {
        [
            "-h",
            "-I",
            "-ab",
            "1",
            "-ad",
            "32",
            "-aa",
            "0",
            "-n",
            n,
            "scene.oct",
        ]
    };
    let one = ok(rtrace(&args("1"), grid.as_bytes(), dir.path())).stdout;
    let two = ok(rtrace(&args("2"), grid.as_bytes(), dir.path())).stdout;
    assert_eq!(String::from_utf8_lossy(&one).lines().count(), 40);
    assert_eq!(one, two);
}

#[test]
fn defaults_match_radiance() {
    let out = ok(Command::new(RTRACE).arg("-defaults").output().unwrap());
    let ours = String::from_utf8(out.stdout).unwrap();
    assert!(ours.contains("-ab 0        \t\t\t# ambient bounces\n"));
    let Some(shared) = shared_dir() else {
        eprintln!("skipped the comparison: no shared/ folder");
        return;
    };
    let theirs = shared.join("reference/radiance/defaults/rtrace-defaults.txt");
    if let Ok(theirs) = std::fs::read_to_string(theirs) {
        assert_eq!(ours, theirs);
    }
}
