//! `[[lights]]` and `[environment]` tables: point, directional, spot and area lights, and the
//! environment's colour or image.

use super::schema::{EnvironmentTable, LightTable};
use super::shapes::PARALLELOGRAM_AREA;
use super::{Loader, Result};
use crate::environment::{Environment, EnvironmentSource};
use crate::light::{Light, SpotLight};
use crate::texture::ColorSpace;

impl Loader<'_> {
    pub(super) fn environment(
        &self,
        t: &EnvironmentTable,
        span: std::ops::Range<usize>,
    ) -> Result<Environment> {
        let span = Some(span);
        let source = match (&t.color, &t.file) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(self.invalid(
                    span,
                    "environment",
                    "give exactly one of `color = [r, g, b]` and `file = \"sky.exr\"`",
                ))
            }
            (Some(c), None) => {
                EnvironmentSource::Constant(self.color(span.clone(), "environment.color", *c)?)
            }
            (None, Some(file)) => EnvironmentSource::Image(self.image(
                span.clone(),
                "environment.file",
                file,
                ColorSpace::Srgb,
            )?),
        };
        let intensity = self.non_negative(
            span.clone(),
            "environment.intensity",
            t.intensity.unwrap_or(1.0),
        )?;
        let rotate = t.rotate.unwrap_or(0.0);
        if !rotate.is_finite() {
            return Err(self.invalid(span, "environment.rotate", "must be finite degrees"));
        }
        let samples = t.samples.unwrap_or(16);
        if samples == 0 || samples > self.limits.max_light_samples {
            return Err(self.invalid(
                span,
                "environment.samples",
                format!(
                    "must be in 1..={}, got {samples}",
                    self.limits.max_light_samples
                ),
            ));
        }
        Ok(Environment::new(source, intensity, rotate, samples))
    }

    pub(super) fn light(
        &self,
        key: &str,
        l: &LightTable,
        span: std::ops::Range<usize>,
    ) -> Result<Light> {
        let span = Some(span);
        let k = |f: &str| format!("{key}.{f}");
        // the count's range is the builder's check
        let samples = |s: Option<u32>| -> Result<u32> { Ok(s.unwrap_or(16)) };
        Ok(match *l {
            LightTable::Point {
                position,
                color,
                intensity,
            } => Light::Point {
                position: self.point(span.clone(), &k("position"), position)?,
                intensity: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                    * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
            },
            LightTable::Directional {
                direction,
                color,
                intensity,
            } => Light::Directional {
                direction: self.direction(span.clone(), &k("direction"), direction)?,
                irradiance: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                    * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
            },
            LightTable::Spot {
                position,
                direction,
                inner_angle,
                outer_angle,
                color,
                intensity,
            } => {
                if !(inner_angle.is_finite() && (0.0..=180.0).contains(&inner_angle)) {
                    return Err(self.invalid(
                        span,
                        k("inner_angle"),
                        format!("must be a half-angle in [0, 180] degrees, got {inner_angle}"),
                    ));
                }
                if !(outer_angle.is_finite() && (inner_angle..=180.0).contains(&outer_angle)) {
                    return Err(self.invalid(
                        span,
                        k("outer_angle"),
                        format!(
                            "must be a half-angle in [inner_angle, 180] degrees, got {outer_angle}"
                        ),
                    ));
                }
                Light::Spot(SpotLight {
                    position: self.point(span.clone(), &k("position"), position)?,
                    direction: self.direction(span.clone(), &k("direction"), direction)?,
                    cos_inner: inner_angle.to_radians().cos(),
                    cos_outer: outer_angle.to_radians().cos(),
                    intensity: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                        * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
                    range: None,
                })
            }
            LightTable::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                samples: n,
            } => {
                let (corner, edge1, edge2) = (
                    self.point(span.clone(), &k("corner"), corner)?,
                    self.vector(span.clone(), &k("edge1"), edge1)?,
                    self.vector(span.clone(), &k("edge2"), edge2)?,
                );
                self.area_check(
                    span.clone(),
                    &k("edge2"),
                    edge1.cross(edge2).length(),
                    PARALLELOGRAM_AREA,
                )?;
                Light::Rect {
                    corner,
                    edge1,
                    edge2,
                    radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                    samples: samples(n)?,
                }
            }
            LightTable::Disk {
                center,
                normal,
                radius,
                radiance,
                samples: n,
            } => Light::Disk {
                center: self.point(span.clone(), &k("center"), center)?,
                normal: self.direction(span.clone(), &k("normal"), normal)?,
                radius: self.positive(span.clone(), &k("radius"), radius)?,
                radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                samples: samples(n)?,
            },
            LightTable::Sphere {
                center,
                radius,
                radiance,
                samples: n,
            } => Light::Sphere {
                center: self.point(span.clone(), &k("center"), center)?,
                radius: self.positive(span.clone(), &k("radius"), radius)?,
                radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                samples: samples(n)?,
            },
        })
    }
}
