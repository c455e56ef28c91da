//! Accuracy checks of the tracer against closed forms. Where sampling is deterministic
//! (`-dj 0`, sources partitioned by `-ds`) the tolerance is the geometric approximation
//! stated at each test; where it is random the tolerance comes from the sampling variance.

use super::params::RenderParams;
use super::trace::Tracer;
use super::tracer::{RayTracer, TraceRequest};
use crate::geom::Ray;
use crate::material::Rgb;
use crate::scene::{load_str, LoadOptions};
use crate::world::World;
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

fn world(text: &str) -> Arc<World> {
    let scene = load_str(text, "test", &LoadOptions::default()).expect("scene parses");
    Arc::new(World::from_scene(scene).expect("world builds"))
}

fn params() -> RenderParams {
    let mut p = RenderParams::rtrace_defaults();
    // Test every shadow ray: the estimate is then the plain sum over source samples.
    p.direct.threshold = 0.0;
    // Monte Carlo ambient (-aa 0): the tolerances below are sampling statistics.
    p.ambient.accuracy = 0.0;
    p
}

fn req(i: u64) -> TraceRequest {
    TraceRequest {
        irradiance_at_hit: false,
        sample_index: i,
    }
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-300),
        "{what}: got {got}, want {want} (rel tol {rel})"
    );
}

const PLANE: &str = "void plastic grey 0 0 5 .5 .5 .5 0 0\n\
    grey polygon floor 0 0 12  -50 -50 0  50 -50 0  50 50 0  -50 50 0\n";

#[test]
fn inverse_square_and_cosine_law() {
    // A sphere of radius r and radiance L has intensity I = L pi r^2 toward any direction.
    let (r, l, h) = (0.01, 1000.0, 1.0);
    let w = world(&format!(
        "{PLANE}void light bulb 0 0 3 {l} {l} {l}\nbulb sphere b 0 0 4 0 0 {h} {r}\n"
    ));
    let t = Tracer::new(w, params());
    let i = l * PI * r * r;
    for x in [0.0, 0.5, 1.0, 2.0, 4.0] {
        let p = DVec3::new(x, 0.0, 0.0);
        let d2 = h * h + x * x;
        let cos = h / d2.sqrt();
        let want = i * cos / d2;
        // Tolerance: the sphere's exact solid angle 2 pi (1 - sqrt(1 - r^2/d^2)) exceeds
        // pi r^2 / d^2 by a relative r^2 / (4 d^2) < 3e-5, plus float rounding.
        let e = t.irradiance(p, DVec3::Z, &req(0));
        close(e.avg(), want, 1e-4, &format!("-I at x={x}"));
        // The same through -i on the floor, seen from above.
        let ray = Ray::new(p + DVec3::new(0.0, 0.3, 2.0), DVec3::new(0.0, -0.3, -2.0));
        let v = t.trace(
            &ray,
            &TraceRequest {
                irradiance_at_hit: true,
                sample_index: 1,
            },
        );
        close(v.value.avg(), want, 1e-4, &format!("-i at x={x}"));
        let hit = v.hit.expect("floor hit");
        assert_eq!(
            (hit.surface.as_str(), hit.modifier.as_str()),
            ("floor", "grey")
        );
    }
}

#[test]
fn distant_source_on_a_plane() {
    // E = L omega cos(theta) for a small disc of solid angle omega.
    let (l, angle) = (5000.0, 0.5f64);
    let theta = 30f64.to_radians();
    let w = world(&format!(
        "{PLANE}void light sun 0 0 3 {l} {l} {l}\nsun source s 0 0 4 {} 0 {} {angle}\n",
        theta.sin(),
        theta.cos()
    ));
    let t = Tracer::new(w, params());
    let omega = 2.0 * PI * (1.0 - (angle.to_radians() / 2.0).cos());
    // Tolerance: the cosine varies by ~ half-angle * tan(theta) = 2.5e-3 rad * 0.58 over the
    // disc, averaging out to second order (< 1e-5).
    let e = t.irradiance(DVec3::new(1.0, 2.0, 0.0), DVec3::Z, &req(0));
    close(e.avg(), l * omega * theta.cos(), 1e-4, "sun on plane");
    // Shadowed by a box-like blocker between the point and the sun.
    let w = world(&format!(
        "{PLANE}void light sun 0 0 3 {l} {l} {l}\nsun source s 0 0 4 {} 0 {} {angle}\n\
         grey polygon roof 0 0 12 -1 -1 1 1 -1 1 1 1 1 -1 1 1\n",
        theta.sin(),
        theta.cos()
    ));
    let t = Tracer::new(w, params());
    assert_eq!(t.irradiance(DVec3::ZERO, DVec3::Z, &req(0)), Rgb::BLACK);
}

#[test]
fn spotlight_cone() {
    // A small downward square spotlight at height 1 with a 60 degree cone (30 half angle).
    let (l, s) = (100.0, 0.05);
    let w = world(&format!(
        "{PLANE}void spotlight spot 0 0 7 {l} {l} {l} 60 0 0 -1\n\
         spot polygon lamp 0 0 12 -{s} -{s} 1 -{s} {s} 1 {s} {s} 1 {s} -{s} 1\n"
    ));
    let t = Tracer::new(w, params());
    let area = 4.0 * s * s;
    for x in [0.0, 0.3, 0.5] {
        // Inside the cone: E = L A cos_src cos / d^2 = L A h^2 / d^4 (h = 1), with the solid
        // angle taken from the focus 1 unit behind (the direction vector's length):
        // times d^2 / (d + 1)^2.
        let d2: f64 = 1.0 + x * x;
        let focus = d2 / (d2.sqrt() + 1.0).powi(2);
        // Tolerance: the lamp (0.1 wide) seen from d >= 1 is one -ds partition; its centre
        // sample errs by O((size/d)^2) = 1e-2 relative at most.
        let e = t.irradiance(DVec3::new(x, 0.0, 0.0), DVec3::Z, &req(0));
        close(
            e.avg(),
            l * area / (d2 * d2) * focus,
            1e-2,
            &format!("in cone at x={x}"),
        );
    }
    // tan(30 deg) = 0.577: beyond it the spot gives nothing.
    for x in [0.65, 1.0, 3.0] {
        let e = t.irradiance(DVec3::new(x, 0.0, 0.0), DVec3::Z, &req(0));
        assert_eq!(e, Rgb::BLACK, "outside cone at x={x}");
    }
}

#[test]
fn furnace_geometric_series() {
    // A closed sphere of diffusely transmitting `trans` under a uniform 360-degree glow sky
    // of radiance Ls. Every wall point is alike, so every ambient ray returns the same
    // value: with -ab N and -av 0, the wall's inward radiance seen by the sensor is
    //   L = tau Ls (1 + rho + ... + rho^(N-2)),
    // tau the diffuse transmission (one bounce brings the sky in) and rho the diffuse
    // reflection. Zero variance: the tolerance is float rounding.
    let ls = 2.0;
    let w = world(&format!(
        "void glow sky 0 0 4 {ls} {ls} {ls} 0\nsky source heavens 0 0 4 0 0 1 360\n\
         void trans wall 0 0 7 .8 .8 .8 0 0 .5 0\nwall sphere ball 0 0 4 0 0 0 1\n"
    ));
    // The material's lobes, as the materials module computes them (rho = tau = 0.4 here).
    let m = w
        .material(crate::geom::MaterialRef::Scene { scene: 0, index: 2 })
        .expect("wall material")
        .material
        .clone();
    let frame = crate::material::ShadingFrame::new(DVec3::X, -DVec3::X);
    let shade = m.shade(&frame, &crate::material::ShadeParams::default());
    let lobes = shade.ambient();
    let rho = lobes
        .iter()
        .find(|l| !l.transmitted)
        .expect("refl")
        .weight
        .avg();
    let tau = lobes
        .iter()
        .find(|l| l.transmitted)
        .expect("trans")
        .weight
        .avg();
    close(rho, 0.4, 1e-12, "rho");
    close(tau, 0.4, 1e-12, "tau");
    for n in 2..=4 {
        let mut p = params();
        p.ambient.bounces = n;
        p.ambient.divisions = 12;
        let t = Tracer::new(w.clone(), p);
        let series: f64 = (0..n - 1).map(|k| rho.powi(k)).sum();
        let e = t.irradiance(DVec3::new(0.2, -0.1, 0.3), DVec3::Z, &req(0));
        close(e.avg(), PI * tau * ls * series, 1e-9, &format!("-ab {n}"));
    }
}

#[test]
fn glass_pane_transmittance() {
    // ray.html: glass of transmissivity 0.96 has 88% normal transmittance. The only light
    // is a glow covering the lower hemisphere, so the value is the pane's transmittance.
    let w = world(
        "void glow below 0 0 4 1 1 1 0\nbelow source ground 0 0 4 0 0 -1 180\n\
         void glass pane 0 0 3 .96 .96 .96\n\
         pane polygon window 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n",
    );
    let t = Tracer::new(w, params());
    let v = t.trace(&Ray::new(DVec3::new(0.0, 0.0, 1.0), -DVec3::Z), &req(0));
    // Tolerance: ray.html quotes the transmittance to two digits.
    close(v.value.avg(), 0.88, 0.006, "normal transmittance");
    let glass = crate::material::Glass {
        transmissivity: Rgb::gray(0.96),
        index: crate::material::GLASS_INDEX,
    };
    for deg in [0.0f64, 40.0, 70.0] {
        let d = DVec3::new(deg.to_radians().sin(), 0.0, -deg.to_radians().cos());
        let v = t.trace(&Ray::new(-d * 0.5, d), &req(0));
        let (_, trans) = glass.pane(Rgb::gray(0.96), deg.to_radians().cos());
        // Deterministic: the same closed form, to float rounding.
        close(v.value.avg(), trans.avg(), 1e-9, &format!("T at {deg} deg"));
    }
}

#[test]
fn results_are_deterministic_at_any_thread_count() {
    use rayon::prelude::*;
    let w = world(&format!(
        "{PLANE}void light bulb 0 0 3 10 10 10\nbulb sphere b 0 0 4 0 0 1 .1\n\
         grey sphere ball 0 0 4 .5 0 .3 .3\n"
    ));
    let mut p = params();
    p.ambient.bounces = 1;
    p.ambient.divisions = 32;
    p.direct.jitter = 1.0;
    let t = Tracer::new(w, p);
    let rays: Vec<Ray> = (0..24)
        .map(|i| {
            let x = i as f64 / 12.0 - 1.0;
            Ray::new(DVec3::new(x, -3.0, 1.0), DVec3::new(0.0, 1.0, -0.4))
        })
        .collect();
    let run = |threads: usize| -> Vec<Rgb> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(|| {
                rays.par_iter()
                    .enumerate()
                    .map(|(i, r)| t.trace(r, &req(i as u64)).value)
                    .collect()
            })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
    assert!(one.iter().any(|v| v.avg() > 0.0));
    // Another seed draws other samples (jittered sources, ambient rays).
    let other = Tracer::new(t.world_arc(), t.params().clone()).with_seed(99);
    let differs = rays
        .iter()
        .enumerate()
        .any(|(i, r)| other.trace(r, &req(i as u64)).value != one[i]);
    assert!(differs);
}

#[test]
fn sources_invisible_with_dv_off_and_effective_length() {
    // Vertices clockwise seen from below: the lamp faces down, toward the ray.
    let text = "void light panel 0 0 3 7 7 7\n\
        panel polygon lamp 0 0 12 -1 -1 2 -1 1 2 1 1 2 1 -1 2\n";
    let w = world(text);
    let ray = Ray::new(DVec3::ZERO, DVec3::Z);
    let mut p = params();
    let seen = Tracer::new(w.clone(), p.clone()).trace(&ray, &req(0));
    assert_eq!(seen.value, Rgb::gray(7.0));
    close(seen.effective_length, 2.0, 1e-9, "length");
    p.direct.visibility = false;
    assert_eq!(Tracer::new(w, p).trace(&ray, &req(0)).value, Rgb::BLACK);
    let miss = Tracer::new(world(text), params()).trace(&Ray::new(DVec3::ZERO, -DVec3::Z), &req(0));
    assert!(miss.hit.is_none() && miss.effective_length.is_infinite());
}

#[test]
fn negative_zero_directions_still_hit() {
    // -DVec3::Z has -0.0 components, whose reciprocals are -inf: the BVH must take their
    // slabs far side first.
    let w = world(
        "void plastic p 0 0 5 .5 .5 .5 0 0\np polygon w 0 0 12 -1 -1 0 1 -1 0 1 1 0 -1 1 0\n",
    );
    let v = Tracer::new(w, params()).trace(&Ray::new(DVec3::Z, -DVec3::Z), &req(0));
    assert!(v.hit.is_some());
}

#[test]
fn illum_lights_like_a_light_and_shows_its_alternate() {
    let lamp = "polygon window 0 0 12 -.5 -.5 1 -.5 .5 1 .5 .5 1 .5 -.5 1\n";
    let lit = |material: &str| {
        let w = world(&format!("{PLANE}{material}\nport {lamp}"));
        let t = Tracer::new(w, params());
        let e = t.irradiance(DVec3::new(0.2, 0.1, 0.0), DVec3::Z, &req(0));
        let down = Ray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::new(0.01, 0.0, -1.0));
        (e, t.trace(&down, &req(0)))
    };
    let (e_light, seen_light) = lit("void light port 0 0 3 10 10 10");
    let (e_illum, seen_illum) = lit("void illum port 0 0 3 10 10 10");
    // Same sampling, same shadow rays: identical to float rounding.
    assert!(e_light.avg() > 0.0);
    close(e_illum.avg(), e_light.avg(), 1e-12, "illum direct");
    // Looking down through the window: a light is black from behind, a void illum is
    // invisible and the ray sees the lit floor.
    assert_eq!(seen_light.value, Rgb::BLACK);
    assert!(seen_illum.value.avg() > 0.0);
}

#[test]
fn ambient_sees_half_the_sky_from_a_vertical_sensor() {
    // A 180-degree glow sky of radiance Ls over nothing: a horizontal sensor gets pi Ls
    // exactly (every sample sees the sky), a vertical one pi Ls / 2.
    let ls = 3.0;
    let w = world(&format!(
        "void glow sky 0 0 4 {ls} {ls} {ls} 0\nsky source heavens 0 0 4 0 0 1 180\n"
    ));
    let mut p = params();
    p.ambient.bounces = 1;
    p.ambient.divisions = 256;
    let t = Tracer::new(w, p);
    let flat = t.irradiance(DVec3::ZERO, DVec3::Z, &req(0));
    close(flat.avg(), PI * ls, 1e-12, "horizontal");
    // Each sample sees the sky with probability 1/2: over 16 estimates of ~256 samples the
    // mean has a relative standard deviation of at most 1/sqrt(4096) = 1.6% without
    // stratification (which only lowers it); 4 sigma = 6.3%.
    let n = 16;
    let mean: f64 = (0..n)
        .map(|i| t.irradiance(DVec3::ZERO, DVec3::X, &req(i)).avg())
        .sum::<f64>()
        / n as f64;
    close(mean, PI * ls / 2.0, 0.063, "vertical");
}

#[test]
fn shadow_rays_take_the_glass_transmittance() {
    // The sun through a horizontal pane onto the floor: E = T(theta) L omega cos(theta),
    // T the pane's transmittance at the sun's incidence (the materials module's closed form).
    let (l, angle) = (5000.0, 0.5f64);
    let theta = 40f64.to_radians();
    let sun = format!(
        "void light sun 0 0 3 {l} {l} {l}\nsun source s 0 0 4 {} 0 {} {angle}\n",
        theta.sin(),
        theta.cos()
    );
    let w = world(&format!(
        "{PLANE}{sun}void glass pane 0 0 3 .9 .9 .9\n\
         pane polygon window 0 0 12 -5 -5 1 5 -5 1 5 5 1 -5 5 1\n"
    ));
    let t = Tracer::new(w, params());
    let omega = 2.0 * PI * (1.0 - (angle.to_radians() / 2.0).cos());
    let glass = crate::material::Glass {
        transmissivity: Rgb::gray(0.9),
        index: crate::material::GLASS_INDEX,
    };
    let (_, trans) = glass.pane(Rgb::gray(0.9), theta.cos());
    let e = t.irradiance(DVec3::ZERO, DVec3::Z, &req(0));
    // Tolerance as for the bare sun (1e-4): the pane changes only a deterministic factor.
    close(
        e.avg(),
        trans.avg() * l * omega * theta.cos(),
        1e-4,
        "through glass",
    );
}

#[test]
fn antimatter_cuts_a_hole_for_view_and_shadow_rays() {
    // A two-faced wall between the sensor and a small light, a hole cut by an antimatter
    // sphere. Through the hole the light is seen and lights the sensor as without the wall.
    let light = "void light lamp 0 0 3 50 50 50\n\
        lamp polygon bulb 0 0 12 -.1 -.1 3 -.1 .1 3 .1 .1 3 .1 -.1 3\n";
    let wall = "void plastic wall 0 0 5 .5 .5 .5 0 0\n\
        wall polygon under 0 0 12 -5 -5 1 -5 5 1 5 5 1 5 -5 1\n\
        wall polygon over 0 0 12 -5 -5 1.2 5 -5 1.2 5 5 1.2 -5 5 1.2\n";
    let hole = "void antimatter cut 1 wall 0 0\ncut sphere drill 0 0 4 0 0 1.1 .3\n";
    let e = |text: &str| {
        let t = Tracer::new(world(text), params());
        let up = t.trace(&Ray::new(DVec3::ZERO, DVec3::Z), &req(0)).value;
        (t.irradiance(DVec3::ZERO, DVec3::Z, &req(0)), up)
    };
    let (bare, seen_bare) = e(light);
    let (walled, seen_walled) = e(&format!("{light}{wall}"));
    let (holed, seen_holed) = e(&format!("{light}{wall}{hole}"));
    assert!(bare.avg() > 0.0 && seen_bare.avg() > 0.0);
    assert_eq!((walled, seen_walled), (Rgb::BLACK, Rgb::BLACK));
    // Same source samples, unblocked: equal to float rounding.
    close(holed.avg(), bare.avg(), 1e-12, "through the hole");
    assert_eq!(seen_holed, seen_bare);
}

#[test]
fn reflection_limits_and_russian_roulette() {
    // The eye looks at a mirror of reflectance 0.3 that shows a light of radiance 10.
    let text = "void light lamp 0 0 3 10 10 10\n\
        lamp polygon panel 0 0 12 -5 -5 -1 5 -5 -1 5 5 -1 -5 5 -1\n\
        void mirror m 0 0 3 .3 .3 .3\n\
        m polygon glass 0 0 12 -5 -5 1 -5 5 1 5 5 1 5 -5 1\n";
    let w = world(text);
    let ray = Ray::new(DVec3::ZERO, DVec3::new(0.01, 0.0, 1.0));
    let mut p = params();
    p.limit_reflections = 1;
    let hard = Tracer::new(w.clone(), p.clone()).trace(&ray, &req(0)).value;
    close(hard.avg(), 3.0, 1e-9, "one reflection");
    p.limit_reflections = 0;
    p.limit_weight = 0.5;
    // Roulette: the reflected ray (weight 0.3 < 0.5) survives with probability 0.6 and is
    // promoted by 1/0.6, so each estimate is 0 or 5. Over 2000 rays the mean's standard
    // deviation is 5 sqrt(0.24 / 2000) = 0.055; 4 sigma = 0.22 (7% of 3).
    let t = Tracer::new(w.clone(), p.clone());
    let n = 2000;
    let values: Vec<f64> = (0..n).map(|i| t.trace(&ray, &req(i)).value.avg()).collect();
    assert!(values.iter().all(|v| *v == 0.0 || (v - 5.0).abs() < 1e-9));
    let mean = values.iter().sum::<f64>() / n as f64;
    close(mean, 3.0, 0.074, "roulette mean");
    // A hard weight limit above the child's weight drops it.
    p.limit_reflections = 5;
    assert_eq!(Tracer::new(w, p).trace(&ray, &req(0)).value, Rgb::BLACK);
}

#[test]
fn patterns_resolve_to_their_material_and_are_evaluated() {
    // (Pattern values are tested in tests/integration/modifiers.rs.)
    let w = world(
        "void brightfunc dim 2 0.5 . 0 0\ndim plastic paint 0 0 5 .5 .5 .5 0 0\n\
         paint sphere ball 0 0 4 0 0 0 1\n",
    );
    assert!(
        w.warnings.iter().all(|m| !m.contains("dim")),
        "{:?}",
        w.warnings
    );
    assert!(!w.is_plain(crate::geom::MaterialRef::Scene { scene: 0, index: 1 }));
    let e = w
        .material(crate::geom::MaterialRef::Scene { scene: 0, index: 1 })
        .expect("resolved");
    assert_eq!(w.name_in(e.table, e.index), "paint");
}

#[test]
fn facing_mirrors_terminate_without_limits() {
    // Perfect mirrors facing each other with -lr 0 -lw 0: the tree depth cap ends it.
    let w = world(
        "void mirror m 0 0 3 1 1 1\n\
         m polygon a 0 0 12 -5 -5 1 -5 5 1 5 5 1 5 -5 1\n\
         m polygon b 0 0 12 -5 -5 -1 5 -5 -1 5 5 -1 -5 5 -1\n",
    );
    let mut p = params();
    p.limit_reflections = 0;
    p.limit_weight = 0.0;
    let v = Tracer::new(w, p).trace(&Ray::new(DVec3::ZERO, DVec3::Z), &req(0));
    assert_eq!(v.value, Rgb::BLACK);
}

#[test]
fn instanced_surfaces_use_their_own_materials() {
    let inner = load_str(
        "void plastic red 0 0 5 .8 0 0 0 0\nred sphere ball 0 0 4 0 0 0 1\n",
        "inner",
        &LoadOptions::default(),
    )
    .expect("inner parses");
    let top = load_str(
        "void light lamp 0 0 3 10 10 10\nlamp sphere bulb 0 0 4 0 0 5 .2\n\
         void instance copy 5 inner.oct -t 0 0 0 0 0\n",
        "top",
        &LoadOptions::default(),
    )
    .expect("top parses");
    let mut loader = crate::accel::MemoryLoader::default();
    loader.octrees.insert("inner.oct".into(), Arc::new(inner));
    let w = Arc::new(World::from_scene_with(top, &loader).expect("world"));
    assert_eq!(w.sources.len(), 1);
    let t = Tracer::new(w, params());
    let r = t.trace(&Ray::new(DVec3::new(0.0, -3.0, 0.5), DVec3::Y), &req(0));
    let hit = r.hit.expect("hits the instanced ball");
    assert_eq!(
        (hit.surface.as_str(), hit.material.as_str()),
        ("ball", "red")
    );
    assert!(r.value.r > 0.0 && r.value.g == 0.0 && r.value.b == 0.0);
}

#[test]
fn back_faces_let_light_through_with_bv_off() {
    // A plastic sheet whose front faces away from the light: blocks with -bv, not without.
    let text = "void light lamp 0 0 3 50 50 50\n\
        lamp polygon bulb 0 0 12 -.1 -.1 3 -.1 .1 3 .1 .1 3 .1 -.1 3\n\
        void plastic sheet 0 0 5 .5 .5 .5 0 0\n\
        sheet polygon film 0 0 12 -5 -5 1 5 -5 1 5 5 1 -5 5 1\n";
    let mut p = params();
    let e = |p: &RenderParams| {
        Tracer::new(world(text), p.clone()).irradiance(DVec3::ZERO, DVec3::Z, &req(0))
    };
    assert_eq!(e(&p), Rgb::BLACK);
    p.backface_visible = false;
    assert!(e(&p).avg() > 0.0);
}

#[test]
fn a_rerun_unit_replays_its_first_attempts_records_bit_for_bit() {
    // A closed grey room with a cached -ab 1: each record's rays end beyond -ab, so a
    // rerun unit takes over the records of its failed first attempt (irrcache `replay`).
    // Run on one thread in the order that speculates most, the pictures, records and
    // ray counts must be those of the plain in-order run, and some record replayed.
    let w = world(
        "void plastic grey 0 0 5 .6 .6 .6 0 0\n\
         void light lamp 0 0 3 10 10 10\n\
         grey polygon floor 0 0 12 0 0 0  4 0 0  4 4 0  0 4 0\n\
         grey polygon ceiling 0 0 12 0 0 3  0 4 3  4 4 3  4 0 3\n\
         grey polygon wall 0 0 12 0 0 0  0 4 0  0 4 3  0 0 3\n\
         lamp sphere bulb 0 0 4 2 2 2.5 0.2\n",
    );
    let mut p = RenderParams::rpict_defaults();
    p.ambient.bounces = 1;
    p.ambient.divisions = 64;
    p.ambient.super_samples = 16;
    let items: Vec<u64> = (0..96).collect();
    // Units of two rays: the first to a place of its own on the floor (a record in any
    // attempt), the second to the same spot for every unit (a record in a speculative
    // attempt that an earlier unit's makes invalid: the unit is rerun, and in the rerun
    // the first ray needs its record again).
    let trace = |t: &Tracer, i: u64| {
        let k = i / 2;
        let (x, y) = if i.is_multiple_of(2) {
            (0.3 + 0.68 * (k % 6) as f64, 0.3 + 0.48 * (k / 6) as f64)
        } else {
            (2.0, 2.0)
        };
        let ray = Ray::new(DVec3::new(x, y, 1.5), -DVec3::Z);
        let (v, rays) = super::counter::count_rays(|| t.trace(&ray, &req(i)).value);
        (v.to_array().map(f64::to_bits), rays)
    };
    let run = |forced: bool| {
        let t = Tracer::new(w.clone(), p.clone());
        let cache = t.irradiance_cache().expect("a cache at -aa .2");
        let out = if forced {
            let (out, stats) =
                super::irrcache::run_units_forcing_speculation(cache, &items, 2, 4, 3, |&i| {
                    trace(&t, i)
                });
            assert!(stats.reruns > 0, "the order forces reruns");
            out
        } else {
            super::irrcache::run_units(Some(cache), &items, 2, 4, |&i| trace(&t, i))
        };
        let mut file = Vec::new();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("amb");
        cache.save_file(&path, "test").unwrap();
        file.extend(std::fs::read(&path).unwrap());
        (out, file)
    };
    // One thread: the forced order's units, and the replay count, are all on it.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (plain, forced, replayed) = pool.install(|| {
        let plain = run(false);
        let before = super::irrcache::replay_taken();
        let forced = run(true);
        (plain, forced, super::irrcache::replay_taken() - before)
    });
    assert!(plain.1.len() > 200, "records were made");
    assert_eq!(plain, forced);
    assert!(replayed > 0, "a rerun took over a record");
}

#[test]
fn cached_irradiance_does_not_leak_out_of_a_closed_sphere() {
    // Sensors facing up in pairs across the wall of a closed grey sphere in a lamp-lit
    // room, 0.2 below its centre: inside it is black, outside the lamp (below the
    // sensors' horizon) lights them through the room only. The record made 3 mm inside
    // the wall is valid, by its radii, 3 mm outside, where it would stand in with its
    // black; its occluded sectors send such lookups to a test ray, which finds the wall.
    // Every outside sensor must read at least half of its uncached value: both estimates
    // are within a few percent (1024 and -ad 256 divisions), a leak reads nearly nothing.
    let w = world(
        "void plastic grey 0 0 5 .6 .6 .6 0 0\n\
         void light lamp 0 0 3 100 100 100\n\
         grey polygon floor 0 0 12 -5 -5 0  5 -5 0  5 5 0  -5 5 0\n\
         grey polygon ceiling 0 0 12 -5 -5 4  -5 5 4  5 5 4  5 -5 4\n\
         grey polygon w1 0 0 12 -5 -5 0  -5 5 0  -5 5 4  -5 -5 4\n\
         grey polygon w2 0 0 12 5 -5 0  5 -5 4  5 5 4  5 5 0\n\
         grey polygon w3 0 0 12 -5 -5 0  -5 -5 4  5 -5 4  5 -5 0\n\
         grey polygon w4 0 0 12 -5 5 0  5 5 0  5 5 4  -5 5 4\n\
         grey sphere ball 0 0 4 0 0 1 1\n\
         lamp sphere bulb 0 0 4 3 0 0.3 0.2\n",
    );
    // The wall's radius at z = 0.8, and 24 azimuths, each inside then outside.
    let wall = (1.0f64 - 0.04).sqrt();
    let sensors: Vec<(u64, DVec3)> = (0..48u64)
        .map(|k| {
            let a = (k / 2) as f64 * (2.0 * PI / 24.0);
            let r = wall + if k % 2 == 0 { -0.003 } else { 0.003 };
            (k, DVec3::new(r * a.cos(), r * a.sin(), 0.8))
        })
        .collect();
    let mut cached = RenderParams::rtrace_defaults();
    cached.ambient.bounces = 1;
    cached.ambient.divisions = 256;
    cached.ambient.super_samples = 64;
    let t = Tracer::new(w.clone(), cached.clone());
    let cache = t.irradiance_cache().expect("a cache at -aa .1");
    let values = super::irrcache::run_units(Some(cache), &sensors, 2, 4, |&(i, p)| {
        t.irradiance(p, DVec3::Z, &req(i)).bright()
    });
    let mut uncached = cached;
    uncached.ambient.accuracy = 0.0;
    uncached.ambient.divisions = 1024;
    let u = Tracer::new(w, uncached);
    for (&(i, p), &v) in sensors.iter().zip(&values) {
        let want = u.irradiance(p, DVec3::Z, &req(i)).bright();
        if i % 2 == 0 {
            assert!(v < 1e-9 && want < 1e-9, "inside at {p}: {v}, {want}");
        } else {
            assert!(v > 0.5 * want, "outside at {p}: {v} against {want}");
        }
    }
}
