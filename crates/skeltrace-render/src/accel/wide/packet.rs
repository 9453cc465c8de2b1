//! Packet traversal of the eight-wide BVH: up to [`PACKET`] rays walk the tree together, as
//! in Embree's packet queries, sharing one stack and the fetch of every node and pack.
//! Each stack entry carries the mask of the rays that met its box; at a node each of those
//! rays meets the eight child boxes with the single-ray slab test ([`BoxRay`]) against its
//! own `t_max`, and at a leaf each meets the packs with its own [`PackRay`] — or, where a
//! pack holds fewer triangles than rays reach it, each triangle meets eight rays at once
//! ([`RayLanes`], the same operations per lane). So every decision about a ray is one the
//! single-ray traversal could make, and each ray's closest hit is that of
//! [`WideBvh::closest_hit`] (a tie at the very same `t` aside: the packet may meet the tied
//! triangles in another order).
//!
//! It pays off when the rays are coherent (neighbouring pixels' primary rays, their shadow
//! rays to one light): the rays of a packet then visit nearly the same nodes, and the node
//! and pack fetches, the stack work and the branch mispredictions are shared. Measured with
//! `trace_speed --packet` (one thread, best of 3, rays in 4×4-pixel blocks, Mrays/s single
//! → packets, primary / secondary (random directions) / shadow; Embree 3.13.5's
//! `rtcIntersect16` / `rtcOccluded16` in brackets): Cornell box 12.6 → 20.7 / 13.4 → 12.9 /
//! 28.0 → 38.5 (24.4 / 7.7 / 34.8); Veach Ajar 8.4 → 12.9 / 5.95 → 6.9 / 12.1 → 22.9
//! (18.4 / 4.0 / 21.0); the 1.2-million-triangle blob 5.3 → 8.05 / 3.3 → 3.6 / 7.7 → 9.5
//! (9.7 / 2.6 / 6.6). Embree's packets beat ours on primary rays: its box and triangle tests
//! take the sixteen rays in one AVX-512 vector, ours eight lanes at a time.
//!
//! Tried and dropped (no gain beyond the noise, a few %): handing a subtree that only one
//! ray reaches to the single-ray walk; ordering children by the first ray's entry distance
//! instead of the least; testing triangle by triangle more eagerly (up to 1.5× the tests).
//! Testing a node's boxes box by box, eight rays in lanes, where it has fewer children than
//! rays reach it (as for triangles) was slower everywhere (Veach Ajar 13.6 / 6.9 / 22.4 →
//! 12.0 / 5.7 / 20.7): the per-lane choice of near planes and the reductions over rays cost
//! more than the single-ray test they replace.
//! Culling popped entries per ray by each ray's own entry distance would not pay either:
//! with the least distance, packets test as many packs per ray as single rays do (Cornell
//! box 1.32 / 1.09 / 0.70 against 1.32 / 1.07 / 0.70, Veach Ajar 1.98 / 1.94 / 1.09 against
//! 1.96 / 1.87 / 1.09).

use super::lanes::{Bits8, SetLanes, F8, LANES, M8};
use super::pack::{PackRay, RayLanes};
use super::traverse::{
    closest_in_pack, entry, entry_parts, leaf_packs, sort_descending, BoxRay, Node, Stack,
    TriangleHit, STACK_SIZE,
};
use super::{ChildRef, WideBvh};
use crate::accel::PACKET;
use crate::math::{Ray, Vec2};

/// A set of rays of a packet: bit `i` for ray `i`.
pub(crate) type RayMask = u32;

/// A packet's stack entry: an [`entry`] (the least entry distance over the rays, and the
/// child) and the rays that met the child's box. Entries order by the [`entry`].
#[derive(Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
struct PacketEntry {
    key: u64,
    rays: RayMask,
}

/// The rays of a packet prepared for the box and the triangle tests.
struct PacketRays {
    boxes: [BoxRay; PACKET],
    tris: [PackRay; PACKET],
    /// `tris` eight by eight in lanes.
    lanes: [RayLanes; PACKET / LANES],
    t_max: [f32; PACKET],
}

impl PacketRays {
    /// Prepares `rays` (one to [`PACKET`]); the slots past them repeat the last ray and are
    /// never in a mask.
    #[inline(always)]
    fn new(rays: &[Ray]) -> Self {
        debug_assert!((1..=PACKET).contains(&rays.len()));
        let ray = |i: usize| &rays[i.min(rays.len() - 1)];
        let tris: [PackRay; PACKET] = std::array::from_fn(|i| PackRay::new(ray(i)));
        Self {
            boxes: std::array::from_fn(|i| BoxRay::new(ray(i))),
            lanes: std::array::from_fn(|h| {
                RayLanes::new(&std::array::from_fn(|i| tris[h * LANES + i]))
            }),
            tris,
            t_max: std::array::from_fn(|i| ray(i).t_max),
        }
    }
}

/// The rays whose `t_max` is at least `t`: those that may still meet a box entered at `t`.
#[inline(always)]
fn reaching(t_max: &[f32; PACKET], t: f32) -> RayMask {
    let t = F8::splat(t);
    (0..PACKET / LANES).fold(0, |mask, h| {
        let chunk = F8::from_array(std::array::from_fn(|i| t_max[h * LANES + i]));
        mask | (chunk.ge(t).bits() << (h * LANES))
    })
}

impl WideBvh {
    /// Walks the nodes whose boxes the rays of `active` meet before their current `t_max`,
    /// calling `leaf(pack, lanes, rays, t_max)` on each pack of each leaf with the rays that
    /// reach it; it may shrink their `t_max` and returns the rays done (traced no further).
    /// Returns the rays done. With `NEAREST_FIRST`, children are visited in order
    /// of their least entry distance over the rays, and popped entries drop the rays whose
    /// `t_max` is now short of that distance (each of those rays entered at least there).
    #[inline(always)]
    fn traverse_packet<const NEAREST_FIRST: bool>(
        &self,
        boxes: &[BoxRay; PACKET],
        t_max: &mut [f32; PACKET],
        active: RayMask,
        mut leaf: impl FnMut(usize, M8, RayMask, &mut [f32; PACKET]) -> RayMask,
    ) -> RayMask {
        let Some(root) = self.root else { return 0 };
        let mut live = active;
        let mut items = [PacketEntry::default(); STACK_SIZE];
        let mut stack = Stack::new(&mut items);
        let (mut current, mut rays) = (root, active);
        while live != 0 {
            if let Some((first, count)) = current.leaf_lanes() {
                for (p, lanes) in leaf_packs(first, count) {
                    live &= !leaf(p, lanes, rays & live, t_max);
                }
            } else {
                let node = &self.nodes[current.0 as usize];
                let next = self.visit_packet::<NEAREST_FIRST>(node, boxes, t_max, rays, &mut stack);
                if let Some(next) = next {
                    (current, rays) = next;
                    continue;
                }
            }
            let next = loop {
                let Some(e) = stack.pop() else {
                    return active & !live;
                };
                let (t_near, child) = entry_parts(e.key);
                let mut rays = e.rays & live;
                if NEAREST_FIRST {
                    rays &= reaching(t_max, t_near);
                }
                if rays != 0 {
                    break (child, rays);
                }
            };
            (current, rays) = next;
        }
        active
    }

    /// Tests each ray of `rays` against the boxes of `node`, pushes the children met with
    /// the rays that met them (with `NEAREST_FIRST`, farthest first) and returns the child
    /// to visit next with its rays; `None` if no ray meets any box.
    #[inline(always)]
    fn visit_packet<const NEAREST_FIRST: bool>(
        &self,
        node: &Node,
        boxes: &[BoxRay; PACKET],
        t_max: &[f32; PACKET],
        rays: RayMask,
        stack: &mut Stack<PacketEntry>,
    ) -> Option<(ChildRef, RayMask)> {
        let mut child_rays = Bits8::zero();
        let mut near = F8::splat(f32::INFINITY);
        let mut met = 0;
        for r in SetLanes(rays) {
            let (hit, t_near) = boxes[r].intersect(node, t_max[r]);
            if NEAREST_FIRST {
                near = hit.select(t_near.min_or(near), near);
            }
            child_rays = child_rays.or_where(hit, 1 << r);
            met |= hit.bits();
        }
        let (near, child_rays) = (near.to_array(), child_rays.to_array());
        let mut entries = [PacketEntry::default(); LANES];
        let mut k = 0;
        for c in SetLanes(met) {
            self.prefetch(node.children[c]);
            entries[k] = PacketEntry {
                key: entry(near[c], node.children[c]),
                rays: child_rays[c],
            };
            k += 1;
        }
        if NEAREST_FIRST {
            sort_descending(&mut entries[..k]);
        }
        let (nearest, rest) = entries[..k].split_last()?;
        for &e in rest {
            stack.push(e);
        }
        Some((entry_parts(nearest.key).1, nearest.rays))
    }

    /// [`WideBvh::closest_hit`] of each ray of `active` among `rays` (one to [`PACKET`]),
    /// traced together; `None` for the other slots.
    pub fn closest_hits(&self, rays: &[Ray], active: RayMask) -> [Option<TriangleHit>; PACKET] {
        let mut best = [None; PACKET];
        if active == 0 {
            return best;
        }
        let packet = PacketRays::new(rays);
        let mut t_max = packet.t_max;
        self.traverse_packet::<true>(
            &packet.boxes,
            &mut t_max,
            active,
            #[inline(always)]
            |p, lanes, rays, t_max| {
                let pack = &self.packs[p];
                if !by_triangle(lanes, rays) {
                    for r in SetLanes(rays) {
                        let hit = closest_in_pack(&packet.tris[r], pack, p, lanes, &mut t_max[r]);
                        best[r] = hit.or(best[r]);
                    }
                    return 0;
                }
                for_halves(rays, t_max, |h, half, t_max_half| {
                    for lane in lanes.lanes() {
                        let Some(hits) = packet.lanes[h].intersect(pack, lane, half, *t_max_half)
                        else {
                            continue;
                        };
                        *t_max_half = hits.mask.select(hits.t, *t_max_half);
                        let (t, b1, b2) =
                            (hits.t.to_array(), hits.b1.to_array(), hits.b2.to_array());
                        for i in hits.mask.lanes() {
                            best[h * LANES + i] = Some(TriangleHit {
                                index: p * LANES + lane,
                                t: t[i],
                                b: Vec2::new(b1[i], b2[i]),
                            });
                        }
                    }
                    0
                })
            },
        );
        best
    }

    /// The rays of `active` among `rays` (one to [`PACKET`]) that [`WideBvh::occluded`]
    /// finds occluded, traced together.
    pub fn occluded_rays(&self, rays: &[Ray], active: RayMask) -> RayMask {
        if active == 0 {
            return 0;
        }
        let packet = PacketRays::new(rays);
        let mut t_max = packet.t_max;
        self.traverse_packet::<false>(
            &packet.boxes,
            &mut t_max,
            active,
            #[inline(always)]
            |p, lanes, rays, t_max| {
                let pack = &self.packs[p];
                if !by_triangle(lanes, rays) {
                    return SetLanes(rays).fold(0, |done, r| {
                        let hit = packet.tris[r].intersect(pack, lanes, t_max[r]).is_some();
                        done | (RayMask::from(hit) << r)
                    });
                }
                for_halves(rays, t_max, |h, mut half, t_max_half| {
                    let mut done = 0;
                    for lane in lanes.lanes() {
                        if let Some(hits) = packet.lanes[h].intersect(pack, lane, half, *t_max_half)
                        {
                            done |= hits.mask.bits();
                            half = half & !hits.mask;
                            if !half.any() {
                                break;
                            }
                        }
                    }
                    done
                })
            },
        )
    }
}

/// Whether the rays `rays` test the triangles `lanes` of a pack triangle by triangle, eight
/// rays at a time ([`RayLanes`]), rather than ray by ray, eight triangles at a time: when
/// that takes fewer tests.
#[inline(always)]
fn by_triangle(lanes: M8, rays: RayMask) -> bool {
    let halves = (0..PACKET / LANES)
        .filter(|h| (rays >> (h * LANES)) & 0xff != 0)
        .count();
    halves as u32 * lanes.bits().count_ones() <= rays.count_ones()
}

/// Calls `f(h, rays, t_max)` on each half `h` of the packet (rays `8 h..8 h + 8`) with rays
/// among `rays`, with those rays as lanes and the lanes of `t_max`, which `f` may shrink;
/// returns the rays done, from the lanes `f` returns.
#[inline(always)]
fn for_halves(
    rays: RayMask,
    t_max: &mut [f32; PACKET],
    mut f: impl FnMut(usize, M8, &mut F8) -> u32,
) -> RayMask {
    let mut done = 0;
    for h in 0..PACKET / LANES {
        let bits = (rays >> (h * LANES)) & 0xff;
        if bits == 0 {
            continue;
        }
        let slots = &mut t_max[h * LANES..(h + 1) * LANES];
        let mut lanes = F8::from_array(std::array::from_fn(|i| slots[i]));
        done |= f(h, M8::from_bits(bits), &mut lanes) << (h * LANES);
        slots.copy_from_slice(&lanes.to_array());
    }
    done
}
