//! Lights: the delta lights of Whitted's model and the area lights of distribution ray tracing.
//!
//! ```toml
//! [[lights]]
//! type = "point"
//! position = [3, 6, 4]
//! color = [1, 1, 1]
//! intensity = 60        # radiant intensity: irradiance I·cosθ/r²
//!
//! [[lights]]
//! type = "directional"
//! direction = [-1, -2, -1]   # the way the light travels
//! intensity = 0.5            # irradiance on a surface facing the light
//!
//! [[lights]]
//! type = "rect"         # also "disk" and "sphere"; see docs/scene-format.md
//! corner = [-0.5, 1.98, -0.5]
//! edge1 = [1, 0, 0]
//! edge2 = [0, 0, 1]
//! radiance = [10, 10, 10]
//! samples = 16
//! ```

use crate::color::Color;
use crate::math::{Frame, Vec2, Vec3};
use crate::sampling;

mod lanes;
pub(crate) use lanes::{LaneFrames, LanePoints, LightLanes, RectSampler};

/// One sample of the light arriving at a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point on the light (infinite for directional lights).
    pub distance: f32,
    /// The sample's estimate of the light's contribution to irradiance per unit cosine:
    /// `I/r²` for a point light, `L·cosθ_light/(r²·pdf_area)` for a rect or disk light and
    /// `L/pdf_solid_angle` for a sphere light, so that `E ≈ mean(radiance · max(0, n·wi))`.
    pub radiance: Color,
}

/// A light source.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Radiant intensity `intensity` (as a colour) from a point.
    Point {
        /// Position.
        position: Vec3,
        /// Colour times intensity.
        intensity: Color,
    },
    /// Parallel light travelling along `direction`.
    Directional {
        /// Unit direction of travel.
        direction: Vec3,
        /// Colour times irradiance.
        irradiance: Color,
    },
    /// A one-sided emitting parallelogram; emits towards `edge1 × edge2`.
    Rect {
        /// Corner.
        corner: Vec3,
        /// First edge.
        edge1: Vec3,
        /// Second edge.
        edge2: Vec3,
        /// Emitted radiance.
        radiance: Color,
        /// Shadow rays per shading point.
        samples: u32,
    },
    /// A one-sided emitting disk.
    Disk {
        /// Centre.
        center: Vec3,
        /// Unit normal: the emitting side.
        normal: Vec3,
        /// Radius.
        radius: f32,
        /// Emitted radiance.
        radiance: Color,
        /// Shadow rays per shading point.
        samples: u32,
    },
    /// An emitting sphere, sampled by the cone of directions it subtends.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Emitted radiance.
        radiance: Color,
        /// Shadow rays per shading point.
        samples: u32,
    },
    /// A point light limited to a cone, and optionally to a range (see [`SpotLight`]).
    Spot(SpotLight),
}

impl Light {
    /// How many shadow rays each shading point sends to this light.
    pub fn sample_count(&self) -> u32 {
        match self {
            Light::Point { .. } | Light::Directional { .. } | Light::Spot(_) => 1,
            Light::Rect { samples, .. }
            | Light::Disk { samples, .. }
            | Light::Sphere { samples, .. } => *samples,
        }
    }

    /// The rect light's sampling constants, made once for many samples (`None` for other
    /// lights).
    #[inline]
    pub(crate) fn rect_sampler(&self) -> Option<RectSampler> {
        match *self {
            Light::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                ..
            } => Some(RectSampler::new(corner, edge1, edge2, radiance)),
            _ => None,
        }
    }

    /// Samples the light as seen from `point`, using `u` in `[0, 1)²` for area lights. `None` when
    /// the sample cannot contribute (the point is behind a one-sided emitter, or on it).
    ///
    /// Rect lights are sampled uniformly by area. Sampling them uniformly by solid angle (Ureña et
    /// al. 2013) was measured against it at equal time and lost on both scenes tried: the estimate
    /// was no less noisy there and cost 1.7–2.7× as much (BENCHMARKS.md, "Rect lights").
    #[inline(always)]
    pub fn sample(&self, point: Vec3, u: Vec2) -> Option<LightSample> {
        match *self {
            Light::Spot(ref spot) => spot.sample(point),
            Light::Point {
                position,
                intensity,
            } => {
                let to_light = position - point;
                let distance_squared = to_light.length_squared();
                if distance_squared == 0.0 {
                    return None;
                }
                let distance = distance_squared.sqrt();
                Some(LightSample {
                    wi: to_light / distance,
                    distance,
                    radiance: intensity / distance_squared,
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => Some(LightSample {
                wi: -direction,
                distance: f32::INFINITY,
                radiance: irradiance,
            }),
            Light::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                ..
            } => RectSampler::new(corner, edge1, edge2, radiance).sample(point, u),
            Light::Disk {
                center,
                normal,
                radius,
                radiance,
                ..
            } => {
                let d = sampling::sample_uniform_disk_concentric(u) * radius;
                let frame = Frame::from_z(normal);
                let target = center + frame.x * d.x + frame.y * d.y;
                area_sample(
                    point,
                    target,
                    normal,
                    std::f32::consts::PI * radius * radius,
                    radiance,
                )
            }
            Light::Sphere {
                center,
                radius,
                radiance,
                ..
            } => {
                let to_center = center - point;
                let distance_squared = to_center.length_squared();
                if distance_squared <= radius * radius {
                    return None; // inside the light: it is not a light "from outside" here
                }
                let distance_to_center = distance_squared.sqrt();
                // 1 − cos θmax without the cancellation of 1 − √(1 − sin²): a light 10⁴ radii
                // away has sin² = 10⁻⁸, which 1 − sin² rounds away entirely in f32
                let ratio = radius / distance_to_center;
                let one_minus_cos_max = sampling::one_minus_cos_from_sin_squared(ratio * ratio);
                let frame = Frame::from_z(to_center / distance_to_center);
                let wi = frame.to_world(sampling::sample_uniform_cone(u, one_minus_cos_max));
                // distance to the near surface along wi, as the sphere's own test computes it
                // (discriminant from the perpendicular offset, root without cancellation)
                let b = wi.dot(to_center);
                let perpendicular = to_center - wi * b;
                let root = (radius * radius - perpendicular.length_squared())
                    .max(0.0)
                    .sqrt();
                let c = (distance_to_center - radius) * (distance_to_center + radius);
                let distance = (c / (b + root)).max(0.0);
                Some(LightSample {
                    wi,
                    distance,
                    radiance: radiance / sampling::uniform_cone_pdf(one_minus_cos_max),
                })
            }
        }
    }
}

// ---- spot lights (and glTF's ranged point lights) -------------------------------------------

/// A spot light: radiant intensity `I` from `position` into a cone around `direction`.
/// glTF's `KHR_lights_punctual` spot lights arrive as this; the TOML form the issue specifies
/// (below) is wired into the scene reader separately:
///
/// ```toml
/// [[lights]]
/// type = "spot"
/// position = [0, 4, 0]
/// direction = [0, -1, 0]
/// inner_angle = 20      # half-angle, degrees: full intensity inside
/// outer_angle = 30      # half-angle, degrees: nothing outside
/// color = [1, 1, 1]
/// intensity = 50
/// ```
///
/// The irradiance at distance `r`, at angle `α` off the axis, on a surface at `θ` to the light,
/// is `I · f(cos α) · w(r) · cosθ / r²` with the smooth cone falloff
/// `f = s²(3 − 2s)`, `s = clamp((cos α − cos outer)/(cos inner − cos outer), 0, 1)` (smoothstep
/// of the cosine: 1 inside the inner cone, 0 outside the outer one, C¹ in between), and the
/// range window of glTF's `KHR_lights_punctual`, `w = clamp(1 − (r/range)⁴, 0, 1)²`
/// (`w = 1` without a range). An outer angle of 180° makes an omnidirectional light, which is
/// how a glTF point light with a `range` is represented.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    /// Position.
    pub position: Vec3,
    /// Unit axis of the cone (the way the light points).
    pub direction: Vec3,
    /// Cosine of the inner half-angle.
    pub cos_inner: f32,
    /// Cosine of the outer half-angle (`≤ cos_inner`).
    pub cos_outer: f32,
    /// Colour times radiant intensity.
    pub intensity: Color,
    /// Distance beyond which the light is cut off (smoothly), if any.
    pub range: Option<f32>,
}

impl SpotLight {
    /// The cone falloff `f(cos α)` described on [`SpotLight`].
    #[inline]
    pub fn falloff(&self, cos_alpha: f32) -> f32 {
        if cos_alpha >= self.cos_inner {
            return 1.0;
        }
        if cos_alpha <= self.cos_outer {
            return 0.0;
        }
        let s = ((cos_alpha - self.cos_outer) / (self.cos_inner - self.cos_outer)).clamp(0.0, 1.0);
        s * s * (3.0 - 2.0 * s)
    }

    #[inline]
    fn sample(&self, point: Vec3) -> Option<LightSample> {
        let to_light = self.position - point;
        let distance_squared = to_light.length_squared();
        if distance_squared == 0.0 {
            return None;
        }
        let distance = distance_squared.sqrt();
        let wi = to_light / distance;
        let mut scale = self.falloff(-wi.dot(self.direction));
        if let Some(range) = self.range {
            let q = distance / range;
            let w = (1.0 - q * q * q * q).clamp(0.0, 1.0);
            scale *= w * w;
        }
        if scale == 0.0 {
            return None;
        }
        Some(LightSample {
            wi,
            distance,
            radiance: self.intensity * (scale / distance_squared),
        })
    }
}

#[inline]
fn area_sample(
    point: Vec3,
    target: Vec3,
    light_normal: Vec3,
    area: f32,
    radiance: Color,
) -> Option<LightSample> {
    let to_light = target - point;
    let distance_squared = to_light.length_squared();
    if distance_squared == 0.0 {
        return None;
    }
    let distance = distance_squared.sqrt();
    let wi = to_light / distance;
    let cos_light = -wi.dot(light_normal);
    if cos_light <= 0.0 {
        return None; // one-sided: the point is behind the emitter
    }
    Some(LightSample {
        wi,
        distance,
        radiance: radiance * (cos_light * area / distance_squared),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_light_falls_off_with_the_square_of_distance() {
        let l = Light::Point {
            position: Vec3::new(0.0, 2.0, 0.0),
            intensity: Color::splat(8.0),
        };
        let s = l.sample(Vec3::ZERO, Vec2::ZERO).unwrap();
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(s.distance, 2.0);
        assert_eq!(s.radiance, Color::splat(2.0));
    }

    fn spot(inner: f32, outer: f32) -> SpotLight {
        SpotLight {
            position: Vec3::new(0.0, 2.0, 0.0),
            direction: -Vec3::Y,
            cos_inner: inner.to_radians().cos(),
            cos_outer: outer.to_radians().cos(),
            intensity: Color::splat(8.0),
            range: None,
        }
    }

    #[test]
    fn spot_light_inside_between_and_outside_its_cones() {
        let l = Light::Spot(spot(20.0, 40.0));
        // straight below at r = 2: I/r² = 2, the same as a point light
        let s = l.sample(Vec3::ZERO, Vec2::ZERO).unwrap();
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(s.radiance, Color::splat(2.0));
        // 10° off axis, inside the inner cone: still I/r²
        let p = Vec3::new(2.0 * 10f32.to_radians().tan(), 0.0, 0.0);
        let s = l.sample(p, Vec2::ZERO).unwrap();
        let r2 = (Vec3::new(0.0, 2.0, 0.0) - p).length_squared();
        assert!((s.radiance.x - 8.0 / r2).abs() < 1e-5);
        // 45° off axis: outside the outer cone, nothing
        assert!(l.sample(Vec3::new(2.0, 0.0, 0.0), Vec2::ZERO).is_none());
        // 30° (halfway in cosine terms is not halfway in angle): smoothstep of the cosine
        let p = Vec3::new(2.0 * 30f32.to_radians().tan(), 0.0, 0.0);
        let s = l.sample(p, Vec2::ZERO).unwrap();
        let r2 = (Vec3::new(0.0, 2.0, 0.0) - p).length_squared();
        let (ci, co, c) = (
            20f32.to_radians().cos(),
            40f32.to_radians().cos(),
            30f32.to_radians().cos(),
        );
        let t = (c - co) / (ci - co);
        let expected = 8.0 / r2 * t * t * (3.0 - 2.0 * t);
        assert!(
            (s.radiance.x - expected).abs() < 1e-5,
            "{s:?} vs {expected}"
        );
    }

    #[test]
    fn spot_falloff_is_monotonic_and_continuous() {
        let l = spot(15.0, 35.0);
        let mut last = 1.0;
        for i in 0..=400 {
            let angle = i as f32 * 0.1;
            let f = l.falloff(angle.to_radians().cos());
            assert!(f <= last + 1e-6 && (0.0..=1.0).contains(&f));
            assert!((last - f).abs() < 0.02, "a jump at {angle}°");
            last = f;
        }
        assert_eq!(l.falloff(1.0), 1.0);
        assert_eq!(l.falloff(36f32.to_radians().cos()), 0.0);
    }

    #[test]
    fn ranged_light_fades_to_zero_at_its_range() {
        let mut l = spot(180.0, 180.0);
        l.range = Some(4.0);
        let s = Light::Spot(l).sample(Vec3::ZERO, Vec2::ZERO).unwrap();
        // r = 2, range 4: w = (1 − (1/2)⁴)² = (15/16)²
        assert!((s.radiance.x - 2.0 * (15.0f32 / 16.0).powi(2)).abs() < 1e-5);
        // sideways and upwards too: omnidirectional
        assert!(Light::Spot(l)
            .sample(Vec3::new(0.0, 3.0, 0.0), Vec2::ZERO)
            .is_some());
        assert!(Light::Spot(l)
            .sample(Vec3::new(0.0, -2.5, 0.0), Vec2::ZERO)
            .is_none());
    }

    #[test]
    fn rect_light_is_one_sided() {
        // edge1 × edge2 = x × z = −y: emits downward
        let l = Light::Rect {
            corner: Vec3::new(-0.5, 2.0, -0.5),
            edge1: Vec3::X,
            edge2: Vec3::Z,
            radiance: Color::ONE,
            samples: 1,
        };
        assert!(l.sample(Vec3::ZERO, Vec2::splat(0.5)).is_some());
        assert!(l
            .sample(Vec3::new(0.0, 3.0, 0.0), Vec2::splat(0.5))
            .is_none());
    }

    /// Mean of `radiance · cosθ` at `point` (normal `n`) over an n×n grid of `u`.
    fn irradiance_estimate(light: &Light, point: Vec3, n: Vec3, grid: u32) -> f64 {
        let mut sum = 0.0f64;
        for j in 0..grid {
            for i in 0..grid {
                let u = Vec2::new(
                    (i as f32 + 0.5) / grid as f32,
                    (j as f32 + 0.5) / grid as f32,
                );
                let e = light
                    .sample(point, u)
                    .map_or(0.0, |s| (s.radiance.x * n.dot(s.wi).max(0.0)) as f64);
                sum += e;
            }
        }
        sum / (grid * grid) as f64
    }

    #[test]
    fn small_and_far_sphere_lights_keep_their_irradiance() {
        // E = π·L·sin²θmax for a sphere light straight above a surface (kd = 1 reflects E): the
        // mean of L·Ω·cosθ over the cone is L·2π(1 − cos)·(1 + cos)/2 = π·L·sin². Before the
        // stable 1 − cos, 10³ radii gave 1.073 of it and 10⁴ gave 0.
        for radii in [10.0f32, 1e2, 1e3, 1e4, 1e5, 1e6] {
            for (radius, height) in [(1.0f32, radii), (1.0 / radii, 1.0)] {
                let sin2 = (radius as f64 / height as f64).powi(2);
                let radiance = (1.0 / (std::f64::consts::PI * sin2)) as f32; // E = 1
                let l = Light::Sphere {
                    center: Vec3::new(0.0, height, 0.0),
                    radius,
                    radiance: Color::splat(radiance),
                    samples: 1,
                };
                let mean = irradiance_estimate(&l, Vec3::ZERO, Vec3::Y, 16);
                assert!(
                    (mean - 1.0).abs() < 5e-3,
                    "radius {radius} at height {height}: E = {mean}"
                );
                // every sample ends on the sphere's near side
                let s = l.sample(Vec3::ZERO, Vec2::splat(0.3)).unwrap();
                let end = s.wi * s.distance;
                assert!(
                    ((end - Vec3::new(0.0, height, 0.0)).length() - radius).abs()
                        < 1e-2 * radius + 1e-6 * height,
                    "distance {} for radius {radius} at height {height}",
                    s.distance
                );
            }
        }
    }
}
