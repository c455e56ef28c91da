//! genrev: surfaces of revolution against output worked out by hand, against the genrev
//! output RADIANCE's test suite ships (saucer.rad), and the peer torus (which runs genrev
//! and xform from oconv) loading and rendering with our own rev.cal.

use crate::common::{peer_dir, run_tool};
use std::path::Path;

const GENREV: &str = env!("CARGO_BIN_EXE_genrev");

fn genrev(args: &[&str]) -> String {
    let out = run_tool(GENREV, args, Path::new("."));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The output without its command header.
fn body(s: &str) -> &str {
    s.split_once('\n').unwrap().1
}

/// RADIANCE's `%18.12g`.
fn g(v: f64) -> String {
    radphoton::cfmt::format_g_width(v, 18, 12)
}

#[test]
fn each_segment_kind_by_hand() {
    // z = t, r = 1 in two steps: two outward cylinders.
    let want = format!(
        "\nm cylinder c.1\n0\n0\n7\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\n\
         \nm cylinder c.2\n0\n0\n7\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\n",
        g(0.0),
        g(0.5),
        g(1.0),
        g(0.5),
        g(1.0),
        g(1.0)
    );
    assert_eq!(body(&genrev(&["m", "c", "t", "1", "2"])), want);
    // Falling z: a tube (inward). Constant z, shrinking r: a ring facing +z. Rising z,
    // shrinking r: a cone; falling z: a cup.
    let tube = format!(
        "\nm tube d.1\n0\n0\n7\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\n",
        g(1.0),
        g(0.0),
        g(2.0)
    );
    assert_eq!(body(&genrev(&["m", "d", "1-t", "2", "1"])), tube);
    let ring = format!(
        "\nm ring r.1\n0\n0\n8\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\t{}\n",
        g(0.0),
        g(1.0),
        g(1.0),
        g(0.0)
    );
    assert_eq!(body(&genrev(&["m", "r", "0", "1-t", "1"])), ring);
    let cone = format!(
        "\nm cone k.1\n0\n0\n8\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\t{}\n",
        g(0.0),
        g(3.0),
        g(2.0),
        g(1.0)
    );
    // -e definitions are visible to the profile.
    let args = ["m", "k", "h*t", "2-t", "1", "-e", "h = 3;"];
    assert_eq!(body(&genrev(&args)), cone);
    let cup = body(&genrev(&["m", "u", "-t", "1+t", "1"])).to_string();
    assert!(cup.starts_with("\nm cup u.1\n"), "{cup}");
    // A step that changes nothing is left out (numbering keeps counting).
    let out = genrev(&["m", "s", "if(t-.6, 1, 0)", "1", "2"]);
    assert!(
        !out.contains("s.1\n") && out.contains("m cylinder s.2\n"),
        "{out}"
    );
}

#[test]
fn smoothing_blends_neighbouring_normals() {
    // z = t, r = 1 in two steps: both segments' normals are (nz, nr) = (0, 1); the first
    // starts from genrev's zero normal, the last ends at it. nz as a function of z:
    // slope (0 - 0)/0.5 = 0, intercept 0; r is constant so nr is "0 1" (upward: +1).
    let out = body(&genrev(&["m", "c", "t", "1", "2", "-s"])).to_string();
    let phong = format!(
        "\nm texfunc Phong\n4 rev_dx rev_dy rev_dz rev.cal\n0\n4\n\t{}\t{}\n\t0\t1\n",
        g(0.0),
        g(0.0)
    );
    assert!(out.starts_with(&phong), "{out}");
    assert_eq!(out.matches(&phong).count(), 2, "{out}");
    assert!(out.contains("\nPhong cylinder c.1\n") && out.contains("\nPhong cylinder c.2\n"));
}

#[test]
fn bad_command_lines_are_refused() {
    for args in [
        &["m", "c", "t", "1"][..],
        &["m", "c", "t", "1", "0"],
        &["m", "c", "t", "1", "2", "-x"],
        &["m", "c", "t+", "1", "2"],
        &["m", "c", "undefined_name", "1", "2"],
    ] {
        let out = run_tool(GENREV, args, Path::new("."));
        assert!(!out.status.success(), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
}

#[test]
fn matches_the_saucer_radiance_generated() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: the peer suite is absent");
        return;
    };
    // saucer.rad is RADIANCE's genrev output for the command in its comment.
    let reference = std::fs::read_to_string(peer.join("saucer.rad")).unwrap();
    let args = [
        "mat",
        "seg",
        "-.25+.9*cos(PI/6*(1-t))",
        ".9*sin(PI/6*(1-t))",
        "55",
    ];
    let ours = genrev(&args);
    let reference_body = reference.split_once("# genrev mat seg").unwrap().1;
    let reference_body = reference_body.split_once('\n').unwrap().1;
    assert_eq!(body(&ours), reference_body);
}

#[test]
fn peer_torus_loads_and_renders() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: the peer suite is absent");
        return;
    };
    // torus.rad runs `genrev ... -s | xform ...`: our programs must be on PATH.
    let bin = Path::new(GENREV).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_oconv"))
        .args(["basic.mat", "torus.rad"])
        .current_dir(&peer)
        .env("PATH", &path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let oct = dir.path().join("torus.oct");
    std::fs::write(&oct, &out.stdout).unwrap();
    // The torus sits at (-4, 2.5, 1.5), scaled by .2: a ray down onto its ring hits the
    // smoothed (rev.cal) surface; no warnings about missing files.
    // rtrace re-reads the scene (an unfrozen octree), running genrev again.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rtrace"))
        .args(["-h", "-ab", "0", "-ovl", oct.to_str().unwrap()])
        .current_dir(&peer)
        .env("PATH", &path)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(b"-4 2.1 3 0 0 -1\n").unwrap();
    }
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success() && !err.contains("warning"), "{err}");
    let row: Vec<f64> = String::from_utf8_lossy(&r.stdout)
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    // -ovl: the value and the distance to the hit (the ring's top is about 1.3 below
    // the ray's start; a miss would give no finite distance in that range).
    assert_eq!(row.len(), 4, "{row:?}");
    assert!(row[3] > 0.5 && row[3] < 2.0, "{row:?}");
    assert!(
        row[..3].iter().all(|v| v.is_finite() && *v >= 0.0),
        "{row:?}"
    );
}
