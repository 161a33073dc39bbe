//! PLY element data in either encoding, behind one [`ValueSource`] interface.

use std::path::Path;

use super::super::{MeshError, MeshLocation, RawMesh};
use super::header::{
    Element, Encoding, Header, Layout, Property, PropertyKind, ScalarType, VertexSlot,
};
use crate::math::{Vec2, Vec3};

/// Why a value could not be read, before the element loop adds which value it was.
#[derive(Debug)]
pub(super) enum SourceError {
    /// The data ends (binary), or the lines run out (ASCII).
    EndOfData(MeshLocation),
    /// The value is present but wrong.
    Malformed(MeshLocation, String),
}

/// The two encodings behind one interface, so the element logic exists once; monomorphised.
pub(super) trait ValueSource {
    /// Starts the next element instance (an ASCII line; nothing in binary).
    fn begin_instance(&mut self) -> Result<(), SourceError>;
    /// Ends an instance: in ASCII, no values may be left on the line.
    fn end_instance(&mut self) -> Result<(), SourceError>;
    /// Where the next value is, for messages.
    fn location(&self) -> MeshLocation;
    /// Reads one scalar; every PLY type converts to f64 exactly.
    fn scalar(&mut self, scalar: ScalarType) -> Result<f64, SourceError>;
    /// Skips `count` list items.
    fn skip_items(&mut self, count: u64, item: ScalarType) -> Result<(), SourceError>;
    /// Skips a whole instance of an element glint does not use.
    fn skip_instance(&mut self, properties: &[Property]) -> Result<(), SourceError>;
    /// Skips `count` instances of an element glint does not use.
    fn skip_element(&mut self, element: &Element) -> Result<(), SourceError> {
        for _ in 0..element.count {
            self.skip_instance(&element.properties)?;
        }
        Ok(())
    }
    /// What is left after the last element, as a warning if anything.
    fn trailing_data(&mut self) -> Option<String>;

    /// Reads a list length, which must be a non-negative integer.
    fn list_len(&mut self, count: ScalarType) -> Result<u64, SourceError> {
        let location = self.location();
        let length = self.scalar(count)?;
        if length < 0.0 {
            return Err(SourceError::Malformed(
                location,
                format!("negative list length {length}"),
            ));
        }
        Ok(length as u64)
    }
}

pub(super) struct BinarySource<'a> {
    pub(super) data: &'a [u8],
    pub(super) position: usize,
    pub(super) big_endian: bool,
}

impl BinarySource<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], SourceError> {
        let bytes = self
            .data
            .get(self.position..self.position + N)
            .ok_or(SourceError::EndOfData(self.location()))?;
        self.position += N;
        let mut array = [0; N];
        array.copy_from_slice(bytes);
        Ok(array)
    }

    fn skip_bytes(&mut self, count: u128) -> Result<(), SourceError> {
        let left = (self.data.len() - self.position) as u128;
        if count > left {
            return Err(SourceError::EndOfData(self.location()));
        }
        self.position += count as usize;
        Ok(())
    }
}

macro_rules! read_as {
    ($source:expr, $type:ty) => {{
        let bytes = $source.take::<{ std::mem::size_of::<$type>() }>()?;
        if $source.big_endian {
            <$type>::from_be_bytes(bytes)
        } else {
            <$type>::from_le_bytes(bytes)
        }
    }};
}

impl ValueSource for BinarySource<'_> {
    fn begin_instance(&mut self) -> Result<(), SourceError> {
        Ok(())
    }

    fn end_instance(&mut self) -> Result<(), SourceError> {
        Ok(())
    }

    fn location(&self) -> MeshLocation {
        MeshLocation::ByteOffset(self.position as u64)
    }

    fn scalar(&mut self, scalar: ScalarType) -> Result<f64, SourceError> {
        Ok(match scalar {
            ScalarType::Int8 => read_as!(self, i8).into(),
            ScalarType::Uint8 => read_as!(self, u8).into(),
            ScalarType::Int16 => read_as!(self, i16).into(),
            ScalarType::Uint16 => read_as!(self, u16).into(),
            ScalarType::Int32 => read_as!(self, i32).into(),
            ScalarType::Uint32 => read_as!(self, u32).into(),
            ScalarType::Float32 => read_as!(self, f32).into(),
            ScalarType::Float64 => read_as!(self, f64),
        })
    }

    fn skip_items(&mut self, count: u64, item: ScalarType) -> Result<(), SourceError> {
        self.skip_bytes(u128::from(count) * item.size() as u128)
    }

    fn skip_instance(&mut self, properties: &[Property]) -> Result<(), SourceError> {
        for property in properties {
            match property.kind {
                PropertyKind::Scalar(scalar) => self.skip_bytes(scalar.size() as u128)?,
                PropertyKind::List { count, item } => {
                    let length = self.list_len(count)?;
                    self.skip_items(length, item)?;
                }
            }
        }
        Ok(())
    }

    fn skip_element(&mut self, element: &Element) -> Result<(), SourceError> {
        // Elements of scalars only have a fixed size: skip them in one step.
        if element
            .properties
            .iter()
            .all(|property| matches!(property.kind, PropertyKind::Scalar(_)))
        {
            let stride = element.min_bytes(Encoding::Binary { big_endian: false });
            return self.skip_bytes(u128::from(element.count) * u128::from(stride));
        }
        for _ in 0..element.count {
            self.skip_instance(&element.properties)?;
        }
        Ok(())
    }

    fn trailing_data(&mut self) -> Option<String> {
        let left = self.data.len() - self.position;
        (left > 0).then(|| format!("ignored {left} bytes after the last element"))
    }
}

pub(super) struct AsciiSource<'a> {
    pub(super) data: &'a [u8],
    pub(super) position: usize,
    /// The number of the line most recently started.
    pub(super) line: usize,
    /// The unread part of the current line.
    pub(super) rest_of_line: &'a [u8],
}

impl<'a> AsciiSource<'a> {
    /// The next line with any non-whitespace content.
    pub(super) fn next_nonblank_line(&mut self) -> Option<&'a [u8]> {
        while self.position < self.data.len() {
            let rest = &self.data[self.position..];
            let length = memchr::memchr(b'\n', rest);
            let line = &rest[..length.unwrap_or(rest.len())];
            self.position += length.map_or(rest.len(), |length| length + 1);
            self.line += 1;
            if line.iter().any(|byte| !byte.is_ascii_whitespace()) {
                return Some(line);
            }
        }
        None
    }

    fn next_token(&mut self) -> Option<&'a [u8]> {
        let rest = self.rest_of_line;
        let start = rest.iter().position(|byte| !byte.is_ascii_whitespace())?;
        let rest = &rest[start..];
        let length = rest
            .iter()
            .position(|byte| byte.is_ascii_whitespace())
            .unwrap_or(rest.len());
        self.rest_of_line = &rest[length..];
        Some(&rest[..length])
    }
}

impl ValueSource for AsciiSource<'_> {
    fn begin_instance(&mut self) -> Result<(), SourceError> {
        match self.next_nonblank_line() {
            Some(line) => {
                self.rest_of_line = line;
                Ok(())
            }
            None => Err(SourceError::EndOfData(MeshLocation::Line(self.line + 1))),
        }
    }

    fn end_instance(&mut self) -> Result<(), SourceError> {
        match self.next_token() {
            None => Ok(()),
            Some(_) => Err(SourceError::Malformed(
                self.location(),
                "more values on the line than the element has properties".into(),
            )),
        }
    }

    fn location(&self) -> MeshLocation {
        MeshLocation::Line(self.line)
    }

    fn scalar(&mut self, scalar: ScalarType) -> Result<f64, SourceError> {
        let location = self.location();
        let token = self
            .next_token()
            .ok_or_else(|| SourceError::Malformed(location, "too few values on the line".into()))?;
        let text = || std::str::from_utf8(token).unwrap_or("");
        let malformed = || {
            let shown = String::from_utf8_lossy(&token[..token.len().min(40)]).into_owned();
            SourceError::Malformed(
                location,
                format!("malformed value '{shown}' for {scalar:?}"),
            )
        };
        match scalar {
            ScalarType::Float32 => text()
                .parse::<f32>()
                .map(f64::from)
                .map_err(|_| malformed()),
            ScalarType::Float64 => text().parse::<f64>().map_err(|_| malformed()),
            integer => {
                let value = parse_integer(token).ok_or_else(malformed)?;
                let (min, max) = integer.integer_range();
                if value < min || value > max {
                    return Err(SourceError::Malformed(
                        location,
                        format!("value {value} does not fit the property type {integer:?}"),
                    ));
                }
                Ok(value as f64)
            }
        }
    }

    fn skip_items(&mut self, count: u64, _item: ScalarType) -> Result<(), SourceError> {
        for _ in 0..count {
            if self.next_token().is_none() {
                return Err(SourceError::Malformed(
                    self.location(),
                    "list shorter than its length".into(),
                ));
            }
        }
        Ok(())
    }

    fn skip_instance(&mut self, _properties: &[Property]) -> Result<(), SourceError> {
        // One instance per line: skipping the line skips the instance.
        self.begin_instance()?;
        self.rest_of_line = &[];
        Ok(())
    }

    fn trailing_data(&mut self) -> Option<String> {
        let mut lines = 0;
        while self.next_nonblank_line().is_some() {
            lines += 1;
        }
        (lines > 0).then(|| format!("ignored {lines} lines after the last element"))
    }
}

/// Parses an optionally signed decimal integer; `None` for anything else or on overflow. Written
/// out because most ASCII PLY values are face indices, and this is several times faster than
/// `str::parse` with its UTF-8 check.
pub(super) fn parse_integer(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token.split_first()? {
        (b'-', rest) => (true, rest),
        (b'+', rest) => (false, rest),
        _ => (false, token),
    };
    if digits.is_empty() {
        return None;
    }
    let mut magnitude: i64 = 0;
    for &byte in digits {
        if !byte.is_ascii_digit() {
            return None;
        }
        // Accumulating negatively reaches i64::MIN, whose magnitude does not fit positively.
        magnitude = magnitude
            .checked_mul(10)?
            .checked_sub(i64::from(byte - b'0'))?;
    }
    if negative {
        Some(magnitude)
    } else {
        magnitude.checked_neg()
    }
}

/// Turns a [`SourceError`] into a [`MeshError`] naming the element, instance and property.
pub(super) fn source_error<'a>(
    path: &'a Path,
    element: &'a Element,
    instance: u64,
    property: Option<&'a str>,
) -> impl FnOnce(SourceError) -> MeshError + 'a {
    // Only references are captured: building this closure for every value read costs nothing.
    move |error| {
        let what = match property {
            Some(property) => format!("{} {instance}, property '{property}'", element.name),
            None => format!("{} {instance}", element.name),
        };
        match error {
            SourceError::EndOfData(location) => MeshError::Truncated {
                path: path.to_path_buf(),
                location,
                message: format!(
                    "while reading {what} (the header announced {} {} elements)",
                    element.count, element.name
                ),
            },
            SourceError::Malformed(location, message) => MeshError::Malformed {
                path: path.to_path_buf(),
                location,
                message: format!("{message} ({what})"),
            },
        }
    }
}

pub(super) fn read_body<S: ValueSource>(
    source: &mut S,
    header: &Header,
    layout: &Layout,
    path: &Path,
) -> Result<RawMesh, MeshError> {
    let vertex_count = header.elements[layout.vertex_element].count;
    let mut raw = RawMesh::default();
    for (element_index, element) in header.elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue; // occupies no data
        }
        if element_index == layout.vertex_element {
            read_vertices(source, element, layout, path, &mut raw)?;
        } else if let Some((_, list)) = layout.face.filter(|(face, _)| *face == element_index) {
            read_faces(source, element, list, vertex_count, layout, path, &mut raw)?;
        } else {
            source
                .skip_element(element)
                .map_err(source_error(path, element, 0, None))?;
        }
    }
    if let Some(note) = source.trailing_data() {
        raw.warnings.push(format!("{}: {note}", path.display()));
    }
    Ok(raw)
}

pub(super) fn read_vertices<S: ValueSource>(
    source: &mut S,
    element: &Element,
    layout: &Layout,
    path: &Path,
    raw: &mut RawMesh,
) -> Result<(), MeshError> {
    // The counts were checked against the data size, so reserving them is bounded by the file.
    let count = element.count as usize;
    raw.positions.reserve(count);
    let mut normals = Vec::with_capacity(if layout.has_normals { count } else { 0 });
    let mut uvs = Vec::with_capacity(if layout.has_uvs { count } else { 0 });
    for instance in 0..element.count {
        source
            .begin_instance()
            .map_err(source_error(path, element, instance, None))?;
        let location = source.location();
        let mut values = [0.0_f64; 8];
        for (property, &slot) in element.properties.iter().zip(&layout.vertex_slots) {
            let context = || source_error(path, element, instance, Some(&property.name));
            match property.kind {
                PropertyKind::Scalar(scalar) => {
                    let value = source.scalar(scalar).map_err(context())?;
                    if slot != VertexSlot::Ignored {
                        values[slot as usize] = value;
                    }
                }
                PropertyKind::List { count, item } => {
                    let length = source.list_len(count).map_err(context())?;
                    source.skip_items(length, item).map_err(context())?;
                }
            }
        }
        source
            .end_instance()
            .map_err(source_error(path, element, instance, None))?;
        let [x, y, z, normal_x, normal_y, normal_z, u, v] = values.map(|value| value as f32);
        let position = Vec3::new(x, y, z);
        if !position.is_finite() {
            return Err(MeshError::NonFinite {
                path: path.to_path_buf(),
                location,
                what: format!("vertex {instance} position"),
                value: format!("{} {} {}", values[0], values[1], values[2]),
            });
        }
        raw.positions.push(position);
        if layout.has_normals {
            // Validated (and recomputed if bad) by the shared post-processing.
            normals.push(Vec3::new(normal_x, normal_y, normal_z));
        }
        if layout.has_uvs {
            let uv = Vec2::new(u, v);
            if !uv.is_finite() {
                return Err(MeshError::NonFinite {
                    path: path.to_path_buf(),
                    location,
                    what: format!("vertex {instance} texture coordinate"),
                    value: format!("{} {}", values[6], values[7]),
                });
            }
            uvs.push(uv);
        }
    }
    raw.normals = layout.has_normals.then_some(normals);
    raw.uvs = layout.has_uvs.then_some(uvs);
    Ok(())
}

pub(super) fn read_faces<S: ValueSource>(
    source: &mut S,
    element: &Element,
    list_property: usize,
    vertex_count: u64,
    layout: &Layout,
    path: &Path,
    raw: &mut RawMesh,
) -> Result<(), MeshError> {
    raw.triangles.reserve(layout.triangle_reserve);
    let mut polygon: Vec<u32> = Vec::new();
    let mut faces_with_too_few_vertices = 0_u64;
    for instance in 0..element.count {
        source
            .begin_instance()
            .map_err(source_error(path, element, instance, None))?;
        for (property_index, property) in element.properties.iter().enumerate() {
            let context = || source_error(path, element, instance, Some(&property.name));
            match property.kind {
                PropertyKind::List { count, item } if property_index == list_property => {
                    let length = source.list_len(count).map_err(context())?;
                    polygon.clear();
                    for _ in 0..length {
                        let location = source.location();
                        let index = source.scalar(item).map_err(context())?;
                        if index < 0.0 || index >= vertex_count as f64 {
                            return Err(MeshError::IndexOutOfRange {
                                path: path.to_path_buf(),
                                location,
                                kind: "vertex",
                                index: index as i64,
                                count: vertex_count,
                            });
                        }
                        // Below vertex_count, which is at most u32::MAX.
                        polygon.push(index as u32);
                    }
                }
                PropertyKind::List { count, item } => {
                    let length = source.list_len(count).map_err(context())?;
                    source.skip_items(length, item).map_err(context())?;
                }
                PropertyKind::Scalar(scalar) => {
                    source.scalar(scalar).map_err(context())?;
                }
            }
        }
        source
            .end_instance()
            .map_err(source_error(path, element, instance, None))?;
        if polygon.len() < 3 {
            faces_with_too_few_vertices += 1;
            continue;
        }
        for pair in polygon[1..].windows(2) {
            raw.triangles.push([polygon[0], pair[0], pair[1]]);
        }
    }
    if faces_with_too_few_vertices > 0 {
        raw.warnings.push(format!(
            "{}: skipped {faces_with_too_few_vertices} faces with fewer than three vertices",
            path.display()
        ));
    }
    Ok(())
}
