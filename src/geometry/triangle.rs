//! Single triangles (meshes have their own accelerated representation).

use super::{barycentric_point_error, ShapeHit, SurfaceHit};
use crate::accel::watertight::{intersect_triangle, RayShear};
use crate::accel::Aabb;
use crate::math::{Ray, Vec2, Vec3};

/// A triangle with vertices `p0, p1, p2`; its outside is the side `(p1 − p0) × (p2 − p0)` points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The three vertices in winding order.
    pub vertices: [Vec3; 3],
}

impl Triangle {
    /// The watertight test that meshes use ([`crate::accel`]), two-sided; `uv` are the
    /// barycentrics of `p1` and `p2`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let hit = intersect_triangle(&RayShear::new(ray), self.vertices, t_max)?;
        Some(ShapeHit {
            t: hit.t,
            uv: Vec2::new(hit.u, hit.v),
            part: 0,
        })
    }

    /// Surface details; the point is rebuilt from barycentrics, which is more accurate than `o + t d`.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let [p0, p1, p2] = self.vertices;
        let (u, v) = (hit.uv.x, hit.uv.y);
        let w = 1.0 - u - v;
        let point = p0 * w + p1 * u + p2 * v;
        let normal = (p1 - p0).cross(p2 - p0).normalize();
        SurfaceHit {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: hit.uv,
            error: barycentric_point_error(self.vertices, [w, u, v]),
        }
    }

    /// Bounding box.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.vertices)
    }

    /// Twice the area; zero for a degenerate triangle.
    pub fn double_area(&self) -> f32 {
        let [p0, p1, p2] = self.vertices;
        (p1 - p0).cross(p2 - p0).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle {
            vertices: [Vec3::ZERO, Vec3::X, Vec3::Y],
        }
    }

    #[test]
    fn hit_gives_barycentrics_and_winding_normal() {
        let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z);
        let hit = tri().intersect(&ray, f32::INFINITY).unwrap();
        assert!((hit.t - 1.0).abs() < 1e-6);
        assert!((hit.uv - Vec2::new(0.25, 0.25)).length() < 1e-6);
        let s = tri().surface(&ray, &hit);
        assert_eq!(s.geometric_normal, Vec3::Z);
        // two-sided: from below too
        assert!(tri()
            .intersect(
                &Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z),
                f32::INFINITY
            )
            .is_some());
    }

    #[test]
    fn misses_outside_parallel_and_behind() {
        let t = tri();
        assert!(t
            .intersect(&Ray::new(Vec3::new(0.8, 0.8, 1.0), -Vec3::Z), f32::INFINITY)
            .is_none());
        assert!(t
            .intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::X), f32::INFINITY)
            .is_none());
        assert!(t
            .intersect(&Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::Z), f32::INFINITY)
            .is_none());
    }

    #[test]
    fn two_triangles_sharing_an_edge_leave_no_crack() {
        // rays exactly through the shared diagonal of a far-away, skewed pair hit one of them
        let (a, b, c, d) = (
            Vec3::new(1e4, 0.0, 1e4),
            Vec3::new(1e4 + 3.0, 0.1, 1e4),
            Vec3::new(1e4 + 3.0, 0.2, 1e4 + 7.0),
            Vec3::new(1e4, 0.1, 1e4 + 7.0),
        );
        let (t0, t1) = (
            Triangle {
                vertices: [a, b, c],
            },
            Triangle {
                vertices: [a, c, d],
            },
        );
        // (interior points of the diagonal: its ends are on the pair's outer boundary)
        for i in 1..64 {
            let on_edge = a + (c - a) * (i as f32 / 64.0);
            let ray = Ray::new(
                on_edge + Vec3::new(0.3, 5.0, -0.2),
                Vec3::new(-0.3, -5.0, 0.2),
            );
            assert!(
                t0.intersect(&ray, f32::INFINITY).is_some()
                    || t1.intersect(&ray, f32::INFINITY).is_some(),
                "crack at {on_edge}"
            );
        }
    }
}
