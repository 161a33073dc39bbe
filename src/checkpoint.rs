//! Checkpoints: everything a render has computed so far, in one binary file, so that an
//! interrupted render continues exactly where it stopped.
//!
//! A checkpoint stores the [`RenderState`] (tile layout, samples finished per tile, the film's
//! exact fixed-point sums and the ray counters) together with a [`RenderIdentity`]: hashes of the
//! scene's canonical content and of every setting that affects pixels. Because the film sums are
//! integers and every sample depends only on (seed, pixel, sample index), a resumed render ends
//! with exactly the bytes an uninterrupted render would have produced. A checkpoint that belongs
//! to another scene or other settings, or that is damaged, is refused with a
//! [`CheckpointError`] — never mixed in.
//!
//! # File format (version 4, all integers little-endian)
//!
//! | field | encoding |
//! |---|---|
//! | magic | the 8 bytes `GLINTCKP` |
//! | format version | `u32` ([`FORMAT_VERSION`]) |
//! | glint version | `u16` length + UTF-8 bytes |
//! | scene hash, settings hash | 16 bytes each (128-bit FNV-1a, little-endian; see [`RenderIdentity`]) |
//! | settings | `u16` count, then per setting its name and its value as text, each `u16` length + UTF-8 |
//! | width, height | `u32` each |
//! | crop | `u8` 0, or `u8` 1 + `x0 y0 x1 y1` as `u32` |
//! | sample range | `first`, `end` as `u32` |
//! | ray counters | camera, shadow, reflection, refraction, environment, emitter as `u64` |
//! | tiles | `u32` count, then per tile `x0 y0 width height next_sample` as `u32` |
//! | film | `u32` width, `u32` height, then per pixel (row-major) the sums r, g, b and the weight as zig-zag LEB128 `i128`, and the sample count as LEB128 `u32` |
//! | AOVs | `u16` bit mask of [`crate::aov::AovSet`] (0: none); then per pixel (row-major) its fixed-point AOV sums as zig-zag LEB128 `i128`, its id slots as LEB128 `u32` and, with `cost`, its ray count as LEB128 `u64` (see [`crate::aov::AovFilm`]) |
//! | checksum | CRC-32 (IEEE) of every byte before it, `u32` |
//!
//! Version 4 added the AOV section; a version-3 checkpoint is refused with the version message.
//!
//! Files are written atomically (a temporary file beside the destination, flushed to disk, then
//! renamed), so a crash or a `SIGKILL` leaves either the previous checkpoint or the new one.

use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::aov::{AovFilm, AovSet};
use crate::encoding::{
    push_varint, read_varint, unzigzag, zigzag, HashingWriter, MAX_VARINT_BYTES,
};
use crate::film::{Film, PixelSum};
use crate::image_io::{write_atomically, WriteError};
use crate::integrator::RayCounters;
use crate::render::{tiles, Crop, RenderState, Tile, TILE_SIZE};
use crate::scene::identity::{self, ContentHash, ContentHasher};
use crate::scene::Scene;

/// The first eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"GLINTCKP";

/// The version of the file layout this glint writes and reads.
pub const FORMAT_VERSION: u32 = 4;

/// Extension appended to the output path to name its checkpoint (`OUT.png` → `OUT.png.ckpt`).
pub const CHECKPOINT_EXTENSION: &str = "ckpt";

/// Bytes of the magic plus the format version, read before anything else.
const PREAMBLE_BYTES: u64 = 12;

/// The checkpoint that belongs to an output image: the output path with `.ckpt` appended.
pub fn checkpoint_path_for(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_os_string();
    name.push(".");
    name.push(CHECKPOINT_EXTENSION);
    PathBuf::from(name)
}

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
                .map_or("none".to_string(), |(_, v)| v.clone())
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

/// Why a checkpoint could not be written or was refused.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct CheckpointError {
    /// The checkpoint file.
    pub path: PathBuf,
    /// What is wrong.
    pub problem: CheckpointProblem,
}

/// What is wrong with a checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointProblem {
    /// The file could not be opened or read.
    #[error("cannot read the checkpoint: {0}")]
    Read(io::Error),
    /// The file could not be written.
    #[error("cannot write the checkpoint: {0}")]
    Write(#[source] WriteError),
    /// The file does not start with [`MAGIC`].
    #[error("not a glint checkpoint (it does not start with the bytes GLINTCKP)")]
    NotACheckpoint,
    /// The file has another layout version.
    #[error(
        "checkpoint format version {0} cannot be read by this glint (it reads version {FORMAT_VERSION})"
    )]
    UnsupportedVersion(u32),
    /// Truncated, damaged or internally inconsistent.
    #[error("the checkpoint is damaged ({0}); it was not used")]
    Corrupt(String),
    /// A valid checkpoint of another render.
    #[error("the checkpoint belongs to a different render ({0}); it was not used")]
    Mismatch(String),
}

impl CheckpointProblem {
    fn at(self, path: &Path) -> CheckpointError {
        CheckpointError {
            path: path.to_path_buf(),
            problem: self,
        }
    }
}

/// Writes `state` with its `identity` to `path` atomically.
pub fn save(
    path: &Path,
    identity: &RenderIdentity,
    state: &RenderState,
) -> Result<(), CheckpointError> {
    write_atomically(path, |temporary| {
        let file = File::create(temporary)?;
        let mut writer = HashingWriter::new(BufWriter::with_capacity(1 << 20, file));
        encode(identity, state, &mut writer)?;
        let checksum = writer.checksum();
        let mut inner = writer.into_inner();
        inner.write_all(&checksum.to_le_bytes())?;
        let file = inner.into_inner().map_err(|e| e.into_error())?;
        // on disk before the rename, so that a power loss cannot leave an empty checkpoint
        Ok(file.sync_all()?)
    })
    .map_err(|e| CheckpointProblem::Write(e).at(path))
}

/// The complete checkpoint bytes (including the checksum) of `state`, for tests and tools.
pub fn to_bytes(identity: &RenderIdentity, state: &RenderState) -> Vec<u8> {
    let mut writer = HashingWriter::new(Vec::new());
    encode(identity, state, &mut writer).expect("writing to memory cannot fail");
    let checksum = writer.checksum();
    let mut bytes = writer.into_inner();
    bytes.extend_from_slice(&checksum.to_le_bytes());
    bytes
}

/// Reads only the identity of the checkpoint at `path` (checking magic and version, not the
/// checksum): enough to tell which render it belongs to.
pub fn read_identity(path: &Path) -> Result<RenderIdentity, CheckpointError> {
    let file = File::open(path).map_err(|e| CheckpointProblem::Read(e).at(path))?;
    let mut reader = FieldReader::new(BufReader::new(file));
    read_preamble(&mut reader).map_err(|p| p.at(path))?;
    read_identity_fields(&mut reader).map_err(|p| p.at(path))
}

/// Loads the checkpoint at `path` for a render whose identity is `expected`.
///
/// Refuses a file that is not a checkpoint, has another format version, fails its checksum
/// (truncated or damaged), belongs to another render, or whose contents are inconsistent with
/// the render's tile layout.
pub fn load(path: &Path, expected: &RenderIdentity) -> Result<RenderState, CheckpointError> {
    let open = || File::open(path).map_err(|e| CheckpointProblem::Read(e).at(path));
    let length = open()?
        .metadata()
        .map_err(|e| CheckpointProblem::Read(e).at(path))?
        .len();
    // the preamble first, so that another kind of file gets the plainest message
    let mut reader = FieldReader::new(BufReader::new(open()?));
    read_preamble(&mut reader).map_err(|p| p.at(path))?;
    let upper_bound = maximum_size(expected);
    if length > upper_bound {
        return Err(CheckpointProblem::Corrupt(format!(
            "{length} bytes is more than a checkpoint of this render can hold ({upper_bound})"
        ))
        .at(path));
    }
    verify_checksum(BufReader::new(open()?), length).map_err(|p| p.at(path))?;
    let mut reader = FieldReader::new(BufReader::new(open()?).take(length - 4));
    decode_after_checksum(&mut reader, expected).map_err(|p| p.at(path))
}

/// Decodes checkpoint bytes (as written by [`save`] or [`to_bytes`]) for a render whose identity
/// is `expected`; the same checks as [`load`].
pub fn decode(bytes: &[u8], expected: &RenderIdentity) -> Result<RenderState, CheckpointProblem> {
    read_preamble(&mut FieldReader::new(bytes))?;
    if bytes.len() as u64 > maximum_size(expected) {
        return Err(CheckpointProblem::Corrupt(
            "more bytes than a checkpoint of this render can hold".into(),
        ));
    }
    verify_checksum(bytes, bytes.len() as u64)?;
    decode_after_checksum(&mut FieldReader::new(&bytes[..bytes.len() - 4]), expected)
}

/// Largest possible checkpoint of a render (every varint at its longest), so that a hostile
/// length is refused before anything is read.
fn maximum_size(expected: &RenderIdentity) -> u64 {
    let pixels = expected.width as u64 * expected.height as u64;
    let tiles = tiles(expected.width, expected.height, expected.crop).len() as u64;
    // the AOV section at most: 14 fixed sums, 2 ids and a ray count per pixel, within 16 varints
    4096 + tiles * 20
        + pixels * (4 * MAX_VARINT_BYTES as u64 + 5)
        + pixels * 16 * MAX_VARINT_BYTES as u64
}

fn read_preamble<R: Read>(reader: &mut FieldReader<R>) -> Result<(), CheckpointProblem> {
    let mut magic = [0u8; 8];
    let got = reader.read_up_to(&mut magic)?;
    if got < magic.len() || magic != MAGIC {
        return Err(
            if got < magic.len() && magic[..got] == MAGIC[..got] && got > 0 {
                CheckpointProblem::Corrupt(format!("truncated after {got} bytes"))
            } else {
                CheckpointProblem::NotACheckpoint
            },
        );
    }
    let version = reader.u32()?;
    if version != FORMAT_VERSION {
        return Err(CheckpointProblem::UnsupportedVersion(version));
    }
    Ok(())
}

fn verify_checksum(source: impl Read, length: u64) -> Result<(), CheckpointProblem> {
    if length < PREAMBLE_BYTES + 4 {
        return Err(CheckpointProblem::Corrupt(format!(
            "truncated: only {length} bytes"
        )));
    }
    let mut hasher = crc32fast::Hasher::new();
    let mut body = source.take(length - 4);
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = body
            .read(&mut buffer)
            .map_err(|e| CheckpointProblem::Corrupt(e.to_string()))?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    let mut stored = [0u8; 4];
    body.into_inner()
        .read_exact(&mut stored)
        .map_err(|_| CheckpointProblem::Corrupt("truncated before the checksum".into()))?;
    if hasher.finalize() != u32::from_le_bytes(stored) {
        return Err(CheckpointProblem::Corrupt(
            "checksum mismatch: the file is truncated or was modified".into(),
        ));
    }
    Ok(())
}

/// The whole checkpoint except its checksum, once the checksum is known to be right: the
/// identity must match, then the state must fit the render's tile layout exactly.
fn decode_after_checksum<R: Read>(
    reader: &mut FieldReader<R>,
    expected: &RenderIdentity,
) -> Result<RenderState, CheckpointProblem> {
    read_preamble(reader)?;
    let identity = read_identity_fields(reader)?;
    let differences = identity.differences(expected);
    if !differences.is_empty() {
        return Err(CheckpointProblem::Mismatch(differences.join("; ")));
    }
    let corrupt = |what: String| CheckpointProblem::Corrupt(what);
    let counters = RayCounters {
        camera: reader.u64()?,
        shadow: reader.u64()?,
        reflection: reader.u64()?,
        refraction: reader.u64()?,
        environment: reader.u64()?,
        emitter: reader.u64()?,
    };
    let expected_tiles = tiles(expected.width, expected.height, expected.crop);
    let tile_count = reader.u32()? as usize;
    if tile_count != expected_tiles.len() {
        return Err(corrupt(format!(
            "{tile_count} tiles, but this render has {}",
            expected_tiles.len()
        )));
    }
    let (first, end) = expected.sample_range;
    let mut tile_samples = Vec::with_capacity(tile_count);
    for expected_tile in &expected_tiles {
        let tile = Tile {
            x0: reader.u32()?,
            y0: reader.u32()?,
            width: reader.u32()?,
            height: reader.u32()?,
        };
        if tile != *expected_tile {
            return Err(corrupt(format!(
                "tile {tile:?} does not match the layout {expected_tile:?}"
            )));
        }
        let next = reader.u32()?;
        if !(first..=end).contains(&next) {
            return Err(corrupt(format!(
                "a tile is at sample {next}, outside the sample range [{first}, {end}]"
            )));
        }
        tile_samples.push(next);
    }
    let (width, height) = (reader.u32()?, reader.u32()?);
    if (width, height) != (expected.width, expected.height) {
        return Err(corrupt(format!(
            "the film is {width}x{height}, the render {}x{}",
            expected.width, expected.height
        )));
    }
    let mut film = Film::new(width, height);
    for pixel in film.pixels_mut() {
        *pixel = PixelSum {
            rgb: [reader.i128()?, reader.i128()?, reader.i128()?],
            weight: reader.i128()?,
            count: reader.varint_u32()?,
        };
    }
    let aov = read_aovs(reader, width, height)?;
    if reader.read_up_to(&mut [0u8; 1])? != 0 {
        return Err(corrupt("unexpected bytes after the AOVs".into()));
    }
    // every pixel must hold exactly the samples its tile claims: catches a checkpoint whose
    // film and tile table disagree even though the checksum is right
    let mut covered = vec![false; width as usize * height as usize];
    for (tile, &next) in expected_tiles.iter().zip(&tile_samples) {
        for y in tile.y0..tile.y0 + tile.height {
            for x in tile.x0..tile.x0 + tile.width {
                covered[(y * width + x) as usize] = true;
                let count = film.pixel(x, y).count;
                if count != next - first {
                    return Err(corrupt(format!(
                        "pixel ({x}, {y}) holds {count} samples, its tile claims {}",
                        next - first
                    )));
                }
            }
        }
    }
    if let Some(i) = film
        .pixels()
        .iter()
        .zip(&covered)
        .position(|(p, &inside)| !inside && *p != PixelSum::default())
    {
        return Err(corrupt(format!(
            "pixel ({}, {}) lies outside the rendered window but holds samples",
            i as u32 % width,
            i as u32 / width
        )));
    }
    Ok(RenderState {
        film,
        tiles: expected_tiles,
        tile_samples,
        counters,
        aov,
    })
}

/// The AOV section (see the module documentation).
fn read_aovs<R: Read>(
    reader: &mut FieldReader<R>,
    width: u32,
    height: u32,
) -> Result<Option<AovFilm>, CheckpointProblem> {
    let bits = reader.u16()?;
    if bits == 0 {
        return Ok(None);
    }
    let set = AovSet::from_bits(bits)
        .ok_or_else(|| CheckpointProblem::Corrupt(format!("unknown AOV bits {bits:#x}")))?;
    let mut aov = AovFilm::new(set, width, height);
    let (fixed, ids) = (aov.fixed_per_pixel(), aov.ids_per_pixel());
    let with_cost = !aov.cost().is_empty();
    for i in 0..width as usize * height as usize {
        for c in 0..fixed {
            aov.fixed_sums_mut()[i * fixed + c] = reader.i128()?;
        }
        for c in 0..ids {
            aov.id_slots_mut()[i * ids + c] = reader.varint_u32()?;
        }
        if with_cost {
            let rays = reader.varint()?;
            aov.cost_mut()[i] = u64::try_from(rays).map_err(|_| {
                CheckpointProblem::Corrupt(format!("a ray count of {rays} is out of range"))
            })?;
        }
    }
    Ok(Some(aov))
}

fn write_aovs(aov: Option<&AovFilm>, out: &mut impl Write) -> io::Result<()> {
    let Some(aov) = aov else {
        return out.write_all(&0u16.to_le_bytes());
    };
    out.write_all(&aov.set().bits().to_le_bytes())?;
    let (fixed, ids) = (aov.fixed_per_pixel(), aov.ids_per_pixel());
    let mut scratch = Vec::with_capacity((fixed + ids + 1) * MAX_VARINT_BYTES);
    for i in 0..(aov.width() * aov.height()) as usize {
        scratch.clear();
        for &v in &aov.fixed_sums()[i * fixed..(i + 1) * fixed] {
            push_varint(&mut scratch, zigzag(v));
        }
        for &v in &aov.id_slots()[i * ids..(i + 1) * ids] {
            push_varint(&mut scratch, v as u128);
        }
        if let Some(&rays) = aov.cost().get(i) {
            push_varint(&mut scratch, rays as u128);
        }
        out.write_all(&scratch)?;
    }
    Ok(())
}

fn read_identity_fields<R: Read>(
    reader: &mut FieldReader<R>,
) -> Result<RenderIdentity, CheckpointProblem> {
    let version_length = reader.u16()? as usize;
    let mut version = vec![0u8; version_length];
    reader.exact(&mut version)?;
    let glint_version = String::from_utf8(version)
        .map_err(|_| CheckpointProblem::Corrupt("the glint version is not UTF-8".into()))?;
    let scene_hash = ContentHash(u128::from_le_bytes(reader.array()?));
    let settings_hash = ContentHash(u128::from_le_bytes(reader.array()?));
    let count = reader.u16()? as usize;
    let mut settings = Vec::with_capacity(count.min(256));
    for _ in 0..count {
        let mut text = || -> Result<String, CheckpointProblem> {
            let length = reader.u16()? as usize;
            let mut bytes = vec![0u8; length];
            reader.exact(&mut bytes)?;
            String::from_utf8(bytes)
                .map_err(|_| CheckpointProblem::Corrupt("a setting is not UTF-8".into()))
        };
        let name = text()?;
        settings.push((name, text()?));
    }
    let (width, height) = (reader.u32()?, reader.u32()?);
    let crop = match reader.u8()? {
        0 => None,
        1 => Some(Crop {
            x0: reader.u32()?,
            y0: reader.u32()?,
            x1: reader.u32()?,
            y1: reader.u32()?,
        }),
        other => {
            return Err(CheckpointProblem::Corrupt(format!(
                "invalid crop flag {other}"
            )))
        }
    };
    let sample_range = (reader.u32()?, reader.u32()?);
    Ok(RenderIdentity {
        glint_version,
        scene_hash,
        settings_hash,
        settings,
        width,
        height,
        crop,
        sample_range,
    })
}

fn write_identity_fields(identity: &RenderIdentity, out: &mut impl Write) -> io::Result<()> {
    let version = identity.glint_version.as_bytes();
    let version = &version[..version.len().min(u16::MAX as usize)];
    out.write_all(&(version.len() as u16).to_le_bytes())?;
    out.write_all(version)?;
    out.write_all(&identity.scene_hash.0.to_le_bytes())?;
    out.write_all(&identity.settings_hash.0.to_le_bytes())?;
    out.write_all(&(identity.settings.len() as u16).to_le_bytes())?;
    for (name, value) in &identity.settings {
        for text in [name, value] {
            let bytes = &text.as_bytes()[..text.len().min(u16::MAX as usize)];
            out.write_all(&(bytes.len() as u16).to_le_bytes())?;
            out.write_all(bytes)?;
        }
    }
    for v in [identity.width, identity.height] {
        out.write_all(&v.to_le_bytes())?;
    }
    match identity.crop {
        None => out.write_all(&[0])?,
        Some(c) => {
            out.write_all(&[1])?;
            for v in [c.x0, c.y0, c.x1, c.y1] {
                out.write_all(&v.to_le_bytes())?;
            }
        }
    }
    for v in [identity.sample_range.0, identity.sample_range.1] {
        out.write_all(&v.to_le_bytes())?;
    }
    Ok(())
}

fn encode(identity: &RenderIdentity, state: &RenderState, out: &mut impl Write) -> io::Result<()> {
    out.write_all(&MAGIC)?;
    out.write_all(&FORMAT_VERSION.to_le_bytes())?;
    write_identity_fields(identity, out)?;
    let c = &state.counters;
    for v in [
        c.camera,
        c.shadow,
        c.reflection,
        c.refraction,
        c.environment,
        c.emitter,
    ] {
        out.write_all(&v.to_le_bytes())?;
    }
    out.write_all(&(state.tiles.len() as u32).to_le_bytes())?;
    for (tile, &next) in state.tiles.iter().zip(&state.tile_samples) {
        for v in [tile.x0, tile.y0, tile.width, tile.height, next] {
            out.write_all(&v.to_le_bytes())?;
        }
    }
    out.write_all(&state.film.width().to_le_bytes())?;
    out.write_all(&state.film.height().to_le_bytes())?;
    let mut scratch = Vec::with_capacity(4 * MAX_VARINT_BYTES + 5);
    for pixel in state.film.pixels() {
        scratch.clear();
        for v in [pixel.rgb[0], pixel.rgb[1], pixel.rgb[2], pixel.weight] {
            push_varint(&mut scratch, zigzag(v));
        }
        push_varint(&mut scratch, pixel.count as u128);
        out.write_all(&scratch)?;
    }
    write_aovs(state.aov.as_ref(), out)
}

/// Reads fixed-size fields and varints, turning a short read into a "truncated" problem.
struct FieldReader<R> {
    inner: R,
}

impl<R: Read> FieldReader<R> {
    fn new(inner: R) -> Self {
        FieldReader { inner }
    }

    /// Reads as many bytes as are available up to `buffer.len()`; returns how many.
    fn read_up_to(&mut self, buffer: &mut [u8]) -> Result<usize, CheckpointProblem> {
        let mut filled = 0;
        while filled < buffer.len() {
            match self.inner.read(&mut buffer[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(CheckpointProblem::Read(e)),
            }
        }
        Ok(filled)
    }

    fn exact(&mut self, buffer: &mut [u8]) -> Result<(), CheckpointProblem> {
        if self.read_up_to(buffer)? < buffer.len() {
            return Err(CheckpointProblem::Corrupt("truncated".into()));
        }
        Ok(())
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CheckpointProblem> {
        let mut bytes = [0u8; N];
        self.exact(&mut bytes)?;
        Ok(bytes)
    }

    fn u8(&mut self) -> Result<u8, CheckpointProblem> {
        Ok(self.array::<1>()?[0])
    }

    fn u16(&mut self) -> Result<u16, CheckpointProblem> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    fn u32(&mut self) -> Result<u32, CheckpointProblem> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    fn u64(&mut self) -> Result<u64, CheckpointProblem> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    fn varint(&mut self) -> Result<u128, CheckpointProblem> {
        read_varint(|| self.u8())?
            .ok_or_else(|| CheckpointProblem::Corrupt("an over-long number".into()))
    }

    fn i128(&mut self) -> Result<i128, CheckpointProblem> {
        Ok(unzigzag(self.varint()?))
    }

    fn varint_u32(&mut self) -> Result<u32, CheckpointProblem> {
        u32::try_from(self.varint()?)
            .map_err(|_| CheckpointProblem::Corrupt("a sample count out of range".into()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Color;
    use crate::scene_file::parse_scene;

    const SCENE: &str = r#"
        [render]
        width = 20
        height = 17
        spp = 3
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        [[lights]]
        type = "point"
        position = [0, 4, 4]
        intensity = 20
        [[objects]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
    "#;

    fn scene(text: &str) -> Scene {
        parse_scene(text, Path::new("test.toml")).unwrap()
    }

    /// A state whose pixels hold the samples their tiles claim, with awkward values.
    fn partial_state(scene: &Scene) -> RenderState {
        let mut state = RenderState::new(scene, None, 0);
        for (i, tile) in state.tiles.clone().iter().enumerate() {
            let samples = (i % 4) as u32; // 0 to 3 of the scene's 3 spp
            state.tile_samples[i] = samples;
            for y in tile.y0..tile.y0 + tile.height {
                for x in tile.x0..tile.x0 + tile.width {
                    let p = state.film.pixel_mut(x, y);
                    for s in 0..samples {
                        p.add_sample(Color::new(x as f32 * 0.1, -(y as f32), 1e9), 0.5 + s as f32);
                    }
                }
            }
        }
        state.counters = RayCounters {
            camera: 1,
            shadow: u64::MAX,
            reflection: 3,
            refraction: 4,
            environment: 5,
            emitter: 6,
        };
        state
    }

    #[test]
    fn aov_sums_round_trip_and_the_old_version_is_refused_by_number() {
        let scene = scene(SCENE);
        let identity = RenderIdentity::of(&scene, None, Some((0, 2)));
        let options = crate::render::RenderOptions {
            sample_range: Some((0, 2)),
            aovs: AovSet::all(),
            ..Default::default()
        };
        let state = crate::render::render(&scene, &options, None).unwrap().state;
        let aov = state.aov.as_ref().unwrap();
        assert!(aov.fixed_sums().iter().any(|&v| v != 0) && aov.cost().iter().all(|&c| c > 0));
        let mut bytes = to_bytes(&identity, &state);
        assert_eq!(decode(&bytes, &identity).unwrap(), state);
        // the same bytes claiming version 3 (no AOV section) are refused by their version
        bytes[8..12].copy_from_slice(&3u32.to_le_bytes());
        let e = decode(&bytes, &identity).unwrap_err().to_string();
        assert!(e.contains("version 3 cannot be read"), "{e}");
    }

    #[test]
    fn a_checkpoint_round_trips_exactly() {
        let scene = scene(SCENE);
        let identity = RenderIdentity::of(&scene, None, None);
        let state = partial_state(&scene);
        let bytes = to_bytes(&identity, &state);
        assert_eq!(&bytes[..8], b"GLINTCKP");
        assert_eq!(decode(&bytes, &identity).unwrap(), state);
        // and through a file
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png.ckpt");
        save(&path, &identity, &state).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        assert_eq!(load(&path, &identity).unwrap(), state);
        assert_eq!(read_identity(&path).unwrap(), identity);
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
    }

    #[test]
    fn the_field_reader_reads_varints_and_refuses_over_long_ones() {
        // the encoding itself is tested in `crate::encoding`; here, the reader's use of it
        let mut bytes = Vec::new();
        for v in [i128::MIN, -1, 300] {
            push_varint(&mut bytes, zigzag(v));
        }
        let mut reader = FieldReader::new(bytes.as_slice());
        assert_eq!(reader.i128().unwrap(), i128::MIN);
        assert_eq!(reader.i128().unwrap(), -1);
        assert_eq!(reader.i128().unwrap(), 300);
        assert!(matches!(reader.i128(), Err(CheckpointProblem::Corrupt(m)) if m == "truncated"));
        // 19 bytes of continuation are over-long
        let mut reader = FieldReader::new([0xffu8; 20].as_slice());
        assert!(matches!(
            reader.varint(),
            Err(CheckpointProblem::Corrupt(m)) if m.contains("over-long")
        ));
    }

    #[test]
    fn every_truncation_and_every_bit_flip_is_refused() {
        let scene = scene(SCENE);
        let identity = RenderIdentity::of(&scene, None, None);
        let bytes = to_bytes(&identity, &partial_state(&scene));
        for length in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
            assert!(
                decode(&bytes[..length], &identity).is_err(),
                "truncated to {length} bytes"
            );
        }
        for position in (0..bytes.len()).step_by(5) {
            let mut damaged = bytes.clone();
            damaged[position] ^= 0x10;
            assert!(decode(&damaged, &identity).is_err(), "flip at {position}");
        }
        let mut damaged = bytes.clone();
        damaged[0] = b'X';
        assert!(matches!(
            decode(&damaged, &identity),
            Err(CheckpointProblem::NotACheckpoint)
        ));
        let mut other_version = bytes.clone();
        other_version[8] = 9;
        assert!(matches!(
            decode(&other_version, &identity),
            Err(CheckpointProblem::UnsupportedVersion(9))
        ));
        assert!(matches!(
            decode(b"", &identity),
            Err(CheckpointProblem::NotACheckpoint)
        ));
    }

    #[test]
    fn another_scene_or_other_settings_are_a_mismatch_that_names_the_difference() {
        let scene_a = scene(SCENE);
        let identity = RenderIdentity::of(&scene_a, None, None);
        let bytes = to_bytes(&identity, &partial_state(&scene_a));
        let refused = |other: &RenderIdentity| match decode(&bytes, other) {
            Err(CheckpointProblem::Mismatch(m)) => m,
            other => panic!("expected a mismatch, got {other:?}"),
        };
        let moved = scene(&SCENE.replace("radius = 1", "radius = 1.0001"));
        assert!(refused(&RenderIdentity::of(&moved, None, None)).contains("scene's content"));
        let more_samples = scene(&SCENE.replace("spp = 3", "spp = 4"));
        assert!(refused(&RenderIdentity::of(&more_samples, None, None))
            .contains("spp: checkpoint 3, this render 4"));
        assert_eq!(
            identity.compare(&RenderIdentity::of(&more_samples, None, None)),
            vec![Difference {
                field: IdentityField::Setting("spp".into()),
                this: "3".into(),
                other: "4".into(),
            }]
        );
        let other_sampler = scene(&SCENE.replace("spp = 3", "spp = 3\nsampler = \"independent\""));
        assert!(refused(&RenderIdentity::of(&other_sampler, None, None))
            .contains("sampler: checkpoint sobol, this render independent"));
        let cropped = Crop {
            x0: 0,
            y0: 0,
            x1: 5,
            y1: 5,
        };
        assert!(refused(&RenderIdentity::of(&scene_a, Some(cropped), None)).contains("crop"));
        // formatting and comments do not change the identity
        let reformatted = scene(&format!("# a comment\n{}", SCENE.replace("= ", "=  ")));
        assert_eq!(RenderIdentity::of(&reformatted, None, None), identity);
    }

    #[test]
    fn a_state_inconsistent_with_its_tiles_is_refused_even_with_a_good_checksum() {
        let scene = scene(SCENE);
        let identity = RenderIdentity::of(&scene, None, None);
        let mut state = partial_state(&scene);
        state.film.pixel_mut(0, 0).count += 1;
        let bytes = to_bytes(&identity, &state);
        match decode(&bytes, &identity) {
            Err(CheckpointProblem::Corrupt(m)) => assert!(m.contains("pixel (0, 0)"), "{m}"),
            other => panic!("{other:?}"),
        }
        let mut beyond = partial_state(&scene);
        beyond.tile_samples[0] = 4;
        assert!(matches!(
            decode(&to_bytes(&identity, &beyond), &identity),
            Err(CheckpointProblem::Corrupt(_))
        ));
    }

    #[test]
    fn the_checkpoint_path_appends_the_extension() {
        assert_eq!(
            checkpoint_path_for(Path::new("out/a.png")),
            PathBuf::from("out/a.png.ckpt")
        );
    }
}
