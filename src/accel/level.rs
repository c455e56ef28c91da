//! One BVH over the surfaces of one scene (the top scene, or an instanced octree's), and the
//! closest-hit / any-hit queries over it.

use super::aabb::Aabb;
use super::bvh::{BoxRay, Bvh};
use super::flat::{FlatBoxes, FLAT_MAX};
use crate::geom::hit::{IndexChain, MaterialRef, SceneId};
use crate::geom::{Hit, Ray, Shape};
use crate::scene::{ObjIndex, PrimType};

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

/// The surfaces of one scene in index order, with their index.
#[derive(Debug)]
pub struct Level {
    entries: Vec<Entry>,
    index: Index,
    pub(crate) scene: SceneId,
    bounds: Aabb,
    /// Instance/mesh levels below this one (0: only simple surfaces).
    pub(crate) depth: usize,
}

impl Level {
    pub(crate) fn build(entries: Vec<Entry>, scene: SceneId, depth: usize) -> Level {
        use rayon::prelude::*;
        let boxes: Vec<Aabb> = entries.par_iter().map(|e| e.shape.bounds()).collect();
        // As the BVH does, surfaces with empty boxes (nothing to hit) are left out.
        let kept = boxes.iter().filter(|b| !b.is_empty()).count();
        if kept <= FLAT_MAX {
            let (entries, boxes): (Vec<Entry>, Vec<Aabb>) = entries
                .into_iter()
                .zip(boxes)
                .filter(|(_, b)| !b.is_empty())
                .unzip();
            let bounds = boxes.iter().fold(Aabb::EMPTY, |u, b| u.union(*b));
            return Level {
                entries,
                index: Index::Flat(FlatBoxes::build(&boxes)),
                scene,
                bounds,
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
        let bounds = bvh.bounds.unwrap_or(Aabb::EMPTY);
        Level {
            entries,
            index: Index::Tree(bvh),
            scene,
            bounds,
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
        if self.entries.is_empty() {
            return None;
        }
        // Simple shapes keep only (entry, t) until the end; nested ones give whole hits.
        let mut best_simple: Option<(usize, f64)> = None;
        let mut best_nested: Option<Hit> = None;
        let mut t_best = t_max;
        let mut visit = |range: std::ops::Range<usize>, t_max: &mut f64| {
            for k in range {
                let e = &self.entries[k];
                match &e.shape {
                    Shape::Instance(inst) => {
                        if let Some(h) = inst.intersect(ray, *t_max, e.prim, filter, any) {
                            *t_max = h.t;
                            best_nested = Some(h);
                            best_simple = None;
                            if any {
                                return true;
                            }
                        }
                    }
                    Shape::Mesh(m) => {
                        if let Some(h) = m.intersect(ray, *t_max, e.prim, self.scene, filter, any) {
                            *t_max = h.t;
                            best_nested = Some(h);
                            best_simple = None;
                            if any {
                                return true;
                            }
                        }
                    }
                    shape => {
                        let Some(mut t) = shape.intersect_simple(ray, *t_max) else {
                            continue;
                        };
                        if let Some(f) = filter {
                            // A rejected root can hide an accepted farther one (the far side
                            // of a sphere): look again beyond it.
                            let mut beyond = *ray;
                            loop {
                                if matches!(self.simple_hit(e, ray, t), Some(h) if f(&h)) {
                                    break;
                                }
                                beyond.t_min = t;
                                match shape.intersect_simple(&beyond, *t_max) {
                                    Some(next) if next > t => t = next,
                                    _ => break,
                                }
                            }
                            if beyond.t_min >= t {
                                continue;
                            }
                        }
                        *t_max = t;
                        best_simple = Some((k, t));
                        best_nested = None;
                        if any {
                            return true;
                        }
                    }
                }
            }
            false
        };
        if self.entries.len() == 1 {
            // A lone surface (typically one big mesh): its own test culls as well as one box
            // would, so skip the tree (and its traversal set-up) altogether.
            visit(0..1, &mut t_best);
        } else {
            let mag = self.bounds.magnitude();
            let reach = t_max.min(ray.origin.distance(self.bounds.center()) + mag * 2.0);
            let box_ray = BoxRay::new(ray.origin, ray.dir, ray.t_min, reach);
            match &self.index {
                Index::Flat(f) => f.traverse(&box_ray, &mut t_best, |k, t| visit(k..k + 1, t)),
                Index::Tree(t) => t.traverse(&box_ray, &mut t_best, &mut visit),
            }
        }
        match best_simple {
            Some((k, t)) => self.simple_hit(&self.entries[k], ray, t),
            None => best_nested,
        }
    }
}
