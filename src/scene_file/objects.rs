//! Objects, meshes, instances and groups: resolving `[geometry.NAME]` references (with cycle and
//! depth checks), loading mesh files once, and building transforms.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::PathBuf;

use glam::{Mat4, Quat};
use toml::Spanned;

use super::schema::{ObjectTable, ScaleValue, TransformOp};
use super::{Loader, Result};
use crate::color::Color;
use crate::error::{SceneElement, SceneError};
use crate::instance::Transform;
use crate::material::MaterialId;
use crate::math::Vec3;
use crate::mesh_io::{load_mesh, LoadOptions};
use crate::scene::{
    GeometryDraft, GeometryId, Object, ObjectKind, SceneBuilder, MAX_INSTANCE_DEPTH,
};

/// Resolution state for geometry references.
pub(super) struct Objects<'f> {
    tables: &'f BTreeMap<String, Spanned<ObjectTable>>,
    resolved: HashMap<String, GeometryId>,
    in_progress: Vec<String>,
    meshes: HashMap<(PathBuf, bool, bool), (GeometryId, bool)>,
}

impl<'f> Objects<'f> {
    pub(super) fn new(tables: &'f BTreeMap<String, Spanned<ObjectTable>>) -> Self {
        Objects {
            tables,
            resolved: HashMap::new(),
            in_progress: Vec::new(),
            meshes: HashMap::new(),
        }
    }
}

type Span = Option<Range<usize>>;

impl Loader<'_> {
    /// The material id for an optional name.
    pub(super) fn material_id(
        &self,
        key: &str,
        name: Option<&String>,
        span: Span,
    ) -> Result<Option<MaterialId>> {
        let Some(name) = name else { return Ok(None) };
        let materials = self.materials.borrow();
        match materials.get(name) {
            Some(id) => Ok(Some(*id)),
            None => {
                let known = if materials.is_empty() {
                    "none are defined".to_string()
                } else {
                    format!(
                        "defined: {}",
                        materials.keys().cloned().collect::<Vec<_>>().join(", ")
                    )
                };
                Err(self.invalid(
                    span,
                    format!("{key}.material"),
                    format!("unknown material `{name}` ({known})"),
                ))
            }
        }
    }

    /// Records the key of a group; a group made for one `[geometry.NAME]` object (to give it
    /// motion or a material) is that object itself.
    fn record_group(&self, id: GeometryId, key: &str, span: Span, single: bool) {
        let geometry = id.0 as usize;
        self.record(SceneElement::Geometry(geometry), key, span.clone());
        if single {
            self.record(SceneElement::GroupObject { geometry, index: 0 }, key, span);
        }
    }

    /// An object as placed in `[[objects]]` or in a group's `objects`.
    pub(super) fn placed_object(
        &self,
        key: &str,
        table: &ObjectTable,
        span: Span,
        objects: &mut Objects,
        builder: &mut SceneBuilder,
        depth: usize,
    ) -> Result<Object> {
        if let Some((shape, material, velocity)) = self.shape(key, table, span.clone())? {
            let material = self.material_id(key, material, span)?;
            return Ok(Object {
                kind: ObjectKind::Shape(shape),
                material,
                velocity,
                emission: Color::ZERO,
            });
        }
        let k = |f: &str| format!("{key}.{f}");
        let mut single_mesh = false;
        let (kind_geometry, material, velocity, transform, matrix) = match table {
            ObjectTable::Mesh {
                file,
                smooth,
                material,
                velocity,
                transform,
                matrix,
            } => (
                {
                    // the file's own (MTL) materials only when the TOML names none
                    let (id, single) = self.mesh(
                        key,
                        file,
                        smooth.unwrap_or(false),
                        material.is_none(),
                        span.clone(),
                        objects,
                        builder,
                    )?;
                    single_mesh = single;
                    id
                },
                material,
                velocity,
                transform,
                matrix,
            ),
            ObjectTable::Instance {
                geometry,
                material,
                velocity,
                transform,
                matrix,
            } => (
                self.geometry(key, geometry, span.clone(), objects, builder, depth + 1)?,
                material,
                velocity,
                transform,
                matrix,
            ),
            ObjectTable::Gltf {
                file,
                scene,
                material,
                velocity,
                transform,
                matrix,
            } => (
                self.gltf_geometry(key, file, *scene, builder)?,
                material,
                velocity,
                transform,
                matrix,
            ),
            ObjectTable::Group {
                objects: members,
                material,
                velocity,
                transform,
                matrix,
            } => {
                if depth + 1 > MAX_INSTANCE_DEPTH {
                    return Err(self.invalid(
                        span,
                        key,
                        format!("groups are nested more than {MAX_INSTANCE_DEPTH} deep"),
                    ));
                }
                let mut placed = Vec::with_capacity(members.len());
                for (j, member) in members.iter().enumerate() {
                    placed.push(self.placed_object(
                        &format!("{key}.objects[{j}]"),
                        member,
                        span.clone(),
                        objects,
                        builder,
                        depth + 1,
                    )?);
                }
                let id = builder.add_geometry(GeometryDraft::Group(placed));
                self.record_group(id, key, span.clone(), false);
                (id, material, velocity, transform, matrix)
            }
            _ => unreachable!("shapes are handled above"),
        };
        let material = self.material_id(key, material.as_ref(), span.clone())?;
        let velocity = velocity.map_or(Ok(Vec3::ZERO), |v| {
            self.vector(span.clone(), &k("velocity"), v)
        })?;
        let transform = self.transform(key, transform.as_deref(), matrix.as_ref(), span)?;
        let kind = if transform.is_identity() && single_mesh {
            ObjectKind::Mesh(kind_geometry)
        } else {
            ObjectKind::Instance {
                geometry: kind_geometry,
                transform,
            }
        };
        Ok(Object {
            kind,
            material,
            velocity,
            emission: Color::ZERO,
        })
    }

    /// The id of `[geometry.NAME]`, building it (and what it refers to) on first use.
    fn geometry(
        &self,
        key: &str,
        name: &str,
        span: Span,
        objects: &mut Objects,
        builder: &mut SceneBuilder,
        depth: usize,
    ) -> Result<GeometryId> {
        if let Some(id) = objects.resolved.get(name) {
            return Ok(*id);
        }
        if let Some(start) = objects.in_progress.iter().position(|n| n == name) {
            let cycle: Vec<&str> = objects.in_progress[start..]
                .iter()
                .map(String::as_str)
                .chain([name])
                .collect();
            return Err(self.invalid(
                span,
                format!("{key}.geometry"),
                format!("instancing cycle: {}", cycle.join(" → ")),
            ));
        }
        let Some(table) = objects.tables.get(name) else {
            let known = if objects.tables.is_empty() {
                "none are defined".to_string()
            } else {
                format!(
                    "defined: {}",
                    objects
                        .tables
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            return Err(self.invalid(
                span,
                format!("{key}.geometry"),
                format!("unknown geometry `{name}` ({known})"),
            ));
        };
        if depth > MAX_INSTANCE_DEPTH {
            return Err(self.invalid(
                span,
                format!("{key}.geometry"),
                format!("instances are nested more than {MAX_INSTANCE_DEPTH} deep"),
            ));
        }
        objects.in_progress.push(name.to_string());
        let gkey = format!("geometry.{name}");
        let gspan = Some(table.span());
        let id = match self.shape(&gkey, table.get_ref(), gspan.clone())? {
            Some((shape, material, velocity)) => {
                let material = self.material_id(&gkey, material, gspan.clone())?;
                if velocity == Vec3::ZERO {
                    let id = builder.add_geometry(GeometryDraft::Shape(shape, material));
                    self.record(SceneElement::Geometry(id.0 as usize), &gkey, gspan.clone());
                    id
                } else {
                    let object = Object {
                        kind: ObjectKind::Shape(shape),
                        material,
                        velocity,
                        emission: Color::ZERO,
                    };
                    let id = builder.add_geometry(GeometryDraft::Group(vec![object]));
                    self.record_group(id, &gkey, gspan.clone(), true);
                    id
                }
            }
            None => {
                let object = self.placed_object(
                    &gkey,
                    table.get_ref(),
                    gspan.clone(),
                    objects,
                    builder,
                    depth,
                )?;
                let plain = object.material.is_none() && object.velocity == Vec3::ZERO;
                match object.kind {
                    ObjectKind::Mesh(mesh) if plain => mesh,
                    ObjectKind::Instance {
                        geometry,
                        transform,
                    } if plain && transform.is_identity() => geometry,
                    _ => {
                        let id = builder.add_geometry(GeometryDraft::Group(vec![object]));
                        self.record_group(id, &gkey, gspan, true);
                        id
                    }
                }
            }
        };
        objects.in_progress.pop();
        objects.resolved.insert(name.to_string(), id);
        Ok(id)
    }

    /// Loads a mesh file once per (path, smooth, materials). With `file_materials`, an OBJ's
    /// `usemtl` materials are read (see `obj_materials`); the second value is false when the
    /// geometry is then a group of meshes rather than one mesh.
    #[allow(clippy::too_many_arguments)]
    fn mesh(
        &self,
        key: &str,
        file: &str,
        smooth: bool,
        file_materials: bool,
        span: Span,
        objects: &mut Objects,
        builder: &mut SceneBuilder,
    ) -> Result<(GeometryId, bool)> {
        let base = self
            .path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let path = base.join(file);
        let cache_key = (path.clone(), smooth, file_materials);
        if let Some(found) = objects.meshes.get(&cache_key) {
            return Ok(*found);
        }
        let mesh_error = |e| SceneError::Mesh {
            path: self.path.clone(),
            key: format!("{key}.file"),
            source: Box::new(e),
        };
        let mut loaded = load_mesh(&path, &LoadOptions { smooth }).map_err(mesh_error)?;
        builder.warnings.append(&mut loaded.warnings);
        let uses_materials = loaded
            .materials
            .as_ref()
            .is_some_and(|m| !m.names.is_empty());
        let found = if file_materials && uses_materials {
            self.obj_with_materials(&path, loaded, key, span, builder)
                .map_err(mesh_error)?
        } else {
            let id = builder.add_geometry(GeometryDraft::Mesh(loaded.mesh, None));
            self.record(
                SceneElement::Geometry(id.0 as usize),
                &format!("{key}.file"),
                span,
            );
            (id, true)
        };
        objects.meshes.insert(cache_key, found);
        Ok(found)
    }

    /// A glTF file's scene as one group geometry (its lights are not placed: a geometry may be
    /// instanced many times; see docs/gltf.md).
    fn gltf_geometry(
        &self,
        key: &str,
        file: &str,
        scene: Option<usize>,
        builder: &mut SceneBuilder,
    ) -> Result<GeometryId> {
        let base = self
            .path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let path = base.join(file);
        let imported = crate::scene_file::gltf::import(&path, scene, builder).map_err(|e| {
            SceneError::Gltf {
                path: self.path.clone(),
                key: format!("{key}.file"),
                source: Box::new(e),
            }
        })?;
        if !imported.lights.is_empty() {
            builder.warnings.push(format!(
                "{}: {} lights of the glTF file are not placed (a geometry's lights are ignored)",
                path.display(),
                imported.lights.len()
            ));
        }
        imported
            .into_group(builder)
            .ok_or_else(|| SceneError::Gltf {
                path: self.path.clone(),
                key: format!("{key}.file"),
                source: Box::new(crate::scene_file::gltf::GltfError {
                    path: path.clone(),
                    key: "scene".into(),
                    message: "the glTF scene draws no triangles".into(),
                }),
            })
    }

    /// The object-to-world transform of `transform = [...]` (applied in order) or `matrix = [...]`.
    fn transform(
        &self,
        key: &str,
        ops: Option<&[TransformOp]>,
        matrix: Option<&[[f32; 4]; 4]>,
        span: Span,
    ) -> Result<Transform> {
        let k = |f: &str| format!("{key}.{f}");
        let composed = match (ops, matrix) {
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    span,
                    k("matrix"),
                    "give either `transform` or `matrix`, not both",
                ))
            }
            (None, None) => return Ok(Transform::IDENTITY),
            (None, Some(m)) => self.matrix(&k("matrix"), m, span.clone())?,
            (Some(ops), None) => {
                let mut m = Mat4::IDENTITY;
                for (i, op) in ops.iter().enumerate() {
                    m = self.transform_op(&format!("{key}.transform[{i}]"), op, span.clone())? * m;
                }
                m
            }
        };
        let which = if matrix.is_some() {
            k("matrix")
        } else {
            k("transform")
        };
        Transform::from_mat4(composed).ok_or_else(|| {
            // say which of from_mat4's conditions failed
            let determinant = composed.determinant();
            let message = if composed.row(3) != glam::Vec4::W {
                "the matrix is not affine: its last row must be [0, 0, 0, 1]".to_string()
            } else if !composed.is_finite() || !determinant.is_finite() {
                "the transform is too large: its entries or determinant overflow 32-bit floats"
                    .to_string()
            } else {
                format!(
                    "the transform is singular or nearly so (it flattens space): its determinant \
                     {determinant:e} must be at least 1e-12 in magnitude"
                )
            };
            self.invalid(span, which, message)
        })
    }

    fn transform_op(&self, key: &str, op: &TransformOp, span: Span) -> Result<Mat4> {
        let given = op.scale.is_some() as u8
            + op.rotate.is_some() as u8
            + op.translate.is_some() as u8
            + op.matrix.is_some() as u8;
        if given != 1 {
            return Err(self.invalid(
                span,
                key,
                "each step must have exactly one of `scale`, `rotate`, `translate`, `matrix`",
            ));
        }
        if let Some(scale) = op.scale {
            let s = match scale {
                ScaleValue::Uniform(f) => Vec3::splat(f),
                ScaleValue::PerAxis(v) => Vec3::from_array(v),
            };
            if !s.is_finite() || s.x == 0.0 || s.y == 0.0 || s.z == 0.0 {
                return Err(self.invalid(
                    span,
                    format!("{key}.scale"),
                    "scale factors must be finite and non-zero",
                ));
            }
            return Ok(Mat4::from_scale(s));
        }
        if let Some(rotation) = &op.rotate {
            let axis =
                self.direction(span.clone(), &format!("{key}.rotate.axis"), rotation.axis)?;
            if !rotation.degrees.is_finite() {
                return Err(self.invalid(span, format!("{key}.rotate.degrees"), "must be finite"));
            }
            return Ok(Mat4::from_quat(Quat::from_axis_angle(
                axis,
                rotation.degrees.to_radians(),
            )));
        }
        if let Some(t) = op.translate {
            return Ok(Mat4::from_translation(self.vector(
                span,
                &format!("{key}.translate"),
                t,
            )?));
        }
        let m = op.matrix.as_ref().expect("one key is present");
        self.matrix(&format!("{key}.matrix"), m, span)
    }

    fn matrix(&self, key: &str, rows: &[[f32; 4]; 4], span: Span) -> Result<Mat4> {
        if rows.iter().flatten().any(|v| !v.is_finite()) {
            return Err(self.invalid(span, key, "matrix entries must be finite"));
        }
        // rows are given row-major; glam stores columns
        Ok(Mat4::from_cols_array_2d(rows).transpose())
    }
}
