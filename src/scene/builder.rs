//! The scene builder: collects settings, camera, materials, lights, objects and geometry, checks
//! that they make a renderable scene, estimates the memory it will take, and builds the
//! acceleration structures.
//!
//! Every importer (the TOML reader, later glTF and OBJ) goes through [`SceneBuilder::build`], so
//! every scene gets the same checks: ids in range, finite numbers, non-degenerate shapes, group
//! references that cannot form a cycle, a bounded nesting depth, and resolution, sample and
//! memory limits. A failed check is a [`SceneError::Build`] naming the element and the field.

use super::checks::{
    check_camera, check_color, check_light, check_material, check_mesh, check_shape, check_vector,
    error, Problem,
};
use super::graph::{Geometry, GeometryDraft, GeometryId, Mesh, Object, ObjectKind, ObjectSet};
use super::settings::RenderSettings;
use super::stats::{mesh_data_bytes, ACCEL_BYTES_PER_TRIANGLE, BVH_BYTES_PER_OBJECT};
use super::{HitMaterial, Scene, DEFAULT_MATERIAL, MAX_INSTANCE_DEPTH};
use crate::accel::{BuildOptions, MESH_BUILD_OPTIONS};
use crate::camera::{Camera, CameraDescription};
use crate::color::Color;
use crate::error::{SceneElement, SceneError};
use crate::geometry::{Disk, Quad, Shape, Sphere};
use crate::light::Light;
use crate::material::{Material, MaterialId, Texture};
use crate::math::Vec3;

/// Upper bounds that keep a scene from exhausting memory or time by accident.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest width or height in pixels.
    pub max_resolution: u32,
    /// Largest samples per pixel.
    pub max_spp: u32,
    /// Largest recursion depth.
    pub max_depth: u32,
    /// Largest shadow rays per light per shading point, and glossy samples.
    pub max_light_samples: u32,
    /// Bytes the film, the output image, geometry and acceleration structures may take
    /// ([`SceneBuilder::memory_estimate`] plus [`crate::render::memory_estimate`]); `None`: no limit.
    pub max_memory: Option<u64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_resolution: 32_768,
            max_spp: 1 << 20,
            max_depth: 64,
            max_light_samples: 4096,
            max_memory: None,
        }
    }
}

/// Collects objects, geometry, lights and materials, then checks them and builds the
/// acceleration structures.
#[derive(Debug)]
pub struct SceneBuilder {
    /// Settings.
    pub settings: RenderSettings,
    /// Camera (`None`: at (0, 0, 5) looking at the origin, 40° field of view).
    pub camera: Option<CameraDescription>,
    /// The limits [`SceneBuilder::build`] enforces.
    pub limits: Limits,
    /// Build options of the BVHs over objects (the top level and groups). They change the speed
    /// of a render, never its image or its identity.
    pub object_bvh: BuildOptions,
    /// Build options of each mesh's BVH (see [`SceneBuilder::object_bvh`]).
    pub mesh_bvh: BuildOptions,
    /// Non-fatal problems found while loading (e.g. degenerate mesh triangles skipped).
    pub warnings: Vec<String>,
    /// The environment light (`None`: rays leaving the scene see `settings.background` and
    /// nothing lights the scene from afar).
    pub environment: Option<crate::environment::Environment>,
    /// The animation frame this scene shows (`None`: a still). It enters the content identity,
    /// so parts and checkpoints of different frames never combine.
    pub frame: Option<u32>,
    /// The camera's keyframes around [`SceneBuilder::frame`] (see [`crate::animation`]).
    pub camera_motion: Option<crate::animation::CameraMotion>,
    /// Keyframed motions of top-level objects, by object index.
    object_motions: Vec<Option<Box<crate::animation::ObjectMotion>>>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    objects: Vec<Object>,
    geometries: Vec<GeometryDraft>,
    light_objects: Vec<Option<u32>>,
}

impl Default for SceneBuilder {
    fn default() -> Self {
        let grey = Material {
            name: "<default>".into(),
            kd: Texture::Constant(Color::splat(0.8)),
            ka: Texture::Constant(Color::splat(0.8)),
            ..Material::default()
        };
        SceneBuilder {
            settings: RenderSettings::default(),
            camera: None,
            limits: Limits::default(),
            object_bvh: BuildOptions::OBJECTS,
            mesh_bvh: MESH_BUILD_OPTIONS,
            warnings: Vec::new(),
            environment: None,
            frame: None,
            camera_motion: None,
            object_motions: Vec::new(),
            materials: vec![grey],
            lights: Vec::new(),
            objects: Vec::new(),
            geometries: Vec::new(),
            light_objects: Vec::new(),
        }
    }
}

impl SceneBuilder {
    /// Adds a material and returns its id.
    pub fn add_material(&mut self, material: Material) -> MaterialId {
        self.materials.push(material);
        MaterialId(self.materials.len() as u32 - 1)
    }

    /// Adds a top-level object and returns its index (the one a [`SceneElement::Object`] error
    /// names).
    pub fn add_object(&mut self, object: Object) -> usize {
        self.objects.push(object);
        self.objects.len() - 1
    }

    /// Gives top-level object `index` a keyframed motion (outside its own placement, evaluated
    /// at each ray's time); an index that names no object is refused by [`SceneBuilder::build`].
    pub fn set_object_motion(&mut self, index: usize, motion: crate::animation::ObjectMotion) {
        if self.object_motions.len() <= index {
            self.object_motions.resize(index + 1, None);
        }
        self.object_motions[index] = Some(Box::new(motion));
    }

    /// Adds a top-level shape with a material.
    pub fn add_shape(&mut self, shape: Shape, material: MaterialId) -> usize {
        self.add_object(Object::shape(shape, material))
    }

    /// Adds geometry for instances; a group may refer only to geometry added before it, which
    /// rules out instancing cycles.
    pub fn add_geometry(&mut self, geometry: GeometryDraft) -> GeometryId {
        self.geometries.push(geometry);
        GeometryId(self.geometries.len() as u32 - 1)
    }

    /// Adds a light; area lights also become visible emitting objects.
    pub fn add_light(&mut self, light: Light) {
        let emitter = match light {
            Light::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                ..
            } => Some((
                Shape::Quad(Quad {
                    corner,
                    edge1,
                    edge2,
                }),
                radiance,
            )),
            Light::Disk {
                center,
                normal,
                radius,
                radiance,
                ..
            } => Some((
                Shape::Disk(Disk {
                    center,
                    normal,
                    radius,
                }),
                radiance,
            )),
            Light::Sphere {
                center,
                radius,
                radiance,
                ..
            } => Some((Shape::Sphere(Sphere { center, radius }), radiance)),
            Light::Point { .. } | Light::Directional { .. } | Light::Spot(_) => None,
        };
        self.light_objects
            .push(emitter.as_ref().map(|_| self.objects.len() as u32));
        if let Some((shape, radiance)) = emitter {
            self.objects.push(Object {
                kind: ObjectKind::Shape(shape),
                material: Some(DEFAULT_MATERIAL),
                velocity: Vec3::ZERO,
                emission: radiance,
            });
        }
        self.lights.push(light);
    }

    /// The materials added so far (index 0: the default grey).
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The lights added so far.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The top-level objects added so far (area-light emitters included).
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The geometry added so far.
    pub fn geometries(&self) -> &[GeometryDraft] {
        &self.geometries
    }

    /// The memory the built scene will hold for geometry and acceleration structures, estimated
    /// before building them: objects and instances, each mesh's data once, and the BVHs (see
    /// [`ACCEL_BYTES_PER_TRIANGLE`]). With the film's estimate ([`crate::render::memory_estimate`])
    /// this lets a caller refuse a scene that would not fit before allocating it.
    pub fn memory_estimate(&self) -> u64 {
        let per_object = std::mem::size_of::<Object>() as u64 + BVH_BYTES_PER_OBJECT;
        let normal_mapped = self.materials.iter().any(|m| m.normal_map().is_some());
        let mut bytes = self.objects.len() as u64 * per_object;
        for geometry in &self.geometries {
            bytes += std::mem::size_of::<Geometry>() as u64;
            bytes += match geometry {
                GeometryDraft::Shape(..) => 0,
                GeometryDraft::Mesh(mesh, _) => {
                    let tangents = if normal_mapped && mesh.tangents.is_none() && mesh.uvs.is_some()
                    {
                        mesh.positions.len() as u64 * 16
                    } else {
                        0
                    };
                    mesh_data_bytes(mesh) as u64
                        + tangents
                        + mesh.triangles.len() as u64 * ACCEL_BYTES_PER_TRIANGLE
                }
                GeometryDraft::Group(objects) => objects.len() as u64 * per_object,
            };
        }
        // each decoded image once, however many materials share it
        let mut images: Vec<*const crate::texture::ImageTexture> = Vec::new();
        for material in &self.materials {
            for map in crate::shading::image_maps(material) {
                let p = std::sync::Arc::as_ptr(&map.image);
                if !images.contains(&p) {
                    images.push(p);
                    bytes += map.image.memory_bytes() as u64;
                }
            }
        }
        if let Some(environment) = &self.environment {
            bytes += environment.memory_bytes() as u64;
        }
        bytes
    }

    /// Runs every check of a renderable scene without building anything.
    pub fn check(&self) -> Result<(), SceneError> {
        self.check_settings()?;
        check_camera(&self.camera.clone().unwrap_or_default())
            .map_err(|(key, message)| error(SceneElement::Camera, key, message))?;
        for (i, material) in self.materials.iter().enumerate() {
            check_material(material, &self.limits)
                .map_err(|(key, message)| error(SceneElement::Material(i), key, message))?;
        }
        for (i, light) in self.lights.iter().enumerate() {
            check_light(light, &self.limits)
                .map_err(|(key, message)| error(SceneElement::Light(i), key, message))?;
        }
        // depth[g]: how many instance levels geometry g holds (0 for a shape or a mesh)
        let mut depth: Vec<usize> = Vec::with_capacity(self.geometries.len());
        for (g, draft) in self.geometries.iter().enumerate() {
            let element = SceneElement::Geometry(g);
            let at = |(key, message)| error(element, key, message);
            let d = match draft {
                GeometryDraft::Shape(shape, material) => {
                    check_shape(shape).map_err(at)?;
                    self.check_material_id(*material).map_err(at)?;
                    0
                }
                GeometryDraft::Mesh(mesh, material) => {
                    check_mesh(mesh).map_err(at)?;
                    self.check_material_id(*material).map_err(at)?;
                    0
                }
                GeometryDraft::Group(objects) => {
                    let mut deepest = 0;
                    for (index, object) in objects.iter().enumerate() {
                        let element = SceneElement::GroupObject { geometry: g, index };
                        let d = self
                            .check_object(object, g, &depth)
                            .map_err(|(key, message)| error(element, key, message))?;
                        deepest = deepest.max(d);
                    }
                    deepest
                }
            };
            if d > MAX_INSTANCE_DEPTH {
                return Err(error(
                    element,
                    "objects",
                    format!("instances are nested more than {MAX_INSTANCE_DEPTH} deep"),
                ));
            }
            depth.push(d);
        }
        for (i, object) in self.objects.iter().enumerate() {
            let d = self
                .check_object(object, self.geometries.len(), &depth)
                .map_err(|(key, message)| error(SceneElement::Object(i), key, message))?;
            if d > MAX_INSTANCE_DEPTH {
                return Err(error(
                    SceneElement::Object(i),
                    "geometry",
                    format!("instances are nested more than {MAX_INSTANCE_DEPTH} deep"),
                ));
            }
        }
        if let Some(budget) = self.limits.max_memory {
            let film = crate::render::memory_estimate(self.settings.width, self.settings.height);
            let needed = film.saturating_add(self.memory_estimate());
            if needed > budget {
                return Err(error(
                    SceneElement::Settings,
                    "memory",
                    format!(
                        "the render needs about {needed} bytes (film and output {film}), more \
                         than the limit of {budget}"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks everything ([`SceneBuilder::check`]), then builds the BVHs and the camera.
    pub fn build(self) -> Result<Scene, SceneError> {
        self.check()?;
        let start = std::time::Instant::now();
        let camera_description = self.camera.unwrap_or_default();
        let shutter = camera_description.shutter;
        // Meshes depend on nothing, so their BVHs are built side by side first (each build is also
        // parallel inside, but a mesh below its parallel threshold would leave cores idle); groups
        // need the geometry before them and follow in order. Every build is deterministic, so the
        // scene is the same whatever the thread count.
        let alpha_masked = self.materials.iter().any(|m| m.alpha_mask().is_some());
        let normal_mapped = self.materials.iter().any(|m| m.normal_map().is_some());
        let mesh_bvh = self.mesh_bvh;
        // a mesh built here, or a draft that waits for the sequential pass below
        enum Stage {
            Built(Geometry),
            Later(GeometryDraft),
        }
        let drafts: Vec<Stage> = {
            use rayon::prelude::*;
            self.geometries
                .into_par_iter()
                .with_max_len(1)
                .map(|draft| match draft {
                    GeometryDraft::Mesh(mut data, m) => {
                        if normal_mapped && data.tangents.is_none() {
                            // any material may reach any mesh through instance overrides
                            data.tangents = crate::geometry::mesh::generate_tangents(&data);
                        }
                        Stage::Built(Geometry::Mesh(
                            Box::new(Mesh::with_options(data, &mesh_bvh)),
                            m,
                        ))
                    }
                    other => Stage::Later(other),
                })
                .collect()
        };
        let mut geometries: Vec<Geometry> = Vec::with_capacity(drafts.len());
        for draft in drafts {
            let built = match draft {
                Stage::Built(mesh) => mesh,
                Stage::Later(GeometryDraft::Shape(s, m)) => Geometry::Shape(s, m),
                Stage::Later(GeometryDraft::Mesh(..)) => unreachable!("meshes were built above"),
                Stage::Later(GeometryDraft::Group(objects)) => Geometry::Group(ObjectSet::new(
                    objects,
                    &geometries,
                    shutter,
                    &self.object_bvh,
                )),
            };
            geometries.push(built);
        }
        let emitters =
            crate::emitters::Emitters::collect(&self.objects, &geometries, &self.materials)
                .map_err(|(index, key, message)| {
                    error(SceneElement::Object(index), key, message)
                })?;
        if self.object_motions.len() > self.objects.len() {
            return Err(error(
                SceneElement::Object(self.object_motions.len() - 1),
                "keyframes",
                "a motion was given to an object that does not exist".into(),
            ));
        }
        let top = ObjectSet::with_motions(
            self.objects,
            self.object_motions,
            &geometries,
            shutter,
            &self.object_bvh,
        );
        let camera_motion = self.camera_motion.map(std::sync::Arc::new);
        let camera = Camera::new(
            &camera_description,
            self.settings.width,
            self.settings.height,
        )
        .with_motion(camera_motion);
        Ok(Scene {
            settings: self.settings,
            camera_description,
            camera,
            hit_materials: self.materials.iter().map(HitMaterial::of).collect(),
            materials: self.materials,
            lights: self.lights,
            geometries,
            top,
            light_objects: self.light_objects,
            emitters,
            build_seconds: start.elapsed().as_secs_f64(),
            warnings: self.warnings,
            environment: self.environment,
            frame: self.frame,
            alpha_masked,
        })
    }

    fn check_settings(&self) -> Result<(), SceneError> {
        let s = &self.settings;
        let l = &self.limits;
        let fail = |key: &str, message: String| Err(error(SceneElement::Settings, key, message));
        for (key, value, max) in [
            ("width", s.width, l.max_resolution),
            ("height", s.height, l.max_resolution),
            ("spp", s.spp, l.max_spp),
            ("glossy_samples", s.glossy_samples, l.max_light_samples),
        ] {
            if value == 0 {
                return fail(key, "must be at least 1".into());
            }
            if value > max {
                return fail(key, format!("{value} exceeds the limit of {max}"));
            }
        }
        if s.max_depth > l.max_depth {
            return fail(
                "max_depth",
                format!("{} exceeds the limit of {}", s.max_depth, l.max_depth),
            );
        }
        check_color(s.background).or_else(|m| fail("background", m))?;
        check_color(s.ambient).or_else(|m| fail("ambient", m))?;
        if let Some(radius) = s.filter_radius {
            if !(radius.is_finite() && radius > 0.0 && radius <= 16.0) {
                return fail(
                    "filter_radius",
                    format!("must be in (0, 16] pixels, got {radius}"),
                );
            }
        }
        Ok(())
    }

    fn check_material_id(&self, material: Option<MaterialId>) -> Result<(), Problem> {
        match material {
            Some(MaterialId(id)) if id as usize >= self.materials.len() => Err((
                "material",
                format!(
                    "material id {id} does not exist (the scene has {} materials)",
                    self.materials.len()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Checks one object that may refer to geometry `[0, geometry_limit)`; returns its instance
    /// depth (1 for an instance of a mesh, 0 for a shape).
    fn check_object(
        &self,
        object: &Object,
        geometry_limit: usize,
        depth: &[usize],
    ) -> Result<usize, Problem> {
        self.check_material_id(object.material)?;
        check_vector(object.velocity).map_err(|m| ("velocity", m))?;
        check_color(object.emission).map_err(|m| ("emission", m))?;
        let geometry = match &object.kind {
            ObjectKind::Shape(shape) => return check_shape(shape).map(|()| 0),
            ObjectKind::Mesh(g) => *g,
            ObjectKind::Instance {
                geometry,
                transform,
            } => {
                if !transform.matrix().is_finite() {
                    return Err(("transform", "the transform is not finite".into()));
                }
                *geometry
            }
        };
        let g = geometry.0 as usize;
        if g >= geometry_limit {
            let message = if g < self.geometries.len() {
                format!(
                    "geometry id {g} is not added before this group (geometry {geometry_limit}): \
                     groups may only place earlier geometry, which rules out instancing cycles"
                )
            } else {
                format!(
                    "geometry id {g} does not exist (the scene has {} geometries)",
                    self.geometries.len()
                )
            };
            return Err(("geometry", message));
        }
        if matches!(object.kind, ObjectKind::Mesh(_))
            && !matches!(self.geometries[g], GeometryDraft::Mesh(..))
        {
            return Err((
                "geometry",
                format!("geometry {g} is not a mesh; place it with an instance"),
            ));
        }
        Ok(depth[g] + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Plane, Triangle, TriangleMesh};
    use crate::instance::Transform;

    fn sphere() -> Shape {
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        })
    }

    /// The element and key of a builder's error (panics if it builds).
    fn refusal(builder: SceneBuilder) -> (SceneElement, String, String) {
        match builder.build() {
            Err(SceneError::Build {
                element,
                key,
                message,
            }) => (element, key, message),
            Err(other) => panic!("expected a build error, got {other}"),
            Ok(_) => panic!("the scene was accepted"),
        }
    }

    fn instance(geometry: GeometryId) -> Object {
        Object {
            kind: ObjectKind::Instance {
                geometry,
                transform: Transform::translation(Vec3::X),
            },
            material: None,
            velocity: Vec3::ZERO,
            emission: Color::ZERO,
        }
    }

    #[test]
    fn a_good_scene_builds() {
        let mut b = SceneBuilder::default();
        let m = b.add_material(Material::default());
        b.add_shape(sphere(), m);
        let g = b.add_geometry(GeometryDraft::Shape(sphere(), Some(m)));
        b.add_object(instance(g));
        let scene = b.build().unwrap();
        assert_eq!(scene.objects().len(), 2);
    }

    #[test]
    fn a_bad_material_id_is_an_error_not_a_panic() {
        let mut b = SceneBuilder::default();
        b.add_shape(sphere(), MaterialId(7));
        let (element, key, message) = refusal(b);
        assert_eq!(element, SceneElement::Object(0));
        assert_eq!(key, "material");
        assert!(
            message.contains("material id 7 does not exist"),
            "{message}"
        );
        let mut b = SceneBuilder::default();
        b.add_geometry(GeometryDraft::Shape(sphere(), Some(MaterialId(2))));
        assert_eq!(refusal(b).0, SceneElement::Geometry(0));
    }

    #[test]
    fn a_missing_geometry_and_a_forward_reference_are_refused() {
        let mut b = SceneBuilder::default();
        b.add_object(instance(GeometryId(3)));
        let (element, key, message) = refusal(b);
        assert_eq!(
            (element, key.as_str()),
            (SceneElement::Object(0), "geometry")
        );
        assert!(message.contains("does not exist"), "{message}");
        // a group may only place geometry added before it: no cycle can be built
        let mut b = SceneBuilder::default();
        b.add_geometry(GeometryDraft::Group(vec![instance(GeometryId(0))]));
        let (element, _, message) = refusal(b);
        assert_eq!(
            element,
            SceneElement::GroupObject {
                geometry: 0,
                index: 0
            }
        );
        assert!(message.contains("cycles"), "{message}");
        // a mesh object must name a mesh
        let mut b = SceneBuilder::default();
        let g = b.add_geometry(GeometryDraft::Shape(sphere(), None));
        b.add_object(Object {
            kind: ObjectKind::Mesh(g),
            ..instance(g)
        });
        assert!(refusal(b).2.contains("not a mesh"));
    }

    #[test]
    fn nesting_deeper_than_the_limit_is_refused_and_at_the_limit_accepted() {
        let nested = |levels: usize| {
            let mut b = SceneBuilder::default();
            let mut g = b.add_geometry(GeometryDraft::Shape(sphere(), None));
            for _ in 1..levels {
                g = b.add_geometry(GeometryDraft::Group(vec![instance(g)]));
            }
            b.add_object(instance(g));
            b
        };
        assert!(nested(MAX_INSTANCE_DEPTH).build().is_ok());
        let (element, _, message) = refusal(nested(MAX_INSTANCE_DEPTH + 1));
        assert_eq!(element, SceneElement::Object(0));
        assert!(message.contains("nested more than 32"), "{message}");
    }

    #[test]
    fn non_finite_and_degenerate_numbers_are_refused() {
        let mut b = SceneBuilder::default();
        b.add_shape(
            Shape::Sphere(Sphere {
                center: Vec3::new(f32::NAN, 0.0, 0.0),
                radius: 1.0,
            }),
            DEFAULT_MATERIAL,
        );
        assert_eq!(refusal(b).1, "center");
        let mut b = SceneBuilder::default();
        b.add_shape(
            Shape::Sphere(Sphere {
                center: Vec3::ZERO,
                radius: -1.0,
            }),
            DEFAULT_MATERIAL,
        );
        assert_eq!(refusal(b).1, "radius");
        let mut b = SceneBuilder::default();
        b.add_shape(
            Shape::Plane(Plane {
                point: Vec3::ZERO,
                normal: Vec3::new(0.0, 2.0, 0.0),
            }),
            DEFAULT_MATERIAL,
        );
        assert!(refusal(b).2.contains("unit direction"));
        let mut b = SceneBuilder::default();
        b.add_shape(
            Shape::Triangle(Triangle {
                vertices: [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            }),
            DEFAULT_MATERIAL,
        );
        assert!(refusal(b).2.contains("degenerate"));
        let mut b = SceneBuilder::default();
        b.add_light(Light::Point {
            position: Vec3::ZERO,
            intensity: Vec3::new(1.0, -1.0, 1.0),
        });
        assert_eq!(refusal(b).0, SceneElement::Light(0));
        let mut b = SceneBuilder::default();
        b.add_material(Material {
            ior: f32::INFINITY,
            ..Material::default()
        });
        assert_eq!(refusal(b).0, SceneElement::Material(1));
        let b = SceneBuilder {
            camera: Some(CameraDescription {
                fov_degrees: 180.0,
                ..CameraDescription::default()
            }),
            ..SceneBuilder::default()
        };
        assert_eq!(refusal(b).1, "fov");
        let b = SceneBuilder {
            camera: Some(CameraDescription {
                look_at: CameraDescription::default().position,
                ..CameraDescription::default()
            }),
            ..SceneBuilder::default()
        };
        assert_eq!(refusal(b).1, "look_at");
        let mut b = SceneBuilder::default();
        b.add_object(Object {
            velocity: Vec3::splat(f32::INFINITY),
            ..Object::shape(sphere(), DEFAULT_MATERIAL)
        });
        assert_eq!(refusal(b).1, "velocity");
    }

    #[test]
    fn mesh_indices_and_array_lengths_are_checked_before_the_bvh_indexes_them() {
        let mesh = |triangles: Vec<[u32; 3]>, normals: usize| TriangleMesh {
            colors: None,
            tangents: None,
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: (normals > 0).then(|| vec![Vec3::Z; normals]),
            uvs: None,
            triangles,
        };
        let mut b = SceneBuilder::default();
        b.add_geometry(GeometryDraft::Mesh(mesh(vec![[0, 1, 3]], 0), None));
        let (element, key, message) = refusal(b);
        assert_eq!(
            (element, key.as_str()),
            (SceneElement::Geometry(0), "triangles")
        );
        assert!(message.contains("vertex 3"), "{message}");
        let mut b = SceneBuilder::default();
        b.add_geometry(GeometryDraft::Mesh(mesh(vec![[0, 1, 2]], 2), None));
        assert_eq!(refusal(b).1, "normals");
        let mut b = SceneBuilder::default();
        b.add_geometry(GeometryDraft::Mesh(mesh(vec![[0, 1, 2]], 3), None));
        assert!(b.build().is_ok());
    }

    #[test]
    fn resolution_sample_and_memory_limits_are_enforced() {
        let mut b = SceneBuilder::default();
        b.settings.width = 0;
        assert_eq!(
            refusal(b),
            (
                SceneElement::Settings,
                "width".into(),
                "must be at least 1".into()
            )
        );
        let mut b = SceneBuilder::default();
        b.settings.spp = b.limits.max_spp + 1;
        assert!(refusal(b).2.contains("exceeds the limit"));
        let mut b = SceneBuilder::default();
        b.limits.max_depth = 3;
        b.settings.max_depth = 4;
        assert_eq!(refusal(b).1, "max_depth");
        let mut b = SceneBuilder::default();
        b.add_light(Light::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            radiance: Vec3::ONE,
            samples: 0,
        });
        assert_eq!(refusal(b).1, "samples");
        // a 640x480 film alone takes more than a megabyte
        let mut b = SceneBuilder::default();
        b.limits.max_memory = Some(1 << 20);
        assert_eq!(refusal(b).1, "memory");
        let mut b = SceneBuilder::default();
        b.limits.max_memory = Some(1 << 30);
        assert!(b.build().is_ok());
    }
}
