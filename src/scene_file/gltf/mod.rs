//! glTF 2.0 scenes in: `.gltf` (external or base64-embedded buffers) and `.glb`, translated
//! onto the public [`SceneBuilder`] so that every importer shares its checks.
//!
//! Two ways in:
//! - standalone, `glint render model.glb -o out.png`: [`load_standalone`] gives a builder with
//!   the file's default scene, its first camera (or the automatic camera of [`cameras`]) and its
//!   lights (or the default rig of [`lights`]);
//! - inside a TOML scene, as a geometry that instances place:
//!
//! ```toml
//! [geometry.helmet]
//! type = "gltf"
//! file = "DamagedHelmet.glb"
//!
//! [[objects]]
//! type = "instance"
//! geometry = "helmet"
//! transform = [{ rotate = { axis = [0, 1, 0], degrees = 90 } }]
//! ```
//!
//! [`import`] is the common core: it adds the meshes and materials of one glTF scene to a
//! builder and returns the placed instances, cameras, lights and bounds ([`Imported`]).
//!
//! Split by concern: [`document`] (file, buffers, checks, images), [`nodes`] (hierarchy and
//! instancing), [`primitives`] (vertex data), [`materials`] (the metallic–roughness mapping),
//! [`cameras`] and [`lights`]. docs/gltf.md has the formulas, units, defaults and limitations.

pub mod cameras;
pub mod document;
pub mod lights;
pub mod materials;
pub mod nodes;
pub mod primitives;

use std::path::{Path, PathBuf};

use crate::color::Color;
use crate::light::Light;
use crate::math::Vec3;
use crate::scene::{GeometryDraft, GeometryId, Object, SceneBuilder};

pub use cameras::GltfCamera;
pub use document::Document;

/// One problem with a glTF file: the file, the JSON path (e.g.
/// `meshes[2].primitives[0].attributes.POSITION`, empty for the whole file) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}{}{message}", path.display(), if key.is_empty() { ": ".to_string() } else { format!(": {key}: ") })]
pub struct GltfError {
    /// The glTF file.
    pub path: PathBuf,
    /// JSON path of the offending value.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl GltfError {
    /// An error about `path` at `key`.
    pub fn new(path: &Path, key: impl Into<String>, message: impl Into<String>) -> Self {
        GltfError {
            path: path.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }
}

/// True for a path that names a glTF file (`.gltf` or `.glb`, any case).
pub fn is_gltf_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// What one glTF scene added to a builder.
#[derive(Debug)]
pub struct Imported {
    /// One instance per drawn node (and per `EXT_mesh_gpu_instancing` instance), in the glTF
    /// scene's coordinates; their meshes are in the builder already.
    pub instances: Vec<Object>,
    /// The cameras, in node order.
    pub cameras: Vec<GltfCamera>,
    /// The lights, in the glTF scene's coordinates.
    pub lights: Vec<Light>,
    /// Bounding box of everything drawn.
    pub bounds: Option<(Vec3, Vec3)>,
    /// Facts for `glint check`.
    pub summary: Summary,
}

/// Counts for a summary.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Summary {
    /// Which scene was imported, and how many the file has.
    pub scene: (usize, usize),
    /// Nodes in the file.
    pub nodes: usize,
    /// Meshes in the file.
    pub meshes: usize,
    /// Materials in the file.
    pub materials: usize,
    /// Images decoded, and their bytes.
    pub images: (usize, usize),
    /// Triangles stored (each mesh once) and drawn (summed over instances).
    pub triangles: (usize, usize),
    /// `extensionsUsed`.
    pub extensions: Vec<String>,
}

impl Imported {
    /// The instances as one group geometry (for `[geometry.NAME] type = "gltf"`); `None` when
    /// the scene draws nothing.
    pub fn into_group(self, builder: &mut SceneBuilder) -> Option<GeometryId> {
        (!self.instances.is_empty())
            .then(|| builder.add_geometry(GeometryDraft::Group(self.instances)))
    }
}

/// Adds the default scene of `path` (or its first scene; `scene` picks another) to `builder`.
/// Non-fatal notes (ignored extensions, skipped primitives) go to `builder.warnings`.
pub fn import(
    path: &Path,
    scene: Option<usize>,
    builder: &mut SceneBuilder,
) -> Result<Imported, GltfError> {
    let mut doc = Document::open(path)?;
    let scenes = doc.gltf.scenes().len();
    let index = match scene {
        Some(i) if i < scenes => i,
        Some(i) => {
            return Err(doc.error(
                "scene",
                format!("scene {i} does not exist ({scenes} scenes)"),
            ))
        }
        None => doc.gltf.default_scene().map_or(0, |s| s.index()),
    };
    if scenes == 0 {
        return Err(doc.error("scenes", "the file has no scene to render"));
    }
    let traversal = nodes::traverse(&mut doc, builder, index)?;
    builder.warnings.append(&mut doc.notes);
    let summary = Summary {
        scene: (index, scenes),
        nodes: doc.gltf.nodes().len(),
        meshes: doc.gltf.meshes().len(),
        materials: doc.gltf.materials().len(),
        images: (doc.gltf.images().len(), doc.image_bytes()),
        triangles: traversal.triangles,
        extensions: doc.gltf.extensions_used().map(str::to_string).collect(),
    };
    Ok(Imported {
        instances: traversal.instances,
        cameras: traversal.cameras,
        lights: traversal.lights,
        bounds: traversal.bounds,
        summary,
    })
}

/// A whole render from a glTF file alone: its default scene at the top level, its first camera
/// (the image's width follows the camera's aspect ratio at the default height) or the automatic
/// camera, and its lights or the default rig (with `ambient` 0.1).
pub fn load_standalone(path: &Path) -> Result<(SceneBuilder, Summary), GltfError> {
    let mut builder = SceneBuilder::default();
    let imported = import(path, None, &mut builder)?;
    let Some((lo, hi)) = imported.bounds else {
        return Err(GltfError::new(
            path,
            "scenes",
            "the scene draws no triangles",
        ));
    };
    let camera = match imported.cameras.first() {
        Some(c) => {
            if let Some(aspect) = c.aspect_ratio {
                let h = builder.settings.height as f32;
                builder.settings.width = ((h * aspect).round() as u32).clamp(1, 16384);
            }
            c.description.clone()
        }
        None => cameras::auto_camera(lo, hi),
    };
    if imported.lights.is_empty() {
        for light in lights::default_rig(&camera) {
            builder.add_light(light);
        }
        builder.settings.ambient = Color::splat(lights::DEFAULT_AMBIENT);
    } else {
        for light in imported.lights {
            builder.add_light(light);
        }
    }
    builder.camera = Some(camera);
    for instance in imported.instances {
        builder.add_object(instance);
    }
    Ok((builder, imported.summary))
}
