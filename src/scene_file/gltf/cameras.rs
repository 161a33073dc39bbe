//! glTF cameras to [`CameraDescription`]s, and the automatic camera for files without one.
//!
//! A glTF camera looks down the −Z axis of its node with +Y up. Perspective cameras keep their
//! `yfov`; `aspectRatio`, when given, sets the standalone image's width from its height.
//! Orthographic cameras view a rectangle `2·ymag` tall and `2·xmag` wide.
//!
//! The automatic camera (no camera in the file): a 40° perspective camera looking at the centre
//! `c` of the scene's bounding box from the direction `(0, 0.35, 1)` (in front, a little above:
//! glTF's +Z front, +Y up), at the distance `R / sin(20°)` where `R` is the box's half
//! diagonal, so the box's bounding sphere fills the image's height.

use glam::Mat4;

use super::GltfError;
use crate::camera::{CameraDescription, Projection};
use crate::math::Vec3;

/// A camera found in the file, in the coordinates of the imported scene.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    /// Its name, or `camera N`.
    pub name: String,
    /// What glint builds it from.
    pub description: CameraDescription,
    /// Width over height, if the file gives it.
    pub aspect_ratio: Option<f32>,
}

/// Camera `camera` as placed by the node's world matrix `world`.
pub fn read_camera(
    camera: &gltf::Camera,
    world: &Mat4,
    fail: impl Fn(String, String) -> GltfError,
) -> Result<GltfCamera, GltfError> {
    let key = format!("cameras[{}]", camera.index());
    let position = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(-Vec3::Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or_zero();
    if !position.is_finite()
        || forward == Vec3::ZERO
        || up == Vec3::ZERO
        || forward.cross(up).length() < 1e-6
    {
        return Err(fail(
            key,
            "its node's transform leaves no usable view direction".into(),
        ));
    }
    let (projection, fov, aspect_ratio) = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let fov = p.yfov().to_degrees();
            if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
                return Err(fail(
                    format!("{key}.perspective.yfov"),
                    format!("must be in (0, π) radians, got {}", p.yfov()),
                ));
            }
            let aspect = p.aspect_ratio();
            if let Some(a) = aspect {
                if !(a.is_finite() && a > 0.0) {
                    return Err(fail(
                        format!("{key}.perspective.aspectRatio"),
                        format!("must be positive, got {a}"),
                    ));
                }
            }
            (Projection::Perspective, fov, aspect)
        }
        gltf::camera::Projection::Orthographic(o) => {
            let (x, y) = (o.xmag(), o.ymag());
            if !(y.is_finite() && y != 0.0 && x.is_finite() && x != 0.0) {
                return Err(fail(
                    format!("{key}.orthographic"),
                    format!("xmag and ymag must be finite and non-zero, got {x} and {y}"),
                ));
            }
            (
                Projection::Orthographic {
                    height: 2.0 * y.abs(),
                },
                40.0,
                Some(x.abs() / y.abs()),
            )
        }
    };
    Ok(GltfCamera {
        name: camera
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("camera {}", camera.index())),
        description: CameraDescription {
            projection,
            position,
            look_at: position + forward,
            up,
            fov_degrees: fov,
            ..CameraDescription::default()
        },
        aspect_ratio,
    })
}

/// The automatic camera of the module doc for a bounding box `[lo, hi]`.
pub fn auto_camera(lo: Vec3, hi: Vec3) -> CameraDescription {
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    let fov: f32 = 40.0;
    let distance = radius / (fov.to_radians() * 0.5).sin();
    let direction = Vec3::new(0.0, 0.35, 1.0).normalize();
    CameraDescription {
        position: centre + direction * distance,
        look_at: centre,
        up: Vec3::Y,
        fov_degrees: fov,
        ..CameraDescription::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    #[test]
    fn auto_camera_sees_the_whole_bounding_sphere() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(3.0, 2.0, 0.0));
        let d = auto_camera(lo, hi);
        let cam = Camera::new(&d, 100, 100);
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let p = cam.project(corner).unwrap();
            assert!(
                (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y),
                "{corner} at {p}"
            );
        }
        assert_eq!(d.look_at, (lo + hi) * 0.5);
    }
}
