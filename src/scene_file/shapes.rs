//! The analytic shapes of `[[objects]]` and `[geometry.NAME]` (plane, sphere, triangle, box,
//! quad, disk), with the checks that refuse degenerate or overflowing ones.

use super::schema::{ObjectTable, Triple};
use super::{Loader, Result};
use crate::geometry::{AxisBox, Disk, Plane, Quad, Shape, Sphere, Triangle};
use crate::math::Vec3;

pub(super) const PARALLELOGRAM_AREA: &str =
    "edge1 and edge2 must span a parallelogram of non-zero area";

impl Loader<'_> {
    pub(super) fn shape<'o>(
        &self,
        key: &str,
        o: &'o ObjectTable,
        span: Option<std::ops::Range<usize>>,
    ) -> Result<Option<(Shape, Option<&'o String>, Vec3)>> {
        let k = |f: &str| format!("{key}.{f}");
        let velocity = |v: &Option<Triple>| -> Result<Vec3> {
            v.map_or(Ok(Vec3::ZERO), |v| {
                self.vector(span.clone(), &k("velocity"), v)
            })
        };
        Ok(Some(match o {
            ObjectTable::Plane {
                point,
                normal,
                material,
                velocity: v,
            } => (
                Shape::Plane(Plane {
                    point: self.point(span.clone(), &k("point"), *point)?,
                    normal: self.direction(span.clone(), &k("normal"), *normal)?,
                }),
                material.as_ref(),
                velocity(v)?,
            ),
            ObjectTable::Sphere {
                center,
                radius,
                material,
                velocity: v,
            } => (
                Shape::Sphere(Sphere {
                    center: self.point(span.clone(), &k("center"), *center)?,
                    radius: self.positive(span.clone(), &k("radius"), *radius)?,
                }),
                material.as_ref(),
                velocity(v)?,
            ),
            ObjectTable::Triangle {
                vertices,
                material,
                velocity: v,
            } => {
                let mut p = [Vec3::ZERO; 3];
                for (i, vertex) in vertices.iter().enumerate() {
                    p[i] = self.point(span.clone(), &format!("{key}.vertices[{i}]"), *vertex)?;
                }
                let triangle = Triangle { vertices: p };
                self.area_check(
                    span.clone(),
                    &k("vertices"),
                    triangle.double_area(),
                    "the triangle is degenerate (zero area)",
                )?;
                (Shape::Triangle(triangle), material.as_ref(), velocity(v)?)
            }
            ObjectTable::Box {
                min,
                max,
                material,
                velocity: v,
            } => {
                let (lo, hi) = (
                    self.point(span.clone(), &k("min"), *min)?,
                    self.point(span.clone(), &k("max"), *max)?,
                );
                if !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z) {
                    return Err(self.invalid(
                        span,
                        k("max"),
                        format!("must exceed min on every axis (min = {min:?}, max = {max:?})"),
                    ));
                }
                (
                    Shape::Box(AxisBox { min: lo, max: hi }),
                    material.as_ref(),
                    velocity(v)?,
                )
            }
            ObjectTable::Quad {
                corner,
                edge1,
                edge2,
                material,
                velocity: v,
            } => {
                let q = Quad {
                    corner: self.point(span.clone(), &k("corner"), *corner)?,
                    edge1: self.vector(span.clone(), &k("edge1"), *edge1)?,
                    edge2: self.vector(span.clone(), &k("edge2"), *edge2)?,
                };
                self.area_check(span.clone(), &k("edge2"), q.area(), PARALLELOGRAM_AREA)?;
                (Shape::Quad(q), material.as_ref(), velocity(v)?)
            }
            ObjectTable::Disk {
                center,
                normal,
                radius,
                material,
                velocity: v,
            } => (
                Shape::Disk(Disk {
                    center: self.point(span.clone(), &k("center"), *center)?,
                    normal: self.direction(span.clone(), &k("normal"), *normal)?,
                    radius: self.positive(span.clone(), &k("radius"), *radius)?,
                }),
                material.as_ref(),
                velocity(v)?,
            ),
            ObjectTable::Mesh { .. }
            | ObjectTable::Gltf { .. }
            | ObjectTable::Instance { .. }
            | ObjectTable::Group { .. } => return Ok(None),
        }))
    }

    /// Refuses a zero area (degenerate) and an area that overflows `f32` (NaN or infinite, which
    /// would poison every later computation on the shape).
    pub(super) fn area_check(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        area: f32,
        degenerate: &str,
    ) -> Result<()> {
        if area.is_finite() && area > 0.0 {
            return Ok(());
        }
        let message = if area == 0.0 {
            degenerate.to_string()
        } else {
            "the shape is too large: its area overflows 32-bit floats (keep coordinates within about ±1e19)"
                .to_string()
        };
        Err(self.invalid(span, key, message))
    }
}
