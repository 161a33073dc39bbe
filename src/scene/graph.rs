//! The object graph: objects, the geometry that instances place (shapes, meshes with their BVH,
//! groups), and the closest-hit and any-hit traversals through it.
//!
//! Each mesh has its own bottom-level BVH; each group and the scene's top level have a BVH over
//! their objects. An instance stores only its transform and a geometry index, so placing a mesh
//! many times costs one copy of the mesh.

use super::hit::{Candidate, Closest, Leaf};
use super::DEFAULT_MATERIAL;
use crate::accel::{Aabb, BuildOptions, Bvh, MeshAccel};
use crate::animation::ObjectMotion;
use crate::color::Color;
use crate::geometry::{Shape, TriangleMesh};
use crate::instance::Transform;
use crate::material::MaterialId;
use crate::math::{Ray, Vec3};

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

    /// Builds the BVH of a mesh with explicit build options.
    pub fn with_options(data: TriangleMesh, options: &BuildOptions) -> Self {
        let accel = MeshAccel::build_with(&data, options);
        Mesh { data, accel }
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
    pub(super) objects: Vec<Object>,
    /// Keyframed motions by object index: empty when nothing in the set is keyframed (the
    /// common case costs one length check per object tested).
    motions: Vec<Option<Box<ObjectMotion>>>,
    pub(super) bounded: Vec<u32>,
    pub(super) unbounded: Vec<u32>,
    pub(super) bvh: Bvh,
    bounds: Option<Aabb>,
    /// Whether any object of the set has a velocity or a keyframed motion.
    pub(super) moving: bool,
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

fn geometry_bounds(geometry: &Geometry) -> Option<Aabb> {
    match geometry {
        Geometry::Shape(s, _) => s.bounds(),
        Geometry::Mesh(m, _) => Some(m.accel.bounds()),
        Geometry::Group(set) => set.bounds,
    }
}

impl ObjectSet {
    /// The objects of the set, in the order added.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The keyframed motion of object `index`, if any.
    #[inline]
    pub fn motion(&self, index: usize) -> Option<&ObjectMotion> {
        self.motions.get(index).and_then(|m| m.as_deref())
    }

    pub(super) fn new(
        objects: Vec<Object>,
        geometries: &[Geometry],
        shutter: [f32; 2],
        options: &BuildOptions,
    ) -> Self {
        Self::with_motions(objects, Vec::new(), geometries, shutter, options)
    }

    /// [`ObjectSet::new`] with keyframed motions (`motions[i]` for `objects[i]`; shorter or
    /// empty: the rest stand still). Their boxes enclose the whole sweep over the shutter.
    pub(super) fn with_motions(
        objects: Vec<Object>,
        mut motions: Vec<Option<Box<ObjectMotion>>>,
        geometries: &[Geometry],
        shutter: [f32; 2],
        options: &BuildOptions,
    ) -> Self {
        if motions.iter().all(Option::is_none) {
            motions.clear();
        } else {
            motions.resize(objects.len(), None);
        }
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
                    let swept = if let Some(m) = motions.get(i).and_then(|m| m.as_deref()) {
                        m.swept_bounds(&b, object.velocity, shutter)
                    } else if object.velocity == Vec3::ZERO {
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
        let bvh = Bvh::build_with(&boxes, options);
        let bounds = unbounded
            .is_empty()
            .then(|| boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(b)));
        let moving = !motions.is_empty() || objects.iter().any(|o| o.velocity != Vec3::ZERO);
        ObjectSet {
            moving,
            objects,
            motions,
            bounded,
            unbounded,
            bvh,
            bounds,
        }
    }

    pub(super) fn memory_bytes(&self) -> usize {
        self.bvh.memory_bytes() + (self.bounded.len() + self.unbounded.len()) * 4
    }

    /// Closest hit within `t_max`; updates `closest` and returns the new `t_max`.
    #[inline]
    pub(super) fn intersect<'a>(
        &'a self,
        scene: &'a [Geometry],
        ray: &Ray,
        t_max: f32,
        material: Option<MaterialId>,
        closest: &mut Closest<'a>,
    ) -> f32 {
        // sets where nothing moves skip the motion work per object tested
        if self.moving {
            self.intersect_with::<true>(scene, ray, t_max, material, closest)
        } else {
            self.intersect_with::<false>(scene, ray, t_max, material, closest)
        }
    }

    #[inline(always)]
    fn intersect_with<'a, const MOVING: bool>(
        &'a self,
        scene: &'a [Geometry],
        ray: &Ray,
        t_max: f32,
        material: Option<MaterialId>,
        closest: &mut Closest<'a>,
    ) -> f32 {
        let mut nearest = t_max;
        for &index in &self.unbounded {
            nearest = self.intersect_at::<MOVING>(scene, index, ray, nearest, material, closest);
        }
        self.bvh.closest_hit(ray, nearest, |prim, t_max| {
            let index = self.bounded[prim as usize];
            let t = self.intersect_at::<MOVING>(scene, index, ray, t_max, material, closest);
            (t < t_max).then_some(t)
        })
    }

    /// [`Object::intersect`] on object `index`.
    #[inline(always)]
    fn intersect_at<'a, const MOVING: bool>(
        &'a self,
        scene: &'a [Geometry],
        index: u32,
        ray: &Ray,
        t_max: f32,
        material: Option<MaterialId>,
        closest: &mut Closest<'a>,
    ) -> f32 {
        let object = &self.objects[index as usize];
        let motion = if MOVING {
            self.motion(index as usize)
        } else {
            None
        };
        object.intersect::<MOVING>(index, scene, ray, t_max, material, motion, closest)
    }

    /// The closest hit on object `index` alone, as [`ObjectSet::intersect`] would record it.
    pub(super) fn intersect_object<'a>(
        &'a self,
        scene: &'a [Geometry],
        index: u32,
        ray: &Ray,
        t_max: f32,
        closest: &mut Closest<'a>,
    ) -> f32 {
        if self.moving {
            self.intersect_at::<true>(scene, index, ray, t_max, None, closest)
        } else {
            self.intersect_at::<false>(scene, index, ray, t_max, None, closest)
        }
    }

    /// The leaf-to-world transform of a hit reached through `path` (the indices of the enclosing
    /// objects, innermost first, the last one in this set) at ray time `time`: the same
    /// compositions, in the same order, as the transforms were once composed during traversal
    /// (instance placement, keyframed motion, velocity; inner objects first), so the same bits.
    pub(super) fn compose_path(&self, scene: &[Geometry], path: &[u32], time: f32) -> Transform {
        let Some((&index, inner)) = path.split_last() else {
            return Transform::IDENTITY;
        };
        let object = &self.objects[index as usize];
        let mut composed = Transform::IDENTITY;
        if !inner.is_empty() {
            let (ObjectKind::Mesh(g) | ObjectKind::Instance { geometry: g, .. }) = &object.kind
            else {
                unreachable!("a hit path leads through placed geometry");
            };
            if let Geometry::Group(set) = &scene[g.0 as usize] {
                composed = set.compose_path(scene, inner, time);
            }
        }
        if let ObjectKind::Instance { transform, .. } = &object.kind {
            composed = transform.then_inner(&composed);
        }
        if let Some(m) = self.motion(index as usize) {
            composed = m.transform_at(time).then_inner(&composed);
        }
        if object.velocity != Vec3::ZERO {
            composed = object.motion(time).then_inner(&composed);
        }
        composed
    }

    /// Any hit within `t_max`, ignoring the object with index `skip` (`u32::MAX`: none).
    #[inline]
    pub(super) fn occluded(&self, scene: &[Geometry], ray: &Ray, t_max: f32, skip: u32) -> bool {
        let test = |index: u32, t_max: f32| {
            let i = index as usize;
            index != skip && self.objects[i].occluded(scene, ray, t_max, self.motion(i))
        };
        self.unbounded.iter().any(|&index| test(index, t_max))
            || self.bvh.any_hit(ray, t_max, |prim, t_max| {
                test(self.bounded[prim as usize], t_max)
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

    /// Closest hit within `t_max`; updates `closest` and returns the new `t_max`. `outer` is the
    /// material override of an enclosing instance, which wins over everything inside it;
    /// `index` is the object's index in its set (for the hit's path). Without `MOVING`, the
    /// object's velocity and motion are known to be none.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn intersect<'a, const MOVING: bool>(
        &'a self,
        index: u32,
        scene: &'a [Geometry],
        ray: &Ray,
        t_max: f32,
        outer: Option<MaterialId>,
        motion: Option<&ObjectMotion>,
        closest: &mut Closest<'a>,
    ) -> f32 {
        let mut local = if MOVING { self.unmoved_ray(ray) } else { *ray };
        let moved = MOVING && (motion.is_some() || self.velocity != Vec3::ZERO);
        if MOVING {
            // the keyframed transform of this ray's instant, outside the object's own placement
            if let Some(m) = motion {
                local = m.transform_at(ray.time).ray_to_object(&local);
            }
        }
        let (found, placed) = match &self.kind {
            ObjectKind::Shape(shape) => match shape.intersect(&local, t_max) {
                Some(h) => {
                    closest.set_leaf(Candidate {
                        t: h.t,
                        leaf: Leaf::Shape(shape, h),
                        local_ray: local,
                        material: outer.or(self.material).unwrap_or(DEFAULT_MATERIAL),
                        emission: self.emission,
                    });
                    (h.t, false)
                }
                None => return t_max,
            },
            ObjectKind::Mesh(g) => {
                let t =
                    intersect_geometry(scene, *g, &local, t_max, outer.or(self.material), closest);
                if t >= t_max {
                    return t_max;
                }
                (t, false)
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
                    closest,
                );
                if t >= t_max {
                    return t_max;
                }
                (t, true)
            }
        };
        closest.enclosed_by(index, placed || moved);
        found
    }

    /// Any hit within `t_max` (the any-hit query of [`ObjectSet::occluded`] for one object).
    #[inline]
    pub(super) fn occluded(
        &self,
        scene: &[Geometry],
        ray: &Ray,
        t_max: f32,
        motion: Option<&ObjectMotion>,
    ) -> bool {
        let mut local = self.unmoved_ray(ray);
        if let Some(m) = motion {
            local = m.transform_at(ray.time).ray_to_object(&local);
        }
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
    closest: &mut Closest<'a>,
) -> f32 {
    match &scene[id.0 as usize] {
        Geometry::Shape(shape, own) => match shape.intersect(ray, t_max) {
            Some(h) => {
                closest.set_leaf(Candidate {
                    t: h.t,
                    leaf: Leaf::Shape(shape, h),
                    local_ray: *ray,
                    material: outer.or(*own).unwrap_or(DEFAULT_MATERIAL),
                    emission: Color::ZERO,
                });
                h.t
            }
            None => t_max,
        },
        Geometry::Mesh(mesh, own) => match mesh.accel.intersect(ray, t_max) {
            Some(h) => {
                closest.set_leaf(Candidate {
                    t: h.t,
                    leaf: Leaf::Mesh(mesh, h),
                    local_ray: *ray,
                    material: outer.or(*own).unwrap_or(DEFAULT_MATERIAL),
                    emission: Color::ZERO,
                });
                h.t
            }
            None => t_max,
        },
        Geometry::Group(set) => set.intersect(scene, ray, t_max, outer, closest),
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

impl ObjectSet {
    /// The index of the object whose surface is the closest hit along `ray` within `t_max`, and
    /// that hit's `t`: each object is tested alone, so this is slow and meant for diagnostics
    /// (`glint explain` names what a ray hit or what blocked it), not for the render path.
    pub(super) fn closest_object(
        &self,
        scene: &[Geometry],
        ray: &Ray,
        t_max: f32,
        skip: u32,
    ) -> Option<(usize, f32)> {
        let mut closest: Option<(usize, f32)> = None;
        for index in 0..self.objects.len() {
            if index as u32 == skip {
                continue;
            }
            let limit = closest.map_or(t_max, |(_, t)| t);
            let mut found = Closest::new();
            let t = self.intersect_object(scene, index as u32, ray, limit, &mut found);
            if found.hit.is_some() && t < limit {
                closest = Some((index, t));
            }
        }
        closest
    }
}
