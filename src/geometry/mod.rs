//! Shapes: the analytic primitives of the scene format and triangle meshes.

pub mod mesh;

pub use mesh::TriangleMesh;
