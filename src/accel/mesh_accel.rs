//! The bottom-level acceleration structure of a triangle mesh: an 8-wide BVH over packs of four
//! triangles, traversed nearest-child-first with a watertight triangle test.
//!
//! Build: a binned-SAH binary tree (see [`super::build`], parallel in its upper levels) whose leaf
//! cost counts triangles in packs of four, collapsed into the 8-wide nodes of [`super::wide`].
//! Leaves point at contiguous runs of triangle packs holding the vertex positions themselves (not
//! indices), so intersection never chases pointers into the mesh.
//!
//! Traversal (near child first, children that wait on the stack prefetched; any-hit is the same walk
//! stopping at the first hit) is written once, generic over its two leaf operations — the 8-box slab
//! test and the 4-triangle watertight test — which exist as explicit AVX2 kernels (chosen at run
//! time when the CPU has AVX2 and FMA) and as portable array code for every other target. Both give
//! bit-identical answers; the AVX2 ones are about 1.5 × faster (see `docs/bench-bvh-notes.md`).

use super::build::{build_binary, BinaryTree, BuildOptions, PrimRef};
use super::watertight::{RayShear, ScalarHit};
use super::wide::{
    self, avx2_available, leaf_range, leaf_reference, NodeKernels, Portable, WideNode,
    MAX_LEAF_ITEMS,
};
use super::Aabb;
use crate::geometry::TriangleMesh;
use crate::math::{Ray, Vec3};
use rayon::prelude::*;

mod packet;

/// Triangles per pack.
const PACK: usize = 4;

/// The build options used for meshes by default: 16 bins, leaves of at most 8 triangles, costs counted
/// in packs of 4.
pub const MESH_BUILD_OPTIONS: BuildOptions = BuildOptions {
    bins: 16,
    max_leaf_size: 8,
    block_shift: 2,
    traversal_cost: 1.0,
};

/// The closest hit of a ray with a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter of the hit (a distance when the direction is unit length).
    pub t: f32,
    /// Index of the triangle in `TriangleMesh::triangles`.
    pub triangle: u32,
    /// Barycentric weight of the triangle's vertex 1.
    pub u: f32,
    /// Barycentric weight of the triangle's vertex 2 (vertex 0 has `1 − u − v`).
    pub v: f32,
}

/// Four triangles, structure of arrays: `vertices[k][axis][lane]` is coordinate `axis` of vertex `k`
/// of the triangle in `lane`. A pack that is not full repeats its last triangle (a repeated hit at
/// the same distance changes nothing).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct TrianglePack {
    vertices: [[[f32; PACK]; 3]; 3],
    triangles: [u32; PACK],
}

/// The acceleration structure of one triangle mesh: an 8-wide SAH BVH with the triangles copied into
/// packs in leaf order. It does not borrow the mesh; hits name triangles by their index in it.
#[derive(Clone, Debug)]
pub struct MeshAccel {
    nodes: Vec<WideNode>,
    packs: Vec<TrianglePack>,
    bounds: Aabb,
    triangle_count: usize,
    use_avx2: bool,
}

/// The four-lane watertight test of a pack (see [`super::watertight`] for the scalar original, which
/// this follows operation for operation). Returns the lane of the nearest hit with `0 < t < t_max`;
/// with `ANY_HIT`, the lane of some hit and no distance or barycentrics (left zero).
#[inline(always)]
fn intersect_pack<const ANY_HIT: bool>(
    pack: &TrianglePack,
    s: &RayShear,
    t_max: f32,
) -> Option<(usize, ScalarHit)> {
    let mut sheared = [[[0.0f32; PACK]; 3]; 3];
    for (vertex, out) in pack.vertices.iter().zip(sheared.iter_mut()) {
        for lane in 0..PACK {
            let z = vertex[s.kz][lane] - s.origin[2];
            out[0][lane] = (vertex[s.kx][lane] - s.origin[0]) - s.sx * z;
            out[1][lane] = (vertex[s.ky][lane] - s.origin[1]) - s.sy * z;
            out[2][lane] = z;
        }
    }
    let [a, b, c] = &sheared;
    let mut u = [0.0f32; PACK];
    let mut v = [0.0f32; PACK];
    let mut w = [0.0f32; PACK];
    let mut any_zero = false;
    for lane in 0..PACK {
        u[lane] = c[0][lane] * b[1][lane] - c[1][lane] * b[0][lane];
        v[lane] = a[0][lane] * c[1][lane] - a[1][lane] * c[0][lane];
        w[lane] = b[0][lane] * a[1][lane] - b[1][lane] * a[0][lane];
        any_zero |= (u[lane] == 0.0) | (v[lane] == 0.0) | (w[lane] == 0.0);
    }
    if any_zero {
        // Rare: an edge function rounded to zero; decide its sign exactly.
        for lane in 0..PACK {
            u[lane] =
                super::watertight::edge_function(c[0][lane], c[1][lane], b[0][lane], b[1][lane]);
            v[lane] =
                super::watertight::edge_function(a[0][lane], a[1][lane], c[0][lane], c[1][lane]);
            w[lane] =
                super::watertight::edge_function(b[0][lane], b[1][lane], a[0][lane], a[1][lane]);
        }
    }
    let mut valid = 0u32;
    let mut t_scaled = [0.0f32; PACK];
    let mut det = [0.0f32; PACK];
    for lane in 0..PACK {
        let negative = (u[lane] < 0.0) | (v[lane] < 0.0) | (w[lane] < 0.0);
        let positive = (u[lane] > 0.0) | (v[lane] > 0.0) | (w[lane] > 0.0);
        det[lane] = u[lane] + v[lane] + w[lane];
        t_scaled[lane] = u[lane] * (s.sz * a[2][lane])
            + v[lane] * (s.sz * b[2][lane])
            + w[lane] * (s.sz * c[2][lane]);
        let sign = det[lane].to_bits() & 0x8000_0000;
        let t_signed = f32::from_bits(t_scaled[lane].to_bits() ^ sign);
        let det_abs = f32::from_bits(det[lane].to_bits() & 0x7fff_ffff);
        let inside = !(negative & positive) & (det[lane] != 0.0);
        let in_range = (t_signed > 0.0) & (t_signed < t_max * det_abs);
        valid |= ((inside & in_range) as u32) << lane;
    }
    if valid == 0 {
        return None;
    }
    if ANY_HIT {
        return Some((valid.trailing_zeros() as usize, ScalarHit::UNMEASURED));
    }
    let mut best_lane = valid.trailing_zeros() as usize;
    let mut best_t = t_scaled[best_lane] / det[best_lane];
    let mut rest = valid & (valid - 1);
    while rest != 0 {
        let lane = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let t = t_scaled[lane] / det[lane];
        if t < best_t {
            best_t = t;
            best_lane = lane;
        }
    }
    let inv_det = 1.0 / det[best_lane];
    Some((
        best_lane,
        ScalarHit {
            t: best_t,
            u: v[best_lane] * inv_det,
            v: w[best_lane] * inv_det,
        },
    ))
}

/// The triangle-pack test of traversal, beside the node test of [`NodeKernels`].
trait PackKernels: NodeKernels {
    /// See [`intersect_pack`].
    fn intersect_pack<const ANY_HIT: bool>(
        pack: &TrianglePack,
        shear: &RayShear,
        t_max: f32,
    ) -> Option<(usize, ScalarHit)>;
}

impl PackKernels for Portable {
    #[inline(always)]
    fn intersect_pack<const ANY_HIT: bool>(
        pack: &TrianglePack,
        shear: &RayShear,
        t_max: f32,
    ) -> Option<(usize, ScalarHit)> {
        intersect_pack::<ANY_HIT>(pack, shear, t_max)
    }
}

/// The pack test with explicit AVX2 intrinsics, operation for operation like the portable one (same
/// order, no fused multiply-add), so both give bit-identical results. Only called from functions
/// compiled with AVX2 and FMA enabled, into which it inlines.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    pub(super) use super::wide::avx2::Avx2;

    impl PackKernels for Avx2 {
        #[inline(always)]
        fn intersect_pack<const ANY_HIT: bool>(
            pack: &TrianglePack,
            shear: &RayShear,
            t_max: f32,
        ) -> Option<(usize, ScalarHit)> {
            // SAFETY: `Avx2` kernels are only reached through `MeshAccel::*_avx2`, which require AVX2.
            unsafe { intersect_pack_avx2::<ANY_HIT>(pack, shear, t_max) }
        }
    }

    #[inline(always)]
    unsafe fn intersect_pack_avx2<const ANY_HIT: bool>(
        pack: &TrianglePack,
        s: &RayShear,
        t_max: f32,
    ) -> Option<(usize, ScalarHit)> {
        let (ox, oy, oz) = (
            _mm_set1_ps(s.origin[0]),
            _mm_set1_ps(s.origin[1]),
            _mm_set1_ps(s.origin[2]),
        );
        let (sx, sy, sz) = (_mm_set1_ps(s.sx), _mm_set1_ps(s.sy), _mm_set1_ps(s.sz));
        let shear = |k: usize| {
            let v = &pack.vertices[k];
            let z = _mm_sub_ps(_mm_loadu_ps(v[s.kz].as_ptr()), oz);
            let x = _mm_sub_ps(
                _mm_sub_ps(_mm_loadu_ps(v[s.kx].as_ptr()), ox),
                _mm_mul_ps(sx, z),
            );
            let y = _mm_sub_ps(
                _mm_sub_ps(_mm_loadu_ps(v[s.ky].as_ptr()), oy),
                _mm_mul_ps(sy, z),
            );
            (x, y, z)
        };
        let (ax, ay, az) = shear(0);
        let (bx, by, bz) = shear(1);
        let (cx, cy, cz) = shear(2);
        let u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
        let v = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
        let w = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
        let zero = _mm_setzero_ps();
        let any_zero = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(u, zero), _mm_cmpeq_ps(v, zero)),
            _mm_cmpeq_ps(w, zero),
        );
        if _mm_movemask_ps(any_zero) != 0 {
            // Rare: an edge function rounded to zero; the portable path decides it exactly.
            return intersect_pack::<ANY_HIT>(pack, s, t_max);
        }
        let negative = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)),
            _mm_cmplt_ps(w, zero),
        );
        let positive = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)),
            _mm_cmpgt_ps(w, zero),
        );
        let det = _mm_add_ps(_mm_add_ps(u, v), w);
        let t_scaled = _mm_add_ps(
            _mm_add_ps(
                _mm_mul_ps(u, _mm_mul_ps(sz, az)),
                _mm_mul_ps(v, _mm_mul_ps(sz, bz)),
            ),
            _mm_mul_ps(w, _mm_mul_ps(sz, cz)),
        );
        let sign_bit = _mm_set1_ps(-0.0);
        let t_signed = _mm_xor_ps(t_scaled, _mm_and_ps(det, sign_bit));
        let det_abs = _mm_andnot_ps(sign_bit, det);
        let inside = _mm_andnot_ps(_mm_and_ps(negative, positive), _mm_cmpneq_ps(det, zero));
        let in_range = _mm_and_ps(
            _mm_cmpgt_ps(t_signed, zero),
            _mm_cmplt_ps(t_signed, _mm_mul_ps(_mm_set1_ps(t_max), det_abs)),
        );
        let valid = _mm_movemask_ps(_mm_and_ps(inside, in_range)) as u32;
        if valid == 0 {
            return None;
        }
        if ANY_HIT {
            return Some((valid.trailing_zeros() as usize, ScalarHit::UNMEASURED));
        }
        let mut t = [0.0f32; PACK];
        _mm_storeu_ps(t.as_mut_ptr(), _mm_div_ps(t_scaled, det));
        let mut best_lane = valid.trailing_zeros() as usize;
        let mut rest = valid & (valid - 1);
        while rest != 0 {
            let lane = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if t[lane] < t[best_lane] {
                best_lane = lane;
            }
        }
        let (mut vs, mut ws, mut dets) = ([0.0f32; PACK], [0.0f32; PACK], [0.0f32; PACK]);
        _mm_storeu_ps(vs.as_mut_ptr(), v);
        _mm_storeu_ps(ws.as_mut_ptr(), w);
        _mm_storeu_ps(dets.as_mut_ptr(), det);
        let inv_det = 1.0 / dets[best_lane];
        Some((
            best_lane,
            ScalarHit {
                t: t[best_lane],
                u: vs[best_lane] * inv_det,
                v: ws[best_lane] * inv_det,
            },
        ))
    }
}

impl MeshAccel {
    /// Builds the structure with [`MESH_BUILD_OPTIONS`]. Triangles with a non-finite vertex are left
    /// out (no ray can hit them). Panics if a triangle's index is out of range of `positions`.
    pub fn build(mesh: &TriangleMesh) -> MeshAccel {
        Self::build_with(mesh, &MESH_BUILD_OPTIONS)
    }

    /// [`MeshAccel::build`] with explicit options (`max_leaf_size` is capped at 32 triangles, the
    /// most a leaf reference can name).
    pub fn build_with(mesh: &TriangleMesh, options: &BuildOptions) -> MeshAccel {
        let options = BuildOptions {
            max_leaf_size: options.max_leaf_size.min(PACK * MAX_LEAF_ITEMS),
            ..*options
        };
        let positions = &mesh.positions;
        let prims: Vec<PrimRef> = mesh
            .triangles
            .par_iter()
            .enumerate()
            .filter_map(|(i, tri)| {
                let bounds = Aabb::from_points(tri.map(|k| positions[k as usize]));
                (bounds.min.is_finite() && bounds.max.is_finite())
                    .then(|| PrimRef::new(&bounds, i as u32))
            })
            .collect();
        let tree = build_binary(prims, &options);
        let mut accel = MeshAccel {
            nodes: Vec::new(),
            packs: Vec::new(),
            bounds: tree.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds),
            triangle_count: mesh.triangles.len(),
            use_avx2: avx2_available(),
        };
        if tree.nodes.is_empty() {
            return accel;
        }
        accel.nodes.reserve(tree.prims.len() / 8 + 1);
        accel.packs.reserve(tree.prims.len() / 2 + 1);
        let mut make_leaf = |at: usize| pack_leaf(&tree, at, mesh, &mut accel.packs);
        wide::collapse(&tree, &mut accel.nodes, &mut make_leaf);
        accel
    }

    /// The box around every triangle (empty for an empty mesh).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Bytes held by the nodes and triangle packs.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<WideNode>()
            + self.packs.len() * std::mem::size_of::<TrianglePack>()
    }

    /// Number of triangles of the mesh this was built from (including any left out as non-finite).
    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// Makes traversal use the portable kernels even where AVX2 is available, to compare the two
    /// (their answers are identical) or measure what the vector path gains.
    pub fn use_portable_kernels(&mut self) {
        self.use_avx2 = false;
    }

    /// Which traversal kernels run: `"avx2"` or `"portable"`.
    pub fn kernels(&self) -> &'static str {
        if self.use_avx2 {
            "avx2"
        } else {
            "portable"
        }
    }

    /// The closest hit with `0 < t < t_max`, if any.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { self.intersect_avx2(ray, t_max) };
        }
        self.intersect_kernel::<Portable>(ray, t_max)
    }

    /// True when anything blocks the ray within `0 < t < t_max`; stops at the first blocker found.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { self.occluded_avx2(ray, t_max) };
        }
        self.occluded_kernel::<Portable>(ray, t_max)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn intersect_avx2(&self, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        self.intersect_kernel::<avx2::Avx2>(ray, t_max)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn occluded_avx2(&self, ray: &Ray, t_max: f32) -> bool {
        self.occluded_kernel::<avx2::Avx2>(ray, t_max)
    }

    /// Asks for the memory of a leaf that will be visited soon: the cache lines of its triangle
    /// packs. (Measured, with the nodes' prefetch: +30 % incoherent closest-hit throughput on the
    /// dragon.)
    #[inline(always)]
    fn prefetch_leaf<K: NodeKernels>(&self, reference: u32) {
        let range = leaf_range(reference);
        let pack = self.packs.as_ptr().wrapping_add(range.start) as *const u8;
        K::prefetch(pack, range.len() * std::mem::size_of::<TrianglePack>());
    }

    #[inline(always)]
    fn intersect_kernel<K: PackKernels>(&self, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        self.traverse::<K, false>(ray, t_max)
    }

    /// Near-child-first traversal; with `ANY_HIT` it returns the first hit found instead of the
    /// closest.
    #[inline(always)]
    fn traverse<K: PackKernels, const ANY_HIT: bool>(
        &self,
        ray: &Ray,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let mut best = TriangleHit {
            t: t_max,
            triangle: u32::MAX,
            u: 0.0,
            v: 0.0,
        };
        // The shear is made at the first leaf: many rays never reach one.
        let mut shear: Option<RayShear> = None;
        wide::traverse::<K, ANY_HIT>(
            &self.nodes,
            ray,
            t_max,
            |reference| self.prefetch_leaf::<K>(reference),
            |reference, t_max| {
                let shear = shear.get_or_insert_with(|| RayShear::new(ray));
                let mut closest = None;
                for pack in &self.packs[leaf_range(reference)] {
                    let limit = closest.unwrap_or(t_max);
                    if let Some((lane, hit)) = K::intersect_pack::<ANY_HIT>(pack, shear, limit) {
                        best = TriangleHit {
                            t: hit.t,
                            triangle: pack.triangles[lane],
                            u: hit.u,
                            v: hit.v,
                        };
                        if ANY_HIT {
                            return Some(hit.t);
                        }
                        closest = Some(hit.t);
                    }
                }
                closest
            },
        )?;
        Some(best)
    }

    /// Any-hit traversal: the closest-hit traversal (the same near-first order, which finds front
    /// surfaces, the likeliest blockers, first) that stops at the first hit.
    #[inline(always)]
    fn occluded_kernel<K: PackKernels>(&self, ray: &Ray, t_max: f32) -> bool {
        self.traverse::<K, true>(ray, t_max).is_some()
    }
}

/// Packs the triangles of the binary leaf at arena index `at` into `packs`; returns the leaf
/// reference.
fn pack_leaf(
    tree: &BinaryTree,
    at: usize,
    mesh: &TriangleMesh,
    packs: &mut Vec<TrianglePack>,
) -> u32 {
    let leaf = tree.nodes[at];
    let refs = &tree.prims[leaf.right_or_first as usize..][..leaf.count as usize];
    let first = packs.len();
    for group in refs.chunks(PACK) {
        let mut pack = TrianglePack {
            vertices: [[[0.0; PACK]; 3]; 3],
            triangles: [0; PACK],
        };
        for lane in 0..PACK {
            let triangle = group[lane.min(group.len() - 1)].index();
            let corners = mesh.triangles[triangle as usize];
            for (k, &corner) in corners.iter().enumerate() {
                let p: Vec3 = mesh.positions[corner as usize];
                for axis in 0..3 {
                    pack.vertices[k][axis][lane] = p[axis];
                }
            }
            pack.triangles[lane] = triangle;
        }
        packs.push(pack);
    }
    leaf_reference(first, packs.len() - first)
}

#[cfg(test)]
mod tests {
    use super::super::build::MAX_DEPTH;
    use super::super::test_util::{grid_mesh, random_ray, triangle_soup, TestRng};
    use super::super::watertight::intersect_triangle;
    use super::*;

    /// Build presets every test runs through: the default, extreme bin counts and leaf sizes.
    const PRESETS: [BuildOptions; 4] = [
        MESH_BUILD_OPTIONS,
        BuildOptions {
            bins: 2,
            max_leaf_size: 1,
            block_shift: 0,
            traversal_cost: 1.0,
        },
        BuildOptions {
            bins: 32,
            max_leaf_size: 32,
            block_shift: 2,
            traversal_cost: 4.0,
        },
        BuildOptions {
            bins: 7,
            max_leaf_size: 3,
            block_shift: 0,
            traversal_cost: 0.25,
        },
    ];

    /// Every build preset, each with the vector kernels (where the CPU has them) and the portable ones.
    fn accels(mesh: &TriangleMesh) -> Vec<MeshAccel> {
        PRESETS
            .iter()
            .flat_map(|options| {
                let fast = MeshAccel::build_with(mesh, options);
                let mut portable = fast.clone();
                portable.use_portable_kernels();
                [fast, portable]
            })
            .collect()
    }

    fn brute_force(mesh: &TriangleMesh, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
        let shear = RayShear::new(ray);
        let mut best: Option<TriangleHit> = None;
        for (i, tri) in mesh.triangles.iter().enumerate() {
            let p = tri.map(|k| mesh.positions[k as usize]);
            let limit = best.map_or(t_max, |b| b.t);
            if let Some(hit) = intersect_triangle(&shear, p, limit) {
                best = Some(TriangleHit {
                    t: hit.t,
                    triangle: i as u32,
                    u: hit.u,
                    v: hit.v,
                });
            }
        }
        best
    }

    fn assert_agrees(mesh: &TriangleMesh, accel: &MeshAccel, ray: &Ray, t_max: f32) {
        let expected = brute_force(mesh, ray, t_max);
        let found = accel.intersect(ray, t_max);
        match (expected, found) {
            (None, None) => {}
            (Some(e), Some(f)) => {
                assert_eq!(e.t, f.t, "distance for {ray:?}");
                if e.triangle != f.triangle {
                    // a tie: the other triangle must be hit at exactly the same distance
                    let p = mesh.triangles[f.triangle as usize].map(|k| mesh.positions[k as usize]);
                    let again = intersect_triangle(&RayShear::new(ray), p, f32::INFINITY)
                        .expect("reported triangle is hit");
                    assert_eq!(again.t, f.t);
                } else {
                    assert_eq!((e.u, e.v), (f.u, f.v));
                }
            }
            (e, f) => panic!("brute force {e:?} but accel {f:?} for {ray:?}"),
        }
        assert_eq!(
            accel.occluded(ray, t_max),
            expected.is_some(),
            "occlusion for {ray:?}"
        );
    }

    #[test]
    fn agrees_with_brute_force_on_random_soups() {
        let mut rng = TestRng::new(7);
        for (count, size) in [(1, 0.5), (5, 0.3), (100, 0.2), (2000, 0.05)] {
            let mesh = triangle_soup(&mut rng, count, size);
            for accel in accels(&mesh) {
                assert_eq!(accel.triangle_count(), count);
                for _ in 0..300 {
                    let ray = random_ray(&mut rng);
                    let t_max = if rng.next_f32() < 0.3 {
                        rng.range(0.0, 3.0)
                    } else {
                        f32::INFINITY
                    };
                    assert_agrees(&mesh, &accel, &ray, t_max);
                }
            }
        }
    }

    #[test]
    fn vector_and_portable_kernels_answer_bit_for_bit_alike() {
        let mut rng = TestRng::new(11);
        let mesh = triangle_soup(&mut rng, 5000, 0.04);
        let fast = MeshAccel::build(&mesh);
        let mut portable = fast.clone();
        portable.use_portable_kernels();
        for _ in 0..5000 {
            let ray = random_ray(&mut rng);
            assert_eq!(
                fast.intersect(&ray, f32::INFINITY),
                portable.intersect(&ray, f32::INFINITY)
            );
            assert_eq!(fast.occluded(&ray, 1.0), portable.occluded(&ray, 1.0));
        }
    }

    /// Rays at shared vertices and at points on shared edges of a grid must always hit: any miss is a
    /// crack. (On the bumpy grids the rays stay within 22° of vertical, steeper than any facet, so no
    /// shared edge is a silhouette that a ray could legitimately graze past.)
    #[test]
    fn rays_through_shared_edges_and_vertices_never_slip_through() {
        let mut rng = TestRng::new(3);
        let bumpy = |i: u32, j: u32| ((i * 7 + j * 13) % 5) as f32 * 0.3;
        let flat = |_, _| 0.0f32;
        for (offset, height, spread) in [
            (0.0f32, &flat as &dyn Fn(u32, u32) -> f32, 1.0),
            (-4.0, &bumpy, 0.4),
            (1000.0, &bumpy, 0.4),
        ] {
            let n = 8;
            let mesh = grid_mesh(n, offset, height);
            for accel in accels(&mesh) {
                let mut targets = Vec::new();
                for j in 1..n {
                    for i in 1..n {
                        // interior vertex, and points along the edges leaving it
                        let at = (j * (n + 1) + i) as usize;
                        targets.push(mesh.positions[at]);
                        // diagonals alternate with the cell parity: only even vertices have one
                        let diagonal = if (i + j) % 2 == 0 {
                            at + n as usize + 2
                        } else {
                            at + 1
                        };
                        for neighbour in [at + 1, at + (n + 1) as usize, diagonal] {
                            let s = rng.range(0.0, 1.0);
                            targets.push(mesh.positions[at].lerp(mesh.positions[neighbour], s));
                        }
                    }
                }
                for target in targets {
                    for _ in 0..4 {
                        let height = rng.range(2.0, 30.0);
                        let lateral = spread * height;
                        let above = Vec3::new(
                            rng.range(-lateral, lateral),
                            rng.range(-lateral, lateral),
                            height,
                        );
                        let origin = target + if rng.next_f32() < 0.5 { above } else { -above };
                        let ray = Ray::new(origin, target - origin);
                        assert!(
                            accel.intersect(&ray, f32::INFINITY).is_some(),
                            "crack at {target:?} from {origin:?}"
                        );
                        assert!(accel.occluded(&ray, f32::INFINITY));
                    }
                    // straight down, axis-parallel
                    let ray = Ray::new(target + Vec3::Z * 5.0, -Vec3::Z);
                    let hit = accel
                        .intersect(&ray, f32::INFINITY)
                        .expect("vertical ray hits");
                    assert!((hit.t - 5.0).abs() < 1e-3 * (1.0 + offset.abs()), "{hit:?}");
                }
            }
        }
    }

    #[test]
    fn axis_parallel_rays_agree_with_brute_force() {
        let mut rng = TestRng::new(5);
        // An axis-aligned grid puts many box planes exactly where rays start.
        let mesh = grid_mesh(6, 0.0, |i, j| ((i + j) % 2) as f32);
        let soup = triangle_soup(&mut rng, 300, 0.3);
        for mesh in [mesh, soup] {
            for accel in accels(&mesh) {
                for _ in 0..200 {
                    let axis = (rng.next_u64() % 3) as usize;
                    let mut direction = Vec3::ZERO;
                    direction[axis] = if rng.next_f32() < 0.5 { -1.0 } else { 1.0 };
                    if rng.next_f32() < 0.3 {
                        direction = -direction; // also tests -0.0 components after negation
                    }
                    // origins on grid lines and vertices (exactly on box planes) or random
                    let mut origin = rng.point_in(Vec3::splat(-1.0), Vec3::splat(7.0));
                    if rng.next_f32() < 0.5 {
                        origin = origin.round();
                    }
                    origin[axis] = if direction[axis] > 0.0 { -3.0 } else { 10.0 };
                    assert_agrees(&mesh, &accel, &Ray::new(origin, direction), f32::INFINITY);
                }
            }
        }
    }

    #[test]
    fn empty_mesh_has_no_hits_and_empty_bounds() {
        let accel = MeshAccel::build(&TriangleMesh::default());
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(accel.intersect(&ray, f32::INFINITY).is_none());
        assert!(!accel.occluded(&ray, f32::INFINITY));
        assert!(accel.bounds().is_empty());
        assert_eq!((accel.triangle_count(), accel.memory_bytes()), (0, 0));
    }

    /// NaN rays pass every slab test; they must end (no empty slot taken) and hit nothing.
    #[test]
    fn nan_rays_terminate_without_hits() {
        let mesh = grid_mesh(40, 0.0, |i, j| ((i * 7 + j * 3) % 5) as f32 * 0.1);
        for accel in accels(&mesh) {
            for ray in [
                Ray::new(Vec3::splat(f32::NAN), Vec3::Z),
                Ray::new(Vec3::ZERO, Vec3::new(0.0, f32::NAN, 1.0)),
            ] {
                assert!(accel.intersect(&ray, f32::INFINITY).is_none());
                assert!(!accel.occluded(&ray, f32::INFINITY));
            }
        }
    }

    #[test]
    fn single_triangle_hit_has_the_analytic_distance_and_barycentrics() {
        let mesh = TriangleMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(2.0, 0.0, 1.0),
                Vec3::new(0.0, 2.0, 1.0),
            ],
            triangles: vec![[0, 1, 2]],
            ..Default::default()
        };
        for accel in accels(&mesh) {
            let ray = Ray::new(Vec3::new(0.5, 1.0, -1.0), Vec3::new(0.0, 0.0, 4.0));
            let hit = accel.intersect(&ray, f32::INFINITY).unwrap();
            assert_eq!((hit.t, hit.triangle), (0.5, 0));
            assert!(
                (hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6,
                "{hit:?}"
            );
            assert!(accel.intersect(&ray, 0.5).is_none(), "t_max is exclusive");
            assert!(accel.occluded(&ray, 0.6) && !accel.occluded(&ray, 0.4));
            assert_eq!(
                accel.bounds(),
                Aabb::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 2.0, 1.0))
            );
        }
    }

    #[test]
    fn coincident_triangles_build_and_are_found() {
        let mut positions = Vec::new();
        for _ in 0..1000 {
            positions.extend([
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ]);
        }
        let triangles = (0..1000u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        let mesh = TriangleMesh {
            positions,
            triangles,
            ..Default::default()
        };
        for accel in accels(&mesh) {
            let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
            let hit = accel.intersect(&ray, f32::INFINITY).unwrap();
            assert_eq!(hit.t, 1.0);
            assert!(accel.occluded(&ray, 2.0));
            assert_agrees(
                &mesh,
                &accel,
                &Ray::new(Vec3::new(0.7, 0.7, 1.0), -Vec3::Z),
                f32::INFINITY,
            );
        }
    }

    #[test]
    fn non_finite_triangles_are_left_out() {
        let mesh = TriangleMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(f32::NAN, 0.0, 0.0)],
            triangles: vec![[0, 1, 3], [0, 1, 2]],
            ..Default::default()
        };
        let accel = MeshAccel::build(&mesh);
        let hit = accel
            .intersect(&Ray::new(Vec3::new(0.1, 0.1, 1.0), -Vec3::Z), f32::INFINITY)
            .unwrap();
        assert_eq!(hit.triangle, 1);
        assert_eq!(accel.triangle_count(), 2);
    }

    /// Exponentially spaced slivers tempt SAH into peeling one triangle per level; the depth bound
    /// must hold and traversal must stay correct (a deeper tree would overflow the fixed stack).
    #[test]
    fn deep_pathological_mesh_stays_within_the_stack_bound() {
        let count = 200_000u32;
        let mut positions = Vec::new();
        for i in 0..count {
            let x = 1.0001f32.powi(i as i32) - 1.0;
            positions.extend([
                Vec3::new(x, 0.0, 0.0),
                Vec3::new(x, 1.0, 0.0),
                Vec3::new(x, 0.0, 1.0),
            ]);
        }
        let triangles = (0..count).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let mesh = TriangleMesh {
            positions,
            triangles,
            ..Default::default()
        };
        let accel = MeshAccel::build(&mesh);
        assert!(wide::depth(&accel.nodes, 0) <= MAX_DEPTH);
        let mut rng = TestRng::new(9);
        for _ in 0..20 {
            let origin = Vec3::new(-1.0, rng.range(0.0, 0.4), rng.range(0.0, 0.4));
            let ray = Ray::new(
                origin,
                Vec3::new(1.0, rng.range(-0.01, 0.01), rng.range(-0.01, 0.01)),
            );
            assert_agrees(&mesh, &accel, &ray, f32::INFINITY);
        }
    }
}
