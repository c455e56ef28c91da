//! Ray intersection with every RADIANCE surface type.
//!
//! Each surface family has its file: [`sphere`] (sphere, bubble), [`polygon`], [`cone`]
//! (cone, cup, cylinder, tube), [`ring`], [`source`] (distant sources: not hit, sampled),
//! [`triangle`] (the watertight test of mesh triangles), [`mesh`] (mesh files, with their own
//! BVH), [`instance`] (octree instances: a nested BVH). A shape answers two questions: the
//! distance of the nearest hit in a range, and the surface at that distance. The [`Hit`]
//! record ([`hit`]) carries what the renderer needs; [`Ray`] ([`ray`]) carries the
//! scale-relative offset rules.
//!
//! Orientation follows RADIANCE (ray.html, src/rt/o_*.c): the ray is on the front side when
//! `dot(dir, normal) < 0`; every surface is hit from both sides.

pub mod cone;
pub mod hit;
pub mod instance;
pub mod mesh;
pub mod polygon;
mod quadratic;
pub mod ray;
pub mod ring;
pub mod source;
pub mod sphere;
pub mod triangle;

pub use cone::Cone;
pub use hit::{Hit, IndexChain, MaterialRef, MeshId, SceneId, MAX_NESTING};
pub use instance::Instance;
pub use mesh::{MeshGeometry, MeshShape};
pub use polygon::Polygon;
pub use ray::Ray;
pub use ring::Ring;
pub use source::DistantSource;
pub use sphere::Sphere;

use crate::accel::Aabb;
use glam::DVec3;

/// What is wrong with one surface primitive's arguments.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ShapeSetupError {
    #[error("bad # arguments: expected {expected}, got {got}")]
    ArgCount { expected: &'static str, got: usize },
    /// RADIANCE drops such surfaces with a warning (already pushed to the warnings).
    #[error("{0}")]
    Degenerate(&'static str),
    /// RADIANCE stops with a user error.
    #[error("{0}")]
    Invalid(&'static str),
}

/// Warnings about one primitive (RADIANCE's `objerror(o, WARNING, ...)`); the builder adds
/// the file, line and name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Warnings(pub Vec<&'static str>);

impl Warnings {
    pub fn push(&mut self, message: &'static str) {
        self.0.push(message);
    }
}

/// A point on a simple surface: re-projected position, RADIANCE-oriented unit normal, and the
/// surface's size (for relative offsets).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub point: DVec3,
    pub normal: DVec3,
    pub extent: f64,
}

/// One surface primitive prepared for intersection.
#[derive(Clone, Debug)]
pub enum Shape {
    Sphere(Sphere),
    Polygon(Polygon),
    Cone(Cone),
    Ring(Ring),
    // Boxed: they are rare and large (a transform each), and the entry array stays compact.
    Instance(Box<Instance>),
    Mesh(Box<MeshShape>),
}

impl Shape {
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Sphere(s) => s.bounds(),
            Shape::Polygon(p) => p.bounds(),
            Shape::Cone(c) => c.bounds(),
            Shape::Ring(r) => r.bounds(),
            Shape::Instance(i) => i.bounds(),
            Shape::Mesh(m) => m.bounds(),
        }
    }

    /// The box an index culls with: [`Shape::bounds`], or a tighter one where the shape
    /// has it (polygons).
    pub fn cull_bounds(&self) -> Aabb {
        match self {
            Shape::Polygon(p) => p.cull_bounds(),
            other => other.bounds(),
        }
    }

    /// For simple shapes: the distance of the nearest hit in `(ray.t_min, t_max)`.
    #[inline]
    pub fn intersect_simple(&self, ray: &Ray, t_max: f64) -> Option<f64> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Polygon(p) => p.intersect(ray, t_max),
            Shape::Cone(c) => c.intersect(ray, t_max),
            Shape::Ring(r) => r.intersect(ray, t_max),
            Shape::Instance(_) | Shape::Mesh(_) => None,
        }
    }

    /// For simple shapes: the surface at distance `t` (from [`Shape::intersect_simple`]).
    pub fn surface(&self, ray: &Ray, t: f64) -> Option<SurfacePoint> {
        match self {
            Shape::Sphere(s) => Some(s.surface(ray, t)),
            Shape::Polygon(p) => Some(p.surface(ray, t)),
            Shape::Cone(c) => Some(c.surface(ray, t)),
            Shape::Ring(r) => Some(r.surface(ray, t)),
            Shape::Instance(_) | Shape::Mesh(_) => None,
        }
    }
}

/// The axis along which `v` is largest in magnitude (ties go to the later axis: y over x,
/// z over both). Polygons drop it to project their inside test to 2-D, the watertight
/// triangle test permutes it to z, and the light's emission cells project as polygons do.
#[inline]
pub fn largest_axis(v: DVec3) -> usize {
    let a = v.abs();
    if a.x > a.y {
        if a.x > a.z {
            0
        } else {
            2
        }
    } else if a.y > a.z {
        1
    } else {
        2
    }
}
