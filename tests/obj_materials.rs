//! OBJ files with MTL materials in TOML scenes: one mesh per `usemtl` material, textures,
//! the TOML override, and the errors (named by file and line).

mod common;

use std::path::Path;

use common::assert_close;
use glint::color::Color;
use glint::math::{Ray, Vec3};
use glint::scene::{Geometry, Scene};

/// Two unit quads side by side in z = 0, facing +z: the left one (x in [-1, 0]) `usemtl left`,
/// the right one `usemtl right`, with texture coordinates running over each.
const TWO_QUADS: &str = "mtllib two.mtl\n\
    v -1 0 0\nv 0 0 0\nv 0 1 0\nv -1 1 0\nv 1 0 0\nv 1 1 0\n\
    vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
    usemtl left\nf 1/1 2/2 3/3 4/4\n\
    usemtl right\nf 2/1 5/2 6/3 3/4\n";

/// Unlit (`illum 0`) colours: a camera ray sees exactly `Kd`, whatever the lights.
const FLAT_MTL: &str = "newmtl left\nKd 0.2 0.4 0.6\nillum 0\n\
    newmtl right\nKd 0.9 0.1 0.1\nillum 0\n";

fn scene_in(dir: &Path, obj: &str, mtl: &str, objects: &str) -> Result<Scene, String> {
    std::fs::write(dir.join("two.obj"), obj).unwrap();
    std::fs::write(dir.join("two.mtl"), mtl).unwrap();
    let toml = format!(
        "[camera]\nposition = [0, 0.5, 4]\nlook_at = [0, 0.5, 0]\n\n\
         [materials.green]\nke = [0, 1, 0]\nemit_samples = 0\n\n{objects}"
    );
    glint::scene_file::parse_scene(&toml, &dir.join("scene.toml")).map_err(|e| e.to_string())
}

fn seen_at(scene: &Scene, x: f32, y: f32) -> Color {
    common::radiance(
        scene,
        Ray::new(Vec3::new(x, y, 4.0), Vec3::new(0.0, 0.0, -1.0)),
    )
}

const PLAIN: &str = "[[objects]]\ntype = \"mesh\"\nfile = \"two.obj\"\n";

#[test]
fn each_usemtl_group_gets_its_own_material() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene_in(dir.path(), TWO_QUADS, FLAT_MTL, PLAIN).unwrap();
    assert_close(seen_at(&scene, -0.5, 0.5), Color::new(0.2, 0.4, 0.6), 1e-6);
    assert_close(seen_at(&scene, 0.5, 0.5), Color::new(0.9, 0.1, 0.1), 1e-6);
    // split into two meshes in one group (no per-triangle material ids)
    let meshes = scene
        .geometries()
        .iter()
        .filter(|g| matches!(g, Geometry::Mesh(..)))
        .count();
    assert_eq!(meshes, 2);
    assert!(scene
        .geometries()
        .iter()
        .any(|g| matches!(g, Geometry::Group(_))));
}

#[test]
fn a_toml_material_overrides_them_all_and_skips_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let objects = format!("{PLAIN}material = \"green\"\n");
    // the library is not even read: a broken one does not matter
    let scene = scene_in(dir.path(), TWO_QUADS, "garbage\n", &objects).unwrap();
    for x in [-0.5, 0.5] {
        assert_close(seen_at(&scene, x, 0.5), Color::new(0.0, 1.0, 0.0), 1e-6);
    }
}

#[test]
fn an_instance_material_overrides_the_geometry_materials() {
    let dir = tempfile::tempdir().unwrap();
    let objects = "[geometry.quads]\ntype = \"mesh\"\nfile = \"two.obj\"\n\n\
                   [[objects]]\ntype = \"instance\"\ngeometry = \"quads\"\n\n\
                   [[objects]]\ntype = \"instance\"\ngeometry = \"quads\"\nmaterial = \"green\"\n\
                   transform = [{ translate = [0, 2, 0] }]\n";
    let scene = scene_in(dir.path(), TWO_QUADS, FLAT_MTL, objects).unwrap();
    assert_close(seen_at(&scene, 0.5, 0.5), Color::new(0.9, 0.1, 0.1), 1e-6);
    assert_close(seen_at(&scene, 0.5, 2.5), Color::new(0.0, 1.0, 0.0), 1e-6);
}

#[test]
fn faces_before_the_first_usemtl_keep_the_scene_default() {
    let dir = tempfile::tempdir().unwrap();
    let obj = TWO_QUADS.replace("usemtl left\n", "");
    let with = scene_in(dir.path(), &obj, FLAT_MTL, PLAIN).unwrap();
    // the left quad has no material: it renders as an OBJ without MTL would (black here: no
    // lights, no ambient), the right one is still unlit red
    assert_close(seen_at(&with, -0.5, 0.5), Color::ZERO, 1e-6);
    assert_close(seen_at(&with, 0.5, 0.5), Color::new(0.9, 0.1, 0.1), 1e-6);
}

#[test]
fn map_kd_is_read_with_v_up_and_multiplies_kd() {
    let dir = tempfile::tempdir().unwrap();
    // 1 × 8 PNG: top half white, bottom half pure blue (sRGB 255 decodes to exactly 1), so
    // that bilinear filtering away from the middle and the edges reads one colour
    let mut texels = [255u8, 255, 255].repeat(4);
    texels.extend([0u8, 0, 255].repeat(4));
    image::RgbImage::from_raw(1, 8, texels)
        .unwrap()
        .save(dir.path().join("stripes.png"))
        .unwrap();
    let mtl = "newmtl left\nKd 0.5 0.5 0.5\nmap_Kd stripes.png\nillum 0\n\
               newmtl right\nmap_Kd stripes.png\nillum 0\n";
    let scene = scene_in(dir.path(), TWO_QUADS, mtl, PLAIN).unwrap();
    // OBJ v = 0.9 is near the top of the image: white × Kd
    assert_close(seen_at(&scene, -0.5, 0.9), Color::splat(0.5), 1e-6);
    assert_close(seen_at(&scene, -0.5, 0.1), Color::new(0.0, 0.0, 0.5), 1e-6);
    // no Kd beside map_Kd: the texture as is
    assert_close(seen_at(&scene, 0.5, 0.9), Color::ONE, 1e-6);
}

#[test]
fn ke_makes_an_obj_surface_a_light() {
    let dir = tempfile::tempdir().unwrap();
    // the right quad is seen with its emitted radiance (its lighting of other surfaces goes
    // through the same emitter code as glTF's and TOML's `ke`)
    let mtl = "newmtl left\nKd 0.5 0.5 0.5\nnewmtl right\nKd 0 0 0\nKe 3 2 1\n";
    let scene = scene_in(dir.path(), TWO_QUADS, mtl, PLAIN).unwrap();
    assert_close(seen_at(&scene, 0.5, 0.5), Color::new(3.0, 2.0, 1.0), 1e-6);
}

#[test]
fn errors_name_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            TWO_QUADS.to_string(),
            "newmtl left\nKd 1 1 1\nnewmtl right\nKs 2 x 1\n".to_string(),
            "two.mtl: line 4: malformed number 'x' in 'Ks' statement",
        ),
        (
            TWO_QUADS.replace("usemtl right", "usemtl blue"),
            FLAT_MTL.to_string(),
            "two.obj: line 14: usemtl 'blue': unknown material (not defined in two.mtl)",
        ),
        (
            TWO_QUADS.replace("two.mtl", "gone.mtl"),
            FLAT_MTL.to_string(),
            "two.obj: line 1: cannot read material library",
        ),
        (
            TWO_QUADS.to_string(),
            "newmtl left\nmap_Kd nothing.png\n".to_string(),
            "two.mtl: line 2: cannot read image",
        ),
    ];
    for (obj, mtl, expected) in cases {
        let message = scene_in(dir.path(), &obj, &mtl, PLAIN).unwrap_err();
        assert!(
            message.contains(expected),
            "{message}\nexpected: {expected}"
        );
        assert!(message.contains("objects[0].file"), "{message}");
    }
}

#[test]
fn plan_inputs_list_the_libraries_and_their_images() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    std::fs::write(
        dir.path().join("meshes/two.obj"),
        TWO_QUADS.replace("mtllib two.mtl", "mtllib two.mtl gone.mtl # both"),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("meshes/two.mtl"),
        "newmtl left\nmap_Kd ../tex/a.png\nmap_Ke -s 2 2 b.png\nnewmtl right\nmap_Kd ../tex/a.png\n",
    )
    .unwrap();
    std::fs::create_dir(dir.path().join("tex")).unwrap();
    std::fs::write(dir.path().join("tex/a.png"), b"").unwrap();
    std::fs::write(dir.path().join("meshes/b.png"), b"").unwrap();
    let toml = "[[objects]]\ntype = \"mesh\"\nfile = \"meshes/two.obj\"\n";
    let files = glint::scene_file::referenced_files(toml, &dir.path().join("scene.toml")).unwrap();
    let files: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    // each once, relative to the scene's folder; the missing library is not listed
    assert_eq!(
        files,
        [
            "meshes/two.obj",
            "meshes/two.mtl",
            "tex/a.png",
            "meshes/b.png"
        ]
    );
}
