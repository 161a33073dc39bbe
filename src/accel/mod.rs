//! Acceleration structures: axis-aligned boxes and the bounding volume hierarchy.
//!
//! The generic [`Bvh`] knows boxes and primitive indices only; what a primitive is (a sphere, a
//! triangle, an instance) arrives as a closure at traversal time, so one BVH type serves every level
//! above the meshes. Triangle meshes get their own [`MeshAccel`], whose leaves are packs of
//! triangles with a watertight, vectorised intersection test. Both are 8-wide BVHs sharing one node
//! layout, slab test and traversal loop, built by the same binned SAH builder ([`BuildOptions`])
//! and collapsed from binary to 8-wide the same way.

mod aabb;
mod build;
mod bvh;
mod interleave;
pub mod kernels;
mod mesh_accel;
pub mod packet;
mod packet_closest;
pub mod packet_shapes;
pub(crate) mod watertight;
mod wide;

#[cfg(test)]
pub(crate) mod test_util;

pub use aabb::Aabb;
pub use build::BuildOptions;
pub use bvh::{Bvh, LEAF_SIZE};
pub use kernels::{active_kernels, kernels, set_kernels, Kernels, KERNELS_VARIABLE};
#[cfg(test)]
pub(crate) use mesh_accel::FORCE_STREAMS;
pub use mesh_accel::{
    ExpectedTests, MeshAccel, TriangleHit, MESH_BUILD_OPTIONS, STREAM_MIN_BYTES, STREAM_WALKS,
};
pub(crate) use packet::for_each_lane;
pub use packet::PACKET;
pub use packet_shapes::PacketRays;
