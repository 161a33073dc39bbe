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
use crate::sampling::{self, SphericalRectangle};

/// One sample of the light arriving at a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// Distance to the sampled point on the light (infinite for directional lights).
    pub distance: f32,
    /// The sample's estimate of the light's contribution to irradiance per unit cosine:
    /// `I/r²` for a point light, `L/pdf_solid_angle` for an area light (with area sampling
    /// `L·cosθ_light/(r²·pdf_area)`), so that `E ≈ mean(radiance · max(0, n·wi))`.
    pub radiance: Color,
}

/// How rect lights are sampled from a shading point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RectSampling {
    /// Uniformly by the solid angle the rectangle subtends (Ureña, Fajardo and King 2013; see
    /// [`SphericalRectangle`]); parallelograms that are not rectangles fall back to area sampling.
    /// The default: less noise at equal time (BENCHMARKS.md, "Rect lights").
    SolidAngle,
    /// Uniformly by area: `cos/r²` varies over the light and adds noise near large lights.
    Area,
}

impl RectSampling {
    /// The strategy in use: [`RectSampling::SolidAngle`] unless the environment variable
    /// `GLINT_RECT_SAMPLING` is `area` (read once; for the equal-time measurements in
    /// BENCHMARKS.md only, since the scene identity does not include it).
    pub fn current() -> RectSampling {
        static CHOICE: std::sync::OnceLock<RectSampling> = std::sync::OnceLock::new();
        *CHOICE.get_or_init(|| match std::env::var("GLINT_RECT_SAMPLING").as_deref() {
            Ok("area") => RectSampling::Area,
            _ => RectSampling::SolidAngle,
        })
    }
}

/// A light made ready to be sampled from one shading point ([`Light::from_point`]): what depends
/// on the point only (a rect light's spherical rectangle) is computed once for all its shadow rays.
#[derive(Clone, Copy, Debug)]
pub struct LightFromPoint<'a> {
    light: &'a Light,
    point: Vec3,
    kind: Prepared,
}

#[derive(Clone, Copy, Debug)]
enum Prepared {
    /// Sample the light's own way.
    Direct,
    /// A rect light sampled by solid angle.
    SolidAngle(SphericalRectangle),
    /// The point is behind a one-sided emitter (or on its plane): nothing arrives.
    Dark,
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

    /// The light as seen from `point`, ready for [`LightFromPoint::sample`].
    #[inline]
    pub fn from_point(&self, point: Vec3) -> LightFromPoint<'_> {
        self.from_point_with(point, RectSampling::current())
    }

    /// [`Light::from_point`] with a given rect-light strategy.
    #[inline]
    pub fn from_point_with(&self, point: Vec3, rect: RectSampling) -> LightFromPoint<'_> {
        let kind = match *self {
            Light::Rect {
                corner,
                edge1,
                edge2,
                ..
            } => {
                if (point - corner).dot(edge1.cross(edge2)) <= 0.0 {
                    Prepared::Dark // one-sided: behind the emitter or in its plane
                } else if rect == RectSampling::SolidAngle {
                    SphericalRectangle::new(point, corner, edge1, edge2)
                        .map_or(Prepared::Direct, Prepared::SolidAngle)
                } else {
                    Prepared::Direct
                }
            }
            _ => Prepared::Direct,
        };
        LightFromPoint {
            light: self,
            point,
            kind,
        }
    }
}

impl LightFromPoint<'_> {
    /// Samples the light, using `u` in `[0, 1)²` for area lights. `None` when the sample cannot
    /// contribute (the point is behind a one-sided emitter, or on it).
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        let point = self.point;
        match self.kind {
            Prepared::Dark => return None,
            Prepared::SolidAngle(rect) => {
                let radiance = match *self.light {
                    Light::Rect { radiance, .. } => radiance,
                    _ => unreachable!("only rect lights are sampled by spherical rectangles"),
                };
                let to_light = rect.sample(u) - point;
                let distance = to_light.length();
                if distance.is_nan() || distance <= 0.0 {
                    return None;
                }
                return Some(LightSample {
                    wi: to_light / distance,
                    distance,
                    radiance: radiance * rect.solid_angle(),
                });
            }
            Prepared::Direct => {}
        }
        match *self.light {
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
        let s = l.from_point(Vec3::ZERO).sample(Vec2::ZERO).unwrap();
        assert_eq!(s.wi, Vec3::Y);
        assert_eq!(s.distance, 2.0);
        assert_eq!(s.radiance, Color::splat(2.0));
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
        for strategy in [RectSampling::SolidAngle, RectSampling::Area] {
            let below = l.from_point_with(Vec3::ZERO, strategy);
            assert!(below.sample(Vec2::splat(0.5)).is_some());
            let above = l.from_point_with(Vec3::new(0.0, 3.0, 0.0), strategy);
            assert!(above.sample(Vec2::splat(0.5)).is_none());
        }
    }

    /// Mean and variance of `radiance · cosθ` at `point` (normal `n`) over an n×n grid of `u`.
    fn irradiance_estimate(light: &LightFromPoint, n: Vec3, grid: u32) -> (f64, f64) {
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for j in 0..grid {
            for i in 0..grid {
                let u = Vec2::new(
                    (i as f32 + 0.5) / grid as f32,
                    (j as f32 + 0.5) / grid as f32,
                );
                let e = light
                    .sample(u)
                    .map_or(0.0, |s| (s.radiance.x * n.dot(s.wi).max(0.0)) as f64);
                sum += e;
                sum2 += e * e;
            }
        }
        let count = (grid * grid) as f64;
        let mean = sum / count;
        (mean, sum2 / count - mean * mean)
    }

    #[test]
    fn rect_light_strategies_agree_and_solid_angle_is_smoother_near_a_large_light() {
        // a 4 × 4 light 0.5 above the point: E from the form factor of four 2 × 2 corner rectangles
        let l = Light::Rect {
            corner: Vec3::new(-2.0, 0.5, -2.0),
            edge1: Vec3::new(4.0, 0.0, 0.0),
            edge2: Vec3::new(0.0, 0.0, 4.0),
            radiance: Color::ONE,
            samples: 1,
        };
        let corner = |a: f64, b: f64, c: f64| {
            let (x, y) = (a / c, b / c);
            let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
            0.5 * (x / sx * (y / sx).atan() + y / sy * (x / sy).atan())
        };
        let exact = 4.0 * corner(2.0, 2.0, 0.5);
        let p = Vec3::ZERO;
        let (solid, solid_var) = irradiance_estimate(
            &l.from_point_with(p, RectSampling::SolidAngle),
            Vec3::Y,
            256,
        );
        let (area, area_var) =
            irradiance_estimate(&l.from_point_with(p, RectSampling::Area), Vec3::Y, 256);
        assert!((solid / exact - 1.0).abs() < 2e-3, "{solid} vs {exact}");
        assert!((area / exact - 1.0).abs() < 2e-3, "{area} vs {exact}");
        // the solid-angle estimate only varies with cosθ at the receiver
        assert!(solid_var < 0.25 * area_var, "{solid_var} vs {area_var}");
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
                let (mean, _) = irradiance_estimate(&l.from_point(Vec3::ZERO), Vec3::Y, 16);
                assert!(
                    (mean - 1.0).abs() < 5e-3,
                    "radius {radius} at height {height}: E = {mean}"
                );
                // every sample ends on the sphere's near side
                let s = l.from_point(Vec3::ZERO).sample(Vec2::splat(0.3)).unwrap();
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
