//! Parallelograms `corner + s·edge1 + t·edge2`, `s, t ∈ [0, 1]`.

use super::{barycentric_point_error, ShapeHit, SurfaceHit};
use crate::accel::watertight::{intersect_sheared, RayShear};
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

    /// The two triangles `(c, c + e1, c + e1 + e2)` and `(c, c + e1 + e2, c + e2)` that make the
    /// parallelogram, sharing the diagonal; the watertight test leaves no crack along it.
    #[inline]
    fn halves(&self) -> [[Vec3; 3]; 2] {
        let c = self.corner;
        let (c1, c2) = (c + self.edge1, c + self.edge2);
        let c12 = c1 + self.edge2;
        [[c, c1, c12], [c, c12, c2]]
    }

    /// Hit distance, by the watertight triangle test of meshes on each half; `uv` holds the
    /// parallelogram coordinates `(s, t)` and `part` the half that was hit.
    ///
    /// The four corners are moved into sheared ray space once, not once per half: the diagonal's
    /// two ends are shared, and the values (hence the hits) are the same as two separate triangle
    /// tests would compute.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        let shear = &RayShear::new(ray);
        let [[c, c1, c12], [_, _, c2]] = self.halves();
        let (c, c1, c12) = (shear.vertex(c), shear.vertex(c1), shear.vertex(c12));
        if let Some(h) = intersect_sheared(shear, [c, c1, c12], t_max) {
            // point = c + (u + v)·e1 + v·e2
            return Some(ShapeHit {
                t: h.t,
                uv: Vec2::new(h.u + h.v, h.v),
                part: 0,
            });
        }
        let h = intersect_sheared(shear, [c, c12, shear.vertex(c2)], t_max)?;
        // point = c + u·e1 + (u + v)·e2
        Some(ShapeHit {
            t: h.t,
            uv: Vec2::new(h.u, h.u + h.v),
            part: 1,
        })
    }

    /// Surface details; the point is rebuilt from the barycentrics of the half that was hit.
    /// Always inlined, so that the render path's AVX2 copies ([`mod@crate::accel::kernels`])
    /// take it in.
    #[inline(always)]
    pub fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let (s, t) = (hit.uv.x, hit.uv.y);
        let [[c, c1, c12], [_, _, c2]] = self.halves();
        // back from (s, t) to the half's barycentrics (u weighs vertex 1, v vertex 2); the half
        // is chosen by value, not by indexing an array, which would go through memory
        let (vertices, u, v) = if hit.part & 1 == 0 {
            ([c, c1, c12], s - t, t)
        } else {
            ([c, c12, c2], s, t - s)
        };
        let w = 1.0 - u - v;
        let point = vertices[0] * w + vertices[1] * u + vertices[2] * v;
        let normal = self.normal();
        SurfaceHit {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: hit.uv,
            error: barycentric_point_error(vertices, [w, u, v]),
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
        // both halves: (s, t) and the rebuilt point agree with the ray
        for (x, z) in [(0.5f32, -0.5f32), (-0.5, 0.5), (0.0, 0.0)] {
            let ray = Ray::new(Vec3::new(x, 1.0, z), -Vec3::Y);
            let hit = q.intersect(&ray, f32::INFINITY).unwrap();
            let expected = Vec2::new((x + 1.0) / 2.0, (z + 1.0) / 2.0);
            assert!((hit.uv - expected).length() < 1e-6, "{hit:?}");
            let s = q.surface(&ray, &hit);
            assert!((s.point - Vec3::new(x, 0.0, z)).length() < 1e-6);
            assert!(s.error.max_element() < 1e-6 && s.error.y >= 0.0);
        }
        assert_ne!(
            q.intersect(&Ray::new(Vec3::new(0.5, 1.0, -0.5), -Vec3::Y), 9.0)
                .unwrap()
                .part,
            q.intersect(&Ray::new(Vec3::new(-0.5, 1.0, 0.5), -Vec3::Y), 9.0)
                .unwrap()
                .part
        );
    }

    /// The shared-vertex routine must answer exactly what two separate triangle tests did before
    /// it (images stay bit-identical): the same half, distance and barycentrics, to the bit.
    #[test]
    fn quad_test_equals_two_triangle_tests_bit_for_bit() {
        use crate::accel::test_util::{random_ray, TestRng};
        use crate::accel::watertight::intersect_triangle;
        let mut rng = TestRng::new(23);
        let mut hits = [0; 2];
        for _ in 0..200 {
            let q = Quad {
                corner: rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0)),
                edge1: rng.point_in(Vec3::splat(-1.5), Vec3::splat(1.5)),
                edge2: rng.point_in(Vec3::splat(-1.5), Vec3::splat(1.5)),
            };
            for _ in 0..100 {
                let ray = random_ray(&mut rng);
                let t_max = if rng.next_f32() < 0.3 {
                    rng.range(0.0, 3.0)
                } else {
                    f32::INFINITY
                };
                let shear = RayShear::new(&ray);
                let [first, second] = q.halves();
                let expected = match intersect_triangle(&shear, first, t_max) {
                    Some(h) => Some((0, h.t, h.u + h.v, h.v)),
                    None => {
                        intersect_triangle(&shear, second, t_max).map(|h| (1, h.t, h.u, h.u + h.v))
                    }
                };
                let found = q
                    .intersect(&ray, t_max)
                    .map(|h| (h.part, h.t, h.uv.x, h.uv.y));
                let bits = |x: Option<(u32, f32, f32, f32)>| {
                    x.map(|(p, t, s, r)| (p, t.to_bits(), s.to_bits(), r.to_bits()))
                };
                assert_eq!(bits(found), bits(expected), "{q:?} {ray:?} {t_max}");
                if let Some((part, ..)) = found {
                    hits[part as usize] += 1;
                }
            }
        }
        assert!(
            hits[0] > 50 && hits[1] > 50,
            "both halves were tested: {hits:?}"
        );
    }
}
