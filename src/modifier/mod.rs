//! RADIANCE's patterns, textures and mixtures, evaluated at ray hits for the renderer and
//! the photon tracer.
//!
//! [`ModifierTable::compile`] reads every pattern, texture and mixture of the loaded scenes
//! (and mesh files' own modifiers) once: function files into one
//! [`FuncProgram`], data files and pictures loaded once and shared.
//! Per hit, [`ModifierTable::resolve`] walks the modifier chain from the surface's modifier
//! as RADIANCE's `rayshade` and `raytexture` do, and returns the [`Branch`]es to shade:
//! normally one, with the material, the pattern colour (multiplying the material's colour,
//! `ShadingFrame::with_pattern`) and the normal perturbation (`ShadingFrame::with_pert`).
//! A mixture gives two branches weighted by its coefficient (the renderer shades both, as
//! RADIANCE's `raymixture`; the photon tracer picks one with [`ModifierTable::resolve_one`],
//! as RADIANCE's photon map does). A branch without a material (a `void` side of a mixture,
//! or a chain ending in `void`) lets the ray pass on unchanged, as RADIANCE's `raytrans`.
//!
//! Semantics kept from RADIANCE:
//! * Patterns and textures before the material in the chain apply, then those in the
//!   material's own modifier chain; colours multiply and perturbations add.
//! * Function coordinates: the modifier's transform (`-t -rx -s ...` after its names) is
//!   inverted and applied after the instance's world-to-object transform
//!   ([`Hit::object_to_world`](crate::geom::Hit)); texture displacements come back to world
//!   coordinates through the same transforms, divided by their scale.
//! * A compute error (an evaluation failing or giving a non-finite value) skips that one
//!   modifier with a warning ([`ModifierEval::errors`]), as RADIANCE's "compute error".
//! * Mixture coefficients are clamped to 0..1; a side weighted below 1e-6 is not evaluated.
//! * Light sources: a `brightfunc` modifying `glow`/`light` (gensky's `skyfunc`) evaluates
//!   like any pattern; pass the ray direction in [`RayVars`].
//!
//! * Text patterns (`colortext`, `brighttext`, `mixtext`, [`text`]) read RADIANCE font
//!   files from RAYPATH; a missing font or text file is a warning (a `mixtext` then shows
//!   its background).
//!
//! Not supported (a warning at compile time, and the material is used without them):
//! the spectral patterns.

mod compile;
mod error;
mod picture;
mod text;

#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::sync::Arc;

use glam::{DAffine3, DVec3};

use crate::func::data::DataFile;
use crate::func::ray::{FuncTransform, RayEnv, RayVars};
use crate::func::{EvalError, Evaluator, FuncProgram, Handle};
use crate::geom::{Hit, MaterialRef, MeshId, SceneId};
use crate::material::Rgb;
use crate::scene::{ObjIndex, Primitive};
use crate::transform::Transform;

pub use compile::CompileOptions;
pub use error::ModifierError;
pub use picture::PictData;

/// Which primitive list a modifier index refers to: a loaded scene or a mesh file's own
/// modifiers (the two tables of [`MaterialRef`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TableRef {
    Scene(SceneId),
    Mesh(MeshId),
}

/// A material primitive: its table and index there.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId {
    pub table: TableRef,
    pub index: ObjIndex,
}

/// One way a hit is shaded: with `weight` (branches of one hit sum to 1), the material
/// (`None`: the ray passes through unchanged), the pattern colour and the perturbation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Branch {
    pub weight: f64,
    pub material: Option<MaterialId>,
    pub pattern: Rgb,
    pub pert: DVec3,
}

/// Per-thread evaluation state: the function evaluator and scratch space. Make one per
/// thread with [`ModifierTable::evaluator`].
pub struct ModifierEval<'t> {
    ev: Evaluator<'t>,
    branches: Vec<Branch>,
    errors: u64,
    first_error: Option<String>,
}

impl ModifierEval<'_> {
    /// How many modifier evaluations failed (and were skipped), and the first failure.
    pub fn errors(&self) -> (u64, Option<&str>) {
        (self.errors, self.first_error.as_deref())
    }

    fn compute_error(&mut self, what: &str, e: &dyn std::fmt::Display) {
        self.errors += 1;
        if self.first_error.is_none() {
            self.first_error = Some(format!("{what}: compute error: {e}"));
        }
    }
}

/// The compiled patterns, textures and mixtures of a scene and the files it uses.
#[derive(Debug)]
pub struct ModifierTable {
    prog: FuncProgram,
    entries: Vec<Entry>,
    /// Per table (scenes first, then meshes): every modifier primitive's role.
    tables: Vec<HashMap<ObjIndex, Node>>,
    scenes: usize,
    warnings: Vec<String>,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    kind: NodeKind,
    next: Option<ObjIndex>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum NodeKind {
    Material,
    /// A pattern or texture: `entries[i]`.
    Apply(u32),
    /// A mixture: `entries[i]`.
    Mix(u32),
    /// Not evaluated (unsupported type, or a failed compile of an unused modifier).
    Ignored,
    /// An unsupported mixture shown as its background side (`None`: void).
    Background(Option<ObjIndex>),
}

/// What a compiled modifier does with its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Kind {
    /// Three values multiply the pattern colour.
    Color,
    /// One value multiplies the pattern colour.
    Bright,
    /// Three values perturb the normal (function coordinates).
    Texture,
    /// One value mixes two modifiers (`None` is `void`), defined in the same table.
    Mix {
        fore: Option<ObjIndex>,
        back: Option<ObjIndex>,
    },
}

/// Where a modifier's values come from.
#[derive(Debug)]
pub(crate) enum Source {
    /// Expressions (or variable names) evaluated at the hit.
    Func { exprs: Vec<Handle> },
    /// Data files interpolated at coordinate expressions, then passed through functions.
    Data {
        files: Vec<Arc<DataFile>>,
        coords: Vec<Handle>,
        funcs: Vec<OutputFunc>,
    },
    /// A picture interpolated at (u, v), then passed through functions.
    Pict {
        pict: Arc<PictData>,
        coords: [Handle; 2],
        funcs: Vec<OutputFunc>,
    },
    /// A text block: `fore` inside a glyph, `back` elsewhere (a mixture's 1 and 0).
    Text {
        block: Arc<text::TextBlock>,
        fore: [f64; 3],
        back: [f64; 3],
    },
}

/// A function applied to interpolated values: to all of them (`all`) or to its own channel.
#[derive(Debug)]
pub(crate) struct OutputFunc {
    handle: Handle,
    all: bool,
}

#[derive(Debug)]
pub(crate) struct Entry {
    kind: Kind,
    source: Source,
    xf: FuncTransform,
    args: Vec<f64>,
    label: String,
}

/// RADIANCE's FTINY, below which a mixture side is not evaluated.
const FTINY: f64 = 1e-6;

/// Deepest chain followed (guards against malformed mesh modifier lists).
const MAX_CHAIN: usize = 1000;

#[derive(Clone, Copy)]
struct State {
    weight: f64,
    pattern: Rgb,
    pert: DVec3,
}

impl State {
    /// Before any modifier: full weight, an untinted pattern, no perturbation.
    const START: State = State {
        weight: 1.0,
        pattern: Rgb::WHITE,
        pert: DVec3::ZERO,
    };
}

/// How a walk down a chain ended.
enum Outcome {
    /// A material was reached; its branches are in the output.
    Material,
    /// The chain ended in `void`, with this state.
    Open(State),
}

struct Ctx<'a> {
    ray: &'a RayVars,
    instance: Option<FuncTransform>,
}

impl<'a> Ctx<'a> {
    fn new(ray: &'a RayVars, object_to_world: Option<&Transform>) -> Ctx<'a> {
        Ctx {
            ray,
            instance: object_to_world.map(|t| FuncTransform {
                to_local: DAffine3::from_mat4(t.inverse),
                scale: 1.0 / t.scale,
            }),
        }
    }
}

impl ModifierTable {
    /// Compiles the patterns, textures and mixtures of `scenes` (indexed by [`SceneId`]) and
    /// of mesh files' own modifier lists (indexed by [`MeshId`]). Fails on the first
    /// modifier that a surface uses and that cannot be compiled (RADIANCE fails on its first
    /// use); unused ones and unsupported types are [`warnings`](Self::warnings).
    pub fn compile(
        scenes: &[&[Primitive]],
        meshes: &[&[Primitive]],
        opts: &CompileOptions,
    ) -> Result<ModifierTable, ModifierError> {
        let c = compile::compile(scenes, meshes, opts)?;
        Ok(ModifierTable {
            prog: c.prog,
            entries: c.entries,
            tables: c.tables,
            scenes: scenes.len(),
            warnings: c.warnings,
        })
    }

    /// [`compile`](Self::compile) for a built scene: the top scene, every octree it
    /// instances (their [`SceneId`]s) and every mesh file (their [`MeshId`]s).
    pub fn compile_geometry(
        top: &crate::scene::Scene,
        geometry: &crate::accel::SceneGeometry,
        opts: &CompileOptions,
    ) -> Result<ModifierTable, ModifierError> {
        let mut scenes: Vec<&[Primitive]> = vec![&top.prims];
        while let Some(s) = geometry.instanced_scene(scenes.len() as SceneId) {
            scenes.push(&s.prims);
        }
        let mut meshes: Vec<&[Primitive]> = Vec::new();
        while let Some(m) = geometry.mesh(meshes.len() as MeshId) {
            meshes.push(&m.modifiers);
        }
        Self::compile(&scenes, &meshes, opts)
    }

    /// Messages about modifiers that are ignored.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The number of compiled patterns, textures and mixtures.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Per-thread state for [`resolve`](Self::resolve).
    pub fn evaluator(&self) -> ModifierEval<'_> {
        ModifierEval {
            ev: Evaluator::new(&self.prog),
            branches: Vec::with_capacity(4),
            errors: 0,
            first_error: None,
        }
    }

    fn slot(&self, t: TableRef) -> usize {
        match t {
            TableRef::Scene(s) => s as usize,
            TableRef::Mesh(m) => self.scenes + m as usize,
        }
    }

    fn table_ref(&self, slot: usize) -> TableRef {
        if slot < self.scenes {
            TableRef::Scene(slot as SceneId)
        } else {
            TableRef::Mesh((slot - self.scenes) as MeshId)
        }
    }

    fn start(r: MaterialRef) -> Option<(TableRef, ObjIndex)> {
        match r {
            MaterialRef::Void => None,
            MaterialRef::Scene { scene, index } => Some((TableRef::Scene(scene), index)),
            MaterialRef::MeshModifier { mesh, index } => Some((TableRef::Mesh(mesh), index)),
        }
    }

    /// The material a chain reaches when nothing needs evaluating (no pattern, texture or
    /// mixture on the way, nor in the material's own chain): the renderer's fast path.
    /// `None` when something must be evaluated, or the chain reaches no material.
    pub fn plain_material(&self, start: MaterialRef) -> Option<MaterialId> {
        let (table, mut index) = Self::start(start)?;
        let slot = self.slot(table);
        let nodes = self.tables.get(slot)?;
        let mut found = None;
        for _ in 0..MAX_CHAIN {
            let Some(node) = nodes.get(&index) else {
                return found.or(Some(MaterialId { table, index }));
            };
            match node.kind {
                NodeKind::Material if found.is_none() => found = Some(MaterialId { table, index }),
                NodeKind::Material => return found,
                NodeKind::Ignored => {}
                NodeKind::Apply(_) | NodeKind::Mix(_) | NodeKind::Background(_) => return None,
            }
            match node.next {
                Some(n) => index = n,
                None => return found,
            }
        }
        None
    }

    /// Walks the chain from `start` at a hit described by `ray` (world coordinates), inside
    /// an instance or mesh whose object-to-world transform is `object_to_world`, and returns
    /// the branches to shade (their weights sum to 1).
    pub fn resolve<'e>(
        &self,
        start: MaterialRef,
        ray: &RayVars,
        object_to_world: Option<&Transform>,
        ev: &'e mut ModifierEval<'_>,
    ) -> &'e [Branch] {
        ev.branches.clear();
        let state = State::START;
        let cx = Ctx::new(ray, object_to_world);
        let mut out = std::mem::take(&mut ev.branches);
        if let Some((table, index)) = Self::start(start) {
            let slot = self.slot(table);
            if let Outcome::Open(s) = self.walk(slot, Some(index), state, &cx, ev, &mut out, 0) {
                out.push(transparent(s));
            }
        } else {
            out.push(transparent(state));
        }
        ev.branches = out;
        &ev.branches
    }

    /// [`resolve`](Self::resolve), then one branch chosen with probability equal to its
    /// weight by `xi` in [0, 1) (the photon tracer's choice), returned with weight 1.
    pub fn resolve_one(
        &self,
        start: MaterialRef,
        ray: &RayVars,
        object_to_world: Option<&Transform>,
        xi: f64,
        ev: &mut ModifierEval<'_>,
    ) -> Branch {
        let branches = self.resolve(start, ray, object_to_world, ev);
        let mut acc = 0.0;
        let mut pick = branches[branches.len() - 1];
        for b in branches {
            acc += b.weight;
            if xi < acc {
                pick = *b;
                break;
            }
        }
        pick.weight = 1.0;
        pick
    }

    /// The pattern colour and perturbation of the chain of patterns and textures from
    /// modifier `index` of `table` at a hit (WGMDfunc's component modifiers, RADIANCE's
    /// `raytexture` on a named modifier); stops at anything else (a material, a mixture).
    pub fn chain_values(
        &self,
        table: TableRef,
        index: ObjIndex,
        ray: &RayVars,
        object_to_world: Option<&Transform>,
        ev: &mut ModifierEval<'_>,
    ) -> (Rgb, DVec3) {
        let mut st = State::START;
        let cx = Ctx::new(ray, object_to_world);
        let slot = self.slot(table);
        let mut at = Some(index);
        for _ in 0..MAX_CHAIN {
            let Some(node) = at.and_then(|i| self.tables.get(slot)?.get(&i)) else {
                break;
            };
            match node.kind {
                NodeKind::Apply(e) => self.apply(e, &mut st, &cx, ev),
                NodeKind::Ignored => {}
                _ => break,
            }
            at = node.next;
        }
        (st.pattern, st.pert)
    }

    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        slot: usize,
        mut at: Option<ObjIndex>,
        mut st: State,
        cx: &Ctx,
        ev: &mut ModifierEval,
        out: &mut Vec<Branch>,
        depth: usize,
    ) -> Outcome {
        for _ in 0..MAX_CHAIN {
            let Some(index) = at else {
                return Outcome::Open(st);
            };
            let material = MaterialId {
                table: self.table_ref(slot),
                index,
            };
            let Some(node) = self.tables.get(slot).and_then(|t| t.get(&index)) else {
                // Not compiled here (e.g. a table not given to compile): take it as is.
                out.push(branch(st, material));
                return Outcome::Material;
            };
            match node.kind {
                NodeKind::Material => {
                    // The material's own chain holds its textures and patterns.
                    let mut m = node.next;
                    for _ in 0..MAX_CHAIN {
                        let Some(n) = m.and_then(|i| self.tables[slot].get(&i)) else {
                            break;
                        };
                        if let NodeKind::Apply(e) = n.kind {
                            self.apply(e, &mut st, cx, ev);
                        }
                        m = n.next;
                    }
                    out.push(branch(st, material));
                    return Outcome::Material;
                }
                NodeKind::Apply(e) => self.apply(e, &mut st, cx, ev),
                NodeKind::Ignored => {}
                NodeKind::Background(back) => {
                    at = back;
                    continue;
                }
                NodeKind::Mix(e) => {
                    if depth < MAX_CHAIN {
                        if let Some(o) = self.mix(slot, e, st, cx, ev, out, depth) {
                            return o;
                        }
                        // Neither side reached a material: mixed pattern and perturbation
                        // carry on down the mixture's own chain.
                        if let Some(s) = out.pop() {
                            st.pattern = s.pattern;
                            st.pert = s.pert;
                        }
                    }
                }
            }
            at = node.next;
        }
        Outcome::Open(st)
    }

    /// A mixture: `Some(Material)` when either side reached a material, else `None` with
    /// the mixed state pushed as a temporary last branch (taken off by the caller).
    #[allow(clippy::too_many_arguments)]
    fn mix(
        &self,
        slot: usize,
        e: u32,
        st: State,
        cx: &Ctx,
        ev: &mut ModifierEval,
        out: &mut Vec<Branch>,
        depth: usize,
    ) -> Option<Outcome> {
        let entry = &self.entries[e as usize];
        let Kind::Mix { fore, back } = entry.kind else {
            return None;
        };
        let coef = match self.values(entry, cx, ev) {
            Some(v) => v[0].clamp(0.0, 1.0),
            None => {
                // A compute error: the mixture is skipped, as RADIANCE does.
                out.push(transparent(st));
                return None;
            }
        };
        let scaled = |w: f64| State {
            weight: st.weight * w,
            ..st
        };
        let side = |this: &Self, m, w: f64, ev: &mut ModifierEval, out: &mut Vec<Branch>| {
            if (w > FTINY) && (w < 1.0 + FTINY) {
                Some(this.walk(slot, m, scaled(w), cx, ev, out, depth + 1))
            } else {
                None
            }
        };
        let f = side(self, fore, coef, ev, out);
        let b = side(self, back, 1.0 - coef, ev, out);
        let is_mat = |o: &Option<Outcome>| matches!(o, Some(Outcome::Material));
        let (fm, bm) = (is_mat(&f), is_mat(&b));
        let open = |o: Option<Outcome>, w: f64| match o {
            Some(Outcome::Open(s)) => s,
            _ => scaled(w),
        };
        let (fs, bs) = (open(f, coef), open(b, 1.0 - coef));
        if fm || bm {
            // One side a material, the other not: the other lets the ray through.
            if bm && !fm && coef > FTINY {
                out.push(transparent(fs));
            } else if fm && !bm && coef < 1.0 - FTINY {
                out.push(transparent(bs));
            }
            return Some(Outcome::Material);
        }
        out.push(transparent(State {
            weight: st.weight,
            pattern: fs.pattern * coef + bs.pattern * (1.0 - coef),
            pert: fs.pert * coef + bs.pert * (1.0 - coef),
        }));
        None
    }

    /// Applies a pattern or texture to the state (a compute error leaves it unchanged).
    fn apply(&self, e: u32, st: &mut State, cx: &Ctx, ev: &mut ModifierEval) {
        let entry = &self.entries[e as usize];
        let Some(v) = self.values(entry, cx, ev) else {
            return;
        };
        match entry.kind {
            Kind::Color => st.pattern *= Rgb::new(v[0], v[1], v[2]),
            Kind::Bright => st.pattern *= v[0],
            Kind::Texture => {
                let xf = self.transform(entry, cx);
                let back = xf.to_local.matrix3.inverse();
                st.pert += back * DVec3::new(v[0], v[1], v[2]) * xf.scale;
            }
            Kind::Mix { .. } => {}
        }
    }

    fn transform(&self, entry: &Entry, cx: &Ctx) -> FuncTransform {
        match &cx.instance {
            Some(w2o) => entry.xf.after(w2o),
            None => entry.xf,
        }
    }

    /// The modifier's values at the hit (1 or 3), or `None` after a compute error.
    fn values(&self, entry: &Entry, cx: &Ctx, ev: &mut ModifierEval) -> Option<[f64; 3]> {
        let xf = self.transform(entry, cx);
        let env = RayEnv {
            ray: cx.ray,
            xf: &xf,
            args: &entry.args,
        };
        ev.ev.begin();
        match eval_values(&mut ev.ev, entry, &env) {
            Ok(v) if v.iter().all(|x| x.is_finite()) => Some(v),
            Ok(_) => {
                ev.compute_error(&entry.label, &"value not finite");
                None
            }
            Err(e) => {
                ev.compute_error(&entry.label, &e);
                None
            }
        }
    }
}

fn eval_values(ev: &mut Evaluator, entry: &Entry, env: &RayEnv) -> Result<[f64; 3], EvalError> {
    let mut out = [0.0; 3];
    let outputs = |ev: &mut Evaluator,
                   funcs: &[OutputFunc],
                   vals: &[f64],
                   out: &mut [f64; 3]|
     -> Result<(), EvalError> {
        for (i, f) in funcs.iter().enumerate() {
            out[i] = if f.all {
                ev.call(&f.handle, vals, env)?
            } else {
                ev.call(&f.handle, &vals[i.min(vals.len() - 1)..][..1], env)?
            };
        }
        Ok(())
    };
    match &entry.source {
        Source::Func { exprs } => {
            for (o, h) in out.iter_mut().zip(exprs) {
                *o = ev.value(h, env)?;
            }
        }
        Source::Data {
            files,
            coords,
            funcs,
        } => {
            let mut pt = [0.0; crate::func::data::MAX_DIMENSIONS];
            for (p, h) in pt.iter_mut().zip(coords) {
                *p = ev.value(h, env)?;
            }
            let pt = &pt[..coords.len()];
            let mut vals = [0.0; 3];
            for (v, f) in vals.iter_mut().zip(files) {
                *v = f.interpolate(pt);
            }
            outputs(ev, funcs, &vals[..files.len()], &mut out)?;
        }
        Source::Pict {
            pict,
            coords,
            funcs,
        } => {
            let u = ev.value(&coords[0], env)?;
            let v = ev.value(&coords[1], env)?;
            let col = pict.value(u, v);
            outputs(ev, funcs, &col, &mut out)?;
        }
        Source::Text { block, fore, back } => {
            // Text has no transform of its own: the instance's object coordinates.
            let p = env.xf.to_local.transform_point3(env.ray.point);
            out = if block.contains(p) { *fore } else { *back };
        }
    }
    Ok(out)
}

fn branch(st: State, material: MaterialId) -> Branch {
    Branch {
        weight: st.weight,
        material: Some(material),
        pattern: st.pattern,
        pert: st.pert,
    }
}

fn transparent(st: State) -> Branch {
    Branch {
        weight: st.weight,
        material: None,
        pattern: st.pattern,
        pert: st.pert,
    }
}

/// The ray variables at a hit: `dir` the unit ray direction, `dist_from_eye` the distance
/// travelled since the eye (RADIANCE's `T`); the single-ray distance `Ts` is the hit's.
/// The normal is the surface's own (unflipped), as RADIANCE's patterns see it.
pub fn ray_vars(hit: &Hit, dir: DVec3, dist_from_eye: f64) -> RayVars {
    RayVars {
        dir,
        normal: hit.normal,
        point: hit.point,
        dist: dist_from_eye,
        shadow_dist: hit.t,
        rdot: -dir.dot(hit.normal),
        uv: hit.uv,
    }
}
