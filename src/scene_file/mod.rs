//! Scene files: TOML → validated description → render-ready [`Scene`].
//!
//! Every key, its unit and default is documented in `docs/scene-format.md`. Parsing is strict:
//! unknown keys, wrong types, unknown material names and nonsensical values (a negative radius, a
//! zero-length normal, a non-finite number, a field of view outside (0°, 180°)) are errors that
//! name the file, the line and column or the key path, and what is expected.
//!
//! This module reads the file's top level: it types each table and hands it to its reader in
//! order, onto a [`SceneBuilder`]. The readers are the submodules: `render_camera`,
//! `material_table` and `materials`, `lights`, `objects` and `shapes`, `animation` and `gltf`;
//! `values` checks the numbers they all read, and `errors` places a fault at its line, column
//! and key path.

mod animation;
mod errors;
pub mod gltf;
mod lights;
mod material_table;
mod materials;
mod obj_materials;
mod objects;
mod references;
mod render_camera;
mod schema;
mod shapes;
mod strict;
mod values;

pub use references::{gltf_dependencies, referenced_files};

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use errors::key_position;
use schema::{EnvironmentTable, LightTable, MaterialTable, ObjectTable, SceneFile};
use values::unit_vector;

use crate::error::{line_column, SceneElement, SceneError};
use crate::material::MaterialId;
use crate::scene::{Scene, SceneBuilder};
use crate::texture::ImageTexture;

pub use crate::scene::Limits;

/// Reads and validates the scene at `path`.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let source = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scene(&source, path)
}

/// Parses and validates scene text; `path` names the file in messages and anchors relative paths.
pub fn parse_scene(source: &str, path: &Path) -> Result<Scene> {
    parse_scene_builder(source, path)?.build()
}

/// A scene file translated onto a [`SceneBuilder`] (which it dereferences to, so settings can be
/// overridden), remembering which table each builder element came from so that the builder's
/// checks report the file, line and key path.
#[derive(Debug)]
pub struct SceneDraft {
    /// The builder.
    pub builder: SceneBuilder,
    path: PathBuf,
    source: String,
    keys: ElementKeys,
}

/// For each builder element, its key path in the file and the span of its table.
type ElementKeys = HashMap<SceneElement, (String, Option<std::ops::Range<usize>>)>;

impl std::ops::Deref for SceneDraft {
    type Target = SceneBuilder;
    fn deref(&self) -> &SceneBuilder {
        &self.builder
    }
}

impl std::ops::DerefMut for SceneDraft {
    fn deref_mut(&mut self) -> &mut SceneBuilder {
        &mut self.builder
    }
}

impl SceneDraft {
    /// A builder that did not come from a TOML file (e.g. a glTF import): the builder's errors
    /// then name `path` and the element.
    pub fn from_builder(builder: SceneBuilder, path: &Path) -> Self {
        SceneDraft {
            builder,
            path: path.to_path_buf(),
            source: String::new(),
            keys: ElementKeys::new(),
        }
    }

    /// Runs the builder's checks and builds the scene; a failed check names the file, the line
    /// and the key path of the table it came from.
    pub fn build(self) -> Result<Scene> {
        let SceneDraft {
            builder,
            path,
            source,
            keys,
        } = self;
        builder.build().map_err(|e| match e {
            SceneError::Build {
                element,
                key,
                message,
            } => {
                let group_member = match element {
                    // members of a group are named after the group's key
                    SceneElement::GroupObject { geometry, index } => keys
                        .get(&SceneElement::Geometry(geometry))
                        .map(|(k, span)| (format!("{k}.objects[{index}]"), span.clone())),
                    _ => None,
                };
                let (prefix, span) = keys
                    .get(&element)
                    .cloned()
                    .or(group_member)
                    .unwrap_or_else(|| (element.to_string(), None));
                let key = format!("{prefix}.{key}");
                let location = span.map_or(String::new(), |s| {
                    let at = key_position(&source, s.clone(), &key).unwrap_or(s.start);
                    let (line, column) = line_column(&source, at);
                    format!(":{line}:{column}")
                });
                SceneError::Invalid {
                    path,
                    location,
                    key,
                    message,
                }
            }
            other => other,
        })
    }
}

/// Like [`parse_scene`], but stops before the builder's checks and the acceleration structures.
/// An animated file gives its first frame.
pub fn parse_scene_builder(source: &str, path: &Path) -> Result<SceneDraft> {
    parse_scene_builder_at(source, path, None)
}

/// [`parse_scene_builder`] at animation frame `frame` (`None`: the first frame of an animated
/// file, else a still). A frame outside the file's `[animation] frames` is an error; a still
/// file may be given any frame, which then only enters the scene's identity.
pub fn parse_scene_builder_at(source: &str, path: &Path, frame: Option<u32>) -> Result<SceneDraft> {
    // Strict: an array with more elements than the schema reads is an error, not truncated
    let file = toml::Deserializer::parse(source)
        .and_then(|document| SceneFile::deserialize(strict::Strict(document)));
    let file = file.map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| line_column(source, s.start));
        SceneError::Parse {
            path: path.to_path_buf(),
            line,
            column,
            message: e.message().trim_end().to_string(),
        }
    })?;
    let mut file = file;
    let loader = Loader {
        path: path.to_path_buf(),
        source,
        limits: Limits::default(),
        materials: Default::default(),
        keys: Default::default(),
        images: Default::default(),
    };
    let animation = loader.prepare_animation(&mut file, frame)?;
    let mut builder = loader.build(file)?;
    animation.attach(&mut builder, &loader.keys.borrow());
    Ok(SceneDraft {
        builder,
        path: path.to_path_buf(),
        source: source.to_string(),
        keys: loader.keys.into_inner(),
    })
}

struct Loader<'a> {
    path: PathBuf,
    source: &'a str,
    limits: Limits,
    /// Material ids by name.
    materials: std::cell::RefCell<std::collections::BTreeMap<String, MaterialId>>,
    /// Where each builder element came from.
    keys: std::cell::RefCell<ElementKeys>,
    /// Decoded images by canonical path and colour space: a file used by several keys is read
    /// and held once.
    images: std::cell::RefCell<HashMap<(PathBuf, bool), std::sync::Arc<ImageTexture>>>,
}

type Result<T> = std::result::Result<T, SceneError>;

impl Loader<'_> {
    /// Remembers that builder element `element` came from the table `key` at `span`.
    fn record(&self, element: SceneElement, key: &str, span: Option<std::ops::Range<usize>>) {
        self.keys
            .borrow_mut()
            .insert(element, (key.to_string(), span));
    }

    fn build(&self, file: SceneFile) -> Result<SceneBuilder> {
        let mut builder = SceneBuilder::default();
        let render = match &file.render {
            Some(raw) => Some(toml::Spanned::new(raw.span(), self.typed("render", raw)?)),
            None => None,
        };
        builder.settings = self.settings(render.as_ref())?;
        builder.limits = self.limits;
        self.record(
            SceneElement::Settings,
            "render",
            render.as_ref().map(|r| r.span()),
        );
        self.record(SceneElement::Camera, "camera", Some(file.camera.span()));
        let camera = toml::Spanned::new(file.camera.span(), self.typed("camera", &file.camera)?);
        builder.camera = Some(self.camera(&camera)?);

        for (name, raw) in &file.materials {
            let table: MaterialTable = self.typed(&format!("materials.{name}"), raw)?;
            let material = self.material(name, &table, raw.span())?;
            let id = builder.add_material(material);
            self.record(
                SceneElement::Material(id.0 as usize),
                &format!("materials.{name}"),
                Some(raw.span()),
            );
            self.materials.borrow_mut().insert(name.clone(), id);
        }
        for (i, raw) in file.lights.iter().enumerate() {
            let key = format!("lights[{i}]");
            let light: LightTable = self.typed(&key, raw)?;
            let l = self.light(&key, &light, raw.span())?;
            let emitter = builder.objects().len();
            builder.add_light(l);
            self.record(SceneElement::Light(i), &key, Some(raw.span()));
            if builder.objects().len() > emitter {
                // an area light's visible surface
                self.record(SceneElement::Object(emitter), &key, Some(raw.span()));
            }
        }
        let mut geometry = BTreeMap::new();
        for (name, raw) in &file.geometry {
            let table: ObjectTable = self.typed(&format!("geometry.{name}"), raw)?;
            geometry.insert(name.clone(), toml::Spanned::new(raw.span(), table));
        }
        let mut objects = objects::Objects::new(&geometry);
        for (i, raw) in file.objects.iter().enumerate() {
            let key = format!("objects[{i}]");
            let table: ObjectTable = self.typed(&key, raw)?;
            let o = self.placed_object(
                &key,
                &table,
                Some(raw.span()),
                &mut objects,
                &mut builder,
                0,
            )?;
            let index = builder.add_object(o);
            self.record(SceneElement::Object(index), &key, Some(raw.span()));
        }
        if let Some(raw) = &file.environment {
            let table: EnvironmentTable = self.typed("environment", raw)?;
            if file
                .render
                .as_ref()
                .is_some_and(|r| r.get_ref().contains_key("background"))
            {
                return Err(self.invalid(
                    Some(raw.span()),
                    "environment",
                    "replaces render.background: give one of them",
                ));
            }
            builder.environment = Some(self.environment(&table, raw.span())?);
        }
        if let Some(name) = &camera.get_ref().from {
            builder.camera = Some(self.camera_from(&camera, name, &geometry)?);
        }
        Ok(builder)
    }
}
