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

mod huge;
mod packet;
mod stream;

#[cfg(test)]
pub(crate) use stream::FORCE_STREAMS;
pub use stream::{STREAM_MIN_BYTES, STREAM_WALKS};

use huge::HugeArray;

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

impl TriangleHit {
    /// The record a traversal starts from, before any hit: read only once a hit has replaced it.
    #[inline(always)]
    fn unfound(t_max: f32) -> TriangleHit {
        TriangleHit {
            t: t_max,
            triangle: u32::MAX,
            u: 0.0,
            v: 0.0,
        }
    }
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

/// What [`MeshAccel::expected_tests`] reports: the surface-area heuristic's expected tests per ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExpectedTests {
    /// Wide-node tests (eight boxes each), the root's included.
    pub node_tests: f64,
    /// Triangle-pack tests (four triangles each).
    pub pack_tests: f64,
}

/// The acceleration structure of one triangle mesh: an 8-wide SAH BVH with the triangles copied into
/// packs in leaf order. It does not borrow the mesh; hits name triangles by their index in it.
#[derive(Clone, Debug)]
pub struct MeshAccel {
    nodes: HugeArray<WideNode>,
    packs: HugeArray<TrianglePack>,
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
            nodes: HugeArray::from_vec(Vec::new()),
            packs: HugeArray::from_vec(Vec::new()),
            bounds: tree.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds),
            triangle_count: mesh.triangles.len(),
            use_avx2: avx2_available(),
        };
        if tree.nodes.is_empty() {
            return accel;
        }
        // The collapse only numbers the packs (one job per pack, in the order the serial packing
        // appended them); the packs themselves, which gather vertices from all over the mesh, are
        // then written in parallel, each straight into its place. Both arrays of a large mesh go
        // onto huge pages (see `huge`).
        let mut nodes = Vec::with_capacity(tree.prims.len() / 8 + 1);
        let mut jobs: Vec<PackJob> = Vec::with_capacity(tree.prims.len() / 2 + 1);
        let mut make_leaf = |at: usize| plan_leaf(&tree, at, &mut jobs);
        wide::collapse(&tree, &mut nodes, &mut make_leaf);
        accel.nodes = HugeArray::from_vec(nodes);
        accel.packs = HugeArray::from_fn_par(jobs.len(), PACKS_PER_TASK, |k| {
            make_pack(&tree, jobs[k], mesh)
        });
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

    /// The tree's quality as the surface-area heuristic measures it: how many node tests and
    /// triangle-pack tests a ray costs on average, for rays whose lines are spread uniformly over
    /// those that meet the root box (such a line meets a box inside it with the probability of
    /// their surface areas' ratio). No ray stops early here, so real rays, which end at their
    /// first hit or `t_max`, do fewer. Deterministic, unlike timings: a way to compare builds.
    pub fn expected_tests(&self) -> ExpectedTests {
        let root = self.bounds.surface_area() as f64;
        let mut expected = ExpectedTests {
            node_tests: if self.nodes.is_empty() { 0.0 } else { 1.0 },
            pack_tests: 0.0,
        };
        if !root.is_finite() || root <= 0.0 {
            return expected;
        }
        for node in self.nodes.iter() {
            for slot in (0..wide::WIDTH).filter(|&slot| node.is_used(slot)) {
                let share = node.child_bounds(slot).surface_area() as f64 / root;
                let child = node.children[slot];
                if child & wide::LEAF_BIT == 0 {
                    expected.node_tests += share;
                } else {
                    expected.pack_tests += share * leaf_range(child).len() as f64;
                }
            }
        }
        expected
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
        K::prefetch(self.packs.as_ptr().wrapping_add(range.start), range.len());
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
        let mut best = TriangleHit::unfound(t_max);
        // The shear is made at the first leaf: many rays never reach one.
        let mut shear: Option<RayShear> = None;
        wide::traverse::<K, ANY_HIT>(
            &self.nodes,
            ray,
            t_max,
            |reference| self.prefetch_leaf::<K>(reference),
            |reference, t_max| {
                self.test_leaf::<K, ANY_HIT>(reference, t_max, ray, &mut shear, &mut best)
            },
        )?;
        Some(best)
    }

    /// Tests the packs of leaf `reference` for `ray` within `t_max`, making its shear on first
    /// use; records the nearest hit in `best` and returns its distance (with `ANY_HIT`, the
    /// first hit found).
    #[inline(always)]
    fn test_leaf<K: PackKernels, const ANY_HIT: bool>(
        &self,
        reference: u32,
        t_max: f32,
        ray: &Ray,
        shear: &mut Option<RayShear>,
        best: &mut TriangleHit,
    ) -> Option<f32> {
        let shear = shear.get_or_insert_with(|| RayShear::new(ray));
        let mut closest = None;
        for pack in &self.packs[leaf_range(reference)] {
            let limit = closest.unwrap_or(t_max);
            if let Some((lane, hit)) = K::intersect_pack::<ANY_HIT>(pack, shear, limit) {
                *best = TriangleHit {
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
    }

    /// Any-hit traversal: the closest-hit traversal (the same near-first order, which finds front
    /// surfaces, the likeliest blockers, first) that stops at the first hit.
    #[inline(always)]
    fn occluded_kernel<K: PackKernels>(&self, ray: &Ray, t_max: f32) -> bool {
        self.traverse::<K, true>(ray, t_max).is_some()
    }
}

/// Packs handed to one rayon task at least: a pack costs about as much as a task switch.
const PACKS_PER_TASK: usize = 1024;

/// One triangle pack to make: the `chunk`-th group of [`PACK`] references of the binary leaf at
/// arena index `leaf`.
#[derive(Clone, Copy)]
struct PackJob {
    leaf: u32,
    chunk: u32,
}

/// Plans the packs of the binary leaf at arena index `at` (appended to `jobs`, whose length is the
/// index of the next pack); returns the leaf reference.
fn plan_leaf(tree: &BinaryTree, at: usize, jobs: &mut Vec<PackJob>) -> u32 {
    let first = jobs.len();
    let packs = (tree.nodes[at].count as usize).div_ceil(PACK);
    jobs.extend((0..packs as u32).map(|chunk| PackJob {
        leaf: at as u32,
        chunk,
    }));
    leaf_reference(first, packs)
}

/// The triangle pack a [`PackJob`] names. A pack that is not full repeats its last triangle.
fn make_pack(tree: &BinaryTree, job: PackJob, mesh: &TriangleMesh) -> TrianglePack {
    let leaf = tree.nodes[job.leaf as usize];
    let refs = &tree.prims[leaf.right_or_first as usize..][..leaf.count as usize];
    let group = &refs[job.chunk as usize * PACK..];
    pack_of(&group[..group.len().min(PACK)], mesh)
}

/// The pack of up to [`PACK`] triangles `group` (non-empty); a short group repeats its last one.
fn pack_of(group: &[PrimRef], mesh: &TriangleMesh) -> TrianglePack {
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
    pack
}

#[cfg(test)]
mod tests;
