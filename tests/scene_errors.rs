//! Every kind of bad scene gets one message naming the file, the place and what is wrong.

use std::path::Path;

const GOOD: &str = r#"
[camera]
position = [0, 1, 5]
look_at = [0, 1, 0]
[materials.red]
kd = [0.7, 0.1, 0.1]
[[objects]]
type = "sphere"
center = [0, 1, 0]
radius = 1
material = "red"
"#;

fn error_of(text: &str) -> String {
    match glint::scene_file::parse_scene(text, Path::new("scenes/bad.toml")) {
        Ok(_) => panic!("scene was accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[track_caller]
fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(
            message.contains(part),
            "message {message:?} does not mention {part:?}"
        );
    }
    assert!(
        !message.contains('\n') || message.lines().count() <= 3,
        "one clear message, got {message:?}"
    );
}

#[test]
fn the_good_scene_parses() {
    glint::scene_file::parse_scene(GOOD, Path::new("good.toml")).unwrap();
}

#[test]
fn toml_syntax_error_names_line_and_column() {
    let m = error_of("[camera]\nposition = [0, 1, 5\nlook_at = [0, 0, 0]\n");
    assert_mentions(&m, &["scenes/bad.toml:3:1:", "expected `,`"]);
}

#[test]
fn unknown_key_is_rejected_with_its_location() {
    let m = error_of(&GOOD.replace("radius = 1", "radius = 1\nradus = 2"));
    assert_mentions(&m, &["scenes/bad.toml:", "unknown field `radus`"]);
    let m = error_of(&format!("{GOOD}\n[render]\nwidht = 10\n"));
    assert_mentions(&m, &["scenes/bad.toml:", "unknown field `widht`", "width"]);
}

#[test]
fn wrong_type_names_the_expected_type() {
    let m = error_of(&GOOD.replace("radius = 1", "radius = \"one\""));
    assert_mentions(&m, &["scenes/bad.toml:", "f32"]);
    let m = error_of(&format!("{GOOD}\n[render]\nwidth = -5\n"));
    assert_mentions(&m, &["scenes/bad.toml:", "u32"]);
}

#[test]
fn unknown_material_lists_the_defined_ones() {
    let m = error_of(&GOOD.replace("material = \"red\"", "material = \"blue\""));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:",
            "objects[0].material",
            "unknown material `blue`",
            "red",
        ],
    );
}

#[test]
fn negative_radius_and_zero_normal_and_non_finite_numbers() {
    let m = error_of(&GOOD.replace("radius = 1", "radius = -1"));
    assert_mentions(&m, &["scenes/bad.toml:", "objects[0].radius", "positive"]);
    let plane = "[[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n";
    let m = error_of(&format!("{GOOD}\n{plane}"));
    assert_mentions(&m, &["objects[1].normal", "non-zero direction"]);
    let m = error_of(&GOOD.replace("center = [0, 1, 0]", "center = [0, nan, 0]"));
    assert_mentions(&m, &["objects[0].center", "finite"]);
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [0, -inf, 0]\n";
    let m = error_of(&format!("{GOOD}\n{light}"));
    assert_mentions(&m, &["lights[0].direction", "finite"]);
}

#[test]
fn field_of_view_must_be_inside_0_180() {
    for fov in ["0", "180", "-10", "400"] {
        let m = error_of(&GOOD.replace(
            "look_at = [0, 1, 0]",
            &format!("look_at = [0, 1, 0]\nfov = {fov}"),
        ));
        assert_mentions(&m, &["scenes/bad.toml:", "camera.fov", "(0, 180)"]);
    }
}

#[test]
fn zero_size_objects_are_rejected() {
    let m = error_of(&GOOD.replace("radius = 1", "radius = 0"));
    assert_mentions(&m, &["objects[0].radius"]);
    let tri = "[[objects]]\ntype = \"triangle\"\nvertices = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]\n";
    assert_mentions(
        &error_of(&format!("{GOOD}\n{tri}")),
        &["objects[1].vertices", "degenerate"],
    );
    let bx = "[[objects]]\ntype = \"box\"\nmin = [0, 0, 0]\nmax = [1, 0, 1]\n";
    assert_mentions(&error_of(&format!("{GOOD}\n{bx}")), &["objects[1].max"]);
}

#[test]
fn unknown_object_type_lists_the_known_ones() {
    let m = error_of(&GOOD.replace("type = \"sphere\"", "type = \"sphre\""));
    assert_mentions(&m, &["scenes/bad.toml:", "sphre", "sphere"]);
}

#[test]
fn a_missing_file_names_the_file() {
    let e = glint::scene_file::load_scene(Path::new("/no/such/scene.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["/no/such/scene.toml", "cannot read"]);
}

#[test]
fn missing_camera_is_reported() {
    let m = error_of("[render]\nwidth = 10\n");
    assert_mentions(&m, &["scenes/bad.toml:", "camera"]);
}

/// Errors inside `[[objects]]`, `[[lights]]` and `[geometry.NAME]` (tables whose `type` picks the
/// schema) name the element, the key and the key's own line, not the first table of the array.
#[test]
fn errors_in_typed_tables_point_at_the_element_and_the_key() {
    let scene =
        |rest: &str| format!("{GOOD}[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n{rest}");
    // GOOD has 11 lines; the second object's table starts on line 12, its third key on line 15
    let m = error_of(&scene("radiu = 1\n"));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:15:1:",
            "objects[1].radiu:",
            "unknown field `radiu`",
        ],
    );
    let m = error_of(&scene("\nradius = \"big\"\n"));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:16:1:",
            "objects[1].radius:",
            "invalid type: string \"big\"",
        ],
    );
    let m = error_of(&scene("radius = -1\n"));
    assert_mentions(&m, &["scenes/bad.toml:15:1:", "objects[1].radius:"]);
    let m = error_of(&format!("{GOOD}[[lights]]\ntype = \"pont\"\n"));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:13:1:",
            "lights[0].type:",
            "unknown variant `pont`",
        ],
    );
    let m = error_of(&format!(
        "{GOOD}[geometry.pair]\ntype = \"group\"\nobjects = [{{ type = \"sphere\", center = [0, 0, 0], radius = \"x\" }}]\n"
    ));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:14:1:",
            "geometry.pair.objects:",
            "expected f32",
        ],
    );
    // plain tables too: [render], [camera], [materials.*]
    let m = error_of(&format!("{GOOD}[render]\nwidth = 10\nspp = \"many\"\n"));
    assert_mentions(
        &m,
        &["scenes/bad.toml:14:1:", "render.spp:", "expected u32"],
    );
    let m = error_of(&GOOD.replace("kd = [0.7, 0.1, 0.1]", "kd = [0.7, 0.1]"));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:6:1:",
            "materials.red.kd:",
            "invalid length 2",
        ],
    );
    let m = error_of(&GOOD.replace("look_at = [0, 1, 0]", "look_at = [0, 1, 0, 1]"));
    assert_mentions(
        &m,
        &[
            "scenes/bad.toml:4:1:",
            "camera.look_at:",
            "expected 3 elements",
        ],
    );
}
