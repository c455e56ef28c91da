//! Pattern, texture and mixture values at known points, computed by hand.

use super::*;
use crate::scene::{load_str, LoadOptions, Scene};
use std::path::{Path, PathBuf};

/// A scene from text, with the files in `files` written to a fresh directory that is
/// searched for auxiliary files.
fn setup(text: &str, files: &[(&str, &str)]) -> (Scene, ModifierTable, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    for (name, body) in files {
        std::fs::write(dir.path().join(name), body).unwrap();
    }
    let opts = LoadOptions {
        search_path: vec![dir.path().to_path_buf()],
        run_commands: false,
        ..LoadOptions::default()
    };
    let scene = load_str(text, "test.rad", &opts).unwrap();
    let table = compile_with(&scene, dir.path());
    (scene, table, dir)
}

fn compile_with(scene: &Scene, dir: &Path) -> ModifierTable {
    let opts = CompileOptions {
        search_path: vec![dir.to_path_buf()],
    };
    ModifierTable::compile(&[&scene.prims], &[], &opts).unwrap()
}

fn index_of(scene: &Scene, name: &str) -> ObjIndex {
    scene
        .prims
        .iter()
        .rposition(|p| p.name == name)
        .unwrap_or_else(|| panic!("no {name}")) as ObjIndex
}

fn at(scene: &Scene, name: &str) -> MaterialRef {
    MaterialRef::Scene {
        scene: 0,
        index: index_of(scene, name),
    }
}

fn mat(scene: &Scene, name: &str) -> Option<MaterialId> {
    Some(MaterialId {
        table: TableRef::Scene(0),
        index: index_of(scene, name),
    })
}

fn point(x: f64, y: f64, z: f64) -> RayVars {
    RayVars {
        point: DVec3::new(x, y, z),
        dir: DVec3::new(0.0, 0.0, -1.0),
        normal: DVec3::Z,
        rdot: 1.0,
        ..RayVars::default()
    }
}

/// Exact arithmetic on small binary fractions, or single-precision data: 1e-6 relative.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1.0)
}

fn rgb_close(a: Rgb, b: Rgb) -> bool {
    close(a.r, b.r) && close(a.g, b.g) && close(a.b, b.b)
}

const STRIPES: &str = "
void colorfunc stripes
6 r g b stripes.cal -s 2
0
1 .5

stripes plastic red
0
0
5 1 1 1 0 0

red sphere ball
0
0
4 0 0 0 1
";

const STRIPES_CAL: &str = "r = if(frac(Px/A1) - .5, 1, .25); g = .5; b = Py;";

#[test]
fn colorfunc_stripes_at_known_points() {
    let (scene, table, _d) = setup(STRIPES, &[("stripes.cal", STRIPES_CAL)]);
    assert_eq!(table.len(), 1);
    assert!(table.warnings().is_empty(), "{:?}", table.warnings());
    let mut ev = table.evaluator();
    // x = 1.7 in the world is Px = 0.85 after -s 2; 0.85/0.5 = 1.7, frac .7 > .5: r = 1.
    // y = 3 is Py = 1.5.
    let b = table.resolve(at(&scene, "red"), &point(1.7, 3.0, 0.0), None, &mut ev);
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].material, mat(&scene, "red"));
    assert_eq!(b[0].weight, 1.0);
    assert!(
        rgb_close(b[0].pattern, Rgb::new(1.0, 0.5, 1.5)),
        "{:?}",
        b[0]
    );
    assert_eq!(b[0].pert, DVec3::ZERO);
    // x = 1.3: Px = .65, /.5 = 1.3, frac .3: r = .25.
    let b = table.resolve(at(&scene, "red"), &point(1.3, 0.0, 0.0), None, &mut ev);
    assert!(
        rgb_close(b[0].pattern, Rgb::new(0.25, 0.5, 0.0)),
        "{:?}",
        b[0]
    );
    assert_eq!(ev.errors().0, 0);
    assert_eq!(table.plain_material(at(&scene, "red")), None);
}

#[test]
fn instance_transform_applies_before_the_pattern_transform() {
    let (scene, table, _d) = setup(STRIPES, &[("stripes.cal", STRIPES_CAL)]);
    let mut ev = table.evaluator();
    // An instance moved by +10 in x and scaled by 2: world x = 10 + 2 * 1.7 is object 1.7.
    let inst = Transform::from_args(&["-s", "2", "-t", "10", "0", "0"]).unwrap();
    let b = table.resolve(
        at(&scene, "red"),
        &point(10.0 + 2.0 * 1.7, 6.0, 0.0),
        Some(&inst),
        &mut ev,
    );
    assert!(
        rgb_close(b[0].pattern, Rgb::new(1.0, 0.5, 1.5)),
        "{:?}",
        b[0]
    );
}

#[test]
fn brightdata_interpolates_then_applies_its_function() {
    let scene_text = "
void brightdata ramp
4 dbl ramp.dat ramp.cal Px
0
0
ramp plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(
        scene_text,
        &[
            ("ramp.dat", "1\n0 2 3\n0 10 40\n"),
            ("ramp.cal", "dbl(x) = 2*x;"),
        ],
    );
    let mut ev = table.evaluator();
    // Grid 0, 1, 2 holds 0, 10, 40: at .5 the value is 5, doubled 10; at 1.5, 25 -> 50.
    for (x, want) in [(0.5, 10.0), (1.5, 50.0), (2.0, 80.0)] {
        let b = table.resolve(at(&scene, "m"), &point(x, 0.0, 0.0), None, &mut ev);
        assert!(
            rgb_close(b[0].pattern, Rgb::gray(want)),
            "x {x}: {:?}",
            b[0]
        );
    }
}

#[test]
fn colordata_channels_and_three_argument_functions() {
    let scene_text = "
void colordata cd
8 noop noop grey r.dat g.dat b.dat . Px
0
0
cd plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(
        scene_text,
        &[
            ("r.dat", "1\n0 1 2\n0 1\n"),
            ("g.dat", "1\n0 1 2\n1 1\n"),
            ("b.dat", "1\n0 1 2\n2 0\n"),
        ],
    );
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "m"), &point(0.5, 0.0, 0.0), None, &mut ev);
    // Data at .5: (.5, 1, 1); noop passes its channel; grey takes all three.
    let grey = 0.265074126 * 0.5 + 0.670114631 + 0.064811243;
    assert!(
        rgb_close(b[0].pattern, Rgb::new(0.5, 1.0, grey)),
        "{:?}",
        b[0]
    );
}

#[test]
fn texfunc_perturbation_comes_back_to_world_coordinates() {
    let scene_text = "
void texfunc bump
8 A1 0 0 . -s 2 -rz 90
0
1 .1
bump plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(scene_text, &[]);
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "m"), &point(1.0, 2.0, 3.0), None, &mut ev);
    // (.1, 0, 0) in function space, rotated 90 degrees about z: (0, .1, 0); the scale of 2
    // is divided out (RADIANCE divides by the transform's scale).
    assert!(
        (b[0].pert - DVec3::new(0.0, 0.1, 0.0)).length() < 1e-12,
        "{:?}",
        b[0]
    );
    assert_eq!(b[0].pattern, Rgb::WHITE);
}

#[test]
fn texdata_functions_take_all_three_values() {
    let scene_text = "
void texdata td
8 tx ty tz d.dat d.dat d.dat td.cal Px
0
0
td plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(
        scene_text,
        &[
            ("d.dat", "1\n0 1 2\n0 4\n"),
            ("td.cal", "tx(a,b,c) = a; ty(a,b,c) = b + c; tz(a,b,c) = 0;"),
        ],
    );
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "m"), &point(0.25, 0.0, 0.0), None, &mut ev);
    assert!(
        (b[0].pert - DVec3::new(1.0, 2.0, 0.0)).length() < 1e-6,
        "{:?}",
        b[0]
    );
}

const MIX: &str = "
void plastic red
0
0
5 1 0 0 0 0
void plastic blue
0
0
5 0 0 1 0 0
void mixfunc mx
4 red blue Px .
0
0
void mixfunc half_void
4 red void .25 .
0
0
";

#[test]
fn mixfunc_chooses_by_its_coefficient() {
    let (scene, table, _d) = setup(MIX, &[]);
    let mut ev = table.evaluator();
    let (red, blue) = (mat(&scene, "red"), mat(&scene, "blue"));
    let b = table
        .resolve(at(&scene, "mx"), &point(0.25, 0.0, 0.0), None, &mut ev)
        .to_vec();
    assert_eq!(b.len(), 2);
    assert_eq!((b[0].material, b[0].weight), (red, 0.25));
    assert_eq!((b[1].material, b[1].weight), (blue, 0.75));
    // Clamped: only one side is evaluated.
    let b = table.resolve(at(&scene, "mx"), &point(2.0, 0.0, 0.0), None, &mut ev);
    assert_eq!(b.len(), 1);
    assert_eq!((b[0].material, b[0].weight), (red, 1.0));
    let b = table.resolve(at(&scene, "mx"), &point(-1.0, 0.0, 0.0), None, &mut ev);
    assert_eq!((b[0].material, b[0].weight), (blue, 1.0));
    // The photon tracer's choice: xi below the coefficient picks the foreground.
    let p = point(0.25, 0.0, 0.0);
    assert_eq!(
        table
            .resolve_one(at(&scene, "mx"), &p, None, 0.2, &mut ev)
            .material,
        red
    );
    let one = table.resolve_one(at(&scene, "mx"), &p, None, 0.3, &mut ev);
    assert_eq!((one.material, one.weight), (blue, 1.0));
    // void: the ray passes through that side.
    let b = table.resolve(at(&scene, "half_void"), &p, None, &mut ev);
    assert_eq!(b.len(), 2);
    assert_eq!((b[0].material, b[0].weight), (red, 0.25));
    assert_eq!((b[1].material, b[1].weight), (None, 0.75));
}

#[test]
fn mixture_of_patterns_blends_colour_and_continues_its_chain() {
    let scene_text = "
void plastic base
0
0
5 1 1 1 0 0
void brightfunc dark
2 .2 .
0
0
void brightfunc light
2 1 .
0
0
base mixfunc mx
4 dark light .5 .
0
0
";
    let (scene, table, _d) = setup(scene_text, &[]);
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "mx"), &point(0.0, 0.0, 0.0), None, &mut ev);
    // Neither side is a material: pattern .5*.2 + .5*1, then the mixture's modifier.
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].material, mat(&scene, "base"));
    assert!(rgb_close(b[0].pattern, Rgb::gray(0.6)), "{:?}", b[0]);
}

#[test]
fn chains_through_aliases_and_on_both_sides_of_the_material() {
    let scene_text = "
void brightfunc half
2 .5 .
0
0
half colorfunc tint
4 1 .5 .25 .
0
0
tint plastic base
0
0
5 1 1 1 0 0
void brightfunc third
2 A1 .
0
1 .333
inherit alias copy base
third alias other base
void plastic bare
0
0
5 1 1 1 0 0
bare brightfunc outside
2 4 .
0
0
";
    let (scene, table, _d) = setup(scene_text, &[]);
    let mut ev = table.evaluator();
    let p = point(0.0, 0.0, 0.0);
    // base's own chain: tint then half.
    let b = table.resolve(at(&scene, "copy"), &p, None, &mut ev);
    assert_eq!(b[0].material, mat(&scene, "copy"));
    assert!(
        rgb_close(b[0].pattern, Rgb::new(0.5, 0.25, 0.125)),
        "{:?}",
        b[0]
    );
    // An alias with a new modifier: only that pattern.
    let b = table.resolve(at(&scene, "other"), &p, None, &mut ev);
    assert!(rgb_close(b[0].pattern, Rgb::gray(0.333)), "{:?}", b[0]);
    // A surface modified by a pattern whose modifier is the material.
    let b = table.resolve(at(&scene, "outside"), &p, None, &mut ev);
    assert_eq!(b[0].material, mat(&scene, "bare"));
    assert!(rgb_close(b[0].pattern, Rgb::gray(4.0)), "{:?}", b[0]);
    assert_eq!(
        table.plain_material(at(&scene, "bare")),
        mat(&scene, "bare")
    );
}

#[test]
fn colorpict_uses_radiance_picture_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    // 2 wide, 2 high: top row (0,1), bottom row (2,3) in the red channel.
    let mut pic = crate::picture::Picture::new(2, 2);
    for (i, px) in pic.pixels.iter_mut().enumerate() {
        *px = [i as f32, 1.0, 0.5];
    }
    pic.write(dir.path().join("p.hdr")).unwrap();
    let text = "
void colorpict pp
7 red green blue p.hdr . Px Py
0
0
pp plastic m
0
0
5 1 1 1 0 0
";
    let scene = load_str(text, "t.rad", &LoadOptions::default()).unwrap();
    let table = compile_with(&scene, dir.path());
    let mut ev = table.evaluator();
    // RGBE keeps 8 bits of mantissa: 1% tolerance.
    let red = |x: f64, y: f64, ev: &mut ModifierEval| {
        table.resolve(at(&scene, "m"), &point(x, y, 0.0), None, ev)[0]
            .pattern
            .r
    };
    let near = |a: f64, b: f64| (a - b).abs() <= 0.01 * b.abs().max(1.0);
    // v runs up: (0,0) is the bottom-left pixel, (1,1) the top-right.
    assert!(near(red(0.0, 0.0, &mut ev), 2.0));
    assert!(near(red(1.0, 0.0, &mut ev), 3.0));
    assert!(near(red(0.0, 1.0, &mut ev), 0.0));
    assert!(near(red(1.0, 1.0, &mut ev), 1.0));
    assert!(near(red(0.5, 0.5, &mut ev), 1.5));
}

#[test]
fn gensky_sky_evaluates_on_a_light_source() {
    // gensky -c style (CIE overcast) and a uniform sky: straight up the value is the
    // zenith radiance A2. The horizon blend mixes in the ground (A3) with relative weight
    // 2.01^-20 ~ 1e-6, hence the 1e-5 tolerance.
    for (ty, zenith, ground) in [(2.0, 9.7, 1.5), (3.0, 4.2, 0.8)] {
        let text = format!(
            "void brightfunc skyfunc\n2 skybr skybright.cal\n0\n4 {ty} {zenith} {ground} 0\n\
             skyfunc glow skyglow\n0\n0\n4 .99 .99 1.1 0\n\
             skyglow source sky\n0\n0\n4 0 0 1 180\n"
        );
        let scene = load_str(&text, "sky.rad", &LoadOptions::default()).unwrap();
        let table =
            ModifierTable::compile(&[&scene.prims], &[], &CompileOptions::default()).unwrap();
        let mut ev = table.evaluator();
        let up = RayVars {
            dir: DVec3::Z,
            point: DVec3::Z * 1e10,
            ..RayVars::default()
        };
        let b = table.resolve(at(&scene, "skyglow"), &up, None, &mut ev);
        assert_eq!(b[0].material, mat(&scene, "skyglow"));
        let got = b[0].pattern.r;
        assert!((got - zenith).abs() < 1e-5 * zenith, "type {ty}: {got}");
        // Overcast at 30 degrees altitude: A2 (1 + 2 sin 30) / 3 = 2/3 A2, blended with the
        // ground by weights 1.51^10 and 1.51^-10 (skybright.cal's horizon blend).
        if ty == 2.0 {
            let d = DVec3::new(0.75f64.sqrt(), 0.0, 0.5);
            let r = RayVars { dir: d, ..up };
            let got = table.resolve(at(&scene, "skyglow"), &r, None, &mut ev)[0]
                .pattern
                .r;
            let (a, b) = (1.51f64.powi(10), 1.51f64.powi(-10));
            let want = (a * zenith * 2.0 / 3.0 + b * ground) / (a + b);
            assert!((got - want).abs() < 1e-9 * zenith, "{got} vs {want}");
        }
    }
}

#[test]
fn gensky_clear_sky_zenith() {
    // gensky's clear sky, sun at 60 degrees altitude due south: A4 = F2 =
    // 0.274 (0.91 + 10 exp(-3 theta_s) + 0.45 cos^2 theta_s) cancels the sun terms at the
    // zenith, leaving A2 (1 - exp(-.32)) / 0.274 = 0.99945 A2. Tolerance 1e-5 relative:
    // skybright.cal shrinks the sun cosine by 1e-6 and blends in the ground by 2.01^-20.
    let (zenith, ground) = (17.4, 3.29);
    let alt = 60f64.to_radians();
    let sun = DVec3::new(0.0, -alt.cos(), alt.sin());
    let ts = std::f64::consts::FRAC_PI_2 - alt;
    let f2 = 0.274 * (0.91 + 10.0 * (-3.0 * ts).exp() + 0.45 * sun.z * sun.z);
    let text = format!(
        "void brightfunc skyfunc\n2 skybr skybright.cal\n0\n7 1 {zenith} {ground} {f2} {} {} {}\n\
         skyfunc glow skyglow\n0\n0\n4 .99 .99 1.1 0\n",
        sun.x, sun.y, sun.z
    );
    let scene = load_str(&text, "sky.rad", &LoadOptions::default()).unwrap();
    let table = ModifierTable::compile(&[&scene.prims], &[], &CompileOptions::default()).unwrap();
    let mut ev = table.evaluator();
    let up = RayVars {
        dir: DVec3::Z,
        ..RayVars::default()
    };
    let got = table.resolve(at(&scene, "skyglow"), &up, None, &mut ev)[0]
        .pattern
        .g;
    let want = zenith * (1.0 - (-0.32f64).exp()) / 0.274;
    assert!((got - want).abs() < 1e-5 * want, "{got} vs {want}");
}

#[test]
fn same_values_from_several_threads() {
    let text = "
void colorfunc noisy
4 noise3(Px,Py,Pz) fnoise3(Px,Py,Pz) noise3x(Px,Py,Pz) .
0
0
noisy plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(text, &[]);
    let points: Vec<RayVars> = (0..200)
        .map(|i| point(i as f64 * 0.37, i as f64 * -0.11, 1.0 + i as f64 * 0.05))
        .collect();
    let run = || -> Vec<Rgb> {
        let mut ev = table.evaluator();
        points
            .iter()
            .map(|p| table.resolve(at(&scene, "m"), p, None, &mut ev)[0].pattern)
            .collect()
    };
    let serial = run();
    let results: Vec<Vec<Rgb>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..4).map(|_| s.spawn(run)).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in results {
        assert_eq!(r, serial);
    }
    assert!(
        serial.iter().any(|c| c.r != serial[0].r),
        "noise should vary"
    );
}

#[test]
fn compute_errors_skip_the_pattern() {
    let text = "
void brightfunc bad
2 arg(5) .
0
1 2
bad plastic m
0
0
5 1 1 1 0 0
";
    let (scene, table, _d) = setup(text, &[]);
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "m"), &point(0.0, 0.0, 0.0), None, &mut ev);
    assert_eq!(b[0].pattern, Rgb::WHITE);
    let (n, first) = ev.errors();
    assert_eq!(n, 1);
    assert!(
        first.unwrap().contains("missing real argument 5"),
        "{first:?}"
    );
}

#[test]
fn errors_name_the_primitive_and_unused_ones_are_warnings() {
    let text = "
void colorfunc missing
4 r g b nosuchfile.cal
0
0
missing plastic m
0
0
5 1 1 1 0 0
m sphere s
0
0
4 0 0 0 1
";
    let scene = load_str(text, "err.rad", &LoadOptions::default()).unwrap();
    // A missing file: the modifier is left out with a warning naming it.
    let t = ModifierTable::compile(&[&scene.prims], &[], &CompileOptions::default()).unwrap();
    let w = t.warnings().join("\n");
    assert!(
        w.contains("err.rad:2") && w.contains("colorfunc \"missing\""),
        "{w}"
    );
    assert!(w.contains("nosuchfile.cal"), "{w}");
    // Bad input (an undefined name) in a used modifier is an error naming it.
    let bad = load_str(
        &text.replace("r g b nosuchfile.cal", "r g b ."),
        "err.rad",
        &LoadOptions::default(),
    )
    .unwrap();
    let e = ModifierTable::compile(&[&bad.prims], &[], &CompileOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("err.rad:2") && e.contains("colorfunc \"missing\""),
        "{e}"
    );
    // Without the sphere nothing uses it: a warning.
    let unused = load_str(
        &text[..text.find("m sphere").unwrap()],
        "err.rad",
        &LoadOptions::default(),
    )
    .unwrap();
    let t = ModifierTable::compile(&[&unused.prims], &[], &CompileOptions::default()).unwrap();
    assert_eq!(t.warnings().len(), 1);
}

fn peer_dir() -> Option<PathBuf> {
    let here = Path::new(env!("CARGO_MANIFEST_DIR")).canonicalize().ok()?;
    here.ancestors()
        .map(|a| a.join("shared/peer/radiance-test-renders"))
        .find(|p| p.is_dir())
}

#[test]
fn peer_pattern_and_mixture_scenes_compile() {
    let Some(peer) = peer_dir() else {
        eprintln!("peer scenes not available; skipped");
        return;
    };
    let opts = LoadOptions {
        search_path: vec![peer.clone()],
        run_commands: false,
        ..LoadOptions::default()
    };
    let copts = CompileOptions {
        search_path: vec![peer.clone()],
    };
    // patterns.mat: two function patterns; the four text patterns need helvet.fnt, which
    // the peer copy lacks.
    let files: Vec<PathBuf> = ["basic.mat", "patterns.mat", "disks.rad"]
        .iter()
        .map(|f| peer.join(f))
        .collect();
    let scene = crate::scene::load_files(&files, &opts).unwrap();
    let table = ModifierTable::compile(&[&scene.prims], &[], &copts).unwrap();
    assert_eq!(table.len(), 2, "{:?}", table.warnings());
    assert_eq!(table.warnings().len(), 4, "{:?}", table.warnings());
    assert!(table
        .warnings()
        .iter()
        .all(|w| w.contains("cannot find font file \"helvet.fnt\"")));
    let mut ev = table.evaluator();
    let p = point(-3.0, 1.0, 0.5);
    for m in ["mat7", "mat8", "mat9", "mat2"] {
        let b = table.resolve(at(&scene, m), &p, None, &mut ev);
        assert_eq!(b.len(), 1);
        assert!(b[0].material.is_some());
        let c = b[0].pattern;
        assert!(c.r > 0.0 && c.r < 1.5 && c.r != 1.0, "{m}: {c:?}");
    }
    assert_eq!(ev.errors().0, 0, "{:?}", ev.errors());

    // mixtex.mat: mixdata, mixpict, texfunc and texdata on flower.dat/flower.hdr.
    let files = vec![peer.join("mixtex.mat")];
    let scene = crate::scene::load_files(&files, &opts).unwrap();
    let table = ModifierTable::compile(&[&scene.prims], &[], &copts).unwrap();
    assert_eq!(table.len(), 4, "{:?}", table.warnings());
    let mut ev = table.evaluator();
    for (m, p) in [
        ("mat7", point(-2.2 - 0.3, 0.7 + 0.3, 0.5)),
        ("mat8", point(-2.2 - 0.3, 2.2 + 0.3, 0.5)),
    ] {
        let b = table.resolve(at(&scene, m), &p, None, &mut ev);
        let w: f64 = b.iter().map(|b| b.weight).sum();
        assert!((w - 1.0).abs() < 1e-12, "{m}: {b:?}");
        assert!(b.iter().all(|b| b.material.is_some()), "{m}: {b:?}");
    }
    for m in ["mat5", "mat6"] {
        let b = table.resolve(at(&scene, m), &point(-3.5, 3.9, 0.5), None, &mut ev);
        assert_eq!(b[0].material, mat(&scene, m));
        assert!(b[0].pert.length() > 0.0, "{m}: {b:?}");
    }
    assert_eq!(ev.errors().0, 0, "{:?}", ev.errors());
}

#[test]
fn mixdata_coefficient_from_data_and_mesh_modifier_lists() {
    let scene_text = "
void plastic red
0
0
5 1 0 0 0 0
void plastic blue
0
0
5 0 0 1 0 0
void mixdata md
6 red blue noop m.dat . Px
0
0
";
    let (scene, table, _d) = setup(scene_text, &[("m.dat", "1\n0 1 2\n0 1\n")]);
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "md"), &point(0.75, 0.0, 0.0), None, &mut ev);
    assert_eq!(b.len(), 2);
    assert_eq!((b[0].material, b[0].weight), (mat(&scene, "red"), 0.75));
    assert_eq!((b[1].material, b[1].weight), (mat(&scene, "blue"), 0.25));

    // The same primitives as a mesh file's own modifier list: names resolve within it.
    let table = ModifierTable::compile(
        &[&[]],
        &[&scene.prims],
        &CompileOptions {
            search_path: vec![_d.path().to_path_buf()],
        },
    )
    .unwrap();
    let mut ev = table.evaluator();
    let start = MaterialRef::MeshModifier {
        mesh: 0,
        index: index_of(&scene, "md"),
    };
    let b = table.resolve(start, &point(0.75, 0.0, 0.0), None, &mut ev);
    let red = MaterialId {
        table: TableRef::Mesh(0),
        index: index_of(&scene, "red"),
    };
    assert_eq!((b[0].material, b[0].weight), (Some(red), 0.75));
    // A void modifier passes the ray through.
    let b = table.resolve(MaterialRef::Void, &point(0.0, 0.0, 0.0), None, &mut ev);
    assert_eq!((b[0].material, b[0].weight), (None, 1.0));
}

#[test]
fn peer_scenes_with_patterns_compile_and_evaluate() {
    let Some(peer) = peer_dir() else {
        eprintln!("peer scenes not available; skipped");
        return;
    };
    let opts = LoadOptions {
        search_path: vec![peer.clone()],
        run_commands: false,
        on_warning: Some(std::sync::Arc::new(|_| {})),
        ..LoadOptions::default()
    };
    let copts = CompileOptions {
        search_path: vec![peer.clone()],
    };
    // Scenes needing files from RADIANCE's own library that we do not ship, or
    // pictures not in the suite must fail naming what is missing.
    for (name, missing) in [
        ("ballcompare.rad", None),
        ("gymbal2.rad", None),
        ("ringlight.rad", None),
        ("torus.rad", None),
        // radphoton ships its own lib/illum.cal and lib/source.cal.
        ("glass_ill.rad", None),
        ("rect_fixture.rad", None),
        ("vase.rad", Some("vase.hdr")),
    ] {
        let files = vec![peer.join("basic.mat"), peer.join(name)];
        let scene =
            crate::scene::load_files(&files, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let table = match (
            ModifierTable::compile(&[&scene.prims], &[], &copts),
            missing,
        ) {
            (Ok(t), None) => t,
            (Ok(t), Some(file)) => {
                // Missing files are warnings: the modifier is left out.
                let w = t.warnings().join("\n");
                assert!(w.contains(file), "{name}: {w}");
                continue;
            }
            (Err(e), Some(file)) => panic!("{name}: {e} (expected a warning about {file})"),
            (Err(e), None) => panic!("{name}: {e}"),
        };
        assert!(!table.is_empty() || !table.warnings().is_empty(), "{name}");
        // Every surface's chain evaluates at a point near the origin without errors.
        let mut ev = table.evaluator();
        let p = point(0.3, 0.2, 0.1);
        for s in scene.surfaces() {
            if let crate::scene::Modifier::Index(m) = scene.get(s).modifier {
                let start = MaterialRef::Scene { scene: 0, index: m };
                let b = table.resolve(start, &p, None, &mut ev);
                let w: f64 = b.iter().map(|b| b.weight).sum();
                assert!((w - 1.0).abs() < 1e-9, "{name}: {b:?}");
            }
        }
        assert_eq!(ev.errors().0, 0, "{name}: {:?}", ev.errors());
    }
    // The photographed sky's picture is not part of the suite: a warning naming it.
    let files = vec![peer.join("sunset_sky.rad")];
    let scene = crate::scene::load_files(&files, &opts).unwrap();
    let e = ModifierTable::compile(&[&scene.prims], &[], &copts)
        .unwrap()
        .warnings()
        .join("\n");
    assert!(
        e.contains("sunset.hdr") && e.contains("colorpict \"sunset_pat\""),
        "{e}"
    );
}

#[test]
fn mixtext_without_its_font_shows_its_background() {
    let text = "
void plastic ink
0
0
5 0 0 0 0 0
void plastic paper
0
0
5 1 1 1 0 0
void mixtext label
4 ink paper helvet.fnt hello
0
9 0 0 0 1 0 0 0 1 0
label polygon p
0
0
9 0 0 0 1 0 0 1 1 0
";
    let (scene, table, _d) = setup(text, &[]);
    assert_eq!(table.warnings().len(), 1);
    assert!(table.warnings()[0].contains("cannot find font file"));
    let mut ev = table.evaluator();
    let b = table.resolve(at(&scene, "label"), &point(0.5, 0.5, 0.0), None, &mut ev);
    assert_eq!((b[0].material, b[0].weight), (mat(&scene, "paper"), 1.0));
}

#[test]
fn compile_geometry_covers_the_top_scene() {
    let (scene, _, d) = setup(STRIPES, &[("stripes.cal", STRIPES_CAL)]);
    let geom =
        crate::accel::SceneGeometry::build(&scene, &crate::accel::MemoryLoader::default()).unwrap();
    let opts = CompileOptions {
        search_path: vec![d.path().to_path_buf()],
    };
    let table = ModifierTable::compile_geometry(&scene, &geom, &opts).unwrap();
    let hit = geom
        .intersect(
            &crate::geom::Ray {
                origin: DVec3::new(0.0, 0.0, 5.0),
                dir: DVec3::new(0.0, 0.0, -1.0),
                t_min: 0.0,
            },
            f64::INFINITY,
        )
        .unwrap();
    let mut ev = table.evaluator();
    let rv = ray_vars(&hit, DVec3::new(0.0, 0.0, -1.0), hit.t);
    let b = table.resolve(hit.material, &rv, hit.object_to_world.as_ref(), &mut ev);
    // At the sphere's top (0, 0, 1): Px = 0, frac(0) - .5 < 0: r = .25; Py = 0.
    assert_eq!(b[0].material, mat(&scene, "red"));
    assert!(
        rgb_close(b[0].pattern, Rgb::new(0.25, 0.5, 0.0)),
        "{:?}",
        b[0]
    );
    assert!((rv.point - DVec3::Z).length() < 1e-9);
}

#[test]
fn mixpict_coefficient_from_the_picture() {
    let dir = tempfile::tempdir().unwrap();
    let mut pic = crate::picture::Picture::new(2, 2);
    // Grey levels: top row .5 .5, bottom row .25 .75.
    for (px, v) in pic.pixels.iter_mut().zip([0.5f32, 0.5, 0.25, 0.75]) {
        *px = [v; 3];
    }
    pic.write(dir.path().join("m.hdr")).unwrap();
    let text = "
void plastic red
0
0
5 1 0 0 0 0
void plastic blue
0
0
5 0 0 1 0 0
void mixpict mp
7 red blue grey m.hdr . Px Py
0
0
";
    let scene = load_str(text, "t.rad", &LoadOptions::default()).unwrap();
    let table = compile_with(&scene, dir.path());
    let mut ev = table.evaluator();
    // grey's weights sum to 1, so the coefficient is the grey level; RGBE keeps 8 bits
    // of mantissa: 1% tolerance.
    for (x, want) in [(0.0, 0.25), (1.0, 0.75), (0.5, 0.5)] {
        let b = table.resolve(at(&scene, "mp"), &point(x, 0.0, 0.0), None, &mut ev);
        assert_eq!(b[0].material, mat(&scene, "red"));
        assert!((b[0].weight - want).abs() < 0.01 * want, "x {x}: {b:?}");
        assert!((b[0].weight + b[1].weight - 1.0).abs() < 1e-12);
    }
}
