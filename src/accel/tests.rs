//! Scene-level tests: analytic hits of every type through the BVH, instances, meshes, scale
//! invariance, and the BVH against brute force.

use super::*;
use crate::geom::hit::MaterialRef;
use crate::mesh::{Triangle, Vertex, NO_MATERIAL};
use crate::scene::{Args, SourcePos};
use glam::{DVec3, Vec3};
use rand::{Rng, SeedableRng};

pub(crate) fn prim(kind: PrimType, name: &str, modifier: Modifier, reals: &[f64]) -> Primitive {
    Primitive {
        modifier,
        kind,
        name: name.to_string(),
        args: Args {
            strings: vec![],
            ints: vec![],
            reals: reals.to_vec(),
        },
        pos: Some(SourcePos {
            file: "test.rad".into(),
            line: 1,
        }),
    }
}

fn with_strings(mut p: Primitive, strings: &[&str]) -> Primitive {
    p.args.strings = strings.iter().map(|s| s.to_string()).collect();
    p
}

fn plastic(name: &str) -> Primitive {
    prim(
        PrimType::Plastic,
        name,
        Modifier::Void,
        &[0.5, 0.5, 0.5, 0.0, 0.0],
    )
}

/// A scene of a material (index 0) and the given surfaces, all using it.
fn scene_of(surfaces: Vec<(PrimType, Vec<f64>)>) -> Scene {
    let mut prims = vec![plastic("mat")];
    for (i, (k, r)) in surfaces.into_iter().enumerate() {
        prims.push(prim(k, &format!("s{i}"), Modifier::Index(0), &r));
    }
    Scene {
        prims,
        files: vec![],
    }
}

fn geometry(scene: &Scene) -> SceneGeometry {
    SceneGeometry::build(scene, &MemoryLoader::default()).expect("scene builds")
}

fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
    Ray::new(DVec3::from(o), DVec3::from(d))
}

/// Tolerance for analytic distances and normals of unit-sized scenes: f64 arithmetic with a
/// few operations and a square root gives ~1e-15; 1e-9 leaves room for the cone's slope.
const TOL: f64 = 1e-9;

fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < TOL
}

#[test]
fn sphere_and_bubble_orientation() {
    let g = geometry(&scene_of(vec![
        (PrimType::Sphere, vec![0.0, 0.0, 0.0, 1.0]),
        (PrimType::Bubble, vec![10.0, 0.0, 0.0, 1.0]),
    ]));
    let h = g
        .intersect(&ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]), f64::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < TOL);
    assert!(close(h.normal, DVec3::Z) && h.front);
    assert_eq!(h.prim(), 1);
    assert_eq!(h.material, MaterialRef::Scene { scene: 0, index: 0 });
    assert_eq!(h.kind, PrimType::Sphere);
    // From inside: the far side, seen from the back.
    let h = g
        .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 5.0)
        .unwrap();
    assert!((h.t - 1.0).abs() < TOL && !h.front && close(h.normal, DVec3::X));
    // Bubble: normal inward, so the outside is the back.
    let h = g
        .intersect(&ray([10.0, 0.0, 5.0], [0.0, 0.0, -1.0]), f64::INFINITY)
        .unwrap();
    assert!(close(h.normal, -DVec3::Z) && !h.front);
    assert_eq!(h.prim(), 2);
}

#[test]
fn negative_sphere_radius_flips_type_with_a_warning() {
    let g = geometry(&scene_of(vec![(
        PrimType::Sphere,
        vec![0.0, 0.0, 0.0, -1.0],
    )]));
    let h = g
        .intersect(&ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]), 10.0)
        .unwrap();
    assert!(close(h.normal, -DVec3::Z));
    assert_eq!(g.warnings().len(), 1);
    assert!(
        g.warnings()[0].contains("negative radius"),
        "{:?}",
        g.warnings()
    );
    assert!(g.warnings()[0].starts_with("test.rad:1: sphere \"s0\""));
}

#[test]
fn polygon_normal_follows_vertex_order() {
    // Counter-clockwise seen from +z: normal +z.
    let g = geometry(&scene_of(vec![(
        PrimType::Polygon,
        vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
    )]));
    let h = g
        .intersect(&ray([0.5, 0.5, 2.0], [0.0, 0.0, -1.0]), 10.0)
        .unwrap();
    assert!((h.t - 2.0).abs() < TOL && close(h.normal, DVec3::Z) && h.front);
    let h = g
        .intersect(&ray([0.5, 0.5, -2.0], [0.0, 0.0, 1.0]), 10.0)
        .unwrap();
    assert!(!h.front);
    assert!(g
        .intersect(&ray([1.5, 0.5, 2.0], [0.0, 0.0, -1.0]), 10.0)
        .is_none());
    // t_max is exclusive of farther hits.
    assert!(g
        .intersect(&ray([0.5, 0.5, 2.0], [0.0, 0.0, -1.0]), 1.5)
        .is_none());
}

#[test]
fn concave_polygon_and_hole_by_seam() {
    // A U shape: the notch (x in 1..2, y in 1..3) is outside.
    let u = vec![
        0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 3.0, 0.0, 2.0, 3.0, 0.0, 2.0, 1.0, 0.0, 1.0, 1.0, 0.0,
        1.0, 3.0, 0.0, 0.0, 3.0, 0.0,
    ];
    // A square 10x10 with a square hole 4..6 joined by a seam from (0,0) to (4,4).
    let holed = vec![
        20.0, 0.0, 0.0, 30.0, 0.0, 0.0, 30.0, 10.0, 0.0, 20.0, 10.0, 0.0, 20.0, 0.0, 0.0, 24.0,
        4.0, 0.0, 24.0, 6.0, 0.0, 26.0, 6.0, 0.0, 26.0, 4.0, 0.0, 24.0, 4.0, 0.0,
    ];
    let g = geometry(&scene_of(vec![
        (PrimType::Polygon, u),
        (PrimType::Polygon, holed),
    ]));
    let down = |x: f64, y: f64| g.intersect(&ray([x, y, 1.0], [0.0, 0.0, -1.0]), 10.0);
    assert!(down(1.5, 2.0).is_none(), "notch of the U");
    assert!(down(0.5, 2.0).is_some() && down(2.5, 2.5).is_some() && down(1.5, 0.5).is_some());
    assert!(down(25.0, 5.0).is_none(), "hole");
    assert!(down(21.0, 8.0).is_some() && down(28.0, 2.0).is_some());
    assert!(g.warnings().is_empty(), "{:?}", g.warnings());
}

#[test]
fn non_planar_and_zero_area_polygons_are_warned_about() {
    let g = geometry(&scene_of(vec![
        (
            PrimType::Polygon,
            vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.3, 0.0, 1.0, 0.0],
        ),
        (
            PrimType::Polygon,
            vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0],
        ),
    ]));
    let w = g.warnings().join("\n");
    assert!(w.contains("s0\": non-planar vertex"), "{w}");
    assert!(w.contains("s1\": zero area"), "{w}");
}

#[test]
fn cone_cup_cylinder_tube() {
    let s = 1.0 / 2f64.sqrt();
    // Cone from an apex at z=0 (r=0) to r=1 at z=1; a horizontal ray at z=0.5 meets it at
    // x=-0.5. Outward normal of a 45-degree cone there: (-1, 0, -1)/sqrt(2).
    let g = geometry(&scene_of(vec![
        (PrimType::Cone, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0]),
        (
            PrimType::Cup,
            vec![10.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 1.0],
        ),
        (
            PrimType::Cylinder,
            vec![20.0, 0.0, 0.0, 20.0, 0.0, 1.0, 1.0],
        ),
        (PrimType::Tube, vec![30.0, 0.0, 0.0, 30.0, 0.0, 1.0, 1.0]),
        // Radii given large end first: RADIANCE swaps the ends; same surface as s0.
        (
            PrimType::Cone,
            vec![40.0, 0.0, 1.0, 40.0, 0.0, 0.0, 1.0, 0.0],
        ),
    ]));
    let hit_at = |x: f64| {
        g.intersect(&ray([x - 5.0, 0.0, 0.5], [1.0, 0.0, 0.0]), 4.9)
            .unwrap()
    };
    let h = hit_at(0.0);
    assert!((h.t - 4.5).abs() < TOL, "{}", h.t);
    assert!(close(h.normal, DVec3::new(-s, 0.0, -s)) && h.front);
    let h = hit_at(10.0);
    assert!(close(h.normal, DVec3::new(s, 0.0, s)) && !h.front);
    let h = hit_at(20.0);
    assert!((h.t - 4.0).abs() < TOL && close(h.normal, -DVec3::X) && h.front);
    let h = hit_at(30.0);
    assert!(close(h.normal, DVec3::X) && !h.front);
    let h = hit_at(40.0);
    assert!((h.t - 4.5).abs() < TOL && close(h.normal, DVec3::new(-s, 0.0, -s)));
    // Beyond the end planes: nothing (z = 1.5).
    assert!(g
        .intersect(&ray([15.0, 0.0, 1.5], [1.0, 0.0, 0.0]), 4.9)
        .is_none());
    // Inside the cylinder, looking out: the back of the far wall.
    let h = g
        .intersect(&ray([20.0, 0.0, 0.5], [0.0, 1.0, 0.0]), 4.0)
        .unwrap();
    assert!((h.t - 1.0).abs() < TOL && !h.front && close(h.normal, DVec3::Y));
}

#[test]
fn cone_radius_rules() {
    let g = geometry(&scene_of(vec![
        // Both radii zero: dropped.
        (PrimType::Cone, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
        // Equal radii: a cylinder.
        (PrimType::Cone, vec![5.0, 0.0, 0.0, 5.0, 0.0, 1.0, 1.0, 1.0]),
        // Negative radii: cone becomes cup.
        (
            PrimType::Cone,
            vec![10.0, 0.0, 0.0, 10.0, 0.0, 1.0, -1.0, -1.0],
        ),
        // Zero-length axis: dropped.
        (
            PrimType::Cylinder,
            vec![20.0, 0.0, 0.0, 20.0, 0.0, 0.0, 1.0],
        ),
    ]));
    let w = g.warnings().join("\n");
    assert!(w.contains("s0\": illegal radii"), "{w}");
    assert!(w.contains("s2\": negative radii"), "{w}");
    assert!(w.contains("s3\": unknown orientation"), "{w}");
    let h = g
        .intersect(&ray([0.0, 0.0, 0.5], [1.0, 0.0, 0.0]), 100.0)
        .unwrap();
    assert_eq!(h.prim(), 2);
    assert!((h.t - 4.0).abs() < TOL && close(h.normal, -DVec3::X));
    let h = g
        .intersect(&ray([8.0, 0.0, 0.5], [1.0, 0.0, 0.0]), 100.0)
        .unwrap();
    assert_eq!(h.prim(), 3);
    assert!(close(h.normal, DVec3::X), "cup normal inward");
}

#[test]
fn ring_faces_its_normal_and_has_a_hole() {
    let g = geometry(&scene_of(vec![(
        PrimType::Ring,
        vec![0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 2.0, 1.0],
    )]));
    let down = |x: f64| g.intersect(&ray([x, 0.0, 3.0], [0.0, 0.0, -1.0]), 10.0);
    let h = down(1.5).unwrap();
    assert!((h.t - 3.0).abs() < TOL && close(h.normal, -DVec3::Z) && !h.front);
    assert!(down(0.5).is_none(), "inner radius");
    assert!(down(2.5).is_none(), "outer radius");
    let bad = SceneGeometry::build(
        &scene_of(vec![(
            PrimType::Ring,
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 1.0],
        )]),
        &MemoryLoader::default(),
    )
    .unwrap_err();
    assert_eq!(bad.to_string(), "test.rad:1: ring \"s0\": negative radii");
}

#[test]
fn wrong_argument_counts_name_the_primitive() {
    let e = SceneGeometry::build(
        &scene_of(vec![(PrimType::Sphere, vec![0.0, 0.0, 1.0])]),
        &MemoryLoader::default(),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "test.rad:1: sphere \"s0\": bad # arguments: expected 4 real arguments, got 3"
    );
    let e = SceneGeometry::build(
        &scene_of(vec![(PrimType::Polygon, vec![0.0; 10])]),
        &MemoryLoader::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("multiple of 3"), "{e}");
}

#[test]
fn distant_source_is_exposed_not_hit() {
    let g = geometry(&scene_of(vec![(
        PrimType::Source,
        vec![0.0, 0.0, 2.0, 0.5],
    )]));
    assert!(g
        .intersect(&ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), f64::INFINITY)
        .is_none());
    let s = g.sources()[0];
    assert_eq!(s.prim, 1);
    assert!(close(s.direction, DVec3::Z));
    // Solid angle of a 0.5-degree disc: 2 pi (1 - cos 0.25 deg) = 5.98e-5 sr.
    let expected = 2.0 * std::f64::consts::PI * (1.0 - 0.25f64.to_radians().cos());
    assert!((s.solid_angle - expected).abs() < 1e-15);
    assert!(s.contains_direction(DVec3::new(0.0, 0.001, 1.0)));
    assert!(!s.contains_direction(DVec3::new(0.0, 0.01, 1.0)));
}

fn unit_sphere_octree() -> Scene {
    Scene {
        prims: vec![
            plastic("inner_mat"),
            prim(
                PrimType::Sphere,
                "ball",
                Modifier::Index(0),
                &[0.0, 0.0, 0.0, 1.0],
            ),
        ],
        files: vec![],
    }
}

#[test]
fn instance_with_scale_and_rotation() {
    let mut loader = MemoryLoader::default();
    loader
        .octrees
        .insert("ball.oct".into(), Arc::new(unit_sphere_octree()));
    let scene = Scene {
        prims: vec![
            plastic("outer_mat"),
            with_strings(
                prim(PrimType::Instance, "i1", Modifier::Void, &[]),
                &["ball.oct", "-s", "2", "-rz", "90", "-t", "10", "0", "0"],
            ),
            with_strings(
                prim(PrimType::Instance, "i2", Modifier::Index(0), &[]),
                &["ball.oct", "-t", "0", "10", "0"],
            ),
        ],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    // Sphere of radius 2 centred at (10, 0, 0).
    let h = g
        .intersect(&ray([10.0, 0.0, 10.0], [0.0, 0.0, -1.0]), 100.0)
        .unwrap();
    assert!((h.t - 8.0).abs() < TOL, "{}", h.t);
    assert!(close(h.point, DVec3::new(10.0, 0.0, 2.0)) && close(h.normal, DVec3::Z));
    assert_eq!(h.chain.as_slice(), &[1, 1]);
    assert_eq!(h.scene, 1);
    assert_eq!(h.material, MaterialRef::Scene { scene: 1, index: 0 });
    let xf = h.object_to_world.unwrap();
    assert!(close(xf.point(DVec3::X), DVec3::new(10.0, 2.0, 0.0)));
    assert_eq!(g.instanced_scene(1).unwrap().prims[1].name, "ball");
    // A side hit: the rotation must not matter for a sphere, the scale must.
    let h = g
        .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 100.0)
        .unwrap();
    assert!((h.t - 8.0).abs() < TOL && close(h.normal, -DVec3::X));
    // The second instance has its own modifier: it replaces the inner one, no transform.
    let h = g
        .intersect(&ray([0.0, 10.0, 10.0], [0.0, 0.0, -1.0]), 100.0)
        .unwrap();
    assert!((h.t - 9.0).abs() < TOL);
    assert_eq!(h.material, MaterialRef::Scene { scene: 0, index: 0 });
    assert!(h.object_to_world.is_none());
    // Both instances share one nested BVH.
    assert!(g.instanced_scene(2).is_none());
    // Shadow rays see instances.
    assert!(g.occluded(&ray([0.0, 10.0, 10.0], [0.0, 0.0, -1.0]), 100.0));
    assert!(!g.occluded(&ray([0.0, 10.0, 10.0], [0.0, 0.0, -1.0]), 8.5));
}

#[test]
fn instance_errors() {
    let scene = Scene {
        prims: vec![with_strings(
            prim(PrimType::Instance, "i", Modifier::Void, &[]),
            &["missing.oct"],
        )],
        files: vec![],
    };
    let e = SceneGeometry::build(&scene, &MemoryLoader::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "test.rad:1: instance \"i\": cannot load \"missing.oct\": no octree \"missing.oct\" in memory"
    );
    let mut loader = MemoryLoader::default();
    loader.octrees.insert(
        "self.oct".into(),
        Arc::new(Scene {
            prims: vec![with_strings(
                prim(PrimType::Instance, "me", Modifier::Void, &[]),
                &["self.oct"],
            )],
            files: vec![],
        }),
    );
    let scene = Scene {
        prims: vec![with_strings(
            prim(PrimType::Instance, "i", Modifier::Void, &[]),
            &["self.oct"],
        )],
        files: vec![],
    };
    let e = SceneGeometry::build(&scene, &loader).unwrap_err();
    assert!(matches!(e, GeomError::Cycle { .. }), "{e}");
    let scene = Scene {
        prims: vec![with_strings(
            prim(PrimType::Instance, "i", Modifier::Void, &[]),
            &["self.oct", "-s"],
        )],
        files: vec![],
    };
    let e = SceneGeometry::build(&scene, &loader).unwrap_err();
    assert_eq!(
        e.to_string(),
        "test.rad:1: instance \"i\": transform option -s expects 1 value(s)"
    );
}

/// Two triangles making the unit square in z=0, with vertex normals tilted at x=1 and uv.
fn square_mesh() -> Mesh {
    let v = |x: f64, y: f64, n: Vec3| Vertex {
        position: DVec3::new(x, y, 0.0),
        normal: Some(n.normalize()),
        uv: Some([x, y * 2.0]),
    };
    let tilted = Vec3::new(1.0, 0.0, 1.0);
    Mesh {
        vertices: vec![
            v(0.0, 0.0, Vec3::Z),
            v(1.0, 0.0, tilted),
            v(1.0, 1.0, tilted),
            v(0.0, 1.0, Vec3::Z),
        ],
        triangles: vec![
            Triangle {
                vertices: [0, 1, 2],
                material: 0,
            },
            Triangle {
                vertices: [0, 2, 3],
                material: NO_MATERIAL,
            },
        ],
        material_names: vec!["red".into()],
        modifiers: vec![],
    }
}

#[test]
fn mesh_normals_uv_and_materials() {
    let mut loader = MemoryLoader::default();
    loader
        .meshes
        .insert("sq.rtm".into(), Arc::new(square_mesh()));
    let scene = Scene {
        prims: vec![
            plastic("red"),
            with_strings(
                prim(PrimType::Mesh, "m", Modifier::Void, &[]),
                &["sq.rtm", "-s", "2"],
            ),
        ],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    // World square is 2x2. Hit (1.5, 0.5) world = (0.75, 0.25) local, in triangle 0.
    let h = g
        .intersect(&ray([1.5, 0.5, 3.0], [0.0, 0.0, -1.0]), 10.0)
        .unwrap();
    assert!((h.t - 3.0).abs() < TOL && close(h.normal, DVec3::Z) && h.front);
    assert_eq!(h.chain.as_slice(), &[1, 0]);
    assert_eq!(h.kind, PrimType::Mesh);
    assert_eq!(h.mesh, Some(0));
    assert_eq!(h.material, MaterialRef::Scene { scene: 0, index: 0 });
    // Weights at local (0.75, 0.25): v0 0.25, v1 0.5, v2 0.25, so the shading normal is
    // 0.25 Z + 0.75 (1,0,1)/sqrt2, normalised; uv interpolates linearly to (0.75, 0.5).
    let t = DVec3::new(1.0, 0.0, 1.0).normalize();
    let expected = (DVec3::Z * 0.25 + t * 0.75).normalize();
    // f32 vertex normals: tolerance 1e-6.
    assert!(
        (h.shading_normal - expected).length() < 1e-6,
        "{:?}",
        h.shading_normal
    );
    assert!((h.uv[0] - 0.75).abs() < TOL && (h.uv[1] - 0.5).abs() < TOL);
    assert!(h.object_to_world.is_some());
    // Triangle 1 has no slot: it takes the (void) mesh modifier.
    let h = g
        .intersect(&ray([0.5, 1.5, 3.0], [0.0, 0.0, -1.0]), 10.0)
        .unwrap();
    assert_eq!(h.chain.as_slice(), &[1, 1]);
    assert_eq!(h.material, MaterialRef::Void);
    // Local (0.25, 0.75) in triangle (v0, v2, v3): weights 0.25, 0.25, 0.5.
    let expected = (DVec3::Z * 0.75 + t * 0.25).normalize();
    assert!(
        (h.shading_normal - expected).length() < 1e-6,
        "{:?}",
        h.shading_normal
    );
    assert!(g
        .intersect(&ray([2.5, 0.5, 3.0], [0.0, 0.0, -1.0]), 10.0)
        .is_none());
}

#[test]
fn mesh_modifier_overrides_triangle_materials() {
    let mut loader = MemoryLoader::default();
    loader
        .meshes
        .insert("sq.rtm".into(), Arc::new(square_mesh()));
    let scene = Scene {
        prims: vec![
            plastic("red"),
            plastic("blue"),
            with_strings(
                prim(PrimType::Mesh, "m", Modifier::Index(1), &[]),
                &["sq.rtm"],
            ),
        ],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    for x in [0.75, 0.25] {
        let h = g
            .intersect(&ray([x, 0.5, 3.0], [0.0, 0.0, -1.0]), 10.0)
            .unwrap();
        assert_eq!(h.material, MaterialRef::Scene { scene: 0, index: 1 });
    }
}

/// A closed triangulated sphere (latitude-longitude), unit radius.
pub(crate) fn sphere_mesh(rings: usize, segments: usize) -> Mesh {
    let mut vertices = Vec::new();
    for i in 0..=rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            let p = DVec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            vertices.push(Vertex {
                position: p,
                normal: Some(p.as_vec3()),
                uv: None,
            });
        }
    }
    let idx = |i: usize, j: usize| (i * segments + j % segments) as u32;
    let mut triangles = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j));
            // Outward: counter-clockwise seen from outside. The pole rows hold zero-area
            // triangles (coincident vertices), which the builder skips.
            triangles.push(Triangle {
                vertices: [a, d, c],
                material: NO_MATERIAL,
            });
            triangles.push(Triangle {
                vertices: [a, c, b],
                material: NO_MATERIAL,
            });
        }
    }
    Mesh {
        vertices,
        triangles,
        material_names: vec![],
        modifiers: vec![],
    }
}

#[test]
fn closed_mesh_is_watertight_from_inside() {
    let mut loader = MemoryLoader::default();
    loader
        .meshes
        .insert("ball.rtm".into(), Arc::new(sphere_mesh(40, 80)));
    let scene = Scene {
        prims: vec![with_strings(
            prim(PrimType::Mesh, "m", Modifier::Void, &[]),
            &["ball.rtm", "-s", "3", "-t", "1", "2", "3"],
        )],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let centre = DVec3::new(1.0, 2.0, 3.0);
    for _ in 0..20000 {
        let d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
        if d.length_squared() < 1e-6 {
            continue;
        }
        // Aimed at vertices and edges too: origins at the centre see the poles and seams.
        let r = Ray::new(centre + d * 0.01, d);
        let h = g.intersect(&r, f64::INFINITY);
        let h = h.unwrap_or_else(|| panic!("ray {r:?} leaked out of the closed mesh"));
        assert!(!h.front, "inside is the back of an outward mesh");
    }
}

/// A few of every simple type, scaled by `s`.
fn mixed_scene(s: f64) -> Scene {
    let p = |v: &[f64]| v.iter().map(|x| x * s).collect::<Vec<f64>>();
    scene_of(vec![
        (PrimType::Sphere, p(&[0.0, 0.0, 0.0, 1.0])),
        (PrimType::Bubble, p(&[3.0, 0.0, 0.0, 0.7])),
        (
            PrimType::Polygon,
            p(&[
                -5.0, -5.0, -2.0, 5.0, -5.0, -2.0, 5.0, 5.0, -2.0, -5.0, 5.0, -2.0,
            ]),
        ),
        (
            PrimType::Cone,
            p(&[0.0, 3.0, -1.0, 0.0, 3.0, 1.0, 0.2, 0.8]),
        ),
        (
            PrimType::Cylinder,
            p(&[-3.0, 0.0, -1.0, -3.0, 0.0, 1.0, 0.5]),
        ),
        (
            PrimType::Ring,
            p(&[0.0, -3.0, 0.0, 0.0, 1.0, 1.0, 0.3, 0.9]),
        ),
    ])
}

#[test]
fn same_scene_at_every_scale_intersects_the_same() {
    let reference = geometry(&mixed_scene(1.0));
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let rays: Vec<(DVec3, DVec3)> = (0..400)
        .map(|_| {
            let o = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 8.0 - DVec3::splat(4.0);
            let d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
            (o, d)
        })
        .collect();
    for s in [1e-3, 1e-1, 1e1, 1e3, 1e5] {
        let g = geometry(&mixed_scene(s));
        for (o, d) in &rays {
            let a = reference.intersect(&Ray::new(*o, *d), f64::INFINITY);
            let b = g.intersect(&Ray::new(*o * s, *d), f64::INFINITY);
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert_eq!(a.prim(), b.prim(), "scale {s}");
                    // Relative tolerance: the scaled arguments differ from exact multiples
                    // by an ulp, and f64 carries ~16 digits.
                    assert!((b.t / s - a.t).abs() < 1e-9 * a.t.max(1.0), "scale {s}");
                    assert!((a.normal - b.normal).length() < 1e-9 && a.front == b.front);
                    // A secondary ray leaving the surface on either side: same next hit.
                    for dir in [a.normal, -a.normal, (a.normal + *d).normalize()] {
                        if !dir.is_finite() {
                            continue;
                        }
                        let na = reference.intersect(&a.spawn_ray(dir), f64::INFINITY);
                        let nb = g.intersect(&b.spawn_ray(dir), f64::INFINITY);
                        assert_eq!(
                            na.map(|h| h.prim()),
                            nb.map(|h| h.prim()),
                            "scale {s}, secondary"
                        );
                        if let (Some(na), Some(nb)) = (na, nb) {
                            // Never the same surface at (almost) the same point.
                            assert!(na.t > 1e-6, "self-hit at scale 1: {}", na.t);
                            assert!(nb.t / s > 1e-6, "self-hit at scale {s}: {}", nb.t);
                            assert!((nb.t / s - na.t).abs() < 1e-8 * na.t.max(1.0));
                        }
                    }
                }
                (a, b) => panic!("scale {s}: {:?} vs {:?}", a.map(|h| h.t), b.map(|h| h.t)),
            }
        }
    }
}

#[test]
fn bvh_matches_brute_force_on_random_scenes() {
    for seed in 0..4u64 {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let mut surfaces = Vec::new();
        for _ in 0..300 {
            let c = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 20.0;
            let r: f64 = rng.gen_range(0.05..0.8);
            let k = rng.gen_range(0..4);
            let e = DVec3::new(rng.gen(), rng.gen(), rng.gen()) - DVec3::splat(0.5);
            let entry = match k {
                0 => (PrimType::Sphere, vec![c.x, c.y, c.z, r]),
                1 => {
                    let a = c + e;
                    let b = c + e.cross(DVec3::Z);
                    (
                        PrimType::Polygon,
                        vec![c.x, c.y, c.z, a.x, a.y, a.z, b.x, b.y, b.z],
                    )
                }
                2 => {
                    let b = c + e * 2.0;
                    (
                        PrimType::Cone,
                        vec![c.x, c.y, c.z, b.x, b.y, b.z, r * 0.3, r],
                    )
                }
                _ => (
                    PrimType::Ring,
                    vec![c.x, c.y, c.z, e.x, e.y, e.z, r * 0.5, r],
                ),
            };
            surfaces.push(entry);
        }
        let scene = scene_of(surfaces);
        let g = geometry(&scene);
        // Brute force over the same shapes.
        let shapes: Vec<(u32, Shape)> = scene
            .prims
            .iter()
            .enumerate()
            .skip(1)
            .filter_map(|(i, p)| {
                let mut w = Warnings::default();
                let r = &p.args.reals;
                let s = match p.kind {
                    PrimType::Sphere => Sphere::from_args(r, false, &mut w).map(Shape::Sphere),
                    PrimType::Polygon => Polygon::from_args(r, &mut w).map(Shape::Polygon),
                    PrimType::Cone => Cone::cone_from_args(r, false, &mut w).map(Shape::Cone),
                    _ => Ring::from_args(r, &mut w).map(Shape::Ring),
                };
                s.ok().map(|s| (i as u32, s))
            })
            .collect();
        for _ in 0..500 {
            let o = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 24.0 - DVec3::splat(2.0);
            let d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
            let r = Ray::new(o, d);
            let mut best: Option<(u32, f64)> = None;
            for (i, s) in &shapes {
                let t_max = best.map_or(f64::INFINITY, |b| b.1);
                if let Some(t) = s.intersect_simple(&r, t_max) {
                    best = Some((*i, t));
                }
            }
            let h = g.intersect(&r, f64::INFINITY);
            assert_eq!(h.map(|h| (h.prim(), h.t)), best, "seed {seed}");
            assert_eq!(g.occluded(&r, f64::INFINITY), best.is_some());
            // Skipping the nearest surface and another one: occluded exactly when a third
            // surface is hit.
            if let Some((first, _)) = best {
                let other = rng.gen_range(1..scene.prims.len() as u32);
                let third = shapes.iter().any(|(i, s)| {
                    *i != first && *i != other && s.intersect_simple(&r, f64::INFINITY).is_some()
                });
                let skipped = g.occluded_except(&r, f64::INFINITY, first, Some(other));
                assert_eq!(skipped, third, "seed {seed}");
            }
        }
    }
}

#[test]
fn occluded_except_passes_over_the_named_surfaces_only() {
    // Two spheres on the ray, at t = 4 (prim 1) and t = 8 (prim 2): a flat level.
    let g = geometry(&scene_of(vec![
        (PrimType::Sphere, vec![0.0, 0.0, 0.0, 1.0]),
        (PrimType::Sphere, vec![0.0, 0.0, -5.0, 1.0]),
    ]));
    let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
    assert!(
        g.occluded_except(&r, 100.0, 1, None),
        "the far sphere still blocks"
    );
    assert!(
        g.occluded_except(&r, 100.0, 2, None),
        "the near sphere blocks"
    );
    assert!(
        !g.occluded_except(&r, 100.0, 1, Some(2)),
        "both passed over"
    );
    assert!(
        !g.occluded_except(&r, 6.0, 1, None),
        "the far sphere lies beyond t_max"
    );
    assert!(g.occluded_except(&r, 6.0, 2, None));
}

#[test]
fn filter_skips_rejected_hits() {
    let g = geometry(&scene_of(vec![
        (PrimType::Sphere, vec![0.0, 0.0, 0.0, 1.0]),
        (PrimType::Sphere, vec![0.0, 0.0, -5.0, 1.0]),
    ]));
    let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
    let skip_first = |h: &Hit| h.prim() != 1;
    let h = g.intersect_filtered(&r, 100.0, &skip_first).unwrap();
    assert_eq!(h.prim(), 2);
    assert!((h.t - 9.0).abs() < TOL);
    assert!(!g.occluded_filtered(&r, 100.0, &|_| false));
    assert!(g.occluded_filtered(&r, 100.0, &skip_first));
}

/// The six faces of the box `lo..hi` as outward polygons.
fn box_faces(lo: DVec3, hi: DVec3) -> Vec<(PrimType, Vec<f64>)> {
    let c = |x: usize, y: usize, z: usize| {
        [
            if x == 0 { lo.x } else { hi.x },
            if y == 0 { lo.y } else { hi.y },
            if z == 0 { lo.z } else { hi.z },
        ]
    };
    let faces = [
        [c(0, 0, 0), c(0, 1, 0), c(1, 1, 0), c(1, 0, 0)],
        [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
        [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
        [c(0, 1, 0), c(0, 1, 1), c(1, 1, 1), c(1, 1, 0)],
        [c(0, 0, 0), c(0, 0, 1), c(0, 1, 1), c(0, 1, 0)],
        [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
    ];
    faces
        .iter()
        .map(|f| (PrimType::Polygon, f.concat()))
        .collect()
}

#[test]
fn closed_polygon_box_has_no_leaks_at_edges_and_corners() {
    for s in [1e-3, 1.0, 1e5] {
        let g = geometry(&scene_of(box_faces(DVec3::splat(-s), DVec3::splat(s))));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        for i in 0..4000 {
            // Aim at edges and corners: targets with two or three coordinates at +-s.
            let mut target = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 * s - s;
            let snap = if i % 2 == 0 { 2 } else { 3 };
            for a in 0..snap {
                target[(a + i) % 3] = if rng.gen::<bool>() { s } else { -s };
            }
            let origin = (DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5) * s;
            let r = Ray::new(origin, target - origin);
            let h = g.intersect(&r, f64::INFINITY);
            assert!(
                h.is_some(),
                "scale {s}: ray {r:?} towards {target:?} escaped"
            );
            assert!(!h.unwrap().front, "inside of an outward box is the back");
        }
    }
}

#[test]
fn thin_and_distant_geometry_is_found() {
    // A sphere of radius 1e-6 a thousand units away, and a sliver polygon 1e-7 wide.
    let g = geometry(&scene_of(vec![
        (PrimType::Sphere, vec![1000.0, 0.0, 0.0, 1e-6]),
        (
            PrimType::Polygon,
            vec![
                0.0, 5.0, -1.0, 1e-7, 5.0, -1.0, 1e-7, 5.0, 1.0, 0.0, 5.0, 1.0,
            ],
        ),
    ]));
    let h = g
        .intersect(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f64::INFINITY)
        .unwrap();
    // Tolerance: 1e-6 of 1000 is what f64 resolves with ample margin.
    assert!((h.t - (1000.0 - 1e-6)).abs() < 1e-9, "{}", h.t);
    let h = g
        .intersect(&ray([5e-8, 0.0, 0.0], [0.0, 1.0, 0.0]), f64::INFINITY)
        .unwrap();
    assert_eq!(h.prim(), 2);
}

#[test]
fn geometry_is_shareable_between_threads() {
    fn assert_sync<T: Sync + Send>() {}
    assert_sync::<SceneGeometry>();
    assert_sync::<MemoryLoader>();
}

#[test]
fn nested_instances_compose_transforms() {
    let mut loader = MemoryLoader::default();
    loader
        .octrees
        .insert("ball.oct".into(), Arc::new(unit_sphere_octree()));
    loader.octrees.insert(
        "two.oct".into(),
        Arc::new(Scene {
            prims: vec![with_strings(
                prim(PrimType::Instance, "inner", Modifier::Void, &[]),
                &["ball.oct", "-t", "5", "0", "0"],
            )],
            files: vec![],
        }),
    );
    let scene = Scene {
        prims: vec![with_strings(
            prim(PrimType::Instance, "outer", Modifier::Void, &[]),
            &["two.oct", "-s", "3", "-mx"],
        )],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    // Ball centre: (5,0,0) -> scaled (15,0,0) -> mirrored (-15,0,0); radius 3.
    let h = g
        .intersect(&ray([-15.0, 0.0, 10.0], [0.0, 0.0, -1.0]), 100.0)
        .unwrap();
    assert!((h.t - 7.0).abs() < TOL && close(h.normal, DVec3::Z) && h.front);
    assert_eq!(h.chain.as_slice(), &[0, 0, 1]);
    assert_eq!(h.scene, 2, "the ball's own scene");
    let xf = h.object_to_world.unwrap();
    assert!(close(xf.point(DVec3::ZERO), DVec3::new(-15.0, 0.0, 0.0)));
    assert!(close(xf.point(DVec3::X), DVec3::new(-18.0, 0.0, 0.0)));
}

#[test]
fn filter_rejecting_the_near_side_finds_the_far_side() {
    let g = geometry(&scene_of(vec![(
        PrimType::Sphere,
        vec![0.0, 0.0, 0.0, 1.0],
    )]));
    let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
    let backs_only = |h: &Hit| !h.front;
    let h = g.intersect_filtered(&r, 100.0, &backs_only).unwrap();
    assert!((h.t - 6.0).abs() < TOL && !h.front);
    assert!(g.intersect_filtered(&r, 5.5, &backs_only).is_none());
}

#[test]
fn mesh_slot_resolution_and_errors() {
    let mut own = square_mesh();
    own.material_names = vec!["inside".into()];
    own.modifiers = vec![plastic("inside")];
    let mut unknown = square_mesh();
    unknown.material_names = vec!["nowhere".into()];
    let mut broken = square_mesh();
    broken.triangles[1].vertices[2] = 9;
    let mut loader = MemoryLoader::default();
    loader.meshes.insert("own.rtm".into(), Arc::new(own));
    loader
        .meshes
        .insert("unknown.rtm".into(), Arc::new(unknown));
    loader.meshes.insert("broken.rtm".into(), Arc::new(broken));
    let mesh_prim =
        |file: &str| with_strings(prim(PrimType::Mesh, "m", Modifier::Void, &[]), &[file]);
    let scene = Scene {
        prims: vec![plastic("inside"), mesh_prim("own.rtm")],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    let h = g
        .intersect(&ray([0.75, 0.25, 1.0], [0.0, 0.0, -1.0]), 10.0)
        .unwrap();
    assert_eq!(h.material, MaterialRef::MeshModifier { mesh: 0, index: 0 });
    assert_eq!(g.mesh(0).unwrap().modifiers[0].name, "inside");
    let scene = Scene {
        prims: vec![mesh_prim("unknown.rtm")],
        files: vec![],
    };
    let g = SceneGeometry::build(&scene, &loader).unwrap();
    assert_eq!(
        g.warnings(),
        &["test.rad:1: mesh \"m\": undefined modifier \"nowhere\"".to_string()]
    );
    let scene = Scene {
        prims: vec![mesh_prim("broken.rtm")],
        files: vec![],
    };
    let e = SceneGeometry::build(&scene, &loader).unwrap_err();
    assert_eq!(
        e.to_string(),
        "test.rad:1: mesh \"m\": mesh \"broken.rtm\": triangle 1 refers to vertex 9, but the mesh has 4 vertices"
    );
}

#[test]
fn closed_can_has_no_leaks_at_its_rims() {
    for s in [1e-3, 1.0, 1e5] {
        // A cylinder of radius s from z=-s to z=s, closed by two outward rings.
        let g = geometry(&scene_of(vec![
            (PrimType::Cylinder, vec![0.0, 0.0, -s, 0.0, 0.0, s, s]),
            (PrimType::Ring, vec![0.0, 0.0, s, 0.0, 0.0, 1.0, 0.0, s]),
            (PrimType::Ring, vec![0.0, 0.0, -s, 0.0, 0.0, -1.0, 0.0, s]),
        ]));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        for _ in 0..4000 {
            let phi: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let z = if rng.gen::<bool>() { s } else { -s };
            let target = DVec3::new(s * phi.cos(), s * phi.sin(), z);
            let origin = (DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5) * s;
            let r = Ray::new(origin, target - origin);
            assert!(
                g.intersect(&r, f64::INFINITY).is_some(),
                "scale {s}: ray {r:?} towards the rim at {target:?} escaped"
            );
        }
    }
}

#[test]
fn negative_zero_direction_components_hit() {
    // -DVec3::Z is (-0.0, -0.0, -1.0): the -0.0 reciprocals are -inf, and the slab test must
    // treat them as negative directions. A ray straight down onto polygons and a sphere.
    let g = geometry(&scene_of(vec![
        (
            PrimType::Polygon,
            vec![
                -1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0,
            ],
        ),
        (PrimType::Sphere, vec![5.0, 0.0, 0.0, 1.0]),
    ]));
    for (origin, t) in [([0.0, 0.0, 3.0], 3.0), ([5.0, 0.0, 3.0], 2.0)] {
        let r = Ray::new(DVec3::from(origin), -DVec3::Z);
        assert!(r.dir.x.is_sign_negative() && r.dir.y.is_sign_negative());
        let h = g.intersect(&r, f64::INFINITY).expect("hit straight below");
        assert!((h.t - t).abs() < TOL, "{}", h.t);
        assert!(g.occluded(&r, f64::INFINITY));
    }
}

/// Flat levels (at most `FLAT_MAX` surfaces, walked per direction octant, any-hit walks
/// unsorted) against brute force, for rays of every octant and the axis-parallel ones.
#[test]
fn flat_levels_match_brute_force_in_every_octant() {
    for seed in 0..6u64 {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(100 + seed);
        let n = rng.gen_range(2..=super::flat::FLAT_MAX);
        let mut surfaces = Vec::new();
        for _ in 0..n {
            let c = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 6.0;
            let r: f64 = rng.gen_range(0.2..1.5);
            let e = DVec3::new(rng.gen(), rng.gen(), rng.gen()) - DVec3::splat(0.5);
            if rng.gen::<bool>() {
                surfaces.push((PrimType::Sphere, vec![c.x, c.y, c.z, r]));
            } else {
                let a = c + e * 3.0;
                let b = c + e.cross(DVec3::Z) * 3.0;
                surfaces.push((
                    PrimType::Polygon,
                    vec![c.x, c.y, c.z, a.x, a.y, a.z, b.x, b.y, b.z],
                ));
            }
        }
        let scene = scene_of(surfaces);
        let g = geometry(&scene);
        let shapes: Vec<(u32, Shape)> = (1..scene.prims.len())
            .filter_map(|i| {
                let p = &scene.prims[i];
                let mut w = Warnings::default();
                let s = match p.kind {
                    PrimType::Sphere => {
                        Sphere::from_args(&p.args.reals, false, &mut w).map(Shape::Sphere)
                    }
                    _ => Polygon::from_args(&p.args.reals, &mut w).map(Shape::Polygon),
                };
                s.ok().map(|s| (i as u32, s))
            })
            .collect();
        for k in 0..800 {
            let o = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 8.0 - DVec3::ONE;
            let mut d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
            if k % 10 == 0 {
                // Axis-parallel, with zero (and negative zero) components.
                d = [DVec3::X, -DVec3::Y, DVec3::new(0.0, -0.0, 1.0)][k / 10 % 3];
            }
            let r = Ray::new(o, d);
            let t_max = if k % 3 == 0 { 4.0 } else { f64::INFINITY };
            let mut best: Option<(u32, f64)> = None;
            for (i, s) in &shapes {
                let limit = best.map_or(t_max, |b| b.1);
                if let Some(t) = s.intersect_simple(&r, limit) {
                    best = Some((*i, t));
                }
            }
            let h = g.intersect(&r, t_max);
            assert_eq!(h.map(|h| (h.prim(), h.t)), best, "seed {seed} ray {k}");
            assert_eq!(g.occluded(&r, t_max), best.is_some(), "seed {seed} ray {k}");
            if let Some((first, _)) = best {
                let other = rng.gen_range(1..scene.prims.len() as u32);
                let third = shapes.iter().any(|(i, s)| {
                    *i != first && *i != other && s.intersect_simple(&r, t_max).is_some()
                });
                assert_eq!(g.occluded_except(&r, t_max, first, Some(other)), third);
            }
        }
    }
}

/// A ray spawned off a polygon in any direction finds what it would find if the polygon
/// were tested too: the skip of `intersect_except` changes no answer.
#[test]
fn rays_leaving_a_polygon_never_meet_it_again() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
    for s in [1e-3, 1.0, 1e5] {
        let scene = scene_of(box_faces(DVec3::splat(-s), DVec3::splat(s)));
        let g = geometry(&scene);
        for _ in 0..3000 {
            let o = (DVec3::new(rng.gen(), rng.gen(), rng.gen()) - 0.5) * s;
            let d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
            let Some(hit) = g.intersect(&Ray::new(o, d), f64::INFINITY) else {
                continue;
            };
            let origin = hit.flat_top_surface();
            assert_eq!(origin, Some(hit.prim()), "a top-scene polygon");
            // Away from the face and back into the box, grazing included.
            let mut dir = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - DVec3::ONE;
            if rng.gen_range(0..8) == 0 {
                dir -= hit.normal * dir.dot(hit.normal);
            }
            let r = hit.spawn_ray(dir);
            let all = g.intersect(&r, f64::INFINITY);
            let skipping = g.intersect_except(&r, f64::INFINITY, origin);
            assert_eq!(
                all.as_ref().map(|h| (h.prim(), h.t)),
                skipping.as_ref().map(|h| (h.prim(), h.t)),
                "scale {s}"
            );
            assert!(all.is_none_or(|h| h.prim() != hit.prim()));
        }
    }
}
