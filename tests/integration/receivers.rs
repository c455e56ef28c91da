//! Virtual receivers (`mkpmap -aps mod`, `-apS modfile`): an antimatter workplane in a
//! closed room collects global photons, and `rtrace -I` at workplane points reads them
//! against the Monte Carlo renderer; without the receiver the estimate is low, as the man
//! page warns. Rendering sees through the receiver.

use crate::common::output_text;
use crate::common::{inward_box, run_tool_with_input, scene_octree};
use std::path::Path;
use std::process::Output;

const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// Reflectance of the room's surfaces.
const RHO: f64 = 0.4;

/// A closed 2 m cube of grey plastic (faces inward), a lamp under the ceiling, and (with
/// `sensor`) an antimatter receiver plane at workplane height 0.8 facing up.
fn room(sensor: bool) -> String {
    let mut out = format!("void plastic grey\n0\n0\n5 {RHO} {RHO} {RHO} 0 0\n");
    out += &inward_box("grey", 2.0);
    out += "void light lamp\n0\n0\n3 100 100 100\nlamp sphere bulb\n0\n0\n4 1 1 1.6 0.05\n";
    if sensor {
        out += "void antimatter sensor\n1 void\n0\n0\n\
                sensor polygon workplane\n0\n0\n12 0 0 0.8 2 0 0.8 2 2 0.8 0 2 0.8\n";
    }
    out
}

/// A 6 x 6 grid of workplane points, 1/3 apart (beyond twice the ~0.12 radius of a
/// 100-photon estimate of a 50k map here, so the estimates are independent).
fn workplane() -> String {
    let g: Vec<f64> = (0..6).map(|i| (i as f64 + 0.5) / 3.0).collect();
    g.iter()
        .flat_map(|x| g.iter().map(move |y| format!("{x} {y} 0.8 0 0 1\n")))
        .collect()
}

/// Mean of `rtrace -I` over the points of `input` (all channels).
fn mean_irradiance(dir: &Path, args: &[&str], input: &str) -> f64 {
    let mut a = vec!["-h", "-I", "-ov", "-aa", "0"];
    a.extend_from_slice(args);
    a.push("scene.oct");
    let o = run_tool_with_input(RTRACE, &a, input.as_bytes(), dir);
    assert!(o.status.success(), "rtrace {a:?}: {}", output_text(&o));
    let v: Vec<f64> = String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .map(|w| w.parse::<f64>().unwrap())
        .collect();
    assert_eq!(v.len(), 3 * input.lines().count());
    v.iter().sum::<f64>() / v.len() as f64
}

fn mkpmap(dir: &Path, args: &[&str]) -> Output {
    run_tool_with_input(MKPMAP, args, b"", dir)
}

#[test]
fn workplane_receiver_matches_monte_carlo_and_is_needed() {
    let points = workplane();
    let (with, _) = scene_octree(&room(true));
    let (without, _) = scene_octree(&room(false));
    let o = mkpmap(
        with.path(),
        &["-apg", "g.pm", "50k", "-aps", "sensor", "scene.oct"],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let o = mkpmap(without.path(), &["-apg", "g.pm", "50k", "scene.oct"]);
    assert!(o.status.success(), "{}", output_text(&o));
    // Direct light is sampled the same way in every run; the photons supply the rest.
    let direct = mean_irradiance(with.path(), &["-ab", "0"], &points);
    let classic = mean_irradiance(
        with.path(),
        &["-ab", "4", "-ad", "256", "-lw", "1e-4"],
        &points,
    );
    let photons = mean_irradiance(with.path(), &["-ab", "-1", "-ap", "g.pm", "100"], &points);
    let bare = mean_irradiance(
        without.path(),
        &["-ab", "-1", "-ap", "g.pm", "100"],
        &points,
    );
    let indirect = classic - direct;
    // Bound on the photons' indirect part: 36 independent 100-photon estimates, each of
    // relative deviation 1/sqrt(99), 4 sigma of their mean; plus what -ab 4 leaves out of
    // the Monte Carlo value (the bounces beyond the fourth, rho^4 of the indirect in an
    // enclosure of uniform reflectance) and 1 % of the total for its sampling noise.
    let sigma = indirect / 99f64.sqrt() / 6.0;
    let bound = 4.0 * sigma + RHO.powi(4) * indirect + 0.01 * classic;
    assert!(
        (photons - classic).abs() < bound,
        "receiver: {photons} vs Monte Carlo {classic} (direct {direct}, bound {bound})"
    );
    // Without the receiver the nearest up-facing photons lie on the floor 0.8 below, beyond
    // the search radius or counted over a disc reaching down there: far too low.
    assert!(
        bare - direct < 0.5 * indirect,
        "no receiver: indirect {} vs {indirect}",
        bare - direct
    );
}

#[test]
fn rendering_sees_through_the_receiver() {
    // The floor under the receiver gets the same light with and without it (antimatter
    // with no modifiers to clip: view and shadow rays pass), to rounding.
    let floor = "0.3 0.4 0.5 0 0 -1\n1.2 1.1 0.5 0 0 -1\n";
    let (with, _) = scene_octree(&room(true));
    let (without, _) = scene_octree(&room(false));
    let run = |d: &Path| {
        let o = run_tool_with_input(
            RTRACE,
            &[
                "-h",
                "-i",
                "-ov",
                "-ab",
                "1",
                "-aa",
                "0",
                "-ad",
                "64",
                "scene.oct",
            ],
            floor.as_bytes(),
            d,
        );
        assert!(o.status.success(), "{}", output_text(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert_eq!(run(with.path()), run(without.path()));
}

#[test]
fn receivers_must_be_antimatter_and_exist_and_can_come_from_a_file() {
    let (dir, _) = scene_octree(&room(true));
    let d = dir.path();
    let o = mkpmap(d, &["-apg", "g.pm", "2k", "-aps", "grey", "scene.oct"]);
    assert!(!o.status.success(), "{}", output_text(&o));
    assert!(
        output_text(&o).contains("grey") && output_text(&o).contains("not antimatter"),
        "{}",
        output_text(&o)
    );
    let o = mkpmap(d, &["-apg", "g.pm", "2k", "-aps", "nosuch", "scene.oct"]);
    assert!(!o.status.success(), "{}", output_text(&o));
    assert!(output_text(&o).contains("nosuch"), "{}", output_text(&o));
    std::fs::write(d.join("sensors.txt"), "sensor\n").unwrap();
    let o = mkpmap(
        d,
        &["-apg", "g.pm", "2k", "-apS", "sensors.txt", "scene.oct"],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let o = mkpmap(
        d,
        &["-apg", "h.pm", "2k", "-apS", "missing.txt", "scene.oct"],
    );
    assert!(
        !o.status.success() && output_text(&o).contains("missing.txt"),
        "{}",
        output_text(&o)
    );
}
