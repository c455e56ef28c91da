use super::store::Store;
use super::*;
use crate::sampling::square_cosine;

fn settings(accuracy: f64, ar: i32) -> CacheSettings {
    CacheSettings::new(accuracy, ar, DVec3::ZERO, DVec3::splat(10.0))
}

fn record(p: DVec3, v: f64, radius: f64) -> Record {
    Record {
        position: p,
        normal: DVec3::Z,
        value: Rgb::gray(v),
        radii: [radius, radius],
        u: DVec3::X,
        pos_gradient: DVec3::new(0.01, 0.0, 0.0),
        dir_gradient: DVec3::new(0.0, -0.02, 0.0),
        level: 0,
        weight: 1.0,
        occluded: 0,
    }
}

#[test]
fn ambient_resolution_sets_the_radius_limits() {
    // -ar 64 over a 10-unit cube: minimum 10/64, maximum 64 times that capped at 2.
    let s = settings(0.2, 64);
    assert!((s.min_radius - 10.0 * (1.0 + 1e-6) / 64.0).abs() < 1e-9);
    assert!((s.max_radius - 2.0 * (1.0 + 1e-6)).abs() < 1e-9);
    let s = settings(0.2, 1024);
    assert!((s.max_radius / s.min_radius - 64.0).abs() < 1e-9);
    // A steeply curved hemisphere cannot make a record smaller than the minimum: that is
    // what spaces records at least cube / ar apart.
    let s = settings(0.2, 64);
    let principal = |r0: f64, r1: f64| {
        Some(HessianRadii {
            u: DVec3::Y,
            radii: [r0, r1],
        })
    };
    let (r, u, _) = s.radii(principal(0.01, 0.02), DVec3::Z, DVec3::ZERO, 1.0);
    assert_eq!(r, [s.min_radius; 2]);
    assert_eq!(u, DVec3::Y);
    // A flat one gives the maximum; lighter records reach further.
    assert_eq!(
        s.radii(None, DVec3::Z, DVec3::ZERO, 1.0).0,
        [s.max_radius; 2]
    );
    let (r1, _, _) = s.radii(principal(0.5, 0.7), DVec3::Z, DVec3::ZERO, 1.0);
    let (r2, _, _) = s.radii(principal(0.5, 0.7), DVec3::Z, DVec3::ZERO, 0.25);
    assert_eq!(r1, [0.5, 0.7]);
    assert!((r2[0] / r1[0] - 2.0).abs() < 1e-12 && (r2[1] / r1[1] - 2.0).abs() < 1e-12);
    // The larger radius is at most twice the smaller.
    assert_eq!(
        s.radii(principal(0.5, 1.5), DVec3::Z, DVec3::ZERO, 1.0).0,
        [0.5, 1.0]
    );
    // A steep gradient along a radius shrinks it to 1/|g| (the smaller radius follows);
    // at the minimum the gradient is capped to change the value by 100 % over the radius.
    let (r, _, g) = s.radii(
        principal(1.0, 1.5),
        DVec3::Z,
        DVec3::new(0.0, 2.0, 0.0),
        1.0,
    );
    assert!((r[0] - 0.5).abs() < 1e-12 && (r[1] - 1.0).abs() < 1e-12 && g.y == 2.0);
    let (r, _, g) = s.radii(
        principal(1.0, 1.5),
        DVec3::Z,
        DVec3::new(0.0, 100.0, 0.0),
        1.0,
    );
    assert_eq!(r[0], s.min_radius);
    assert!((g.length() * r[0] - 1.0).abs() < 1e-9);
}

#[test]
fn lookup_needs_a_record_within_the_accuracy() {
    let cache = IrradianceCache::new(settings(0.2, 64));
    assert!(cache
        .lookup(DVec3::splat(5.0), DVec3::Z, 0, 1.0, &|_| false)
        .is_none());
    cache.insert(record(DVec3::splat(5.0), 2.0, 1.0));
    let v = cache.lookup(DVec3::new(5.1, 5.0, 5.0), DVec3::Z, 0, 1.0, &|_| false);
    // Extrapolated by the translational gradient: 2 (1 + 0.01 * 0.1).
    assert!((v.unwrap().avg() - 2.002).abs() < 1e-12);
    assert!(cache
        .lookup(DVec3::new(5.3, 5.0, 5.0), DVec3::Z, 0, 1.0, &|_| false)
        .is_none());
    let stats = cache.stats();
    assert_eq!(
        (stats.created, stats.interpolated, stats.records),
        (1, 1, 1)
    );
}

#[test]
fn gradients_interpolate_a_linearly_lit_plane_better() {
    // A floor under a ceiling at height h whose radiance grows along x (L = a + b x). The
    // true mean radiance at floor point x is a + b x. Records 0.4 apart (radius from the
    // hemisphere's Hessian, -aa 0.3); the interpolation with gradients must beat the one without
    // by a wide margin (it is exact for the linear part up to the gradient estimate's
    // error, which the gradient module tests at 10%).
    let (a, b, h) = (1.0, 0.5, 0.5);
    let s = CacheSettings::new(0.3, 16, DVec3::splat(-2.0), DVec3::splat(2.0));
    let mut store = Store::new(s.origin, s.size, s.accuracy);
    let ns = 21;
    for k in 0..8 {
        let x0 = -1.4 + 0.4 * k as f64;
        let origin = DVec3::new(x0, 0.0, 0.0);
        let mut values = Vec::new();
        let mut distances = Vec::new();
        let mut points = Vec::new();
        let mut directions = Vec::new();
        for i in 0..ns {
            for j in 0..ns {
                let w = square_cosine(DVec3::Z, i, j, ns, 0.5, 0.5);
                let r = h / w.z;
                values.push(Rgb::gray((a + b * (x0 + r * w.x)).max(0.0)));
                distances.push(r);
                points.push(origin + w * r);
                directions.push(w);
            }
        }
        let e = estimate(&Hemisphere {
            normal: DVec3::Z,
            values: &values,
            directions: &directions,
        });
        let brightness: Vec<f64> = values.iter().map(|v| v.bright()).collect();
        let terms = mesh_terms(&SampleMesh {
            origin,
            normal: DVec3::Z,
            ns,
            points: &points,
            brightness: &brightness,
            distances: &distances,
        });
        let (radii, u, pos_gradient) = s.radii(terms.principal, DVec3::Z, terms.pos_gradient, 1.0);
        store.insert(Record {
            position: origin,
            normal: DVec3::Z,
            value: e.mean,
            radii,
            u,
            pos_gradient,
            dir_gradient: e.dir_gradient,
            level: 0,
            weight: 1.0,
            occluded: 0,
        });
    }
    let (mut with, mut without, mut n) = (0.0, 0.0, 0);
    for k in 0..50 {
        let x = -1.0 + 2.0 * k as f64 / 49.0;
        let q = Query::new(
            DVec3::new(x, 0.05, 0.0),
            DVec3::Z,
            0,
            1.0,
            s.accuracy,
            s.min_radius,
        );
        let truth = a + b * x;
        let g = store.sum(&q, true, &|_| false);
        let p = store.sum(&q, false, &|_| false);
        if g.weight <= 0.0 {
            continue;
        }
        with += (g.value.avg() / g.weight - truth).powi(2);
        without += (p.value.avg() / p.weight - truth).powi(2);
        n += 1;
    }
    assert!(n > 40, "records cover the line ({n} of 50 points)");
    assert!(with < 0.1 * without, "rms with {with} without {without}");
}

#[test]
fn the_running_average_weighs_av_against_cached_values() {
    let cache = IrradianceCache::new(settings(0.2, 64));
    let av = Rgb::new(0.2, 0.1, 0.1);
    assert_eq!(cache.average_value(av, 5), av, "nothing cached yet");
    cache.insert(record(DVec3::splat(1.0), 1.0, 1.0));
    cache.insert(record(DVec3::splat(2.0), 1.0, 1.0));
    assert_eq!(cache.average_value(av, 0), av, "-aw 0: -av as given");
    // exp((5 ln l + 2 ln 1) / 7), in av's colour.
    let l = av.bright();
    let expect = (5.0 * l.ln() / 7.0).exp();
    let v = cache.average_value(av, 5);
    assert!((v.bright() - expect).abs() < 1e-12);
    assert!((v.r / v.g - 2.0).abs() < 1e-12);
    assert!((cache.average_value(Rgb::BLACK, 5).avg() - 1.0).abs() < 1e-12);
}

#[test]
fn cache_files_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("amb.cache");
    let cache = IrradianceCache::new(settings(0.2, 64));
    for k in 0..10 {
        let mut r = record(DVec3::new(k as f64, 1.0, 2.0), 0.1 * k as f64, 0.5);
        r.level = k % 3;
        r.weight = 0.5f64.powi(k % 3);
        cache.insert(r);
    }
    cache.save_file(&path, "-ab 2 -aa 0.2").unwrap();
    let again = IrradianceCache::new(settings(0.2, 64));
    assert_eq!(again.load_file(&path).unwrap(), 10);
    assert_eq!(again.read().records(), cache.read().records());
    assert_eq!(again.stats().loaded, 10);
    // No temporary files are left beside it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn corrupt_cache_files_are_named_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("amb.cache");
    let records: Vec<Record> = (0..3)
        .map(|k| record(DVec3::splat(k as f64), 1.0, 1.0))
        .collect();
    let good = file::encode("hdr", &records);
    let check = |bytes: &[u8], want: &str| {
        std::fs::write(&path, bytes).unwrap();
        let e = IrradianceCache::new(settings(0.2, 64))
            .load_file(&path)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want) && e.contains("amb.cache"), "{e}");
    };
    check(b"#?RADIANCE\n", "not an irradiance cache");
    let mut v = good.clone();
    v[8] = 9;
    check(&v, "version 9");
    let mut v = good.clone();
    v[8] = 1;
    check(&v, "older version");
    check(&good[..good.len() - 20], "truncated");
    let mut v = good.clone();
    let mid = v.len() / 2;
    v[mid] ^= 0x40;
    check(&v, "checksum");
    let e = IrradianceCache::new(settings(0.2, 64))
        .load_file(&dir.path().join("missing"))
        .unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
}

#[test]
fn waves_give_the_same_records_on_any_thread_count() {
    // Units that look up and insert: the final cache and the results must not depend on
    // the pool size.
    let run = |threads: usize| {
        let cache = IrradianceCache::new(settings(0.2, 64));
        let items: Vec<usize> = (0..200).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = pool.install(|| {
            run_units(Some(&cache), &items, 4, 8, |&i| {
                // 50 places visited 4 times each, in a scrambled order.
                let k = (i * 7) % 50;
                let p = DVec3::new((k % 10) as f64 * 0.4, (k / 10) as f64 * 0.4, 1.0);
                match cache.lookup(p, DVec3::Z, 0, 1.0, &|_| false) {
                    Some(v) => v.avg(),
                    None => {
                        cache.insert(record(p, i as f64, 1.0));
                        i as f64
                    }
                }
            })
        });
        let records = cache.read().records().to_vec();
        (out, records)
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    assert!(one.1.len() < 200, "later waves interpolate");
}

#[test]
fn anisotropic_records_bound_the_interpolation_error_of_a_curved_field() {
    // A field curved along x only, f = 1 + c x^2 (relative gradient 2 c x / f), cached
    // by records with exact values and gradients, 0.1 apart in x and 0.3 in y (every
    // point within the ellipses), radii 0.5 along x and 1 along y at -aa 0.2: each usable
    // record lies within 0.1 in x of the point, where its first-order extrapolation errs
    // by exactly c dx^2 <= c 0.1^2. The hat-weighted mean errs no more than its worst
    // record: bound 0.005 with c = 0.5 (a tenth of what records reaching as far in x as
    // they do in y would allow).
    let c = 0.5;
    let f = |x: f64| 1.0 + c * x * x;
    let s = CacheSettings::new(0.2, 16, DVec3::splat(-4.0), DVec3::splat(4.0));
    let mut store = Store::new(s.origin, s.size, s.accuracy);
    for i in 0..41 {
        for k in 0..15 {
            let (x, y) = (-2.0 + 0.1 * i as f64, -2.0 + 0.3 * k as f64);
            store.insert(Record {
                position: DVec3::new(x, y, 0.0),
                normal: DVec3::Z,
                value: Rgb::gray(f(x)),
                radii: [0.5, 1.0],
                u: DVec3::X,
                pos_gradient: DVec3::new(2.0 * c * x / f(x), 0.0, 0.0),
                dir_gradient: DVec3::ZERO,
                level: 0,
                weight: 1.0,
                occluded: 0,
            });
        }
    }
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let x = -1.5 + 3.0 * ((k * 37) % 200) as f64 / 199.0;
        let y = -1.5 + 3.0 * ((k * 91) % 200) as f64 / 199.0;
        let q = Query::new(
            DVec3::new(x, y, 0.0),
            DVec3::Z,
            0,
            1.0,
            s.accuracy,
            s.min_radius,
        );
        let sum = store.sum(&q, true, &|_| false);
        assert!(sum.weight > 0.0, "covered at ({x}, {y})");
        worst = worst.max((sum.value.avg() / sum.weight - f(x)).abs());
    }
    assert!(worst <= c * 0.01 * (1.0 + 1e-9), "worst error {worst}");
    assert!(worst > 0.0, "the curvature is not extrapolated away");
}
