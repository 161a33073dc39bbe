//! Acceleration structures: axis-aligned boxes and the bounding volume hierarchy.
//!
//! The generic [`Bvh`] knows boxes and primitive indices only; what a primitive is (a sphere, a
//! triangle, an instance) arrives as a closure at traversal time, so one BVH type serves every level
//! above the meshes. Triangle meshes get their own [`MeshAccel`]: an 8-wide BVH over packs of
//! triangles with a watertight, vectorised intersection test. Both are built by the same binned SAH
//! builder ([`BuildOptions`]).

mod aabb;
mod build;
mod bvh;
mod mesh_accel;
mod watertight;

#[cfg(test)]
pub(crate) mod test_util;

pub use aabb::Aabb;
pub use build::BuildOptions;
pub use bvh::{Bvh, LEAF_SIZE};
pub use mesh_accel::{MeshAccel, TriangleHit, MESH_BUILD_OPTIONS};
