//! The render-ready world: settings, camera, materials, lights, and objects behind a two-level BVH.
//!
//! Objects are analytic shapes, meshes, or instances of named geometry (a shape, a mesh or a group
//! of objects, which may itself hold instances). The module is split by concern: [`settings`]
//! (the `[render]` table), [`graph`] (objects, geometry and the traversals), [`hit`] (hit records
//! and transform composition), [`builder`] (the checks, with `checks`, and the memory estimate), [`stats`]
//! (counts and byte counts) and [`identity`] (the canonical content hash that checkpoints and
//! farm parts carry).
//!
//! Built by [`crate::scene_file`] from a description, or directly through [`SceneBuilder`], whose
//! [`SceneBuilder::build`] checks everything a renderable scene needs. A [`Scene`]'s fields are
//! private: it can only be made by the builder, and changed only by [`Scene::set_resolution`].

mod alpha;
pub mod builder;
mod checks;
mod first_hits;
pub mod graph;
pub mod hit;
pub mod identity;
pub mod occlusion;
pub mod settings;
pub mod stats;

pub use builder::{Limits, SceneBuilder};
pub use graph::{Geometry, GeometryDraft, GeometryId, Mesh, Object, ObjectKind, ObjectSet};
pub use hit::Hit;
pub use identity::{ContentHash, IDENTITY_VERSION};
pub use occlusion::ShadowPacket;
pub use settings::{FresnelMode, RenderSettings};
pub use stats::{SceneCounts, ACCEL_BYTES_PER_TRIANGLE};

use crate::camera::{Camera, CameraDescription};
use crate::light::Light;
use crate::material::{Material, MaterialId};
use crate::math::Ray;

/// The default material for objects that name none: index 0 of every scene's material list.
pub const DEFAULT_MATERIAL: MaterialId = MaterialId(0);

/// The deepest nesting of instances in groups.
pub const MAX_INSTANCE_DEPTH: usize = 32;

/// A scene ready to render, made by [`SceneBuilder::build`].
#[derive(Debug)]
pub struct Scene {
    settings: RenderSettings,
    /// Kept for summaries and re-building the camera at another size.
    camera_description: CameraDescription,
    /// The camera for `settings.width × settings.height`.
    camera: Camera,
    /// Indexed by [`MaterialId`]; index 0 is the default grey.
    materials: Vec<Material>,
    /// Per material, what every hit on it needs from it, made once.
    hit_materials: Vec<HitMaterial>,
    lights: Vec<Light>,
    geometries: Vec<Geometry>,
    top: ObjectSet,
    /// For each light, the index of its emitting object among the top-level objects.
    light_objects: Vec<Option<u32>>,
    /// Every surface whose material emits, for shadow rays ([`crate::emitters`]).
    emitters: crate::emitters::Emitters,
    build_seconds: f64,
    warnings: Vec<String>,
    environment: Option<crate::environment::Environment>,
    frame: Option<u32>,
    /// Whether a material has an alpha cut-out: only then do hits take the loop of
    /// [`alpha`] past cut-away surfaces, and shadow rays the closest-hit loop instead of the
    /// plain any-hit query.
    alpha_masked: bool,
}

impl Scene {
    /// The environment light, if any.
    #[inline]
    pub fn environment(&self) -> Option<&crate::environment::Environment> {
        self.environment.as_ref()
    }

    /// The animation frame this scene shows (`None`: a still).
    pub fn frame(&self) -> Option<u32> {
        self.frame
    }

    /// The keyframed motion of top-level object `index`, if any.
    pub fn object_motion(&self, index: usize) -> Option<&crate::animation::ObjectMotion> {
        self.top.motion(index)
    }

    /// True when the render path runs its AVX2 copies ([`mod@crate::accel::kernels`]): the kernel
    /// choice made when the scene's top-level BVH was built.
    #[inline]
    pub fn uses_avx2(&self) -> bool {
        self.top.bvh.uses_avx2()
    }

    /// Image and sampling settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The camera description (as given to the builder).
    pub fn camera_description(&self) -> &CameraDescription {
        &self.camera_description
    }

    /// The camera for the current resolution.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Materials, indexed by [`MaterialId`]; index 0 is the default grey.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Lights, in the order added.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The emissive surfaces, grouped by material.
    pub fn emitters(&self) -> &crate::emitters::Emitters {
        &self.emitters
    }

    /// Non-fatal problems found while loading.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The top-level objects.
    pub fn objects(&self) -> &[Object] {
        &self.top.objects
    }

    /// The geometries that instances place.
    pub fn geometries(&self) -> &[Geometry] {
        &self.geometries
    }

    /// Changes the image size (keeps the field of view vertical).
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        self.settings.width = width;
        self.settings.height = height;
        let motion = self.camera.motion().cloned().map(std::sync::Arc::new);
        self.camera = Camera::new(&self.camera_description, width, height).with_motion(motion);
    }

    /// The closest hit along `ray` in `(0, t_max)`, passing through alpha cut-outs.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit<'_>> {
        // tested first, so that the common path builds its hit where the caller keeps it
        // instead of in a temporary that is then copied (read back straddling its stores)
        if self.alpha_masked {
            let hit = self.intersect_surfaces(ray, t_max);
            return self.past_cut_outs(ray, t_max, hit);
        }
        self.intersect_surfaces(ray, t_max)
    }

    /// The closest hit of any surface, alpha cut-outs included.
    #[inline]
    fn intersect_surfaces(&self, ray: &Ray, t_max: f32) -> Option<Hit<'_>> {
        let mut closest = hit::Closest::new();
        self.top
            .intersect(&self.geometries, ray, t_max, None, &mut closest);
        closest.to_hit(self, ray)
    }

    /// [`Scene::intersect_surfaces`], with the index of the top-level object hit.
    #[inline]
    fn intersect_surfaces_indexed(&self, ray: &Ray, t_max: f32) -> Option<(u32, Hit<'_>)> {
        let mut closest = hit::Closest::new();
        self.top
            .intersect(&self.geometries, ray, t_max, None, &mut closest);
        let index = closest.top_index()?;
        Some((index, closest.to_hit(self, ray)?))
    }

    /// [`Scene::intersect`], also giving the index of the top-level object hit (in
    /// [`Scene::objects`] order): the stable object id of the AOVs ([`crate::aov`]). Passes
    /// through alpha cut-outs as [`Scene::intersect`] does.
    pub fn intersect_with_object(&self, ray: &Ray, t_max: f32) -> Option<(u32, Hit<'_>)> {
        let hit = self.intersect_surfaces_indexed(ray, t_max);
        if self.alpha_masked {
            self.past_cut_outs_indexed(ray, t_max, hit)
        } else {
            hit
        }
    }

    /// True when anything blocks `ray` within `(0, t_max)`: the any-hit query for shadow rays
    /// (cut-away parts of alpha-masked surfaces do not block).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let blocked = self.top.occluded(&self.geometries, ray, t_max, u32::MAX);
        if blocked && self.alpha_masked {
            self.occluded_past_cut_outs(ray, t_max, None)
        } else {
            blocked
        }
    }

    /// Like [`Scene::occluded`], for a shadow ray towards light `light`: the light's own emitting
    /// surface does not count as a blocker (the ray ends on it, and rounding must not make it
    /// shadow itself).
    #[inline]
    pub fn occluded_towards_light(&self, ray: &Ray, t_max: f32, light: usize) -> bool {
        let skip = self.light_object(light);
        let blocked = self.top.occluded(&self.geometries, ray, t_max, skip);
        if blocked && self.alpha_masked {
            let shape = match self.top.objects.get(skip as usize).map(|o| &o.kind) {
                Some(ObjectKind::Shape(shape)) => Some(shape),
                _ => None,
            };
            self.occluded_past_cut_outs(ray, t_max, shape)
        } else {
            blocked
        }
    }

    /// The top-level object index of light `light`'s emitting surface (`u32::MAX`: none).
    #[inline]
    fn light_object(&self, light: usize) -> u32 {
        self.light_objects
            .get(light)
            .copied()
            .flatten()
            .unwrap_or(u32::MAX)
    }

    /// The index of the top-level object ([`Scene::objects`]) hit first along `ray` within
    /// `t_max`, and the hit's `t`, ignoring the emitting surface of light `skip_light` (as
    /// [`Scene::occluded_towards_light`] does). Tests each object alone: for diagnostics only.
    pub fn closest_object(
        &self,
        ray: &Ray,
        t_max: f32,
        skip_light: Option<usize>,
    ) -> Option<(usize, f32)> {
        let skip = skip_light
            .and_then(|light| self.light_objects.get(light).copied().flatten())
            .unwrap_or(u32::MAX);
        self.top.closest_object(&self.geometries, ray, t_max, skip)
    }

    /// The material of an id.
    #[inline]
    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id.0 as usize]
    }

    /// What a hit on the material of an id needs from it.
    #[inline]
    pub(crate) fn hit_material(&self, id: MaterialId) -> &HitMaterial {
        &self.hit_materials[id.0 as usize]
    }
}

/// What every hit on one material needs from it, made once per scene: whether its surfaces must
/// compute texture coordinates, and its coefficients when they are the same everywhere.
#[derive(Clone, Copy, Debug)]
pub(crate) struct HitMaterial {
    /// [`Material::uses_uv`].
    pub(crate) uses_uv: bool,
    /// [`Material::constant_shading`].
    pub(crate) constant: Option<crate::shading::Shading>,
}

impl HitMaterial {
    /// The record of `material`.
    pub(crate) fn of(material: &Material) -> HitMaterial {
        HitMaterial {
            uses_uv: material.uses_uv(),
            constant: material.constant_shading(),
        }
    }
}
