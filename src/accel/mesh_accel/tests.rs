//! Tests of the mesh BVH: agreement with brute force, watertightness, vector against portable
//! kernels, and the parallel packing against the serial one.

use super::super::build::MAX_DEPTH;
use super::super::test_util::{grid_mesh, random_ray, triangle_soup, TestRng};
use super::super::watertight::intersect_triangle;
use super::*;

/// Build presets every test runs through: the default, extreme bin counts and leaf sizes.
const PRESETS: [BuildOptions; 4] = [
    MESH_BUILD_OPTIONS,
    BuildOptions {
        bins: 2,
        max_leaf_size: 1,
        block_shift: 0,
        traversal_cost: 1.0,
    },
    BuildOptions {
        bins: 32,
        max_leaf_size: 32,
        block_shift: 2,
        traversal_cost: 4.0,
    },
    BuildOptions {
        bins: 7,
        max_leaf_size: 3,
        block_shift: 0,
        traversal_cost: 0.25,
    },
];

/// Every build preset, each with the vector kernels (where the CPU has them) and the portable ones.
fn accels(mesh: &TriangleMesh) -> Vec<MeshAccel> {
    PRESETS
        .iter()
        .flat_map(|options| {
            let fast = MeshAccel::build_with(mesh, options);
            let mut portable = fast.clone();
            portable.use_portable_kernels();
            [fast, portable]
        })
        .collect()
}

fn brute_force(mesh: &TriangleMesh, ray: &Ray, t_max: f32) -> Option<TriangleHit> {
    let shear = RayShear::new(ray);
    let mut best: Option<TriangleHit> = None;
    for (i, tri) in mesh.triangles.iter().enumerate() {
        let p = tri.map(|k| mesh.positions[k as usize]);
        let limit = best.map_or(t_max, |b| b.t);
        if let Some(hit) = intersect_triangle(&shear, p, limit) {
            best = Some(TriangleHit {
                t: hit.t,
                triangle: i as u32,
                u: hit.u,
                v: hit.v,
            });
        }
    }
    best
}

fn assert_agrees(mesh: &TriangleMesh, accel: &MeshAccel, ray: &Ray, t_max: f32) {
    let expected = brute_force(mesh, ray, t_max);
    let found = accel.intersect(ray, t_max);
    match (expected, found) {
        (None, None) => {}
        (Some(e), Some(f)) => {
            assert_eq!(e.t, f.t, "distance for {ray:?}");
            if e.triangle != f.triangle {
                // a tie: the other triangle must be hit at exactly the same distance
                let p = mesh.triangles[f.triangle as usize].map(|k| mesh.positions[k as usize]);
                let again = intersect_triangle(&RayShear::new(ray), p, f32::INFINITY)
                    .expect("reported triangle is hit");
                assert_eq!(again.t, f.t);
            } else {
                assert_eq!((e.u, e.v), (f.u, f.v));
            }
        }
        (e, f) => panic!("brute force {e:?} but accel {f:?} for {ray:?}"),
    }
    assert_eq!(
        accel.occluded(ray, t_max),
        expected.is_some(),
        "occlusion for {ray:?}"
    );
}

#[test]
fn agrees_with_brute_force_on_random_soups() {
    let mut rng = TestRng::new(7);
    for (count, size) in [(1, 0.5), (5, 0.3), (100, 0.2), (2000, 0.05)] {
        let mesh = triangle_soup(&mut rng, count, size);
        for accel in accels(&mesh) {
            assert_eq!(accel.triangle_count(), count);
            for _ in 0..300 {
                let ray = random_ray(&mut rng);
                let t_max = if rng.next_f32() < 0.3 {
                    rng.range(0.0, 3.0)
                } else {
                    f32::INFINITY
                };
                assert_agrees(&mesh, &accel, &ray, t_max);
            }
        }
    }
}

#[test]
fn vector_and_portable_kernels_answer_bit_for_bit_alike() {
    let mut rng = TestRng::new(11);
    let mesh = triangle_soup(&mut rng, 5000, 0.04);
    let fast = MeshAccel::build(&mesh);
    let mut portable = fast.clone();
    portable.use_portable_kernels();
    for _ in 0..5000 {
        let ray = random_ray(&mut rng);
        assert_eq!(
            fast.intersect(&ray, f32::INFINITY),
            portable.intersect(&ray, f32::INFINITY)
        );
        assert_eq!(fast.occluded(&ray, 1.0), portable.occluded(&ray, 1.0));
    }
}

/// Rays at shared vertices and at points on shared edges of a grid must always hit: any miss is a
/// crack. (On the bumpy grids the rays stay within 22° of vertical, steeper than any facet, so no
/// shared edge is a silhouette that a ray could legitimately graze past.)
#[test]
fn rays_through_shared_edges_and_vertices_never_slip_through() {
    let mut rng = TestRng::new(3);
    let bumpy = |i: u32, j: u32| ((i * 7 + j * 13) % 5) as f32 * 0.3;
    let flat = |_, _| 0.0f32;
    for (offset, height, spread) in [
        (0.0f32, &flat as &dyn Fn(u32, u32) -> f32, 1.0),
        (-4.0, &bumpy, 0.4),
        (1000.0, &bumpy, 0.4),
    ] {
        let n = 8;
        let mesh = grid_mesh(n, offset, height);
        for accel in accels(&mesh) {
            let mut targets = Vec::new();
            for j in 1..n {
                for i in 1..n {
                    // interior vertex, and points along the edges leaving it
                    let at = (j * (n + 1) + i) as usize;
                    targets.push(mesh.positions[at]);
                    // diagonals alternate with the cell parity: only even vertices have one
                    let diagonal = if (i + j) % 2 == 0 {
                        at + n as usize + 2
                    } else {
                        at + 1
                    };
                    for neighbour in [at + 1, at + (n + 1) as usize, diagonal] {
                        let s = rng.range(0.0, 1.0);
                        targets.push(mesh.positions[at].lerp(mesh.positions[neighbour], s));
                    }
                }
            }
            for target in targets {
                for _ in 0..4 {
                    let height = rng.range(2.0, 30.0);
                    let lateral = spread * height;
                    let above = Vec3::new(
                        rng.range(-lateral, lateral),
                        rng.range(-lateral, lateral),
                        height,
                    );
                    let origin = target + if rng.next_f32() < 0.5 { above } else { -above };
                    let ray = Ray::new(origin, target - origin);
                    assert!(
                        accel.intersect(&ray, f32::INFINITY).is_some(),
                        "crack at {target:?} from {origin:?}"
                    );
                    assert!(accel.occluded(&ray, f32::INFINITY));
                }
                // straight down, axis-parallel
                let ray = Ray::new(target + Vec3::Z * 5.0, -Vec3::Z);
                let hit = accel
                    .intersect(&ray, f32::INFINITY)
                    .expect("vertical ray hits");
                assert!((hit.t - 5.0).abs() < 1e-3 * (1.0 + offset.abs()), "{hit:?}");
            }
        }
    }
}

#[test]
fn axis_parallel_rays_agree_with_brute_force() {
    let mut rng = TestRng::new(5);
    // An axis-aligned grid puts many box planes exactly where rays start.
    let mesh = grid_mesh(6, 0.0, |i, j| ((i + j) % 2) as f32);
    let soup = triangle_soup(&mut rng, 300, 0.3);
    for mesh in [mesh, soup] {
        for accel in accels(&mesh) {
            for _ in 0..200 {
                let axis = (rng.next_u64() % 3) as usize;
                let mut direction = Vec3::ZERO;
                direction[axis] = if rng.next_f32() < 0.5 { -1.0 } else { 1.0 };
                if rng.next_f32() < 0.3 {
                    direction = -direction; // also tests -0.0 components after negation
                }
                // origins on grid lines and vertices (exactly on box planes) or random
                let mut origin = rng.point_in(Vec3::splat(-1.0), Vec3::splat(7.0));
                if rng.next_f32() < 0.5 {
                    origin = origin.round();
                }
                origin[axis] = if direction[axis] > 0.0 { -3.0 } else { 10.0 };
                assert_agrees(&mesh, &accel, &Ray::new(origin, direction), f32::INFINITY);
            }
        }
    }
}

#[test]
fn empty_mesh_has_no_hits_and_empty_bounds() {
    let accel = MeshAccel::build(&TriangleMesh::default());
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    assert!(accel.intersect(&ray, f32::INFINITY).is_none());
    assert!(!accel.occluded(&ray, f32::INFINITY));
    assert!(accel.bounds().is_empty());
    assert_eq!((accel.triangle_count(), accel.memory_bytes()), (0, 0));
}

/// NaN rays pass every slab test; they must end (no empty slot taken) and hit nothing.
#[test]
fn nan_rays_terminate_without_hits() {
    let mesh = grid_mesh(40, 0.0, |i, j| ((i * 7 + j * 3) % 5) as f32 * 0.1);
    for accel in accels(&mesh) {
        for ray in [
            Ray::new(Vec3::splat(f32::NAN), Vec3::Z),
            Ray::new(Vec3::ZERO, Vec3::new(0.0, f32::NAN, 1.0)),
        ] {
            assert!(accel.intersect(&ray, f32::INFINITY).is_none());
            assert!(!accel.occluded(&ray, f32::INFINITY));
        }
    }
}

#[test]
fn single_triangle_hit_has_the_analytic_distance_and_barycentrics() {
    let mesh = TriangleMesh {
        positions: vec![
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(0.0, 2.0, 1.0),
        ],
        triangles: vec![[0, 1, 2]],
        ..Default::default()
    };
    for accel in accels(&mesh) {
        let ray = Ray::new(Vec3::new(0.5, 1.0, -1.0), Vec3::new(0.0, 0.0, 4.0));
        let hit = accel.intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!((hit.t, hit.triangle), (0.5, 0));
        assert!(
            (hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6,
            "{hit:?}"
        );
        assert!(accel.intersect(&ray, 0.5).is_none(), "t_max is exclusive");
        assert!(accel.occluded(&ray, 0.6) && !accel.occluded(&ray, 0.4));
        assert_eq!(
            accel.bounds(),
            Aabb::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 2.0, 1.0))
        );
    }
}

#[test]
fn coincident_triangles_build_and_are_found() {
    let mut positions = Vec::new();
    for _ in 0..1000 {
        positions.extend([
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]);
    }
    let triangles = (0..1000u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    let mesh = TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    };
    for accel in accels(&mesh) {
        let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
        let hit = accel.intersect(&ray, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 1.0);
        assert!(accel.occluded(&ray, 2.0));
        assert_agrees(
            &mesh,
            &accel,
            &Ray::new(Vec3::new(0.7, 0.7, 1.0), -Vec3::Z),
            f32::INFINITY,
        );
    }
}

#[test]
fn non_finite_triangles_are_left_out() {
    let mesh = TriangleMesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(f32::NAN, 0.0, 0.0)],
        triangles: vec![[0, 1, 3], [0, 1, 2]],
        ..Default::default()
    };
    let accel = MeshAccel::build(&mesh);
    let hit = accel
        .intersect(&Ray::new(Vec3::new(0.1, 0.1, 1.0), -Vec3::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(hit.triangle, 1);
    assert_eq!(accel.triangle_count(), 2);
}

/// Exponentially spaced slivers tempt SAH into peeling one triangle per level; the depth bound
/// must hold and traversal must stay correct (a deeper tree would overflow the fixed stack).
#[test]
fn deep_pathological_mesh_stays_within_the_stack_bound() {
    let count = 200_000u32;
    let mut positions = Vec::new();
    for i in 0..count {
        let x = 1.0001f32.powi(i as i32) - 1.0;
        positions.extend([
            Vec3::new(x, 0.0, 0.0),
            Vec3::new(x, 1.0, 0.0),
            Vec3::new(x, 0.0, 1.0),
        ]);
    }
    let triangles = (0..count).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let mesh = TriangleMesh {
        positions,
        triangles,
        ..Default::default()
    };
    let accel = MeshAccel::build(&mesh);
    assert!(wide::depth(&accel.nodes, 0) <= MAX_DEPTH);
    let mut rng = TestRng::new(9);
    for _ in 0..20 {
        let origin = Vec3::new(-1.0, rng.range(0.0, 0.4), rng.range(0.0, 0.4));
        let ray = Ray::new(
            origin,
            Vec3::new(1.0, rng.range(-0.01, 0.01), rng.range(-0.01, 0.01)),
        );
        assert_agrees(&mesh, &accel, &ray, f32::INFINITY);
    }
}

/// The packing as it was done before [`make_pack`] ran in parallel: in leaf order, appended one
/// by one. Kept as the reference the parallel packing must match byte for byte.
fn pack_leaf_serially(
    tree: &BinaryTree,
    at: usize,
    mesh: &TriangleMesh,
    packs: &mut Vec<TrianglePack>,
) -> u32 {
    let leaf = tree.nodes[at];
    let refs = &tree.prims[leaf.right_or_first as usize..][..leaf.count as usize];
    let first = packs.len();
    // what is checked is where each pack lands; a pack's contents come from the one `pack_of`
    for group in refs.chunks(PACK) {
        packs.push(pack_of(group, mesh));
    }
    leaf_reference(first, packs.len() - first)
}

/// The collapse as it was before its areas were cached: each round compares the candidates' areas
/// afresh. Kept as the reference for [`wide::collapse`].
fn collapse_serially(
    tree: &BinaryTree,
    at: usize,
    nodes: &mut Vec<WideNode>,
    make_leaf: &mut impl FnMut(usize) -> u32,
) -> u32 {
    let arena = &tree.nodes;
    let index = nodes.len();
    nodes.push(WideNode::EMPTY);
    let mut children = vec![at + 1, arena[at].right_or_first as usize];
    while children.len() < wide::WIDTH {
        let widest = (0..children.len())
            .filter(|&k| !arena[children[k]].is_leaf())
            .max_by(|&a, &b| {
                arena[children[a]]
                    .bounds
                    .surface_area()
                    .total_cmp(&arena[children[b]].bounds.surface_area())
            });
        let Some(k) = widest else { break };
        let opened = children[k];
        children[k] = opened + 1;
        children.push(arena[opened].right_or_first as usize);
    }
    for (slot, &child) in children.iter().enumerate() {
        let reference = if arena[child].is_leaf() {
            make_leaf(child)
        } else {
            collapse_serially(tree, child, nodes, make_leaf)
        };
        nodes[index].set_child(slot, &arena[child].bounds, reference);
    }
    index as u32
}

/// The mesh BVH as the one-thread code made it: the same binary build, the reference collapse and
/// packs appended leaf by leaf.
fn build_serially(
    mesh: &TriangleMesh,
    options: &BuildOptions,
) -> (Vec<WideNode>, Vec<TrianglePack>) {
    let options = BuildOptions {
        max_leaf_size: options.max_leaf_size.min(PACK * MAX_LEAF_ITEMS),
        ..*options
    };
    let prims: Vec<PrimRef> = mesh
        .triangles
        .iter()
        .enumerate()
        .filter_map(|(i, tri)| {
            let bounds = Aabb::from_points(tri.map(|k| mesh.positions[k as usize]));
            (bounds.min.is_finite() && bounds.max.is_finite())
                .then(|| PrimRef::new(&bounds, i as u32))
        })
        .collect();
    let tree = build_binary(prims, &options);
    let (mut nodes, mut packs) = (Vec::new(), Vec::new());
    let mut make_leaf = |at: usize| pack_leaf_serially(&tree, at, mesh, &mut packs);
    if tree.nodes[0].is_leaf() {
        nodes.push(WideNode::EMPTY);
        let leaf = make_leaf(0);
        nodes[0].set_child(0, &tree.nodes[0].bounds, leaf);
    } else {
        collapse_serially(&tree, 0, &mut nodes, &mut make_leaf);
    }
    (nodes, packs)
}

/// The packs written in parallel (and the collapse with cached areas) give the very bytes of the
/// serial code, for every preset and on several thread counts.
#[test]
fn parallel_packing_matches_the_serial_packing_byte_for_byte() {
    let mut rng = TestRng::new(21);
    let soup = triangle_soup(&mut rng, 30_000, 0.02);
    let grid = grid_mesh(60, 0.0, |i, j| ((i * 5 + j * 3) % 7) as f32 * 0.2);
    let single = triangle_soup(&mut rng, 3, 0.2);
    for mesh in [&soup, &grid, &single] {
        for options in &PRESETS {
            let (nodes, packs) = build_serially(mesh, options);
            let expected = (format!("{nodes:?}"), format!("{packs:?}"));
            for threads in [1, 2, 3] {
                let accel = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap()
                    .install(|| MeshAccel::build_with(mesh, options));
                assert_eq!(accel.packs.len(), packs.len());
                let found = (format!("{:?}", accel.nodes), format!("{:?}", accel.packs));
                assert!(
                    found == expected,
                    "{threads} threads, {options:?}: different bytes"
                );
            }
        }
    }
}

/// Two unit right triangles ten apart on x, in the z = 0 plane.
fn two_far_triangles() -> TriangleMesh {
    TriangleMesh {
        positions: vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(11.0, 0.0, 0.0),
            Vec3::new(10.0, 1.0, 0.0),
        ],
        triangles: vec![[0, 1, 2], [3, 4, 5]],
        ..Default::default()
    }
}

#[test]
fn expected_tests_are_the_surface_area_ratios() {
    let mesh = two_far_triangles();
    // One leaf holding both (a node costing a hundred triangle tests is never worth it): the
    // root is tested, and its one pack, with the root's own box.
    let together = BuildOptions {
        max_leaf_size: 8,
        traversal_cost: 100.0,
        ..PRESETS[1]
    };
    let one_leaf = MeshAccel::build_with(&mesh, &together).expected_tests();
    assert_eq!(one_leaf.node_tests, 1.0);
    assert_eq!(one_leaf.pack_tests, 1.0);
    // One leaf each: a flat 1×1 box has area 2, the root box (11×1×0) area 22, so a ray meets
    // each leaf with probability 2/22.
    let apart = MeshAccel::build_with(&mesh, &PRESETS[1]).expected_tests();
    assert_eq!(apart.node_tests, 1.0);
    assert!((apart.pack_tests - 4.0 / 22.0).abs() < 1e-12, "{apart:?}");
    // No mesh, no tests.
    let empty = MeshAccel::build(&TriangleMesh::default()).expected_tests();
    assert_eq!((empty.node_tests, empty.pack_tests), (0.0, 0.0));
}

#[test]
fn expected_tests_grow_with_the_tree() {
    let mut rng = TestRng::new(5);
    let small = MeshAccel::build(&triangle_soup(&mut rng, 50, 0.1)).expected_tests();
    let large = MeshAccel::build(&triangle_soup(&mut rng, 20_000, 0.02)).expected_tests();
    // a deeper tree costs more node tests, every level at least the root's one
    assert!(small.node_tests >= 1.0 && large.node_tests > small.node_tests + 1.0);
    assert!(large.pack_tests > 0.0);
}
