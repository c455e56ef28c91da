//! The emission plan: partitions, stratification, patterned sources and skies, port
//! occlusion.

use super::{EmissionParams, EmissionPlan};
use crate::photon::port::{self, PortSide, PortSpec};
use crate::scene::{load_str, LoadOptions};
use crate::world::World;
use glam::DVec3;
use std::f64::consts::PI;

fn world(text: &str) -> World {
    World::from_scene(load_str(text, "test", &LoadOptions::default()).expect("parses"))
        .expect("builds")
}

fn params(ds: f64, dp: f64) -> EmissionParams {
    EmissionParams {
        partition: ds,
        pdf_samples: dp,
    }
}

/// A unit floor at z = 0 (so the scene cube is about 1 m) and `extra`.
fn with_floor(extra: &str) -> World {
    world(
        &("void plastic grey 0 0 5 .5 .5 .5 0 0\n\
           grey polygon floor 0 0 12 0 0 0 1 0 0 1 1 0 0 1 0\n"
            .to_string()
            + extra),
    )
}

#[test]
fn big_lights_emit_evenly_from_their_partitions() {
    // A 1 x 1 m downward light just under z = 1: -ds 0.25 cuts it into 4 x 4 cells.
    let w = with_floor("void light l 0 0 3 1 1 1\nl polygon lamp 0 0 12 0 0 1 0 1 1 1 1 1 1 0 1\n");
    let plan = EmissionPlan::build(&w, &[], &params(0.25, 1000.0), 7).unwrap();
    assert_eq!(plan.partitions(), 16);
    // Flux pi L A (exact for a flat unmodified light).
    assert!((plan.total_flux().avg() - PI).abs() < 1e-9);
    let n = 1600u64;
    let mut counts = [0u32; 16];
    for i in 0..n {
        let mut rng = crate::sampling::stream(1, 2, i);
        let e = plan.emit(&w, i, &mut rng, &mut None);
        assert!(e.dir.z < 0.0 && (e.origin.z - 1.0).abs() < 1e-9);
        assert!((e.flux.avg() - PI).abs() < 1e-9, "equal flux photons");
        let (cx, cy) = ((e.origin.x * 4.0) as usize, (e.origin.y * 4.0) as usize);
        counts[cx.min(3) * 4 + cy.min(3)] += 1;
    }
    // Stratified: every cell gets 100 photons to within the Weyl sequence's discrepancy
    // (a few); independent picks would scatter by sqrt(100 * 15/16) = 9.7 per cell, so
    // all 16 within 3 of 100 would happen by chance with probability below 1e-10.
    for c in counts {
        assert!((97..=103).contains(&c), "{counts:?}");
    }
}

#[test]
fn a_brightfunc_lobe_shapes_emission() {
    // Radiance times Dz^4 (Dz: the direction towards the downward light, the cosine):
    // flux pi L A / 3 from the integral of cos^5, photon cosines with mean 6/7.
    let w = with_floor(
        "void brightfunc lobe 2 Dz*Dz*Dz*Dz . 0 0\nlobe light l 0 0 3 2 2 2\n\
         l polygon lamp 0 0 12 0 0 1 0 1 1 1 1 1 1 0 1\n",
    );
    let plan = EmissionPlan::build(&w, &[], &params(0.5, 1000.0), 3).unwrap();
    assert_eq!(plan.partitions(), 4);
    let want = 2.0 * PI / 3.0;
    // Jittered 45 x 140 cells per partition: the integral is within 0.5 %.
    let got = plan.total_flux().avg();
    assert!((got / want - 1.0).abs() < 0.005, "{got} vs {want}");
    let n = 20_000;
    let mut sum = 0.0;
    for i in 0..n {
        let mut rng = crate::sampling::stream(5, 0, i);
        let e = plan.emit(&w, i, &mut rng, &mut None);
        sum += -e.dir.z;
    }
    // The cosine's standard deviation under cos^5 is 0.124: 4 sigma / sqrt(n) = 0.0035,
    // plus the distribution's cell size.
    let mean = sum / n as f64;
    assert!((mean - 6.0 / 7.0).abs() < 0.006, "{mean}");
}

#[test]
fn a_half_bright_sky_emits_from_the_cube_in_proportion() {
    // Radiance 2 towards +x, 0.5 towards -x over the upper hemisphere.
    let w = with_floor(
        "void brightfunc half 2 if(Dx,2,.5) . 0 0\nhalf glow skyglow 0 0 4 1 1 1 0\n\
         skyglow source sky 0 0 4 0 0 1 180\n",
    );
    assert!(w.sources.is_empty(), "a sky is no direct source");
    let plan = EmissionPlan::build(&w, &[], &params(0.1, 500.0), 1).unwrap();
    let n = 20_000;
    let mut bright = 0;
    for i in 0..n {
        let mut rng = crate::sampling::stream(2, 0, i);
        let e = plan.emit(&w, i, &mut rng, &mut None);
        assert!(e.dir.z <= 1e-12, "sky photons travel down");
        if e.dir.x < 0.0 {
            bright += 1;
        }
    }
    // By the cube's symmetry in x, 2 / 2.5 of the photons come from the bright half;
    // binomial sd 0.0028, 4 sigma 0.011.
    let f = bright as f64 / n as f64;
    assert!((f - 0.8).abs() < 0.011, "{f}");
}

#[test]
fn ports_emit_nothing_where_they_do_not_see_the_source() {
    // Sun overhead; a 1 x 1 skylight port at z = 1 emitting down; an opaque overhang at
    // z = 1.5 over its x < 0.5 half.
    let w = with_floor(
        "void light sunlight 0 0 3 1e4 1e4 1e4\nsunlight source sun 0 0 4 0 0 1 0.5\n\
         void glass pane 0 0 3 .9 .9 .9\n\
         pane polygon port 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1\n\
         grey polygon overhang 0 0 12 -0.1 -0.1 1.5 0.5 -0.1 1.5 0.5 1.1 1.5 -0.1 1.1 1.5\n",
    );
    let ports = port::collect(
        &w,
        &[PortSpec {
            modifier: "pane".into(),
            side: PortSide::Back,
        }],
    )
    .unwrap();
    // The scene cube is 1.5 m: -ds 0.05 gives 0.075 m cells, 14 per side, none straddling
    // x = 0.5 by more than a cell.
    let plan = EmissionPlan::build(&w, &ports, &params(0.05, 1000.0), 1).unwrap();
    let omega = 2.0 * PI * (1.0 - 0.25f64.to_radians().cos());
    let open = 1e4 * omega * 0.5;
    let got = plan.total_flux().avg();
    // Half the port sees the sun, to within one column of cells (1/14).
    assert!((got / open - 1.0).abs() < 1.0 / 14.0, "{got} vs {open}");
    for i in 0..2000 {
        let mut rng = crate::sampling::stream(4, 0, i);
        let e = plan.emit(&w, i, &mut rng, &mut None);
        assert!(e.origin.x > 0.5 - 0.075, "{:?}", e.origin);
        assert!(e.dir.z < 0.0);
    }
    // Without the overhang the whole port emits.
    let clear = with_floor(
        "void light sunlight 0 0 3 1e4 1e4 1e4\nsunlight source sun 0 0 4 0 0 1 0.5\n\
         void glass pane 0 0 3 .9 .9 .9\npane polygon port 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1\n",
    );
    let ports = port::collect(
        &clear,
        &[PortSpec {
            modifier: "pane".into(),
            side: PortSide::Back,
        }],
    )
    .unwrap();
    let plan = EmissionPlan::build(&clear, &ports, &params(0.05, 1000.0), 1).unwrap();
    let all = plan.total_flux().avg();
    assert!((all / (2.0 * open) - 1.0).abs() < 1e-3, "{all}");
    let _ = DVec3::ZERO;
}

/// Ports of modifier `pane` in `w`, emitting to `side`.
fn ports_of(w: &World, side: PortSide) -> Vec<port::Port> {
    port::collect(
        w,
        &[PortSpec {
            modifier: "pane".into(),
            side,
        }],
    )
    .unwrap()
}

#[test]
fn a_sky_gradient_through_a_port_follows_the_pattern_per_direction() {
    // Sky radiance Dz (zero at the horizon, 1 at the zenith) through a 1 x 1 skylight
    // port emitting down. Flux per m^2 of port from directions with cos(theta) in
    // [c0, c1]: 2 pi (c1^3 - c0^3) / 3; the bands below carry a quarter each.
    let w = with_floor(
        "void brightfunc grad 2 Dz . 0 0\ngrad glow skyglow 0 0 4 1 1 1 0\n\
         skyglow source sky 0 0 4 0 0 1 180\n\
         void antimatter pane 1 void 0 0\n\
         pane polygon port 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1\n",
    );
    let ports = ports_of(&w, PortSide::Back);
    // -dp 8: a 4 x 13 grid over the hemisphere, cells 0.25 wide in cos(theta) whose edges
    // do not match the bands', so photons carrying their cell's value would misplace flux
    // across the band edges; each photon's own direction makes every band exact.
    let plan = EmissionPlan::build(&w, &ports, &params(0.5, 8.0), 9).unwrap();
    let total = 2.0 * PI / 3.0;
    let edges = [0.0, 0.25f64.cbrt(), 0.5f64.cbrt(), 0.75f64.cbrt(), 1.0];
    let n = 40_000;
    let mut sum = [0.0; 4];
    let mut sq = [0.0; 4];
    let mut ev = None;
    for i in 0..n {
        let mut rng = crate::sampling::stream(8, 0, i);
        let e = plan.emit(&w, i, &mut rng, &mut ev);
        assert!(e.port.is_some() && e.dir.z < 0.0);
        // Starts just above the port, so the port's (antimatter) surface is crossed.
        assert!(
            e.origin.z > 1.0 && e.origin.z < 1.0 + 1e-5,
            "{:?}",
            e.origin
        );
        let c = -e.dir.z;
        let b = edges.partition_point(|&x| x <= c).clamp(1, 4) - 1;
        let f = e.flux.avg();
        sum[b] += f;
        sq[b] += f * f;
    }
    for b in 0..4 {
        let mean = sum[b] / n as f64;
        // Standard error of the band's mean flux per emission, from the samples.
        let se = ((sq[b] / n as f64 - mean * mean) / n as f64).sqrt();
        let want = total / 4.0;
        assert!(
            (mean - want).abs() < 4.0 * se,
            "band {b}: {mean} vs {want} (se {se})"
        );
        assert!(se < 0.03 * want, "band {b}: se {se}");
    }
}

#[test]
fn ring_and_sphere_ports_pass_the_sun_over_their_projected_area() {
    let sun = "void light sunlight 0 0 3 1e4 1e4 1e4\nsunlight source sun 0 0 4 0 0 1 0.5\n";
    let omega = 2.0 * PI * (1.0 - 0.25f64.to_radians().cos());
    // A disc of radius 0.4 at z = 1 facing up, emitting down.
    let w = with_floor(&format!(
        "{sun}void antimatter pane 1 void 0 0\npane ring disc 0 0 8 .5 .5 1 0 0 1 0 .4\n"
    ));
    let plan =
        EmissionPlan::build(&w, &ports_of(&w, PortSide::Back), &params(0.05, 1000.0), 1).unwrap();
    let want = 1e4 * omega * PI * 0.16;
    // Flat port facing the sun: every partition at normal incidence, the area exact.
    assert!((plan.total_flux().avg() / want - 1.0).abs() < 1e-3);
    // The same disc emitting up (towards the sun's side) passes nothing.
    assert!(
        EmissionPlan::build(&w, &ports_of(&w, PortSide::Front), &params(0.05, 1000.0), 1).is_err()
    );
    // A sphere of radius 0.3 emitting inwards: its sunlit half's partitions, each at its
    // own cosine, add up to the disc it casts (pi r^2). Partitions of 0.06 m (a tenth of
    // the diameter) about their centres' normals: 1 %.
    let w = with_floor(&format!(
        "{sun}void antimatter pane 1 void 0 0\npane sphere ball 0 0 4 .5 .5 .5 .3\n"
    ));
    let plan =
        EmissionPlan::build(&w, &ports_of(&w, PortSide::Back), &params(0.05, 1000.0), 1).unwrap();
    let want = 1e4 * omega * PI * 0.09;
    let got = plan.total_flux().avg();
    assert!((got / want - 1.0).abs() < 0.01, "{got} vs {want}");
    let mut ev = None;
    for i in 0..500 {
        let mut rng = crate::sampling::stream(6, 0, i);
        let e = plan.emit(&w, i, &mut rng, &mut ev);
        // Photons start on the upper half (just outside it) and head down into the ball.
        let r = (e.origin - DVec3::new(0.5, 0.5, 0.5)).length();
        assert!(
            e.origin.z > 0.5 - 1e-9 && (r - 0.3).abs() < 1e-5,
            "{:?}",
            e.origin
        );
        assert!(e.dir.z < 0.0);
    }
}

#[test]
fn only_partitionable_surfaces_are_ports() {
    let w = with_floor(
        "void light sunlight 0 0 3 1 1 1\nsunlight source sun 0 0 4 0 0 1 0.5\n\
         void glass pane 0 0 3 .9 .9 .9\npane cone c 0 0 8 0 0 1 0 0 2 .5 .2\n",
    );
    let e = port::collect(
        &w,
        &[PortSpec {
            modifier: "pane".into(),
            side: PortSide::Front,
        }],
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("illegal photon port \"c\": a cone"),
        "{e}"
    );
    // Light sources are never ports (RADIANCE skips them); none left is an error.
    let w = with_floor(
        "void light sunlight 0 0 3 1 1 1\nsunlight source sun 0 0 4 0 0 1 0.5\n\
         void light pane 0 0 3 1 1 1\npane polygon p 0 0 12 0 0 1 1 0 1 1 1 1 0 1 1\n",
    );
    let e = port::collect(
        &w,
        &[PortSpec {
            modifier: "pane".into(),
            side: PortSide::Front,
        }],
    )
    .unwrap_err();
    assert_eq!(e, port::PortError::NoValidPorts);
}

#[test]
fn a_local_glow_radius_bounds_the_first_flight() {
    let w = with_floor("void glow g 0 0 4 1 1 1 0.75\ng sphere ball 0 0 4 .5 .5 1 .1\n");
    let plan = EmissionPlan::build(&w, &[], &params(0.1, 1000.0), 1).unwrap();
    let mut rng = crate::sampling::stream(1, 0, 0);
    let e = plan.emit(&w, 0, &mut rng, &mut None);
    assert_eq!(e.max_dist, 0.75);
    assert!(e.port.is_none());
    let w = with_floor("void light g 0 0 3 1 1 1\ng sphere ball 0 0 4 .5 .5 1 .1\n");
    let plan = EmissionPlan::build(&w, &[], &params(0.1, 1000.0), 1).unwrap();
    let e = plan.emit(&w, 0, &mut rng, &mut None);
    assert_eq!(e.max_dist, f64::INFINITY);
}

#[test]
fn the_guide_table_picks_what_a_binary_search_picks() {
    // Uneven partition fluxes: a triangle's clipped cells (small border cells among full
    // ones), a sphere's equal cells, and a sky's cube faces of very different flux.
    let scenes = [
        "void light l 0 0 3 1 1 1\nl polygon tri 0 0 9 0 0 1 1 0 1 0.3 0.9 1\n",
        "void light l 0 0 3 1 2 3\nl sphere s 0 0 4 .5 .5 .5 .1\n",
        "void light sun 0 0 3 1e6 1e6 1e6\nsun source s 0 0 4 .3 .2 1 .5\n",
    ];
    for text in scenes {
        let w = with_floor(text);
        let plan = EmissionPlan::build(&w, &[], &params(0.03, 50.0), 5).unwrap();
        assert!(plan.partitions() > 10);
        let total = *plan.cdf.last().unwrap();
        let reference = |u: f64| {
            let x = u * total;
            plan.cdf
                .partition_point(|&c| c <= x)
                .min(plan.parts.len() - 1)
        };
        for index in 0..20_000u64 {
            let h = plan
                .weyl_start
                .wrapping_add(index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let u = (h >> 11) as f64 / (1u64 << 53) as f64;
            assert_eq!(plan.partition_of(index), reference(u), "index {index}");
        }
        // The slices' edges, where rounding could put x on either side.
        let g = plan.guide.len();
        for b in 0..g {
            for u in [b as f64 / g as f64, (b as f64 / g as f64).next_up()] {
                let slice = ((u * g as f64) as usize).min(g - 1);
                let mut i = plan.guide[slice] as usize;
                let x = u * total;
                while i < plan.cdf.len() && plan.cdf[i] <= x {
                    i += 1;
                }
                assert_eq!(i.min(plan.parts.len() - 1), reference(u));
            }
        }
    }
}
