//! Shapes: the analytic primitives of the scene format and triangle meshes.
//!
//! Intersection is two-phase: [`Shape::intersect`] finds only the distance (and the few numbers
//! needed later) so that traversal stays cheap; [`Shape::surface`] computes the point, normals and
//! texture coordinates once, for the closest hit.
//!
//! ```toml
//! [[objects]]
//! type = "sphere"      # also "plane", "triangle", "box", "quad"
//! center = [0, 1, 0]
//! radius = 1
//! material = "glass"
//! ```

mod aabox;
mod disk;
pub mod mesh;
mod plane;
mod quad;
mod sphere;
mod triangle;

pub use aabox::AxisBox;
pub use disk::Disk;
pub use mesh::TriangleMesh;
pub use plane::Plane;
pub use quad::Quad;
pub use sphere::Sphere;
pub use triangle::Triangle;

use crate::accel::Aabb;
use crate::math::{gamma, Ray, Vec2, Vec3};

/// The cheap result of an intersection test: the distance plus whatever the shape needs to finish
/// the surface details later (barycentrics, which face).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Shape-specific coordinates (barycentrics, quad parameters).
    pub uv: Vec2,
    /// Shape-specific part index (box face, mesh triangle).
    pub part: u32,
}

/// Full surface details at the closest hit.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// The hit point.
    pub point: Vec3,
    /// Unit geometric normal, pointing to the shape's outside (sphere/box: outward; triangle and
    /// quad: by vertex winding / `edge1 × edge2`; plane: its `normal`).
    pub geometric_normal: Vec3,
    /// Unit shading normal (interpolated on smooth meshes), on the same side as the geometric one.
    pub shading_normal: Vec3,
    /// Texture coordinates.
    pub uv: Vec2,
    /// Per-component absolute bound on the rounding error of `point` (pbrt-v4 §6.8): the exact
    /// surface passes within this box around `point`. New rays leave from the point moved just
    /// out of the box ([`crate::math::offset_ray_origin`]).
    pub error: Vec3,
}

/// A closed set of analytic shapes (meshes enter the scene through their own accelerator).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere (a solid).
    Sphere(Sphere),
    /// An infinite plane (unbounded; not placed in the BVH).
    Plane(Plane),
    /// A single triangle.
    Triangle(Triangle),
    /// An axis-aligned box (a solid).
    Box(AxisBox),
    /// A parallelogram.
    Quad(Quad),
    /// A flat disk.
    Disk(Disk),
}

impl Shape {
    /// Distance to the nearest hit in `(0, t_max)`.
    // always inlined into the traversal's leaf closure: the call's prologue, epilogue and the
    // `Option<ShapeHit>` returned through memory were 0.7% of a Cornell render
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(s) => s.intersect(ray, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_max),
            Shape::Box(s) => s.intersect(ray, t_max),
            Shape::Quad(s) => s.intersect(ray, t_max),
            Shape::Disk(s) => s.intersect(ray, t_max),
        }
    }

    /// Surface details of a hit found by [`Shape::intersect`] on the same ray.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        self.surface_with(ray, hit, true)
    }

    /// [`Shape::surface`], skipping texture coordinates that cost extra work (a sphere's angles)
    /// unless `with_uv`; `uv` is then unspecified.
    ///
    /// Always inlined: returned from a call, the record is stored piece by piece and read back
    /// whole, which stalls on every hit.
    #[inline(always)]
    pub fn surface_with(&self, ray: &Ray, hit: &ShapeHit, with_uv: bool) -> SurfaceHit {
        match self {
            Shape::Sphere(s) => s.surface_with(ray, hit, with_uv),
            Shape::Plane(s) => s.surface(ray, hit),
            Shape::Triangle(s) => s.surface(ray, hit),
            Shape::Box(s) => s.surface(ray, hit),
            Shape::Quad(s) => s.surface(ray, hit),
            Shape::Disk(s) => s.surface(ray, hit),
        }
    }

    /// The bounding box; `None` for unbounded shapes (planes).
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(s.bounds()),
            Shape::Plane(_) => None,
            Shape::Triangle(s) => Some(s.bounds()),
            Shape::Box(s) => Some(s.bounds()),
            Shape::Quad(s) => Some(s.bounds()),
            Shape::Disk(s) => Some(s.bounds()),
        }
    }

    /// The direction of increasing `u` and the handedness `w` of the bitangent `w·(n × t)`
    /// pointing to decreasing `v` (the image's up), for shapes whose texture coordinates are
    /// affine in the point (quads, planes); `None` for the others, whose normal maps use an
    /// arbitrary fixed tangent ([`mesh::any_perpendicular`]).
    pub fn uv_tangent(&self) -> Option<(Vec3, f32)> {
        let (n, dpdu, dpdv) = match self {
            Shape::Quad(q) => (q.normal(), q.edge1, q.edge2),
            Shape::Plane(p) => {
                let frame = crate::math::Frame::from_z(p.normal);
                (p.normal, frame.x, frame.y)
            }
            _ => return None,
        };
        let w = if n.cross(dpdu).dot(-dpdv) < 0.0 {
            -1.0
        } else {
            1.0
        };
        Some((dpdu.normalize_or_zero(), w))
    }

    /// Short name, as in the scene format.
    pub fn type_name(&self) -> &'static str {
        match self {
            Shape::Sphere(_) => "sphere",
            Shape::Plane(_) => "plane",
            Shape::Triangle(_) => "triangle",
            Shape::Box(_) => "box",
            Shape::Quad(_) => "quad",
            Shape::Disk(_) => "disk",
        }
    }
}

/// The error bound of a barycentric point `b0·p0 + b1·p1 + b2·p2` (pbrt-v4 §6.8.5): six rounded
/// operations on the products, so `γ(7)·Σ|bᵢ·pᵢ|` per component. The barycentrics' own errors move
/// the point within the triangle's plane, not off it, and need no bound for offsetting. Used by
/// single triangles, quads (two triangles) and meshes. Always inlined, so that the render
/// path's AVX2 copies ([`mod@crate::accel::kernels`]) take it in.
#[inline(always)]
pub fn barycentric_point_error(p: [Vec3; 3], b: [f32; 3]) -> Vec3 {
    ((p[0] * b[0]).abs() + (p[1] * b[1]).abs() + (p[2] * b[2]).abs()) * gamma(7)
}

/// The error bound of `raw` projected onto the plane through `origin` with unit normal `n`, as
/// `raw − n·((raw − origin)·n)`: the dot product of the differences carries `γ(4)` of
/// `s = Σ(|rawⱼ| + |originⱼ|)·|nⱼ|`, and the product and difference `γ(2)` more. This also
/// exceeds the rounding of a plane test from a moved origin, so a ray leaving the plane does not
/// find it again. An axis-aligned plane through an exact coordinate gets an exact one back
/// (the bound along its normal is then only `γ(6)·|raw|` along that axis).
#[inline]
pub(crate) fn plane_projection_error(raw: Vec3, origin: Vec3, n: Vec3) -> Vec3 {
    let s = (raw.abs() + origin.abs()).dot(n.abs());
    raw.abs() * gamma(2) + n.abs() * (gamma(6) * s)
}
