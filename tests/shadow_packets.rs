//! Shadow-ray packets answer exactly as single shadow rays do: `Scene::occluded_packet` against
//! `Scene::occluded` / `Scene::occluded_towards_light`, ray by ray, on the example scenes (quads,
//! spheres, boxes, planes, triangles, meshes, groups, instances, motion blur, keyed motion, area lights and
//! emitters) and on a scene with alpha cut-outs, moving cut-outs and instanced groups, from real shading points
//! towards real light samples and in random directions, with packets of every size.

mod common;

use common::images::checker_alpha;
use common::scenes::load_in;
use glint::math::{Ray, Vec2, Vec3};
use glint::scene::{Scene, ShadowPacket};

/// SplitMix64, for reproducible rays.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0;
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// Compares packets with single rays from `points` shading points of `scene`; returns how many
/// rays were blocked and how many not (both must occur for the comparison to mean something).
fn check(scene: &Scene, name: &str, points: usize, seed: u64) -> (usize, usize) {
    let mut rng = Rng(seed);
    let camera = scene.camera().position();
    let (mut blocked_rays, mut free_rays) = (0, 0);
    let mut shading_points = 0;
    let mut attempts = 0;
    while shading_points < points && attempts < 50 * points {
        attempts += 1;
        let time = rng.f32();
        let look = Ray::with_time(camera, rng.unit(), time);
        let Some(hit) = scene.intersect(&look, f32::INFINITY) else {
            continue;
        };
        shading_points += 1;
        let surface = hit.surface_with(true);
        let ng = if surface.geometric_normal.dot(look.direction) < 0.0 {
            surface.geometric_normal
        } else {
            -surface.geometric_normal
        };
        let size = 1 + (rng.next_u64() % 8) as usize;
        let light_count = scene.lights().len();
        let light = match rng.next_u64() as usize % (light_count + 1) {
            k if k == light_count => None,
            k => Some(k),
        };
        let mut packet = ShadowPacket::new();
        for _ in 0..size {
            let (wi, limit) = match light {
                Some(k) if rng.f32() < 0.75 => {
                    let u = Vec2::new(rng.f32(), rng.f32());
                    match scene.lights()[k].sample(surface.point, u) {
                        Some(s) => (s.wi, s.distance * (1.0 - 1e-4)),
                        None => (rng.unit(), f32::INFINITY),
                    }
                }
                _ => {
                    let limit = if rng.f32() < 0.3 {
                        f32::INFINITY
                    } else {
                        rng.f32() * 4.0
                    };
                    (rng.unit(), limit)
                }
            };
            let wi = if wi.dot(ng) < 0.0 { -wi } else { wi };
            let origin = glint::math::offset_ray_origin(surface.point, ng, surface.error, wi);
            packet.push(Ray::with_time(origin, wi, time), limit);
        }
        let bits = scene.occluded_packet(&packet, light);
        assert_eq!(bits >> packet.len(), 0, "{name}: lanes beyond the packet");
        for lane in 0..packet.len() {
            let (ray, limit) = packet.ray(lane);
            let single = match light {
                None => scene.occluded(ray, limit),
                Some(k) => scene.occluded_towards_light(ray, limit, k),
            };
            assert_eq!(
                bits & (1 << lane) != 0,
                single,
                "{name}: lane {lane} of {}, light {light:?}, {ray:?} to {limit}",
                packet.len()
            );
            if single {
                blocked_rays += 1;
            } else {
                free_rays += 1;
            }
        }
    }
    assert!(shading_points > 0, "{name}: the camera sees nothing");
    (blocked_rays, free_rays)
}

fn example(name: &str) -> Option<Scene> {
    match glint::load_scene(&common::scenes::example(name)) {
        Ok(scene) => Some(scene),
        // bunny.toml needs scripts/fetch-assets.sh; the others always load
        Err(e) if name == "bunny.toml" => {
            eprintln!("skipping {name}: {e}");
            None
        }
        Err(e) => panic!("{name}: {e}"),
    }
}

#[test]
fn packets_answer_like_single_rays_on_the_examples() {
    for name in [
        "cornell.toml",
        "whitted.toml",
        "soft-shadows.toml",
        "motion-blur.toml",
        "instancing.toml",
        "textured.toml",
        "environment.toml",
        "emissive.toml",
        "shadows.toml",
        "glossy.toml",
        "animation.toml",
        "bunny.toml",
    ] {
        let Some(scene) = example(name) else { continue };
        let (blocked, free) = check(&scene, name, 400, name.len() as u64);
        assert!(free > 0, "{name}: no ray got through");
        if name != "environment.toml" {
            assert!(blocked > 0, "{name}: no ray was blocked");
        }
    }
}

/// Cut-out quads (one moving), a cut-out instanced mesh, a group instance, a moving sphere, a box
/// and two lights above a floor: alpha masks, velocities, groups and instances in one scene.
const MIXED_SCENE: &str = r#"
[render]
ambient = [0, 0, 0]
background = [0, 0, 0]
[camera]
position = [0, 4, 5]
look_at = [0, 0, 0]
up = [0, 1, 0]
fov = 70
[materials.floor]
kd = [1, 1, 1]
[materials.leaf]
kd = [0.5, 0.5, 0.5]
alpha_mask = { type = "image", file = "checker.png", filter = "nearest", cutoff = 0.5 }
[[lights]]
type = "rect"
corner = [-1, 3, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0, 2]
radiance = [5, 5, 5]
samples = 8
[[lights]]
type = "point"
position = [2, 3, 1]
intensity = 4
[[objects]]
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[objects]]
type = "quad"
corner = [-1.5, 1, -1.5]
edge1 = [3, 0, 0]
edge2 = [0, 0, 3]
material = "leaf"
[[objects]]
type = "quad"
corner = [-1, 2, -1]
edge1 = [2, 0, 0]
edge2 = [0, 0.3, 2]
velocity = [0.5, 0, 0]
material = "leaf"
[[objects]]
type = "sphere"
center = [-1, 0.5, 1]
radius = 0.4
velocity = [0, 0.3, 0]
[[objects]]
type = "instance"
geometry = "crate"
material = "leaf"
transform = [ { scale = 0.3 }, { translate = [0.8, 0.3, -0.9] } ]
[[objects]]
type = "instance"
geometry = "pair"
transform = [ { rotate = { axis = [0, 1, 0], degrees = 30 } }, { translate = [0, 0.2, 1.2] } ]
[[objects]]
type = "box"
min = [-0.3, 0, -0.3]
max = [0.3, 0.6, 0.3]
[geometry.crate]
type = "mesh"
file = "MESHDIR/crate.obj"
[geometry.pair]
type = "group"
objects = [
  { type = "sphere", center = [0.3, 0, 0], radius = 0.2 },
  { type = "triangle", vertices = [[-0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]] },
]
"#;

#[test]
fn packets_answer_like_single_rays_through_cut_outs_and_motion() {
    let dir = tempfile::tempdir().unwrap();
    checker_alpha(dir.path());
    let meshes = common::scenes::example("meshes");
    let text = MIXED_SCENE.replace("MESHDIR", meshes.to_str().unwrap());
    let scene = load_in(dir.path(), &text);
    let (blocked, free) = check(&scene, "mixed", 3000, 7);
    assert!(
        blocked > 100 && free > 100,
        "{blocked} blocked, {free} free"
    );
}
