//! Scene files: TOML → validated description → render-ready [`Scene`].
//!
//! Every key, its unit and default is documented in `docs/scene-format.md`. Parsing is strict:
//! unknown keys, wrong types, unknown material names and nonsensical values (a negative radius, a
//! zero-length normal, a non-finite number, a field of view outside (0°, 180°)) are errors that
//! name the file, the line and column or the key path, and what is expected.

mod animation;
pub mod gltf;
mod materials;
mod obj_materials;
mod objects;
mod references;
mod schema;
mod strict;

pub use references::{gltf_dependencies, referenced_files};

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use schema::{
    CameraTable, EnvironmentTable, FilterName, ImageValue, LightTable, MaterialTable, ObjectTable,
    RawTable, RenderTable, ScaleUv, SceneFile, TextureValue, Triple, WrapName,
};

use crate::camera::{CameraDescription, Projection};
use crate::color::Color;
use crate::environment::{Environment, EnvironmentSource};
use crate::error::{line_column, SceneElement, SceneError};
use crate::geometry::{AxisBox, Disk, Plane, Quad, Shape, Sphere, Triangle};
use crate::light::{Light, SpotLight};
use crate::material::{EmitSampling, Material, MaterialId, Texture};
use crate::math::{Vec2, Vec3};
use crate::scene::{RenderSettings, Scene, SceneBuilder};
use crate::texture::{ColorSpace, ImageMap, ImageTexture, Sampler, UvTransform, Wrap};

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
    fn invalid(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> SceneError {
        let key = key.into();
        let location = span.map_or(String::new(), |s| {
            let at = key_position(self.source, s.clone(), &key).unwrap_or(s.start);
            let (line, column) = line_column(self.source, at);
            format!(":{line}:{column}")
        });
        SceneError::Invalid {
            path: self.path.clone(),
            location,
            key,
            message: message.into(),
        }
    }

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

    /// `[camera] from = "NAME"`: the first camera of the glTF file of `[geometry.NAME]`, in the
    /// file's own coordinates (a geometry may be placed many times; its instances' transforms
    /// do not move the camera).
    fn camera_from(
        &self,
        camera: &toml::Spanned<CameraTable>,
        name: &str,
        geometry: &BTreeMap<String, toml::Spanned<ObjectTable>>,
    ) -> Result<CameraDescription> {
        let span = Some(camera.span());
        let c = camera.get_ref();
        if c.position.is_some() || c.look_at.is_some() || c.fov.is_some() || c.kind.is_some() {
            return Err(self.invalid(
                span,
                "camera.from",
                "takes the whole camera from the file: give no position, look_at, fov or type",
            ));
        }
        let Some(ObjectTable::Gltf { file, scene, .. }) = geometry.get(name).map(|g| g.get_ref())
        else {
            return Err(self.invalid(
                span,
                "camera.from",
                format!("`{name}` is not a `[geometry.NAME]` of type \"gltf\""),
            ));
        };
        let base = self
            .path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let path = base.join(file);
        // a scratch builder: only the cameras are kept (the file is read a second time)
        let imported = gltf::import(&path, *scene, &mut SceneBuilder::default()).map_err(|e| {
            SceneError::Gltf {
                path: self.path.clone(),
                key: "camera.from".into(),
                source: Box::new(e),
            }
        })?;
        let Some(first) = imported.cameras.into_iter().next() else {
            return Err(self.invalid(
                span,
                "camera.from",
                format!("{} has no camera", path.display()),
            ));
        };
        let mut description = first.description;
        description.aperture =
            self.non_negative(span.clone(), "camera.aperture", c.aperture.unwrap_or(0.0))?;
        description.shutter = c.shutter.unwrap_or([0.0, 0.0]);
        Ok(description)
    }

    /// Types a [`schema::RawTable`] by its schema `T`. On an error the message names the key at
    /// fault and its line: the one an unknown-field message names, or else the one key that fails
    /// on its own (each key is tried alone beside `type`; the others then only go missing).
    fn typed<T: serde::de::DeserializeOwned>(&self, key: &str, raw: &RawTable) -> Result<T> {
        let table = raw.get_ref();
        let error = match T::deserialize(strict::Strict(toml::Value::Table(table.clone()))) {
            Ok(value) => return Ok(value),
            Err(error) => error.message().trim_end().to_string(),
        };
        let culprit = if error.starts_with("unknown variant") {
            Some("type".to_string())
        } else if let Some(name) = backquoted_after(&error, "unknown field ") {
            Some(name)
        } else if error.starts_with("missing field") {
            None
        } else {
            table
                .iter()
                .filter(|(name, _)| name.as_str() != "type")
                .find(|(name, value)| {
                    let mut alone = toml::Table::new();
                    if let Some(kind) = table.get("type") {
                        alone.insert("type".into(), kind.clone());
                    }
                    alone.insert(name.to_string(), (*value).clone());
                    match T::deserialize(strict::Strict(toml::Value::Table(alone))) {
                        Ok(_) => false,
                        Err(e) => !e.message().starts_with("missing field"),
                    }
                })
                .map(|(name, _)| name.clone())
        };
        let key = match &culprit {
            Some(name) => format!("{key}.{name}"),
            None => key.to_string(),
        };
        Err(self.invalid(Some(raw.span()), key, error))
    }

    fn settings(&self, render: Option<&toml::Spanned<RenderTable>>) -> Result<RenderSettings> {
        let mut s = RenderSettings::default();
        let Some(table) = render else {
            return Ok(s);
        };
        let span = Some(table.span());
        let r = table.get_ref();
        // ranges and limits are the builder's checks (mapped back to these keys)
        s.width = r.width.unwrap_or(s.width);
        s.height = r.height.unwrap_or(s.height);
        s.spp = r.spp.unwrap_or(s.spp);
        s.glossy_samples = r.glossy_samples.unwrap_or(s.glossy_samples);
        s.max_depth = r.max_depth.unwrap_or(s.max_depth);
        if let Some(c) = r.background {
            s.background = self.color(span.clone(), "render.background", c)?;
        }
        if let Some(c) = r.ambient {
            s.ambient = self.color(span.clone(), "render.ambient", c)?;
        }
        s.filter = r.filter.unwrap_or_default();
        s.filter_radius = r.filter_radius;
        s.sampler = r.sampler.unwrap_or_default();
        s.seed = r.seed.unwrap_or(0);
        Ok(s)
    }

    fn camera(&self, camera: &toml::Spanned<CameraTable>) -> Result<CameraDescription> {
        let span = Some(camera.span());
        let c = camera.get_ref();
        if c.from.is_some() {
            // resolved once the geometry is known (see `camera_from`)
            return Ok(CameraDescription::default());
        }
        let required = |v: Option<Triple>, name: &str| {
            v.ok_or_else(|| {
                self.invalid(
                    span.clone(),
                    "camera",
                    format!("missing field `{name}` (or take a glTF file's camera with `from`)"),
                )
            })
        };
        let position = self.point(
            span.clone(),
            "camera.position",
            required(c.position, "position")?,
        )?;
        let look_at = self.point(
            span.clone(),
            "camera.look_at",
            required(c.look_at, "look_at")?,
        )?;
        if position == look_at {
            return Err(self.invalid(span, "camera.look_at", "must differ from camera.position"));
        }
        let up = self.direction(span.clone(), "camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
        let offset = look_at - position;
        let Some(forward) = unit_vector(offset) else {
            return Err(self.invalid(
                span,
                "camera.look_at",
                "is too far from camera.position: their difference overflows 32-bit floats",
            ));
        };
        if offset.length_squared() < f32::MIN_POSITIVE {
            // the camera normalises this offset itself, so its squared length must not underflow
            return Err(self.invalid(
                span,
                "camera.look_at",
                "is too close to camera.position (keep them at least 1e-18 apart)",
            ));
        }
        if forward.cross(up).length() < 1e-6 {
            return Err(self.invalid(
                span,
                "camera.up",
                "must not be parallel to the viewing direction",
            ));
        }
        let fov = c.fov.unwrap_or(40.0);
        if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
            return Err(self.invalid(
                span,
                "camera.fov",
                format!("must be in (0, 180) degrees, got {fov}"),
            ));
        }
        let aperture =
            self.non_negative(span.clone(), "camera.aperture", c.aperture.unwrap_or(0.0))?;
        let focus_distance = match c.focus_distance {
            Some(f) if !(f.is_finite() && f > 0.0) => {
                return Err(self.invalid(
                    span,
                    "camera.focus_distance",
                    format!("must be a positive distance, got {f}"),
                ))
            }
            other => other,
        };
        let shutter = c.shutter.unwrap_or([0.0, 0.0]);
        if !(shutter[0].is_finite() && shutter[1].is_finite() && shutter[0] <= shutter[1]) {
            return Err(self.invalid(
                span,
                "camera.shutter",
                format!("must be [open, close] with open <= close, got {shutter:?}"),
            ));
        }
        let projection = match c.kind.as_deref() {
            None | Some("perspective") => Projection::Perspective,
            Some("orthographic") => {
                let height = c.height.ok_or_else(|| {
                    self.invalid(
                        span.clone(),
                        "camera.height",
                        "an orthographic camera needs `height` (scene units)",
                    )
                })?;
                Projection::Orthographic {
                    height: self.positive(span.clone(), "camera.height", height)?,
                }
            }
            Some(other) => {
                return Err(self.invalid(
                    span,
                    "camera.type",
                    format!("unknown camera type `{other}` (perspective, orthographic)"),
                ))
            }
        };
        if c.height.is_some() && projection == Projection::Perspective {
            return Err(self.invalid(
                span,
                "camera.height",
                "only an orthographic camera has a height (set type = \"orthographic\")",
            ));
        }
        Ok(CameraDescription {
            projection,
            position,
            look_at,
            up,
            fov_degrees: fov,
            aperture,
            focus_distance,
            shutter,
        })
    }

    fn material(
        &self,
        name: &str,
        m: &schema::MaterialTable,
        span: std::ops::Range<usize>,
    ) -> Result<Material> {
        let key = |k: &str| format!("materials.{name}.{k}");
        let span = Some(span);
        let kd = match &m.kd {
            Some(t) => self.color_or_texture(span.clone(), &key("kd"), t, ColorSpace::Srgb)?,
            None => Texture::Constant(Color::ZERO),
        };
        let ka = match &m.ka {
            Some(t) => self.color_or_texture(span.clone(), &key("ka"), t, ColorSpace::Srgb)?,
            None => kd.clone(),
        };
        let ke = match &m.ke {
            Some(t) => self.color_or_texture(span.clone(), &key("ke"), t, ColorSpace::Srgb)?,
            None => Texture::Constant(Color::ZERO),
        };
        let emit_sampling = match m.emit_sampling.as_deref() {
            None | Some("power") => EmitSampling::Power,
            Some("area") => EmitSampling::Area,
            Some(other) => {
                return Err(self.invalid(
                    span,
                    key("emit_sampling"),
                    format!("must be \"power\" or \"area\", got \"{other}\""),
                ))
            }
        };
        let ior = m.ior.unwrap_or(1.5);
        if !(ior.is_finite() && ior > 0.0) {
            return Err(self.invalid(
                span,
                key("ior"),
                format!("must be a positive index of refraction, got {ior}"),
            ));
        }
        let mut material = Material {
            name: name.to_string(),
            ka,
            kd,
            shininess: self.non_negative(
                span.clone(),
                &key("shininess"),
                m.shininess.unwrap_or(32.0),
            )?,
            ior,
            ke,
            emit_samples: m.emit_samples.unwrap_or(16),
            emit_sampling,
            ..Material::default()
        };
        // ks, km, kt, gloss, normal_map, alpha_mask (src/scene_file/materials.rs)
        self.material_maps(name, m, span, &mut material)?;
        Ok(material)
    }

    /// The value of a key that takes a colour or a texture (`kd`, `ka`; any future colour key
    /// such as `ke` should call this too): `[r, g, b]`, `{ type = "checker", … }` or
    /// `{ type = "image", file = …, scale, offset, wrap, filter }`. `space` is how 8-bit images
    /// are decoded: [`ColorSpace::Srgb`] for colours, [`ColorSpace::Linear`] for data; float
    /// images (EXR, HDR) are linear either way.
    pub(crate) fn color_or_texture(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        t: &TextureValue,
        space: ColorSpace,
    ) -> Result<Texture> {
        Ok(match t {
            &TextureValue::Color(c) => Texture::Constant(self.color(span, key, c)?),
            &TextureValue::Checker { even, odd, size } => {
                if !(size.is_finite() && size > 0.0) {
                    return Err(self.invalid(
                        span,
                        format!("{key}.size"),
                        format!("must be positive, got {size}"),
                    ));
                }
                Texture::Checker {
                    even: self.color(span.clone(), &format!("{key}.even"), even)?,
                    odd: self.color(span, &format!("{key}.odd"), odd)?,
                    size,
                }
            }
            TextureValue::Image(image) => Texture::Image(self.image_map(span, key, image, space)?),
        })
    }

    fn image_map(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        v: &ImageValue,
        space: ColorSpace,
    ) -> Result<ImageMap> {
        let scale = match v.scale {
            None => Vec2::ONE,
            Some(ScaleUv::Uniform(s)) => Vec2::splat(s),
            Some(ScaleUv::PerAxis(s)) => Vec2::from_array(s),
        };
        if !(scale.is_finite() && scale.x != 0.0 && scale.y != 0.0) {
            return Err(self.invalid(
                span,
                format!("{key}.scale"),
                format!("must be finite and non-zero, got {scale}"),
            ));
        }
        let offset = Vec2::from_array(v.offset.unwrap_or([0.0, 0.0]));
        if !offset.is_finite() {
            return Err(self.invalid(
                span,
                format!("{key}.offset"),
                format!("must be finite, got {offset}"),
            ));
        }
        let wrap = match v.wrap.unwrap_or(WrapName::Repeat) {
            WrapName::Repeat => Wrap::Repeat,
            WrapName::Mirror => Wrap::MirroredRepeat,
            WrapName::Clamp => Wrap::ClampToEdge,
        };
        let filter = match v.filter.unwrap_or(FilterName::Bilinear) {
            FilterName::Nearest => crate::texture::Filter::Nearest,
            FilterName::Bilinear => crate::texture::Filter::Bilinear,
        };
        let image = self.image(span, &format!("{key}.file"), &v.file, space)?;
        Ok(ImageMap {
            image,
            factor: Color::ONE,
            transform: UvTransform::new(offset, 0.0, scale),
            sampler: Sampler {
                wrap_u: wrap,
                wrap_v: wrap,
                filter,
            },
        })
    }

    /// The image `file` (relative to the scene's folder), decoded once per scene load.
    fn image(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        file: &str,
        space: ColorSpace,
    ) -> Result<std::sync::Arc<ImageTexture>> {
        let base = self
            .path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        self.cached_image(&base.join(file), space)
            .map_err(|message| self.invalid(span, key, message))
    }

    /// The image at `path`, decoded once per scene load whoever asks (TOML keys, OBJ materials);
    /// the error says which file and why, for the caller to place.
    fn cached_image(
        &self,
        path: &Path,
        space: ColorSpace,
    ) -> std::result::Result<std::sync::Arc<ImageTexture>, String> {
        let canonical = std::fs::canonicalize(path)
            .map_err(|e| format!("cannot read image {}: {e}", path.display()))?;
        let cache_key = (canonical, space == ColorSpace::Srgb);
        if let Some(image) = self.images.borrow().get(&cache_key) {
            return Ok(image.clone());
        }
        let bytes = std::fs::read(&cache_key.0)
            .map_err(|e| format!("cannot read image {}: {e}", path.display()))?;
        let image =
            ImageTexture::decode(&bytes, space, &path.display().to_string()).map_err(|e| e.0)?;
        let image = std::sync::Arc::new(image);
        self.images.borrow_mut().insert(cache_key, image.clone());
        Ok(image)
    }

    fn environment(
        &self,
        t: &EnvironmentTable,
        span: std::ops::Range<usize>,
    ) -> Result<Environment> {
        let span = Some(span);
        let source = match (&t.color, &t.file) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(self.invalid(
                    span,
                    "environment",
                    "give exactly one of `color = [r, g, b]` and `file = \"sky.exr\"`",
                ))
            }
            (Some(c), None) => {
                EnvironmentSource::Constant(self.color(span.clone(), "environment.color", *c)?)
            }
            (None, Some(file)) => EnvironmentSource::Image(self.image(
                span.clone(),
                "environment.file",
                file,
                ColorSpace::Srgb,
            )?),
        };
        let intensity = self.non_negative(
            span.clone(),
            "environment.intensity",
            t.intensity.unwrap_or(1.0),
        )?;
        let rotate = t.rotate.unwrap_or(0.0);
        if !rotate.is_finite() {
            return Err(self.invalid(span, "environment.rotate", "must be finite degrees"));
        }
        let samples = t.samples.unwrap_or(16);
        if samples == 0 || samples > self.limits.max_light_samples {
            return Err(self.invalid(
                span,
                "environment.samples",
                format!(
                    "must be in 1..={}, got {samples}",
                    self.limits.max_light_samples
                ),
            ));
        }
        Ok(Environment::new(source, intensity, rotate, samples))
    }

    fn light(&self, key: &str, l: &LightTable, span: std::ops::Range<usize>) -> Result<Light> {
        let span = Some(span);
        let k = |f: &str| format!("{key}.{f}");
        // the count's range is the builder's check
        let samples = |s: Option<u32>| -> Result<u32> { Ok(s.unwrap_or(16)) };
        Ok(match *l {
            LightTable::Point {
                position,
                color,
                intensity,
            } => Light::Point {
                position: self.point(span.clone(), &k("position"), position)?,
                intensity: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                    * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
            },
            LightTable::Directional {
                direction,
                color,
                intensity,
            } => Light::Directional {
                direction: self.direction(span.clone(), &k("direction"), direction)?,
                irradiance: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                    * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
            },
            LightTable::Spot {
                position,
                direction,
                inner_angle,
                outer_angle,
                color,
                intensity,
            } => {
                if !(inner_angle.is_finite() && (0.0..=180.0).contains(&inner_angle)) {
                    return Err(self.invalid(
                        span,
                        k("inner_angle"),
                        format!("must be a half-angle in [0, 180] degrees, got {inner_angle}"),
                    ));
                }
                if !(outer_angle.is_finite() && (inner_angle..=180.0).contains(&outer_angle)) {
                    return Err(self.invalid(
                        span,
                        k("outer_angle"),
                        format!(
                            "must be a half-angle in [inner_angle, 180] degrees, got {outer_angle}"
                        ),
                    ));
                }
                Light::Spot(SpotLight {
                    position: self.point(span.clone(), &k("position"), position)?,
                    direction: self.direction(span.clone(), &k("direction"), direction)?,
                    cos_inner: inner_angle.to_radians().cos(),
                    cos_outer: outer_angle.to_radians().cos(),
                    intensity: self.color(span.clone(), &k("color"), color.unwrap_or([1.0; 3]))?
                        * self.non_negative(span, &k("intensity"), intensity.unwrap_or(1.0))?,
                    range: None,
                })
            }
            LightTable::Rect {
                corner,
                edge1,
                edge2,
                radiance,
                samples: n,
            } => {
                let (corner, edge1, edge2) = (
                    self.point(span.clone(), &k("corner"), corner)?,
                    self.vector(span.clone(), &k("edge1"), edge1)?,
                    self.vector(span.clone(), &k("edge2"), edge2)?,
                );
                self.area_check(
                    span.clone(),
                    &k("edge2"),
                    edge1.cross(edge2).length(),
                    PARALLELOGRAM_AREA,
                )?;
                Light::Rect {
                    corner,
                    edge1,
                    edge2,
                    radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                    samples: samples(n)?,
                }
            }
            LightTable::Disk {
                center,
                normal,
                radius,
                radiance,
                samples: n,
            } => Light::Disk {
                center: self.point(span.clone(), &k("center"), center)?,
                normal: self.direction(span.clone(), &k("normal"), normal)?,
                radius: self.positive(span.clone(), &k("radius"), radius)?,
                radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                samples: samples(n)?,
            },
            LightTable::Sphere {
                center,
                radius,
                radiance,
                samples: n,
            } => Light::Sphere {
                center: self.point(span.clone(), &k("center"), center)?,
                radius: self.positive(span.clone(), &k("radius"), radius)?,
                radiance: self.color(span.clone(), &k("radiance"), radiance)?,
                samples: samples(n)?,
            },
        })
    }

    fn shape<'o>(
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
    fn area_check(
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

    fn finite(&self, span: Option<std::ops::Range<usize>>, key: &str, v: Triple) -> Result<Vec3> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from_array(v))
        } else {
            // TOML numbers beyond ±3.4e38 also arrive here, rounded to inf by the f32 conversion
            Err(self.invalid(
                span,
                key,
                format!("must be finite numbers within ±3.4e38, got {v:?}"),
            ))
        }
    }

    fn point(&self, span: Option<std::ops::Range<usize>>, key: &str, v: Triple) -> Result<Vec3> {
        self.finite(span, key, v)
    }

    fn vector(&self, span: Option<std::ops::Range<usize>>, key: &str, v: Triple) -> Result<Vec3> {
        self.finite(span, key, v)
    }

    fn direction(
        &self,
        span: Option<std::ops::Range<usize>>,
        key: &str,
        v: Triple,
    ) -> Result<Vec3> {
        let d = self.finite(span.clone(), key, v)?;
        unit_vector(d).ok_or_else(|| {
            self.invalid(
                span,
                key,
                format!("must be a non-zero direction, got {v:?}"),
            )
        })
    }

    fn color(&self, span: Option<std::ops::Range<usize>>, key: &str, v: Triple) -> Result<Color> {
        let c = self.finite(span.clone(), key, v)?;
        if c.min_element() < 0.0 {
            return Err(self.invalid(
                span,
                key,
                format!("colour components must be non-negative, got {v:?}"),
            ));
        }
        Ok(c)
    }

    fn positive(&self, span: Option<std::ops::Range<usize>>, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                span,
                key,
                format!("must be a positive finite number, got {v}"),
            ))
        }
    }

    fn non_negative(&self, span: Option<std::ops::Range<usize>>, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                span,
                key,
                format!("must be a non-negative finite number, got {v}"),
            ))
        }
    }
}

const PARALLELOGRAM_AREA: &str = "edge1 and edge2 must span a parallelogram of non-zero area";

/// `v / |v|` for any finite non-zero `v`: scaling by the largest component first keeps `|v|` from
/// overflowing (`[3e38, 3e38, 0]`) or underflowing (`[1e-30, 1e-30, 0]`) in f32.
fn unit_vector(v: Vec3) -> Option<Vec3> {
    let largest = v.abs().max_element();
    if !(largest.is_finite() && largest > 0.0) {
        return None;
    }
    let scaled = v / largest;
    Some(scaled / scaled.length())
}

/// Where the last key of the path `key` (`radius` of `objects[2].radius`) is written inside the
/// table at `span`: the start of `radius =` at the beginning of a line or after `{` or `,` (inline
/// tables). `None` when the path ends in an index or the key is not found (e.g. quoted).
fn key_position(source: &str, span: std::ops::Range<usize>, key: &str) -> Option<usize> {
    let last = key.rsplit('.').next()?;
    if last.is_empty() || last.ends_with(']') {
        return None;
    }
    // a table's span may cover its header only: search on to the next header
    let end = table_end(source, span.start).max(span.end);
    let text = source.get(span.start..end)?;
    let mut from = 0;
    while let Some(found) = text[from..].find(last) {
        let at = from + found;
        let before = text[..at].trim_end_matches([' ', '\t']);
        let after = text[at + last.len()..].trim_start_matches([' ', '\t']);
        let starts_key = before.is_empty() || before.ends_with(['\n', '{', ',']);
        if starts_key && after.starts_with('=') {
            return Some(span.start + at);
        }
        from = at + last.len();
    }
    None
}

/// The end of the table whose header (or first key) is at `start`: the beginning of the next line
/// that opens a table (`[name` or `[[name`; array rows such as `[0, 1]` do not count), or the end.
fn table_end(source: &str, start: usize) -> usize {
    let mut offset = source[start..]
        .find('\n')
        .map_or(source.len(), |i| start + i + 1);
    for line in source[offset..].split_inclusive('\n') {
        let head = line.trim_start().trim_start_matches('[').trim_start();
        let opens = line.trim_start().starts_with('[')
            && head.starts_with(|c: char| c.is_ascii_alphabetic() || matches!(c, '_' | '"' | '\''));
        if opens {
            return offset;
        }
        offset += line.len();
    }
    source.len()
}

/// The text between backquotes right after `prefix` in `message` (serde's "unknown field `x`").
fn backquoted_after(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}
