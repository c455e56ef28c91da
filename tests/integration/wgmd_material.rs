//! WGMDfunc through rtrace (-ab 0, a distant sun, no sky: sampled rough rays see nothing,
//! so every value is deterministic).
//!
//! * Equivalence: a WGMDfunc with constant coefficients is plastic2 (rs = spec, front and
//!   back diffuse = colour (1 - spec)) and trans2 (grey colour 1: rs = spec, ts = t tspec,
//!   diffuse reflection 1 - t - spec, diffuse transmission t - ts, t = trans (1 - spec));
//!   RADIANCE's m_wgmdf and m_aniso compute the same numbers for these (its rtrace printed
//!   identical values), so ours must agree with our own plastic2/trans2 to the printed
//!   precision (1e-6 relative).
//! * Hand values from RADIANCE 6.0a's rtrace on the same scenes and rays (pyradiance 1.3.1
//!   binaries, `rtrace -h -ab 0 -ov`, Dec 14 2026), held to 1e-5 relative: both compute
//!   the same closed forms in double precision (ours matched every printed digit but the
//!   last), so the tolerance only covers the 7 printed digits and summation order.
//! * mkpmap refuses it (RADIANCE 6's mkpmap stops with "unexpected object call").

use crate::common::{run_tool, run_tool_with_input, scene_octree};

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

const SUN: &str = "void light sun 0 0 3 1e4 1e4 1e4\nsun source s 0 0 4 0 .6 .8 .5\n";
const FLOOR: &str = "m polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n";

/// Rays: four from above (the sun's mirror direction, two near it, straight down), three
/// from below (toward the sun, near it, straight up).
const RAYS: &str = "0 -1.5 1 0 0.6 -0.8\n0 -1.2 1 0.05 0.6 -0.8\n0.3 -1.5 1 0.1 0.55 -0.8\n\
                    0.5 0.5 1 0 0 -1\n0 -1.5 -1 0 0.6 0.8\n0.2 -1 -1 0.05 0.62 0.8\n\
                    0.7 -0.2 -1 0 0 1\n";

fn trace(materials: &str, rays: &str) -> Vec<[f64; 3]> {
    let (dir, _) = scene_octree(&format!("{SUN}{materials}"));
    let args = ["-h", "-ab", "0", "-ov", "scene.oct"];
    let out = run_tool_with_input(RTRACE, &args, rays.as_bytes(), dir.path());
    assert!(
        out.status.success(),
        "rtrace: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    crate::common::rgb_values(&out)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-12
}

fn assert_values(got: &[[f64; 3]], want: &[[f64; 3]], rel: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for c in 0..3 {
            assert!(
                close(g[c], w[c], rel),
                "{what}: ray {i} channel {c}: {} vs {} (all: {got:?})",
                g[c],
                w[c]
            );
        }
    }
}

/// See the module docs.
const RADIANCE_TOL: f64 = 1e-5;

fn grey(v: &[f64]) -> Vec<[f64; 3]> {
    v.iter().map(|&x| [x, x, x]).collect()
}

const WGMD_PLASTIC2: &str = "void WGMDfunc m\n13 void .05 .1 .1  void 0 0 0  void  0 1 0 .\n0\n\
                             9 .475 .475 .475 .475 .475 .475 0 0 0\n";
const PLASTIC2: &str = "void plastic2 m\n4 0 1 0 .\n0\n6 .5 .5 .5 .05 .1 .1\n";
const WGMD_TRANS2: &str =
    "void WGMDfunc m\n13 void .04 .15 .05  void .288 .15 .05  void  1 0 0 .\n\
                           0\n9 .48 .48 .48 .48 .48 .48 .192 .192 .192\n";
const TRANS2: &str = "void trans2 m\n4 1 0 0 .\n0\n8 1 1 1 .04 .15 .05 .5 .6\n";

#[test]
fn constant_coefficients_reproduce_plastic2_and_trans2() {
    let w = trace(&format!("{WGMD_PLASTIC2}{FLOOR}"), RAYS);
    let p = trace(&format!("{PLASTIC2}{FLOOR}"), RAYS);
    assert_values(&w, &p, 1e-6, "WGMDfunc vs plastic2");
    // RADIANCE: the highlight, its flanks, the diffuse floor; nothing from below.
    let radiance = grey(&[
        3.696825e-01,
        3.426583e-01,
        2.580695e-01,
        7.235044e-02,
        0.0,
        0.0,
        0.0,
    ]);
    assert_values(
        &w,
        &radiance,
        RADIANCE_TOL,
        "WGMDfunc as plastic2 vs RADIANCE",
    );
    let w = trace(&format!("{WGMD_TRANS2}{FLOOR}"), RAYS);
    let t = trace(&format!("{TRANS2}{FLOOR}"), RAYS);
    assert_values(&w, &t, 1e-6, "WGMDfunc vs trans2");
    let radiance = grey(&[
        3.900822e-01,
        3.772871e-01,
        2.855764e-01,
        7.310806e-02,
        7.309290e+00,
        6.207762e+00,
        2.924323e-02,
    ]);
    assert_values(
        &w,
        &radiance,
        RADIANCE_TOL,
        "WGMDfunc as trans2 vs RADIANCE",
    );
}

/// A pure mirror (with the Fresnel estimate), a pure transmission through a position
/// pattern, the main modifier on diffuse reflection (a brightfunc halving y < 0) and
/// `inherit` on diffuse transmission.
#[test]
fn component_modifiers_mirror_and_fresnel_match_radiance() {
    let scene = "void colorfunc stripes\n4 if(frac(Px)-.5,.9,.3) .5 .2 .\n0\n0\n\
                 void brightfunc half\n2 if(Py,1,.5) .\n0\n0\n\
                 half WGMDfunc m\n13 void .1 0 0  stripes .3 0 0  inherit  0 1 0 .\n0\n\
                 9 .2 .3 .4 .1 .1 .1 .15 .15 .15\n";
    let got = trace(&format!("{scene}{FLOOR}"), RAYS);
    let radiance = [
        [1.065261e+03, 1.065269e+03, 1.065276e+03],
        [1.500999e-02, 2.251499e-02, 3.001998e-02],
        [1.502609e-02, 2.253913e-02, 3.005218e-02],
        [3.021514e-02, 4.532271e-02, 6.043028e-02],
        [8.934866e+02, 1.489137e+03, 5.956615e+02],
        [1.125141e-02, 1.125141e-02, 1.125141e-02],
        [1.133068e-02, 1.133068e-02, 1.133068e-02],
    ];
    assert_values(
        &got,
        &radiance,
        RADIANCE_TOL,
        "patterned WGMDfunc vs RADIANCE",
    );
}

/// Roughness and orientation from expressions (`A1`, the ray direction); a tinted
/// reflection through its own colorfunc.
#[test]
fn expression_roughness_and_orientation_match_radiance() {
    let scene = "void colorfunc tint\n4 .9 .6 .3 .\n0\n0\n\
                 void WGMDfunc m\n13 tint .08*A1 .2*A1 .05*A1  void 0 0 0  void  Dy Dx 0 .\n0\n\
                 10 .3 .3 .3 .1 .1 .1 0 0 0 1\n";
    let got = trace(&format!("{scene}{FLOOR}"), RAYS);
    let radiance = [
        [1.457784e+00, 9.870868e-01, 5.163897e-01],
        [1.084948e+00, 7.385293e-01, 3.921110e-01],
        [4.983033e-02, 4.845107e-02, 4.707180e-02],
        [4.569254e-02, 4.569254e-02, 4.569254e-02],
        [0.0; 3],
        [0.0; 3],
        [0.0; 3],
    ];
    assert_values(
        &got,
        &radiance,
        RADIANCE_TOL,
        "expression WGMDfunc vs RADIANCE",
    );
}

/// Shadow rays pass a pure transmission tinted by its pattern where they cross it (a
/// patterned pane over a plastic floor), and stop at an opaque WGMDfunc.
#[test]
fn shadows_through_a_patterned_pure_transmission() {
    let scene = "void colorfunc stripes\n4 if(frac(Px)-.5,.9,.3) .5 .2 .\n0\n0\n\
                 void WGMDfunc pane\n13 void 0 0 0  stripes .4 0 0  void  0 0 1 .\n0\n\
                 9 0 0 0 0 0 0 0 0 0\n\
                 void WGMDfunc block\n13 void 0 0 0  void 0 0 0  void  0 0 1 .\n0\n\
                 9 0 0 0 0 0 0 0 0 0\n\
                 void plastic grey 0 0 5 .5 .5 .5 0 0\n\
                 pane polygon p 0 0 12 -10 -10 1 10 -10 1 10 10 1 -10 10 1\n\
                 block polygon q 0 0 12 -10 -10 3 -9 -10 3 -9 -5 3 -10 -5 3\n\
                 grey polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n";
    let rays = "0.2 0 0.5 0 0 -1\n0.9 0 0.5 0 0 -1\n0.9 0 2 0 0 -1\n-9.5 -9.5 2.5 0 0 -1\n";
    let got = trace(scene, rays);
    let radiance = [
        [9.138508e-03, 1.523085e-02, 6.092339e-03],
        [2.741552e-02, 1.523085e-02, 6.092339e-03],
        [9.869588e-03, 3.046169e-03, 4.873872e-04],
    ];
    assert_values(
        &got[..3],
        &radiance,
        RADIANCE_TOL,
        "shadows through WGMDfunc vs RADIANCE",
    );
    // Under the opaque block (its shadow on the pane, which has no diffuse part, and on
    // the floor below): black.
    assert_eq!(got[3], [0.0; 3], "{got:?}");
}

#[test]
fn mkpmap_refuses_wgmdfunc() {
    let (dir, _) = scene_octree(&format!("{SUN}{WGMD_PLASTIC2}{FLOOR}"));
    let out = run_tool(MKPMAP, &["-apg", "g.pm", "1000", "scene.oct"], dir.path());
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("WGMDfunc \"m\"") && err.contains("not supported by the photon map"),
        "{err}"
    );
}

/// RADIANCE 6's BSDF frame end to end: a plasfunc whose function is the W-G-M-D
/// anisotropic lobe written in the frame (`h = I + L` in local coordinates, roughness
/// `ax` along the frame's x axis, which is the up vector projected on the surface) must
/// reproduce plastic2 with the same orientation and roughnesses: m_aniso's `u` is that
/// same projection. On a sphere (no flat-surface widening) the two compute the same
/// closed form, so they agree to the printed precision (1e-6 relative); RADIANCE 6.0a's
/// rtrace gave the same digits for the plasfunc (with its rayinit.cal's frame).
#[test]
fn bsdf_frame_plasfunc_reproduces_plastic2() {
    let cal = "ax = arg(AC-4); ay = arg(AC-3);\n\
               lobe(hx,hy,hz) = exp(-(hx*hx/(ax*ax) + hy*hy/(ay*ay))/(hz*hz)) *\n\
                   (hx*hx + hy*hy + hz*hz) / (PI*ax*ay*hz*hz*hz*hz);\n\
               wgmd(lx,ly,lz,om) = lobe(Idx + Ldx(lx,ly,lz), Idy + Ldy(lx,ly,lz),\n\
                   Idz + Ldz(lx,ly,lz));\n";
    let sphere = "m sphere ball 0 0 4 0 0 0 1\n";
    let plasfunc = "void plasfunc m\n2 wgmd frame.cal\n0\n9 .7 .2 .8 .08 .2 .08 1 0 .3\n";
    let plastic2 = "void plastic2 m\n4 1 0 .3 .\n0\n6 .7 .2 .8 .08 .2 .08\n";
    // Rays along +y at the sun's highlight (normal (0 -.447 .894)) and around it, and
    // one onto the top.
    let rays = "0 -3.447 0.894 0 1 0\n0.1 -3.447 0.894 0 1 0\n0 -3.447 0.8 0 1 0\n\
                -0.25 -3.447 0.95 0 1 0\n0 0 3 0 0 -1\n";
    let run = |materials: &str| {
        let (dir, _) = scene_octree(&format!("{SUN}{materials}{sphere}"));
        std::fs::write(dir.path().join("frame.cal"), cal).unwrap();
        let args = ["-h", "-ab", "0", "-ov", "scene.oct"];
        let out = run_tool_with_input(RTRACE, &args, rays.as_bytes(), dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success() && err.is_empty(), "rtrace: {err}");
        crate::common::rgb_values(&out)
    };
    let f = run(plasfunc);
    let p = run(plastic2);
    assert_values(&f, &p, 1e-6, "plasfunc in the BSDF frame vs plastic2");
    // RADIANCE 6.0a's rtrace on the same plasfunc (its own rayinit.cal's frame).
    let radiance = [
        [5.857819e-01, 5.466909e-01, 5.936002e-01],
        [4.810157e-01, 4.413309e-01, 4.889527e-01],
        [3.665736e-02, 1.213569e-02, 4.156169e-02],
        [7.941977e-02, 2.269151e-02, 9.076542e-02],
        [9.808665e-02, 2.802476e-02, 1.120990e-01],
    ];
    assert_values(
        &f,
        &radiance,
        RADIANCE_TOL,
        "plasfunc in the BSDF frame vs RADIANCE",
    );
    // The highlight is seen: its white light lifts green over the diffuse colour's
    // green-to-red ratio (.2 / .7) on the first ray.
    assert!(f[0][1] / f[0][0] > 1.2 * (0.2 / 0.7), "{f:?}");
}
