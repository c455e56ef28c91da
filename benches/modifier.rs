//! Cost per hit of resolving a modifier chain: a plain material (the fast path), a
//! function pattern (patterns.mat's noise brightfunc), a texture and a mixture; making a
//! per-hit evaluator; and whole primary rays in the renderer on a floor plain vs patterned.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use glam::DVec3;
use radphoton::func::ray::RayVars;
use radphoton::geom::MaterialRef;
use radphoton::modifier::{CompileOptions, ModifierTable};
use radphoton::scene::{load_str, LoadOptions};

const SCENE: &str = "
void plastic plain 0 0 5 .8 .8 .8 0 0
void brightfunc noisepat
2 '1 - .35*(1+fnoise3(3*Px,3*Py,3*Pz))' .
0 0
noisepat plastic noisy 0 0 5 .8 .8 .8 .03 .08
void texfunc bumps
6 A1*noise3x(Px,Py,Pz) A1*noise3y(Px,Py,Pz) 0 . -s .02
0 1 .15
bumps plastic bumpy 0 0 5 .8 .8 .8 0 0
void mixfunc mix
4 plain noisy 'if(sin(Px*10), 1, 0)' .
0 0
";

fn bench(c: &mut Criterion) {
    let opts = LoadOptions {
        run_commands: false,
        ..LoadOptions::default()
    };
    let scene = load_str(SCENE, "bench.rad", &opts).unwrap();
    let table = ModifierTable::compile(&[&scene.prims], &[], &CompileOptions::default()).unwrap();
    for name in ["plain", "noisy", "bumpy", "mix"] {
        let index = scene.prims.iter().rposition(|p| p.name == name).unwrap() as u32;
        let start = MaterialRef::Scene { scene: 0, index };
        let mut ev = table.evaluator();
        let mut i = 0u64;
        c.bench_function(&format!("modifier/{name}"), |bn| {
            bn.iter(|| {
                i += 1;
                let t = i as f64 * 1e-3;
                let ray = RayVars {
                    point: DVec3::new(t, 2.0 * t, 0.5),
                    ..Default::default()
                };
                if let Some(m) = table.plain_material(start) {
                    return black_box(m.index as f64);
                }
                let b = table.resolve(start, &ray, None, &mut ev);
                black_box(b[0].pattern.r + b[0].pert.x)
            })
        });
    }
}

/// A floor under a sphere light, its material plain or patterned as `modifier` says.
fn floor_scene(modifier: &str) -> String {
    format!(
        "void light lamp 0 0 3 10 10 10\n\
         lamp sphere bulb 0 0 4 0 0 3 .2\n\
         void plastic plain 0 0 5 .8 .8 .8 0 0\n\
         void brightfunc noisepat\n\
         2 '1 - .35*(1+fnoise3(3*Px,3*Py,3*Pz))' .\n0 0\n\
         noisepat plastic noisy 0 0 5 .8 .8 .8 0 0\n\
         void mixfunc mix 4 plain noisy 'if(sin(Px*10), 1, 0)' . 0 0\n\
         {modifier} polygon floor 0 0 12 -5 -5 0 5 -5 0 5 5 0 -5 5 0\n"
    )
}

fn bench_render(c: &mut Criterion) {
    use radphoton::geom::Ray;
    use radphoton::render::{RayTracer, RenderParams, TraceRequest, Tracer};
    use std::sync::Arc;
    let scene = load_str(&floor_scene("plain"), "bench.rad", &LoadOptions::default()).unwrap();
    let world = radphoton::world::World::from_scene(scene).unwrap();
    c.bench_function("modifier/evaluator_new", |bn| {
        bn.iter(|| black_box(world.evaluator().errors().0))
    });
    for m in ["plain", "noisy", "mix"] {
        let scene = load_str(&floor_scene(m), "bench.rad", &LoadOptions::default()).unwrap();
        let world = Arc::new(radphoton::world::World::from_scene(scene).unwrap());
        let mut params = RenderParams::rtrace_defaults();
        params.ambient.bounces = 0;
        let tracer = Tracer::new(world, params);
        let mut i = 0u64;
        c.bench_function(&format!("modifier/render_ray_{m}"), |bn| {
            bn.iter(|| {
                i += 1;
                let x = (i % 97) as f64 * 0.05 - 2.4;
                let y = (i % 89) as f64 * 0.05 - 2.2;
                let ray = Ray::new(DVec3::new(x, y, 2.0), DVec3::new(0.0, 0.0, -1.0));
                let req = TraceRequest {
                    irradiance_at_hit: false,
                    sample_index: i,
                };
                black_box(tracer.trace(&ray, &req).value.r)
            })
        });
    }
}

criterion_group!(benches, bench, bench_render);
criterion_main!(benches);
