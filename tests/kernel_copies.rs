//! The render path is compiled twice, for AVX2 and FMA and for the baseline CPU
//! (`glint::accel::kernels`); the portable kernel set runs the baseline copy. Both copies give
//! every example scene the same film, bit for bit: the same exact pixel sums, so the same image
//! in any format.

mod common;

use glint::accel::{active_kernels, set_kernels, Kernels};
use glint::render::RenderOptions;
use std::path::PathBuf;

/// The example scene at `path`, made small: 24×18 pixels and 16 samples, so that both the short
/// first passes (1 and 7 samples) and a full pass of 8 run.
fn small_scene(path: &PathBuf) -> glint::Scene {
    let text = std::fs::read_to_string(path).unwrap();
    let mut builder = glint::scene_file::parse_scene_builder(&text, path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    builder.settings.width = 24;
    builder.settings.height = 18;
    builder.settings.spp = 16;
    builder
        .build()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_example_renders_the_same_film_with_the_avx2_and_the_baseline_copies() {
    if !common::has_avx2() {
        println!("skipped: this CPU has no AVX2, so only the baseline copy can run");
        return;
    }
    let mut examples: Vec<PathBuf> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples"))
            .unwrap()
            .map(|entry| entry.unwrap().path())
            .filter(|path| path.extension().is_some_and(|e| e == "toml"))
            .collect();
    examples.sort();
    assert!(examples.len() >= 10, "{examples:?}");
    let options = RenderOptions {
        threads: Some(2),
        ..Default::default()
    };
    for path in &examples {
        // the kernels are chosen when a scene is built, so each film is rendered right after
        set_kernels(Kernels::Auto);
        let avx2_scene = small_scene(path);
        assert!(avx2_scene.uses_avx2(), "{}", path.display());
        let avx2 = common::render::film(&avx2_scene, &options);
        set_kernels(Kernels::Portable);
        assert_eq!(active_kernels(), "portable");
        let baseline_scene = small_scene(path);
        assert!(!baseline_scene.uses_avx2(), "{}", path.display());
        let baseline = common::render::film(&baseline_scene, &options);
        set_kernels(Kernels::Auto);
        let lit = avx2
            .to_rgb()
            .iter()
            .filter(|c| c.max_element() > 0.0)
            .count();
        assert!(lit > 0, "{}: a black image proves nothing", path.display());
        assert!(
            avx2 == baseline,
            "{}: the AVX2 and the baseline copies differ",
            path.display()
        );
    }
}
