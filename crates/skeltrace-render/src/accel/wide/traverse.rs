//! Single-ray traversal of the eight-wide BVH: an explicit stack, the eight child boxes of a
//! node tested at once, children visited nearest first (closest hit) and boxes culled
//! against the shrinking `t_max`.

use super::lanes::{Isa, Lanes, Mask, Portable, Row, LANES};
use super::pack::PackRay;
use super::{ChildRef, WideBvh};
use crate::accel::triangle::gamma;
use crate::math::{Ray, Vec2, Vec3};
use skeltrace_memory::prefetch_lines;

/// `1 + 2γ(3)`: the far slab distances grown by the rounding error of `(b − o) · (1/d)`, so
/// that no box the exact ray touches is missed (Ize 2013, "Robust BVH Ray Traversal").
const ROBUST_FAR: f32 = 1.0 + 2.0 * gamma(3.0);

/// An interior node: the boxes of up to eight children, structure of arrays (`bounds[a]` is
/// the lower bound of axis `a` of each child, `bounds[3 + a]` the upper one; empty slots
/// hold the empty box `+∞..−∞`), and the children.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node {
    pub bounds: [Row; 6],
    pub children: [ChildRef; LANES],
}

/// A ray prepared for box tests with the lanes of `I`: origin and inverse direction in
/// every lane, and which bound of each axis it meets first.
pub(crate) struct BoxRay<I: Isa> {
    isa: I,
    o: [I::F8; 3],
    inv_d: [I::F8; 3],
    /// Index into [`Node::bounds`] of the near plane of each axis.
    near: [usize; 3],
    /// The far planes' indices.
    far: [usize; 3],
}

impl<I: Isa> BoxRay<I> {
    /// Prepares `ray`. A zero direction component gives an infinite inverse; the slab test
    /// then ignores the NaN of `0 · ∞` (origin on the plane), which keeps the box.
    #[inline(always)]
    pub fn new(isa: I, ray: &Ray) -> Self {
        Self::from_inverse(isa, ray, ray.d.recip())
    }

    /// [`BoxRay::new`] given the inverse direction `inv` (`1 / ray.d`, computed apart, for a
    /// packet's rays together).
    #[inline(always)]
    pub fn from_inverse(isa: I, ray: &Ray, inv: Vec3) -> Self {
        // Bit `a` set: the ray runs toward −a, so it meets the upper plane of axis `a` first.
        let negative = |a: usize| ((inv.is_negative_bitmask() >> a) & 1) as usize;
        let near = |a: usize| a + 3 * negative(a);
        let far = |a: usize| a + 3 * (1 - negative(a));
        Self {
            isa,
            o: [isa.splat(ray.o.x), isa.splat(ray.o.y), isa.splat(ray.o.z)],
            inv_d: [isa.splat(inv.x), isa.splat(inv.y), isa.splat(inv.z)],
            near: [near(0), near(1), near(2)],
            far: [far(0), far(1), far(2)],
        }
    }

    /// The bits of everything the ray holds, for tests that compare preparations.
    #[cfg(test)]
    pub fn fingerprint(&self) -> Vec<u32> {
        let lanes = self.o.iter().chain(&self.inv_d).flat_map(|v| v.to_array());
        let planes = self.near.iter().chain(&self.far).map(|&i| i as u32);
        lanes.map(f32::to_bits).chain(planes).collect()
    }

    /// The children of `node` whose box the ray meets with `t` in `[0, t_max]`, and each
    /// child's entry distance.
    #[inline(always)]
    pub fn intersect(&self, node: &Node, t_max: f32) -> (I::M8, I::F8) {
        let isa = self.isa;
        let mut t_near = isa.splat(0.0);
        let mut t_far = isa.splat(t_max);
        for a in 0..3 {
            let near = isa.load(&node.bounds[self.near[a]]);
            let far = isa.load(&node.bounds[self.far[a]]);
            let tn = (near - self.o[a]) * self.inv_d[a];
            let tf = (far - self.o[a]) * self.inv_d[a];
            // NaN (0 · ∞) gives the running value: the plane does not constrain the ray.
            t_near = tn.max_or(t_near);
            t_far = tf.min_or(t_far);
        }
        (t_near.le(t_far * isa.splat(ROBUST_FAR)), t_near)
    }
}

/// A ray prepared for traversal with the lanes of `I`: its box-test and triangle-test
/// forms.
pub(crate) struct PreparedRay<I: Isa> {
    pub boxes: BoxRay<I>,
    pub tri: PackRay<I>,
}

impl<I: Isa> PreparedRay<I> {
    /// Prepares `ray` alone ([`PacketSetup`](super::packet::PacketSetup) prepares a packet's
    /// rays together, with the same bits).
    #[inline(always)]
    pub fn new(isa: I, ray: &Ray) -> Self {
        Self {
            boxes: BoxRay::new(isa, ray),
            tri: PackRay::new(isa, ray),
        }
    }
}

/// The traversal stack: entries pack a child's entry distance (its bits, in the high half:
/// distances are never negative, so they order like the floats) and its reference, so that
/// sorting by distance sorts the integers. A fixed array (borrowed, so that it is built in
/// place), spilling to the heap only for trees deeper than any real scene's.
struct Stack<'a> {
    items: &'a mut [u64; STACK_SIZE],
    len: usize,
    spill: Vec<u64>,
}

/// Entries held without spilling.
const STACK_SIZE: usize = 32;

impl<'a> Stack<'a> {
    #[inline(always)]
    fn new(items: &'a mut [u64; STACK_SIZE]) -> Self {
        Self {
            items,
            len: 0,
            spill: Vec::new(),
        }
    }

    #[inline(always)]
    fn push(&mut self, entry: u64) {
        match self.items.get_mut(self.len) {
            Some(slot) => {
                *slot = entry;
                self.len += 1;
            }
            None => self.spill.push(entry),
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u64> {
        if !self.spill.is_empty() {
            return self.spill.pop();
        }
        self.len = self.len.checked_sub(1)?;
        Some(self.items[self.len])
    }
}

/// A stack entry for `child` entered at distance `t`.
#[inline(always)]
fn entry(t: f32, child: ChildRef) -> u64 {
    (u64::from(t.to_bits()) << 32) | u64::from(child.0)
}

/// Insertion sort, largest first: at most eight entries, mostly two or three.
#[inline(always)]
fn sort_descending(entries: &mut [u64]) {
    for i in 1..entries.len() {
        let e = entries[i];
        let mut j = i;
        while j > 0 && entries[j - 1] < e {
            entries[j] = entries[j - 1];
            j -= 1;
        }
        entries[j] = e;
    }
}

/// Traversal work over a batch of rays, for comparing builds (the trace_speed example's
/// `--stats`).
#[derive(Clone, Copy, Debug, Default)]
pub struct TraversalStats {
    /// Rays traced.
    pub rays: u64,
    /// Wide nodes visited (eight box tests each).
    pub nodes: u64,
    /// Child boxes the rays met.
    pub boxes_hit: u64,
    /// Triangle packs tested.
    pub packs: u64,
    /// [`WideBvh::sah_cost`] of the tree.
    pub sah_cost: f64,
}

/// The closest triangle hit: its index (pack · 8 + lane) in [`WideBvh::ids`]' order, `t`
/// and barycentrics.
pub(crate) struct TriangleHit {
    pub index: usize,
    pub t: f32,
    pub b: Vec2,
}

impl WideBvh {
    /// Prefetches what visiting `child` reads first: its node, or its leaf's first pack.
    /// The boxes a ray meets in a node are all visited unless culled, and most of the time
    /// goes to waiting for memory on big meshes.
    #[inline(always)]
    fn prefetch(&self, child: ChildRef) {
        match child.leaf_lanes() {
            Some((first, _)) => prefetch_lines(&self.packs[first / LANES]),
            None => prefetch_lines(&self.nodes[child.0 as usize]),
        }
    }

    /// Walks the nodes whose boxes `ray` meets before the current `t_max`, calling
    /// `leaf(pack, lanes, t_max)` on each pack of each leaf it reaches, which may shrink `t_max` and
    /// returns whether to stop, and `visit(hit)` on each node with the children whose boxes
    /// the ray meets (for [`WideBvh::stats`]; the queries pass a no-op, which compiles away).
    /// With `NEAREST_FIRST`, the children of a node are visited in order of entry distance
    /// and popped entries beyond `t_max` skipped.
    #[inline(always)]
    fn traverse<I: Isa, const NEAREST_FIRST: bool>(
        &self,
        ray: &Ray,
        boxes: &BoxRay<I>,
        mut leaf: impl FnMut(usize, I::M8, &mut f32) -> bool,
        mut visit: impl FnMut(I::M8),
    ) {
        let Some(root) = self.root else { return };
        let mut t_max = ray.t_max;
        let mut items = [0; STACK_SIZE];
        let mut stack = Stack::new(&mut items);
        let mut current = root;
        loop {
            if let Some((first, count)) = current.leaf_lanes() {
                let end = first + count;
                for p in first / LANES..end.div_ceil(LANES) {
                    let base = p * LANES;
                    let lanes = boxes
                        .isa
                        .range(first.saturating_sub(base), (end - base).min(LANES));
                    if leaf(p, lanes, &mut t_max) {
                        return;
                    }
                }
            } else {
                let node = &self.nodes[current.0 as usize];
                let (hit, t_near) = boxes.intersect(node, t_max);
                visit(hit);
                let t_near = t_near.to_array();
                let mut entries = [0u64; LANES];
                let mut k = 0;
                for i in hit.lanes() {
                    self.prefetch(node.children[i]);
                    entries[k] = entry(t_near[i], node.children[i]);
                    k += 1;
                }
                if k > 0 {
                    if NEAREST_FIRST {
                        sort_descending(&mut entries[..k]);
                    }
                    for &e in &entries[..k - 1] {
                        stack.push(e);
                    }
                    current = ChildRef(entries[k - 1] as u32);
                    continue;
                }
            }
            current = loop {
                let Some(e) = stack.pop() else { return };
                if !NEAREST_FIRST || f32::from_bits((e >> 32) as u32) <= t_max {
                    break ChildRef(e as u32);
                }
            };
        }
    }

    /// The closest triangle hit with `t` in `(0, ray.t_max)`; `prepared` is `ray`'s.
    #[inline(always)]
    pub fn closest_hit<I: Isa>(&self, ray: &Ray, prepared: &PreparedRay<I>) -> Option<TriangleHit> {
        self.closest_hit_visiting(ray, prepared, |_| {}, |_| {})
    }

    /// [`WideBvh::closest_hit`], calling `visit` on each node visited (see
    /// [`WideBvh::traverse`]) and `test(pack)` on each pack tested.
    #[inline(always)]
    fn closest_hit_visiting<I: Isa>(
        &self,
        ray: &Ray,
        prepared: &PreparedRay<I>,
        visit: impl FnMut(I::M8),
        mut test: impl FnMut(usize),
    ) -> Option<TriangleHit> {
        let tri = &prepared.tri;
        let mut best = None;
        // Always inlined: out of line, the closure would lose the level's target features.
        self.traverse::<I, true>(
            ray,
            &prepared.boxes,
            #[inline(always)]
            |p, lanes, t_max| {
                test(p);
                let Some(hits) = tri.intersect(&self.packs[p], lanes, *t_max) else {
                    return false;
                };
                if let Some((lane, t)) = hits.t.min_lane(hits.mask) {
                    *t_max = t;
                    best = Some(TriangleHit {
                        index: p * LANES + lane,
                        t,
                        b: Vec2::new(hits.b1.lane(lane), hits.b2.lane(lane)),
                    });
                }
                false
            },
            visit,
        );
        best
    }

    /// Whether any triangle is hit with `t` in `(0, ray.t_max)`; `prepared` is `ray`'s.
    #[inline(always)]
    pub fn occluded<I: Isa>(&self, ray: &Ray, prepared: &PreparedRay<I>) -> bool {
        self.occluded_visiting(ray, prepared, |_| {}, |_| {})
    }

    /// [`WideBvh::occluded`], calling `visit` and `test` as
    /// [`WideBvh::closest_hit_visiting`] does.
    #[inline(always)]
    fn occluded_visiting<I: Isa>(
        &self,
        ray: &Ray,
        prepared: &PreparedRay<I>,
        visit: impl FnMut(I::M8),
        mut test: impl FnMut(usize),
    ) -> bool {
        let tri = &prepared.tri;
        let mut hit = false;
        self.traverse::<I, false>(
            ray,
            &prepared.boxes,
            #[inline(always)]
            |p, lanes, t_max| {
                test(p);
                hit = tri.intersect(&self.packs[p], lanes, *t_max).is_some();
                hit
            },
            visit,
        );
        hit
    }

    /// The work of closest-hit (or, with `occlusion`, occlusion) queries over `rays` (the
    /// same at every SIMD level: the portable lanes count it).
    pub fn stats(&self, rays: &[Ray], occlusion: bool) -> TraversalStats {
        let isa = Portable;
        let mut stats = TraversalStats {
            rays: rays.len() as u64,
            sah_cost: self.sah_cost(),
            ..TraversalStats::default()
        };
        for ray in rays {
            let visit = |hit: <Portable as Isa>::M8| {
                stats.nodes += 1;
                stats.boxes_hit += u64::from(hit.bits().count_ones());
            };
            // Two closures borrow `stats`; count packs apart.
            let mut packs = 0;
            if occlusion {
                self.occluded_visiting(ray, &PreparedRay::new(isa, ray), visit, |_| packs += 1);
            } else {
                self.closest_hit_visiting(ray, &PreparedRay::new(isa, ray), visit, |_| packs += 1);
            }
            stats.packs += packs;
        }
        stats
    }

    /// The SAH cost of the tree: the expected number of node and pack tests of a ray that
    /// crosses the root's box, if rays were uniformly distributed lines (areas relative to
    /// the root's).
    fn sah_cost(&self) -> f64 {
        let Some(root) = self.root else { return 0.0 };
        let corners = |node: &Node, i: usize| {
            let lo = [0, 1, 2].map(|a| f64::from(node.bounds[a].0[i]));
            let hi = [3, 4, 5].map(|a| f64::from(node.bounds[a].0[i]));
            (lo, hi)
        };
        let half_area = |(lo, hi): ([f64; 3], [f64; 3])| {
            let e = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0.0));
            e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
        };
        let area = |node: &Node, i: usize| half_area(corners(node, i));
        let root_node = &self.nodes[root.0 as usize];
        let root_box = (0..LANES).map(|i| corners(root_node, i)).fold(
            ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), (l, h)| {
                (
                    std::array::from_fn(|a| lo[a].min(l[a])),
                    std::array::from_fn(|a| hi[a].max(h[a])),
                )
            },
        );
        let root_area = half_area(root_box).max(f64::MIN_POSITIVE);
        // Each node is tested once per ray meeting its parent's box for it: weight each
        // child by its own box, the root by 1.
        let mut cost = 1.0;
        for node in self.nodes.iter() {
            for (i, child) in node.children.iter().enumerate() {
                if *child == ChildRef::EMPTY {
                    continue;
                }
                let weight = area(node, i) / root_area;
                cost += weight
                    * match child.leaf_lanes() {
                        Some((first, count)) => {
                            ((first + count).div_ceil(LANES) - first / LANES) as f64
                        }
                        None => 1.0,
                    };
            }
        }
        cost
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::simd::{supported_dispatches, Kernel};
    use crate::math::Vec3;
    use proptest::prelude::*;

    /// The lanes of `node` that `ray` meets, at a SIMD level.
    struct BoxTest<'a> {
        node: &'a Node,
        ray: &'a Ray,
    }

    impl Kernel for BoxTest<'_> {
        type Output = u32;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> u32 {
            let (hit, _) = BoxRay::new(isa, self.ray).intersect(self.node, self.ray.t_max);
            hit.bits()
        }
    }

    /// The lanes of `node` that `ray` meets at every SIMD level the CPU runs, which must
    /// agree.
    fn boxes_hit(node: &Node, ray: &Ray) -> u32 {
        let mut levels = supported_dispatches().map(|d| (d.level(), d.run(BoxTest { node, ray })));
        let (_, first) = levels.next().expect("the baseline level");
        for (level, bits) in levels {
            assert_eq!(bits, first, "{level} against baseline, {ray:?}");
        }
        first
    }

    /// pbrt-v4's scalar robust slab test (`Bounds3::IntersectP`): `t` in `[0, t_max]`.
    fn scalar_slab(lo: Vec3, hi: Vec3, ray: &Ray) -> bool {
        let (mut t0, mut t1) = (0.0f32, ray.t_max);
        for a in 0..3 {
            let inv = 1.0 / ray.d[a];
            let mut t_near = (lo[a] - ray.o[a]) * inv;
            let mut t_far = (hi[a] - ray.o[a]) * inv;
            if t_near > t_far {
                std::mem::swap(&mut t_near, &mut t_far);
            }
            t_far *= 1.0 + 2.0 * gamma(3.0);
            t0 = if t_near > t0 { t_near } else { t0 };
            t1 = if t_far < t1 { t_far } else { t1 };
            if t0 > t1 {
                return false;
            }
        }
        true
    }

    /// The exact entry and exit distances in double precision (`None` if the ray's line
    /// misses the box), clipped to `[0, t_max]`.
    fn exact_slab(lo: Vec3, hi: Vec3, ray: &Ray) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, f64::from(ray.t_max));
        for a in 0..3 {
            let (o, d) = (f64::from(ray.o[a]), f64::from(ray.d[a]));
            let (l, h) = (f64::from(lo[a]), f64::from(hi[a]));
            if d == 0.0 {
                if o < l || o > h {
                    return None;
                }
                continue;
            }
            let (a, b) = ((l - o) / d, (h - o) / d);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        Some((t0, t1))
    }

    /// Coordinates on a coarse grid half the time, so that origins lie on box planes.
    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![-3.0f32..3.0, (-6i32..6).prop_map(|x| x as f32 * 0.5)]
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        prop::array::uniform3(coord()).prop_map(Vec3::from)
    }

    /// A box from two corners, flat along an axis one time in four.
    fn aabb() -> impl Strategy<Value = (Vec3, Vec3)> {
        (vec3(), vec3(), 0usize..12).prop_map(|(a, b, flat)| {
            let (lo, mut hi) = (a.min(b), a.max(b));
            if flat < 3 {
                hi[flat] = lo[flat];
            }
            (lo, hi)
        })
    }

    /// Directions with components that are sometimes zeros of either sign.
    fn direction() -> impl Strategy<Value = Vec3> {
        (vec3(), prop::array::uniform3(0usize..6)).prop_map(|(d, zero)| {
            let d = Vec3::from(std::array::from_fn(|a| match zero[a] {
                0 => 0.0,
                1 => -0.0,
                _ => d[a],
            }));
            if d == Vec3::ZERO {
                Vec3::X
            } else {
                d
            }
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// The eight-lane test keeps every box the scalar robust test keeps, and drops every
        /// box the exact test misses by a margin.
        #[test]
        fn boxes_agree_with_scalar_robust_test(
            boxes in prop::array::uniform8(aabb()),
            o in vec3(),
            d in direction(),
            t_max in prop_oneof![Just(f32::INFINITY), 0.0f32..8.0],
        ) {
            let ray = Ray { o, d, t_max };
            let mut bounds = [[0.0; LANES]; 6];
            for (lane, (lo, hi)) in boxes.iter().enumerate() {
                for a in 0..3 {
                    bounds[a][lane] = lo[a];
                    bounds[3 + a][lane] = hi[a];
                }
            }
            let node = Node { bounds: bounds.map(Row), children: [ChildRef(0); LANES] };
            let hit = boxes_hit(&node, &ray);
            for (lane, &(lo, hi)) in boxes.iter().enumerate() {
                let got = hit & (1 << lane) != 0;
                if scalar_slab(lo, hi, &ray) {
                    prop_assert!(got, "lane {} {:?} missed", lane, (lo, hi));
                }
                let far_miss = exact_slab(lo, hi, &ray).is_none_or(|(t0, t1)| t0 > t1 + 1e-3 * (1.0 + t1.abs()));
                if far_miss {
                    prop_assert!(!got, "lane {} {:?} hit", lane, (lo, hi));
                }
            }
        }
    }

    /// Empty child slots are never entered, whatever the ray.
    #[test]
    fn empty_slots_are_never_hit() {
        let (inf, neg_inf) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        let node = Node {
            bounds: [inf, inf, inf, neg_inf, neg_inf, neg_inf].map(Row),
            children: [ChildRef::EMPTY; LANES],
        };
        for d in [
            Vec3::X,
            -Vec3::Z,
            Vec3::new(0.0, -0.0, 1.0),
            Vec3::new(1.0, -2.0, 3.0),
        ] {
            for o in [Vec3::ZERO, Vec3::splat(-1e30), Vec3::new(3.0, -4.0, 0.0)] {
                let ray = Ray {
                    o,
                    d,
                    t_max: f32::INFINITY,
                };
                assert_eq!(boxes_hit(&node, &ray), 0);
            }
        }
    }

    /// Entries come back last in, first out, also beyond the fixed array.
    #[test]
    fn stack_spills_and_pops_in_order() {
        let mut items = [0; STACK_SIZE];
        let mut stack = Stack::new(&mut items);
        let n = 3 * STACK_SIZE as u64;
        (0..n).for_each(|e| stack.push(e));
        let popped: Vec<u64> = std::iter::from_fn(|| stack.pop()).collect();
        assert_eq!(popped, (0..n).rev().collect::<Vec<_>>());
    }

    /// Entries sort by distance, then by reference.
    #[test]
    fn entries_sort_by_distance() {
        let (a, b, c) = (
            entry(0.5, ChildRef(7)),
            entry(2.0, ChildRef(1)),
            entry(0.0, ChildRef(9)),
        );
        let mut v = [a, b, c, entry(0.5, ChildRef(3))];
        sort_descending(&mut v);
        assert_eq!(v, [b, a, entry(0.5, ChildRef(3)), c]);
    }
}
