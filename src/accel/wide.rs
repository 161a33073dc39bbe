//! The 8-wide node shared by every BVH in glint: its layout, the 8-box slab test (portable and
//! AVX2), the binary-to-wide collapse and the near-child-first traversal loop.
//!
//! A BVH here is a binary binned-SAH tree (see [`super::build`]) collapsed into 8-wide nodes by
//! repeatedly opening the child with the largest surface area. Nodes store their children's boxes as
//! structure-of-arrays planes (`[min x; 8], [max x; 8], …`), so one ray meets all eight boxes in a
//! few 8-lane operations. What a leaf holds is the caller's business: the traversal hands each
//! entered leaf reference to a closure (triangle packs for meshes, objects for the scene levels).

use super::build::{BinaryTree, MAX_DEPTH};
use super::kernels::VectorSpill;
use super::Aabb;
use crate::math::Ray;
use std::mem::MaybeUninit;

/// Children per node.
pub(super) const WIDTH: usize = 8;
/// A child reference with this bit set is a leaf.
pub(super) const LEAF_BIT: u32 = 1 << 31;
/// A leaf's first item index lives in the low bits, its item count minus one above them.
pub(super) const LEAF_COUNT_SHIFT: u32 = 28;
/// Mask of a leaf reference's first item.
pub(super) const LEAF_FIRST_MASK: u32 = (1 << LEAF_COUNT_SHIFT) - 1;
/// Most items (triangle packs, primitives) one leaf reference can name: three bits of count.
pub(super) const MAX_LEAF_ITEMS: usize = 8;
/// Every root-to-leaf path has at most `MAX_DEPTH` wide nodes, each of which pushes at most seven
/// siblings before descending into the eighth.
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 1;
/// `1 + 2γ₃`: widening the far distance of a box by this much keeps the slab test conservative under
/// rounding (pbrt's robust box test), so a ray through the plane shared by two sibling boxes enters
/// both and the primitive test has the final word.
const ROBUST_FAR_SCALE: f32 =
    1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// An 8-wide node: the boxes of up to eight children as planes, and the children's references
/// (a node index, or a leaf's run of items). Unused slots have empty boxes, which no ray enters.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct WideNode {
    /// `planes[2·axis]` holds the children's minima on `axis`, `planes[2·axis + 1]` their maxima.
    pub(super) planes: [[f32; WIDTH]; 6],
    /// Node indices, or leaf references (with [`LEAF_BIT`]).
    pub(super) children: [u32; WIDTH],
    /// Bit `slot` is set when `slot` holds a child. The slab test alone cannot be trusted with this:
    /// a ray with a NaN coordinate passes it for every box, empty ones included.
    used: u32,
}

impl WideNode {
    /// A node with no children.
    pub(super) const EMPTY: WideNode = WideNode {
        planes: [
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        children: [0; WIDTH],
        used: 0,
    };

    /// Puts a child with box `bounds` and reference `reference` in `slot`.
    pub(super) fn set_child(&mut self, slot: usize, bounds: &Aabb, reference: u32) {
        for axis in 0..3 {
            self.planes[2 * axis][slot] = bounds.min[axis];
            self.planes[2 * axis + 1][slot] = bounds.max[axis];
        }
        self.children[slot] = reference;
        self.used |= 1 << slot;
    }

    /// The box of the child in `slot`.
    pub(super) fn child_bounds(&self, slot: usize) -> Aabb {
        Aabb::new(
            crate::math::Vec3::new(
                self.planes[0][slot],
                self.planes[2][slot],
                self.planes[4][slot],
            ),
            crate::math::Vec3::new(
                self.planes[1][slot],
                self.planes[3][slot],
                self.planes[5][slot],
            ),
        )
    }

    /// True when `slot` holds a child.
    pub(super) fn is_used(&self, slot: usize) -> bool {
        self.used & (1 << slot) != 0
    }

    /// The bit mask of slots that hold a child (bit `slot` for `slot`).
    #[inline(always)]
    pub(super) fn used_mask(&self) -> u32 {
        self.used
    }
}

/// A leaf reference naming `count` (1..=[`MAX_LEAF_ITEMS`]) items starting at `first`.
pub(super) fn leaf_reference(first: usize, count: usize) -> u32 {
    assert!(
        first <= LEAF_FIRST_MASK as usize,
        "too many leaf items for one BVH"
    );
    debug_assert!((1..=MAX_LEAF_ITEMS).contains(&count));
    LEAF_BIT | ((count as u32 - 1) << LEAF_COUNT_SHIFT) | first as u32
}

/// The item range of a leaf reference.
#[inline(always)]
pub(super) fn leaf_range(reference: u32) -> std::ops::Range<usize> {
    let first = (reference & LEAF_FIRST_MASK) as usize;
    let count = ((reference & !LEAF_BIT) >> LEAF_COUNT_SHIFT) as usize + 1;
    first..first + count
}

/// The per-ray constants of traversal.
#[derive(Clone, Copy)]
pub(super) struct TraversalRay {
    origin: [f32; 3],
    inv_dir: [f32; 3],
    /// Index into `WideNode::planes` of the plane a ray meets first on each axis, and last.
    near_plane: [usize; 3],
    far_plane: [usize; 3],
}

impl TraversalRay {
    #[inline(always)]
    pub(super) fn new(ray: &Ray) -> Self {
        let inv = ray.direction.recip();
        let negative = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        TraversalRay {
            origin: ray.origin.to_array(),
            inv_dir: inv.to_array(),
            near_plane: [0, 1, 2].map(|axis| 2 * axis + negative[axis] as usize),
            far_plane: [0, 1, 2].map(|axis| 2 * axis + 1 - negative[axis] as usize),
        }
    }
}

/// `max` and `min` as plain selects, which map to single vector instructions (`maxps`/`minps` have
/// exactly these semantics): when `a` is NaN the result is `b`.
#[inline(always)]
fn max_f32(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn min_f32(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// Slab test of a ray against the eight child boxes of `node`: returns the bit mask of children
/// entered within `[0, t_max]` and writes their entry distances to `entry`.
///
/// An axis-parallel ray has an infinite reciprocal, and a box plane through its origin gives
/// `0 · ∞ = NaN` for that plane. Every NaN-capable value is the *first* operand of [`max_f32`] and
/// [`min_f32`], which then return the second: a NaN plane is ignored, which is right because the ray
/// lies in that plane and so within the slab for every `t`.
///
/// The second mask is that of the children entered at most `t_max` away (of those entered: the
/// ones an any-hit traversal visits, see [`super::packet`]).
#[inline(always)]
fn hit_children_within(
    node: &WideNode,
    ray: &TraversalRay,
    t_max: f32,
    entry: &mut EntryDistances,
) -> (u32, u32) {
    let mut near = [[0.0f32; WIDTH]; 3];
    let mut far = [[0.0f32; WIDTH]; 3];
    for axis in 0..3 {
        let (o, inv) = (ray.origin[axis], ray.inv_dir[axis]);
        let near_plane = &node.planes[ray.near_plane[axis]];
        let far_plane = &node.planes[ray.far_plane[axis]];
        for lane in 0..WIDTH {
            near[axis][lane] = (near_plane[lane] - o) * inv;
            far[axis][lane] = (far_plane[lane] - o) * inv;
        }
    }
    let (mut mask, mut within) = (0u32, 0u32);
    for lane in 0..WIDTH {
        let t_near = max_f32(
            near[0][lane],
            max_f32(near[1][lane], max_f32(near[2][lane], 0.0)),
        );
        // Widening t_max along with the box distances only makes the test more conservative.
        let t_far = min_f32(
            far[0][lane],
            min_f32(far[1][lane], min_f32(far[2][lane], t_max)),
        ) * ROBUST_FAR_SCALE;
        entry[lane] = t_near;
        let entered = t_near <= t_far;
        mask |= (entered as u32) << lane;
        within |= ((entered && t_near <= t_max) as u32) << lane;
    }
    (mask, within)
}

/// The node operations of traversal; traversal is generic over them and compiled once per
/// implementation ([`Portable`] everywhere, [`avx2::Avx2`] where the CPU has it).
pub(super) trait NodeKernels {
    /// See [`hit_children_within`].
    fn hit_children_within(
        node: &WideNode,
        ray: &TraversalRay,
        t_max: f32,
        entry: &mut EntryDistances,
    ) -> (u32, u32);
    /// The mask of children entered of [`NodeKernels::hit_children_within`] (the other mask's
    /// compare is dead code once this inlines, and is dropped).
    #[inline(always)]
    fn hit_children(
        node: &WideNode,
        ray: &TraversalRay,
        t_max: f32,
        entry: &mut EntryDistances,
    ) -> u32 {
        Self::hit_children_within(node, ray, t_max, entry).0
    }
    /// Hints that the `count` items from `first` on will be read soon (a no-op where there is no
    /// such hint). The pointer need not be valid: a prefetch never faults.
    #[inline(always)]
    fn prefetch<T>(_first: *const T, _count: usize) {}
}

/// The array formulation, for any target.
pub(super) struct Portable;

impl NodeKernels for Portable {
    #[inline(always)]
    fn hit_children_within(
        node: &WideNode,
        ray: &TraversalRay,
        t_max: f32,
        entry: &mut EntryDistances,
    ) -> (u32, u32) {
        hit_children_within(node, ray, t_max, entry)
    }
}

pub(super) use super::kernels::avx2_enabled as avx2_available;

/// The node operations with explicit AVX2 intrinsics, operation for operation like the portable
/// ones (same order, no fused multiply-add), so both give bit-identical results. Only called from
/// functions compiled with AVX2 and FMA enabled, into which they inline.
#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    /// The AVX2 kernels.
    pub(in crate::accel) struct Avx2;

    impl NodeKernels for Avx2 {
        #[inline(always)]
        fn hit_children_within(
            node: &WideNode,
            ray: &TraversalRay,
            t_max: f32,
            entry: &mut EntryDistances,
        ) -> (u32, u32) {
            // SAFETY: `Avx2` kernels are only reached through functions that require AVX2.
            unsafe { hit_children_avx2(node, ray, t_max, entry) }
        }

        #[inline(always)]
        fn prefetch<T>(first: *const T, count: usize) {
            crate::accel::kernels::prefetch_items(first, count);
        }
    }

    /// The slab test and the mask of children entered within `t_max`.
    #[inline(always)]
    unsafe fn hit_children_avx2(
        node: &WideNode,
        ray: &TraversalRay,
        t_max: f32,
        entry: &mut EntryDistances,
    ) -> (u32, u32) {
        let plane = |k: usize| _mm256_loadu_ps(node.planes[k].as_ptr());
        let distance = |k: usize, axis: usize| {
            _mm256_mul_ps(
                _mm256_sub_ps(plane(k), _mm256_set1_ps(ray.origin[axis])),
                _mm256_set1_ps(ray.inv_dir[axis]),
            )
        };
        // `_mm256_max_ps(a, b)` and `_mm256_min_ps(a, b)` return `b` when `a` is NaN, like `max_f32`.
        let near = _mm256_max_ps(
            distance(ray.near_plane[0], 0),
            _mm256_max_ps(
                distance(ray.near_plane[1], 1),
                _mm256_max_ps(distance(ray.near_plane[2], 2), _mm256_setzero_ps()),
            ),
        );
        let far = _mm256_min_ps(
            distance(ray.far_plane[0], 0),
            _mm256_min_ps(
                distance(ray.far_plane[1], 1),
                _mm256_min_ps(distance(ray.far_plane[2], 2), _mm256_set1_ps(t_max)),
            ),
        );
        let far = _mm256_mul_ps(far, _mm256_set1_ps(ROBUST_FAR_SCALE));
        _mm256_storeu_ps(entry.as_mut_ptr(), near);
        let entered = _mm256_cmp_ps::<_CMP_LE_OQ>(near, far);
        let close = _mm256_cmp_ps::<_CMP_LE_OQ>(near, _mm256_set1_ps(t_max));
        let within = _mm256_movemask_ps(_mm256_and_ps(entered, close)) as u32;
        (_mm256_movemask_ps(entered) as u32, within)
    }
}

/// The entry distances of a node's children, as the slab test writes them (one 8-lane store) and
/// traversal reads them back lane by lane: aligned (see [`VectorSpill`]), so where they fall no
/// longer depends on the caller's stack frame.
pub(super) type EntryDistances = VectorSpill<[f32; WIDTH]>;

/// A stack entry: entry distance in the high half (non-negative floats order like their bits), the
/// child reference in the low half, so sorting entries sorts by distance.
#[inline(always)]
pub(super) fn stack_entry(distance: f32, reference: u32) -> u64 {
    ((distance.to_bits() as u64) << 32) | reference as u64
}

/// The slot of the child the sorted stack puts on top among the entered children `mask` (not
/// empty): the smallest entry distance, ties broken by the smaller child reference.
#[inline(never)]
pub(super) fn nearest_slot(node: &WideNode, mask: u32, entry: &EntryDistances) -> usize {
    let (mut best, mut best_slot) = (u64::MAX, 0);
    let mut bits = mask;
    while bits != 0 {
        let slot = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let key = stack_entry(entry[slot], node.children[slot]);
        if key < best {
            (best, best_slot) = (key, slot);
        }
    }
    best_slot
}

/// Asks for the memory of `reference`: its node, or its leaf's items through `prefetch_leaf`.
#[inline(always)]
pub(super) fn prefetch_child<K: NodeKernels>(
    nodes: &[WideNode],
    reference: u32,
    prefetch_leaf: &impl Fn(u32),
) {
    if reference & LEAF_BIT == 0 {
        K::prefetch(nodes.as_ptr().wrapping_add(reference as usize), 1);
    } else {
        prefetch_leaf(reference);
    }
}

/// Near-child-first traversal of `nodes` from the root.
///
/// `visit_leaf(reference, t_max)` tests the items of a leaf and returns the distance of the
/// nearest hit closer than `t_max`, if any; `t_max` then shrinks to it and farther subtrees are
/// skipped. With `ANY_HIT`, traversal stops at the first leaf that reports a hit. `prefetch_leaf`
/// asks for a leaf's memory when the leaf is pushed for a later visit. Returns the distance of the
/// nearest hit found, or `None`.
#[inline(always)]
pub(super) fn traverse<K: NodeKernels, const ANY_HIT: bool>(
    nodes: &[WideNode],
    ray: &Ray,
    t_max: f32,
    prefetch_leaf: impl Fn(u32),
    mut visit_leaf: impl FnMut(u32, f32) -> Option<f32>,
) -> Option<f32> {
    if nodes.is_empty() {
        return None;
    }
    let r = TraversalRay::new(ray);
    let mut closest = t_max;
    let mut found = false;
    let mut stack = [MaybeUninit::<u64>::uninit(); STACK_SIZE];
    let mut top = 0usize;
    let mut reference = 0u32;
    let mut entry = EntryDistances::default();
    'visit: loop {
        if reference & LEAF_BIT == 0 {
            let node = &nodes[reference as usize];
            let mask = K::hit_children(node, &r, closest, &mut entry) & node.used;
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                if mask & (mask - 1) == 0 {
                    reference = node.children[first];
                    continue 'visit;
                }
                // Push every entered child keeping the run sorted, farthest deepest, then take
                // the nearest from the top.
                let base = top;
                let mut remaining = mask;
                while remaining != 0 {
                    let lane = remaining.trailing_zeros() as usize;
                    remaining &= remaining - 1;
                    let child = node.children[lane];
                    let item = stack_entry(entry[lane], child);
                    prefetch_child::<K>(nodes, child, &prefetch_leaf);
                    let mut slot = top;
                    // SAFETY: slots base..top were written in this loop.
                    while slot > base && unsafe { stack[slot - 1].assume_init() } < item {
                        stack[slot] = stack[slot - 1];
                        slot -= 1;
                    }
                    stack[slot] = MaybeUninit::new(item);
                    top += 1;
                }
                top -= 1;
                // SAFETY: written just above.
                reference = unsafe { stack[top].assume_init() } as u32;
                continue 'visit;
            }
        } else if let Some(t) = visit_leaf(reference, closest) {
            closest = closest.min(t);
            found = true;
            if ANY_HIT {
                return Some(t);
            }
        }
        loop {
            if top == 0 {
                break 'visit;
            }
            top -= 1;
            // SAFETY: every slot below `top` has been written.
            let item = unsafe { stack[top].assume_init() };
            if f32::from_bits((item >> 32) as u32) <= closest {
                reference = item as u32;
                continue 'visit;
            }
        }
    }
    found.then_some(closest)
}

/// Collapses a binary build tree into wide nodes appended to `nodes` (the root first), turning each
/// binary leaf into a reference with `make_leaf(arena index)`. A tree that is a single leaf still
/// gets a wide root, with one child. Nothing is appended for an empty tree.
pub(super) fn collapse(
    tree: &BinaryTree,
    nodes: &mut Vec<WideNode>,
    make_leaf: &mut impl FnMut(usize) -> u32,
) {
    if tree.nodes.is_empty() {
        return;
    }
    if tree.nodes[0].is_leaf() {
        nodes.push(WideNode::EMPTY);
        let leaf = make_leaf(0);
        nodes[0].set_child(0, &tree.nodes[0].bounds, leaf);
    } else {
        collapse_node(tree, 0, nodes, make_leaf);
    }
}

/// Converts the inner binary node at arena index `at`; returns its wide node's index.
fn collapse_node(
    tree: &BinaryTree,
    at: usize,
    nodes: &mut Vec<WideNode>,
    make_leaf: &mut impl FnMut(usize) -> u32,
) -> u32 {
    let arena = &tree.nodes;
    let index = nodes.len();
    nodes.push(WideNode::EMPTY);
    let mut children = [0usize; WIDTH];
    // The surface area of each inner child, computed once when it joins (`None` for a leaf, which
    // cannot be opened); the choice below is the same as comparing areas afresh each round.
    let mut areas = [None::<f32>; WIDTH];
    let openable = |child: usize| {
        let node = &arena[child];
        (!node.is_leaf()).then(|| node.bounds.surface_area())
    };
    children[0] = at + 1;
    children[1] = arena[at].right_or_first as usize;
    areas[0] = openable(children[0]);
    areas[1] = openable(children[1]);
    let mut count = 2;
    // Open the largest inner child until there are eight: big boxes are the ones most rays enter.
    while count < WIDTH {
        // `max_by` keeps the last of equal maxima, as the comparison over the nodes did.
        let widest = (0..count)
            .filter_map(|k| Some((k, areas[k]?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((k, _)) = widest else { break };
        let opened = children[k];
        children[k] = opened + 1;
        children[count] = arena[opened].right_or_first as usize;
        areas[k] = openable(children[k]);
        areas[count] = openable(children[count]);
        count += 1;
    }
    for (slot, &child) in children[..count].iter().enumerate() {
        let reference = if arena[child].is_leaf() {
            make_leaf(child)
        } else {
            collapse_node(tree, child, nodes, make_leaf)
        };
        nodes[index].set_child(slot, &arena[child].bounds, reference);
    }
    index as u32
}

/// Depth of the wide tree below node `node` (1 for a node whose children are all leaves).
#[cfg(test)]
pub(super) fn depth(nodes: &[WideNode], node: u32) -> usize {
    let n = &nodes[node as usize];
    1 + (0..WIDTH)
        .filter(|&slot| n.is_used(slot) && n.children[slot] & LEAF_BIT == 0)
        .map(|slot| depth(nodes, n.children[slot]))
        .max()
        .unwrap_or(0)
}
