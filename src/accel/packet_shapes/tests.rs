//! The packet shape kernels against the single-ray tests, lane by lane and bit for bit.

use super::super::test_util::TestRng;
use super::*;

/// Random packets from one origin (and some from several), with directions that are random,
/// axis-parallel, or aimed at the shape's corners and edges, lengths random or infinite.
fn packets(rng: &mut TestRng, aims: &[Vec3]) -> ([Ray; PACKET], [f32; PACKET]) {
    let shared = rng.point_in(Vec3::splat(-3.0), Vec3::splat(3.0));
    let one_origin = rng.next_f32() < 0.7;
    let rays = std::array::from_fn(|lane| {
        let origin = if one_origin {
            shared
        } else {
            rng.point_in(Vec3::splat(-3.0), Vec3::splat(3.0))
        };
        let direction = match rng.next_u64() % 4 {
            0 => rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0)),
            1 => [Vec3::X, -Vec3::Y, Vec3::Z, Vec3::new(1.0, 1.0, 0.0)][lane % 4],
            _ => aims[rng.next_u64() as usize % aims.len()] - origin,
        };
        Ray::new(origin, direction.normalize_or(Vec3::X))
    });
    let t_max = std::array::from_fn(|_| match rng.next_u64() % 3 {
        0 => f32::INFINITY,
        _ => rng.range(0.0, 8.0),
    });
    (rays, t_max)
}

fn compare(
    mut test: impl FnMut(&mut PacketRays, u32) -> u32,
    rng: &mut TestRng,
    aims: &[Vec3],
) -> u32 {
    let (rays, t_max) = packets(rng, aims);
    let lanes = rng.next_u64() as u32 & 0xff;
    let portable = test(&mut PacketRays::new(&rays, &t_max, lanes, false), lanes);
    let vector = test(&mut PacketRays::new(&rays, &t_max, lanes, true), lanes);
    assert_eq!(portable, vector, "{rays:?} {t_max:?} lanes {lanes:#b}");
    assert_eq!(portable & !lanes, 0);
    portable.count_ones()
}

#[test]
fn sphere_lanes_match_the_single_ray_test() {
    let mut rng = TestRng::new(5);
    let mut hits = 0;
    for _ in 0..4000 {
        let sphere = Sphere {
            center: rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0)),
            radius: rng.range(0.01, 1.5),
        };
        // aims at the silhouette graze the sphere
        let aims: Vec<Vec3> = (0..6)
            .map(|k| {
                sphere.center
                    + [Vec3::X, Vec3::Y, Vec3::Z][k % 3]
                        * sphere.radius
                        * if k < 3 { 1.0 } else { 0.5 }
            })
            .collect();
        hits += compare(|rays, lanes| rays.sphere(&sphere, lanes), &mut rng, &aims);
    }
    assert!(hits > 2000, "{hits}");
}

#[test]
fn quad_and_triangle_lanes_match_the_single_ray_test() {
    let mut rng = TestRng::new(9);
    let (mut quad_hits, mut triangle_hits) = (0, 0);
    for k in 0..4000 {
        let quad = random_quad(&mut rng, k % 3 == 0);
        let Quad {
            corner,
            edge1,
            edge2,
        } = quad;
        // corners, edge midpoints and the diagonal: the edge functions' zero cases
        let aims = [
            corner,
            corner + edge1,
            corner + edge2,
            corner + edge1 + edge2,
            corner + (edge1 + edge2) * 0.5,
            corner + edge1 * 0.5,
        ];
        quad_hits += compare(|rays, lanes| rays.quad(&quad, lanes), &mut rng, &aims);
        let triangle = Triangle {
            vertices: [corner, corner + edge1, corner + edge2],
        };
        triangle_hits += compare(
            |rays, lanes| rays.triangle(&triangle, lanes),
            &mut rng,
            &aims,
        );
    }
    assert!(
        quad_hits > 2000 && triangle_hits > 1000,
        "{quad_hits} {triangle_hits}"
    );
}

/// The closest-hit kernels against the single-ray tests: the same lanes, and each hit's
/// distance, coordinates and part bit for bit, within each lane's own limit.
#[test]
fn closest_hit_lanes_match_the_single_ray_hits() {
    let mut rng = TestRng::new(13);
    let mut found = 0;
    for k in 0..3000 {
        let quad = random_quad(&mut rng, k % 3 == 0);
        let Quad {
            corner,
            edge1,
            edge2,
        } = quad;
        let sphere = Sphere {
            center: corner,
            radius: rng.range(0.01, 1.5),
        };
        let aims = [
            corner,
            corner + edge1,
            corner + edge1 + edge2,
            corner + (edge1 + edge2) * 0.5,
            corner + Vec3::X * sphere.radius,
        ];
        let (rays, t_max) = packets(&mut rng, &aims);
        let lanes = if k % 4 == 0 {
            rng.next_u64() as u32 & 0xff
        } else {
            0xff
        };
        // the packet's own limits are not the ones tested
        let ignored = [0.5; PACKET];
        let mut vector = PacketRays::new(&rays, &ignored, lanes, true);
        let mut hits = [ShapeHit {
            t: -1.0,
            uv: Vec2::ZERO,
            part: 9,
        }; PACKET];
        let quad_lanes = vector.quad_closest(&quad, lanes, &t_max, &mut hits);
        let quad_hits = hits;
        let sphere_lanes = vector.sphere_closest(&sphere, lanes, &t_max, &mut hits);
        for lane in 0..PACKET {
            let in_packet = lanes & (1 << lane) != 0;
            let (ray, limit) = (&rays[lane], t_max[lane]);
            for (shape, kernel_lanes, kernel_hits, single) in [
                ("quad", quad_lanes, &quad_hits, quad.intersect(ray, limit)),
                ("sphere", sphere_lanes, &hits, sphere.intersect(ray, limit)),
            ] {
                let single = single.filter(|_| in_packet);
                let hit = kernel_lanes & (1 << lane) != 0;
                assert_eq!(hit, single.is_some(), "{shape} lane {lane}");
                if let Some(h) = single {
                    assert_eq!(bits(&kernel_hits[lane]), bits(&h), "{shape} lane {lane}");
                    found += 1;
                }
            }
        }
    }
    assert!(found > 3000, "{found}");
}

/// The plane kernels against [`Plane::intersect`] with both kernel sets: the same lanes, any-hit
/// and closest-hit, and each hit bit for bit. The shared random packets are changed lane by lane:
/// made parallel to the plane (a direction whose dot product with the normal is exactly zero, the
/// scalar test's early return) or not a number, started on the plane (`t` zero), or given a
/// limit at the hit distance itself (a miss) or one step past it (a hit).
#[test]
fn plane_lanes_match_the_single_ray_test() {
    let mut rng = TestRng::new(17);
    let (mut found, mut parallel, mut at_limit) = (0, 0, 0);
    for k in 0..4000 {
        let normal = if k % 3 == 0 {
            [Vec3::X, Vec3::Y, -Vec3::Z][k % 9 / 3]
        } else {
            rng.point_in(Vec3::splat(-1.0), Vec3::splat(1.0))
                .normalize_or(Vec3::Y)
        };
        let plane = Plane {
            point: rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0)),
            normal,
        };
        // n·along = n.x·n.y − n.y·n.x + n.z·0, exactly zero
        let along = if normal.x == 0.0 && normal.y == 0.0 {
            Vec3::X
        } else {
            Vec3::new(normal.y, -normal.x, 0.0)
        };
        let aims = [
            plane.point,
            plane.point + along,
            plane.point - normal.cross(along),
        ];
        let (mut rays, mut t_max) = packets(&mut rng, &aims);
        for lane in 0..PACKET {
            match rng.next_u64() % 8 {
                0 => rays[lane].direction = along,
                1 => rays[lane].direction = -along,
                2 => rays[lane].origin = plane.point,
                3 | 4 => {
                    if let Some(h) = plane.intersect(&rays[lane], f32::INFINITY) {
                        t_max[lane] = if rng.next_u64() % 2 == 0 {
                            h.t
                        } else {
                            f32::from_bits(h.t.to_bits() + 1)
                        };
                        at_limit += 1;
                    }
                }
                5 if k % 8 == 0 => rays[lane].direction = Vec3::new(f32::NAN, 0.0, 1.0),
                _ => {}
            }
        }
        let lanes = if k % 4 == 0 {
            rng.next_u64() as u32 & 0xff
        } else {
            0xff
        };
        for use_avx2 in [false, true] {
            let any = PacketRays::new(&rays, &t_max, lanes, use_avx2).plane(&plane, lanes);
            // the closest-hit form takes its limits per call, not the packet's
            let ignored = [0.5; PACKET];
            let mut hits = [ShapeHit {
                t: -1.0,
                uv: Vec2::ZERO,
                part: 9,
            }; PACKET];
            let closest = PacketRays::new(&rays, &ignored, lanes, use_avx2)
                .plane_closest(&plane, lanes, &t_max, &mut hits);
            for lane in 0..PACKET {
                let in_packet = lanes & (1 << lane) != 0;
                let single = plane
                    .intersect(&rays[lane], t_max[lane])
                    .filter(|_| in_packet);
                let what = format!(
                    "avx2 {use_avx2} lane {lane}: {:?} {}",
                    rays[lane], t_max[lane]
                );
                assert_eq!(any & (1 << lane) != 0, single.is_some(), "any hit, {what}");
                assert_eq!(
                    closest & (1 << lane) != 0,
                    single.is_some(),
                    "closest, {what}"
                );
                if let Some(h) = single {
                    assert_eq!(bits(&hits[lane]), bits(&h), "{what}");
                    found += 1;
                }
                parallel += (in_packet && rays[lane].direction.dot(normal) == 0.0) as u32;
            }
        }
    }
    assert!(
        found > 10_000 && parallel > 2000 && at_limit > 4000,
        "{found} {parallel} {at_limit}"
    );
}

#[test]
fn packets_reuse_their_shear_across_shapes() {
    let mut rng = TestRng::new(2);
    let aims = [Vec3::ZERO];
    let (rays, t_max) = packets(&mut rng, &aims);
    let mut vector = PacketRays::new(&rays, &t_max, 0xff, true);
    let mut portable = PacketRays::new(&rays, &t_max, 0xff, false);
    for k in 0..50 {
        let quad = Quad {
            corner: Vec3::new(-1.0, -1.0, k as f32 * 0.1 - 2.5),
            edge1: Vec3::new(2.0, 0.0, 0.0),
            edge2: Vec3::new(0.0, 2.0, 0.3),
        };
        assert_eq!(vector.quad(&quad, 0xff), portable.quad(&quad, 0xff));
    }
}

/// A hit's distance, coordinates and part, as bits.
fn bits(h: &ShapeHit) -> (u32, u32, u32, u32) {
    (h.t.to_bits(), h.uv.x.to_bits(), h.uv.y.to_bits(), h.part)
}

/// A random quad in [-2, 2]³ (`axis_aligned`: spanning x and z, like Cornell's walls).
fn random_quad(rng: &mut TestRng, axis_aligned: bool) -> Quad {
    let corner = rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0));
    let (mut edge1, mut edge2) = (
        rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0)),
        rng.point_in(Vec3::splat(-2.0), Vec3::splat(2.0)),
    );
    if axis_aligned {
        edge1 = Vec3::new(edge1.x, 0.0, 0.0);
        edge2 = Vec3::new(0.0, 0.0, edge2.z);
    }
    Quad {
        corner,
        edge1,
        edge2,
    }
}
