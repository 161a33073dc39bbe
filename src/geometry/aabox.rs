//! Axis-aligned boxes as solids.

use super::{ShapeHit, SurfaceHit};
use crate::accel::Aabb;
use crate::math::{gamma, Ray, Vec2, Vec3};

/// A solid axis-aligned box `[min, max]` with outward face normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisBox {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl AxisBox {
    /// Nearest face hit in `(0, t_max)`; from inside, the exit face. `part` is the face
    /// `axis * 2 + (1 if the max face)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let mut t_near = f32::NEG_INFINITY;
        let mut t_far = f32::INFINITY;
        let mut near_face = 0u32;
        let mut far_face = 0u32;
        for axis in 0..3 {
            let d = ray.direction[axis];
            let o = ray.origin[axis];
            if d == 0.0 {
                if o < self.min[axis] || o > self.max[axis] {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / d;
            let (mut t0, mut t1) = ((self.min[axis] - o) * inv, (self.max[axis] - o) * inv);
            let (mut f0, mut f1) = (axis as u32 * 2, axis as u32 * 2 + 1);
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
                std::mem::swap(&mut f0, &mut f1);
            }
            if t0 > t_near {
                t_near = t0;
                near_face = f0;
            }
            if t1 < t_far {
                t_far = t1;
                far_face = f1;
            }
        }
        if t_near > t_far {
            return None;
        }
        let (t, face) = if t_near > 0.0 {
            (t_near, near_face)
        } else {
            (t_far, far_face)
        };
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            uv: Vec2::ZERO,
            part: face,
        })
    }

    /// Surface details; the point is snapped onto the face plane.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let axis = (hit.part / 2) as usize;
        let is_max = hit.part % 2 == 1;
        let mut point = ray.at(hit.t);
        // o + t·d rounds twice per coordinate; the face coordinate is then exact
        let mut error = (ray.origin.abs() + (ray.direction * hit.t).abs()) * gamma(2);
        error[axis] = 0.0;
        point[axis] = if is_max {
            self.max[axis]
        } else {
            self.min[axis]
        };
        let mut normal = Vec3::ZERO;
        normal[axis] = if is_max { 1.0 } else { -1.0 };
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        let extent = self.max - self.min;
        let uv = Vec2::new(
            (point[a] - self.min[a]) / extent[a].max(f32::MIN_POSITIVE),
            (point[b] - self.min[b]) / extent[b].max(f32::MIN_POSITIVE),
        );
        SurfaceHit {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv,
            error,
        }
    }

    /// Bounding box.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> AxisBox {
        AxisBox {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        }
    }

    #[test]
    fn box_hit_from_outside_inside_and_miss() {
        let ray = Ray::new(Vec3::new(0.2, 0.3, -5.0), Vec3::Z);
        let hit = cube().intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 4.0);
        assert_eq!(cube().surface(&ray, &hit).geometric_normal, -Vec3::Z);
        let inside = Ray::new(Vec3::ZERO, Vec3::Y);
        let hit = cube().intersect(&inside, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 1.0);
        assert_eq!(
            cube().surface(&inside, &hit).geometric_normal,
            Vec3::Y,
            "outward from inside"
        );
        assert!(cube()
            .intersect(&Ray::new(Vec3::new(0.0, 2.0, -5.0), Vec3::Z), f32::INFINITY)
            .is_none());
        assert!(
            cube()
                .intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z), f32::INFINITY)
                .is_none(),
            "behind"
        );
    }
}
