//! A set of records with a spatial index: an octree over the scene cube in which each
//! record sits at the deepest node that is still at least as large as its reach
//! (RADIANCE's ambient tree: the reach is `-aa` times the larger radius). Each node also
//! keeps the box in which its subtree's records can be valid and which of its children
//! hold any, and lists its records with what rejects most of them (level, position,
//! reach), so a lookup enters only the nodes that may serve its point and reads a whole
//! record only when it may.

use super::record::{Query, Record};
use crate::material::Rgb;
use glam::DVec3;

/// Deepest octree level (a guard against degenerate radii).
const MAX_DEPTH: usize = 24;

/// Records and their octree.
#[derive(Clone, Debug)]
pub struct Store {
    records: Vec<Record>,
    nodes: Vec<Node>,
    origin: DVec3,
    size: f64,
    accuracy: f64,
    /// Sum of log(brightness) over the records with a positive value, and their count:
    /// the `-aw` running average.
    log_sum: f64,
    log_count: u64,
}

#[derive(Clone, Debug)]
struct Node {
    /// Index of the first of 8 consecutive children.
    kids: Option<u32>,
    /// Bit `i`: child `i` has records in its subtree (most of the eight made for one
    /// deep record stay empty, and a lookup does not even look at those).
    live_kids: u8,
    /// The box of every point at which a record of this node or below it can be valid
    /// (each record's position grown by its reach, a little more for rounding): a lookup
    /// outside it skips the whole subtree. Tighter than the node's own box grown by its
    /// size, and empty (min > max) for the children made for a sibling's record.
    valid_min: DVec3,
    valid_max: DVec3,
    items: Vec<Item>,
}

/// A record as its node lists it: what rejects most records a lookup meets, kept beside
/// the node so that a lookup reads the whole record only for those that pass.
#[derive(Clone, Copy, Debug)]
struct Item {
    id: u32,
    level: i32,
    position: DVec3,
    /// Square of the distance beyond which the record is never valid (its pre-test).
    far2: f64,
}

impl Default for Node {
    fn default() -> Self {
        Node {
            kids: None,
            live_kids: 0,
            valid_min: DVec3::splat(f64::INFINITY),
            valid_max: DVec3::splat(f64::NEG_INFINITY),
            items: Vec::new(),
        }
    }
}

impl Node {
    fn may_serve(&self, p: DVec3) -> bool {
        p.cmpge(self.valid_min).all() && p.cmple(self.valid_max).all()
    }
}

/// A weighted sum of extrapolated record values.
#[derive(Clone, Copy, Debug)]
pub struct Sum {
    pub value: Rgb,
    pub weight: f64,
}

impl Default for Sum {
    fn default() -> Self {
        Sum {
            value: Rgb::BLACK,
            weight: 0.0,
        }
    }
}

impl Store {
    /// An empty store over the cube at `origin` with edge `size`, for lookups at
    /// `accuracy` (which sets each record's reach).
    pub fn new(origin: DVec3, size: f64, accuracy: f64) -> Store {
        Store {
            records: Vec::new(),
            nodes: vec![Node::default()],
            origin,
            size: if size > 0.0 && size.is_finite() {
                size
            } else {
                1.0
            },
            accuracy,
            log_sum: 0.0,
            log_count: 0,
        }
    }

    /// An empty store with the same cube and accuracy.
    pub fn empty_like(&self) -> Store {
        Store::new(self.origin, self.size, self.accuracy)
    }

    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn records(&self) -> &[Record] {
        &self.records
    }

    /// (sum of log brightness, count) of the positive records, for `-aw`.
    pub fn log_average(&self) -> (f64, u64) {
        (self.log_sum, self.log_count)
    }

    pub fn insert(&mut self, record: Record) {
        let reach = record.reach(self.accuracy);
        let id = self.records.len() as u32;
        let b = record.value.bright();
        if b > crate::material::FTINY {
            self.log_sum += b.ln();
            self.log_count += 1;
        }
        let pos = record.position;
        // Where the record can be valid: within its reach (see `Record::weight_at`'s
        // pre-test), with the pre-test's slack and then some.
        let far = reach * (1.0 + 1e-5);
        let (lo, hi) = (pos - DVec3::splat(far), pos + DVec3::splat(far));
        let item = Item {
            id,
            level: record.level,
            position: pos,
            far2: far * far,
        };
        self.records.push(record);
        let (mut node, mut c0, mut s) = (0usize, self.origin, self.size);
        for _ in 0..MAX_DEPTH {
            let n = &mut self.nodes[node];
            n.valid_min = n.valid_min.min(lo);
            n.valid_max = n.valid_max.max(hi);
            let half = s * 0.5;
            if half < reach {
                break;
            }
            let kids = match self.nodes[node].kids {
                Some(k) => k as usize,
                None => {
                    let k = self.nodes.len();
                    self.nodes.resize_with(k + 8, Node::default);
                    self.nodes[node].kids = Some(k as u32);
                    k
                }
            };
            let mut branch = 0;
            for axis in 0..3 {
                if pos[axis] > c0[axis] + half {
                    c0[axis] += half;
                    branch |= 1 << axis;
                }
            }
            self.nodes[node].live_kids |= 1 << branch;
            node = kids + branch;
            s = half;
        }
        // Appended, never moved: the terms of older records keep their order in `sum`,
        // which speculative waves rely on (see `wave`).
        let n = &mut self.nodes[node];
        n.valid_min = n.valid_min.min(lo);
        n.valid_max = n.valid_max.max(hi);
        n.items.push(item);
    }

    /// The weighted sum of the records valid at `q` (with or without their gradients).
    /// Only records whose `weight_at(q)` is `Some` add a term (`wave` validates
    /// speculative units by that test), and of those, one that may leak to `q`
    /// ([`Record::may_leak_to`]) only when `blocked(target)` is false: whether something
    /// opaque stands on the way from the lookup point to that point.
    pub fn sum(&self, q: &Query, with_gradients: bool, blocked: &dyn Fn(DVec3) -> bool) -> Sum {
        // The bounds and items' reach are the store's accuracy's.
        debug_assert!(q.accuracy() <= self.accuracy, "a lookup at a looser -aa");
        let mut sum = Sum::default();
        if self.nodes[0].may_serve(q.position) {
            self.visit(0, q, with_gradients, blocked, &mut sum);
        }
        sum
    }

    /// Adds the terms of `node`'s records (the node may serve the point) and then of its
    /// children's, in child order; a subtree that cannot serve the point is skipped: it
    /// would add no term.
    fn visit(
        &self,
        node: usize,
        q: &Query,
        grad: bool,
        blocked: &dyn Fn(DVec3) -> bool,
        sum: &mut Sum,
    ) {
        let n = &self.nodes[node];
        for item in &n.items {
            if item.level > q.level || item.far2 < (q.position - item.position).length_squared() {
                continue;
            }
            let r = &self.records[item.id as usize];
            let Some(w) = r.weight_at(q) else {
                continue;
            };
            if r.may_leak_to(q) && blocked(r.leak_target(q.position)) {
                continue;
            }
            if let Some(v) = r.extrapolate(q.position, q.normal, grad) {
                sum.value += v * w;
                sum.weight += w;
            }
        }
        if let Some(kids) = n.kids {
            let mut live = n.live_kids;
            while live != 0 {
                let i = live.trailing_zeros() as usize;
                live &= live - 1;
                let kid = kids as usize + i;
                if self.nodes[kid].may_serve(q.position) {
                    self.visit(kid, q, grad, blocked, sum);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn rec(p: DVec3, radius: f64) -> Record {
        Record {
            position: p,
            normal: DVec3::Z,
            value: Rgb::gray(1.0),
            radii: [radius, radius * 1.5],
            u: DVec3::X,
            pos_gradient: DVec3::ZERO,
            dir_gradient: DVec3::ZERO,
            level: 0,
            weight: 1.0,
            occluded: 0,
        }
    }

    #[test]
    fn the_octree_finds_what_a_linear_scan_finds() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let mut store = Store::new(DVec3::ZERO, 10.0, 0.2);
        for _ in 0..500 {
            let p = DVec3::new(rng.gen::<f64>() * 10.0, rng.gen::<f64>() * 10.0, 1.0);
            store.insert(rec(p, 0.05 + rng.gen::<f64>() * 3.0));
        }
        for _ in 0..200 {
            let q = Query::new(
                DVec3::new(rng.gen::<f64>() * 10.0, rng.gen::<f64>() * 10.0, 1.0),
                DVec3::Z,
                0,
                1.0,
                0.2,
                0.01,
            );
            let tree = store.sum(&q, true, &|_| false);
            let (mut v, mut w) = (0.0, 0.0);
            for r in store.records() {
                if let Some(x) = r.weight_at(&q) {
                    w += x;
                    v += x * r.value.avg();
                }
            }
            assert!((tree.weight - w).abs() <= 1e-9 * w.max(1.0));
            assert!((tree.value.avg() - v).abs() <= 1e-9 * v.max(1.0));
        }
    }
}
