//! Binned surface-area-heuristic construction of a binary BVH, shared by [`super::Bvh`] and
//! [`super::MeshAccel`].
//!
//! The builder works on [`PrimRef`]s (a primitive's box and index) that it reorders in place, and
//! writes nodes into a preallocated arena: a node over `k` primitives owns the `2k − 1` slots starting
//! at its own index, its left child sits right after it and its right child `2·k_left` slots later.
//! Disjoint subtrees therefore write disjoint slices, so the two halves of a large node are built in
//! parallel (`rayon::join`) without locks or merging; unused slots (under leaves holding more than one
//! primitive) are left as holes that the final flattening passes skip.
//!
//! Depth is bounded by construction: once `depth + ⌈log₂ count⌉` would reach [`MAX_DEPTH`] the
//! builder stops trusting SAH and splits at the object median, which halves the count at every level,
//! so no path is ever longer than `MAX_DEPTH` nodes and fixed traversal stacks cannot overflow.

use super::Aabb;
use glam::{Vec3A, Vec4};
use rayon::prelude::*;

/// No root-to-leaf path of a built tree has more than this many inner nodes.
pub(crate) const MAX_DEPTH: usize = 64;

/// Nodes with more primitives than this build their two subtrees on separate rayon tasks.
const PARALLEL_THRESHOLD: usize = 4096;

/// Nodes with more primitives than this also bin them in parallel, in chunks of this size.
const PARALLEL_BINNING_CHUNK: usize = 65_536;

/// Most bins any build may ask for.
pub(crate) const MAX_BINS: usize = 32;
const _: () = assert!(MAX_BINS.is_power_of_two());

/// A primitive as the builder sees it: its box and its index in the caller's list, in two SIMD
/// vectors (the index rides in the `w` lane of the lower corner, as raw bits).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PrimRef {
    lower: Vec4,
    upper: Vec4,
}

impl PrimRef {
    /// A reference to primitive `index` with box `bounds`.
    pub fn new(bounds: &Aabb, index: u32) -> Self {
        PrimRef {
            lower: bounds.min.extend(f32::from_bits(index)),
            upper: bounds.max.extend(0.0),
        }
    }

    /// The primitive's index in the caller's list.
    #[inline(always)]
    pub fn index(&self) -> u32 {
        self.lower.w.to_bits()
    }

    #[inline(always)]
    fn min(&self) -> Vec3A {
        Vec3A::from_vec4(self.lower)
    }

    #[inline(always)]
    fn max(&self) -> Vec3A {
        Vec3A::from_vec4(self.upper)
    }

    /// Twice the centroid: the factor ½ cancels out of every binning computation.
    #[inline(always)]
    fn doubled_centroid(&self) -> Vec3A {
        self.min() + self.max()
    }
}

/// Bounds kept in SIMD vectors while building.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    min: Vec3A,
    max: Vec3A,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        min: Vec3A::splat(f32::INFINITY),
        max: Vec3A::splat(f32::NEG_INFINITY),
    };

    #[inline(always)]
    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    #[inline(always)]
    fn union(&mut self, other: &Bounds) {
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    #[inline(always)]
    fn surface_area(&self) -> f32 {
        let e = (self.max - self.min).max(Vec3A::ZERO);
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    fn aabb(&self) -> Aabb {
        Aabb::new(self.min.into(), self.max.into())
    }
}

/// Tuning of the binned SAH build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildOptions {
    /// Bins per axis for the SAH sweep (clamped to 2..=32).
    pub bins: usize,
    /// Leaves never hold more primitives than this (at least 1).
    pub max_leaf_size: usize,
    /// Primitives are intersected in groups of `2^block_shift` (the SIMD width of the leaf test), so
    /// the cost of a leaf is counted in groups: a 4-wide triangle test costs the same for 1 or 4.
    pub block_shift: u32,
    /// Cost of visiting a node relative to intersecting one group of primitives.
    pub traversal_cost: f32,
}

impl BuildOptions {
    /// The default for scene-level objects: 16 bins, one primitive per leaf (the 8-wide nodes test
    /// eight objects' boxes at once, so a box per object costs less than testing objects blindly).
    pub const OBJECTS: BuildOptions = BuildOptions {
        bins: 16,
        max_leaf_size: 1,
        block_shift: 0,
        traversal_cost: 1.0,
    };
}

/// A node of the binary build tree. Inner when `count == 0` (left child at `self + 1`, right child
/// at `right_or_first`), otherwise a leaf over `count` references starting at `right_or_first`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BuildNode {
    pub bounds: Aabb,
    pub right_or_first: u32,
    pub count: u32,
}

impl BuildNode {
    /// True for a leaf.
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// The result of a build: the node arena (root at 0, with holes) and the references in leaf order.
pub(crate) struct BinaryTree {
    pub nodes: Vec<BuildNode>,
    pub prims: Vec<PrimRef>,
}

/// Builds a binary tree over `prims` (reordered in place and returned in leaf order). An empty input
/// gives an empty arena.
pub(crate) fn build_binary(mut prims: Vec<PrimRef>, options: &BuildOptions) -> BinaryTree {
    let options = BuildOptions {
        bins: options.bins.clamp(2, MAX_BINS),
        max_leaf_size: options.max_leaf_size.max(1),
        ..*options
    };
    if prims.is_empty() {
        return BinaryTree {
            nodes: Vec::new(),
            prims,
        };
    }
    let mut nodes = zeroed_arena(2 * prims.len() - 1);
    // The root's bounds in parallel too (min and max are exact, so chunking cannot change them).
    let (bounds, centroid_bounds) = if prims.len() > 2 * PARALLEL_BINNING_CHUNK {
        prims
            .par_chunks(PARALLEL_BINNING_CHUNK)
            .map(bounds_of)
            .reduce(
                || (Bounds::EMPTY, Bounds::EMPTY),
                |(mut b, mut c), (ob, oc)| {
                    b.union(&ob);
                    c.union(&oc);
                    (b, c)
                },
            )
    } else {
        bounds_of(&prims)
    };
    let task = Task {
        bounds,
        centroid_bounds,
        depth: 0,
        first: 0,
    };
    build_node(&options, &mut prims, &mut nodes, 0, task, &mut Bins::new());
    BinaryTree { nodes, prims }
}

/// `len` all-zero nodes (empty boxes at the origin; the holes are never read). Allocated zeroed, the
/// arena's pages come from the system already cleared and are first touched by whichever task writes
/// them, instead of all being faulted in and filled by one thread before the build starts (a serial
/// 56 MB pass for the dragon).
fn zeroed_arena(len: usize) -> Vec<BuildNode> {
    const WORDS: usize = std::mem::size_of::<BuildNode>() / 4;
    const _: () = assert!(
        std::mem::size_of::<BuildNode>() == 4 * WORDS
            && std::mem::align_of::<BuildNode>() == std::mem::align_of::<[u32; WORDS]>()
    );
    // `vec![0; n]` of plain integers is the one form that calls the zeroing allocator.
    let words = vec![[0u32; WORDS]; len];
    let mut words = std::mem::ManuallyDrop::new(words);
    let (ptr, len, capacity) = (words.as_mut_ptr(), words.len(), words.capacity());
    // SAFETY: `BuildNode` is two `Vec3`s and two `u32`s — all `f32`/`u32` fields, no padding, no
    // invalid bit patterns — so zero bits are a valid value; size and alignment equal those of
    // `[u32; WORDS]` (checked above), so the allocation is the one a `Vec<BuildNode>` of this
    // capacity would own.
    unsafe { Vec::from_raw_parts(ptr.cast::<BuildNode>(), len, capacity) }
}

/// What a node needs from its parent.
#[derive(Clone, Copy)]
struct Task {
    bounds: Bounds,
    /// Bounds of the doubled centroids.
    centroid_bounds: Bounds,
    depth: usize,
    /// Position of the node's first reference in the full reference list.
    first: usize,
}

fn bounds_of(prims: &[PrimRef]) -> (Bounds, Bounds) {
    let (mut bounds, mut centroids) = (Bounds::EMPTY, Bounds::EMPTY);
    for p in prims {
        bounds.union(&Bounds {
            min: p.min(),
            max: p.max(),
        });
        centroids.grow(p.doubled_centroid());
    }
    (bounds, centroids)
}

/// A chosen split.
#[derive(Clone, Copy)]
enum Split {
    /// SAH over bins on `axis`: a reference goes left when its bin index is below `bin`.
    Binned { axis: usize, bin: usize },
    /// Object median on `axis` (or just halves when every centroid coincides).
    Median { axis: usize },
    /// Make a leaf.
    Leaf,
}

/// The map from doubled centroids to bin indices of one node.
#[derive(Clone, Copy)]
struct Binning {
    origin: Vec3A,
    scale: Vec3A,
    last: Vec3A,
}

impl Binning {
    /// Bin indices on all three axes, clamped to the valid range (rounding may reach `bins`).
    #[inline(always)]
    fn bins(&self, doubled_centroid: Vec3A) -> [usize; 3] {
        let k = ((doubled_centroid - self.origin) * self.scale)
            .min(self.last)
            .max(Vec3A::ZERO);
        // SAFETY: `k` is clamped to `[0, bins − 1]` (a NaN would have become `last` in the `min`).
        unsafe {
            [
                k.x.to_int_unchecked::<u32>() as usize,
                k.y.to_int_unchecked::<u32>() as usize,
                k.z.to_int_unchecked::<u32>() as usize,
            ]
        }
    }

    #[inline(always)]
    fn bin(&self, doubled_centroid: Vec3A, axis: usize) -> usize {
        let k = ((doubled_centroid[axis] - self.origin[axis]) * self.scale[axis])
            .min(self.last[axis])
            .max(0.0);
        // SAFETY: clamped to `[0, bins − 1]`; `f32::min` returns the non-NaN operand.
        unsafe { k.to_int_unchecked::<u32>() as usize }
    }
}

/// Per-axis bins: bounds of the primitives (not centroids) that fall in each, and their counts.
#[derive(Clone, Copy)]
struct Bins {
    bounds: [[Bounds; MAX_BINS]; 3],
    counts: [[u32; MAX_BINS]; 3],
}

impl Bins {
    const EMPTY: Bins = Bins {
        bounds: [[Bounds::EMPTY; MAX_BINS]; 3],
        counts: [[0; MAX_BINS]; 3],
    };

    fn new() -> Box<Bins> {
        Box::new(Bins::EMPTY)
    }

    /// Empties the first `bins` bins of every axis, the only ones a node with that many bins reads:
    /// clearing all [`MAX_BINS`] for every node cost more than binning the small ones.
    fn reset(&mut self, bins: usize) {
        for axis in 0..3 {
            self.bounds[axis][..bins].fill(Bounds::EMPTY);
            self.counts[axis][..bins].fill(0);
        }
    }

    fn fill(&mut self, prims: &[PrimRef], binning: &Binning) {
        for p in prims {
            let (lo, hi) = (p.min(), p.max());
            let k = binning.bins(lo + hi);
            for (axis, &bin_index) in k.iter().enumerate() {
                // The mask changes nothing (indices are clamped below `MAX_BINS`, a power of two)
                // but lets the compiler drop the bounds checks of the two stores.
                let bin_index = bin_index & (MAX_BINS - 1);
                let bin = &mut self.bounds[axis][bin_index];
                bin.min = bin.min.min(lo);
                bin.max = bin.max.max(hi);
                self.counts[axis][bin_index] += 1;
            }
        }
    }

    fn merge(mut self: Box<Self>, other: Box<Self>) -> Box<Self> {
        for axis in 0..3 {
            for k in 0..MAX_BINS {
                self.bounds[axis][k].union(&other.bounds[axis][k]);
                self.counts[axis][k] += other.counts[axis][k];
            }
        }
        self
    }
}

fn blocks(count: usize, shift: u32) -> f32 {
    ((count + (1 << shift) - 1) >> shift) as f32
}

fn ceil_log2(n: usize) -> usize {
    (usize::BITS - (n.max(1) - 1).leading_zeros()) as usize
}

/// The longest axis of a box.
fn longest_axis(b: &Bounds) -> usize {
    (b.max - b.min).max_position()
}

/// Picks the split of a node; for a binned split also returns both children's exact bounds.
fn choose_split(
    options: &BuildOptions,
    prims: &[PrimRef],
    task: &Task,
    scratch: &mut Bins,
) -> (Split, Binning, [Bounds; 2]) {
    let count = prims.len();
    let extent = (task.centroid_bounds.max - task.centroid_bounds.min).max(Vec3A::ZERO);
    // Small nodes get fewer bins (as Embree does): the sweep, not the binning, dominates there.
    let bins = options.bins.min(4 + count / 20).max(2);
    let scale = Vec3A::select(
        extent.cmpgt(Vec3A::ZERO),
        Vec3A::splat(bins as f32 * (1.0 - 1e-6)) / extent,
        Vec3A::ZERO,
    );
    let binning = Binning {
        origin: task.centroid_bounds.min,
        scale,
        last: Vec3A::splat((bins - 1) as f32),
    };
    let none = [Bounds::EMPTY; 2];
    let median = Split::Median {
        axis: longest_axis(&task.centroid_bounds),
    };
    if count == 1 {
        return (Split::Leaf, binning, none);
    }
    if extent.max_element() <= 0.0 {
        // All centroids coincide: no plane separates them; split the list in halves so leaves stay small.
        return (
            if count <= options.max_leaf_size {
                Split::Leaf
            } else {
                median
            },
            binning,
            none,
        );
    }
    if task.depth + ceil_log2(count) >= MAX_DEPTH {
        return (median, binning, none);
    }

    let parallel_bins;
    let binned: &Bins = if count > 2 * PARALLEL_BINNING_CHUNK {
        parallel_bins = prims
            .par_chunks(PARALLEL_BINNING_CHUNK)
            .map(|chunk| {
                let mut bins = Bins::new();
                bins.fill(chunk, &binning);
                bins
            })
            .reduce(Bins::new, Bins::merge);
        &parallel_bins
    } else {
        scratch.reset(bins);
        scratch.fill(prims, &binning);
        scratch
    };

    let mut best_cost = f32::INFINITY;
    let mut best = Split::Leaf;
    let mut right_area = [0.0f32; MAX_BINS];
    let mut right_count = [0usize; MAX_BINS];
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let (mut acc, mut n) = (Bounds::EMPTY, 0);
        for k in (1..bins).rev() {
            acc.union(&binned.bounds[axis][k]);
            n += binned.counts[axis][k] as usize;
            right_area[k] = acc.surface_area();
            right_count[k] = n;
        }
        let (mut acc, mut n) = (Bounds::EMPTY, 0);
        for k in 1..bins {
            acc.union(&binned.bounds[axis][k - 1]);
            n += binned.counts[axis][k - 1] as usize;
            if n == 0 || right_count[k] == 0 {
                continue;
            }
            let cost = acc.surface_area() * blocks(n, options.block_shift)
                + right_area[k] * blocks(right_count[k], options.block_shift);
            if cost < best_cost {
                best_cost = cost;
                best = Split::Binned { axis, bin: k };
            }
        }
    }
    let area = task.bounds.surface_area();
    let leaf_cost = area * blocks(count, options.block_shift);
    let split_cost = options.traversal_cost * area + best_cost;
    match best {
        Split::Leaf => (
            if count <= options.max_leaf_size {
                Split::Leaf
            } else {
                median
            },
            binning,
            none,
        ),
        _ if count <= options.max_leaf_size && leaf_cost <= split_cost => {
            (Split::Leaf, binning, none)
        }
        split @ Split::Binned { axis, bin } => {
            // The sides' boxes again, from the bins: cheaper than keeping every candidate's.
            let mut sides = none;
            for (k, bounds) in binned.bounds[axis][..bins].iter().enumerate() {
                sides[usize::from(k >= bin)].union(bounds);
            }
            (split, binning, sides)
        }
        split => (split, binning, none),
    }
}

/// Reorders `prims` so the left side comes first; returns the left count and both sides' tasks.
fn partition(
    prims: &mut [PrimRef],
    split: Split,
    binning: &Binning,
    child_bounds: [Bounds; 2],
    task: &Task,
) -> (usize, Task, Task) {
    let depth = task.depth + 1;
    match split {
        Split::Binned { axis, bin } => {
            // Hoare's scheme: each misplaced pair is swapped once (instead of every right-hand
            // reference once), and every centroid is binned exactly once.
            let (mut i, mut j) = (0, prims.len());
            let (mut left_centroids, mut right_centroids) = (Bounds::EMPTY, Bounds::EMPTY);
            loop {
                while i < j {
                    let c = prims[i].doubled_centroid();
                    if binning.bin(c, axis) >= bin {
                        break;
                    }
                    left_centroids.grow(c);
                    i += 1;
                }
                while i < j {
                    let c = prims[j - 1].doubled_centroid();
                    if binning.bin(c, axis) < bin {
                        break;
                    }
                    right_centroids.grow(c);
                    j -= 1;
                }
                if i == j {
                    break;
                }
                // prims[i] belongs right and prims[j − 1] left (j − 1 > i, as both scans stopped).
                left_centroids.grow(prims[j - 1].doubled_centroid());
                right_centroids.grow(prims[i].doubled_centroid());
                prims.swap(i, j - 1);
                i += 1;
                j -= 1;
            }
            (
                i,
                Task {
                    bounds: child_bounds[0],
                    centroid_bounds: left_centroids,
                    depth,
                    first: task.first,
                },
                Task {
                    bounds: child_bounds[1],
                    centroid_bounds: right_centroids,
                    depth,
                    first: task.first + i,
                },
            )
        }
        Split::Median { axis } => {
            let mid = prims.len() / 2;
            prims.select_nth_unstable_by(mid, |a, b| {
                a.doubled_centroid()[axis].total_cmp(&b.doubled_centroid()[axis])
            });
            let (left, right) = prims.split_at(mid);
            let (lb, lc) = bounds_of(left);
            let (rb, rc) = bounds_of(right);
            (
                mid,
                Task {
                    bounds: lb,
                    centroid_bounds: lc,
                    depth,
                    first: task.first,
                },
                Task {
                    bounds: rb,
                    centroid_bounds: rc,
                    depth,
                    first: task.first + mid,
                },
            )
        }
        Split::Leaf => unreachable!("leaves are not partitioned"),
    }
}

/// Builds the subtree over `prims` into `nodes` (its `2·len − 1` slots); `index` is the absolute
/// arena index of `nodes[0]`.
fn build_node(
    options: &BuildOptions,
    prims: &mut [PrimRef],
    nodes: &mut [BuildNode],
    index: usize,
    task: Task,
    scratch: &mut Bins,
) {
    let (split, binning, child_bounds) = choose_split(options, prims, &task, scratch);
    if let Split::Leaf = split {
        nodes[0] = BuildNode {
            bounds: task.bounds.aabb(),
            right_or_first: task.first as u32,
            count: prims.len() as u32,
        };
        return;
    }
    let (mid, left_task, right_task) = partition(prims, split, &binning, child_bounds, &task);
    let right_index = index + 2 * mid;
    nodes[0] = BuildNode {
        bounds: task.bounds.aabb(),
        right_or_first: right_index as u32,
        count: 0,
    };
    let parallel = prims.len() > PARALLEL_THRESHOLD;
    let (left_prims, right_prims) = prims.split_at_mut(mid);
    let (left_nodes, right_nodes) = nodes[1..].split_at_mut(2 * mid - 1);
    if parallel {
        rayon::join(
            || {
                build_node(
                    options,
                    left_prims,
                    left_nodes,
                    index + 1,
                    left_task,
                    scratch,
                )
            },
            || {
                let mut own = Bins::new();
                build_node(
                    options,
                    right_prims,
                    right_nodes,
                    right_index,
                    right_task,
                    &mut own,
                )
            },
        );
    } else {
        build_node(
            options,
            left_prims,
            left_nodes,
            index + 1,
            left_task,
            scratch,
        );
        build_node(
            options,
            right_prims,
            right_nodes,
            right_index,
            right_task,
            scratch,
        );
    }
}

#[cfg(test)]
mod tests;
