//! Tests of the PLY reader: files written here in all three encodings, and every error case.

use std::path::Path;

use super::super::test_support::*;
use super::super::{LoadOptions, MeshFormat};
use super::body::parse_integer;
use crate::math::{Vec2, Vec3};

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
fn integer_parsing_matches_the_standard_library() {
    for text in [
        "0",
        "7",
        "-7",
        "+7",
        "007",
        "-0",
        "2147483647",
        "-9223372036854775808",
        "9223372036854775807",
        "9223372036854775808",
        "-9223372036854775809",
        "",
        "-",
        "+",
        "1.0",
        "1e3",
        "--1",
        "0x10",
        " 1",
        "1 ",
        "١",
    ] {
        assert_eq!(
            parse_integer(text.as_bytes()),
            text.parse::<i64>().ok(),
            "{text:?}"
        );
    }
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
