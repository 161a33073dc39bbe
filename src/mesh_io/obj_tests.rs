//! Tests of the OBJ reader (`super`): accepted syntax, attributes, every error message.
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
