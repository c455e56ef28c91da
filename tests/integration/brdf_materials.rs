//! The programmable materials (plasfunc, metfunc, transfunc, plasdata, BRTDfunc) through
//! rtrace: a constant function reproduces the plain material of the same reflectance, and
//! directional functions give the hand-computed value. mkpmap refuses them.
//!
//! Hand values: a distant sun of radiance L and solid angle w at direction (0, .6, .8)
//! gives a horizontal surface the irradiance E = L w .8; the plain plastic's render of
//! colour c is E c / pi, from which E is taken, so the checks do not depend on how the
//! direct calculation measures the sun's solid angle. Deterministic cases (-ab 0) are held
//! to 1e-6 relative (rounding in the printed values); ambient cases (-ab 1, 256 rays) to 4%,
//! a few standard errors of the hemisphere estimate over a uniform sky.

use crate::common::{run_tool, run_tool_with_input, scene_octree};
use std::f64::consts::PI;
use std::path::Path;

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

/// The sun (and a dim uniform sky when `sky`), plus `floor` (materials and a polygon
/// called `floor` at z = 0 using material `m`).
fn scene(materials: &str, sky: bool) -> String {
    let sky = if sky {
        "void glow skyglow 0 0 4 .5 .5 .5 0\nskyglow source sky 0 0 4 0 0 1 180\n"
    } else {
        ""
    };
    format!(
        "void light sun 0 0 3 1e4 1e4 1e4\nsun source s 0 0 4 0 .6 .8 .5\n{sky}{materials}\n\
         m polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n"
    )
}

const CAL: &str = "refl(lx, ly, lz, om) = lz * lz;\n\
                   xdir(lx, ly, lz, om) = lx;\n\
                   lzf(lx, ly, lz, om) = lz;\n\
                   flat(lx, ly, lz, om) = 1 / PI;\n\
                   fromdata(v, lx, ly, lz, om) = v;\n\
                   coord(lx, ly, lz, om) = lz;\n";

/// A data file over one coordinate (0 .. 1, 3 points): value 2 coordinate.
const DATA: &str = "1\n0 1 3\n0 1 2\n";

/// rtrace of `rays` (one per line) over `scene`, with `opts`; the values.
fn trace(scene: &str, opts: &[&str], rays: &str) -> Vec<[f64; 3]> {
    let (dir, _) = scene_octree(scene);
    std::fs::write(dir.path().join("brdf.cal"), CAL).unwrap();
    std::fs::write(dir.path().join("lin.dat"), DATA).unwrap();
    let out = crate::common::rtrace_scene(dir.path(), opts, rays);
    crate::common::rgb_values(&out)
}

/// Looking straight down at the floor.
const DOWN: &str = "0 0 1 0 0 -1\n";
const DIRECT: [&str; 6] = ["-ab", "0", "-av", "0", "0", "0"];
const AMBIENT: [&str; 12] = [
    "-ab", "1", "-aa", "0", "-ad", "256", "-as", "0", "-av", "0", "0", "0",
];

fn down(materials: &str, opts: &[&str], sky: bool) -> [f64; 3] {
    trace(&scene(materials, sky), opts, DOWN)[0]
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-9),
        "{what}: got {got}, want {want} (rel tol {rel})"
    );
}

/// E, from a plain plastic of grey colour .5 (no sky).
fn sun_irradiance() -> f64 {
    down("void plastic m 0 0 5 .5 .5 .5 0 0", &DIRECT, false)[0] * PI / 0.5
}

#[test]
fn constant_functions_reproduce_plastic_and_trans() {
    let plastic = "void plastic m 0 0 5 .5 .5 .5 0 0";
    // Function 1/pi times spec .3 plus diffuse .5 (1 - .3): c / pi with c = .5 directly;
    // the ambient sees the whole .5 as diffuse.
    let plasfunc = "void plasfunc m 2 .5/PI . 0 4 .5 .5 .5 .3";
    for opts in [&DIRECT[..], &AMBIENT[..]] {
        let want = down(plastic, opts, true);
        let got = down(plasfunc, opts, true);
        let tol = if opts == DIRECT { 1e-6 } else { 0.04 };
        close(got[1], want[1], tol, &format!("plasfunc {opts:?}"));
    }
    // BRTDfunc with diffuse reflectance .5 both sides and nothing else.
    let brtd = "void BRTDfunc m 10 0 0 0 0 0 0 0 0 0 . 0 9 .5 .5 .5 .5 .5 .5 0 0 0";
    for opts in [&DIRECT[..], &AMBIENT[..]] {
        let want = down(plastic, opts, true);
        let got = down(brtd, opts, true);
        let tol = if opts == DIRECT { 1e-6 } else { 0.04 };
        close(got[1], want[1], tol, &format!("BRTDfunc {opts:?}"));
    }
    // transfunc with a 1/pi function and trans of all-diffuse transmission; the sun from
    // below, seen through the floor.
    let below = |m: &str| {
        format!(
            "void light sun 0 0 3 1e4 1e4 1e4\nsun source s 0 0 4 0 -.6 -.8 .5\n{m}\n\
             m polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n"
        )
    };
    let trans = trace(
        &below("void trans m 0 0 7 .5 .5 .5 0 0 .6 0"),
        &DIRECT,
        DOWN,
    )[0];
    let tfunc = trace(
        &below("void transfunc m 2 flat brdf.cal 0 6 .5 .5 .5 0 .6 .5"),
        &DIRECT,
        DOWN,
    )[0];
    assert!(trans[0] > 0.0);
    close(tfunc[0], trans[0], 1e-6, "transfunc from behind");
}

#[test]
fn directional_functions_give_the_hand_computed_values() {
    let e = sun_irradiance();
    let lz = 0.8;
    // metfunc: diffuse c (1 - s) / pi plus f c s with f = lz^2, coloured by the material.
    let c = [0.8, 0.4, 0.2];
    let s = 0.5;
    let got = down(
        "void metfunc m 2 refl brdf.cal 0 4 .8 .4 .2 .5",
        &DIRECT,
        false,
    );
    for k in 0..3 {
        let want = e * (c[k] * (1.0 - s) / PI + lz * lz * c[k] * s);
        close(got[k], want, 1e-5, &format!("metfunc channel {k}"));
    }
    // plasfunc: f stays white.
    let got = down(
        "void plasfunc m 2 refl brdf.cal 0 4 .8 .4 .2 .5",
        &DIRECT,
        false,
    );
    for k in 0..3 {
        let want = e * (c[k] * (1.0 - s) / PI + lz * lz * s);
        close(got[k], want, 1e-5, &format!("plasfunc channel {k}"));
    }
    // The transform turns the light's direction: with -rz 90, world (0, .6, .8) is
    // (.6, 0, .8) in function coordinates, so f = lx is .6 (0 without it).
    let spec_only = |strings: &str| {
        down(
            &format!("void plasfunc m {strings} 0 4 0 0 0 .5"),
            &DIRECT,
            false,
        )[0]
    };
    close(
        spec_only("4 xdir brdf.cal -rz 90"),
        e * 0.6 * 0.5,
        1e-5,
        "rotated function",
    );
    assert_eq!(spec_only("2 xdir brdf.cal"), 0.0);
    // plasdata: the value of lin.dat (2 x) at x = lz passed through fromdata.
    let got = down(
        "void plasdata m 4 fromdata lin.dat brdf.cal coord 0 4 0 0 0 .5",
        &DIRECT,
        false,
    )[0];
    close(got, e * 2.0 * lz * 0.5, 1e-5, "plasdata");
    // BRTDfunc: red and blue from one function (blue reuses red's value), green "0"; the
    // directional part is neither coloured nor scaled by a specularity.
    let got = down(
        "void BRTDfunc m 10 0 0 0 0 0 0 lzf 0 lzf brdf.cal 0 9 0 0 0 0 0 0 0 0 0",
        &DIRECT,
        false,
    );
    close(got[0], e * lz, 1e-5, "BRTDfunc red");
    assert_eq!(got[1], 0.0, "BRTDfunc green is 0");
    close(got[2], e * lz, 1e-5, "BRTDfunc blue");
}

#[test]
fn brtdfunc_mirror_and_transmission_coefficients() {
    // A mirror coefficient of .3 shows .3 of the sky (radiance .5) at any angle.
    let got = trace(
        &scene(
            "void BRTDfunc m 10 .3 .3 .3 0 0 0 0 0 0 . 0 9 0 0 0 0 0 0 0 0 0",
            true,
        ),
        &DIRECT,
        "0 -1 1 0 .7071 -.7071\n",
    )[0];
    close(got[1], 0.3 * 0.5, 1e-6, "mirror coefficient");
    // A panel transmitting .4 (an expression using a ray variable) scales the sunlight
    // a sensor under it receives by .4: shadow rays pass with the coefficient.
    let panel = "void BRTDfunc pane 10 0 0 0 .4*if(Rdot,1,1) .4 .4 0 0 0 . 0 9 0 0 0 0 0 0 0 0 0\n\
                 pane polygon panel 0 0 12 -5 -5 .5 5 -5 .5 5 5 .5 -5 5 .5\n\
                 void plastic m 0 0 5 .5 .5 .5 0 0";
    let open = trace(
        &scene("void plastic m 0 0 5 .5 .5 .5 0 0", false),
        &["-I", "-ab", "0"],
        "0 0 .01 0 0 1\n",
    )[0];
    let shaded = trace(&scene(panel, false), &["-I", "-ab", "0"], "0 0 .01 0 0 1\n")[0];
    assert!(open[0] > 0.0);
    close(
        shaded[0],
        0.4 * open[0],
        1e-6,
        "shadow ray through BRTDfunc",
    );
}

#[test]
fn mkpmap_refuses_programmable_materials() {
    let (dir, _) = scene_octree(&scene("void plasfunc m 2 .3 . 0 4 .5 .5 .5 .3", false));
    let out = run(dir.path(), &["-apg", "g.gpm", "1k", "scene.oct"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("plasfunc") && err.contains("not supported"),
        "{err}"
    );
}

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    run_tool(MKPMAP, args, dir)
}

#[test]
fn unresolved_names_leave_the_surface_out_and_missing_files_are_errors() {
    // A function the file uses but nobody defines: the surface is left out with a
    // warning, so the sun shows straight through where the floor was.
    let cal = "bsdf(lx, ly, lz, om) = Qdx(lx, ly, lz);\n";
    let (dir, _) = scene_octree(&scene(
        "void plasfunc m 2 bsdf frame.cal 0 4 .5 .5 .5 .1",
        false,
    ));
    std::fs::write(dir.path().join("frame.cal"), cal).unwrap();
    let out = run_tool_with_input(RTRACE, &["-h", "scene.oct"], DOWN.as_bytes(), dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not yet supported") && err.contains("Qdx"),
        "{err}"
    );
    // A function file that does not exist leaves the surface out too, naming the file
    // (RADIANCE stops; the peer suite's copy lacks some files). One that does not parse
    // stops the program.
    let (dir, _) = scene_octree(&scene(
        "void plasfunc m 2 refl nosuch.cal 0 4 .5 .5 .5 .1",
        false,
    ));
    let out = run_tool_with_input(RTRACE, &["-h", "scene.oct"], DOWN.as_bytes(), dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && err.contains("nosuch.cal"), "{err}");
    let (dir, _) = scene_octree(&scene(
        "void plasfunc m 2 refl bad.cal 0 4 .5 .5 .5 .1",
        false,
    ));
    std::fs::write(dir.path().join("bad.cal"), "refl(a, b = ;\n").unwrap();
    let out = run_tool_with_input(RTRACE, &["-h", "scene.oct"], DOWN.as_bytes(), dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.cal"), "{err}");
}
