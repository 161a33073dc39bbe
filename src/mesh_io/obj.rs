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
                    return Err(malformed(
                        path,
                        line,
                        "'mtllib' needs a file name".into(),
                    ));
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
            let count = u32::try_from(arguments.len()).map_err(|_| {
                malformed(path, line, "a face with more than 2^32 vertices".into())
            })?;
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
    let parts: Vec<_> = arguments.iter().map(|a| String::from_utf8_lossy(a)).collect();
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
mod tests {
    use super::super::test_support::*;
    use super::super::{LoadOptions, MeshFormat};
    use super::*;

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn committed_cube_loads_as_twelve_triangles() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/cube.obj");
        let loaded = super::super::load_mesh(&path, &LoadOptions::default()).unwrap();
        let mesh = &loaded.mesh;
        assert_eq!(mesh.triangles.len(), 12);
        assert_eq!(loaded.degenerate_triangles_skipped, 0);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        // Closed and wound outward: the signed volume is +1 for the unit cube.
        let volume: f32 = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!((volume - 1.0).abs() < 1e-5, "volume {volume}");
        // Two groups merged into one mesh, 8 distinct corners.
        assert_eq!(mesh.positions.len(), 8);
    }

    #[test]
    fn quad_and_polygon_are_fan_triangulated() {
        let obj = format!("{SQUARE}v 0.5 2 0\nf 1 2 3 4\nf 1 2 3 5 4\n");
        let loaded = load_ok("poly.obj", obj.as_bytes());
        let mesh = &loaded.mesh;
        assert_eq!(mesh.triangles.len(), 2 + 3);
        // Triangles are expressed in the re-numbered vertices (one per distinct triple); compare positions.
        let corners: Vec<[Vec3; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| mesh.positions[i as usize]))
            .collect();
        let v = |x, y| Vec3::new(x, y, 0.0);
        assert_eq!(corners[0], [v(0., 0.), v(1., 0.), v(1., 1.)]);
        assert_eq!(corners[1], [v(0., 0.), v(1., 1.), v(0., 1.)]);
        assert_eq!(corners[4], [v(0., 0.), v(0.5, 2.), v(0., 1.)]);
        for triangle in corners {
            let normal = (triangle[1] - triangle[0]).cross(triangle[2] - triangle[0]);
            assert!(normal.z > 0.0, "winding kept");
        }
    }

    #[test]
    fn negative_indices_are_relative_to_the_vertices_so_far() {
        // The second face refers back to the last three vertices at its point in the file.
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n";
        let mesh = load_ok("relative.obj", obj.as_bytes()).mesh;
        let corners: Vec<[Vec3; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| mesh.positions[i as usize]))
            .collect();
        assert_eq!(corners[0], [Vec3::ZERO, Vec3::X, Vec3::Y]);
        assert_eq!(
            corners[1],
            [
                Vec3::splat(5.0),
                Vec3::new(6.0, 5.0, 5.0),
                Vec3::new(5.0, 6.0, 5.0)
            ]
        );
    }

    #[test]
    fn uvs_and_normals_follow_their_own_indices() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.5\nvt 1 0\nvt 0 1\nvn 0 0 2\n\
                   f 1/2/1 2/3/1 3/1/1\n";
        let mesh = load_ok("attributes.obj", obj.as_bytes()).mesh;
        let uvs = mesh.uvs.unwrap();
        let normals = mesh.normals.unwrap();
        let [a, b, c] = mesh.triangles[0].map(|i| i as usize);
        assert_eq!(mesh.positions[c], Vec3::Y);
        assert_eq!(uvs[a], Vec2::new(1.0, 0.0));
        assert_eq!(uvs[b], Vec2::new(0.0, 1.0));
        assert_eq!(uvs[c], Vec2::new(0.25, 0.5));
        assert_eq!(normals[a], Vec3::Z);
    }

    #[test]
    fn a_shared_position_with_two_uvs_becomes_two_vertices() {
        let obj = format!("{SQUARE}vt 0 0\nvt 1 1\nf 1/1 2/1 3/1\nf 1/2 3/2 4/2\n");
        let mesh = load_ok("seam.obj", obj.as_bytes()).mesh;
        assert_eq!(mesh.positions.len(), 6);
        assert_eq!(mesh.uvs.unwrap().len(), 6);
    }

    #[test]
    fn mixed_attributes_are_dropped_with_a_warning() {
        let obj = format!("{SQUARE}vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf 1 3 4\n");
        let loaded = load_ok("mixed.obj", obj.as_bytes());
        assert_eq!(loaded.mesh.uvs, None);
        assert_eq!(loaded.mesh.normals, None);
        assert_eq!(loaded.mesh.triangles.len(), 2);
        assert_eq!(loaded.warnings.len(), 2, "{:?}", loaded.warnings);
    }

    #[test]
    fn tolerated_syntax() {
        // Trailing comments, CRLF, continuation lines, w, vertex colours, 1-component vt,
        // groups, materials, smoothing groups, lines and points.
        let obj = "# header\r\nmtllib scene.mtl\r\no thing\r\nv 0 0 0 # origin\r\n\
                   v 2 0 0 2\r\nv 0 1 \\\r\n 0\r\nv 1 1 0 0.5 0.5 0.5\r\nvt 0.5\r\ng part\r\n\
                   usemtl red\r\ns 1\r\nf 1/1 2/1 \\\n 3/1\r\nl 1 2\r\np 1\r\n";
        let loaded = load_ok("tolerated.obj", obj.as_bytes());
        let mesh = &loaded.mesh;
        assert_eq!(mesh.triangles.len(), 1);
        let corners = mesh.triangles[0].map(|i| mesh.positions[i as usize]);
        assert_eq!(corners, [Vec3::ZERO, Vec3::X, Vec3::Y]);
        assert_eq!(mesh.uvs.as_ref().unwrap()[0], Vec2::new(0.5, 0.0));
        assert_eq!(
            loaded.warnings.len(),
            1,
            "lines/points: {:?}",
            loaded.warnings
        );
    }

    #[test]
    fn forward_references_are_allowed() {
        let obj = "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
        assert_eq!(
            load_ok("forward.obj", obj.as_bytes()).mesh.triangles.len(),
            1
        );
    }

    #[test]
    fn gzipped_obj() {
        let obj = format!("{SQUARE}f 1 2 3 4\n");
        let loaded = load_ok("square.obj.gz", &gzip(obj.as_bytes()));
        assert_eq!(loaded.mesh.triangles.len(), 2);
    }

    #[test]
    fn out_of_range_indices_name_index_count_and_line() {
        let cases = [
            (
                format!("{SQUARE}f 1 2 9\n"),
                "line 5: vertex index 9 is out of range (vertex count 4)",
            ),
            (
                format!("{SQUARE}f 1 2 -5\n"),
                "line 5: vertex index -5 is out of range (vertex count 4)",
            ),
            (
                format!("{SQUARE}f 0 1 2\n"),
                "line 5: vertex index 0 is out of range",
            ),
            (
                format!("{SQUARE}vt 0 0\nf 1/2 2/1 3/1\n"),
                "line 6: texture coordinate index 2 is out of range (texture coordinate count 1)",
            ),
            (
                format!("{SQUARE}f 1//1 2//1 3//1\n"),
                "line 5: normal index 1 is out of range (normal count 0)",
            ),
            (
                format!("{SQUARE}f 1 2 -9223372036854775808\n"),
                "vertex index -9223372036854775808 is out of range",
            ),
            (
                format!("{SQUARE}f 1 2 9223372036854775807\n"),
                "vertex index 9223372036854775807 is out of range",
            ),
            // The relative index counts only vertices defined before the face.
            (
                "v 0 0 0\nf -1 -2 -3\nv 1 0 0\nv 0 1 0\n".to_string(),
                "line 2: vertex index -2",
            ),
        ];
        for (obj, expected) in cases {
            let message = load_err("range.obj", obj.as_bytes());
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
    }

    #[test]
    fn malformed_lines_are_named() {
        let cases = [
            ("v 1 2\n", "line 1: 'v' needs 3 to 6 numbers, found 2"),
            ("v 1 2 3 4 5\n", "found 5"),
            (
                "v 0 0 0\nv 1 x 0\n",
                "line 2: malformed number 'x' in 'v' statement",
            ),
            ("vn 1 0\n", "'vn' needs 3 numbers, found 2"),
            ("vt\n", "'vt' needs 1 to 3 numbers, found 0"),
            (
                "v 0 0 0\nf 1/1/1/1 1 1\n",
                "line 2: malformed face vertex '1/1/1/1'",
            ),
            ("v 0 0 0\nf /1 1 1\n", "malformed face vertex '/1'"),
            ("v 0 0 0\nf 1 a 1\n", "malformed vertex index 'a'"),
            (
                "v 0 0 0\nf 1 99999999999999999999 1\n",
                "malformed vertex index",
            ),
            ("\n\nbogus 1 2\n", "line 3: unknown statement 'bogus'"),
            ("\u{0}\u{1}\u{2}garbage", "line 1: unknown statement"),
        ];
        for (obj, expected) in cases {
            let message = load_err("bad.obj", obj.as_bytes());
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
    }

    #[test]
    fn non_finite_coordinates_are_errors() {
        let cases = [
            (
                "v 0 0 0\nv nan 0 0\n",
                "line 2: vertex position is not finite (nan 0 0)",
            ),
            ("v inf 0 0\n", "line 1: vertex position is not finite"),
            ("v 0 0 1e39\n", "line 1: vertex position is not finite"),
            (
                "v 1 0 0 0\n",
                "line 1: vertex position divided by w is not finite",
            ),
            ("v 1 0 0 1e-45\n", "divided by w is not finite"),
            ("vt 0 NaN\n", "line 1: texture coordinate is not finite"),
        ];
        for (obj, expected) in cases {
            let message = load_err("nan.obj", obj.as_bytes());
            assert!(
                message.contains(expected),
                "{message}\nexpected: {expected}"
            );
        }
    }

    #[test]
    fn empty_inputs() {
        for obj in [
            "",
            "# nothing\n",
            "v 0 0 0\nv 1 0 0\n",
            "v 0 0 0\nv 1 0 0\nf 1 2\n",
        ] {
            let message = load_err("empty.obj", obj.as_bytes());
            assert!(message.contains("has no triangles"), "{message}");
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        // A cheap in-test fuzz: random mutations of a valid file must load or fail cleanly.
        let base = format!("{SQUARE}vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 -1/1/1\nf -4 -3 -2\n");
        let alphabet = b"0123456789-+/. \n#\\fvtn\x00\xff";
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..3000 {
            let mut bytes = base.clone().into_bytes();
            for _ in 0..(next() % 6 + 1) {
                let position = (next() as usize) % bytes.len();
                let byte = alphabet[(next() as usize) % alphabet.len()];
                match next() % 3 {
                    0 => bytes[position] = byte,
                    1 => bytes.insert(position, byte),
                    _ => {
                        bytes.remove(position);
                    }
                }
            }
            let _ = super::super::parse_mesh(
                &bytes,
                MeshFormat::Obj,
                Path::new("fuzz.obj"),
                &LoadOptions { smooth: true },
            );
        }
    }
}
