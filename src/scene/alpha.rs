//! Alpha cut-outs in traversal: closest hits and shadow rays pass through the parts of
//! alpha-masked surfaces that are cut away ([`crate::material::AlphaMask`]).
//!
//! The BVH kernels know nothing of materials, so the test happens after them: when the closest
//! hit is cut away, the ray continues from just past it, leaving from the hit point moved out of
//! its rounding-error box along the geometric normal on the far side
//! ([`crate::math::offset_ray_origin`], the same robust spawn as every secondary ray), with the
//! distance left shortened by the distance travelled. The kernels have no `t_min`, so reusing the
//! same ray from `t_hit` would need one; the error-box offset is free of self-intersection
//! without it. A shadow ray first asks the plain any-hit query; only when that finds a blocker
//! in a scene with cut-outs does it walk the closest hits. Scenes without alpha-masked
//! materials never reach this module.

use super::hit::Hit;
use super::Scene;
use crate::geometry::Shape;
use crate::math::{offset_ray_origin, Ray};

/// Most cut-away layers a ray passes through before the next surface counts as opaque (a
/// bound on the loop for pathological stacks; real foliage has tens).
pub const MAX_CUT_OUT_LAYERS: usize = 256;

impl Scene {
    /// What [`Scene::intersect`] returns in a scene with cut-outs, given the closest hit `hit`
    /// of any surface.
    pub(super) fn past_cut_outs<'a>(
        &'a self,
        ray: &Ray,
        t_max: f32,
        mut hit: Option<Hit<'a>>,
    ) -> Option<Hit<'a>> {
        let mut current = *ray;
        let mut travelled = 0.0f32;
        for _ in 0..MAX_CUT_OUT_LAYERS {
            let mut h = hit?;
            let Some(mask) = self.material(h.material).alpha_mask() else {
                h.t += travelled;
                return Some(h);
            };
            let surface = h.surface_with(true);
            if mask.covers(surface.uv, h.vertex_color()) {
                h.t += travelled;
                return Some(h);
            }
            let (next, step) = continue_past(&current, &surface);
            travelled += step;
            current = next;
            hit = self.intersect_surfaces(&current, t_max - travelled);
        }
        hit
    }

    /// [`Scene::past_cut_outs`] for [`Scene::intersect_with_object`]: the same walk, keeping the
    /// top-level object index of the hit that is finally returned.
    pub(super) fn past_cut_outs_indexed<'a>(
        &'a self,
        ray: &Ray,
        t_max: f32,
        mut hit: Option<(u32, Hit<'a>)>,
    ) -> Option<(u32, Hit<'a>)> {
        let mut current = *ray;
        let mut travelled = 0.0f32;
        for _ in 0..MAX_CUT_OUT_LAYERS {
            let (object, mut h) = hit?;
            let Some(mask) = self.material(h.material).alpha_mask() else {
                h.t += travelled;
                return Some((object, h));
            };
            let surface = h.surface_with(true);
            if mask.covers(surface.uv, h.vertex_color()) {
                h.t += travelled;
                return Some((object, h));
            }
            let (next, step) = continue_past(&current, &surface);
            travelled += step;
            current = next;
            hit = self.intersect_surfaces_indexed(&current, t_max - travelled);
        }
        hit
    }

    /// Whether a shadow ray is blocked in a scene with cut-outs, once the any-hit query has found
    /// a blocker; hits on `skip` (the light aimed at) do not block.
    pub(super) fn occluded_past_cut_outs(
        &self,
        ray: &Ray,
        t_max: f32,
        skip: Option<&Shape>,
    ) -> bool {
        let mut current = *ray;
        let mut travelled = 0.0f32;
        for _ in 0..MAX_CUT_OUT_LAYERS {
            let Some(h) = self.intersect_surfaces(&current, t_max - travelled) else {
                return false;
            };
            let on_skipped = skip.is_some_and(|s| h.is_on_shape(s));
            let cut_away = !on_skipped
                && match self.material(h.material).alpha_mask() {
                    Some(mask) => {
                        let surface = h.surface_with(true);
                        !mask.covers(surface.uv, h.vertex_color())
                    }
                    None => false,
                };
            if !(on_skipped || cut_away) {
                return true;
            }
            let (next, step) = continue_past(&current, &h.surface_with(true));
            travelled += step;
            current = next;
        }
        true
    }
}

/// The ray continued past a surface it hit, and the ray parameter gained (measured along the
/// direction, which the offset barely moves off the line).
#[inline]
fn continue_past(ray: &Ray, surface: &crate::geometry::SurfaceHit) -> (Ray, f32) {
    let origin = offset_ray_origin(
        surface.point,
        surface.geometric_normal,
        surface.error,
        ray.direction,
    );
    let step = (origin - ray.origin).dot(ray.direction) / ray.direction.length_squared();
    (Ray { origin, ..*ray }, step)
}
