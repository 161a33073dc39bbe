//! `glint check SCENE`: validate and summarise.

use std::path::Path;

use glint::scene::ObjectKind;
use glint::scene_file::load_scene;

use crate::{check_lights, Failure};

/// Parses and validates the scene and prints a one-screen summary; `verbose` adds the files it
/// reads.
pub fn run(path: &Path, verbose: bool) -> Result<(), Failure> {
    let scene = if glint::scene_file::gltf::is_gltf_path(path) {
        let (builder, summary) =
            glint::scene_file::gltf::load_standalone(path).map_err(Failure::usage)?;
        print_gltf_summary(&summary);
        glint::scene_file::SceneDraft::from_builder(builder, path)
            .build()
            .map_err(Failure::usage)?
    } else {
        load_scene(path).map_err(crate::advice::scene_failure)?
    };
    let s = scene.settings();
    let c = scene.camera_description();
    println!("{}: ok", path.display());
    println!(
        "render:    {}x{}, {} spp, max depth {}, sampler {:?}, filter {:?}, seed {}, fresnel {:?}",
        s.width, s.height, s.spp, s.max_depth, s.sampler, s.filter, s.seed, s.fresnel
    );
    println!(
        "camera:    at {:?} looking at {:?}, fov {}°, aperture {}, shutter {:?}",
        c.position.to_array(),
        c.look_at.to_array(),
        c.fov_degrees,
        c.aperture,
        c.shutter
    );
    let lights: Vec<String> = scene.lights().iter().map(check_lights::describe).collect();
    println!("lights:    {} [{}]", lights.len(), lights.join(", "));
    let mut counts = std::collections::BTreeMap::new();
    for o in scene
        .objects()
        .iter()
        .filter(|o| o.emission == glint::color::Color::ZERO)
    {
        let kind = match &o.kind {
            ObjectKind::Shape(shape) => shape.type_name(),
            ObjectKind::Mesh(_) => "mesh",
            ObjectKind::Instance { .. } => "instance",
        };
        *counts.entry(kind).or_insert(0usize) += 1;
    }
    let objects: Vec<String> = counts.iter().map(|(k, v)| format!("{v} {k}")).collect();
    println!(
        "objects:   {} [{}]",
        counts.values().sum::<usize>(),
        objects.join(", ")
    );
    let c = scene.counts();
    if c.geometries > 0 {
        println!(
            "geometry:  {} definitions, {} instances, {} triangles stored",
            c.geometries, c.instances, c.triangles
        );
    }
    for warning in scene
        .warnings()
        .iter()
        .cloned()
        .chain(check_lights::warnings(&scene))
    {
        println!("warning:   {warning}");
    }
    let materials: Vec<&str> = scene
        .materials()
        .iter()
        .map(|m| m.name.as_str())
        .filter(|n| !n.starts_with('<'))
        .collect();
    println!("materials: {} [{}]", materials.len(), materials.join(", "));
    if verbose {
        for file in crate::plan_cmd::input_files(path)? {
            println!("reads:     {}", file.display());
        }
    }
    Ok(())
}

/// The glTF file's own counts, before the summary of the scene built from it.
fn print_gltf_summary(s: &glint::scene_file::gltf::Summary) {
    println!(
        "gltf:      scene {} of {}, {} nodes, {} meshes, {} materials, {} images ({} bytes decoded)",
        s.scene.0, s.scene.1, s.nodes, s.meshes, s.materials, s.images.0, s.images.1
    );
    println!(
        "triangles: {} stored, {} drawn",
        s.triangles.0, s.triangles.1
    );
    if !s.extensions.is_empty() {
        println!("uses:      {}", s.extensions.join(", "));
    }
}
