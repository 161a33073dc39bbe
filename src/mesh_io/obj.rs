//! Wavefront OBJ through the `tobj` crate, behind a validating pass of our own.
//!
//! On its own, `tobj` reports errors without line numbers; silently accepts NaN and infinite
//! coordinates; treats a texture-coordinate or normal index 0 as "absent"; parses `l` statements
//! as faces (a three-vertex line becomes a triangle); rejects trailing comments, `\` line
//! continuations and one-component `vt`; and computes `vt * 2 + 1` on unchecked relative indices,
//! which overflows (a panic in debug builds). So a first pass here checks every statement with line
//! numbers and resolves every index (negative ones relative to the data defined so far, positive
//! ones against the final counts); a second pass writes a canonical OBJ — only `v`, `vt`, `vn` and
//! `f`, no groups (they are merged), no comments or continuations — that `tobj` then assembles into
//! one indexed, triangulated mesh (fan triangulation, one vertex per distinct `v/vt/vn` triple).

use std::io::{Cursor, Write};
use std::path::Path;

use super::{MeshError, MeshLocation, RawMesh};
use crate::math::{Vec2, Vec3};

/// Statements that are valid OBJ but carry nothing glint renders (grouping, materials, smoothing
/// groups, free-form geometry and its parameters, display attributes).
const IGNORED_STATEMENTS: &[&[u8]] = &[
    b"o",
    b"g",
    b"s",
    b"mg",
    b"mtllib",
    b"usemtl",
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

/// Counts of the three kinds of vertex data, as defined so far or in the whole file.
#[derive(Clone, Copy, Debug, Default)]
struct DataCounts {
    positions: u64,
    texcoords: u64,
    normals: u64,
}

/// The largest positive index used for one kind of data and the first line that used it, checked
/// once the file's final counts are known (OBJ allows faces before the vertices they use).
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

/// What the validating pass learned about the file.
#[derive(Debug, Default)]
struct Survey {
    counts: DataCounts,
    largest: [LargestIndex; 3],
    face_vertices: u64,
    face_vertices_with_texcoord: u64,
    face_vertices_with_normal: u64,
    faces_with_too_few_vertices: u64,
    lines_and_points: u64,
}

/// The three slots of a face vertex `v/vt/vn`, each possibly absent.
#[derive(Clone, Copy, Debug)]
struct FaceVertex<'a> {
    position: &'a [u8],
    texcoord: Option<&'a [u8]>,
    normal: Option<&'a [u8]>,
}

pub(super) fn parse_obj(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let survey = survey(bytes, path)?;
    let keep_texcoords = survey.face_vertices_with_texcoord == survey.face_vertices;
    let keep_normals = survey.face_vertices_with_normal == survey.face_vertices;
    let mut warnings = Vec::new();
    if !keep_texcoords && survey.face_vertices_with_texcoord > 0 {
        warnings.push(format!(
            "{}: only some face vertices have texture coordinates; all were ignored",
            path.display()
        ));
    }
    if !keep_normals && survey.face_vertices_with_normal > 0 {
        warnings.push(format!(
            "{}: only some face vertices have normals; the file's normals were ignored",
            path.display()
        ));
    }
    if survey.faces_with_too_few_vertices > 0 {
        warnings.push(format!(
            "{}: skipped {} faces with fewer than three vertices",
            path.display(),
            survey.faces_with_too_few_vertices
        ));
    }
    if survey.lines_and_points > 0 {
        warnings.push(format!(
            "{}: ignored {} line and point statements (only faces are rendered)",
            path.display(),
            survey.lines_and_points
        ));
    }

    let canonical = canonical_obj(bytes, path, keep_texcoords, keep_normals)?;
    let tobj_options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // The canonical text has been validated, so tobj should neither fail nor panic; should it do
    // either anyway, the user gets an error rather than a crash.
    let parsed = std::panic::catch_unwind(|| {
        tobj::load_obj_buf(&mut Cursor::new(&canonical[..]), &tobj_options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        })
    });
    let models = match parsed {
        Ok(Ok((models, _materials))) => models,
        Ok(Err(error)) => return Err(internal_error(path, &error.to_string())),
        Err(_) => return Err(internal_error(path, "the OBJ parser panicked")),
    };

    let mut raw = RawMesh {
        warnings,
        ..RawMesh::default()
    };
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let vertex_count = mesh.positions.len() / 3;
        if (!mesh.normals.is_empty() && mesh.normals.len() != mesh.positions.len())
            || (!mesh.texcoords.is_empty() && mesh.texcoords.len() / 2 != vertex_count)
        {
            return Err(internal_error(path, "vertex attribute counts disagree"));
        }
        let base = u32::try_from(raw.positions.len())
            .map_err(|_| internal_error(path, "more than 2^32 vertices"))?;
        raw.positions
            .extend(mesh.positions.chunks_exact(3).map(Vec3::from_slice));
        normals.extend(mesh.normals.chunks_exact(3).map(Vec3::from_slice));
        uvs.extend(mesh.texcoords.chunks_exact(2).map(Vec2::from_slice));
        for triangle in mesh.indices.chunks_exact(3) {
            let shifted =
                [triangle[0], triangle[1], triangle[2]].map(|index| index.checked_add(base));
            match shifted {
                [Some(a), Some(b), Some(c)] => raw.triangles.push([a, b, c]),
                _ => return Err(internal_error(path, "more than 2^32 vertices")),
            }
        }
    }
    if normals.len() == raw.positions.len() && !normals.is_empty() {
        raw.normals = Some(normals);
    }
    if uvs.len() == raw.positions.len() && !uvs.is_empty() {
        raw.uvs = Some(uvs);
    }
    Ok(raw)
}

fn internal_error(path: &Path, what: &str) -> MeshError {
    MeshError::Invalid {
        path: path.to_path_buf(),
        message: format!("internal OBJ parser error ({what}); please report this file"),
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

fn malformed(path: &Path, line: usize, message: String) -> MeshError {
    MeshError::Malformed {
        path: path.to_path_buf(),
        location: MeshLocation::Line(line),
        message,
    }
}

/// Text of a token for messages, shortened so a binary blob does not flood the terminal.
fn shown(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    if text.chars().count() > 40 {
        format!("{}…", text.chars().take(40).collect::<String>())
    } else {
        text.into_owned()
    }
}

/// Parses the numbers of a `v`, `vt` or `vn` statement.
fn parse_numbers<const MAX: usize>(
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

fn split_face_vertex<'a>(
    path: &Path,
    line: usize,
    token: &'a [u8],
) -> Result<FaceVertex<'a>, MeshError> {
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
    Ok(FaceVertex {
        position,
        texcoord,
        normal,
    })
}

/// Checks one index of a face vertex; negative indices count back from the data defined so far.
fn check_index(
    path: &Path,
    line: usize,
    token: &[u8],
    kind: &'static str,
    defined_so_far: u64,
    largest: &mut LargestIndex,
) -> Result<(), MeshError> {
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
    if index < 0 {
        // defined_so_far is at most the file size, so the i128 sum cannot overflow.
        if defined_so_far as i128 + (index as i128) < 0 {
            return Err(out_of_range());
        }
    } else {
        largest.record(index, line);
    }
    Ok(())
}

/// The validating pass: every statement checked, every index resolved.
fn survey(bytes: &[u8], path: &Path) -> Result<Survey, MeshError> {
    let mut survey = Survey::default();
    for_each_statement(bytes, |line, keyword, arguments| {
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
                if count == 4 {
                    let divided = Vec3::new(x, y, z) / w;
                    if w == 0.0 || !divided.is_finite() {
                        return Err(non_finite(
                            path,
                            line,
                            "vertex position divided by w",
                            arguments,
                        ));
                    }
                }
                survey.counts.positions += 1;
            }
            b"vt" => {
                let (values, count) = parse_numbers::<3>(path, line, "vt", arguments, 1)?;
                if !values[..count].iter().all(|value| value.is_finite()) {
                    return Err(non_finite(path, line, "texture coordinate", arguments));
                }
                survey.counts.texcoords += 1;
            }
            b"vn" => {
                // Non-finite normals are not an error: the shared post-processing recomputes them.
                parse_numbers::<3>(path, line, "vn", arguments, 3)?;
                survey.counts.normals += 1;
            }
            b"f" => {
                if arguments.len() < 3 {
                    survey.faces_with_too_few_vertices += 1;
                }
                let counts = survey.counts;
                for token in arguments {
                    let vertex = split_face_vertex(path, line, token)?;
                    let [largest_position, largest_texcoord, largest_normal] = &mut survey.largest;
                    check_index(
                        path,
                        line,
                        vertex.position,
                        "vertex",
                        counts.positions,
                        largest_position,
                    )?;
                    if let Some(texcoord) = vertex.texcoord {
                        check_index(
                            path,
                            line,
                            texcoord,
                            "texture coordinate",
                            counts.texcoords,
                            largest_texcoord,
                        )?;
                    }
                    if let Some(normal) = vertex.normal {
                        check_index(path, line, normal, "normal", counts.normals, largest_normal)?;
                    }
                    if arguments.len() >= 3 {
                        survey.face_vertices += 1;
                        survey.face_vertices_with_texcoord += u64::from(vertex.texcoord.is_some());
                        survey.face_vertices_with_normal += u64::from(vertex.normal.is_some());
                    }
                }
            }
            b"l" | b"p" => survey.lines_and_points += 1,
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
    })?;

    let kinds = [
        ("vertex", survey.counts.positions),
        ("texture coordinate", survey.counts.texcoords),
        ("normal", survey.counts.normals),
    ];
    for ((kind, count), largest) in kinds.into_iter().zip(survey.largest) {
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
    if survey.counts.positions > u64::from(u32::MAX) {
        return Err(MeshError::Invalid {
            path: path.to_path_buf(),
            message: "more than 2^32 vertices (indices are 32-bit)".into(),
        });
    }
    Ok(survey)
}

/// The second pass: the validated statements in a form `tobj` reads without surprises.
fn canonical_obj(
    bytes: &[u8],
    path: &Path,
    keep_texcoords: bool,
    keep_normals: bool,
) -> Result<Vec<u8>, MeshError> {
    let mut out = Vec::with_capacity(bytes.len());
    for_each_statement(bytes, |line, keyword, arguments| {
        // Writing to a Vec cannot fail.
        match keyword {
            b"v" => {
                if arguments.len() == 4 {
                    let (values, _) = parse_numbers::<4>(path, line, "v", arguments, 4)?;
                    let [x, y, z, w] = values;
                    // f32 Display prints the shortest text that parses back to the same value.
                    let _ = writeln!(out, "v {} {} {}", x / w, y / w, z / w);
                } else {
                    out.extend_from_slice(b"v");
                    for token in &arguments[..3] {
                        out.push(b' ');
                        out.extend_from_slice(token);
                    }
                    out.push(b'\n');
                }
            }
            b"vt" => {
                out.extend_from_slice(b"vt ");
                out.extend_from_slice(arguments[0]);
                out.push(b' ');
                out.extend_from_slice(arguments.get(1).copied().unwrap_or(b"0"));
                out.push(b'\n');
            }
            b"vn" => {
                out.extend_from_slice(b"vn");
                for token in arguments {
                    out.push(b' ');
                    out.extend_from_slice(token);
                }
                out.push(b'\n');
            }
            b"f" if arguments.len() >= 3 => {
                out.push(b'f');
                for token in arguments {
                    let vertex = split_face_vertex(path, line, token)?;
                    out.push(b' ');
                    out.extend_from_slice(vertex.position);
                    let texcoord = vertex.texcoord.filter(|_| keep_texcoords);
                    let normal = vertex.normal.filter(|_| keep_normals);
                    if let Some(texcoord) = texcoord {
                        out.push(b'/');
                        out.extend_from_slice(texcoord);
                    }
                    if let Some(normal) = normal {
                        out.extend_from_slice(if texcoord.is_some() { b"/" } else { b"//" });
                        out.extend_from_slice(normal);
                    }
                }
                out.push(b'\n');
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok(out)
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
        // Triangles are expressed in tobj's re-numbered vertices; compare positions.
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
