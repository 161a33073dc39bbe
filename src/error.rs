//! The library's error types. Scene errors name the file, the line and column or the key path,
//! and what was expected.

use std::path::PathBuf;

/// A problem with a scene description.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error("{path}: cannot read the scene file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// TOML syntax, a wrong type, an unknown or missing key.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A value that parses but makes no sense (a negative radius, an unknown material name).
    #[error("{path}{location}: {key}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// `:line:column` of the enclosing table, when known, else empty.
        location: String,
        /// Key path, e.g. `objects[2].radius`.
        key: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A mesh file referenced by the scene could not be loaded.
    #[error("{}: {key}: {source}", path.display())]
    Mesh {
        /// The scene file.
        path: PathBuf,
        /// Key path of the object that names the mesh.
        key: String,
        /// Why the mesh could not be loaded (its message names the mesh file and line); boxed to
        /// keep every `Result<_, SceneError>` small.
        #[source]
        source: Box<crate::mesh_io::MeshError>,
    },
    /// A glTF file referenced by the scene could not be imported.
    #[error("{}: {key}: {source}", path.display())]
    Gltf {
        /// The scene file.
        path: PathBuf,
        /// Key path of the table that names the glTF file.
        key: String,
        /// Why the file could not be imported (its message names the glTF file and JSON path).
        #[source]
        source: Box<crate::scene_file::gltf::GltfError>,
    },
    /// A scene assembled through [`crate::scene::SceneBuilder`] that fails one of its checks
    /// (every importer's scene goes through them; the TOML reader maps them back to its keys).
    #[error("{element}: {key}: {message}")]
    Build {
        /// Which material, light, object, geometry, the camera or the settings.
        element: SceneElement,
        /// The field at fault, e.g. `radius` or `material`.
        key: String,
        /// What is wrong and what is expected.
        message: String,
    },
}

/// The part of a [`crate::scene::SceneBuilder`] that a [`SceneError::Build`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SceneElement {
    /// The render settings.
    Settings,
    /// The camera.
    Camera,
    /// Material `i` (index 0 is the default grey).
    Material(usize),
    /// Light `i`, in the order added.
    Light(usize),
    /// Top-level object `i`, in the order added (area-light emitters count too).
    Object(usize),
    /// Geometry `i` (a [`crate::scene::GeometryId`]).
    Geometry(usize),
    /// Object `index` of the group that is geometry `geometry`.
    GroupObject {
        /// The group's geometry index.
        geometry: usize,
        /// The object's index inside the group.
        index: usize,
    },
}

impl std::fmt::Display for SceneElement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SceneElement::Settings => write!(f, "settings"),
            SceneElement::Camera => write!(f, "camera"),
            SceneElement::Material(i) => write!(f, "material {i}"),
            SceneElement::Light(i) => write!(f, "light {i}"),
            SceneElement::Object(i) => write!(f, "object {i}"),
            SceneElement::Geometry(i) => write!(f, "geometry {i}"),
            SceneElement::GroupObject { geometry, index } => {
                write!(f, "geometry {geometry}, object {index}")
            }
        }
    }
}

/// Converts a byte offset in `source` to a 1-based (line, column).
pub fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_map_to_lines_and_columns() {
        let s = "a = 1\nbb = 2\n";
        assert_eq!(line_column(s, 0), (1, 1));
        assert_eq!(line_column(s, 6), (2, 1));
        assert_eq!(line_column(s, 9), (2, 4));
        assert_eq!(line_column(s, 1000), (3, 1));
    }
}
