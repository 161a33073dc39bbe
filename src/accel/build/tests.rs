//! Tests of the binned SAH builder: leaf structure, depth bound, determinism across thread counts
//! and build quality.

use super::*;
use crate::math::Vec3;

fn depth_and_leaves(
    tree: &BinaryTree,
    node: usize,
    depth: usize,
    out: &mut Vec<(usize, u32, u32)>,
) {
    let n = tree.nodes[node];
    if n.is_leaf() {
        out.push((depth, n.right_or_first, n.count));
    } else {
        depth_and_leaves(tree, node + 1, depth + 1, out);
        depth_and_leaves(tree, n.right_or_first as usize, depth + 1, out);
    }
}

fn leaves(tree: &BinaryTree) -> Vec<(usize, u32, u32)> {
    let mut out = Vec::new();
    if !tree.nodes.is_empty() {
        depth_and_leaves(tree, 0, 0, &mut out);
    }
    out
}

#[test]
fn leaves_partition_the_references_and_respect_the_size_limit() {
    let prims: Vec<PrimRef> = (0..1000)
        .map(|i| {
            let c = Vec3::new((i * 37 % 101) as f32, (i * 11 % 53) as f32, (i % 7) as f32);
            PrimRef::new(&Aabb::new(c, c + 0.5), i)
        })
        .collect();
    let tree = build_binary(prims, &BuildOptions::OBJECTS);
    let mut covered = 0;
    for (_, first, count) in leaves(&tree) {
        assert_eq!(
            first as usize, covered,
            "leaves are contiguous and in order"
        );
        assert!((1..=4).contains(&count));
        covered += count as usize;
    }
    assert_eq!(covered, 1000);
    let mut seen: Vec<u32> = tree.prims.iter().map(|p| p.index()).collect();
    seen.sort_unstable();
    assert_eq!(seen, (0..1000).collect::<Vec<_>>());
}

#[test]
fn coincident_centroids_still_give_small_leaves() {
    let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let tree = build_binary(
        (0..100).map(|i| PrimRef::new(&b, i)).collect(),
        &BuildOptions::OBJECTS,
    );
    let leaves = leaves(&tree);
    assert!(leaves.iter().all(|&(_, _, c)| c <= 4));
    assert_eq!(leaves.iter().map(|l| l.2).sum::<u32>(), 100);
}

#[test]
fn depth_stays_bounded_for_exponentially_spaced_primitives() {
    // Centroids at 2^i: SAH likes peeling one primitive per level, which would give depth n.
    let prims: Vec<PrimRef> = (0..120)
        .map(|i| {
            let x = 2f32.powi(i - 60);
            PrimRef::new(
                &Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x * 1.5, 1.0, 1.0)),
                i as u32,
            )
        })
        .collect();
    let tree = build_binary(
        prims,
        &BuildOptions {
            max_leaf_size: 1,
            ..BuildOptions::OBJECTS
        },
    );
    let leaves = leaves(&tree);
    assert_eq!(leaves.len(), 120);
    assert!(
        leaves.iter().all(|&(d, _, _)| d <= MAX_DEPTH),
        "max depth {}",
        leaves.iter().map(|l| l.0).max().unwrap()
    );
}

#[test]
fn ceil_log2_values() {
    assert_eq!(
        [1, 2, 3, 4, 5, 1024, 1025].map(ceil_log2),
        [0, 1, 2, 2, 3, 10, 11]
    );
}

/// SAH cost of a built tree relative to its root's area, in the builder's own units: every inner
/// node costs `traversal_cost` times its area, every leaf its area times its primitive groups.
fn sah_cost(tree: &BinaryTree, options: &BuildOptions) -> f64 {
    fn walk(tree: &BinaryTree, at: usize, options: &BuildOptions) -> f64 {
        let n = tree.nodes[at];
        let area = f64::from(n.bounds.surface_area());
        if n.is_leaf() {
            area * f64::from(blocks(n.count as usize, options.block_shift))
        } else {
            f64::from(options.traversal_cost) * area
                + walk(tree, at + 1, options)
                + walk(tree, n.right_or_first as usize, options)
        }
    }
    walk(tree, 0, options) / f64::from(tree.nodes[0].bounds.surface_area())
}

fn triangle_refs(mesh: &crate::geometry::TriangleMesh) -> Vec<PrimRef> {
    mesh.triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let b = Aabb::from_points(t.map(|k| mesh.positions[k as usize]));
            PrimRef::new(&b, i as u32)
        })
        .collect()
}

/// The options meshes are built with (the constant lives with the mesh BVH).
const MESH: BuildOptions = crate::accel::MESH_BUILD_OPTIONS;

/// Reachable nodes in depth-first order and the references in leaf order, as raw bits.
fn tree_bits(tree: &BinaryTree) -> Vec<u32> {
    fn walk(tree: &BinaryTree, at: usize, out: &mut Vec<u32>) {
        let n = tree.nodes[at];
        let b = n.bounds;
        out.extend([b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z].map(f32::to_bits));
        out.extend([at as u32, n.right_or_first, n.count]);
        if !n.is_leaf() {
            walk(tree, at + 1, out);
            walk(tree, n.right_or_first as usize, out);
        }
    }
    let mut out = Vec::new();
    walk(tree, 0, &mut out);
    out.extend(tree.prims.iter().flat_map(|p| {
        [p.lower, p.upper]
            .into_iter()
            .flat_map(|v| v.to_array().map(f32::to_bits))
    }));
    out
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Big enough for every parallel path of the builder (parallel binning, partition and subtrees).
fn big_soup() -> crate::geometry::TriangleMesh {
    let mut rng = crate::accel::test_util::TestRng::new(11);
    crate::accel::test_util::triangle_soup(&mut rng, 300_000, 0.01)
}

#[test]
fn the_tree_is_the_same_for_any_thread_count() {
    let refs = triangle_refs(&big_soup());
    let one = in_pool(1, || tree_bits(&build_binary(refs.clone(), &MESH)));
    for threads in [2, 3, 8] {
        let many = in_pool(threads, || tree_bits(&build_binary(refs.clone(), &MESH)));
        assert!(one == many, "{threads} threads built a different tree");
    }
}

/// Recorded from the sequential-partition builder of commit 0730eb5 (the values it printed, rounded
/// up); a faster builder may not buy its speed with a worse tree. The SAH cost is what traversal
/// pays per ray for rays spread uniformly over the root box, so it tracks traversal speed.
#[test]
fn build_quality_stays_at_the_recorded_sah_cost() {
    let mut rng = crate::accel::test_util::TestRng::new(5);
    let soup = crate::accel::test_util::triangle_soup(&mut rng, 20_000, 0.05);
    let grid = crate::accel::test_util::grid_mesh(150, 0.0, |i, j| {
        ((i as f32 * 0.37).sin() + (j as f32 * 0.23).cos()) * 3.0
    });
    let costs = [("soup", &soup, 95.07), ("grid", &grid, 28.82)].map(|(name, mesh, recorded)| {
        let cost = sah_cost(&build_binary(triangle_refs(mesh), &MESH), &MESH);
        eprintln!("{name}: SAH cost {cost:.4}");
        (name, cost, recorded)
    });
    for (name, cost, recorded) in costs {
        assert!(
            cost <= recorded * 1.02,
            "{name}: SAH cost {cost:.4} exceeds the recorded {recorded:.4} by more than 2%"
        );
    }
}

/// Time to first pixel of the dragon by phase (read, gunzip, parse, BVH build on 1 and 2 threads),
/// medians of 5; needs `assets/dragon.ply.gz` (`scripts/fetch-assets.sh`). Prints, asserts nothing:
/// `cargo test --release --lib dragon_phases -- --ignored --nocapture`.
#[test]
#[ignore]
fn dragon_phases() {
    use std::time::Instant;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/dragon.ply.gz");
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let time = |f: &mut dyn FnMut()| {
        median(
            (0..5)
                .map(|_| {
                    let start = Instant::now();
                    f();
                    start.elapsed().as_secs_f64()
                })
                .collect(),
        )
    };
    let mut bytes = Vec::new();
    let read = time(&mut || bytes = std::fs::read(&path).expect("assets/dragon.ply.gz"));
    let mut text = Vec::new();
    let gunzip = time(&mut || {
        use std::io::Read;
        text.clear();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .read_to_end(&mut text)
            .unwrap();
    });
    let options = crate::mesh_io::LoadOptions::default();
    let mut mesh = None;
    let parse = time(&mut || {
        mesh = Some(
            crate::mesh_io::parse_mesh(&text, crate::mesh_io::MeshFormat::Ply, &path, &options)
                .unwrap()
                .mesh,
        )
    });
    let mesh = mesh.unwrap();
    let build = |threads| {
        in_pool(threads, || {
            time(&mut || drop(crate::accel::MeshAccel::build(&mesh)))
        })
    };
    let (one, two) = (build(1), build(2));
    let refs = triangle_refs(&mesh);
    let binary = in_pool(2, || time(&mut || drop(build_binary(refs.clone(), &MESH))));
    let cost = sah_cost(&build_binary(refs.clone(), &MESH), &MESH);
    eprintln!(
        "dragon {} triangles: read {read:.4} s, gunzip {gunzip:.4} s, parse {parse:.4} s, \
         build 1 thread {one:.4} s, 2 threads {two:.4} s (binary tree only {binary:.4} s), \
         SAH cost {cost:.3}",
        mesh.triangles.len()
    );
}

/// FNV-1a over a value's `Debug` text: `f32`s print as their shortest round-trip form, so equal
/// text means equal bits, and the hash avoids holding tens of megabytes of text.
fn debug_hash(value: &impl std::fmt::Debug) -> u64 {
    struct Fnv(u64);
    impl std::fmt::Write for Fnv {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for byte in s.bytes() {
                self.0 = (self.0 ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
            Ok(())
        }
    }
    let mut hasher = Fnv(0xcbf2_9ce4_8422_2325);
    std::fmt::write(&mut hasher, format_args!("{value:?}")).unwrap();
    hasher.0
}

/// The whole mesh structure (wide nodes and triangle packs, after collapse and packing) and the
/// scene-level BVH are the same for any thread count, not only the binary tree.
#[test]
fn mesh_and_object_bvhs_are_the_same_for_any_thread_count() {
    let mesh = big_soup();
    let boxes: Vec<Aabb> = mesh
        .triangles
        .iter()
        .take(50_000)
        .map(|t| Aabb::from_points(t.map(|k| mesh.positions[k as usize])))
        .collect();
    let build = || {
        (
            debug_hash(&crate::accel::MeshAccel::build(&mesh)),
            debug_hash(&crate::accel::Bvh::build(&boxes)),
        )
    };
    let one = in_pool(1, build);
    assert_eq!(in_pool(2, build), one);
    assert_eq!(in_pool(5, build), one);
}
