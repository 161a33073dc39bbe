//! Bounding volume hierarchy over boxes, traversed with a caller-supplied primitive test.
//!
//! The scene levels (the top level, groups) use it over their objects: an 8-wide BVH (the nodes of
//! [`super::wide`]) whose leaves hold single primitives, so one vector slab test decides which of
//! eight objects a ray enters and only those are intersected, nearest box first.

use super::build::{build_binary, BuildOptions, PrimRef};
use super::packet::{self, PACKET};
use super::packet_closest;
use super::wide::{
    self, avx2_available, leaf_range, leaf_reference, NodeKernels, Portable, WideNode,
};
use super::Aabb;
use crate::math::Ray;

/// An 8-wide BVH over a set of primitive boxes, built with the binned surface area heuristic.
///
/// No root-to-leaf path is deeper than 64 nodes (the build falls back to median splits before that),
/// so traversal uses a fixed stack that cannot overflow.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<WideNode>,
    indices: Vec<u32>,
    use_avx2: bool,
}

/// Primitives per leaf at most with [`BuildOptions::OBJECTS`] (and at most 8 with any options).
pub const LEAF_SIZE: usize = BuildOptions::OBJECTS.max_leaf_size;

impl Bvh {
    /// Builds the hierarchy over `bounds`; primitive `i` is the one with box `bounds[i]`. Boxes that
    /// are empty or not finite are left out (nothing can hit them).
    pub fn build(bounds: &[Aabb]) -> Self {
        Self::build_with(bounds, &BuildOptions::OBJECTS)
    }

    /// [`Bvh::build`] with explicit build options ([`BuildOptions::OBJECTS`] by default, whose leaves
    /// hold [`LEAF_SIZE`] primitive; `max_leaf_size` is capped at 8).
    pub fn build_with(bounds: &[Aabb], options: &BuildOptions) -> Self {
        let options = BuildOptions {
            max_leaf_size: options.max_leaf_size.min(wide::MAX_LEAF_ITEMS),
            ..*options
        };
        let prims: Vec<PrimRef> = bounds
            .iter()
            .enumerate()
            .filter(|(_, b)| !b.is_empty() && b.min.is_finite() && b.max.is_finite())
            .map(|(i, b)| PrimRef::new(b, i as u32))
            .collect();
        let tree = build_binary(prims, &options);
        let mut nodes = Vec::with_capacity(tree.prims.len() / 4 + 1);
        let mut make_leaf = |at: usize| {
            let leaf = tree.nodes[at];
            leaf_reference(leaf.right_or_first as usize, leaf.count as usize)
        };
        wide::collapse(&tree, &mut nodes, &mut make_leaf);
        let indices = tree.prims.iter().map(|p| p.index()).collect();
        Bvh {
            nodes,
            indices,
            use_avx2: avx2_available(),
        }
    }

    /// The box around everything, empty when there are no primitives.
    pub fn bounds(&self) -> Aabb {
        let Some(root) = self.nodes.first() else {
            return Aabb::EMPTY;
        };
        (0..wide::WIDTH)
            .filter(|&slot| root.is_used(slot))
            .map(|slot| root.child_bounds(slot))
            .fold(Aabb::EMPTY, |a, b| a.union(&b))
    }

    /// True when traversal takes the AVX2 kernels (chosen when the BVH was built).
    #[inline]
    pub fn uses_avx2(&self) -> bool {
        self.use_avx2
    }

    /// Bytes held by the nodes and index list.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<WideNode>() + self.indices.len() * 4
    }

    /// Finds the closest hit: `intersect(primitive, t_max)` returns the primitive's hit distance
    /// when it is closer than `t_max` (the closure records whatever else it needs). Returns the
    /// distance of the closest hit found, or `t_max` when nothing was hit.
    #[inline]
    pub fn closest_hit(
        &self,
        ray: &Ray,
        t_max: f32,
        intersect: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { self.closest_hit_avx2(ray, t_max, intersect) };
        }
        self.traverse::<Portable, false>(ray, t_max, intersect)
            .unwrap_or(t_max)
    }

    /// True as soon as `occludes(primitive, t_max)` reports a hit: the any-hit query for shadow
    /// rays, which stops at the first blocker.
    #[inline]
    pub fn any_hit(&self, ray: &Ray, t_max: f32, occludes: impl FnMut(u32, f32) -> bool) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: as above.
            return unsafe { self.any_hit_avx2(ray, t_max, occludes) };
        }
        self.any_hit_with::<Portable>(ray, t_max, occludes)
    }

    /// The any-hit query for a packet of rays ([`super::packet`]): `occludes(primitive, lanes)`
    /// returns the lanes among `lanes` that the primitive blocks (lane `i` is `rays[i]` within
    /// `t_max[i]`). Returns the blocked lanes of `lanes`, each exactly as [`Bvh::any_hit`] would
    /// answer for that ray alone with the same test.
    #[inline]
    pub fn any_hit_packet(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
        occludes: impl FnMut(u32, u32) -> u32,
    ) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: as above.
            return unsafe { self.any_hit_packet_avx2(rays, t_max, lanes, occludes) };
        }
        self.any_hit_packet_with::<Portable>(rays, t_max, lanes, occludes)
    }

    /// The closest-hit query for a packet of rays (`accel::packet_closest`):
    /// `intersect(primitive, lanes, closest)` tests the primitive for the lanes among `lanes` and
    /// lowers `closest[i]` to lane `i`'s hit where it is nearer (lane `i` is `rays[i]`, whose
    /// `t_max` is `closest[i]` on entry). Every lane ends exactly as [`Bvh::closest_hit`] on its
    /// ray alone would, having tested the same primitives in the same order; lanes that test the
    /// same primitive at the same time are tested together.
    #[inline]
    pub fn closest_hit_packet(
        &self,
        rays: &[Ray; PACKET],
        closest: &mut [f32; PACKET],
        lanes: u32,
        intersect: impl FnMut(u32, u32, &mut [f32; PACKET]),
    ) {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: as above.
            return unsafe { self.closest_hit_packet_avx2(rays, closest, lanes, intersect) };
        }
        self.closest_hit_packet_with::<Portable>(rays, closest, lanes, intersect)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn closest_hit_packet_avx2(
        &self,
        rays: &[Ray; PACKET],
        closest: &mut [f32; PACKET],
        lanes: u32,
        intersect: impl FnMut(u32, u32, &mut [f32; PACKET]),
    ) {
        self.closest_hit_packet_with::<wide::avx2::Avx2>(rays, closest, lanes, intersect)
    }

    /// [`Bvh::closest_hit_packet`] with the node kernels `K`; a leaf's primitives are tested in
    /// order, as [`Bvh::closest_hit`] tests them.
    #[inline(always)]
    pub(super) fn closest_hit_packet_with<K: NodeKernels>(
        &self,
        rays: &[Ray; PACKET],
        closest: &mut [f32; PACKET],
        lanes: u32,
        mut intersect: impl FnMut(u32, u32, &mut [f32; PACKET]),
    ) {
        packet_closest::closest_hit::<K>(
            &self.nodes,
            rays,
            closest,
            lanes,
            |reference, lanes, closest| {
                for &prim in &self.indices[leaf_range(reference)] {
                    intersect(prim, lanes, closest);
                }
            },
        )
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn any_hit_packet_avx2(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
        occludes: impl FnMut(u32, u32) -> u32,
    ) -> u32 {
        self.any_hit_packet_with::<wide::avx2::Avx2>(rays, t_max, lanes, occludes)
    }

    /// [`Bvh::any_hit_packet`] with the node kernels `K`; a leaf's primitives are tested in order
    /// until every lane that entered it is blocked.
    #[inline(always)]
    pub(super) fn any_hit_packet_with<K: NodeKernels>(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u32,
        mut occludes: impl FnMut(u32, u32) -> u32,
    ) -> u32 {
        packet::any_hit::<K>(&self.nodes, rays, t_max, lanes, |reference, lanes| {
            let mut open = lanes;
            for &prim in &self.indices[leaf_range(reference)] {
                open &= !occludes(prim, open);
                if open == 0 {
                    break;
                }
            }
            lanes & !open
        })
    }

    /// The single-ray closest-hit query with the node kernels `K` (for comparing with packets).
    #[cfg(test)]
    pub(super) fn closest_hit_single_with<K: NodeKernels>(
        &self,
        ray: &Ray,
        t_max: f32,
        intersect: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        self.traverse::<K, false>(ray, t_max, intersect)
            .unwrap_or(t_max)
    }

    /// The single-ray any-hit query with the node kernels `K` (for comparing kernels and packets).
    #[cfg(test)]
    pub(super) fn any_hit_single_with<K: NodeKernels>(
        &self,
        ray: &Ray,
        t_max: f32,
        occludes: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        self.any_hit_with::<K>(ray, t_max, occludes)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn closest_hit_avx2(
        &self,
        ray: &Ray,
        t_max: f32,
        intersect: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        self.traverse::<wide::avx2::Avx2, false>(ray, t_max, intersect)
            .unwrap_or(t_max)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn any_hit_avx2(
        &self,
        ray: &Ray,
        t_max: f32,
        occludes: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        self.any_hit_with::<wide::avx2::Avx2>(ray, t_max, occludes)
    }

    #[inline(always)]
    fn any_hit_with<K: NodeKernels>(
        &self,
        ray: &Ray,
        t_max: f32,
        mut occludes: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        self.traverse::<K, true>(ray, t_max, |prim, t_max| {
            occludes(prim, t_max).then_some(t_max)
        })
        .is_some()
    }

    /// The traversal of [`wide::traverse`] with leaves holding runs of primitive indices.
    #[inline(always)]
    fn traverse<K: NodeKernels, const ANY_HIT: bool>(
        &self,
        ray: &Ray,
        t_max: f32,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<f32> {
        wide::traverse::<K, ANY_HIT>(
            &self.nodes,
            ray,
            t_max,
            |_| {},
            |reference, t_max| {
                let mut closest = None;
                for &prim in &self.indices[leaf_range(reference)] {
                    if let Some(t) = test(prim, closest.unwrap_or(t_max)) {
                        if ANY_HIT {
                            return Some(t);
                        }
                        closest = Some(closest.map_or(t, |c: f32| c.min(t)));
                    }
                }
                closest
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::super::build::MAX_DEPTH;
    use super::*;
    use crate::math::Vec3;

    fn unit_boxes(n: usize) -> Vec<Aabb> {
        (0..n)
            .map(|i| {
                let c = Vec3::new(
                    (i % 7) as f32 * 3.0,
                    (i / 7 % 5) as f32 * 3.0,
                    (i / 35) as f32 * 3.0,
                );
                Aabb::new(c - 0.5, c + 0.5)
            })
            .collect()
    }

    #[test]
    fn closest_hit_agrees_with_brute_force() {
        let boxes = unit_boxes(200);
        let bvh = Bvh::build(&boxes);
        for k in 0..50 {
            let origin = Vec3::new(-5.0, k as f32 * 0.31, (k % 9) as f32 * 0.7);
            let dir = Vec3::new(1.0, 0.05 * (k % 5) as f32, 0.03 * (k % 3) as f32).normalize();
            let ray = Ray::new(origin, dir);
            let inv = dir.recip();
            let brute = boxes
                .iter()
                .filter_map(|b| b.hit_distance(origin, inv, f32::INFINITY))
                .fold(f32::INFINITY, f32::min);
            let found = bvh.closest_hit(&ray, f32::INFINITY, |p, t_max| {
                boxes[p as usize].hit_distance(origin, inv, t_max)
            });
            assert_eq!(found, brute);
            let any = bvh.any_hit(&ray, f32::INFINITY, |p, t_max| {
                boxes[p as usize].hit_distance(origin, inv, t_max).is_some()
            });
            assert_eq!(any, brute.is_finite());
        }
    }

    /// Random boxes of random sizes, random rays, every build preset, vector and portable kernels:
    /// the closest box and occlusion agree with testing every box.
    #[test]
    fn agrees_with_brute_force_for_random_boxes_and_presets() {
        use crate::accel::test_util::{random_ray, TestRng};
        let presets = [
            BuildOptions::OBJECTS,
            BuildOptions {
                bins: 2,
                max_leaf_size: 1,
                block_shift: 0,
                traversal_cost: 1.0,
            },
            BuildOptions {
                bins: 32,
                max_leaf_size: 16,
                block_shift: 2,
                traversal_cost: 0.1,
            },
        ];
        let mut rng = TestRng::new(21);
        for count in [1, 3, 50, 1000] {
            let boxes: Vec<Aabb> = (0..count)
                .map(|_| {
                    let c = rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0));
                    let e = rng.point_in(Vec3::ZERO, Vec3::splat(0.2));
                    Aabb::new(c - e, c + e)
                })
                .collect();
            for options in &presets {
                let fast = Bvh::build_with(&boxes, options);
                let portable = Bvh {
                    use_avx2: false,
                    ..fast.clone()
                };
                for _ in 0..200 {
                    let ray = random_ray(&mut rng);
                    let inv = ray.direction.recip();
                    let brute = boxes
                        .iter()
                        .filter_map(|b| b.hit_distance(ray.origin, inv, f32::INFINITY))
                        .fold(f32::INFINITY, f32::min);
                    for bvh in [&fast, &portable] {
                        let found = bvh.closest_hit(&ray, f32::INFINITY, |p, t_max| {
                            boxes[p as usize]
                                .hit_distance(ray.origin, inv, t_max)
                                .filter(|&t| t < t_max)
                        });
                        assert_eq!(found, brute);
                        let any = bvh.any_hit(&ray, f32::INFINITY, |p, t_max| {
                            boxes[p as usize]
                                .hit_distance(ray.origin, inv, t_max)
                                .is_some()
                        });
                        assert_eq!(any, brute.is_finite());
                    }
                }
            }
        }
    }

    #[test]
    fn coincident_boxes_get_small_leaves_and_are_all_reachable() {
        let boxes = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 100];
        let bvh = Bvh::build(&boxes);
        assert!(bvh
            .nodes
            .iter()
            .flat_map(|n| n
                .children
                .iter()
                .zip(0..)
                .filter(|&(_, slot)| n.is_used(slot)))
            .filter(|(&child, _)| child & wide::LEAF_BIT != 0)
            .all(|(&child, _)| leaf_range(child).len() <= LEAF_SIZE));
        let mut visited = 0;
        bvh.closest_hit(
            &Ray::new(Vec3::splat(0.5), Vec3::X),
            f32::INFINITY,
            |_, _| {
                visited += 1;
                None
            },
        );
        assert_eq!(visited, 100);
    }

    #[test]
    fn deep_inputs_respect_the_depth_bound() {
        let boxes: Vec<Aabb> = (0..100_000)
            .map(|i| {
                let x = 1.0002f32.powi(i) - 1.0;
                Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x, 1.0, 1.0))
            })
            .collect();
        let bvh = Bvh::build_with(
            &boxes,
            &BuildOptions {
                max_leaf_size: 1,
                ..BuildOptions::OBJECTS
            },
        );
        assert!(wide::depth(&bvh.nodes, 0) <= MAX_DEPTH);
        let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X);
        let inv = ray.direction.recip();
        let t = bvh.closest_hit(&ray, f32::INFINITY, |p, t_max| {
            boxes[p as usize].hit_distance(ray.origin, inv, t_max)
        });
        assert_eq!(t, 1.0);
    }

    #[test]
    fn empty_bvh_has_no_hits() {
        let bvh = Bvh::build(&[]);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(bvh.closest_hit(&ray, 10.0, |_, _| Some(1.0)), 10.0);
        assert!(!bvh.any_hit(&ray, 10.0, |_, _| true));
    }

    /// A ray with a NaN coordinate passes the slab test of every box; traversal must still visit
    /// only real children, each once (an empty slot points nowhere: taking it would loop).
    #[test]
    fn nan_rays_visit_each_primitive_at_most_once() {
        let boxes = unit_boxes(500);
        let fast = Bvh::build(&boxes);
        let portable = Bvh {
            use_avx2: false,
            ..fast.clone()
        };
        for ray in [
            Ray::new(Vec3::splat(f32::NAN), Vec3::X),
            Ray::new(Vec3::ZERO, Vec3::new(f32::NAN, 1.0, 0.0)),
        ] {
            for bvh in [&fast, &portable] {
                let mut visits = vec![0u32; boxes.len()];
                bvh.closest_hit(&ray, f32::INFINITY, |p, _| {
                    visits[p as usize] += 1;
                    None
                });
                assert!(visits.iter().all(|&v| v <= 1));
                assert!(!bvh.any_hit(&ray, f32::INFINITY, |_, _| false));
            }
        }
    }
}
