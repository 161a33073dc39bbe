//! The AOV outputs of `glint render`: which AOVs the flags ask for, the files they add beside
//! OUT, writing them with the image, and the ids `--stats` lists (see `docs/aov.md`).

use std::path::{Path, PathBuf};

use glint::aov::AovFilm;
use glint::aov::{Aov, AovSet};
use glint::aov_image::{png_path_for, write_aov_pngs, write_exr_with_aovs, write_heatmap};
use glint::film::Film;
use glint::image_io::{write_image, ImageFormat};
use glint::render::RenderState;
use glint::scene::Scene;

use crate::render_cmd::RenderArgs;
use crate::Failure;

/// The AOVs the command line asks for: `--aov`, plus `cost` for `--heatmap`.
pub(crate) fn requested_aovs(args: &RenderArgs) -> AovSet {
    let set = args.aov.unwrap_or_default();
    if args.heatmap.is_some() {
        set.with(Aov::Cost)
    } else {
        set
    }
}

/// The files besides OUT that the AOVs add: one PNG per AOV for a PNG output, and the heat map.
pub(crate) fn aov_outputs(args: &RenderArgs, output: &Path) -> Vec<PathBuf> {
    let mut paths = Vec::new();
    if ImageFormat::from_path(output) == Some(ImageFormat::Png) {
        paths.extend(requested_aovs(args).iter().map(|a| png_path_for(output, a)));
    }
    paths.extend(args.heatmap.clone());
    paths
}

/// Writes the image and, if the state has them, its AOVs (EXR channels or PNG files) and the
/// heat map.
pub(crate) fn write_outputs(
    output: &Path,
    heatmap: Option<&Path>,
    state: &RenderState,
) -> Result<(), Failure> {
    write_film_outputs(output, heatmap, &state.film, state.aov.as_ref())
}

/// [`write_outputs`] of a film and its AOV sums (`glint merge` has no render state).
pub(crate) fn write_film_outputs(
    output: &Path,
    heatmap: Option<&Path>,
    film: &Film,
    aov: Option<&AovFilm>,
) -> Result<(), Failure> {
    let (width, height) = (film.width(), film.height());
    let pixels = film.to_rgb();
    let Some(aov) = aov else {
        return write_image(output, width, height, &pixels).map_err(Failure::runtime);
    };
    let layers = aov.resolve(film);
    if ImageFormat::from_path(output) == Some(ImageFormat::Exr) {
        write_exr_with_aovs(output, width, height, &pixels, &layers).map_err(Failure::runtime)?;
    } else {
        write_image(output, width, height, &pixels).map_err(Failure::runtime)?;
        write_aov_pngs(output, width, height, &layers).map_err(Failure::runtime)?;
    }
    if let Some(path) = heatmap {
        if let Some(cost) = layers.iter().find(|l| l.aov == Aov::Cost) {
            write_heatmap(path, width, height, cost).map_err(Failure::runtime)?;
        }
    }
    Ok(())
}

/// The stable ids of the object and material AOVs: the top-level objects (index, kind, material
/// name) and the materials (index, name).
pub(crate) fn aov_ids(scene: &Scene) -> serde_json::Value {
    use glint::scene::ObjectKind;
    let material_name =
        |id: Option<glint::material::MaterialId>| id.map(|m| scene.material(m).name.clone());
    let objects: Vec<serde_json::Value> = scene
        .objects()
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let kind = match &o.kind {
                ObjectKind::Shape(shape) => shape.type_name(),
                ObjectKind::Mesh(_) => "mesh",
                ObjectKind::Instance { .. } => "instance",
            };
            serde_json::json!({ "id": i, "kind": kind, "material": material_name(o.material) })
        })
        .collect();
    let materials: Vec<serde_json::Value> = scene
        .materials()
        .iter()
        .enumerate()
        .map(|(i, m)| serde_json::json!({ "id": i, "name": m.name }))
        .collect();
    serde_json::json!({ "background": -1, "objects": objects, "materials": materials })
}
