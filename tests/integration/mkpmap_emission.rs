//! mkpmap's emission: skies (a patterned `glow` on a distant `source`) from the scene cube,
//! gensky's CIE sky against its integrated irradiance, photon ports half occluded, glass
//! and antimatter ports, a glow's radius, a patterned local light, and Ctrl-C leaving
//! nothing behind.

use crate::common::output_text;
use radphoton_storage::{CacheOptions, Photon, PhotonMap};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Output;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const GENSKY: &str = env!("CARGO_BIN_EXE_gensky");

fn octree(dir: &Path, name: &str, scene: &str) {
    let rad = dir.join(format!("{name}.rad"));
    std::fs::write(&rad, scene).unwrap();
    let out = crate::common::run_tool(OCONV, &[rad.to_str().unwrap()], dir);
    assert!(out.status.success(), "oconv: {}", output_text(&out));
    std::fs::write(dir.join(format!("{name}.oct")), &out.stdout).unwrap();
}

fn mkpmap(dir: &Path, args: &[&str]) -> Output {
    let out = crate::common::run_tool(MKPMAP, args, dir);
    assert!(
        out.status.success(),
        "mkpmap {args:?}: {}",
        output_text(&out)
    );
    out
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

/// An open 2 x 2 m floor at z = 0 facing up.
const FLOOR: &str = "void plastic ground_mat\n0\n0\n5 .2 .2 .2 0 0\n\
    ground_mat polygon floor\n0\n0\n12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n";

/// Irradiance on the floor's top from its direct photons (W/m^2, red channel).
fn floor_irradiance(map: &Path) -> (f64, usize) {
    let p = photons(map);
    let top: Vec<&Photon> = p.iter().filter(|p| p.dir[2] > 0.5).collect();
    let flux: f64 = top.iter().map(|p| p.flux[0] as f64).sum();
    (flux / 4.0, top.len())
}

#[test]
fn a_half_bright_sky_lights_an_open_floor_as_integrated() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("half.cal"),
        "{ twice as bright as the rest towards +x, a quarter towards -x }\n\
         halfsky = if(Dx, 2, .5);\n",
    )
    .unwrap();
    let scene = "void brightfunc skyfunc\n2 halfsky half.cal\n0\n0\n\
                 skyfunc glow skyglow\n0\n0\n4 10 10 10 0\n\
                 skyglow source sky\n0\n0\n4 0 0 1 180\n"
        .to_string()
        + FLOOR;
    octree(dir.path(), "sky", &scene);
    mkpmap(
        dir.path(),
        &["-ds", "0.05", "-apd", "d.dpm", "20k", "sky.oct"],
    );
    let (e, n) = floor_irradiance(&dir.path().join("d.dpm"));
    // E = 10 * (2 + 0.5) / 2 * pi. Photons of equal flux: the count's relative sd is
    // below 1 / sqrt(n) = 0.7 %; 3 % allows 4 sigma plus the -dp cells' discretisation.
    let want = 10.0 * 1.25 * PI;
    assert!(n > 15_000, "{n} floor photons");
    assert!((e / want - 1.0).abs() < 0.03, "{e} vs {want}");
}

/// gensky's overcast sky through skybright.cal, integrated over the upper hemisphere.
fn overcast_horizontal_irradiance(zenith: f64, ground: f64) -> f64 {
    // Midpoint rule in cos(theta): 20000 steps resolve the horizon blend to 1e-6.
    let n = 20_000;
    let mut e = 0.0;
    for k in 0..n {
        let dz = (k as f64 + 0.5) / n as f64;
        let sky = zenith * (1.0 + 2.0 * dz) / 3.0;
        let (above, below) = ((dz + 1.01f64).powi(10), (dz + 1.01f64).powi(-10));
        let l = (above * sky + below * ground) / (above + below);
        e += l * dz * 2.0 * PI / n as f64;
    }
    e
}

#[test]
fn gensky_overcast_sky_irradiance_through_mkpmap() {
    let dir = tempfile::tempdir().unwrap();
    let sky = crate::common::run_tool(
        GENSKY,
        &["3", "21", "12", "-c", "-a", "40", "-o", "0", "-m", "0"],
        dir.path(),
    );
    assert!(sky.status.success(), "{}", output_text(&sky));
    let sky = String::from_utf8(sky.stdout).unwrap();
    let args: Vec<f64> = sky
        .lines()
        .last()
        .unwrap()
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect();
    let (zenith, ground) = (args[2], args[3]);
    let scene = sky
        + "skyfunc glow skyglow\n0\n0\n4 1 1 1 0\nskyglow source sky\n0\n0\n4 0 0 1 180\n\
           skyfunc glow groundglow\n0\n0\n4 1 1 1 0\ngroundglow source ground\n0\n0\n4 0 0 -1 180\n"
        + FLOOR;
    octree(dir.path(), "overcast", &scene);
    mkpmap(
        dir.path(),
        &["-ds", "0.05", "-apd", "d.dpm", "30k", "overcast.oct"],
    );
    let (e, _) = floor_irradiance(&dir.path().join("d.dpm"));
    let want = overcast_horizontal_irradiance(zenith, ground);
    // gensky's own horizontal irradiance: the ground radiance is 0.2 of it over pi (the
    // horizon blend adds under 2 %).
    let gensky = ground * PI / 0.2;
    assert!(
        (want / gensky - 1.0).abs() < 0.02,
        "{want} vs gensky's {gensky}"
    );
    // About half the photons come from the ground and land under the floor: 30k stored,
    // ~15k on top, relative sd 0.8 %; 3 % allows 4 sigma and the -dp discretisation.
    assert!((e / want - 1.0).abs() < 0.03, "{e} vs {want}");
}

/// A 2 x 2 floor, a 1 x 1 glass skylight at z = 1 (x, y in 0..1) as the port emitting
/// down, the sun overhead, and `extra`.
fn port_scene(extra: &str) -> String {
    port_scene_of(GLASS_PANE, extra)
}

const GLASS_PANE: &str = "void glass pane\n0\n0\n3 .9 .9 .9\n";
/// An invisible port (manual 2.2.4).
const VOID_PANE: &str = "void antimatter pane\n1 void\n0\n0\n";

/// [`port_scene`] with the skylight's material `pane` defined by `pane`.
fn port_scene_of(pane: &str, extra: &str) -> String {
    "void light sunlight\n0\n0\n3 1e4 1e4 1e4\nsunlight source sun\n0\n0\n4 0 0 1 0.5\n".to_string()
        + pane
        + "pane polygon skylight\n0\n0\n12 0 0 1 1 0 1 1 1 1 0 1 1\n"
        + FLOOR
        + extra
}

#[test]
fn a_port_half_under_an_overhang_emits_from_its_open_half() {
    let dir = tempfile::tempdir().unwrap();
    let overhang = "ground_mat polygon overhang\n0\n0\n12 -0.2 -0.2 1.5 0.5 -0.2 1.5 0.5 1.2 1.5 -0.2 1.2 1.5\n";
    octree(dir.path(), "shade", &port_scene_of(VOID_PANE, overhang));
    octree(dir.path(), "open", &port_scene_of(VOID_PANE, ""));
    // Scene cube 2 m, -ds 0.05: 0.1 m port cells, their edges on x = 0.5.
    let args = |oct: &'static str, map: &'static str| {
        ["-ds", "0.05", "-apo-", "pane", "-apd", map, "5k", oct]
    };
    mkpmap(dir.path(), &args("shade.oct", "s.dpm"));
    mkpmap(dir.path(), &args("open.oct", "o.dpm"));
    let shaded = photons(&dir.path().join("s.dpm"));
    let open = photons(&dir.path().join("o.dpm"));
    let sum = |p: &[Photon]| p.iter().map(|p| p.flux[0] as f64).sum::<f64>();
    let omega = 2.0 * PI * (1.0 - 0.25f64.to_radians().cos());
    // The open port passes 1e4 omega (1 m^2 at normal incidence); rounding 1 %.
    assert!((sum(&open) / (1e4 * omega) - 1.0).abs() < 0.01);
    // The shaded one half of it, all on the floor's sunny side (the beam is vertical).
    assert!(
        (sum(&shaded) / (0.5e4 * omega) - 1.0).abs() < 0.01,
        "{}",
        sum(&shaded)
    );
    // The sun's 0.25 degree half angle spreads the beam by 4.4 mm over the 1 m drop.
    assert!(
        shaded.iter().all(|p| p.pos[0] >= 0.5 - 0.005),
        "photons under the overhang"
    );
    assert!(open.iter().any(|p| p.pos[0] < 0.5));
}

#[test]
fn a_glass_port_scatters_its_photons_and_an_antimatter_one_is_invisible() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "glass", &port_scene_of(GLASS_PANE, ""));
    octree(dir.path(), "void", &port_scene_of(VOID_PANE, ""));
    let args = |oct: &'static str, map: &'static str| ["-apo-", "pane", "-apd", map, "5k", oct];
    mkpmap(dir.path(), &args("glass.oct", "g.dpm"));
    mkpmap(dir.path(), &args("void.oct", "v.dpm"));
    let sum = |m: &str| {
        photons(&dir.path().join(m))
            .iter()
            .map(|p| p.flux[0] as f64)
            .sum::<f64>()
    };
    let omega = 2.0 * PI * (1.0 - 0.25f64.to_radians().cos());
    let through = 1e4 * omega;
    // The invisible port passes everything (rounding 1 %), ...
    let v = sum("v.dpm");
    assert!((v / through - 1.0).abs() < 0.01, "{v} vs {through}");
    // ... the glass its transmittance at normal incidence (RADIANCE's glass with
    // transmissivity 0.9 and n = 1.52: T = (1 - R)^2 t / (1 - R^2 t^2), R = 0.0426), the
    // rest reflected up and lost. The stored photons crossed the glass straight: still
    // direct photons (the renderer sees the sun through glass directly).
    let r = (0.52f64 / 2.52).powi(2);
    let t = (1.0 - r).powi(2) * 0.9 / (1.0 - r * r * 0.81);
    let g = sum("g.dpm");
    // Each of ~6k emissions passes with probability T: relative sd sqrt((1 - T) / (T n))
    // = 0.6 %; 2.5 % is 4 sigma.
    assert!(
        (g / (t * through) - 1.0).abs() < 0.025,
        "{g} vs {}",
        t * through
    );
}

#[test]
fn a_glow_radius_limits_how_far_its_photons_reach() {
    let dir = tempfile::tempdir().unwrap();
    // A glow ball (radius 0.1) 1 m over the middle of a 4 x 4 floor, with a radius of
    // influence of 1.5 m (RADIANCE's mkpmap ends its photons' first flight there).
    let scene = "void glow g\n0\n0\n4 10 10 10 1.5\ng sphere ball\n0\n0\n4 0 0 1 .1\n\
                 void plastic ground_mat\n0\n0\n5 .2 .2 .2 0 0\n\
                 ground_mat polygon floor\n0\n0\n12 -2 -2 0 2 -2 0 2 2 0 -2 2 0\n";
    octree(dir.path(), "glow", scene);
    mkpmap(dir.path(), &["-apd", "d.dpm", "5k", "glow.oct"]);
    let p = photons(&dir.path().join("d.dpm"));
    assert!(p.len() > 4000);
    // From a point of the ball (at least 0.9 m up, within 0.1 m of the axis) 1.5 m reach
    // the floor within sqrt(1.5^2 - 0.9^2) + 0.1 = 1.3 m of the axis.
    let far = p
        .iter()
        .map(|p| p.pos[0].hypot(p.pos[1]))
        .fold(0.0, f64::max);
    assert!(far < 1.3, "{far}");
    // With a radius beyond the floor they spread over all of it.
    let open = scene.replace("10 10 10 1.5", "10 10 10 100");
    octree(dir.path(), "open", &open);
    mkpmap(dir.path(), &["-apd", "o.dpm", "5k", "open.oct"]);
    let far = photons(&dir.path().join("o.dpm"))
        .iter()
        .map(|p| p.pos[0].hypot(p.pos[1]))
        .fold(0.0, f64::max);
    assert!(far > 1.8, "{far}");
}

/// A closed 4 x 4 x 3 m grey room.
const ROOM: &str = "void plastic wallmat\n0\n0\n5 .5 .5 .5 0 0\n\
    wallmat polygon floor\n0\n0\n12 0 0 0 4 0 0 4 4 0 0 4 0\n\
    wallmat polygon ceiling\n0\n0\n12 0 0 3 0 4 3 4 4 3 4 0 3\n\
    wallmat polygon north\n0\n0\n12 0 4 0 4 4 0 4 4 3 0 4 3\n\
    wallmat polygon south\n0\n0\n12 0 0 0 0 0 3 4 0 3 4 0 0\n\
    wallmat polygon east\n0\n0\n12 4 0 0 4 0 3 4 4 3 4 4 0\n\
    wallmat polygon west\n0\n0\n12 0 0 0 0 4 0 0 4 3 0 0 3\n";

/// Photons in each map file named.
fn counts(dir: &Path, maps: &[&str]) -> Vec<u64> {
    maps.iter()
        .map(|m| {
            PhotonMap::open(dir.join(m), CacheOptions { budget_bytes: 0 })
                .unwrap()
                .len()
        })
        .collect()
}

#[test]
fn caustic_dominated_scenes_meet_their_targets() {
    // RADIANCE misses its targets by 0.45x to 3.2x when a strong caustic dominates; ours
    // rescale further passes by what is missing. (a) The only light inside a glass globe:
    // every first diffuse hit is a caustic. (b) A lamp whose shade lets light out only
    // upwards onto a ceiling mirror: everything reaches the room via the mirror.
    let dir = tempfile::tempdir().unwrap();
    let globe = ROOM.to_string()
        + "void light bulb\n0\n0\n3 100 100 100\nbulb sphere lamp\n0\n0\n4 2 2 1.5 .05\n\
           void glass clear\n0\n0\n3 .96 .96 .96\nclear sphere globe\n0\n0\n4 2 2 1.5 .3\n";
    let mirror = ROOM.to_string()
        + "void plastic black\n0\n0\n5 0 0 0 0 0\n\
           void light bulb\n0\n0\n3 100 100 100\nbulb sphere lamp\n0\n0\n4 2 2 2.7 .05\n\
           black cylinder shade\n0\n0\n7 2 2 2.6 2 2 2.95 .15\n\
           black ring shadebottom\n0\n0\n8 2 2 2.6 0 0 -1 0 .15\n\
           void mirror silver\n0\n0\n3 .9 .9 .9\n\
           silver polygon m\n0\n0\n12 1.5 2.5 2.999 2.5 2.5 2.999 2.5 1.5 2.999 1.5 1.5 2.999\n";
    octree(dir.path(), "globe", &globe);
    octree(dir.path(), "mirror", &mirror);
    for oct in ["globe.oct", "mirror.oct"] {
        mkpmap(
            dir.path(),
            &["-fo+", "-apg", "g.gpm", "5k", "-apc", "c.cpm", "5k", oct],
        );
        for (n, map) in counts(dir.path(), &["g.gpm", "c.cpm"])
            .iter()
            .zip(["global", "caustic"])
        {
            // The promise: within 10 % of the target.
            assert!((*n as f64 / 5000.0 - 1.0).abs() < 0.10, "{oct} {map}: {n}");
        }
    }
}

#[test]
fn a_patterned_light_emits_its_integrated_flux() {
    let dir = tempfile::tempdir().unwrap();
    // A downward 0.5 x 0.5 light (radiance 100 times cos^4 of the view angle) over the
    // floor, inside a closed black box so every photon's first hit is stored... on the
    // floor only the part of the lobe inside it: a 1 m drop onto the 2 x 2 floor.
    let scene = "void brightfunc lobe\n2 Dz*Dz*Dz*Dz .\n0\n0\n\
                 lobe light lamp\n0\n0\n3 100 100 100\n\
                 lamp polygon lampface\n0\n0\n12 -.25 -.25 1 -.25 .25 1 .25 .25 1 .25 -.25 1\n"
        .to_string()
        + FLOOR;
    octree(dir.path(), "lobe", &scene);
    mkpmap(
        dir.path(),
        &["-ds", "0.1", "-apd", "d.dpm", "20k", "lobe.oct"],
    );
    let d = photons(&dir.path().join("d.dpm"));
    let got: f64 = d.iter().map(|p| p.flux[0] as f64).sum();
    // Flux onto the floor: 100 A integral over the floor's solid angle of cos^5, by
    // quadrature over lamp and floor points (4 x 4 lamp, 200 x 200 floor midpoints).
    let mut want = 0.0;
    let (nl, nf) = (4, 200);
    for a in 0..nl * nl {
        let lx = -0.25 + ((a % nl) as f64 + 0.5) * 0.5 / nl as f64;
        let ly = -0.25 + ((a / nl) as f64 + 0.5) * 0.5 / nl as f64;
        for b in 0..nf * nf {
            let fx = -1.0 + ((b % nf) as f64 + 0.5) * 2.0 / nf as f64;
            let fy = -1.0 + ((b / nf) as f64 + 0.5) * 2.0 / nf as f64;
            let r2 = (fx - lx).powi(2) + (fy - ly).powi(2) + 1.0;
            let cos = 1.0 / r2.sqrt();
            // L cos^4 * cos_lamp * cos_floor / r^2 dA_lamp dA_floor.
            want += 100.0 * cos.powi(4) * cos * cos / r2
                * (0.25 / (nl * nl) as f64)
                * (4.0 / (nf * nf) as f64);
        }
    }
    // Equal-flux photons, ~20k: 1 % sd is generous; 3 % for the -dp cells and quadrature.
    assert!((got / want - 1.0).abs() < 0.03, "{got} vs {want}");
    // An unpatterned lamp of the same radiance puts more light on the floor.
    let plain = std::fs::read_to_string(dir.path().join("lobe.rad"))
        .unwrap()
        .replace("lobe light lamp", "void light lamp");
    octree(dir.path(), "plain", &plain);
    mkpmap(
        dir.path(),
        &["-ds", "0.1", "-apd", "p.dpm", "20k", "plain.oct"],
    );
    let p: f64 = photons(&dir.path().join("p.dpm"))
        .iter()
        .map(|p| p.flux[0] as f64)
        .sum();
    assert!(p > 1.5 * got, "{p} vs {got}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_mkpmap_and_leaves_no_files() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let scene = "void light lamp\n0\n0\n3 100 100 100\n\
                 lamp polygon lampface\n0\n0\n12 -.25 -.25 1 -.25 .25 1 .25 .25 1 .25 -.25 1\n"
        .to_string()
        + FLOOR;
    octree(dir.path(), "big", &scene);
    let before: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    let child = std::process::Command::new(MKPMAP)
        .args(["-apd", "huge.dpm", "100m", "big.oct"])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is building (its spill directory appears), then interrupt.
    let start = Instant::now();
    while std::fs::read_dir(dir.path()).unwrap().count() == before.len()
        && start.elapsed() < Duration::from_secs(10)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", output_text(&out));
    assert!(
        output_text(&out).contains("interrupted"),
        "{}",
        output_text(&out)
    );
    let after: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(after.len(), before.len(), "left behind: {after:?}");
}

#[test]
fn no_progress_bar_when_stderr_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "sky", &(port_scene("")));
    let out = mkpmap(
        dir.path(),
        &["-t", "0.01", "-apd", "d.dpm", "2k", "sky.oct"],
    );
    let t = output_text(&out);
    assert!(t.contains(" emitted, "), "{t}");
    assert!(!t.contains('\r') && !t.contains("\x1b["), "{t:?}");
}

#[cfg(unix)]
#[test]
fn a_progress_bar_on_a_terminal() {
    // `script` gives mkpmap a pseudo-terminal for stderr; skip where it is missing.
    let Ok(probe) = std::process::Command::new("script")
        .arg("--version")
        .output()
    else {
        return;
    };
    if !probe.status.success() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    octree(dir.path(), "sky", &port_scene(""));
    let out = std::process::Command::new("script")
        .args([
            "-qc",
            &format!("{MKPMAP} -apd d.dpm 200k sky.oct"),
            "/dev/null",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let t = output_text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("\r[") && t.contains("% pass 1: "), "{t:?}");
    assert!(dir.path().join("d.dpm").exists());
}
