//! The PLY header: elements, properties and their types, and the layout glint reads from them.

use std::path::Path;

use super::super::{MeshError, MeshLocation};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    Binary { big_endian: bool },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ScalarType {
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
    pub(super) fn from_name(name: &str) -> Option<ScalarType> {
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

    pub(super) fn size(self) -> usize {
        match self {
            ScalarType::Int8 | ScalarType::Uint8 => 1,
            ScalarType::Int16 | ScalarType::Uint16 => 2,
            ScalarType::Int32 | ScalarType::Uint32 | ScalarType::Float32 => 4,
            ScalarType::Float64 => 8,
        }
    }

    pub(super) fn is_integer(self) -> bool {
        !matches!(self, ScalarType::Float32 | ScalarType::Float64)
    }

    /// The range of an integer type (floats are unbounded here).
    pub(super) fn integer_range(self) -> (i64, i64) {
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
pub(super) enum PropertyKind {
    Scalar(ScalarType),
    List { count: ScalarType, item: ScalarType },
}

#[derive(Clone, Debug)]
pub(super) struct Property {
    pub(super) name: String,
    pub(super) kind: PropertyKind,
}

#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) properties: Vec<Property>,
    /// The header line declaring it, for messages.
    pub(super) line: usize,
}

impl Element {
    /// The fewest bytes one instance can occupy in the data: a bound that turns the header's counts
    /// into a check against the file size.
    pub(super) fn min_bytes(&self, encoding: Encoding) -> u64 {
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

    pub(super) fn property(&self, name: &str) -> Option<(usize, &Property)> {
        self.properties
            .iter()
            .enumerate()
            .find(|(_, property)| property.name == name)
    }
}

#[derive(Debug)]
pub(super) struct Header {
    pub(super) encoding: Encoding,
    pub(super) elements: Vec<Element>,
    /// Where the data starts: just after the newline ending `end_header`.
    pub(super) data_offset: usize,
    /// The number of header lines, so ASCII data lines can be numbered in the file.
    pub(super) line_count: usize,
}

pub(super) fn header_error(path: &Path, line: usize, message: impl Into<String>) -> MeshError {
    MeshError::Header {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

pub(super) fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, MeshError> {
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
pub(super) enum VertexSlot {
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
#[derive(Clone, Debug)]
pub(super) struct Layout {
    pub(super) vertex_element: usize,
    pub(super) vertex_slots: Vec<VertexSlot>,
    pub(super) has_normals: bool,
    pub(super) has_uvs: bool,
    /// The face element and the position of its index list, if the file has faces.
    pub(super) face: Option<(usize, usize)>,
    /// How many triangles to reserve room for: the face count, capped by what the data can hold.
    pub(super) triangle_reserve: usize,
}

impl Layout {
    pub(super) fn new(header: &Header, file_size: usize, path: &Path) -> Result<Layout, MeshError> {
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
