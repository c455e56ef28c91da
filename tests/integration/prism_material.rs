//! prism1 and prism2 through rtrace and mkpmap: a sun overhead through a horizontal pane at
//! z = 2 (x, y in [-1, 1]) over a grey floor at z = 0.
//!
//! The panes' functions send light arriving from above along (0.5, 0, -1) (prism1, and
//! prism2's first direction, coefficient 0.6) and (-0.5, 0, -1) (prism2's second, 0.3),
//! and anything going up straight up, so shadow rays and view rays reach the sun. The
//! virtual sun then lies along (-0.5, 0, 1) (resp. (0.5, 0, 1)), and by the geometry the
//! lit patch is the pane's shadow shifted by 1 in x: x in [0, 2] (resp. [-2, 0]), with
//! irradiance `coef E_sun cos`, cos = 1/sqrt(1.25), while the pane blocks the real sun
//! over x in [-1, 1] (RADIANCE blocks shadow rays aimed at other sources).
//!
//! Expected values: the closed forms above, and RADIANCE 6.0a's `rtrace -h -I -ab 0` on the
//! same scenes (run in this sandbox, December 2026; printed to 7 digits). Irradiances from
//! the distant sun hold to 1e-5 relative (our solid angle of the sun is RADIANCE's, and
//! the values are printed to 7 digits); the bulb seen through a prism holds to 1e-3, the
//! difference between our sampling of a sphere source and RADIANCE's. The peer suite's
//! prism scenes (reduced to what the peer copy has) are compared with RADIANCE's pictures
//! by region at the end.

use crate::common::{run_tool, scene_octree};

const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

const SUN: &str = "void light sunmat 0 0 3 1000 1000 1000\nsunmat source sun 0 0 4 0 0 1 0.5\n";
const FLOOR: &str = "void plastic floormat 0 0 5 .5 .5 .5 0 0\n\
                     floormat polygon floor 0 0 12 -5 -5 0 5 -5 0 5 5 0 -5 5 0\n";
const PANE: &str = "polygon window 0 0 12 -1 -1 2 1 -1 2 1 1 2 -1 1 2\n";

/// The function file: up-going rays go straight up, down-going ones along (+-0.5, 0, -1).
const CAL: &str = "coef1 = .6; dx1 = if(Dz, 0, .5); dy1 = 0; dz1 = if(Dz, 1, -1);\n\
                   coef2 = .3; dx2 = if(Dz, 0, -.5); dy2 = 0; dz2 = if(Dz, 1, -1);\n";

const PRISM1: &str = "void prism1 redir 5 coef1 dx1 dy1 dz1 redir.cal\n0\n0\n";
const PRISM2: &str = "void prism2 redir 9 coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 redir.cal\n0\n0\n";

/// The sun's irradiance on the floor: L 2 pi (1 - cos 0.25 deg).
fn sun_e() -> f64 {
    1000.0 * 2.0 * std::f64::consts::PI * (1.0 - 0.25f64.to_radians().cos())
}

/// rtrace of `rays` over `scene` with `opts`: the red values.
fn trace(scene: &str, opts: &[&str], rays: &str) -> Vec<f64> {
    let (dir, _) = scene_octree(scene);
    std::fs::write(dir.path().join("redir.cal"), CAL).unwrap();
    let out = crate::common::rtrace_scene(dir.path(), opts, rays);
    crate::common::numbers(&out).iter().map(|v| v[0]).collect()
}

/// Irradiance sensors on the floor facing up at these x (y = 0).
fn sensors(xs: &[f64]) -> String {
    xs.iter().map(|x| format!("{x} 0 0.001 0 0 1\n")).collect()
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-12),
        "{what}: got {got}, want {want} (rel tol {rel})"
    );
}

#[test]
fn prism1_moves_the_sun_patch_and_scales_it_by_coef() {
    let scene = format!("{SUN}{FLOOR}{PRISM1}redir {PANE}");
    let xs = [-1.5, -0.5, 0.5, 1.5, 3.0];
    let e = trace(&scene, &["-I", "-ab", "0"], &sensors(&xs));
    let sun = sun_e();
    let virt = 0.6 * sun / 1.25f64.sqrt();
    // x = -1.5: real sun only; -0.5: in the pane's shadow, outside the moved patch.
    close(e[0], sun, 1e-5, "x = -1.5 (real sun)");
    assert_eq!(e[1], 0.0, "x = -0.5: shadowed and not relayed");
    close(e[2], virt, 1e-5, "x = 0.5 (virtual only)");
    close(e[3], virt + sun, 1e-5, "x = 1.5 (virtual and real)");
    close(e[4], sun, 1e-5, "x = 3 (real sun)");
    // RADIANCE 6.0a on the same scene.
    close(e[2], 3.209816e-2, 1e-5, "x = 0.5 against RADIANCE");
    close(e[3], 9.190956e-2, 1e-5, "x = 1.5 against RADIANCE");
    // Without relays the pane only blocks.
    let e0 = trace(&scene, &["-I", "-ab", "0", "-dr", "0"], &sensors(&xs));
    assert_eq!(e0[2], 0.0, "-dr 0: no virtual sun");
    close(e0[3], sun, 1e-5, "-dr 0: real sun only at x = 1.5");
}

#[test]
fn prism2_splits_the_sun_into_two_patches() {
    let scene = format!("{SUN}{FLOOR}{PRISM2}redir {PANE}");
    let xs = [-1.5, -0.5, 0.5, 1.5, 3.0];
    let e = trace(&scene, &["-I", "-ab", "0"], &sensors(&xs));
    let sun = sun_e();
    let cos = 1.0 / 1.25f64.sqrt();
    // Patch of direction 1 over x in [0, 2], of direction 2 over x in [-2, 0].
    close(
        e[0],
        sun + 0.3 * sun * cos,
        1e-5,
        "x = -1.5 (real + second)",
    );
    close(e[1], 0.3 * sun * cos, 1e-5, "x = -0.5 (second only)");
    close(e[2], 0.6 * sun * cos, 1e-5, "x = 0.5 (first only)");
    close(e[3], sun + 0.6 * sun * cos, 1e-5, "x = 1.5 (real + first)");
    close(e[4], sun, 1e-5, "x = 3 (real sun)");
    // RADIANCE 6.0a on the same scene.
    close(e[0], 7.586048e-2, 1e-5, "x = -1.5 against RADIANCE");
    close(e[1], 1.604908e-2, 1e-5, "x = -0.5 against RADIANCE");
}

#[test]
fn view_rays_are_redirected_with_the_coefficients() {
    // Looking up through the pane: straight up onto the sun (radiance 1000) times coef;
    // prism2 sends both rays up, 0.6 + 0.3. Looking down through it from above: along
    // (0.5, 0, -1) onto the floor at x = 0.5, lit by the virtual sun only.
    let rays = "0 0 1 0 0 1\n0 0 1 0.1 0 1\n-0.5 0 3 0 0 -1\n";
    let v1 = trace(
        &format!("{SUN}{FLOOR}{PRISM1}redir {PANE}"),
        &["-ab", "0"],
        rays,
    );
    close(v1[0], 600.0, 1e-6, "prism1 up");
    close(v1[1], 600.0, 1e-6, "prism1 up, slanted");
    let floor = 0.6 * 0.5 / std::f64::consts::PI * 0.6 * sun_e() / 1.25f64.sqrt();
    close(v1[2], floor, 1e-5, "prism1 down onto the floor");
    close(v1[2], 3.065149e-3, 1e-5, "prism1 down against RADIANCE");
    let v2 = trace(
        &format!("{SUN}{FLOOR}{PRISM2}redir {PANE}"),
        &["-ab", "0"],
        rays,
    );
    close(v2[0], 900.0, 1e-6, "prism2 up");
}

#[test]
fn a_bulb_relayed_toward_its_own_direction() {
    // A bulb above the pane; the function sends shadow rays toward the relayed source
    // (DxA DyA DzA), so every floor point under the pane's beam sees it at coef 0.6.
    let scene = format!(
        "void light bulbmat 0 0 3 50 50 50\nbulbmat sphere bulb 0 0 4 0.3 0 3.5 0.05\n{FLOOR}\
         void prism1 redir 5 .6 if(Dz,DxA,.5) if(Dz,DyA,0) if(Dz,DzA,-1) .\n0\n0\nredir {PANE}"
    );
    let pts = "-0.5 0 0.001 0 0 1\n0.5 0 0.001 0 0 1\n1.5 0 0.001 0 0 1\n0.3 0.2 0.001 0 0 1\n";
    let e = trace(&scene, &["-I", "-ab", "0"], pts);
    // RADIANCE 6.0a on the same scene.
    let radiance = [1.909989e-2, 1.607302e-2, 1.145230e-2, 1.683545e-2];
    for (k, (got, want)) in e.iter().zip(radiance).enumerate() {
        close(*got, want, 1e-3, &format!("point {k} against RADIANCE"));
    }
}

#[test]
fn a_prism_sending_light_back_to_the_sources_side() {
    // The pane sends light arriving from above back up along (0.5, 0, 1), coefficient 0.7,
    // and shadow rays toward the relayed source (DxA DyA DzA): RADIANCE's projection then
    // mirrors the image through the plane. A tilted sun and a bulb above the pane light
    // downward-facing sensors above it; x = 2 lies on the bulb image's beam edge, so 1.95
    // and 2.05 straddle it.
    let scene = "void light sunmat 0 0 3 1000 1000 1000\nsunmat source sun 0 0 4 0.2 0 1 0.5\n\
        void light bulbmat 0 0 3 50 50 50\nbulbmat sphere bulb 0 0 4 -0.3 0 3 0.05\n\
        void prism1 refl 5 .7 if(DxA*DxA+DyA*DyA+DzA*DzA-.5,DxA,.5) \
        if(DxA*DxA+DyA*DyA+DzA*DzA-.5,DyA,0) if(DxA*DxA+DyA*DyA+DzA*DzA-.5,DzA,1) .\n0\n0\n\
        refl polygon window 0 0 12 -1 -1 2 1 -1 2 1 1 2 -1 1 2\n";
    let pts = "-1 0 4 0 0 -1\n0 0 4 0 0 -1\n1 0 3.5 0 0 -1\n1.5 0 4 0 0 -1\n\
               1.95 0 4 0 0 -1\n2.05 0 4 0 0 -1\n";
    let e = trace(scene, &["-I", "-ab", "0"], pts);
    // RADIANCE 6.0a on the same scene (the bulb's sampling differs: within 1e-3).
    let radiance = [
        2.752396e-1,
        4.119039e-1,
        1.141290e-1,
        7.105760e-2,
        4.859935e-2,
        2.357303e-2,
    ];
    for (k, (got, want)) in e.iter().zip(radiance).enumerate() {
        close(*got, want, 1e-3, &format!("point {k} against RADIANCE"));
    }
}

#[test]
fn mkpmap_refuses_prisms_as_radiance_cannot_trace_photons_through_them() {
    let scene = format!("{SUN}{FLOOR}{PRISM1}redir {PANE}");
    let (dir, _) = scene_octree(&scene);
    std::fs::write(dir.path().join("redir.cal"), CAL).unwrap();
    let out = run_tool(MKPMAP, &["-apg", "g.gpm", "1000", "scene.oct"], dir.path());
    assert!(!out.status.success(), "mkpmap accepted a prism1");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("prism1 \"redir\"") && err.contains("not supported by the photon map"),
        "{err}"
    );
    assert!(!dir.path().join("g.gpm").exists(), "a map was written");
}

/// RADIANCE 6.0a's `rpict` of the peer suite's prism scenes reduced to what the peer copy
/// has (no vase, the sky's picture pattern left out), 32x32 at `-ab 0 -pj 0`: mean
/// brightness of the whole picture and of its quadrants (top left, top right, bottom
/// left, bottom right), at `-dr 1` and `-dr 0`.
const PEER_RADIANCE: [(&str, &str, [f64; 5]); 4] = [
    (
        "prism1",
        "1",
        [0.0615271, 0.076924, 0.0742597, 0.0369734, 0.0579511],
    ),
    (
        "prism1",
        "0",
        [0.0555621, 0.076924, 0.0742597, 0.0369734, 0.0340914],
    ),
    (
        "prism2",
        "1",
        [0.324567, 0.111706, 0.255127, 0.0369734, 0.894463],
    ),
    (
        "prism2",
        "0",
        [0.26469, 0.076924, 0.0742597, 0.0369734, 0.870603],
    ),
];

/// The peer prism scenes against RADIANCE's figures above, within 0.5 % (we measured at
/// most 0.06 %: the two programs sample the sources' partitions at different points). The
/// virtual sources carry the difference between the `-dr 1` and `-dr 0` rows (the bottom
/// right quadrant of prism1, the top of prism2). Skipped without the peer suite.
#[test]
fn peer_prism_scenes_match_radiance_without_the_vase() {
    use radphoton::picture::Picture;
    let Some(peer) = crate::common::peer_dir() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // The sky without its missing picture pattern (what our tools do with a missing
    // pattern file, where RADIANCE stops).
    let sky = std::fs::read_to_string(peer.join("sunset_sky.rad")).unwrap();
    let mut plain = String::new();
    let mut skipping = false;
    for line in sky.lines() {
        if line.starts_with("void colorpict sunset_pat") {
            skipping = true;
        } else if skipping && line.trim().is_empty() {
            skipping = false;
            continue;
        }
        if !skipping {
            plain.push_str(&line.replace("sunset_pat glow sky_glow", "void glow sky_glow"));
            plain.push('\n');
        }
    }
    let sky_path = dir.path().join("sky_plain.rad");
    std::fs::write(&sky_path, plain).unwrap();
    // The scene's `!genprism | xform` lines run our generators.
    let bin = std::path::Path::new(env!("CARGO_BIN_EXE_oconv"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let run = |exe: &str, args: &[&str]| {
        let out = std::process::Command::new(exe)
            .args(args)
            .current_dir(&peer)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{exe}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    let view = [
        "-vts",
        "-vp",
        "-4.25514",
        "3.89431",
        "1.97742",
        "-vd",
        "-0.700687",
        "-1.28443",
        "-0.21925",
        "-vh",
        "140",
        "-vv",
        "140",
    ];
    let opts = [
        "-dp", "512", "-ds", ".3", "-dt", ".1", "-dc", ".5", "-lr", "8", "-lw", "1e-4", "-u+",
        "-st", ".02", "-ss", "32", "-ps", "1", "-pj", "0", "-pt", ".08", "-ms", "0.13", "-av",
        "0.12", "0.12", "0.12", "-ab", "0", "-x", "32", "-y", "32",
    ];
    for (scene, dr, want) in PEER_RADIANCE {
        let files = [
            "basic.mat",
            "gold.mat",
            "diorama_walls.rad",
            "rect_opening.rad",
            "front_cap.rad",
            sky_path.to_str().unwrap(),
            &format!("{scene}.rad"),
        ];
        let oct = dir.path().join(format!("{scene}.oct"));
        std::fs::write(&oct, run(env!("CARGO_BIN_EXE_oconv"), &files)).unwrap();
        let mut args: Vec<&str> = view.to_vec();
        args.extend_from_slice(&opts);
        args.extend_from_slice(&["-dr", dr, oct.to_str().unwrap()]);
        let pic_path = dir.path().join("p.hdr");
        std::fs::write(&pic_path, run(env!("CARGO_BIN_EXE_rpict"), &args)).unwrap();
        let pic = Picture::read(&pic_path).unwrap();
        let (w, h) = (pic.width, pic.height);
        assert_eq!((w, h), (32, 32));
        let mut sums = [0.0; 5];
        for y in 0..h {
            for x in 0..w {
                let [r, g, b] = pic.pixel(x, y).map(f64::from);
                // RADIANCE's brightness (pvalue -b).
                let b = 0.265_074_126 * r + 0.670_114_631 * g + 0.064_811_243 * b;
                let q = 1 + usize::from(x >= w / 2) + 2 * usize::from(y >= h / 2);
                sums[0] += b / (w * h) as f64;
                sums[q] += b / (w * h / 4) as f64;
            }
        }
        for (k, (got, want)) in sums.iter().zip(want).enumerate() {
            close(*got, want, 5e-3, &format!("{scene} -dr {dr} region {k}"));
        }
    }
}
