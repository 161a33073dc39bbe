//! Instancing: transforms in and out of object space, groups, overrides, memory per instance.

mod common;

use common::{assert_close, radiance_between, scene};
use glint::geometry::TriangleMesh;
use glint::math::{Mat3, Ray, Vec3};
use glint::scene::{GeometryDraft, Object, ObjectKind, SceneBuilder};

const UNIT_SPHERE_INSTANCE: &str = r#"
[camera]
position = [0, 0, 10]
look_at = [0, 0, 0]
[materials.m]
kd = [0.5, 0.5, 0.5]
[geometry.ball]
type = "sphere"
center = [0, 0, 0]
radius = 1
[[objects]]
type = "instance"
geometry = "ball"
material = "m"
transform = [ { scale = [2, 1, 0.5] }, { rotate = { axis = [0, 0, 1], degrees = 30 } }, { translate = [1, -0.5, 0.25] } ]
"#;

/// The ellipsoid `(x − c)ᵀ A (x − c) = 1`, `A = R S⁻² Rᵀ`, intersected directly in world space.
fn ellipsoid_hit(ray: &Ray) -> Option<(f32, Vec3)> {
    let r = Mat3::from_rotation_z(30f32.to_radians());
    let s_inv2 = Mat3::from_diagonal(Vec3::new(0.25, 1.0, 4.0));
    let a = r * s_inv2 * r.transpose();
    let c = Vec3::new(1.0, -0.5, 0.25);
    let o = ray.origin - c;
    let d = ray.direction;
    let (qa, qb, qc) = (d.dot(a * d), 2.0 * o.dot(a * d), o.dot(a * o) - 1.0);
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let t = (-qb - disc.sqrt()) / (2.0 * qa);
    let p = ray.at(t);
    Some((t, (a * (p - c)).normalize()))
}

#[test]
fn an_instanced_scaled_sphere_is_the_analytic_ellipsoid() {
    let s = scene(UNIT_SPHERE_INSTANCE);
    let mut hits = 0;
    for i in 0..40 {
        for j in 0..40 {
            let target = Vec3::new(-2.0 + i as f32 * 0.1, -2.0 + j as f32 * 0.1, 0.0);
            let origin = Vec3::new(0.3, 0.2, 10.0);
            let ray = Ray::new(origin, (target - origin).normalize());
            let expected = ellipsoid_hit(&ray);
            let got = s.intersect(&ray, f32::INFINITY);
            match (expected, got) {
                (Some((t, n)), Some(hit)) => {
                    hits += 1;
                    assert!((hit.t - t).abs() < 1e-4 * t, "t {} vs {t}", hit.t);
                    let surface = hit.surface();
                    assert!(
                        (surface.geometric_normal - n).length() < 1e-3,
                        "normal {:?} vs {n:?}",
                        surface.geometric_normal
                    );
                    assert!((surface.point - ray.at(t)).length() < 1e-3);
                }
                (None, None) => {}
                // rays that graze the silhouette may disagree by rounding
                (e, g) => assert!(
                    e.is_some_and(|(_, n)| n.dot(ray.direction).abs() < 0.05) || g.is_some(),
                    "{e:?} vs hit {}",
                    g.is_some()
                ),
            }
        }
    }
    assert!(hits > 200, "the grid sees the ellipsoid");
}

#[test]
fn a_mirroring_transform_keeps_normals_outward() {
    // each geometry fills [-1, 1]³ (the cube mesh is [0, 1]³, centred and doubled first)
    for (geometry, centring) in [
        ("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1", ""),
        ("type = \"box\"\nmin = [-1, -1, -1]\nmax = [1, 1, 1]", ""),
        (
            "type = \"mesh\"\nfile = \"tests/data/meshes/cube.obj\"",
            "{ translate = [-0.5, -0.5, -0.5] }, { scale = 2 }, ",
        ),
    ] {
        let text = format!(
            "[camera]\nposition = [0, 0, 10]\nlook_at = [0, 0, 0]\n[geometry.g]\n{geometry}\n[[objects]]\ntype = \"instance\"\ngeometry = \"g\"\ntransform = [ {centring}{{ scale = [-1, 2, 1] }}, {{ translate = [3, 0, 0] }} ]\n"
        );
        let s = glint::scene_file::parse_scene(
            &text,
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scene.toml")),
        )
        .unwrap();
        for direction in [
            Vec3::new(-1.0, 0.1, 0.05),
            Vec3::new(0.0, -1.0, 0.1),
            Vec3::new(0.1, 0.05, -1.0),
            Vec3::new(1.0, 0.2, 0.0),
        ] {
            let origin = Vec3::new(3.0, 0.0, 0.0) - direction.normalize() * 8.0;
            let ray = Ray::new(origin, direction.normalize());
            let hit = s.intersect(&ray, f32::INFINITY).expect("hits");
            let n = hit.surface().geometric_normal;
            assert!(
                n.dot(ray.direction) < 0.0,
                "{geometry}: normal {n:?} faces the outside ray {direction:?}"
            );
        }
    }
}

#[test]
fn instanced_glass_refracts_like_the_original() {
    // the same sky, camera, light and floor; the ball placed directly or through a group
    let setting = r#"
[render]
background = [0.2, 0.5, 0.9]
[camera]
position = [0, 0, 10]
look_at = [0, 0, 0]
[materials.glass]
kt = [1, 1, 1]
ior = 1.5
[materials.floor]
kd = { type = "checker", even = [1, 1, 1], odd = [0, 0, 0], size = 0.5 }
[[lights]]
type = "point"
position = [0, 5, 5]
intensity = 20
[[objects]]
type = "plane"
point = [0, -2, 0]
normal = [0, 1, 0]
material = "floor"
"#;
    let direct = scene(&format!(
        r#"{setting}
[[objects]]
type = "sphere"
center = [1, 0.5, 0]
radius = 2
material = "glass"
"#
    ));
    let instanced = scene(&format!(
        r#"{setting}
[[objects]]
type = "instance"
geometry = "pair"
transform = [ {{ translate = [1, 0.5, 0] }} ]
[geometry.unit]
type = "sphere"
center = [0, 0, 0]
radius = 1
[geometry.pair]
type = "group"
objects = [ {{ type = "instance", geometry = "unit", material = "glass", transform = [ {{ scale = 2 }} ] }} ]
"#
    ));
    let eye = Vec3::new(0.0, 0.0, 10.0);
    for target in [
        Vec3::new(1.0, 0.5, 0.0),
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(-0.5, -1.0, 0.5),
        Vec3::new(2.7, 0.5, 0.0),
    ] {
        assert_close(
            radiance_between(&instanced, eye, target),
            radiance_between(&direct, eye, target),
            1e-3,
        );
    }
}

#[test]
fn groups_nest_and_outer_material_overrides_win() {
    let s = scene(
        r#"
[render]
ambient = [1, 1, 1]
[camera]
position = [0, 0, 10]
look_at = [0, 0, 0]
[materials.red]
ka = [1, 0, 0]
[materials.blue]
ka = [0, 0, 1]
[geometry.dot]
type = "sphere"
center = [0, 0, 0]
radius = 0.5
material = "red"
[geometry.pair]
type = "group"
objects = [ { type = "instance", geometry = "dot", transform = [ { translate = [-1, 0, 0] } ] },
            { type = "sphere", center = [1, 0, 0], radius = 0.5 } ]
[geometry.quad_of_pairs]
type = "group"
objects = [ { type = "instance", geometry = "pair", transform = [ { translate = [0, 1, 0] } ] },
            { type = "instance", geometry = "pair", material = "blue", transform = [ { translate = [0, -1, 0] } ] } ]
[[objects]]
type = "instance"
geometry = "quad_of_pairs"
transform = [ { scale = 2 } ]
"#,
    );
    let eye = Vec3::new(0.0, 0.0, 10.0);
    // top-left: the dot keeps its red; top-right: the group's sphere has no material (default grey)
    assert_close(
        radiance_between(&s, eye, Vec3::new(-2.0, 2.0, 0.0)),
        Vec3::new(1.0, 0.0, 0.0),
        1e-5,
    );
    assert_close(
        radiance_between(&s, eye, Vec3::new(2.0, 2.0, 0.0)),
        Vec3::splat(0.8),
        1e-5,
    );
    // bottom row: the blue override wins over the dot's own red
    assert_close(
        radiance_between(&s, eye, Vec3::new(-2.0, -2.0, 0.0)),
        Vec3::new(0.0, 0.0, 1.0),
        1e-5,
    );
    assert_close(
        radiance_between(&s, eye, Vec3::new(2.0, -2.0, 0.0)),
        Vec3::new(0.0, 0.0, 1.0),
        1e-5,
    );
    // the gap between them is empty
    assert!(s
        .intersect(
            &Ray::new(eye, (Vec3::new(0.0, 2.0, 0.0) - eye).normalize()),
            f32::INFINITY
        )
        .is_none());
    let c = s.counts();
    assert_eq!((c.geometries, c.instances), (3, 4));
}

#[test]
fn cycles_and_unknown_geometry_are_errors() {
    let cycle = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[geometry.a]\ntype = \"group\"\nobjects = [ { type = \"instance\", geometry = \"b\" } ]\n[geometry.b]\ntype = \"group\"\nobjects = [ { type = \"instance\", geometry = \"a\" } ]\n[[objects]]\ntype = \"instance\"\ngeometry = \"a\"\n";
    let e = glint::scene_file::parse_scene(cycle, std::path::Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("instancing cycle: a → b → a"), "{e}");
    let selfref = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[geometry.a]\ntype = \"group\"\nobjects = [ { type = \"instance\", geometry = \"a\" } ]\n[[objects]]\ntype = \"instance\"\ngeometry = \"a\"\n";
    let e = glint::scene_file::parse_scene(selfref, std::path::Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("instancing cycle: a → a"), "{e}");
    let unknown = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[objects]]\ntype = \"instance\"\ngeometry = \"nope\"\n";
    let e = glint::scene_file::parse_scene(unknown, std::path::Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("objects[0].geometry") && e.contains("unknown geometry `nope`"),
        "{e}"
    );
    let singular = UNIT_SPHERE_INSTANCE.replace(
        "{ scale = [2, 1, 0.5] }",
        "{ matrix = [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] }",
    );
    let e = glint::scene_file::parse_scene(&singular, std::path::Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("objects[0].transform") && e.contains("singular"),
        "{e}"
    );
}

/// A grid mesh of `2·n²` triangles.
fn grid(n: u32) -> TriangleMesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Vec3::new(
                i as f32 / n as f32,
                j as f32 / n as f32,
                ((i * 7 + j * 3) % 5) as f32 * 0.01,
            ));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let v = j * (n + 1) + i;
            triangles.push([v, v + 1, v + n + 2]);
            triangles.push([v, v + n + 2, v + n + 1]);
        }
    }
    TriangleMesh {
        colors: None,
        tangents: None,
        positions,
        normals: None,
        uvs: None,
        triangles,
    }
}

#[test]
fn ten_thousand_instances_cost_one_mesh_plus_a_few_hundred_bytes_each() {
    let bytes = |instances: usize| {
        let mut b = SceneBuilder::default();
        let mesh = b.add_geometry(GeometryDraft::Mesh(grid(100), None));
        for k in 0..instances {
            let t = glint::instance::Transform::from_affine(glam::Affine3A::from_translation(
                Vec3::new((k % 100) as f32 * 1.5, (k / 100) as f32 * 1.5, 0.0),
            ))
            .unwrap();
            b.add_object(Object {
                kind: ObjectKind::Instance {
                    geometry: mesh,
                    transform: t,
                },
                material: None,
                velocity: Vec3::ZERO,
                emission: glint::color::Color::ZERO,
            });
        }
        let estimate = b.memory_estimate() as f64;
        let s = b.build().unwrap();
        let actual = s.geometry_bytes() + s.acceleration_bytes();
        // the estimate made before building (for the memory budget) is close to what is built
        let ratio = estimate / actual as f64;
        assert!(
            (0.8..1.5).contains(&ratio),
            "estimate {estimate} for {actual} bytes"
        );
        (actual, s)
    };
    let (one, _) = bytes(1);
    let (many, s) = bytes(10_000);
    let per_instance = (many - one) as f64 / 9_999.0;
    assert!(per_instance < 400.0, "{per_instance} bytes per instance");
    assert!(
        one > 20_000 * 12,
        "the mesh itself is counted once ({one} bytes)"
    );
    // and they are all there: a ray down onto instance 5,050 hits it
    let target = Vec3::new(50.0 * 1.5 + 0.5, 50.0 * 1.5 + 0.5, 0.0);
    let hit = s
        .intersect(&Ray::new(target + Vec3::Z * 5.0, -Vec3::Z), f32::INFINITY)
        .expect("hit");
    assert!((hit.t - 5.0).abs() < 0.05);
}
