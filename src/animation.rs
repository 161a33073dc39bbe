//! Keyframe animation: tracks of keyed values, their interpolation, and the motions built from
//! them (an object's transform, the camera) that rays evaluate at their own time.
//!
//! Time is measured in frames. A ray of frame `F` with shutter time `s` (the camera's `shutter`,
//! in frames relative to the frame's start) samples the animation at `F + s`, so motion blur
//! within a frame follows the keyframes exactly. Before the first key a track holds its first
//! value, after the last its last.
//!
//! - `Linear`: vectors and scalars are lerped, rotations slerped (constant angular speed).
//! - `Smooth`: vectors and scalars follow a cubic Hermite spline whose tangents are the central
//!   differences `(p[i+1] − p[i−1]) / (t[i+1] − t[i−1])` (one-sided at the ends) — Catmull–Rom
//!   for evenly spaced keys, which passes through every key; rotations follow Shoemake's squad
//!   (a smooth spline on the unit quaternion sphere through every key).
//!
//! Rotations are unit quaternions made to lie in one hemisphere key by key, so each segment turns
//! the short way (less than 180° per segment). Everything here is evaluated per ray, so it does
//! not allocate: evaluation is a binary search and a few dozen flops.

use std::ops::{Add, Mul, Sub};

use glam::{Affine3A, Quat};

use crate::accel::Aabb;
use crate::camera::CameraDescription;
use crate::instance::Transform;
use crate::math::Vec3;
use crate::scene::identity::ContentHasher;
use crate::scene::Scene;

/// How a track moves between its keys.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight lines (slerp for rotations).
    #[default]
    Linear,
    /// A C¹ spline through the keys: Catmull–Rom tangents for values, squad for rotations.
    Smooth,
}

impl Interpolation {
    /// The scene-file name (`"linear"`, `"smooth"`).
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Smooth => "smooth",
        }
    }
}

/// A value that can be keyed: anything with vector-space arithmetic (scalars, vectors, colours).
pub trait Keyable:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f32, Output = Self>
{
}
impl<T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f32, Output = T>> Keyable for T {}

/// Keyed values at strictly increasing times (frames).
#[derive(Clone, Debug, PartialEq)]
pub struct Track<T> {
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<T>,
}

/// The segment `i` holding time `t` and the fraction `u ∈ [0, 1]` along it; clamped outside.
#[inline]
fn segment(times: &[f32], t: f32) -> (usize, f32) {
    let last = times.len() - 1;
    if last == 0 || t <= times[0] {
        return (0, 0.0);
    }
    if t >= times[last] {
        return (last - 1, 1.0);
    }
    let i = (times.partition_point(|&k| k <= t) - 1).min(last - 1);
    (i, (t - times[i]) / (times[i + 1] - times[i]))
}

impl<T: Keyable> Track<T> {
    /// A track from `(time, value)` keys; `None` unless there is at least one key and the
    /// times are finite and strictly increasing (the scene reader says which key is wrong).
    pub fn new(interpolation: Interpolation, keys: Vec<(f32, T)>) -> Option<Self> {
        let ordered = keys.windows(2).all(|w| w[0].0 < w[1].0);
        if keys.is_empty() || !ordered || keys.iter().any(|k| !k.0.is_finite()) {
            return None;
        }
        let (times, values) = keys.into_iter().unzip();
        Some(Track {
            interpolation,
            times,
            values,
        })
    }

    /// The key times.
    pub fn times(&self) -> &[f32] {
        &self.times
    }

    /// The keyed values.
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// The interpolation.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The tangent (change per frame) at key `i`: central difference, one-sided at the ends.
    #[inline]
    fn tangent(&self, i: usize) -> T {
        let (t, p) = (&self.times, &self.values);
        let (a, b) = (i.saturating_sub(1), (i + 1).min(t.len() - 1));
        (p[b] - p[a]) * (1.0 / (t[b] - t[a]))
    }

    /// The value at time `t` (frames).
    #[inline]
    pub fn at(&self, t: f32) -> T {
        let (i, u) = segment(&self.times, t);
        let p = &self.values;
        if p.len() == 1 {
            return p[0];
        }
        match self.interpolation {
            Interpolation::Linear => p[i] + (p[i + 1] - p[i]) * u,
            Interpolation::Smooth => {
                let dt = self.times[i + 1] - self.times[i];
                hermite(
                    p[i],
                    self.tangent(i) * dt,
                    p[i + 1],
                    self.tangent(i + 1) * dt,
                    u,
                )
            }
        }
    }
}

/// The cubic Hermite curve from `p0` (tangent `m0`) to `p1` (tangent `m1`) at `u ∈ [0, 1]`.
#[inline]
pub fn hermite<T: Keyable>(p0: T, m0: T, p1: T, m1: T, u: f32) -> T {
    let (u2, u3) = (u * u, u * u * u);
    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (3.0 * u2 - 2.0 * u3)
        + m1 * (u3 - u2)
}

/// Spherical linear interpolation between unit quaternions (the short way when `a·b < 0` is
/// avoided by the caller): constant angular speed, unit length throughout.
#[inline]
pub fn slerp(a: Quat, b: Quat, u: f32) -> Quat {
    let d = a.dot(b).clamp(-1.0, 1.0);
    if d > 0.9995 {
        // nearly equal: the sines vanish; a normalised lerp is within rounding
        return (a * (1.0 - u) + b * u).normalize();
    }
    let theta = d.acos();
    let s = theta.sin();
    (a * (((1.0 - u) * theta).sin() / s) + b * ((u * theta).sin() / s)).normalize()
}

/// The logarithm of a unit quaternion: a pure quaternion (axis · half-angle).
fn quat_log(q: Quat) -> Vec3 {
    let v = Vec3::new(q.x, q.y, q.z);
    let len = v.length();
    if len < 1e-12 {
        return Vec3::ZERO;
    }
    v * (len.atan2(q.w) / len)
}

/// The exponential of a pure quaternion `(0, v)`: a unit quaternion.
fn quat_exp(v: Vec3) -> Quat {
    let len = v.length();
    if len < 1e-12 {
        return Quat::IDENTITY;
    }
    let s = len.sin() / len;
    Quat::from_xyzw(v.x * s, v.y * s, v.z * s, len.cos())
}

/// Keyed rotations (unit quaternions, each in the hemisphere of the one before).
#[derive(Clone, Debug, PartialEq)]
pub struct RotationTrack {
    interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<Quat>,
    /// Squad's inner control points, one per key (`Smooth` only).
    controls: Vec<Quat>,
}

impl RotationTrack {
    /// A track from `(time, rotation)` keys; `None` as for [`Track::new`].
    pub fn new(interpolation: Interpolation, keys: Vec<(f32, Quat)>) -> Option<Self> {
        let ordered = keys.windows(2).all(|w| w[0].0 < w[1].0);
        if keys.is_empty() || !ordered || keys.iter().any(|k| !k.0.is_finite()) {
            return None;
        }
        let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
        let mut values: Vec<Quat> = Vec::with_capacity(keys.len());
        for (_, q) in keys {
            let q = q.normalize();
            // q and −q are the same rotation: take the one the previous key reaches the short way
            let aligned = match values.last() {
                Some(prev) if prev.dot(q) < 0.0 => -q,
                _ => q,
            };
            values.push(aligned);
        }
        let n = values.len();
        let controls = (0..n)
            .map(|i| {
                if i == 0 || i + 1 == n {
                    return values[i];
                }
                let inv = values[i].conjugate();
                let next = quat_log(inv * values[i + 1]);
                let prev = quat_log(inv * values[i - 1]);
                (values[i] * quat_exp((next + prev) * -0.25)).normalize()
            })
            .collect();
        Some(RotationTrack {
            interpolation,
            times,
            values,
            controls,
        })
    }

    /// The key times.
    pub fn times(&self) -> &[f32] {
        &self.times
    }

    /// The keyed rotations (hemisphere-aligned).
    pub fn values(&self) -> &[Quat] {
        &self.values
    }

    /// The rotation at time `t` (frames).
    #[inline]
    pub fn at(&self, t: f32) -> Quat {
        let (i, u) = segment(&self.times, t);
        let q = &self.values;
        if q.len() == 1 {
            return q[0];
        }
        match self.interpolation {
            Interpolation::Linear => slerp(q[i], q[i + 1], u),
            Interpolation::Smooth => {
                let s = &self.controls;
                let outer = slerp(q[i], q[i + 1], u);
                let inner = slerp(s[i], s[i + 1], u);
                // squad: the inner slerp between the outer curve and the controls, 0 at the keys
                slerp_any(outer, inner, 2.0 * u * (1.0 - u))
            }
        }
    }
}

/// [`slerp`] without the caller's hemisphere guarantee.
#[inline]
fn slerp_any(a: Quat, b: Quat, u: f32) -> Quat {
    if a.dot(b) < 0.0 {
        slerp(a, -b, u)
    } else {
        slerp(a, b, u)
    }
}

/// An object's keyed transform: `translate · rotate · scale`, applied outside its own
/// (`transform`/`matrix`) placement; a channel without keys is the identity.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransformTrack {
    /// Translation keys.
    pub translate: Option<Track<Vec3>>,
    /// Rotation keys.
    pub rotate: Option<RotationTrack>,
    /// Scale keys (per axis).
    pub scale: Option<Track<Vec3>>,
}

impl TransformTrack {
    /// The affine map at time `t` (frames).
    #[inline]
    pub fn affine_at(&self, t: f32) -> Affine3A {
        let translate = self.translate.as_ref().map_or(Vec3::ZERO, |k| k.at(t));
        let rotate = self.rotate.as_ref().map_or(Quat::IDENTITY, |k| k.at(t));
        let scale = self.scale.as_ref().map_or(Vec3::ONE, |k| k.at(t));
        Affine3A::from_scale_rotation_translation(scale, rotate, translate)
    }

    /// Every key time of every channel, sorted, without repeats.
    pub fn key_times(&self) -> Vec<f32> {
        let mut all: Vec<f32> = [
            self.translate.as_ref().map(|k| k.times()),
            self.rotate.as_ref().map(|k| k.times()),
            self.scale.as_ref().map(|k| k.times()),
        ]
        .into_iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
        all.sort_by(f32::total_cmp);
        all.dedup();
        all
    }
}

/// A top-level object's keyed motion for one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectMotion {
    /// The frame being rendered: a ray at shutter time `s` sees the keys at `frame + s`.
    pub frame: f32,
    /// The keys.
    pub track: TransformTrack,
}

/// Samples of the shutter interval used to bound a moving object's sweep.
const SWEEP_STEPS: u32 = 64;

impl ObjectMotion {
    /// The object's motion transform at shutter time `time`; `None` when it is singular there
    /// (a scale key of 0), which the scene reader refuses at the keys.
    #[inline]
    pub fn transform_at(&self, time: f32) -> Transform {
        Transform::from_affine(self.track.affine_at(self.frame + time)).unwrap_or_default()
    }

    /// A box enclosing `b` (in the object's parent frame before the motion) moved by the motion
    /// and by `velocity · time` over the whole shutter. The shutter is sampled at 65 times; the
    /// union is then padded by the largest distance a corner moves between two samples, which
    /// bounds how far the path between samples can stray from them (a path of length L stays
    /// within L/2 of its ends, and L is the chord for paths this finely sampled).
    pub fn swept_bounds(&self, b: &Aabb, velocity: Vec3, shutter: [f32; 2]) -> Aabb {
        let corners = |time: f32| {
            let m = self.track.affine_at(self.frame + time);
            let shift = velocity * time;
            std::array::from_fn::<Vec3, 8, _>(|i| {
                let c = Vec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                );
                m.transform_point3(c) + shift
            })
        };
        let steps = if shutter[1] > shutter[0] {
            SWEEP_STEPS
        } else {
            0
        };
        let mut bounds = Aabb::EMPTY;
        let mut pad = 0.0f32;
        let mut previous: Option<[Vec3; 8]> = None;
        for k in 0..=steps {
            let time = if steps == 0 {
                shutter[0]
            } else {
                shutter[0] + (shutter[1] - shutter[0]) * (k as f32 / steps as f32)
            };
            let now = corners(time);
            for c in now {
                bounds = bounds.union(&Aabb::new(c, c));
            }
            if let Some(before) = previous {
                for (a, c) in before.iter().zip(now.iter()) {
                    pad = pad.max((*a - *c).length());
                }
            }
            previous = Some(now);
        }
        // one more ulp-scale margin for the rounding of the per-ray transform
        let pad = Vec3::splat(pad + 1e-5 * (bounds.max - bounds.min).abs().max_element());
        Aabb::new(bounds.min - pad, bounds.max + pad)
    }
}

/// The camera's keyed values for one frame; unkeyed values stay those of `base`.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraMotion {
    /// The frame being rendered.
    pub frame: f32,
    /// The camera's unkeyed description (its projection, shutter and unkeyed values).
    pub base: CameraDescription,
    /// Eye position keys.
    pub position: Option<Track<Vec3>>,
    /// Look-at point keys.
    pub look_at: Option<Track<Vec3>>,
    /// Up-hint keys.
    pub up: Option<Track<Vec3>>,
    /// Vertical field-of-view keys (degrees).
    pub fov: Option<Track<f32>>,
    /// Focus distance keys.
    pub focus_distance: Option<Track<f32>>,
    /// Lens diameter keys.
    pub aperture: Option<Track<f32>>,
}

impl CameraMotion {
    /// The camera description at absolute time `t` (frames).
    #[inline]
    pub fn description_at(&self, t: f32) -> CameraDescription {
        let b = &self.base;
        CameraDescription {
            projection: b.projection,
            position: self.position.as_ref().map_or(b.position, |k| k.at(t)),
            look_at: self.look_at.as_ref().map_or(b.look_at, |k| k.at(t)),
            up: self.up.as_ref().map_or(b.up, |k| k.at(t)),
            fov_degrees: self.fov.as_ref().map_or(b.fov_degrees, |k| k.at(t)),
            aperture: self
                .aperture
                .as_ref()
                .map_or(b.aperture, |k| k.at(t))
                .max(0.0),
            focus_distance: self
                .focus_distance
                .as_ref()
                .map(|k| k.at(t))
                .or(b.focus_distance),
            shutter: b.shutter,
        }
    }
}

/// Feeds the animation of `scene` to its content hash: the frame, the camera's keys and each
/// object's keys. Nothing for a still, so that the identities of stills stay as they were.
pub(crate) fn hash_animation(h: &mut ContentHasher, scene: &Scene) {
    let motions: Vec<(usize, &ObjectMotion)> = (0..scene.objects().len())
        .filter_map(|i| scene.object_motion(i).map(|m| (i, m)))
        .collect();
    let camera = scene.camera().motion();
    if scene.frame().is_none() && camera.is_none() && motions.is_empty() {
        return;
    }
    h.str("animation");
    match scene.frame() {
        None => h.u8(0),
        Some(f) => {
            h.u8(1);
            h.u32(f);
        }
    }
    match camera {
        None => h.u8(0),
        Some(c) => {
            h.u8(1);
            h.f32(c.frame);
            crate::scene::identity::camera(h, &c.base);
            hash_track(h, c.position.as_ref(), |h, v| h.vec3(*v));
            hash_track(h, c.look_at.as_ref(), |h, v| h.vec3(*v));
            hash_track(h, c.up.as_ref(), |h, v| h.vec3(*v));
            for t in [&c.fov, &c.focus_distance, &c.aperture] {
                hash_track(h, t.as_ref(), |h, v| h.f32(*v));
            }
        }
    }
    h.len(motions.len());
    for (index, m) in motions {
        h.len(index);
        h.f32(m.frame);
        hash_track(h, m.track.translate.as_ref(), |h, v| h.vec3(*v));
        match &m.track.rotate {
            None => h.u8(0),
            Some(r) => {
                h.u8(1);
                h.u8(r.interpolation as u8);
                h.len(r.times.len());
                for (t, q) in r.times.iter().zip(&r.values) {
                    h.f32(*t);
                    for x in q.to_array() {
                        h.f32(x);
                    }
                }
            }
        }
        hash_track(h, m.track.scale.as_ref(), |h, v| h.vec3(*v));
    }
}

fn hash_track<T>(
    h: &mut ContentHasher,
    track: Option<&Track<T>>,
    value: impl Fn(&mut ContentHasher, &T),
) {
    let Some(track) = track else {
        h.u8(0);
        return;
    };
    h.u8(1);
    h.u8(track.interpolation as u8);
    h.len(track.times.len());
    for (t, v) in track.times.iter().zip(&track.values) {
        h.f32(*t);
        value(h, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The angle of the rotation from `a` to `b` (atan2: exact near 0, where acos is not).
    fn angle_between(a: Quat, b: Quat) -> f32 {
        let d = a.conjugate() * b;
        2.0 * Vec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
    }

    #[test]
    fn linear_midpoint_and_clamping_outside_the_keys() {
        let t = Track::new(
            Interpolation::Linear,
            vec![(0.0, Vec3::ZERO), (10.0, Vec3::new(2.0, 4.0, -6.0))],
        )
        .unwrap();
        assert_eq!(t.at(5.0), Vec3::new(1.0, 2.0, -3.0));
        assert_eq!(t.at(2.5), Vec3::new(0.5, 1.0, -1.5));
        assert_eq!(t.at(-3.0), Vec3::ZERO, "holds the first key before it");
        assert_eq!(t.at(99.0), Vec3::new(2.0, 4.0, -6.0), "and the last after");
        let one = Track::new(Interpolation::Smooth, vec![(3.0, 7.0f32)]).unwrap();
        assert_eq!(one.at(-1.0), 7.0);
        assert_eq!(one.at(100.0), 7.0);
    }

    #[test]
    fn unsorted_or_empty_keys_are_refused() {
        assert!(Track::<f32>::new(Interpolation::Linear, vec![]).is_none());
        assert!(Track::new(Interpolation::Linear, vec![(1.0, 0.0f32), (1.0, 2.0)]).is_none());
        assert!(Track::new(Interpolation::Linear, vec![(2.0, 0.0f32), (1.0, 2.0)]).is_none());
        assert!(RotationTrack::new(Interpolation::Linear, vec![]).is_none());
    }

    #[test]
    fn catmull_rom_passes_through_the_keys_and_reproduces_a_parabola_inside() {
        // keys of x² at 0, 1, 2, 3: central differences are exact for a parabola, so the inner
        // segment is x² itself: 1.5² = 2.25
        let keys: Vec<(f32, f32)> = (0..4).map(|i| (i as f32, (i * i) as f32)).collect();
        let t = Track::new(Interpolation::Smooth, keys.clone()).unwrap();
        for (time, value) in keys {
            assert_eq!(t.at(time), value, "through the key at {time}");
        }
        assert!((t.at(1.5) - 2.25).abs() < 1e-6, "{}", t.at(1.5));
        assert!((t.at(1.25) - 1.5625).abs() < 1e-6);
        // the Catmull–Rom formula on evenly spaced keys: 0.5·(2p1 + (p2−p0)u + …) at u = 0.5
        let (p0, p1, p2, p3) = (0.0f32, 1.0, 4.0, 9.0);
        let u = 0.5f32;
        let cr = 0.5
            * (2.0 * p1
                + (p2 - p0) * u
                + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u * u
                + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u * u * u);
        assert!((t.at(1.5) - cr).abs() < 1e-6);
    }

    #[test]
    fn smooth_tangents_use_the_key_spacing() {
        // a straight line keyed unevenly stays a straight line (Hermite with exact tangents)
        let t = Track::new(
            Interpolation::Smooth,
            vec![(0.0, 0.0f32), (1.0, 2.0), (5.0, 10.0)],
        )
        .unwrap();
        for time in [0.3f32, 0.9, 2.0, 4.5] {
            assert!((t.at(time) - 2.0 * time).abs() < 1e-5, "{time}");
        }
    }

    #[test]
    fn slerp_of_a_right_angle_is_45_degrees_at_the_middle_with_constant_speed() {
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let t = RotationTrack::new(Interpolation::Linear, vec![(0.0, a), (1.0, b)]).unwrap();
        let mid = t.at(0.5);
        assert!((angle_between(mid, a) - 45f32.to_radians()).abs() < 1e-5);
        // the rotated x axis points half-way: (cos 45°, 0, −sin 45°)
        let x = mid * Vec3::X;
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((x - Vec3::new(h, 0.0, -h)).length() < 1e-6, "{x}");
        for k in 0..=10 {
            let u = k as f32 / 10.0;
            let q = t.at(u);
            assert!((q.length() - 1.0).abs() < 1e-6, "unit length at {u}");
            assert!(
                (angle_between(q, a) - u * 90f32.to_radians()).abs() < 1e-5,
                "angle proportional to time at {u}"
            );
        }
    }

    #[test]
    fn rotations_take_the_short_way_between_keys() {
        // 350° about y is −10°: the segment turns 10° back, not 350° forward
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_y(350f32.to_radians());
        let t = RotationTrack::new(Interpolation::Linear, vec![(0.0, a), (2.0, b)]).unwrap();
        let mid = t.at(1.0);
        assert!((angle_between(mid, a) - 5f32.to_radians()).abs() < 1e-5);
    }

    #[test]
    fn squad_passes_through_keys_and_keeps_an_even_spin_even() {
        let keys: Vec<(f32, Quat)> = (0..5)
            .map(|i| (i as f32, Quat::from_rotation_z(i as f32 * 0.6)))
            .collect();
        let smooth = RotationTrack::new(Interpolation::Smooth, keys.clone()).unwrap();
        for (time, q) in &keys {
            assert!(angle_between(smooth.at(*time), *q) < 1e-5);
        }
        // evenly spaced angles about one axis: the controls equal the keys, squad = slerp
        for k in 0..=40 {
            let time = k as f32 / 10.0;
            let q = smooth.at(time);
            assert!((q.length() - 1.0).abs() < 1e-5);
            assert!(
                angle_between(q, Quat::from_rotation_z(time * 0.6)) < 1e-4,
                "{time}"
            );
        }
        // uneven keys: still through every key and unit length
        let uneven: Vec<(f32, Quat)> = vec![
            (0.0, Quat::IDENTITY),
            (1.0, Quat::from_rotation_x(0.8)),
            (2.0, Quat::from_rotation_y(0.5) * Quat::from_rotation_x(0.8)),
            (3.0, Quat::from_rotation_z(1.2)),
        ];
        let s = RotationTrack::new(Interpolation::Smooth, uneven.clone()).unwrap();
        for (time, q) in &uneven {
            assert!(angle_between(s.at(*time), *q) < 1e-5);
        }
        for k in 0..=30 {
            assert!((s.at(k as f32 / 10.0).length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn a_transform_track_composes_translate_rotate_scale() {
        let track = TransformTrack {
            translate: Track::new(Interpolation::Linear, vec![(0.0, Vec3::new(1.0, 0.0, 0.0))]),
            rotate: RotationTrack::new(
                Interpolation::Linear,
                vec![
                    (0.0, Quat::IDENTITY),
                    (2.0, Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
                ],
            ),
            scale: Track::new(Interpolation::Linear, vec![(0.0, Vec3::splat(2.0))]),
        };
        // at t = 2: x axis scaled by 2, turned 90° about z → (0, 2, 0), then moved by (1,0,0)
        let p = track.affine_at(2.0).transform_point3(Vec3::X);
        assert!((p - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6, "{p}");
        // at t = 1: turned 45°
        let p = track.affine_at(1.0).transform_point3(Vec3::X);
        let h = std::f32::consts::SQRT_2;
        assert!((p - Vec3::new(1.0 + h, h, 0.0)).length() < 1e-5, "{p}");
        assert_eq!(track.key_times(), vec![0.0, 2.0]);
    }

    #[test]
    fn swept_bounds_enclose_a_rotating_box_at_every_time() {
        let motion = ObjectMotion {
            frame: 0.0,
            track: TransformTrack {
                rotate: RotationTrack::new(
                    Interpolation::Linear,
                    vec![(0.0, Quat::IDENTITY), (1.0, Quat::from_rotation_y(2.5))],
                ),
                ..TransformTrack::default()
            },
        };
        let b = Aabb::new(Vec3::new(2.0, -0.1, -0.1), Vec3::new(2.2, 0.1, 0.1));
        let swept = motion.swept_bounds(&b, Vec3::new(0.0, 1.0, 0.0), [0.0, 1.0]);
        for k in 0..=1000 {
            let time = k as f32 / 1000.0;
            let m = motion.track.affine_at(time);
            for c in [b.min, b.max, Vec3::new(b.max.x, b.min.y, b.max.z)] {
                let p = m.transform_point3(c) + Vec3::Y * time;
                assert!(
                    p.cmpge(swept.min).all() && p.cmple(swept.max).all(),
                    "{p} at {time}"
                );
            }
        }
        // and not absurdly: the arc of radius ≤ 2.2 fits in a 4.4-wide box (plus the pad)
        assert!(swept.max.x - swept.min.x < 4.6);
    }
}
