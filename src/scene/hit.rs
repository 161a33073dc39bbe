//! Hit records: where the closest hit is, the transforms composed on the way out of nested
//! instances, and the world-space surface finished from them.

use super::graph::Mesh;
use crate::accel::TriangleHit;
use crate::color::Color;
use crate::geometry::{Shape, ShapeHit, SurfaceHit};
use crate::instance::Transform;
use crate::material::MaterialId;
use crate::math::Ray;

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
pub(super) enum Leaf<'a> {
    Shape(&'a Shape, ShapeHit),
    Mesh(&'a Mesh, TriangleHit),
}

impl<'a> Hit<'a> {
    /// A hit on a leaf shape or mesh, in the leaf's own space (enclosing instances compose their
    /// transforms onto it on the way out).
    #[inline]
    pub(super) fn on_leaf(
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

    /// Puts `outer` (an enclosing instance's transform or motion) around the transform composed
    /// so far.
    #[inline]
    pub(super) fn compose_outer(&mut self, outer: &Transform) {
        self.transform = Some(outer.then_inner(self.leaf_to_parent()));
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
            Leaf::Mesh(mesh, h) => mesh.data.surface(&h),
        };
        let transform = match &self.transform {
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
        match &self.transform {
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
