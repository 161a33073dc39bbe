//! The serde schema of the TOML scene format: exactly the keys of `docs/scene-format.md`, unknown
//! keys rejected.

use std::collections::BTreeMap;

use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};
use toml::Spanned;

use crate::filter::FilterKind;
use crate::sampler::SamplerKind;
use crate::scene::FresnelMode;

/// Three numbers: a point, a vector or a colour.
pub type Triple = [f32; 3];

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[render]`, typed later as [`RenderTable`] (see [`RawTable`]).
    #[serde(default)]
    pub render: Option<RawTable>,
    /// `[camera]`, typed later as [`CameraTable`].
    pub camera: RawTable,
    /// `[materials.NAME]`, typed later as [`MaterialTable`].
    #[serde(default)]
    pub materials: BTreeMap<String, RawTable>,
    /// `[[lights]]`, typed later as [`LightTable`] (see [`RawTable`]).
    #[serde(default)]
    pub lights: Vec<RawTable>,
    /// `[[objects]]`, typed later as [`ObjectTable`].
    #[serde(default)]
    pub objects: Vec<RawTable>,
    /// `[geometry.NAME]`: geometry that instances place, typed later as [`ObjectTable`].
    #[serde(default)]
    pub geometry: BTreeMap<String, RawTable>,
    /// `[environment]`, typed later as [`EnvironmentTable`].
    #[serde(default)]
    pub environment: Option<RawTable>,
    /// `[animation]`, read by `scene_file::animation`.
    #[serde(default)]
    pub animation: Option<RawTable>,
}

/// `[environment]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentTable {
    pub color: Option<Triple>,
    pub file: Option<String>,
    pub intensity: Option<f32>,
    pub rotate: Option<f32>,
    pub samples: Option<u32>,
}

/// A table read as plain TOML first and typed by the loader on its own, so that an error names
/// the key at fault and its line: serde buffers an internally tagged enum (`[[objects]]`,
/// `[[lights]]`, `[geometry.*]`) before choosing the variant and so loses every location inside
/// it, and the TOML reader's own errors carry a location but no key path.
pub type RawTable = Spanned<toml::Table>;

/// `[render]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderTable {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub max_depth: Option<u32>,
    pub background: Option<Triple>,
    pub ambient: Option<Triple>,
    pub glossy_samples: Option<u32>,
    pub filter: Option<FilterKind>,
    pub filter_radius: Option<f32>,
    pub sampler: Option<SamplerKind>,
    pub seed: Option<u64>,
    pub fresnel: Option<FresnelMode>,
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraTable {
    /// `"perspective"` (default) or `"orthographic"`.
    #[serde(rename = "type")]
    pub kind: Option<String>,
    /// Orthographic: the height of the viewed rectangle in scene units.
    pub height: Option<f32>,
    /// The first camera of the glTF file of `[geometry.NAME]`, instead of the keys below.
    pub from: Option<String>,
    pub position: Option<Triple>,
    pub look_at: Option<Triple>,
    pub up: Option<Triple>,
    pub fov: Option<f32>,
    pub aperture: Option<f32>,
    pub focus_distance: Option<f32>,
    pub shutter: Option<[f32; 2]>,
}

/// `[materials.NAME]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialTable {
    pub ka: Option<TextureValue>,
    pub kd: Option<TextureValue>,
    pub ks: Option<TextureValue>,
    pub shininess: Option<f32>,
    pub km: Option<TextureValue>,
    pub kt: Option<TextureValue>,
    pub ior: Option<f32>,
    pub gloss: Option<GlossValue>,
    pub ke: Option<TextureValue>,
    /// `normal_map = { type = "image", file = "n.png", strength = 1 }`.
    pub normal_map: Option<MapTable>,
    /// `alpha_mask = { type = "image", file = "leaf.png", cutoff = 0.5 }`.
    pub alpha_mask: Option<MapTable>,
    pub emit_samples: Option<u32>,
    pub emit_sampling: Option<String>,
}

/// An image table of a data key (`normal_map`, `alpha_mask`, `gloss`): the keys of
/// [`ImageValue`] plus the key's own (`strength`, `cutoff`), checked by the reader.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapTable {
    #[serde(rename = "type")]
    pub kind: String,
    pub file: String,
    pub scale: Option<ScaleUv>,
    pub offset: Option<[f32; 2]>,
    pub wrap: Option<WrapName>,
    pub filter: Option<FilterName>,
    pub strength: Option<f32>,
    pub cutoff: Option<f32>,
}

impl MapTable {
    /// The image keys.
    pub fn image(&self) -> ImageValue {
        ImageValue {
            file: self.file.clone(),
            scale: self.scale,
            offset: self.offset,
            wrap: self.wrap,
            filter: self.filter,
        }
    }
}

/// `gloss = 0.2` or `gloss = { type = "image", file = "rough.png" }` (red channel, linear).
#[derive(Debug, Clone)]
pub enum GlossValue {
    Number(f32),
    Image(MapTable),
}

impl<'de> Deserialize<'de> for GlossValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct GlossVisitor;
        impl<'de> Visitor<'de> for GlossVisitor {
            type Value = GlossValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or { type = \"image\", file = \"rough.png\" }")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<GlossValue, E> {
                Ok(GlossValue::Number(v as f32))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<GlossValue, E> {
                Ok(GlossValue::Number(v as f32))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<GlossValue, E> {
                Ok(GlossValue::Number(v as f32))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<GlossValue, A::Error> {
                MapTable::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(GlossValue::Image)
            }
        }
        deserializer.deserialize_any(GlossVisitor)
    }
}

/// A colour, or a procedural texture table.
#[derive(Debug, Clone)]
pub enum TextureValue {
    /// `[r, g, b]`.
    Color(Triple),
    /// `{ type = "checker", even = [...], odd = [...], size = 1 }`.
    Checker {
        even: Triple,
        odd: Triple,
        size: f32,
    },
    /// `{ type = "image", file = "wood.png", scale = [1, 1], offset = [0, 0], wrap = "repeat",
    /// filter = "bilinear" }`.
    Image(ImageValue),
}

/// The keys of an image texture.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageValue {
    pub file: String,
    pub scale: Option<ScaleUv>,
    pub offset: Option<[f32; 2]>,
    pub wrap: Option<WrapName>,
    pub filter: Option<FilterName>,
}

/// `wrap = "repeat" | "mirror" | "clamp"`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WrapName {
    Repeat,
    Mirror,
    Clamp,
}

/// `filter = "nearest" | "bilinear"`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterName {
    Nearest,
    Bilinear,
}

/// A texture scale: one number for both axes or `[su, sv]`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum ScaleUv {
    Uniform(f32),
    PerAxis([f32; 2]),
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum TextureTable {
    Checker {
        even: Triple,
        odd: Triple,
        size: Option<f32>,
    },
    Image {
        file: String,
        scale: Option<ScaleUv>,
        offset: Option<[f32; 2]>,
        wrap: Option<WrapName>,
        filter: Option<FilterName>,
    },
}

impl<'de> Deserialize<'de> for TextureValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct TextureVisitor;
        impl<'de> Visitor<'de> for TextureVisitor {
            type Value = TextureValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a colour [r, g, b] or a texture table such as { type = \"checker\", even = [..], odd = [..], size = 1 } or { type = \"image\", file = \"wood.png\" }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<TextureValue, A::Error> {
                Triple::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(TextureValue::Color)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<TextureValue, A::Error> {
                match TextureTable::deserialize(de::value::MapAccessDeserializer::new(map))? {
                    TextureTable::Checker { even, odd, size } => Ok(TextureValue::Checker {
                        even,
                        odd,
                        size: size.unwrap_or(1.0),
                    }),
                    TextureTable::Image {
                        file,
                        scale,
                        offset,
                        wrap,
                        filter,
                    } => Ok(TextureValue::Image(ImageValue {
                        file,
                        scale,
                        offset,
                        wrap,
                        filter,
                    })),
                }
            }
        }
        deserializer.deserialize_any(TextureVisitor)
    }
}

/// `[[lights]]`.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum LightTable {
    Point {
        position: Triple,
        color: Option<Triple>,
        intensity: Option<f32>,
    },
    Directional {
        direction: Triple,
        color: Option<Triple>,
        intensity: Option<f32>,
    },
    Spot {
        position: Triple,
        direction: Triple,
        inner_angle: f32,
        outer_angle: f32,
        color: Option<Triple>,
        intensity: Option<f32>,
    },
    Rect {
        corner: Triple,
        edge1: Triple,
        edge2: Triple,
        radiance: Triple,
        samples: Option<u32>,
    },
    Disk {
        center: Triple,
        normal: Triple,
        radius: f32,
        radiance: Triple,
        samples: Option<u32>,
    },
    Sphere {
        center: Triple,
        radius: f32,
        radiance: Triple,
        samples: Option<u32>,
    },
}

/// `[[objects]]`.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObjectTable {
    Plane {
        point: Triple,
        normal: Triple,
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Sphere {
        center: Triple,
        radius: f32,
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Triangle {
        vertices: [Triple; 3],
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Box {
        min: Triple,
        max: Triple,
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Quad {
        corner: Triple,
        edge1: Triple,
        edge2: Triple,
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Disk {
        center: Triple,
        normal: Triple,
        radius: f32,
        material: Option<String>,
        velocity: Option<Triple>,
    },
    Mesh {
        file: String,
        smooth: Option<bool>,
        material: Option<String>,
        velocity: Option<Triple>,
        transform: Option<Vec<TransformOp>>,
        matrix: Option<[[f32; 4]; 4]>,
    },
    Instance {
        geometry: String,
        material: Option<String>,
        velocity: Option<Triple>,
        transform: Option<Vec<TransformOp>>,
        matrix: Option<[[f32; 4]; 4]>,
    },
    /// A glTF file's scene (see `crate::scene_file::gltf`).
    Gltf {
        file: String,
        scene: Option<usize>,
        material: Option<String>,
        velocity: Option<Triple>,
        transform: Option<Vec<TransformOp>>,
        matrix: Option<[[f32; 4]; 4]>,
    },
    Group {
        objects: Vec<ObjectTable>,
        material: Option<String>,
        velocity: Option<Triple>,
        transform: Option<Vec<TransformOp>>,
        matrix: Option<[[f32; 4]; 4]>,
    },
}

/// One step of a `transform` list: exactly one key.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformOp {
    pub scale: Option<ScaleValue>,
    pub rotate: Option<Rotation>,
    pub translate: Option<Triple>,
    pub matrix: Option<[[f32; 4]; 4]>,
}

/// `rotate = { axis = [x, y, z], degrees = d }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotation {
    pub axis: Triple,
    pub degrees: f32,
}

/// A uniform scale factor or one per axis.
#[derive(Debug, Clone, Copy)]
pub enum ScaleValue {
    Uniform(f32),
    PerAxis(Triple),
}

impl<'de> Deserialize<'de> for ScaleValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ScaleVisitor;
        impl<'de> Visitor<'de> for ScaleVisitor {
            type Value = ScaleValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or [x, y, z]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ScaleValue, E> {
                Ok(ScaleValue::Uniform(v as f32))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ScaleValue, E> {
                Ok(ScaleValue::Uniform(v as f32))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ScaleValue, E> {
                Ok(ScaleValue::Uniform(v as f32))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ScaleValue, A::Error> {
                Triple::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(ScaleValue::PerAxis)
            }
        }
        deserializer.deserialize_any(ScaleVisitor)
    }
}
