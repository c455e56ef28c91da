//! The index of a level with only a few surfaces (a room, a Cornell box): their boxes as one
//! flat list, tested four at a time, with no tree to walk.
//!
//! In a closed room every wall's box spans the room, so a BVH culls nothing: a ray paid for
//! its root, inner nodes and stack, and then tested nearly every wall. A polygon's own box is
//! the sharpest cull there is for the axis-aligned walls of such scenes, so here each surface
//! keeps its own box, and the surfaces whose boxes the ray crosses are tested nearest first.

use super::aabb::Aabb;
use super::bvh::{empty_node, f32_up, set_child, BoxRay, Node, WIDTH};

/// Most surfaces a level indexes with a flat list (four 4-wide box groups).
pub(crate) const FLAT_MAX: usize = 16;

/// What a [`FlatBoxes`] walk calls for each surface whose box the ray crosses: a trait
/// rather than a closure, so the call is inlined into each octant's walk.
pub(crate) trait SurfaceVisitor {
    /// Tests surface `k` below `t_max` (which it may shrink); true stops the walk.
    fn visit(&mut self, k: usize, t_max: &mut f64) -> bool;
}

/// The boxes of up to [`FLAT_MAX`] surfaces, in groups of [`WIDTH`].
#[derive(Debug)]
pub(crate) struct FlatBoxes {
    groups: Vec<Node>,
}

impl FlatBoxes {
    /// Over `boxes` (none empty, at most [`FLAT_MAX`]); surface `k` is `boxes[k]`.
    pub fn build(boxes: &[Aabb]) -> FlatBoxes {
        debug_assert!(boxes.len() <= FLAT_MAX);
        let groups = boxes
            .chunks(WIDTH)
            .enumerate()
            .map(|(g, chunk)| {
                let mut n = empty_node();
                for (c, b) in chunk.iter().enumerate() {
                    set_child(&mut n, c, b, (g * WIDTH + c) as u32, 1);
                }
                n
            })
            .collect();
        FlatBoxes { groups }
    }

    pub fn memory_bytes(&self) -> usize {
        self.groups.len() * std::mem::size_of::<Node>()
    }

    /// Calls `surface` for every surface whose box the ray enters before `t_max` (which
    /// `surface` may shrink), nearest entry first; `surface` returns true to stop.
    #[cfg(test)]
    pub fn traverse(
        &self,
        ray: &BoxRay,
        t_max: &mut f64,
        surface: impl FnMut(usize, &mut f64) -> bool,
    ) {
        struct Calls<F>(F);
        impl<F: FnMut(usize, &mut f64) -> bool> SurfaceVisitor for Calls<F> {
            fn visit(&mut self, k: usize, t_max: &mut f64) -> bool {
                (self.0)(k, t_max)
            }
        }
        let mut v = Calls(surface);
        match ray.octant() {
            0 => self.traverse_in::<false, false, false>(ray, t_max, &mut v),
            1 => self.traverse_in::<true, false, false>(ray, t_max, &mut v),
            2 => self.traverse_in::<false, true, false>(ray, t_max, &mut v),
            3 => self.traverse_in::<true, true, false>(ray, t_max, &mut v),
            4 => self.traverse_in::<false, false, true>(ray, t_max, &mut v),
            5 => self.traverse_in::<true, false, true>(ray, t_max, &mut v),
            6 => self.traverse_in::<false, true, true>(ray, t_max, &mut v),
            _ => self.traverse_in::<true, true, true>(ray, t_max, &mut v),
        }
    }

    /// [`FlatBoxes::traverse`] for a ray of the octant `NX`, `NY`, `NZ` (negative along
    /// that axis; see [`BoxRay::test_in`]): callers dispatch on [`BoxRay::octant`] once,
    /// so the box tests' planes are constants.
    #[inline(always)]
    pub(crate) fn traverse_in<const NX: bool, const NY: bool, const NZ: bool>(
        &self,
        ray: &BoxRay,
        t_max: &mut f64,
        surface: &mut impl SurfaceVisitor,
    ) {
        let mut t_max32 = f32_up(*t_max);
        // The boxes crossed, nearest entry first, as sort keys: the entry distance's order
        // bits above the surface number, so one integer compare sorts by distance and then
        // by surface (as a stable sort of the distances would), and the array to clear is
        // a quarter of the (distance, surface) pairs' stores.
        let mut crossed = [0u64; FLAT_MAX];
        let mut n = 0;
        for (g, group) in self.groups.iter().enumerate() {
            let t = ray.test_in::<NX, NY, NZ>(group, t_max32);
            for (c, &tc) in t.iter().enumerate() {
                if tc < f32::INFINITY {
                    let key = (u64::from(order_bits(tc)) << 8) | (g * WIDTH + c) as u64;
                    let mut j = n;
                    while j > 0 && crossed[j - 1] > key {
                        crossed[j] = crossed[j - 1];
                        j -= 1;
                    }
                    crossed[j] = key;
                    n += 1;
                }
            }
        }
        for &key in &crossed[..n] {
            // Sorted: every box after this one is entered even later.
            if from_order_bits((key >> 8) as u32) > t_max32 {
                return;
            }
            if surface.visit((key & 0xff) as usize, t_max) {
                return;
            }
            t_max32 = f32_up(*t_max);
        }
    }
}

impl FlatBoxes {
    /// [`FlatBoxes::traverse_in`] for an any-hit query, whose `surface` returns true at
    /// the first hit: the crossed boxes are visited in surface order as they are found,
    /// since which hit comes first does not change the answer, and nothing is sorted.
    #[inline(always)]
    pub(crate) fn traverse_any_in<const NX: bool, const NY: bool, const NZ: bool>(
        &self,
        ray: &BoxRay,
        t_max: &mut f64,
        surface: &mut impl SurfaceVisitor,
    ) {
        // Until a hit (which ends the walk) `t_max` keeps its value, and so its f32 bound.
        let t_max32 = f32_up(*t_max);
        for (g, group) in self.groups.iter().enumerate() {
            let t = ray.test_in::<NX, NY, NZ>(group, t_max32);
            for (c, &tc) in t.iter().enumerate() {
                if tc < f32::INFINITY && surface.visit(g * WIDTH + c, t_max) {
                    return;
                }
            }
        }
    }
}

/// The bits of `x` as an unsigned integer that orders as the floats do (negative ones
/// below positive ones), for the sort keys of [`FlatBoxes::traverse`].
#[inline(always)]
fn order_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 1 << 31
    }
}

/// The float [`order_bits`] made `bits` from.
#[inline(always)]
fn from_order_bits(bits: u32) -> f32 {
    f32::from_bits(if bits >> 31 == 1 {
        bits & !(1 << 31)
    } else {
        !bits
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use rand::{Rng, SeedableRng};

    #[test]
    fn visits_every_crossed_box_once_nearest_first() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for n in 1..=FLAT_MAX {
            let boxes: Vec<Aabb> = (0..n)
                .map(|_| {
                    let c = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 4.0;
                    let h = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 0.8;
                    Aabb {
                        min: c - h,
                        max: c + h,
                    }
                })
                .collect();
            let flat = FlatBoxes::build(&boxes);
            for _ in 0..50 {
                let o = DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 5.0 - 0.5;
                let d = (DVec3::new(rng.gen(), rng.gen(), rng.gen()) * 2.0 - 1.0).normalize();
                let ray = BoxRay::new(o, d, 0.0, 100.0);
                let mut seen = Vec::new();
                let mut t_max = f64::INFINITY;
                flat.traverse(&ray, &mut t_max, |k, _| {
                    seen.push(k);
                    false
                });
                let mut unique = seen.clone();
                unique.sort_unstable();
                unique.dedup();
                assert_eq!(unique.len(), seen.len(), "a box visited twice");
                for (k, b) in boxes.iter().enumerate() {
                    if slab_entry(b, o, d).is_some() {
                        assert!(seen.contains(&k), "box {k} crossed but not visited");
                    }
                }
                // Nearest first: entry distances never decrease (within f32 rounding).
                let entries: Vec<f64> = seen
                    .iter()
                    .map(|&k| slab_entry(&boxes[k], o, d).unwrap_or(0.0))
                    .collect();
                for w in entries.windows(2) {
                    assert!(w[0] <= w[1] + 1e-5 * (1.0 + w[1].abs()), "{entries:?}");
                }
            }
        }
    }

    #[test]
    fn a_shrinking_t_max_skips_farther_boxes_and_true_stops() {
        // Three unit boxes along +x at 2, 4 and 6.
        let boxes: Vec<Aabb> = [2.0, 4.0, 6.0]
            .iter()
            .map(|&x| Aabb {
                min: DVec3::new(x, -0.5, -0.5),
                max: DVec3::new(x + 1.0, 0.5, 0.5),
            })
            .collect();
        let flat = FlatBoxes::build(&boxes);
        let ray = BoxRay::new(DVec3::ZERO, DVec3::X, 0.0, 100.0);
        let mut seen = Vec::new();
        let mut t_max = f64::INFINITY;
        flat.traverse(&ray, &mut t_max, |k, t| {
            seen.push(k);
            if k == 1 {
                *t = 4.5;
            }
            false
        });
        assert_eq!(seen, vec![0, 1]);
        let mut seen = Vec::new();
        let mut t_max = f64::INFINITY;
        flat.traverse(&ray, &mut t_max, |k, _| {
            seen.push(k);
            true
        });
        assert_eq!(seen, vec![0]);
    }

    #[test]
    fn order_bits_sort_as_the_floats_and_invert() {
        let xs = [
            f32::NEG_INFINITY,
            -3.5,
            -f32::MIN_POSITIVE,
            -0.0,
            0.0,
            1e-30,
            1.0,
            2.5e7,
            f32::MAX,
            f32::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(order_bits(w[0]) <= order_bits(w[1]), "{w:?}");
        }
        for &x in &xs {
            assert_eq!(from_order_bits(order_bits(x)).to_bits(), x.to_bits());
        }
    }

    use super::super::aabb::slab_entry;
}
