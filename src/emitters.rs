//! Emissive surfaces: the emitter list built from every surface whose material has a non-zero
//! `ke`, and its sampling for shadow rays.
//!
//! At build time [`Emitters::collect`] walks the object graph (top-level objects, meshes,
//! instances and groups, composing instance transforms) and writes every emissive primitive in
//! world space: each mesh triangle (per instance: a mesh placed N times gives N copies of its
//! emitting triangles), triangles and quads (as two triangles), boxes (twelve triangles), spheres
//! and disks. Primitives are grouped by their resolved material: each emissive material is one
//! [`EmitterGroup`], which the integrator samples like one area light, with the material's
//! `emit_samples` shadow rays from camera-ray hits and one from deeper hits.
//!
//! Within a group a primitive is chosen by a CDF over area (`emit_sampling = "area"`) or over
//! area × luminance of `ke` (`"power"`, the default: a constant `ke`'s luminance; a textured
//! one's estimated at four points of each triangle, with a floor so that no primitive gets
//! probability zero, see `textured_power`), then a point on
//! it uniformly by area (triangles by the square-root parametrisation, disks by the concentric
//! map, spheres uniformly over the whole sphere). The pdf per unit area `p_i/A_i` is turned into
//! a solid-angle estimate: the sample's irradiance per unit cosine is
//! `ke(uv)·|cos θ_light|/(r²·p_i/A_i)`. Emissive surfaces emit from both sides.
//!
//! Refused (a build error naming the object): emissive planes (infinite), emissive objects with a
//! velocity, and emissive spheres or disks under a non-identity instance transform (an ellipse
//! would not be sampled uniformly), and textured `ke` on spheres, disks and boxes (their sample
//! points carry no texture coordinates).

use crate::color::{luminance, Color};
use crate::geometry::Shape;
use crate::instance::Transform;
use crate::light::LightSample;
use crate::material::{EmitSampling, Material, MaterialId, Texture};
use crate::math::{Frame, Vec2, Vec3};
use crate::sampling::sample_uniform_disk_concentric;
use crate::scene::graph::Object;
use crate::scene::{Geometry, ObjectKind, DEFAULT_MATERIAL};

/// One emitting primitive in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A triangle `p0 + b1·e1 + b2·e2` with texture coordinates at its corners.
    Triangle {
        /// First vertex.
        p0: Vec3,
        /// `p1 − p0`.
        e1: Vec3,
        /// `p2 − p0`.
        e2: Vec3,
        /// Texture coordinates of the three vertices.
        uv: [Vec2; 3],
    },
    /// A whole sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A flat disk.
    Disk {
        /// Centre.
        center: Vec3,
        /// Unit normal.
        normal: Vec3,
        /// Radius.
        radius: f32,
    },
}

impl Primitive {
    /// Surface area.
    pub fn area(&self) -> f32 {
        match *self {
            Primitive::Triangle { e1, e2, .. } => 0.5 * e1.cross(e2).length(),
            Primitive::Sphere { radius, .. } => 4.0 * std::f32::consts::PI * radius * radius,
            Primitive::Disk { radius, .. } => std::f32::consts::PI * radius * radius,
        }
    }

    /// Texture coordinates at the primitive's centre (for power weights).
    fn center_uv(&self) -> Vec2 {
        match *self {
            Primitive::Triangle { uv, .. } => (uv[0] + uv[1] + uv[2]) / 3.0,
            _ => Vec2::ZERO,
        }
    }

    /// A point uniform by area, its unit normal and texture coordinates, from `u` in `[0, 1)²`.
    #[inline]
    pub fn sample_point(&self, u: Vec2) -> (Vec3, Vec3, Vec2) {
        match *self {
            Primitive::Triangle { p0, e1, e2, uv } => {
                // square-root parametrisation: uniform by area (Turk 1990; pbrt's
                // `SampleUniformTriangle`)
                let su = u.x.sqrt();
                let b1 = 1.0 - su;
                let b2 = u.y * su;
                let point = p0 + e1 * b1 + e2 * b2;
                let tex = uv[0] * (1.0 - b1 - b2) + uv[1] * b1 + uv[2] * b2;
                (point, e1.cross(e2).normalize_or_zero(), tex)
            }
            Primitive::Sphere { center, radius } => {
                let z = 1.0 - 2.0 * u.x;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let (sin, cos) = (2.0 * std::f32::consts::PI * u.y).sin_cos();
                let normal = Vec3::new(r * cos, r * sin, z);
                (center + normal * radius, normal, Vec2::ZERO)
            }
            Primitive::Disk {
                center,
                normal,
                radius,
            } => {
                let d = sample_uniform_disk_concentric(u) * radius;
                let frame = Frame::from_z(normal);
                (
                    center + frame.to_world(Vec3::new(d.x, d.y, 0.0)),
                    normal,
                    Vec2::ZERO,
                )
            }
        }
    }
}

/// The emitting primitives of one material, with the distribution that picks among them.
#[derive(Clone, Debug, PartialEq)]
pub struct EmitterGroup {
    /// The material every primitive of the group has.
    pub material: MaterialId,
    /// Shadow rays from camera-ray hits (deeper hits send one).
    pub samples: u32,
    primitives: Vec<Primitive>,
    /// Areas of the primitives.
    areas: Vec<f32>,
    /// Cumulative selection probabilities; the last is 1.
    cdf: Vec<f32>,
    /// Total area (for the summary).
    total_area: f64,
}

impl EmitterGroup {
    fn new(material: MaterialId, m: &Material, primitives: Vec<Primitive>) -> Self {
        let areas: Vec<f32> = primitives.iter().map(Primitive::area).collect();
        let mut weights: Vec<f64> = match m.emit_sampling {
            EmitSampling::Area => areas.iter().map(|&a| a as f64).collect(),
            EmitSampling::Power if m.ke.uses_uv() => textured_power(&primitives, &areas, &m.ke),
            EmitSampling::Power => primitives
                .iter()
                .zip(&areas)
                .map(|(p, &a)| a as f64 * luminance(m.ke.evaluate(p.center_uv())).max(0.0) as f64)
                .collect(),
        };
        // a texture black at every centre still emits between them: fall back to area
        if weights.iter().sum::<f64>() <= 0.0 {
            weights = areas.iter().map(|&a| a as f64).collect();
        }
        let total: f64 = weights.iter().sum();
        let mut running = 0.0f64;
        let mut cdf: Vec<f32> = weights
            .iter()
            .map(|w| {
                running += w;
                (running / total) as f32
            })
            .collect();
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        EmitterGroup {
            material,
            samples: m.emit_samples,
            primitives,
            total_area: areas.iter().map(|&a| a as f64).sum(),
            areas,
            cdf,
        }
    }

    /// The primitives, in world space.
    pub fn primitives(&self) -> &[Primitive] {
        &self.primitives
    }

    /// Total emitting area.
    pub fn total_area(&self) -> f64 {
        self.total_area
    }

    /// Picks a primitive with `x` in `[0, 1)`: its index, probability, and `x` re-stretched to
    /// `[0, 1)` inside the chosen interval (so one stratified dimension serves both choices).
    #[inline]
    fn pick(&self, x: f32) -> (usize, f32, f32) {
        let i = self
            .cdf
            .partition_point(|&c| c <= x)
            .min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let p = self.cdf[i] - lo;
        let rest = if p > 0.0 {
            ((x - lo) / p).clamp(0.0, 1.0 - f32::EPSILON / 2.0)
        } else {
            0.0
        };
        (i, p, rest)
    }

    /// Samples the group as seen from `point` with `u` in `[0, 1)²`; `ke` is the group's
    /// material's emitted radiance. `None` when the sample cannot contribute.
    #[inline]
    pub fn sample(&self, point: Vec3, u: Vec2, ke: &Texture) -> Option<LightSample> {
        let (i, p, x) = self.pick(u.x);
        if p <= 0.0 {
            return None;
        }
        let (y, normal, uv) = self.primitives[i].sample_point(Vec2::new(x, u.y));
        let to = y - point;
        let distance_squared = to.length_squared();
        if distance_squared.is_nan() || distance_squared <= 0.0 {
            return None;
        }
        let distance = distance_squared.sqrt();
        let wi = to / distance;
        let cos_light = normal.dot(wi).abs();
        if cos_light <= 0.0 {
            return None;
        }
        // pdf per unit area p/A; per unit solid angle p·r²/(A·cos θ_light)
        let radiance = ke.evaluate(uv) * (cos_light * self.areas[i] / (distance_squared * p));
        Some(LightSample {
            wi,
            distance,
            radiance,
        })
    }
}

/// Share of the mean power that every textured primitive keeps as a floor in its power weight.
const POWER_FLOOR: f64 = 0.1;

/// Power weights of primitives with a textured `ke`: area × the mean luminance of `ke` at the
/// centroid and at the three points halfway from it to the corners, plus [`POWER_FLOOR`] × the
/// area-weighted mean of those luminances. The estimate only steers the choice: the
/// contribution divides the per-point `ke(uv)` by the probability actually used. The floor
/// keeps that probability positive on every primitive, so a texture that is dark at the probe
/// points but bright elsewhere on a triangle is still sampled (no bias), at some variance.
fn textured_power(primitives: &[Primitive], areas: &[f32], ke: &Texture) -> Vec<f64> {
    let probes: Vec<f64> = primitives
        .iter()
        .map(|p| {
            let Primitive::Triangle { uv, .. } = *p else {
                return luminance(ke.evaluate(p.center_uv())).max(0.0) as f64;
            };
            let c = (uv[0] + uv[1] + uv[2]) / 3.0;
            let sum: f64 = [c, (c + uv[0]) * 0.5, (c + uv[1]) * 0.5, (c + uv[2]) * 0.5]
                .iter()
                .map(|&t| luminance(ke.evaluate(t)).max(0.0) as f64)
                .sum();
            sum / 4.0
        })
        .collect();
    let total_area: f64 = areas.iter().map(|&a| a as f64).sum();
    let mean = probes
        .iter()
        .zip(areas)
        .map(|(l, &a)| l * a as f64)
        .sum::<f64>()
        / total_area.max(f64::MIN_POSITIVE);
    probes
        .iter()
        .zip(areas)
        .map(|(l, &a)| a as f64 * (l + POWER_FLOOR * mean))
        .collect()
}

/// Every emitting surface of a scene, grouped by material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Emitters {
    groups: Vec<EmitterGroup>,
}

/// Why an emitter could not be collected: the top-level object index, the key and the message.
pub type EmitterError = (usize, &'static str, String);

impl Emitters {
    /// The groups, ordered by material id.
    pub fn groups(&self) -> &[EmitterGroup] {
        &self.groups
    }

    /// Number of emitting primitives.
    pub fn primitive_count(&self) -> usize {
        self.groups.iter().map(|g| g.primitives.len()).sum()
    }

    /// Walks `objects` (the top level) through `geometries` and collects every primitive whose
    /// resolved material emits.
    pub fn collect(
        objects: &[Object],
        geometries: &[Geometry],
        materials: &[Material],
    ) -> Result<Emitters, EmitterError> {
        if !materials.iter().any(Material::emits) {
            return Ok(Emitters::default());
        }
        let mut per_material: Vec<Vec<Primitive>> = vec![Vec::new(); materials.len()];
        let mut walker = Walker {
            geometries,
            materials,
            out: &mut per_material,
        };
        for (index, object) in objects.iter().enumerate() {
            walker
                .object(object, &Transform::IDENTITY, None)
                .map_err(|(key, message)| (index, key, message))?;
        }
        let groups = per_material
            .into_iter()
            .enumerate()
            .filter(|(_, p)| !p.is_empty())
            .map(|(i, p)| EmitterGroup::new(MaterialId(i as u32), &materials[i], p))
            .collect();
        Ok(Emitters { groups })
    }
}

struct Walker<'a> {
    geometries: &'a [Geometry],
    materials: &'a [Material],
    out: &'a mut Vec<Vec<Primitive>>,
}

type Problem = (&'static str, String);

impl Walker<'_> {
    fn object(
        &mut self,
        object: &Object,
        transform: &Transform,
        outer: Option<MaterialId>,
    ) -> Result<(), Problem> {
        let material = outer.or(object.material);
        let moving = object.velocity != Vec3::ZERO;
        let check_motion = |walker: &Walker, emits: bool| -> Result<(), Problem> {
            if emits && moving {
                let _ = walker;
                return Err((
                    "velocity",
                    "emissive surfaces cannot move (motion blur of emitters is not supported)"
                        .to_string(),
                ));
            }
            Ok(())
        };
        match &object.kind {
            ObjectKind::Shape(shape) => {
                let id = material.unwrap_or(DEFAULT_MATERIAL);
                check_motion(self, self.emits(id))?;
                self.shape(shape, transform, id)
            }
            ObjectKind::Mesh(g) => {
                if moving && self.geometry_emits(*g, material) {
                    check_motion(self, true)?;
                }
                self.geometry(*g, transform, material)
            }
            ObjectKind::Instance {
                geometry,
                transform: inner,
            } => {
                if moving && self.geometry_emits(*geometry, material) {
                    check_motion(self, true)?;
                }
                self.geometry(*geometry, &transform.then_inner(inner), material)
            }
        }
    }

    fn emits(&self, id: MaterialId) -> bool {
        self.materials
            .get(id.0 as usize)
            .is_some_and(Material::emits)
    }

    /// True when anything inside geometry `g` emits under override `outer`.
    fn geometry_emits(&self, g: crate::scene::GeometryId, outer: Option<MaterialId>) -> bool {
        match &self.geometries[g.0 as usize] {
            Geometry::Shape(_, own) | Geometry::Mesh(_, own) => {
                self.emits(outer.or(*own).unwrap_or(DEFAULT_MATERIAL))
            }
            Geometry::Group(set) => set.objects().iter().any(|o| match &o.kind {
                ObjectKind::Shape(_) => {
                    self.emits(outer.or(o.material).unwrap_or(DEFAULT_MATERIAL))
                }
                ObjectKind::Mesh(g) | ObjectKind::Instance { geometry: g, .. } => {
                    self.geometry_emits(*g, outer.or(o.material))
                }
            }),
        }
    }

    fn geometry(
        &mut self,
        g: crate::scene::GeometryId,
        transform: &Transform,
        outer: Option<MaterialId>,
    ) -> Result<(), Problem> {
        match &self.geometries[g.0 as usize] {
            Geometry::Shape(shape, own) => {
                self.shape(shape, transform, outer.or(*own).unwrap_or(DEFAULT_MATERIAL))
            }
            Geometry::Mesh(mesh, own) => {
                let id = outer.or(*own).unwrap_or(DEFAULT_MATERIAL);
                if !self.emits(id) {
                    return Ok(());
                }
                let data = &mesh.data;
                let out = &mut self.out[id.0 as usize];
                out.reserve(data.triangles.len());
                for t in &data.triangles {
                    let p = t.map(|i| transform.point_to_world(data.positions[i as usize]));
                    let uv = match &data.uvs {
                        Some(uvs) => t.map(|i| uvs[i as usize]),
                        None => [Vec2::ZERO; 3],
                    };
                    out.push(triangle(p, uv));
                }
                Ok(())
            }
            Geometry::Group(set) => {
                for object in set.objects() {
                    self.object(object, transform, outer)?;
                }
                Ok(())
            }
        }
    }

    fn shape(
        &mut self,
        shape: &Shape,
        transform: &Transform,
        id: MaterialId,
    ) -> Result<(), Problem> {
        let Some(material) = self.materials.get(id.0 as usize) else {
            return Ok(());
        };
        if !material.emits() {
            return Ok(());
        }
        let textured = material.ke.uses_uv();
        let flat_only = |what: &str| -> Result<(), Problem> {
            if textured {
                return Err((
                    "material",
                    format!(
                        "a textured `ke` is supported on meshes, triangles and quads, not on a {what}"
                    ),
                ));
            }
            Ok(())
        };
        // spheres and disks are sampled as themselves, so they must be flat and untransformed
        let in_place_only = |what: &str| -> Result<(), Problem> {
            flat_only(what)?;
            if !transform.is_identity() {
                return Err((
                    "transform",
                    format!("an emissive {what} cannot be placed by an instance transform"),
                ));
            }
            Ok(())
        };
        let out = &mut self.out[id.0 as usize];
        let w = |p: Vec3| transform.point_to_world(p);
        match shape {
            Shape::Plane(_) => {
                return Err((
                    "material",
                    "an infinite plane cannot emit (give it a quad instead)".to_string(),
                ))
            }
            Shape::Triangle(t) => out.push(triangle(
                t.vertices.map(w),
                [Vec2::ZERO, Vec2::X, Vec2::ONE],
            )),
            Shape::Quad(q) => {
                let c = q.corner;
                let (c1, c2, c12) = (c + q.edge1, c + q.edge2, c + q.edge1 + q.edge2);
                // the quad's texture coordinates run along edge1 and edge2
                out.push(triangle(
                    [w(c), w(c1), w(c12)],
                    [Vec2::ZERO, Vec2::X, Vec2::ONE],
                ));
                out.push(triangle(
                    [w(c), w(c12), w(c2)],
                    [Vec2::ZERO, Vec2::ONE, Vec2::Y],
                ));
            }
            Shape::Box(b) => {
                flat_only("box")?;
                let corner = |i: usize| {
                    w(Vec3::new(
                        if i & 1 == 0 { b.min.x } else { b.max.x },
                        if i & 2 == 0 { b.min.y } else { b.max.y },
                        if i & 4 == 0 { b.min.z } else { b.max.z },
                    ))
                };
                // six faces as corner quadruples (winding is irrelevant: emitters are two-sided)
                for face in [
                    [0, 1, 3, 2],
                    [4, 5, 7, 6],
                    [0, 1, 5, 4],
                    [2, 3, 7, 6],
                    [0, 2, 6, 4],
                    [1, 3, 7, 5],
                ] {
                    let [a, b2, c, d] = face.map(corner);
                    out.push(triangle([a, b2, c], [Vec2::ZERO; 3]));
                    out.push(triangle([a, c, d], [Vec2::ZERO; 3]));
                }
            }
            Shape::Sphere(s) => {
                in_place_only("sphere")?;
                out.push(Primitive::Sphere {
                    center: s.center,
                    radius: s.radius,
                });
            }
            Shape::Disk(d) => {
                in_place_only("disk")?;
                out.push(Primitive::Disk {
                    center: d.center,
                    normal: d.normal,
                    radius: d.radius,
                });
            }
        }
        Ok(())
    }
}

fn triangle(p: [Vec3; 3], uv: [Vec2; 3]) -> Primitive {
    Primitive::Triangle {
        p0: p[0],
        e1: p[1] - p[0],
        e2: p[2] - p[0],
        uv,
    }
}

/// Radiance an emissive surface adds to the ray that hits it (zero for other materials).
#[inline]
pub fn emitted(material: &Material, uv: Vec2) -> Color {
    material.ke.evaluate(uv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square(ke: Color, sampling: EmitSampling) -> (EmitterGroup, Material) {
        let m = Material {
            ke: Texture::Constant(ke),
            emit_sampling: sampling,
            ..Material::default()
        };
        let prims = vec![
            triangle(
                [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)],
                [Vec2::ZERO; 3],
            ),
            triangle(
                [Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
                [Vec2::ZERO; 3],
            ),
        ];
        (EmitterGroup::new(MaterialId(1), &m, prims), m)
    }

    #[test]
    fn triangle_points_are_uniform_by_area() {
        // the mean of uniform points on a triangle is its centroid
        let t = triangle(
            [
                Vec3::ZERO,
                Vec3::new(4.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
            [Vec2::ZERO; 3],
        );
        let n = 256;
        let mut mean = Vec3::ZERO;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let (p, normal, _) = t.sample_point(u);
                assert!(p.x >= -1e-6 && p.y >= -1e-6 && p.x / 4.0 + p.y / 2.0 <= 1.0 + 1e-5);
                assert_eq!(normal, Vec3::Z);
                mean += p;
            }
        }
        mean /= (n * n) as f32;
        assert!(
            (mean - Vec3::new(4.0 / 3.0, 2.0 / 3.0, 0.0)).length() < 1e-3,
            "{mean}"
        );
    }

    #[test]
    fn far_square_gives_l_a_cos_over_r_squared() {
        // a unit square of radiance L at distance 100 straight above: E ≈ L·A/r² (cos = 1 at both ends)
        let (group, m) = unit_square(Color::splat(2.0), EmitSampling::Area);
        let point = Vec3::new(0.5, 0.5, -100.0);
        let n = 64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let s = group.sample(point, u, &m.ke).unwrap();
                sum += s.radiance.x * s.wi.z;
            }
        }
        let e = sum / (n * n) as f32;
        let expected = 2.0 * 1.0 / (100.0f32 * 100.0);
        assert!((e - expected).abs() < 1e-3 * expected, "{e} vs {expected}");
    }

    #[test]
    fn power_sampling_prefers_bright_primitives_and_keeps_the_mean() {
        // two triangles of a checker: the power CDF follows luminance, the estimate does not move
        let m = Material {
            ke: Texture::Checker {
                even: Color::splat(9.0),
                odd: Color::splat(1.0),
                size: 1.0,
            },
            emit_sampling: EmitSampling::Power,
            ..Material::default()
        };
        let uv_a = [Vec2::splat(0.1), Vec2::new(0.4, 0.1), Vec2::new(0.1, 0.4)];
        let uv_b = uv_a.map(|v| v + Vec2::X);
        let prims = vec![
            triangle([Vec3::ZERO, Vec3::X, Vec3::Y], uv_a),
            triangle(
                [
                    Vec3::new(2.0, 0.0, 0.0),
                    Vec3::new(3.0, 0.0, 0.0),
                    Vec3::new(2.0, 1.0, 0.0),
                ],
                uv_b,
            ),
        ];
        let power = EmitterGroup::new(MaterialId(1), &m, prims.clone());
        // probes 9 and 1, mean 5, floor 0.5: (9.5, 1.5) of 11
        assert!((power.cdf[0] - 9.5 / 11.0).abs() < 1e-5, "{:?}", power.cdf);
        let area = EmitterGroup::new(
            MaterialId(1),
            &Material {
                emit_sampling: EmitSampling::Area,
                ..m.clone()
            },
            prims,
        );
        assert!((area.cdf[0] - 0.5).abs() < 1e-6);
        let point = Vec3::new(1.5, 0.3, -2.0);
        let estimate = |g: &EmitterGroup| {
            let n = 200;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                    if let Some(s) = g.sample(point, u, &m.ke) {
                        sum += (s.radiance.x * s.wi.z) as f64;
                    }
                }
            }
            sum / (n * n) as f64
        };
        let (a, p) = (estimate(&area), estimate(&power));
        assert!((a - p).abs() < 2e-3 * a, "area {a}, power {p}");
    }

    #[test]
    fn disk_and_sphere_areas() {
        let d = Primitive::Disk {
            center: Vec3::ZERO,
            normal: Vec3::Z,
            radius: 2.0,
        };
        assert!((d.area() - 4.0 * std::f32::consts::PI).abs() < 1e-5);
        let (p, n, _) = d.sample_point(Vec2::new(0.9, 0.3));
        assert!(p.length() <= 2.0 + 1e-5 && p.z.abs() < 1e-6 && n == Vec3::Z);
        let s = Primitive::Sphere {
            center: Vec3::ONE,
            radius: 3.0,
        };
        let (p, n, _) = s.sample_point(Vec2::new(0.2, 0.7));
        assert!(((p - Vec3::ONE).length() - 3.0).abs() < 1e-5);
        assert!((n.length() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn a_textured_primitive_dark_at_its_probes_keeps_a_positive_probability() {
        // the second triangle's probes all read the checker's black: the floor still picks it
        let m = Material {
            ke: Texture::Checker {
                even: Color::splat(9.0),
                odd: Color::ZERO,
                size: 1.0,
            },
            emit_sampling: EmitSampling::Power,
            ..Material::default()
        };
        let uv_a = [Vec2::splat(0.1), Vec2::new(0.4, 0.1), Vec2::new(0.1, 0.4)];
        let uv_b = uv_a.map(|v| v + Vec2::X);
        let prims = vec![
            triangle([Vec3::ZERO, Vec3::X, Vec3::Y], uv_a),
            triangle(
                [Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0)],
                uv_b,
            ),
        ];
        let g = EmitterGroup::new(MaterialId(1), &m, prims);
        // weights 0.5·(9 + 0.1·4.5) and 0.5·(0 + 0.1·4.5)
        assert!((g.cdf[0] - 9.45 / 9.9).abs() < 1e-5, "{:?}", g.cdf);
        let (i, p, _) = g.pick(0.99);
        assert_eq!(i, 1);
        assert!((p - 0.45 / 9.9).abs() < 1e-5, "{p}");
    }
}
