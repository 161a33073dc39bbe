//! The closest hits of a packet of rays (a pixel's camera rays, or the lanes' next secondary
//! rays): one packet traversal of the top level ([`crate::accel::Bvh::closest_hit_packet`], each
//! lane on its own single-ray path), whose still shapes (and the still unbounded planes before
//! it) are tested eight lanes at a time ([`PacketRays`]) for the lanes that reach them together,
//! and everything else lane by lane with the single-ray object test. Each lane's [`Hit`] is the
//! one [`Scene::intersect`] finds for its ray alone, bit for bit.

use super::graph::{Geometry, ObjectKind, ObjectSet};
use super::hit::{Candidate, Closest, Leaf};
use super::{Hit, Scene, DEFAULT_MATERIAL};
use crate::accel::packet::for_each_lane as each;
use crate::accel::{PacketRays, PACKET};
use crate::color::Color;
use crate::geometry::{Shape, ShapeHit};
use crate::math::{Ray, Vec2};

impl ObjectSet {
    /// Object `index` tested lane by lane with the single-ray object test, each lane within its
    /// `nearest` hit so far, which it lowers.
    #[inline]
    fn intersect_lanes<'a>(
        &'a self,
        scene: &'a [Geometry],
        index: u32,
        rays: &[Ray; PACKET],
        lanes: u32,
        nearest: &mut [f32; PACKET],
        closest: &mut [Closest<'a>; PACKET],
    ) {
        each(lanes, |lane| {
            nearest[lane] =
                self.intersect_object(scene, index, &rays[lane], nearest[lane], &mut closest[lane]);
        });
    }

    /// Still object `index`, when it places a mesh (as it is or under a transform) that prefers
    /// streams ([`crate::accel::MeshAccel::prefers_streams`]), tested for
    /// the lanes of `lanes` as one stream of interleaved mesh traversals
    /// ([`crate::accel::MeshAccel::intersect_lanes`]): each lane's hit is recorded as the
    /// single-ray object test records it. Returns false, testing nothing, for other objects.
    #[inline]
    fn intersect_mesh_lanes<'a>(
        &'a self,
        scene: &'a [Geometry],
        index: u32,
        rays: &[Ray; PACKET],
        lanes: u32,
        nearest: &mut [f32; PACKET],
        closest: &mut [Closest<'a>; PACKET],
    ) -> bool {
        let object = &self.objects[index as usize];
        let (geometry, transform) = match &object.kind {
            ObjectKind::Mesh(g) => (g, None),
            ObjectKind::Instance {
                geometry,
                transform,
            } => (geometry, Some(transform)),
            ObjectKind::Shape(_) => return false,
        };
        let Geometry::Mesh(mesh, own) = &scene[geometry.0 as usize] else {
            return false;
        };
        if !mesh.accel.prefers_streams() {
            return false;
        }
        let mut local = *rays;
        if let Some(t) = transform {
            each(lanes, |lane| local[lane] = t.ray_to_object(&rays[lane]));
        }
        let hits = mesh.accel.intersect_lanes(&local, nearest, lanes);
        mesh.data
            .prefetch_surfaces(hits.iter().filter_map(|h| h.map(|h| h.triangle)));
        let material = object.material.or(*own).unwrap_or(DEFAULT_MATERIAL);
        each(lanes, |lane| {
            if let Some(h) = hits[lane] {
                closest[lane].set_leaf(Candidate {
                    t: h.t,
                    leaf: Leaf::Mesh(mesh, h),
                    local_ray: local[lane],
                    material,
                    emission: Color::ZERO,
                });
                closest[lane].enclosed_by(index, transform.is_some());
                nearest[lane] = h.t;
            }
        });
        true
    }

    /// The packet form of [`ObjectSet::intersect`] with `t_max` infinite and no outer material,
    /// for the lanes of `lanes`: records each lane's closest hit in `closest[lane]`. `C` is the
    /// compiled copy that calls it ([`crate::accel::kernels::CodeCopy`]), so that each copy has a
    /// leaf test and traversal of its own to inline.
    #[inline]
    fn intersect_packet<'a, C: crate::accel::kernels::CodeCopy>(
        &'a self,
        scene: &'a [Geometry],
        rays: &[Ray; PACKET],
        lanes: u32,
        closest: &mut [Closest<'a>; PACKET],
    ) {
        let mut nearest = [f32::INFINITY; PACKET];
        // the shape kernels are given each lane's limit when called, not the packet's
        const UNLIMITED: [f32; PACKET] = [f32::INFINITY; PACKET];
        let mut soa = PacketRays::new(rays, &UNLIMITED, lanes, self.bvh.uses_avx2());
        let mut hits = [ShapeHit {
            t: 0.0,
            uv: Vec2::ZERO,
            part: 0,
        }; PACKET];
        let mut test = |index: u32, lanes: u32, nearest: &mut [f32; PACKET]| {
            let object = &self.objects[index as usize];
            let found = match (&object.kind, self.moving) {
                (ObjectKind::Shape(Shape::Sphere(s)), false) => {
                    soa.sphere_closest(s, lanes, nearest, &mut hits)
                }
                (ObjectKind::Shape(Shape::Quad(q)), false) => {
                    soa.quad_closest(q, lanes, nearest, &mut hits)
                }
                (ObjectKind::Shape(Shape::Plane(p)), false) => {
                    soa.plane_closest(p, lanes, nearest, &mut hits)
                }
                _ => {
                    // several lanes at one still mesh: interleaved, so that their misses overlap
                    let streamed = !self.moving
                        && lanes.count_ones() >= 2
                        && self.intersect_mesh_lanes(scene, index, rays, lanes, nearest, closest);
                    if !streamed {
                        self.intersect_lanes(scene, index, rays, lanes, nearest, closest);
                    }
                    return;
                }
            };
            let ObjectKind::Shape(shape) = &object.kind else {
                return;
            };
            // what the single-ray object test records for a still shape
            each(found, |lane| {
                let hit = hits[lane];
                closest[lane].set_leaf(Candidate {
                    t: hit.t,
                    leaf: Leaf::Shape(shape, hit),
                    local_ray: rays[lane],
                    material: object.material.unwrap_or(DEFAULT_MATERIAL),
                    emission: object.emission,
                });
                closest[lane].enclosed_by(index, false);
                nearest[lane] = hit.t;
            });
        };
        for &index in &self.unbounded {
            test(index, lanes, &mut nearest);
        }
        self.bvh
            .closest_hit_packet(rays, &mut nearest, lanes, |prim, lanes, nearest| {
                test(self.bounded[prim as usize], lanes, nearest)
            });
    }
}

impl Scene {
    /// [`Scene::intersect`] with `t_max` infinite for each lane of `lanes` (bit `i`: `rays[i]`),
    /// traced as one packet: the same hits, bit for bit, at less cost when the rays are coherent.
    /// Lanes not in `lanes` are `None`.
    pub fn intersect_packet(&self, rays: &[Ray; PACKET], lanes: u32) -> [Option<Hit<'_>>; PACKET] {
        let mut hits = [None; PACKET];
        self.intersect_packet_into(rays, lanes, &mut hits);
        hits
    }

    crate::accel::kernels::avx2_twin! {
    /// [`Scene::intersect_packet`] written into `hits`, every lane of it: the renderer's form,
    /// which keeps the eight hits (about a kilobyte) where the caller holds them instead of
    /// copying them out. Runs its AVX2 copy where the scene does ([`mod@crate::accel::kernels`]).
    pub fn intersect_packet_into<'s>(
        &'s self,
        rays: &[Ray; PACKET],
        lanes: u32,
        hits: &mut [Option<Hit<'s>>; PACKET],
    ) => intersect_packet_avx2, intersect_packet_baseline if self.uses_avx2();
    {
        let lanes = lanes & ((1 << PACKET) - 1);
        if self.alpha_masked {
            // cut-outs restart traversals past each masked hit: lane by lane
            for (lane, hit) in hits.iter_mut().enumerate() {
                *hit = (lanes & (1 << lane) != 0)
                    .then(|| self.intersect(&rays[lane], f32::INFINITY))
                    .flatten();
            }
            return;
        }
        const _: () = assert!(PACKET == 8, "one record per lane");
        let mut closest = [
            Closest::new(),
            Closest::new(),
            Closest::new(),
            Closest::new(),
            Closest::new(),
            Closest::new(),
            Closest::new(),
            Closest::new(),
        ];
        self.top
            .intersect_packet::<ThisCopy>(&self.geometries, rays, lanes, &mut closest);
        for (lane, hit) in hits.iter_mut().enumerate() {
            *hit = if lanes & (1 << lane) != 0 {
                closest[lane].to_hit(self, &rays[lane])
            } else {
                None
            };
        }
    }
    }
}

#[cfg(test)]
mod tests {
    use crate::accel::PACKET;
    use crate::math::{Ray, Vec2, Vec3};

    /// Every example scene (quads, spheres, planes, meshes, instances, motion, glTF, alpha
    /// cut-outs): each lane of a camera-ray packet gets the hit its ray alone gets, bit for bit,
    /// from coherent packets (one pixel's rays) and from spread ones (whose lanes part).
    /// [`packet_hits_are_the_single_ray_hits`] with the meshes' packets traced as the mesh size
    /// decides, and forced either way (the examples' meshes are all small).
    #[test]
    fn packet_hits_are_the_single_ray_hits_on_every_example() {
        for forced in [None, Some(false), Some(true)] {
            crate::accel::FORCE_STREAMS.with(|f| f.set(forced));
            packet_hits_are_the_single_ray_hits();
        }
        crate::accel::FORCE_STREAMS.with(|f| f.set(None));
    }

    fn packet_hits_are_the_single_ray_hits() {
        let mut scenes = 0;
        let mut hits = 0;
        for (path, scene) in crate::test_support::example_scenes() {
            scenes += 1;
            let camera = scene.camera();
            let mut seed = 0x2545_f491_4f6c_dd1du64;
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 40) as f32 / (1u64 << 24) as f32
            };
            for k in 0..300 {
                let spread = [0.002, 0.02, 0.5][k % 3];
                let centre = Vec2::new(next(), next());
                let rays: [Ray; PACKET] = std::array::from_fn(|_| {
                    let film = centre + Vec2::new(next() - 0.5, next() - 0.5) * spread;
                    camera.generate_ray(film, Vec2::new(next(), next()), next())
                });
                let lanes = if k % 5 == 0 { 0b1011_0110 } else { 0xff };
                let packet = scene.intersect_packet(&rays, lanes);
                for lane in 0..PACKET {
                    let single = (lanes & (1 << lane) != 0)
                        .then(|| scene.intersect(&rays[lane], f32::INFINITY))
                        .flatten();
                    let describe = |h: Option<crate::scene::Hit>| {
                        h.map(|h| {
                            let s = h.surface();
                            (
                                h.t.to_bits(),
                                h.material,
                                h.emission.to_array().map(f32::to_bits),
                                [s.point, s.geometric_normal, s.shading_normal]
                                    .map(|v: Vec3| v.to_array().map(f32::to_bits)),
                            )
                        })
                    };
                    hits += single.is_some() as u32;
                    assert_eq!(
                        describe(packet[lane]),
                        describe(single),
                        "{} lane {lane}: {:?}",
                        path.display(),
                        rays[lane]
                    );
                }
            }
        }
        assert!(
            scenes >= 10 && hits > 10_000,
            "{scenes} scenes, {hits} hits"
        );
    }
}
