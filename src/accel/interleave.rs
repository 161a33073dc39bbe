//! Several single-ray traversals of one 8-wide BVH advanced in turn, one visit each, so that the
//! cache misses of one ray are waited out while the others work.
//!
//! Incoherent rays through a large mesh are bound by memory latency, not by arithmetic: each node
//! or triangle pack a ray visits next is known only once the previous visit is done, and is rarely
//! in cache. [`super::wide::traverse`] prefetches the children it pushes, but the child it
//! descends into at once is loaded at once, so one ray waits for one miss per level of the tree.
//! A [`Walk`] is that traversal cut into steps: a step visits one node or leaf, picks the next
//! reference exactly as [`super::wide::traverse`] does, and asks for its memory before returning.
//! Stepping several walks round-robin gives each prefetch the time of the other walks' steps to
//! arrive.
//!
//! Each walk keeps its own stack, nearest hit and `t_max`, and visits the same nodes and leaves in
//! the same order as [`super::wide::traverse`] of its ray alone, so its answer is the same, bit
//! for bit; only the order in which different rays' visits interleave changes.

use super::build::MAX_DEPTH;
use super::wide::{
    prefetch_child, stack_entry, EntryDistances, NodeKernels, TraversalRay, WideNode, LEAF_BIT,
    WIDTH,
};
use crate::math::Ray;
use std::mem::MaybeUninit;

/// Every root-to-leaf path has at most `MAX_DEPTH` wide nodes, each of which pushes at most seven
/// siblings before descending into the eighth.
const STACK_SIZE: usize = (WIDTH - 1) * MAX_DEPTH + 1;

/// A walk's stack of entered children still to visit (see [`super::wide::stack_entry`]). It
/// lives apart from its [`Walk`] and is never initialised as a whole, so that setting up eight
/// walks costs nothing for its 3.5 KB.
pub(super) type WalkStack = [MaybeUninit<u64>; STACK_SIZE];

/// A stack to hand to [`Walk::step`]; only what a walk pushes is ever written.
pub(super) const EMPTY_STACK: WalkStack = [MaybeUninit::uninit(); STACK_SIZE];

/// One ray's traversal, paused between visits (its stack is a [`WalkStack`] of the caller's).
#[derive(Clone, Copy)]
pub(super) struct Walk {
    ray: TraversalRay,
    /// The nearest hit so far (the ray's `t_max` until one is found).
    closest: f32,
    found: bool,
    /// The node or leaf the next step visits.
    reference: u32,
    top: usize,
}

/// What a step left a walk to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Step {
    /// There is a next visit; its memory has been asked for.
    Continue,
    /// The walk is over: [`Walk::nearest`] holds its answer.
    Done,
}

impl Walk {
    /// The traversal of `ray` within `t_max`, at the root of a non-empty tree, with an empty stack.
    #[inline(always)]
    pub(super) fn start(ray: &Ray, t_max: f32) -> Walk {
        Walk {
            ray: TraversalRay::new(ray),
            closest: t_max,
            found: false,
            reference: 0,
            top: 0,
        }
    }

    /// The distance of the nearest hit found, or `None`.
    #[inline(always)]
    pub(super) fn nearest(&self) -> Option<f32> {
        self.found.then_some(self.closest)
    }

    /// Visits the next node or leaf, as one turn of the loop of [`super::wide::traverse`] does,
    /// then finds the visit after it and prefetches its memory (`prefetch_leaf` for a leaf).
    /// `stack` is this walk's own, the same at every step.
    /// `visit_leaf(reference, t_max)` tests a leaf's items and returns the distance of the
    /// nearest hit closer than `t_max`. With `ANY_HIT` the walk ends at the first hit.
    #[inline(always)]
    pub(super) fn step<K: NodeKernels, const ANY_HIT: bool>(
        &mut self,
        stack: &mut WalkStack,
        nodes: &[WideNode],
        prefetch_leaf: impl Fn(u32),
        visit_leaf: impl FnOnce(u32, f32) -> Option<f32>,
    ) -> Step {
        let reference = self.reference;
        if reference & LEAF_BIT == 0 {
            let node = &nodes[reference as usize];
            let mut entry = EntryDistances::default();
            let mask =
                K::hit_children(node, &self.ray, self.closest, &mut entry) & node.used_mask();
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                let next = if mask & (mask - 1) == 0 {
                    node.children[first]
                } else {
                    // Push every entered child keeping the run sorted, farthest deepest, then
                    // take the nearest from the top.
                    let base = self.top;
                    let mut remaining = mask;
                    while remaining != 0 {
                        let lane = remaining.trailing_zeros() as usize;
                        remaining &= remaining - 1;
                        let item = stack_entry(entry[lane], node.children[lane]);
                        let mut slot = self.top;
                        // SAFETY: slots base..top were written in this loop.
                        while slot > base && unsafe { stack[slot - 1].assume_init() } < item {
                            stack[slot] = stack[slot - 1];
                            slot -= 1;
                        }
                        stack[slot] = MaybeUninit::new(item);
                        self.top += 1;
                    }
                    self.top -= 1;
                    // SAFETY: written just above.
                    unsafe { stack[self.top].assume_init() as u32 }
                };
                self.reference = next;
                prefetch_child::<K>(nodes, next, &prefetch_leaf);
                return Step::Continue;
            }
        } else if let Some(t) = visit_leaf(reference, self.closest) {
            self.closest = self.closest.min(t);
            self.found = true;
            if ANY_HIT {
                return Step::Done;
            }
        }
        while self.top > 0 {
            self.top -= 1;
            // SAFETY: every slot below `top` has been written.
            let item = unsafe { stack[self.top].assume_init() };
            if f32::from_bits((item >> 32) as u32) <= self.closest {
                self.reference = item as u32;
                prefetch_child::<K>(nodes, self.reference, &prefetch_leaf);
                return Step::Continue;
            }
        }
        Step::Done
    }
}
