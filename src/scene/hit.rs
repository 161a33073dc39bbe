//! Hit records: the small candidate the traversal keeps for the closest surface so far, the path
//! of enclosing objects it was reached through, and the [`Hit`] finished from them, whose
//! world-space surface composes the enclosing transforms only when it is asked for.

use super::graph::Mesh;
use super::{Scene, MAX_INSTANCE_DEPTH};
use crate::accel::TriangleHit;
use crate::color::Color;
use crate::geometry::{Shape, ShapeHit, SurfaceHit};
use crate::instance::Transform;
use crate::material::MaterialId;
use crate::math::Ray;

/// Enclosing objects a [`Hit`] carries by value; deeper paths are found again when the surface
/// is asked for (see [`Frame`]). Seven covers instances nested six deep in groups, and keeps a
/// [`Hit`] within 128 bytes.
const FRAME_PATH: usize = 7;

/// Where the closest hit is, in enough detail to finish the surface later.
///
/// Kept at 128 bytes at most: hits are returned and copied by value, and a larger record is
/// copied by a `memcpy` call instead of a few vector moves (it was 5% of a Cornell render).
///
/// The fields are laid out in 16-byte pieces (`repr(C)`, the ray first): a copy then moves whole
/// pieces, and a load of one never straddles two earlier stores of a fresh copy, which stalls
/// store-to-load forwarding (about 1.5% of a Cornell render).
#[derive(Clone, Copy)]
#[repr(C)]
pub struct Hit<'a> {
    /// The ray in the leaf's space (the world ray for a [`Frame::is_deep`] hit).
    local_ray: Ray,
    leaf: Leaf<'a>,
    frame: Frame<'a>,
    /// Ray parameter (world and object space agree).
    pub t: f32,
    /// The material at the hit.
    pub material: MaterialId,
    /// Emitted radiance of the surface hit.
    pub emission: Color,
}

const _: () = assert!(std::mem::size_of::<Hit<'static>>() <= 128);

impl std::fmt::Debug for Hit<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Hit")
            .field("t", &self.t)
            .field("leaf", &self.leaf)
            .field("local_ray", &self.local_ray)
            .field("material", &self.material)
            .field("emission", &self.emission)
            .field("path", &self.frame.path())
            .finish()
    }
}

#[derive(Clone, Copy, Debug)]
#[repr(C, u64)]
pub(super) enum Leaf<'a> {
    Shape(&'a Shape, ShapeHit),
    Mesh(&'a Mesh, TriangleHit),
}

/// The closest surface found so far during traversal: what the leaf test found, without any
/// transform (those are composed once, for the final hit, from the [`Closest::path`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Candidate<'a> {
    pub(super) t: f32,
    pub(super) leaf: Leaf<'a>,
    pub(super) local_ray: Ray,
    pub(super) material: MaterialId,
    pub(super) emission: Color,
}

/// The traversal's record of the closest hit: the candidate and, innermost first, the index of
/// each enclosing object in its set (the last is the top-level object).
pub(super) struct Closest<'a> {
    pub(super) hit: Option<Candidate<'a>>,
    len: usize,
    /// Whether an enclosing object moves or places the leaf (an instance, a velocity or a
    /// keyframed motion): only then is there a transform to compose.
    transformed: bool,
    path: [u32; MAX_INSTANCE_DEPTH + 1],
}

impl<'a> Closest<'a> {
    /// Nothing found yet.
    #[inline]
    pub(super) fn new() -> Self {
        Closest {
            hit: None,
            len: 0,
            transformed: false,
            path: [0; MAX_INSTANCE_DEPTH + 1],
        }
    }

    /// Records a closer hit on a leaf shape or mesh; its enclosing objects follow with
    /// [`Closest::enclosed_by`] as the traversal returns through them.
    #[inline]
    pub(super) fn set_leaf(&mut self, candidate: Candidate<'a>) {
        self.hit = Some(candidate);
        self.len = 0;
        self.transformed = false;
    }

    /// The object with index `index` in its set encloses the candidate just recorded;
    /// `transforms` when it places or moves what it holds.
    #[inline]
    pub(super) fn enclosed_by(&mut self, index: u32, transforms: bool) {
        // the builder refuses deeper nesting, so the path always fits
        if let Some(slot) = self.path.get_mut(self.len) {
            *slot = index;
        }
        self.len += 1;
        self.transformed |= transforms;
    }

    /// The index of the top-level object of the candidate.
    #[inline]
    pub(super) fn top_index(&self) -> Option<u32> {
        self.len.checked_sub(1).map(|i| self.path[i])
    }

    /// The enclosing objects' indices, innermost first.
    #[inline]
    pub(super) fn path(&self) -> &[u32] {
        &self.path[..self.len.min(self.path.len())]
    }

    /// The finished hit of a traversal of `scene` along the world-space `ray`.
    #[inline]
    pub(super) fn to_hit(&self, scene: &'a Scene, ray: &Ray) -> Option<Hit<'a>> {
        let c = self.hit.as_ref()?;
        let mut frame = Frame {
            scene,
            len: 0,
            path: [0; FRAME_PATH],
        };
        let mut local_ray = c.local_ray;
        if self.transformed {
            if self.len <= FRAME_PATH {
                frame.len = self.len as u32;
                frame.path.copy_from_slice(&self.path[..FRAME_PATH]);
            } else {
                // too deep to carry: keep the top-level object and the world ray, and trace that
                // object again when the surface is asked for
                frame.len = Frame::DEEP;
                frame.path[0] = self.top_index().unwrap_or(0);
                local_ray = *ray;
            }
        }
        Some(Hit {
            t: c.t,
            leaf: c.leaf,
            local_ray,
            material: c.material,
            emission: c.emission,
            frame,
        })
    }
}

/// How a [`Hit`] gets back to world space: the path of enclosing objects (innermost first) whose
/// transforms are composed, in the order the traversal returned through them, when the surface
/// is asked for. `len` 0 is the identity (most hits); [`Frame::DEEP`] means the path was too
/// long to carry and `path[0]` is the top-level object to trace again.
#[derive(Clone, Copy)]
#[repr(C)]
struct Frame<'a> {
    scene: &'a Scene,
    len: u32,
    path: [u32; FRAME_PATH],
}

impl Frame<'_> {
    const DEEP: u32 = u32::MAX;

    #[inline]
    fn is_deep(&self) -> bool {
        self.len == Self::DEEP
    }

    fn path(&self) -> &[u32] {
        if self.is_deep() {
            &self.path[..1]
        } else {
            &self.path[..self.len as usize]
        }
    }
}

impl<'a> Hit<'a> {
    /// The ray in the leaf's space and the leaf-to-world transform (`None`: the identity).
    #[inline]
    fn resolved(&self) -> (Leaf<'a>, Ray, Option<Transform>) {
        let frame = &self.frame;
        if frame.len == 0 {
            return (self.leaf, self.local_ray, None);
        }
        let scene = frame.scene;
        if frame.is_deep() {
            return self.resolved_deep();
        }
        let transform =
            scene
                .top
                .compose_path(&scene.geometries, frame.path(), self.local_ray.time);
        (self.leaf, self.local_ray, Some(transform))
    }

    /// [`Hit::resolved`] for a path too long to carry: the top-level object is traced again
    /// alone along the world ray. Its closest hit is the one found before (the same tests in the
    /// same order, and the first of equal distances wins in both), now with its whole path.
    #[cold]
    fn resolved_deep(&self) -> (Leaf<'a>, Ray, Option<Transform>) {
        let scene = self.frame.scene;
        let top = self.frame.path[0];
        let mut closest = Closest::new();
        scene.top.intersect_object(
            &scene.geometries,
            top,
            &self.local_ray,
            f32::INFINITY,
            &mut closest,
        );
        let Some(c) = closest.hit else {
            // cannot happen (the object was hit on this ray); keep the world frame
            return (self.leaf, self.local_ray, None);
        };
        let transform =
            scene
                .top
                .compose_path(&scene.geometries, closest.path(), self.local_ray.time);
        (c.leaf, c.local_ray, Some(transform))
    }

    /// Full surface details in world space.
    #[inline]
    pub fn surface(&self) -> SurfaceHit {
        self.surface_with(true)
    }

    /// [`Hit::surface`], computing texture coordinates only if `with_uv` (see
    /// [`Shape::surface_with`]). Always inlined, so that the render path's AVX2 copies
    /// ([`mod@crate::accel::kernels`]) take it in.
    #[inline(always)]
    pub fn surface_with(&self, with_uv: bool) -> SurfaceHit {
        if self.frame.len == 0 {
            // most hits: the leaf's surface is the world's, and no transform is built
            return leaf_surface(self.leaf, &self.local_ray, with_uv);
        }
        self.placed_surface(with_uv)
    }

    /// [`Hit::surface_with`] of a hit under instance transforms or motion.
    #[inline(never)]
    fn placed_surface(&self, with_uv: bool) -> SurfaceHit {
        let (leaf, local_ray, transform) = self.resolved();
        let local = leaf_surface(leaf, &local_ray, with_uv);
        let transform = match &transform {
            Some(t) if !t.is_identity() => t,
            _ => return local,
        };
        let point = transform.point_to_world(local.point);
        let error =
            crate::math::transformed_point_error(&transform.matrix(), local.point, local.error);
        SurfaceHit {
            point,
            geometric_normal: transform.normal_to_world(local.geometric_normal),
            shading_normal: transform.normal_to_world(local.shading_normal),
            uv: local.uv,
            error,
        }
    }

    /// Whether the surface hit has vertex colours.
    #[inline]
    pub fn has_vertex_colors(&self) -> bool {
        match self.leaf {
            Leaf::Mesh(mesh, _) => mesh.data.colors.is_some(),
            Leaf::Shape(..) => false,
        }
    }

    /// The interpolated vertex colour (linear RGBA) at the hit, on meshes with colours.
    #[inline]
    pub fn vertex_color(&self) -> Option<[f32; 4]> {
        match self.leaf {
            Leaf::Mesh(mesh, h) => mesh.data.color_at(&h),
            Leaf::Shape(..) => None,
        }
    }

    /// The world-space tangent along `+u` (not yet orthogonal to the shading normal, not unit)
    /// and the bitangent handedness at the hit (see [`crate::geometry::mesh`]); `None` where the
    /// surface has no tangents. A mirroring transform flips the handedness, since normals and
    /// tangents transform differently.
    #[inline]
    pub fn tangent(&self) -> Option<(crate::math::Vec3, f32)> {
        let (t, w) = match self.leaf {
            Leaf::Mesh(mesh, h) => mesh.data.tangent_at(&h)?,
            Leaf::Shape(shape, _) => shape.uv_tangent()?,
        };
        match &self.resolved().2 {
            Some(transform) if !transform.is_identity() => {
                let m = transform.matrix();
                let flip = if m.determinant() < 0.0 { -1.0 } else { 1.0 };
                Some((m.transform_vector3(t), w * flip))
            }
            _ => Some((t, w)),
        }
    }

    /// True when the hit lies on `shape` (the same object in memory), for shadow rays that must
    /// not count the light they aim at as a blocker.
    #[inline]
    pub fn is_on_shape(&self, shape: &Shape) -> bool {
        matches!(self.leaf, Leaf::Shape(s, _) if std::ptr::eq(s, shape))
    }

    /// The name of the kind of surface hit (for diagnostics).
    pub fn surface_kind(&self) -> &'static str {
        match self.leaf {
            Leaf::Shape(shape, _) => shape.type_name(),
            Leaf::Mesh(..) => "mesh",
        }
    }
}

/// The surface of a leaf hit in the leaf's own space.
#[inline(always)]
fn leaf_surface(leaf: Leaf<'_>, local_ray: &Ray, with_uv: bool) -> SurfaceHit {
    match leaf {
        Leaf::Shape(shape, h) => shape.surface_with(local_ray, &h, with_uv),
        Leaf::Mesh(mesh, h) => mesh.data.surface(&h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Sphere;
    use crate::math::Vec3;
    use crate::scene::{GeometryDraft, Object, ObjectKind, SceneBuilder};
    use glam::{Affine3A, Quat};

    /// Instance `level`'s placement: a rotation, a non-uniform scale and a translation, all
    /// different per level, so every composition rounds.
    fn placement(level: usize) -> Transform {
        let l = level as f32;
        Transform::from_affine(Affine3A::from_scale_rotation_translation(
            Vec3::new(
                1.0 + 0.01 * (level % 3) as f32,
                0.99,
                1.01 - 0.01 * (level % 2) as f32,
            ),
            Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5 + l).normalize(), 0.3 + 0.1 * l),
            Vec3::new(0.05, -0.03, 0.02 * (level % 4) as f32),
        ))
        .unwrap()
    }

    /// A sphere placed through `levels` nested instances (the outermost at the top level, moving
    /// with `velocity`), and the surface the traversal composed eagerly before hits carried a
    /// path: the local ray through every level, the transforms composed innermost first.
    fn nested_scene_and_reference(
        levels: usize,
        velocity: Vec3,
    ) -> (crate::scene::Scene, Ray, f32, SurfaceHit) {
        let sphere = Sphere {
            center: Vec3::new(0.1, 0.2, -0.3),
            radius: 0.7,
        };
        let mut b = SceneBuilder::default();
        let m = b.add_material(crate::material::Material::default());
        let mut g = b.add_geometry(GeometryDraft::Shape(Shape::Sphere(sphere), Some(m)));
        let instance = |g, level| Object {
            kind: ObjectKind::Instance {
                geometry: g,
                transform: placement(level),
            },
            material: None,
            velocity: Vec3::ZERO,
            emission: Color::ZERO,
        };
        // level 1 is the outermost; level `levels` places the sphere
        for level in (2..=levels).rev() {
            g = b.add_geometry(GeometryDraft::Group(vec![instance(g, level)]));
        }
        // a decoy in front of nothing, so the top level has a BVH with two objects
        b.add_shape(
            Shape::Sphere(Sphere {
                center: Vec3::new(50.0, 50.0, 50.0),
                radius: 1.0,
            }),
            m,
        );
        b.add_object(Object {
            velocity,
            ..instance(g, 1)
        });
        let scene = b.build().unwrap();

        let mut composed = Transform::IDENTITY;
        for level in (1..=levels).rev() {
            composed = placement(level).then_inner(&composed);
        }
        let time = 0.4;
        if velocity != Vec3::ZERO {
            composed = Transform::translation(velocity * time).then_inner(&composed);
        }
        // towards a point near the sphere's centre, wherever the levels put it
        let target = composed.point_to_world(sphere.center + Vec3::new(0.2, -0.1, 0.3));
        let origin = target + Vec3::new(0.5, 0.3, 9.0);
        let ray = &Ray::with_time(origin, (target - origin).normalize(), time);
        let mut local = Ray {
            origin: ray.origin - velocity * ray.time,
            ..*ray
        };
        if velocity == Vec3::ZERO {
            local = *ray;
        }
        for level in 1..=levels {
            local = placement(level).ray_to_object(&local);
        }
        let h = sphere.intersect(&local, f32::INFINITY).unwrap();
        let leaf = sphere.surface_with(&local, &h, true);
        let reference = SurfaceHit {
            point: composed.point_to_world(leaf.point),
            geometric_normal: composed.normal_to_world(leaf.geometric_normal),
            shading_normal: composed.normal_to_world(leaf.shading_normal),
            uv: leaf.uv,
            error: crate::math::transformed_point_error(&composed.matrix(), leaf.point, leaf.error),
        };
        (scene, *ray, h.t, reference)
    }

    fn bits(s: &SurfaceHit) -> [u32; 14] {
        let v = |v: Vec3| v.to_array().map(f32::to_bits);
        let [a, b, c] = v(s.point);
        let [d, e, f] = v(s.geometric_normal);
        let [g, h, i] = v(s.shading_normal);
        let [j, k, l] = v(s.error);
        [
            a,
            b,
            c,
            d,
            e,
            f,
            g,
            h,
            i,
            j,
            k,
            l,
            s.uv.x.to_bits(),
            s.uv.y.to_bits(),
        ]
    }

    /// Carried paths (up to [`FRAME_PATH`] objects) and deeper ones traced again both give the
    /// bits of the eager composition, for still and moving instances, at the nesting limit too.
    #[test]
    fn surfaces_through_nested_instances_have_the_bits_of_eager_composition() {
        let velocities = [Vec3::ZERO, Vec3::new(0.3, -0.2, 0.1)];
        for levels in [
            1,
            2,
            FRAME_PATH - 1,
            FRAME_PATH,
            FRAME_PATH + 1,
            12,
            MAX_INSTANCE_DEPTH,
        ] {
            for velocity in velocities {
                let (scene, ray, t, reference) = nested_scene_and_reference(levels, velocity);
                let hit = scene
                    .intersect(&ray, f32::INFINITY)
                    .expect("the sphere is hit");
                assert_eq!(hit.t.to_bits(), t.to_bits(), "{levels} levels");
                assert_eq!(
                    bits(&hit.surface()),
                    bits(&reference),
                    "{levels} levels, velocity {velocity}"
                );
                let (index, indexed) = scene.intersect_with_object(&ray, f32::INFINITY).unwrap();
                assert_eq!(index, 1, "the instance, not the decoy");
                assert_eq!(bits(&indexed.surface()), bits(&reference));
                assert_eq!(hit.frame.is_deep(), levels > FRAME_PATH);
            }
        }
    }

    /// A plain top-level shape carries no transform at all.
    #[test]
    fn top_level_shapes_have_the_identity_frame() {
        let mut b = SceneBuilder::default();
        let m = b.add_material(crate::material::Material::default());
        let sphere = Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
        };
        b.add_shape(Shape::Sphere(sphere), m);
        let scene = b.build().unwrap();
        let ray = Ray::new(Vec3::new(0.2, 0.1, 5.0), -Vec3::Z);
        let hit = scene.intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!(hit.frame.len, 0);
        let h = sphere.intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!(bits(&hit.surface()), bits(&sphere.surface(&ray, &h)));
    }
}
