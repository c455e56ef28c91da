//! The irradiance cache (`-aa -ar -af`) in rtrace and rpict: a furnace sphere against the
//! Monte Carlo value and the analytic one, the same picture on one and two threads, and
//! an `-af` file reused by a second render (and refused when corrupt or of the older
//! one-radius format).

use crate::common::{run_tool, run_tool_with_input, scene_octree};
use std::f64::consts::PI;
use std::path::Path;

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");
const PVALUE: &str = env!("CARGO_BIN_EXE_pvalue");

/// Furnace: a grey sphere (normals inward) of reflectance RHO and radius 1, lit by a
/// small spherical lamp at its centre.
const RHO: f64 = 0.5;
const LAMP_R: f64 = 0.05;
const LAMP_L: f64 = 100.0;

fn furnace() -> (tempfile::TempDir, std::path::PathBuf) {
    scene_octree(&format!(
        "void plastic grey\n0\n0\n5 {RHO} {RHO} {RHO} 0 0\n\
         grey bubble wall\n0\n0\n4 0 0 0 1\n\
         void light lamp\n0\n0\n3 {LAMP_L} {LAMP_L} {LAMP_L}\n\
         lamp sphere bulb\n0\n0\n4 0 0 0 {LAMP_R}\n"
    ))
}

/// `n` sensors on the wall facing the centre (a Fibonacci lattice).
fn sensors(n: usize) -> String {
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut s = String::new();
    for i in 0..n {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let a = golden * i as f64;
        let p = [r * a.cos(), r * a.sin(), z];
        s += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], -p[0], -p[1], -p[2]);
    }
    s
}

fn first_values(stdout: &[u8]) -> Vec<f64> {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The records count of the `-t` report line ("irradiance cache: N records ...").
fn cache_records(stderr: &[u8]) -> Option<u64> {
    let text = String::from_utf8_lossy(stderr);
    let line = text.lines().find(|l| l.contains("irradiance cache:"))?;
    line.split("irradiance cache:")
        .nth(1)?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[test]
fn furnace_with_the_cache_matches_monte_carlo_and_the_series() {
    let (dir, _) = furnace();
    let n = 600;
    let input = sensors(n);
    let run = |aa: &str| {
        let o = run_tool_with_input(
            RTRACE,
            &[
                "-h",
                "-I",
                "-ab",
                "2",
                "-ad",
                "128",
                "-as",
                "0",
                "-aa",
                aa,
                "-dt",
                "0",
                "-t",
                "100",
                "-n",
                "2",
                "scene.oct",
            ],
            input.as_bytes(),
            dir.path(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (first_values(&o.stdout), cache_records(&o.stderr))
    };
    let (mc, none) = run("0");
    let (cached, records) = run("0.1");
    assert_eq!(none, None, "-aa 0: no cache");
    assert_eq!((mc.len(), cached.len()), (n, n));
    // The wall's irradiance: the lamp's flux spread over the sphere, E0, plus two
    // bounces E0 (rho + rho^2). The indirect field is uniform, so neither the hemisphere
    // estimate nor the interpolation has anything to get wrong except the ambient rays
    // that hit the lamp (black to them: it is a direct source), 0.25 % of the cosine-
    // weighted hemisphere per bounce, which lowers the indirect part by about 0.3 %.
    // Per sensor that makes a relative sd of sqrt(0.0025 / 128) = 0.4 % of the indirect
    // part; 4 sd of 0.4 % plus the 0.3 % shortfall bounds each value at 2 %.
    let e0 = LAMP_L * PI * 4.0 * PI * LAMP_R * LAMP_R / (4.0 * PI);
    let expect = e0 * (1.0 + RHO + RHO * RHO);
    for (i, (&a, &b)) in mc.iter().zip(&cached).enumerate() {
        assert!(
            (a / expect - 1.0).abs() < 0.02,
            "-aa 0 sensor {i}: {a} vs {expect}"
        );
        assert!(
            (b / expect - 1.0).abs() < 0.02,
            "-aa .1 sensor {i}: {b} vs {expect}"
        );
    }
    // The means agree far closer: both average the same lamp shortfall, and 600 sensors
    // average the noise to 0.4 % / sqrt(600) per sensor set (the cached ones share
    // records, so take the record count instead: sqrt(records) >= 10 gives 0.04 %).
    let ratio = mean(&cached) / mean(&mc);
    assert!(
        (ratio - 1.0).abs() < 0.003,
        "cached / Monte Carlo mean {ratio}"
    );
    // Monte Carlo computes a hemisphere at every sensor and at every one of their ~128
    // sample hits (n x 129 in all); the cache must share most of the second bounce's
    // (records there are at most a fifth of the cube, 0.4, in radius: reach 0.044 at
    // -aa .1, so some 10^4 of them tile the sphere). Require a quarter at most.
    let records = records.expect("the -t report names the cache");
    assert!(
        records > 0 && records < (n as u64) * 129 / 4,
        "{records} records"
    );
}

/// A small closed box with a lamp and a block in it: enough structure for records of
/// different sizes and for interpolation edges.
const BOX: &str = "void plastic white\n0\n0\n5 .6 .6 .6 0 0\n\
    void plastic red\n0\n0\n5 .7 .2 .2 0 0\n\
    void light lamp\n0\n0\n3 20 20 20\n\
    white polygon floor\n0\n0\n12 0 0 0 0 2 0 2 2 0 2 0 0\n\
    white polygon ceiling\n0\n0\n12 0 0 2 2 0 2 2 2 2 0 2 2\n\
    white polygon back\n0\n0\n12 0 2 0 0 2 2 2 2 2 2 2 0\n\
    white polygon front\n0\n0\n12 0 0 0 2 0 0 2 0 2 0 0 2\n\
    red polygon left\n0\n0\n12 0 0 0 0 0 2 0 2 2 0 2 0\n\
    white polygon right\n0\n0\n12 2 0 0 2 2 0 2 2 2 2 0 2\n\
    red sphere ball\n0\n0\n4 1.3 1.2 .35 .35\n\
    lamp sphere bulb\n0\n0\n4 1 1 1.8 .08\n";

const VIEW: [&str; 12] = [
    "-vp", "1", ".05", "1", "-vd", "0", "1", "0", "-vh", "80", "-vv", "80",
];

fn rpict(dir: &Path, extra: &[&str], out: &str) -> std::process::Output {
    let mut args: Vec<&str> = VIEW.to_vec();
    args.extend_from_slice(&["-x", "32", "-y", "32", "-ab", "2", "-ad", "64", "-as", "16"]);
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-t", "100", "-o", out, "scene.oct"]);
    let o = run_tool(RPICT, &args, dir);
    assert!(
        o.status.success(),
        "rpict {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn picture_values(dir: &Path, pic: &str) -> Vec<f64> {
    let o = run_tool(PVALUE, &["-h", "-H", "-d", "-b", pic], dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    first_values(&o.stdout)
}

/// Pixels without the header (its CAPDATE differs between runs).
fn pixels(dir: &Path, pic: &str) -> Vec<u8> {
    let bytes = std::fs::read(dir.join(pic)).unwrap();
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .expect("picture header ends");
    bytes[end + 2..].to_vec()
}

#[test]
fn the_cached_picture_does_not_depend_on_the_thread_count() {
    let (dir, _) = scene_octree(BOX);
    let d = dir.path();
    rpict(d, &["-aa", "0.2", "-n", "1"], "one.hdr");
    rpict(d, &["-aa", "0.2", "-n", "2"], "two.hdr");
    assert!(
        pixels(d, "one.hdr") == pixels(d, "two.hdr"),
        "pictures differ"
    );
    // rtrace too: sensor rays through the same waves.
    let mut rays = String::new();
    for i in 0..40 {
        let x = 0.1 + 1.8 * (i % 8) as f64 / 7.0;
        let y = 0.1 + 1.8 * (i / 8) as f64 / 4.0;
        rays += &format!("{x} {y} 0.01 0 0 1\n");
    }
    let trace = |n: &str| {
        let o = run_tool_with_input(
            RTRACE,
            &[
                "-h",
                "-I",
                "-ab",
                "2",
                "-ad",
                "64",
                "-aa",
                "0.2",
                "-n",
                n,
                "scene.oct",
            ],
            rays.as_bytes(),
            d,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    assert_eq!(trace("1"), trace("2"));
}

#[test]
fn an_ambient_file_is_reused_by_the_next_render() {
    let (dir, _) = scene_octree(BOX);
    let d = dir.path();
    let first = rpict(d, &["-aa", "0.2", "-af", "box.amb", "-n", "2"], "a.hdr");
    let made = cache_records(&first.stderr).expect("cache report");
    assert!(made > 0);
    assert!(d.join("box.amb").is_file(), "the -af file is written");
    let second = rpict(d, &["-aa", "0.2", "-af", "box.amb", "-n", "2"], "b.hdr");
    let text = String::from_utf8_lossy(&second.stderr);
    assert!(
        text.contains(&format!("({made} loaded")),
        "all records loaded: {text}"
    );
    // Every record the first render needed is there: the second computes almost none
    // (a few where the first one's adaptive refinement differed).
    let total = cache_records(&second.stderr).unwrap();
    assert!(
        total - made <= made / 20,
        "second render added {} to {made}",
        total - made
    );
    // And the pictures agree to within the interpolation differences: mean within 2 %.
    let (a, b) = (picture_values(d, "a.hdr"), picture_values(d, "b.hdr"));
    let ratio = mean(&b) / mean(&a);
    assert!((ratio - 1.0).abs() < 0.02, "mean ratio {ratio}");
    // A corrupt file is a clear error naming it.
    let mut bytes = std::fs::read(d.join("box.amb")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(d.join("box.amb"), &bytes).unwrap();
    let mut args: Vec<&str> = VIEW.to_vec();
    args.extend_from_slice(&[
        "-x",
        "8",
        "-y",
        "8",
        "-ab",
        "1",
        "-af",
        "box.amb",
        "scene.oct",
    ]);
    let o = run_tool(RPICT, &args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("box.amb") && err.contains("checksum"),
        "{err}"
    );
    // A file of the classic one-radius records (format 1) says so.
    let mut old = b"RPIRRCAC".to_vec();
    old.extend_from_slice(&1u32.to_le_bytes());
    old.extend_from_slice(&0u32.to_le_bytes());
    old.extend_from_slice(&0u64.to_le_bytes());
    std::fs::write(d.join("box.amb"), &old).unwrap();
    let o = run_tool(RPICT, &args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("box.amb") && err.contains("older version"),
        "{err}"
    );
}
