//! Shadow-ray packets through the scene: up to [`PACKET`] shadow rays of one shading point,
//! traced through the top-level BVH in one traversal ([`crate::accel::packet`]), each answered
//! exactly as [`Scene::occluded`] or [`Scene::occluded_towards_light`] answers it alone.
//!
//! The packet shares the walk through the scene's top level. A leaf's sphere, quad or triangle,
//! or an unbounded plane, that stands still is tested across the lanes at once ([`PacketRays`]:
//! AVX2, or the single-ray test lane by lane); a mesh that stands still, placed as it is or by an
//! instance, takes the packet through its own BVH ([`crate::accel::MeshAccel::occluded_packet`]);
//! anything else (moving objects, groups, boxes, disks) is tested lane by lane with the single-ray
//! object test. Alpha-masked scenes re-check each blocked lane with the single-ray cut-out loop. A
//! packet of one ray takes the single-ray query, which it would only slow down.

use super::graph::{Geometry, ObjectSet};
use super::{ObjectKind, Scene};
use crate::accel::{PacketRays, PACKET};
use crate::geometry::Shape;
use crate::math::{Ray, Vec3};

/// Up to [`PACKET`] shadow rays with their far ends, filled lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct ShadowPacket {
    rays: [Ray; PACKET],
    t_max: [f32; PACKET],
    len: usize,
}

impl Default for ShadowPacket {
    fn default() -> Self {
        // a constant, copied from memory: a ray built on the stack and then copied eight times
        // is read back straddling the stores that built it
        const UNUSED: Ray = Ray {
            origin: Vec3::ZERO,
            direction: Vec3::Z,
            time: 0.0,
        };
        ShadowPacket {
            rays: [UNUSED; PACKET],
            t_max: [0.0; PACKET],
            len: 0,
        }
    }
}

impl ShadowPacket {
    /// An empty packet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a ray blocked by hits in `(0, t_max)`; returns its lane. Panics when the packet is
    /// full.
    #[inline]
    pub fn push(&mut self, ray: Ray, t_max: f32) -> usize {
        assert!(self.len < PACKET, "a shadow packet holds {PACKET} rays");
        let lane = self.len;
        self.rays[lane] = ray;
        self.t_max[lane] = t_max;
        self.len += 1;
        lane
    }

    /// Rays in the packet.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no ray has been added.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Ray `lane` and its far end.
    #[inline]
    pub fn ray(&self, lane: usize) -> (&Ray, f32) {
        assert!(lane < self.len, "lane {lane} of a packet of {}", self.len);
        (&self.rays[lane], self.t_max[lane])
    }

    /// The bit mask of the lanes in use.
    #[inline]
    fn lanes(&self) -> u32 {
        (1u32 << self.len) - 1
    }
}

impl Scene {
    crate::accel::kernels::avx2_twin! {
    /// Which rays of `packet` are blocked (bit `lane`), each exactly as [`Scene::occluded`]
    /// (`light` `None`) or [`Scene::occluded_towards_light`] (`Some(light)`: that light's
    /// emitting surface is no blocker) answers for it alone.
    pub fn occluded_packet(&self, packet: &ShadowPacket, light: Option<usize>) -> u32
        => occluded_packet_avx2, occluded_packet_baseline if self.uses_avx2();
    {
        if packet.len <= 1 {
            if packet.len == 0 {
                return 0;
            }
            let (ray, t_max) = (&packet.rays[0], packet.t_max[0]);
            let blocked = match light {
                None => self.occluded(ray, t_max),
                Some(light) => self.occluded_towards_light(ray, t_max, light),
            };
            return blocked as u32;
        }
        let skip = light.map_or(u32::MAX, |light| self.light_object(light));
        let mut rays = PacketRays::new(
            &packet.rays,
            &packet.t_max,
            packet.lanes(),
            self.top.bvh.uses_avx2(),
        );
        let mut blocked =
            self.top
                .occluded_packet::<ThisCopy>(&self.geometries, &mut rays, packet, packet.lanes(), skip);
        if blocked != 0 && self.alpha_masked {
            let shape = match self.top.objects.get(skip as usize).map(|o| &o.kind) {
                Some(ObjectKind::Shape(shape)) => Some(shape),
                _ => None,
            };
            let mut lanes = blocked;
            while lanes != 0 {
                let lane = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                if !self.occluded_past_cut_outs(&packet.rays[lane], packet.t_max[lane], shape) {
                    blocked &= !(1 << lane);
                }
            }
        }
        blocked
    }
    }
}

impl ObjectSet {
    /// The packet form of [`ObjectSet::occluded`]: the lanes of `lanes` that some object other
    /// than `skip` blocks.
    ///
    /// Shapes that stand still are tested across the lanes at once ([`PacketRays`]); everything
    /// else lane by lane with the single-ray object test. `C` is the compiled copy that calls it
    /// ([`crate::accel::kernels::CodeCopy`]), so that each copy has a leaf test and traversal of
    /// its own to inline.
    #[inline]
    pub(super) fn occluded_packet<C: crate::accel::kernels::CodeCopy>(
        &self,
        scene: &[Geometry],
        soa: &mut PacketRays,
        packet: &ShadowPacket,
        lanes: u32,
        skip: u32,
    ) -> u32 {
        let (rays, t_max) = (&packet.rays, &packet.t_max);
        let mut test = |index: u32, lanes: u32| -> u32 {
            if index == skip {
                return 0;
            }
            let i = index as usize;
            let (object, motion) = (&self.objects[i], self.motion(i));
            if object.velocity == Vec3::ZERO && motion.is_none() {
                match &object.kind {
                    ObjectKind::Shape(Shape::Sphere(s)) => return soa.sphere(s, lanes),
                    ObjectKind::Shape(Shape::Quad(q)) => return soa.quad(q, lanes),
                    ObjectKind::Shape(Shape::Triangle(t)) => return soa.triangle(t, lanes),
                    ObjectKind::Shape(Shape::Plane(p)) => return soa.plane(p, lanes),
                    ObjectKind::Mesh(g) => {
                        if let Geometry::Mesh(mesh, _) = &scene[g.0 as usize] {
                            return mesh.accel.occluded_packet(rays, t_max, lanes);
                        }
                    }
                    ObjectKind::Instance {
                        geometry,
                        transform,
                    } => {
                        if let Geometry::Mesh(mesh, _) = &scene[geometry.0 as usize] {
                            // each lane's ray in object space, as the single-ray test makes it
                            let mut local = *rays;
                            let mut remaining = lanes;
                            while remaining != 0 {
                                let lane = remaining.trailing_zeros() as usize;
                                remaining &= remaining - 1;
                                local[lane] = transform.ray_to_object(&rays[lane]);
                            }
                            return mesh.accel.occluded_packet(&local, t_max, lanes);
                        }
                    }
                    _ => {}
                }
            }
            let mut blocked = 0;
            let mut remaining = lanes;
            while remaining != 0 {
                let lane = remaining.trailing_zeros() as usize;
                remaining &= remaining - 1;
                if object.occluded(scene, &rays[lane], t_max[lane], motion) {
                    blocked |= 1 << lane;
                }
            }
            blocked
        };
        let mut blocked = 0;
        for &index in &self.unbounded {
            blocked |= test(index, lanes & !blocked);
        }
        let open = lanes & !blocked;
        if open == 0 {
            return blocked;
        }
        blocked
            | self.bvh.any_hit_packet(rays, t_max, open, |prim, lanes| {
                test(self.bounded[prim as usize], lanes)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packet_fills_lane_by_lane() {
        let mut packet = ShadowPacket::new();
        assert!(packet.is_empty());
        for lane in 0..PACKET {
            let ray = Ray::new(Vec3::splat(lane as f32), Vec3::X);
            assert_eq!(packet.push(ray, lane as f32 + 1.0), lane);
        }
        assert_eq!(packet.len(), PACKET);
        assert_eq!(packet.lanes(), 0xff);
        let (ray, t_max) = packet.ray(3);
        assert_eq!((ray.origin, t_max), (Vec3::splat(3.0), 4.0));
    }

    #[test]
    #[should_panic(expected = "holds 8 rays")]
    fn a_full_packet_refuses_more() {
        let mut packet = ShadowPacket::new();
        for _ in 0..=PACKET {
            packet.push(Ray::new(Vec3::ZERO, Vec3::X), 1.0);
        }
    }
}
