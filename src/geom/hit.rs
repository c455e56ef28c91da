//! The record of a ray hitting a surface: where, which way the surface faces, which primitive
//! (through any instances and meshes), what material applies, and the pattern coordinates.

use super::ray::{offset_distance, Ray};
use crate::scene::{ObjIndex, PrimType};
use crate::transform::Transform;
use glam::DVec3;

/// Which loaded scene a primitive index refers to: 0 is the top scene, others are instanced
/// octrees (see [`crate::accel::SceneGeometry::scene`]).
pub type SceneId = u32;
/// Which loaded mesh file (see [`crate::accel::SceneGeometry::mesh`]).
pub type MeshId = u32;

/// Most instance/mesh levels a hit can pass through (RADIANCE has no limit; real scenes use
/// two or three).
pub const MAX_NESTING: usize = 8;

/// The material (modifier) that applies at a hit, after RADIANCE's instance and mesh rules
/// (ray.html): a non-void modifier on an `instance` or `mesh` replaces those inside it; a void
/// one keeps theirs; a mesh triangle without a material slot takes the mesh's modifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialRef {
    /// No modifier: the renderer treats such a surface as RADIANCE does (an error or skip).
    Void,
    /// A primitive of a loaded scene.
    Scene { scene: SceneId, index: ObjIndex },
    /// A modifier carried inside a mesh file: `mesh(mesh).modifiers[index]`.
    MeshModifier { mesh: MeshId, index: u32 },
}

/// The primitive indices from the top scene down to the surface hit: the top-level primitive
/// first, then (inside an instance) the primitive of the instanced scene, ..., and for a mesh
/// the triangle index last.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct IndexChain {
    len: u8,
    items: [u32; MAX_NESTING + 1],
}

impl IndexChain {
    pub fn single(index: u32) -> IndexChain {
        let mut c = IndexChain::default();
        c.push(index);
        c
    }

    pub fn as_slice(&self) -> &[u32] {
        &self.items[..self.len as usize]
    }

    /// The chain `outer` followed by this one (the builder bounds depth, so this never overflows).
    pub(crate) fn prefixed(&self, outer: u32) -> IndexChain {
        let mut c = IndexChain::single(outer);
        for &i in self.as_slice() {
            c.push(i);
        }
        c
    }

    pub(crate) fn push(&mut self, index: u32) {
        let slot = (self.len as usize).min(MAX_NESTING);
        self.items[slot] = index;
        self.len = (slot + 1) as u8;
    }
}

/// A ray-surface intersection, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray.
    pub t: f64,
    /// RADIANCE's `Px Py Pz`.
    pub point: DVec3,
    /// Unit geometric normal, oriented as RADIANCE defines it for the type (sphere outward,
    /// bubble inward, polygon by its vertex order, ring by its normal argument, cone/cylinder
    /// outward, cup/tube inward, mesh triangle by vertex order). Not flipped towards the ray.
    pub normal: DVec3,
    /// Unit shading normal: the interpolated vertex normal of a smoothed mesh, else `normal`.
    /// Mesh vertex normals in RADIANCE face the same side as the triangle normal.
    pub shading_normal: DVec3,
    /// The ray arrives on the front side: `dot(ray.dir, normal) < 0` (RADIANCE's `rod > 0`).
    pub front: bool,
    /// RADIANCE's `Lu Lv`: mesh uv coordinates, else 0.
    pub uv: [f64; 2],
    /// Object-to-world transform for patterns that work in local coordinates (RADIANCE's
    /// `rox`): set inside a void-modifier instance and inside a mesh; `None` at top level.
    pub object_to_world: Option<Transform>,
    /// Top-level primitive first, then inner primitive indices (see [`IndexChain`]).
    pub chain: IndexChain,
    /// The scene that the innermost primitive index refers to (not for mesh triangles, whose
    /// last index is a triangle of [`Hit::mesh`]).
    pub scene: SceneId,
    /// The mesh hit, if the innermost surface is a mesh triangle.
    pub mesh: Option<MeshId>,
    /// Type of the innermost scene primitive (a mesh triangle reports `Mesh`).
    pub kind: PrimType,
    /// The material after RADIANCE's instance/mesh rules.
    pub material: MaterialRef,
    /// Size of the surface hit, for scale-relative offsets.
    pub(crate) extent: f64,
}

impl Hit {
    /// The top-level primitive index (the instance or mesh for nested hits).
    pub fn prim(&self) -> ObjIndex {
        self.chain.as_slice()[0]
    }

    /// The innermost primitive index (a triangle index for meshes).
    pub fn inner_index(&self) -> u32 {
        *self.chain.as_slice().last().unwrap_or(&0)
    }

    /// The polygon of the top scene this hit is on, if it is one (not part of an instance or
    /// mesh): a ray spawned from the hit moves off its plane, so it can never meet that
    /// polygon again, and queries may pass over it
    /// ([`crate::accel::SceneGeometry::intersect_except`]).
    #[inline]
    pub fn flat_top_surface(&self) -> Option<ObjIndex> {
        let single = self.kind == PrimType::Polygon
            && self.scene == 0
            && self.mesh.is_none()
            && self.chain.as_slice().len() == 1;
        single.then(|| self.prim())
    }

    /// A ray leaving this hit along `dir` (normalised here), its origin moved off the surface
    /// to the side `dir` points to by a distance relative to the hit's magnitude, so it can not
    /// hit the same surface again at the same point at any scene scale.
    pub fn spawn_ray(&self, dir: DVec3) -> Ray {
        let dir = dir.normalize();
        let offset = offset_distance(self.point, self.extent);
        let side = if dir.dot(self.normal) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        Ray {
            origin: self.point + self.normal * (side * offset),
            dir,
            t_min: 0.0,
        }
    }

    /// A shadow/connection ray from this hit towards `target`, and the distance to stop at
    /// (shortened by the same relative offset at the far end).
    pub fn spawn_ray_to(&self, target: DVec3) -> (Ray, f64) {
        let ray = self.spawn_ray(target - self.point);
        let dist = (target - ray.origin).length();
        let t_max = dist - offset_distance(target, 0.0).max(dist * 1e-12);
        (ray, t_max.max(0.0))
    }
}
