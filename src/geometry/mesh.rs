//! Triangle meshes: indexed vertex data shared by every instance that places them.

use crate::math::{Vec2, Vec3};

/// An indexed triangle mesh as loaded from a file or generated; plain data, no acceleration.
///
/// `normals` and `uvs`, when present, have one entry per position.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (unit length), if any.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, if any.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as three indices into the vertex arrays, wound counter-clockwise seen from the
    /// outside (the geometric normal is `(p1 − p0) × (p2 − p0)`).
    pub triangles: Vec<[u32; 3]>,
}

/// The acceleration structure of a mesh and its hit record (defined in [`crate::accel`]).
pub use crate::accel::{MeshAccel, TriangleHit};
