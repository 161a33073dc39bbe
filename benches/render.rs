//! Criterion benchmarks of whole renders through the public API: the example scenes at a small size,
//! one thread and all threads, so that changes anywhere on the path of a ray (sampling, traversal,
//! shading, film) show up. `BENCHMARKS.md` has the full-size figures (`glint render --stats`).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glint::render::{render, RenderOptions};
use glint::scene::FresnelMode;
use std::hint::black_box;
use std::path::Path;

/// An example scene at `width × height` and `spp` samples per pixel, with its own Fresnel mode or
/// `fresnel`.
fn example(
    name: &str,
    width: u32,
    height: u32,
    spp: u32,
    fresnel: Option<FresnelMode>,
) -> glint::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).expect("example scene");
    let mut builder = glint::scene_file::parse_scene_builder(&text, &path).expect("valid example");
    builder.settings.width = width;
    builder.settings.height = height;
    builder.settings.spp = spp;
    if let Some(fresnel) = fresnel {
        builder.settings.fresnel = fresnel;
    }
    builder.build().expect("valid example")
}

fn renders(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    // Cornell: area light, mirror, glass, rough metal (the Mitsuba comparison scene), also with
    // one Fresnel branch per dielectric event as in that comparison; whitted: the point-light
    // classic; glossy: glossy reflection and refraction lobes.
    for (name, spp, fresnel) in [
        ("cornell", 4, None),
        ("cornell", 4, Some(FresnelMode::Choose)),
        ("whitted", 4, None),
        ("glossy", 4, None),
    ] {
        let scene = example(name, 128, 128, spp, fresnel);
        let name = match fresnel {
            Some(FresnelMode::Choose) => format!("{name}_choose"),
            _ => name.to_string(),
        };
        group.throughput(Throughput::Elements(128 * 128 * spp as u64));
        for threads in [1, 0] {
            let options = RenderOptions {
                threads: (threads > 0).then_some(threads),
                ..RenderOptions::default()
            };
            let label = if threads == 1 {
                "1_thread"
            } else {
                "all_threads"
            };
            group.bench_function(format!("{name}_128x128_{spp}spp_{label}"), |b| {
                b.iter(|| black_box(render(&scene, &options, None).unwrap().state.counters))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, renders);
criterion_main!(benches);
