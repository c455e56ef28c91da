//! The bounding-volume hierarchy that accelerates ray casting over all primitives.
//!
//! [`SceneGeometry::build`] turns a [`Scene`] into BVHs: one over the top scene's surfaces,
//! one per instanced octree file (shared by its instances), one per mesh file (shared by its
//! `mesh` primitives). [`ResourceLoader`] is how octree and mesh files reach the builder.
//! Queries: [`SceneGeometry::intersect`] (closest hit) and [`SceneGeometry::occluded`] (any
//! hit), each with a filtered variant whose predicate can reject hits (antimatter, the source
//! being sampled, ...). Queries are `Sync` and allocate nothing.

mod aabb;
mod bvh;
mod flat;
mod huge;
mod level;

pub use aabb::Aabb;
pub(crate) use bvh::{BoxRay, Bvh};
pub(crate) use huge::HugeSlice;
pub use level::Level;

use crate::geom::hit::{MaterialRef, MeshId, SceneId, MAX_NESTING};
use crate::geom::{
    Cone, DistantSource, Hit, Instance, MeshGeometry, MeshShape, Polygon, Ray, Ring, Shape,
    ShapeSetupError, Sphere, Warnings,
};
use crate::mesh::Mesh;
use crate::scene::{Modifier, ObjIndex, PrimType, Primitive, Scene};
use crate::transform::Transform;
use level::Entry;
use std::collections::HashMap;
use std::sync::Arc;

/// The error a [`ResourceLoader`] returns (its message should name the file and the problem).
pub type LoadError = Box<dyn std::error::Error + Send + Sync>;

/// Loads the files that `instance` and `mesh` primitives name. Paths are as written in the
/// primitive's first string argument; resolving them (RAYPATH, relative to the scene) is
/// the loader's business.
pub trait ResourceLoader: Sync {
    /// The scene of an octree file, for `instance`.
    fn load_octree(&self, path: &str) -> Result<Arc<Scene>, LoadError>;
    /// A mesh file, for `mesh`.
    fn load_mesh(&self, path: &str) -> Result<Arc<Mesh>, LoadError>;
}

/// A loader over scenes and meshes already in memory (tests, benchmarks, generated scenes).
#[derive(Clone, Debug, Default)]
pub struct MemoryLoader {
    pub octrees: HashMap<String, Arc<Scene>>,
    pub meshes: HashMap<String, Arc<Mesh>>,
}

impl ResourceLoader for MemoryLoader {
    fn load_octree(&self, path: &str) -> Result<Arc<Scene>, LoadError> {
        self.octrees
            .get(path)
            .cloned()
            .ok_or_else(|| format!("no octree \"{path}\" in memory").into())
    }

    fn load_mesh(&self, path: &str) -> Result<Arc<Mesh>, LoadError> {
        self.meshes
            .get(path)
            .cloned()
            .ok_or_else(|| format!("no mesh \"{path}\" in memory").into())
    }
}

/// Why a scene's geometry could not be built. `at` is `file:line`, or the octree a frozen
/// primitive came from.
#[derive(Debug, thiserror::Error)]
pub enum GeomError {
    #[error("{at}: {kind} \"{name}\": {problem}")]
    BadPrimitive {
        at: String,
        kind: PrimType,
        name: String,
        problem: String,
    },
    #[error("{at}: {kind} \"{name}\": cannot load \"{path}\": {source}")]
    Load {
        at: String,
        kind: PrimType,
        name: String,
        path: String,
        source: LoadError,
    },
    #[error("{at}: instance \"{name}\": octree \"{path}\" instances itself")]
    Cycle {
        at: String,
        name: String,
        path: String,
    },
    #[error("{at}: {kind} \"{name}\": instances nested deeper than {MAX_NESTING} levels")]
    TooDeep {
        at: String,
        kind: PrimType,
        name: String,
    },
}

/// Everything rays can hit in a scene, with its BVHs.
#[derive(Debug)]
pub struct SceneGeometry {
    top: Arc<Level>,
    /// Instanced scenes; `SceneId` k >= 1 is `instanced[k - 1]`; 0 is the scene given to build.
    instanced: Vec<Arc<Scene>>,
    instanced_levels: Vec<Arc<Level>>,
    meshes: Vec<Arc<MeshGeometry>>,
    sources: Vec<DistantSource>,
    warnings: Vec<String>,
}

impl SceneGeometry {
    /// Builds the geometry of `scene` (its surfaces; modifiers are only referenced), loading
    /// instanced octrees and meshes through `loader`.
    pub fn build(scene: &Scene, loader: &dyn ResourceLoader) -> Result<SceneGeometry, GeomError> {
        let mut b = Builder {
            loader,
            octrees: HashMap::new(),
            meshes: HashMap::new(),
            instanced: Vec::new(),
            mesh_list: Vec::new(),
            in_progress: Vec::new(),
            warnings: Vec::new(),
        };
        let mut sources = Vec::new();
        let top = b.level(scene, 0, None, Some(&mut sources))?;
        Ok(SceneGeometry {
            top: Arc::new(top),
            instanced: b.instanced,
            instanced_levels: b.octrees.into_values().collect(),
            meshes: b.mesh_list,
            sources,
            warnings: b.warnings,
        })
    }

    /// Closest hit in `(ray.t_min, t_max)`.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        self.top.trace(ray, t_max, None, false)
    }

    /// Closest hit in `(ray.t_min, t_max)` on anything but the top-scene surface `origin`:
    /// for a ray leaving a polygon, which it cannot meet again (see
    /// [`Hit::flat_top_surface`]); the answer is [`SceneGeometry::intersect`]'s, one
    /// surface test cheaper.
    pub fn intersect_except(&self, ray: &Ray, t_max: f64, origin: Option<ObjIndex>) -> Option<Hit> {
        let skip = [origin.unwrap_or(level::NO_SKIP), level::NO_SKIP];
        self.top.trace_skipping(ray, t_max, None, false, skip)
    }

    /// Closest hit that `accept` returns true for; rejected hits are passed through.
    pub fn intersect_filtered(
        &self,
        ray: &Ray,
        t_max: f64,
        accept: &dyn Fn(&Hit) -> bool,
    ) -> Option<Hit> {
        self.top.trace(ray, t_max, Some(accept), false)
    }

    /// True if anything lies in `(ray.t_min, t_max)` (shadow rays).
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.top.occluded_skipping(ray, t_max, [level::NO_SKIP; 2])
    }

    /// True if anything but the top-scene surfaces `source` and `origin` lies in
    /// `(ray.t_min, t_max)`: a shadow ray's first test, which need not look at the source it
    /// is aimed at, nor at the polygon it leaves (a ray spawned off a plane never meets it
    /// again). Only simple surfaces of the top scene are skipped, the ones a hit reports as
    /// its whole chain; the same primitive reached through an instance or mesh still counts.
    pub fn occluded_except(
        &self,
        ray: &Ray,
        t_max: f64,
        source: ObjIndex,
        origin: Option<ObjIndex>,
    ) -> bool {
        let origin = origin.unwrap_or(level::NO_SKIP);
        self.top.occluded_skipping(ray, t_max, [source, origin])
    }

    /// True if anything that `accept` returns true for lies in `(ray.t_min, t_max)`.
    pub fn occluded_filtered(&self, ray: &Ray, t_max: f64, accept: &dyn Fn(&Hit) -> bool) -> bool {
        self.top.trace(ray, t_max, Some(accept), true).is_some()
    }

    /// The distant `source` primitives of the top scene (they are never hit by rays).
    pub fn sources(&self) -> &[DistantSource] {
        &self.sources
    }

    /// An instanced scene, by the [`Hit::scene`] id (0, the top scene, is the caller's: `None`).
    pub fn instanced_scene(&self, id: SceneId) -> Option<&Arc<Scene>> {
        (id as usize)
            .checked_sub(1)
            .and_then(|k| self.instanced.get(k))
    }

    /// A mesh, by the [`Hit::mesh`] id (or a [`MaterialRef::MeshModifier`]'s).
    pub fn mesh(&self, id: MeshId) -> Option<&Arc<Mesh>> {
        self.meshes.get(id as usize).map(|g| &g.mesh)
    }

    /// RADIANCE-style warnings from the build (`file:line: type "name": problem`).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Bounds of everything hittable.
    pub fn bounds(&self) -> Aabb {
        self.top.bounds()
    }

    /// Bytes held by the BVHs and prepared shapes (shared levels and meshes counted once;
    /// the scene and mesh data themselves not included).
    pub fn memory_bytes(&self) -> usize {
        let mut bytes = self.top.memory_bytes();
        for level in &self.instanced_levels {
            bytes += level.memory_bytes();
        }
        for m in &self.meshes {
            bytes += m.memory_bytes();
        }
        bytes
    }
}

/// A simple surface set up (or dropped as degenerate), with its warnings.
type SetupResult = (Option<Entry>, Warnings);

/// What the builder keeps while it walks the scene and the files it instances.
struct Builder<'a> {
    loader: &'a dyn ResourceLoader,
    octrees: HashMap<String, Arc<Level>>,
    meshes: HashMap<String, Arc<MeshGeometry>>,
    instanced: Vec<Arc<Scene>>,
    mesh_list: Vec<Arc<MeshGeometry>>,
    in_progress: Vec<String>,
    warnings: Vec<String>,
}

fn location(prim: &Primitive, octree: Option<&str>) -> String {
    match (&prim.pos, octree) {
        (Some(p), _) => p.to_string(),
        (None, Some(o)) => format!("octree {o}"),
        (None, None) => "frozen octree".to_string(),
    }
}

fn material_of(prim: &Primitive, scene: SceneId) -> MaterialRef {
    match prim.modifier {
        Modifier::Void => MaterialRef::Void,
        Modifier::Index(index) => MaterialRef::Scene { scene, index },
    }
}

impl Builder<'_> {
    /// The level of `scene` (id `id`; `octree` names its file for messages).
    fn level(
        &mut self,
        scene: &Scene,
        id: SceneId,
        octree: Option<&str>,
        mut sources: Option<&mut Vec<DistantSource>>,
    ) -> Result<Level, GeomError> {
        use rayon::prelude::*;
        // Nested shapes first (sequential: they load files and fill the caches).
        let mut nested: HashMap<ObjIndex, Shape> = HashMap::new();
        let mut depth = 0;
        for (i, prim) in scene.prims.iter().enumerate() {
            let i = i as ObjIndex;
            match prim.kind {
                PrimType::Instance => {
                    let inst = self.instance(prim, id, octree)?;
                    depth = depth.max(inst.level.depth + 1);
                    if depth > MAX_NESTING {
                        return Err(GeomError::TooDeep {
                            at: location(prim, octree),
                            kind: prim.kind,
                            name: prim.name.clone(),
                        });
                    }
                    nested.insert(i, Shape::Instance(Box::new(inst)));
                }
                PrimType::Mesh => {
                    let m = self.mesh_shape(scene, i, id, octree)?;
                    depth = depth.max(1);
                    nested.insert(i, Shape::Mesh(Box::new(m)));
                }
                PrimType::Source => match &mut sources {
                    Some(list) => {
                        let s = DistantSource::from_args(i, &prim.args.reals)
                            .map_err(|e| bad(prim, octree, e))?;
                        list.push(s);
                    }
                    None => self.warnings.push(format!(
                        "{}: source \"{}\": light sources inside an instance are ignored",
                        location(prim, octree),
                        prim.name
                    )),
                },
                _ => {}
            }
        }
        let simple: Vec<Result<Option<SetupResult>, GeomError>> = scene
            .prims
            .par_iter()
            .enumerate()
            .map(|(i, prim)| {
                if !prim.kind.is_surface() || nested.contains_key(&(i as ObjIndex)) {
                    return Ok(None);
                }
                let mut w = Warnings::default();
                let r = &prim.args.reals;
                let shape = match prim.kind {
                    PrimType::Sphere => Sphere::from_args(r, false, &mut w).map(Shape::Sphere),
                    PrimType::Bubble => Sphere::from_args(r, true, &mut w).map(Shape::Sphere),
                    PrimType::Polygon => Polygon::from_args(r, &mut w).map(Shape::Polygon),
                    PrimType::Cone => Cone::cone_from_args(r, false, &mut w).map(Shape::Cone),
                    PrimType::Cup => Cone::cone_from_args(r, true, &mut w).map(Shape::Cone),
                    PrimType::Cylinder => {
                        Cone::cylinder_from_args(r, false, &mut w).map(Shape::Cone)
                    }
                    PrimType::Tube => Cone::cylinder_from_args(r, true, &mut w).map(Shape::Cone),
                    PrimType::Ring => Ring::from_args(r, &mut w).map(Shape::Ring),
                    _ => return Ok(None),
                };
                match shape {
                    Ok(shape) => Ok(Some((
                        Some(Entry {
                            shape,
                            prim: i as ObjIndex,
                            kind: prim.kind,
                            material: material_of(prim, id),
                        }),
                        w,
                    ))),
                    // Dropped with the warning already recorded, as RADIANCE does.
                    Err(ShapeSetupError::Degenerate(_)) => Ok(Some((None, w))),
                    Err(e) => Err(bad(prim, octree, e)),
                }
            })
            .collect();
        let mut entries = Vec::with_capacity(simple.len());
        for (i, r) in simple.into_iter().enumerate() {
            let Some((entry, w)) = r? else {
                continue;
            };
            let prim = &scene.prims[i];
            for message in w.0 {
                self.warnings.push(format!(
                    "{}: {} \"{}\": {message}",
                    location(prim, octree),
                    prim.kind,
                    prim.name
                ));
            }
            entries.extend(entry);
        }
        let mut nested: Vec<_> = nested.into_iter().collect();
        nested.sort_by_key(|(i, _)| *i);
        for (i, shape) in nested {
            let prim = &scene.prims[i as usize];
            entries.push(Entry {
                shape,
                prim: i,
                kind: prim.kind,
                material: material_of(prim, id),
            });
        }
        Ok(Level::build(entries, id, depth))
    }

    fn transform_of(
        prim: &Primitive,
        octree: Option<&str>,
    ) -> Result<Option<Transform>, GeomError> {
        let xf =
            Transform::from_args(&prim.args.strings[1..]).map_err(|e| GeomError::BadPrimitive {
                at: location(prim, octree),
                kind: prim.kind,
                name: prim.name.clone(),
                problem: e.to_string(),
            })?;
        Ok((!xf.is_identity()).then_some(xf))
    }

    fn file_arg<'p>(prim: &'p Primitive, octree: Option<&str>) -> Result<&'p str, GeomError> {
        prim.args
            .strings
            .first()
            .map(|s| s.as_str())
            .ok_or_else(|| GeomError::BadPrimitive {
                at: location(prim, octree),
                kind: prim.kind,
                name: prim.name.clone(),
                problem: "bad # arguments: expected a file name and transform".into(),
            })
    }

    fn instance(
        &mut self,
        prim: &Primitive,
        scene_id: SceneId,
        octree: Option<&str>,
    ) -> Result<Instance, GeomError> {
        let path = Self::file_arg(prim, octree)?;
        let transform = Self::transform_of(prim, octree)?;
        let level = match self.octrees.get(path) {
            Some(l) => l.clone(),
            None => {
                if self.in_progress.iter().any(|p| p == path) {
                    return Err(GeomError::Cycle {
                        at: location(prim, octree),
                        name: prim.name.clone(),
                        path: path.to_string(),
                    });
                }
                let inner = self
                    .loader
                    .load_octree(path)
                    .map_err(|source| GeomError::Load {
                        at: location(prim, octree),
                        kind: prim.kind,
                        name: prim.name.clone(),
                        path: path.to_string(),
                        source,
                    })?;
                self.instanced.push(inner.clone());
                let id = self.instanced.len() as SceneId;
                self.in_progress.push(path.to_string());
                let level = self.level(&inner, id, Some(path), None);
                self.in_progress.pop();
                let level = Arc::new(level?);
                self.octrees.insert(path.to_string(), level.clone());
                level
            }
        };
        Ok(Instance {
            level,
            transform,
            modifier: material_of(prim, scene_id),
        })
    }

    fn mesh_shape(
        &mut self,
        scene: &Scene,
        index: ObjIndex,
        scene_id: SceneId,
        octree: Option<&str>,
    ) -> Result<MeshShape, GeomError> {
        let prim = scene.get(index);
        let path = Self::file_arg(prim, octree)?;
        let transform = Self::transform_of(prim, octree)?;
        let geometry = match self.meshes.get(path) {
            Some(g) => g.clone(),
            None => {
                let mesh = self
                    .loader
                    .load_mesh(path)
                    .map_err(|source| GeomError::Load {
                        at: location(prim, octree),
                        kind: prim.kind,
                        name: prim.name.clone(),
                        path: path.to_string(),
                        source,
                    })?;
                let id = self.mesh_list.len() as MeshId;
                let g = MeshGeometry::build(mesh, id).map_err(|e| GeomError::BadPrimitive {
                    at: location(prim, octree),
                    kind: prim.kind,
                    name: prim.name.clone(),
                    problem: format!("mesh \"{path}\": {e}"),
                })?;
                if g.degenerate > 0 {
                    self.warnings.push(format!(
                        "{}: mesh \"{}\": {} zero-area triangles in \"{path}\" ignored",
                        location(prim, octree),
                        prim.name,
                        g.degenerate
                    ));
                }
                let g = Arc::new(g);
                self.mesh_list.push(g.clone());
                self.meshes.insert(path.to_string(), g.clone());
                g
            }
        };
        let modifier = material_of(prim, scene_id);
        // Slot names: the mesh's own modifiers first, then the scene's before the mesh.
        let mesh = &geometry.mesh;
        let slot_materials: Arc<[MaterialRef]> = mesh
            .material_names
            .iter()
            .map(|name| {
                if let Some(k) = mesh.modifiers.iter().rposition(|m| &m.name == name) {
                    return MaterialRef::MeshModifier {
                        mesh: geometry.id,
                        index: k as u32,
                    };
                }
                if let Some(k) = scene.prims[..index as usize]
                    .iter()
                    .rposition(|p| &p.name == name && p.kind.is_modifier())
                {
                    return MaterialRef::Scene {
                        scene: scene_id,
                        index: k as ObjIndex,
                    };
                }
                if modifier == MaterialRef::Void {
                    self.warnings.push(format!(
                        "{}: mesh \"{}\": undefined modifier \"{name}\"",
                        location(prim, octree),
                        prim.name
                    ));
                }
                MaterialRef::Void
            })
            .collect();
        Ok(MeshShape {
            geometry,
            transform,
            slot_materials,
            modifier,
        })
    }
}

fn bad(prim: &Primitive, octree: Option<&str>, e: ShapeSetupError) -> GeomError {
    GeomError::BadPrimitive {
        at: location(prim, octree),
        kind: prim.kind,
        name: prim.name.clone(),
        problem: e.to_string(),
    }
}

#[cfg(test)]
mod tests;
