//! The render-ready world: settings, camera, materials, lights, and objects behind a two-level BVH.
//!
//! Objects are analytic shapes, meshes, or instances of named geometry (a shape, a mesh or a group
//! of objects, which may itself hold instances). Each mesh has its own bottom-level BVH; each
//! group and the scene's top level have a BVH over their objects. An instance stores only its
//! transform and a geometry index, so placing a mesh many times costs one copy of the mesh.
//!
//! Built by [`crate::scene_file`] from a description, or directly through [`SceneBuilder`].

use crate::accel::{Aabb, Bvh, MeshAccel, TriangleHit};
use crate::camera::{Camera, CameraDescription};
use crate::color::Color;
use crate::filter::FilterKind;
use crate::geometry::{Disk, Quad, Shape, ShapeHit, Sphere, SurfaceHit, TriangleMesh};
use crate::instance::Transform;
use crate::light::Light;
use crate::material::{Material, MaterialId};
use crate::math::{Ray, Vec2, Vec3};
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

/// Index of a geometry (a mesh, shape or group that instances place).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GeometryId(pub u32);

/// A triangle mesh with its bottom-level BVH.
#[derive(Debug)]
pub struct Mesh {
    /// The vertex and index data.
    pub data: TriangleMesh,
    /// Its acceleration structure.
    pub accel: MeshAccel,
}

impl Mesh {
    /// Builds the BVH of a mesh.
    pub fn new(data: TriangleMesh) -> Self {
        let accel = MeshAccel::build(&data);
        Mesh { data, accel }
    }

    /// Surface details of a hit on triangle `hit.triangle` (object space).
    fn surface(&self, hit: &TriangleHit) -> SurfaceHit {
        let [i0, i1, i2] = self.data.triangles[hit.triangle as usize].map(|i| i as usize);
        let p = &self.data.positions;
        let (u, v, w) = (hit.u, hit.v, 1.0 - hit.u - hit.v);
        let point = p[i0] * w + p[i1] * u + p[i2] * v;
        let geometric_normal = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalize_or_zero();
        let shading_normal = match &self.data.normals {
            Some(n) => {
                let s = (n[i0] * w + n[i1] * u + n[i2] * v).normalize_or_zero();
                // keep the interpolated normal on the geometric side
                if s == Vec3::ZERO {
                    geometric_normal
                } else if s.dot(geometric_normal) < 0.0 {
                    -s
                } else {
                    s
                }
            }
            None => geometric_normal,
        };
        let uv = match &self.data.uvs {
            Some(t) => t[i0] * w + t[i1] * u + t[i2] * v,
            None => Vec2::new(u, v),
        };
        let magnitude = p[i0].abs().max(p[i1].abs()).max(p[i2].abs()).max_element();
        SurfaceHit {
            point,
            geometric_normal,
            shading_normal,
            uv,
            error: magnitude * 8.0 * f32::EPSILON,
        }
    }
}

/// What an object is.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectKind {
    /// An analytic shape.
    Shape(Shape),
    /// A mesh geometry placed as it is.
    Mesh(GeometryId),
    /// A geometry placed under a transform.
    Instance {
        /// What is placed.
        geometry: GeometryId,
        /// Object to world.
        transform: Transform,
    },
}

/// One placed thing with its material and motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// What it is.
    pub kind: ObjectKind,
    /// Its material; for an instance, an override of everything inside it (`None`: keep theirs).
    pub material: Option<MaterialId>,
    /// Linear velocity in scene units per unit of shutter time.
    pub velocity: Vec3,
    /// Emitted radiance, for the visible surface of an area light (zero for other objects).
    pub emission: Color,
}

impl Object {
    /// A shape with a material.
    pub fn shape(shape: Shape, material: MaterialId) -> Self {
        Object {
            kind: ObjectKind::Shape(shape),
            material: Some(material),
            velocity: Vec3::ZERO,
            emission: Color::ZERO,
        }
    }
}

/// A set of objects with a BVH over the bounded ones (the scene's top level, or a group).
#[derive(Debug, Default)]
pub struct ObjectSet {
    objects: Vec<Object>,
    bounded: Vec<u32>,
    unbounded: Vec<u32>,
    bvh: Bvh,
    bounds: Option<Aabb>,
}

/// A named piece of geometry that instances place.
#[derive(Debug)]
pub enum Geometry {
    /// An analytic shape (with an optional material of its own).
    Shape(Shape, Option<MaterialId>),
    /// A triangle mesh (with an optional material of its own).
    Mesh(Box<Mesh>, Option<MaterialId>),
    /// A group of objects.
    Group(ObjectSet),
}

/// Where the closest hit is, in enough detail to finish the surface later.
#[derive(Clone, Copy, Debug)]
pub struct Hit<'a> {
    /// Ray parameter (world and object space agree).
    pub t: f32,
    leaf: Leaf<'a>,
    local_ray: Ray,
    /// Leaf to world; `None` for the identity, which is most hits (a candidate hit is recorded
    /// for every closer surface found, and copying a whole identity transform each time shows).
    transform: Option<Transform>,
    /// The material at the hit.
    pub material: MaterialId,
    /// Emitted radiance of the surface hit.
    pub emission: Color,
}

#[derive(Clone, Copy, Debug)]
enum Leaf<'a> {
    Shape(&'a Shape, ShapeHit),
    Mesh(&'a Mesh, TriangleHit),
}

/// The default material for objects that name none: index 0 of every scene's material list.
pub const DEFAULT_MATERIAL: MaterialId = MaterialId(0);

/// The deepest nesting of instances in groups.
pub const MAX_INSTANCE_DEPTH: usize = 32;

/// A scene ready to render.
#[derive(Debug)]
pub struct Scene {
    /// Image and sampling settings.
    pub settings: RenderSettings,
    /// The camera description (kept for summaries and re-building at another size).
    pub camera_description: CameraDescription,
    /// The camera for `settings.width × settings.height`.
    pub camera: Camera,
    /// Materials, indexed by [`MaterialId`]; index 0 is the default grey.
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    geometries: Vec<Geometry>,
    top: ObjectSet,
    /// For each light, the index of its emitting object among the top-level objects.
    light_objects: Vec<Option<u32>>,
    build_seconds: f64,
    /// Non-fatal problems found while loading.
    pub warnings: Vec<String>,
}

/// Collects objects, geometry, lights and materials, then builds the acceleration structures.
#[derive(Debug)]
pub struct SceneBuilder {
    /// Settings.
    pub settings: RenderSettings,
    /// Camera.
    pub camera: Option<CameraDescription>,
    /// Materials (index 0: the default grey).
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Top-level objects.
    pub objects: Vec<Object>,
    /// Geometry for instances, with the ids handed out by [`SceneBuilder::add_geometry`].
    geometries: Vec<GeometryDraft>,
    /// Non-fatal problems found while loading (e.g. degenerate mesh triangles skipped).
    pub warnings: Vec<String>,
    light_objects: Vec<Option<u32>>,
}

/// Geometry waiting for its acceleration structure.
#[derive(Debug)]
pub enum GeometryDraft {
    /// An analytic shape.
    Shape(Shape, Option<MaterialId>),
    /// A mesh.
    Mesh(TriangleMesh, Option<MaterialId>),
    /// A group of objects.
    Group(Vec<Object>),
}

impl Default for SceneBuilder {
    fn default() -> Self {
        let grey = Material {
            name: "<default>".into(),
            kd: crate::material::Texture::Constant(Color::splat(0.8)),
            ka: crate::material::Texture::Constant(Color::splat(0.8)),
            ..Material::default()
        };
        SceneBuilder {
            settings: RenderSettings::default(),
            camera: None,
            materials: vec![grey],
            lights: Vec::new(),
            objects: Vec::new(),
            geometries: Vec::new(),
            warnings: Vec::new(),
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

    /// Adds a top-level shape with a material.
    pub fn add_shape(&mut self, shape: Shape, material: MaterialId) {
        self.objects.push(Object::shape(shape, material));
    }

    /// Adds geometry for instances; groups may refer only to geometry added before them.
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

    /// The memory the built scene will hold for geometry and acceleration structures, estimated
    /// before building them: objects and instances, each mesh's data once, and the BVHs (see
    /// [`ACCEL_BYTES_PER_TRIANGLE`]). With the film's estimate ([`crate::render::memory_estimate`])
    /// this lets a caller refuse a scene that would not fit before allocating it.
    pub fn memory_estimate(&self) -> u64 {
        let per_object = std::mem::size_of::<Object>() as u64 + BVH_BYTES_PER_OBJECT;
        let mut bytes = self.objects.len() as u64 * per_object;
        for geometry in &self.geometries {
            bytes += std::mem::size_of::<Geometry>() as u64;
            bytes += match geometry {
                GeometryDraft::Shape(..) => 0,
                GeometryDraft::Mesh(mesh, _) => {
                    mesh_data_bytes(mesh) as u64
                        + mesh.triangles.len() as u64 * ACCEL_BYTES_PER_TRIANGLE
                }
                GeometryDraft::Group(objects) => objects.len() as u64 * per_object,
            };
        }
        bytes
    }

    /// Builds the BVHs and the camera.
    pub fn build(self) -> Scene {
        let start = std::time::Instant::now();
        let camera_description = self.camera.unwrap_or_default();
        let shutter = camera_description.shutter;
        let mut geometries: Vec<Geometry> = Vec::with_capacity(self.geometries.len());
        for draft in self.geometries {
            let built = match draft {
                GeometryDraft::Shape(s, m) => Geometry::Shape(s, m),
                GeometryDraft::Mesh(data, m) => Geometry::Mesh(Box::new(Mesh::new(data)), m),
                GeometryDraft::Group(objects) => {
                    Geometry::Group(ObjectSet::new(objects, &geometries, shutter))
                }
            };
            geometries.push(built);
        }
        let top = ObjectSet::new(self.objects, &geometries, shutter);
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
            geometries,
            top,
            light_objects: self.light_objects,
            build_seconds: start.elapsed().as_secs_f64(),
            warnings: self.warnings,
        }
    }
}

/// Bytes of a mesh's vertex and index data.
fn mesh_data_bytes(m: &TriangleMesh) -> usize {
    m.positions.len() * 12
        + m.normals.as_ref().map_or(0, |n| n.len() * 12)
        + m.uvs.as_ref().map_or(0, |u| u.len() * 8)
        + m.triangles.len() * 12
}

/// What a mesh's acceleration structure takes per triangle, about: packs of four triangles that
/// hold their vertices (40 bytes a triangle when full) and 8-wide nodes; measured at 60–61 on the
/// bunny and the dragon.
pub const ACCEL_BYTES_PER_TRIANGLE: u64 = 64;

/// What a scene level's BVH takes per object, about (a 256-byte node per four to eight objects,
/// and an index).
const BVH_BYTES_PER_OBJECT: u64 = 64;

fn geometry_bounds(geometry: &Geometry) -> Option<Aabb> {
    match geometry {
        Geometry::Shape(s, _) => s.bounds(),
        Geometry::Mesh(m, _) => Some(m.accel.bounds()),
        Geometry::Group(set) => set.bounds,
    }
}

impl ObjectSet {
    fn new(objects: Vec<Object>, geometries: &[Geometry], shutter: [f32; 2]) -> Self {
        let mut bounded = Vec::new();
        let mut unbounded = Vec::new();
        let mut boxes = Vec::new();
        for (i, object) in objects.iter().enumerate() {
            let local = match &object.kind {
                ObjectKind::Shape(s) => s.bounds(),
                ObjectKind::Mesh(g) => geometry_bounds(&geometries[g.0 as usize]),
                ObjectKind::Instance {
                    geometry,
                    transform,
                } => geometry_bounds(&geometries[geometry.0 as usize])
                    .map(|b| transform.bounds_to_world(&b)),
            };
            match local {
                Some(b) => {
                    let swept = if object.velocity == Vec3::ZERO {
                        b
                    } else {
                        let at = |t: f32| {
                            Aabb::new(b.min + object.velocity * t, b.max + object.velocity * t)
                        };
                        at(shutter[0]).union(&at(shutter[1]))
                    };
                    bounded.push(i as u32);
                    boxes.push(swept);
                }
                None => unbounded.push(i as u32),
            }
        }
        let bvh = Bvh::build(&boxes);
        let bounds = unbounded
            .is_empty()
            .then(|| boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(b)));
        ObjectSet {
            objects,
            bounded,
            unbounded,
            bvh,
            bounds,
        }
    }

    fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes() + (self.bounded.len() + self.unbounded.len()) * 4
    }

    /// Closest hit within `t_max`; updates `best` and returns the new `t_max`.
    #[inline]
    fn intersect<'a>(
        &'a self,
        scene: &'a [Geometry],
        ray: &Ray,
        t_max: f32,
        material: Option<MaterialId>,
        best: &mut Option<Hit<'a>>,
    ) -> f32 {
        let mut closest = t_max;
        for &index in &self.unbounded {
            closest = self.objects[index as usize].intersect(scene, ray, closest, material, best);
        }
        self.bvh.closest_hit(ray, closest, |prim, t_max| {
            let object = &self.objects[self.bounded[prim as usize] as usize];
            let t = object.intersect(scene, ray, t_max, material, best);
            (t < t_max).then_some(t)
        })
    }

    /// Any hit within `t_max`, ignoring the object with index `skip` (`u32::MAX`: none).
    #[inline]
    fn occluded(&self, scene: &[Geometry], ray: &Ray, t_max: f32, skip: u32) -> bool {
        self.unbounded
            .iter()
            .any(|&index| index != skip && self.objects[index as usize].occluded(scene, ray, t_max))
            || self.bvh.any_hit(ray, t_max, |prim, t_max| {
                let index = self.bounded[prim as usize];
                index != skip && self.objects[index as usize].occluded(scene, ray, t_max)
            })
    }
}

impl Object {
    /// The ray in the object's parent frame at the ray's time (a moving object moves the ray the
    /// other way).
    #[inline]
    fn unmoved_ray(&self, ray: &Ray) -> Ray {
        if self.velocity == Vec3::ZERO {
            *ray
        } else {
            Ray {
                origin: ray.origin - self.velocity * ray.time,
                ..*ray
            }
        }
    }

    #[inline]
    fn motion(&self, time: f32) -> Transform {
        if self.velocity == Vec3::ZERO {
            Transform::IDENTITY
        } else {
            Transform::translation(self.velocity * time)
        }
    }

    /// Closest hit within `t_max`; updates `best` and returns the new `t_max`. `outer` is the
    /// material override of an enclosing instance, which wins over everything inside it.
    #[inline]
    fn intersect<'a>(
        &'a self,
        scene: &'a [Geometry],
        ray: &Ray,
        t_max: f32,
        outer: Option<MaterialId>,
        best: &mut Option<Hit<'a>>,
    ) -> f32 {
        let local = self.unmoved_ray(ray);
        let found = match &self.kind {
            ObjectKind::Shape(shape) => match shape.intersect(&local, t_max) {
                Some(h) => {
                    *best = Some(Hit::on_leaf(
                        h.t,
                        Leaf::Shape(shape, h),
                        local,
                        outer.or(self.material).unwrap_or(DEFAULT_MATERIAL),
                        self.emission,
                    ));
                    h.t
                }
                None => return t_max,
            },
            ObjectKind::Mesh(g) => {
                let t = intersect_geometry(scene, *g, &local, t_max, outer.or(self.material), best);
                if t >= t_max {
                    return t_max;
                }
                t
            }
            ObjectKind::Instance {
                geometry,
                transform,
            } => {
                let object_ray = transform.ray_to_object(&local);
                let t = intersect_geometry(
                    scene,
                    *geometry,
                    &object_ray,
                    t_max,
                    outer.or(self.material),
                    best,
                );
                if t >= t_max {
                    return t_max;
                }
                if let Some(hit) = best.as_mut() {
                    hit.transform = Some(transform.then_inner(hit.leaf_to_parent()));
                }
                t
            }
        };
        if self.velocity != Vec3::ZERO {
            if let Some(hit) = best.as_mut() {
                hit.transform = Some(self.motion(ray.time).then_inner(hit.leaf_to_parent()));
            }
        }
        found
    }

    #[inline]
    fn occluded(&self, scene: &[Geometry], ray: &Ray, t_max: f32) -> bool {
        let local = self.unmoved_ray(ray);
        match &self.kind {
            ObjectKind::Shape(shape) => shape.intersect(&local, t_max).is_some(),
            ObjectKind::Mesh(g) => occluded_geometry(scene, *g, &local, t_max),
            ObjectKind::Instance {
                geometry,
                transform,
            } => occluded_geometry(scene, *geometry, &transform.ray_to_object(&local), t_max),
        }
    }
}

#[inline]
fn intersect_geometry<'a>(
    scene: &'a [Geometry],
    id: GeometryId,
    ray: &Ray,
    t_max: f32,
    outer: Option<MaterialId>,
    best: &mut Option<Hit<'a>>,
) -> f32 {
    match &scene[id.0 as usize] {
        Geometry::Shape(shape, own) => match shape.intersect(ray, t_max) {
            Some(h) => {
                *best = Some(Hit::on_leaf(
                    h.t,
                    Leaf::Shape(shape, h),
                    *ray,
                    outer.or(*own).unwrap_or(DEFAULT_MATERIAL),
                    Color::ZERO,
                ));
                h.t
            }
            None => t_max,
        },
        Geometry::Mesh(mesh, own) => match mesh.accel.intersect(ray, t_max) {
            Some(h) => {
                *best = Some(Hit::on_leaf(
                    h.t,
                    Leaf::Mesh(mesh, h),
                    *ray,
                    outer.or(*own).unwrap_or(DEFAULT_MATERIAL),
                    Color::ZERO,
                ));
                h.t
            }
            None => t_max,
        },
        Geometry::Group(set) => set.intersect(scene, ray, t_max, outer, best),
    }
}

#[inline]
fn occluded_geometry(scene: &[Geometry], id: GeometryId, ray: &Ray, t_max: f32) -> bool {
    match &scene[id.0 as usize] {
        Geometry::Shape(shape, _) => shape.intersect(ray, t_max).is_some(),
        Geometry::Mesh(mesh, _) => mesh.accel.occluded(ray, t_max),
        Geometry::Group(set) => set.occluded(scene, ray, t_max, u32::MAX),
    }
}

impl<'a> Hit<'a> {
    /// A hit on a leaf shape or mesh, in the leaf's own space (enclosing instances compose their
    /// transforms onto it on the way out).
    #[inline]
    fn on_leaf(
        t: f32,
        leaf: Leaf<'a>,
        local_ray: Ray,
        material: MaterialId,
        emission: Color,
    ) -> Self {
        Hit {
            t,
            leaf,
            local_ray,
            transform: None,
            material,
            emission,
        }
    }

    /// The transform composed so far (the identity until an enclosing instance or motion adds one).
    #[inline]
    fn leaf_to_parent(&self) -> &Transform {
        self.transform.as_ref().unwrap_or(&Transform::IDENTITY)
    }

    /// Full surface details in world space.
    #[inline]
    pub fn surface(&self) -> SurfaceHit {
        self.surface_with(true)
    }

    /// [`Hit::surface`], computing texture coordinates only if `with_uv` (see
    /// [`Shape::surface_with`]).
    #[inline]
    pub fn surface_with(&self, with_uv: bool) -> SurfaceHit {
        let local = match self.leaf {
            Leaf::Shape(shape, h) => shape.surface_with(&self.local_ray, &h, with_uv),
            Leaf::Mesh(mesh, h) => mesh.surface(&h),
        };
        let transform = match &self.transform {
            Some(t) if !t.is_identity() => t,
            _ => return local,
        };
        let point = transform.point_to_world(local.point);
        let error =
            local.error * transform.max_stretch() + point.abs().max_element() * 4.0 * f32::EPSILON;
        SurfaceHit {
            point,
            geometric_normal: transform.normal_to_world(local.geometric_normal),
            shading_normal: transform.normal_to_world(local.shading_normal),
            uv: local.uv,
            error,
        }
    }

    /// The name of the kind of surface hit (for diagnostics).
    pub fn surface_kind(&self) -> &'static str {
        match self.leaf {
            Leaf::Shape(shape, _) => shape.type_name(),
            Leaf::Mesh(..) => "mesh",
        }
    }
}

/// Counts of what a scene holds, for summaries and statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneCounts {
    /// Top-level objects (area-light emitters excluded).
    pub objects: usize,
    /// Instances anywhere.
    pub instances: usize,
    /// Geometries.
    pub geometries: usize,
    /// Triangles stored (each mesh once).
    pub triangles: usize,
}

impl Scene {
    /// The top-level objects.
    pub fn objects(&self) -> &[Object] {
        &self.top.objects
    }

    /// The geometries that instances place.
    pub fn geometries(&self) -> &[Geometry] {
        &self.geometries
    }

    /// Counts of objects, instances, geometries and triangles.
    pub fn counts(&self) -> SceneCounts {
        let mut c = SceneCounts {
            objects: self
                .top
                .objects
                .iter()
                .filter(|o| o.emission == Color::ZERO)
                .count(),
            geometries: self.geometries.len(),
            ..Default::default()
        };
        let count_instances = |objects: &[Object]| {
            objects
                .iter()
                .filter(|o| matches!(o.kind, ObjectKind::Instance { .. }))
                .count()
        };
        c.instances = count_instances(&self.top.objects);
        for g in &self.geometries {
            match g {
                Geometry::Mesh(m, _) => c.triangles += m.data.triangles.len(),
                Geometry::Group(set) => c.instances += count_instances(&set.objects),
                Geometry::Shape(..) => {}
            }
        }
        c
    }

    /// Seconds spent building acceleration structures.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held by acceleration structures (every BVH, each mesh's once).
    pub fn acceleration_bytes(&self) -> usize {
        self.top.memory_bytes()
            + self
                .geometries
                .iter()
                .map(|g| match g {
                    Geometry::Mesh(m, _) => m.accel.memory_bytes(),
                    Geometry::Group(set) => set.memory_bytes(),
                    Geometry::Shape(..) => 0,
                })
                .sum::<usize>()
    }

    /// Bytes held by geometry: objects and instances, and each mesh's vertex and index data once.
    pub fn geometry_bytes(&self) -> usize {
        let mesh_bytes = mesh_data_bytes;
        let object_bytes = |set: &ObjectSet| set.objects.len() * std::mem::size_of::<Object>();
        object_bytes(&self.top)
            + self
                .geometries
                .iter()
                .map(|g| {
                    std::mem::size_of::<Geometry>()
                        + match g {
                            Geometry::Mesh(m, _) => mesh_bytes(&m.data),
                            Geometry::Group(set) => object_bytes(set),
                            Geometry::Shape(..) => 0,
                        }
                })
                .sum::<usize>()
    }

    /// Changes the image size (keeps the field of view vertical).
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        self.settings.width = width;
        self.settings.height = height;
        self.camera = Camera::new(&self.camera_description, width, height);
    }

    /// The closest hit along `ray` in `(0, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<Hit<'_>> {
        let mut best = None;
        self.top
            .intersect(&self.geometries, ray, t_max, None, &mut best);
        best
    }

    /// True when anything blocks `ray` within `(0, t_max)`: the any-hit query for shadow rays.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.top.occluded(&self.geometries, ray, t_max, u32::MAX)
    }

    /// Like [`Scene::occluded`], for a shadow ray towards light `light`: the light's own emitting
    /// surface does not count as a blocker (the ray ends on it, and rounding must not make it
    /// shadow itself).
    #[inline]
    pub fn occluded_towards_light(&self, ray: &Ray, t_max: f32, light: usize) -> bool {
        let skip = self
            .light_objects
            .get(light)
            .copied()
            .flatten()
            .unwrap_or(u32::MAX);
        self.top.occluded(&self.geometries, ray, t_max, skip)
    }

    /// The material of an id.
    #[inline]
    pub fn material(&self, id: MaterialId) -> &Material {
        &self.materials[id.0 as usize]
    }
}
