//! Infinite planes.

use super::{plane_projection_error, ShapeHit, SurfaceHit};
use crate::math::{Frame, Ray, Vec2, Vec3};

/// The plane through `point` with unit `normal` (the normal defines its outside).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
}

impl Plane {
    /// Hit distance in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let denominator = self.normal.dot(ray.direction);
        if denominator == 0.0 {
            return None;
        }
        let t = (self.point - ray.origin).dot(self.normal) / denominator;
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            uv: Vec2::ZERO,
            part: 0,
        })
    }

    /// Surface details; `uv` are coordinates along a frame in the plane (for textures).
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let raw = ray.at(hit.t);
        // project back onto the plane
        let point = raw - self.normal * (raw - self.point).dot(self.normal);
        let frame = Frame::from_z(self.normal);
        let local = point - self.point;
        let uv = Vec2::new(local.dot(frame.x), local.dot(frame.y));
        SurfaceHit {
            point,
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv,
            error: plane_projection_error(raw, self.point, self.normal),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_hits_from_both_sides_and_misses_parallel() {
        let p = Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
        };
        let down = Ray::new(Vec3::new(1.0, 2.0, 3.0), -Vec3::Y);
        assert_eq!(p.intersect(&down, f32::INFINITY).unwrap().t, 2.0);
        let up = Ray::new(Vec3::new(1.0, -2.0, 3.0), Vec3::Y);
        assert_eq!(p.intersect(&up, f32::INFINITY).unwrap().t, 2.0);
        assert!(p
            .intersect(&Ray::new(Vec3::Y, Vec3::X), f32::INFINITY)
            .is_none());
        assert!(
            p.intersect(&Ray::new(Vec3::Y, Vec3::Y), f32::INFINITY)
                .is_none(),
            "behind"
        );
        let s = p.surface(&down, &p.intersect(&down, f32::INFINITY).unwrap());
        assert!(s.point.y.abs() < 1e-7);
    }
}
