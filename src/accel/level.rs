//! One BVH over the surfaces of one scene (the top scene, or an instanced octree's), and the
//! closest-hit / any-hit queries over it.

use super::aabb::Aabb;
use super::bvh::{BoxRay, Bvh};
use super::flat::{FlatBoxes, SurfaceVisitor, FLAT_MAX};
use crate::geom::hit::{IndexChain, MaterialRef, SceneId};
use crate::geom::{Hit, Ray, Shape};
use crate::scene::{ObjIndex, PrimType};
use glam::DVec3;

/// No surface to skip (no scene has this many primitives).
pub(crate) const NO_SKIP: ObjIndex = ObjIndex::MAX;

/// One surface of a level with what a hit on it reports.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    pub shape: Shape,
    pub prim: ObjIndex,
    pub kind: PrimType,
    pub material: MaterialRef,
}

/// How a level finds the surfaces a ray may hit.
#[derive(Debug)]
enum Index {
    /// A few surfaces: every box tested (see [`FlatBoxes`]).
    Flat(FlatBoxes),
    Tree(Bvh),
}

/// What a [`Level::trace`] carries from surface to surface. Simple shapes keep only
/// (entry, t) until the end; nested ones give whole hits.
struct Search<'a> {
    ray: &'a Ray,
    filter: Option<&'a dyn Fn(&Hit) -> bool>,
    any: bool,
    /// Simple surfaces of this level that are passed over untested (the source a shadow
    /// ray is aimed at, the polygon it leaves); [`NO_SKIP`] for none.
    skip: [ObjIndex; 2],
    best_simple: Option<(usize, f64)>,
    /// The caller's result: a whole hit, a few hundred bytes, is not kept in the search
    /// (initialising one in place compiled to a copy of the empty value).
    best_nested: &'a mut Option<Hit>,
}

/// A flat list's walk testing the level's surfaces for a search.
struct Visit<'l, 's, 'r> {
    level: &'l Level,
    search: &'s mut Search<'r>,
}

impl SurfaceVisitor for Visit<'_, '_, '_> {
    #[inline(always)]
    fn visit(&mut self, k: usize, t_max: &mut f64) -> bool {
        self.level.visit(k, self.search, t_max)
    }
}

/// The surfaces of one scene in index order, with their index.
#[derive(Debug)]
pub struct Level {
    entries: Vec<Entry>,
    index: Index,
    pub(crate) scene: SceneId,
    bounds: Aabb,
    /// Of `bounds`, kept for the per-ray reach of the box tests.
    center: DVec3,
    magnitude: f64,
    /// Instance/mesh levels below this one (0: only simple surfaces).
    pub(crate) depth: usize,
}

impl Level {
    pub(crate) fn build(entries: Vec<Entry>, scene: SceneId, depth: usize) -> Level {
        use rayon::prelude::*;
        let boxes: Vec<Aabb> = entries.par_iter().map(|e| e.shape.cull_bounds()).collect();
        // Reported bounds (the scene's size for offsets, caches and maps) are the shapes'
        // own, which contain their cull boxes.
        let bounds = entries
            .iter()
            .zip(&boxes)
            .filter(|(_, b)| !b.is_empty())
            .fold(Aabb::EMPTY, |u, (e, _)| u.union(e.shape.bounds()));
        // As the BVH does, surfaces with empty boxes (nothing to hit) are left out.
        let kept = boxes.iter().filter(|b| !b.is_empty()).count();
        if kept <= FLAT_MAX {
            let (entries, boxes): (Vec<Entry>, Vec<Aabb>) = entries
                .into_iter()
                .zip(boxes)
                .filter(|(_, b)| !b.is_empty())
                .unzip();
            return Level {
                entries,
                index: Index::Flat(FlatBoxes::build(&boxes)),
                scene,
                bounds,
                center: bounds.center(),
                magnitude: bounds.magnitude(),
                depth,
            };
        }
        let bvh = Bvh::build(&boxes);
        let mut slots: Vec<Option<Entry>> = entries.into_iter().map(Some).collect();
        let entries = bvh
            .order
            .iter()
            .filter_map(|&i| slots[i as usize].take())
            .collect();
        Level {
            entries,
            index: Index::Tree(bvh),
            scene,
            bounds,
            center: bounds.center(),
            magnitude: bounds.magnitude(),
            depth,
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Approximate bytes held by this level's own BVH and entries (not shared sub-levels).
    pub fn memory_bytes(&self) -> usize {
        let index = match &self.index {
            Index::Flat(f) => f.memory_bytes(),
            Index::Tree(t) => t.memory_bytes(),
        };
        index + self.entries.len() * std::mem::size_of::<Entry>()
    }

    /// Tests entry `k` against the search's ray below `t_max`, keeping a nearer hit (and
    /// shrinking `t_max` to it); true when an any-hit search can stop.
    #[inline(always)]
    fn visit(&self, k: usize, s: &mut Search, t_max: &mut f64) -> bool {
        let e = &self.entries[k];
        let ray = s.ray;
        let nested = match &e.shape {
            Shape::Instance(inst) => inst.intersect(ray, *t_max, e.prim, s.filter, s.any),
            Shape::Mesh(m) => m.intersect(ray, *t_max, e.prim, self.scene, s.filter, s.any),
            _ if s.skip[0] == e.prim || s.skip[1] == e.prim => return false,
            shape => {
                let Some(mut t) = shape.intersect_simple(ray, *t_max) else {
                    return false;
                };
                if let Some(f) = s.filter {
                    match self.first_accepted(e, ray, t, *t_max, f) {
                        Some(accepted) => t = accepted,
                        None => return false,
                    }
                }
                *t_max = t;
                s.best_simple = Some((k, t));
                *s.best_nested = None;
                return s.any;
            }
        };
        match nested {
            Some(h) => {
                *t_max = h.t;
                *s.best_nested = Some(h);
                s.best_simple = None;
                s.any
            }
            None => false,
        }
    }

    /// The first hit from `t` on (the simple surface's nearest) that `filter` accepts,
    /// before `t_max`. Out of line: filtered queries are rare, and their hit (a few hundred
    /// bytes) would otherwise widen the stack frame of every box walk.
    #[cold]
    #[inline(never)]
    fn first_accepted(
        &self,
        e: &Entry,
        ray: &Ray,
        mut t: f64,
        t_max: f64,
        filter: &dyn Fn(&Hit) -> bool,
    ) -> Option<f64> {
        // A rejected root can hide an accepted farther one (the far side of a sphere): look
        // again beyond it.
        let mut beyond = *ray;
        loop {
            if matches!(self.simple_hit(e, ray, t), Some(h) if filter(&h)) {
                return Some(t);
            }
            beyond.t_min = t;
            match e.shape.intersect_simple(&beyond, t_max) {
                Some(next) if next > t => t = next,
                _ => return None,
            }
        }
    }

    fn simple_hit(&self, e: &Entry, ray: &Ray, t: f64) -> Option<Hit> {
        let s = e.shape.surface(ray, t)?;
        Some(Hit {
            t,
            point: s.point,
            normal: s.normal,
            shading_normal: s.normal,
            front: ray.dir.dot(s.normal) < 0.0,
            uv: [0.0, 0.0],
            object_to_world: None,
            chain: IndexChain::single(e.prim),
            scene: self.scene,
            mesh: None,
            kind: e.kind,
            material: e.material,
            extent: s.extent,
        })
    }

    /// Nearest hit (or, with `any`, some hit) in `(ray.t_min, t_max)` that `filter` accepts.
    pub(crate) fn trace(
        &self,
        ray: &Ray,
        t_max: f64,
        filter: Option<&dyn Fn(&Hit) -> bool>,
        any: bool,
    ) -> Option<Hit> {
        self.trace_skipping(ray, t_max, filter, any, [NO_SKIP; 2])
    }

    /// [`Level::trace`] passing over the simple surfaces `skip` ([`NO_SKIP`] for none).
    #[inline(always)]
    #[allow(clippy::question_mark)] // an explicit bare `None` (see below)
    pub(crate) fn trace_skipping(
        &self,
        ray: &Ray,
        t_max: f64,
        filter: Option<&dyn Fn(&Hit) -> bool>,
        any: bool,
        skip: [ObjIndex; 2],
    ) -> Option<Hit> {
        let mut nested = None;
        let mut search = Search {
            ray,
            filter,
            any,
            skip,
            best_simple: None,
            best_nested: &mut nested,
        };
        self.run(&mut search, t_max);
        // The whole hit is built (and a nested one moved) only here, once.
        if let Some((k, t)) = search.best_simple {
            return self.simple_hit(&self.entries[k], ray, t);
        }
        // A miss returns a bare `None`, not a copy of the whole empty slot.
        if nested.is_none() {
            return None;
        }
        nested
    }

    /// True if anything but the simple surfaces `skip` ([`NO_SKIP`] for none; instances and
    /// meshes are never skipped) lies in `(ray.t_min, t_max)`; no hit is built.
    pub(crate) fn occluded_skipping(&self, ray: &Ray, t_max: f64, skip: [ObjIndex; 2]) -> bool {
        let mut nested = None;
        let mut search = Search {
            ray,
            filter: None,
            any: true,
            skip,
            best_simple: None,
            best_nested: &mut nested,
        };
        self.run(&mut search, t_max);
        search.best_simple.is_some() || nested.is_some()
    }

    /// Visits every surface the ray may hit below `t_max`, keeping the best in `search`.
    #[inline(always)]
    fn run(&self, search: &mut Search, t_max: f64) {
        if self.entries.is_empty() {
            return;
        }
        let ray = search.ray;
        let mut t_best = t_max;
        if self.entries.len() == 1 {
            // A lone surface (typically one big mesh): its own test culls as well as one box
            // would, so skip the tree (and its traversal set-up) altogether.
            self.visit(0, search, &mut t_best);
        } else {
            let reach = t_max.min(ray.origin.distance(self.center) + self.magnitude * 2.0);
            let box_ray = BoxRay::new(ray.origin, ray.dir, ray.t_min, reach);
            match &self.index {
                Index::Flat(f) => {
                    // One walk per octant (see `FlatBoxes::traverse_in`).
                    let mut v = Visit {
                        level: self,
                        search,
                    };
                    let t = &mut t_best;
                    // The walk `$walk` with the octant's constant box planes.
                    macro_rules! by_octant {
                        ($walk:ident) => {
                            match box_ray.octant() {
                                0 => f.$walk::<false, false, false>(&box_ray, t, &mut v),
                                1 => f.$walk::<true, false, false>(&box_ray, t, &mut v),
                                2 => f.$walk::<false, true, false>(&box_ray, t, &mut v),
                                3 => f.$walk::<true, true, false>(&box_ray, t, &mut v),
                                4 => f.$walk::<false, false, true>(&box_ray, t, &mut v),
                                5 => f.$walk::<true, false, true>(&box_ray, t, &mut v),
                                6 => f.$walk::<false, true, true>(&box_ray, t, &mut v),
                                _ => f.$walk::<true, true, true>(&box_ray, t, &mut v),
                            }
                        };
                    }
                    if v.search.any {
                        by_octant!(traverse_any_in);
                    } else {
                        by_octant!(traverse_in);
                    }
                }
                Index::Tree(tree) => tree.traverse(&box_ray, &mut t_best, |range, t| {
                    range.into_iter().any(|k| self.visit(k, search, t))
                }),
            }
        }
    }
}
