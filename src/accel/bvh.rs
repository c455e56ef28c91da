//! A BVH built as a binary tree with binned SAH (in parallel with rayon), then collapsed into
//! 4-wide nodes that hold their children's boxes side by side in f32, rounded outwards, so
//! the traversal tests four boxes in one vectorisable loop and allocates nothing.
//!
//! The BVH only knows boxes: it orders primitive indices ([`Bvh::order`]) so each leaf is a
//! contiguous range, and its traversal calls back for those ranges.

use super::aabb::Aabb;
use super::huge::HugeSlice;
use glam::{DVec3, Vec3};

/// Most primitives in one leaf.
const MAX_LEAF: usize = 4;
/// SAH bins per axis.
const BINS: usize = 12;
/// Relative cost of a box test against a primitive test.
const TRAVERSAL_COST: f64 = 1.0;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_MIN: usize = 4096;
/// Past this depth splits are median splits, which bounds the depth (and the traversal stack).
const SAH_MAX_DEPTH: usize = 40;
/// Children per flattened node.
pub(super) const WIDTH: usize = 4;
/// Traversal stack size: up to WIDTH - 1 entries wait per level of a tree no deeper than
/// SAH_MAX_DEPTH + log2(u32::MAX) = 72 binary levels (a 4-wide level spans at least one).
const STACK: usize = 3 * 72 + 4;
/// The stack of trees no deeper than (SMALL_STACK - WIDTH) / (WIDTH - 1) 4-wide levels (all but
/// degenerate ones): clearing the full-size stack for every ray costs more than a whole box test.
const SMALL_STACK: usize = 64;
/// The stack of trees of up to four 4-wide levels (a room, a few objects): the 64-entry
/// stack's clearing was 1.5 % of a photon path there.
const TINY_STACK: usize = 16;

/// One flattened node: the boxes of up to four children side by side, and what each child is.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct Node {
    /// `lo[axis][child]`, `hi[axis][child]`.
    lo: [[f32; WIDTH]; 3],
    hi: [[f32; WIDTH]; 3],
    /// Inner child: node index. Leaf child: first position in [`Bvh::order`].
    child: [u32; WIDTH],
    /// 0 for an inner child (or an empty one, whose box is empty), else the leaf's size.
    count: [u32; WIDTH],
}

/// A built hierarchy.
#[derive(Debug, Default)]
pub(crate) struct Bvh {
    nodes: HugeSlice<Node>,
    /// Primitive indices in leaf order.
    pub order: Vec<u32>,
    pub bounds: Option<Aabb>,
    /// 4-wide levels from the root to the deepest leaf (sizes the traversal stack).
    depth: usize,
}

/// A ray prepared for box tests in f32, with the f32 rounding of its origin and direction
/// covered by a per-axis margin so no box the exact ray crosses is missed.
pub(crate) struct BoxRay {
    /// Origin used for the near / far planes (shifted by the margin the conservative way).
    org_near: [f32; 3],
    org_far: [f32; 3],
    inv: [f32; 3],
    /// The direction is negative on that axis: the near plane is the max.
    neg: [bool; 3],
    t_min: f32,
}

/// 1 + 2 * gamma(3) in f32 (pbrt-v4): bounds the rounding of the slab distances.
const SLAB_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

pub(super) fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) > x {
        f.next_down()
    } else {
        f
    }
}

pub(super) fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        // The next float up: one more unit in the last place away from zero for a positive
        // `f` (and +0), one fewer towards zero for a negative one (`f` is finite here: an
        // infinite or NaN `f` never compares below `x`).
        if f.is_sign_positive() {
            f32::from_bits(f.to_bits() + 1)
        } else {
            f32::from_bits(f.to_bits() - 1)
        }
    } else {
        f
    }
}

impl BoxRay {
    /// `reach` bounds the distances the traversal can care about (the caller's `t_max`,
    /// clipped to the far side of the tree's bounds); it scales the direction's rounding.
    pub fn new(origin: DVec3, dir: DVec3, t_min: f64, reach: f64) -> BoxRay {
        let o32 = origin.as_vec3();
        let d32 = dir.as_vec3();
        let error = (origin - o32.as_dvec3()).abs() + (dir - d32.as_dvec3()).abs() * reach;
        // Doubled, and widened by 1e-6 before rounding to f32 (relative rounding 6e-8), so
        // the f32 margin still covers the exact one.
        let margin = ((error * 2.0 + DVec3::splat(1e-30)) * (1.0 + 1e-6)).as_vec3();
        // Near plane: the origin moved away from the box; far plane: towards it. The sign
        // bit, not `< 0`: a -0.0 component has an infinite reciprocal of the negative sign,
        // so its slabs must be taken far side first too.
        let toward = margin.copysign(d32);
        let (near, far) = (o32 + toward, o32 - toward);
        let inv = Vec3::ONE / d32;
        BoxRay {
            org_near: near.to_array(),
            org_far: far.to_array(),
            inv: inv.to_array(),
            neg: [
                d32.x.is_sign_negative(),
                d32.y.is_sign_negative(),
                d32.z.is_sign_negative(),
            ],
            t_min: f32_down(t_min),
        }
    }

    /// Entry distances of the children's boxes, or +inf for a miss.
    #[inline(always)]
    pub(super) fn test(&self, node: &Node, t_max: f32) -> [f32; WIDTH] {
        self.test_with(node, t_max, self.neg)
    }

    /// The signs of the direction, bit `a` set when it is negative along axis `a` (which
    /// [`BoxRay::test_in`] variant applies).
    #[inline(always)]
    pub(crate) fn octant(&self) -> usize {
        self.neg[0] as usize | (self.neg[1] as usize) << 1 | (self.neg[2] as usize) << 2
    }

    /// [`BoxRay::test`] for a ray whose direction is negative along x, y, z as `NX`, `NY`,
    /// `NZ` say: the near and far planes are known when compiled, which saves the per-axis
    /// selects of every box group (a tenth of a flat list's walk).
    #[inline(always)]
    pub(super) fn test_in<const NX: bool, const NY: bool, const NZ: bool>(
        &self,
        node: &Node,
        t_max: f32,
    ) -> [f32; WIDTH] {
        debug_assert_eq!(self.neg, [NX, NY, NZ]);
        self.test_with(node, t_max, [NX, NY, NZ])
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // `a` indexes the node's planes and the ray's too
    fn test_with(&self, node: &Node, t_max: f32, neg: [bool; 3]) -> [f32; WIDTH] {
        let mut t0 = [self.t_min; WIDTH];
        let mut t1 = [t_max; WIDTH];
        for a in 0..3 {
            // The sign is the same for every node of this ray: a predictable branch (or,
            // from `test_in`, a constant).
            let (near, far) = if neg[a] {
                (&node.hi[a], &node.lo[a])
            } else {
                (&node.lo[a], &node.hi[a])
            };
            for c in 0..WIDTH {
                let tn = (near[c] - self.org_near[a]) * self.inv[a];
                let tf = (far[c] - self.org_far[a]) * self.inv[a] * SLAB_SCALE;
                // A NaN (0 * inf for a ray in a slab plane) fails both comparisons and is
                // dropped, which keeps the test conservative; this compare-and-select form
                // is exactly SSE's maxps / minps, so the loop over children vectorises.
                t0[c] = if tn > t0[c] { tn } else { t0[c] };
                t1[c] = if tf < t1[c] { tf } else { t1[c] };
            }
        }
        let mut out = [f32::INFINITY; WIDTH];
        for c in 0..WIDTH {
            if t0[c] <= t1[c] {
                out[c] = t0[c];
            }
        }
        out
    }
}

/// A node in the build tree before flattening.
enum Build {
    Leaf { start: usize, count: usize },
    Inner(Box<[(Aabb, Build); 2]>),
}

/// Per-primitive data the builder reads.
struct Prims<'a> {
    boxes: &'a [Aabb],
    centers: Vec<DVec3>,
}

impl Bvh {
    /// Builds over the given primitive boxes (empty boxes are left out of the tree).
    pub fn build(boxes: &[Aabb]) -> Bvh {
        let mut order: Vec<u32> = (0..boxes.len() as u32)
            .filter(|&i| !boxes[i as usize].is_empty())
            .collect();
        if order.is_empty() {
            return Bvh::default();
        }
        let prims = Prims {
            boxes,
            centers: boxes.iter().map(|b| b.center()).collect(),
        };
        let bounds = order
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
        let root = build_range(&prims, &mut order, 0, 0);
        let mut nodes = Vec::new();
        let depth = match root {
            Build::Leaf { start, count } => {
                let mut n = empty_node();
                set_child(&mut n, 0, &bounds, start as u32, count as u32);
                nodes.push(n);
                1
            }
            Build::Inner(children) => flatten(&children, &mut nodes).1,
        };
        Bvh {
            nodes: HugeSlice::from_vec(nodes),
            order,
            bounds: Some(bounds),
            depth,
        }
    }

    /// Visits the leaves the ray's boxes reach, nearest first, while `t_max` (which `leaf`
    /// may shrink) allows. `leaf` gets a range of [`Bvh::order`] and returns true to stop.
    #[inline]
    pub fn traverse(
        &self,
        ray: &BoxRay,
        t_max: &mut f64,
        leaf: impl FnMut(std::ops::Range<usize>, &mut f64) -> bool,
    ) {
        if self.depth * (WIDTH - 1) + WIDTH <= TINY_STACK {
            self.traverse_with::<TINY_STACK>(ray, t_max, leaf)
        } else if self.depth * (WIDTH - 1) + WIDTH <= SMALL_STACK {
            self.traverse_with::<SMALL_STACK>(ray, t_max, leaf)
        } else {
            self.traverse_with::<STACK>(ray, t_max, leaf)
        }
    }

    /// [`Bvh::traverse`] with a stack of `N` entries (enough for the tree's depth).
    #[inline(always)]
    fn traverse_with<const N: usize>(
        &self,
        ray: &BoxRay,
        t_max: &mut f64,
        mut leaf: impl FnMut(std::ops::Range<usize>, &mut f64) -> bool,
    ) {
        let nodes = self.nodes.as_slice();
        if nodes.is_empty() {
            return;
        }
        // Entries: (child id, leaf count or 0, entry distance).
        let mut stack = [(0u32, 0u32, 0f32); N];
        let mut sp = 0usize;
        let mut node = 0usize;
        // `t_max` in f32, rounded up; only a leaf can change it.
        let mut t_max32 = f32_up(*t_max);
        loop {
            let n = &nodes[node];
            let t = ray.test(n, t_max32);
            // The hit children, sorted far to near, pushed so the nearest is popped next.
            let mut hit = [(0f32, 0usize); WIDTH];
            let mut k = 0;
            for (c, &tc) in t.iter().enumerate() {
                if tc < f32::INFINITY {
                    let mut j = k;
                    while j > 0 && hit[j - 1].0 < tc {
                        hit[j] = hit[j - 1];
                        j -= 1;
                    }
                    hit[j] = (tc, c);
                    k += 1;
                }
            }
            for &(tc, c) in &hit[..k] {
                if sp < N {
                    stack[sp] = (n.child[c], n.count[c], tc);
                    sp += 1;
                }
            }
            // Pop until the next inner node to descend into.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (id, count, tn) = stack[sp];
                if tn > t_max32 {
                    continue;
                }
                if count == 0 {
                    node = id as usize;
                    break;
                }
                let start = id as usize;
                if leaf(start..start + count as usize, t_max) {
                    return;
                }
                t_max32 = f32_up(*t_max);
            }
        }
    }

    /// Bytes held by the hierarchy itself.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.order.len() * 4
    }
}

pub(super) fn empty_node() -> Node {
    Node {
        lo: [[f32::INFINITY; WIDTH]; 3],
        hi: [[f32::NEG_INFINITY; WIDTH]; 3],
        child: [u32::MAX; WIDTH],
        count: [0; WIDTH],
    }
}

pub(super) fn set_child(n: &mut Node, c: usize, b: &Aabb, child: u32, count: u32) {
    for a in 0..3 {
        n.lo[a][c] = f32_down(b.min[a]);
        n.hi[a][c] = f32_up(b.max[a]);
    }
    n.child[c] = child;
    n.count[c] = count;
}

/// Appends the node for a binary node's `children` and, depth first, its descendants; returns
/// its index and its depth in 4-wide levels. Inner children are opened (largest first) until
/// the node has four children.
fn flatten(children: &[(Aabb, Build); 2], nodes: &mut Vec<Node>) -> (u32, usize) {
    let mut slots: Vec<&(Aabb, Build)> = children.iter().collect();
    while slots.len() < WIDTH {
        let open = slots
            .iter()
            .enumerate()
            .filter(|(_, (_, b))| matches!(b, Build::Inner(_)))
            .max_by(|a, b| a.1 .0.half_area().total_cmp(&b.1 .0.half_area()))
            .map(|(i, _)| i);
        let Some(i) = open else {
            break;
        };
        let Build::Inner(grand) = &slots[i].1 else {
            break;
        };
        slots.swap_remove(i);
        slots.extend(grand.iter());
    }
    let index = nodes.len();
    nodes.push(empty_node());
    let mut depth = 1;
    for (c, (b, child)) in slots.into_iter().enumerate() {
        let (id, count) = match child {
            Build::Leaf { start, count } => (*start as u32, *count as u32),
            Build::Inner(grand) => {
                let (id, d) = flatten(grand, nodes);
                depth = depth.max(d + 1);
                (id, 0)
            }
        };
        set_child(&mut nodes[index], c, b, id, count);
    }
    (index as u32, depth)
}

/// Builds the subtree over `order` (whose first element sits at `offset` of the whole order).
fn build_range(prims: &Prims, order: &mut [u32], offset: usize, depth: usize) -> Build {
    let n = order.len();
    if n <= 1 {
        return Build::Leaf {
            start: offset,
            count: n,
        };
    }
    let mut cb = Aabb::EMPTY;
    for &i in order.iter() {
        cb = cb.grow(prims.centers[i as usize]);
    }
    let ext = cb.diagonal();
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = if ext[axis] <= 0.0 {
        // All centres coincide: only a leaf, or an arbitrary halving, is possible.
        if n <= MAX_LEAF {
            return Build::Leaf {
                start: offset,
                count: n,
            };
        }
        n / 2
    } else if depth >= SAH_MAX_DEPTH {
        let k = n / 2;
        order.select_nth_unstable_by(k, |&a, &b| {
            prims.centers[a as usize][axis].total_cmp(&prims.centers[b as usize][axis])
        });
        k
    } else {
        match sah_split(prims, order, &cb, axis) {
            Some(k) => k,
            None => {
                return Build::Leaf {
                    start: offset,
                    count: n,
                }
            }
        }
    };
    let (left, right) = order.split_at_mut(mid);
    let bound = |part: &[u32]| {
        part.iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(prims.boxes[i as usize]))
    };
    let (l, r) = if n >= PARALLEL_MIN {
        rayon::join(
            || {
                let b = bound(left);
                (b, build_range(prims, left, offset, depth + 1))
            },
            || {
                let b = bound(right);
                (b, build_range(prims, right, offset + mid, depth + 1))
            },
        )
    } else {
        let lb = bound(left);
        let rb = bound(right);
        (
            (lb, build_range(prims, left, offset, depth + 1)),
            (rb, build_range(prims, right, offset + mid, depth + 1)),
        )
    };
    Build::Inner(Box::new([l, r]))
}

/// Chooses the binned-SAH split over all three axes (binned together in one pass) and
/// partitions `order` by it; `None` means a leaf is cheaper. `axis`, the longest, is where a
/// median split goes when no SAH split helps. Returns the size of the left part.
fn sah_split(prims: &Prims, order: &mut [u32], cb: &Aabb, axis: usize) -> Option<usize> {
    let n = order.len();
    let lo = cb.min;
    let ext = cb.diagonal();
    let scale = [0, 1, 2].map(|a| {
        if ext[a] > 0.0 {
            BINS as f64 / ext[a]
        } else {
            0.0
        }
    });
    let bin_of = |i: u32, a: usize| -> usize {
        let b = ((prims.centers[i as usize][a] - lo[a]) * scale[a]) as usize;
        b.min(BINS - 1)
    };
    let mut counts = [[0usize; BINS]; 3];
    let mut boxes = [[Aabb::EMPTY; BINS]; 3];
    let mut node_box = Aabb::EMPTY;
    for &i in order.iter() {
        let pb = prims.boxes[i as usize];
        for a in 0..3 {
            let b = bin_of(i, a);
            counts[a][b] += 1;
            boxes[a][b] = boxes[a][b].union(pb);
        }
        node_box = node_box.union(pb);
    }
    // Per axis: sweep from the right for the cost of every right part, then from the left.
    let mut best = (f64::INFINITY, 0usize, axis);
    for a in 0..3 {
        if scale[a] == 0.0 {
            continue;
        }
        let mut right_area = [0.0f64; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        for b in (1..BINS).rev() {
            acc = acc.union(boxes[a][b]);
            cnt += counts[a][b];
            right_area[b] = acc.half_area();
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        for b in 1..BINS {
            acc = acc.union(boxes[a][b - 1]);
            cnt += counts[a][b - 1];
            if cnt == 0 || right_count[b] == 0 {
                continue;
            }
            let cost = acc.half_area() * cnt as f64 + right_area[b] * right_count[b] as f64;
            if cost < best.0 {
                best = (cost, b, a);
            }
        }
    }
    let area = node_box.half_area();
    let split_cost = if area > 0.0 {
        TRAVERSAL_COST + best.0 / area
    } else {
        f64::INFINITY
    };
    if best.1 == 0 || (split_cost >= n as f64 && n <= MAX_LEAF) {
        if n <= MAX_LEAF {
            return None;
        }
        // No useful SAH split but too many for a leaf: split at the median.
        let k = n / 2;
        order.select_nth_unstable_by(k, |&a, &b| {
            prims.centers[a as usize][axis].total_cmp(&prims.centers[b as usize][axis])
        });
        return Some(k);
    }
    let (split, a) = (best.1, best.2);
    // In-place partition: bins below `split` go left.
    let mut l = 0;
    for k in 0..n {
        if bin_of(order[k], a) < split {
            order.swap(l, k);
            l += 1;
        }
    }
    Some(l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_boxes(n: usize, seed: u64) -> Vec<Aabb> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let c = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
                let h = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 0.3;
                Aabb {
                    min: c - h,
                    max: c + h,
                }
            })
            .collect()
    }

    fn slab_hit(b: &Aabb, o: DVec3, d: DVec3) -> bool {
        super::super::aabb::slab_entry(b, o, d).is_some()
    }

    #[test]
    fn every_primitive_appears_once_and_traversal_finds_every_box_hit() {
        let boxes = random_boxes(5000, 7);
        let bvh = Bvh::build(&boxes);
        let mut seen = bvh.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..5000).collect::<Vec<u32>>());
        let mut rng = rand_pcg::Pcg64::seed_from_u64(8);
        for _ in 0..200 {
            let o = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 12.0 - 1.0;
            let d = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - 1.0;
            let d = d.normalize();
            let ray = BoxRay::new(o, d, 0.0, 100.0);
            let mut visited = vec![false; boxes.len()];
            let mut t_max = f64::INFINITY;
            bvh.traverse(&ray, &mut t_max, |range, _| {
                for k in range {
                    visited[bvh.order[k] as usize] = true;
                }
                false
            });
            for (i, b) in boxes.iter().enumerate() {
                if slab_hit(b, o, d) {
                    assert!(visited[i], "box {i} crossed by the ray but not visited");
                }
            }
        }
    }

    #[test]
    fn coincident_centres_still_build_bounded_leaves() {
        let b = Aabb {
            min: DVec3::ZERO,
            max: DVec3::ONE,
        };
        let bvh = Bvh::build(&vec![b; 100]);
        assert_eq!(bvh.order.len(), 100);
        let mut sizes = Vec::new();
        let ray = BoxRay::new(DVec3::splat(-1.0), DVec3::ONE.normalize(), 0.0, 10.0);
        let mut t = f64::INFINITY;
        bvh.traverse(&ray, &mut t, |r, _| {
            sizes.push(r.len());
            false
        });
        assert_eq!(sizes.iter().sum::<usize>(), 100);
        assert!(sizes.iter().all(|&s| s <= MAX_LEAF));
    }
}
