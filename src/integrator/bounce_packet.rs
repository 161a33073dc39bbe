//! The secondary rays that leave a camera packet's hits, traced together: the second stage of a
//! wavefront. Each lane walks its own ray tree depth first, in [`Integrator::bounces`]'s order
//! (at each point the mirror lobe, then the dielectric's reflected and refracted lobes, or its
//! Fresnel choice past a glossy event), keeping the points whose lobes are still open on a stack
//! of its own. Step by step, the next ray of every lane that has one joins a packet whose
//! closest hits are found in one traversal ([`crate::scene::Scene::intersect_packet`]); the hits'
//! surfaces are then found and their one sample of each light drawn and shadow-tested together
//! ([`Integrator::lit_points`]: eight lanes' shadow rays share one packet). A hit that bounces
//! again opens its lobes on its lane's stack, so lanes whose trees have the same shape (the
//! samples of one pixel through a glass sphere) stay in one packet at every depth. Points deeper
//! than [`STACK_DEPTH`] trace their subtrees lane by lane, as [`Integrator::bounces`] does.
//!
//! Each lane draws from its own sample stream in the order [`Integrator::shade`] draws: a hit's
//! light samples when it is shaded, then its lobes in order, a glossy lobe's direction (and a
//! Fresnel choice) at its step, after the subtrees of the lobes before it; a glossy lobe of
//! several rays (`glossy_samples` > 1) is traced lane by lane at its step, as
//! [`Integrator::lobe`] traces it. The packet's hits are the single-ray hits bit for bit, and
//! each point's radiance is added up in the same order, so each lane's radiance is, bit for
//! bit, its radiance alone.

use super::{Bounce, Dielectric, Integrator, NoObserver, RayCounters, RayKind, ShadePoint};
use crate::accel::{for_each_lane, PACKET};
use crate::color::Color;
use crate::math::{Ray, Vec3};
use crate::optics::{glossy_direction, reflect};
use crate::sampler::SampleStream;
use crate::scene::RenderSettings;

/// Lobes that can leave one point: the mirror's, and a dielectric's two.
const MOST_LOBES: usize = 3;

/// Points per lane whose lobes are traced in lockstep with the other lanes (depths 0 to
/// `STACK_DEPTH` − 1); a deeper point's subtree is traced by its lane alone.
const STACK_DEPTH: usize = 8;

/// One lobe leaving a point, and where its radiance goes in the point's sum.
#[derive(Clone, Copy)]
enum Lobe {
    /// The mirror reflection: `km ·` it.
    Mirror,
    /// The dielectric's total internal reflection: `kt ·` it.
    Total,
    /// The dielectric's reflected lobe, whose radiance is kept for its refracted lobe.
    Reflected,
    /// The dielectric's refracted lobe: `kt · (reflected·r + it·(1 − r))`.
    Refracted,
    /// Past a glossy event, the dielectric's one lobe: the reflected with probability `r`, else
    /// the refracted, drawn at its step; `kt ·` it.
    Choice,
}

/// A point whose lobes are being traced: its lobes, the next one, and its sum so far.
#[derive(Clone, Copy)]
struct OpenPoint {
    bounce: Bounce,
    /// The mirror direction, and the dielectric's refracted one.
    reflected_dir: Vec3,
    refracted_dir: Vec3,
    /// Schlick's reflectance of the dielectric.
    r: f32,
    lobes: [Lobe; MOST_LOBES],
    len: u8,
    /// The lobe being traced (or next to be).
    step: u8,
    km: Color,
    kt: Color,
    /// The point's radiance so far.
    color: Color,
    /// The dielectric's reflected radiance, once traced.
    reflected: Color,
}

impl OpenPoint {
    /// Writes to `slot` the lobes leaving `point`, hit by `ray` at `depth` (`may_split` as for
    /// [`Integrator::bounces`]), in [`Integrator::bounces`]'s order; false (and `slot` left
    /// alone) when no ray leaves. The record is written into the slot at once: one returned and
    /// then moved was copied whole right after being stored in pieces.
    #[inline(always)]
    fn open(
        slot: &mut Option<OpenPoint>,
        point: &ShadePoint,
        ray: &Ray,
        (depth, may_split): (u32, bool),
        settings: &RenderSettings,
    ) -> bool {
        let material = &point.material;
        if depth >= settings.max_depth || (material.km == Color::ZERO && material.kt == Color::ZERO)
        {
            return false;
        }
        let (d, n) = (ray.direction, point.n);
        let bounce = Bounce::leaving(point, ray, depth, may_split, settings);
        let mut lobes = [Lobe::Mirror; MOST_LOBES];
        let (mut refracted_dir, mut r) = (Vec3::ZERO, 0.0);
        let mut len = 0;
        if material.km != Color::ZERO {
            len = 1;
        }
        if material.kt != Color::ZERO {
            match Dielectric::at(material, d, n, point.entering) {
                Dielectric::TotalInternalReflection => {
                    lobes[len] = Lobe::Total;
                    len += 1;
                }
                Dielectric::Split {
                    refracted,
                    r: reflectance,
                } => {
                    (refracted_dir, r) = (refracted, reflectance);
                    if bounce.chooses_branch {
                        lobes[len] = Lobe::Choice;
                        len += 1;
                    } else {
                        lobes[len] = Lobe::Reflected;
                        lobes[len + 1] = Lobe::Refracted;
                        len += 2;
                    }
                }
            }
        }
        *slot = Some(OpenPoint {
            bounce,
            reflected_dir: reflect(d, n),
            refracted_dir,
            r,
            lobes,
            len: len as u8,
            step: 0,
            km: material.km,
            kt: material.kt,
            color: point.color,
            reflected: Color::ZERO,
        });
        true
    }

    /// Adds the current lobe's average radiance `radiance` to the sum, as [`Integrator::bounces`]
    /// does, and moves to the next lobe.
    #[inline(always)]
    fn add(&mut self, radiance: Color) {
        match self.lobes[self.step as usize] {
            Lobe::Mirror => self.color += self.km * radiance,
            Lobe::Total | Lobe::Choice => self.color += self.kt * radiance,
            Lobe::Reflected => self.reflected = radiance,
            Lobe::Refracted => {
                let r = self.r;
                let transmitted = self.reflected * r + radiance * (1.0 - r);
                self.color += self.kt * transmitted;
            }
        }
        self.step += 1;
    }

    /// The radiance a lobe of this point returns for the radiance `traced` of its one ray: a
    /// glossy lobe's mean over that ray, as [`Integrator::lobe`] takes it.
    #[inline(always)]
    fn lobe_value(&self, traced: Color) -> Color {
        if self.bounce.exponent.is_finite() {
            (Color::ZERO + traced) / 1.0
        } else {
            traced
        }
    }
}

/// One lane's open points, the camera hit's at the bottom.
#[derive(Clone, Copy)]
struct LaneStack {
    /// The open points in `points[..len]`; the rest are unused. (Options, so that a fresh stack
    /// only clears their tags: clearing whole records cost 5% of a Cornell render.)
    points: [Option<OpenPoint>; STACK_DEPTH],
    len: usize,
}

impl LaneStack {
    /// The deepest open point.
    #[inline(always)]
    fn top(&mut self) -> &mut OpenPoint {
        self.points[self.len - 1]
            .as_mut()
            .expect("the points below len are open")
    }

    /// Opens the lobes of `point` (see [`OpenPoint::open`]) above the others; false when no ray
    /// leaves it or the stack is full.
    #[inline(always)]
    fn push(
        &mut self,
        point: &ShadePoint,
        ray: &Ray,
        at: (u32, bool),
        settings: &RenderSettings,
    ) -> bool {
        if self.len == STACK_DEPTH
            || !OpenPoint::open(&mut self.points[self.len], point, ray, at, settings)
        {
            return false;
        }
        self.len += 1;
        true
    }
}

impl<'a> Integrator<'a, NoObserver> {
    crate::accel::kernels::avx2_twin! {
    /// Sets `radiance[k]` to [`Integrator::bounces`] of the camera hit `points[k]` (on
    /// `rays[k]`, at depth 0) for every lane that has a point, lane `k` drawing from
    /// `streams[k]`: the same radiance, bit for bit, with the lanes' secondary rays traced as
    /// packets at every depth up to [`STACK_DEPTH`].
    pub(super) fn bounces_packet(
        &self,
        rays: &[Ray; PACKET],
        points: &[Option<ShadePoint>; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
        radiance: &mut [Color; PACKET],
    ) => bounces_packet_avx2, bounces_packet_baseline if self.avx2;
    {
        let settings = self.scene.settings();
        let lanes = streams.len().min(PACKET);
        let mut stacks: [LaneStack; PACKET] = [LaneStack {
            points: [None; STACK_DEPTH],
            len: 0,
        }; PACKET];
        let mut open_lanes = 0u32;
        for lane in 0..lanes {
            let Some(point) = &points[lane] else { continue };
            if stacks[lane].push(point, &rays[lane], (0, true), settings) {
                open_lanes |= 1 << lane;
            } else {
                // no ray leaves: Integrator::bounces returns the point's radiance
                radiance[lane] = point.color;
            }
        }
        let mut next = *rays;
        let mut hits = [None; PACKET];
        while open_lanes != 0 {
            let mut traced = 0u32;
            for_each_lane(open_lanes, |lane| {
                match self.next_ray(&mut stacks[lane], &mut streams[lane], counters) {
                    NextRay::Trace(ray) => {
                        next[lane] = ray;
                        traced |= 1 << lane;
                    }
                    NextRay::Done(value) => {
                        radiance[lane] = value;
                        open_lanes &= !(1 << lane);
                    }
                }
            });
            if traced == 0 {
                break;
            }
            self.scene.intersect_packet_into(&next, traced, &mut hits);
            let mut hit_points: [Option<ShadePoint>; PACKET] = Default::default();
            let mut values = [Color::ZERO; PACKET];
            self.lit_points(
                &next,
                &hits,
                traced,
                false,
                true,
                &mut hit_points,
                &mut values,
                streams,
                counters,
            );
            for_each_lane(traced, |lane| {
                let stack = &mut stacks[lane];
                let leaving = &stack.top().bounce;
                let (depth, may_split) = (leaving.depth + 1, leaving.may_split);
                let Some(point) = &hit_points[lane] else {
                    let parent = stack.top();
                    let value = parent.lobe_value(values[lane]);
                    parent.add(value);
                    return;
                };
                if stack.push(point, &next[lane], (depth, may_split), settings) {
                    return;
                }
                let value = self.bounces(
                    &next[lane],
                    point,
                    depth,
                    may_split,
                    &mut streams[lane],
                    counters,
                );
                let parent = stack.top();
                let value = parent.lobe_value(value);
                parent.add(value);
            });
        }
    }
    }

    /// Walks lane `stack` to its next ray: closes the points whose lobes are all traced (adding
    /// each one's radiance to the point below it), traces a glossy lobe of several rays alone,
    /// and draws the next lobe's direction (and Fresnel choice) from `stream`. `Done` carries the
    /// camera hit's radiance once its last lobe is closed.
    #[inline(always)]
    fn next_ray(
        &self,
        stack: &mut LaneStack,
        stream: &mut SampleStream,
        counters: &mut RayCounters,
    ) -> NextRay {
        loop {
            let top = stack.top();
            if top.step == top.len {
                let value = top.color;
                stack.len -= 1;
                if stack.len == 0 {
                    return NextRay::Done(value);
                }
                let parent = stack.top();
                let value = parent.lobe_value(value);
                parent.add(value);
                continue;
            }
            let bounce = &top.bounce;
            let reflection = (RayKind::Reflection, top.reflected_dir, bounce.ng);
            let refraction = (RayKind::Refraction, top.refracted_dir, -bounce.ng);
            let (kind, ideal, side) = match top.lobes[top.step as usize] {
                Lobe::Mirror | Lobe::Total | Lobe::Reflected => reflection,
                Lobe::Refracted => refraction,
                Lobe::Choice => {
                    if stream.next_1d() < top.r {
                        reflection
                    } else {
                        refraction
                    }
                }
            };
            let direction = if !bounce.exponent.is_finite() {
                ideal
            } else if bounce.count == 1 {
                // the lobe's one point, drawn where Integrator::lobe draws it
                let u = stream.next_2d_set(1).point(0);
                glossy_direction(ideal, bounce.exponent, side, u)
            } else {
                let bounce = *bounce;
                let value = self.lobe(&bounce, ideal, side, kind, stream, counters);
                stack.top().add(value);
                continue;
            };
            kind.count(counters);
            return NextRay::Trace(bounce.ray(direction));
        }
    }
}

/// What a lane does next.
enum NextRay {
    /// Trace this ray.
    Trace(Ray),
    /// Its camera hit's radiance is complete.
    Done(Color),
}
