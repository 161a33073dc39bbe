//! Vectors, rays, orthonormal frames and robust ray-origin offsetting.
//!
//! Geometry is `f32` throughout (glam's `Vec3`). Secondary rays start from a point nudged off the
//! surface along the geometric normal by an amount proportional to the magnitude of the point's
//! coordinates ([`offset_ray_origin`]), so the same code is free of self-intersection whether a scene
//! is a millimetre or ten kilometres across.

pub use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

/// A ray `origin + t·direction`, `t ≥ 0`, at a moment `time` within the camera shutter.
///
/// `direction` need not be normalised for intersection, but every ray that the integrator makes is
/// unit length so that `t` is a distance.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// Relative size of the origin offset, in units of the largest coordinate magnitude.
///
/// `f32` has a 24-bit mantissa (ε ≈ 6e-8); intersection points computed by the shapes carry an
/// error of a few ulps of the coordinates involved, so a nudge of ~2^-17 of their magnitude clears
/// it with a wide margin while staying far below any visible contact gap.
const ORIGIN_OFFSET_RELATIVE: f32 = 1.0 / 131_072.0;
/// Floor for the offset near the world origin, where the relative term vanishes.
const ORIGIN_OFFSET_ABSOLUTE: f32 = 1.0e-30;

/// Moves `point` off its surface so that a ray leaving along `direction` does not hit the surface
/// it starts on. `normal` is the geometric normal (either orientation); the point goes to the side
/// `direction` points to. The offset scales with the point's coordinates and with the shape's own
/// error bound `error` (an absolute distance the shape reports; 0 when the point is exact enough).
#[inline]
pub fn offset_ray_origin(point: Vec3, normal: Vec3, error: f32, direction: Vec3) -> Vec3 {
    let magnitude = point.abs().max_element();
    let distance = magnitude * ORIGIN_OFFSET_RELATIVE + error + ORIGIN_OFFSET_ABSOLUTE;
    let n = if normal.dot(direction) < 0.0 {
        -normal
    } else {
        normal
    };
    point + n * distance
}

/// Shortens a segment's far end by the same relative amount, so a shadow ray towards a point on a
/// light does not hit the light's own surface.
#[inline]
pub fn shadow_ray_limit(distance: f32, target: Vec3) -> f32 {
    let magnitude = target.abs().max_element();
    (distance - 2.0 * magnitude * ORIGIN_OFFSET_RELATIVE - ORIGIN_OFFSET_ABSOLUTE).max(0.0)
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
    fn offset_scales_with_coordinates_and_goes_to_the_direction_side() {
        let n = Vec3::Y;
        let small = offset_ray_origin(Vec3::new(1e-3, 0.0, 0.0), n, 0.0, Vec3::Y);
        let large = offset_ray_origin(Vec3::new(1e4, 0.0, 0.0), n, 0.0, -Vec3::Y);
        assert!(small.y > 0.0 && small.y < 1e-7);
        assert!(large.y < 0.0 && large.y > -1.0);
        // the large offset must exceed one ulp of the coordinate magnitude
        assert!(-large.y > 1e4 * f32::EPSILON);
    }
}
