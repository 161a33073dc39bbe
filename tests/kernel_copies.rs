//! The render path is compiled twice, for AVX2 and FMA and for the baseline CPU
//! (`glint::accel::kernels`); the portable kernel set runs the baseline copy. Both copies give
//! every example scene the same film, bit for bit: the same exact pixel sums, so the same image
//! in any format; the scenes with glass also with `fresnel = "choose"`.

mod common;

use glint::accel::{active_kernels, set_kernels, Kernels};
use glint::film::Film;
use glint::render::RenderOptions;
use glint::scene::FresnelMode;
use std::path::PathBuf;

/// The example scene at `path`, made small: 24×18 pixels and 16 samples, so that both the short
/// first passes (1 and 7 samples) and a full pass of 8 run; with `fresnel` as given.
fn small_scene(path: &PathBuf, fresnel: FresnelMode) -> glint::Scene {
    let text = std::fs::read_to_string(path).unwrap();
    let mut builder = glint::scene_file::parse_scene_builder(&text, path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    builder.settings.width = 24;
    builder.settings.height = 18;
    builder.settings.spp = 16;
    builder.settings.fresnel = fresnel;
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
    let threads = |count| RenderOptions {
        threads: Some(count),
        ..Default::default()
    };
    let mut dielectric_scenes = 0;
    for path in &examples {
        let text = std::fs::read_to_string(path).unwrap();
        // the scenes with a dielectric also with one Fresnel branch per event, the baseline copy
        // then on one thread (the choice is drawn from each sample's own stream)
        let modes: &[FresnelMode] = if text.contains("\nkt = ") {
            dielectric_scenes += 1;
            &[FresnelMode::Split, FresnelMode::Choose]
        } else {
            &[FresnelMode::Split]
        };
        let mut films = Vec::new();
        for &fresnel in modes {
            let baseline_threads = if fresnel == FresnelMode::Choose { 1 } else { 2 };
            // the kernels are chosen when a scene is built, so each film is rendered right after
            set_kernels(Kernels::Auto);
            let avx2_scene = small_scene(path, fresnel);
            assert!(avx2_scene.uses_avx2(), "{}", path.display());
            let avx2 = common::render::film(&avx2_scene, &threads(2));
            set_kernels(Kernels::Portable);
            assert_eq!(active_kernels(), "portable");
            let baseline_scene = small_scene(path, fresnel);
            assert!(!baseline_scene.uses_avx2(), "{}", path.display());
            let baseline = common::render::film(&baseline_scene, &threads(baseline_threads));
            set_kernels(Kernels::Auto);
            compare(path, fresnel, &avx2, &baseline);
            films.push(avx2);
        }
        if let [split, chosen] = &films[..] {
            assert!(
                split != chosen,
                "{}: the Fresnel choice changed nothing",
                path.display()
            );
        }
    }
    assert!(
        dielectric_scenes >= 3,
        "{dielectric_scenes} scenes with glass"
    );
}

/// Asserts that the films of the two copies are equal, and not black.
fn compare(path: &std::path::Path, fresnel: FresnelMode, avx2: &Film, baseline: &Film) {
    let lit = avx2
        .to_rgb()
        .iter()
        .filter(|c| c.max_element() > 0.0)
        .count();
    assert!(lit > 0, "{}: a black image proves nothing", path.display());
    assert!(
        avx2 == baseline,
        "{} ({fresnel:?}): the AVX2 and the baseline copies differ",
        path.display()
    );
}
