//! The secondary rays that leave a camera packet's hits, traced together: the second stage of a
//! wavefront. Each lane's bounces are the lobes [`Integrator::bounces`] traces, in its order (the
//! mirror lobe, then the dielectric's reflected and refracted lobes); step by step, the next ray
//! of every lane that has one joins a packet whose closest hits are found in one traversal
//! ([`crate::scene::Scene::intersect_packet`]), where each lane took a single-ray traversal of its
//! own. The hits' surfaces are then found and their one sample of each light drawn and
//! shadow-tested together, as the camera hits' are ([`Integrator::lit_points`]: eight lanes'
//! shadow rays share one packet); then each lane's subtree is traced whole, before its next lobe.
//! Only a camera hit's own bounces go this way: deeper hits bounce lane by lane inside
//! [`Integrator::shade`], since taking every depth as packets cost more bookkeeping than its
//! fuller traversals saved (BENCHMARKS.md, "Issue 11, ninth session").
//!
//! Each lane draws from its own sample stream in the order [`Integrator::bounces`] does: a
//! glossy lobe draws its set after the subtrees of the lobes before it, so its directions are
//! drawn at its step; a glossy lobe of several rays (`glossy_samples` > 1) is traced lane by lane
//! at its step, as [`Integrator::lobe`] traces it. The packet's hits are the single-ray hits bit
//! for bit, and each lane's radiance is added up in the same order, so it is, bit for bit, its
//! radiance alone.

use super::{Bounce, Dielectric, Integrator, NoObserver, RayCounters, RayKind, ShadePoint};
use crate::accel::{for_each_lane, PACKET};
use crate::color::Color;
use crate::math::{Ray, Vec3};
use crate::optics::{glossy_direction, reflect};
use crate::sampler::SampleStream;

/// Lobes that can leave one point: the mirror's, and a dielectric's two.
const MOST_LOBES: usize = 3;

/// Where a lobe's radiance goes in the point's sum.
#[derive(Clone, Copy)]
enum Share {
    /// `km ·` it.
    Mirror,
    /// `kt ·` it: the dielectric's total internal reflection.
    Total,
    /// The dielectric's reflected radiance, kept for its refracted lobe.
    Reflected,
    /// The dielectric's refracted radiance: `kt · (reflected·r + it·(1 − r))`.
    Refracted { r: f32 },
}

/// One lobe leaving a point.
#[derive(Clone, Copy)]
struct Lobe {
    kind: RayKind,
    ideal: Vec3,
    /// The side of the surface its rays stay on.
    side: Vec3,
    share: Share,
}

/// A lane's bounces: its lobes and its sum so far.
struct LaneBounces {
    bounce: Bounce,
    lobes: [Lobe; MOST_LOBES],
    len: usize,
    km: Color,
    kt: Color,
    /// The point's radiance so far.
    color: Color,
    /// The dielectric's reflected radiance, once traced.
    reflected: Color,
}

impl LaneBounces {
    /// The lobes leaving `point`, hit by the camera ray `ray`, in [`Integrator::bounces`]'s order.
    #[inline(always)]
    fn of(point: &ShadePoint, ray: &Ray, glossy_samples: u32) -> LaneBounces {
        let material = &point.material;
        let (d, n, ng) = (ray.direction, point.n, point.ng);
        let reflected_dir = reflect(d, n);
        let reflection = |share| Lobe {
            kind: RayKind::Reflection,
            ideal: reflected_dir,
            side: ng,
            share,
        };
        let mut lane = LaneBounces {
            bounce: Bounce::leaving(point, ray, 0, true, glossy_samples),
            lobes: [reflection(Share::Mirror); MOST_LOBES],
            len: 0,
            km: material.km,
            kt: material.kt,
            color: point.color,
            reflected: Color::ZERO,
        };
        if material.km != Color::ZERO {
            lane.len = 1;
        }
        if material.kt != Color::ZERO {
            match Dielectric::at(material, d, n, point.entering) {
                Dielectric::TotalInternalReflection => {
                    lane.lobes[lane.len] = reflection(Share::Total);
                    lane.len += 1;
                }
                // a camera hit is before any glossy event: both lobes, weighted
                Dielectric::Split { refracted, r } => {
                    lane.lobes[lane.len] = reflection(Share::Reflected);
                    lane.lobes[lane.len + 1] = Lobe {
                        kind: RayKind::Refraction,
                        ideal: refracted,
                        side: -ng,
                        share: Share::Refracted { r },
                    };
                    lane.len += 2;
                }
            }
        }
        lane
    }

    /// Adds lobe `step`'s average radiance `radiance` to the sum, as [`Integrator::bounces`] does.
    #[inline(always)]
    fn add(&mut self, step: usize, radiance: Color) {
        match self.lobes[step].share {
            Share::Mirror => self.color += self.km * radiance,
            Share::Total => self.color += self.kt * radiance,
            Share::Reflected => self.reflected = radiance,
            Share::Refracted { r } => {
                let transmitted = self.reflected * r + radiance * (1.0 - r);
                self.color += self.kt * transmitted;
            }
        }
    }
}

impl<'a> Integrator<'a, NoObserver> {
    /// Sets `radiance[k]` to [`Integrator::bounces`] of the camera hit `points[k]` (on
    /// `rays[k]`, at depth 0) for every lane that has a point, lane `k` drawing from
    /// `streams[k]`: the same radiance, bit for bit, with the lanes' secondary rays traced as
    /// packets.
    pub(super) fn bounces_packet(
        &self,
        rays: &[Ray; PACKET],
        points: &[Option<ShadePoint>; PACKET],
        streams: &mut [SampleStream],
        counters: &mut RayCounters,
        radiance: &mut [Color; PACKET],
    ) {
        let settings = self.scene.settings();
        let lanes = streams.len().min(PACKET);
        let mut leaving = 0u32;
        for lane in 0..lanes {
            let Some(point) = &points[lane] else { continue };
            let material = &point.material;
            if settings.max_depth > 0 && (material.km != Color::ZERO || material.kt != Color::ZERO)
            {
                leaving |= 1 << lane;
            } else {
                // no ray leaves: Integrator::bounces returns the point's radiance
                radiance[lane] = point.color;
            }
        }
        if leaving == 0 {
            return;
        }
        let mut bouncing: [Option<LaneBounces>; PACKET] = Default::default();
        let mut steps = 0;
        for_each_lane(leaving, |lane| {
            if let Some(point) = &points[lane] {
                let bounces = LaneBounces::of(point, &rays[lane], settings.glossy_samples);
                steps = steps.max(bounces.len);
                bouncing[lane] = Some(bounces);
            }
        });
        for step in 0..steps {
            let mut next = *rays;
            let mut traced = 0u32;
            for (lane, bounces) in bouncing.iter_mut().enumerate() {
                let Some(at) = bounces else { continue };
                if step >= at.len {
                    continue;
                }
                let lobe = at.lobes[step];
                let bounce = &at.bounce;
                let direction = if !bounce.exponent.is_finite() {
                    lobe.ideal
                } else if bounce.count == 1 {
                    // the lobe's one point, drawn where Integrator::lobe draws it
                    let u = streams[lane].next_2d_set(1).point(0);
                    glossy_direction(lobe.ideal, bounce.exponent, lobe.side, u)
                } else {
                    let value = self.lobe(
                        bounce,
                        lobe.ideal,
                        lobe.side,
                        lobe.kind,
                        &mut streams[lane],
                        counters,
                    );
                    at.add(step, value);
                    continue;
                };
                lobe.kind.count(counters);
                next[lane] = bounce.ray(direction);
                traced |= 1 << lane;
            }
            if traced == 0 {
                continue;
            }
            let hits = self.scene.intersect_packet(&next, traced);
            // each hit's surface and its one sample of each light, the lanes' shadow rays in
            // shared packets; then each lane's subtree
            let mut points: [Option<ShadePoint>; PACKET] = Default::default();
            let mut values = [Color::ZERO; PACKET];
            self.lit_points(
                &next,
                &hits,
                traced,
                false,
                true,
                &mut points,
                &mut values,
                streams,
                counters,
            );
            for_each_lane(traced, |lane| {
                let Some(at) = &mut bouncing[lane] else {
                    return;
                };
                let bounce = &at.bounce;
                let value = match &points[lane] {
                    Some(point) => self.bounces(
                        &next[lane],
                        point,
                        1,
                        bounce.may_split,
                        &mut streams[lane],
                        counters,
                    ),
                    None => values[lane],
                };
                // a glossy lobe's mean over its one ray, as Integrator::lobe takes it
                let value = if bounce.exponent.is_finite() {
                    (Color::ZERO + value) / 1.0
                } else {
                    value
                };
                at.add(step, value);
            });
        }
        for (lane, bounces) in bouncing.iter().enumerate() {
            if let Some(at) = bounces {
                radiance[lane] = at.color;
            }
        }
    }
}
