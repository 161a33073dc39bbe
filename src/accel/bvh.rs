//! Bounding volume hierarchy over boxes, traversed with a caller-supplied primitive test.

use super::Aabb;
use crate::math::{Ray, Vec3};

/// A flattened BVH node: an inner node's first child follows it directly, the second sits at
/// `offset`; a leaf covers `count` primitives starting at `offset` in the index list.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    offset: u32,
    count: u32,
    axis: u32,
}

/// A binary BVH over a set of primitive boxes.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    indices: Vec<u32>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the hierarchy over `bounds`; primitive `i` is the one with box `bounds[i]`.
    pub fn build(bounds: &[Aabb]) -> Self {
        let mut indices: Vec<u32> = (0..bounds.len() as u32).collect();
        let centroids: Vec<Vec3> = bounds.iter().map(|b| b.centroid()).collect();
        let mut nodes = Vec::with_capacity(2 * bounds.len().max(1));
        if !bounds.is_empty() {
            build_recursive(bounds, &centroids, &mut indices, 0, &mut nodes);
        }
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
        let mut stack = [0u32; 64];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if node
                .bounds
                .hit_distance(ray.origin, inv_dir, t_max)
                .is_some()
            {
                if node.count > 0 {
                    let start = node.offset as usize;
                    for &prim in &self.indices[start..start + node.count as usize] {
                        if let Some(t) = intersect(prim, t_max) {
                            t_max = t_max.min(t);
                        }
                    }
                } else {
                    // near child first
                    let (first, second) = if negative[node.axis as usize] {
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
        let mut stack = [0u32; 64];
        let mut top = 0usize;
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if node
                .bounds
                .hit_distance(ray.origin, inv_dir, t_max)
                .is_some()
            {
                if node.count > 0 {
                    let start = node.offset as usize;
                    for &prim in &self.indices[start..start + node.count as usize] {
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

fn build_recursive(
    bounds: &[Aabb],
    centroids: &[Vec3],
    indices: &mut [u32],
    first: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let node_index = nodes.len();
    let range = &mut indices[..];
    let node_bounds = range
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(&bounds[i as usize]));
    nodes.push(Node {
        bounds: node_bounds,
        offset: first as u32,
        count: range.len() as u32,
        axis: 0,
    });
    if range.len() <= LEAF_SIZE {
        return node_index;
    }
    let centroid_bounds = Aabb::from_points(range.iter().map(|&i| centroids[i as usize]));
    let axis = centroid_bounds.longest_axis();
    if centroid_bounds.extent()[axis] <= 0.0 {
        return node_index;
    }
    let mid = range.len() / 2;
    range.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
    });
    let (left, right) = range.split_at_mut(mid);
    build_recursive(bounds, centroids, left, first, nodes);
    let second = build_recursive(bounds, centroids, right, first + mid, nodes);
    nodes[node_index] = Node {
        bounds: node_bounds,
        offset: second as u32,
        count: 0,
        axis: axis as u32,
    };
    node_index
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn empty_bvh_has_no_hits() {
        let bvh = Bvh::build(&[]);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(bvh.closest_hit(&ray, 10.0, |_, _| Some(1.0)), 10.0);
        assert!(!bvh.any_hit(&ray, 10.0, |_, _| true));
    }
}
