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

/// One sample of the light arriving at a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point on the light (infinite for directional lights).
    pub distance: f32,
    /// The sample's estimate of the light's contribution to irradiance per unit cosine:
    /// `I/r²` for a point light, `L·cosθ_light/(r²·pdf_area)` for an area light, so that
    /// `E ≈ mean(radiance · max(0, n·wi))`.
    pub radiance: Color,
    /// True for lights that cannot be hit by rays (point and directional).
    pub is_delta: bool,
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
}

impl Light {
    /// How many shadow rays each shading point sends to this light.
    pub fn sample_count(&self) -> u32 {
        match self {
            Light::Point { .. } | Light::Directional { .. } => 1,
            Light::Rect { samples, .. }
            | Light::Disk { samples, .. }
            | Light::Sphere { samples, .. } => *samples,
        }
    }

    /// Samples the light as seen from `point`, using `u` in `[0, 1)²` for area lights. `None` when
    /// the sample cannot contribute (the point is behind a one-sided emitter, or on it).
    #[inline]
    pub fn sample(&self, point: Vec3, u: Vec2) -> Option<LightSample> {
        match *self {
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
                    is_delta: true,
                })
            }
            Light::Directional {
                direction,
                irradiance,
            } => Some(LightSample {
                wi: -direction,
                distance: f32::INFINITY,
                radiance: irradiance,
                is_delta: true,
            }),
            Light::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                ..
            } => {
                let target = corner + edge1 * u.x + edge2 * u.y;
                let cross = edge1.cross(edge2);
                let area = cross.length();
                area_sample(point, target, cross / area, area, radiance)
            }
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
                let sin2_max = radius * radius / distance_squared;
                let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
                let frame = Frame::from_z(to_center / distance_to_center);
                let wi = frame.to_world(sampling::sample_uniform_cone(u, cos_max));
                // distance to the near surface along wi
                let b = wi.dot(to_center);
                let c = distance_squared - radius * radius;
                let distance = (b - (b * b - c).max(0.0).sqrt()).max(0.0);
                let solid_angle = std::f32::consts::TAU * (1.0 - cos_max);
                Some(LightSample {
                    wi,
                    distance,
                    radiance: radiance * solid_angle,
                    is_delta: false,
                })
            }
        }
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
        is_delta: false,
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
        assert!(s.is_delta);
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
}
