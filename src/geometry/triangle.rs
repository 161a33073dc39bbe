//! Single triangles (meshes have their own accelerated representation).

use super::{error_of, ShapeHit, SurfaceHit};
use crate::accel::Aabb;
use crate::math::{Ray, Vec2, Vec3};

/// A triangle with vertices `p0, p1, p2`; its outside is the side `(p1 − p0) × (p2 − p0)` points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The three vertices in winding order.
    pub vertices: [Vec3; 3],
}

impl Triangle {
    /// Möller–Trumbore, two-sided; `uv` are the barycentrics of `p1` and `p2`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let [p0, p1, p2] = self.vertices;
        let e1 = p1 - p0;
        let e2 = p2 - p0;
        let pvec = ray.direction.cross(e2);
        let det = e1.dot(pvec);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let tvec = ray.origin - p0;
        let u = tvec.dot(pvec) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let qvec = tvec.cross(e1);
        let v = ray.direction.dot(qvec) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = e2.dot(qvec) * inv_det;
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            uv: Vec2::new(u, v),
            part: 0,
        })
    }

    /// Surface details; the point is rebuilt from barycentrics, which is more accurate than `o + t d`.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let [p0, p1, p2] = self.vertices;
        let (u, v) = (hit.uv.x, hit.uv.y);
        let point = p0 * (1.0 - u - v) + p1 * u + p2 * v;
        let normal = (p1 - p0).cross(p2 - p0).normalize();
        SurfaceHit {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: hit.uv,
            error: error_of(point),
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
}
