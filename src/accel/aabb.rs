//! Axis-aligned bounding boxes.

use crate::math::Vec3;

/// An axis-aligned box `[min, max]`; the empty box has `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The box that contains nothing; the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// The box with the given corners.
    #[inline]
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb { min, max }
    }

    /// The smallest box containing all `points`.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| b.grow(p))
    }

    /// True when the box contains no point.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    /// The box extended to contain `p`.
    #[inline]
    pub fn grow(&self, p: Vec3) -> Self {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box containing both.
    #[inline]
    pub fn union(&self, other: &Aabb) -> Self {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Edge lengths (zero for the empty box).
    #[inline]
    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    /// The centre point.
    #[inline]
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Surface area (zero for the empty box).
    #[inline]
    pub fn surface_area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// Index of the longest axis.
    #[inline]
    pub fn longest_axis(&self) -> usize {
        let e = self.extent();
        if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        }
    }

    /// Slab test against a ray given by its origin and reciprocal direction (`1/d`, infinite for a
    /// zero component). Returns the entry distance when the ray meets the box within `[0, t_max]`.
    ///
    /// Robust for axis-parallel rays: a box plane through the origin of a ray parallel to it gives
    /// `0 · ∞ = NaN`, and the selects below ignore a NaN (it is always their first operand), which is
    /// right because such a ray stays inside that slab for every `t`.
    #[inline(always)]
    pub fn hit_distance(&self, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
        // `if a > b { a } else { b }` returns `b` for a NaN `a`.
        let max = |a: f32, b: f32| if a > b { a } else { b };
        let min = |a: f32, b: f32| if a < b { a } else { b };
        let mut near = 0.0f32;
        let mut far = t_max;
        for axis in 0..3 {
            let (lo, hi) = if inv_dir[axis] < 0.0 {
                (self.max[axis], self.min[axis])
            } else {
                (self.min[axis], self.max[axis])
            };
            near = max((lo - origin[axis]) * inv_dir[axis], near);
            far = min((hi - origin[axis]) * inv_dir[axis], far);
        }
        // `far · (1 + 2γ3)` keeps the test conservative under rounding (pbrt's robust slab test).
        (near <= far * 1.000_000_4).then_some(near)
    }

    /// The box of this box's eight corners transformed by `m`.
    pub fn transformed(&self, m: &crate::math::Mat4) -> Aabb {
        if self.is_empty() {
            return *self;
        }
        let mut out = Aabb::EMPTY;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            out = out.grow(m.transform_point3(corner));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_test_hits_and_misses() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let inv = |d: Vec3| d.recip();
        assert_eq!(
            b.hit_distance(Vec3::new(0.0, 0.0, -5.0), inv(Vec3::Z), f32::INFINITY),
            Some(4.0)
        );
        assert_eq!(
            b.hit_distance(Vec3::new(0.0, 2.0, -5.0), inv(Vec3::Z), f32::INFINITY),
            None
        );
        assert_eq!(
            b.hit_distance(Vec3::new(0.0, 0.0, -5.0), inv(Vec3::Z), 3.0),
            None
        );
        // origin inside: entry distance clamps to zero
        assert_eq!(
            b.hit_distance(Vec3::ZERO, inv(Vec3::X), f32::INFINITY),
            Some(0.0)
        );
        assert!(Aabb::EMPTY.is_empty() && Aabb::EMPTY.surface_area() == 0.0);
        // the empty box is missed by every ray, including axis-parallel ones
        for d in [
            Vec3::X,
            -Vec3::Y,
            Vec3::new(1.0, 0.0, -0.0),
            Vec3::new(-0.0, 0.0, 1.0),
        ] {
            assert_eq!(
                Aabb::EMPTY.hit_distance(Vec3::ZERO, inv(d), f32::INFINITY),
                None
            );
        }
    }

    #[test]
    fn axis_parallel_rays_on_box_faces_hit() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        let inv = |d: Vec3| d.recip();
        // in the plane of the min face and of the max face, for both signs of the zero components
        for x in [0.0, 1.0, 0.5] {
            for d in [Vec3::new(0.0, 0.0, 1.0), Vec3::new(-0.0, -0.0, 1.0)] {
                assert_eq!(
                    b.hit_distance(Vec3::new(x, 1.0, -2.0), inv(d), f32::INFINITY),
                    Some(2.0),
                    "x = {x}, d = {d}"
                );
            }
        }
        // just outside a face: a miss
        assert_eq!(
            b.hit_distance(
                Vec3::new(1.0 + 1e-6, 0.5, -2.0),
                inv(Vec3::Z),
                f32::INFINITY
            ),
            None
        );
        assert_eq!(
            b.hit_distance(
                Vec3::new(-1e-6, 0.5, -2.0),
                inv(-Vec3::Z * -1.0),
                f32::INFINITY
            ),
            None
        );
    }
}
