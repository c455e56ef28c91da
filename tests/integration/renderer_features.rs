//! The RADIANCE Classic features added to the renderer after its first version, through the
//! programs: virtual sources through mirrors (`-dr`), the view's fore and aft clipping
//! (`-vo`, `-va`) for every view type, ambient super-sampling (`-as`) and rtrace's
//! mirrored/unmirrored outputs (`-o r x R X`).

use crate::rtrace::scene_octree;
use radphoton::picture::Picture;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Output;

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");

fn run(exe: &str, args: &[&str], input: &[u8], dir: &Path) -> Output {
    let out = crate::common::run_tool_with_input(exe, args, input, dir);
    assert!(
        out.status.success(),
        "{exe} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

use crate::common::numbers;

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: got {got}, want {want} (rel tol {rel})"
    );
}

// ---------------------------------------------------------------------------------------
// -dr: a bulb over a mirror floor, seen from a diffuse ceiling.

const R: f64 = 0.02;
const L: f64 = 100.0;
const RHO: f64 = 0.9;

fn mirror_scene() -> String {
    format!(
        "void light lamp 0 0 3 {L} {L} {L}\nlamp sphere bulb 0 0 4 0 0 1 {R}\n\
         void mirror silver 0 0 3 {RHO} {RHO} {RHO}\n\
         silver polygon floor 0 0 12 -20 -20 0 20 -20 0 20 20 0 -20 20 0\n\
         void plastic white 0 0 5 .7 .7 .7 0 0\n\
         white polygon ceiling 0 0 12 -20 -20 2 -20 20 2 20 20 2 20 -20 2\n"
    )
}

/// Irradiance from a sphere of radiance L and radius R at squared distance d2, cosine cos.
fn sphere_e(d2: f64, cos: f64) -> f64 {
    L * PI * R * R * cos / d2
}

#[test]
fn mirror_image_lights_the_ceiling_with_dr_1_only() {
    let (dir, _) = scene_octree(&mirror_scene());
    // Sensor points just under the ceiling, facing down (rtrace -I), and the ceiling seen
    // from below (rtrace -i, the irradiance at the surface hit).
    let xs = [0.4, 1.0, 2.5];
    let mut sensors = String::new();
    let mut rays = String::new();
    for x in xs {
        sensors += &format!("{x} 0 1.999 0 0 -1\n");
        rays += &format!("{x} 0 1.5 0 0 1\n");
    }
    for (mode, input) in [("-I", &sensors), ("-i", &rays)] {
        for dr in ["0", "1"] {
            let out = run(
                RTRACE,
                &["-h", mode, "-ab", "0", "-dt", "0", "-dr", dr, "scene.oct"],
                input.as_bytes(),
                dir.path(),
            );
            let got = numbers(&out);
            assert_eq!(got.len(), xs.len());
            for (x, v) in xs.iter().zip(&got) {
                let h = 2.0 - 1.0; // bulb to ceiling
                let direct = sphere_e(h * h + x * x, h / (h * h + x * x).sqrt());
                let hi = 2.0 + 1.0; // image (z = -1) to ceiling
                let image = RHO * sphere_e(hi * hi + x * x, hi / (hi * hi + x * x).sqrt());
                let want = if dr == "1" { direct + image } else { direct };
                // Tolerance: the sphere as a point (r^2/(4 d^2) < 1e-4) and its cosine
                // taken at the centre (about r/d = 2%, averaging to far less).
                close(v[0], want, 3e-3, &format!("{mode} -dr {dr} at x = {x}"));
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// -vo, -va: glowing walls at distances 5 (radiance 1) and 10 (radiance 2) ahead.

const WALLS: &str = "\
void glow one 0 0 4 1 1 1 0
one polygon near 0 0 12 -100 5 -100 100 5 -100 100 5 100 -100 5 100
void glow two 0 0 4 2 2 2 0
two polygon far 0 0 12 -200 10 -200 200 10 -200 200 10 200 -200 10 200
";

/// Renders a 33 x 33 picture (every pixel traced) looking along +y from the origin.
fn walls(view: &[&str]) -> Picture {
    let (dir, _) = scene_octree(WALLS);
    let mut args = vec![
        "-vp", "0", "0", "0", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-x", "33", "-y", "33",
        "-pa", "0", "-ps", "1", "-pj", "0", "-ab", "0", "-o", "out.hdr",
    ];
    args.extend_from_slice(view);
    args.push("scene.oct");
    run(RPICT, &args, b"", dir.path());
    let pic = Picture::read(dir.path().join("out.hdr")).unwrap();
    assert_eq!((pic.width, pic.height), (33, 33));
    pic
}

/// The middle row's values at the given columns.
fn row(pic: &Picture, cols: &[usize]) -> Vec<f64> {
    cols.iter().map(|&c| pic.pixel(c, 16)[0] as f64).collect()
}

fn assert_row(pic: &Picture, cols: &[usize], want: &[f64], what: &str) {
    let got = row(pic, cols);
    for ((c, g), w) in cols.iter().zip(&got).zip(want) {
        // RGBE keeps 8 bits of mantissa and reads back at the middle of its step (1/256
        // relative); 0 stays 0.
        assert!(
            (g - w).abs() <= w / 128.0 + 1e-9,
            "{what}: column {c}: got {g}, want {w} (row {got:?})"
        );
    }
}

#[test]
fn aft_plane_is_a_plane_for_perspective_and_parallel_views() {
    // Perspective, 90 degrees: the edge columns look 44 degrees off axis, where the near
    // wall is 5 / cos(44) = 6.9 away, but the aft plane at 6 is flat: all of the wall shows.
    let cols = [0, 8, 16, 24, 32];
    let pic = walls(&["-vtv", "-vh", "90", "-vv", "90", "-va", "6"]);
    assert_row(&pic, &cols, &[1.0; 5], "-vtv -va 6");
    let pic = walls(&["-vtv", "-vh", "90", "-vv", "90", "-va", "4"]);
    assert_row(&pic, &cols, &[0.0; 5], "-vtv -va 4");
    // Beyond the far wall: nothing is hit before the aft plane only where there is nothing.
    let pic = walls(&["-vtv", "-vh", "90", "-vv", "90", "-va", "12"]);
    assert_row(&pic, &cols, &[1.0; 5], "-vtv -va 12");
    let pic = walls(&["-vtl", "-vh", "10", "-vv", "10", "-va", "6"]);
    assert_row(&pic, &cols, &[1.0; 5], "-vtl -va 6");
    let pic = walls(&["-vtl", "-vh", "10", "-vv", "10", "-va", "4"]);
    assert_row(&pic, &cols, &[0.0; 5], "-vtl -va 4");
}

#[test]
fn fore_plane_is_a_plane_for_perspective_and_parallel_views() {
    let cols = [0, 8, 16, 24, 32];
    // Rays start on the plane 6 ahead: past the near wall everywhere.
    let pic = walls(&["-vtv", "-vh", "150", "-vv", "150", "-vo", "6"]);
    assert_row(&pic, &cols, &[2.0; 5], "-vtv -vo 6");
    let pic = walls(&["-vtl", "-vh", "10", "-vv", "10", "-vo", "6"]);
    assert_row(&pic, &cols, &[2.0; 5], "-vtl -vo 6");
    let pic = walls(&["-vtv", "-vh", "150", "-vv", "150", "-vo", "4"]);
    assert_row(&pic, &cols, &[1.0; 5], "-vtv -vo 4");
    // Between the planes there is nothing: black.
    let pic = walls(&["-vtv", "-vh", "90", "-vv", "90", "-vo", "6", "-va", "8"]);
    assert_row(&pic, &cols, &[0.0; 5], "-vtv -vo 6 -va 8");
}

#[test]
fn clipping_is_a_sphere_for_fisheyes_and_a_cylinder_for_panoramas() {
    // Angular fisheye, 180 degrees: column c looks pi |(c + 0.5)/33 - 0.5| off axis.
    // Column 8: 43.6 degrees, the near wall 6.9 away; column 12: 21.8 degrees, 5.4 away;
    // column 2: 76 degrees.
    let pic = walls(&["-vta", "-vh", "180", "-vv", "180", "-va", "6"]);
    assert_row(
        &pic,
        &[8, 12, 16, 20, 24],
        &[0.0, 1.0, 1.0, 1.0, 0.0],
        "-vta -va 6",
    );
    // The fore sphere of radius 6: past the wall up to 33.6 degrees off axis; at column 2
    // the ray starts 6 cos(76) = 1.45 ahead and meets the near wall.
    let pic = walls(&["-vta", "-vh", "180", "-vv", "180", "-vo", "6"]);
    assert_row(&pic, &[2, 12, 16], &[1.0, 2.0, 2.0], "-vta -vo 6");
    // Hemispherical, 180 degrees: sin(theta) = 2 |(c + 0.5)/33 - 0.5|; column 4: 46.6
    // degrees (7.3 away), column 10: 21.8 degrees.
    let pic = walls(&["-vth", "-vh", "180", "-vv", "180", "-va", "6"]);
    assert_row(
        &pic,
        &[4, 10, 16, 22, 28],
        &[0.0, 1.0, 1.0, 1.0, 0.0],
        "-vth -va 6",
    );
    // Cylindrical panorama, 180 degrees across: column 8 looks 43.6 degrees aside.
    let pic = walls(&["-vtc", "-vh", "180", "-vv", "40", "-va", "6"]);
    assert_row(
        &pic,
        &[8, 12, 16, 20, 24],
        &[0.0, 1.0, 1.0, 1.0, 0.0],
        "-vtc -va 6",
    );
    // Planisphere (stereographic): the centre sees the wall at 5.
    let pic = walls(&["-vts", "-vh", "120", "-vv", "120", "-va", "6"]);
    assert_row(&pic, &[16], &[1.0], "-vts -va 6");
    let pic = walls(&["-vts", "-vh", "120", "-vv", "120", "-va", "4"]);
    assert_row(&pic, &[16], &[0.0], "-vts -va 4");
}

#[test]
fn aft_plane_hides_the_sky_and_what_lies_past_invisible_surfaces() {
    // A distant glow all round: seen without aft clipping, black with it (rpict.1: "the
    // only way to see infinitely distant objects such as the sky").
    let sky = "void glow skyglow 0 0 4 3 3 3 0\nskyglow source sky 0 0 4 0 1 0 360\n";
    let (dir, _) = scene_octree(sky);
    let view = [
        "-vp", "0", "0", "0", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-vh", "60", "-vv", "60",
        "-x", "9", "-y", "9", "-ps", "1", "-ab", "0",
    ];
    for (aft, want) in [(None, 3.0), (Some("100"), 0.0)] {
        let mut args = view.to_vec();
        if let Some(a) = aft {
            args.extend_from_slice(&["-va", a]);
        }
        args.extend_from_slice(&["-o", "sky.hdr", "scene.oct"]);
        run(RPICT, &args, b"", dir.path());
        let pic = Picture::read(dir.path().join("sky.hdr")).unwrap();
        let v = pic.pixel(4, 4)[0] as f64;
        assert!(
            (v - want).abs() <= want / 128.0,
            "-va {aft:?}: got {v}, want {want}"
        );
    }
    // With -bv- a plastic wall at 3 whose back faces us lets view rays through: with the
    // aft plane at 4 they then find nothing before it (black), at 6 the near wall.
    let back = format!(
        "{WALLS}void plastic grey 0 0 5 .5 .5 .5 0 0\n\
         grey polygon screen 0 0 12 -100 3 -100 -100 3 100 100 3 100 100 3 -100\n"
    );
    let (dir, _) = scene_octree(&back);
    for (aft, want) in [("4", 0.0), ("6", 1.0)] {
        let mut args = view.to_vec();
        args.extend_from_slice(&["-bv-", "-va", aft, "-o", "back.hdr", "scene.oct"]);
        run(RPICT, &args, b"", dir.path());
        let pic = Picture::read(dir.path().join("back.hdr")).unwrap();
        let v = pic.pixel(4, 4)[0] as f64;
        assert!(
            (v - want).abs() <= want / 128.0,
            "-bv- -va {aft}: got {v}, want {want}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// rtrace -o r x R X: a half-silvered view of a glowing wall.

/// A mirror (reflectance 0.5) at x = 2 facing -x and a glowing wall (radiance 4) at x = -3
/// facing +x.
const MIRROR_ROOM: &str = "\
void mirror half 0 0 3 .5 .5 .5
half polygon glass_wall 0 0 12 2 -10 -10 2 -10 10 2 10 10 2 10 -10
void glow bright 0 0 4 4 4 4 0
bright polygon wall 0 0 12 -3 -10 -10 -3 10 -10 -3 10 10 -3 -10 10
";

#[test]
fn mirrored_and_unmirrored_values_and_lengths() {
    let (dir, _) = scene_octree(MIRROR_ROOM);
    let rays = "0 0 0 1 0 0\n0 0 0 -1 0 0\n0 0 0 0 0 1\n";
    let out = run(
        RTRACE,
        &["-h", "-ab", "0", "-ovrxRXL", "scene.oct"],
        rays.as_bytes(),
        dir.path(),
    );
    let got = numbers(&out);
    let fhuge = 1e10;
    // v r x R X L. Into the mirror: everything is mirrored; the mirrored length runs on
    // past the flat mirror to the wall (2 + 5); the unmirrored one stops at the mirror.
    let want: [Vec<f64>; 3] = [
        vec![2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 7.0, 2.0, 2.0],
        // At the wall: nothing mirrored, R is FHUGE, X the distance.
        vec![4.0, 4.0, 4.0, 0.0, 0.0, 0.0, 4.0, 4.0, 4.0, fhuge, 3.0, 3.0],
        // A miss: nothing, both lengths FHUGE.
        vec![
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, fhuge, fhuge, fhuge,
        ],
    ];
    assert_eq!(got.len(), 3);
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g.len(), w.len(), "ray {k}: {g:?}");
        for (i, (a, b)) in g.iter().zip(w).enumerate() {
            // %e keeps 7 significant digits.
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "ray {k} field {i}: {g:?} vs {w:?}"
            );
        }
    }
}
