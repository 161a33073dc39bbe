//! Watertight ray–triangle intersection (Woop, Benthin and Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2013).
//!
//! The ray is turned into the +z axis by a permutation and a shear that depend on the ray only; the
//! triangle's vertices are moved into that space (each vertex the same way whichever triangle it
//! belongs to) and the three 2D edge functions decide coverage. A shared edge gives exactly opposite
//! edge-function values to its two triangles (products are formed in the same order, the difference
//! is antisymmetric, no fused multiply-add), and an edge function that rounds to zero is recomputed
//! in `f64`, where the products of `f32`s are exact. So a ray through an edge or a vertex always
//! hits at least one of the triangles sharing it: no cracks.

use crate::math::{Ray, Vec3};

/// The per-ray constants of the watertight test.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayShear {
    /// The axis of the largest direction component, which the shear maps to the ray direction.
    pub kz: usize,
    /// The two other axes, ordered so the permutation keeps the triangle winding.
    pub kx: usize,
    /// See `kx`.
    pub ky: usize,
    /// Shear constants `d[kx]/d[kz]`, `d[ky]/d[kz]` and `1/d[kz]`.
    pub sx: f32,
    /// See `sx`.
    pub sy: f32,
    /// See `sx`.
    pub sz: f32,
    /// The origin's coordinates permuted as `[kx, ky, kz]`.
    pub origin: [f32; 3],
}

impl RayShear {
    /// The constants for `ray`, whose direction must not be zero.
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let kz = d.abs().max_position();
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let (d, o) = (padded(d), padded(ray.origin));
        RayShear {
            kz,
            kx,
            ky,
            sx: d[kx & 3] / d[kz & 3],
            sy: d[ky & 3] / d[kz & 3],
            sz: 1.0 / d[kz & 3],
            origin: [o[kx & 3], o[ky & 3], o[kz & 3]],
        }
    }

    /// A vertex in sheared ray space: `(x, y)` in the plane across the ray and `z` along it
    /// (not yet scaled by `sz`).
    #[inline(always)]
    pub fn transform(&self, x: f32, y: f32, z: f32) -> (f32, f32, f32) {
        let (ax, ay, az) = (x - self.origin[0], y - self.origin[1], z - self.origin[2]);
        (ax - self.sx * az, ay - self.sy * az, az)
    }
}

/// `v`'s coordinates and a zero: indexed by an axis `& 3`, which is always in bounds, the
/// permutation's gathers need neither a bounds check nor `Vec3`'s three-way index match.
#[inline(always)]
fn padded(v: Vec3) -> [f32; 4] {
    [v.x, v.y, v.z, 0.0]
}

/// The edge function `ax·by − ay·bx`, redone in `f64` when it rounds to zero in `f32` (the exact
/// sign then decides, as the paper prescribes).
#[inline(always)]
pub(crate) fn edge_function(ax: f32, ay: f32, bx: f32, by: f32) -> f32 {
    let e = ax * by - ay * bx;
    if e == 0.0 {
        (ax as f64 * by as f64 - ay as f64 * bx as f64) as f32
    } else {
        e
    }
}

/// A hit by the watertight test: distance and the barycentric weights of vertices 1 and 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ScalarHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

impl ScalarHit {
    /// What any-hit pack tests report: that there is a hit, its distance and barycentrics not
    /// computed (left zero).
    pub(crate) const UNMEASURED: ScalarHit = ScalarHit {
        t: 0.0,
        u: 0.0,
        v: 0.0,
    };
}

/// A vertex moved into the sheared ray space of [`RayShear::vertex`]: `x`, `y` across the ray and
/// `z` along it (not yet scaled by `sz`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShearedVertex {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl RayShear {
    /// `p` in sheared ray space. A vertex shared by several triangles (a quad's diagonal) can be
    /// moved once and given to [`intersect_sheared`] for each: the values are the same either way.
    #[inline(always)]
    pub fn vertex(&self, p: Vec3) -> ShearedVertex {
        let p = padded(p);
        let (x, y, z) = self.transform(p[self.kx & 3], p[self.ky & 3], p[self.kz & 3]);
        ShearedVertex { x, y, z }
    }
}

/// The watertight test of one triangle, two-sided; a hit needs `0 < t < t_max`. The scalar reference
/// that the vectorised pack test of `MeshAccel` follows operation for operation (tests compare them
/// bit for bit), and the test of the single triangles and quads of [`crate::geometry`], so every
/// triangle in a scene is hit the same way.
#[inline]
pub(crate) fn intersect_triangle(shear: &RayShear, p: [Vec3; 3], t_max: f32) -> Option<ScalarHit> {
    intersect_sheared(
        shear,
        [shear.vertex(p[0]), shear.vertex(p[1]), shear.vertex(p[2])],
        t_max,
    )
}

/// [`intersect_triangle`] for vertices already in sheared ray space ([`RayShear::vertex`]).
#[inline(always)]
pub(crate) fn intersect_sheared(
    shear: &RayShear,
    [a, b, c]: [ShearedVertex; 3],
    t_max: f32,
) -> Option<ScalarHit> {
    // U weighs vertex 0 (edge 1→2), V vertex 1 (edge 2→0), W vertex 2 (edge 0→1).
    let u = edge_function(c.x, c.y, b.x, b.y);
    let v = edge_function(a.x, a.y, c.x, c.y);
    let w = edge_function(b.x, b.y, a.x, a.y);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t_scaled = u * (shear.sz * a.z) + v * (shear.sz * b.z) + w * (shear.sz * c.z);
    // Compare t = t_scaled / det with 0 and t_max without dividing: flip both signs to det's.
    let sign = det.to_bits() & 0x8000_0000;
    let t_signed = f32::from_bits(t_scaled.to_bits() ^ sign);
    let det_abs = det.abs();
    if t_signed <= 0.0 || t_signed >= t_max * det_abs {
        return None;
    }
    let inv_det = 1.0 / det;
    Some(ScalarHit {
        t: t_scaled / det,
        u: v * inv_det,
        v: w * inv_det,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_a_triangle_head_on_with_the_analytic_distance_and_weights() {
        let tri = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let ray = Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let hit = intersect_triangle(&RayShear::new(&ray), tri, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 2.0);
        assert!(
            (hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6,
            "{hit:?}"
        );
        // beyond t_max, behind the origin, and outside the triangle
        assert!(intersect_triangle(&RayShear::new(&ray), tri, 1.5).is_none());
        let behind = Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, 1.0));
        assert!(intersect_triangle(&RayShear::new(&behind), tri, f32::INFINITY).is_none());
        let outside = Ray::new(Vec3::new(0.75, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(intersect_triangle(&RayShear::new(&outside), tri, f32::INFINITY).is_none());
    }

    #[test]
    fn back_faces_are_hit_too() {
        let tri = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
        ];
        let ray = Ray::new(Vec3::new(0.25, 0.25, -3.0), Vec3::new(0.0, 0.0, 2.0));
        let hit = intersect_triangle(&RayShear::new(&ray), tri, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 1.5);
        assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.25).abs() < 1e-6);
    }
}
