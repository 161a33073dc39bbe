//! The files a scene file reads besides itself (meshes, glTF files, image textures and the
//! environment map), for tools that must ship a scene
//! with everything it needs, such as `glint plan`'s `inputs`.
//!
//! It reads the TOML on its own, as plain tables, rather than from the loader, so that it stays a
//! small separate pass: call it on a scene that has already loaded (the loader's errors are the
//! ones to report). It collects the string value of every `file` key in `[[objects]]`,
//! `[geometry.*]` and `[materials.*]` tables (image textures), at any depth (group members
//! included), and `[environment] file`; a new key that names a file must be added here.
//!
//! A glTF file (a `type = "gltf"` geometry, which `[camera] from` also names) brings its own
//! dependencies: the external buffers and images its JSON names by relative URI (resolved
//! against the glTF file's folder; `data:` URIs are inside the file and skipped). They are listed
//! right after the glTF file, relative to the scene's folder like it. An OBJ mesh's `mtllib`
//! libraries and the images they map are listed the same way.

use std::path::{Component, Path, PathBuf};

use crate::error::SceneError;

/// The files the scene text `source` (read from `path`) references, each once in order of first
/// mention, as written in the scene but normalised (`a/./b` → `a/b`, `a/../b` → `b`): relative to
/// the scene's folder (possibly starting with `..`), or absolute.
pub fn referenced_files(source: &str, path: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let document: toml::Table = toml::from_str(source).map_err(|e| {
        let (line, column) = e
            .span()
            .map_or((1, 1), |s| crate::error::line_column(source, s.start));
        SceneError::Parse {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().trim_end().to_string(),
        }
    })?;
    let mut found = Vec::new();
    for key in ["objects", "geometry", "materials", "environment"] {
        if let Some(value) = document.get(key) {
            collect(value, &mut found);
        }
    }
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut out: Vec<PathBuf> = Vec::new();
    for file in found {
        let normalised = normalise(Path::new(&file));
        let gltf = crate::scene_file::gltf::is_gltf_path(&normalised);
        let obj = crate::mesh_io::MeshFormat::from_path(&normalised)
            == Some(crate::mesh_io::MeshFormat::Obj);
        push_once(&mut out, normalised.clone());
        if gltf || obj {
            let dependencies = if gltf {
                gltf_dependencies(&folder.join(&normalised))
            } else {
                // an OBJ's MTL libraries and their images
                crate::mesh_io::mtl::obj_dependencies(&folder.join(&normalised))
            };
            // relative to the scene's folder, like the file's own entry
            for dependency in dependencies {
                let relative = normalised
                    .parent()
                    .unwrap_or(Path::new(""))
                    .join(dependency);
                push_once(&mut out, normalise(&relative));
            }
        }
    }
    Ok(out)
}

fn push_once(out: &mut Vec<PathBuf>, path: PathBuf) {
    if !out.contains(&path) {
        out.push(path);
    }
}

/// The external files (buffers, then images) that the glTF or GLB file at `path` reads, relative
/// to its folder and normalised, each once. A file that cannot be read or parsed lists nothing:
/// the loader, which runs first, reports its errors.
pub fn gltf_dependencies(path: &Path) -> Vec<PathBuf> {
    let Ok(bytes) = std::fs::read(path) else {
        return Vec::new();
    };
    let Ok(parsed) = gltf::Gltf::from_slice_without_validation(&bytes) else {
        return Vec::new();
    };
    let json = parsed.document.into_json();
    let uris = json
        .buffers
        .iter()
        .filter_map(|b| b.uri.as_deref())
        .chain(json.images.iter().filter_map(|i| i.uri.as_deref()));
    let mut out = Vec::new();
    for uri in uris.filter(|u| !u.starts_with("data:")) {
        if let Ok(file) = crate::scene_file::gltf::document::uri_file(Path::new(""), uri) {
            push_once(&mut out, normalise(&file));
        }
    }
    out
}

/// Every string under a `file` key inside `value`.
fn collect(value: &toml::Value, out: &mut Vec<String>) {
    match value {
        toml::Value::Table(table) => {
            for (key, value) in table {
                match (key.as_str(), value) {
                    ("file", toml::Value::String(file)) => out.push(file.clone()),
                    _ => collect(value, out),
                }
            }
        }
        toml::Value::Array(items) => {
            for item in items {
                collect(item, out);
            }
        }
        _ => {}
    }
}

/// Removes `.` components and folds `name/..` pairs, without touching the file system.
fn normalise(path: &Path) -> PathBuf {
    let mut parts: Vec<Component> = Vec::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir => match parts.last() {
                Some(Component::Normal(_)) => {
                    parts.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => parts.push(component),
            },
            other => parts.push(other),
        }
    }
    parts.iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_files_are_found_in_objects_groups_and_geometry_once_each() {
        let scene = r#"
            [camera]
            position = [0, 0, 5]
            look_at = [0, 0, 0]
            [materials.file]
            kd = [1, 1, 1]
            [[objects]]
            type = "mesh"
            file = "meshes/a.obj"
            [[objects]]
            type = "group"
            objects = [{ type = "mesh", file = "./meshes/b.ply" }, { type = "mesh", file = "meshes/x/../a.obj" }]
            [geometry.dragon]
            type = "mesh"
            file = "../assets/dragon.ply.gz"
            [[objects]]
            type = "instance"
            geometry = "dragon"
        "#;
        let files = referenced_files(scene, Path::new("scenes/s.toml")).unwrap();
        assert_eq!(
            files,
            ["meshes/a.obj", "meshes/b.ply", "../assets/dragon.ply.gz"]
                .map(PathBuf::from)
                .to_vec()
        );
        let none = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n";
        assert!(referenced_files(none, Path::new("s.toml"))
            .unwrap()
            .is_empty());
        assert!(referenced_files("[camera", Path::new("s.toml")).is_err());
    }

    #[test]
    fn gltf_geometries_bring_their_external_buffers_and_images() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("models/tex")).unwrap();
        let gltf = r#"{"asset": {"version": "2.0"},
            "buffers": [{"uri": "box%20data.bin", "byteLength": 4},
                        {"uri": "data:application/octet-stream;base64,AAAA", "byteLength": 3}],
            "images": [{"uri": "tex/../tex/wood.png"}, {"uri": "box%20data.bin"},
                       {"bufferView": 0, "mimeType": "image/png"}]}"#;
        std::fs::write(dir.path().join("models/box.gltf"), gltf).unwrap();
        let scene = r#"
            [geometry.box]
            type = "gltf"
            file = "models/box.gltf"
            [camera]
            from = "box"
        "#;
        let files = referenced_files(scene, &dir.path().join("s.toml")).unwrap();
        assert_eq!(
            files,
            [
                "models/box.gltf",
                "models/box data.bin",
                "models/tex/wood.png"
            ]
            .map(PathBuf::from)
            .to_vec()
        );
        assert_eq!(
            gltf_dependencies(&dir.path().join("models/box.gltf")),
            ["box data.bin", "tex/wood.png"].map(PathBuf::from).to_vec()
        );
        // unreadable: nothing beyond the file itself (the loader reports it)
        assert!(gltf_dependencies(&dir.path().join("missing.gltf")).is_empty());
    }

    #[test]
    fn image_textures_and_the_environment_map_are_listed() {
        let scene = r#"
            [camera]
            position = [0, 0, 5]
            look_at = [0, 0, 0]
            [materials.wood]
            kd = { type = "image", file = "tex/wood.png", scale = 2 }
            ka = { type = "image", file = "./tex/wood.png" }
            [materials.file]
            kd = [1, 1, 1]
            [environment]
            file = "../skies/sky.hdr"
        "#;
        let files = referenced_files(scene, Path::new("scenes/s.toml")).unwrap();
        assert_eq!(
            files,
            ["tex/wood.png", "../skies/sky.hdr"]
                .map(PathBuf::from)
                .to_vec()
        );
    }

    #[test]
    fn every_example_lists_only_files_that_exist_or_come_from_fetch_assets() {
        let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        for entry in std::fs::read_dir(&examples).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            for file in referenced_files(&text, &path).unwrap() {
                let name = file.to_string_lossy();
                assert!(
                    examples.join(&file).exists() || name.starts_with("../assets/"),
                    "{}: {name}",
                    path.display()
                );
            }
        }
    }
}
