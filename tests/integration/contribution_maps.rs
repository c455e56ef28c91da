//! Contribution photon maps (`mkpmap -apC`): every source stores about the same number of
//! photons whatever its flux, the map's flux is the scene's indirect flux, and `rtrace`
//! renders it as a global map.

use crate::common::output_text;
use crate::common::{inward_box, run_tool_with_input, scene_octree};
use radphoton_storage::{CacheOptions, MapKind, PhotonMap};
use std::path::Path;
use std::process::Output;

const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");

/// A closed 2 m grey cube with a bright and a 50 times dimmer lamp.
fn two_lamp_room() -> String {
    let mut out = "void plastic grey\n0\n0\n5 0.5 0.5 0.5 0 0\n".to_string();
    out += &inward_box("grey", 2.0);
    out += "void light bright\n0\n0\n3 100 100 100\nbright sphere lamp1\n0\n0\n4 0.6 1 1.6 0.05\n";
    out += "void light dim\n0\n0\n3 2 2 2\ndim sphere lamp2\n0\n0\n4 1.4 1 1.6 0.05\n";
    out
}

fn mkpmap(dir: &Path, args: &[&str]) -> Output {
    run_tool_with_input(MKPMAP, args, b"", dir)
}

/// Photons per source index and the total flux (channel mean) of a map.
fn census(path: &Path) -> (Vec<u64>, f64, MapKind) {
    let map = PhotonMap::open(path, CacheOptions::default()).unwrap();
    let mut per = vec![0u64; 4];
    let mut flux = 0.0;
    map.for_each_photon(|p| {
        per[(p.source as usize).min(3)] += 1;
        flux += p.flux.iter().map(|&f| f as f64).sum::<f64>() / 3.0;
    })
    .unwrap();
    (per, flux, map.header().kind)
}

fn mean_irradiance(dir: &Path, args: &[&str]) -> f64 {
    let input = "0.5 0.5 0.01 0 0 1\n1.5 0.5 0.01 0 0 1\n0.5 1.5 0.01 0 0 1\n1.5 1.5 0.01 0 0 1\n\
                 1 1 0.01 0 0 1\n0.5 1 0.01 0 0 1\n1.5 1 0.01 0 0 1\n1 0.5 0.01 0 0 1\n1 1.5 0.01 0 0 1\n";
    let mut a = vec!["-h", "-I", "-ov"];
    a.extend_from_slice(args);
    a.push("scene.oct");
    let o = run_tool_with_input(RTRACE, &a, input.as_bytes(), dir);
    assert!(o.status.success(), "rtrace {a:?}: {}", output_text(&o));
    let v: Vec<f64> = String::from_utf8_lossy(&o.stdout)
        .split_whitespace()
        .map(|w| w.parse::<f64>().unwrap())
        .collect();
    assert_eq!(v.len(), 27);
    v.iter().sum::<f64>() / 27.0
}

#[test]
fn every_source_contributes_the_same_photon_count_and_the_flux_is_kept() {
    let (dir, _) = scene_octree(&two_lamp_room());
    let d = dir.path();
    let o = mkpmap(d, &["-apC", "c.pm", "20k", "scene.oct"]);
    assert!(o.status.success(), "{}", output_text(&o));
    let o = mkpmap(d, &["-apg", "g.pm", "20k", "scene.oct"]);
    assert!(o.status.success(), "{}", output_text(&o));
    let (per_c, flux_c, kind) = census(&d.join("c.pm"));
    let (per_g, flux_g, _) = census(&d.join("g.pm"));
    assert_eq!(kind, MapKind::Contribution);
    // Equal shares: 10k each, within the 10 % the distribution promises for a target.
    for &n in &per_c[..2] {
        assert!((n as f64 / 10_000.0 - 1.0).abs() < 0.1, "{per_c:?}");
    }
    // The ordinary map gives the dim lamp (1/50 of the flux) about 2 % of its photons.
    assert!(per_g[1] * 20 < per_g[0], "{per_g:?}");
    // Same indirect flux. Each map's total is a mean over emissions of a bounce count:
    // relative noise about 1/sqrt(stored) per source; 3 % holds several sigma of both.
    assert!((flux_c / flux_g - 1.0).abs() < 0.03, "{flux_c} vs {flux_g}");
    // rtrace reads the contribution map as a global one: the same floor irradiance. Direct
    // light is sampled alike; the photon parts are means of 9 estimates of k = 100 (10 %/3
    // each), so 4 sigma of their difference is 19 % of the indirect part, which is about
    // 0.42 of the 0.67 total here: 12 %, rounded up to 15 % (three seeds: within 3 %).
    let c = mean_irradiance(d, &["-ab", "-1", "-ap", "c.pm", "100"]);
    let g = mean_irradiance(d, &["-ab", "-1", "-ap", "g.pm", "100"]);
    assert!((c / g - 1.0).abs() < 0.15, "contribution {c} vs global {g}");
}

#[test]
fn a_contribution_map_is_built_alone() {
    let (dir, _) = scene_octree(&two_lamp_room());
    let d = dir.path();
    let o = mkpmap(
        d,
        &["-apg", "g.pm", "2k", "-apC", "c.pm", "2k", "scene.oct"],
    );
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(output_text(&o).contains("ignored"), "{}", output_text(&o));
    assert!(d.join("c.pm").is_file() && !d.join("g.pm").exists());
}
