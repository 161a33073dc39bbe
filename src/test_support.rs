//! Scene text and example scenes shared by the library's unit tests (compiled for tests only).

/// A unit sphere at the origin seen from `z = 5`, at `width`×`height` pixels and `spp` samples,
/// with no light: a test appends the tables it needs. Tests edit the text by its exact lines
/// (`spp = 3`, `radius = 1`), so the layout is kept one key a line.
pub(crate) fn sphere_scene(width: u32, height: u32, spp: u32) -> String {
    format!(
        r#"
[render]
width = {width}
height = {height}
spp = {spp}
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
[[objects]]
type = "sphere"
center = [0, 0, 0]
radius = 1
"#
    )
}

/// Every example scene (`examples/*.toml`), loaded, with its path, in file-name order. Scenes
/// that need the fetched Stanford meshes are skipped (with a "skipped" line) when those are
/// missing (`scripts/fetch-assets.sh`, which `.ci/run` runs); any other load error fails.
pub(crate) fn example_scenes() -> Vec<(std::path::PathBuf, crate::Scene)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(root.join("examples"))
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    paths.sort();
    let fetched = root.join("assets/bunny.ply").exists();
    let mut scenes = Vec::new();
    for path in paths {
        match crate::scene_file::load_scene(&path) {
            Ok(scene) => scenes.push((path, scene)),
            Err(e) if !fetched => {
                eprintln!("skipped: {} needs the fetched assets ({e})", path.display());
            }
            Err(e) => panic!("{}: {e}", path.display()),
        }
    }
    scenes
}
