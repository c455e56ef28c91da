//! Unit tests of the photon tracer and the distribution's bookkeeping.

use super::distribute::{self, DistribError, DistribParams, Region};
use super::trace::{PathEnd, PathTracer};
use super::{check, MapRequest, Slot};
use crate::material::ShadeParams;
use crate::scene::{load_str, LoadOptions};
use crate::world::World;
use glam::DVec3;
use radphoton_storage::MapKind;
use std::path::PathBuf;

/// A closed unit cube of grey plastic (reflectance `rho`) with a small downward lamp.
fn closed_box(rho: f64, extra: &str) -> World {
    let mut s = format!(
        "void plastic grey 0 0 5 {rho} {rho} {rho} 0 0\nvoid light lamp 0 0 3 100 100 100\n\
         grey polygon f0 0 0 12 0 0 0 0 1 0 1 1 0 1 0 0\n\
         grey polygon f1 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1\n\
         grey polygon f2 0 0 12 0 0 0 1 0 0 1 0 1 0 0 1\n\
         grey polygon f3 0 0 12 0 1 0 0 1 1 1 1 1 1 1 0\n\
         grey polygon f4 0 0 12 0 0 0 0 0 1 0 1 1 0 1 0\n\
         grey polygon f5 0 0 12 1 0 0 1 1 0 1 1 1 1 0 1\n\
         lamp polygon l 0 0 12 .45 .45 .99 .45 .55 .99 .55 .55 .99 .55 .45 .99\n"
    );
    s += extra;
    let scene = load_str(&s, "test", &LoadOptions::default()).expect("scene parses");
    World::from_scene(scene).expect("world builds")
}

fn request(kind: MapKind, path: &str, target: u64) -> MapRequest {
    MapRequest {
        kind,
        path: PathBuf::from(path),
        target,
        precompute: None,
    }
}

#[test]
fn a_path_is_a_function_of_seed_and_index() {
    let world = closed_box(0.5, "");
    let t = PathTracer::new(&world, 9, ShadeParams::default()).unwrap();
    let run = |i| {
        let mut v = Vec::new();
        let end = t.trace(i, &mut |d| v.push(d));
        (v, end)
    };
    assert_eq!(run(17), run(17));
    assert_ne!(run(17).0, run(18).0);
}

#[test]
fn first_deposits_carry_the_total_flux_on_average() {
    // Every photon's first hit in a closed box is a direct deposit of its emission flux, so
    // their mean over paths is the lamp's flux exactly (no variance for a flat lamp).
    let world = closed_box(0.5, "");
    let t = PathTracer::new(&world, 1, ShadeParams::default()).unwrap();
    let phi = 100.0 * std::f64::consts::PI * 0.01;
    assert!((t.total_flux().avg() - phi).abs() < 1e-9 * phi);
    let n = 2000;
    let mut sum = 0.0;
    let mut directs = 0;
    for i in 0..n {
        let mut first = true;
        let end = t.trace(i, &mut |d| {
            if d.slot == Slot::Direct {
                assert!(first, "one direct deposit per path");
                first = false;
                directs += 1;
                sum += d.flux.avg();
            }
        });
        assert_ne!(end, PathEnd::Escaped, "a closed box lets nothing escape");
    }
    assert_eq!(directs, n);
    assert!((sum / n as f64 - phi).abs() < 1e-9 * phi);
}

#[test]
fn bounce_limit_ends_runaways() {
    let world = closed_box(1.0, "");
    let mut t = PathTracer::new(&world, 1, ShadeParams::default()).unwrap();
    t.max_bounces = 3;
    let mut deposits = 0;
    assert_eq!(t.trace(0, &mut |_| deposits += 1), PathEnd::Runaway);
    // White walls never absorb: the first hit (direct) and the hits after bounces 1..3
    // (global) deposit, then the fourth bounce ends the path.
    assert_eq!(deposits, 4);
}

#[test]
fn the_material_check_names_what_is_missing() {
    let world = closed_box(0.5, "");
    assert!(check::materials(&world, &[request(MapKind::Global, "g", 10)]).is_ok());
    assert_eq!(
        check::materials(&world, &[request(MapKind::Caustic, "c", 10)]),
        Err(check::CheckError::NoSpecular)
    );
    let mirrored = closed_box(
        0.5,
        "void mirror m 0 0 3 1 1 1\nm sphere s 0 0 4 .5 .5 .3 .1\n",
    );
    assert!(check::materials(&mirrored, &[request(MapKind::Caustic, "c", 10)]).is_ok());
}

#[test]
fn requests_are_validated_before_tracing() {
    let world = closed_box(0.5, "");
    let p = DistribParams::default();
    let log = |_: &str| {};
    let two = [
        request(MapKind::Global, "same", 10),
        request(MapKind::Caustic, "same", 10),
    ];
    assert!(matches!(
        distribute::run(&world, &p, &two, &log),
        Err(DistribError::SamePath(_))
    ));
    let zero = [request(MapKind::Global, "z", 0)];
    assert!(matches!(
        distribute::run(&world, &p, &zero, &log),
        Err(DistribError::ZeroTarget(_))
    ));
    assert!(matches!(
        distribute::run(&world, &p, &[], &log),
        Err(DistribError::NoMaps)
    ));
}

#[test]
fn regions_of_interest() {
    let b = Region::Box {
        min: DVec3::ZERO,
        max: DVec3::ONE,
    };
    assert!(b.contains(DVec3::splat(0.5)) && !b.contains(DVec3::new(0.5, 2.0, 0.5)));
    let s = Region::Sphere {
        centre: DVec3::ZERO,
        radius: 1.0,
    };
    assert!(s.contains(DVec3::new(0.6, 0.6, 0.0)) && !s.contains(DVec3::new(0.8, 0.8, 0.0)));
}

#[test]
fn the_diffuse_fast_path_scatters_as_the_general_one() {
    use crate::material::{Normal, NormalKind};
    use crate::material::{Rgb, ShadingFrame};
    use crate::sampling::{stream, uniform_sphere};
    let params = ShadeParams {
        backface_visible: true,
        spec_threshold: 0.15,
        spec_jitter: 1.0,
        min_weight: 0.0,
    };
    let mut dirs = stream(3, 0, 0);
    let mut fast_taken = 0;
    for k in 0..4000u64 {
        use rand::Rng;
        // Plastic and metal, diffuse only or nearly (spec at or below FTINY), dark to
        // over-bright colours, patterns, hits from both sides, a few with texture.
        let kind = if k % 2 == 0 {
            NormalKind::Plastic
        } else {
            NormalKind::Metal
        };
        let spec = [0.0, 1e-7, 1e-6, 0.05][(k % 4) as usize];
        let rough = [0.0, 0.1][(k / 4 % 2) as usize];
        let c = |r: &mut crate::sampling::SampleRng| r.gen::<f64>() * 1.2;
        let color = Rgb::new(c(&mut dirs), c(&mut dirs), c(&mut dirs));
        let m = Normal {
            kind,
            color,
            spec,
            rough,
            trans: 0.0,
            tspec: 0.0,
        };
        let dir = uniform_sphere(dirs.gen(), dirs.gen());
        let normal = uniform_sphere(dirs.gen(), dirs.gen());
        let mut frame = ShadingFrame::new(dir, normal);
        if k % 7 == 0 {
            frame = frame.with_pattern(Rgb::new(0.5, 2.0, 0.0));
        }
        if k % 11 == 0 {
            frame = frame.with_pert(DVec3::new(0.01, -0.02, 0.0));
        }
        if spec <= 1e-6 && !frame.has_texture() {
            fast_taken += 1;
        }
        let fast = m.scatter_photon(&frame, &params, &mut stream(9, 1, k));
        let general = m.scatter_photon_general(&frame, &params, &mut stream(9, 1, k));
        assert_eq!(fast, general, "case {k}");
    }
    assert!(fast_taken > 2000, "{fast_taken}");
}
