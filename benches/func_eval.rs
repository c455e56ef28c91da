//! Evaluation cost per ray of typical .cal patterns: a plain expression, a stripe
//! pattern through rayinit functions, and a turbulence (noise, recursion) marble.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use glam::DVec3;
use radphoton::func::ray::{self, FuncTransform, RayEnv, RayVars};
use radphoton::func::{Evaluator, Handle};

fn bench(c: &mut Criterion) {
    let mut b = ray::renderer_builder();
    let ctx = b.context("bench");
    b.add_source(
        "bench.cal",
        "stripe = if(frac(Px/A1) - .5, 1, 0);\n\
         vein = turbulence(Px, Py, Pz, .0625);\n\
         marble = .5 + .5*sin(2*PI*(Px + vein*A2));",
        ctx,
    )
    .unwrap();
    let prog = b.build().unwrap();
    let handles: Vec<(&str, Handle)> = [
        ("fnoise3 expression", "1 - .35*(1+fnoise3(3*Px,3*Py,3*Pz))"),
        (
            "noise3 gradient",
            "noise3x(Px,Py,Pz) + noise3y(Px,Py,Pz) + noise3z(Px,Py,Pz)",
        ),
        ("stripe", "stripe"),
        ("marble", "marble"),
    ]
    .into_iter()
    .map(|(n, e)| (n, prog.name_or_expression(e, ctx, "bench").unwrap()))
    .collect();
    let xf = FuncTransform::from_xform_args(&["-s", "0.5", "-rz", "30"]).unwrap();
    let args = [0.25, 3.0];
    for (name, h) in &handles {
        let mut ev = Evaluator::new(&prog);
        let mut i = 0u64;
        c.bench_function(&format!("func/{name}"), |bn| {
            bn.iter(|| {
                i += 1;
                let t = i as f64 * 1e-3;
                let hit = RayVars {
                    point: DVec3::new(t, 2.0 * t, 0.5),
                    ..Default::default()
                };
                let env = RayEnv {
                    ray: &hit,
                    xf: &xf,
                    args: &args,
                };
                black_box(ev.eval(h, &env).unwrap())
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
