//! Packets of up to eight shadow rays through one 8-wide BVH: a single any-hit traversal that
//! answers, for every ray of the packet, exactly what its own single-ray any-hit query answers.
//!
//! The rays of a packet are a shading point's light samples, so they start together and mostly
//! enter the same nodes; the packet walks the tree once, carrying the set of rays (lanes) that
//! enter each subtree, and leaves see that set at once. Each lane meets each node through the
//! same slab kernel as a single ray (`NodeKernels::hit_children`, AVX2 or portable, same bits),
//! and the children a lane enters are exactly those its single-ray traversal
//! (`wide::traverse` with `ANY_HIT`) would visit: there, `t_max` never shrinks before
//! the first hit, so a child is visited when the slab test passes and either its entry distance
//! is within `t_max` (the check made when a pushed child is popped) or it is the nearest entered
//! child (taken at once, without that check). A ray is blocked by a leaf it visits, in any
//! order, so the packet's answer per lane is the single ray's boolean; lanes leave the packet as
//! soon as they are blocked.

use super::build::MAX_DEPTH;
use super::wide::{
    nearest_slot, EntryDistances, NodeKernels, TraversalRay, WideNode, LEAF_BIT, WIDTH,
};
use crate::math::Ray;
use std::mem::MaybeUninit;

/// Rays per packet.
pub const PACKET: usize = 8;

/// Calls `f` with each lane set in `lanes`, lowest first.
#[inline(always)]
pub fn for_each_lane(lanes: u32, mut f: impl FnMut(usize)) {
    let mut bits = lanes;
    while bits != 0 {
        f(bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}

/// A node pushes at most eight children after its own entry was popped, so a path of
/// `MAX_DEPTH` nodes leaves at most seven entries per level behind (as in [`super::wide`]).
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 1;

/// The children of `node` that a single ray visits, given its slab-test masks (used slots
/// only): `mask`, those entered, and `within`, those entered within `t_max`; or else the nearest
/// one entered (ties broken by the child reference, as the sorted stack breaks them).
#[inline(always)]
fn visited_children(node: &WideNode, mask: u32, within: u32, entry: &EntryDistances) -> u32 {
    if within != 0 || mask == 0 {
        return within;
    }
    // Every entered child starts beyond t_max (the slab test's far side is widened for rounding):
    // a single ray still descends into the nearest one, taken from the top of its stack.
    1 << nearest_slot(node, mask, entry)
}

/// Any-hit traversal of `nodes` for the lanes set in `lanes` (bit `i`: `rays[i]`, within
/// `t_max[i]`). `visit_leaf(reference, lanes)` tests a leaf for the given lanes and returns those
/// it blocks. Returns the blocked lanes: lane `i` is set exactly when the single-ray any-hit
/// traversal of `rays[i]` with the same leaf test reports a hit.
#[inline(always)]
pub(super) fn any_hit<K: NodeKernels>(
    nodes: &[WideNode],
    rays: &[Ray; PACKET],
    t_max: &[f32; PACKET],
    lanes: u32,
    mut visit_leaf: impl FnMut(u32, u32) -> u32,
) -> u32 {
    let lanes = lanes & ((1 << PACKET) - 1);
    if nodes.is_empty() || lanes == 0 {
        return 0;
    }
    // only the lanes in `lanes` are made, and only they are read (active lanes are a subset)
    let mut traversal = [MaybeUninit::<TraversalRay>::uninit(); PACKET];
    let mut bits = lanes;
    while bits != 0 {
        let lane = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        traversal[lane] = MaybeUninit::new(TraversalRay::new(&rays[lane]));
    }
    let mut live = lanes;
    let mut blocked = 0u32;
    // entries: the lanes entering a subtree in the high half, its reference in the low half
    // (uninitialised: zeroing 3.6 kB per packet would cost more than most traversals)
    let mut stack = [MaybeUninit::<u64>::uninit(); STACK_SIZE];
    let mut top = 0usize;
    let mut item = (lanes as u64) << 32;
    let mut entry = EntryDistances::default();
    loop {
        let reference = item as u32;
        let active = (item >> 32) as u32 & live;
        if active != 0 {
            if reference & LEAF_BIT == 0 {
                let node = &nodes[reference as usize];
                let mut child_lanes = [0u32; WIDTH];
                let mut remaining = active;
                while remaining != 0 {
                    let lane = remaining.trailing_zeros() as usize;
                    remaining &= remaining - 1;
                    // SAFETY: `lane` is in `active`, a subset of `lanes`, whose rays were made.
                    let ray = unsafe { traversal[lane].assume_init_ref() };
                    let (entered, within) =
                        K::hit_children_within(node, ray, t_max[lane], &mut entry);
                    let used = node.used_mask();
                    let mut visited = visited_children(node, entered & used, within & used, &entry);
                    while visited != 0 {
                        let slot = visited.trailing_zeros() as usize;
                        visited &= visited - 1;
                        child_lanes[slot] |= 1 << lane;
                    }
                }
                // slot 0 ends on top: the order only decides how soon a blocker is found
                for slot in (0..WIDTH).rev() {
                    if child_lanes[slot] != 0 {
                        stack[top] = MaybeUninit::new(
                            ((child_lanes[slot] as u64) << 32) | node.children[slot] as u64,
                        );
                        top += 1;
                    }
                }
            } else {
                let hit = visit_leaf(reference, active) & active;
                blocked |= hit;
                live &= !hit;
                if live == 0 {
                    return blocked;
                }
            }
        }
        if top == 0 {
            return blocked;
        }
        top -= 1;
        // SAFETY: every slot below the old `top` has been written.
        item = unsafe { stack[top].assume_init() };
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::{random_boxes, TestRng};
    use super::super::wide::{self, avx2_available, Portable};
    use super::super::{Aabb, Bvh};
    use super::*;
    use crate::math::Vec3;
    use std::cell::RefCell;

    /// A packet of shadow rays from one origin, with random lengths (some infinite).
    fn random_packet(rng: &mut TestRng) -> ([Ray; PACKET], [f32; PACKET]) {
        let origin = rng.point_in(Vec3::splat(-4.5), Vec3::splat(4.5));
        let time = rng.next_f32();
        let rays = std::array::from_fn(|lane| {
            let mut d = rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0));
            if lane == 3 {
                d.y = 0.0; // axis-parallel components exercise the NaN-plane path
            }
            Ray::with_time(origin, d.normalize_or(Vec3::X), time)
        });
        let t_max = std::array::from_fn(|lane| {
            if lane == 5 {
                f32::INFINITY
            } else {
                rng.range(0.1, 9.0)
            }
        });
        (rays, t_max)
    }

    /// Which (primitive, lane) pairs a packet and eight single rays visit, with a leaf test that
    /// blocks by a fixed hash of the pair (`blocks_one_in` 0: never).
    fn compare<K: NodeKernels>(
        bvh: &Bvh,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
        seed: u64,
        blocks_one_in: u64,
    ) {
        let blocks = |prim: u32, lane: usize| {
            blocks_one_in != 0
                && (seed ^ (prim as u64).wrapping_mul(0x9e37_79b9) ^ (lane as u64) << 40)
                    .wrapping_mul(0xbf58_476d_1ce4_e5b9)
                    >> 59
                    < 32 / blocks_one_in
        };
        let packet_visits = RefCell::new(Vec::new());
        let blocked = bvh.any_hit_packet_with::<K>(rays, t_max, lanes, |prim, lanes| {
            let mut hit = 0;
            for lane in 0..PACKET {
                if lanes & (1 << lane) != 0 {
                    packet_visits.borrow_mut().push((prim, lane));
                    if blocks(prim, lane) {
                        hit |= 1 << lane;
                    }
                }
            }
            hit
        });
        assert_eq!(blocked & !lanes, 0, "only live lanes block");
        for lane in 0..PACKET {
            if lanes & (1 << lane) == 0 {
                continue;
            }
            let mut single_visits = Vec::new();
            let single = bvh.any_hit_single_with::<K>(&rays[lane], t_max[lane], |prim, _| {
                single_visits.push(prim);
                blocks(prim, lane)
            });
            assert_eq!(
                blocked & (1 << lane) != 0,
                single,
                "lane {lane}: {:?}",
                rays[lane]
            );
            if !single {
                // unblocked: both traversals visit every reachable leaf, and the same ones
                let mut packet: Vec<u32> = packet_visits
                    .borrow()
                    .iter()
                    .filter(|&&(_, l)| l == lane)
                    .map(|&(p, _)| p)
                    .collect();
                packet.sort_unstable();
                single_visits.sort_unstable();
                assert_eq!(packet, single_visits, "lane {lane}: {:?}", rays[lane]);
            }
        }
    }

    fn random_trials<K: NodeKernels>() {
        let mut rng = TestRng::new(11);
        for scene in 0..12 {
            let boxes = random_boxes(&mut rng, [1, 3, 9, 40, 300][scene % 5]);
            let bvh = Bvh::build(&boxes);
            for trial in 0..200 {
                let (rays, t_max) = random_packet(&mut rng);
                let lanes = (rng.next_u64() as u32 & 0xff) | 1;
                compare::<K>(
                    &bvh,
                    &rays,
                    &t_max,
                    lanes,
                    trial,
                    [0, 1, 3, 8][trial as usize % 4],
                );
            }
        }
    }

    #[test]
    fn packets_answer_like_single_rays_portable() {
        random_trials::<Portable>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn packets_answer_like_single_rays_avx2() {
        if !avx2_available() {
            return;
        }
        // SAFETY: AVX2 and FMA were just detected.
        unsafe { avx2_trials() }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx2_trials() {
        random_trials::<wide::avx2::Avx2>();
    }

    /// Boxes in a row along x and rays that end a rounding step before one of them: the slab test
    /// (whose far side is widened) enters such a box, and a single ray visits it only when it is
    /// the nearest child entered. The packet must do the same.
    #[test]
    fn rays_ending_just_short_of_a_box_visit_what_single_rays_visit() {
        let boxes: Vec<Aabb> = (0..24)
            .map(|i| {
                let x = 1.0 + i as f32;
                Aabb::new(Vec3::new(x, -0.5, -0.5), Vec3::new(x + 0.5, 0.5, 0.5))
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut rays = [Ray::new(Vec3::ZERO, Vec3::X); PACKET];
        let mut t_max = [0.0; PACKET];
        for (lane, (ray, t)) in rays.iter_mut().zip(&mut t_max).enumerate() {
            // ends just before box `3·lane`'s near face at x = 1 + 3·lane
            let face = 1.0 + 3.0 * lane as f32;
            *t = f32::from_bits(face.to_bits() - 1);
            ray.direction = Vec3::new(1.0, 0.0, 0.0);
        }
        let mut visited_short_box = false;
        for lane in 0..PACKET {
            bvh.any_hit_single_with::<Portable>(&rays[lane], t_max[lane], |prim, _| {
                visited_short_box |= boxes[prim as usize].min.x > t_max[lane];
                false
            });
        }
        assert!(visited_short_box, "the case under test must occur");
        compare::<Portable>(&bvh, &rays, &t_max, 0xff, 0, 0);
        #[cfg(target_arch = "x86_64")]
        if avx2_available() {
            // SAFETY: AVX2 and FMA were just detected.
            unsafe { short_avx2(&bvh, &rays, &t_max) }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn short_avx2(bvh: &Bvh, rays: &[Ray; PACKET], t_max: &[f32; PACKET]) {
        compare::<wide::avx2::Avx2>(bvh, rays, t_max, 0xff, 0, 0);
    }

    #[test]
    fn no_lanes_or_no_nodes_block_nothing() {
        let (rays, t_max) = random_packet(&mut TestRng::new(3));
        let bvh = Bvh::build(&[Aabb::new(Vec3::splat(-10.0), Vec3::splat(10.0))]);
        assert_eq!(bvh.any_hit_packet(&rays, &t_max, 0, |_, lanes| lanes), 0);
        assert_eq!(
            bvh.any_hit_packet(&rays, &t_max, 0b101, |_, lanes| lanes),
            0b101
        );
        let empty = Bvh::build(&[]);
        assert_eq!(
            empty.any_hit_packet(&rays, &t_max, 0xff, |_, lanes| lanes),
            0
        );
    }
}
