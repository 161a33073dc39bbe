//! Flat disks (used by disk lights).

use super::{plane_projection_error, ShapeHit, SurfaceHit};
use crate::accel::Aabb;
use crate::math::{Ray, Vec2, Vec3};

/// A disk of `radius` around `center`, facing `normal` (unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre.
    pub center: Vec3,
    /// Unit normal: the outside.
    pub normal: Vec3,
    /// Radius (> 0).
    pub radius: f32,
}

impl Disk {
    /// Hit distance in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let denominator = self.normal.dot(ray.direction);
        if denominator == 0.0 {
            return None;
        }
        let t = (self.center - ray.origin).dot(self.normal) / denominator;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        let offset = ray.at(t) - self.center;
        (offset.length_squared() <= self.radius * self.radius).then_some(ShapeHit {
            t,
            uv: Vec2::ZERO,
            part: 0,
        })
    }

    /// Surface details.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let raw = ray.at(hit.t);
        let point = raw - self.normal * (raw - self.center).dot(self.normal);
        let r = (point - self.center).length() / self.radius;
        SurfaceHit {
            point,
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv: Vec2::new(r, 0.0),
            error: plane_projection_error(raw, self.center, self.normal),
        }
    }

    /// Bounding box (tight per axis: the disk's extent along axis i is `r·sqrt(1 − n_i²)`).
    pub fn bounds(&self) -> Aabb {
        let n = self.normal;
        let half = Vec3::new(
            (1.0 - n.x * n.x).max(0.0).sqrt(),
            (1.0 - n.y * n.y).max(0.0).sqrt(),
            (1.0 - n.z * n.z).max(0.0).sqrt(),
        ) * self.radius;
        Aabb::new(self.center - half, self.center + half)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_hit_inside_radius_only() {
        let d = Disk {
            center: Vec3::new(0.0, 3.0, 0.0),
            normal: -Vec3::Y,
            radius: 0.5,
        };
        assert!(
            (d.intersect(&Ray::new(Vec3::new(0.4, 0.0, 0.0), Vec3::Y), f32::INFINITY)
                .unwrap()
                .t
                - 3.0)
                .abs()
                < 1e-6
        );
        assert!(d
            .intersect(&Ray::new(Vec3::new(0.4, 0.0, 0.4), Vec3::Y), f32::INFINITY)
            .is_none());
        let b = d.bounds();
        assert!((b.max.x - 0.5).abs() < 1e-6 && b.max.y == 3.0);
    }
}
