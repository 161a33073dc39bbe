//! Scene text shared by the library's unit tests (compiled for tests only).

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
