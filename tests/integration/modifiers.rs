//! Patterns, textures and mixtures rendered by rtrace on small scenes, against values worked
//! out by hand, and patterned reflectance seen by the photon tracer.
//!
//! Most scenes have no light source and are shaded with `-ab 0 -av 1 1 1`: a plastic
//! without specularity then returns its (patterned) colour exactly (RADIANCE's ambient
//! value times the diffuse reflectance), so the expected values are exact up to the
//! 7 significant digits rtrace prints. Scenes with light use a distant source straight
//! overhead and compare ratios, so the source's solid angle cancels.

use crate::common::run_tool;
use radphoton::picture::Picture;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const OCONV: &str = env!("CARGO_BIN_EXE_oconv");

/// rtrace prints 7 significant digits.
const PRINTED: f64 = 1e-6;

/// A floor polygon at height `z` under modifier `m`.
fn floor(m: &str, name: &str, z: f64) -> String {
    format!("{m} polygon {name} 0 0 12 -10 -10 {z} 10 -10 {z} 10 10 {z} -10 10 {z}\n")
}

/// Builds `scene` (with `files` beside it) and traces `rays` with `args`; one row of numbers
/// per ray.
fn trace(scene: &str, files: &[(&str, &[u8])], args: &[&str], rays: &[[f64; 6]]) -> Vec<Vec<f64>> {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.rad"), scene).unwrap();
    for (name, bytes) in files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    let out = run_tool(OCONV, &["scene.rad"], d);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(d.join("scene.oct"), &out.stdout).unwrap();
    let mut all: Vec<&str> = vec!["-h"];
    all.extend_from_slice(args);
    all.push("scene.oct");
    rtrace_in(d, &all, rays)
}

fn rtrace_in(d: &Path, args: &[&str], rays: &[[f64; 6]]) -> Vec<Vec<f64>> {
    let mut child = Command::new(RTRACE)
        .args(args)
        .current_dir(d)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let input: String = rays
        .iter()
        .map(|r| format!("{} {} {} {} {} {}\n", r[0], r[1], r[2], r[3], r[4], r[5]))
        .collect();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(input.as_bytes()).unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rtrace failed: {err}");
    crate::common::numbers(&out)
}

/// A ray straight down onto the floor at (x, y).
fn down(x: f64, y: f64) -> [f64; 6] {
    [x, y, 1.0, 0.0, 0.0, -1.0]
}

/// Ambient-only shading: the patterned colour of a specular-free plastic.
const AMBIENT: &[&str] = &["-ab", "0", "-av", "1", "1", "1", "-ov"];

fn assert_rgb(got: &[f64], want: [f64; 3], tol: f64, what: &str) {
    for c in 0..3 {
        assert!(
            (got[c] - want[c]).abs() <= tol * want[c].abs().max(1.0),
            "{what}: channel {c}: got {got:?}, expected {want:?}"
        );
    }
}

#[test]
fn colorfunc_checker_and_its_transform() {
    // x in (0, 1): sin(pi x) > 0, red 1; x in (1, 2): red 0.2. The `-s 2` copy doubles the
    // pattern's size, so x = 1.5 is function coordinate 0.75 there.
    let scene = format!(
        "void colorfunc check 4 if(sin(PI*Px),1,.2) .5 .25 . 0 0\n\
         check plastic paint 0 0 5 .5 .5 .5 0 0\n{}\
         void colorfunc big 6 if(sin(PI*Px),1,.2) .5 .25 . -s 2 0 0\n\
         big plastic paint2 0 0 5 .5 .5 .5 0 0\n\
         paint2 polygon top 0 0 12 -10 20 0 10 20 0 10 40 0 -10 40 0\n",
        floor("paint", "floor", 0.0)
    );
    let v = trace(
        &scene,
        &[],
        AMBIENT,
        &[
            down(0.5, 0.0),
            down(1.5, 0.0),
            down(1.5, 30.0),
            down(2.5, 30.0),
        ],
    );
    assert_rgb(&v[0], [0.5, 0.25, 0.125], PRINTED, "x = 0.5");
    assert_rgb(&v[1], [0.1, 0.25, 0.125], PRINTED, "x = 1.5");
    assert_rgb(&v[2], [0.5, 0.25, 0.125], PRINTED, "scaled, x = 1.5");
    assert_rgb(&v[3], [0.1, 0.25, 0.125], PRINTED, "scaled, x = 2.5");
}

#[test]
fn brightfunc_chains_multiply_and_argument_values_are_seen() {
    // Chain paint -> tint -> half: (1, .5, 0) * A1 = .5, times the colour .8.
    let scene = format!(
        "void brightfunc half 2 A1 . 0 1 .5\n\
         half colorfunc tint 4 1 .5 0 . 0 0\n\
         tint plastic paint 0 0 5 .8 .8 .8 0 0\n{}",
        floor("paint", "floor", 0.0)
    );
    let v = trace(&scene, &[], AMBIENT, &[down(0.0, 0.0)]);
    assert_rgb(&v[0], [0.4, 0.2, 0.0], PRINTED, "chained patterns");
}

#[test]
fn t_is_the_distance_from_the_eye_over_the_ray_tree() {
    // brightfunc T scales the floor's .1 grey: straight down from height 1 T = 1; up to a
    // mirror at height 2 and back down T = 1 + 2 = 3 (RADIANCE's raydist over the parents).
    let scene = format!(
        "void brightfunc by_t 2 T . 0 0\n\
         by_t plastic grey 0 0 5 .1 .1 .1 0 0\n\
         void mirror glossy 0 0 3 1 1 1\n\
         glossy polygon ceiling 0 0 12 -10 -10 2 -10 10 2 10 10 2 10 -10 2\n{}",
        floor("grey", "floor", 0.0)
    );
    let v = trace(
        &scene,
        &[],
        AMBIENT,
        &[down(0.0, 0.0), [0.0, 0.0, 1.0, 0.0, 0.0, 1.0]],
    );
    assert_rgb(&v[0], [0.1; 3], PRINTED, "T straight down");
    assert_rgb(&v[1], [0.3; 3], PRINTED, "T via the mirror");
}

#[test]
fn mixfunc_splits_between_materials_and_void() {
    // x > 0: all red; x < 0: a quarter red, three quarters blue. The half-void mixture
    // (y > 20) lets half the ray through to a grey floor below.
    let scene = format!(
        "void plastic red 0 0 5 .8 0 0 0 0\n\
         void plastic blue 0 0 5 0 0 .6 0 0\n\
         void plastic grey 0 0 5 .4 .4 .4 0 0\n\
         void mixfunc mix 4 red blue if(Px,1,.25) . 0 0\n\
         void mixfunc seethrough 4 red void .5 . 0 0\n\
         mix polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n\
         seethrough polygon glassy 0 0 12 -10 20 0 10 20 0 10 40 0 -10 40 0\n{}",
        floor("grey", "below", -1.0).replace("10 10 -1 -10 10 -1", "10 40 -1 -10 40 -1")
    );
    let v = trace(
        &scene,
        &[],
        AMBIENT,
        &[down(1.0, 0.0), down(-1.0, 0.0), down(0.0, 30.0)],
    );
    assert_rgb(&v[0], [0.8, 0.0, 0.0], PRINTED, "foreground");
    assert_rgb(&v[1], [0.2, 0.0, 0.45], PRINTED, "quarter mixture");
    assert_rgb(&v[2], [0.6, 0.2, 0.2], PRINTED, "half void");
}

#[test]
fn colordata_and_brightdata_interpolate_their_files() {
    // One-dimensional data over Px: 0.2 at 0, 0.6 at 1, 1.0 at 2 (linear between).
    let ramp = b"1\n0 2 3\n0.2 0.6 1.0\n";
    let flat = b"1\n0 2 3\n0.5 0.5 0.5\n";
    let scene = format!(
        "void brightdata ramp 4 noop ramp.dat . Px 0 0\n\
         ramp plastic paint 0 0 5 1 1 1 0 0\n{}\
         void colordata tint 8 noop noop noop ramp.dat flat.dat ramp.dat . Px 0 0\n\
         tint plastic paint2 0 0 5 1 1 1 0 0\n\
         paint2 polygon top 0 0 12 -10 20 0 10 20 0 10 40 0 -10 40 0\n",
        floor("paint", "floor", 0.0)
    );
    let files: &[(&str, &[u8])] = &[("ramp.dat", ramp), ("flat.dat", flat)];
    let v = trace(&scene, files, AMBIENT, &[down(0.5, 0.0), down(1.5, 30.0)]);
    assert_rgb(&v[0], [0.4, 0.4, 0.4], PRINTED, "brightdata at x = .5");
    assert_rgb(&v[1], [0.8, 0.5, 0.8], PRINTED, "colordata at x = 1.5");
}

#[test]
fn colorpict_interpolates_a_picture_we_wrote() {
    // A 2x2 picture: bottom row (y = 1 in picture rows) red 1 and 0, top row 0 and 1; the
    // square picture spans 0..1 both ways with its pixels at the corners, so (u, v) =
    // (.25, .25) is 9/16 of the bottom-left pixel, 3/16 each of its neighbours and 1/16 of
    // the top-right one.
    let mut pic = Picture::new(2, 2);
    *pic.pixel_mut(0, 1) = [1.0, 0.0, 0.0]; // bottom left
    *pic.pixel_mut(1, 1) = [0.0, 1.0, 0.0]; // bottom right
    *pic.pixel_mut(0, 0) = [0.0, 0.0, 1.0]; // top left
    *pic.pixel_mut(1, 0) = [1.0, 1.0, 1.0]; // top right
    let dir = tempfile::tempdir().unwrap();
    pic.write(dir.path().join("p.hdr")).unwrap();
    let bytes = std::fs::read(dir.path().join("p.hdr")).unwrap();
    // RGBE rounding: expect what the file holds.
    let back = Picture::read(dir.path().join("p.hdr")).unwrap();
    let px = |x, y, c: usize| f64::from(back.pixel(x, y)[c]);
    let scene = format!(
        "void colorpict pict 7 red green blue p.hdr . Px Py 0 0\n\
         pict plastic paint 0 0 5 1 1 1 0 0\n{}",
        floor("paint", "floor", 0.0)
    );
    let v = trace(
        &scene,
        &[("p.hdr", &bytes)],
        AMBIENT,
        &[down(0.25, 0.25), down(1.0, 1.0)],
    );
    let w = [9.0 / 16.0, 3.0 / 16.0, 3.0 / 16.0, 1.0 / 16.0]; // bl, br, tl, tr
    let at = |c| w[0] * px(0, 1, c) + w[1] * px(1, 1, c) + w[2] * px(0, 0, c) + w[3] * px(1, 0, c);
    assert_rgb(&v[0], [at(0), at(1), at(2)], PRINTED, "(.25, .25)");
    let tr = [px(1, 0, 0), px(1, 0, 1), px(1, 0, 2)];
    assert_rgb(&v[1], tr, PRINTED, "top right corner");
    assert!((v[0][0] - 0.625).abs() < 0.01, "{:?}", v[0]);
}

#[test]
fn texfunc_tilts_the_shading_normal() {
    // A perturbation (.5, 0, 0) on a floor facing up: the shading normal is (.5, 0, 1)
    // normalised, whose cosine with the overhead sun is 1/sqrt(1.25). The plain floor at
    // y > 20 gives the reference; the sun's half angle (0.25 deg) changes cosines by < 1e-5.
    let scene = format!(
        "void light sun 0 0 3 1000 1000 1000\n\
         sun source sky 0 0 4 0 0 1 0.5\n\
         void texfunc tilt 4 .5 0 0 . 0 0\n\
         tilt plastic bumpy 0 0 5 .5 .5 .5 0 0\n\
         void plastic plain 0 0 5 .5 .5 .5 0 0\n{}\
         plain polygon top 0 0 12 -10 20 0 10 20 0 10 40 0 -10 40 0\n",
        floor("bumpy", "floor", 0.0)
    );
    let args = ["-ab", "0", "-av", "0", "0", "0", "-dj", "0", "-ov"];
    let v = trace(&scene, &[], &args, &[down(0.0, 0.0), down(0.0, 30.0)]);
    let ratio = v[0][0] / v[1][0];
    let want = 1.0 / 1.25f64.sqrt();
    assert!(
        (ratio - want).abs() < 1e-4,
        "tilted/plain {ratio}, expected {want}"
    );
    let n = trace(&scene, &[], &["-ab", "0", "-on"], &[down(0.0, 0.0)]);
    let nx = 0.5 / 1.25f64.sqrt();
    assert!(
        (n[0][0] - nx).abs() < 1e-5 && n[0][1].abs() < 1e-6,
        "{:?}",
        n[0]
    );
}

#[test]
fn light_source_patterns_follow_direction() {
    // brightfunc 1 + 2 Dz on the sun: the shadow ray toward it has Dz = 1, three times the
    // plain sun's irradiance. A glow sky with 1 + Dz (skyfunc-like) is seen by rays leaving
    // the scene: 2 straight up, 1 sideways.
    let patterned = "void brightfunc distrib 2 1+2*Dz . 0 0\n\
         distrib light sun 0 0 3 1000 1000 1000\n\
         sun source sky 0 0 4 0 0 1 0.5\n";
    let plain = "void light sun 0 0 3 1000 1000 1000\nsun source sky 0 0 4 0 0 1 0.5\n";
    let sensor = [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]];
    let args = ["-I", "-ab", "0", "-dj", "0", "-ov"];
    let e3 = trace(patterned, &[], &args, &sensor)[0][0];
    let e1 = trace(plain, &[], &args, &sensor)[0][0];
    assert!(e1 > 0.0 && (e3 / e1 - 3.0).abs() < 1e-6, "{e3} / {e1}");
    let sky = "void brightfunc skyf 2 1+Dz . 0 0\n\
         skyf glow skyglow 0 0 4 1 1 1 0\n\
         skyglow source sky 0 0 4 0 0 1 180\n";
    let rays = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.6, 0.0, 0.8],
    ];
    let v = trace(sky, &[], &["-ab", "0", "-ov"], &rays);
    assert_rgb(&v[0], [2.0, 2.0, 2.0], PRINTED, "sky at the zenith");
    assert_rgb(&v[1], [1.8, 1.8, 1.8], PRINTED, "sky at 53 degrees");
}

#[test]
fn a_missing_function_file_is_a_warning_naming_the_primitive() {
    // The scene renders without the pattern (RADIANCE would stop; a scene copied without
    // RADIANCE's library files still renders here, and says what it left out).
    let scene = format!(
        "void brightfunc lost 2 f nosuchfile.cal 0 0\n\
         lost plastic paint 0 0 5 .5 .5 .5 0 0\n{}",
        floor("paint", "floor", 0.0)
    );
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.rad"), scene).unwrap();
    let out = run_tool(OCONV, &["scene.rad"], d);
    assert!(out.status.success());
    std::fs::write(d.join("scene.oct"), &out.stdout).unwrap();
    let out = run_tool(RTRACE, &["-h", "scene.oct"], d);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("scene.rad") && err.contains("lost") && err.contains("nosuchfile.cal"),
        "{err}"
    );
    let v = trace(
        &format!(
            "void brightfunc lost 2 f nosuchfile.cal 0 0\nlost plastic paint 0 0 5 .5 .5 .5 0 0\n{}",
            floor("paint", "floor", 0.0)
        ),
        &[],
        AMBIENT,
        &[down(0.0, 0.0)],
    );
    assert_rgb(&v[0], [0.5, 0.5, 0.5], PRINTED, "plain material");
}

/// The photon tracer: a floor under an overhead sun, nothing else, so a photon landing on
/// the floor is either absorbed there or reflected out of the scene. The fraction reflected
/// is the (patterned) mean reflectance: x > 0 is plastic .8 dimmed by a brightfunc .5
/// (0.4); x < 0 a mixture a quarter .8 and three quarters .2 (0.35).
#[test]
fn photons_see_patterned_reflectance_and_mixtures() {
    use radphoton::material::ShadeParams;
    use radphoton::photon::{PathEnd, PathTracer};
    let text = "void light sun 0 0 3 1000 1000 1000\n\
        sun source sky 0 0 4 0 0 1 0.5\n\
        void brightfunc half 2 .5 . 0 0\n\
        half plastic dimmed 0 0 5 .8 .8 .8 0 0\n\
        void plastic light_grey 0 0 5 .8 .8 .8 0 0\n\
        void plastic dark_grey 0 0 5 .2 .2 .2 0 0\n\
        void mixfunc mixed 4 light_grey dark_grey .25 . 0 0\n\
        dimmed polygon right 0 0 12 0 -10 0 10 -10 0 10 10 0 0 10 0\n\
        mixed polygon left 0 0 12 -10 -10 0 0 -10 0 0 10 0 -10 10 0\n";
    let scene = radphoton::scene::load_str(text, "photons", &Default::default()).unwrap();
    let world = radphoton::world::World::from_scene(scene).unwrap();
    let tracer = PathTracer::new(&world, 7, ShadeParams::default()).unwrap();
    // [right, left] x [landed, reflected]
    let mut counts = [[0u32; 2]; 2];
    for i in 0..8000 {
        let mut first = None;
        let end = tracer.trace(i, &mut |d| {
            first.get_or_insert(d.pos.x > 0.0);
        });
        if let Some(right) = first {
            let side = usize::from(!right);
            counts[side][0] += 1;
            counts[side][1] += u32::from(end == PathEnd::Escaped);
        }
    }
    for (side, want) in [(0, 0.4), (1, 0.35)] {
        let [n, r] = counts[side];
        assert!(n > 1000, "{counts:?}");
        let f = r as f64 / n as f64;
        // Binomial: sigma = sqrt(p (1 - p) / n) < 0.016 for n > 1000; 4 sigma.
        let sigma = (want * (1.0 - want) / n as f64).sqrt();
        assert!(
            (f - want).abs() < 4.0 * sigma,
            "side {side}: {f} vs {want} ({counts:?})"
        );
    }
}

/// A sun whose brightness is modulated by `A1 * Dz` (`D` the direction of a ray toward
/// it, +z for this overhead sun): every photon carries exactly A1 times the plain sun's
/// flux, on the same path (the pattern takes no random numbers).
#[test]
fn photon_emission_follows_the_source_pattern() {
    use radphoton::material::ShadeParams;
    use radphoton::photon::PathTracer;
    let floor = "void plastic grey 0 0 5 .5 .5 .5 0 0\n\
        grey polygon floor 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n";
    let first_fluxes = |sun: &str| -> Vec<(f64, f64)> {
        let text = format!("{sun}{floor}");
        let scene = radphoton::scene::load_str(&text, "sun", &Default::default()).unwrap();
        let world = radphoton::world::World::from_scene(scene).unwrap();
        let tracer = PathTracer::new(&world, 3, ShadeParams::default()).unwrap();
        (0..200)
            .filter_map(|i| {
                let mut first = None;
                tracer.trace(i, &mut |d| {
                    first.get_or_insert((d.pos.x, d.flux.avg()));
                });
                first
            })
            .collect()
    };
    let plain = first_fluxes("void light sun 0 0 3 1000 1000 1000\nsun source s 0 0 4 0 0 1 .5\n");
    let shaped = first_fluxes(
        "void brightfunc up 2 A1*Dz . 0 1 .25\n\
         up light sun 0 0 3 1000 1000 1000\nsun source s 0 0 4 0 0 1 .5\n",
    );
    assert!(plain.len() > 50 && plain.len() == shaped.len());
    for (p, s) in plain.iter().zip(&shaped) {
        assert_eq!(p.0, s.0, "same path");
        // Dz differs from 1 by < 1e-5 within the sun's 0.25 degree half angle.
        assert!((s.1 / p.1 - 0.25).abs() < 1e-5, "{} vs {}", s.1, p.1);
    }
}

/// Patterned, textured and mixed hits with ambient sampling give the same values on one
/// thread and on two (each hit makes its own evaluator; the rng is per ray).
#[test]
fn patterned_renders_do_not_depend_on_threads() {
    let scene = format!(
        "void light lamp 0 0 3 10 10 10\n\
         lamp sphere bulb 0 0 4 0 0 3 .2\n\
         void plastic red 0 0 5 .8 .1 .1 0 0\n\
         void texfunc bumps 4 .2*noise3x(Px,Py,Pz) .2*noise3y(Px,Py,Pz) 0 . 0 0\n\
         bumps plastic blue 0 0 5 .1 .1 .6 .02 .05\n\
         void mixfunc mix 4 red blue .5+.5*sin(3*Px) . 0 0\n{}\
         void colorfunc check 4 if(sin(PI*Px),1,.2) .5 .5 . 0 0\n\
         check plastic wallpaint 0 0 5 .6 .6 .6 0 0\n\
         wallpaint polygon wall 0 0 12 3 -10 0 3 10 0 3 10 5 3 -10 5\n",
        floor("mix", "floor", 0.0)
    );
    let rays: Vec<[f64; 6]> = (0..40)
        .map(|i| {
            let x = -2.0 + 0.1 * f64::from(i);
            [x, 0.3, 1.0, 0.2, 0.0, -1.0]
        })
        .collect();
    let args = |n: &'static str| ["-ab", "1", "-ad", "16", "-n", n, "-ov"];
    let one = trace(&scene, &[], &args("1"), &rays);
    let two = trace(&scene, &[], &args("2"), &rays);
    assert_eq!(one, two);
    assert!(one.iter().any(|v| v[0] > 0.0));
}

/// A shadow ray through a `trans` pane takes the pane's pattern colour: a green colorfunc
/// on a clear pane passes the plain pane's green and no red or blue.
#[test]
fn shadow_rays_through_a_patterned_pane_take_its_colour() {
    let sun = "void light sun 0 0 3 1000 1000 1000\nsun source s 0 0 4 0 0 1 .5\n";
    let pane = |m: &str| {
        format!(
            "{sun}void colorfunc green 4 0 1 0 . 0 0\n\
             {m} trans pane_mat 0 0 7 1 1 1 0 0 1 1\n\
             pane_mat polygon pane 0 0 12 -10 -10 1 10 -10 1 10 10 1 -10 10 1\n"
        )
    };
    let sensor = [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]];
    let args = ["-I", "-ab", "0", "-dj", "0", "-ov"];
    let plain = &trace(&pane("void"), &[], &args, &sensor)[0];
    let green = &trace(&pane("green"), &[], &args, &sensor)[0];
    assert!(plain[1] > 0.0, "{plain:?}");
    assert_rgb(
        green,
        [0.0, plain[1], 0.0],
        PRINTED,
        "through the green pane",
    );
}
