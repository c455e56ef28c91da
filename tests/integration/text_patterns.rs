//! Text patterns (`brighttext`, `colortext`, `mixtext`) traced by rtrace on a floor, at
//! points inside and outside the glyphs of a tiny font written here (radphoton does not
//! ship RADIANCE's fonts: users put RADIANCE's `lib/` on RAYPATH for `helvet.fnt` and the
//! others).
//!
//! Shading is ambient only (`-ab 0 -av 1 1 1`): a specular-free plastic returns its
//! colour times the pattern exactly, up to the 7 significant digits rtrace prints.

use crate::common::{run_tool, run_tool_with_input};
use std::path::Path;
use std::process::Command;

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const OCONV: &str = env!("CARGO_BIN_EXE_oconv");

/// rtrace prints 7 significant digits.
const PRINTED: f64 = 1e-6;

/// 'A': a solid square 64..192 of the 255-unit cell; 'I': a bar 112..144 wide, 32..224
/// high; ' ': a space.
const FONT: &str = "65 4 64 64 192 64 192 192 64 192\n73 4 112 32 144 32 144 224 112 224\n32 0\n";

const FLOOR: &str = "paint polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n";

/// The text block's anchor is (0, 2, 0); cells are 1 wide along +x, lines 1 high along -y.
const BLOCK: &str = "0 2 0  1 0 0  0 -1 0";

/// Builds `scene` in `dir` and traces rays straight down at `points` with ambient-only
/// shading; `raypath` (if given) is set for both programs. One RGB row per point.
fn trace(dir: &Path, scene: &str, raypath: Option<&str>, points: &[[f64; 2]]) -> Vec<Vec<f64>> {
    std::fs::write(dir.join("scene.rad"), scene).unwrap();
    let out = run_tool(OCONV, &["scene.rad"], dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(dir.join("scene.oct"), &out.stdout).unwrap();
    let input: String = points
        .iter()
        .map(|p| format!("{} {} 1 0 0 -1\n", p[0], p[1]))
        .collect();
    let args = ["-h", "-ab", "0", "-av", "1", "1", "1", "-ov", "scene.oct"];
    let out = match raypath {
        None => run_tool_with_input(RTRACE, &args, input.as_bytes(), dir),
        Some(rp) => {
            use std::io::Write;
            let mut child = Command::new(RTRACE)
                .args(args)
                .current_dir(dir)
                .env("RAYPATH", rp)
                .stdin(std::process::Stdio::piped())
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap();
            child
                .stdin
                .take()
                .unwrap()
                .write_all(input.as_bytes())
                .unwrap();
            child.wait_with_output().unwrap()
        }
    };
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rtrace failed: {err}");
    assert!(!err.contains("warning"), "unexpected warning: {err}");
    crate::common::numbers(&out)
}

fn assert_rgb(got: &[f64], want: [f64; 3], what: &str) {
    for c in 0..3 {
        assert!(
            (got[c] - want[c]).abs() <= PRINTED * want[c].abs().max(1.0),
            "{what}: channel {c}: got {got:?}, expected {want:?}"
        );
    }
}

#[test]
fn brighttext_inside_and_outside_glyphs() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("test.fnt"), FONT).unwrap();
    // Foreground 1, background .2 on a .5 grey: .5 on a glyph, .1 elsewhere.
    let scene = format!(
        "void brighttext words 3 test.fnt . AI 0 11 {BLOCK} 1 .2\n\
         words plastic paint 0 0 5 .5 .5 .5 0 0\n{FLOOR}"
    );
    let v = trace(
        dir.path(),
        &scene,
        None,
        &[
            [0.5, 1.5], // the middle of 'A' (font units 127.5, 127.5)
            [0.1, 1.5], // left of 'A' (25.5)
            [1.5, 1.5], // the bar of 'I' (cell 1 at 127.5)
            [1.3, 1.5], // beside the bar (76.5)
            [0.5, 0.5], // the second line: there is none
            [2.5, 1.5], // past the end of the line
            [5.0, 5.0], // above the block
        ],
    );
    let (fg, bg) = ([0.5; 3], [0.1; 3]);
    for (i, want) in [fg, bg, fg, bg, bg, bg, bg].into_iter().enumerate() {
        assert_rgb(&v[i], want, &format!("point {i}"));
    }
}

#[test]
fn colortext_reads_its_text_and_font_from_raypath() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("lib");
    std::fs::create_dir(&lib).unwrap();
    std::fs::write(lib.join("test.fnt"), FONT).unwrap();
    std::fs::write(lib.join("label.txt"), "I\nAI\n").unwrap();
    // Red letters on blue, on white paint.
    let scene = format!(
        "void colortext words 2 test.fnt label.txt 0 15 {BLOCK} 1 0 0 0 0 1\n\
         words plastic paint 0 0 5 1 1 1 0 0\n{FLOOR}"
    );
    let v = trace(
        dir.path(),
        &scene,
        Some(".:lib"),
        &[[0.5, 1.5], [0.2, 1.5], [0.5, 0.5], [1.5, 0.5], [1.5, 1.5]],
    );
    let (red, blue) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    assert_rgb(&v[0], red, "line 1 'I'");
    assert_rgb(&v[1], blue, "beside line 1 'I'");
    assert_rgb(&v[2], red, "line 2 'A'");
    assert_rgb(&v[3], red, "line 2 'I'");
    assert_rgb(&v[4], blue, "past line 1");
}

#[test]
fn mixtext_chooses_its_materials() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("test.fnt"), FONT).unwrap();
    let scene = format!(
        "void plastic ink 0 0 5 .1 .2 .3 0 0\n\
         void plastic paper 0 0 5 .9 .8 .7 0 0\n\
         void mixtext paint 6 ink paper test.fnt . A I 0 9 {BLOCK}\n{FLOOR}"
    );
    // "A I": 'A' in cell 0, the space in cell 1, 'I' in cell 2.
    let v = trace(
        dir.path(),
        &scene,
        None,
        &[[0.5, 1.5], [1.5, 1.5], [2.5, 1.5], [2.1, 1.5]],
    );
    let (ink, paper) = ([0.1, 0.2, 0.3], [0.9, 0.8, 0.7]);
    assert_rgb(&v[0], ink, "'A'");
    assert_rgb(&v[1], paper, "space");
    assert_rgb(&v[2], ink, "'I'");
    assert_rgb(&v[3], paper, "beside 'I'");
}

#[test]
fn text_errors_name_the_primitive() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.fnt"), "65 2 1 2 3\n").unwrap();
    let scene = format!(
        "void brighttext words 3 bad.fnt . A 0 11 {BLOCK} 1 .2\n\
         words plastic paint 0 0 5 .5 .5 .5 0 0\n{FLOOR}"
    );
    std::fs::write(dir.path().join("scene.rad"), scene).unwrap();
    let out = run_tool(OCONV, &["scene.rad"], dir.path());
    std::fs::write(dir.path().join("scene.oct"), &out.stdout).unwrap();
    let out = run_tool_with_input(RTRACE, &["-h", "scene.oct"], b"0 0 1 0 0 -1\n", dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("brighttext \"words\"") && err.contains("bad vertex"),
        "{err}"
    );
}
