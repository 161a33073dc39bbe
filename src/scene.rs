//! The render-ready world: settings, camera, materials, lights and objects behind a BVH.
//!
//! Built by [`crate::scene_file`] from a description, or directly through [`SceneBuilder`].

use crate::accel::{Aabb, Bvh};
use crate::camera::{Camera, CameraDescription};
use crate::color::Color;
use crate::filter::FilterKind;
use crate::geometry::{Quad, Shape, ShapeHit, SurfaceHit};
use crate::light::Light;
use crate::material::{Material, MaterialId};
use crate::math::{Ray, Vec3};
use crate::sampler::SamplerKind;

/// Image and sampling settings (the scene file's `[render]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Recursion limit for reflection and refraction rays (camera rays are depth 0).
    pub max_depth: u32,
    /// Radiance of rays that leave the scene.
    pub background: Color,
    /// Ambient light, scaled by each material's `ka`.
    pub ambient: Color,
    /// Rays per glossy reflection or refraction event at the first glossy bounce.
    pub glossy_samples: u32,
    /// Reconstruction filter.
    pub filter: FilterKind,
    /// Filter radius in pixels (`None`: the filter's default).
    pub filter_radius: Option<f32>,
    /// Sample generator.
    pub sampler: SamplerKind,
    /// Seed of every random decision.
    pub seed: u64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 1,
            max_depth: 8,
            background: Color::ZERO,
            ambient: Color::ZERO,
            glossy_samples: 1,
            filter: FilterKind::Box,
            filter_radius: None,
            sampler: SamplerKind::default(),
            seed: 0,
        }
    }
}

/// One placed shape with its material and motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The shape at shutter time 0.
    pub shape: Shape,
    /// Its material.
    pub material: MaterialId,
    /// Linear velocity in scene units per unit of shutter time.
    pub velocity: Vec3,
    /// Emitted radiance, for the visible surface of an area light (zero for other objects).
    pub emission: Color,
}

impl Object {
    /// The ray in the object's frame at the ray's time (moving objects move the ray the other way).
    #[inline]
    fn local_ray(&self, ray: &Ray) -> Ray {
        if self.velocity == Vec3::ZERO {
            *ray
        } else {
            Ray {
                origin: ray.origin - self.velocity * ray.time,
                ..*ray
            }
        }
    }

    /// Bounds over the shutter interval.
    fn swept_bounds(&self, shutter: [f32; 2]) -> Option<Aabb> {
        let b = self.shape.bounds()?;
        if self.velocity == Vec3::ZERO {
            return Some(b);
        }
        let at = |t: f32| Aabb::new(b.min + self.velocity * t, b.max + self.velocity * t);
        Some(at(shutter[0]).union(&at(shutter[1])))
    }
}

/// The closest hit: which object, and the shape's cheap hit record.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Index of the object.
    pub object: u32,
    /// The shape's record.
    pub shape_hit: ShapeHit,
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Image and sampling settings.
    pub settings: RenderSettings,
    /// The camera description (kept for summaries and re-building at another size).
    pub camera_description: CameraDescription,
    /// The camera for `settings.width × settings.height`.
    pub camera: Camera,
    /// Materials, indexed by [`MaterialId`].
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    objects: Vec<Object>,
    bounded: Vec<u32>,
    unbounded: Vec<u32>,
    bvh: Bvh,
    build_seconds: f64,
}

/// Collects objects, lights and materials, then builds the acceleration structure.
#[derive(Clone, Debug, Default)]
pub struct SceneBuilder {
    /// Settings.
    pub settings: RenderSettings,
    /// Camera.
    pub camera: Option<CameraDescription>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Objects.
    pub objects: Vec<Object>,
}

impl SceneBuilder {
    /// Adds a material and returns its id.
    pub fn add_material(&mut self, material: Material) -> MaterialId {
        self.materials.push(material);
        MaterialId(self.materials.len() as u32 - 1)
    }

    /// Adds a shape with a material.
    pub fn add_shape(&mut self, shape: Shape, material: MaterialId) {
        self.objects.push(Object {
            shape,
            material,
            velocity: Vec3::ZERO,
            emission: Color::ZERO,
        });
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
                Shape::Disk(crate::geometry::Disk {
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
            } => Some((
                Shape::Sphere(crate::geometry::Sphere { center, radius }),
                radiance,
            )),
            Light::Point { .. } | Light::Directional { .. } => None,
        };
        if let Some((shape, radiance)) = emitter {
            let black = self.black_material();
            self.objects.push(Object {
                shape,
                material: black,
                velocity: Vec3::ZERO,
                emission: radiance,
            });
        }
        self.lights.push(light);
    }

    fn black_material(&mut self) -> MaterialId {
        const NAME: &str = "<emitter>";
        if let Some(i) = self.materials.iter().position(|m| m.name == NAME) {
            return MaterialId(i as u32);
        }
        self.add_material(Material {
            name: NAME.into(),
            ..Material::default()
        })
    }

    /// Builds the BVH and the camera.
    pub fn build(self) -> Scene {
        let start = std::time::Instant::now();
        let camera_description = self.camera.unwrap_or(CameraDescription {
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_degrees: 40.0,
            aperture: 0.0,
            focus_distance: None,
            shutter: [0.0, 0.0],
        });
        let shutter = camera_description.shutter;
        let mut bounded = Vec::new();
        let mut unbounded = Vec::new();
        let mut boxes = Vec::new();
        for (i, object) in self.objects.iter().enumerate() {
            match object.swept_bounds(shutter) {
                Some(b) => {
                    bounded.push(i as u32);
                    boxes.push(b);
                }
                None => unbounded.push(i as u32),
            }
        }
        let bvh = Bvh::build(&boxes);
        let camera = Camera::new(
            &camera_description,
            self.settings.width,
            self.settings.height,
        );
        Scene {
            settings: self.settings,
            camera_description,
            camera,
            materials: self.materials,
            lights: self.lights,
            objects: self.objects,
            bounded,
            unbounded,
            bvh,
            build_seconds: start.elapsed().as_secs_f64(),
        }
    }
}

impl Scene {
    /// The objects.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// Seconds spent building acceleration structures.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held by acceleration structures.
    pub fn acceleration_bytes(&self) -> usize {
        self.bvh.memory_bytes()
    }

    /// Bytes held by geometry.
    pub fn geometry_bytes(&self) -> usize {
        self.objects.len() * std::mem::size_of::<Object>()
    }

    /// Changes the image size (keeps the field of view vertical).
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        self.settings.width = width;
        self.settings.height = height;
        self.camera = Camera::new(&self.camera_description, width, height);
    }

    /// The closest hit along `ray` in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut closest = t_max;
        for &index in &self.unbounded {
            let object = &self.objects[index as usize];
            if let Some(h) = object.shape.intersect(&object.local_ray(ray), closest) {
                closest = h.t;
                best = Some(Hit {
                    object: index,
                    shape_hit: h,
                });
            }
        }
        self.bvh.closest_hit(ray, closest, |prim, t_max| {
            let index = self.bounded[prim as usize];
            let object = &self.objects[index as usize];
            let h = object.shape.intersect(&object.local_ray(ray), t_max)?;
            best = Some(Hit {
                object: index,
                shape_hit: h,
            });
            Some(h.t)
        });
        best
    }

    /// True when anything blocks `ray` within `(0, t_max)`: the any-hit query for shadow rays.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        for &index in &self.unbounded {
            let object = &self.objects[index as usize];
            if object
                .shape
                .intersect(&object.local_ray(ray), t_max)
                .is_some()
            {
                return true;
            }
        }
        self.bvh.any_hit(ray, t_max, |prim, t_max| {
            let object = &self.objects[self.bounded[prim as usize] as usize];
            object
                .shape
                .intersect(&object.local_ray(ray), t_max)
                .is_some()
        })
    }

    /// Full surface details of a hit on `ray`, in world space at the ray's time.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> (SurfaceHit, &Object) {
        let object = &self.objects[hit.object as usize];
        let mut surface = object.shape.surface(&object.local_ray(ray), &hit.shape_hit);
        if object.velocity != Vec3::ZERO {
            surface.point += object.velocity * ray.time;
        }
        (surface, object)
    }

    /// The material of an object.
    #[inline]
    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id.0 as usize]
    }
}
