//! Bounding volume hierarchy over boxes, traversed with a caller-supplied primitive test.

use super::build::{build_binary, BuildNode, BuildOptions, PrimRef, MAX_DEPTH};
use super::Aabb;
use crate::math::Ray;

/// A flattened 32-byte BVH node: an inner node's first child follows it directly, the second sits
/// at `offset`; a leaf covers `count` primitives starting at `offset` in the index list.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    offset: u32,
    /// Leaf: the primitive count (≥ 1). Inner: 0 in the low 30 bits and the axis along which the
    /// children are ordered (`first` nearer for rays going the positive way) in the top two bits.
    count_and_axis: u32,
}

const AXIS_SHIFT: u32 = 30;
const COUNT_MASK: u32 = (1 << AXIS_SHIFT) - 1;

impl Node {
    #[inline(always)]
    fn count(&self) -> u32 {
        self.count_and_axis & COUNT_MASK
    }

    #[inline(always)]
    fn axis(&self) -> usize {
        (self.count_and_axis >> AXIS_SHIFT) as usize
    }
}

/// A binary BVH over a set of primitive boxes, built with the binned surface area heuristic.
///
/// No root-to-leaf path is deeper than 64 nodes (the build falls back to median splits before that),
/// so traversal uses a fixed stack that cannot overflow.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    indices: Vec<u32>,
}

/// Primitives per leaf at most.
pub const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the hierarchy over `bounds`; primitive `i` is the one with box `bounds[i]`. Boxes that
    /// are empty or not finite are left out (nothing can hit them).
    pub fn build(bounds: &[Aabb]) -> Self {
        Self::build_with(bounds, &BuildOptions::OBJECTS)
    }

    /// [`Bvh::build`] with explicit build options ([`BuildOptions::OBJECTS`] by default, whose leaves
    /// hold at most [`LEAF_SIZE`] primitives).
    pub fn build_with(bounds: &[Aabb], options: &BuildOptions) -> Self {
        let prims: Vec<PrimRef> = bounds
            .iter()
            .enumerate()
            .filter(|(_, b)| !b.is_empty() && b.min.is_finite() && b.max.is_finite())
            .map(|(i, b)| PrimRef::new(b, i as u32))
            .collect();
        let tree = build_binary(prims, options);
        let mut nodes = Vec::with_capacity(tree.nodes.len());
        if !tree.nodes.is_empty() {
            flatten(&tree.nodes, 0, &mut nodes);
        }
        let indices = tree.prims.iter().map(|p| p.index()).collect();
        Bvh { nodes, indices }
    }

    /// The box around everything, empty when there are no primitives.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Bytes held by the nodes and index list.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.indices.len() * 4
    }

    /// Finds the closest hit: `intersect(primitive, t_max)` returns the primitive's hit distance
    /// when it is closer than `t_max` (the closure records whatever else it needs). Returns the
    /// distance of the closest hit found, or `t_max` when nothing was hit.
    #[inline]
    pub fn closest_hit(
        &self,
        ray: &Ray,
        mut t_max: f32,
        mut intersect: impl FnMut(u32, f32) -> Option<f32>,
    ) -> f32 {
        if self.nodes.is_empty() {
            return t_max;
        }
        let inv_dir = ray.direction.recip();
        let negative = [inv_dir.x < 0.0, inv_dir.y < 0.0, inv_dir.z < 0.0];
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if node
                .bounds
                .hit_distance(ray.origin, inv_dir, t_max)
                .is_some()
            {
                if node.count() > 0 {
                    let start = node.offset as usize;
                    for &prim in &self.indices[start..start + node.count() as usize] {
                        if let Some(t) = intersect(prim, t_max) {
                            t_max = t_max.min(t);
                        }
                    }
                } else {
                    // near child first
                    let (first, second) = if negative[node.axis()] {
                        (node.offset as usize, current + 1)
                    } else {
                        (current + 1, node.offset as usize)
                    };
                    stack[top] = second as u32;
                    top += 1;
                    current = first;
                    continue;
                }
            }
            if top == 0 {
                return t_max;
            }
            top -= 1;
            current = stack[top] as usize;
        }
    }

    /// True as soon as `occludes(primitive, t_max)` reports a hit: the any-hit query for shadow
    /// rays, which stops at the first blocker.
    #[inline]
    pub fn any_hit(
        &self,
        ray: &Ray,
        t_max: f32,
        mut occludes: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv_dir = ray.direction.recip();
        let mut stack = [0u32; MAX_DEPTH];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if node
                .bounds
                .hit_distance(ray.origin, inv_dir, t_max)
                .is_some()
            {
                if node.count() > 0 {
                    let start = node.offset as usize;
                    for &prim in &self.indices[start..start + node.count() as usize] {
                        if occludes(prim, t_max) {
                            return true;
                        }
                    }
                } else {
                    stack[top] = node.offset;
                    top += 1;
                    current += 1;
                    continue;
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            current = stack[top] as usize;
        }
    }
}

/// Copies the subtree at arena index `at` into `out` in depth-first order; returns its index there.
fn flatten(arena: &[BuildNode], at: usize, out: &mut Vec<Node>) -> usize {
    let node = arena[at];
    let index = out.len();
    out.push(Node {
        bounds: node.bounds,
        offset: node.right_or_first,
        count_and_axis: node.count,
    });
    if !node.is_leaf() {
        let (left, right) = (at + 1, node.right_or_first as usize);
        // Order children along the axis that separates their centres most.
        let gap = arena[right].bounds.centroid() - arena[left].bounds.centroid();
        let axis = gap.abs().max_position();
        let (first, second) = if gap[axis] >= 0.0 {
            (left, right)
        } else {
            (right, left)
        };
        flatten(arena, first, out);
        let second_index = flatten(arena, second, out);
        out[index].offset = second_index as u32;
        out[index].count_and_axis = (axis as u32) << AXIS_SHIFT;
    }
    index
}

#[cfg(test)]
mod tests {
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

    /// Random boxes of random sizes, random rays, every build preset: the closest box and occlusion
    /// agree with testing every box.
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
                let bvh = Bvh::build_with(&boxes, options);
                for _ in 0..200 {
                    let ray = random_ray(&mut rng);
                    let inv = ray.direction.recip();
                    let brute = boxes
                        .iter()
                        .filter_map(|b| b.hit_distance(ray.origin, inv, f32::INFINITY))
                        .fold(f32::INFINITY, f32::min);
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

    #[test]
    fn coincident_boxes_get_small_leaves_and_are_all_reachable() {
        let boxes = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 100];
        let bvh = Bvh::build(&boxes);
        assert!(bvh.nodes.iter().all(|n| n.count() as usize <= LEAF_SIZE));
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
        fn depth(bvh: &Bvh, node: usize) -> usize {
            let n = &bvh.nodes[node];
            if n.count() > 0 {
                0
            } else {
                1 + depth(bvh, node + 1).max(depth(bvh, n.offset as usize))
            }
        }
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
        assert!(depth(&bvh, 0) <= MAX_DEPTH);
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
}
