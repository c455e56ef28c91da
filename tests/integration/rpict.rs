//! rpict on small scenes: pictures read back (size fitted to the view, header lines),
//! OpenEXR output, option errors, -defaults against RADIANCE's, and the same picture on one
//! and two threads.

use crate::common::shared_dir;
use crate::rtrace::scene_octree;
use radphoton::picture::exr::read_exr;
use radphoton::picture::Picture;
use std::path::Path;
use std::process::{Command, Output};

const RPICT: &str = env!("CARGO_BIN_EXE_rpict");

/// A glowing floor (radiance 1 2 3) under a grey plastic box side.
const SCENE: &str = "\
void glow floor_glow 0 0 4 1 2 3 0
floor_glow polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
void plastic grey 0 0 5 .5 .5 .5 0 0
grey polygon wall 0 0 12 1 -10 0 1 10 0 1 10 10 1 -10 10
";

/// Looking down at the floor from above, the wall at the right.
const VIEW: [&str; 12] = [
    "-vp", "0", "0", "3", "-vd", "0", "0", "-1", "-vu", "0", "1", "0",
];

fn rpict(args: &[&str], dir: &Path) -> Output {
    Command::new(RPICT)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "rpict failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn fails_with(o: Output, message: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "expected failure, got {err}");
    assert!(err.contains(message), "expected \"{message}\" in: {err}");
}

fn with_view<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v: Vec<&str> = VIEW.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn picture_reads_back_with_radiance_header() {
    let (dir, _) = scene_octree(SCENE);
    let args = with_view(&[
        "-vh",
        "40",
        "-vv",
        "20",
        "-x",
        "64",
        "-y",
        "64",
        "-o",
        "out.hdr",
        "scene.oct",
    ]);
    ok(rpict(&args, dir.path()));
    let pic = Picture::read(dir.path().join("out.hdr")).unwrap();
    // 64 x 64 fitted to the view's aspect, tan(10 deg) / tan(20 deg) = 0.4845, with square
    // pixels: 64 x round(31.0).
    assert_eq!((pic.width, pic.height), (64, 31));
    let lines = &pic.header.lines;
    assert_eq!(lines[0], "oconv scene.rad");
    assert!(lines[1].starts_with("rpict -vp 0 0 3"), "{lines:?}");
    assert!(
        !lines[1].ends_with("scene.oct"),
        "the octree is not in the command line"
    );
    assert!(lines.iter().any(|l| l.starts_with("SOFTWARE= radphoton")));
    let view = pic.header.view_lines().find(|l| l.starts_with("VIEW="));
    assert!(
        view.is_some_and(|v| v.contains("-vh 40 -vv 20")),
        "{lines:?}"
    );
    assert!(lines.iter().any(|l| l.starts_with("PRIMARIES=")));
    assert!(!lines.iter().any(|l| l.starts_with("PIXASPECT")));
    // The left-hand pixels see the glowing floor: (1, 2, 3) within RGBE's 1%.
    let p = pic.pixel(2, 15);
    for (got, want) in p.iter().zip([1.0, 2.0, 3.0]) {
        assert!((got - want).abs() < 0.01 * want, "{p:?}");
    }
}

#[test]
fn pixel_aspect_zero_keeps_the_resolution() {
    let (dir, _) = scene_octree(SCENE);
    let args = with_view(&[
        "-vh",
        "40",
        "-vv",
        "20",
        "-x",
        "30",
        "-y",
        "30",
        "-pa",
        "0",
        "-ps",
        "1",
        "scene.oct",
    ]);
    let out = ok(rpict(&args, dir.path()));
    let pic = Picture::read_from(&out.stdout[..], "stdout").unwrap();
    assert_eq!((pic.width, pic.height), (30, 30));
    assert!(pic.header.lines.iter().any(|l| l.starts_with("PIXASPECT=")));
}

#[test]
fn same_picture_on_one_and_two_threads() {
    let (dir, _) = scene_octree(SCENE);
    let pixels = |n: &str| {
        let args = with_view(&[
            "-x",
            "48",
            "-y",
            "48",
            "-ab",
            "1",
            "-ad",
            "16",
            "-aa",
            "0",
            "-n",
            n,
            "scene.oct",
        ]);
        let out = ok(rpict(&args, dir.path()));
        Picture::read_from(&out.stdout[..], "stdout")
            .unwrap()
            .pixels
    };
    assert_eq!(pixels("1"), pixels("2"));
}

#[test]
fn openexr_output() {
    let (dir, _) = scene_octree(SCENE);
    let args = with_view(&[
        "-x",
        "20",
        "-y",
        "20",
        "-ps",
        "1",
        "-oexr",
        "out.exr",
        "-o",
        "out.hdr",
        "scene.oct",
    ]);
    let out = ok(rpict(&args, dir.path()));
    assert!(
        out.stdout.is_empty(),
        "with -o nothing goes to standard output"
    );
    let exr = read_exr(dir.path().join("out.exr")).unwrap();
    let hdr = Picture::read(dir.path().join("out.hdr")).unwrap();
    assert_eq!((exr.width, exr.height), (20, 20));
    // The same pixels: EXR keeps the floats, RGBE within its 1%.
    for (e, h) in exr.pixels.iter().zip(&hdr.pixels) {
        for (a, b) in e.iter().zip(h) {
            assert!((a - b).abs() <= 0.01 * a.abs().max(1e-3), "{e:?} vs {h:?}");
        }
    }
}

#[test]
fn option_errors_are_clear() {
    let (dir, _) = scene_octree(SCENE);
    let d = dir.path();
    fails_with(
        rpict(&["-zz", "scene.oct"], d),
        "command line error at '-zz'",
    );
    fails_with(rpict(&["-x", "0", "scene.oct"], d), "-x 0");
    fails_with(rpict(&["-ps", "0", "scene.oct"], d), "-ps 0");
    fails_with(rpict(&["-vtq", "scene.oct"], d), "unknown view type");
    fails_with(rpict(&["-vp", "1", "x", "scene.oct"], d), "-vp");
    fails_with(
        rpict(&["-vh", "200", "scene.oct"], d),
        "illegal horizontal view size",
    );
    fails_with(rpict(&["-aF", "x.amb", "scene.oct"], d), "-aF");
    fails_with(rpict(&["-vf", "none.vf", "scene.oct"], d), "none.vf");
    fails_with(rpict(&[], d), "missing octree argument");
}

#[test]
fn defaults_match_radiance() {
    let out = ok(Command::new(RPICT).arg("-defaults").output().unwrap());
    let ours = String::from_utf8(out.stdout).unwrap();
    assert!(ours.contains("-ps 4        \t\t\t# pixel sample\n"));
    let Some(shared) = shared_dir() else {
        eprintln!("skipped the comparison: no shared/ folder");
        return;
    };
    let theirs = shared.join("reference/radiance/defaults/rpict-defaults.txt");
    if let Ok(theirs) = std::fs::read_to_string(theirs) {
        assert_eq!(ours, theirs);
    }
}
