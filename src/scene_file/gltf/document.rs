//! Reading a glTF file: `.gltf` JSON or `.glb` containers, buffers (the GLB chunk, external
//! files, base64 `data:` URIs), the checks that make every later accessor read safe (views and
//! accessors inside their buffers, element sizes and strides), `extensionsRequired`, and images
//! decoded once each into [`crate::texture::ImageTexture`].
//!
//! glint reads buffers and images itself rather than through `gltf::import`: that function
//! unwraps the percent-decoding of URIs and slices image buffer views without checking their
//! bounds, so a malformed file could panic inside it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use gltf::accessor::Accessor;

use super::GltfError;
use crate::texture::{ColorSpace, ImageTexture};

/// The extensions glint implements (or deliberately treats as optional hints); a required
/// extension outside this list refuses the file.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_materials_unlit",
    "KHR_texture_transform",
    "EXT_mesh_gpu_instancing",
];

/// A parsed file with its buffers loaded and checked.
pub struct Document {
    /// The file, for messages.
    pub path: PathBuf,
    /// The parsed JSON.
    pub gltf: Arc<gltf::Document>,
    /// Buffer contents by buffer index (each at least the declared length).
    pub buffers: Vec<Vec<u8>>,
    /// Non-fatal notes (unknown optional extensions, skipped content).
    pub notes: Vec<String>,
    images: HashMap<(usize, bool), Arc<ImageTexture>>,
}

impl Document {
    /// Reads, parses and checks `path`.
    pub fn open(path: &Path) -> Result<Document, GltfError> {
        let bytes = std::fs::read(path)
            .map_err(|e| GltfError::new(path, "", format!("cannot read the file: {e}")))?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses and checks a file already in memory (`path` is for messages and relative URIs).
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Document, GltfError> {
        let fail = |key: &str, message: String| GltfError::new(path, key, message);
        let looks_binary = bytes.starts_with(b"glTF");
        let what = if looks_binary { "GLB" } else { "glTF JSON" };
        // required extensions are checked before validation, which would reject an unknown one
        // with a less helpful message
        let parsed = gltf::Gltf::from_slice_without_validation(bytes)
            .map_err(|e| fail("", format!("not a valid {what} file: {}", describe(&e))))?;
        let gltf::Gltf { document, blob } = parsed;
        for name in document.extensions_required() {
            if !SUPPORTED_EXTENSIONS.contains(&name) {
                return Err(fail(
                    "extensionsRequired",
                    format!("the file requires the extension {name}, which glint does not support"),
                ));
            }
        }
        let json = document.into_json();
        // gltf-json's validation indexes the accessor list with POSITION's index unchecked (a
        // panic for an index past the list), so attribute indices are checked first
        for (m, mesh) in json.meshes.iter().enumerate() {
            for (p, primitive) in mesh.primitives.iter().enumerate() {
                for (semantic, index) in &primitive.attributes {
                    if index.value() >= json.accessors.len() {
                        let name = match semantic {
                            gltf::json::validation::Checked::Valid(s) => s.to_string(),
                            gltf::json::validation::Checked::Invalid => "?".to_string(),
                        };
                        return Err(fail(
                            &format!("meshes[{m}].primitives[{p}].attributes.{name}"),
                            format!(
                                "accessor {} does not exist ({} accessors)",
                                index.value(),
                                json.accessors.len()
                            ),
                        ));
                    }
                }
            }
        }
        check_unwrapped(&json).map_err(|(key, message)| fail(&key, message))?;
        let document = gltf::Document::from_json(json)
            .map_err(|e| fail("", format!("not a valid {what} file: {}", describe(&e))))?;
        let mut notes = Vec::new();
        for name in document.extensions_used() {
            if !SUPPORTED_EXTENSIONS.contains(&name) {
                notes.push(format!(
                    "{}: optional extension {name} is not supported and is ignored",
                    path.display()
                ));
            }
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let mut buffers = Vec::new();
        let mut blob = blob;
        for buffer in document.buffers() {
            let key = format!("buffers[{}]", buffer.index());
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                    fail(
                        &key,
                        "refers to the GLB binary chunk, which is missing".into(),
                    )
                })?,
                gltf::buffer::Source::Uri(uri) => {
                    read_uri(base, uri).map_err(|m| fail(&format!("{key}.uri"), m))?
                }
            };
            if data.len() < buffer.length() {
                return Err(fail(
                    &format!("{key}.byteLength"),
                    format!(
                        "declares {} bytes but the data has only {}",
                        buffer.length(),
                        data.len()
                    ),
                ));
            }
            buffers.push(data);
        }
        for view in document.views() {
            let len = buffers[view.buffer().index()].len();
            let end = view.offset().checked_add(view.length());
            if end.is_none_or(|end| end > len) {
                return Err(fail(
                    &format!("bufferViews[{}]", view.index()),
                    format!(
                        "bytes {}..{} lie outside buffer {} ({len} bytes)",
                        view.offset(),
                        view.offset().saturating_add(view.length()),
                        view.buffer().index()
                    ),
                ));
            }
        }
        let doc = Document {
            path: path.to_path_buf(),
            gltf: Arc::new(document),
            buffers,
            notes,
            images: HashMap::new(),
        };
        for accessor in doc.gltf.accessors() {
            doc.check_accessor(&accessor)?;
        }
        Ok(doc)
    }

    /// An error about this file at JSON path `key`.
    pub fn error(&self, key: impl Into<String>, message: impl Into<String>) -> GltfError {
        GltfError::new(&self.path, key, message)
    }

    /// Checks that every byte an accessor reads lies inside its view (base data and sparse
    /// substitution), so that the crate's readers never index out of bounds.
    fn check_accessor(&self, accessor: &Accessor) -> Result<(), GltfError> {
        let key = format!("accessors[{}]", accessor.index());
        let count = accessor.count();
        if count == 0 {
            return Err(self.error(key, "has count 0"));
        }
        let element = accessor.size();
        if let Some(view) = accessor.view() {
            check_strided(
                view.length(),
                view.stride(),
                accessor.offset(),
                count,
                element,
            )
            .map_err(|m| self.error(&key, m))?;
        }
        if let Some(sparse) = accessor.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(self.error(
                    format!("{key}.sparse.count"),
                    format!("{n} substitutions for an accessor of {count} elements"),
                ));
            }
            let indices = sparse.indices();
            let size = match indices.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            check_strided(indices.view().length(), None, indices.offset(), n, size)
                .map_err(|m| self.error(format!("{key}.sparse.indices"), m))?;
            let values = sparse.values();
            check_strided(values.view().length(), None, values.offset(), n, element)
                .map_err(|m| self.error(format!("{key}.sparse.values"), m))?;
        }
        Ok(())
    }

    /// The buffer contents for the crate's readers.
    pub fn buffer_data<'s>(&'s self) -> impl Fn(gltf::Buffer<'_>) -> Option<&'s [u8]> + Clone + 's {
        move |b: gltf::Buffer| self.buffers.get(b.index()).map(|v| v.as_slice())
    }

    /// Image `index` decoded as colour (sRGB) or data (linear), loaded once per use.
    pub fn image(
        &mut self,
        index: usize,
        srgb: bool,
        key: &str,
    ) -> Result<Arc<ImageTexture>, GltfError> {
        if let Some(t) = self.images.get(&(index, srgb)) {
            return Ok(t.clone());
        }
        let image = self
            .gltf
            .images()
            .nth(index)
            .ok_or_else(|| self.error(key, format!("image {index} does not exist")))?;
        let ikey = format!("images[{index}]");
        let (bytes, name) = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let data = &self.buffers[view.buffer().index()];
                // views were checked against their buffers in `from_bytes`
                let slice = data[view.offset()..view.offset() + view.length()].to_vec();
                (slice, format!("{} ({ikey})", self.path.display()))
            }
            gltf::image::Source::Uri { uri, .. } => {
                let base = self.path.parent().unwrap_or(Path::new("."));
                let bytes =
                    read_uri(base, uri).map_err(|m| self.error(format!("{ikey}.uri"), m))?;
                let name = if uri.starts_with("data:") {
                    format!("{} ({ikey})", self.path.display())
                } else {
                    base.join(uri).display().to_string()
                };
                (bytes, name)
            }
        };
        let space = if srgb {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        };
        let texture = ImageTexture::decode(&bytes, space, &name)
            .map_err(|e| self.error(format!("{key} → {ikey}"), e.0))?;
        let texture = Arc::new(texture);
        self.images.insert((index, srgb), texture.clone());
        Ok(texture)
    }

    /// Bytes held by decoded images so far.
    pub fn image_bytes(&self) -> usize {
        self.images.values().map(|t| t.memory_bytes()).sum()
    }
}

/// What the crate's accessors `unwrap` without its validation having checked it: an image
/// from a buffer view needs a `mimeType` and every image a source; a camera's `type` must
/// match the projection object it has.
fn check_unwrapped(json: &gltf::json::Root) -> Result<(), (String, String)> {
    for (i, image) in json.images.iter().enumerate() {
        if image.buffer_view.is_some() && image.mime_type.is_none() {
            return Err((
                format!("images[{i}].mimeType"),
                "is required for an image in a buffer view".into(),
            ));
        }
        if image.buffer_view.is_none() && image.uri.is_none() {
            return Err((
                format!("images[{i}]"),
                "has neither a uri nor a bufferView".into(),
            ));
        }
    }
    for (i, camera) in json.cameras.iter().enumerate() {
        use gltf::json::camera::Type;
        use gltf::json::validation::Checked;
        let ok = match camera.type_ {
            Checked::Valid(Type::Orthographic) => camera.orthographic.is_some(),
            Checked::Valid(Type::Perspective) => camera.perspective.is_some(),
            Checked::Invalid => true, // reported by the validation
        };
        if !ok {
            return Err((
                format!("cameras[{i}]"),
                "its `type` names a projection the camera does not define".into(),
            ));
        }
    }
    Ok(())
}

/// A one-line description of a crate error (its JSON errors carry line and column).
fn describe(e: &gltf::Error) -> String {
    match e {
        gltf::Error::Validation(errors) => errors
            .iter()
            .take(3)
            .map(|(path, err)| format!("{path}: {err}"))
            .collect::<Vec<_>>()
            .join("; "),
        other => other.to_string(),
    }
}

/// Checks `offset + stride·(count − 1) + element ≤ length` without overflow.
fn check_strided(
    length: usize,
    stride: Option<usize>,
    offset: usize,
    count: usize,
    element: usize,
) -> Result<(), String> {
    let stride = stride.unwrap_or(element);
    if stride < element {
        return Err(format!(
            "byte stride {stride} is smaller than its {element}-byte elements"
        ));
    }
    let end = stride
        .checked_mul(count.saturating_sub(1))
        .and_then(|b| b.checked_add(element))
        .and_then(|b| b.checked_add(offset));
    match end {
        Some(end) if end <= length => Ok(()),
        _ => Err(format!(
            "{count} elements of {element} bytes (stride {stride}) from offset {offset} do not fit in a {length}-byte view"
        )),
    }
}

/// The bytes behind a buffer or image URI: a `data:` URI (base64) or a file relative to `base`.
pub fn read_uri(base: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((header, payload)) = rest.split_once(',') else {
            return Err("a data: URI without a comma".into());
        };
        if !header.ends_with(";base64") {
            return Err(format!("data: URI `{header}` is not base64"));
        }
        return decode_base64(payload).ok_or_else(|| "invalid base64 in a data: URI".into());
    }
    let file = uri_file(base, uri)?;
    std::fs::read(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))
}

/// The file a non-`data:` URI names, relative to `base` (the .gltf's folder): percent-decoded,
/// URLs refused. Shared with `scene_file::references`, so that the files a farm ships
/// are exactly the ones the importer reads.
pub fn uri_file(base: &Path, uri: &str) -> Result<std::path::PathBuf, String> {
    if uri.contains("://") {
        return Err(format!(
            "`{}` is not a relative file name (glint reads no URLs)",
            truncate(uri)
        ));
    }
    let name = percent_decode(uri)
        .ok_or_else(|| format!("`{}` is not valid percent-encoded UTF-8", truncate(uri)))?;
    Ok(base.join(&name))
}

fn truncate(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

/// `%XX` escapes undone; `None` unless the result is UTF-8.
pub(crate) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Standard base64 (RFC 4648, `=` padding optional, whitespace refused).
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    fn value(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    }
    let s = s.trim_end_matches('=').as_bytes();
    if s.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    for chunk in s.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k);
        }
        let bytes = acc.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_known_strings() {
        assert_eq!(decode_base64("").unwrap(), b"");
        assert_eq!(decode_base64("Zg==").unwrap(), b"f");
        assert_eq!(decode_base64("Zm8=").unwrap(), b"fo");
        assert_eq!(decode_base64("Zm9v").unwrap(), b"foo");
        assert_eq!(decode_base64("Zm9vYmFy").unwrap(), b"foobar");
        assert!(decode_base64("Zm9v!").is_none());
        assert!(decode_base64("Z").is_none());
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").unwrap(), "a b.bin");
        assert!(percent_decode("bad%zz").is_none());
        assert!(percent_decode("bad%ff").is_none(), "not UTF-8");
        assert!(percent_decode("cut%2").is_none());
    }

    #[test]
    fn strided_bounds() {
        assert!(check_strided(12, None, 0, 1, 12).is_ok());
        assert!(check_strided(36, Some(12), 0, 3, 12).is_ok());
        assert!(check_strided(35, Some(12), 0, 3, 12).is_err());
        assert!(check_strided(100, Some(4), 0, 2, 12).is_err());
        assert!(check_strided(100, None, usize::MAX - 4, 2, 12).is_err());
    }
}
