//! The packet form of [`MeshAccel::occluded`]: up to eight shadow rays through a mesh BVH in one
//! traversal ([`crate::accel::packet`]), each lane answered exactly as its single-ray query.
//!
//! The walk through the nodes is shared; a leaf's triangle packs are tested per lane with the same
//! pack kernel (AVX2 or portable) as a single ray, whose watertight constants are made once per
//! lane, at its first leaf. A mesh too big for the nearest caches ([`MeshAccel::prefers_streams`])
//! takes interleaved single-ray walks instead ([`super::stream`]), which wait out their misses
//! together.

use super::super::packet::{self, PACKET};
use super::*;

impl MeshAccel {
    /// Which lanes of `lanes` are blocked within their `t_max` (bit `i`: `rays[i]`), each
    /// exactly as [`MeshAccel::occluded`] answers for that ray alone.
    #[inline]
    pub fn occluded_packet(&self, rays: &[Ray; PACKET], t_max: &[f32; PACKET], lanes: u32) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { self.occluded_packet_avx2(rays, t_max, lanes) };
        }
        self.occluded_packet_kernel::<Portable>(rays, t_max, lanes)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn occluded_packet_avx2(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
    ) -> u32 {
        self.occluded_packet_kernel::<avx2::Avx2>(rays, t_max, lanes)
    }

    #[inline(always)]
    fn occluded_packet_kernel<K: PackKernels>(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
    ) -> u32 {
        if self.prefers_streams() {
            return self.occluded_lanes_kernel::<K>(rays, t_max, lanes);
        }
        let mut shears: [Option<RayShear>; PACKET] = [None; PACKET];
        packet::any_hit::<K>(&self.nodes, rays, t_max, lanes, |reference, lanes| {
            let packs = &self.packs[leaf_range(reference)];
            let mut blocked = 0;
            let mut remaining = lanes;
            while remaining != 0 {
                let lane = remaining.trailing_zeros() as usize;
                remaining &= remaining - 1;
                let shear = shears[lane].get_or_insert_with(|| RayShear::new(&rays[lane]));
                if packs
                    .iter()
                    .any(|pack| K::intersect_pack::<true>(pack, shear, t_max[lane]).is_some())
                {
                    blocked |= 1 << lane;
                }
            }
            blocked
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::test_util::{grid_mesh, triangle_soup, TestRng};
    use super::*;

    fn compare<K: PackKernels>(accel: &MeshAccel, rng: &mut TestRng) -> (u32, u32) {
        let (mut blocked, mut free) = (0, 0);
        for _ in 0..300 {
            let origin = rng.point_in(Vec3::splat(-1.5), Vec3::splat(1.5));
            let time = rng.next_f32();
            let rays: [Ray; PACKET] = std::array::from_fn(|_| {
                let d = rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0));
                Ray::with_time(origin, d.normalize_or(Vec3::Y), time)
            });
            let t_max: [f32; PACKET] = std::array::from_fn(|lane| {
                if lane == 0 {
                    f32::INFINITY
                } else {
                    rng.range(0.0, 3.0)
                }
            });
            let lanes = rng.next_u64() as u32 & 0xff;
            let bits = accel.occluded_packet_kernel::<K>(&rays, &t_max, lanes);
            assert_eq!(bits & !lanes, 0);
            for lane in 0..PACKET {
                if lanes & (1 << lane) == 0 {
                    continue;
                }
                let single = accel.occluded_kernel::<K>(&rays[lane], t_max[lane]);
                assert_eq!(
                    bits & (1 << lane) != 0,
                    single,
                    "{:?} to {}",
                    rays[lane],
                    t_max[lane]
                );
                if single {
                    blocked += 1;
                } else {
                    free += 1;
                }
            }
        }
        (blocked, free)
    }

    fn meshes() -> Vec<MeshAccel> {
        let mut rng = TestRng::new(4);
        vec![
            MeshAccel::build(&triangle_soup(&mut rng, 3, 0.5)),
            MeshAccel::build(&triangle_soup(&mut rng, 500, 0.2)),
            MeshAccel::build(&grid_mesh(3, -1.5, |i, j| {
                ((i * 7 + j * 3) % 5) as f32 * 0.05
            })),
        ]
    }

    /// Runs `trial` with the shared walk and with the interleaved walks.
    fn both_paths(mut trial: impl FnMut()) {
        for forced in [false, true] {
            super::super::stream::FORCE_STREAMS.with(|f| f.set(Some(forced)));
            trial();
        }
        super::super::stream::FORCE_STREAMS.with(|f| f.set(None));
    }

    #[test]
    fn mesh_packets_answer_like_single_rays_portable() {
        both_paths(|| {
            let mut rng = TestRng::new(8);
            for accel in meshes() {
                let (blocked, free) = compare::<Portable>(&accel, &mut rng);
                assert!(blocked > 5 && free > 50, "{blocked} {free}");
            }
        });
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn mesh_packets_answer_like_single_rays_avx2() {
        if !super::super::super::wide::avx2_available() {
            return;
        }
        // SAFETY: AVX2 and FMA were just detected.
        both_paths(|| unsafe { avx2_trials() })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn avx2_trials() {
        let mut rng = TestRng::new(8);
        for accel in meshes() {
            let (blocked, free) = compare::<avx2::Avx2>(&accel, &mut rng);
            assert!(blocked > 5 && free > 50, "{blocked} {free}");
        }
    }
}
