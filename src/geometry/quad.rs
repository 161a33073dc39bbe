//! Parallelograms `corner + s·edge1 + t·edge2`, `s, t ∈ [0, 1]`.

use super::{error_of, ShapeHit, SurfaceHit};
use crate::accel::Aabb;
use crate::math::{Ray, Vec2, Vec3};

/// A parallelogram; its outside is the side `edge1 × edge2` points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad {
    /// One corner.
    pub corner: Vec3,
    /// First edge from the corner.
    pub edge1: Vec3,
    /// Second edge from the corner.
    pub edge2: Vec3,
}

impl Quad {
    /// Unit normal `edge1 × edge2`.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.edge1.cross(self.edge2).normalize()
    }

    /// Hit distance, with the parallelogram coordinates `(s, t)` in `uv`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        // Möller–Trumbore without the u + v ≤ 1 test
        let pvec = ray.direction.cross(self.edge2);
        let det = self.edge1.dot(pvec);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv_det = 1.0 / det;
        let tvec = ray.origin - self.corner;
        let s = tvec.dot(pvec) * inv_det;
        if !(0.0..=1.0).contains(&s) {
            return None;
        }
        let qvec = tvec.cross(self.edge1);
        let t_param = ray.direction.dot(qvec) * inv_det;
        if !(0.0..=1.0).contains(&t_param) {
            return None;
        }
        let t = self.edge2.dot(qvec) * inv_det;
        (t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            uv: Vec2::new(s, t_param),
            part: 0,
        })
    }

    /// Surface details.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let point = self.corner + self.edge1 * hit.uv.x + self.edge2 * hit.uv.y;
        let normal = self.normal();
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
        let c = self.corner;
        Aabb::from_points([
            c,
            c + self.edge1,
            c + self.edge2,
            c + self.edge1 + self.edge2,
        ])
    }

    /// Area.
    pub fn area(&self) -> f32 {
        self.edge1.cross(self.edge2).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_hits_inside_and_misses_outside() {
        let q = Quad {
            corner: Vec3::new(-1.0, 0.0, -1.0),
            edge1: Vec3::new(2.0, 0.0, 0.0),
            edge2: Vec3::new(0.0, 0.0, 2.0),
        };
        let down = Ray::new(Vec3::new(0.9, 1.0, 0.9), -Vec3::Y);
        let hit = q.intersect(&down, f32::INFINITY).unwrap();
        assert!((hit.t - 1.0).abs() < 1e-6);
        assert!((hit.uv - Vec2::new(0.95, 0.95)).length() < 1e-6);
        // beyond the triangle half a triangle test would miss
        assert!(q
            .intersect(&Ray::new(Vec3::new(1.1, 1.0, 0.0), -Vec3::Y), f32::INFINITY)
            .is_none());
        assert_eq!(q.normal(), -Vec3::Y, "x × z points down");
        assert_eq!(q.area(), 4.0);
    }
}
