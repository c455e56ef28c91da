//! mkpmap on small scenes: targets, flux conservation, determinism, no-clobber, the
//! material check, caustics, option errors.

use crate::common::output_text;
use radphoton_storage::{CacheOptions, MapKind, Photon, PhotonFlags, PhotonMap};
use std::path::Path;
use std::process::Output;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

/// A closed cube [0,1]^3 of grey plastic with reflectance `rho` and a tiny downward light
/// (0.01 m square, radiance 1000) just below the ceiling, plus `extra` scene text.
fn box_scene(rho: f64, extra: &str) -> String {
    let mut s = format!(
        "void plastic grey\n0\n0\n5 {rho} {rho} {rho} 0 0\n\
         void light lamp\n0\n0\n3 1000 1000 1000\n"
    );
    let faces: [[[f64; 3]; 4]; 6] = [
        [[0., 0., 0.], [0., 1., 0.], [1., 1., 0.], [1., 0., 0.]],
        [[0., 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 1., 1.]],
        [[0., 0., 0.], [1., 0., 0.], [1., 0., 1.], [0., 0., 1.]],
        [[0., 1., 0.], [0., 1., 1.], [1., 1., 1.], [1., 1., 0.]],
        [[0., 0., 0.], [0., 0., 1.], [0., 1., 1.], [0., 1., 0.]],
        [[1., 0., 0.], [1., 1., 0.], [1., 1., 1.], [1., 0., 1.]],
    ];
    for (i, f) in faces.iter().enumerate() {
        s += &format!("grey polygon wall{i}\n0\n0\n12");
        for v in f {
            s += &format!(" {} {} {}", v[0], v[1], v[2]);
        }
        s += "\n";
    }
    // Vertex order gives the normal -z (downward).
    s += "lamp polygon lamp_face\n0\n0\n12 0.495 0.495 0.99 0.495 0.505 0.99 0.505 0.505 0.99 0.505 0.495 0.99\n";
    s + extra
}

fn octree(dir: &Path, name: &str, scene: &str) -> std::path::PathBuf {
    let rad = dir.join(format!("{name}.rad"));
    std::fs::write(&rad, scene).unwrap();
    let out = crate::common::run_tool(OCONV, &[rad.to_str().unwrap()], dir);
    assert!(out.status.success(), "oconv: {}", output_text(&out));
    let oct = dir.join(format!("{name}.oct"));
    std::fs::write(&oct, &out.stdout).unwrap();
    oct
}

fn mkpmap(dir: &Path, args: &[&str]) -> Output {
    crate::common::run_tool(MKPMAP, args, dir)
}

fn photons(path: &Path) -> Vec<Photon> {
    let map = PhotonMap::open(path, CacheOptions { budget_bytes: 0 }).unwrap();
    let mut all = Vec::new();
    let mut buf = Vec::new();
    for b in 0..map.block_count() {
        map.block_photons(b, &mut buf).unwrap();
        all.extend_from_slice(&buf);
    }
    all
}

#[test]
fn closed_box_meets_targets_and_conserves_flux() {
    let dir = tempfile::tempdir().unwrap();
    let oct = octree(dir.path(), "box", &box_scene(0.5, ""));
    let out = mkpmap(
        dir.path(),
        &[
            "-apg", "g.gpm", "20k", "-apd", "d.dpm", "5k", "-apr", "7", "box.oct",
        ],
    );
    assert!(out.status.success(), "mkpmap: {}", output_text(&out));
    let _ = oct;
    let g = photons(&dir.path().join("g.gpm"));
    let d = photons(&dir.path().join("d.dpm"));
    // Targets: within the 10 % the distribution promises.
    for (n, target) in [(g.len(), 20_000.0), (d.len(), 5_000.0)] {
        assert!(
            (n as f64 / target - 1.0).abs() <= 0.10,
            "{n} photons for a target of {target}"
        );
    }
    // Emitted flux: radiance 1000 times pi times the 1e-4 m^2 lamp.
    let phi = 1000.0 * std::f64::consts::PI * 1e-4;
    // Direct photons: every emitted photon lands once on a wall, so they carry all of it.
    let direct: f64 = d.iter().map(|p| p.flux[0] as f64).sum();
    // Global photons: the indirect series rho + rho^2 + ... = rho / (1 - rho) = 1 for 0.5.
    let global: f64 = g.iter().map(|p| p.flux[0] as f64).sum();
    // Tolerances: the direct sum has no path variance (every path deposits exactly its
    // emission flux) beyond RGBE rounding (< 1 %). The global sum per path is phi times a
    // geometric count of mean 1 and variance 2, so over ~20k paths its relative standard
    // error is sqrt(2 / 20000) = 1 %; 4 sigma plus 1 % rounding, plus the lamp's own
    // absorption of reflected photons (its area is 1.7e-5 of the walls') gives 5 %.
    assert!(
        (direct / phi - 1.0).abs() < 0.01,
        "direct {direct} vs emitted {phi}"
    );
    assert!(
        (global / phi - 1.0).abs() < 0.05,
        "global {global} vs emitted x series {phi}"
    );
    // No global photon is a caustic one (no specular surface here).
    assert!(g.iter().all(|p| p.flags & PhotonFlags::CAUSTIC == 0));
}

#[test]
fn same_seed_gives_the_same_map_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "box", &box_scene(0.6, ""));
    for (n, file) in [("1", "a.gpm"), ("2", "b.gpm"), ("3", "c.gpm")] {
        let out = mkpmap(
            dir.path(),
            &["-n", n, "-apr", "3", "-apg", file, "5k", "box.oct"],
        );
        assert!(out.status.success(), "mkpmap -n {n}: {}", output_text(&out));
    }
    let a = photons(&dir.path().join("a.gpm"));
    assert!(!a.is_empty());
    assert_eq!(a, photons(&dir.path().join("b.gpm")));
    assert_eq!(a, photons(&dir.path().join("c.gpm")));
    // Another seed gives other photons.
    let out = mkpmap(dir.path(), &["-apr", "4", "-apg", "d.gpm", "5k", "box.oct"]);
    assert!(out.status.success(), "{}", output_text(&out));
    assert_ne!(a, photons(&dir.path().join("d.gpm")));
}

#[test]
fn existing_maps_are_kept_unless_fo_plus() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "box", &box_scene(0.5, ""));
    std::fs::write(dir.path().join("g.gpm"), b"precious").unwrap();
    let out = mkpmap(dir.path(), &["-apg", "g.gpm", "2k", "box.oct"]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("exists"),
        "{}",
        output_text(&out)
    );
    assert_eq!(
        std::fs::read(dir.path().join("g.gpm")).unwrap(),
        b"precious"
    );
    let out = mkpmap(dir.path(), &["-fo+", "-apg", "g.gpm", "2k", "box.oct"]);
    assert!(out.status.success(), "{}", output_text(&out));
    let map = PhotonMap::open(dir.path().join("g.gpm"), CacheOptions { budget_bytes: 0 }).unwrap();
    assert_eq!(map.header().kind, MapKind::Global);
}

#[test]
fn material_check_aborts_before_tracing() {
    let dir = tempfile::tempdir().unwrap();
    // Only mirrors: no diffuse surface for a global map.
    let mirrors = box_scene(0.5, "").replace(
        "void plastic grey\n0\n0\n5 0.5 0.5 0.5 0 0",
        "void mirror grey\n0\n0\n3 0.9 0.9 0.9",
    );
    octree(dir.path(), "mirrors", &mirrors);
    let out = mkpmap(dir.path(), &["-apg", "g.gpm", "1k", "mirrors.oct"]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("diffuse component"),
        "{}",
        output_text(&out)
    );
    assert!(!dir.path().join("g.gpm").exists());
    // Only diffuse: no caustic path can start.
    octree(dir.path(), "box", &box_scene(0.5, ""));
    let out = mkpmap(dir.path(), &["-apc", "c.cpm", "1k", "box.oct"]);
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("specular component"),
        "{}",
        output_text(&out)
    );
    // Volume photons need mist.
    let out = mkpmap(dir.path(), &["-apv", "v.vpm", "1k", "box.oct"]);
    assert!(!out.status.success());
    assert!(output_text(&out).contains("mist"), "{}", output_text(&out));
    assert!(!dir.path().join("c.cpm").exists() && !dir.path().join("v.vpm").exists());
}

#[test]
fn a_light_that_sees_nothing_ends_after_the_prepasses() {
    let dir = tempfile::tempdir().unwrap();
    // A lamp facing up, out of a floor-only scene: its photons all escape.
    let scene = "void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
                 void light lamp\n0\n0\n3 100 100 100\n\
                 grey polygon floor\n0\n0\n12 0 0 0 1 0 0 1 1 0 0 1 0\n\
                 lamp polygon up\n0\n0\n12 0 0 1 .1 0 1 .1 .1 1 0 .1 1\n";
    octree(dir.path(), "open", scene);
    let out = mkpmap(
        dir.path(),
        &["-apM", "2", "-apg", "g.gpm", "1k", "open.oct"],
    );
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("after 2 prepass"),
        "{}",
        output_text(&out)
    );
}

#[test]
fn caustic_photons_land_where_the_mirror_sends_them() {
    let dir = tempfile::tempdir().unwrap();
    // A wide low room (4 x 4 x 2) with the lamp at the ceiling's centre and a 0.5 m mirror
    // on the floor below it: mirrored lamp light reaches the ceiling within |x|,|y| < 0.5 of
    // the centre (the mirror's image seen from the lamp's image 2 m below the floor).
    let scene = box_scene(0.5, "void mirror silver\n0\n0\n3 .95 .95 .95\n\
         silver polygon glass_floor\n0\n0\n12 -.25 -.25 .001 .25 -.25 .001 .25 .25 .001 -.25 .25 .001\n")
        .replace("0.99", "1.99");
    // Stretch the unit box to [-2,2]^2 x [0,2] (lamp and mirror keep their coordinates).
    let mut stretched = String::new();
    for line in scene.lines() {
        if line.starts_with("12 0.495") {
            stretched += &line.replace("0.495", "-0.005").replace("0.505", "0.005");
        } else if line.starts_with("12 0") || line.starts_with("12 1") {
            let v: Vec<f64> = line[3..]
                .split_whitespace()
                .map(|w| w.parse().unwrap())
                .collect();
            let mut l = "12".to_string();
            for c in v.chunks(3) {
                l += &format!(" {} {} {}", c[0] * 4.0 - 2.0, c[1] * 4.0 - 2.0, c[2] * 2.0);
            }
            stretched += &l;
        } else {
            stretched += line;
        }
        stretched += "\n";
    }
    octree(dir.path(), "mirror", &stretched);
    let out = mkpmap(
        dir.path(),
        &["-apg", "g.gpm", "5k", "-apc", "c.cpm", "3k", "mirror.oct"],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let c = photons(&dir.path().join("c.cpm"));
    let g = photons(&dir.path().join("g.gpm"));
    assert!((c.len() as f64 / 3000.0 - 1.0).abs() <= 0.10, "{}", c.len());
    assert!(c.iter().all(|p| p.flags & PhotonFlags::CAUSTIC != 0));
    assert!(g.iter().all(|p| p.flags & PhotonFlags::CAUSTIC == 0));
    let spot = |p: &Photon| p.pos[2] > 1.99 && p.pos[0].abs() < 0.51 && p.pos[1].abs() < 0.51;
    let in_spot: f64 = c.iter().filter(|p| spot(p)).map(|p| p.flux[0] as f64).sum();
    let total: f64 = c.iter().map(|p| p.flux[0] as f64).sum();
    // Direct mirror reflections carry most of the caustic flux; wall -> mirror -> wall
    // paths (about a quarter as much, from the ratio of the mirror's view of the lamp to
    // its view of the lit walls) land elsewhere.
    assert!(
        in_spot / total > 0.6,
        "{in_spot} of {total} in the mirror's spot"
    );
    // The global map has only its diffuse share of that spot (2 % of its photons here, the
    // spot being 1/48 of the walls); the caustic photons, had they gone to it too, would
    // put some 40 % of its photons there.
    let g_spot = g.iter().filter(|p| spot(p)).count() as f64 / g.len() as f64;
    assert!(g_spot < 0.1, "{g_spot}");
}

#[test]
fn malformed_options_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (args, want) in [
        (&["-apg", "g.gpm", "lots", "x.oct"][..], "bad count"),
        (&["-apg", "g.gpm"][..], "missing value"),
        (&["-bogus", "x.oct"][..], "unknown option"),
        (&["-n", "0", "-apg", "g.gpm", "1k", "x.oct"][..], "-n"),
        (&["-apg", "g.gpm", "1k"][..], "missing octree"),
    ] {
        let out = mkpmap(dir.path(), args);
        assert!(!out.status.success(), "{args:?}");
        assert!(
            output_text(&out).contains(want),
            "{args:?}: {}",
            output_text(&out)
        );
    }
}

#[test]
fn defaults_list_radiance_options() {
    let dir = tempfile::tempdir().unwrap();
    let out = mkpmap(dir.path(), &["-defaults"]);
    assert!(out.status.success());
    let t = output_text(&out);
    for want in [
        "-apD 0.250000",
        "-apM 4",
        "-apm 5000",
        "-bv+",
        "-fo-",
        "-n   1",
    ] {
        assert!(t.contains(want), "{want} missing from\n{t}");
    }
}

#[test]
fn apd_fraction_and_apd_file_are_told_apart() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "box", &box_scene(0.5, ""));
    let out = mkpmap(
        dir.path(),
        &[
            "-apd", "0.5", "-apd", "d.dpm", "2k", "-apg", "g.gpm", "2k", "box.oct",
        ],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let map = PhotonMap::open(dir.path().join("d.dpm"), CacheOptions { budget_bytes: 0 }).unwrap();
    assert_eq!(map.header().kind, MapKind::Direct);
}

#[test]
fn precomputed_global_map_holds_irradiance() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "box", &box_scene(0.5, ""));
    let out = mkpmap(
        dir.path(),
        &["-apP", "0.2", "-app", "p.gpm", "10k", "50", "box.oct"],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let map = PhotonMap::open(dir.path().join("p.gpm"), CacheOptions { budget_bytes: 0 }).unwrap();
    assert_eq!(map.header().kind, MapKind::PrecomputedGlobal);
    // A fifth of ~10k photons is kept (binomial: 2000 +- 40; 10 % for the target's own 10 %).
    let n = map.len() as f64;
    assert!((n / 2000.0 - 1.0).abs() < 0.2, "{n} precomputed photons");
    // No temporary global map is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(!names.iter().any(|n| n.contains("tmp")), "{names:?}");
    // Irradiance: the indirect flux (about phi, see the balance test) spread over the 6 m^2
    // of walls is about 0.31 / 6 = 0.05 W/m^2 on average; each estimate is within a factor
    // of a few of that (the corners and the lit floor differ).
    let p = photons(&dir.path().join("p.gpm"));
    let mean = p.iter().map(|p| p.flux[0] as f64).sum::<f64>() / p.len() as f64;
    assert!(mean > 0.02 && mean < 0.15, "mean irradiance {mean}");
}

#[test]
fn distant_sources_emit_through_ports() {
    let dir = tempfile::tempdir().unwrap();
    // The unit room's ceiling is a glass skylight (outward normal +z), the sun overhead.
    let scene = "void glass skylight\n0\n0\n3 .9 .9 .9\n".to_string()
        + &box_scene(
            0.5,
            "void light sun_mat\n0\n0\n3 1e4 1e4 1e4\nsun_mat source sun\n0\n0\n4 0 0 1 0.5\n",
        )
        .replace("grey polygon wall1", "skylight polygon wall1");
    octree(dir.path(), "room", &scene);
    // The port emits against its normal, into the room (-apo-).
    let out = mkpmap(
        dir.path(),
        &["-apo-", "skylight", "-apd", "d.dpm", "4k", "room.oct"],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let d = photons(&dir.path().join("d.dpm"));
    // Every direct photon is inside the room (a scene-wide disc would light its outside).
    assert!(d
        .iter()
        .all(|p| p.pos.iter().all(|&c| (-1e-6..=1.0 + 1e-6).contains(&c))));
    // Sun flux through the 1 m^2 port: 1e4 x solid angle of a 0.5 degree disc (cos 1 at
    // normal incidence) times the glass's transmittance (port photons cross the port's
    // material, as RADIANCE's: T = (1 - R)^2 t / (1 - R^2 t^2), R = 0.0426, t = 0.9), plus
    // the lamp's 1000 pi 1e-4. Whether a sun photon passes is a coin with p = T: relative
    // sd 0.6 % of the total for ~4k photons; 2 % is over 3 sigma plus rounding.
    let omega = 2.0 * std::f64::consts::PI * (1.0 - (0.25f64).to_radians().cos());
    let r = (0.52f64 / 2.52).powi(2);
    let t = (1.0 - r).powi(2) * 0.9 / (1.0 - r * r * 0.81);
    let want = 1e4 * omega * t + 1000.0 * std::f64::consts::PI * 1e-4;
    let got: f64 = d.iter().map(|p| p.flux[0] as f64).sum();
    assert!((got / want - 1.0).abs() < 0.02, "{got} vs {want}");
    // A port modifier no surface uses is an error.
    let out = mkpmap(
        dir.path(),
        &["-apo", "nothing", "-apg", "g.gpm", "1k", "room.oct"],
    );
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("used by no surface"),
        "{}",
        output_text(&out)
    );
}

#[test]
fn regions_filters_and_progress_reports() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "box", &box_scene(0.5, ""));
    // Only the floor slab is of interest.
    let out = mkpmap(
        dir.path(),
        &[
            "-t", "0.01", "-api", "0", "0", "-1", "1", "1", "0.01", "-apg", "f.gpm", "2k",
            "box.oct",
        ],
    );
    assert!(out.status.success(), "{}", output_text(&out));
    let f = photons(&dir.path().join("f.gpm"));
    assert!(!f.is_empty() && f.iter().all(|p| p.pos[2] <= 0.0101));
    // The manual's report line (section 3.4).
    let t = output_text(&out);
    assert!(
        t.lines().any(|l| l.contains(" emitted, ")
            && l.contains(" stored, ")
            && l.contains("% after ")
            && l.ends_with(" hours")),
        "{t}"
    );
    // Excluding the only receiving modifier leaves nothing to store: an error, not a loop.
    let out = mkpmap(
        dir.path(),
        &["-apM", "2", "-ae", "grey", "-apg", "e.gpm", "1k", "box.oct"],
    );
    assert!(!out.status.success());
    assert!(
        output_text(&out).contains("no global photons"),
        "{}",
        output_text(&out)
    );
}
