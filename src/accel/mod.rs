//! Acceleration structures: axis-aligned boxes and the bounding volume hierarchy.
//!
//! The BVH knows boxes and primitive indices only; what a primitive is (a sphere, a triangle, an
//! instance) arrives as a closure at traversal time, so one BVH type serves every level.

mod aabb;
mod bvh;

pub use aabb::Aabb;
pub use bvh::Bvh;
