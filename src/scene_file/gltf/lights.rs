//! `KHR_lights_punctual` to glint lights, and the default light rig for files without lights.
//!
//! Units: glTF gives point and spot intensities in candela and directional ones in lux. glint
//! uses them unchanged ([`PHOTOMETRIC_SCALE`] = 1): a glint intensity of 1 is 1 cd, an irradiance
//! of 1 is 1 lx, and so a radiance of 1 (rendered as white) is 1 cd/m². A white diffuse surface
//! 1 m in front of a 1 cd light renders as 1/π.
//!
//! A light shines along −Z of its node. Spot cones keep glTF's half-angles (inner default 0,
//! outer default π/4) and glint's smoothstep falloff ([`crate::light::SpotLight`]); a point light
//! with a `range` becomes an omnidirectional [`SpotLight`] with that range.
//!
//! The default rig (no light in the file, standalone rendering): a key directional light of
//! irradiance 0.8π from above-left-front of the camera, a fill of 0.3π from the right, and
//! `ambient` 0.1 — a white diffuse surface facing the key renders about 0.8.

use glam::Mat4;

use super::GltfError;
use crate::camera::CameraDescription;
use crate::color::Color;
use crate::light::{Light, SpotLight};
use crate::math::Vec3;

/// glint intensity per candela (and irradiance per lux).
pub const PHOTOMETRIC_SCALE: f32 = 1.0;

/// Light `light` as placed by its node's world matrix.
pub fn read_light(
    light: &gltf::khr_lights_punctual::Light,
    world: &Mat4,
    fail: impl Fn(String, String) -> GltfError,
) -> Result<Light, GltfError> {
    let key = format!("extensions.KHR_lights_punctual.lights[{}]", light.index());
    let [r, g, b] = light.color();
    let intensity = light.intensity();
    let color = Color::new(r, g, b) * (intensity * PHOTOMETRIC_SCALE);
    if ![r, g, b, intensity]
        .iter()
        .all(|v| v.is_finite() && *v >= 0.0)
    {
        return Err(fail(
            key,
            "color and intensity must be finite and non-negative".into(),
        ));
    }
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world.transform_vector3(-Vec3::Z).normalize_or_zero();
    if !position.is_finite() || !direction.is_finite() {
        return Err(fail(key, "its node's transform is not finite".into()));
    }
    let range = light.range();
    if let Some(range) = range {
        if !(range.is_finite() && range > 0.0) {
            return Err(fail(
                format!("{key}.range"),
                format!("must be positive, got {range}"),
            ));
        }
    }
    use gltf::khr_lights_punctual::Kind;
    Ok(match light.kind() {
        Kind::Directional => {
            if direction == Vec3::ZERO {
                return Err(fail(key, "its node's transform leaves no direction".into()));
            }
            Light::Directional {
                direction,
                irradiance: color,
            }
        }
        Kind::Point => match range {
            None => Light::Point {
                position,
                intensity: color,
            },
            Some(range) => Light::Spot(SpotLight {
                position,
                direction: Vec3::NEG_Z,
                cos_inner: -1.0,
                cos_outer: -1.0,
                intensity: color,
                range: Some(range),
            }),
        },
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            if direction == Vec3::ZERO {
                return Err(fail(key, "its node's transform leaves no direction".into()));
            }
            if !(inner_cone_angle >= 0.0
                && inner_cone_angle < outer_cone_angle
                && outer_cone_angle <= std::f32::consts::FRAC_PI_2)
            {
                return Err(fail(
                    format!("{key}.spot"),
                    format!(
                        "needs 0 ≤ innerConeAngle < outerConeAngle ≤ π/2, got {inner_cone_angle} and {outer_cone_angle}"
                    ),
                ));
            }
            Light::Spot(SpotLight {
                position,
                direction,
                cos_inner: inner_cone_angle.cos(),
                cos_outer: outer_cone_angle.cos(),
                intensity: color,
                range,
            })
        }
    })
}

/// The default rig of the module doc, for a camera (ambient is set by the caller: 0.1).
pub fn default_rig(camera: &CameraDescription) -> Vec<Light> {
    let forward = (camera.look_at - camera.position).normalize_or_zero();
    let right = forward.cross(camera.up).normalize_or_zero();
    let up = right.cross(forward);
    let pi = std::f32::consts::PI;
    // light travels from above-left-behind the camera towards the scene
    let key = (forward - up * 0.8 + right * 0.6).normalize();
    let fill = (forward + up * 0.2 - right * 0.9).normalize();
    vec![
        Light::Directional {
            direction: key,
            irradiance: Color::splat(0.8 * pi),
        },
        Light::Directional {
            direction: fill,
            irradiance: Color::splat(0.3 * pi),
        },
    ]
}

/// The ambient radiance that goes with [`default_rig`].
pub const DEFAULT_AMBIENT: f32 = 0.1;
