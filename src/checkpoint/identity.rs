//! A checkpoint's [`RenderIdentity`]: which scene and which settings it belongs to, how two
//! identities differ (in words a refusal can show), and the identity's bytes, which the farm's
//! parts record too.

use crate::render::{Crop, TILE_SIZE};
use crate::scene::identity::{self, ContentHash, ContentHasher};
use crate::scene::Scene;

use super::decode::{read_identity_fields, FieldReader};
use super::encode::write_identity_fields;
use super::CheckpointProblem;

/// Everything a checkpoint must agree on with the render that resumes it.
///
/// `scene_hash` is the scene's canonical content hash ([`crate::scene::identity::scene_hash`]):
/// the camera, materials, textures, lights, objects and geometry data as built, so comments,
/// formatting and key order in the file do not matter, but every value does; CPU kernels, thread
/// count and BVH layout do not enter it. `settings` lists every render setting by name (from the
/// one table [`crate::scene::identity::setting_fields`]), then the crop window, the sample range
/// and the tile size, all in the clear so that a mismatch can be explained; `settings_hash` covers
/// that list.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderIdentity {
    /// Version of the glint that wrote the checkpoint (sampling code may change between versions).
    pub glint_version: String,
    /// Canonical hash of the scene's content.
    pub scene_hash: ContentHash,
    /// Hash of [`RenderIdentity::settings`].
    pub settings_hash: ContentHash,
    /// Every setting that affects pixels, by name, with its value as text.
    pub settings: Vec<(String, String)>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The crop window, if any.
    pub crop: Option<Crop>,
    /// Samples `[first, end)` of each pixel.
    pub sample_range: (u32, u32),
}

impl RenderIdentity {
    /// The identity of a render of `scene` over `crop` and `sample_range` (as passed in
    /// [`crate::render::RenderOptions`]; `None` means the whole image and `[0, spp)`).
    pub fn of(scene: &Scene, crop: Option<Crop>, sample_range: Option<(u32, u32)>) -> Self {
        let settings = scene.settings();
        let sample_range = sample_range.unwrap_or((0, settings.spp));
        let crop_text = match crop {
            None => "whole image".to_string(),
            Some(c) => format!("[{}, {}) x [{}, {})", c.x0, c.x1, c.y0, c.y1),
        };
        let texts: Vec<(String, String)> = identity::setting_fields(settings)
            .iter()
            .map(|(name, value)| (name.to_string(), value.to_string()))
            .chain([
                ("crop".to_string(), crop_text),
                (
                    "sample range".to_string(),
                    format!("[{}, {})", sample_range.0, sample_range.1),
                ),
                ("tile size".to_string(), TILE_SIZE.to_string()),
            ])
            .collect();
        RenderIdentity {
            glint_version: env!("CARGO_PKG_VERSION").to_string(),
            scene_hash: identity::scene_hash(scene),
            settings_hash: settings_text_hash(&texts),
            settings: texts,
            width: settings.width,
            height: settings.height,
            crop,
            sample_range,
        }
    }

    /// What differs between a checkpoint's identity (`self`) and the current render's, as a
    /// human-readable list; empty when they agree.
    pub fn differences(&self, current: &RenderIdentity) -> Vec<String> {
        self.compare(current)
            .iter()
            .map(|d| d.describe("checkpoint", "this render"))
            .collect()
    }

    /// What differs between `self` and `other`, field by field; empty when they agree. Callers
    /// word the list for their files with [`Difference::describe`].
    pub fn compare(&self, other: &RenderIdentity) -> Vec<Difference> {
        let mut out = Vec::new();
        if self.glint_version != other.glint_version {
            out.push(Difference {
                field: IdentityField::GlintVersion,
                this: self.glint_version.clone(),
                other: other.glint_version.clone(),
            });
        }
        if self.scene_hash != other.scene_hash {
            out.push(Difference {
                field: IdentityField::SceneContent,
                this: self.scene_hash.to_string(),
                other: other.scene_hash.to_string(),
            });
        }
        let value = |list: &[(String, String)], name: &str| {
            list.iter()
                .find(|(n, _)| n == name)
                .map_or(identity::unlisted_setting(name).to_string(), |(_, v)| {
                    v.clone()
                })
        };
        let mut names: Vec<&str> = self.settings.iter().map(|(n, _)| n.as_str()).collect();
        for (name, _) in &other.settings {
            if !names.contains(&name.as_str()) {
                names.push(name);
            }
        }
        for name in names {
            let (this, that) = (value(&self.settings, name), value(&other.settings, name));
            // the sample range follows spp unless it was chosen explicitly
            let follows_spp = |list: &[(String, String)]| {
                value(list, "sample range") == format!("[0, {})", value(list, "spp"))
            };
            if name == "sample range" && follows_spp(&self.settings) && follows_spp(&other.settings)
            {
                continue;
            }
            if this != that {
                out.push(Difference {
                    field: IdentityField::Setting(name.to_string()),
                    this,
                    other: that,
                });
            }
        }
        if out.is_empty() && self.settings_hash != other.settings_hash {
            out.push(Difference {
                field: IdentityField::SettingsHash,
                this: self.settings_hash.to_string(),
                other: other.settings_hash.to_string(),
            });
        }
        out
    }
}

/// One way two [`RenderIdentity`]s differ: the field, and its value on each side as text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    /// What differs.
    pub field: IdentityField,
    /// Its value in the identity `compare` was called on.
    pub this: String,
    /// Its value in the identity it was compared with.
    pub other: String,
}

/// The parts of a [`RenderIdentity`] that can differ.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum IdentityField {
    /// The version of glint that made it.
    GlintVersion,
    /// The scene's canonical content hash (the values are the hashes, which mean nothing to a
    /// reader: [`Difference::describe`] leaves them out).
    SceneContent,
    /// A render setting, by its name in [`RenderIdentity::settings`].
    Setting(String),
    /// The settings' hash, when no setting's text differs (the values are the hashes).
    SettingsHash,
}

impl Difference {
    /// The difference in words, naming the two sides `this` and `other` (e.g. "checkpoint" and
    /// "this render"): `spp: checkpoint 16, this render 17`.
    pub fn describe(&self, this: &str, other: &str) -> String {
        match &self.field {
            IdentityField::GlintVersion => {
                format!(
                    "glint version: {this} {}, {other} {}",
                    self.this, self.other
                )
            }
            IdentityField::SceneContent => {
                "the scene's content differs (camera, materials, lights or objects)".into()
            }
            IdentityField::Setting(name) => {
                format!("{name}: {this} {}, {other} {}", self.this, self.other)
            }
            IdentityField::SettingsHash => "the render settings' hash differs".into(),
        }
    }
}

impl RenderIdentity {
    /// The identity as bytes (the layout checkpoints store it in), for other files that must
    /// record which render they belong to, such as the farm's parts. Two identities are equal
    /// exactly when their bytes are.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::new();
        write_identity_fields(self, &mut bytes).expect("writing to memory cannot fail");
        bytes
    }

    /// Reads an identity written by [`RenderIdentity::to_bytes`]; every byte must be used.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, CheckpointProblem> {
        let mut reader = FieldReader::new(bytes);
        let identity = read_identity_fields(&mut reader)?;
        if !reader.inner.is_empty() {
            return Err(CheckpointProblem::Corrupt(
                "bytes after the render identity".into(),
            ));
        }
        Ok(identity)
    }
}

/// The hash of a settings list as stored in a checkpoint.
fn settings_text_hash(fields: &[(String, String)]) -> ContentHash {
    let mut h = ContentHasher::new();
    h.str("glint render identity");
    h.u32(identity::IDENTITY_VERSION);
    h.len(fields.len());
    for (name, value) in fields {
        h.str(name);
        h.str(value);
    }
    h.finish()
}
