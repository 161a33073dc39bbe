//! The camera rays of one packet shaded together: the first stage of a wavefront. Each lane's
//! surface is found and its material shaded as alone; then, light by light, the light samples of
//! several lanes share one run of the lane kernels ([`LightLanes`]) and one shadow packet
//! ([`crate::scene::Scene::occluded_packet`]): a light with `samples` ≤ [`PACKET`]/2 serves
//! [`PACKET`]/`samples` lanes at a time (two camera hits' four shadow rays fill one packet, and the
//! one ray of eight point-lit hits shares a packet instead of eight single-ray traversals). Lights
//! with more samples already fill a packet at one point, and go lane by lane. The secondary rays
//! then leave as packets too ([`Integrator::bounces_packet`]).
//!
//! Every lane draws from its own sample stream in the order [`Integrator::shade`] draws (each
//! light's set, each emitter group's, the environment's, then the bounces); its samples, horizon
//! tests and far ends come from the same kernels, lane for lane; each shadow ray is answered as
//! alone; and its sums are added in the same order. So each lane's radiance is, bit for bit, what
//! [`Integrator::camera_radiance_from`] gives for it.

use super::direct::{SampleShading, ShadowOrigin};
use super::{Integrator, NoObserver, RayCounters, ShadePoint};
use crate::accel::{for_each_lane, PACKET};
use crate::color::Color;
use crate::light::{LaneFrames, LanePoints, LightLanes};
use crate::math::{offset_ray_origin, Ray, Vec2, Vec3};
use crate::sampler::{SampleStream, CHUNK};
use crate::scene::{Hit, Scene, ShadowPacket};

/// The lit surface points of a packet's lanes.
struct LitLanes<'p> {
    /// The lanes whose points take direct light, lowest first.
    members: [u8; PACKET],
    /// How many lanes `members` holds.
    len: usize,
    rays: &'p [Ray; PACKET],
    points: &'p [Option<ShadePoint>; PACKET],
    /// Per lit lane, where its shadow rays start.
    origins: [Vec3; PACKET],
    /// Whether the lane kernels run in AVX2.
    avx2: bool,
}

/// The samples of a few lanes for one light: each lane's `count` samples in consecutive entries.
struct Block {
    /// The entries' sample points, by axis.
    u: [[f32; PACKET]; 2],
    /// The entries' shading points and normals.
    frames: LaneFrames,
    /// Where the entries' shadow rays start.
    origin: LanePoints,
    /// Entries in use.
    len: usize,
}

/// Whether a light with `count` samples per camera hit shares its runs of the lane kernels and
/// its shadow packets among several lanes: with more than [`PACKET`]/2 samples one point fills
/// them alone.
#[inline]
fn grouped(count: u32) -> bool {
    (1..=PACKET as u32 / 2).contains(&count)
}

/// What shading a packet's camera hits together shares, for one scene.
#[derive(Clone, Copy, Debug)]
pub(super) struct Together {
    /// Some light or emitter group has 1 to [`PACKET`]/2 samples: several lanes share its runs
    /// of the lane kernels and its shadow packets.
    lights: bool,
    /// Some material may reflect or transmit and `max_depth` > 0: the lanes' secondary rays go
    /// out as packets ([`Integrator::bounces_packet`]).
    bounces: bool,
}

impl Together {
    /// What `scene`'s packets share.
    pub(super) fn for_scene(scene: &Scene) -> Together {
        let lights = scene.lights().iter().any(|l| grouped(l.sample_count()))
            || scene.emitters().groups().iter().any(|g| grouped(g.samples));
        // a texture map may make any coefficient nonzero
        let bounces = scene.settings().max_depth > 0
            && scene
                .materials()
                .iter()
                .any(|m| m.km != Color::ZERO || m.kt != Color::ZERO || m.maps.is_some());
        Together { lights, bounces }
    }
}

impl<'a> Integrator<'a, NoObserver> {
    /// Whether [`Integrator::camera_radiance_packet`] shares any work among lanes: some light's
    /// samples (some light or emitter group has 1 to [`PACKET`]/2 samples), or the secondary
    /// rays (some material may reflect or transmit); if not, it would only add its bookkeeping
    /// to [`Integrator::camera_radiance_from`] lane by lane.
    pub fn shares_packet_work(&self) -> bool {
        self.packets.lights || self.packets.bounces
    }

    crate::accel::kernels::avx2_twin! {
    /// [`Integrator::camera_radiance_from`] for the camera rays `rays[..streams.len()]` with
    /// their closest hits `hits`, lane `k` drawing from `streams[k]`: the same radiance, bit for
    /// bit, with the light samples of several lanes drawn and shadow-tested together, and their
    /// secondary rays traced as packets.
    pub fn camera_radiance_packet(
        &self,
        rays: &[Ray; PACKET],
        hits: &[Option<Hit<'_>>; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
    ) -> [Color; PACKET]
        => camera_radiance_packet_avx2, camera_radiance_packet_baseline if self.avx2;
    {
        let lanes = streams.len().min(PACKET);
        counters.camera += lanes as u64;
        let mut radiance = [Color::ZERO; PACKET];
        let mut points: [Option<ShadePoint>; PACKET] = Default::default();
        self.lit_points(
            rays,
            hits,
            (1u32 << lanes) - 1,
            true,
            self.packets.lights,
            &mut points,
            &mut radiance,
            streams,
            counters,
        );
        if self.packets.bounces {
            self.bounces_packet(rays, &points, streams, counters, &mut radiance);
        } else {
            for lane in 0..lanes {
                if let Some(point) = &points[lane] {
                    radiance[lane] =
                        self.bounces(&rays[lane], point, 0, true, &mut streams[lane], counters);
                }
            }
        }
        radiance
    }
    }

    crate::accel::kernels::avx2_twin! {
    /// The first part of [`Integrator::shade`] and its direct light, for the hits `hits` of the
    /// lanes in `lanes` on `rays`: lane `k`'s whole radiance goes to `radiance[k]` when its ray
    /// escapes or meets an area light, else its point, direct light added, to `points[k]` (left
    /// `None` otherwise). `all_samples` is [`Integrator::direct_light`]'s (camera hits); with
    /// `grouped` the lanes' light samples are drawn and shadow-tested together
    /// ([`Integrator::direct_light_lanes`]), else lane by lane.
    pub(super) fn lit_points(
        &self,
        rays: &[Ray; PACKET],
        hits: &[Option<Hit<'_>>; PACKET],
        lanes: u32,
        all_samples: bool,
        grouped: bool,
        points: &mut [Option<ShadePoint>; PACKET],
        radiance: &mut [Color; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
    ) => lit_points_avx2, lit_points_baseline if self.avx2;
    {
        let mut lit = 0u32;
        for_each_lane(lanes, |lane| {
            match self.surface_point(&rays[lane], &hits[lane], &mut points[lane]) {
                Some(color) => radiance[lane] = color,
                None => {
                    if points[lane]
                        .as_ref()
                        .is_some_and(ShadePoint::needs_direct_light)
                    {
                        lit |= 1 << lane;
                    }
                }
            }
        });
        if lit != 0 && grouped {
            let direct = self.direct_light_lanes(rays, points, lit, all_samples, streams, counters);
            for_each_lane(lit, |k| {
                if let Some(point) = &mut points[k] {
                    point.color += direct[k];
                }
            });
        } else {
            for_each_lane(lit, |k| {
                if let Some(point) = &mut points[k] {
                    point.color +=
                        self.direct_light(point, &rays[k], all_samples, &mut streams[k], counters);
                }
            });
        }
    }
    }

    crate::accel::kernels::avx2_twin! {
    /// [`Integrator::direct_light`] of the points of the lanes in `lit`, hit by `rays`: every
    /// light's samples when `all_samples` (camera hits), else one (deeper hits).
    pub(super) fn direct_light_lanes(
        &self,
        rays: &[Ray; PACKET],
        points: &[Option<ShadePoint>; PACKET],
        lit: u32,
        all_samples: bool,
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
    ) -> [Color; PACKET]
        => direct_light_lanes_avx2, direct_light_lanes_baseline if self.avx2;
    {
        let scene = self.scene;
        let mut lanes = LitLanes {
            members: [0; PACKET],
            len: 0,
            rays,
            points,
            origins: [Vec3::ZERO; PACKET],
            avx2: crate::accel::kernels::avx2_enabled(),
        };
        for_each_lane(lit, |k| {
            if let Some(at) = &points[k] {
                lanes.members[lanes.len] = k as u8;
                lanes.len += 1;
                // offset_ray_origin depends on the direction only through the sign of its dot
                // product with ng, positive for ng itself as for every lit sample
                lanes.origins[k] = offset_ray_origin(at.point, at.ng, at.error, at.ng);
            }
        });
        let avx2 = lanes.avx2;
        let mut total = [Color::ZERO; PACKET];
        for (light_index, light) in scene.lights().iter().enumerate() {
            let count = if all_samples { light.sample_count() } else { 1 };
            if !grouped(count) {
                self.each_alone(
                    &lanes,
                    &mut total,
                    streams,
                    counters,
                    |origin, shading, s, c| {
                        self.light_share(light_index, light, count, origin, shading, s, c)
                    },
                );
                continue;
            }
            // a block holds up to PACKET samples whatever `count` is: the rect kernel serves
            // eight lanes' single samples as it serves two lanes' four
            let rect = light.rect_sampler();
            self.grouped_samples(
                &lanes,
                count,
                Some(light_index),
                |block| match &rect {
                    Some(rect) => {
                        LightLanes::rect_at(rect, &block.frames, &block.u, block.len, avx2)
                    }
                    None => LightLanes::from_samples_at(
                        block.len,
                        |entry| light.sample(block.point(entry), block.sample_point(entry)),
                        &block.frames,
                    ),
                },
                &mut total,
                streams,
                counters,
            );
        }
        for group in scene.emitters().groups() {
            if group.samples == 0 {
                continue;
            }
            let count = if all_samples { group.samples } else { 1 };
            if !grouped(count) {
                self.each_alone(
                    &lanes,
                    &mut total,
                    streams,
                    counters,
                    |origin, shading, s, c| self.emitter_share(group, count, origin, shading, s, c),
                );
                continue;
            }
            let ke = &scene.material(group.material).ke;
            // the ray stops short of the sampled point, so the emitter does not shadow itself
            self.grouped_samples(
                &lanes,
                count,
                None,
                |block| {
                    LightLanes::from_samples_at(
                        block.len,
                        |entry| group.sample(block.point(entry), block.sample_point(entry), ke),
                        &block.frames,
                    )
                },
                &mut total,
                streams,
                counters,
            );
        }
        if let Some(environment) = scene.environment() {
            for &k in &lanes.members[..lanes.len] {
                let k = k as usize;
                if let Some(point) = &points[k] {
                    total[k] += self.environment_light(
                        environment,
                        point,
                        &rays[k],
                        all_samples,
                        &mut streams[k],
                        counters,
                    );
                }
            }
        }
        total
    }
    }

    /// Adds `share(origin, shading, stream, counters)` of every lit lane to its total: one light
    /// at each point alone, as [`Integrator::direct_light`] takes it.
    #[inline]
    fn each_alone(
        &self,
        lanes: &LitLanes,
        total: &mut [Color; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
        share: impl Fn(&mut ShadowOrigin, &SampleShading, &mut SampleStream, &mut RayCounters) -> Color,
    ) {
        for &k in &lanes.members[..lanes.len] {
            let k = k as usize;
            let Some(at) = &lanes.points[k] else { continue };
            let ray = &lanes.rays[k];
            let mut origin = ShadowOrigin::at(at, ray.time);
            let shading = SampleShading::at(at, ray.direction);
            total[k] += share(&mut origin, &shading, &mut streams[k], counters);
        }
    }

    crate::accel::kernels::avx2_twin! {
    /// Adds to each lit lane's total the mean of its `count` (at most [`PACKET`]/2) samples of
    /// one light (`light`: its index) or emitter group (`None`), as [`Integrator::light_share`]
    /// makes it alone: [`PACKET`]/`count` lanes at a time, their samples drawn by one run of
    /// `lanes_of` and their shadow rays traced as one packet.
    fn grouped_samples(
        &self,
        lanes: &LitLanes,
        count: u32,
        light: Option<usize>,
        lanes_of: impl Fn(&Block) -> LightLanes,
        total: &mut [Color; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
    ) => grouped_samples_avx2, grouped_samples_baseline if self.avx2;
    {
        let per = count as usize;
        for group in lanes.members[..lanes.len].chunks(PACKET / per) {
            let mut block = Block {
                u: [[0.0; PACKET]; 2],
                frames: LaneFrames::default(),
                origin: [[0.0; PACKET]; 3],
                len: group.len() * per,
            };
            // each entry's ray time, looked up here rather than by dividing the entry by `per`
            let mut time = [0.0f32; PACKET];
            for (m, &k) in group.iter().enumerate() {
                let k = k as usize;
                let Some(at) = &lanes.points[k] else { continue };
                let origin = lanes.origins[k];
                let mut set = [Vec2::ZERO; CHUNK];
                streams[k].next_2d_set(count).first_points(&mut set);
                let first = m * per;
                for (j, u) in set[..per].iter().enumerate() {
                    block.u[0][first + j] = u.x;
                    block.u[1][first + j] = u.y;
                }
                let time_of = lanes.rays[k].time;
                if per == 1 {
                    // a single entry: stored field by field, with nothing to repeat
                    block.frames.set(first, at.point, at.n, at.ng);
                    time[first] = time_of;
                    for axis in 0..3 {
                        block.origin[axis][first] = origin[axis];
                    }
                    continue;
                }
                // the lane's point, normals, origin and time repeated over its entries: one
                // store per plane for a run of fixed length, where entry by entry took `per`
                let values = [
                    at.point.x, at.point.y, at.point.z, at.n.x, at.n.y, at.n.z, at.ng.x, at.ng.y,
                    at.ng.z, origin.x, origin.y, origin.z, time_of,
                ];
                let frames = &mut block.frames;
                let [px, py, pz] = &mut frames.point;
                let [nx, ny, nz] = &mut frames.n;
                let [gx, gy, gz] = &mut frames.ng;
                let [ox, oy, oz] = &mut block.origin;
                let planes = [px, py, pz, nx, ny, nz, gx, gy, gz, ox, oy, oz, &mut time];
                debug_assert!(grouped(count), "a grouped light has 1 to PACKET/2 samples");
                match per {
                    2 => fill_runs::<2>(planes, first, &values),
                    3 => fill_runs::<3>(planes, first, &values),
                    _ => fill_runs::<4>(planes, first, &values),
                }
            }
            let mut samples = lanes_of(&block);
            let mut blocked = 0;
            if samples.lit != 0 {
                samples.limits_at(&block.frames.point, &block.origin, lanes.avx2);
                let mut packet = ShadowPacket::new();
                let mut slot_of = [0u8; PACKET];
                for_each_lane(samples.lit, |entry| {
                    let from = Vec3::new(
                        block.origin[0][entry],
                        block.origin[1][entry],
                        block.origin[2][entry],
                    );
                    let ray = Ray::with_time(from, samples.sample(entry).wi, time[entry]);
                    slot_of[entry] = packet.push(ray, samples.limit[entry]) as u8;
                });
                counters.shadow += packet.len() as u64;
                if light.is_none() {
                    counters.emitter += packet.len() as u64;
                }
                let blocked_slots = self.scene.occluded_packet(&packet, light);
                for_each_lane(samples.lit, |entry| {
                    blocked |= ((blocked_slots >> slot_of[entry]) & 1) << entry;
                });
            }
            // each lane's samples in order, as sample_set adds them
            for (m, &k) in group.iter().enumerate() {
                let k = k as usize;
                let Some(at) = &lanes.points[k] else { continue };
                let shading = SampleShading::at(at, lanes.rays[k].direction);
                let mut sum = Color::ZERO;
                for entry in m * per..(m + 1) * per {
                    if samples.valid & (1 << entry) == 0 {
                        continue;
                    }
                    sum += if (samples.lit & !blocked) & (1 << entry) != 0 {
                        shading
                            .lit_value(&samples.sample(entry), samples.cosine[entry])
                            .1
                    } else {
                        Color::ZERO
                    };
                }
                total[k] += sum / count as f32;
            }
        }
    }
    }
}

/// Sets entries `first..first + N` of each of `planes` to its value in `values`.
#[inline(always)]
fn fill_runs<const N: usize>(planes: [&mut [f32; PACKET]; 13], first: usize, values: &[f32; 13]) {
    for (plane, &value) in planes.into_iter().zip(values) {
        plane[first..first + N].copy_from_slice(&[value; N]);
    }
}

impl Block {
    /// The shading point of entry `entry`.
    #[inline(always)]
    fn point(&self, entry: usize) -> Vec3 {
        let p = &self.frames.point;
        Vec3::new(p[0][entry], p[1][entry], p[2][entry])
    }

    /// The sample point of entry `entry`.
    #[inline(always)]
    fn sample_point(&self, entry: usize) -> crate::math::Vec2 {
        crate::math::Vec2::new(self.u[0][entry], self.u[1][entry])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_util::TestRng;
    use crate::math::Vec2;
    use crate::sampler::Sampler;
    use crate::scene_file::parse_scene;
    use crate::Scene;
    use std::path::{Path, PathBuf};

    /// Every example scene, and Cornell variants: 2 and 3 shadow rays per hit (odd groups, a
    /// partial last group); several glossy rays per camera hit (a lobe traced lane by lane);
    /// glossy glass that is also a mirror (three lobes, drawn between subtrees, and Fresnel
    /// choices past the first glossy event); one Fresnel branch everywhere (`fresnel = "choose"`);
    /// `max_depth` 0, 1 and 12 (deeper than the lanes'
    /// stacks of open points); and 16 shadow rays (light samples lane by lane, bounces in packets). Each lane's
    /// radiance from the packet is, bit for bit, its radiance alone, it leaves its stream at the
    /// same dimension, and the packet counts the same rays; for full and partial packets,
    /// coherent and spread.
    #[test]
    fn packet_radiance_is_each_lane_alone_on_every_example() {
        let mut scenes = crate::test_support::example_scenes();
        let cornell = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/cornell.toml");
        let text = std::fs::read_to_string(&cornell).unwrap();
        assert!(
            text.contains("\nsamples = 4 "),
            "the Cornell light's sample line"
        );
        let mut variants: Vec<(String, String)> = [2, 3, 16]
            .iter()
            .map(|count| {
                let variant = text.replace("\nsamples = 4 ", &format!("\nsamples = {count} "));
                (format!("cornell, {count} samples"), variant)
            })
            .collect();
        for (name, from, to) in [
            (
                "3 glossy rays",
                "glossy_samples = 1 ",
                "glossy_samples = 3 ",
            ),
            ("max_depth 0", "max_depth = 8 ", "max_depth = 0 "),
            ("max_depth 1", "max_depth = 8 ", "max_depth = 1 "),
            // deeper than the lanes' stacks: the glass's inner reflections go on lane by lane
            ("max_depth 12", "max_depth = 8 ", "max_depth = 12 "),
            (
                "glossy mirror glass",
                "ior = 1.5\n",
                "ior = 1.5\nkm = [0.2, 0.3, 0.4]\ngloss = 0.3\n",
            ),
            // one Fresnel branch at every dielectric event, drawn by each lane
            (
                "fresnel choose",
                "[render]\n",
                "[render]\nfresnel = \"choose\"\n",
            ),
        ] {
            assert!(text.contains(from), "Cornell's line {from:?}");
            variants.push((format!("cornell, {name}"), text.replace(from, to)));
        }
        for (name, variant) in variants {
            let scene: Scene = parse_scene(&variant, &cornell).unwrap();
            scenes.push((PathBuf::from(name), scene));
        }
        let (mut grouped_scenes, mut bouncing_scenes, mut lanes_checked) = (0, 0, 0);
        let mut rng = TestRng::new(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.next_f32();
        for (path, scene) in &scenes {
            let integrator = Integrator::new(scene);
            grouped_scenes += integrator.packets.lights as u32;
            bouncing_scenes += integrator.packets.bounces as u32;
            let settings = scene.settings();
            let sampler = Sampler::new(settings.sampler, settings.seed, settings.spp);
            let camera = scene.camera();
            for k in 0..48 {
                let (px, py) = ((next() * 64.0) as u32, (next() * 64.0) as u32);
                let batch = sampler.pixel_batch(px, py, 8 * k as u32, PACKET as u32);
                let spread = [0.002, 0.05][k % 2];
                let centre = Vec2::new(next(), next());
                let rays: [Ray; PACKET] = std::array::from_fn(|_| {
                    let film = centre + Vec2::new(next() - 0.5, next() - 0.5) * spread;
                    camera.generate_ray(film, Vec2::new(next(), next()), next())
                });
                let lanes = [PACKET, PACKET, 5, 1][k % 4];
                let hits = scene.intersect_packet(&rays, (1 << lanes) - 1);
                let mut together: [SampleStream; PACKET] = std::array::from_fn(|l| batch.stream(l));
                let mut alone = together;
                let (mut counted_together, mut counted_alone) = Default::default();
                let radiance = integrator.camera_radiance_packet(
                    &rays,
                    &hits,
                    &mut together[..lanes],
                    &mut counted_together,
                );
                for lane in 0..lanes {
                    let expected = integrator.camera_radiance_from(
                        &rays[lane],
                        hits[lane],
                        &mut alone[lane],
                        &mut counted_alone,
                    );
                    assert_eq!(
                        radiance[lane].to_array().map(f32::to_bits),
                        expected.to_array().map(f32::to_bits),
                        "{} packet {k} lane {lane}",
                        path.display()
                    );
                    assert_eq!(together[lane].dimension(), alone[lane].dimension());
                    lanes_checked += 1;
                }
                assert_eq!(counted_together, counted_alone, "{}", path.display());
            }
        }
        assert!(
            scenes.len() >= 20 && grouped_scenes >= 4 && bouncing_scenes >= 10 && lanes_checked > 4000,
            "{} scenes, {grouped_scenes} grouped, {bouncing_scenes} bouncing, {lanes_checked} lanes",
            scenes.len()
        );
    }
}
