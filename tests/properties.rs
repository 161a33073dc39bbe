//! Property tests of the geometric core (proptest): the optics of secondary rays, ray–shape
//! hits and the camera, over random inputs rather than hand-picked ones.
//!
//! Transforms of instanced geometry too: the inverse undoes the transform, composition is
//! associative with application, transformed normals stay perpendicular to transformed tangents,
//! the stretch bound holds, and hits found in object space lie on the transformed shape.

use glam::{Affine3A, Quat};
use glint::camera::{Camera, CameraDescription};
use glint::geometry::{AxisBox, Disk, Plane, Quad, Shape, Sphere, Triangle};
use glint::instance::Transform;
use glint::material::{fresnel_dielectric, schlick_reflectance};
use glint::math::{Ray, Vec2, Vec3};
use glint::optics::{reflect, refract};
use proptest::prelude::*;

/// Uniform in `[low, high]` on a grid of 2^24 steps. (proptest's own f32 ranges trip a debug
/// assertion in its sampler on some seeds, a known proptest problem.)
fn float(low: f32, high: f32) -> impl Strategy<Value = f32> {
    (0u32..=1 << 24).prop_map(move |i| low + (high - low) * (i as f32 / (1u32 << 24) as f32))
}

fn vector(range: f32) -> impl Strategy<Value = Vec3> {
    (
        float(-range, range),
        float(-range, range),
        float(-range, range),
    )
        .prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// Uniform on the sphere (Archimedes: z uniform in [-1, 1], the azimuth uniform), no rejection.
fn unit_vector() -> impl Strategy<Value = Vec3> {
    (float(-1.0, 1.0), float(0.0, std::f32::consts::TAU)).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize()
    })
}

/// Indices of refraction from vacuum to diamond and a bit beyond.
fn ior() -> impl Strategy<Value = f32> {
    float(1.0, 2.6)
}

/// The default number of cases (or `PROPTEST_CASES`), with room for the rejected draws of
/// grazing or degenerate configurations.
fn config() -> ProptestConfig {
    ProptestConfig {
        max_global_rejects: 1 << 20,
        ..ProptestConfig::default()
    }
}

/// `sin θ` between a unit direction and a unit normal.
fn sine(d: Vec3, n: Vec3) -> f32 {
    d.cross(n).length()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn reflection_keeps_length_and_mirrors_the_angle(d in vector(10.0), n in unit_vector()) {
        let r = reflect(d, n);
        let tolerance = 1e-5 * d.length().max(1.0);
        prop_assert!((r.length() - d.length()).abs() <= tolerance);
        // the normal component flips, the tangential one stays
        prop_assert!((r.dot(n) + d.dot(n)).abs() <= tolerance);
        let tangential = |v: Vec3| v - v.dot(n) * n;
        prop_assert!((tangential(r) - tangential(d)).length() <= 2.0 * tolerance);
        // reflecting twice gives the original direction back
        prop_assert!((reflect(r, n) - d).length() <= 2.0 * tolerance);
    }

    #[test]
    fn refraction_obeys_snell_or_reflects_totally(
        n in unit_vector(),
        toward in unit_vector(),
        eta_i in ior(),
        eta_t in ior(),
    ) {
        // an incoming direction on the side n faces
        let d = if toward.dot(n) < 0.0 { toward } else { reflect(toward, n) };
        prop_assume!(d.dot(n) < -1e-3);
        let sin_i = sine(d, n);
        let critical_ratio = sin_i * eta_i / eta_t; // = sin θ_t by Snell's law
        match refract(d, n, eta_i, eta_t) {
            Some(t) => {
                prop_assert!(critical_ratio <= 1.0 + 1e-5, "refracted past the critical angle");
                prop_assert!((t.length() - 1.0).abs() < 1e-5);
                prop_assert!(t.dot(n) < 0.0, "the refracted ray crosses the surface");
                prop_assert!(
                    (eta_i * sin_i - eta_t * sine(t, n)).abs() < 2e-4 * eta_i.max(eta_t),
                    "Snell: {} sin {} = {} vs {} sin = {}",
                    eta_i, sin_i, eta_i * sin_i, eta_t, eta_t * sine(t, n)
                );
                // d, n and t lie in one plane, and t bends to the same side as d
                prop_assert!(d.cross(n).dot(t).abs() < 1e-4);
                let tangential = |v: Vec3| v - v.dot(n) * n;
                prop_assert!(tangential(d).dot(tangential(t)) >= -1e-6);
            }
            None => prop_assert!(
                critical_ratio >= 1.0 - 1e-5,
                "total internal reflection below the critical angle: sin θ_t would be {}",
                critical_ratio
            ),
        }
    }

    #[test]
    fn total_internal_reflection_starts_exactly_at_the_critical_angle(
        eta_i in float(1.05, 2.6),
        eta_t in float(1.0, 1.04),
        n in unit_vector(),
        around in unit_vector(),
        margin in float(1e-3, 0.2),
    ) {
        // a tangent direction in the surface
        let tangent = around.cross(n);
        prop_assume!(tangent.length() > 0.1);
        let tangent = tangent.normalize();
        let critical = (eta_t / eta_i).asin();
        let at = |angle: f32| (tangent * angle.sin() - n * angle.cos()).normalize();
        let below = critical * (1.0 - margin);
        let above = critical + (std::f32::consts::FRAC_PI_2 - critical) * margin;
        prop_assert!(refract(at(below), n, eta_i, eta_t).is_some(), "below the critical angle");
        prop_assert!(refract(at(above), n, eta_i, eta_t).is_none(), "past the critical angle");
        // entering the denser medium never reflects totally
        prop_assert!(refract(at(above), n, eta_t, eta_i).is_some());
    }

    #[test]
    fn schlick_reflectance_and_transmittance_split_the_energy(
        cos_theta in float(-0.5, 1.5),
        eta in float(0.2, 4.0),
    ) {
        let r = schlick_reflectance(cos_theta, eta);
        let t = 1.0 - r; // what the integrator gives the refracted ray
        prop_assert!((0.0..=1.0).contains(&r), "R = {}", r);
        prop_assert!((0.0..=1.0).contains(&t));
        prop_assert!((r + t - 1.0).abs() <= f32::EPSILON);
        // R0 at normal incidence, 1 at grazing, and never below R0
        let r0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        prop_assert!(r >= r0 - 1e-6);
        prop_assert!((schlick_reflectance(1.0, eta) - r0).abs() < 1e-6);
        prop_assert!((schlick_reflectance(0.0, eta) - 1.0).abs() < 1e-6);
        // the exact Fresnel reflectance is a probability too
        let exact = fresnel_dielectric(cos_theta, eta);
        prop_assert!((0.0..=1.0).contains(&exact), "exact Fresnel {}", exact);
    }

    #[test]
    fn schlick_is_monotonic_in_the_angle(a in float(0.0, 1.0), b in float(0.0, 1.0), eta in float(1.0, 3.0)) {
        let (low, high) = if a < b { (a, b) } else { (b, a) };
        prop_assert!(schlick_reflectance(low, eta) >= schlick_reflectance(high, eta) - 1e-6);
    }
}

/// Scale of a configuration, for tolerances: the largest coordinate magnitude, at least 1.
fn scale(points: &[Vec3]) -> f32 {
    points
        .iter()
        .map(|p| p.abs().max_element())
        .fold(1.0, f32::max)
}

/// A ray from `origin` aimed at `target`, or `None` when they (nearly) coincide.
fn ray_towards(origin: Vec3, target: Vec3) -> Option<Ray> {
    let d = target - origin;
    (d.length() > 1e-2).then(|| Ray::new(origin, d.normalize()))
}

/// The shape must be hit by `ray` (aimed at `target`, a point on it) no farther than the target,
/// and the hit point must satisfy `on_shape` within `tolerance`.
fn check_hit(
    shape: &Shape,
    ray: &Ray,
    target: Vec3,
    tolerance: f32,
    on_shape: impl Fn(Vec3) -> f32,
) -> Result<(), TestCaseError> {
    let distance = (target - ray.origin).length();
    let hit = shape.intersect(ray, f32::INFINITY);
    prop_assert!(
        hit.is_some(),
        "{shape:?} missed by a ray aimed at {target:?}"
    );
    let hit = hit.unwrap();
    prop_assert!(hit.t > 0.0 && hit.t <= distance * (1.0 + 1e-4) + tolerance);
    let surface = shape.surface(ray, &hit);
    let error = on_shape(surface.point);
    prop_assert!(
        error <= tolerance,
        "{shape:?}: hit point {:?} is {error} off the surface (tolerance {tolerance})",
        surface.point
    );
    prop_assert!((surface.point - ray.at(hit.t)).length() <= tolerance * 4.0);
    prop_assert!((surface.geometric_normal.length() - 1.0).abs() < 1e-4);
    // nothing closer than the hit: a shorter t_max misses
    prop_assert!(shape.intersect(ray, hit.t * (1.0 - 1e-3)).is_none());
    Ok(())
}

/// Distance from `p` to the plane through `point` with unit `normal`.
fn plane_distance(p: Vec3, point: Vec3, normal: Vec3) -> f32 {
    (p - point).dot(normal).abs()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn sphere_hits_lie_on_the_sphere(
        center in vector(100.0),
        radius in float(0.01, 50.0),
        on in unit_vector(),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        // aimed from outside at a point of the sphere facing the origin
        let target = center + on * radius;
        let origin = target + (from + on * 1.5).normalize() * distance;
        prop_assume!((origin - center).length() > radius * 1.001);
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(on) < -0.05);
        let tolerance = 1e-5 * scale(&[center, origin]) + 1e-5 * radius;
        let sphere = Shape::Sphere(Sphere { center, radius });
        check_hit(&sphere, &ray, target, tolerance, |p| ((p - center).length() - radius).abs())?;
    }

    #[test]
    fn hits_from_inside_a_sphere_lie_on_it(
        center in vector(100.0),
        radius in float(0.01, 50.0),
        inside in vector(0.9),
        direction in unit_vector(),
    ) {
        let origin = center + inside * radius / 3f32.sqrt();
        let ray = Ray::new(origin, direction);
        let sphere = Shape::Sphere(Sphere { center, radius });
        let hit = sphere.intersect(&ray, f32::INFINITY);
        prop_assert!(hit.is_some(), "a ray from inside always leaves the sphere");
        let surface = sphere.surface(&ray, &hit.unwrap());
        let tolerance = 1e-5 * scale(&[center]) + 1e-5 * radius;
        prop_assert!(((surface.point - center).length() - radius).abs() <= tolerance);
    }

    #[test]
    fn plane_hits_lie_on_the_plane(
        point in vector(100.0),
        normal in unit_vector(),
        offset in vector(50.0),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        let target = point + offset - normal * offset.dot(normal);
        let origin = target + from * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(normal).abs() > 0.05);
        let tolerance = 1e-5 * scale(&[point, origin, target]);
        let plane = Shape::Plane(Plane { point, normal });
        check_hit(&plane, &ray, target, tolerance, |p| plane_distance(p, point, normal))?;
    }

    #[test]
    fn triangle_hits_lie_inside_the_triangle(
        a in vector(50.0),
        b in vector(50.0),
        c in vector(50.0),
        weights in (float(0.05, 1.0), float(0.05, 1.0), float(0.05, 1.0)),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        let normal = (b - a).cross(c - a);
        prop_assume!(normal.length() > 1e-2 * (b - a).length() * (c - a).length() && normal.length() > 1e-3);
        let normal = normal.normalize();
        let total = weights.0 + weights.1 + weights.2;
        let target = (a * weights.0 + b * weights.1 + c * weights.2) / total;
        let origin = target + from * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(normal).abs() > 0.05);
        let tolerance = 1e-4 * scale(&[a, b, c, origin]);
        let triangle = Shape::Triangle(Triangle { vertices: [a, b, c] });
        check_hit(&triangle, &ray, target, tolerance, |p| {
            // off the plane, or outside an edge
            let mut error = plane_distance(p, a, normal);
            for (from, to) in [(a, b), (b, c), (c, a)] {
                let inward = normal.cross(to - from).normalize();
                error = error.max(-(p - from).dot(inward));
            }
            error
        })?;
    }

    #[test]
    fn quad_hits_lie_inside_the_parallelogram(
        corner in vector(50.0),
        edge1 in vector(20.0),
        edge2 in vector(20.0),
        s in float(0.02, 0.98),
        t in float(0.02, 0.98),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        let normal = edge1.cross(edge2);
        prop_assume!(normal.length() > 0.05 * edge1.length() * edge2.length() && normal.length() > 1e-3);
        let normal = normal.normalize();
        let target = corner + edge1 * s + edge2 * t;
        let origin = target + from * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(normal).abs() > 0.05);
        let tolerance = 1e-4 * scale(&[corner, corner + edge1 + edge2, origin]);
        let quad = Shape::Quad(Quad { corner, edge1, edge2 });
        check_hit(&quad, &ray, target, tolerance, |p| {
            let mut error = plane_distance(p, corner, normal);
            for (base, along, across) in [
                (corner, edge1, edge2),
                (corner, edge2, edge1),
                (corner + edge1 + edge2, -edge1, -edge2),
                (corner + edge1 + edge2, -edge2, -edge1),
            ] {
                let inward = (across - along * (across.dot(along) / along.length_squared())).normalize();
                error = error.max(-(p - base).dot(inward));
            }
            error
        })?;
    }

    #[test]
    fn disk_hits_lie_on_the_disk(
        center in vector(100.0),
        normal in unit_vector(),
        radius in float(0.01, 30.0),
        around in unit_vector(),
        fraction in float(0.0, 0.95),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        let tangent = around.cross(normal);
        prop_assume!(tangent.length() > 0.1);
        let target = center + tangent.normalize() * radius * fraction;
        let origin = target + from * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(normal).abs() > 0.05);
        let tolerance = 1e-5 * scale(&[center, origin]) + 1e-5 * radius;
        let disk = Shape::Disk(Disk { center, normal, radius });
        check_hit(&disk, &ray, target, tolerance, |p| {
            plane_distance(p, center, normal).max((p - center).length() - radius)
        })?;
    }

    #[test]
    fn box_hits_lie_on_a_face(
        min in vector(50.0),
        size in (float(0.01, 30.0), float(0.01, 30.0), float(0.01, 30.0)),
        face in 0usize..6,
        u in float(0.02, 0.98),
        v in float(0.02, 0.98),
        from in unit_vector(),
        distance in float(0.1, 100.0),
    ) {
        let max = min + Vec3::new(size.0, size.1, size.2);
        let axis = face / 2;
        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut target = min;
        target[axis] = if face % 2 == 1 { max[axis] } else { min[axis] };
        target[a1] = min[a1] + (max[a1] - min[a1]) * u;
        target[a2] = min[a2] + (max[a2] - min[a2]) * v;
        let mut outward = Vec3::ZERO;
        outward[axis] = if face % 2 == 1 { 1.0 } else { -1.0 };
        // from outside, in front of that face
        let origin = target + (from + outward * 1.2).normalize() * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(outward) < -0.05);
        let tolerance = 1e-5 * scale(&[min, max, origin]);
        let shape = Shape::Box(AxisBox { min, max });
        check_hit(&shape, &ray, target, tolerance, |p| {
            // inside the box (within tolerance) and on at least one face
            let outside = (min - p).max(p - max).max_element().max(0.0);
            let to_face = (p - min).abs().min((p - max).abs()).min_element();
            outside.max(to_face)
        })?;
    }

    #[test]
    fn any_hit_of_a_random_ray_lies_on_the_shape(
        origin in vector(20.0),
        direction in unit_vector(),
        center in vector(5.0),
        size in float(0.1, 5.0),
        normal in unit_vector(),
    ) {
        let ray = Ray::new(origin, direction);
        let edge1 = normal.any_orthonormal_vector() * size;
        let edge2 = normal.cross(edge1);
        let shapes = [
            Shape::Sphere(Sphere { center, radius: size }),
            Shape::Plane(Plane { point: center, normal }),
            Shape::Triangle(Triangle { vertices: [center, center + edge1, center + edge2] }),
            Shape::Quad(Quad { corner: center, edge1, edge2 }),
            Shape::Disk(Disk { center, normal, radius: size }),
            Shape::Box(AxisBox { min: center - size, max: center + size }),
        ];
        for shape in &shapes {
            if let Some(hit) = shape.intersect(&ray, f32::INFINITY) {
                prop_assert!(hit.t > 0.0 && hit.t.is_finite());
                let p = shape.surface(&ray, &hit).point;
                // grazing rays hit planes far away: the error is relative to the point's size
                let tolerance = 1e-4 * scale(&[origin, center, p]) * size.max(1.0);
                let error = match shape {
                    Shape::Sphere(s) => ((p - s.center).length() - s.radius).abs(),
                    Shape::Plane(s) => plane_distance(p, s.point, s.normal),
                    Shape::Triangle(_) | Shape::Quad(_) | Shape::Disk(_) => plane_distance(p, center, normal),
                    Shape::Box(b) => {
                        let outside = (b.min - p).max(p - b.max).max_element().max(0.0);
                        outside.max((p - b.min).abs().min((p - b.max).abs()).min_element())
                    }
                };
                prop_assert!(error <= tolerance, "{shape:?}: {p:?} is {error} off");
            }
        }
    }
}

fn camera_description() -> impl Strategy<Value = CameraDescription> {
    (
        vector(50.0),
        unit_vector(),
        float(1.0, 40.0),
        unit_vector(),
        float(5.0, 170.0),
    )
        .prop_filter_map(
            "up not parallel to the view",
            |(position, forward, distance, up, fov_degrees)| {
                (forward.cross(up).length() > 0.1).then(|| CameraDescription {
                    position,
                    look_at: position + forward * distance,
                    up,
                    fov_degrees,
                    aperture: 0.0,
                    focus_distance: None,
                    shutter: [0.0, 0.0],
                    ..CameraDescription::default()
                })
            },
        )
}

/// Distance from `p` to the line of `ray`, relative to its distance along the ray.
fn miss_distance(ray: &Ray, p: Vec3) -> f32 {
    let along = (p - ray.origin).dot(ray.direction);
    (ray.at(along) - p).length() / along.max(1e-6)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn the_camera_ray_through_the_projection_of_a_point_passes_through_it(
        description in camera_description(),
        height in 1u32..2000,
        aspect in float(1.0 / 16.0, 16.0),
        film in (float(0.0, 1.0), float(0.0, 1.0)),
        depth in float(0.1, 500.0),
    ) {
        let width = ((height as f32 * aspect) as u32).max(1);
        let camera = Camera::new(&description, width, height);
        // a visible point: on the ray through a random film position
        let seed = camera.generate_ray(Vec2::new(film.0, film.1), Vec2::splat(0.5), 0.0);
        let p = seed.at(depth);
        let projected = camera.project(p);
        prop_assert!(projected.is_some(), "a point in front of the camera projects");
        let projected = projected.unwrap();
        prop_assert!((projected - Vec2::new(film.0, film.1)).length() < 1e-3);
        let ray = camera.generate_ray(projected, Vec2::splat(0.5), 0.0);
        prop_assert!(miss_distance(&ray, p) < 1e-4, "misses by {}", miss_distance(&ray, p));
        // and behind the camera nothing projects
        let behind = camera.position() - (p - camera.position());
        prop_assert!(camera.project(behind).is_none());
    }

    #[test]
    fn every_lens_ray_through_a_focused_point_passes_through_it(
        description in camera_description(),
        film in (float(0.05, 0.95), float(0.05, 0.95)),
        lens in (float(0.0, 1.0), float(0.0, 1.0)),
        aperture in float(0.01, 2.0),
    ) {
        let focused = CameraDescription { aperture, ..description };
        let camera = Camera::new(&focused, 64, 48);
        let pinhole = Camera::new(&description, 64, 48);
        // a point on the focal plane (which passes through look_at)
        let through = pinhole.generate_ray(Vec2::new(film.0, film.1), Vec2::splat(0.5), 0.0);
        let forward = (description.look_at - description.position).normalize();
        let focus = (description.look_at - description.position).length();
        let p = through.at(focus / through.direction.dot(forward));
        let projected = camera.project(p).unwrap();
        let ray = camera.generate_ray(projected, Vec2::new(lens.0, lens.1), 0.0);
        let along = (p - ray.origin).dot(ray.direction);
        prop_assert!((ray.at(along) - p).length() < 1e-4 * scale(&[p, ray.origin]));
    }
}

/// Scale factors of either sign, between 0.2 and 5 in magnitude.
fn scale_factor() -> impl Strategy<Value = f32> {
    (float(0.2, 5.0), any::<bool>()).prop_map(|(s, negative)| if negative { -s } else { s })
}

/// Random invertible affine transforms: a (possibly mirroring, non-uniform) scale, a rotation and
/// a translation.
fn transform() -> impl Strategy<Value = Transform> {
    (
        (scale_factor(), scale_factor(), scale_factor()),
        unit_vector(),
        float(-180.0, 180.0),
        vector(50.0),
    )
        .prop_map(|((sx, sy, sz), axis, degrees, offset)| {
            let affine = Affine3A::from_scale_rotation_translation(
                Vec3::new(sx, sy, sz),
                Quat::from_axis_angle(axis, degrees.to_radians()),
                offset,
            );
            Transform::from_affine(affine).expect("an invertible transform")
        })
}

/// An object-space point of a world point, through the transform's ray mapping.
fn to_object(transform: &Transform, p: Vec3) -> Vec3 {
    transform.ray_to_object(&Ray::new(p, Vec3::X)).origin
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn a_transform_then_its_inverse_is_the_identity(t in transform(), p in vector(100.0)) {
        let world = t.point_to_world(p);
        let back = to_object(&t, world);
        prop_assert!((back - p).length() <= 1e-4 * scale(&[p, world]), "{p:?} -> {world:?} -> {back:?}");
        let there = to_object(&t, p);
        prop_assert!((t.point_to_world(there) - p).length() <= 1e-4 * scale(&[p, there]));
    }

    #[test]
    fn composing_transforms_is_applying_them_in_turn(
        outer in transform(),
        inner in transform(),
        p in vector(20.0),
    ) {
        let composed = outer.then_inner(&inner).point_to_world(p);
        let in_turn = outer.point_to_world(inner.point_to_world(p));
        prop_assert!((composed - in_turn).length() <= 1e-4 * scale(&[composed, in_turn, p]));
    }

    #[test]
    fn transformed_normals_stay_perpendicular_to_transformed_tangents(
        t in transform(),
        n in unit_vector(),
        angle in float(0.0, std::f32::consts::TAU),
    ) {
        let (b1, b2) = n.any_orthonormal_pair();
        let tangent = b1 * angle.cos() + b2 * angle.sin();
        let world_tangent = t.matrix().transform_vector3(tangent);
        let world_normal = t.normal_to_world(n);
        prop_assert!((world_normal.length() - 1.0).abs() < 1e-4);
        prop_assert!(
            world_normal.dot(world_tangent).abs() <= 1e-4 * world_tangent.length(),
            "n·t = {}", world_normal.dot(world_tangent)
        );
    }

    #[test]
    fn the_stretch_bound_bounds_every_component(t in transform(), v in vector(10.0)) {
        // max_stretch is the matrix's infinity norm: it scales per-component error bounds
        let stretched = t.matrix().transform_vector3(v).abs().max_element();
        prop_assert!(stretched <= t.max_stretch() * v.abs().max_element() * (1.0 + 1e-5) + 1e-6);
    }

    #[test]
    fn hits_on_a_transformed_sphere_lie_on_the_transformed_sphere(
        t in transform(),
        center in vector(5.0),
        radius in float(0.1, 5.0),
        on in unit_vector(),
        from in unit_vector(),
        distance in float(1.0, 50.0),
    ) {
        // aim a world ray at the image of a point on the object-space sphere
        let sphere = Shape::Sphere(Sphere { center, radius });
        let target = t.point_to_world(center + on * radius);
        let world_normal = t.normal_to_world(on);
        let origin = target + (from + world_normal * 1.5).normalize() * distance;
        let ray = ray_towards(origin, target).unwrap();
        prop_assume!(ray.direction.dot(world_normal) < -0.1);
        prop_assume!(to_object_is_outside(&t, origin, center, radius));
        let local = t.ray_to_object(&ray);
        let hit = sphere.intersect(&local, f32::INFINITY);
        prop_assert!(hit.is_some(), "the object-space ray misses");
        let hit = hit.unwrap();
        // t is the same in both spaces: the world point at t maps onto the sphere
        let world_point = ray.at(hit.t);
        let back = to_object(&t, world_point);
        let tolerance = 1e-4 * scale(&[origin, target, center]) * radius.max(1.0);
        prop_assert!(((back - center).length() - radius).abs() <= tolerance);
        prop_assert!(hit.t <= (target - origin).length() * (1.0 + 1e-4) + tolerance);
    }
}

fn to_object_is_outside(t: &Transform, world: Vec3, center: Vec3, radius: f32) -> bool {
    (to_object(t, world) - center).length() > radius * 1.01
}
