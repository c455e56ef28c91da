//! Photon gathering in rtrace and rpict: a furnace sphere with an analytic irradiance, a
//! diffuse box against the Classic renderer, determinism, statistics, and the errors and
//! warnings about the maps.

use crate::common::output_text;
use radphoton_storage::{CacheOptions, PhotonMap};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Output;

const OCONV: &str = env!("CARGO_BIN_EXE_oconv");
const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");
const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");
const PVALUE: &str = env!("CARGO_BIN_EXE_pvalue");
const PMAPTOOL: &str = env!("CARGO_BIN_EXE_pmaptool");

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(exe: &str, args: &[&str], input: &[u8], dir: &Path) -> Output {
    crate::common::run_tool_with_input(exe, args, input, dir)
}

fn octree(dir: &Path, name: &str, scene: &str) -> PathBuf {
    let rad = dir.join(format!("{name}.rad"));
    std::fs::write(&rad, scene).unwrap();
    let out = run(OCONV, &[rad.to_str().unwrap()], b"", dir);
    assert!(out.status.success(), "oconv: {}", output_text(&out));
    let oct = dir.join(format!("{name}.oct"));
    std::fs::write(&oct, &out.stdout).unwrap();
    oct
}

fn mkpmap(dir: &Path, args: &[&str]) {
    let out = run(MKPMAP, args, b"", dir);
    assert!(
        out.status.success(),
        "mkpmap {args:?}: {}",
        output_text(&out)
    );
}

/// Radius and reflectance of the furnace sphere, radius and radiance of its lamp.
const R: f64 = 1.0;
const RHO: f64 = 0.5;
const LAMP_R: f64 = 0.05;
const LAMP_L: f64 = 100.0;

/// A sphere of grey plastic (normals inward) lit by a small spherical lamp at its centre.
fn furnace(dir: &Path) -> PathBuf {
    let scene = format!(
        "void plastic grey\n0\n0\n5 {RHO} {RHO} {RHO} 0 0\n\
         grey bubble wall\n0\n0\n4 0 0 0 {R}\n\
         void light lamp\n0\n0\n3 {LAMP_L} {LAMP_L} {LAMP_L}\n\
         lamp sphere bulb\n0\n0\n4 0 0 0 {LAMP_R}\n"
    );
    octree(dir, "furnace", &scene)
}

/// Direct irradiance on the wall: the lamp's flux (radiance x pi x area) over the sphere.
fn direct_irradiance() -> f64 {
    LAMP_L * PI * 4.0 * PI * LAMP_R * LAMP_R / (4.0 * PI * R * R)
}

/// `n` sensors on the wall facing the centre, evenly spread (a Fibonacci lattice), so the
/// estimates' neighbourhoods barely overlap.
fn sensors(n: usize) -> String {
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut s = String::new();
    for i in 0..n {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let a = golden * i as f64;
        let p = [R * r * a.cos(), R * r * a.sin(), R * z];
        s += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], -p[0], -p[1], -p[2]);
    }
    s
}

fn values(out: &Output) -> Vec<f64> {
    assert!(out.status.success(), "{}", output_text(out));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

/// Photon irradiance at the sensors: rtrace -I with the map visualised directly (-ab -1)
/// minus the direct part alone (-ab 0, the same shadow rays from the same streams).
fn photon_irradiance(dir: &Path, oct: &Path, map: &Path, k: usize, input: &str) -> Vec<f64> {
    let oct = oct.to_str().unwrap();
    let kk = k.to_string();
    let with = values(&run(
        RTRACE,
        &[
            "-h",
            "-I",
            "-aa",
            "0",
            "-ab",
            "-1",
            "-ap",
            map.to_str().unwrap(),
            &kk,
            oct,
        ],
        input.as_bytes(),
        dir,
    ));
    let direct = values(&run(
        RTRACE,
        &["-h", "-I", "-aa", "0", "-ab", "0", oct],
        input.as_bytes(),
        dir,
    ));
    assert_eq!(with.len(), direct.len());
    with.iter().zip(&direct).map(|(a, b)| a - b).collect()
}

/// The irradiance the map itself implies: its photons' flux spread over the sphere (the
/// stored photons are uniform over it by symmetry).
fn map_irradiance(map: &Path) -> f64 {
    let m = PhotonMap::open(map, CacheOptions { budget_bytes: 0 }).unwrap();
    let mut total = 0.0;
    m.for_each_photon(|p| total += p.flux[0] as f64).unwrap();
    total / (4.0 * PI * R * R)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn furnace_sphere_irradiance_within_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    let oct = furnace(dir.path());
    let analytic = direct_irradiance() * RHO / (1.0 - RHO);
    let big = dir.path().join("big.gpm");
    let small = dir.path().join("small.gpm");
    mkpmap(
        dir.path(),
        &["-apg", "big.gpm", "500k", "-n", "2", "furnace.oct"],
    );
    mkpmap(
        dir.path(),
        &["-apg", "small.gpm", "25k", "-n", "2", "furnace.oct"],
    );
    let n = 2000;
    let input = sensors(n);
    let k = 100;
    let e = photon_irradiance(dir.path(), &oct, &big, k, &input);
    let m = mean(&e);
    // The estimator alone, against the map's own flux: relative sd 1/sqrt(k-1) = 10 % per
    // estimate over 2000 nearly independent ones (disc radius 0.04, sensors 0.08 apart):
    // 0.22 %, tolerance 3 sd.
    let own = map_irradiance(&big);
    let est_sd = 1.0 / ((k - 1) as f64).sqrt() / (n as f64).sqrt();
    assert!(
        (m / own - 1.0).abs() < 3.0 * est_sd,
        "estimate {m} vs the map's {own}: {:.3} %",
        100.0 * (m / own - 1.0)
    );
    // Against the analytic value: the map's flux adds its Monte Carlo noise (about one
    // stored photon per emission, variance 2 per emission: sqrt(2/250k) = 0.28 %) and the
    // RGBE rounding of the (nearly constant) photon flux, up to 0.39 % (one half step of an
    // 8-bit mantissa): 3 combined sd + 0.39 % = 1.5 %; the manual's laboratory claim is 1 %,
    // and this count (500k photons, bandwidth 100) meets it.
    let err = m / analytic - 1.0;
    assert!(
        err.abs() < 0.01,
        "irradiance {m} vs analytic {analytic}: {:.3} %",
        100.0 * err
    );
    // Fewer photons (25k at bandwidth 25): the per-estimate error grows as 1/sqrt(k-1),
    // from 10 % to 20 %.
    let rms = |e: &[f64], own: f64| {
        (e.iter().map(|x| (x / own - 1.0).powi(2)).sum::<f64>() / e.len() as f64).sqrt()
    };
    let few = photon_irradiance(dir.path(), &oct, &small, 25, &sensors(400));
    let (rms_big, rms_small) = (rms(&e, own), rms(&few, map_irradiance(&small)));
    assert!(
        rms_big < 0.7 * rms_small && (0.07..0.13).contains(&rms_big),
        "rms error {rms_big} (500k, k 100) vs {rms_small} (25k, k 25)"
    );
}

#[test]
fn furnace_estimates_are_unbiased_across_seeds() {
    let dir = tempfile::tempdir().unwrap();
    let oct = furnace(dir.path());
    let analytic = direct_irradiance() * RHO / (1.0 - RHO);
    let n = 400;
    let k = 40;
    let input = sensors(n);
    let mut against_map = Vec::new();
    let mut against_analytic = Vec::new();
    for seed in 1..=4 {
        let name = format!("s{seed}.gpm");
        let s = seed.to_string();
        mkpmap(
            dir.path(),
            &["-apr", &s, "-apg", &name, "40k", "-n", "2", "furnace.oct"],
        );
        let map = dir.path().join(&name);
        let m = mean(&photon_irradiance(dir.path(), &oct, &map, k, &input));
        against_map.push(m / map_irradiance(&map) - 1.0);
        against_analytic.push(m / analytic - 1.0);
    }
    // Each seed's mean over 400 estimates has relative sd (1/sqrt(39))/sqrt(400) = 0.8 %;
    // four seeds: standard error 0.4 %. The textbook k/(pi r_k^2) would be k/(k-1) - 1 =
    // 2.6 % high.
    let se = 1.0 / ((k - 1) as f64).sqrt() / ((n * 4) as f64).sqrt();
    let bias = mean(&against_map);
    assert!(
        bias.abs() < 3.0 * se,
        "mean signed error {bias} (se {se}): {against_map:?}"
    );
    // End to end the map's flux noise (sqrt(2/20k) = 1 % per seed) and the flux rounding
    // (<= 0.39 %) add: se sqrt(0.4^2 + 0.5^2) = 0.64 %.
    let total = mean(&against_analytic);
    assert!(
        total.abs() < 3.0 * 0.0064 + 0.0039,
        "vs analytic {total}: {against_analytic:?}"
    );
}

#[test]
fn final_gather_is_deterministic_across_threads_and_agrees_with_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let oct = furnace(dir.path());
    mkpmap(
        dir.path(),
        &["-apg", "g.gpm", "25k", "-n", "2", "furnace.oct"],
    );
    let input = sensors(100);
    let args = |n: &'static str| {
        // -dt 0: the final gather's hits are low-weight rays whose shadow tests -dt would
        // skip (see the Classic comparison below).
        vec![
            "-h",
            "-I",
            "-aa",
            "0",
            "-dt",
            "0",
            "-ab",
            "1",
            "-ad",
            "64",
            "-ap",
            "g.gpm",
            "25",
            "-n",
            n,
            "-t",
            "100",
            "furnace.oct",
        ]
    };
    let one = run(RTRACE, &args("1"), input.as_bytes(), dir.path());
    let two = run(RTRACE, &args("2"), input.as_bytes(), dir.path());
    assert!(one.status.success(), "{}", output_text(&one));
    assert_eq!(one.stdout, two.stdout);
    // -t: the manual's statistics line for the global map.
    let err = stderr(&two);
    assert!(
        err.contains("global photons/estimate") && err.contains("% error"),
        "{err}"
    );
    // The final gather's mean over 100 sensors x 64 rays, each ray's estimate of relative sd
    // 1/sqrt(24), agrees with the analytic total within 3 %: the 6400 estimates overlap
    // (their discs are as large as the sensors' spacing), so their sd of 0.26 % is not
    // reached; 3 % also covers the 25k map's flux noise (sqrt(2/12k) = 1.3 %).
    let total = mean(&values(&two));
    let analytic = direct_irradiance() / (1.0 - RHO);
    assert!(
        (total / analytic - 1.0).abs() < 0.03,
        "{total} vs {analytic}"
    );
    let _ = oct;
}

#[test]
fn compressed_maps_larger_than_the_cache_give_the_same_picture() {
    let dir = tempfile::tempdir().unwrap();
    furnace(dir.path());
    // 40k photons in 2 blocks; a 1 KiB budget holds none of them, so every block is
    // decompressed again on each use.
    mkpmap(
        dir.path(),
        &["-apg", "g.gpm", "40k", "-n", "2", "furnace.oct"],
    );
    let o = run(
        PMAPTOOL,
        &["reencode", "--zstd", "3", "g.gpm", "z.gpm"],
        b"",
        dir.path(),
    );
    assert!(o.status.success(), "{}", output_text(&o));
    let input = sensors(200);
    let trace = |map: &str, cache: &str| {
        let a = [
            "-h",
            "-I",
            "-aa",
            "0",
            "-ab",
            "-1",
            "-ap",
            map,
            "40",
            "-aC",
            cache,
            "-n",
            "2",
            "-t",
            "100",
            "furnace.oct",
        ];
        let o = run(RTRACE, &a, input.as_bytes(), dir.path());
        assert!(o.status.success(), "{}", output_text(&o));
        o
    };
    let raw = trace("g.gpm", "1m");
    let tiny = trace("z.gpm", "1kb");
    let roomy = trace("z.gpm", "64mb");
    assert_eq!(raw.stdout, tiny.stdout);
    assert_eq!(raw.stdout, roomy.stdout);
    assert!(
        stderr(&tiny).contains("global photon cache"),
        "{}",
        stderr(&tiny)
    );
}

/// A closed diffuse box (reflectance 0.5 white, red and green side walls) with a square
/// ceiling lamp and a floating square: no specular surface, so the Classic renderer and the
/// photon map see the same light paths.
fn diffuse_box(dir: &Path) -> PathBuf {
    let mut s = String::from(
        "void plastic white\n0\n0\n5 .5 .5 .5 0 0\nvoid plastic red\n0\n0\n5 .6 .1 .1 0 0\n\
         void plastic green\n0\n0\n5 .1 .5 .1 0 0\nvoid light lamp\n0\n0\n3 30 30 30\n",
    );
    let faces: [(&str, [[f64; 3]; 4]); 6] = [
        (
            "white",
            [[0., 0., 0.], [0., 1., 0.], [1., 1., 0.], [1., 0., 0.]],
        ),
        (
            "white",
            [[0., 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 1., 1.]],
        ),
        (
            "white",
            [[0., 0., 0.], [1., 0., 0.], [1., 0., 1.], [0., 0., 1.]],
        ),
        (
            "white",
            [[0., 1., 0.], [0., 1., 1.], [1., 1., 1.], [1., 1., 0.]],
        ),
        (
            "red",
            [[0., 0., 0.], [0., 0., 1.], [0., 1., 1.], [0., 1., 0.]],
        ),
        (
            "green",
            [[1., 0., 0.], [1., 1., 0.], [1., 1., 1.], [1., 0., 1.]],
        ),
    ];
    for (i, (m, f)) in faces.iter().enumerate() {
        s += &format!("{m} polygon wall{i}\n0\n0\n12");
        for v in f {
            s += &format!(" {} {} {}", v[0], v[1], v[2]);
        }
        s += "\n";
    }
    s += "lamp polygon lamp_face\n0\n0\n12 .4 .4 .999 .4 .6 .999 .6 .6 .999 .6 .4 .999\n";
    s += "white polygon block\n0\n0\n12 .3 .3 .3 .3 .6 .3 .6 .6 .3 .6 .3 .3\n";
    octree(dir, "box", &s)
}

fn picture_values(dir: &Path, pic: &str) -> Vec<f64> {
    let out = run(PVALUE, &["-h", "-H", "-d", "-b", pic], b"", dir);
    values(&out)
}

#[test]
fn diffuse_box_picture_matches_the_classic_renderer() {
    let dir = tempfile::tempdir().unwrap();
    diffuse_box(dir.path());
    let photons: f64 = 100_000.0;
    mkpmap(
        dir.path(),
        &["-apg", "box.gpm", "100k", "-n", "2", "box.oct"],
    );
    // -dt 0: the direct threshold is not what is compared here (it skips shadow rays of the
    // many low-weight rays the Classic renderer's deep bounces send).
    let view = [
        "-vp", ".5", ".02", ".5", "-vd", "0", "1", "0", "-vu", "0", "0", "1", "-vh", "80", "-vv",
        "80", "-x", "32", "-y", "32", "-ps", "1", "-aa", "0", "-dt", "0", "-n", "2",
    ];
    let render = |extra: &[&str], out: &str| {
        let mut a: Vec<&str> = view.to_vec();
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", out, "box.oct"]);
        let o = run(RPICT, &a, b"", dir.path());
        assert!(o.status.success(), "rpict {a:?}: {}", output_text(&o));
        picture_values(dir.path(), out)
    };
    let photon = render(&["-ab", "1", "-ad", "64", "-ap", "box.gpm", "50"], "p.hdr");
    // Classic, converged: 12 bounces (0.5^12 of the light left out) with Russian roulette.
    let classic = render(
        &["-ab", "12", "-ad", "128", "-lr", "-30", "-lw", "1e-3"],
        "c.hdr",
    );
    let direct = render(&["-ab", "0"], "d.hdr");
    let n = photon.len() as f64;
    let (mp, mc, md) = (mean(&photon), mean(&classic), mean(&direct));
    let diff: Vec<f64> = photon.iter().zip(&classic).map(|(a, b)| a - b).collect();
    let md_ = mean(&diff);
    let sd = (diff.iter().map(|d| (d - md_).powi(2)).sum::<f64>() / n).sqrt();
    // Tolerance: 3 standard errors of the pixel differences (both renders' sampling noise),
    // plus the photon map's share of the picture (the indirect fraction) times its flux
    // error: RGBE rounding (<= 0.39 %) and 3 sd of its Monte Carlo flux noise
    // (sqrt(2 / photons) with about one stored photon per emission).
    let indirect = (mc - md) / mc;
    let tol = 3.0 * sd / n.sqrt() / mc + indirect * (0.0039 + 3.0 * (2.0 / photons).sqrt());
    let rel = mp / mc - 1.0;
    assert!(
        rel.abs() < tol,
        "photon {mp} vs classic {mc}: {:.3} % (tolerance {:.3} %)",
        100.0 * rel,
        100.0 * tol
    );
}

#[test]
fn map_errors_name_the_file_and_stop_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    furnace(dir.path());
    mkpmap(dir.path(), &["-apg", "g.gpm", "5k", "furnace.oct"]);
    let trace = |args: &[&str]| {
        let mut a = vec!["-h", "-I", "-aa", "0"];
        a.extend_from_slice(args);
        a.push("furnace.oct");
        run(RTRACE, &a, b"0 0 0 0 0 1\n", dir.path())
    };
    let o = trace(&["-ap", "missing.gpm", "50"]);
    assert!(!o.status.success() && o.stdout.is_empty());
    assert!(stderr(&o).contains("missing.gpm"), "{}", stderr(&o));
    // Truncated.
    let bytes = std::fs::read(dir.path().join("g.gpm")).unwrap();
    std::fs::write(dir.path().join("cut.gpm"), &bytes[..bytes.len() / 2]).unwrap();
    let o = trace(&["-ap", "cut.gpm", "50"]);
    assert!(!o.status.success() && o.stdout.is_empty());
    assert!(stderr(&o).contains("cut.gpm"), "{}", stderr(&o));
    // Not a map at all.
    std::fs::write(dir.path().join("junk.gpm"), b"hello").unwrap();
    let o = trace(&["-ap", "junk.gpm"]);
    assert!(
        !o.status.success() && stderr(&o).contains("junk.gpm"),
        "{}",
        stderr(&o)
    );
    // Wrong type: a global map given as caustic.
    let o = trace(&["-apc", "g.gpm", "50"]);
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("g.gpm") && e.contains("global") && e.contains("caustic"),
        "{e}"
    );
    // A global map given as a volume one.
    let o = trace(&["-apv", "g.gpm", "50"]);
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("global") && e.contains("volume"),
        "{e}"
    );
    // A map older than the octree: a warning, and the render goes on.
    let oct = std::fs::File::options()
        .write(true)
        .open(dir.path().join("furnace.oct"))
        .unwrap();
    oct.set_modified(std::time::SystemTime::now() + std::time::Duration::from_secs(60))
        .unwrap();
    drop(oct);
    let o = trace(&["-ab", "-1", "-ap", "g.gpm", "50"]);
    assert!(o.status.success(), "{}", output_text(&o));
    assert!(
        stderr(&o).contains("newer than photon map g.gpm"),
        "{}",
        stderr(&o)
    );
    let o = trace(&["-w-", "-ab", "-1", "-ap", "g.gpm", "50"]);
    assert!(
        o.status.success() && stderr(&o).is_empty(),
        "{}",
        output_text(&o)
    );
}
