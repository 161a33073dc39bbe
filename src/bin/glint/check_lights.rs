//! What `glint check` says about the lights: each area light's emitting direction, and warnings
//! for a scene that cannot look lit (no lights, no objects, or a one-sided light facing away from
//! everything).

use glint::accel::Aabb;
use glint::light::Light;
use glint::math::Vec3;
use glint::scene::{Geometry, Object, ObjectKind, Scene};

/// A one-line description of a light, with the direction an area light emits towards.
pub fn describe(light: &Light) -> String {
    match light {
        Light::Point { .. } => "point".to_string(),
        Light::Directional { direction, .. } => {
            format!("directional towards {}", vector(*direction))
        }
        Light::Rect {
            edge1,
            edge2,
            samples,
            ..
        } => format!(
            "rect ({samples} samples) emitting towards {}",
            vector(edge1.cross(*edge2).normalize_or_zero())
        ),
        Light::Disk {
            normal, samples, ..
        } => format!(
            "disk ({samples} samples) emitting towards {}",
            vector(*normal)
        ),
        Light::Sphere { samples, .. } => format!("sphere ({samples} samples) emitting all around"),
        Light::Spot(spot) => format!("spot towards {}", vector(spot.direction)),
    }
}

/// Warnings about the lighting of `scene`, one line each.
pub fn warnings(scene: &Scene) -> Vec<String> {
    let objects: Vec<&Object> = scene
        .objects()
        .iter()
        .filter(|o| o.emission == glint::color::Color::ZERO)
        .collect();
    let mut out = Vec::new();
    // an environment or an emissive material lights the scene without [[lights]]
    let lit_otherwise =
        scene.environment().is_some() || scene.materials().iter().any(|m| m.emits());
    if scene.lights().is_empty() && !lit_otherwise {
        out.push(
            "the scene has no lights: only the ambient term and reflections of the background light it"
                .to_string(),
        );
    }
    if objects.is_empty() {
        out.push("the scene has no objects: the image shows only the background".to_string());
    }
    for (i, light) in scene.lights().iter().enumerate() {
        let Some((point, normal)) = emitting_plane(light) else {
            continue;
        };
        if !objects.is_empty() && !objects.iter().any(|o| in_front(scene, o, point, normal)) {
            out.push(format!(
                "lights[{i}] ({}) emits towards {} and no object lies on that side, so it lights \
                 nothing; reverse its normal (swap edge1 and edge2 of a rect, negate a disk's normal)",
                light_kind(light),
                vector(normal)
            ));
        }
    }
    out
}

fn light_kind(light: &Light) -> &'static str {
    match light {
        Light::Point { .. } => "point",
        Light::Spot(_) => "spot",
        Light::Directional { .. } => "directional",
        Light::Rect { .. } => "rect",
        Light::Disk { .. } => "disk",
        Light::Sphere { .. } => "sphere",
    }
}

/// A point on a one-sided light and the unit normal of the side it emits from.
fn emitting_plane(light: &Light) -> Option<(Vec3, Vec3)> {
    match *light {
        Light::Rect {
            corner,
            edge1,
            edge2,
            ..
        } => Some((corner, edge1.cross(edge2).normalize_or_zero())),
        Light::Disk { center, normal, .. } => Some((center, normal)),
        _ => None,
    }
}

/// Whether some part of `object` (over the whole shutter) may lie strictly in front of the plane
/// through `point` with unit `normal`. Unknown extents count as in front: the warning must not
/// fire on a scene that is lit.
fn in_front(scene: &Scene, object: &Object, point: Vec3, normal: Vec3) -> bool {
    let bounds = match &object.kind {
        ObjectKind::Shape(glint::geometry::Shape::Plane(plane)) => {
            // an infinite plane reaches the front unless it is parallel to the light and behind it
            let parallel = plane.normal.cross(normal).length_squared() < 1e-12;
            return !parallel || (plane.point - point).dot(normal) > 0.0;
        }
        ObjectKind::Shape(shape) => shape.bounds(),
        ObjectKind::Mesh(g) => geometry_bounds(scene, g.0),
        ObjectKind::Instance {
            geometry,
            transform,
        } => geometry_bounds(scene, geometry.0).map(|b| transform.bounds_to_world(&b)),
    };
    let Some(b) = bounds else { return true };
    // a moving object is in front if it is there at the shutter's opening or closing time
    let boxes = scene
        .camera_description()
        .shutter
        .map(|t| Aabb::new(b.min + object.velocity * t, b.max + object.velocity * t));
    let tolerance = 1e-4 * (1.0 + point.abs().max_element());
    boxes.iter().any(|b| {
        (0..8).any(|k| {
            let corner = Vec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            );
            (corner - point).dot(normal) > tolerance
        })
    })
}

/// World bounds of a geometry where they are cheap to know (`None` for groups, which count as
/// possibly in front).
fn geometry_bounds(scene: &Scene, index: u32) -> Option<Aabb> {
    match scene.geometries().get(index as usize)? {
        Geometry::Shape(shape, _) => shape.bounds(),
        Geometry::Mesh(mesh, _) => Some(mesh.accel.bounds()),
        Geometry::Group(_) => None,
    }
}

fn vector(v: Vec3) -> String {
    let c = |x: f32| {
        let r = (x * 1000.0).round() / 1000.0;
        if r == 0.0 {
            "0".to_string()
        } else {
            format!("{r}")
        }
    };
    format!("[{}, {}, {}]", c(v.x), c(v.y), c(v.z))
}
