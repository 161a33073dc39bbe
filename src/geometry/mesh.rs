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

impl TriangleMesh {
    /// Surface details of a hit on triangle `hit.triangle` (object space): the point and normals
    /// interpolated with the hit's barycentrics, and the point's rounding-error bound.
    #[inline]
    pub fn surface(&self, hit: &TriangleHit) -> crate::geometry::SurfaceHit {
        let [i0, i1, i2] = self.triangles[hit.triangle as usize].map(|i| i as usize);
        let p = &self.positions;
        let (u, v, w) = (hit.u, hit.v, 1.0 - hit.u - hit.v);
        let point = p[i0] * w + p[i1] * u + p[i2] * v;
        let geometric_normal = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalize_or_zero();
        let shading_normal = match &self.normals {
            Some(n) => {
                let s = (n[i0] * w + n[i1] * u + n[i2] * v).normalize_or_zero();
                // keep the interpolated normal on the geometric side
                if s == Vec3::ZERO {
                    geometric_normal
                } else if s.dot(geometric_normal) < 0.0 {
                    -s
                } else {
                    s
                }
            }
            None => geometric_normal,
        };
        let uv = match &self.uvs {
            Some(t) => t[i0] * w + t[i1] * u + t[i2] * v,
            None => Vec2::new(u, v),
        };
        crate::geometry::SurfaceHit {
            point,
            geometric_normal,
            shading_normal,
            uv,
            error: super::barycentric_point_error([p[i0], p[i1], p[i2]], [w, u, v]),
        }
    }
}
