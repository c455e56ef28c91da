//! radphoton's own `lib/illum.cal` (the direction coordinates of mkillum's distributions)
//! seen through rtrace: a glowing polygon whose brightness comes from a `brightdata`
//! distribution laid out as mkillum lays it out (cos^2 of the angle from the normal,
//! descending, by azimuth in radians), viewed from chosen directions.
//!
//! The data are linear in both coordinates (value = 1 + 2 cos^2 + azimuth), so the
//! interpolated value is exact and rtrace's 7 printed digits set the tolerance.

use crate::common::{run_tool, run_tool_with_input};
use std::f64::consts::PI;

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const OCONV: &str = env!("CARGO_BIN_EXE_oconv");

fn value(cos2: f64, azimuth: f64) -> f64 {
    1.0 + 2.0 * cos2 + azimuth
}

/// Traces one ray from `eye` to `target` on the scene and returns the red channel.
fn trace(scene: &str, data: &str, rays: &[([f64; 3], [f64; 3])]) -> Vec<f64> {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.rad"), scene).unwrap();
    std::fs::write(d.join("dist.dat"), data).unwrap();
    let out = run_tool(OCONV, &["scene.rad"], d);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(d.join("scene.oct"), &out.stdout).unwrap();
    let input: String = rays
        .iter()
        .map(|(e, t)| {
            let v = [t[0] - e[0], t[1] - e[1], t[2] - e[2]];
            format!("{} {} {} {} {} {}\n", e[0], e[1], e[2], v[0], v[1], v[2])
        })
        .collect();
    let out = run_tool_with_input(
        RTRACE,
        &["-h", "-ab", "0", "-ov", "scene.oct"],
        input.as_bytes(),
        d,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("warning"), "{err}");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn flat_distribution_coordinates() {
    // Axis 1: cos^2 from 1 down to 0 (2 points); axis 2: azimuth 0..2 PI (5 points).
    let mut data = String::from("2\n1 0 2\n0 6.283185307179586 5\n");
    for cos2 in [1.0, 0.0] {
        for j in 0..5 {
            data += &format!("{} ", value(cos2, j as f64 * PI / 2.0));
        }
        data += "\n";
    }
    // The frame: u = +y, v = -x, w = +z (the polygon faces +z), as mkillum prints it.
    let scene = "void brightdata dist 5 noneg dist.dat illum.cal il_alth il_azih\n\
                 0 9 0 1 0  -1 0 0  0 0 1\n\
                 dist glow lamp 0 0 4 1 1 1 0\n\
                 lamp polygon p 0 0 12 -5 -5 0 5 -5 0 5 5 0 -5 5 0\n";
    let s2 = 2f64.sqrt();
    let v = trace(
        scene,
        &data,
        &[
            // Seen from (0, 1, 1): light leaves along (0, 1, 1)/sqrt 2: cos^2 = 1/2,
            // along u so azimuth 0 (taken as 2 PI: the same column in mkillum's data).
            ([0.0, 1.0, 1.0], [0.0, 0.0, 0.0]),
            // From (1, 0, 1): along -v, azimuth 3 PI / 2.
            ([1.0, 0.0, 1.0], [0.0, 0.0, 0.0]),
            // From (-1, 1, s2): (-1, 1, s2)/2: cos^2 = 1/2, u = 1/2, v = 1/2: PI / 4.
            ([-1.0, 1.0, s2], [0.0, 0.0, 0.0]),
            // Straight down the normal: cos^2 = 1 (azimuth 0 by convention: 2 PI).
            ([0.3, 0.2, 2.0], [0.3, 0.2, 0.0]),
        ],
    );
    let want = [
        value(0.5, 2.0 * PI),
        value(0.5, 1.5 * PI),
        value(0.5, 0.25 * PI),
        value(1.0, 2.0 * PI),
    ];
    for (i, (g, w)) in v.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= 1e-6 * w, "ray {i}: got {g}, expected {w}");
    }
}

#[test]
fn sphere_distribution_coordinates() {
    // Axis 1: the z component of the leaving direction, 1 .. -1; axis 2: azimuth.
    let mut data = String::from("2\n1 -1 2\n0 6.283185307179586 5\n");
    for z in [1.0, -1.0] {
        for j in 0..5 {
            data += &format!("{} ", value(z, j as f64 * PI / 2.0));
        }
        data += "\n";
    }
    let scene = "void brightdata dist 5 noneg dist.dat illum.cal il_alt il_azi\n0 0\n\
                 dist glow lamp 0 0 4 1 1 1 0\n\
                 lamp sphere ball 0 0 4 0 0 0 1\n";
    // From (0, -3, 0) toward the centre: light leaves along -y (z 0, azimuth 3 PI/2).
    let v = trace(scene, &data, &[([0.0, -3.0, 0.0], [0.0, 0.0, 0.0])]);
    let w = value(0.0, 1.5 * PI);
    assert!((v[0] - w).abs() <= 1e-6 * w, "got {}, expected {w}", v[0]);
}
