//! Packets of up to eight coherent rays (a pixel's camera rays) through one 8-wide BVH for the
//! closest hit, in lockstep: the packet walks the tree once, and every lane in it makes exactly
//! the decisions its own single-ray traversal ([`super::wide::traverse`]) makes, so it meets the
//! same leaves in the same order with the same `t_max`, and ends with the same hit, bit for bit.
//!
//! The packet follows its *leader* (its lowest lane still in it). At each node every lane runs
//! the same slab kernel as alone ([`NodeKernels::hit_children`], with its own nearest hit so far),
//! and a lane stays in the packet only when it enters the same children, and would order them on
//! its stack the same way (its keys, entry distance then child reference, sort the leader's order
//! too); at each pop it stays only when it takes or skips the entry as the leader does. A lane that
//! decides differently *diverges*: it leaves the packet, and the caller traces it again alone from
//! the start (it has only visited leaves its own traversal visits first, but resuming it mid-way
//! would need its own stack). Leaves are visited for all the lanes in the packet at once, each
//! lane with its own limit, so a leaf's shapes can be tested eight lanes at a time.
//!
//! Rays that start together and point nearly the same way (camera rays through one pixel) almost
//! never diverge; rays that do, cost one traversal step more than alone.

use super::build::MAX_DEPTH;
use super::packet::{for_each_lane as each, PACKET};
use super::wide::{stack_entry, NodeKernels, TraversalRay, WideNode, LEAF_BIT, WIDTH};
use crate::math::Ray;
use std::mem::MaybeUninit;

/// At most seven siblings are pushed per level of a path of `MAX_DEPTH` nodes, plus the root's.
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 1;

/// A pushed child: its reference, and every lane's entry distance into it.
#[derive(Clone, Copy)]
struct Pushed {
    reference: u32,
    entry: [f32; PACKET],
}

/// Closest-hit traversal of `nodes` for the lanes set in `lanes` (bit `i`: `rays[i]`, whose nearest
/// hit so far is `closest[i]`, its `t_max` on entry). `visit_leaf(reference, lanes, closest)`
/// tests a leaf for the given lanes and lowers `closest[i]` to each lane's nearer hit, exactly as
/// the single-ray leaf test would with `t_max = closest[i]`.
///
/// Returns the lanes that diverged: each must be traced again alone (whatever `visit_leaf`
/// recorded for it is a prefix of its own traversal). Every other lane of `lanes` ends with
/// `closest[i]` and the leaf visits of its single-ray traversal.
#[inline(always)]
pub(super) fn closest_hit<K: NodeKernels>(
    nodes: &[WideNode],
    rays: &[Ray; PACKET],
    closest: &mut [f32; PACKET],
    lanes: u32,
    mut visit_leaf: impl FnMut(u32, u32, &mut [f32; PACKET]),
) -> u32 {
    let mut active = lanes & ((1 << PACKET) - 1);
    if nodes.is_empty() || active == 0 {
        return 0;
    }
    let mut traversal = [MaybeUninit::<TraversalRay>::uninit(); PACKET];
    each(active, |lane| {
        traversal[lane] = MaybeUninit::new(TraversalRay::new(&rays[lane]));
    });
    let mut diverged = 0u32;
    let mut stack = [MaybeUninit::<Pushed>::uninit(); STACK_SIZE];
    let mut top = 0usize;
    let mut reference = 0u32;
    let mut entry = [[0.0f32; WIDTH]; PACKET];
    'visit: loop {
        if reference & LEAF_BIT == 0 {
            let node = &nodes[reference as usize];
            let leader = active.trailing_zeros() as usize;
            let mut masks = [0u32; PACKET];
            each(active, |lane| {
                // SAFETY: `lane` is in `active`, a subset of `lanes`, whose rays were made.
                let ray = unsafe { traversal[lane].assume_init_ref() };
                masks[lane] =
                    K::hit_children(node, ray, closest[lane], &mut entry[lane]) & node.used_mask();
            });
            let mask = masks[leader];
            each(active, |lane| {
                if masks[lane] != mask {
                    active &= !(1 << lane);
                    diverged |= 1 << lane;
                }
            });
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                if mask & (mask - 1) == 0 {
                    reference = node.children[first];
                    continue 'visit;
                }
                // The leader's stack order (farthest deepest), as its single-ray traversal sorts
                // it; keys are unique, as the children's references are.
                let key =
                    |lane: usize, slot: usize| stack_entry(entry[lane][slot], node.children[slot]);
                let mut order = [0usize; WIDTH];
                let mut count = 0;
                each(mask, |slot| {
                    let item = key(leader, slot);
                    let mut at = count;
                    while at > 0 && key(leader, order[at - 1]) < item {
                        order[at] = order[at - 1];
                        at -= 1;
                    }
                    order[at] = slot;
                    count += 1;
                });
                each(active & !(1 << leader), |lane| {
                    if (1..count).any(|i| key(lane, order[i - 1]) < key(lane, order[i])) {
                        active &= !(1 << lane);
                        diverged |= 1 << lane;
                    }
                });
                for &slot in &order[..count] {
                    let mut pushed = Pushed {
                        reference: node.children[slot],
                        entry: [0.0; PACKET],
                    };
                    each(active, |lane| pushed.entry[lane] = entry[lane][slot]);
                    stack[top] = MaybeUninit::new(pushed);
                    top += 1;
                }
                top -= 1;
                // SAFETY: written just above.
                reference = unsafe { stack[top].assume_init_ref() }.reference;
                continue 'visit;
            }
        } else {
            visit_leaf(reference, active, closest);
        }
        loop {
            if top == 0 {
                break 'visit;
            }
            top -= 1;
            // SAFETY: every slot below `top` has been written.
            let item = unsafe { stack[top].assume_init_ref() };
            let leader = active.trailing_zeros() as usize;
            let take = item.entry[leader] <= closest[leader];
            each(active, |lane| {
                if (item.entry[lane] <= closest[lane]) != take {
                    active &= !(1 << lane);
                    diverged |= 1 << lane;
                }
            });
            if take {
                reference = item.reference;
                continue 'visit;
            }
        }
    }
    diverged
}

#[cfg(test)]
mod tests {
    use super::super::test_util::{random_boxes, TestRng};
    use super::super::wide::{avx2_available, Portable};
    use super::super::{Aabb, Bvh};
    use super::*;
    use crate::math::Vec3;
    use std::cell::RefCell;

    /// Random boxes ([`random_boxes`]), two of them coincident.
    fn boxes(rng: &mut TestRng, count: usize) -> Vec<Aabb> {
        let mut boxes = random_boxes(rng, count);
        if count > 4 {
            boxes[1] = boxes[0];
        }
        boxes
    }

    /// A packet from one origin: nearly parallel rays (a pixel's camera rays), or spread ones
    /// (which diverge), with some axis-parallel components.
    fn random_packet(rng: &mut TestRng, spread: f32) -> [Ray; PACKET] {
        let origin = rng.point_in(Vec3::splat(-6.0), Vec3::splat(6.0));
        let aim = rng.point_in(Vec3::splat(-3.0), Vec3::splat(3.0)) - origin;
        std::array::from_fn(|lane| {
            let mut d = aim + rng.point_in(Vec3::splat(-spread), Vec3::splat(spread));
            if lane == 3 {
                d.y = 0.0;
            }
            Ray::new(origin, d.normalize_or(Vec3::X))
        })
    }

    /// The distance a leaf test reports for `prim` on `ray`: the entry into its box (so nearer
    /// boxes shadow farther ones), nudged by a hash so that some boxes are missed.
    fn leaf_hit(boxes: &[Aabb], prim: u32, ray: &Ray, t_max: f32) -> Option<f32> {
        let b = &boxes[prim as usize];
        let inv = ray.direction.recip();
        let (t0, t1) = ((b.min - ray.origin) * inv, (b.max - ray.origin) * inv);
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element();
        let missed = (prim.wrapping_mul(0x9e37_79b9) >> 29) == 0;
        (near <= far && !missed && near < t_max).then_some(near)
    }

    fn compare<K: NodeKernels>(bvh: &Bvh, boxes: &[Aabb], rays: &[Ray; PACKET], lanes: u32) -> u32 {
        let visits = RefCell::new(Vec::new());
        let mut closest = [f32::INFINITY; PACKET];
        let diverged =
            bvh.closest_hit_packet_with::<K>(rays, &mut closest, lanes, |prim, lanes, closest| {
                let mut bits = lanes;
                while bits != 0 {
                    let lane = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    visits.borrow_mut().push((lane, prim, closest[lane]));
                    if let Some(t) = leaf_hit(boxes, prim, &rays[lane], closest[lane]) {
                        closest[lane] = t;
                    }
                }
            });
        assert_eq!(diverged & !lanes, 0, "only traced lanes diverge");
        for lane in (0..PACKET).filter(|&l| lanes & (1 << l) != 0 && diverged & (1 << l) == 0) {
            let mut single_visits = Vec::new();
            let single =
                bvh.closest_hit_single_with::<K>(&rays[lane], f32::INFINITY, |prim, t_max| {
                    single_visits.push((lane, prim, t_max));
                    leaf_hit(boxes, prim, &rays[lane], t_max)
                });
            let packet_visits: Vec<_> = visits
                .borrow()
                .iter()
                .filter(|v| v.0 == lane)
                .copied()
                .collect();
            // the same leaves, in the same order, with the same limits
            assert_eq!(
                packet_visits.len(),
                single_visits.len(),
                "lane {lane}: {:?}",
                rays[lane]
            );
            for (p, s) in packet_visits.iter().zip(&single_visits) {
                assert_eq!((p.1, p.2.to_bits()), (s.1, s.2.to_bits()), "lane {lane}");
            }
            assert_eq!(closest[lane].to_bits(), single.to_bits(), "lane {lane}");
        }
        diverged
    }

    fn trials<K: NodeKernels>() {
        let mut rng = TestRng::new(21);
        let (mut traced, mut diverged) = (0, 0);
        for scene in 0..10 {
            let boxes = boxes(&mut rng, [1, 5, 9, 60, 400][scene % 5]);
            let bvh = Bvh::build(&boxes);
            for k in 0..150 {
                let spread = [0.001, 0.05, 2.0][k % 3];
                let rays = random_packet(&mut rng, spread);
                let lanes = if k % 7 == 0 {
                    rng.next_u64() as u32 & 0xff
                } else {
                    0xff
                };
                traced += lanes.count_ones();
                diverged += compare::<K>(&bvh, &boxes, &rays, lanes).count_ones();
            }
        }
        // coherent packets mostly stay together, spread ones often do not: both paths are tested
        assert!(
            diverged > 50 && diverged < traced / 2,
            "{diverged} of {traced}"
        );
    }

    #[test]
    fn lanes_in_the_packet_visit_what_single_rays_visit_portable() {
        trials::<Portable>();
    }

    #[test]
    fn lanes_in_the_packet_visit_what_single_rays_visit_avx2() {
        if !avx2_available() {
            eprintln!("skipped: this CPU has no AVX2");
            return;
        }
        // SAFETY: AVX2 and FMA were just checked.
        unsafe { avx2_trials() }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx2_trials() {
        trials::<super::super::wide::avx2::Avx2>();
    }

    #[test]
    fn no_lanes_or_no_nodes_trace_nothing() {
        let rays = [Ray::new(Vec3::ZERO, Vec3::X); PACKET];
        let mut closest = [f32::INFINITY; PACKET];
        let empty = Bvh::build(&[]);
        let visited = std::cell::Cell::new(false);
        let diverged =
            empty.closest_hit_packet_with::<Portable>(&rays, &mut closest, 0xff, |_, _, _| {
                visited.set(true)
            });
        assert_eq!(diverged, 0);
        let one = Bvh::build(&[Aabb::new(Vec3::splat(1.0), Vec3::splat(2.0))]);
        one.closest_hit_packet_with::<Portable>(&rays, &mut closest, 0, |_, _, _| {
            visited.set(true)
        });
        assert!(!visited.get());
    }
}
