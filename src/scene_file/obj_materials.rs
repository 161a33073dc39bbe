//! OBJ materials in a scene: an OBJ mesh whose faces `usemtl` materials becomes one mesh per
//! material, placed together in one group (as glTF primitives are), each mesh with its MTL
//! material mapped by [`crate::mesh_io::mtl`]. A TOML `material` on the object skips all this
//! (the caller loads the file as one mesh), and an instance's material overrides the group's.

use std::collections::HashMap;
use std::path::Path;

use super::Loader;
use crate::color::Color;
use crate::error::SceneElement;
use crate::mesh_io::mtl::{parse_mtl, MtlMaterial};
use crate::mesh_io::{LoadedMesh, MeshError, MeshLocation};
use crate::scene::{GeometryDraft, GeometryId, Object, ObjectKind, SceneBuilder};
use crate::texture::ColorSpace;

type Span = Option<std::ops::Range<usize>>;

fn at_line(path: &Path, line: usize, message: String) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        location: MeshLocation::Line(line),
        message,
    }
}

impl Loader<'_> {
    /// Adds the meshes of `loaded` (read from `obj`) with their MTL materials and returns the
    /// geometry to place: the mesh itself when every face has one material (`true`), else a
    /// group of one mesh per material (`false`). `key`/`span` locate builder errors.
    pub(super) fn obj_with_materials(
        &self,
        obj: &Path,
        loaded: LoadedMesh,
        key: &str,
        span: Span,
        builder: &mut SceneBuilder,
    ) -> Result<(GeometryId, bool), MeshError> {
        let uses = loaded.materials.clone().unwrap_or_default();
        let folder = obj.parent().unwrap_or(Path::new(""));
        let mut library: HashMap<String, MtlMaterial> = HashMap::new();
        for (file, line) in &uses.libraries {
            let mtl = folder.join(file);
            let bytes = std::fs::read(&mtl).map_err(|e| {
                at_line(
                    obj,
                    *line,
                    format!("cannot read material library {}: {e}", mtl.display()),
                )
            })?;
            for material in parse_mtl(&bytes, &mtl, &mut builder.warnings)? {
                // the first definition wins, as in most readers
                library.entry(material.name.clone()).or_insert(material);
            }
        }
        let mut ids = Vec::with_capacity(uses.names.len());
        for (name, line) in &uses.names {
            let Some(material) = library.get(name) else {
                let libraries = if uses.libraries.is_empty() {
                    "the file has no 'mtllib'".to_string()
                } else {
                    let files: Vec<&str> = uses.libraries.iter().map(|(f, _)| f.as_str()).collect();
                    format!("not defined in {}", files.join(", "))
                };
                return Err(at_line(
                    obj,
                    *line,
                    format!("usemtl '{name}': unknown material ({libraries})"),
                ));
            };
            let mut image = |path: &Path, line: usize| {
                self.cached_image(path, ColorSpace::Srgb)
                    .map_err(|message| at_line(&material.library, line, message))
            };
            let mapped = material.to_material(&mut image)?;
            ids.push(builder.add_material(mapped));
        }
        let record = |id: GeometryId| {
            self.record(
                SceneElement::Geometry(id.0 as usize),
                &format!("{key}.file"),
                span.clone(),
            )
        };
        let parts = loaded.split_by_material();
        if let [(material, _)] = parts.as_slice() {
            let material = material.map(|i| ids[i]);
            let mesh = parts.into_iter().next().expect("one part").1;
            let id = builder.add_geometry(GeometryDraft::Mesh(mesh, material));
            record(id);
            return Ok((id, true));
        }
        let mut objects = Vec::with_capacity(parts.len());
        for (material, mesh) in parts {
            let id = builder.add_geometry(GeometryDraft::Mesh(mesh, material.map(|i| ids[i])));
            record(id);
            objects.push(Object {
                kind: ObjectKind::Mesh(id),
                material: None,
                velocity: crate::math::Vec3::ZERO,
                emission: Color::ZERO,
            });
        }
        let group = builder.add_geometry(GeometryDraft::Group(objects));
        record(group);
        Ok((group, false))
    }
}
