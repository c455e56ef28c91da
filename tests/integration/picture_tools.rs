//! getinfo, pfilt, pcompare and pvalue on small synthetic pictures, and on the peer
//! suite's RADIANCE-written reference pictures when they are present.

use crate::common::{peer_dir, run_tool, run_tool_with_input};
use radphoton::picture::Picture;
use std::path::{Path, PathBuf};
use std::process::Output;

const GETINFO: &str = env!("CARGO_BIN_EXE_getinfo");
const PFILT: &str = env!("CARGO_BIN_EXE_pfilt");
const PCOMPARE: &str = env!("CARGO_BIN_EXE_pcompare");
const PVALUE: &str = env!("CARGO_BIN_EXE_pvalue");

/// The peer suite, from `common::peer_dir()`, `RADPHOTON_PEER_DIR`, or beside a
/// worktree directory (`../../shared`).
fn peer() -> Option<PathBuf> {
    peer_dir().or_else(|| {
        let candidates = [
            std::env::var_os("RADPHOTON_PEER_DIR").map(PathBuf::from),
            Some(crate::common::repo_root().join("../../shared/peer/radiance-test-renders")),
        ];
        candidates.into_iter().flatten().find(|p| p.is_dir())
    })
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn check(o: Output, what: &str) -> Output {
    assert!(
        o.status.success(),
        "{what} failed: {}{}",
        stdout(&o),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A `w` x `h` picture whose value is `f(x, y)` (x from the left, y from the top).
fn synthetic(
    dir: &Path,
    name: &str,
    w: usize,
    h: usize,
    f: impl Fn(usize, usize) -> [f32; 3],
) -> PathBuf {
    let mut pic = Picture::new(w, h);
    for y in 0..h {
        for x in 0..w {
            *pic.pixel_mut(x, y) = f(x, y);
        }
    }
    pic.header.push("rpict -vtv -vp 0 0 0 -vd 0 1 0");
    pic.header
        .push_view(" -vtv -vp 0 0 0 -vd 0 1 0 -vu 0 0 1 -vh 45 -vv 45 -vo 0 -va 0 -vs 0 -vl 0");
    let path = dir.join(name);
    pic.write(&path).unwrap();
    path
}

#[test]
fn getinfo_prints_headers_and_dimensions() {
    let dir = tempfile::tempdir().unwrap();
    let p = synthetic(dir.path(), "a.hdr", 12, 5, |_, _| [1.0; 3]);
    let o = check(run_tool(GETINFO, &["a.hdr"], dir.path()), "getinfo");
    assert_eq!(
        stdout(&o),
        "a.hdr:\n\t#?RADIANCE\n\trpict -vtv -vp 0 0 0 -vd 0 1 0\n\tVIEW= -vtv -vp 0 0 0 -vd 0 1 0 -vu 0 0 1 -vh 45 -vv 45 -vo 0 -va 0 -vs 0 -vl 0\n\tFORMAT=32-bit_rle_rgbe\n\n"
    );
    let o = check(
        run_tool(GETINFO, &["-d", "a.hdr"], dir.path()),
        "getinfo -d",
    );
    assert_eq!(stdout(&o), "a.hdr: -Y 5 +X 12\n");
    // -a adds lines; - strips the header; the picture survives both.
    let bytes = std::fs::read(&p).unwrap();
    let o = check(
        run_tool_with_input(GETINFO, &["-a", "EXPOSURE=2"], &bytes, dir.path()),
        "getinfo -a",
    );
    let pic = Picture::read_from(&o.stdout[..], "<out>").unwrap();
    assert_eq!(pic.header.exposure(), 2.0);
    assert_eq!(pic.pixels, Picture::read(&p).unwrap().pixels);
    let o = check(
        run_tool_with_input(GETINFO, &["-"], &bytes, dir.path()),
        "getinfo -",
    );
    assert!(o.stdout.starts_with(b"-Y 5 +X 12\n"));
    let o = run_tool(GETINFO, &["-d", "missing.hdr"], dir.path());
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.hdr"));
}

#[test]
fn pfilt_box_and_gaussian_reductions() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), "flat.hdr", 64, 62, |_, _| [0.25, 0.5, 1.0]);
    // -x /2 -y /2 with -e +3: a constant stays constant (times 8), within RGBE's 1/256.
    let o = check(
        run_tool(
            PFILT,
            &["-1", "-e", "+3", "-x", "/2", "-y", "/2", "flat.hdr"],
            dir.path(),
        ),
        "pfilt",
    );
    let out = Picture::read_from(&o.stdout[..], "<pfilt>").unwrap();
    assert_eq!((out.width, out.height), (32, 31));
    assert!(out
        .header
        .lines
        .iter()
        .any(|l| l == "EXPOSURE=8.000000e+00"));
    assert!(out
        .header
        .lines
        .iter()
        .any(|l| l.contains("pfilt -1 -e +3")));
    for p in &out.pixels {
        // RGBE quantisation is relative to the largest component (8 here).
        assert!(
            (p[0] - 2.0).abs() < 8.0 / 128.0 && (p[2] - 8.0).abs() < 8.0 / 128.0,
            "{p:?}"
        );
    }
    // The peer suite's reduction: -r 1 -x 128 -y 128 -pa 1 keeps the pixel aspect
    // (64 x 62 to 32 x 31 here, as 2048 x 1991 becomes 128 x 124 there).
    let o = check(
        run_tool(
            PFILT,
            &[
                "-1", "-r", "1", "-x", "32", "-y", "32", "-pa", "1", "flat.hdr",
            ],
            dir.path(),
        ),
        "pfilt -r",
    );
    let out = Picture::read_from(&o.stdout[..], "<pfilt>").unwrap();
    assert_eq!((out.width, out.height), (32, 31));
    assert!(!out.header.lines.iter().any(|l| l.starts_with("PIXASPECT")));
    for p in &out.pixels {
        // Gaussian weights are normalised: a constant stays constant (RGBE 1/256).
        assert!((p[1] - 0.5).abs() < 1.0 / 128.0, "{p:?}");
    }
    // A horizontal ramp stays a ramp in the interior: the filter is symmetric but for
    // one far tap of weight exp(-8.5) (2e-4 relative).
    synthetic(dir.path(), "ramp.hdr", 128, 16, |x, _| [x as f32 + 0.5; 3]);
    let o = check(
        run_tool(
            PFILT,
            &["-1", "-r", ".6", "-x", "/2", "-y", "/2", "ramp.hdr"],
            dir.path(),
        ),
        "pfilt ramp",
    );
    let out = Picture::read_from(&o.stdout[..], "<pfilt>").unwrap();
    for c in 4..60 {
        let want = 2.0 * c as f32 + 1.0;
        let got = out.pixel(c, 4)[0];
        assert!(
            (got - want).abs() < want * (1.0 / 128.0 + 1e-3),
            "column {c}: {got} vs {want}"
        );
    }
    // Two passes bring the average brightness to 0.5 and record the exposure.
    let o = check(
        run_tool(PFILT, &["-x", "/4", "-y", "/4", "flat.hdr"], dir.path()),
        "pfilt -2",
    );
    let out = Picture::read_from(&o.stdout[..], "<pfilt>").unwrap();
    let b = |p: [f32; 3]| {
        0.265074126 * p[0] as f64 + 0.670114631 * p[1] as f64 + 0.064811243 * p[2] as f64
    };
    let mean: f64 = out.pixels.iter().map(|p| b(*p)).sum::<f64>() / out.pixels.len() as f64;
    assert!((mean - 0.5).abs() < 0.5 / 128.0, "{mean}");
    // The exposure is 0.5 over the stored (RGBE-decoded) brightness, printed to 7 digits.
    let stored = Picture::read(dir.path().join("flat.hdr"))
        .unwrap()
        .pixel(0, 0);
    let want = 0.5 / b(stored);
    assert!(
        (out.header.exposure() / want - 1.0).abs() < 1e-6,
        "{}",
        out.header.exposure()
    );
    // A rotated picture (scanlines are columns) keeps its orientation, and -x is
    // its scanline length.
    let mut rotated = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+X 6 -Y 4\n".to_vec();
    for s in 0..6u8 {
        for _ in 0..4 {
            rotated.extend_from_slice(&[64 + s, 64 + s, 64 + s, 129]);
        }
    }
    let o = check(
        run_tool_with_input(PFILT, &["-1", "-x", "/2", "-y", "/2"], &rotated, dir.path()),
        "pfilt rotated",
    );
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("\n\n+X 3 -Y 2\n"), "{text}");
    let out = Picture::read_from(&o.stdout[..], "<pfilt>").unwrap();
    // Scanline s decodes to (64 + s + 0.5) / 128; output scanline 1 (image column 1
    // here) averages scanlines 2 and 3: 67 / 128.
    assert!(
        (out.pixel(1, 0)[0] - (64.5 + 2.5) / 128.0).abs() < 1.0 / 128.0,
        "{:?}",
        out.pixel(1, 0)
    );
    // Unsupported options say so.
    let o = run_tool(PFILT, &["-n", "6", "flat.hdr"], dir.path());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not yet supported"));
    assert!(!o.status.success());
}

#[test]
fn pcompare_reports_and_judges_differences() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), "a.hdr", 40, 30, |x, y| {
        [(x + y) as f32 * 0.01 + 0.1; 3]
    });
    synthetic(dir.path(), "b.hdr", 40, 30, |x, y| {
        [(x + y) as f32 * 0.01 * 1.02 + 0.102; 3]
    });
    let o = run_tool(PCOMPARE, &["a.hdr", "b.hdr"], dir.path());
    // 2% everywhere: above the default -rms 0.01, below the default -max 0.25.
    assert!(!o.status.success());
    let text = stdout(&o);
    assert!(text.contains("relative RMS difference"), "{text}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("RMS difference"));
    let o = run_tool(
        PCOMPARE,
        &[
            "-rel", "0.007", "-rms", "0.1", "-max", "1.5", "a.hdr", "b.hdr",
        ],
        dir.path(),
    );
    check(o, "pcompare with peer limits");
    // One wildly different pixel fails -max and is located.
    synthetic(dir.path(), "c.hdr", 40, 30, |x, y| {
        if (x, y) == (7, 3) {
            [50.0; 3]
        } else {
            [(x + y) as f32 * 0.01 + 0.1; 3]
        }
    });
    let o = run_tool(
        PCOMPARE,
        &["-rms", "1", "-o", "diff.hdr", "a.hdr", "c.hdr"],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(stdout(&o).contains("at pixel (7, 3)"), "{}", stdout(&o));
    // The difference picture is zero but at that pixel, where it is near 2 (the
    // relative difference of 50 and 0.2 is 49.8 / 25.1).
    let diff = Picture::read(dir.path().join("diff.hdr")).unwrap();
    assert!(
        (diff.pixel(7, 3)[0] - 1.984).abs() < 0.02,
        "{:?}",
        diff.pixel(7, 3)
    );
    assert_eq!(diff.pixel(8, 3), [0.0; 3]);
    // The 2% run reports its mean bias.
    let o = run_tool(PCOMPARE, &["a.hdr", "b.hdr"], dir.path());
    assert!(
        stdout(&o).contains("over mean of 'a.hdr' is 1.02"),
        "{}",
        stdout(&o)
    );
    // Header variables must match unless -h.
    let mut pic = Picture::read(dir.path().join("a.hdr")).unwrap();
    pic.header.push_view(" -vth -vp 0 0 0");
    pic.write(dir.path().join("d.hdr")).unwrap();
    let o = run_tool(PCOMPARE, &["a.hdr", "d.hdr"], dir.path());
    assert!(String::from_utf8_lossy(&o.stderr).contains("header variable 'VIEW'"));
    check(
        run_tool(PCOMPARE, &["-h", "a.hdr", "d.hdr"], dir.path()),
        "pcompare -h",
    );
    // Different sizes.
    synthetic(dir.path(), "e.hdr", 41, 30, |_, _| [0.1; 3]);
    let o = run_tool(PCOMPARE, &["-h", "a.hdr", "e.hdr"], dir.path());
    assert!(String::from_utf8_lossy(&o.stderr).contains("different sizes"));
}

#[test]
fn pvalue_forward_and_reverse() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), "a.hdr", 9, 2, |x, y| {
        [x as f32 + 1.0, y as f32 + 1.0, 0.5]
    });
    let o = check(
        run_tool(PVALUE, &["-h", "-H", "a.hdr"], dir.path()),
        "pvalue",
    );
    let lines: Vec<String> = stdout(&o).lines().map(String::from).collect();
    assert_eq!(lines.len(), 18);
    // Top row first; y counts from the bottom, so the first line is at y = 1.
    let first: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(&first[..2], &["0", "1"]);
    // 1 + 0.5/128 (mid-bin decode) printed as C's %15.3e.
    assert_eq!(first[2], "1.004e+00");
    let last: Vec<&str> = lines[17].split_whitespace().collect();
    assert_eq!(&last[..2], &["8", "0"]);
    // ASCII round trip through -r reproduces the picture (3 digits beat RGBE's 1/256).
    let o = check(run_tool(PVALUE, &["a.hdr"], dir.path()), "pvalue");
    let back = check(
        run_tool_with_input(PVALUE, &["-r"], &o.stdout, dir.path()),
        "pvalue -r",
    );
    let back = Picture::read_from(&back.stdout[..], "<pvalue>").unwrap();
    assert_eq!(
        back.pixels,
        Picture::read(dir.path().join("a.hdr")).unwrap().pixels
    );
    // Binary floats without header and resolution, with the size given.
    let o = check(
        run_tool(PVALUE, &["-h", "-H", "-df", "a.hdr"], dir.path()),
        "pvalue -df",
    );
    assert_eq!(o.stdout.len(), 9 * 2 * 3 * 4);
    let back = check(
        run_tool_with_input(
            PVALUE,
            &["-r", "-h", "-df", "-y", "2", "+x", "9"],
            &o.stdout,
            dir.path(),
        ),
        "pvalue -r -df",
    );
    let back = Picture::read_from(&back.stdout[..], "<pvalue>").unwrap();
    assert_eq!(
        back.pixels,
        Picture::read(dir.path().join("a.hdr")).unwrap().pixels
    );
    // Byte-swapped doubles read back the same way.
    let o = check(
        run_tool(PVALUE, &["-h", "-H", "-dD", "a.hdr"], dir.path()),
        "pvalue -dD",
    );
    let first = f64::from_be_bytes(o.stdout[..8].try_into().unwrap());
    let first = if cfg!(target_endian = "little") {
        first
    } else {
        f64::from_le_bytes(o.stdout[..8].try_into().unwrap())
    };
    assert_eq!(first, 1.0 + 1.0 / 256.0);
    let back = check(
        run_tool_with_input(
            PVALUE,
            &["-r", "-h", "-dD", "-y", "2", "+x", "9"],
            &o.stdout,
            dir.path(),
        ),
        "pvalue -r -dD",
    );
    let back = Picture::read_from(&back.stdout[..], "<pvalue>").unwrap();
    assert_eq!(
        back.pixels,
        Picture::read(dir.path().join("a.hdr")).unwrap().pixels
    );
    // -r keeps the order the values came in: with x given before y, the picture is
    // X-major, two scanlines (columns) of nine pixels.
    let o = check(
        run_tool(PVALUE, &["-h", "-H", "-d", "a.hdr"], dir.path()),
        "pvalue -d",
    );
    let back = check(
        run_tool_with_input(
            PVALUE,
            &["-r", "-h", "-d", "+x", "2", "+y", "9"],
            &o.stdout,
            dir.path(),
        ),
        "pvalue -r +x +y",
    );
    let text = String::from_utf8_lossy(&back.stdout).into_owned();
    assert!(text.contains("\n\n+X 2 +Y 9\n"), "{text}");
    // Brightness only.
    let o = check(
        run_tool(PVALUE, &["-h", "-H", "-d", "-b", "a.hdr"], dir.path()),
        "pvalue -b",
    );
    let v: f64 = stdout(&o).lines().next().unwrap().trim().parse().unwrap();
    // The top-left pixel, [1, 1, 0.5] as decoded from RGBE.
    let want = 0.265074126 * 1.00390625 + 0.670114631 * 1.00390625 + 0.064811243 * 0.501953125;
    assert!((v - want).abs() < 1e-3, "{v} vs {want}");
}

#[test]
fn peer_reference_pictures_through_our_tools() {
    let Some(peer) = peer() else {
        eprintln!("peer suite not present; skipping");
        return;
    };
    let refs = peer.join("ref");
    let dir = tempfile::tempdir().unwrap();
    for name in ["glass_def.hdr", "inst_fish.hdr", "mesh_cyl.hdr"] {
        let src = refs.join(name);
        let src = src.to_str().unwrap();
        let o = check(run_tool(GETINFO, &["-d", src], dir.path()), "getinfo -d");
        assert!(stdout(&o).contains("+X 128"), "{}", stdout(&o));
        // An identity pfilt (same size, box filter) passes RADIANCE's peer comparison.
        let o = check(
            run_tool(PFILT, &["-1", "-x", "128", "-y", "/1", src], dir.path()),
            "pfilt",
        );
        let copy = dir.path().join(name);
        std::fs::write(&copy, &o.stdout).unwrap();
        check(
            run_tool(
                PCOMPARE,
                &[
                    "-rel",
                    "0.007",
                    "-rms",
                    "0.1",
                    "-max",
                    "1.5",
                    src,
                    copy.to_str().unwrap(),
                ],
                dir.path(),
            ),
            "pcompare",
        );
    }
    // Different renders of the same scene do not pass.
    let o = run_tool(
        PCOMPARE,
        &[
            "-h",
            refs.join("glass_def.hdr").to_str().unwrap(),
            refs.join("inst_def.hdr").to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(!o.status.success());
}
