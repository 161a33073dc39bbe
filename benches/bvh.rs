//! Criterion benchmarks of BVH construction and traversal on a procedural mesh (a bumpy 256 × 256
//! grid, 131,072 triangles), so they run without downloaded assets. Set `GLINT_BENCH_MESH` to a raw
//! mesh file (`scripts/npm_mesh_to_raw.py`) to benchmark that mesh instead.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glint::accel::{Aabb, Bvh, MeshAccel};
use glint::bench::{generate_rays, RayKind};
use glint::geometry::TriangleMesh;
use glint::math::Vec3;
use std::hint::black_box;

fn grid(n: u32) -> TriangleMesh {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(Vec3::new(
                x,
                y,
                0.05 * ((x * 40.0).sin() * (y * 37.0).cos()),
            ));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut triangles = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    }
}

fn mesh() -> TriangleMesh {
    match std::env::var("GLINT_BENCH_MESH") {
        Ok(path) => glint::bench::read_mesh(path).expect("GLINT_BENCH_MESH is a raw mesh file"),
        Err(_) => grid(256),
    }
}

fn build(c: &mut Criterion) {
    let mesh = mesh();
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    group.throughput(Throughput::Elements(mesh.triangles.len() as u64));
    group.bench_function("mesh_accel", |b| {
        b.iter(|| black_box(MeshAccel::build(&mesh)))
    });
    let boxes: Vec<Aabb> = mesh
        .triangles
        .iter()
        .map(|t| Aabb::from_points(t.map(|k| mesh.positions[k as usize])))
        .collect();
    group.bench_function("generic_bvh", |b| b.iter(|| black_box(Bvh::build(&boxes))));
    group.finish();
}

fn traverse(c: &mut Criterion) {
    let mesh = mesh();
    let accel = MeshAccel::build(&mesh);
    let mut portable = accel.clone();
    portable.use_portable_kernels();
    let mut group = c.benchmark_group("traverse");
    group.sample_size(20);
    for kind in [RayKind::Coherent, RayKind::Incoherent] {
        let rays = generate_rays(accel.bounds(), kind, Some(65_536), 1);
        group.throughput(Throughput::Elements(rays.len() as u64));
        let name = format!("{kind:?}").to_lowercase();
        // The vector kernels (AVX2 where the CPU has it) and the portable ones, to see what SIMD pays.
        for (kernels, accel) in [(accel.kernels(), &accel), ("portable", &portable)] {
            group.bench_function(format!("closest_{name}_{kernels}"), |b| {
                b.iter(|| {
                    rays.iter()
                        .filter(|r| accel.intersect(r, f32::INFINITY).is_some())
                        .count()
                })
            });
            group.bench_function(format!("any_{name}_{kernels}"), |b| {
                b.iter(|| {
                    rays.iter()
                        .filter(|r| accel.occluded(r, f32::INFINITY))
                        .count()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, build, traverse);
criterion_main!(benches);
