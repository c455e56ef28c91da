//! Numerical extremes through the whole programs (issue 9): one scene at scales 1e-3 and
//! 1e5, sources from 1e-6 to 1e9 in one scene, light at grazing incidence, rays starting
//! on a surface, and a map whose photons all lie in one tiny patch. The store-level
//! extremes (k larger than the map, split planes, 2^32+ photon arithmetic) are in
//! storage/tests/extremes.rs and src/gather/tests.rs.

use crate::common::{output_text, run_ok};
use radphoton_storage::{CacheOptions, PhotonMap};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Output;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");
const PVALUE: &str = env!("CARGO_BIN_EXE_pvalue");
const GENBOX: &str = env!("CARGO_BIN_EXE_genbox");
const XFORM: &str = env!("CARGO_BIN_EXE_xform");

/// Compiles `name.rad` (already in `dir`) to `name.oct`.
fn oconv(dir: &Path, name: &str) {
    let out = run_ok(OCONV, &[&format!("{name}.rad")], b"", dir);
    std::fs::write(dir.join(format!("{name}.oct")), &out.stdout).unwrap();
}

/// The first number of every output line (rtrace -h: one record per line).
fn values(out: &Output) -> Vec<f64> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

fn rtrace(dir: &Path, args: &[&str], input: &str) -> Vec<f64> {
    values(&run_ok(RTRACE, args, input.as_bytes(), dir))
}

fn genbox(dir: &Path, args: &[&str]) -> String {
    String::from_utf8_lossy(&run_ok(GENBOX, args, b"", dir).stdout).into_owned()
}

/// A closed grey room (1 m cube, inward walls) with a ceiling light panel and a block on
/// the floor casting shadows.
fn room(dir: &Path) -> String {
    let mut s = String::from(
        "void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
         void light lum\n0\n0\n3 10 10 10\n\
         lum polygon panel\n0\n0\n12 .4 .4 .999 .4 .6 .999 .6 .6 .999 .6 .4 .999\n",
    );
    s += &genbox(dir, &["grey", "room", "1", "1", "1", "-i"]);
    let block = genbox(dir, &["grey", "block", ".3", ".3", ".3"]);
    std::fs::write(dir.join("block.rad"), block).unwrap();
    s += &String::from_utf8_lossy(
        &run_ok(XFORM, &["-t", ".2", ".5", "0", "block.rad"], b"", dir).stdout,
    );
    s
}

/// Sensors on the floor (facing up) and one wall (facing in), at scale `s`.
fn room_sensors(s: f64) -> String {
    let mut v = String::new();
    for i in 0..5 {
        for j in 0..5 {
            let (x, y) = (0.1 + 0.2 * i as f64, 0.1 + 0.2 * j as f64);
            v += &format!("{} {} {} 0 0 1\n", x * s, y * s, 1e-4 * s);
            v += &format!("{} {} {} -1 0 0\n", 0.9999 * s, x * s, y * s);
        }
    }
    v
}

fn picture_values(dir: &Path, pic: &str) -> Vec<f64> {
    let out = run_ok(PVALUE, &["-h", "-H", "-d", "-b", pic], b"", dir);
    values(&out)
}

/// The same room at 1e-3 and 1e5 (xform -s): mkpmap with the same seed traces the same
/// photon paths scaled, so rtrace -I (final gather, -ab 1) and rpict (the photons seen
/// directly, -ab -1) give the same irradiance and picture (the
/// light's radiance is scale-free; the photons' flux grows as s^2 and their density
/// falls as 1/s^2; the automatic search radius scales with the map's spread).
#[test]
fn one_scene_at_scales_1e_minus_3_and_1e5_gives_the_same_values() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("base.rad"), room(d)).unwrap();
    let mut sensor_values = Vec::new();
    let mut pictures = Vec::new();
    let mut fluxes = Vec::new();
    for (name, s) in [("small", 1e-3), ("big", 1e5)] {
        let scaled = run_ok(XFORM, &["-s", &s.to_string(), "base.rad"], b"", d);
        std::fs::write(d.join(format!("{name}.rad")), &scaled.stdout).unwrap();
        oconv(d, name);
        let oct = format!("{name}.oct");
        let map = format!("{name}.gpm");
        run_ok(MKPMAP, &["-apg", &map, "4k", "-n", "2", &oct], b"", d);
        let m = PhotonMap::open(d.join(&map), CacheOptions { budget_bytes: 0 }).unwrap();
        fluxes.push(m.header().average_flux_grey() * m.header().photon_count as f64);
        let gather = [
            "-h", "-I", "-aa", "0", "-ab", "1", "-ad", "32", "-ap", &map, "30", &oct,
        ];
        sensor_values.push(rtrace(d, &gather, &room_sensors(s)));
        let vp = format!("{} {} {}", 0.5 * s, 0.02 * s, 0.5 * s);
        let vp: Vec<&str> = vp.split(' ').collect();
        let pic = format!("{name}.hdr");
        let args = [
            "-x", "64", "-y", "64", "-ps", "1", "-vp", vp[0], vp[1], vp[2], "-vd", "0", "1", "0",
            "-vu", "0", "0", "1", "-vh", "80", "-vv", "80", "-aa", "0", "-ab", "-1", "-ap", &map,
            "30", "-o", &pic, &oct,
        ];
        run_ok(RPICT, &args, b"", d);
        pictures.push(picture_values(d, &pic));
    }
    // Same seed, same paths: what differs is rounding, where a path or gather ray grazes an
    // edge or two photons tie in distance. Two independent maps (seeds 1 and 7) differ by
    // 10.8 % at the worst sensor and 2.7 % RMS (0.4 % on the mean of 50): the tolerances,
    // 3 % per sensor or pixel and 0.1 % on the mean, are well below that, so a scale
    // dependence (an absolute epsilon, a radius that does not scale) would show.
    // The map's stored flux scales as s^2 (1e16 between the two), to f32 precision.
    let ratio = fluxes[1] / fluxes[0] / 1e16;
    assert!((ratio - 1.0).abs() < 1e-4, "flux ratio {ratio}: {fluxes:?}");
    let compare = |a: &[f64], b: &[f64], what: &str, tol_mean: f64, tol_each: f64| {
        assert_eq!(a.len(), b.len(), "{what}");
        assert!(!a.is_empty(), "{what}");
        let (ma, mb) = (mean(a), mean(b));
        assert!(ma.is_finite() && ma > 0.0, "{what}: mean {ma}");
        assert!(
            (ma / mb - 1.0).abs() < tol_mean,
            "{what}: means {ma} vs {mb}"
        );
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / (0.5 * (x + y)).max(0.05 * ma))
            .fold(0.0, f64::max);
        assert!(
            worst < tol_each,
            "{what}: worst relative difference {worst}"
        );
        eprintln!("{what}: means {ma} {mb}, worst {worst}");
    };
    compare(
        &sensor_values[0],
        &sensor_values[1],
        "rtrace -I",
        1e-3,
        0.03,
    );
    compare(&pictures[0], &pictures[1], "rpict", 1e-3, 0.03);
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// A light panel's flux: radiance x pi x area (0.2 m x 0.2 m).
fn panel_flux(radiance: f64) -> f64 {
    radiance * PI * 0.04
}

/// Four closed rooms 10 m apart lit by panels of radiance 1e9, 3e8, 1 and 1e-6: mkpmap
/// and rtrace keep every value finite, the direct map's header carries the total flux,
/// and each room's irradiance follows its source.
#[test]
fn sources_from_1e_minus_6_to_1e9_in_one_scene() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let radiances = [1e9, 3e8, 1.0, 1e-6];
    let mut scene = String::from("void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n");
    std::fs::write(
        d.join("walls.rad"),
        genbox(d, &["grey", "room", "1", "1", "1", "-i"]),
    )
    .unwrap();
    for (i, l) in radiances.iter().enumerate() {
        let x = 10.0 * i as f64;
        scene += &format!(
            "void light lum{i}\n0\n0\n3 {l:e} {l:e} {l:e}\n\
             lum{i} polygon panel{i}\n0\n0\n12 {a} .4 .999 {a} .6 .999 {b} .6 .999 {b} .4 .999\n",
            a = x + 0.4,
            b = x + 0.6
        );
        let t = x.to_string();
        scene += &String::from_utf8_lossy(
            &run_ok(XFORM, &["-t", &t, "0", "0", "walls.rad"], b"", d).stdout,
        );
    }
    std::fs::write(d.join("rooms.rad"), scene).unwrap();
    oconv(d, "rooms");
    run_ok(
        MKPMAP,
        &[
            "-apg",
            "g.gpm",
            "4k",
            "-apd",
            "d.pmap",
            "4k",
            "-n",
            "2",
            "rooms.oct",
        ],
        b"",
        d,
    );
    // Every emitted path stores its first hit (closed rooms, diffuse walls), so the direct
    // map holds the scene's whole flux, to the photons' RGBE flux rounding (<= 0.39 %).
    let total: f64 = radiances.iter().map(|l| panel_flux(*l)).sum();
    let h = PhotonMap::open(d.join("d.pmap"), CacheOptions { budget_bytes: 0 })
        .unwrap()
        .header()
        .clone();
    let stored = h.average_flux_grey() * h.photon_count as f64;
    assert!(
        (stored / total - 1.0).abs() < 0.004,
        "direct map flux {stored} vs {total}"
    );
    let g = PhotonMap::open(d.join("g.gpm"), CacheOptions { budget_bytes: 0 })
        .unwrap()
        .header()
        .clone();
    assert!(
        g.average_flux.iter().all(|f| f.is_finite() && *f > 0.0),
        "{g:?}"
    );

    let sensors = |room: usize| {
        let mut v = String::new();
        for i in 0..5 {
            for j in 0..5 {
                let (x, y) = (0.1 + 0.2 * i as f64, 0.1 + 0.2 * j as f64);
                v += &format!("{} {y} 0.0001 0 0 1\n", x + 10.0 * room as f64);
            }
        }
        v
    };
    // -dt 0: every source's shadow is tested. With RADIANCE's default threshold the
    // occluded bright sources of the other rooms are first in line, and the untested
    // remainder is estimated from their (zero) visibility, which differs room by room.
    let gather = [
        "-h",
        "-I",
        "-dt",
        "0",
        "-aa",
        "0",
        "-ab",
        "1",
        "-ad",
        "32",
        "-ap",
        "g.gpm",
        "30",
        "rooms.oct",
    ];
    let direct = ["-h", "-I", "-dt", "0", "-aa", "0", "-ab", "0", "rooms.oct"];
    let mut with = Vec::new();
    let mut alone = Vec::new();
    for (room, radiance) in radiances.iter().enumerate() {
        let s = sensors(room);
        let w = rtrace(d, &gather, &s);
        let a = rtrace(d, &direct, &s);
        assert_eq!(w.len(), 25);
        for v in w.iter().chain(&a) {
            assert!(v.is_finite() && *v >= 0.0, "room {room}: {v}");
        }
        with.push(mean(&w) / radiance);
        alone.push(mean(&a) / radiance);
    }
    // The direct part is the same calculation in each (translated) room: per unit radiance
    // equal to rounding.
    for (room, a) in alone.iter().enumerate() {
        assert!(
            (a / alone[0] - 1.0).abs() < 1e-6,
            "direct per radiance {alone:?} (room {room})"
        );
    }
    // The two bright rooms share the photons by flux (77 % and 23 %: 3000 and 900), so
    // their irradiance per radiance agrees within the map's noise: the mean of 25 sensors
    // from a 4k map varies by 0.4 % between seeds (measured in the scale test's room), at
    // 900 photons by about 0.8 %; tolerance 3 sd of the difference, 3 %.
    assert!(
        (with[1] / with[0] - 1.0).abs() < 0.03,
        "bright rooms {with:?}"
    );
    assert!(
        with[0] > alone[0] * 1.05,
        "indirect light missing: {with:?} {alone:?}"
    );
    // The dim rooms hold about 1e-9 of the flux, so no photon: their indirect light is the
    // final gather's one bounce (the photons that would carry the rest are below 1e-9 of
    // the scene's), the same per radiance in both, and no more than the bright rooms'.
    assert!((with[3] / with[2] - 1.0).abs() < 1e-6, "dim rooms {with:?}");
    assert!(
        with[2] >= alone[2] && with[2] <= with[0],
        "{with:?} {alone:?}"
    );
    // Pictures (RGBE, 8-bit mantissas): looking up at the 1e9 and the 1e-6 panels from
    // each room's floor, the brightest pixel is the panel's radiance to the mantissa's
    // rounding (0.4 %), and nothing overflows.
    for (room, l) in [(0usize, 1e9), (3, 1e-6)] {
        let x = (10.0 * room as f64 + 0.5).to_string();
        let pic = format!("up{room}.hdr");
        let args = [
            "-x",
            "16",
            "-y",
            "16",
            "-vp",
            &x,
            ".5",
            ".1",
            "-vd",
            "0",
            "0",
            "1",
            "-vu",
            "0",
            "1",
            "0",
            "-vh",
            "60",
            "-vv",
            "60",
            "-ab",
            "0",
            "-o",
            &pic,
            "rooms.oct",
        ];
        run_ok(RPICT, &args, b"", d);
        let v = picture_values(d, &pic);
        assert_eq!(v.len(), 256);
        // (The ceiling around the panel has no direct light: black at -ab 0.)
        assert!(
            v.iter().all(|p| p.is_finite() && *p >= 0.0),
            "room {room}: {v:?}"
        );
        let max = v.iter().cloned().fold(0.0, f64::max);
        assert!(
            (max / l - 1.0).abs() < 0.004,
            "room {room}: brightest {max} vs {l}"
        );
    }
}

/// A small spherical lamp 5 cm over a grey disc: at sensors out to 3 m the light arrives
/// within 1 to 6 degrees of the plane. Irradiance (exact for a sphere above the plane):
/// `pi L (a/r)^2 cos theta`; the disc's direct photons over rings follow the flux the
/// same law gives: `Phi/2 h (1/r1 - 1/r2)` between distances r1 and r2 from the lamp.
#[test]
fn light_at_grazing_incidence() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (l, a, h, big_r) = (1000.0, 0.01, 0.05, 5.0);
    let scene = format!(
        "void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
         grey ring ground\n0\n0\n8 0 0 0 0 0 1 0 {big_r}\n\
         void light lum\n0\n0\n3 {l} {l} {l}\n\
         lum sphere lamp\n0\n0\n4 0 0 {h} {a}\n"
    );
    std::fs::write(d.join("graze.rad"), scene).unwrap();
    oconv(d, "graze");
    let mut input = String::new();
    let mut expected = Vec::new();
    for dist in [0.5, 1.0, 2.0, 3.0] {
        for k in 0..8 {
            let phi = k as f64 * PI / 4.0;
            input += &format!("{} {} 0 0 0 1\n", dist * phi.cos(), dist * phi.sin());
            let r2 = dist * dist + h * h;
            expected.push(PI * l * a * a / r2 * h / r2.sqrt());
        }
    }
    let got = rtrace(d, &["-h", "-I", "-ab", "0", "graze.oct"], &input);
    assert_eq!(got.len(), expected.len());
    // Sampling the lamp's disc varies cos theta linearly across it (by up to +-20 % at
    // 3 m), which averages out over the disc: 2 % per sensor leaves room for one sample's
    // position error, 1 % on the mean of each ring of 8.
    for (ring, (g, e)) in got.chunks(8).zip(expected.chunks(8)).enumerate() {
        for (x, y) in g.iter().zip(e) {
            assert!((x / y - 1.0).abs() < 0.02, "ring {ring}: {x} vs {y}");
        }
    }

    // Photons: the direct map (first hits) over rings of the disc. Every emission hits the
    // disc or escapes; the stored flux in a ring has binomial noise over the E emitted
    // paths, relative sd sqrt((1-p)/(E p)); tolerance 3 sd.
    run_ok(
        MKPMAP,
        &["-apd", "d.pmap", "20k", "-n", "2", "graze.oct"],
        b"",
        d,
    );
    let map = d.join("d.pmap");
    let flux = 4.0 * PI * PI * l * a * a;
    let m = PhotonMap::open(&map, CacheOptions { budget_bytes: 0 }).unwrap();
    let per_photon = m.header().average_flux_grey();
    let emitted = flux / per_photon;
    let reach = |r: f64| (r * r + h * h).sqrt();
    for (r1, r2) in [(0.0, 0.2), (0.2, 1.0), (1.0, big_r)] {
        let p = 0.5 * h * (1.0 / reach(r1) - 1.0 / reach(r2));
        let sd = ((1.0 - p) / (emitted * p)).sqrt();
        let got = ring_flux(&map, r1, r2) / flux;
        assert!(
            (got / p - 1.0).abs() < 3.0 * sd + 0.004,
            "ring {r1}..{r2}: {got} of the flux vs {p} (sd {sd})"
        );
    }
}

fn ring_flux(map: &Path, r1: f64, r2: f64) -> f64 {
    let m = PhotonMap::open(map, CacheOptions { budget_bytes: 0 }).unwrap();
    let mut sum = 0.0;
    m.for_each_photon(|p| {
        let r = (p.pos[0] * p.pos[0] + p.pos[1] * p.pos[1]).sqrt();
        if (r1..r2).contains(&r) {
            sum += p.flux[0] as f64;
        }
    })
    .unwrap();
    sum
}

/// Rays that start exactly on a surface (a grey plane z = 0, a spherical lamp above): the
/// surface must not hit itself, whichever way the ray leaves.
#[test]
fn rays_starting_on_a_surface() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (l, a, h) = (100.0, 0.1, 1.0);
    let scene = format!(
        "void plastic grey\n0\n0\n5 .5 .5 .5 0 0\n\
         grey polygon floor\n0\n0\n12 -5 -5 0 5 -5 0 5 5 0 -5 5 0\n\
         void light lum\n0\n0\n3 {l} {l} {l}\n\
         lum sphere lamp\n0\n0\n4 0 0 {h} {a}\n"
    );
    std::fs::write(d.join("on.rad"), scene).unwrap();
    oconv(d, "on");
    // Up at the lamp from a point of the plane: the lamp's radiance at the distance to its
    // surface; down through the plane: nothing (black, infinite distance).
    let x: f64 = 0.3;
    let r = (x * x + h * h).sqrt();
    let input = format!("{x} 0 0 {} 0 {}\n{x} 0 0 0 0 -1\n", -x / r, h / r);
    let out = run_ok(
        RTRACE,
        &["-h", "-ovL", "-ab", "0", "on.oct"],
        input.as_bytes(),
        d,
    );
    let rows: Vec<Vec<f64>> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| {
            l.split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 2, "{}", output_text(&out));
    assert!((rows[0][0] / l - 1.0).abs() < 1e-6, "up: {:?}", rows[0]);
    assert!((rows[0][3] - (r - a)).abs() < 1e-6, "up: {:?}", rows[0]);
    assert_eq!(&rows[1][..3], &[0.0, 0.0, 0.0], "down: {:?}", rows[1]);
    assert!(rows[1][3] > 1e9 || rows[1][3] == 0.0, "down: {:?}", rows[1]);
    // Irradiance at the same point: facing up, the lamp's pi L (a/r)^2 cos theta (to the
    // lamp's sampling, 1 %); facing down, no light (the plane does not shade itself
    // either way, and the lamp is behind).
    let input = format!("{x} 0 0 0 0 1\n{x} 0 0 0 0 -1\n");
    let e = rtrace(d, &["-h", "-I", "-ab", "0", "on.oct"], &input);
    let expected = PI * l * (a / r).powi(2) * h / r;
    assert!((e[0] / expected - 1.0).abs() < 0.01, "{e:?} vs {expected}");
    assert_eq!(e[1], 0.0, "{e:?}");
}

/// A lamp inside a grey sphere of radius 4e-5 m placed 1 km from the origin: every photon
/// lies within 8e-5 m of one point (1e-7 of its coordinates; oconv, as RADIANCE, refuses
/// spheres of radius up to FTINY = 1e-6, so the lamp is 2e-6). The furnace's analytic
/// indirect irradiance `E_d rho / (1 - rho)` still comes out, and a sensor far outside sees
/// nothing and no NaN.
#[test]
fn all_photons_in_one_tiny_patch() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (rho, big_r, lamp_r, l) = (0.5, 4e-5, 2e-6, 100.0);
    let c = [1000.0, -500.0, 250.0];
    let scene = format!(
        "void plastic grey\n0\n0\n5 {rho} {rho} {rho} 0 0\n\
         grey bubble wall\n0\n0\n4 {} {} {} {big_r:e}\n\
         void light lum\n0\n0\n3 {l} {l} {l}\n\
         lum sphere bulb\n0\n0\n4 {} {} {} {lamp_r:e}\n",
        c[0], c[1], c[2], c[0], c[1], c[2]
    );
    std::fs::write(d.join("tiny.rad"), scene).unwrap();
    oconv(d, "tiny");
    run_ok(
        MKPMAP,
        &["-apg", "g.gpm", "5k", "-n", "2", "tiny.oct"],
        b"",
        d,
    );
    let h = PhotonMap::open(d.join("g.gpm"), CacheOptions { budget_bytes: 0 })
        .unwrap()
        .header()
        .clone();
    let span = (0..3)
        .map(|i| h.bounds_max[i] - h.bounds_min[i])
        .fold(0.0, f64::max);
    assert!(
        span > 0.0 && span <= 2.0 * big_r * 1.001,
        "photons span {span}"
    );
    // Sensors on the wall facing the centre (a Fibonacci lattice), then one 1 m away.
    let n = 100;
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut input = String::new();
    for i in 0..n {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let s = (1.0 - z * z).sqrt();
        let p = [
            s * (golden * i as f64).cos(),
            s * (golden * i as f64).sin(),
            z,
        ];
        let q: Vec<f64> = (0..3).map(|k| c[k] + 0.9999 * big_r * p[k]).collect();
        input += &format!("{} {} {} {} {} {}\n", q[0], q[1], q[2], -p[0], -p[1], -p[2]);
    }
    input += &format!("{} {} {} 0 0 1\n", c[0] + 1.0, c[1], c[2]);
    let with = rtrace(
        d,
        &[
            "-h", "-I", "-aa", "0", "-ab", "-1", "-ap", "g.gpm", "50", "tiny.oct",
        ],
        &input,
    );
    let direct = rtrace(d, &["-h", "-I", "-aa", "0", "-ab", "0", "tiny.oct"], &input);
    assert_eq!(with.len(), n + 1);
    assert!(
        with.iter().chain(&direct).all(|v| v.is_finite()),
        "{with:?}"
    );
    assert_eq!(with[n], 0.0, "outside the sphere");
    let e_d = l * PI * (lamp_r / big_r).powi(2);
    // The direct part alone: exact to the lamp's sampling (1 %).
    assert!(
        (mean(&direct[..n]) / e_d - 1.0).abs() < 0.01,
        "direct {} vs {e_d}",
        mean(&direct[..n])
    );
    // The photons: each estimate's relative sd 1/sqrt(49) = 14 %, over 100 sensors 1.4 %;
    // the map's flux noise sqrt(2/5k) = 2 %; RGBE flux rounding 0.39 %: 3 sd + 0.39 % = 8 %.
    let indirect: Vec<f64> = with[..n].iter().zip(&direct).map(|(w, a)| w - a).collect();
    let expected = e_d * rho / (1.0 - rho);
    let m = mean(&indirect);
    assert!(
        (m / expected - 1.0).abs() < 0.08,
        "indirect {m} vs {expected}"
    );
}

/// `rpict -t`: every progress report, not only the last, ends with the photon statistics
/// (manual 5.3), the counts growing as the render goes.
#[test]
fn progress_reports_carry_the_photon_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("room.rad"), room(d)).unwrap();
    oconv(d, "room");
    run_ok(MKPMAP, &["-apg", "g.gpm", "2k", "room.oct"], b"", d);
    let args = [
        "-x", "16", "-y", "16", "-t", "0.000001", "-vp", ".5", ".02", ".5", "-vd", "0", "1", "0",
        "-vu", "0", "0", "1", "-ab", "-1", "-ap", "g.gpm", "20", "-o", "t.hdr", "room.oct",
    ];
    let out = run_ok(RPICT, &args, b"", d);
    let err = String::from_utf8_lossy(&out.stderr);
    let counts: Vec<u64> = err
        .lines()
        .filter(|l| l.contains("global photons/estimate"))
        .filter_map(|l| {
            let n = l.split('(').nth(1)?.split(' ').next()?;
            n.parse().ok()
        })
        .collect();
    let reports = err.lines().filter(|l| l.contains(" rays, ")).count();
    assert!(reports >= 2, "{err}");
    assert_eq!(counts.len(), reports, "{err}");
    assert!(
        counts.windows(2).all(|w| w[0] <= w[1]) && counts[0] < counts[reports - 1],
        "{err}"
    );
}
