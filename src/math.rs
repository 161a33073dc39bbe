//! Vectors, rays, orthonormal frames and robust ray-origin offsetting.
//!
//! Geometry is `f32` throughout (glam's `Vec3`). Every hit point carries a conservative bound on
//! its rounding error, computed by its shape ([`gamma`] terms); secondary rays start from the point
//! moved along the geometric normal just out of that error box ([`offset_ray_origin`]), so the
//! same code is free of self-intersection whether a scene is a millimetre or ten kilometres
//! across, and thin geometry far from the origin keeps its contact shadows.

pub use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

/// A ray `origin + t·direction`, `t ≥ 0`, at a moment `time` within the camera shutter.
///
/// `direction` need not be normalised for intersection, but every ray that the integrator makes is
/// unit length so that `t` is a distance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Which way it goes.
    pub direction: Vec3,
    /// The moment the ray samples, for motion blur (0 when nothing moves).
    pub time: f32,
}

impl Ray {
    /// A ray at time 0.
    #[inline]
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Ray {
            origin,
            direction,
            time: 0.0,
        }
    }

    /// A ray at a given shutter time.
    #[inline]
    pub fn with_time(origin: Vec3, direction: Vec3, time: f32) -> Self {
        Ray {
            origin,
            direction,
            time,
        }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}

/// `γ(n) = n·u/(1 − n·u)`, `u = ε/2` the unit roundoff of `f32`: the relative error bound of `n`
/// successive rounded operations (Higham; pbrt-v4 §6.8). The error bounds of hit points are sums
/// of such terms.
#[inline]
pub const fn gamma(n: i32) -> f32 {
    let nu = n as f32 * (f32::EPSILON * 0.5);
    nu / (1.0 - nu)
}

/// Moves `point` off its surface so that a ray leaving along `direction` does not hit the surface
/// it starts on (pbrt-v4 §6.8.6). `normal` is the geometric normal (either orientation), `error`
/// the per-component absolute error bound of `point` that the shape computed
/// ([`crate::geometry::SurfaceHit::error`]): the point is moved along the normal just out of that
/// error box (by `|n|·error`) to the side `direction` points to, and each moved coordinate is
/// rounded one more ulp away from the surface, so the true surface lies behind the new origin.
/// Nothing else scales the offset, so thin geometry keeps its contact shadows at any distance
/// from the world origin.
#[inline]
pub fn offset_ray_origin(point: Vec3, normal: Vec3, error: Vec3, direction: Vec3) -> Vec3 {
    let distance = normal.abs().dot(error);
    let side = if normal.dot(direction) < 0.0 {
        -normal
    } else {
        normal
    };
    let moved = point + side * distance;
    // The ulp step follows the normal's sign, not the offset's: a point computed exactly (a quad
    // at z = 0 has a zero error bound) gets no offset, yet must still leave its plane, or the
    // ray may find its own surface at a rounding-sized t.
    #[cfg(target_arch = "x86_64")]
    {
        step_towards_sign_sse2(moved, side)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec3::new(
            step_towards_sign(moved.x, side.x),
            step_towards_sign(moved.y, side.y),
            step_towards_sign(moved.z, side.z),
        )
    }
}

/// `p` moved one ulp towards `+∞` when `o > 0`, towards `−∞` when `o < 0`, and left alone when
/// `o` is zero or NaN: `next_float_up`/`next_float_down` chosen by the sign of `o`, bit for bit
/// (NaN stays, an infinity in the direction of the step stays, a zero of either sign steps to
/// the smallest subnormal of `o`'s sign). The portable twin of [`step_towards_sign_sse2`], in
/// integer selects on the bits; a zero takes `o`'s sign first and then steps outward like any
/// other value.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
fn step_towards_sign(p: f32, o: f32) -> f32 {
    const SIGN: u32 = 0x8000_0000;
    const INFINITY: u32 = 0x7f80_0000;
    let (bits, o_bits) = (p.to_bits(), o.to_bits());
    let magnitude = bits & !SIGN;
    // `o > 0 || o < 0`: a magnitude in 1..=∞ (zero wraps to the top, NaN lies above ∞)
    let moves = (o_bits & !SIGN).wrapping_sub(1) < INFINITY;
    let start = if magnitude == 0 { o_bits & SIGN } else { bits };
    // towards zero when p and o differ in sign: the magnitude shrinks
    let inward = (start ^ o_bits) & SIGN != 0;
    let stepped = if inward {
        start.wrapping_sub(1)
    } else {
        start + (magnitude != INFINITY) as u32
    };
    f32::from_bits(if moves && magnitude <= INFINITY {
        stepped
    } else {
        bits
    })
}

/// [`step_towards_sign`] of the three coordinates at once in SSE2 integer lanes (every x86-64
/// CPU has them): the branches of the scalar steps cost every secondary ray's origin about a
/// hundred instructions.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn step_towards_sign_sse2(p: Vec3, o: Vec3) -> Vec3 {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of every x86-64 CPU; `lanes` holds the four f32s the unaligned store
    // writes
    unsafe {
        let bits = _mm_castps_si128(_mm_set_ps(0.0, p.z, p.y, p.x));
        let o_bits = _mm_castps_si128(_mm_set_ps(0.0, o.z, o.y, o.x));
        let zero = _mm_setzero_si128();
        let above_infinity = _mm_set1_epi32(0x7f80_0001);
        let magnitude = _mm_and_si128(bits, _mm_set1_epi32(i32::MAX));
        let o_magnitude = _mm_and_si128(o_bits, _mm_set1_epi32(i32::MAX));
        // o is neither zero nor NaN, and p is not NaN (magnitudes compare as signed: they are ≥ 0)
        let moves = _mm_and_si128(
            _mm_cmpgt_epi32(o_magnitude, zero),
            _mm_cmpgt_epi32(above_infinity, o_magnitude),
        );
        let apply = _mm_and_si128(moves, _mm_cmpgt_epi32(above_infinity, magnitude));
        let is_zero = _mm_cmpeq_epi32(magnitude, zero);
        let o_sign = _mm_and_si128(o_bits, _mm_set1_epi32(i32::MIN));
        let start = _mm_or_si128(
            _mm_and_si128(is_zero, o_sign),
            _mm_andnot_si128(is_zero, bits),
        );
        // all ones (−1) where the step goes towards zero, else +1 unless the value is infinite
        let inward = _mm_srai_epi32::<31>(_mm_xor_si128(start, o_bits));
        let is_infinite = _mm_cmpeq_epi32(magnitude, _mm_set1_epi32(0x7f80_0000));
        let outward_step = _mm_andnot_si128(is_infinite, _mm_set1_epi32(1));
        let delta = _mm_or_si128(inward, _mm_andnot_si128(inward, outward_step));
        let stepped = _mm_add_epi32(start, delta);
        let result = _mm_castsi128_ps(_mm_or_si128(
            _mm_and_si128(apply, stepped),
            _mm_andnot_si128(apply, bits),
        ));
        let mut lanes = [0.0f32; 4];
        _mm_storeu_ps(lanes.as_mut_ptr(), result);
        Vec3::new(lanes[0], lanes[1], lanes[2])
    }
}

/// The next `f32` above `v` (`f32::next_up`, which needs a newer Rust than the crate's minimum).
#[cfg(test)]
fn next_float_up(v: f32) -> f32 {
    if v.is_nan() || v == f32::INFINITY {
        return v;
    }
    let v = if v == 0.0 { 0.0 } else { v }; // −0 steps up like +0
    let bits = v.to_bits();
    f32::from_bits(if v >= 0.0 { bits + 1 } else { bits - 1 })
}

/// The next `f32` below `v`.
#[cfg(test)]
fn next_float_down(v: f32) -> f32 {
    -next_float_up(-v)
}

/// Where a shadow ray of length `distance` towards `target` (a point sampled on a light) stops:
/// short of the target by the target's own rounding error (a few ulps of its coordinates, from
/// the sampling arithmetic) and by the error of a hit distance computed near it (a few ulps of
/// `distance`), so that a surface the light lies on does not shadow it.
#[inline]
pub fn shadow_ray_limit(distance: f32, target: Vec3) -> f32 {
    let margin = gamma(4) * target.abs().max_element() + gamma(3) * distance;
    (distance - margin).max(0.0)
}

/// The error bound of `m·p + translation` in world space, for a point `p` with per-component
/// error bound `error` (pbrt-v4 §6.8.4): the object-space error carried through the matrix and
/// the rounding of the product itself. Instances compose their matrices before transforming, so a
/// few more ulps cover the composition's own rounding.
#[inline]
pub fn transformed_point_error(to_world: &Mat4, p: Vec3, error: Vec3) -> Vec3 {
    let m = Mat3::from_mat4(*to_world);
    let abs = Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
    let translation = to_world.w_axis.truncate().abs();
    abs * error * (1.0 + gamma(3)) + (abs * p.abs() + translation) * gamma(5)
}

/// An orthonormal basis whose `z` axis is a given unit vector.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// First tangent.
    pub x: Vec3,
    /// Second tangent.
    pub y: Vec3,
    /// The axis the frame was built around.
    pub z: Vec3,
}

impl Frame {
    /// Builds a frame around unit vector `z` (Duff et al. 2017, branch-free and continuous).
    #[inline]
    pub fn from_z(z: Vec3) -> Self {
        let sign = 1.0f32.copysign(z.z);
        let a = -1.0 / (sign + z.z);
        let b = z.x * z.y * a;
        let x = Vec3::new(1.0 + sign * z.x * z.x * a, sign * b, -sign * z.x);
        let y = Vec3::new(b, sign + z.y * z.y * a, -z.y);
        Frame { x, y, z }
    }

    /// Local coordinates to world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }

    /// World coordinates to local.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }
}

/// True when the CPU has AVX2 and FMA, so that the kernels compiled for them (the BVH node and
/// triangle tests, the 8-point Sobol kernel) may run; the standard library caches the detection.
#[inline]
pub(crate) fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_for_awkward_axes() {
        for z in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.0, -1.0, 1e-7).normalize(),
            Vec3::new(1.0, 2.0, -3.0).normalize(),
        ] {
            let f = Frame::from_z(z);
            assert!((f.x.length() - 1.0).abs() < 1e-5);
            assert!((f.y.length() - 1.0).abs() < 1e-5);
            assert!(
                f.x.dot(f.y).abs() < 1e-5 && f.x.dot(f.z).abs() < 1e-5 && f.y.dot(f.z).abs() < 1e-5
            );
            assert!((f.x.cross(f.y) - f.z).length() < 1e-4, "right-handed");
            let v = Vec3::new(0.3, -0.2, 0.9);
            assert!((f.to_local(f.to_world(v)) - v).length() < 1e-5);
        }
    }

    #[test]
    fn offset_clears_the_error_box_by_the_normal_and_goes_to_the_direction_side() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let p = Vec3::new(1e4, 2.0, -3.0);
        let error = Vec3::new(1e-3, 2e-6, 3e-6);
        // |n|·error = 0.6·2e-6 + 0.8·3e-6 = 3.6e-6, whatever the size of x
        let up = offset_ray_origin(p, n, error, Vec3::Y);
        let along = (up - p).dot(n);
        assert!((3.6e-6 * 0.999..3.6e-6 + 1e-5).contains(&along), "{along}");
        assert_eq!(up.x, p.x, "no offset along x, so no rounding either");
        assert!(up.y > p.y + 0.6 * 3.6e-6 * 0.999 && up.z > p.z);
        let down = offset_ray_origin(p, n, error, -Vec3::Z);
        assert!((down - p).dot(n) < -3.6e-6 * 0.999);
        // an exact point on an axis-aligned surface (zero error along its normal) still steps
        // one ulp off its plane, to the direction's side: a shadow ray from a quad at y = 0 must
        // not find the quad again at a rounding-sized t
        let exact = offset_ray_origin(
            Vec3::new(1e4, 0.0, 5.0),
            Vec3::Y,
            Vec3::new(1e-3, 0.0, 1e-6),
            Vec3::Y,
        );
        assert_eq!(exact, Vec3::new(1e4, f32::from_bits(1), 5.0));
        let below = offset_ray_origin(Vec3::ZERO, Vec3::Y, Vec3::ZERO, -Vec3::Y);
        assert_eq!(below, Vec3::new(0.0, -f32::from_bits(1), 0.0));
        // a tiny offset is still rounded one ulp away from the surface
        let tiny = offset_ray_origin(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::splat(1e-12),
            Vec3::Y,
        );
        assert_eq!(tiny.y, f32::from_bits(1.0f32.to_bits() + 1));
        for v in [0.0f32, -0.0, 1.0, -1.0, 1e-40, -1e-40, 3e38] {
            assert!(next_float_up(v) > v && next_float_down(v) < v, "{v}");
            assert!(next_float_up(next_float_down(v)) == v);
        }
    }

    /// The formula `offset_ray_origin` had before its ulp step became integer selects: the
    /// branches of `next_float_up`/`next_float_down`, component by component.
    fn offset_ray_origin_by_branches(
        point: Vec3,
        normal: Vec3,
        error: Vec3,
        direction: Vec3,
    ) -> Vec3 {
        let distance = normal.abs().dot(error);
        let side = if normal.dot(direction) < 0.0 {
            -normal
        } else {
            normal
        };
        let moved = point + side * distance;
        let away = |p: f32, o: f32| {
            if o > 0.0 {
                next_float_up(p)
            } else if o < 0.0 {
                next_float_down(p)
            } else {
                p
            }
        };
        Vec3::new(
            away(moved.x, side.x),
            away(moved.y, side.y),
            away(moved.z, side.z),
        )
    }

    #[test]
    fn the_ulp_step_gives_the_bits_of_the_branching_formula() {
        let specials = [
            0.0f32,
            -0.0,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MIN_POSITIVE,
            1.0,
            -1.0,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
        ];
        for &p in &specials {
            for &o in &specials {
                let fast = step_towards_sign(p, o).to_bits();
                #[cfg(target_arch = "x86_64")]
                {
                    let lanes = step_towards_sign_sse2(Vec3::splat(p), Vec3::new(o, -o, o));
                    let expected = [o, -o, o].map(|o| step_towards_sign(p, o).to_bits());
                    assert_eq!(
                        lanes.to_array().map(f32::to_bits),
                        expected,
                        "p {p:e}, o {o:e}"
                    );
                }
                let reference = if o > 0.0 {
                    next_float_up(p)
                } else if o < 0.0 {
                    next_float_down(p)
                } else {
                    p
                };
                assert_eq!(
                    fast,
                    reference.to_bits(),
                    "p {p:e} ({:#x}), o {o:e}",
                    p.to_bits()
                );
            }
        }
        // random bit patterns (every class of float), and random geometry
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for round in 0..200_000 {
            let mut v = || {
                let bits = next();
                if round % 2 == 0 {
                    f32::from_bits(bits as u32)
                } else {
                    // ordinary magnitudes with the odd exact zero
                    let x = (bits >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0;
                    if bits % 17 == 0 {
                        0.0
                    } else {
                        x * 10f32.powi((bits % 9) as i32 - 4)
                    }
                }
            };
            let (p, n, e, d) = (
                Vec3::new(v(), v(), v()),
                Vec3::new(v(), v(), v()),
                Vec3::new(v(), v(), v()).abs(),
                Vec3::new(v(), v(), v()),
            );
            let fast = offset_ray_origin(p, n, e, d);
            let reference = offset_ray_origin_by_branches(p, n, e, d);
            for axis in 0..3 {
                // a NaN's payload depends on operand order the compiler picks, not on the formula
                if reference[axis].is_nan() {
                    assert!(fast[axis].is_nan(), "{p} {n} {e} {d}");
                    continue;
                }
                assert_eq!(
                    fast[axis].to_bits(),
                    reference[axis].to_bits(),
                    "{p} {n} {e} {d}"
                );
            }
        }
    }

    #[test]
    fn gamma_and_the_shadow_margin_are_a_few_ulps() {
        assert!((gamma(1) - f32::EPSILON / 2.0).abs() < 1e-12);
        assert!(gamma(7) > 7.0 * f32::EPSILON / 2.0 && gamma(7) < 7.01 * f32::EPSILON / 2.0);
        let far = Vec3::new(1e4, 0.0, 0.0);
        let limit = shadow_ray_limit(2.0, far);
        // 4·2^-24·1e4 ≈ 2.4e-3: far less than the old 2^-16·1e4 ≈ 0.15
        assert!(limit < 2.0 && limit > 2.0 - 3e-3, "{limit}");
        assert_eq!(shadow_ray_limit(0.0, far), 0.0);
    }

    #[test]
    fn transformed_error_carries_the_object_error_and_the_product_rounding() {
        let m = Mat4::from_scale_rotation_translation(
            Vec3::new(2.0, 1.0, 3.0),
            glam::Quat::from_rotation_y(0.5),
            Vec3::new(100.0, 0.0, 0.0),
        );
        let p = Vec3::new(1.0, 1.0, 1.0);
        let zero = transformed_point_error(&m, p, Vec3::ZERO);
        // the product's own rounding: a few ulps of 100
        assert!(zero.x > 0.0 && zero.x < 100.0 * 1e-6);
        let with = transformed_point_error(&m, p, Vec3::new(0.0, 0.0, 1e-3));
        // z error 1e-3 stretched by the scale 3 along z, rotated into x and z
        assert!(with.x >= 3e-3 * 0.5f32.sin() && with.z >= 3e-3 * 0.5f32.cos());
        assert!(with.y < 1e-5, "y does not see the z error");
    }
}
