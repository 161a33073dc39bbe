//! Triangle meshes: indexed vertex data shared by every instance that places them, with the
//! optional per-vertex attributes (shading normals, texture coordinates, colours, tangents), their
//! interpolation at a hit, and the generation of tangents for normal maps.
//!
//! Tangent generation ([`generate_tangents`]) is MikkTSpace-like without MikkTSpace's vertex
//! splitting: each triangle's `∂p/∂u` and `∂p/∂v` are solved from its positions and texture
//! coordinates, summed per vertex (the unnormalised derivatives, which weights each triangle by
//! its area in texture space as Lengyel's method does), and then Gram–Schmidt orthogonalised
//! against the vertex normal. The handedness `w` is the sign that makes `w·(n × t)` point to the
//! image's *up*, which is `−∂p/∂v` in glint's texture coordinates (`v` grows downwards, glTF's
//! convention), so that `bitangent = w·(n × t)` as glTF defines it.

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
    /// Per-vertex linear RGBA colours (glTF `COLOR_0`; alpha 1 for RGB data), multiplying the
    /// material's base colour, if any.
    pub colors: Option<Vec<[f32; 4]>>,
    /// Per-vertex tangents for normal maps: unit `xyz` along `+u`, `w = ±1` the handedness of
    /// the bitangent `w·(n × t)` (glTF `TANGENT`, or [`generate_tangents`]), if any.
    pub tangents: Option<Vec<[f32; 4]>>,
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

impl TriangleMesh {
    /// Asks for the memory [`TriangleMesh::surface`] will read for hits on `triangles`: their
    /// vertex indices first, all at once, then the positions, normals and texture coordinates
    /// those name. Hits on a large mesh by incoherent rays would otherwise wait for each of these
    /// misses in turn. Only a hint: nothing changes but when the memory arrives.
    #[inline]
    pub fn prefetch_surfaces(&self, triangles: impl Iterator<Item = u32> + Clone) {
        for t in triangles.clone() {
            if let Some(corners) = self.triangles.get(t as usize) {
                prefetch(corners);
            }
        }
        for t in triangles {
            let Some(corners) = self.triangles.get(t as usize) else {
                continue;
            };
            for &i in corners {
                let i = i as usize;
                if let Some(p) = self.positions.get(i) {
                    prefetch(p);
                }
                if let Some(n) = self.normals.as_ref().and_then(|n| n.get(i)) {
                    prefetch(n);
                }
                if let Some(uv) = self.uvs.as_ref().and_then(|uv| uv.get(i)) {
                    prefetch(uv);
                }
            }
        }
    }

    /// The interpolated vertex colour at a hit, when the mesh has colours.
    #[inline]
    pub fn color_at(&self, hit: &TriangleHit) -> Option<[f32; 4]> {
        let colors = self.colors.as_ref()?;
        let [i0, i1, i2] = self.triangles[hit.triangle as usize].map(|i| i as usize);
        let (u, v, w) = (hit.u, hit.v, 1.0 - hit.u - hit.v);
        let (a, b, c) = (colors[i0], colors[i1], colors[i2]);
        Some(std::array::from_fn(|k| a[k] * w + b[k] * u + c[k] * v))
    }

    /// The interpolated (not normalised) object-space tangent and the handedness at a hit, when
    /// the mesh has tangents. The handedness is the first vertex's: a triangle whose vertices
    /// disagree straddles a UV mirror seam, where no choice is right.
    #[inline]
    pub fn tangent_at(&self, hit: &TriangleHit) -> Option<(Vec3, f32)> {
        let tangents = self.tangents.as_ref()?;
        let [i0, i1, i2] = self.triangles[hit.triangle as usize].map(|i| i as usize);
        let (u, v, w) = (hit.u, hit.v, 1.0 - hit.u - hit.v);
        let t = |i: usize| Vec3::new(tangents[i][0], tangents[i][1], tangents[i][2]);
        let sign = if tangents[i0][3] < 0.0 { -1.0 } else { 1.0 };
        Some((t(i0) * w + t(i1) * u + t(i2) * v, sign))
    }

    /// Bytes held by the optional colour and tangent attributes (for memory estimates).
    pub fn attribute_bytes(&self) -> usize {
        self.colors.as_ref().map_or(0, |c| c.len() * 16)
            + self.tangents.as_ref().map_or(0, |t| t.len() * 16)
    }
}

/// Hints that `item` will be read soon ([`crate::accel::kernels::prefetch_items`]).
#[inline(always)]
fn prefetch<T>(item: &T) {
    crate::accel::kernels::prefetch_items(item, 1);
}

/// A unit vector perpendicular to `n`, chosen deterministically (for tangents that the texture
/// coordinates cannot determine).
#[inline]
pub fn any_perpendicular(n: Vec3) -> Vec3 {
    // the axis least aligned with n keeps the cross product well conditioned
    let a = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    n.cross(a).cross(n).normalize_or_zero()
}

/// Per-vertex tangents of a mesh with texture coordinates (see the module doc); `None` without
/// texture coordinates. Vertex normals are the mesh's or, without them, area-weighted ones.
pub fn generate_tangents(mesh: &TriangleMesh) -> Option<Vec<[f32; 4]>> {
    let uvs = mesh.uvs.as_ref()?;
    let n = mesh.positions.len();
    let computed;
    let normals = match &mesh.normals {
        Some(normals) => normals,
        None => {
            computed =
                crate::mesh_io::area_weighted_vertex_normals(&mesh.positions, &mesh.triangles);
            &computed
        }
    };
    // f64 sums: large meshes add many small terms per vertex
    let mut dpdu = vec![glam::DVec3::ZERO; n];
    let mut dpdv = vec![glam::DVec3::ZERO; n];
    for tri in &mesh.triangles {
        let [i0, i1, i2] = tri.map(|i| i as usize);
        let p0 = mesh.positions[i0].as_dvec3();
        let e1 = mesh.positions[i1].as_dvec3() - p0;
        let e2 = mesh.positions[i2].as_dvec3() - p0;
        let t0 = uvs[i0].as_dvec2();
        let d1 = uvs[i1].as_dvec2() - t0;
        let d2 = uvs[i2].as_dvec2() - t0;
        let det = d1.x * d2.y - d2.x * d1.y;
        if det == 0.0 || !det.is_finite() {
            continue;
        }
        // solve [e1 e2] = [∂p/∂u ∂p/∂v] · [d1 d2]
        let du = (e1 * d2.y - e2 * d1.y) / det;
        let dv = (e2 * d1.x - e1 * d2.x) / det;
        // Lengyel weights each triangle's derivatives by its texture-space area |det|/2, and
        // the derivatives already scale as 1/det: multiplying by |det| gives the
        // position-space-area weighting of the accumulated directions
        let weight = det.abs();
        for i in [i0, i1, i2] {
            dpdu[i] += du * weight;
            dpdv[i] += dv * weight;
        }
    }
    Some(
        (0..n)
            .map(|i| {
                let normal = normals[i].as_dvec3();
                let t = dpdu[i] - normal * normal.dot(dpdu[i]);
                let t = if t.length_squared() > 1e-30 {
                    t.normalize().as_vec3()
                } else {
                    any_perpendicular(normals[i])
                };
                // the image's up is −∂p/∂v (v grows downwards)
                let up = -dpdv[i];
                let w = if normal.cross(t.as_dvec3()).dot(up) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                [t.x, t.y, t.z, w]
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit quad in the z = 0 plane facing +z, with the image upright seen from +z: `u`
    /// along +x and `v` (down the image) along −y.
    fn unit_quad() -> TriangleMesh {
        TriangleMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            normals: Some(vec![Vec3::Z; 4]),
            uvs: Some(vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ]),
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            ..TriangleMesh::default()
        }
    }

    #[test]
    fn tangents_of_the_unit_quad_point_along_u_with_positive_handedness() {
        let t = generate_tangents(&unit_quad()).unwrap();
        for tangent in &t {
            // ∂p/∂u = +x; n × t = z × x = +y = image up = −∂p/∂v: w = +1
            assert_eq!(*tangent, [1.0, 0.0, 0.0, 1.0]);
        }
    }

    #[test]
    fn mirrored_uvs_flip_the_handedness_and_rotated_uvs_rotate_the_tangent() {
        let mut mesh = unit_quad();
        // v up the image along +y instead: the image is seen mirrored vertically
        for uv in mesh.uvs.as_mut().unwrap() {
            uv.y = 1.0 - uv.y;
        }
        for tangent in generate_tangents(&mesh).unwrap() {
            assert_eq!(tangent, [1.0, 0.0, 0.0, -1.0]);
        }
        // u along +y, v along +x: ∂p/∂u = +y; n × t = −x = −∂p/∂v: w = +1
        let mut mesh = unit_quad();
        let p = mesh.positions.clone();
        mesh.uvs = Some(p.iter().map(|p| Vec2::new(p.y, p.x)).collect());
        for tangent in generate_tangents(&mesh).unwrap() {
            assert_eq!(tangent, [0.0, 1.0, 0.0, 1.0]);
        }
    }

    #[test]
    fn tangents_are_orthogonalised_against_the_vertex_normal() {
        let mut mesh = unit_quad();
        let tilted = Vec3::new(1.0, 0.0, 1.0).normalize();
        mesh.normals = Some(vec![tilted; 4]);
        for tangent in generate_tangents(&mesh).unwrap() {
            // x minus its projection on (1, 0, 1)/√2 is (1, 0, −1)/2, normalised (1, 0, −1)/√2
            let t = Vec3::new(tangent[0], tangent[1], tangent[2]);
            assert!(
                (t - Vec3::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6,
                "{t}"
            );
            assert!(t.dot(tilted).abs() < 1e-6);
        }
        // no texture coordinates, no tangents
        mesh.uvs = None;
        assert!(generate_tangents(&mesh).is_none());
    }

    #[test]
    fn colours_and_tangents_interpolate_with_the_barycentrics() {
        let mut mesh = unit_quad();
        mesh.colors = Some(vec![
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 0.5],
            [0.0, 0.0, 1.0, 0.0],
            [1.0, 1.0, 1.0, 1.0],
        ]);
        mesh.tangents = generate_tangents(&mesh);
        let hit = TriangleHit {
            triangle: 0,
            u: 0.25,
            v: 0.5,
            t: 1.0,
        };
        let c = mesh.color_at(&hit).unwrap();
        // weights (w, u, v) = (0.25, 0.25, 0.5) on vertices 0, 1, 2
        assert_eq!(c, [0.25, 0.25, 0.5, 0.25 + 0.125]);
        let (t, w) = mesh.tangent_at(&hit).unwrap();
        assert!((t - Vec3::X).length() < 1e-6);
        assert_eq!(w, 1.0);
        assert_eq!(mesh.attribute_bytes(), 4 * 16 * 2);
    }
}
