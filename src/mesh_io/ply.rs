//! Stanford PLY: ASCII, binary_little_endian and binary_big_endian.
//!
//! Read from the `vertex` element: `x y z` (required), `nx ny nz` (optional), texture coordinates
//! as `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t` (optional), all of any scalar
//! type. From the `face` element: the list `vertex_indices` (or `vertex_index`) with any integer
//! count and index types; polygons are fan-triangulated. Every other element and property is
//! skipped, in all three encodings.
//!
//! The parser never trusts a count from the file: before anything is allocated, the header's
//! element counts are checked against the bytes that follow it (each element needs a known minimum
//! number of bytes), and each binary list's length against the bytes left.
//!
//! ASCII data is read one element per line, so a line with too few or too many values is an error
//! at that line rather than a silent misalignment of everything after it.

use std::path::Path;

use super::{MeshError, MeshLocation, RawMesh};
use crate::math::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary { big_endian: bool },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ScalarType {
    Int8,
    Uint8,
    Int16,
    Uint16,
    Int32,
    Uint32,
    Float32,
    Float64,
}

impl ScalarType {
    fn from_name(name: &str) -> Option<ScalarType> {
        Some(match name {
            "char" | "int8" => ScalarType::Int8,
            "uchar" | "uint8" => ScalarType::Uint8,
            "short" | "int16" => ScalarType::Int16,
            "ushort" | "uint16" => ScalarType::Uint16,
            "int" | "int32" => ScalarType::Int32,
            "uint" | "uint32" => ScalarType::Uint32,
            "float" | "float32" => ScalarType::Float32,
            "double" | "float64" => ScalarType::Float64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            ScalarType::Int8 | ScalarType::Uint8 => 1,
            ScalarType::Int16 | ScalarType::Uint16 => 2,
            ScalarType::Int32 | ScalarType::Uint32 | ScalarType::Float32 => 4,
            ScalarType::Float64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, ScalarType::Float32 | ScalarType::Float64)
    }

    /// The range of an integer type (floats are unbounded here).
    fn integer_range(self) -> (i64, i64) {
        match self {
            ScalarType::Int8 => (i8::MIN.into(), i8::MAX.into()),
            ScalarType::Uint8 => (0, u8::MAX.into()),
            ScalarType::Int16 => (i16::MIN.into(), i16::MAX.into()),
            ScalarType::Uint16 => (0, u16::MAX.into()),
            ScalarType::Int32 => (i32::MIN.into(), i32::MAX.into()),
            ScalarType::Uint32 => (0, u32::MAX.into()),
            ScalarType::Float32 | ScalarType::Float64 => (i64::MIN, i64::MAX),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropertyKind {
    Scalar(ScalarType),
    List { count: ScalarType, item: ScalarType },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropertyKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
    /// The header line declaring it, for messages.
    line: usize,
}

impl Element {
    /// The fewest bytes one instance can occupy in the data: a bound that turns the header's counts
    /// into a check against the file size.
    fn min_bytes(&self, encoding: Encoding) -> u64 {
        match encoding {
            // Every value needs a character and a separator (the file's last value may lack the
            // separator; the caller allows for that).
            Encoding::Ascii => 2 * self.properties.len() as u64,
            Encoding::Binary { .. } => self
                .properties
                .iter()
                .map(|property| match property.kind {
                    PropertyKind::Scalar(scalar) => scalar.size() as u64,
                    PropertyKind::List { count, .. } => count.size() as u64,
                })
                .sum(),
        }
    }

    fn property(&self, name: &str) -> Option<(usize, &Property)> {
        self.properties
            .iter()
            .enumerate()
            .find(|(_, property)| property.name == name)
    }
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Where the data starts: just after the newline ending `end_header`.
    data_offset: usize,
    /// The number of header lines, so ASCII data lines can be numbered in the file.
    line_count: usize,
}

pub(super) fn parse_ply(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let header = parse_header(bytes, path)?;
    let layout = Layout::new(&header, bytes.len(), path)?;
    match header.encoding {
        Encoding::Ascii => {
            let mut source = AsciiSource {
                data: bytes,
                position: header.data_offset,
                line: header.line_count,
                rest_of_line: &[],
            };
            read_body(&mut source, &header, &layout, path)
        }
        Encoding::Binary { big_endian } => {
            let mut source = BinarySource {
                data: bytes,
                position: header.data_offset,
                big_endian,
            };
            read_body(&mut source, &header, &layout, path)
        }
    }
}

fn header_error(path: &Path, line: usize, message: impl Into<String>) -> MeshError {
    MeshError::Header {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, MeshError> {
    let first_line_ok =
        bytes.starts_with(b"ply") && matches!(bytes.get(3), Some(b'\n') | Some(b'\r') | Some(b' '));
    if !first_line_ok {
        let hint = if bytes.is_empty() {
            " (the file is empty)"
        } else {
            ""
        };
        return Err(header_error(
            path,
            1,
            format!("not a PLY file: the first line must be 'ply'{hint}"),
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut position = 0;
    let mut line = 0;
    loop {
        if position >= bytes.len() {
            return Err(header_error(path, line, "no 'end_header' line"));
        }
        let end = bytes[position..]
            .iter()
            .position(|&byte| byte == b'\n')
            .map_or(bytes.len(), |offset| position + offset);
        let raw_line = &bytes[position..end];
        position = (end + 1).min(bytes.len());
        line += 1;
        if line == 1 {
            continue; // "ply", checked above
        }
        let mut words = raw_line
            .split(|byte| byte.is_ascii_whitespace())
            .filter(|word| !word.is_empty());
        let Some(keyword) = words.next() else {
            continue;
        };
        if keyword == b"comment" || keyword == b"obj_info" {
            continue; // free text, possibly not ASCII
        }
        let words: Vec<&str> = std::iter::once(keyword)
            .chain(words)
            .map(std::str::from_utf8)
            .collect::<Result<_, _>>()
            .map_err(|_| header_error(path, line, "header line is not text"))?;
        match words[0] {
            "format" => {
                if encoding.is_some() {
                    return Err(header_error(path, line, "second 'format' line"));
                }
                let [_, name, version] = words[..] else {
                    return Err(header_error(path, line, "expected 'format <encoding> 1.0'"));
                };
                encoding = Some(match name {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Binary { big_endian: false },
                    "binary_big_endian" => Encoding::Binary { big_endian: true },
                    _ => {
                        return Err(MeshError::Unsupported {
                            path: path.to_path_buf(),
                            location: MeshLocation::Line(line),
                            message: format!("PLY encoding '{name}'"),
                        })
                    }
                });
                if version != "1.0" && version != "1" {
                    return Err(MeshError::Unsupported {
                        path: path.to_path_buf(),
                        location: MeshLocation::Line(line),
                        message: format!("PLY version '{version}' (only 1.0 exists)"),
                    });
                }
            }
            "element" => {
                let [_, name, count] = words[..] else {
                    return Err(header_error(
                        path,
                        line,
                        "expected 'element <name> <count>'",
                    ));
                };
                let count: u64 = count.parse().map_err(|_| {
                    header_error(
                        path,
                        line,
                        format!("element count '{count}' is not a number"),
                    )
                })?;
                if elements.iter().any(|element| element.name == name) {
                    return Err(header_error(
                        path,
                        line,
                        format!("element '{name}' declared twice"),
                    ));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line,
                });
            }
            "property" => {
                let Some(element) = elements.last_mut() else {
                    return Err(header_error(path, line, "property before any element"));
                };
                let scalar = |name: &str| {
                    ScalarType::from_name(name).ok_or_else(|| MeshError::Unsupported {
                        path: path.to_path_buf(),
                        location: MeshLocation::Line(line),
                        message: format!("property type '{name}'"),
                    })
                };
                let (kind, name) = match words[..] {
                    [_, "list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_integer() {
                            return Err(header_error(
                                path,
                                line,
                                format!("list length type of '{name}' must be an integer type"),
                            ));
                        }
                        (
                            PropertyKind::List {
                                count,
                                item: scalar(item)?,
                            },
                            name,
                        )
                    }
                    [_, "list", ..] => {
                        return Err(header_error(
                            path,
                            line,
                            "expected 'property list <length type> <item type> <name>'",
                        ))
                    }
                    [_, scalar_type, name] => (PropertyKind::Scalar(scalar(scalar_type)?), name),
                    _ => {
                        return Err(header_error(
                            path,
                            line,
                            "expected 'property <type> <name>'",
                        ))
                    }
                };
                if element.property(name).is_some() {
                    return Err(header_error(
                        path,
                        line,
                        format!(
                            "property '{name}' declared twice in element '{}'",
                            element.name
                        ),
                    ));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => {
                let Some(encoding) = encoding else {
                    return Err(header_error(
                        path,
                        line,
                        "no 'format' line before 'end_header'",
                    ));
                };
                return Ok(Header {
                    encoding,
                    elements,
                    data_offset: position,
                    line_count: line,
                });
            }
            other => {
                let shown: String = other.chars().take(40).collect();
                return Err(header_error(
                    path,
                    line,
                    format!("unknown header keyword '{shown}'"),
                ));
            }
        }
    }
}

/// Which slot of a vertex a property fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum VertexSlot {
    X,
    Y,
    Z,
    NormalX,
    NormalY,
    NormalZ,
    U,
    V,
    Ignored,
}

/// What the parser needs from the header, resolved once: roles of the vertex properties, the face
/// list, and bounds for reserving memory.
#[derive(Debug)]
struct Layout {
    vertex_element: usize,
    vertex_slots: Vec<VertexSlot>,
    has_normals: bool,
    has_uvs: bool,
    /// The face element and the position of its index list, if the file has faces.
    face: Option<(usize, usize)>,
    /// How many triangles to reserve room for: the face count, capped by what the data can hold.
    triangle_reserve: usize,
}

impl Layout {
    fn new(header: &Header, file_size: usize, path: &Path) -> Result<Layout, MeshError> {
        let available = (file_size - header.data_offset) as u64;
        let slack = u64::from(header.encoding == Encoding::Ascii);
        let mut needed: u128 = 0;
        for element in &header.elements {
            let min_bytes = element.min_bytes(header.encoding);
            needed += u128::from(element.count) * u128::from(min_bytes);
            if needed > u128::from(available + slack) {
                return Err(MeshError::TooManyElements {
                    path: path.to_path_buf(),
                    line: element.line,
                    element: element.name.clone(),
                    claimed: element.count,
                    reason: format!(
                        "but only {available} bytes of data follow the header (each needs at \
                         least {min_bytes})"
                    ),
                });
            }
        }

        let end_line = header.line_count;
        let vertex_element = header
            .elements
            .iter()
            .position(|element| element.name == "vertex")
            .ok_or_else(|| header_error(path, end_line, "no 'vertex' element"))?;
        let vertices = &header.elements[vertex_element];
        if vertices.count > u64::from(u32::MAX) {
            return Err(MeshError::TooManyElements {
                path: path.to_path_buf(),
                line: vertices.line,
                element: vertices.name.clone(),
                claimed: vertices.count,
                reason: "more than 32-bit indices can address".into(),
            });
        }
        let scalar_named = |name: &str| {
            vertices
                .property(name)
                .filter(|(_, property)| matches!(property.kind, PropertyKind::Scalar(_)))
                .map(|(index, _)| index)
        };
        let mut vertex_slots = vec![VertexSlot::Ignored; vertices.properties.len()];
        for (name, slot) in [
            ("x", VertexSlot::X),
            ("y", VertexSlot::Y),
            ("z", VertexSlot::Z),
        ] {
            let index = scalar_named(name).ok_or_else(|| {
                header_error(
                    path,
                    vertices.line,
                    format!("the vertex element has no scalar property '{name}'"),
                )
            })?;
            vertex_slots[index] = slot;
        }
        let normal = [scalar_named("nx"), scalar_named("ny"), scalar_named("nz")];
        let has_normals = normal.iter().all(Option::is_some);
        if has_normals {
            let slots = [
                VertexSlot::NormalX,
                VertexSlot::NormalY,
                VertexSlot::NormalZ,
            ];
            for (index, slot) in normal.into_iter().flatten().zip(slots) {
                vertex_slots[index] = slot;
            }
        }
        let uv_names = [
            ("u", "v"),
            ("s", "t"),
            ("texture_u", "texture_v"),
            ("texture_s", "texture_t"),
        ];
        let uv = uv_names
            .iter()
            .find_map(|(u, v)| Some((scalar_named(u)?, scalar_named(v)?)));
        if let Some((u, v)) = uv {
            vertex_slots[u] = VertexSlot::U;
            vertex_slots[v] = VertexSlot::V;
        }

        let mut face = None;
        let mut triangle_reserve = 0;
        if let Some(face_element) = header.elements.iter().position(|e| e.name == "face") {
            let faces = &header.elements[face_element];
            let list = faces
                .property("vertex_indices")
                .or_else(|| faces.property("vertex_index"));
            match list {
                Some((index, property)) => {
                    let PropertyKind::List { count, item } = property.kind else {
                        return Err(header_error(
                            path,
                            faces.line,
                            format!("face property '{}' must be a list", property.name),
                        ));
                    };
                    if !item.is_integer() {
                        return Err(header_error(
                            path,
                            faces.line,
                            format!("face property '{}' must list integers", property.name),
                        ));
                    }
                    let min_triangle_bytes = match header.encoding {
                        Encoding::Ascii => 8, // "3 0 1 2\n"
                        Encoding::Binary { .. } => (count.size() + 3 * item.size()) as u64,
                    };
                    triangle_reserve = faces.count.min(available / min_triangle_bytes) as usize;
                    face = Some((face_element, index));
                }
                None if faces.count > 0 => {
                    return Err(header_error(
                        path,
                        faces.line,
                        "the face element has no 'vertex_indices' list",
                    ))
                }
                None => {}
            }
        }
        Ok(Layout {
            vertex_element,
            vertex_slots,
            has_normals,
            has_uvs: uv.is_some(),
            face,
            triangle_reserve,
        })
    }
}

/// Why a value could not be read, before the element loop adds which value it was.
#[derive(Debug)]
enum SourceError {
    /// The data ends (binary), or the lines run out (ASCII).
    EndOfData(MeshLocation),
    /// The value is present but wrong.
    Malformed(MeshLocation, String),
}

/// The two encodings behind one interface, so the element logic exists once; monomorphised.
trait ValueSource {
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

struct BinarySource<'a> {
    data: &'a [u8],
    position: usize,
    big_endian: bool,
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

struct AsciiSource<'a> {
    data: &'a [u8],
    position: usize,
    /// The number of the line most recently started.
    line: usize,
    /// The unread part of the current line.
    rest_of_line: &'a [u8],
}

impl<'a> AsciiSource<'a> {
    /// The next line with any non-whitespace content.
    fn next_nonblank_line(&mut self) -> Option<&'a [u8]> {
        while self.position < self.data.len() {
            let rest = &self.data[self.position..];
            let length = rest.iter().position(|&byte| byte == b'\n');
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
        let text = std::str::from_utf8(token).unwrap_or("");
        let malformed = || {
            let shown = String::from_utf8_lossy(&token[..token.len().min(40)]).into_owned();
            SourceError::Malformed(
                location,
                format!("malformed value '{shown}' for {scalar:?}"),
            )
        };
        match scalar {
            ScalarType::Float32 => text.parse::<f32>().map(f64::from).map_err(|_| malformed()),
            ScalarType::Float64 => text.parse::<f64>().map_err(|_| malformed()),
            integer => {
                let value: i64 = text.parse().map_err(|_| malformed())?;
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

/// Turns a [`SourceError`] into a [`MeshError`] naming the element, instance and property.
fn source_error<'a>(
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

fn read_body<S: ValueSource>(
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

fn read_vertices<S: ValueSource>(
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

fn read_faces<S: ValueSource>(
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

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::super::{LoadOptions, MeshFormat};
    use super::*;

    /// A value of a test PLY: its type name and value.
    #[derive(Clone, Copy, Debug)]
    enum Value {
        I8(i8),
        U8(u8),
        I16(i16),
        U16(u16),
        I32(i32),
        U32(u32),
        F32(f32),
        F64(f64),
    }

    impl Value {
        fn type_name(self) -> &'static str {
            match self {
                Value::I8(_) => "char",
                Value::U8(_) => "uchar",
                Value::I16(_) => "short",
                Value::U16(_) => "ushort",
                Value::I32(_) => "int",
                Value::U32(_) => "uint",
                Value::F32(_) => "float",
                Value::F64(_) => "double",
            }
        }

        fn write(self, encoding: &str, out: &mut Vec<u8>) {
            macro_rules! bytes {
                ($v:expr) => {
                    match encoding {
                        "binary_big_endian" => out.extend_from_slice(&$v.to_be_bytes()),
                        "binary_little_endian" => out.extend_from_slice(&$v.to_le_bytes()),
                        _ => out.extend_from_slice(format!("{} ", $v).as_bytes()),
                    }
                };
            }
            match self {
                Value::I8(v) => bytes!(v),
                Value::U8(v) => bytes!(v),
                Value::I16(v) => bytes!(v),
                Value::U16(v) => bytes!(v),
                Value::I32(v) => bytes!(v),
                Value::U32(v) => bytes!(v),
                Value::F32(v) => bytes!(v),
                Value::F64(v) => bytes!(v),
            }
        }
    }

    /// One property of a test element: a scalar, or a list with its length type.
    #[derive(Clone, Debug)]
    enum Field {
        Scalar(&'static str, Value),
        List(&'static str, Value, Vec<Value>),
    }

    /// A test element: name and the fields of each instance (all instances share the layout).
    struct TestElement {
        name: &'static str,
        instances: Vec<Vec<Field>>,
    }

    /// Writes a PLY file in any encoding from the test elements.
    fn write_ply(encoding: &str, elements: &[TestElement]) -> Vec<u8> {
        let mut out = format!("ply\nformat {encoding} 1.0\ncomment written by the test\n");
        for element in elements {
            out += &format!("element {} {}\n", element.name, element.instances.len());
            for field in &element.instances[0] {
                match field {
                    Field::Scalar(name, value) => {
                        out += &format!("property {} {name}\n", value.type_name())
                    }
                    Field::List(name, length, items) => {
                        let item = items.first().map_or("int", |item| item.type_name());
                        out += &format!("property list {} {item} {name}\n", length.type_name())
                    }
                }
            }
        }
        out += "end_header\n";
        let mut out = out.into_bytes();
        for element in elements {
            for instance in &element.instances {
                for field in instance {
                    match field {
                        Field::Scalar(_, value) => value.write(encoding, &mut out),
                        Field::List(_, length, items) => {
                            length.write(encoding, &mut out);
                            for item in items {
                                item.write(encoding, &mut out);
                            }
                        }
                    }
                }
                if encoding == "ascii" {
                    out.push(b'\n');
                }
            }
        }
        out
    }

    const ENCODINGS: [&str; 3] = ["ascii", "binary_little_endian", "binary_big_endian"];

    /// A unit square split into a quad and, above it, a pentagon-ish polygon; vertices carry
    /// normals, uvs and distracting extra properties of every type; extra elements and face
    /// properties before and after must be skipped.
    fn sample_elements() -> Vec<TestElement> {
        let corners = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 2.0],
            [-1.0, 1.5],
        ];
        let vertices = corners
            .iter()
            .enumerate()
            .map(|(i, &[x, y])| {
                vec![
                    Field::Scalar("confidence", Value::F64(0.5)),
                    Field::Scalar("x", Value::F32(x)),
                    Field::Scalar("y", Value::F64(y as f64)),
                    Field::Scalar("z", Value::I16(0)),
                    Field::List("junk", Value::U8(2), vec![Value::I8(-3), Value::I8(7)]),
                    Field::Scalar("nx", Value::F32(0.0)),
                    Field::Scalar("ny", Value::F32(0.0)),
                    Field::Scalar("nz", Value::F32(2.0)),
                    Field::Scalar("s", Value::F32(x * 0.5)),
                    Field::Scalar("t", Value::F32(i as f32)),
                    Field::Scalar("red", Value::U8(200)),
                    Field::Scalar("flags", Value::U32(0xdead_beef)),
                    Field::Scalar("weight", Value::I32(-5)),
                    Field::Scalar("tag", Value::U16(65535)),
                ]
            })
            .collect();
        let face = |indices: &[i32]| {
            vec![
                Field::Scalar("material", Value::U8(1)),
                Field::List(
                    "texcoord",
                    Value::U8(2),
                    vec![Value::F32(0.1), Value::F32(0.2)],
                ),
                Field::List(
                    "vertex_indices",
                    Value::U8(indices.len() as u8),
                    indices.iter().map(|&i| Value::I32(i)).collect(),
                ),
                Field::Scalar("quality", Value::F32(1.0)),
            ]
        };
        vec![
            TestElement {
                name: "camera",
                instances: vec![vec![Field::Scalar("view_px", Value::F32(1.0))]],
            },
            TestElement {
                name: "vertex",
                instances: vertices,
            },
            TestElement {
                name: "edge",
                instances: vec![
                    vec![
                        Field::List("ends", Value::I32(2), vec![Value::U32(0), Value::U32(1)]),
                        Field::Scalar("crease", Value::U8(1)),
                    ];
                    3
                ],
            },
            TestElement {
                name: "face",
                instances: vec![face(&[0, 1, 2, 3]), face(&[3, 2, 4, 5])],
            },
            TestElement {
                name: "range_grid",
                instances: vec![vec![Field::List("vertex_indices", Value::U8(0), vec![])]; 2],
            },
        ]
    }

    #[test]
    fn every_encoding_reads_the_same_mesh() {
        let mut meshes = Vec::new();
        for encoding in ENCODINGS {
            let bytes = write_ply(encoding, &sample_elements());
            let loaded = load_ok("sample.ply", &bytes);
            assert!(
                loaded.warnings.is_empty(),
                "{encoding}: {:?}",
                loaded.warnings
            );
            let mesh = loaded.mesh;
            assert_eq!(mesh.positions.len(), 6);
            assert_eq!(mesh.positions[4], Vec3::new(0.5, 2.0, 0.0), "{encoding}");
            assert_eq!(
                mesh.triangles,
                vec![[0, 1, 2], [0, 2, 3], [3, 2, 4], [3, 4, 5]],
                "{encoding}"
            );
            assert_eq!(
                mesh.normals.as_ref().unwrap(),
                &vec![Vec3::Z; 6],
                "normalised"
            );
            assert_eq!(mesh.uvs.as_ref().unwrap()[5], Vec2::new(-0.5, 5.0));
            meshes.push(mesh);
        }
        assert_eq!(meshes[0], meshes[1]);
        assert_eq!(meshes[1], meshes[2]);
    }

    #[test]
    fn gzipped_binary_ply() {
        let bytes = gzip(&write_ply("binary_big_endian", &sample_elements()));
        assert_eq!(load_ok("sample.ply.gz", &bytes).mesh.triangles.len(), 4);
    }

    #[test]
    fn committed_tetrahedron() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/tetrahedron.ply");
        let loaded = super::super::load_mesh(&path, &LoadOptions { smooth: true }).unwrap();
        let mesh = &loaded.mesh;
        assert_eq!(mesh.triangles.len(), 4);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        // Regular tetrahedron centred on the origin: each smooth vertex normal points along its
        // position, and each face is wound outward.
        for (normal, position) in mesh.normals.as_ref().unwrap().iter().zip(&mesh.positions) {
            assert!((*normal - position.normalize()).length() < 1e-5);
        }
        for triangle in &mesh.triangles {
            let [a, b, c] = triangle.map(|i| mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
        }
    }

    #[test]
    fn alternative_names_and_index_types() {
        for (list_name, length, index) in [
            ("vertex_index", Value::I8(3), Value::U8(0)),
            ("vertex_indices", Value::U16(3), Value::I16(0)),
            ("vertex_indices", Value::U32(3), Value::U32(0)),
            ("vertex_index", Value::I32(3), Value::I8(0)),
        ] {
            for encoding in ENCODINGS {
                let with = |i: u8| match index {
                    Value::U8(_) => Value::U8(i),
                    Value::I16(_) => Value::I16(i.into()),
                    Value::U32(_) => Value::U32(i.into()),
                    _ => Value::I8(i as i8),
                };
                let vertex = |x: f32, y: f32| {
                    vec![
                        Field::Scalar("x", Value::F32(x)),
                        Field::Scalar("y", Value::F32(y)),
                        Field::Scalar("z", Value::F32(0.0)),
                        Field::Scalar("texture_u", Value::F32(x)),
                        Field::Scalar("texture_v", Value::F32(y)),
                    ]
                };
                let elements = [
                    TestElement {
                        name: "vertex",
                        instances: vec![vertex(0.0, 0.0), vertex(1.0, 0.0), vertex(0.0, 1.0)],
                    },
                    TestElement {
                        name: "face",
                        instances: vec![vec![Field::List(
                            list_name,
                            length,
                            vec![with(0), with(1), with(2)],
                        )]],
                    },
                ];
                let mesh = load_ok("types.ply", &write_ply(encoding, &elements)).mesh;
                assert_eq!(mesh.triangles, vec![[0, 1, 2]], "{encoding} {list_name}");
                assert_eq!(mesh.uvs.unwrap()[1], Vec2::X);
                assert_eq!(mesh.normals, None);
            }
        }
    }

    fn triangle_elements(indices: Vec<Value>, z: f32) -> Vec<TestElement> {
        let vertex = |x: f32, y: f32| {
            vec![
                Field::Scalar("x", Value::F32(x)),
                Field::Scalar("y", Value::F32(y)),
                Field::Scalar("z", Value::F32(z)),
            ]
        };
        vec![
            TestElement {
                name: "vertex",
                instances: vec![vertex(0.0, 0.0), vertex(1.0, 0.0), vertex(0.0, 1.0)],
            },
            TestElement {
                name: "face",
                instances: vec![vec![Field::List(
                    "vertex_indices",
                    Value::U8(indices.len() as u8),
                    indices,
                )]],
            },
        ]
    }

    #[test]
    fn index_out_of_range_names_index_count_and_place() {
        let header_bytes = |encoding: &str| {
            let full = write_ply(encoding, &triangle_elements(vec![Value::I32(0)], 0.0));
            full.windows(11).position(|w| w == b"end_header\n").unwrap() + 11
        };
        for encoding in ENCODINGS {
            for bad in [3, -1, i32::MAX] {
                let indices = vec![Value::I32(0), Value::I32(1), Value::I32(bad)];
                let bytes = write_ply(encoding, &triangle_elements(indices, 0.0));
                let message = load_err("range.ply", &bytes);
                let expected = format!("vertex index {bad} is out of range (vertex count 3)");
                assert!(message.contains(&expected), "{message}");
                if encoding == "ascii" {
                    assert!(message.contains("line 14"), "{message}");
                } else {
                    // After 3 vertices of 12 bytes, the length byte and two 4-byte indices.
                    let offset = header_bytes(encoding) + 36 + 1 + 8;
                    assert!(
                        message.contains(&format!("byte offset {offset}")),
                        "{message}"
                    );
                }
            }
        }
    }

    #[test]
    fn non_finite_positions_are_errors_in_every_encoding() {
        for encoding in ENCODINGS {
            for bad in [f32::NAN, f32::INFINITY] {
                let indices = vec![Value::I32(0), Value::I32(1), Value::I32(2)];
                let bytes = write_ply(encoding, &triangle_elements(indices, bad));
                let message = load_err("nan.ply", &bytes);
                assert!(
                    message.contains("vertex 0 position is not finite"),
                    "{message}"
                );
                let place = if encoding == "ascii" {
                    "line 11"
                } else {
                    "byte offset"
                };
                assert!(message.contains(place), "{message}");
            }
        }
        // A double too large for f32 becomes infinite: also an error.
        let header = "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\n\
                      property double y\nproperty double z\nend_header\n";
        let message = load_err("big.ply", format!("{header}1e300 0 0\n").as_bytes());
        assert!(
            message.contains("line 8: vertex 0 position is not finite"),
            "{message}"
        );
    }

    #[test]
    fn truncated_binary_data_names_the_offset() {
        for encoding in ["binary_little_endian", "binary_big_endian"] {
            let indices = vec![Value::I32(0), Value::I32(1), Value::I32(2)];
            let full = write_ply(encoding, &triangle_elements(indices, 0.0));
            // Cutting inside the face list: the header check passes (the length byte is there).
            let cut = &full[..full.len() - 5];
            let message = load_err("cut.ply", cut);
            assert!(message.contains("file ends early"), "{message}");
            assert!(
                message.contains("face 0, property 'vertex_indices'"),
                "{message}"
            );
            assert!(
                message.contains(&format!("byte offset {}", full.len() - 8)),
                "{message}"
            );
            // Cutting inside the vertices: the header's counts no longer fit the data.
            let message = load_err("cut.ply", &full[..full.len() - 20]);
            assert!(message.contains("header claims"), "{message}");
        }
    }

    #[test]
    fn huge_claims_are_refused_before_allocating() {
        let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                      property float y\nproperty float z\nelement face 4294967295\n\
                      property list uchar int vertex_indices\nend_header\n";
        let mut bytes = header.as_bytes().to_vec();
        bytes.extend_from_slice(&[0; 50]);
        let message = load_err("claims.ply", &bytes);
        assert!(
            message.contains("line 7: header claims 4294967295 face elements"),
            "{message}"
        );
        let message = load_err(
            "claims.ply",
            b"ply\nformat ascii 1.0\nelement vertex 18446744073709551615\nproperty float x\nend_header\n",
        );
        assert!(
            message.contains("line 3: header claims 18446744073709551615"),
            "{message}"
        );
        // A list length that exceeds the remaining data.
        let mut bytes = write_ply(
            "binary_little_endian",
            &triangle_elements(vec![Value::I32(0), Value::I32(1), Value::I32(2)], 0.0),
        );
        let length_at = bytes.len() - 13;
        bytes[length_at] = 255;
        let message = load_err("list.ply", &bytes);
        assert!(message.contains("file ends early"), "{message}");
        // An element without properties occupies nothing and is skipped at once.
        let header = "ply\nformat binary_little_endian 1.0\nelement nothing 4000000000\n\
                      element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                      element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let mut bytes = header.as_bytes().to_vec();
        for value in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bytes.extend_from_slice(&value.to_le_bytes());
        }
        bytes.push(3);
        for index in [0i32, 1, 2] {
            bytes.extend_from_slice(&index.to_le_bytes());
        }
        assert_eq!(load_ok("empty-element.ply", &bytes).mesh.triangles.len(), 1);
    }

    #[test]
    fn header_errors_name_the_line() {
        let cases: &[(&str, &str)] = &[
            ("", "line 1: PLY header: not a PLY file"),
            ("plyx\n", "line 1: PLY header: not a PLY file"),
            ("ply\nformat ascii 1.0\n", "line 2: PLY header: no 'end_header' line"),
            ("ply\nend_header\n", "line 2: PLY header: no 'format' line"),
            ("ply\nformat ascii 1.0\nformat ascii 1.0\n", "line 3: PLY header: second 'format'"),
            ("ply\nformat binary_middle_endian 1.0\nend_header\n", "line 2: unsupported: PLY encoding"),
            ("ply\nformat ascii 2.0\nend_header\n", "line 2: unsupported: PLY version"),
            ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "line 3: PLY header: property before any element"),
            ("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n", "line 3: PLY header: element count '-1'"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty half x\n", "line 4: unsupported: property type 'half'"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty list float int x\n", "line 4: PLY header: list length type"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty list uchar\n", "line 4: PLY header: expected 'property list"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float x\n", "line 5: PLY header: property 'x' declared twice"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nelement vertex 0\n", "line 4: PLY header: element 'vertex' declared twice"),
            ("ply\nformat ascii 1.0\nbanana\n", "line 3: PLY header: unknown header keyword 'banana'"),
            ("ply\nformat ascii 1.0\nend_header\n", "PLY header: no 'vertex' element"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nend_header\n", "line 3: PLY header: the vertex element has no scalar property 'z'"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty int vertex_indices\nend_header\n3\n", "line 7: PLY header: face property 'vertex_indices' must be a list"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n3\n", "must list integers"),
            ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty uchar flags\nend_header\n3\n", "line 7: PLY header: the face element has no 'vertex_indices'"),
            ("ply\nformat ascii 1.0\nelement vertex\nend_header\n", "line 3: PLY header: expected 'element <name> <count>'"),
        ];
        for (text, expected) in cases {
            let message = load_err("header.ply", text.as_bytes());
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
        // Non-text bytes in a comment are fine, elsewhere they are not.
        let mut bytes = b"ply\nformat ascii 1.0\ncomment \xff\xfe\nelement \xff 1\n".to_vec();
        bytes.extend_from_slice(b"end_header\n");
        let message = load_err("binary-header.ply", &bytes);
        assert!(
            message.contains("line 4: PLY header: header line is not text"),
            "{message}"
        );
    }

    #[test]
    fn malformed_ascii_data_names_the_line() {
        let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
                      property float y\nproperty float z\nelement face 1\n\
                      property list uchar int vertex_indices\nend_header\n";
        let cases = [
            (
                "0 0 0\n1 0 0\n0 1\n3 0 1 2\n",
                "line 12: too few values on the line (vertex 2, property 'z')",
            ),
            (
                "0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n",
                "line 11: more values on the line",
            ),
            (
                "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n",
                "line 11: malformed value 'zero'",
            ),
            (
                "0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
                "line 13: too few values on the line (face 0, property 'vertex_indices')",
            ),
            (
                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n",
                "line 13: malformed value '2.5'",
            ),
            (
                "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n",
                "value 300 does not fit the property type Uint8",
            ),
            ("0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n", "value -3 does not fit"),
            (
                "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
                "line 13: vertex index 3 is out of range (vertex count 3)",
            ),
            (
                "0 0 0        \n\n1 0 0        \n",
                "line 13: file ends early: while reading vertex 2",
            ),
        ];
        for (data, expected) in cases {
            let message = load_err("data.ply", format!("{header}{data}").as_bytes());
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
        // Blank lines, CRLF and trailing lines are tolerated (the latter with a warning).
        let data = "0 0 0\r\n\r\n1 0 0\r\n  0 1 0  \r\n3 0 1 2\r\n9 9 9\r\n";
        let loaded = load_ok("crlf.ply", format!("{header}{data}").as_bytes());
        assert_eq!(loaded.mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(loaded.warnings.len(), 1);
        assert!(
            loaded.warnings[0].contains("ignored 1 lines"),
            "{:?}",
            loaded.warnings
        );
    }

    #[test]
    fn short_faces_and_empty_meshes() {
        for encoding in ENCODINGS {
            let bytes = write_ply(
                encoding,
                &triangle_elements(vec![Value::I32(0), Value::I32(1)], 0.0),
            );
            let message = load_err("short.ply", &bytes);
            assert!(message.contains("has no triangles"), "{message}");
        }
        let point_cloud = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
                           property float y\nproperty float z\nend_header\n0 0 0\n";
        let message = load_err("points.ply", point_cloud.as_bytes());
        assert!(
            message.contains("points.ply: mesh has no triangles"),
            "{message}"
        );
    }

    #[test]
    fn partial_normals_are_ignored() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                    property float z\nproperty float nx\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n\
                    0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n";
        assert_eq!(load_ok("partial.ply", text.as_bytes()).mesh.normals, None);
    }

    #[test]
    fn mutated_files_never_panic() {
        // A cheap in-test fuzz over all three encodings: random byte edits must load or fail.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for encoding in ENCODINGS {
            let base = write_ply(encoding, &sample_elements());
            for _ in 0..2000 {
                let mut bytes = base.clone();
                for _ in 0..(next() % 4 + 1) {
                    let position = (next() as usize) % bytes.len();
                    match next() % 4 {
                        0 => bytes[position] = next() as u8,
                        1 => bytes[position] = b"0123456789 -\n.e"[(next() % 15) as usize],
                        2 => bytes.truncate(position),
                        _ => bytes.insert(position, 0xff),
                    }
                    if bytes.is_empty() {
                        break;
                    }
                }
                let _ = super::super::parse_mesh(
                    &bytes,
                    MeshFormat::Ply,
                    Path::new("fuzz.ply"),
                    &LoadOptions { smooth: true },
                );
            }
        }
    }
}
