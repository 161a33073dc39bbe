//! Packets of up to eight rays (a pixel's camera rays, or the lanes' next reflected and
//! refracted rays) through one 8-wide BVH for the closest hit. Every lane walks the tree exactly
//! as its own single-ray traversal ([`super::wide::traverse`]) walks it: its own node tests
//! ([`NodeKernels::hit_children`], with its own nearest hit so far), its own stack sorted by entry
//! distance then child reference, its own pops. So it meets the same leaves in the same order
//! with the same `t_max`, and ends with the same hit, bit for bit.
//!
//! What the lanes share is the leaf visits: each lane goes on to the next leaf it would visit,
//! and the lanes that want the same leaf are visited together, the lowest lane's leaf first, so a
//! leaf's shapes are tested eight lanes at a time. Coherent rays want the same leaves in the same
//! order and are visited together throughout; rays that part (reflections off a sphere towards
//! different walls) are visited in smaller groups, but none is ever traced again alone.
//!
//! (The packet used to follow a leader, and a lane that decided differently left it and was
//! traced again from the start: a quarter of a Cornell render's secondary rays did.)

use super::build::MAX_DEPTH;
use super::packet::{for_each_lane as each, PACKET};
use super::wide::{
    stack_entry, EntryDistances, NodeKernels, TraversalRay, WideNode, LEAF_BIT, WIDTH,
};
use crate::math::Ray;
use std::mem::MaybeUninit;

/// At most seven siblings are pushed per level of a path of `MAX_DEPTH` nodes, plus the root's.
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 1;

/// Closest-hit traversal of `nodes` for the lanes set in `lanes` (bit `i`: `rays[i]`, whose nearest
/// hit so far is `closest[i]`, its `t_max` on entry). `visit_leaf(reference, lanes, closest)`
/// tests a leaf for the given lanes and lowers `closest[i]` to each lane's nearer hit, exactly as
/// the single-ray leaf test would with `t_max = closest[i]`. Every lane of `lanes` ends with
/// `closest[i]` and the leaf visits of its single-ray traversal.
#[inline(always)]
pub(super) fn closest_hit<K: NodeKernels>(
    nodes: &[WideNode],
    rays: &[Ray; PACKET],
    closest: &mut [f32; PACKET],
    lanes: u32,
    mut visit_leaf: impl FnMut(u32, u32, &mut [f32; PACKET]),
) {
    let lanes = lanes & ((1 << PACKET) - 1);
    if nodes.is_empty() || lanes == 0 {
        return;
    }
    let mut traversal = [MaybeUninit::<TraversalRay>::uninit(); PACKET];
    let mut stacks = [[MaybeUninit::<u64>::uninit(); STACK_SIZE]; PACKET];
    let mut tops = [0usize; PACKET];
    let mut wanted = [0u32; PACKET];
    let mut pending = 0u32;
    each(lanes, |lane| {
        traversal[lane] = MaybeUninit::new(TraversalRay::new(&rays[lane]));
        // SAFETY: written just above.
        let ray = unsafe { traversal[lane].assume_init_ref() };
        if let Some(leaf) = next_leaf::<K>(
            nodes,
            ray,
            closest[lane],
            &mut stacks[lane],
            &mut tops[lane],
            Some(0),
        ) {
            wanted[lane] = leaf;
            pending |= 1 << lane;
        }
    });
    while pending != 0 {
        let reference = wanted[pending.trailing_zeros() as usize];
        let mut group = 0u32;
        each(pending, |lane| {
            group |= ((wanted[lane] == reference) as u32) << lane;
        });
        visit_leaf(reference, group, closest);
        each(group, |lane| {
            // SAFETY: `lane` is in `lanes`, whose rays were made.
            let ray = unsafe { traversal[lane].assume_init_ref() };
            match next_leaf::<K>(
                nodes,
                ray,
                closest[lane],
                &mut stacks[lane],
                &mut tops[lane],
                None,
            ) {
                Some(leaf) => wanted[lane] = leaf,
                None => pending &= !(1 << lane),
            }
        });
    }
}

/// One lane's single-ray traversal ([`super::wide::traverse`]) from `start` (the root), or from
/// its stack (`None`: after a leaf), to the next leaf it visits with `closest` its nearest hit so
/// far; `None` when it has none left.
#[inline(always)]
fn next_leaf<K: NodeKernels>(
    nodes: &[WideNode],
    ray: &TraversalRay,
    closest: f32,
    stack: &mut [MaybeUninit<u64>; STACK_SIZE],
    top: &mut usize,
    start: Option<u32>,
) -> Option<u32> {
    let pop = |stack: &[MaybeUninit<u64>; STACK_SIZE], top: &mut usize| loop {
        if *top == 0 {
            return None;
        }
        *top -= 1;
        // SAFETY: every slot below `top` has been written.
        let item = unsafe { stack[*top].assume_init() };
        if f32::from_bits((item >> 32) as u32) <= closest {
            return Some(item as u32);
        }
    };
    let mut reference = match start {
        Some(reference) => reference,
        None => pop(stack, top)?,
    };
    let mut entry = EntryDistances::default();
    loop {
        if reference & LEAF_BIT != 0 {
            return Some(reference);
        }
        let node = &nodes[reference as usize];
        let mask = K::hit_children(node, ray, closest, &mut entry) & node.used_mask();
        if mask == 0 {
            reference = pop(stack, top)?;
            continue;
        }
        if mask & (mask - 1) == 0 {
            reference = node.children[mask.trailing_zeros() as usize];
            continue;
        }
        // every entered child, sorted farthest deepest, then the nearest from the top
        let base = *top;
        each(mask, |slot| {
            let item = stack_entry(entry[slot], node.children[slot]);
            let mut at = *top;
            // SAFETY: slots base..top were written in this loop.
            while at > base && unsafe { stack[at - 1].assume_init() } < item {
                stack[at] = stack[at - 1];
                at -= 1;
            }
            stack[at] = MaybeUninit::new(item);
            *top += 1;
        });
        *top -= 1;
        // SAFETY: written just above.
        reference = unsafe { stack[*top].assume_init() } as u32;
    }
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

    /// Traces `rays` as a packet and each lane alone: every lane must visit the same leaves in the
    /// same order with the same limits, and end with the same hit. Returns how many leaf visits
    /// the packet made and how many lane visits they served.
    fn compare<K: NodeKernels>(
        bvh: &Bvh,
        boxes: &[Aabb],
        rays: &[Ray; PACKET],
        lanes: u32,
    ) -> (usize, usize) {
        let visits = RefCell::new(Vec::new());
        let mut calls = 0;
        let mut closest = [f32::INFINITY; PACKET];
        bvh.closest_hit_packet_with::<K>(rays, &mut closest, lanes, |prim, group, closest| {
            calls += 1;
            assert_eq!(group & !lanes, 0, "only traced lanes are visited");
            let mut bits = group;
            while bits != 0 {
                let lane = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                visits.borrow_mut().push((lane, prim, closest[lane]));
                if let Some(t) = leaf_hit(boxes, prim, &rays[lane], closest[lane]) {
                    closest[lane] = t;
                }
            }
        });
        for lane in (0..PACKET).filter(|&l| lanes & (1 << l) != 0) {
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
        let served = visits.borrow().len();
        (calls, served)
    }

    fn trials<K: NodeKernels>() {
        let mut rng = TestRng::new(21);
        // leaf visits made and lane visits served, for coherent and for spread packets
        let (mut coherent, mut spread) = ((0, 0), (0, 0));
        for scene in 0..10 {
            let boxes = boxes(&mut rng, [1, 5, 9, 60, 400][scene % 5]);
            let bvh = Bvh::build(&boxes);
            for k in 0..150 {
                let width = [0.001, 0.05, 2.0][k % 3];
                let rays = random_packet(&mut rng, width);
                let lanes = if k % 7 == 0 {
                    rng.next_u64() as u32 & 0xff
                } else {
                    0xff
                };
                let (calls, served) = compare::<K>(&bvh, &boxes, &rays, lanes);
                let sums = if k % 3 == 0 {
                    &mut coherent
                } else {
                    &mut spread
                };
                sums.0 += calls;
                sums.1 += served;
            }
        }
        // coherent lanes share their leaf visits (more than four lanes a visit); spread ones are
        // visited in smaller groups (fewer than four), each lane still on its own traversal:
        // both ways of grouping are tested
        assert!(coherent.0 * 4 < coherent.1, "coherent: {coherent:?}");
        assert!(spread.0 * 4 > spread.1, "spread: {spread:?}");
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
        empty.closest_hit_packet_with::<Portable>(&rays, &mut closest, 0xff, |_, _, _| {
            visited.set(true)
        });
        let one = Bvh::build(&[Aabb::new(Vec3::splat(1.0), Vec3::splat(2.0))]);
        one.closest_hit_packet_with::<Portable>(&rays, &mut closest, 0, |_, _, _| {
            visited.set(true)
        });
        assert!(!visited.get());
    }
}
