//! The AOVs' first-hit tracer: camera ray → closest hit → along perfect mirrors and clear glass to
//! the first non-specular surface.
//!
//! It runs only when AOVs are requested, beside the integrator (whose shading it does not touch),
//! and uses the scene's public hit API. A surface counts as *specular* when it has `gloss = 0`,
//! emits nothing, and its mirror and transmission weights outweigh its diffuse colour there
//! (`luminance(km + kt) > luminance(kd)`: a mirror with a trace of `kd` is still a mirror): the
//! chain then continues along the refracted ray for `kt` (the reflected one under total internal
//! reflection) and the reflected ray for `km`, up to the scene's `max_depth`, as OIDN and other
//! denoisers expect their albedo and normal inputs. Its rays are not counted in the render's
//! [`crate::integrator::RayCounters`].

use crate::aov::AovSample;
use crate::color::{luminance, Color};
use crate::math::{offset_ray_origin, Ray};
use crate::optics::{reflect, refract};
use crate::scene::Scene;

/// Traces the AOVs' paths through one scene.
pub struct AovTracer<'a> {
    scene: &'a Scene,
}

impl<'a> AovTracer<'a> {
    /// A tracer over `scene`.
    pub fn new(scene: &'a Scene) -> Self {
        AovTracer { scene }
    }

    /// Albedo, normal and first hit along a camera ray (unit direction).
    pub fn trace(&self, camera_ray: &Ray) -> AovSample {
        let scene = self.scene;
        let mut ray = *camera_ray;
        let mut out = AovSample::default();
        for depth in 0..=scene.settings().max_depth {
            let Some(hit) = scene.intersect(&ray, f32::INFINITY) else {
                return out;
            };
            let material = scene.material(hit.material);
            let surface = hit.surface_with(true);
            if depth == 0 {
                out.first_hit = Some((hit.t, surface.point));
            }
            let d = ray.direction;
            let entering = d.dot(surface.geometric_normal) < 0.0;
            let (n, ng) = if entering {
                (surface.shading_normal, surface.geometric_normal)
            } else {
                (-surface.shading_normal, -surface.geometric_normal)
            };
            let kd = material.kd.evaluate(surface.uv);
            let specular = hit.emission == Color::ZERO
                && material.gloss == 0.0
                && luminance(material.km + material.kt) > luminance(kd);
            if !specular || depth == scene.settings().max_depth {
                out.albedo = if hit.emission != Color::ZERO {
                    hit.emission.min(Color::ONE)
                } else {
                    kd
                };
                out.normal = n;
                return out;
            }
            let (direction, side) = if material.kt != Color::ZERO {
                let (eta_i, eta_t) = if entering {
                    (1.0, material.ior)
                } else {
                    (material.ior, 1.0)
                };
                match refract(d, n, eta_i, eta_t) {
                    Some(t) => (t, -ng),
                    None => (reflect(d, n), ng),
                }
            } else {
                (reflect(d, n), ng)
            };
            let origin = offset_ray_origin(surface.point, side, surface.error, direction);
            ray = Ray::with_time(origin, direction, ray.time);
        }
        out
    }

    /// The top-level object and the material seen along `ray` (`None`: the background).
    pub fn ids(&self, ray: &Ray) -> Option<(u32, u32)> {
        self.scene
            .intersect_with_object(ray, f32::INFINITY)
            .map(|(object, hit)| (object, hit.material.0))
    }
}
