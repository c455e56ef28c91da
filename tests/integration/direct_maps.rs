//! Direct photon maps in rendering (`mkpmap -apd`, then `rtrace`/`rpict -ap`): the photons'
//! irradiance replaces source sampling, checked on the infinite plane under a point source
//! (`E = pi L r^2 h / d^3`), and the errors and combinations around it.

use crate::common::output_text;
use crate::common::{inward_box, run_tool_with_input, scene_octree};
use std::f64::consts::PI;
use std::path::Path;

const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");

/// Lamp radius and radiance, its height over the ground.
const LAMP_R: f64 = 0.05;
const LAMP_L: f64 = 100.0;
const H: f64 = 1.0;

/// A 200 x 200 grey square (effectively infinite) under a small light sphere.
fn plane_scene() -> String {
    format!(
        "void plastic ground\n0\n0\n5 0.5 0.5 0.5 0 0\n\
         ground polygon floor\n0\n0\n12 -100 -100 0 100 -100 0 100 100 0 -100 100 0\n\
         void light lamp\n0\n0\n3 {LAMP_L} {LAMP_L} {LAMP_L}\n\
         lamp sphere bulb\n0\n0\n4 0 0 {H} {LAMP_R}\n"
    )
}

/// A Lambertian sphere is a point of intensity `pi r^2 L` for a receiver seeing it whole.
fn analytic(x: f64, y: f64) -> f64 {
    let d = (x * x + y * y + H * H).sqrt();
    PI * LAMP_L * LAMP_R * LAMP_R * H / (d * d * d)
}

/// `n` floor points on a sunflower spiral of radius 1.5, spaced well beyond the radius of an
/// estimate (about 0.07 here), so their errors are independent.
fn floor_points(n: usize) -> Vec<(f64, f64)> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let r = 1.5 * ((i as f64 + 0.5) / n as f64).sqrt();
            let a = golden * i as f64;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

fn rtrace_i(dir: &Path, args: &[&str], points: &[(f64, f64)]) -> Vec<f64> {
    let input: String = points
        .iter()
        .map(|(x, y)| format!("{x} {y} 0.5 0 0 -1\n"))
        .collect();
    let mut a = vec!["-h", "-i", "-ov"];
    a.extend_from_slice(args);
    a.push("scene.oct");
    let o = run_tool_with_input(RTRACE, &a, input.as_bytes(), dir);
    assert!(o.status.success(), "rtrace {a:?}: {}", output_text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let values: Vec<f64> = out
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
            v.iter().sum::<f64>() / 3.0
        })
        .collect();
    assert_eq!(values.len(), points.len(), "{out}");
    values
}

fn mkpmap(dir: &Path, args: &[&str]) {
    let o = run_tool_with_input(MKPMAP, args, b"", dir);
    assert!(o.status.success(), "mkpmap {args:?}: {}", output_text(&o));
}

#[test]
fn direct_map_reproduces_the_inverse_square_cosine_law() {
    let (dir, _) = scene_octree(&plane_scene());
    let dir = dir.path();
    mkpmap(dir, &["-apd", "d.pm", "20k", "-apr", "3", "scene.oct"]);
    let points = floor_points(40);
    let k = 50.0;
    let photons = rtrace_i(dir, &["-ab", "0", "-ap", "d.pm", "50"], &points);
    let classic = rtrace_i(dir, &["-ab", "0"], &points);
    let errors: Vec<f64> = points
        .iter()
        .zip(&photons)
        .map(|(&(x, y), &e)| e / analytic(x, y) - 1.0)
        .collect();
    // An estimate over k photons has relative standard deviation 1/sqrt(k - 1) (docs/
    // gather.md); the disc of ~0.07 m where E curves by (1 + x^2)^(-3/2) adds under 0.5 %
    // of bias. The mean of 40 independent estimates: 4 sigma plus that bias.
    let sigma = 1.0 / (k - 1.0f64).sqrt();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let bound = 4.0 * sigma / (errors.len() as f64).sqrt() + 0.005;
    assert!(
        mean.abs() < bound,
        "mean error {mean} (bound {bound}): {errors:?}"
    );
    for (e, (x, y)) in errors.iter().zip(&points) {
        // Each one within 4.5 sigma (a gamma-like tail: k photons in a disc).
        assert!(e.abs() < 4.5 * sigma, "at ({x}, {y}): error {e}");
    }
    // The spread itself is that of a k-photon estimate (not, say, zero from a lookup that
    // returned the analytic value some other way): between a third and three times sigma.
    let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 39.0).sqrt();
    assert!(
        sd > sigma / 3.0 && sd < 3.0 * sigma,
        "spread {sd} vs {sigma}"
    );
    // The Classic direct calculation of the same sensors is exact for a sphere seen whole
    // (deterministic sampling of its disc; 1 % covers the sampling of the sphere's disc).
    for ((x, y), c) in points.iter().zip(&classic) {
        let want = analytic(*x, *y);
        assert!(
            (c / want - 1.0).abs() < 0.01,
            "classic at ({x}, {y}): {c} vs {want}"
        );
    }
}

#[test]
fn direct_map_casts_the_photons_shadows_and_renders_pictures() {
    // An opaque disc between the lamp and the floor: no direct photons under it, so the
    // direct map shows the umbra exactly where shadow rays would.
    let scene = plane_scene()
        + "void plastic black\n0\n0\n5 0 0 0 0 0\n\
           black ring blocker\n0\n0\n8 0 0 0.5 0 0 1 0 0.2\n";
    let (dir, _) = scene_octree(&scene);
    let dir = dir.path();
    mkpmap(dir, &["-apd", "d.pm", "10k", "scene.oct"]);
    // Under the disc's centre (umbra: the disc of radius 0.2 at half height shades a
    // floor disc of radius ~0.35) and far outside it.
    let v = rtrace_i(
        dir,
        &["-ab", "0", "-ap", "d.pm", "30", "-am", "0.05"],
        &[(0.0, 0.0), (1.0, 0.0)],
    );
    assert_eq!(v[0], 0.0, "umbra: {v:?}");
    assert!(
        (v[1] / analytic(1.0, 0.0) - 1.0).abs() < 4.5 / 29f64.sqrt(),
        "{v:?}"
    );
    // rpict renders through the same path.
    let o = run_tool_with_input(
        RPICT,
        &[
            "-vtv",
            "-vp",
            "0",
            "-3",
            "2",
            "-vd",
            "0",
            "1",
            "-0.6",
            "-x",
            "16",
            "-y",
            "16",
            "-ab",
            "0",
            "-ap",
            "d.pm",
            "30",
            "scene.oct",
        ],
        b"",
        dir,
    );
    assert!(o.status.success(), "rpict: {}", output_text(&o));
    assert!(o.stdout.starts_with(b"#?RADIANCE"), "not a picture");
}

#[test]
fn direct_and_global_maps_render_together() {
    // A closed grey box: the direct map stands in for the direct light and the global map
    // for the indirect; the mean floor irradiance must match the Classic renderer (source
    // sampling plus Monte Carlo ambient, -aa 0) within the photon noise.
    let scene = format!(
        "void plastic grey\n0\n0\n5 0.4 0.4 0.4 0 0\n{}\
         void light lamp\n0\n0\n3 100 100 100\n\
         lamp sphere bulb\n0\n0\n4 1 1 1.6 0.05\n",
        inward_box("grey", 2.0)
    );
    let (dir, _) = scene_octree(&scene);
    let d = dir.path();
    mkpmap(
        d,
        &["-apd", "d.pm", "20k", "-apg", "g.pm", "20k", "scene.oct"],
    );
    // A 4 x 4 grid on the floor, 0.5 apart: beyond twice the radius of a 100-photon
    // estimate here (about 0.2), so the estimates are independent.
    let grid = [0.25, 0.75, 1.25, 1.75];
    let input: String = grid
        .iter()
        .flat_map(|x| grid.iter().map(move |y| format!("{x} {y} 1 0 0 -1\n")))
        .collect();
    let run = |args: &[&str]| -> f64 {
        let mut a = vec!["-h", "-i", "-ov", "-aa", "0"];
        a.extend_from_slice(args);
        a.push("scene.oct");
        let o = run_tool_with_input(RTRACE, &a, input.as_bytes(), d);
        assert!(o.status.success(), "rtrace {a:?}: {}", output_text(&o));
        let s = String::from_utf8_lossy(&o.stdout);
        let v: Vec<f64> = s
            .split_whitespace()
            .map(|w| w.parse::<f64>().unwrap())
            .collect();
        assert_eq!(v.len(), 48, "{s}");
        v.iter().sum::<f64>() / 48.0
    };
    let photons = run(&["-ab", "-1", "-ap", "d.pm", "100", "-ap", "g.pm", "100"]);
    let direct = run(&["-ab", "0"]);
    let classic = run(&["-ab", "4", "-ad", "256", "-lw", "1e-4"]);
    // Each point sums two independent 100-photon estimates of relative deviation 1/sqrt(99):
    // the direct part (the Classic -ab 0 value) and the indirect rest. The mean of 16:
    // 4 sigma of that, plus what -ab 4 misses (0.4^4 of the indirect, the bounces beyond)
    // and 1 % for the Monte Carlo noise of -ad 256 and the photons' spatial bias.
    let s = 1.0 / 99f64.sqrt();
    let indirect = classic - direct;
    let sigma = ((s * direct).powi(2) + (s * indirect).powi(2)).sqrt() / 4.0;
    let bound = (4.0 * sigma + 0.4f64.powi(4) * indirect) / classic + 0.01;
    assert!(
        (photons / classic - 1.0).abs() < bound,
        "photon maps {photons} vs classic {classic} (bound {bound})"
    );
}
