//! Participating media through the programs: transmittance of a mist slab and of the global
//! medium, single scattering from a small sphere light against a numerical integral, a
//! spotlight's beam in rpict, and (when ../shared is present) the peer suite's mist scene.

use crate::common::{peer_dir, run_tool};
use radphoton::picture::Picture;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RTRACE: &str = env!("CARGO_BIN_EXE_rtrace");
const RPICT: &str = env!("CARGO_BIN_EXE_rpict");
const OCONV: &str = env!("CARGO_BIN_EXE_oconv");

/// An axis-aligned box of polygons with outward normals, made of `m`.
fn boxed(m: &str, name: &str, lo: [f64; 3], hi: [f64; 3]) -> String {
    let c = |i: usize| -> [f64; 3] {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    // Faces as corner indices, counter-clockwise seen from outside.
    let faces = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut s = String::new();
    for (k, f) in faces.iter().enumerate() {
        s += &format!("{m} polygon {name}.{k} 0 0 12");
        for &i in f {
            let p = c(i);
            s += &format!(" {} {} {}", p[0], p[1], p[2]);
        }
        s += "\n";
    }
    s
}

fn octree(scene: &str) -> (tempfile::TempDir, PathBuf) {
    crate::common::scene_octree(scene)
}

fn rtrace(args: &[&str], input: &str, dir: &Path) -> Vec<[f64; 3]> {
    let out: Output = crate::common::run_tool_with_input(RTRACE, args, input.as_bytes(), dir);
    assert!(
        out.status.success(),
        "rtrace: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    crate::common::rgb_values(&out)
}

/// A glow of radiance 1 at z = -10 behind a non-scattering mist slab 2 thick (z -1..1).
fn slab_scene() -> String {
    let mut s = String::from(
        "void glow white_glow 0 0 4 1 1 1 0\n\
         white_glow polygon backdrop 0 0 12 -50 -50 -10 50 -50 -10 50 50 -10 -50 50 -10\n\
         void mist slab 0 0 7 .5 .3 .1 0 0 0 0\n",
    );
    s += &boxed("slab", "slab", [-5.0, -5.0, -1.0], [5.0, 5.0, 1.0]);
    s
}

#[test]
fn mist_slab_transmits_exp_minus_sigma_d() {
    let (dir, oct) = octree(&slab_scene());
    let o = oct.to_str().unwrap();
    // Straight down from z = 5 and slanted (path 2/cos through the slab).
    let slant = (0.3f64, 0.0f64, -1.0f64);
    let len = (slant.0 * slant.0 + slant.2 * slant.2).sqrt();
    let input = format!(
        "0 0 5 0 0 -1\n0 0 5 {} 0 {}\n",
        slant.0 / len,
        slant.2 / len
    );
    let v = rtrace(&["-h", "-ab", "0", o], &input, dir.path());
    // Tolerance 0.1 %: the result is deterministic, only float rounding and the
    // 4-byte-per-channel output format are in the way.
    for (k, ext) in [0.5, 0.3, 0.1].into_iter().enumerate() {
        let expect = (-ext * 2.0f64).exp();
        assert!(
            (v[0][k] / expect - 1.0).abs() < 1e-3,
            "{:?} vs {expect}",
            v[0]
        );
        let expect = (-ext * 2.0 * len / 1.0f64).exp();
        assert!(
            (v[1][k] / expect - 1.0).abs() < 1e-3,
            "{:?} vs {expect}",
            v[1]
        );
    }
    // The global medium adds along the whole 15 units to the glow.
    let v = rtrace(
        &[
            "-h", "-ab", "0", "-me", ".02", ".02", ".02", "-ma", "0", "0", "0", o,
        ],
        "0 0 5 0 0 -1\n",
        dir.path(),
    );
    let expect = (-0.5f64 * 2.0 - 0.02 * 15.0).exp();
    assert!(
        (v[0][0] / expect - 1.0).abs() < 1e-3,
        "{:?} vs {expect}",
        v[0]
    );
    // A ray leaving the scene in a medium is extinguished; the -av in-scattering remains.
    let v = rtrace(
        &[
            "-h", "-ab", "0", "-me", ".02", ".02", ".02", "-ma", ".5", ".5", ".5", "-av", ".2",
            ".2", ".2", o,
        ],
        "0 0 5 0 0 1\n",
        dir.path(),
    );
    assert!((v[0][1] - 0.1).abs() < 1e-4, "{:?}", v[0]);
}

/// Single scattering from a sphere light of radius `R` at the origin, seen along the line
/// y = 1 through a mist cube naming it as its source.
#[test]
fn single_scattering_matches_the_integral() {
    let (sigma, albedo, g, radius, le) = (0.2, 0.8, 0.4, 0.02, 1000.0);
    let scene = format!(
        "void light lamp 0 0 3 {le} {le} {le}\n\
         lamp sphere bulb 0 0 4 0 0 0 {radius}\n\
         void mist fog 1 bulb 0 7 {sigma} {sigma} {sigma} {albedo} {albedo} {albedo} {g}\n{}",
        boxed("fog", "cube", [-5.0; 3], [5.0; 3])
    );
    let (dir, oct) = octree(&scene);
    let rays = 2000;
    let input = "-6 1 0 1 0 0\n".repeat(rays);
    let v = rtrace(
        &["-h", "-ab", "0", "-ms", ".5", oct.to_str().unwrap()],
        &input,
        dir.path(),
    );
    assert_eq!(v.len(), rays);
    let vals: Vec<f64> = v.iter().map(|c| c[0]).collect();
    let mean = vals.iter().sum::<f64>() / rays as f64;
    let var = vals.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (rays - 1) as f64;
    let se = (var / rays as f64).sqrt();
    // Reference: the integral over the path x in [-5, 5] (t = x + 5 from the entry) of
    // sigma albedo exp(-sigma t) HG(g, cos)/(4 pi) L_e omega(r) exp(-sigma (1-albedo) r),
    // omega the sphere's solid angle 2 pi (1 - sqrt(1 - R^2/r^2)); the midpoint rule with
    // 200000 steps is exact to far below the tolerance.
    let n = 200_000;
    let mut reference = 0.0;
    for k in 0..n {
        let x = -5.0 + (k as f64 + 0.5) * 10.0 / n as f64;
        let t = x + 5.0;
        let r = (x * x + 1.0f64).sqrt();
        let cos = -x / r;
        let hg = (1.0 - g * g) / (1.0 + g * g - 2.0 * g * cos).powf(1.5);
        let omega = 2.0 * std::f64::consts::PI * (1.0 - (1.0 - radius * radius / (r * r)).sqrt());
        reference += sigma * albedo * (-sigma * t).exp() * hg / (4.0 * std::f64::consts::PI)
            * le
            * omega
            * (-sigma * (1.0 - albedo) * r).exp()
            * 10.0
            / n as f64;
    }
    // Tolerance: 4 standard errors of the mean of the -ms sampling noise (the estimator is
    // unbiased), plus 0.5 % for the solid angle the source sampling assigns a sphere.
    let tol = 4.0 * se + 0.005 * reference;
    assert!(
        (mean - reference).abs() < tol,
        "mean {mean} +- {se}, reference {reference}"
    );
    assert!(
        se < 0.05 * reference,
        "noise {se} too large for a useful test"
    );
}

/// A spotlight pointing down through a mist cylinder around its beam, viewed from the
/// side: the beam's pixels are brighter than the mist beside it.
const SPOTLIGHT_SCENE: &str = "void spotlight spot 0 0 7 500 500 500 20 0 0 -1\n\
     spot ring lamp 0 0 8 0 0 4 0 0 -1 0 .1\n\
     void mist beam 1 lamp 0 0\n\
     beam cylinder beamvol 0 0 7 0 0 4.01 0 0 -0.5 1.2\n\
     beam ring beamtop 0 0 8 0 0 4.01 0 0 1 0 1.2\n\
     beam ring beambot 0 0 8 0 0 -0.5 0 0 -1 0 1.2\n\
     void plastic black 0 0 5 0 0 0 0 0\n\
     black polygon floor 0 0 12 -10 -10 -1 10 -10 -1 10 10 -1 -10 10 -1\n";

/// rpict of the spotlight scene from the side, 24x24, with `extra` options: the beam's
/// green value at the centre and the largest beside it.
fn spotlight_picture(dir: &Path, oct: &Path, extra: &[&str]) -> (f32, f32) {
    let mut args = vec![
        "-vtv", "-vp", "0", "-8", "2", "-vd", "0", "1", "0", "-vh", "40", "-vv", "40", "-x", "24",
        "-y", "24", "-ab", "0", "-me", ".05", ".05", ".05", "-ma", "1", "1", "1", "-ms", ".3",
        "-o", "out.hdr",
    ];
    args.extend(extra);
    args.push(oct.to_str().unwrap());
    let out = run_tool(RPICT, &args, dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pic = Picture::read(dir.join("out.hdr")).unwrap();
    let (w, h) = (pic.width, pic.height);
    assert!(pic
        .pixels
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
    // The beam is the middle columns; the sides see only mist without a source.
    let mid_row = h / 2;
    let centre = pic.pixel(w / 2, mid_row)[1];
    let side = pic.pixel(1, mid_row)[1].max(pic.pixel(w - 2, mid_row)[1]);
    (centre, side)
}

#[test]
fn spotlight_beam_shows_in_rpict() {
    let (dir, oct) = octree(SPOTLIGHT_SCENE);
    let (centre, side) = spotlight_picture(dir.path(), &oct, &[]);
    assert!(
        centre > 0.0 && centre > 20.0 * side.max(1e-9),
        "beam {centre}, beside {side}"
    );
}

/// The same beam with volume photons: the photons add the light scattered more than once
/// (and in the global medium beside the beam, which has no scattering sources), so the
/// sides are lit now and the beam stays the brightest part.
#[test]
fn spotlight_beam_renders_with_volume_photons() {
    let (dir, oct) = octree(SPOTLIGHT_SCENE);
    let out = run_tool(
        MKPMAP,
        &[
            "-me",
            ".05",
            ".05",
            ".05",
            "-ma",
            "1",
            "1",
            "1",
            "-apv",
            "v.pm",
            "20k",
            oct.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (plain, plain_side) = spotlight_picture(dir.path(), &oct, &[]);
    // `-ap`: the map's type comes from its header.
    let (centre, side) = spotlight_picture(dir.path(), &oct, &["-ap", "v.pm", "50"]);
    eprintln!("beam {centre} (without photons {plain}), beside {side} (without {plain_side})");
    assert!(
        side > 0.0 && side > 10.0 * plain_side && centre > 5.0 * side && centre >= plain,
        "beam {centre} (without photons {plain}), beside {side} (without {plain_side})"
    );
}

/// The peer suite's mist scene renders (small and direct-only, to stay fast), and its
/// picture is compared with the reference for the record in docs/media.md.
#[test]
fn peer_mist_scene_renders() {
    let Some(peer) = peer_dir() else {
        eprintln!("skipped: ../shared/peer is not present");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let files = [
        "basic.mat",
        "diorama_walls.rad",
        "closed_end.rad",
        "front_cap.rad",
        "gymbal.rad",
        "mist.rad",
        "spotlights.rad",
        "spotcones.rad",
    ];
    let mut args: Vec<String> = Vec::new();
    for f in files {
        args.push(peer.join(f).to_string_lossy().into_owned());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    // mist.rad runs `!genbox`: ours, found beside oconv.
    let bin = Path::new(OCONV).parent().unwrap().to_path_buf();
    let path = std::env::join_paths(std::iter::once(bin).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .unwrap();
    let out = Command::new(OCONV)
        .arg("-f")
        .args(&args)
        .env("PATH", path)
        .current_dir(&peer)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let oct = dir.path().join("mist.oct");
    std::fs::write(&oct, &out.stdout).unwrap();
    let out = run_tool(
        RPICT,
        &[
            "-vp",
            "0.1",
            "3.2",
            "2.8",
            "-vd",
            "-2.7336",
            "-0.482008",
            "-1.02483",
            "-vh",
            "45",
            "-vv",
            "45",
            "-x",
            "32",
            "-y",
            "32",
            "-ab",
            "0",
            "-av",
            ".011",
            ".011",
            ".011",
            "-bv-",
            "-ps",
            "1",
            "-ms",
            "1",
            "-u+",
            "-o",
            "mist.hdr",
            oct.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pic = Picture::read(dir.path().join("mist.hdr")).unwrap();
    let mut sum = 0.0f64;
    for y in 0..pic.height {
        for x in 0..pic.width {
            let p = pic.pixel(x, y);
            assert!(p.iter().all(|c| c.is_finite() && *c >= 0.0));
            sum += p[1] as f64;
        }
    }
    let ours = sum / (pic.width * pic.height) as f64;
    let reference = Picture::read(peer.join("ref/mist_def.hdr")).unwrap();
    let refmean = reference.pixels.iter().map(|p| p[1] as f64).sum::<f64>()
        / reference.pixels.len() as f64
        / reference.header.exposure();
    // Loose: the reference has -ab 1 and the BRTDfunc gymbal we leave out (docs/media.md
    // records the full comparison: mean ratio 1.08 at 128x128).
    let ratio = ours / refmean;
    assert!(
        (0.7..1.4).contains(&ratio),
        "mean {ours} vs reference {refmean}"
    );
    eprintln!("peer mist: mean ratio {ratio:.3}");
}

const MKPMAP: &str = env!("CARGO_BIN_EXE_mkpmap");

fn volume_photons(path: &Path) -> Vec<radphoton_storage::Photon> {
    use radphoton_storage::{CacheOptions, PhotonMap};
    let map = PhotonMap::open(path, CacheOptions { budget_bytes: 0 }).unwrap();
    let mut all = Vec::new();
    map.for_each_photon(|p| all.push(*p)).unwrap();
    all
}

/// A sphere light inside a mist cube 20 mean free paths from its black walls: every photon
/// interacts 1/(1 - albedo) times on average before the medium absorbs it, and all but the
/// first interaction (single scattering, the renderer's) store it, so the stored flux is
/// the source's flux times albedo / (1 - albedo).
#[test]
fn volume_photons_balance_energy_in_a_closed_medium() {
    let (radius, le, albedo) = (0.05f64, 100.0f64, 0.5f64);
    let mut scene = format!(
        "void light lamp 0 0 3 {le} {le} {le}\n\
         lamp sphere bulb 0 0 4 0 0 0 {radius}\n\
         void plastic black 0 0 5 0 0 0 0 0\n\
         void mist fog 0 0 7 1 1 1 {albedo} {albedo} {albedo} .3\n"
    );
    scene += &boxed("fog", "fogbox", [-20.0; 3], [20.0; 3]);
    scene += &boxed("black", "walls", [-20.5; 3], [20.5; 3]);
    let (dir, oct) = octree(&scene);
    let out = run_tool(
        MKPMAP,
        &["-apv", "v.pm", "20k", oct.to_str().unwrap()],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let photons = volume_photons(&dir.path().join("v.pm"));
    assert!(
        (photons.len() as f64 / 20_000.0 - 1.0).abs() < 0.1,
        "{}",
        photons.len()
    );
    assert!(photons
        .iter()
        .all(|p| p.flags & radphoton_storage::PhotonFlags::VOLUME != 0));
    // No photon outside the mist (the walls are beyond it).
    assert!(photons
        .iter()
        .all(|p| p.pos.iter().all(|c| c.abs() <= 20.0)));
    let stored: f64 = photons.iter().map(|p| p.flux[1] as f64).sum();
    let source = le * std::f64::consts::PI * 4.0 * std::f64::consts::PI * radius * radius;
    // About 20000 emissions each storing 1 on average with standard deviation
    // sqrt(a)/(1-a) = 1.4: standard error 1 %; tolerance 4 %.
    let expect = source * albedo / (1.0 - albedo);
    assert!(
        (stored / expect - 1.0).abs() < 0.04,
        "stored {stored} vs {expect}"
    );
}

#[test]
fn volume_maps_need_a_medium_and_the_global_medium_serves() {
    let scene = format!(
        "void light lamp 0 0 3 100 100 100\n\
         lamp sphere bulb 0 0 4 0 0 0 .1\n\
         void plastic grey 0 0 5 .5 .5 .5 0 0\n{}",
        boxed("grey", "room", [-3.0; 3], [3.0; 3])
    );
    let (dir, oct) = octree(&scene);
    let o = oct.to_str().unwrap();
    let out = run_tool(MKPMAP, &["-apv", "v.pm", "1k", o], dir.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no mist"));
    let out = run_tool(
        MKPMAP,
        &[
            "-me", ".2", ".2", ".2", "-ma", ".8", ".8", ".8", "-mg", ".5", "-apv", "v.pm", "2k",
            "-apg", "g.pm", "2k", o,
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = volume_photons(&dir.path().join("v.pm"));
    assert!(v
        .iter()
        .all(|p| p.pos.iter().all(|c| c.abs() <= 3.0 + 1e-6)));
    assert!(!v.is_empty());
    // Stored directions are the incident (unit) directions, not normals.
    assert!(v.iter().all(|p| {
        let d = p.dir;
        ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - 1.0).abs() < 1e-3
    }));
    let g = volume_photons(&dir.path().join("g.pm"));
    assert!(g
        .iter()
        .all(|p| p.flags & radphoton_storage::PhotonFlags::VOLUME == 0));
}

/// A sphere light in a homogeneous isotropic medium (the global medium, extinction 1,
/// albedo .5) inside a black cube 8 mean free paths from it. The global medium has no
/// scattering sources, so the renderer's value along a ray is the volume photons'
/// in-scattering alone (the -av term they replace is 0 here anyway): it must match the
/// line integral of `albedo * sigma_t phi_ms / (4 pi)` with `phi_ms` the fluence of photons
/// scattered at least once, from an independent random walk. A map that also stored first
/// interactions (single scattering) would read about twice as high.
#[test]
fn volume_photons_give_the_multiple_scattering_of_a_homogeneous_medium() {
    let (radius, le, albedo, half) = (0.05f64, 100.0f64, 0.5f64, 8.0f64);
    let mut scene = format!(
        "void light lamp 0 0 3 {le} {le} {le}\n\
         lamp sphere bulb 0 0 4 0 0 0 {radius}\n\
         void plastic black 0 0 5 0 0 0 0 0\n"
    );
    scene += &boxed("black", "walls", [-half; 3], [half; 3]);
    let (dir, oct) = octree(&scene);
    let o = oct.to_str().unwrap();
    let medium = ["-me", "1", "1", "1", "-ma", ".5", ".5", ".5", "-mg", "0"];
    let mut args = medium.to_vec();
    args.extend(["-apv", "v.pm", "50k", o]);
    let out = run_tool(MKPMAP, &args, dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Rays from (-3, 1, 0) along +x to the wall: 11 units, passing the light at distance 1.
    let rays = 200;
    let input = "-3 1 0 1 0 0\n".repeat(rays);
    let mut args = vec!["-h", "-ab", "0", "-ms", ".2"];
    args.extend(medium);
    args.extend(["-apv", "v.pm", "50", o]);
    let v = rtrace(&args, &input, dir.path());
    assert_eq!(v.len(), rays);
    let mean = v.iter().map(|c| c[1]).sum::<f64>() / rays as f64;
    // Without the photons: the -av term only (0 by default).
    let mut args = vec!["-h", "-ab", "0", "-ms", ".2"];
    args.extend(medium);
    args.push(o);
    let plain = rtrace(&args, "-3 1 0 1 0 0\n", dir.path());
    assert_eq!(plain[0], [0.0; 3]);

    let flux = le * std::f64::consts::PI * 4.0 * std::f64::consts::PI * radius * radius;
    let dr = 0.05;
    // The reference walk is pmapbench's medium scene's (it shares no code with mkpmap).
    let (density, _) = radphoton_tools::bench::suite::multiple_scatter_density(
        200_000, radius, flux, albedo, half, dr,
    );
    let n = 20_000;
    let mut reference = 0.0;
    for k in 0..n {
        let t = (k as f64 + 0.5) * 11.0 / n as f64;
        let x = -3.0 + t;
        let r = (x * x + 1.0f64).sqrt();
        let d = density[((r / dr) as usize).min(density.len() - 1)];
        reference += (-t).exp() * albedo * d / (4.0 * std::f64::consts::PI) * 11.0 / n as f64;
    }
    // Tolerance 8 %: each estimate has 50 photons (relative noise 1/sqrt(49) = 14 %), and
    // the 16 points of a ray share photons, so the 200 rays average a few thousand
    // independent ones (~2-3 %); the sphere of 50 photons smooths the fluence, curved near
    // the light (the ball average of phi is phi (1 + R^2 laplacian(phi)/phi / 10): a few %
    // high, growing with k: measured -0.7 %, +3.6 %, +5.9 % at k = 30, 50, 100); the
    // reference walk's own noise over 200000 walks is below 1 %.
    eprintln!("volume photons {mean} vs reference {reference}");
    assert!(
        (mean / reference - 1.0).abs() < 0.08,
        "photons {mean} vs reference {reference}"
    );

    // The same through `-apvb` (bandwidth chosen between 30 and 100) and `-apvt`.
    let run = |map_args: &[&str]| {
        let mut args = vec!["-h", "-ab", "0", "-ms", ".2"];
        args.extend(medium);
        args.extend_from_slice(map_args);
        args.push(o);
        rtrace(&args, &input, dir.path())
    };
    let compensated = run(&["-apvb", "v.pm", "30", "100"]);
    let mean_b = compensated.iter().map(|c| c[1]).sum::<f64>() / rays as f64;
    // Tolerance as above: the fixed bandwidths it chooses between read -0.7 % (30) to +5.9 %
    // (100), so the compensated mean lies within that span plus the same noise.
    assert!(
        (mean_b / reference - 1.0).abs() < 0.08,
        "-apvb {mean_b} vs reference {reference}"
    );
    // A threshold far below every density here caps no radius: the same values; one far
    // above every density makes every estimate short (fewer photons): different values.
    let low = run(&["-apv", "v.pm", "50", "-apvt", "1e-12"]);
    assert_eq!(low, v, "-apvt below every density changed the estimates");
    let high = run(&["-apv", "v.pm", "50", "-apvt", "1e12"]);
    assert!(high
        .iter()
        .all(|c| c.iter().all(|x| x.is_finite() && *x >= 0.0)));
    assert_ne!(high, v, "-apvt above every density changed nothing");
}

/// A shadow ray crossing a mist it did not start in loses the mist's absorption: the floor
/// under an absorbing slab (extinction .5, albedo 0, 1 thick) between it and a sphere light
/// receives exp(-.5) of the light's irradiance, the floor beside the slab all of it.
#[test]
fn shadow_rays_lose_the_absorption_of_the_mists_they_cross() {
    let (radius, le, h) = (0.1f64, 100.0f64, 5.0f64);
    let mut scene = format!(
        "void light lamp 0 0 3 {le} {le} {le}\n\
         lamp sphere bulb 0 0 4 0 0 {h} {radius}\n\
         lamp sphere bulb2 0 0 4 20 0 {h} {radius}\n\
         void plastic grey 0 0 5 .5 .5 .5 0 0\n\
         grey polygon floor 0 0 12 -30 -30 0 30 -30 0 30 30 0 -30 30 0\n\
         void mist slab 0 0 6 .5 .5 .5 0 0 0\n"
    );
    scene += &boxed("slab", "slab", [-2.0, -2.0, 1.0], [2.0, 2.0, 2.0]);
    let (dir, oct) = octree(&scene);
    let v = rtrace(
        &["-h", "-I", "-ab", "0", oct.to_str().unwrap()],
        "0 0 0 0 0 1\n20 0 0 0 0 1\n",
        dir.path(),
    );
    // Each point sees its own light overhead and the other one 20 units away, whose shadow
    // ray passes the slab by (at z 1..2 it is at |x| 4..8 or 12..16, the slab at |x| <= 2).
    let e = |d: f64, cos: f64| std::f64::consts::PI * le * (radius / d).powi(2) * cos;
    let far = (20.0f64 * 20.0 + h * h).sqrt();
    let other = e(far, h / far);
    let under = e(h, 1.0) * (-0.5f64).exp() + other;
    let beside = e(h, 1.0) + other;
    // Tolerance 1 %: the sphere's sampling (RADIANCE's solid angle rule) is within 0.5 %.
    assert!(
        (v[0][1] / under - 1.0).abs() < 0.01,
        "under the slab {:?} vs {under}",
        v[0]
    );
    assert!(
        (v[1][1] / beside - 1.0).abs() < 0.01,
        "beside {:?} vs {beside}",
        v[1]
    );
    assert!(v[0][1] < 0.7 * v[1][1]);
}

/// A mist naming a relayed source (`mirror>bulb`) scatters the light of the bulb's image in
/// the mirror (with `-dr 1`), as much as a real bulb of the mirror's reflectance times the
/// radiance at the image's place would: the same line of sight through the same mist. (The
/// bulb stands off the line of sight's plane so that it does not shadow its own image.)
#[test]
fn relayed_source_names_scatter_the_image_of_the_source() {
    let relayed = format!(
        "void light lamp 0 0 3 100 100 100\n\
         lamp sphere bulb 0 0 4 0 2 2 .1\n\
         void mirror silver 0 0 3 .8 .8 .8\n\
         silver polygon floor_mirror 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0\n\
         void mist fog 1 floor_mirror>bulb 0 6 .1 .1 .1 1 1 1\n{}",
        boxed("fog", "fogbox", [-3.0, -3.0, 0.5], [3.0, 3.0, 4.0])
    );
    let real = format!(
        "void light lamp 0 0 3 80 80 80\n\
         lamp sphere bulb 0 0 4 0 2 -2 .1\n\
         void mist fog 1 bulb 0 6 .1 .1 .1 1 1 1\n{}",
        boxed("fog", "fogbox", [-3.0, -3.0, 0.5], [3.0, 3.0, 4.0])
    );
    let rays = 400;
    let input = "-5 0 3 1 0 0\n".repeat(rays);
    let run = |scene: &str, dr: &str| {
        let (dir, oct) = octree(scene);
        let v = rtrace(
            &[
                "-h",
                "-ab",
                "0",
                "-ms",
                ".4",
                "-dr",
                dr,
                oct.to_str().unwrap(),
            ],
            &input,
            dir.path(),
        );
        let vals: Vec<f64> = v.iter().map(|c| c[1]).collect();
        let mean = vals.iter().sum::<f64>() / rays as f64;
        let var = vals.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (rays - 1) as f64;
        (mean, (var / rays as f64).sqrt())
    };
    let (image, se_image) = run(&relayed, "1");
    let (without, _) = run(&relayed, "0");
    let (bulb, se_bulb) = run(&real, "0");
    assert_eq!(without, 0.0, "no virtual sources, no relayed scattering");
    // Tolerance: 5 standard errors of the difference (both are unbiased estimates of the
    // same integral) plus 2 % for the two sphere samplings.
    let tol = 5.0 * (se_image * se_image + se_bulb * se_bulb).sqrt() + 0.02 * bulb;
    assert!(
        image > 0.0 && (image - bulb).abs() < tol,
        "image {image} +- {se_image}, real bulb {bulb} +- {se_bulb}"
    );
}

/// A mist modified by a pattern: its extinction is scaled by the pattern's value where the
/// ray crosses the boundary (RADIANCE's `m_mist`), here a constant .5 (brightfunc A1), so a
/// view ray through the 2-thick slab keeps exp(-.5 * .5 * 2).
#[test]
fn mist_patterns_scale_the_extinction() {
    let mut scene = String::from(
        "void glow white_glow 0 0 4 1 1 1 0\n\
         white_glow polygon backdrop 0 0 12 -50 -50 -10 50 -50 -10 50 50 -10 -50 50 -10\n\
         void brightfunc half 2 A1 . 0 1 .5\n\
         half mist slab 0 0 6 .5 .5 .5 0 0 0\n",
    );
    scene += &boxed("slab", "slab", [-5.0, -5.0, -1.0], [5.0, 5.0, 1.0]);
    let (dir, oct) = octree(&scene);
    let v = rtrace(
        &["-h", "-ab", "0", oct.to_str().unwrap()],
        "0 0 5 0 0 -1\n",
        dir.path(),
    );
    // Deterministic: 0.1 % for the output's rounding.
    let expect = (-0.5f64).exp();
    assert!(
        (v[0][1] / expect - 1.0).abs() < 1e-3,
        "{:?} vs {expect}",
        v[0]
    );
}
