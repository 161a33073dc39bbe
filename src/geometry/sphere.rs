//! Spheres.

use super::{ShapeHit, SurfaceHit};
use crate::accel::Aabb;
use crate::math::{gamma, Ray, Vec2, Vec3};

/// A sphere given by centre and radius; a solid whose normals point outward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
}

impl Sphere {
    /// Nearest root of `|o + t d − c|² = r²` in `(0, t_max)`.
    ///
    /// Uses the numerically stable form (the discriminant from `r² − |f − (f·d̂)d̂|²`, Hearn–Baker /
    /// Ray Tracing Gems ch. 7) so grazing rays and far-away spheres stay accurate in `f32`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let f = ray.origin - self.center;
        let a = ray.direction.length_squared();
        let b = -f.dot(ray.direction);
        let perpendicular = f + ray.direction * (b / a);
        let discriminant = a * (self.radius * self.radius - perpendicular.length_squared());
        if discriminant < 0.0 {
            return None;
        }
        let root = discriminant.sqrt();
        // q has the sign of b so that no cancellation happens; t0 = c/q, t1 = q/a
        let c = f.length_squared() - self.radius * self.radius;
        let q = b + root.copysign(b);
        let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q / a) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let t = if t0 > 0.0 { t0 } else { t1 };
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            uv: Vec2::ZERO,
            part: 0,
        })
    }

    /// Surface details at a hit.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.surface_with(ray, hit, true)
    }

    /// Surface details at a hit; the texture coordinates (an `atan2` and an `acos`, a noticeable
    /// share of a render's time) are computed only with `with_uv`, and are zero otherwise.
    /// Always inlined, so that the render path's AVX2 copies ([`mod@crate::accel::kernels`])
    /// take it in.
    #[inline(always)]
    pub fn surface_with(&self, ray: &Ray, hit: &ShapeHit, with_uv: bool) -> SurfaceHit {
        let raw = ray.at(hit.t);
        let normal = (raw - self.center).normalize();
        // re-project onto the sphere: removes most of the error of o + t d
        let point = self.center + normal * self.radius;
        let uv = if with_uv {
            let phi = normal.z.atan2(normal.x);
            let theta = normal.y.clamp(-1.0, 1.0).acos();
            Vec2::new(
                0.5 + phi / std::f32::consts::TAU,
                theta / std::f32::consts::PI,
            )
        } else {
            Vec2::ZERO
        };
        // The re-projected point lies at distance r·|n̂| from the centre: the normalisation and the
        // scaling round by γ(6) of r (pbrt-v4 §6.8.5 has γ(5) for a centred sphere), and adding
        // the centre by one more ulp of each coordinate.
        let error = (normal * self.radius).abs() * gamma(6) + point.abs() * gamma(1);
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
        Aabb::new(self.center - self.radius, self.center + self.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Sphere {
        Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        }
    }

    #[test]
    fn skipping_uv_changes_nothing_else_and_uv_follows_the_angles() {
        let s = unit();
        let ray = Ray::new(Vec3::new(0.3, 0.4, 5.0), -Vec3::Z);
        let hit = s.intersect(&ray, f32::INFINITY).unwrap();
        let (full, bare) = (s.surface(&ray, &hit), s.surface_with(&ray, &hit, false));
        assert_eq!(full.point, bare.point);
        assert_eq!(full.geometric_normal, bare.geometric_normal);
        assert_eq!(full.error, bare.error);
        assert_eq!(bare.uv, Vec2::ZERO);
        // u = 1/2 + atan2(z, x)/2π, v = acos(y)/π at the normal (0.3, 0.4, √0.75)
        let z = 0.75f32.sqrt();
        let expected = Vec2::new(
            0.5 + z.atan2(0.3) / std::f32::consts::TAU,
            0.4f32.acos() / std::f32::consts::PI,
        );
        assert!((full.uv - expected).length() < 1e-5, "{}", full.uv);
    }

    #[test]
    fn hit_from_outside_gives_the_near_root() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let hit = unit().intersect(&ray, f32::INFINITY).unwrap();
        assert!((hit.t - 4.0).abs() < 1e-6);
        let s = unit().surface(&ray, &hit);
        assert!((s.geometric_normal - -Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn miss_inside_tangent_and_behind() {
        let s = unit();
        assert!(
            s.intersect(&Ray::new(Vec3::new(0.0, 2.0, -5.0), Vec3::Z), f32::INFINITY)
                .is_none(),
            "miss"
        );
        let inside = s
            .intersect(&Ray::new(Vec3::ZERO, Vec3::X), f32::INFINITY)
            .unwrap();
        assert!(
            (inside.t - 1.0).abs() < 1e-6,
            "from the centre the far root at 1"
        );
        let n = s
            .surface(&Ray::new(Vec3::ZERO, Vec3::X), &inside)
            .geometric_normal;
        assert!(
            (n - Vec3::X).length() < 1e-6,
            "normal stays outward from inside"
        );
        // tangent: touches at exactly one point (y = 1)
        let tangent = s.intersect(&Ray::new(Vec3::new(-3.0, 1.0, 0.0), Vec3::X), f32::INFINITY);
        assert!(tangent.is_some_and(|h| (h.t - 3.0).abs() < 1e-3));
        assert!(
            s.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z), f32::INFINITY)
                .is_none(),
            "behind"
        );
        assert!(
            s.intersect(&Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z), 3.9)
                .is_none(),
            "beyond t_max"
        );
    }

    #[test]
    fn far_and_tiny_spheres_are_accurate() {
        let far = Sphere {
            center: Vec3::new(0.0, 0.0, 1e4),
            radius: 1.0,
        };
        let hit = far
            .intersect(&Ray::new(Vec3::ZERO, Vec3::Z), f32::INFINITY)
            .unwrap();
        assert!((hit.t - 9999.0).abs() < 1e-2);
        let tiny = Sphere {
            center: Vec3::splat(1e-3),
            radius: 1e-4,
        };
        let dir = (tiny.center - Vec3::ZERO).normalize();
        let hit = tiny
            .intersect(&Ray::new(Vec3::ZERO, dir), f32::INFINITY)
            .unwrap();
        assert!((hit.t - (1e-3 * 3f32.sqrt() - 1e-4)).abs() < 1e-8);
    }
}
