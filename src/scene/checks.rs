//! The checks of a renderable scene, one per kind of element: settings, camera, materials,
//! lights, shapes and meshes. Each returns the field at fault and what is wrong; the builder adds
//! which element it was.

use super::builder::Limits;
use crate::camera::CameraDescription;
use crate::color::Color;
use crate::error::{SceneElement, SceneError};
use crate::geometry::{Disk, Quad, Shape, Sphere, TriangleMesh};
use crate::light::Light;
use crate::material::{Material, Texture};
use crate::math::Vec3;

/// A failed check: the field and the message.
pub(super) type Problem = (&'static str, String);

pub(super) fn error(element: SceneElement, key: &str, message: String) -> SceneError {
    SceneError::Build {
        element,
        key: key.to_string(),
        message,
    }
}

pub(super) fn check_vector(v: Vec3) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("must be finite numbers within ±3.4e38, got {v:?}"))
    }
}

pub(super) fn check_color(c: Color) -> Result<(), String> {
    check_vector(c)?;
    if c.min_element() < 0.0 {
        return Err(format!("colour components must be non-negative, got {c:?}"));
    }
    Ok(())
}

/// A unit vector, as the shapes and lights assume (the TOML reader normalises what it reads).
pub(super) fn check_direction(v: Vec3) -> Result<(), String> {
    check_vector(v)?;
    if (v.length() - 1.0).abs() > 1e-4 {
        return Err(format!(
            "must be a unit direction (normalise it), got {v:?}"
        ));
    }
    Ok(())
}

pub(super) fn check_positive(v: f32) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("must be a positive finite number, got {v}"))
    }
}

pub(super) fn check_non_negative(v: f32) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("must be a non-negative finite number, got {v}"))
    }
}

/// Refuses a zero area and an area that overflows `f32`.
pub(super) fn check_area(area: f32) -> Result<(), String> {
    if area.is_finite() && area > 0.0 {
        Ok(())
    } else if area == 0.0 {
        Err("the shape is degenerate (zero area)".into())
    } else {
        Err("the shape is too large: its area overflows 32-bit floats".into())
    }
}

pub(super) fn check_camera(c: &CameraDescription) -> Result<(), Problem> {
    check_vector(c.position).map_err(|m| ("position", m))?;
    check_vector(c.look_at).map_err(|m| ("look_at", m))?;
    let offset = c.look_at - c.position;
    if !(offset.is_finite() && offset.length_squared() >= f32::MIN_POSITIVE) {
        return Err((
            "look_at",
            "must differ from position by at least 1e-18, without overflowing 32-bit floats".into(),
        ));
    }
    check_vector(c.up).map_err(|m| ("up", m))?;
    if offset.normalize().cross(c.up.normalize_or_zero()).length() < 1e-6 {
        return Err((
            "up",
            "must be non-zero and not parallel to the viewing direction".into(),
        ));
    }
    if !(c.fov_degrees.is_finite() && c.fov_degrees > 0.0 && c.fov_degrees < 180.0) {
        return Err((
            "fov",
            format!("must be in (0, 180) degrees, got {}", c.fov_degrees),
        ));
    }
    check_non_negative(c.aperture).map_err(|m| ("aperture", m))?;
    if let Some(f) = c.focus_distance {
        check_positive(f).map_err(|m| ("focus_distance", m))?;
    }
    let [open, close] = c.shutter;
    if !(open.is_finite() && close.is_finite() && open <= close) {
        return Err((
            "shutter",
            format!(
                "must be [open, close] with open <= close, got {:?}",
                c.shutter
            ),
        ));
    }
    Ok(())
}

pub(super) fn check_texture(key: &'static str, t: &Texture) -> Result<(), Problem> {
    match *t {
        Texture::Constant(c) => check_color(c).map_err(|m| (key, m)),
        Texture::Checker { even, odd, size } => {
            check_color(even).map_err(|m| (key, m))?;
            check_color(odd).map_err(|m| (key, m))?;
            check_positive(size).map_err(|m| (key, format!("checker size {m}")))
        }
        Texture::Image(ref map) => {
            check_color(map.factor).map_err(|m| (key, format!("factor {m}")))
        }
    }
}

pub(super) fn check_material(m: &Material, limits: &Limits) -> Result<(), Problem> {
    check_texture("ka", &m.ka)?;
    check_texture("kd", &m.kd)?;
    check_texture("ke", &m.ke)?;
    if m.emit_samples > limits.max_light_samples {
        return Err((
            "emit_samples",
            format!(
                "{} exceeds the limit of {}",
                m.emit_samples, limits.max_light_samples
            ),
        ));
    }
    check_color(m.ks).map_err(|e| ("ks", e))?;
    check_color(m.km).map_err(|e| ("km", e))?;
    check_color(m.kt).map_err(|e| ("kt", e))?;
    check_non_negative(m.shininess).map_err(|e| ("shininess", e))?;
    check_non_negative(m.gloss).map_err(|e| ("gloss", e))?;
    check_positive(m.ior).map_err(|e| ("ior", e))?;
    if let Some(maps) = &m.maps {
        for (key, t) in [("ks", &maps.ks), ("km", &maps.km), ("kt", &maps.kt)] {
            if let Some(t) = t {
                check_texture(key, t)?;
            }
        }
        if let Some(n) = &maps.normal {
            if !n.strength.is_finite() {
                return Err(("normal_map.strength", "must be finite".into()));
            }
        }
        if let Some(a) = &maps.alpha {
            if !(a.factor.is_finite() && a.cutoff.is_finite()) {
                return Err(("alpha_mask.cutoff", "must be finite".into()));
            }
        }
    }
    Ok(())
}

pub(super) fn check_light(light: &Light, limits: &Limits) -> Result<(), Problem> {
    let samples = |n: u32| -> Result<(), Problem> {
        match n {
            0 => Err(("samples", "must be at least 1".into())),
            n if n > limits.max_light_samples => Err((
                "samples",
                format!("{n} exceeds the limit of {}", limits.max_light_samples),
            )),
            _ => Ok(()),
        }
    };
    match *light {
        Light::Spot(ref spot) => {
            check_vector(spot.position).map_err(|m| ("position", m))?;
            check_direction(spot.direction).map_err(|m| ("direction", m))?;
            check_color(spot.intensity).map_err(|m| ("intensity", m))?;
            if !(spot.cos_inner.is_finite()
                && spot.cos_outer.is_finite()
                && (-1.0..=1.0).contains(&spot.cos_outer)
                && spot.cos_outer <= spot.cos_inner
                && spot.cos_inner <= 1.0)
            {
                return Err((
                    "outer_angle",
                    "the cone angles must satisfy 0 <= inner <= outer <= 180 degrees".into(),
                ));
            }
            match spot.range {
                Some(r) => check_positive(r).map_err(|m| ("range", m)),
                None => Ok(()),
            }
        }
        Light::Point {
            position,
            intensity,
        } => {
            check_vector(position).map_err(|m| ("position", m))?;
            check_color(intensity).map_err(|m| ("intensity", m))
        }
        Light::Directional {
            direction,
            irradiance,
        } => {
            check_direction(direction).map_err(|m| ("direction", m))?;
            check_color(irradiance).map_err(|m| ("irradiance", m))
        }
        Light::Rect {
            corner,
            edge1,
            edge2,
            radiance,
            samples: n,
        } => {
            check_shape(&Shape::Quad(Quad {
                corner,
                edge1,
                edge2,
            }))?;
            check_color(radiance).map_err(|m| ("radiance", m))?;
            samples(n)
        }
        Light::Disk {
            center,
            normal,
            radius,
            radiance,
            samples: n,
        } => {
            check_shape(&Shape::Disk(Disk {
                center,
                normal,
                radius,
            }))?;
            check_color(radiance).map_err(|m| ("radiance", m))?;
            samples(n)
        }
        Light::Sphere {
            center,
            radius,
            radiance,
            samples: n,
        } => {
            check_shape(&Shape::Sphere(Sphere { center, radius }))?;
            check_color(radiance).map_err(|m| ("radiance", m))?;
            samples(n)
        }
    }
}

pub(super) fn check_shape(shape: &Shape) -> Result<(), Problem> {
    match shape {
        Shape::Sphere(s) => {
            check_vector(s.center).map_err(|m| ("center", m))?;
            check_positive(s.radius).map_err(|m| ("radius", m))
        }
        Shape::Plane(p) => {
            check_vector(p.point).map_err(|m| ("point", m))?;
            check_direction(p.normal).map_err(|m| ("normal", m))
        }
        Shape::Triangle(t) => {
            for v in t.vertices {
                check_vector(v).map_err(|m| ("vertices", m))?;
            }
            check_area(t.double_area()).map_err(|m| ("vertices", m))
        }
        Shape::Box(b) => {
            check_vector(b.min).map_err(|m| ("min", m))?;
            check_vector(b.max).map_err(|m| ("max", m))?;
            if !(b.min.x < b.max.x && b.min.y < b.max.y && b.min.z < b.max.z) {
                return Err((
                    "max",
                    format!(
                        "must exceed min on every axis (min = {:?}, max = {:?})",
                        b.min, b.max
                    ),
                ));
            }
            Ok(())
        }
        Shape::Quad(q) => {
            check_vector(q.corner).map_err(|m| ("corner", m))?;
            check_vector(q.edge1).map_err(|m| ("edge1", m))?;
            check_vector(q.edge2).map_err(|m| ("edge2", m))?;
            check_area(q.area()).map_err(|m| ("edge2", m))
        }
        Shape::Disk(d) => {
            check_vector(d.center).map_err(|m| ("center", m))?;
            check_direction(d.normal).map_err(|m| ("normal", m))?;
            check_positive(d.radius).map_err(|m| ("radius", m))
        }
    }
}

/// Index ranges and array lengths (the BVH build indexes positions by them), finite normals and
/// texture coordinates. Non-finite positions are allowed: those triangles are left out of the BVH.
pub(super) fn check_mesh(mesh: &TriangleMesh) -> Result<(), Problem> {
    let n = mesh.positions.len();
    if let Some(normals) = &mesh.normals {
        if normals.len() != n {
            return Err((
                "normals",
                format!("{} normals for {n} positions", normals.len()),
            ));
        }
        if let Some(bad) = normals.iter().position(|v| !v.is_finite()) {
            return Err(("normals", format!("normal {bad} is not finite")));
        }
    }
    for (key, values) in [("colors", &mesh.colors), ("tangents", &mesh.tangents)] {
        if let Some(values) = values {
            if values.len() != n {
                return Err((key, format!("{} values for {n} positions", values.len())));
            }
            if let Some(bad) = values.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
                return Err((key, format!("value {bad} is not finite")));
            }
        }
    }
    if let Some(uvs) = &mesh.uvs {
        if uvs.len() != n {
            return Err((
                "uvs",
                format!("{} texture coordinates for {n} positions", uvs.len()),
            ));
        }
        if let Some(bad) = uvs.iter().position(|v| !v.is_finite()) {
            return Err(("uvs", format!("texture coordinate {bad} is not finite")));
        }
    }
    if let Some((t, index)) = mesh.triangles.iter().enumerate().find_map(|(t, tri)| {
        tri.iter()
            .find(|&&i| i as usize >= n)
            .map(|&index| (t, index))
    }) {
        return Err((
            "triangles",
            format!("triangle {t} refers to vertex {index}, but the mesh has {n} positions"),
        ));
    }
    Ok(())
}
