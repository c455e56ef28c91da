//! RADIANCE's own pattern test scene (the peer suite's `patterns.rif`: nine disks painted
//! with function, noise and text patterns under a luminaire with a `brightdata`
//! distribution) rendered small and compared with RADIANCE's reference pictures region by
//! region. Skipped when the peer suite (`../shared`) is not at hand.
//!
//! The references were rendered at 2048x2048 with the irradiance cache and reduced to 128
//! pixels; we render 64 pixels with `-aa 0 -ad 64` (a few seconds in a debug build), so
//! pixels cannot be compared one by one: means over regions of 50-300 pixels are.
//! docs/peer-renders.md has the full-size figures and the reasons for the differences.
//!
//! Tolerances:
//! * Unpatterned surfaces (floor, the plain disk): 8%. Our region means agree within 4.5%
//!   (measured); the rest covers the Monte Carlo noise of `-ad 64` over the region and
//!   RADIANCE's irradiance-cache interpolation.
//! * Noise-patterned disks: 15%. Our `noise3`/`fnoise3` are RADIANCE 5.4's (Perlin's
//!   improved noise, the 1/2000 fractal), and at 256 pixels the disks agree within 0.5%
//!   (docs/peer-renders.md); here a disk is about 6x6 pixels, each sampling the pattern at
//!   one point while a reference pixel averages 256 points, so the region mean of a
//!   pattern varying over 0.2 units carries sampling error (measured up to 9%). With the
//!   1985 noise two disks were off by 27-33%; without its pattern a disk is 50-100% too
//!   bright.
//! * Disks with text patterns are not compared: they need RADIANCE's `helvet.fnt`, which
//!   is not part of the peer suite (nor of radphoton).

use crate::common::{peer_dir, run_tool};
use radphoton::picture::Picture;
use std::path::Path;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");

/// rpict options of the reference (from its header), the irradiance cache replaced by
/// brute-force ambient sampling at a low resolution.
const RENDER: &[&str] = &[
    "-x", "64", "-y", "64", "-dp", "512", "-ms", "0.13", "-ds", ".2", "-dj", ".9", "-dt", ".1",
    "-dc", ".5", "-dr", "1", "-ab", "1", "-aa", "0", "-ad", "64", "-as", "0", "-av", "0.12",
    "0.12", "0.12", "-lr", "8", "-lw", "1e-4", "-u+", "-st", ".02", "-ss", "32", "-ps", "1",
];

/// The reference was filtered with `pfilt -e 1.5`.
const EXPOSURE: f64 = 1.5;

/// Renders patterns.rif's scene with `view`, in the peer directory (its scene files are
/// relative), into `out`.
fn render(peer: &Path, out: &Path, view: &[&str]) -> Picture {
    let files = [
        "basic.mat",
        "patterns.mat",
        "diorama_walls.rad",
        "closed_end.rad",
        "front_cap.rad",
        "disks.rad",
        "rect_fixture.rad",
    ];
    let o = run_tool(OCONV, &files, peer);
    assert!(
        o.status.success(),
        "oconv: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let oct = out.join("patterns.oct");
    std::fs::write(&oct, &o.stdout).unwrap();
    let mut args: Vec<&str> = view.to_vec();
    args.extend_from_slice(RENDER);
    let oct_s = oct.to_str().unwrap();
    args.push(oct_s);
    let r = run_tool(RPICT, &args, peer);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "rpict: {err}");
    let pic = out.join("p.hdr");
    std::fs::write(&pic, &r.stdout).unwrap();
    Picture::read(&pic).unwrap()
}

/// Mean colour over a square of half-size `r` around (`cx`, `cy`), all as fractions of the
/// picture's width and height from its top left corner.
fn region(p: &Picture, cx: f64, cy: f64, r: f64, scale: f64) -> [f64; 3] {
    let (w, h) = (p.width as f64, p.height as f64);
    let xs = ((cx - r) * w) as usize..((cx + r) * w).ceil() as usize;
    let ys = ((cy - r) * h) as usize..((cy + r) * h).ceil() as usize;
    let mut sum = [0.0; 3];
    let mut n = 0.0;
    for y in ys {
        for x in xs.clone() {
            let px = p.pixel(x.min(p.width - 1), y.min(p.height - 1));
            for c in 0..3 {
                sum[c] += f64::from(px[c]) * scale;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

fn compare(ours: &Picture, reference: &Picture, regions: &[(&str, f64, f64, f64, f64)]) {
    let mut report = String::new();
    let mut bad = false;
    for &(name, cx, cy, r, tol) in regions {
        let a = region(ours, cx, cy, r, EXPOSURE);
        let b = region(reference, cx, cy, r, 1.0);
        for c in 0..3 {
            let ratio = a[c] / b[c];
            report += &format!("{name}[{c}] {ratio:.3}  ");
            // A NaN ratio (an empty region) fails too.
            bad |= (ratio - 1.0).abs().is_nan() || (ratio - 1.0).abs() > tol;
        }
        report += "\n";
    }
    assert!(!bad, "ours / RADIANCE by region:\n{report}");
}

#[test]
fn patterns_plan_view_matches_radiance_by_region() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: the peer suite (../shared/peer/radiance-test-renders) is absent");
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let view = [
        "-vtl", "-vp", "-4", "2.5", "2.5", "-vd", "0", "0", "-1", "-vu", "-1", "0", "0",
    ];
    let view = [&view[..], &["-vh", "5", "-vv", "5"]].concat();
    let ours = render(&peer, out.path(), &view);
    let reference = Picture::read(peer.join("ref/patterns_plan.hdr")).unwrap();
    // Disk centres on a 3x3 grid (from the top left: mat1..mat3, mat4..mat6, mat7..mat9).
    let at = |i: usize| (25.0 + 39.0 * i as f64) / 128.0;
    let disk = 6.0 / 128.0;
    compare(
        &ours,
        &reference,
        &[
            ("mat2 fnoise3 brightfunc", at(1), at(0), disk, 0.15),
            ("mat3 plain", at(2), at(0), disk, 0.08),
            ("mat7 noise colorfunc", at(0), at(2), disk, 0.15),
            ("mat8 fnoise3 on yellow", at(1), at(2), disk, 0.15),
            ("mat9 noise colorfunc on yellow", at(2), at(2), disk, 0.15),
            ("floor left", 6.0 / 128.0, 0.5, 4.0 / 128.0, 0.08),
            (
                "floor between",
                44.0 / 128.0,
                44.0 / 128.0,
                4.0 / 128.0,
                0.08,
            ),
            ("floor bottom", 0.5, 122.0 / 128.0, 4.0 / 128.0, 0.08),
        ],
    );
}

#[test]
fn patterns_default_view_matches_radiance_by_region() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: the peer suite (../shared/peer/radiance-test-renders) is absent");
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let view = [
        "-vta", "-vp", "-0.2", "3.07", "2.78", "-vd", "-2.64", "-0.48", "-1.25", "-vh", "66.6667",
        "-vv", "37.5",
    ];
    let ours = render(&peer, out.path(), &view);
    let reference = Picture::read(peer.join("ref/patterns_def.hdr")).unwrap();
    // The back wall (top), and the near row of disks on the floor (mat7..mat9, bottom):
    // the text disks are in the middle band.
    compare(
        &ours,
        &reference,
        &[
            ("back wall and far disks", 0.5, 1.0 / 12.0, 1.0 / 12.0, 0.08),
            ("near disks and floor", 0.5, 10.0 / 12.0, 1.0 / 6.0, 0.12),
        ],
    );
}

/// `wgmdf.rif`: RADIANCE 6's WGMDfunc test (`gymbal2.rad`: a mirror-and-checker cylinder,
/// a textured tube with a rough patterned transmission, a vertical cylinder with
/// expression roughness and patterned diffuse transmission) under a ring light, rendered
/// at 128 pixels (`-ad 64 -ps 1`, the reference's other options) and compared over a 4x4
/// grid of regions (1024 reference pixels each, as many of ours).
///
/// Tolerance 12%: at 64 pixels our region means agreed within 6% (measured Dec 14 2026);
/// the rest covers `-ad 64` Monte Carlo noise over a region against RADIANCE's irradiance
/// cache at `-ad 3000`, and the sampling of tiny transmitted highlights at 1/32 of the
/// reference resolution: at 64 pixels (until session 6) one pixel that found the ring light
/// through the rough transmission (0.92 against its neighbours' 0.02) could make its
/// region 1.46 times RADIANCE's. With the WGMDfunc surfaces left out (before this material
/// existed) the picture was 4 times too bright on average, and the regions covering the
/// gymbal fail by far more.
#[test]
fn wgmdf_matches_radiance_by_region() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: the peer suite (../shared/peer/radiance-test-renders) is absent");
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let files = [
        "basic.mat",
        "diorama_walls.rad",
        "closed_end.rad",
        "front_cap.rad",
        "ringlight.rad",
        "gymbal2.rad",
    ];
    let o = run_tool(OCONV, &files, &peer);
    assert!(
        o.status.success(),
        "oconv: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let oct = out.path().join("wgmdf.oct");
    std::fs::write(&oct, &o.stdout).unwrap();
    let mut args = vec![
        "-vp", "-2.60899", "4.62728", "2.52391", "-vd", "-1.11057", "-1.64932", "-1.10768", "-vh",
        "46.6777", "-vv", "46.6777", "-x", "128", "-y", "128", "-dp", "1024", "-ms", "0.067",
        "-ds", ".3", "-dt", ".1", "-dc", ".5", "-dr", "1", "-ab", "1", "-aa", "0", "-ad", "64",
        "-as", "0", "-av", "0.011", "0.011", "0.011", "-u+", "-st", ".02", "-ss", "32", "-lw",
        "1e-6", "-lr", "-8", "-ps", "1",
    ];
    let oct_s = oct.to_str().unwrap();
    args.push(oct_s);
    let r = run_tool(RPICT, &args, &peer);
    assert!(
        r.status.success(),
        "rpict: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    let pic = out.path().join("w.hdr");
    std::fs::write(&pic, &r.stdout).unwrap();
    let ours = Picture::read(&pic).unwrap();
    let reference = Picture::read(peer.join("ref/wgmdf_def.hdr")).unwrap();
    // The reference was filtered with `pfilt -e +4`.
    let exposure = 16.0;
    let mut report = String::new();
    let mut bad = false;
    for gy in 0..4 {
        for gx in 0..4 {
            let (cx, cy) = ((gx as f64 + 0.5) / 4.0, (gy as f64 + 0.5) / 4.0);
            let a = region(&ours, cx, cy, 0.125, exposure);
            let b = region(&reference, cx, cy, 0.125, 1.0);
            let ratio = a.iter().sum::<f64>() / b.iter().sum::<f64>();
            report += &format!("{ratio:.3} ");
            bad |= (ratio - 1.0).abs().is_nan() || (ratio - 1.0).abs() > 0.12;
        }
        report += "\n";
    }
    assert!(!bad, "ours / RADIANCE over a 4x4 grid:\n{report}");
}
