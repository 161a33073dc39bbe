//! Shape tests across the lanes of a ray packet: spheres, quads, triangles and planes tested
//! against up to eight rays at once (AVX2), each lane giving the same answer as the shape's own
//! single-ray test — the boolean for shadow-ray packets, the hit itself, bit for bit, for
//! camera-ray packets (the `_closest` forms).
//!
//! The portable twin *is* the single-ray test, lane by lane ([`crate::geometry::Sphere::intersect`],
//! [`crate::geometry::Quad::intersect`], [`crate::geometry::Triangle::intersect`],
//! [`crate::geometry::Plane::intersect`]). The AVX2
//! kernels repeat those tests operation for operation on eight lanes (same order, no fused
//! multiply-add, ordered comparisons negated where the scalar code returns early, so NaNs go the
//! same way), and an edge function that rounds to zero is redone in `f64` for that lane, as the
//! watertight test does. The per-ray constants of the watertight test (`RayShear`) are made once
//! per packet, when its first quad or triangle is met, instead of once per shape test.

use super::packet::{for_each_lane as each, PACKET};
use super::watertight::RayShear;
use crate::geometry::{Plane, Quad, ShapeHit, Sphere, Triangle};
use crate::math::{Ray, Vec2, Vec3};

/// A packet's rays as planes of lanes, with the watertight test's per-ray constants.
pub struct PacketRays<'a> {
    rays: &'a [Ray; PACKET],
    t_max: &'a [f32; PACKET],
    /// The lanes that hold rays.
    lanes: u32,
    origin: [[f32; PACKET]; 3],
    direction: [[f32; PACKET]; 3],
    shear: Option<ShearPlanes>,
    use_avx2: bool,
}

/// [`RayShear`] of every lane, as planes; `select[k][axis]` is all ones in the lanes whose `k`-th
/// permuted axis (`kx`, `ky`, `kz`) is `axis` (1 or 2; axis 0 is what is left).
#[derive(Clone, Copy)]
struct ShearPlanes {
    select: [[[u32; PACKET]; 2]; 3],
    s: [[f32; PACKET]; 3],
    origin: [[f32; PACKET]; 3],
}

impl<'a> PacketRays<'a> {
    /// The rays of the lanes in `lanes` (at most [`PACKET`]); the other lanes are never tested.
    /// `use_avx2`: take the AVX2 kernels (only honoured where the CPU has AVX2 and FMA).
    #[inline]
    pub fn new(
        rays: &'a [Ray; PACKET],
        t_max: &'a [f32; PACKET],
        lanes: u32,
        use_avx2: bool,
    ) -> Self {
        let mut origin = [[0.0; PACKET]; 3];
        let mut direction = [[0.0; PACKET]; 3];
        let lanes = lanes & ((1 << PACKET) - 1);
        each(lanes, |lane| {
            let lane = lane & (PACKET - 1);
            let (o, d) = (rays[lane].origin, rays[lane].direction);
            [origin[0][lane], origin[1][lane], origin[2][lane]] = [o.x, o.y, o.z];
            [direction[0][lane], direction[1][lane], direction[2][lane]] = [d.x, d.y, d.z];
        });
        PacketRays {
            rays,
            t_max,
            lanes,
            origin,
            direction,
            shear: None,
            use_avx2: use_avx2 && crate::math::avx2_available(),
        }
    }

    /// The lanes among `lanes` whose ray hits `sphere` within its `t_max`.
    #[inline]
    pub fn sphere(&mut self, sphere: &Sphere, lanes: u32) -> u32 {
        self.distance_any(sphere, lanes)
    }

    /// The lanes among `lanes` whose ray hits `quad` within its `t_max`.
    #[inline]
    pub fn quad(&mut self, quad: &Quad, lanes: u32) -> u32 {
        let lanes = lanes & self.lanes;
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            let shear = self.shear();
            let c = quad.corner;
            let (c1, c2) = (c + quad.edge1, c + quad.edge2);
            let c12 = c1 + quad.edge2;
            // SAFETY: as above.
            return unsafe { avx2::quad(self, &shear, [c, c1, c12, c2], lanes) };
        }
        self.each_lane(lanes, |ray, t_max| quad.intersect(ray, t_max).is_some())
    }

    /// The lanes among `lanes` whose ray hits `triangle` within its `t_max`.
    #[inline]
    pub fn triangle(&mut self, triangle: &Triangle, lanes: u32) -> u32 {
        let lanes = lanes & self.lanes;
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            let shear = self.shear();
            // SAFETY: as above.
            return unsafe { avx2::triangle(self, &shear, triangle.vertices, lanes) };
        }
        self.each_lane(lanes, |ray, t_max| triangle.intersect(ray, t_max).is_some())
    }

    /// The lanes among `lanes` whose ray hits `plane` within its `t_max`.
    #[inline]
    pub fn plane(&self, plane: &Plane, lanes: u32) -> u32 {
        self.distance_any(plane, lanes)
    }

    /// The closest-hit form of [`PacketRays::sphere`]: the lanes among `lanes` whose ray hits
    /// `sphere` within `t_max[lane]` (not the packet's own limits), with each such lane's hit in
    /// `hits` — the same [`ShapeHit`], bit for bit, as [`Sphere::intersect`] gives.
    #[inline]
    pub fn sphere_closest(
        &mut self,
        sphere: &Sphere,
        lanes: u32,
        t_max: &[f32; PACKET],
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        self.distance_closest(sphere, t_max, lanes, hits)
    }

    /// The closest-hit form of [`PacketRays::quad`], as [`PacketRays::sphere_closest`] is of
    /// [`PacketRays::sphere`].
    #[inline]
    pub fn quad_closest(
        &mut self,
        quad: &Quad,
        lanes: u32,
        t_max: &[f32; PACKET],
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        let lanes = lanes & self.lanes;
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            let shear = self.shear();
            let c = quad.corner;
            let (c1, c2) = (c + quad.edge1, c + quad.edge2);
            let c12 = c1 + quad.edge2;
            // SAFETY: as above.
            return unsafe { avx2::quad_closest(&shear, [c, c1, c12, c2], t_max, lanes, hits) };
        }
        self.closest_each_lane(lanes, t_max, hits, |ray, t_max| quad.intersect(ray, t_max))
    }

    /// The closest-hit form of [`PacketRays::plane`], as [`PacketRays::sphere_closest`] is of
    /// [`PacketRays::sphere`].
    #[inline]
    pub fn plane_closest(
        &self,
        plane: &Plane,
        lanes: u32,
        t_max: &[f32; PACKET],
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        self.distance_closest(plane, t_max, lanes, hits)
    }

    /// The any-hit test of a sphere or plane: the AVX2 kernel, or the single-ray test lane by lane.
    #[inline(always)]
    fn distance_any(&self, shape: &impl DistanceShape, lanes: u32) -> u32 {
        let lanes = lanes & self.lanes;
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: `use_avx2` is only set when the CPU reports AVX2 and FMA.
            return unsafe { avx2::distance_any(self, shape) } & lanes;
        }
        self.each_lane(lanes, |ray, t_max| shape.hit(ray, t_max).is_some())
    }

    /// The closest-hit test of a sphere or plane, as [`PacketRays::distance_any`] is its any-hit
    /// test.
    #[inline(always)]
    fn distance_closest(
        &self,
        shape: &impl DistanceShape,
        t_max: &[f32; PACKET],
        lanes: u32,
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        let lanes = lanes & self.lanes;
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: as above.
            return unsafe { avx2::distance_closest(self, shape, t_max, lanes, hits) };
        }
        self.closest_each_lane(lanes, t_max, hits, |ray, t_max| shape.hit(ray, t_max))
    }

    /// The portable twin of the closest-hit kernels: the single-ray test, lane by lane.
    #[inline(always)]
    fn closest_each_lane(
        &self,
        lanes: u32,
        t_max: &[f32; PACKET],
        hits: &mut [ShapeHit; PACKET],
        test: impl Fn(&Ray, f32) -> Option<ShapeHit>,
    ) -> u32 {
        let mut found = 0;
        each(lanes, |lane| {
            if let Some(hit) = test(&self.rays[lane], t_max[lane]) {
                hits[lane] = hit;
                found |= 1 << lane;
            }
        });
        found
    }

    #[inline(always)]
    fn each_lane(&self, lanes: u32, mut hit: impl FnMut(&Ray, f32) -> bool) -> u32 {
        let mut blocked = 0;
        let mut remaining = lanes;
        while remaining != 0 {
            let lane = remaining.trailing_zeros() as usize;
            remaining &= remaining - 1;
            if hit(&self.rays[lane], self.t_max[lane]) {
                blocked |= 1 << lane;
            }
        }
        blocked
    }

    /// The shear planes, made on first use from each lane's [`RayShear`].
    #[inline]
    fn shear(&mut self) -> ShearPlanes {
        if let Some(shear) = self.shear {
            return shear;
        }
        #[cfg(target_arch = "x86_64")]
        if self.use_avx2 {
            // SAFETY: as above.
            let planes = unsafe { avx2::shear_planes(self) };
            self.shear = Some(planes);
            return planes;
        }
        let mut planes = ShearPlanes {
            select: [[[0; PACKET]; 2]; 3],
            s: [[0.0; PACKET]; 3],
            origin: [[0.0; PACKET]; 3],
        };
        let mut bits = self.lanes;
        while bits != 0 {
            let lane = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let shear = RayShear::new(&self.rays[lane]);
            for (k, axis) in [shear.kx, shear.ky, shear.kz].into_iter().enumerate() {
                for choice in 1..3 {
                    planes.select[k][choice - 1][lane] = if axis == choice { u32::MAX } else { 0 };
                }
                planes.origin[k][lane] = shear.origin[k];
            }
            planes.s[0][lane] = shear.sx;
            planes.s[1][lane] = shear.sy;
            planes.s[2][lane] = shear.sz;
        }
        self.shear = Some(planes);
        planes
    }
}

/// A shape whose hit is its distance alone (coordinates and part zero): spheres and planes, whose
/// one AVX2 kernel serves both the any-hit and the closest-hit test.
trait DistanceShape {
    /// The single-ray test.
    fn hit(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit>;

    /// The single-ray test on every lane within `t_max`, in AVX2: the lanes hit (all eight: the
    /// caller masks) and every lane's distance.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    unsafe fn hits_avx2(
        &self,
        rays: &PacketRays,
        t_max: &[f32; PACKET],
    ) -> (u32, std::arch::x86_64::__m256);
}

/// Implements [`DistanceShape`] for a shape with an `intersect` method and an AVX2 kernel of
/// [`DistanceShape::hits_avx2`]'s form.
macro_rules! distance_shape {
    ($shape:ty, $kernel:ident) => {
        impl DistanceShape for $shape {
            #[inline(always)]
            fn hit(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
                self.intersect(ray, t_max)
            }

            #[cfg(target_arch = "x86_64")]
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn hits_avx2(
                &self,
                rays: &PacketRays,
                t_max: &[f32; PACKET],
            ) -> (u32, std::arch::x86_64::__m256) {
                avx2::$kernel(rays, self, t_max)
            }
        }
    };
}

distance_shape!(Sphere, sphere_hits);
distance_shape!(Plane, plane_hits);

/// The AVX2 kernels. Only called from functions compiled with AVX2 and FMA enabled.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::accel::kernels::VectorSpill;
    use std::arch::x86_64::*;

    const SIGN: i32 = i32::MIN;

    /// Every lane's [`RayShear`] as planes, made eight lanes at a time with the same operations
    /// (the axis of the largest |direction| component, the first on ties; the next two axes, swapped
    /// when that component is negative; the same divisions).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn shear_planes(rays: &PacketRays) -> ShearPlanes {
        let d = [0, 1, 2].map(|axis| load(&rays.direction[axis]));
        let o = [0, 1, 2].map(|axis| load(&rays.origin[axis]));
        let sign = _mm256_castsi256_ps(_mm256_set1_epi32(SIGN));
        let a = d.map(|v| _mm256_andnot_ps(sign, v));
        // kz as two masks: kz = 1, kz = 2 (neither: 0), as `Vec3::max_position` picks it
        let y_wins = _mm256_cmp_ps::<_CMP_GT_OQ>(a[1], a[0]);
        let max = _mm256_blendv_ps(a[0], a[1], y_wins);
        let z_is = _mm256_cmp_ps::<_CMP_GT_OQ>(a[2], max);
        let y_is = _mm256_andnot_ps(z_is, y_wins);
        let pick = |v: [__m256; 3], is1: __m256, is2: __m256| {
            _mm256_blendv_ps(_mm256_blendv_ps(v[0], v[1], is1), v[2], is2)
        };
        // kx = kz + 1 and ky = kz + 2 (mod 3): kz = 0 gives (1, 2), 1 gives (2, 0), 2 gives (0, 1)
        let x_not = _mm256_or_ps(y_is, z_is);
        let (kx1, kx2) = (
            _mm256_andnot_ps(x_not, _mm256_castsi256_ps(_mm256_set1_epi32(-1))),
            y_is,
        );
        let (ky1, ky2) = (
            z_is,
            _mm256_andnot_ps(x_not, _mm256_castsi256_ps(_mm256_set1_epi32(-1))),
        );
        let dz = pick(d, y_is, z_is);
        let swap = _mm256_cmp_ps::<_CMP_LT_OQ>(dz, _mm256_setzero_ps());
        let (kx1, ky1) = (
            _mm256_blendv_ps(kx1, ky1, swap),
            _mm256_blendv_ps(ky1, kx1, swap),
        );
        let (kx2, ky2) = (
            _mm256_blendv_ps(kx2, ky2, swap),
            _mm256_blendv_ps(ky2, kx2, swap),
        );
        let mut planes = ShearPlanes {
            select: [[[0; PACKET]; 2]; 3],
            s: [[0.0; PACKET]; 3],
            origin: [[0.0; PACKET]; 3],
        };
        let masks = [[kx1, kx2], [ky1, ky2], [y_is, z_is]];
        for (k, [is1, is2]) in masks.into_iter().enumerate() {
            _mm256_storeu_ps(planes.select[k][0].as_mut_ptr() as *mut f32, is1);
            _mm256_storeu_ps(planes.select[k][1].as_mut_ptr() as *mut f32, is2);
            _mm256_storeu_ps(planes.origin[k].as_mut_ptr(), pick(o, is1, is2));
        }
        _mm256_storeu_ps(
            planes.s[0].as_mut_ptr(),
            _mm256_div_ps(pick(d, kx1, kx2), dz),
        );
        _mm256_storeu_ps(
            planes.s[1].as_mut_ptr(),
            _mm256_div_ps(pick(d, ky1, ky2), dz),
        );
        _mm256_storeu_ps(
            planes.s[2].as_mut_ptr(),
            _mm256_div_ps(_mm256_set1_ps(1.0), dz),
        );
        planes
    }

    #[inline(always)]
    unsafe fn load(values: &[f32; PACKET]) -> __m256 {
        _mm256_loadu_ps(values.as_ptr())
    }

    #[inline(always)]
    unsafe fn dot(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
        _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
            _mm256_mul_ps(a[2], b[2]),
        )
    }

    /// [`DistanceShape::hits_avx2`]'s verdict on every lane within the packet's limits (all
    /// eight: the caller masks).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn distance_any(rays: &PacketRays, shape: &impl DistanceShape) -> u32 {
        shape.hits_avx2(rays, rays.t_max).0
    }

    /// [`DistanceShape::hits_avx2`]'s hits on the lanes of `lanes` within `t_max`, written to
    /// `hits` (coordinates and part zero); returns the lanes hit.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn distance_closest(
        rays: &PacketRays,
        shape: &impl DistanceShape,
        t_max: &[f32; PACKET],
        lanes: u32,
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        let (hit, t) = shape.hits_avx2(rays, t_max);
        let hit = hit & lanes;
        if hit != 0 {
            let mut ts = VectorSpill([0.0f32; PACKET]);
            _mm256_storeu_ps(ts.as_mut_ptr(), t);
            each(hit, |lane| {
                hits[lane] = ShapeHit {
                    t: ts[lane],
                    uv: Vec2::ZERO,
                    part: 0,
                }
            });
        }
        hit
    }

    /// [`Sphere::intersect`] on every lane within `t_max`: the lanes hit (all eight: the caller
    /// masks) and every lane's distance.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sphere_hits(
        rays: &PacketRays,
        sphere: &Sphere,
        t_max: &[f32; PACKET],
    ) -> (u32, __m256) {
        let d = [0, 1, 2].map(|axis| load(&rays.direction[axis]));
        let f = [0, 1, 2].map(|axis| {
            _mm256_sub_ps(
                load(&rays.origin[axis]),
                _mm256_set1_ps(sphere.center[axis]),
            )
        });
        let sign = _mm256_castsi256_ps(_mm256_set1_epi32(SIGN));
        let r2 = _mm256_set1_ps(sphere.radius * sphere.radius);
        let a = dot(d, d);
        let b = _mm256_xor_ps(dot(f, d), sign);
        let ba = _mm256_div_ps(b, a);
        let perpendicular = [0, 1, 2].map(|k| _mm256_add_ps(f[k], _mm256_mul_ps(d[k], ba)));
        let discriminant = _mm256_mul_ps(a, _mm256_sub_ps(r2, dot(perpendicular, perpendicular)));
        // `discriminant < 0` returns early in the scalar test; NaN goes on
        let go_on = _mm256_cmp_ps::<_CMP_NLT_UQ>(discriminant, _mm256_setzero_ps());
        let root = _mm256_sqrt_ps(discriminant);
        let c = _mm256_sub_ps(dot(f, f), r2);
        let q = _mm256_add_ps(
            b,
            _mm256_or_ps(_mm256_andnot_ps(sign, root), _mm256_and_ps(sign, b)),
        );
        let q_zero = _mm256_cmp_ps::<_CMP_EQ_OQ>(q, _mm256_setzero_ps());
        let t0 = _mm256_blendv_ps(_mm256_div_ps(c, q), _mm256_setzero_ps(), q_zero);
        let t1 = _mm256_blendv_ps(_mm256_div_ps(q, a), _mm256_setzero_ps(), q_zero);
        let swap = _mm256_cmp_ps::<_CMP_GT_OQ>(t0, t1);
        let (t0, t1) = (
            _mm256_blendv_ps(t0, t1, swap),
            _mm256_blendv_ps(t1, t0, swap),
        );
        let near = _mm256_cmp_ps::<_CMP_GT_OQ>(t0, _mm256_setzero_ps());
        let t = _mm256_blendv_ps(t1, t0, near);
        let hit = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_setzero_ps()),
            _mm256_cmp_ps::<_CMP_LT_OQ>(t, load(t_max)),
        );
        (_mm256_movemask_ps(_mm256_and_ps(hit, go_on)) as u32, t)
    }

    /// [`Plane::intersect`] on every lane within `t_max`: the lanes hit (all eight: the caller
    /// masks) and every lane's distance.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn plane_hits(
        rays: &PacketRays,
        plane: &Plane,
        t_max: &[f32; PACKET],
    ) -> (u32, __m256) {
        let zero = _mm256_setzero_ps();
        let d = [0, 1, 2].map(|axis| load(&rays.direction[axis]));
        let n = [0, 1, 2].map(|axis| _mm256_set1_ps(plane.normal[axis]));
        let denominator = dot(n, d);
        // `denominator == 0` returns early in the scalar test; NaN goes on
        let go_on = _mm256_cmp_ps::<_CMP_NEQ_UQ>(denominator, zero);
        let f = [0, 1, 2]
            .map(|axis| _mm256_sub_ps(_mm256_set1_ps(plane.point[axis]), load(&rays.origin[axis])));
        let t = _mm256_div_ps(dot(f, n), denominator);
        let hit = _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GT_OQ>(t, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(t, load(t_max)),
        );
        (_mm256_movemask_ps(_mm256_and_ps(hit, go_on)) as u32, t)
    }

    /// A vertex in every lane's sheared ray space ([`RayShear::vertex`]).
    #[inline(always)]
    unsafe fn vertex(shear: &ShearPlanes, p: Vec3) -> [__m256; 3] {
        let component = |k: usize| {
            let select =
                |choice: usize| _mm256_loadu_ps(shear.select[k][choice].as_ptr() as *const f32);
            let one = _mm256_blendv_ps(_mm256_set1_ps(p.x), _mm256_set1_ps(p.y), select(0));
            let value = _mm256_blendv_ps(one, _mm256_set1_ps(p.z), select(1));
            _mm256_sub_ps(value, load(&shear.origin[k]))
        };
        let (ax, ay, az) = (component(0), component(1), component(2));
        [
            _mm256_sub_ps(ax, _mm256_mul_ps(load(&shear.s[0]), az)),
            _mm256_sub_ps(ay, _mm256_mul_ps(load(&shear.s[1]), az)),
            az,
        ]
    }

    /// [`super::super::watertight::edge_function`] on every lane of `lanes`.
    #[inline(always)]
    unsafe fn edge(ax: __m256, ay: __m256, bx: __m256, by: __m256, lanes: u32) -> __m256 {
        let e = _mm256_sub_ps(_mm256_mul_ps(ax, by), _mm256_mul_ps(ay, bx));
        let zero = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(e, _mm256_setzero_ps())) as u32;
        if zero & lanes == 0 {
            return e;
        }
        let mut values = [0.0f32; PACKET];
        let mut planes = [[0.0f32; PACKET]; 4];
        _mm256_storeu_ps(values.as_mut_ptr(), e);
        for (plane, v) in planes.iter_mut().zip([ax, ay, bx, by]) {
            _mm256_storeu_ps(plane.as_mut_ptr(), v);
        }
        let mut redo = zero & lanes;
        while redo != 0 {
            let lane = redo.trailing_zeros() as usize;
            redo &= redo - 1;
            values[lane] = super::super::watertight::edge_function(
                planes[0][lane],
                planes[1][lane],
                planes[2][lane],
                planes[3][lane],
            );
        }
        _mm256_loadu_ps(values.as_ptr())
    }

    /// [`super::super::watertight::intersect_sheared`]'s verdict on every lane of `lanes`.
    #[inline(always)]
    unsafe fn sheared_hit(
        rays: &PacketRays,
        shear: &ShearPlanes,
        vertices: [[__m256; 3]; 3],
        lanes: u32,
    ) -> u32 {
        sheared(shear, vertices, rays.t_max, lanes).lanes
    }

    /// What [`super::super::watertight::intersect_sheared`] computes on every lane of `lanes`
    /// within `t_max`: the lanes hit, and the values its hit is made from.
    #[inline(always)]
    unsafe fn sheared(
        shear: &ShearPlanes,
        [a, b, c]: [[__m256; 3]; 3],
        t_max: &[f32; PACKET],
        lanes: u32,
    ) -> Sheared {
        let zero = _mm256_setzero_ps();
        let u = edge(c[0], c[1], b[0], b[1], lanes);
        let v = edge(a[0], a[1], c[0], c[1], lanes);
        let w = edge(b[0], b[1], a[0], a[1], lanes);
        let lt = |x| _mm256_cmp_ps::<_CMP_LT_OQ>(x, zero);
        let gt = |x| _mm256_cmp_ps::<_CMP_GT_OQ>(x, zero);
        let outside = _mm256_and_ps(
            _mm256_or_ps(_mm256_or_ps(lt(u), lt(v)), lt(w)),
            _mm256_or_ps(_mm256_or_ps(gt(u), gt(v)), gt(w)),
        );
        let det = _mm256_add_ps(_mm256_add_ps(u, v), w);
        let flat = _mm256_cmp_ps::<_CMP_EQ_OQ>(det, zero);
        let sz = load(&shear.s[2]);
        let t_scaled = _mm256_add_ps(
            _mm256_add_ps(
                _mm256_mul_ps(u, _mm256_mul_ps(sz, a[2])),
                _mm256_mul_ps(v, _mm256_mul_ps(sz, b[2])),
            ),
            _mm256_mul_ps(w, _mm256_mul_ps(sz, c[2])),
        );
        let sign = _mm256_castsi256_ps(_mm256_set1_epi32(SIGN));
        let t_signed = _mm256_xor_ps(t_scaled, _mm256_and_ps(det, sign));
        let det_abs = _mm256_andnot_ps(sign, det);
        let out_of_range = _mm256_or_ps(
            _mm256_cmp_ps::<_CMP_LE_OQ>(t_signed, zero),
            _mm256_cmp_ps::<_CMP_GE_OQ>(t_signed, _mm256_mul_ps(load(t_max), det_abs)),
        );
        let miss = _mm256_or_ps(_mm256_or_ps(outside, flat), out_of_range);
        Sheared {
            lanes: !(_mm256_movemask_ps(miss) as u32) & lanes,
            t_scaled,
            det,
            v,
            w,
        }
    }

    /// The parts of a watertight test on eight lanes that its hit is made from.
    struct Sheared {
        lanes: u32,
        t_scaled: __m256,
        det: __m256,
        v: __m256,
        w: __m256,
    }

    impl Sheared {
        /// The hit's `(t, u, v)` planes, as [`super::super::watertight::intersect_sheared`]
        /// divides them out.
        #[inline(always)]
        unsafe fn finish(&self) -> VectorSpill<[[f32; PACKET]; 3]> {
            let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), self.det);
            let mut out = VectorSpill([[0.0f32; PACKET]; 3]);
            _mm256_storeu_ps(out[0].as_mut_ptr(), _mm256_div_ps(self.t_scaled, self.det));
            _mm256_storeu_ps(out[1].as_mut_ptr(), _mm256_mul_ps(self.v, inv_det));
            _mm256_storeu_ps(out[2].as_mut_ptr(), _mm256_mul_ps(self.w, inv_det));
            out
        }
    }

    /// [`Quad::intersect`]'s hits on the lanes of `lanes` within `t_max`, written to `hits`, for
    /// corners computed as [`Quad`] computes them; returns the lanes hit.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn quad_closest(
        shear: &ShearPlanes,
        [c, c1, c12, c2]: [Vec3; 4],
        t_max: &[f32; PACKET],
        lanes: u32,
        hits: &mut [ShapeHit; PACKET],
    ) -> u32 {
        let (c, c1, c12) = (vertex(shear, c), vertex(shear, c1), vertex(shear, c12));
        let first = sheared(shear, [c, c1, c12], t_max, lanes);
        if first.lanes != 0 {
            let out = first.finish();
            let [t, u, v] = &out.0;
            // point = c + (u + v)·e1 + v·e2
            each(first.lanes, |lane| {
                hits[lane] = ShapeHit {
                    t: t[lane],
                    uv: Vec2::new(u[lane] + v[lane], v[lane]),
                    part: 0,
                }
            });
        }
        let rest = lanes & !first.lanes;
        if rest == 0 {
            return first.lanes;
        }
        let second = sheared(shear, [c, c12, vertex(shear, c2)], t_max, rest);
        if second.lanes != 0 {
            let out = second.finish();
            let [t, u, v] = &out.0;
            // point = c + u·e1 + (u + v)·e2
            each(second.lanes, |lane| {
                hits[lane] = ShapeHit {
                    t: t[lane],
                    uv: Vec2::new(u[lane], u[lane] + v[lane]),
                    part: 1,
                }
            });
        }
        first.lanes | second.lanes
    }

    /// [`Quad::intersect`]'s verdict on every lane of `lanes`, for corners `c, c + e1, c + e1 +
    /// e2, c + e2` computed as [`Quad`] computes them.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn quad(
        rays: &PacketRays,
        shear: &ShearPlanes,
        [c, c1, c12, c2]: [Vec3; 4],
        lanes: u32,
    ) -> u32 {
        let (c, c1, c12) = (vertex(shear, c), vertex(shear, c1), vertex(shear, c12));
        let first = sheared_hit(rays, shear, [c, c1, c12], lanes);
        let rest = lanes & !first;
        if rest == 0 {
            return first;
        }
        first | sheared_hit(rays, shear, [c, c12, vertex(shear, c2)], rest)
    }

    /// [`Triangle::intersect`]'s verdict on every lane of `lanes`.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn triangle(
        rays: &PacketRays,
        shear: &ShearPlanes,
        [p0, p1, p2]: [Vec3; 3],
        lanes: u32,
    ) -> u32 {
        let vertices = [vertex(shear, p0), vertex(shear, p1), vertex(shear, p2)];
        sheared_hit(rays, shear, vertices, lanes)
    }
}

#[cfg(test)]
mod tests;
