//! A scene made ready to render: the octree's scene, the files it instances, the BVH, the
//! compiled materials and the light sources, loaded once and shared read-only by every
//! rendering thread.
//!
//! Materials: every modifier used by a surface (or named as an alternate) resolves to one
//! compiled [`Material`] (past patterns and textures; a mixture stands for its first
//! material there). Patterns, textures and mixtures themselves are compiled once into the
//! world's [`ModifierTable`]; at a hit, [`World::is_plain`] says whether there is anything
//! to evaluate, and [`World::resolve_hit`] / [`World::resolve_hit_one`] give the materials
//! to shade with their pattern colour and normal perturbation applied to the frame.

use crate::accel::{GeomError, LoadError, MemoryLoader, ResourceLoader, SceneGeometry};
use crate::geom::{Hit, MaterialRef, MeshId, SceneId};
use crate::material::{Alternate, ClipSet, Material, MaterialError, Rgb, ShadingFrame};
use crate::mesh::Mesh;
use crate::modifier::{
    Branch, CompileOptions, ModifierError, ModifierEval, ModifierTable, TableRef,
};
use crate::scene::PrimType;
use crate::scene::{LoadOptions, Modifier, ObjIndex, Scene, TypeClass};
use crate::source::{self, LightSource};
use glam::DVec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// How a world is loaded.
#[derive(Clone, Debug, Default)]
pub struct WorldOptions {
    /// Scene parsing of unfrozen octrees and instanced octrees (RAYPATH, commands, warnings).
    pub load: LoadOptions,
    /// Where an unfrozen octree's relative scene file names are read from; the current
    /// directory when `None` (RADIANCE's rule).
    pub scene_dir: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("{0}")]
    Octree(#[from] crate::octree::OctreeError),
    #[error("{0}")]
    Geometry(#[from] GeomError),
    #[error("{0}")]
    Material(#[from] MaterialError),
    #[error("{0}")]
    Source(String),
    /// A pattern, texture or mixture a surface uses cannot be compiled (RADIANCE stops on
    /// these too: a missing function file, bad arguments, an undefined name).
    #[error(transparent)]
    Modifier(#[from] ModifierError),
}

/// Which table a material index refers to: a loaded scene or a mesh file's own modifiers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TableId {
    Scene(SceneId),
    Mesh(MeshId),
}

/// A compiled material and where it came from.
#[derive(Clone, Copy, Debug)]
pub struct MaterialEntry<'a> {
    pub material: &'a Material,
    pub table: TableId,
    /// The material primitive (after skipping patterns and textures).
    pub index: ObjIndex,
}

/// The materials of one scene (or mesh): compiled material primitives, and for every
/// modifier index the material it resolves to.
#[derive(Debug, Default)]
struct MaterialTable {
    scene: Arc<Scene>,
    materials: Vec<Material>,
    /// Every modifier index that leads to a compiled material: one lookup per hit.
    slots: SlotMap,
}

/// Where a modifier leads: its material primitive, that material's place in
/// [`MaterialTable::materials`], and whether nothing needs evaluating on the way
/// ([`World::is_plain`], filled in once the modifier table is compiled).
#[derive(Clone, Copy, Debug)]
struct Slot {
    target: ObjIndex,
    material: u32,
    plain: bool,
}

impl MaterialTable {
    /// `search`: where programmable materials' function and data files are looked for first.
    fn build(
        scene: Arc<Scene>,
        search: &[PathBuf],
        warnings: &mut Vec<String>,
    ) -> Result<MaterialTable, WorldError> {
        let mut t = Resolving {
            compiled: IndexMap::default(),
            resolved: IndexMap::default(),
        };
        // Modifiers of surfaces (warned about); every other modifier is resolved quietly, since
        // mesh slots and alternates may name any of them.
        let mut used: Vec<ObjIndex> = Vec::new();
        for prim in &scene.prims {
            if let (true, Modifier::Index(m)) = (prim.kind.is_surface(), prim.modifier) {
                used.push(m);
            }
        }
        used.sort_unstable();
        used.dedup();
        let mut all: Vec<ObjIndex> = (0..scene.len() as ObjIndex)
            .filter(|&i| scene.get(i).kind.is_modifier() && used.binary_search(&i).is_err())
            .collect();
        all.extend(used.iter().copied());
        let mut pending = all;
        while let Some(m) = pending.pop() {
            if t.resolved.contains_key(&m) {
                continue;
            }
            let quiet = used.binary_search(&m).is_err();
            let target = resolve_chain(&scene, m);
            t.resolved.insert(m, target);
            let Some(target) = target else { continue };
            if t.compiled.contains_key(&target) {
                continue;
            }
            match Material::from_index_in(&scene, target, search) {
                Ok(mat) => {
                    for alt in alternates(&mat) {
                        pending.push(alt);
                    }
                    t.compiled.insert(target, mat);
                }
                Err(
                    e @ (MaterialError::NotYetSupported { .. }
                    | MaterialError::FunctionUnsupported { .. }),
                ) => {
                    // Surfaces of unsupported materials (mist, BSDFs, ...) let rays through.
                    if !quiet {
                        warnings.push(format!("{e}: its surfaces are left out"));
                    }
                }
                Err(e) => {
                    // Only fatal for materials surfaces use (RADIANCE checks on first use).
                    if !quiet {
                        return Err(e.into());
                    }
                    warnings.push(e.to_string());
                }
            }
        }
        // Materials in primitive order, so the table does not depend on hash order.
        let mut targets: Vec<ObjIndex> = t.compiled.keys().copied().collect();
        targets.sort_unstable();
        let place: IndexMap<u32> = (targets.iter().enumerate())
            .map(|(k, &i)| (i, k as u32))
            .collect();
        let slots: IndexMap<Slot> = (t.resolved.iter())
            .filter_map(|(&m, &target)| {
                let target = target?;
                let material = *place.get(&target)?;
                let plain = false;
                Some((
                    m,
                    Slot {
                        target,
                        material,
                        plain,
                    },
                ))
            })
            .collect();
        let materials = targets
            .iter()
            .filter_map(|i| t.compiled.remove(i))
            .collect();
        Ok(MaterialTable {
            scene,
            materials,
            slots: SlotMap::new(slots),
        })
    }

    fn lookup(&self, index: ObjIndex) -> Option<(Slot, &Material)> {
        let slot = self.slots.get(index)?;
        Some((slot, self.materials.get(slot.material as usize)?))
    }

    /// Marks the slots whose chain needs no evaluation (`plain(modifier index)`).
    fn mark_plain(&mut self, plain: impl Fn(ObjIndex) -> bool) {
        self.slots.for_each_mut(|m, slot| slot.plain = plain(m));
    }
}

/// Modifier index -> [`Slot`]. An array indexed by the modifier when the indices are few
/// enough to span (every scene whose modifiers come before most surfaces): a hit's lookup
/// is then a bounds check and a load, where the hash map's probe cost about 2 % of a
/// rendering. Scenes whose modifiers are spread over millions of primitives keep the map.
#[derive(Debug)]
enum SlotMap {
    /// `material == NO_SLOT` marks an index with no slot.
    Dense(Vec<Slot>),
    Sparse(IndexMap<Slot>),
}

impl Default for SlotMap {
    fn default() -> Self {
        SlotMap::Dense(Vec::new())
    }
}

/// [`Slot::material`] of an empty [`SlotMap::Dense`] entry.
const NO_SLOT: u32 = u32::MAX;

/// Largest span of modifier indices kept as an array whatever the slot count (12 bytes a
/// place); beyond it the array may be at most 8 places a slot.
const DENSE_SPAN: usize = 1 << 16;

impl SlotMap {
    fn new(slots: IndexMap<Slot>) -> SlotMap {
        let span = slots.keys().map(|&m| m as usize + 1).max().unwrap_or(0);
        if span > DENSE_SPAN && span / 8 > slots.len() {
            return SlotMap::Sparse(slots);
        }
        let empty = Slot {
            target: 0,
            material: NO_SLOT,
            plain: false,
        };
        let mut dense = vec![empty; span];
        for (m, slot) in slots {
            dense[m as usize] = slot;
        }
        SlotMap::Dense(dense)
    }

    #[inline]
    fn get(&self, index: ObjIndex) -> Option<Slot> {
        match self {
            SlotMap::Dense(d) => d
                .get(index as usize)
                .copied()
                .filter(|s| s.material != NO_SLOT),
            SlotMap::Sparse(m) => m.get(&index).copied(),
        }
    }

    fn for_each_mut(&mut self, mut f: impl FnMut(ObjIndex, &mut Slot)) {
        match self {
            SlotMap::Dense(d) => {
                for (m, slot) in d.iter_mut().enumerate() {
                    if slot.material != NO_SLOT {
                        f(m as ObjIndex, slot);
                    }
                }
            }
            SlotMap::Sparse(map) => {
                for (&m, slot) in map.iter_mut() {
                    f(m, slot);
                }
            }
        }
    }
}

/// A table's maps while its modifiers are being resolved and compiled.
struct Resolving {
    compiled: IndexMap<Material>,
    resolved: IndexMap<Option<ObjIndex>>,
}

/// The modifiers a material refers to by name (they must be compiled too).
fn alternates(m: &Material) -> Vec<ObjIndex> {
    let mut out = Vec::new();
    match m {
        Material::Mirror(mm) => {
            if let Some(Alternate::Material(i)) = mm.alternate {
                out.push(i);
            }
        }
        Material::Emitter(e) => {
            if let crate::material::EmitterKind::Illum {
                alternate: Alternate::Material(i),
            } = e.kind
            {
                out.push(i);
            }
        }
        Material::Antimatter(a) => out.extend(a.modifiers.iter().copied()),
        _ => {}
    }
    out
}

/// Follows a modifier chain past patterns, textures and mixtures to its material (the
/// world's [`ModifierTable`] evaluates them; this is the material they lead to).
fn resolve_chain(scene: &Scene, start: ObjIndex) -> Option<ObjIndex> {
    let mut index = start;
    for _ in 0..scene.len() + 1 {
        let prim = scene.get(index);
        match prim.kind.class() {
            TypeClass::Material => return Some(index),
            TypeClass::Surface => return None,
            class => {
                // A mixture stands in for its first material (RADIANCE picks one per hit
                // by its function); patterns and textures for the modifier they modify.
                let next = if class == TypeClass::Mixture {
                    prim.args.strings.first().and_then(|name| {
                        scene.prims[..index as usize]
                            .iter()
                            .rposition(|p| &p.name == name && p.kind.is_modifier())
                            .map(|k| k as ObjIndex)
                    })
                } else {
                    match prim.modifier {
                        Modifier::Index(next) if next < index => Some(next),
                        _ => None,
                    }
                };
                match next {
                    Some(next) => index = next,
                    None => return None,
                }
            }
        }
    }
    None
}

/// Loads instanced octrees and mesh files from disk, each once, resolving names through
/// RAYPATH (as RADIANCE's `getpath`, the current directory included).
pub struct FileLoader {
    options: LoadOptions,
    octrees: Mutex<HashMap<String, Arc<Scene>>>,
    meshes: Mutex<HashMap<String, Arc<Mesh>>>,
}

impl FileLoader {
    pub fn new(options: LoadOptions) -> FileLoader {
        FileLoader {
            options,
            octrees: Mutex::new(HashMap::new()),
            meshes: Mutex::new(HashMap::new()),
        }
    }

    fn find(&self, name: &str) -> Result<PathBuf, LoadError> {
        crate::scene::path::find_file(name, &self.options.search_path)
            .or_else(|| Path::new(name).is_file().then(|| PathBuf::from(name)))
            .ok_or_else(|| format!("cannot find file \"{name}\" (searched RAYPATH)").into())
    }
}

impl ResourceLoader for FileLoader {
    fn load_octree(&self, path: &str) -> Result<Arc<Scene>, LoadError> {
        if let Some(s) = self.octrees.lock().map_err(|e| e.to_string())?.get(path) {
            return Ok(s.clone());
        }
        let file = self.find(path)?;
        let opts = crate::octree::ReadOptions {
            load_scene: true,
            scene_dir: None,
            scene: self.options.clone(),
        };
        let oct = crate::octree::read_with(&file, &opts)?;
        let scene = Arc::new(oct.scene);
        self.octrees
            .lock()
            .map_err(|e| e.to_string())?
            .insert(path.to_string(), scene.clone());
        Ok(scene)
    }

    fn load_mesh(&self, path: &str) -> Result<Arc<Mesh>, LoadError> {
        if let Some(m) = self.meshes.lock().map_err(|e| e.to_string())?.get(path) {
            return Ok(m.clone());
        }
        let file = self.find(path)?;
        let mesh = Arc::new(crate::mesh::read(&file)?);
        self.meshes
            .lock()
            .map_err(|e| e.to_string())?
            .insert(path.to_string(), mesh.clone());
        Ok(mesh)
    }
}

/// Everything a renderer needs about a scene.
#[derive(Debug)]
pub struct World {
    pub scene: Arc<Scene>,
    pub geometry: SceneGeometry,
    scene_tables: Vec<MaterialTable>,
    mesh_tables: Vec<MaterialTable>,
    /// The light sources of the direct calculation (top-scene surfaces and `source`s).
    pub sources: Vec<LightSource>,
    /// The compiled patterns, textures and mixtures of every table.
    pub modifiers: ModifierTable,
    /// Per source: its modifier chain has patterns to evaluate (a sky's `skyfunc`, a
    /// luminaire's distribution).
    source_patterned: Vec<bool>,
    /// Warnings from building (geometry, unsupported modifiers, sources).
    pub warnings: Vec<String>,
}

impl World {
    /// Reads an octree (frozen, or unfrozen re-reading its scene files) and prepares it.
    pub fn load(octree_path: &Path, options: &WorldOptions) -> Result<World, WorldError> {
        let opts = crate::octree::ReadOptions {
            load_scene: true,
            scene_dir: options.scene_dir.clone(),
            scene: options.load.clone(),
        };
        let oct = crate::octree::read_with(octree_path, &opts)?;
        let loader = FileLoader::new(options.load.clone());
        let compile = CompileOptions {
            search_path: options.load.search_path.clone(),
        };
        World::from_scene_with_options(oct.scene, &loader, &compile)
    }

    /// Prepares an in-memory scene that instances nothing from disk (tests).
    pub fn from_scene(scene: Scene) -> Result<World, WorldError> {
        World::from_scene_with(scene, &MemoryLoader::default())
    }

    /// Prepares an in-memory scene, loading what it instances through `loader`.
    pub fn from_scene_with(scene: Scene, loader: &dyn ResourceLoader) -> Result<World, WorldError> {
        World::from_scene_with_options(scene, loader, &CompileOptions::default())
    }

    /// As [`World::from_scene_with`], function files, data files and pictures of patterns
    /// searched for as `compile` says.
    pub fn from_scene_with_options(
        scene: Scene,
        loader: &dyn ResourceLoader,
        compile: &CompileOptions,
    ) -> Result<World, WorldError> {
        let scene = Arc::new(scene);
        let geometry = SceneGeometry::build(&scene, loader)?;
        let mut warnings: Vec<String> = geometry.warnings().to_vec();
        let mut scene_tables = vec![MaterialTable::build(
            scene.clone(),
            &compile.search_path,
            &mut warnings,
        )?];
        let mut id = 1;
        while let Some(inner) = geometry.instanced_scene(id) {
            scene_tables.push(MaterialTable::build(
                inner.clone(),
                &compile.search_path,
                &mut warnings,
            )?);
            id += 1;
        }
        let mut mesh_tables = Vec::new();
        let mut mid = 0;
        while let Some(mesh) = geometry.mesh(mid) {
            let pseudo = Scene {
                prims: mesh.modifiers.clone(),
                files: Vec::new(),
            };
            mesh_tables.push(MaterialTable::build(
                Arc::new(pseudo),
                &compile.search_path,
                &mut warnings,
            )?);
            mid += 1;
        }
        let modifiers = ModifierTable::compile_geometry(&scene, &geometry, compile)?;
        warnings.extend(modifiers.warnings().iter().cloned());
        let plain = |m: MaterialRef| modifiers.is_empty() || modifiers.plain_material(m).is_some();
        for (s, t) in scene_tables.iter_mut().enumerate() {
            let scene = s as SceneId;
            t.mark_plain(|index| plain(MaterialRef::Scene { scene, index }));
        }
        for (mesh, t) in mesh_tables.iter_mut().enumerate() {
            let mesh = mesh as MeshId;
            t.mark_plain(|index| plain(MaterialRef::MeshModifier { mesh, index }));
        }
        let mut world = World {
            scene,
            geometry,
            scene_tables,
            mesh_tables,
            sources: Vec::new(),
            modifiers,
            source_patterned: Vec::new(),
            warnings,
        };
        let (sources, source_warnings) = source::collect(&world);
        world.source_patterned = sources
            .iter()
            .map(|s| match world.scene.get(s.prim).modifier {
                Modifier::Index(index) => !world.is_plain(MaterialRef::Scene { scene: 0, index }),
                Modifier::Void => false,
            })
            .collect();
        world.sources = sources;
        world.warnings.extend(source_warnings);
        // Frozen octrees repeat names (one `Phong` texture per object, say): say it once.
        let mut seen = std::collections::HashSet::new();
        world.warnings.retain(|w| seen.insert(w.clone()));
        Ok(world)
    }

    fn table(&self, table: TableId) -> Option<&MaterialTable> {
        match table {
            TableId::Scene(s) => self.scene_tables.get(s as usize),
            TableId::Mesh(m) => self.mesh_tables.get(m as usize),
        }
    }

    /// The compiled material a hit's modifier resolves to (`None` for void or unusable).
    pub fn material(&self, m: MaterialRef) -> Option<MaterialEntry<'_>> {
        let (table, index) = match m {
            MaterialRef::Void => return None,
            MaterialRef::Scene { scene, index } => (TableId::Scene(scene), index),
            MaterialRef::MeshModifier { mesh, index } => (TableId::Mesh(mesh), index),
        };
        self.material_in(table, index)
    }

    /// Calls `f` once for every compiled material primitive of every table (the top scene,
    /// the instanced scenes, the meshes), with its table and index.
    pub fn for_each_material(&self, f: &mut dyn FnMut(TableId, ObjIndex, &Material)) {
        let mut visit = |table: TableId, count: usize| {
            for i in 0..count {
                let i = i as ObjIndex;
                if let Some(e) = self.material_in(table, i) {
                    if e.index == i {
                        f(table, i, e.material);
                    }
                }
            }
        };
        visit(TableId::Scene(0), self.scene.len());
        let mut id = 1;
        while let Some(inner) = self.geometry.instanced_scene(id) {
            visit(TableId::Scene(id), inner.len());
            id += 1;
        }
        let mut id = 0;
        while let Some(mesh) = self.geometry.mesh(id) {
            visit(TableId::Mesh(id), mesh.modifiers.len());
            id += 1;
        }
    }

    /// The material that modifier `index` of `table` resolves to (alternates, antimatter).
    pub fn material_in(&self, table: TableId, index: ObjIndex) -> Option<MaterialEntry<'_>> {
        let (slot, material) = self.table(table)?.lookup(index)?;
        Some(MaterialEntry {
            material,
            table,
            index: slot.target,
        })
    }

    /// [`World::material`] and [`World::is_plain`] of a hit's modifier in one lookup (the
    /// renderer asks both at every hit).
    pub fn material_plain(&self, m: MaterialRef) -> (Option<MaterialEntry<'_>>, bool) {
        let (table, index) = match m {
            MaterialRef::Void => return (None, self.is_plain(m)),
            MaterialRef::Scene { scene, index } => (TableId::Scene(scene), index),
            MaterialRef::MeshModifier { mesh, index } => (TableId::Mesh(mesh), index),
        };
        match self.table(table).and_then(|t| t.lookup(index)) {
            Some((slot, material)) => (
                Some(MaterialEntry {
                    material,
                    table,
                    index: slot.target,
                }),
                slot.plain,
            ),
            None => (None, self.is_plain(m)),
        }
    }

    /// The name of primitive `index` in `table`.
    pub fn name_in(&self, table: TableId, index: ObjIndex) -> &str {
        self.table(table)
            .and_then(|t| t.scene.prims.get(index as usize))
            .map_or("", |p| p.name.as_str())
    }

    /// The name of the modifier a hit refers to (`void` when none).
    pub fn modifier_name(&self, m: MaterialRef) -> &str {
        match m {
            MaterialRef::Void => "void",
            MaterialRef::Scene { scene, index } => self.name_in(TableId::Scene(scene), index),
            MaterialRef::MeshModifier { mesh, index } => self.name_in(TableId::Mesh(mesh), index),
        }
    }

    /// The scene primitives of a loaded scene id (0 is the top scene).
    pub fn scene_of(&self, id: SceneId) -> Option<&Scene> {
        self.scene_tables.get(id as usize).map(|t| t.scene.as_ref())
    }

    /// Nothing to evaluate at a hit with this modifier (no pattern, texture or mixture on
    /// its chain): [`World::material`] and the hit's own frame are all there is.
    pub fn is_plain(&self, m: MaterialRef) -> bool {
        self.modifiers.is_empty() || self.modifiers.plain_material(m).is_some()
    }

    /// Evaluation state for [`World::resolve_hit`] and [`World::source_pattern`]: one per
    /// thread or per traced path (cheap: two arrays the size of the function program).
    pub fn evaluator(&self) -> ModifierEval<'_> {
        self.modifiers.evaluator()
    }

    /// The ways to shade `hit` (seen along `frame.dir`, `dist_from_eye` from the eye, RADIANCE's
    /// `T`) after the patterns, textures and mixtures of its modifier chain: usually one,
    /// two or more where a mixture splits; their weights sum to 1.
    pub fn resolve_hit<'w>(
        &'w self,
        hit: &Hit,
        frame: &ShadingFrame,
        dist_from_eye: f64,
        ev: &mut ModifierEval<'_>,
    ) -> Vec<ShadingBranch<'w>> {
        let rv = crate::modifier::ray_vars(hit, frame.dir, dist_from_eye);
        self.modifiers
            .resolve(hit.material, &rv, hit.object_to_world.as_ref(), ev)
            .iter()
            .map(|b| self.shading_branch(b, frame))
            .collect()
    }

    /// One branch of [`World::resolve_hit`], chosen with probability equal to its weight by
    /// `xi` in [0, 1) (the photon tracer's choice at a mixture), with weight 1.
    pub fn resolve_hit_one(
        &self,
        hit: &Hit,
        frame: &ShadingFrame,
        dist: f64,
        xi: f64,
        ev: &mut ModifierEval<'_>,
    ) -> ShadingBranch<'_> {
        let rv = crate::modifier::ray_vars(hit, frame.dir, dist);
        let b = self
            .modifiers
            .resolve_one(hit.material, &rv, hit.object_to_world.as_ref(), xi, ev);
        self.shading_branch(&b, frame)
    }

    fn shading_branch(&self, b: &Branch, frame: &ShadingFrame) -> ShadingBranch<'_> {
        let entry = b.material.and_then(|m| {
            let table = match m.table {
                TableRef::Scene(s) => TableId::Scene(s),
                TableRef::Mesh(k) => TableId::Mesh(k),
            };
            self.material_in(table, m.index)
        });
        ShadingBranch {
            weight: b.weight,
            entry,
            frame: frame
                .with_pattern(frame.pattern * b.pattern)
                .with_pert(frame.pert + b.pert),
        }
    }

    /// Whether light source `k`'s modifier chain has patterns (its emission then depends on
    /// where and from which direction it is seen: [`World::source_pattern`]).
    pub fn source_is_patterned(&self, k: usize) -> bool {
        self.source_patterned.get(k).copied().unwrap_or(false)
    }

    /// The pattern multiplying light source `k`'s radiance toward `from` for a direct
    /// sample (RADIANCE shades the shadow ray that reaches the source: the pattern sees the
    /// ray direction `D` toward the source and the point and normal on it). White for
    /// sources without patterns.
    pub fn source_pattern(
        &self,
        k: usize,
        from: DVec3,
        sample: &crate::source::SourceSample,
        ev: &mut ModifierEval<'_>,
    ) -> Rgb {
        let Some(src) = self.sources.get(k).filter(|_| self.source_is_patterned(k)) else {
            return Rgb::WHITE;
        };
        let dist = if sample.dist.is_finite() {
            sample.dist
        } else {
            FHUGE
        };
        let point = from + sample.dir * dist;
        let normal = source_normal(&src.shape, point, sample.dir);
        self.prim_pattern(src.prim, point, normal, sample.dir, dist, ev)
    }

    /// The pattern multiplying light source `k`'s emission of a photon leaving `origin`
    /// along `dir` (RADIANCE's photon map modulates emission by the source's patterns: a
    /// luminaire's distribution, a sky's brightness). The pattern sees the ray that would
    /// reach the source: direction `-dir`, arriving at `origin` (distant sources: far away).
    pub fn emission_pattern(
        &self,
        k: usize,
        origin: DVec3,
        dir: DVec3,
        ev: &mut ModifierEval<'_>,
    ) -> Rgb {
        let Some(src) = self.sources.get(k).filter(|_| self.source_is_patterned(k)) else {
            return Rgb::WHITE;
        };
        let (point, dist) = if src.is_distant() {
            (origin - dir * FHUGE, FHUGE)
        } else {
            (origin, 0.0)
        };
        let normal = source_normal(&src.shape, point, -dir);
        self.prim_pattern(src.prim, point, normal, -dir, dist, ev)
    }

    /// Whether top-scene primitive `prim`'s modifier chain has patterns to evaluate.
    pub fn prim_is_patterned(&self, prim: ObjIndex) -> bool {
        match self.scene.prims.get(prim as usize).map(|p| p.modifier) {
            Some(Modifier::Index(index)) => !self.is_plain(MaterialRef::Scene { scene: 0, index }),
            _ => false,
        }
    }

    /// The pattern of top-scene primitive `prim`'s modifier chain for a ray along `dir`
    /// hitting it at `point` (normal `normal`) after `dist`: the weighted pattern colour of
    /// the branches that reach a material (an emitter's distribution, a sky's `skyfunc`).
    pub fn prim_pattern(
        &self,
        prim: ObjIndex,
        point: DVec3,
        normal: DVec3,
        dir: DVec3,
        dist: f64,
        ev: &mut ModifierEval<'_>,
    ) -> Rgb {
        let Some(Modifier::Index(index)) = self.scene.prims.get(prim as usize).map(|p| p.modifier)
        else {
            return Rgb::WHITE;
        };
        let start = MaterialRef::Scene { scene: 0, index };
        if self.is_plain(start) {
            return Rgb::WHITE;
        }
        let rv = crate::func::ray::RayVars {
            dir,
            normal,
            point,
            dist,
            shadow_dist: dist,
            rdot: -dir.dot(normal),
            uv: [0.0; 2],
        };
        let mut out = Rgb::BLACK;
        for b in self.modifiers.resolve(start, &rv, None, ev) {
            if b.material.is_some() {
                out += b.pattern * b.weight;
            }
        }
        out
    }
}

/// RADIANCE's FHUGE: where a ray toward a distant source "hits" it.
const FHUGE: f64 = 1e10;

/// The outward normal of a light source's surface at `point` (a distant source faces the
/// ray).
fn source_normal(shape: &crate::source::SourceShape, point: DVec3, dir: DVec3) -> DVec3 {
    use crate::source::SourceShape as S;
    let n = match shape {
        S::Polygon { polygon, .. } => polygon.normal,
        S::Sphere { centre, .. } => point - *centre,
        S::Ring { normal, .. } => *normal,
        S::Cylinder {
            base, axis, inward, ..
        } => {
            let d = point - *base;
            let radial = d - *axis * d.dot(*axis);
            if *inward {
                -radial
            } else {
                radial
            }
        }
        S::Distant { .. } => -dir,
    };
    n.try_normalize().unwrap_or(-dir)
}

/// WGMDfunc's component modifiers evaluated at one hit, through the world's modifier
/// table ([`crate::material::ComponentFrames`]); made by [`World::hit_modifiers`].
pub struct HitModifiers<'w> {
    world: &'w World,
    table: TableId,
    hit: &'w Hit,
    dir: DVec3,
    dist_from_eye: f64,
}

impl World {
    /// The component modifiers of a material of `table` at `hit`, seen along `dir`.
    pub fn hit_modifiers<'w>(
        &'w self,
        table: TableId,
        hit: &'w Hit,
        dir: DVec3,
        dist_from_eye: f64,
    ) -> HitModifiers<'w> {
        HitModifiers {
            world: self,
            table,
            hit,
            dir,
            dist_from_eye,
        }
    }
}

impl crate::material::ComponentFrames for HitModifiers<'_> {
    fn frame(&self, index: Option<ObjIndex>) -> ShadingFrame {
        let base = shading_frame(self.hit, self.dir);
        let Some(index) = index else {
            return base;
        };
        let table = match self.table {
            TableId::Scene(s) => TableRef::Scene(s),
            TableId::Mesh(m) => TableRef::Mesh(m),
        };
        let rv = crate::modifier::ray_vars(self.hit, self.dir, self.dist_from_eye);
        let mut ev = self.world.evaluator();
        let (pattern, pert) = self.world.modifiers.chain_values(
            table,
            index,
            &rv,
            self.hit.object_to_world.as_ref(),
            &mut ev,
        );
        base.with_pattern(base.pattern * pattern)
            .with_pert(base.pert + pert)
    }
}

/// One way to shade a hit: its share, material and frame (see [`World::resolve_hit`]).
#[derive(Clone, Copy, Debug)]
pub struct ShadingBranch<'w> {
    /// Share of the hit's value (a hit's branches sum to 1).
    pub weight: f64,
    /// The material; `None` lets the ray pass on unchanged (a `void` side of a mixture).
    pub entry: Option<MaterialEntry<'w>>,
    /// The hit's frame with the pattern colour multiplied in and the texture added.
    pub frame: ShadingFrame,
}

/// The shading frame of a hit seen along `dir`, as the renderer and the photon tracer both
/// build it: smoothed mesh normals become the perturbation, polygons and rings are flat.
pub fn shading_frame(hit: &Hit, dir: DVec3) -> ShadingFrame {
    let pert = hit.shading_normal - hit.normal;
    ShadingFrame::new(dir, hit.normal)
        .with_pert(if pert.length_squared() > 1e-20 {
            pert
        } else {
            DVec3::ZERO
        })
        .with_flat(matches!(hit.kind, PrimType::Polygon | PrimType::Ring))
}

/// True if `hit` is on a top-scene surface whose material an antimatter clip set removes.
pub fn is_clipped(hit: &Hit, clip: &ClipSet) -> bool {
    !clip.0.is_empty()
        && matches!(hit.material, MaterialRef::Scene { scene: 0, index } if clip.contains(index))
}

/// A map keyed by primitive index, hashed by one multiplication: every photon and ray hit
/// looks its material up twice, and SipHash (which guards against chosen keys, not a
/// concern for indices) cost about 5 % of mkpmap's time.
type IndexMap<V> = HashMap<ObjIndex, V, std::hash::BuildHasherDefault<IndexHasher>>;

#[derive(Default)]
struct IndexHasher(u64);

impl std::hash::Hasher for IndexHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write_u32(&mut self, i: u32) {
        // Fibonacci hashing: odd multiplier, good high bits for the table's tags.
        self.0 = (self.0 ^ i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `material_plain` answers what `material` and `is_plain` answer, for every kind of
    /// modifier reference: plain, patterned, an illum's alternate, void, out of range.
    #[test]
    fn material_plain_agrees_with_material_and_is_plain() {
        let text = "void plastic paint 0 0 5 .5 .5 .5 0 0\n\
            void brightfunc dim 2 0.5 . 0 0\n\
            dim plastic dimmed 0 0 5 .5 .5 .5 0 0\n\
            void illum window 1 paint 0 3 1 1 1\n\
            paint sphere a 0 0 4 0 0 0 1\n\
            dimmed sphere b 0 0 4 3 0 0 1\n\
            window polygon w 0 0 9 0 0 5 1 0 5 1 1 5\n";
        let scene =
            crate::scene::load_str(text, "test", &LoadOptions::default()).expect("scene parses");
        let n = scene.len() as ObjIndex;
        let w = World::from_scene(scene).expect("world builds");
        let mut refs = vec![MaterialRef::Void];
        refs.extend((0..n + 2).map(|index| MaterialRef::Scene { scene: 0, index }));
        refs.push(MaterialRef::Scene { scene: 7, index: 0 });
        let mut plain_seen = [false; 2];
        for m in refs {
            let (entry, plain) = w.material_plain(m);
            let expect = w.material(m);
            assert_eq!(plain, w.is_plain(m), "{m:?}");
            assert_eq!(
                entry.map(|e| (e.table, e.index)),
                expect.map(|e| (e.table, e.index))
            );
            if let (Some(a), Some(b)) = (entry, expect) {
                assert!(std::ptr::eq(a.material, b.material), "{m:?}");
                plain_seen[plain as usize] = true;
            }
        }
        assert_eq!(
            plain_seen,
            [true, true],
            "both kinds of chain were looked up"
        );
    }

    /// The array and the map behind a material table's slots answer alike, including for
    /// indices past the array and with no slot.
    #[test]
    fn slot_map_dense_and_sparse_agree() {
        let mut slots: IndexMap<Slot> = IndexMap::default();
        for (m, material) in [(0u32, 0u32), (3, 1), (4, 1), (17, 2)] {
            let plain = m % 2 == 0;
            let target = m + 100;
            slots.insert(
                m,
                Slot {
                    target,
                    material,
                    plain,
                },
            );
        }
        let dense = SlotMap::new(slots.clone());
        assert!(matches!(dense, SlotMap::Dense(_)));
        let mut sparse_slots = slots.clone();
        let far = (DENSE_SPAN as ObjIndex) * 64;
        sparse_slots.insert(
            far,
            Slot {
                target: 1,
                material: 3,
                plain: true,
            },
        );
        let sparse = SlotMap::new(sparse_slots);
        assert!(
            matches!(sparse, SlotMap::Sparse(_)),
            "a span of mostly holes stays a map"
        );
        for m in 0..40 {
            let want = slots.get(&m).map(|s| (s.target, s.material, s.plain));
            assert_eq!(dense.get(m).map(|s| (s.target, s.material, s.plain)), want);
            assert_eq!(sparse.get(m).map(|s| (s.target, s.material, s.plain)), want);
        }
        assert!(dense.get(far).is_none());
        assert_eq!(sparse.get(far).map(|s| s.material), Some(3));
        let mut seen = Vec::new();
        let mut d = dense;
        d.for_each_mut(|m, _| seen.push(m));
        seen.sort_unstable();
        assert_eq!(seen, vec![0, 3, 4, 17]);
    }
}
