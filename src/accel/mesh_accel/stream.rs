//! Many independent rays through one mesh, traced by interleaved walks
//! ([`crate::accel::interleave`]): [`STREAM_WALKS`] single-ray traversals stepped in turn, each
//! slot taking the next ray as soon as its own is done. Each ray gets exactly the answer of
//! [`MeshAccel::intersect`] or [`MeshAccel::occluded`] alone.

use super::super::interleave::{Step, Walk, EMPTY_STACK};
use super::super::packet::PACKET;
use super::*;
use std::mem::MaybeUninit;

/// Walks stepped in turn: enough for the prefetches of one to arrive while the others work.
pub const STREAM_WALKS: usize = 8;
const _: () = assert!(STREAM_WALKS < 32, "the active slots are the bits of a u32");

/// Packets of rays through a mesh whose structure is at least this big take the interleaved
/// walks ([`MeshAccel::prefers_streams`]). Smaller meshes sit in the core's own caches, where there
/// are few misses to wait out and the walks' bookkeeping would cost more than it saves (3% more
/// instructions for a bunny render of 3,674 triangles).
pub const STREAM_MIN_BYTES: usize = 1 << 20;

#[cfg(test)]
thread_local! {
    /// Tests force [`MeshAccel::prefers_streams`] either way, to cover both paths with small meshes.
    pub(crate) static FORCE_STREAMS: std::cell::Cell<Option<bool>> = const { std::cell::Cell::new(None) };
}

/// The lanes set in `lanes`, lowest first, and how many there are.
#[inline(always)]
fn lane_order(lanes: u32) -> ([usize; PACKET], usize) {
    let mut order = [0usize; PACKET];
    let mut count = 0;
    crate::accel::for_each_lane(lanes & ((1 << PACKET) - 1), |lane| {
        order[count] = lane;
        count += 1;
    });
    (order, count)
}

/// One slot of the interleaved traversal: a walk and its ray's leaf state.
struct Slot {
    walk: Walk,
    ray: Ray,
    /// Index of the slot's ray in the caller's list.
    index: usize,
    shear: Option<RayShear>,
    best: TriangleHit,
}

impl MeshAccel {
    /// Whether packets of rays should go through this mesh as interleaved walks
    /// ([`MeshAccel::intersect_lanes`], and in [`MeshAccel::occluded_packet`]): when its structure
    /// outgrows the caches nearest the core ([`STREAM_MIN_BYTES`]). Either way gives the same
    /// answers.
    #[inline]
    pub fn prefers_streams(&self) -> bool {
        #[cfg(test)]
        if let Some(forced) = FORCE_STREAMS.with(|f| f.get()) {
            return forced;
        }
        self.memory_bytes() >= STREAM_MIN_BYTES
    }

    /// The closest hit of each of `rays` with `0 < t < t_max` into `hits` (of the same length),
    /// each as [`MeshAccel::intersect`] finds it; faster than one query at a time when the rays
    /// are many and incoherent.
    pub fn intersect_stream(&self, rays: &[Ray], t_max: f32, hits: &mut [Option<TriangleHit>]) {
        assert_eq!(rays.len(), hits.len(), "one hit per ray");
        let job = |index: usize| (rays[index], t_max);
        let finish = |index: usize, hit: Option<TriangleHit>| hits[index] = hit;
        self.stream::<false>(rays.len(), job, finish)
    }

    /// Whether each of `rays` is blocked within `0 < t < t_max`, into `occluded` (of the same
    /// length), each as [`MeshAccel::occluded`] answers.
    pub fn occluded_stream(&self, rays: &[Ray], t_max: f32, occluded: &mut [bool]) {
        assert_eq!(rays.len(), occluded.len(), "one answer per ray");
        let job = |index: usize| (rays[index], t_max);
        let finish = |index: usize, hit: Option<TriangleHit>| occluded[index] = hit.is_some();
        self.stream::<true>(rays.len(), job, finish)
    }

    /// The closest hits of the lanes of `lanes` (bit `i`: `rays[i]` within `t_max[i]`), each as
    /// [`MeshAccel::intersect`] finds it; `None` for the other lanes. The rays are traced
    /// interleaved, so eight incoherent rays (a packet's reflections off a curved surface) wait out
    /// their cache misses together.
    pub fn intersect_lanes(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
    ) -> [Option<TriangleHit>; PACKET] {
        let (order, count) = lane_order(lanes);
        let mut hits = [None; PACKET];
        let job = |index: usize| (rays[order[index]], t_max[order[index]]);
        let finish = |index: usize, hit: Option<TriangleHit>| hits[order[index]] = hit;
        self.stream::<false>(count, job, finish);
        hits
    }

    /// [`MeshAccel::occluded_packet`] as interleaved walks, each lane answered by its own
    /// single-ray any-hit traversal.
    #[inline(always)]
    pub(super) fn occluded_lanes_kernel<K: PackKernels>(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
    ) -> u32 {
        let (order, count) = lane_order(lanes);
        let mut blocked = 0;
        let job = |index: usize| (rays[order[index]], t_max[order[index]]);
        let finish = |index: usize, hit: Option<TriangleHit>| {
            blocked |= (hit.is_some() as u32) << order[index];
        };
        self.stream_kernel::<K, true>(count, job, finish);
        blocked
    }

    /// The interleaved traversal of rays `0..count` (`job(index)`: the ray and its `t_max`),
    /// with the AVX2 kernels where the CPU has them.
    #[inline]
    fn stream<const ANY_HIT: bool>(
        &self,
        count: usize,
        job: impl Fn(usize) -> (Ray, f32),
        finish: impl FnMut(usize, Option<TriangleHit>),
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { self.stream_avx2::<ANY_HIT>(count, job, finish) };
        }
        self.stream_kernel::<Portable, ANY_HIT>(count, job, finish)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn stream_avx2<const ANY_HIT: bool>(
        &self,
        count: usize,
        job: impl Fn(usize) -> (Ray, f32),
        finish: impl FnMut(usize, Option<TriangleHit>),
    ) {
        self.stream_kernel::<avx2::Avx2, ANY_HIT>(count, job, finish)
    }

    /// The interleaved traversal of rays `0..count` (`job(index)`: the ray and its `t_max`),
    /// handing each ray's answer to `finish(index, hit)` (with `ANY_HIT`, some hit, or `None`).
    #[inline(always)]
    pub(super) fn stream_kernel<K: PackKernels, const ANY_HIT: bool>(
        &self,
        count: usize,
        job: impl Fn(usize) -> (Ray, f32),
        mut finish: impl FnMut(usize, Option<TriangleHit>),
    ) {
        if self.nodes.is_empty() {
            (0..count).for_each(|index| finish(index, None));
            return;
        }
        // A slot is written when it takes a ray, and read only while it has one.
        let mut slots = [const { MaybeUninit::<Slot>::uninit() }; STREAM_WALKS];
        let mut stacks = [EMPTY_STACK; STREAM_WALKS];
        let start = |slot: &mut MaybeUninit<Slot>, index: usize| {
            let (ray, t_max) = job(index);
            slot.write(Slot {
                walk: Walk::start(&ray, t_max),
                ray,
                index,
                shear: None,
                best: TriangleHit::unfound(t_max),
            });
        };
        // The first rays fill the slots in order; `active` has a bit per slot holding a ray.
        let mut next = count.min(STREAM_WALKS);
        for (k, slot) in slots.iter_mut().enumerate().take(next) {
            start(slot, k);
        }
        let mut active = (1u32 << next) - 1;
        while active != 0 {
            let mut bits = active;
            while bits != 0 {
                let k = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                // SAFETY: slots with their bit in `active` hold a ray.
                let slot = unsafe { slots[k].assume_init_mut() };
                let Slot {
                    walk,
                    ray,
                    shear,
                    best,
                    ..
                } = slot;
                let step = walk.step::<K, ANY_HIT>(
                    &mut stacks[k],
                    &self.nodes,
                    |reference| self.prefetch_leaf::<K>(reference),
                    |reference, t_max| {
                        self.test_leaf::<K, ANY_HIT>(reference, t_max, ray, shear, best)
                    },
                );
                if step == Step::Done {
                    finish(slot.index, slot.walk.nearest().map(|_| slot.best));
                    if next < count {
                        start(&mut slots[k], next);
                        next += 1;
                    } else {
                        active &= !(1 << k);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::test_util::{grid_mesh, random_ray, triangle_soup, TestRng};
    use super::*;

    /// A hit as bits, so that equality means the same bits (and a NaN would not slip through).
    fn bits(hit: Option<TriangleHit>) -> Option<(u32, u32, u32, u32)> {
        hit.map(|h| (h.t.to_bits(), h.triangle, h.u.to_bits(), h.v.to_bits()))
    }

    fn meshes() -> Vec<TriangleMesh> {
        let mut rng = TestRng::new(21);
        vec![
            triangle_soup(&mut rng, 1, 0.5),
            triangle_soup(&mut rng, 700, 0.2),
            grid_mesh(12, -1.5, |i, j| ((i * 5 + j * 3) % 7) as f32 * 0.04),
            TriangleMesh::default(),
        ]
    }

    /// Both kernel sets: the AVX2 one where the CPU has it, and the portable one.
    fn accels(mesh: &TriangleMesh) -> [MeshAccel; 2] {
        let fast = MeshAccel::build(mesh);
        let mut portable = fast.clone();
        portable.use_portable_kernels();
        [fast, portable]
    }

    #[test]
    fn a_stream_answers_each_ray_as_alone() {
        let mut rng = TestRng::new(5);
        let (mut hits_seen, mut misses_seen) = (0, 0);
        for mesh in meshes() {
            // fewer rays than walks, exactly as many, and many more (slots refilled)
            for count in [0, 3, STREAM_WALKS, 501] {
                let rays: Vec<Ray> = (0..count).map(|_| random_ray(&mut rng)).collect();
                for t_max in [f32::INFINITY, 1.7] {
                    for accel in accels(&mesh) {
                        let mut hits = vec![None; count];
                        let mut occluded = vec![false; count];
                        accel.intersect_stream(&rays, t_max, &mut hits);
                        accel.occluded_stream(&rays, t_max, &mut occluded);
                        for (k, ray) in rays.iter().enumerate() {
                            let alone = accel.intersect(ray, t_max);
                            assert_eq!(bits(hits[k]), bits(alone), "{ray:?} within {t_max}");
                            assert_eq!(occluded[k], accel.occluded(ray, t_max), "{ray:?}");
                            if alone.is_some() {
                                hits_seen += 1;
                            } else {
                                misses_seen += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(
            hits_seen > 500 && misses_seen > 500,
            "{hits_seen} {misses_seen}"
        );
    }

    #[test]
    fn the_kernel_sets_give_the_same_stream() {
        let mut rng = TestRng::new(6);
        let mesh = triangle_soup(&mut rng, 900, 0.15);
        let rays: Vec<Ray> = (0..400).map(|_| random_ray(&mut rng)).collect();
        let [fast, portable] = accels(&mesh);
        let (mut a, mut b) = (vec![None; rays.len()], vec![None; rays.len()]);
        fast.intersect_stream(&rays, f32::INFINITY, &mut a);
        portable.intersect_stream(&rays, f32::INFINITY, &mut b);
        assert_eq!(
            a.iter().map(|&h| bits(h)).collect::<Vec<_>>(),
            b.iter().map(|&h| bits(h)).collect::<Vec<_>>()
        );
        assert!(a.iter().filter(|h| h.is_some()).count() > 20);
    }

    #[test]
    fn lanes_are_answered_alone_and_unasked_lanes_are_none() {
        let mut rng = TestRng::new(7);
        let mesh = grid_mesh(10, -1.5, |i, j| ((i + 2 * j) % 3) as f32 * 0.1);
        let mut found = 0;
        for accel in accels(&mesh) {
            for _ in 0..200 {
                let rays: [Ray; PACKET] = std::array::from_fn(|_| random_ray(&mut rng));
                let t_max: [f32; PACKET] = std::array::from_fn(|lane| {
                    if lane % 3 == 0 {
                        f32::INFINITY
                    } else {
                        rng.range(0.0, 4.0)
                    }
                });
                let lanes = rng.next_u64() as u32 & 0xff;
                let hits = accel.intersect_lanes(&rays, &t_max, lanes);
                for lane in 0..PACKET {
                    if lanes & (1 << lane) == 0 {
                        assert!(hits[lane].is_none());
                        continue;
                    }
                    let alone = accel.intersect(&rays[lane], t_max[lane]);
                    assert_eq!(bits(hits[lane]), bits(alone));
                    found += alone.is_some() as usize;
                }
            }
        }
        assert!(found > 50, "{found}");
    }
}
