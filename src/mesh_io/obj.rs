//! Wavefront OBJ, read in one pass by a parser of our own.
//!
//! Each statement is checked as it is read, with its line number: numbers must parse, coordinates
//! must be finite, face indices must resolve (negative ones relative to the data defined so far;
//! positive ones are checked against the final counts, since OBJ lets faces come before the
//! vertices they use). Faces are stored as resolved corners; once the file is read, one vertex is
//! made per distinct `v/vt/vn` triple in order of first use, and polygons are fan-triangulated.
//! `usemtl` and `mtllib` are recorded ([`MaterialUse`]) so that a scene can split the mesh per
//! material (`super::mtl` reads the libraries); everything else that carries nothing glint
//! renders (groups, smoothing groups, free-form geometry) is accepted and ignored.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::path::Path;

use super::{MaterialUse, MeshError, MeshLocation, RawMesh};
use crate::math::{Vec2, Vec3};

/// Statements that are valid OBJ but carry nothing glint renders (grouping, smoothing groups,
/// free-form geometry and its parameters, display attributes).
const IGNORED_STATEMENTS: &[&[u8]] = &[
    b"o",
    b"g",
    b"s",
    b"mg",
    b"usemap",
    b"maplib",
    b"vp",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"lod",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"call",
    b"csh",
];

/// A corner's attribute index meaning "not given".
const ABSENT: u32 = u32::MAX;

/// The largest positive index used for one kind of data and the first line that used it, checked
/// once the file's final counts are known.
#[derive(Clone, Copy, Debug, Default)]
struct LargestIndex {
    index: i64,
    line: usize,
}

impl LargestIndex {
    fn record(&mut self, index: i64, line: usize) {
        if index > self.index {
            *self = LargestIndex { index, line };
        }
    }
}

/// Everything the pass over the text collects.
#[derive(Default)]
struct Reader {
    positions: Vec<Vec3>,
    texcoords: Vec<Vec2>,
    normals: Vec<Vec3>,
    /// Resolved 0-based `[v, vt, vn]` of every corner of every kept face (`ABSENT`: not given).
    corners: Vec<[u32; 3]>,
    /// Per kept face: its corner count and its material (index into `materials.names`, or
    /// `ABSENT` before the first `usemtl`).
    faces: Vec<(u32, u32)>,
    largest: [LargestIndex; 3],
    corners_with_texcoord: u64,
    corners_with_normal: u64,
    faces_with_too_few_vertices: u64,
    lines_and_points: u64,
    materials: MaterialUse,
    current_material: u32,
    material_index: HashMap<String, u32>,
}

pub(super) fn parse_obj(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let mut reader = Reader {
        current_material: ABSENT,
        ..Reader::default()
    };
    // A face corner takes at least two bytes ("1 "), so this bounds the allocation by the input.
    reader.corners.reserve(bytes.len() / 64);
    for_each_statement(bytes, |line, keyword, arguments| {
        reader.statement(path, line, keyword, arguments)
    })?;
    reader.finish(path)
}

impl Reader {
    fn statement(
        &mut self,
        path: &Path,
        line: usize,
        keyword: &[u8],
        arguments: &[&[u8]],
    ) -> Result<(), MeshError> {
        match keyword {
            b"v" => {
                // x y z, optionally w (a homogeneous divisor) or an r g b vertex colour.
                let (values, count) = parse_numbers::<6>(path, line, "v", arguments, 3)?;
                if count == 5 {
                    return Err(malformed(
                        path,
                        line,
                        "'v' needs 3 numbers, 4 (with w) or 6 (with a colour), found 5".into(),
                    ));
                }
                let [x, y, z, w, ..] = values;
                if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                    return Err(non_finite(path, line, "vertex position", &arguments[..3]));
                }
                let mut position = Vec3::new(x, y, z);
                if count == 4 {
                    position /= w;
                    if w == 0.0 || !position.is_finite() {
                        return Err(non_finite(
                            path,
                            line,
                            "vertex position divided by w",
                            arguments,
                        ));
                    }
                }
                self.positions.push(position);
            }
            b"vt" => {
                let (values, count) = parse_numbers::<3>(path, line, "vt", arguments, 1)?;
                if !values[..count].iter().all(|value| value.is_finite()) {
                    return Err(non_finite(path, line, "texture coordinate", arguments));
                }
                self.texcoords.push(Vec2::new(values[0], values[1]));
            }
            b"vn" => {
                // Non-finite normals are not an error: the shared post-processing recomputes them.
                let (values, _) = parse_numbers::<3>(path, line, "vn", arguments, 3)?;
                self.normals.push(Vec3::from_array(values));
            }
            b"f" => self.face(path, line, arguments)?,
            b"l" | b"p" => self.lines_and_points += 1,
            b"usemtl" => {
                let name = statement_text(path, line, "usemtl", "a material name", arguments)?;
                let next = self.materials.names.len() as u32;
                let index = *self.material_index.entry(name.clone()).or_insert(next);
                if index == next {
                    self.materials.names.push((name, line));
                }
                self.current_material = index;
            }
            b"mtllib" => {
                if arguments.is_empty() {
                    return Err(malformed(path, line, "'mtllib' needs a file name".into()));
                }
                for file in arguments {
                    let file = String::from_utf8_lossy(file).into_owned();
                    self.materials.libraries.push((file, line));
                }
            }
            other if IGNORED_STATEMENTS.contains(&other) => {}
            other => {
                return Err(malformed(
                    path,
                    line,
                    format!("unknown statement '{}'", shown(other)),
                ))
            }
        }
        Ok(())
    }

    fn face(&mut self, path: &Path, line: usize, arguments: &[&[u8]]) -> Result<(), MeshError> {
        let keep = arguments.len() >= 3;
        if !keep {
            self.faces_with_too_few_vertices += 1;
        }
        let defined = [
            self.positions.len() as u64,
            self.texcoords.len() as u64,
            self.normals.len() as u64,
        ];
        for token in arguments {
            let vertex = split_face_vertex(path, line, token)?;
            let [largest_position, largest_texcoord, largest_normal] = &mut self.largest;
            let mut corner = [ABSENT; 3];
            corner[0] = resolve_index(
                path,
                line,
                vertex[0].expect("a position is always given"),
                "vertex",
                defined[0],
                largest_position,
            )?;
            if let Some(texcoord) = vertex[1] {
                corner[1] = resolve_index(
                    path,
                    line,
                    texcoord,
                    "texture coordinate",
                    defined[1],
                    largest_texcoord,
                )?;
            }
            if let Some(normal) = vertex[2] {
                corner[2] =
                    resolve_index(path, line, normal, "normal", defined[2], largest_normal)?;
            }
            if keep {
                self.corners_with_texcoord += u64::from(corner[1] != ABSENT);
                self.corners_with_normal += u64::from(corner[2] != ABSENT);
                self.corners.push(corner);
            }
        }
        if keep {
            let count = u32::try_from(arguments.len())
                .map_err(|_| malformed(path, line, "a face with more than 2^32 vertices".into()))?;
            self.faces.push((count, self.current_material));
        }
        Ok(())
    }

    /// After the pass: forward references checked, vertices made per distinct triple, faces
    /// fan-triangulated.
    fn finish(self, path: &Path) -> Result<RawMesh, MeshError> {
        let kinds = [
            ("vertex", self.positions.len() as u64),
            ("texture coordinate", self.texcoords.len() as u64),
            ("normal", self.normals.len() as u64),
        ];
        for ((kind, count), largest) in kinds.into_iter().zip(self.largest) {
            if largest.index as u64 > count {
                return Err(MeshError::IndexOutOfRange {
                    path: path.to_path_buf(),
                    location: MeshLocation::Line(largest.line),
                    kind,
                    index: largest.index,
                    count,
                });
            }
        }
        if self.positions.len() as u64 > u64::from(u32::MAX) {
            return Err(MeshError::Invalid {
                path: path.to_path_buf(),
                message: "more than 2^32 vertices (indices are 32-bit)".into(),
            });
        }

        let corner_count = self.corners.len() as u64;
        let keep_texcoords = corner_count > 0 && self.corners_with_texcoord == corner_count;
        let keep_normals = corner_count > 0 && self.corners_with_normal == corner_count;
        let mut warnings = Vec::new();
        if !keep_texcoords && self.corners_with_texcoord > 0 {
            warnings.push(format!(
                "{}: only some face vertices have texture coordinates; all were ignored",
                path.display()
            ));
        }
        if !keep_normals && self.corners_with_normal > 0 {
            warnings.push(format!(
                "{}: only some face vertices have normals; the file's normals were ignored",
                path.display()
            ));
        }
        if self.faces_with_too_few_vertices > 0 {
            warnings.push(format!(
                "{}: skipped {} faces with fewer than three vertices",
                path.display(),
                self.faces_with_too_few_vertices
            ));
        }
        if self.lines_and_points > 0 {
            warnings.push(format!(
                "{}: ignored {} line and point statements (only faces are rendered)",
                path.display(),
                self.lines_and_points
            ));
        }

        // One output vertex per distinct triple, numbered in order of first use. With positions
        // only (the common case for scans) a flat table replaces the hash map.
        let mut raw = RawMesh {
            warnings,
            ..RawMesh::default()
        };
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        let mut by_position = if keep_texcoords || keep_normals {
            Vec::new()
        } else {
            vec![ABSENT; self.positions.len()]
        };
        let mut by_triple: HashMap<[u32; 3], u32, BuildHasherDefault<CornerHasher>> =
            HashMap::default();
        let mut vertex_of = |corner: [u32; 3]| -> Result<u32, MeshError> {
            let key = [
                corner[0],
                if keep_texcoords { corner[1] } else { ABSENT },
                if keep_normals { corner[2] } else { ABSENT },
            ];
            let next = raw.positions.len() as u32;
            let slot = if by_position.is_empty() {
                by_triple.entry(key).or_insert(ABSENT)
            } else {
                &mut by_position[key[0] as usize]
            };
            if *slot == ABSENT {
                if next == ABSENT {
                    return Err(MeshError::Invalid {
                        path: path.to_path_buf(),
                        message: "more than 2^32 - 1 distinct face vertices (indices are 32-bit)"
                            .into(),
                    });
                }
                *slot = next;
                raw.positions.push(self.positions[key[0] as usize]);
                if keep_texcoords {
                    uvs.push(self.texcoords[key[1] as usize]);
                }
                if keep_normals {
                    normals.push(self.normals[key[2] as usize]);
                }
            }
            Ok(*slot)
        };
        let triangle_count: usize = self
            .faces
            .iter()
            .map(|&(count, _)| count as usize - 2)
            .sum();
        raw.triangles.reserve_exact(triangle_count);
        let any_material = !self.materials.names.is_empty();
        let mut triangle_material = Vec::new();
        if any_material {
            triangle_material.reserve_exact(triangle_count);
        }
        let mut start = 0;
        for &(count, material) in &self.faces {
            let face = &self.corners[start..start + count as usize];
            start += count as usize;
            let first = vertex_of(face[0])?;
            let mut previous = vertex_of(face[1])?;
            for &corner in &face[2..] {
                let current = vertex_of(corner)?;
                raw.triangles.push([first, previous, current]);
                previous = current;
            }
            if any_material {
                triangle_material.extend(std::iter::repeat_n(material, count as usize - 2));
            }
        }
        if keep_normals {
            raw.normals = Some(normals);
        }
        if keep_texcoords {
            raw.uvs = Some(uvs);
        }
        if any_material || !self.materials.libraries.is_empty() {
            raw.materials = Some(MaterialUse {
                triangle_material,
                ..self.materials
            });
        }
        Ok(raw)
    }
}

/// A multiply–xor hasher for corner triples: the keys are small integers chosen by the file, and
/// SipHash's protection against chosen keys costs more than a slow map could (the map's size is
/// bounded by the file's size either way).
#[derive(Default)]
struct CornerHasher(u64);

impl Hasher for CornerHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.write_u64(u64::from(byte));
        }
    }

    fn write_u32(&mut self, value: u32) {
        self.write_u64(u64::from(value));
    }

    fn write_u64(&mut self, value: u64) {
        self.0 = (self.0.rotate_left(5) ^ value).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, value: usize) {
        self.write_u64(value as u64);
    }
}

/// Calls `visit(line, keyword, arguments)` for every statement, with comments removed and `\`
/// continuation lines joined; `line` is where the statement starts.
fn for_each_statement<'a>(
    bytes: &'a [u8],
    mut visit: impl FnMut(usize, &'a [u8], &[&'a [u8]]) -> Result<(), MeshError>,
) -> Result<(), MeshError> {
    let mut tokens: Vec<&'a [u8]> = Vec::new();
    let mut statement_line = 0;
    let mut continued = false;
    for (index, physical) in bytes.split(|&byte| byte == b'\n').enumerate() {
        let without_comment = match physical.iter().position(|&byte| byte == b'#') {
            Some(hash) => &physical[..hash],
            None => physical,
        };
        let mut content = without_comment.trim_ascii_end();
        let continues = content.last() == Some(&b'\\');
        if continues {
            content = &content[..content.len() - 1];
        }
        if !continued {
            statement_line = index + 1;
            tokens.clear();
        }
        tokens.extend(
            content
                .split(|byte| byte.is_ascii_whitespace())
                .filter(|token| !token.is_empty()),
        );
        continued = continues;
        if !continued {
            if let Some((keyword, arguments)) = tokens.split_first() {
                visit(statement_line, keyword, arguments)?;
            }
        }
    }
    if let Some((keyword, arguments)) = tokens.split_first().filter(|_| continued) {
        visit(statement_line, keyword, arguments)?;
    }
    Ok(())
}

pub(super) fn malformed(path: &Path, line: usize, message: String) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        location: MeshLocation::Line(line),
        message,
    }
}

/// Text of a token for messages, shortened so a binary blob does not flood the terminal.
pub(super) fn shown(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    if text.chars().count() > 40 {
        format!("{}…", text.chars().take(40).collect::<String>())
    } else {
        text.into_owned()
    }
}

/// The arguments of a statement that names one thing (`usemtl`, `newmtl`), joined by single spaces
/// (names with spaces exist in the wild).
pub(super) fn statement_text(
    path: &Path,
    line: usize,
    keyword: &str,
    what: &str,
    arguments: &[&[u8]],
) -> Result<String, MeshError> {
    if arguments.is_empty() {
        return Err(malformed(path, line, format!("'{keyword}' needs {what}")));
    }
    let parts: Vec<_> = arguments
        .iter()
        .map(|a| String::from_utf8_lossy(a))
        .collect();
    Ok(parts.join(" "))
}

/// Parses the numbers of a `v`, `vt` or `vn` statement (and of MTL colour and scalar statements).
pub(super) fn parse_numbers<const MAX: usize>(
    path: &Path,
    line: usize,
    keyword: &str,
    arguments: &[&[u8]],
    min: usize,
) -> Result<([f32; MAX], usize), MeshError> {
    if arguments.len() < min || arguments.len() > MAX {
        let expected = if min == MAX {
            format!("{min}")
        } else {
            format!("{min} to {MAX}")
        };
        return Err(malformed(
            path,
            line,
            format!(
                "'{keyword}' needs {expected} numbers, found {}",
                arguments.len()
            ),
        ));
    }
    let mut values = [0.0; MAX];
    for (value, token) in values.iter_mut().zip(arguments) {
        *value = std::str::from_utf8(token)
            .ok()
            .and_then(|text| text.parse::<f32>().ok())
            .ok_or_else(|| {
                malformed(
                    path,
                    line,
                    format!(
                        "malformed number '{}' in '{keyword}' statement",
                        shown(token)
                    ),
                )
            })?;
    }
    Ok((values, arguments.len()))
}

fn non_finite(path: &Path, line: usize, what: &str, arguments: &[&[u8]]) -> MeshError {
    let value = arguments
        .iter()
        .map(|token| shown(token))
        .collect::<Vec<_>>()
        .join(" ");
    MeshError::NonFinite {
        path: path.to_path_buf(),
        location: MeshLocation::Line(line),
        what: what.to_string(),
        value,
    }
}

/// The three slots of a face vertex `v/vt/vn`; the first is always present.
fn split_face_vertex<'a>(
    path: &Path,
    line: usize,
    token: &'a [u8],
) -> Result<[Option<&'a [u8]>; 3], MeshError> {
    let mut parts = token.split(|&byte| byte == b'/');
    let position = parts.next().unwrap_or_default();
    let texcoord = parts.next().filter(|part| !part.is_empty());
    let normal = parts.next().filter(|part| !part.is_empty());
    if position.is_empty() || parts.next().is_some() {
        return Err(malformed(
            path,
            line,
            format!(
                "malformed face vertex '{}' (expected v, v/vt, v//vn or v/vt/vn)",
                shown(token)
            ),
        ));
    }
    Ok([Some(position), texcoord, normal])
}

/// Resolves one index of a face vertex to a 0-based index; negative indices count back from the
/// data defined so far, positive ones are recorded for the check against the final count (and
/// saturate at `ABSENT - 1`, which that check then refuses).
fn resolve_index(
    path: &Path,
    line: usize,
    token: &[u8],
    kind: &'static str,
    defined_so_far: u64,
    largest: &mut LargestIndex,
) -> Result<u32, MeshError> {
    let index: i64 = std::str::from_utf8(token)
        .ok()
        .and_then(|text| text.parse().ok())
        .ok_or_else(|| {
            malformed(
                path,
                line,
                format!("malformed {kind} index '{}' in face", shown(token)),
            )
        })?;
    let out_of_range = || MeshError::IndexOutOfRange {
        path: path.to_path_buf(),
        location: MeshLocation::Line(line),
        kind,
        index,
        count: defined_so_far,
    };
    if index == 0 {
        return Err(out_of_range());
    }
    let resolved = if index < 0 {
        // defined_so_far is at most the file size, so the i128 sum cannot overflow.
        let resolved = defined_so_far as i128 + index as i128;
        if resolved < 0 {
            return Err(out_of_range());
        }
        resolved as u64
    } else {
        largest.record(index, line);
        index as u64 - 1
    };
    Ok(resolved.min(u64::from(ABSENT - 1)) as u32)
}

#[cfg(test)]
#[path = "obj_tests.rs"]
mod tests;
