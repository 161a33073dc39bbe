//! Transforms for placed geometry: object-to-world, its inverse, and the normal matrix.
//!
//! ```toml
//! [[objects]]
//! type = "instance"
//! geometry = "bunny"
//! transform = [ { scale = 8 }, { rotate = { axis = [0, 1, 0], degrees = 30 } }, { translate = [1, 0, 0] } ]
//! # or: matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]   (row-major, affine)
//! ```
//!
//! Rays enter object space through the inverse transform without renormalising the direction, so
//! the hit distance `t` is the same in both spaces; normals return through the inverse transpose,
//! which keeps them perpendicular to the surface under non-uniform scale and outward under mirroring.

use glam::{Affine3A, Mat3, Mat4, Vec3A};

use crate::accel::Aabb;
use crate::math::{Ray, Vec3};

/// An invertible affine transform with its inverse and normal matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    to_world: Affine3A,
    to_object: Affine3A,
    normal_to_world: Mat3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        to_world: Affine3A::IDENTITY,
        to_object: Affine3A::IDENTITY,
        normal_to_world: Mat3::IDENTITY,
    };

    /// From an affine object-to-world map; `None` when it is singular or not finite.
    pub fn from_affine(to_world: Affine3A) -> Option<Self> {
        let m = to_world.matrix3;
        let det = m.determinant();
        // Hadamard: |det| ≤ product of the column lengths, with equality for orthogonal columns, so
        // the ratio measures how flat the map is independently of its overall scale
        let column_product = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
        let flat =
            column_product.is_nan() || column_product <= 0.0 || det.abs() < 1e-6 * column_product;
        if !det.is_finite() || flat || !to_world.translation.is_finite() {
            return None;
        }
        let to_object = to_world.inverse();
        if !(to_object.matrix3.is_finite() && to_object.translation.is_finite()) {
            return None;
        }
        let normal_to_world = Mat3::from(to_object.matrix3).transpose();
        Some(Transform {
            to_world,
            to_object,
            normal_to_world,
        })
    }

    /// From a 4×4 matrix acting on column vectors; `None` unless its last row is `[0, 0, 0, 1]`
    /// and it is invertible.
    pub fn from_mat4(m: Mat4) -> Option<Self> {
        let row = m.row(3);
        if row != glam::Vec4::new(0.0, 0.0, 0.0, 1.0) {
            return None;
        }
        Self::from_affine(Affine3A::from_mat4(m))
    }

    /// `self` applied after `inner` (the composite maps `inner`'s object space to `self`'s world).
    pub fn then_inner(&self, inner: &Transform) -> Transform {
        Transform {
            to_world: self.to_world * inner.to_world,
            to_object: inner.to_object * self.to_object,
            normal_to_world: self.normal_to_world * inner.normal_to_world,
        }
    }

    /// A pure translation.
    pub fn translation(offset: Vec3) -> Transform {
        Transform {
            to_world: Affine3A::from_translation(offset),
            to_object: Affine3A::from_translation(-offset),
            normal_to_world: Mat3::IDENTITY,
        }
    }

    /// True for the identity.
    pub fn is_identity(&self) -> bool {
        self.to_world == Affine3A::IDENTITY
    }

    /// The object-to-world matrix.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from(self.to_world)
    }

    /// The ray in object space (direction not renormalised: `t` is preserved).
    #[inline]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        Ray {
            origin: self
                .to_object
                .transform_point3a(Vec3A::from(ray.origin))
                .into(),
            direction: self
                .to_object
                .transform_vector3a(Vec3A::from(ray.direction))
                .into(),
            time: ray.time,
        }
    }

    /// An object-space point in world space.
    #[inline]
    pub fn point_to_world(&self, p: Vec3) -> Vec3 {
        self.to_world.transform_point3(p)
    }

    /// An object-space normal in world space (unit length).
    #[inline]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        (self.normal_to_world * n).normalize()
    }

    /// An upper bound on how much the transform stretches a length (the largest absolute row sum).
    #[inline]
    pub fn max_stretch(&self) -> f32 {
        let m = self.to_world.matrix3;
        let rows = [m.row(0), m.row(1), m.row(2)];
        rows.iter()
            .map(|r| r.abs().element_sum())
            .fold(0.0, f32::max)
    }

    /// The world box of an object-space box.
    pub fn bounds_to_world(&self, b: &Aabb) -> Aabb {
        b.transformed(&Mat4::from(self.to_world))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composition_and_inverse() {
        let a = Transform::from_affine(Affine3A::from_scale_rotation_translation(
            Vec3::new(2.0, 1.0, 0.5),
            glam::Quat::from_rotation_y(0.7),
            Vec3::new(1.0, 2.0, 3.0),
        ))
        .unwrap();
        let b =
            Transform::from_affine(Affine3A::from_translation(Vec3::new(-4.0, 0.0, 1.0))).unwrap();
        let ab = a.then_inner(&b);
        let p = Vec3::new(0.3, -0.2, 0.9);
        assert!((ab.point_to_world(p) - a.point_to_world(b.point_to_world(p))).length() < 1e-5);
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.0, 1.0));
        let local = ab.ray_to_object(&ray);
        assert!(
            (ab.point_to_world(local.at(2.5)) - ray.at(2.5)).length() < 1e-4,
            "t is preserved"
        );
    }

    #[test]
    fn tiny_uniform_scales_are_not_singular() {
        let tiny = Transform::from_affine(Affine3A::from_scale(Vec3::splat(1e-4))).unwrap();
        assert!((tiny.point_to_world(Vec3::ONE) - Vec3::splat(1e-4)).length() < 1e-9);
        // three nearly coplanar columns: flat, whatever the overall scale
        let flat = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 1e-8));
        assert!(Transform::from_affine(Affine3A::from_mat3(flat)).is_none());
        assert!(Transform::from_affine(Affine3A::from_mat3(flat * 1e-4)).is_none());
    }

    #[test]
    fn singular_and_projective_matrices_are_rejected() {
        assert!(Transform::from_affine(Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_none());
        let mut m = Mat4::IDENTITY;
        m.w_axis.w = 2.0;
        assert!(Transform::from_mat4(m).is_none());
        m = Mat4::IDENTITY;
        m.x_axis.w = 1.0; // last row [1, 0, 0, 1]
        assert!(Transform::from_mat4(m).is_none());
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale_and_outward_under_mirroring() {
        let t = Transform::from_affine(Affine3A::from_scale(Vec3::new(3.0, 1.0, 1.0))).unwrap();
        // the plane x + y = 1 has normal (1,1,0)/√2 and tangent (1,−1,0)
        let n = t.normal_to_world(Vec3::new(1.0, 1.0, 0.0).normalize());
        let tangent = t.to_world.transform_vector3(Vec3::new(1.0, -1.0, 0.0));
        assert!(n.dot(tangent).abs() < 1e-6);
        let mirror =
            Transform::from_affine(Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0))).unwrap();
        // a sphere's outward normal at (1,0,0) maps to the outward normal at (−1,0,0)
        assert!((mirror.normal_to_world(Vec3::X) - -Vec3::X).length() < 1e-6);
    }
}
