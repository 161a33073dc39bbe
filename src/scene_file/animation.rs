//! `[animation]` and `keyframes`: reading keys from the camera, lights and top-level objects,
//! and turning a scene file into one frame of its animation.
//!
//! ```toml
//! [animation]
//! frames = [0, 48]            # first and last frame, inclusive
//! fps = 24                    # frames per second: keys may give `time` (seconds) for `frame`
//! interpolation = "smooth"    # the default of every `keyframes` list ("linear" if absent)
//!
//! [camera]
//! position = [0, 1, 6]
//! look_at = [0, 1, 0]
//! keyframes = [ { frame = 0, position = [0, 1, 6] }, { frame = 48, position = [3, 1, 5], fov = 30 } ]
//!
//! [[objects]]
//! type = "instance"
//! geometry = "bunny"
//! interpolation = "linear"    # this list's own interpolation
//! keyframes = [ { frame = 0, rotate = { axis = [0, 1, 0], degrees = 0 } },
//!               { frame = 24, rotate = { axis = [0, 1, 0], degrees = 90 }, translate = [1, 0, 0] } ]
//! ```
//!
//! This is a pass over the raw tables before the main reader sees them: it removes `keyframes`
//! and `interpolation`, writes the keyed camera and light values of the frame into their tables
//! (so the reader checks them as usual), and keeps the tracks that rays evaluate within the
//! shutter (the camera's, and each object's transform), attached once the scene is built.

use std::collections::BTreeMap;
use std::ops::Range;

use glam::Quat;
use serde::Deserialize;
use toml::Spanned;

use super::schema::{RawTable, Rotation, ScaleValue, SceneFile, Triple};
use super::{unit_vector, ElementKeys, Loader, Result};
use crate::animation::{
    CameraMotion, Interpolation, ObjectMotion, RotationTrack, Track, TransformTrack,
};
use crate::error::SceneElement;
use crate::math::Vec3;
use crate::scene::SceneBuilder;

/// `[animation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnimationTable {
    frames: Option<[u32; 2]>,
    fps: Option<f32>,
    interpolation: Option<String>,
}

/// One camera key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraKey {
    frame: Option<f32>,
    time: Option<f32>,
    position: Option<Triple>,
    look_at: Option<Triple>,
    up: Option<Triple>,
    fov: Option<f32>,
    focus_distance: Option<f32>,
    aperture: Option<f32>,
}

/// One light key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LightKey {
    frame: Option<f32>,
    time: Option<f32>,
    position: Option<Triple>,
    direction: Option<Triple>,
    color: Option<Triple>,
    intensity: Option<f32>,
    inner_angle: Option<f32>,
    outer_angle: Option<f32>,
}

/// One object key: its transform at that frame.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectKey {
    frame: Option<f32>,
    time: Option<f32>,
    translate: Option<Triple>,
    rotate: Option<Rotation>,
    scale: Option<ScaleValue>,
}

/// Where each `keyframes` element is written, from a second, span-keeping read of the file
/// (the raw tables keep only their own span).
#[derive(Debug, Default, Deserialize)]
struct SpanFile {
    camera: Option<SpanTable>,
    #[serde(default)]
    lights: Vec<SpanTable>,
    #[serde(default)]
    objects: Vec<SpanTable>,
}

#[derive(Debug, Default, Deserialize)]
struct SpanTable {
    #[serde(default)]
    keyframes: Vec<Spanned<toml::Table>>,
}

/// The animation of a scene file at one frame, ready to attach to its builder.
#[derive(Debug, Default)]
pub(super) struct FrameAnimation {
    frame: Option<u32>,
    camera: Option<CameraTracks>,
    /// `(index in [[objects]], keys)`.
    objects: Vec<(usize, TransformTrack)>,
}

#[derive(Debug, Default)]
struct CameraTracks {
    position: Option<Track<Vec3>>,
    look_at: Option<Track<Vec3>>,
    up: Option<Track<Vec3>>,
    fov: Option<Track<f32>>,
    focus_distance: Option<Track<f32>>,
    aperture: Option<Track<f32>>,
}

/// The settings that every list shares.
struct Settings {
    range: Option<([u32; 2], Option<Range<usize>>)>,
    fps: Option<f32>,
    interpolation: Interpolation,
}

type Span = Option<Range<usize>>;

/// Typed keys with their frame, key path and span.
type Keys<K> = Vec<(f32, K, String, Span)>;

impl Loader<'_> {
    /// Reads `[animation]` and every `keyframes` list, writes the keyed values of `frame` (the
    /// first frame when `None` and the file is animated) into the camera's and lights' tables,
    /// and returns the tracks to attach after the build.
    pub(super) fn prepare_animation(
        &self,
        file: &mut SceneFile,
        frame: Option<u32>,
    ) -> Result<FrameAnimation> {
        let table = match file.animation.take() {
            Some(raw) => Some((self.typed::<AnimationTable>("animation", &raw)?, raw.span())),
            None => None,
        };
        let settings = self.animation_settings(table)?;
        let has_keys = std::iter::once(&file.camera)
            .chain(&file.lights)
            .chain(&file.objects)
            .any(|t| t.get_ref().contains_key("keyframes"));
        let frame = match (frame, &settings.range) {
            (Some(f), Some(([a, b], span))) if f < *a || f > *b => {
                return Err(self.invalid(
                    span.clone(),
                    "animation.frames",
                    format!("frame {f} is outside the animation's frames [{a}, {b}]"),
                ))
            }
            (Some(f), _) => Some(f),
            (None, Some(([a, _], _))) => Some(*a),
            (None, None) => has_keys.then_some(0),
        };
        let Some(frame_number) = frame else {
            return Ok(FrameAnimation::default());
        };
        if !has_keys {
            return Ok(FrameAnimation {
                frame,
                ..FrameAnimation::default()
            });
        }
        let spans: SpanFile = toml::from_str(self.source).unwrap_or_default();
        let f = frame_number as f32;
        let shutter = shutter_of(file.camera.get_ref());

        let camera_spans = spans.camera.map(|c| c.keyframes).unwrap_or_default();
        let camera =
            self.camera_keys(&mut file.camera, &camera_spans, &settings, f + shutter[0])?;
        for (i, raw) in file.lights.iter_mut().enumerate() {
            let key_spans = spans.lights.get(i).map_or(&[][..], |t| &t.keyframes[..]);
            // lights do not blur: each frame sees them at the middle of its shutter
            let time = f + 0.5 * (shutter[0] + shutter[1]);
            self.light_keys(&format!("lights[{i}]"), raw, key_spans, &settings, time)?;
        }
        let mut objects = Vec::new();
        for (i, raw) in file.objects.iter_mut().enumerate() {
            let key_spans = spans.objects.get(i).map_or(&[][..], |t| &t.keyframes[..]);
            if let Some(track) =
                self.object_keys(&format!("objects[{i}]"), raw, key_spans, &settings)?
            {
                objects.push((i, track));
            }
        }
        Ok(FrameAnimation {
            frame,
            camera: (shutter[1] > shutter[0]).then_some(camera).flatten(),
            objects,
        })
    }

    fn animation_settings(
        &self,
        table: Option<(AnimationTable, Range<usize>)>,
    ) -> Result<Settings> {
        let Some((t, span)) = table else {
            return Ok(Settings {
                range: None,
                fps: None,
                interpolation: Interpolation::Linear,
            });
        };
        let span = Some(span);
        let range = match t.frames {
            Some([a, b]) if a > b => {
                return Err(self.invalid(
                    span,
                    "animation.frames",
                    format!("must be [first, last] with first <= last, got [{a}, {b}]"),
                ))
            }
            Some(r) => Some((r, span.clone())),
            None => {
                return Err(self.invalid(
                    span,
                    "animation",
                    "missing field `frames` ([first, last], inclusive)",
                ))
            }
        };
        let fps = match t.fps {
            Some(v) => Some(self.positive(span.clone(), "animation.fps", v)?),
            None => None,
        };
        let interpolation =
            self.interpolation_name(span, "animation.interpolation", t.interpolation.as_deref())?;
        Ok(Settings {
            range,
            fps,
            interpolation: interpolation.unwrap_or_default(),
        })
    }

    fn interpolation_name(
        &self,
        span: Span,
        key: &str,
        name: Option<&str>,
    ) -> Result<Option<Interpolation>> {
        match name {
            None => Ok(None),
            Some("linear") => Ok(Some(Interpolation::Linear)),
            Some("smooth") => Ok(Some(Interpolation::Smooth)),
            Some(other) => Err(self.invalid(
                span,
                key,
                format!("unknown interpolation `{other}` (linear, smooth)"),
            )),
        }
    }

    /// Takes `keyframes` and `interpolation` out of `raw` and types each key as `K`, checking
    /// its time (present once, in order, inside the frame range). Returns the interpolation and
    /// `(time, key, key path, span)` for each key.
    fn take_keys<K: serde::de::DeserializeOwned>(
        &self,
        owner: &str,
        raw: &mut RawTable,
        spans: &[Spanned<toml::Table>],
        settings: &Settings,
        time_of: impl Fn(&K) -> (Option<f32>, Option<f32>),
    ) -> Result<Option<(Interpolation, Keys<K>)>> {
        let table_span = Some(raw.span());
        let table = raw.get_mut();
        let interpolation = table.remove("interpolation");
        let Some(list) = table.remove("keyframes") else {
            if interpolation.is_some() {
                return Err(self.invalid(
                    table_span,
                    format!("{owner}.interpolation"),
                    "applies to `keyframes`, and there are none",
                ));
            }
            return Ok(None);
        };
        let interpolation = match interpolation {
            None => settings.interpolation,
            Some(toml::Value::String(name)) => self
                .interpolation_name(
                    table_span.clone(),
                    &format!("{owner}.interpolation"),
                    Some(&name),
                )?
                .unwrap_or_default(),
            Some(other) => {
                return Err(self.invalid(
                    table_span,
                    format!("{owner}.interpolation"),
                    format!("must be \"linear\" or \"smooth\", got {other}"),
                ))
            }
        };
        let toml::Value::Array(list) = list else {
            return Err(self.invalid(
                table_span,
                format!("{owner}.keyframes"),
                "must be a list of keys: [ { frame = 0, ... }, { frame = 24, ... } ]",
            ));
        };
        if list.is_empty() {
            return Err(self.invalid(
                table_span,
                format!("{owner}.keyframes"),
                "is empty: give at least one key",
            ));
        }
        let mut keys: Keys<K> = Vec::with_capacity(list.len());
        for (j, value) in list.into_iter().enumerate() {
            let key = format!("{owner}.keyframes[{j}]");
            let span = spans
                .get(j)
                .map(|s| s.span())
                .or_else(|| table_span.clone());
            let toml::Value::Table(t) = value else {
                return Err(self.invalid(span, key, "each key must be a table { frame = N, ... }"));
            };
            let k: K = self.typed(&key, &Spanned::new(span.clone().unwrap_or(0..0), t))?;
            let time = match time_of(&k) {
                (Some(frame), None) => frame,
                (None, Some(seconds)) => match settings.fps {
                    Some(fps) => seconds * fps,
                    None => {
                        return Err(self.invalid(
                            span,
                            format!("{key}.time"),
                            "is in seconds and needs [animation] fps (or give `frame`)",
                        ))
                    }
                },
                (Some(_), Some(_)) => {
                    return Err(self.invalid(
                        span,
                        format!("{key}.time"),
                        "give either `frame` or `time`, not both",
                    ))
                }
                (None, None) => {
                    return Err(self.invalid(
                        span,
                        key,
                        "missing field `frame` (or `time` in seconds)",
                    ))
                }
            };
            let field = if time_of(&k).0.is_some() {
                "frame"
            } else {
                "time"
            };
            if !time.is_finite() {
                return Err(self.invalid(
                    span,
                    format!("{key}.{field}"),
                    format!("must be a finite number, got {time}"),
                ));
            }
            if let Some(([a, b], _)) = settings.range {
                if time < a as f32 || time > b as f32 {
                    return Err(self.invalid(
                        span,
                        format!("{key}.{field}"),
                        format!("frame {time} is outside animation.frames [{a}, {b}]"),
                    ));
                }
            }
            if let Some((previous, ..)) = keys.last() {
                if time <= *previous {
                    return Err(self.invalid(
                        span,
                        format!("{key}.{field}"),
                        format!(
                            "frame {time} is not after the previous key's frame {previous}: keys \
                             go in increasing frame order"
                        ),
                    ));
                }
            }
            keys.push((time, k, key, span));
        }
        Ok(Some((interpolation, keys)))
    }

    fn camera_keys(
        &self,
        raw: &mut RawTable,
        spans: &[Spanned<toml::Table>],
        settings: &Settings,
        time: f32,
    ) -> Result<Option<CameraTracks>> {
        let Some((interpolation, keys)) =
            self.take_keys::<CameraKey>("camera", raw, spans, settings, |k| (k.frame, k.time))?
        else {
            return Ok(None);
        };
        if raw.get_ref().contains_key("from") {
            return Err(self.invalid(
                Some(raw.span()),
                "camera.keyframes",
                "a camera taken `from` a glTF file cannot be keyframed: give its keys here",
            ));
        }
        let mut tracks = CameraTracks::default();
        let mut position = Vec::new();
        let mut look_at = Vec::new();
        let mut up = Vec::new();
        let (mut fov, mut focus, mut aperture) = (Vec::new(), Vec::new(), Vec::new());
        for (t, k, key, span) in &keys {
            let at = |f: &str| format!("{key}.{f}");
            if let Some(v) = k.position {
                position.push((*t, self.point(span.clone(), &at("position"), v)?));
            }
            if let Some(v) = k.look_at {
                look_at.push((*t, self.point(span.clone(), &at("look_at"), v)?));
            }
            if let Some(v) = k.up {
                up.push((*t, self.direction(span.clone(), &at("up"), v)?));
            }
            if let Some(v) = k.fov {
                if !(v.is_finite() && v > 0.0 && v < 180.0) {
                    return Err(self.invalid(
                        span.clone(),
                        at("fov"),
                        format!("must be in (0, 180) degrees, got {v}"),
                    ));
                }
                fov.push((*t, v));
            }
            if let Some(v) = k.focus_distance {
                focus.push((*t, self.positive(span.clone(), &at("focus_distance"), v)?));
            }
            if let Some(v) = k.aperture {
                aperture.push((*t, self.non_negative(span.clone(), &at("aperture"), v)?));
            }
        }
        let track = |keys| Track::new(interpolation, keys);
        tracks.position = track(position);
        tracks.look_at = track(look_at);
        tracks.up = track(up);
        tracks.fov = Track::new(interpolation, fov);
        tracks.focus_distance = Track::new(interpolation, focus);
        tracks.aperture = Track::new(interpolation, aperture);
        // the frame's camera (at shutter open), checked by the reader like any camera
        let table = raw.get_mut();
        let mut put_vec = |name: &str, t: &Option<Track<Vec3>>| {
            if let Some(t) = t {
                table.insert(name.into(), triple(t.at(time)));
            }
        };
        put_vec("position", &tracks.position);
        put_vec("look_at", &tracks.look_at);
        put_vec("up", &tracks.up);
        let mut put = |name: &str, t: &Option<Track<f32>>, clamp: fn(f32) -> f32| {
            if let Some(t) = t {
                table.insert(name.into(), toml::Value::Float(clamp(t.at(time)) as f64));
            }
        };
        put("fov", &tracks.fov, |v| v.clamp(1e-3, 179.9));
        put("focus_distance", &tracks.focus_distance, |v| v.max(1e-6));
        put("aperture", &tracks.aperture, |v| v.max(0.0));
        // every key's camera must be one: distinct eye and target, up not along the view
        let eval = |t: f32, track: &Option<Track<Vec3>>, name: &str| {
            track.as_ref().map(|k| k.at(t)).or_else(|| {
                raw.get_ref()
                    .get(name)
                    .and_then(|v| Triple::deserialize(v.clone()).ok())
                    .map(Vec3::from_array)
            })
        };
        for (t, _, key, span) in &keys {
            let (p, l) = (
                eval(*t, &tracks.position, "position"),
                eval(*t, &tracks.look_at, "look_at"),
            );
            let u = eval(*t, &tracks.up, "up").unwrap_or(Vec3::Y);
            if let (Some(p), Some(l)) = (p, l) {
                let forward = unit_vector(l - p);
                let ok = forward.is_some_and(|f| f.cross(u.normalize()).length() >= 1e-6);
                if !ok {
                    return Err(self.invalid(
                        span.clone(),
                        key.clone(),
                        "at this key the camera's position and look_at coincide, or up is \
                         parallel to the viewing direction",
                    ));
                }
            }
        }
        Ok(Some(tracks))
    }

    fn light_keys(
        &self,
        owner: &str,
        raw: &mut RawTable,
        spans: &[Spanned<toml::Table>],
        settings: &Settings,
        time: f32,
    ) -> Result<()> {
        let Some((interpolation, keys)) =
            self.take_keys::<LightKey>(owner, raw, spans, settings, |k| (k.frame, k.time))?
        else {
            return Ok(());
        };
        let kind = raw
            .get_ref()
            .get("type")
            .and_then(|v| v.as_str())
            .unwrap_or("");
        if !matches!(kind, "point" | "spot" | "directional") {
            return Err(self.invalid(
                Some(raw.span()),
                format!("{owner}.keyframes"),
                format!("only point, spot and directional lights can be keyframed, not `{kind}`"),
            ));
        }
        let mut vectors: BTreeMap<&str, Vec<(f32, Vec3)>> = BTreeMap::new();
        let mut scalars: BTreeMap<&str, Vec<(f32, f32)>> = BTreeMap::new();
        for (t, k, key, span) in &keys {
            let at = |f: &str| format!("{key}.{f}");
            if let Some(v) = k.position {
                let v = self.point(span.clone(), &at("position"), v)?;
                vectors.entry("position").or_default().push((*t, v));
            }
            if let Some(v) = k.direction {
                let v = self.direction(span.clone(), &at("direction"), v)?;
                vectors.entry("direction").or_default().push((*t, v));
            }
            if let Some(v) = k.color {
                let v = self.color(span.clone(), &at("color"), v)?;
                vectors.entry("color").or_default().push((*t, v));
            }
            if let Some(v) = k.intensity {
                let v = self.non_negative(span.clone(), &at("intensity"), v)?;
                scalars.entry("intensity").or_default().push((*t, v));
            }
            for (name, value) in [
                ("inner_angle", k.inner_angle),
                ("outer_angle", k.outer_angle),
            ] {
                if let Some(v) = value {
                    if kind != "spot" || !(v.is_finite() && (0.0..=180.0).contains(&v)) {
                        return Err(self.invalid(
                            span.clone(),
                            at(name),
                            format!("spot lights only, a half-angle in [0, 180] degrees, got {v}"),
                        ));
                    }
                    scalars.entry(name).or_default().push((*t, v));
                }
            }
        }
        let table = raw.get_mut();
        for (name, keys) in vectors {
            let track = Track::new(interpolation, keys).expect("times checked in order");
            let mut v = track.at(time);
            if name == "color" {
                // a spline may overshoot below zero between keys
                v = v.max(Vec3::ZERO);
            }
            table.insert(name.into(), triple(v));
        }
        for (name, keys) in scalars {
            let track = Track::new(interpolation, keys).expect("times checked in order");
            let v = track
                .at(time)
                .clamp(0.0, if name == "intensity" { f32::MAX } else { 180.0 });
            table.insert(name.into(), toml::Value::Float(v as f64));
        }
        Ok(())
    }

    fn object_keys(
        &self,
        owner: &str,
        raw: &mut RawTable,
        spans: &[Spanned<toml::Table>],
        settings: &Settings,
    ) -> Result<Option<TransformTrack>> {
        let Some((interpolation, keys)) =
            self.take_keys::<ObjectKey>(owner, raw, spans, settings, |k| (k.frame, k.time))?
        else {
            return Ok(None);
        };
        let (mut translate, mut rotate, mut scale) = (Vec::new(), Vec::new(), Vec::new());
        for (t, k, key, span) in &keys {
            if let Some(v) = k.translate {
                translate.push((
                    *t,
                    self.vector(span.clone(), &format!("{key}.translate"), v)?,
                ));
            }
            if let Some(r) = &k.rotate {
                let axis = self.direction(span.clone(), &format!("{key}.rotate.axis"), r.axis)?;
                if !r.degrees.is_finite() {
                    return Err(self.invalid(
                        span.clone(),
                        format!("{key}.rotate.degrees"),
                        "must be finite",
                    ));
                }
                rotate.push((*t, Quat::from_axis_angle(axis, r.degrees.to_radians())));
            }
            if let Some(s) = k.scale {
                let s = match s {
                    ScaleValue::Uniform(f) => Vec3::splat(f),
                    ScaleValue::PerAxis(v) => Vec3::from_array(v),
                };
                // a spline between scales of one sign never reaches zero; mixed signs would
                if !s.is_finite() || s.abs().min_element() < 1e-6 || !s.cmpgt(Vec3::ZERO).all() {
                    return Err(self.invalid(
                        span.clone(),
                        format!("{key}.scale"),
                        "keyed scale factors must be finite and positive (mirror with the \
                         object's own `transform`)",
                    ));
                }
                scale.push((*t, s));
            }
        }
        Ok(Some(TransformTrack {
            translate: Track::new(interpolation, translate),
            rotate: RotationTrack::new(interpolation, rotate),
            scale: Track::new(interpolation, scale),
        }))
    }
}

impl FrameAnimation {
    /// Attaches the frame, the camera's keys and each object's keys to the built-up builder;
    /// `keys` maps builder elements back to their tables (to find each `[[objects]]` entry).
    pub(super) fn attach(self, builder: &mut SceneBuilder, keys: &ElementKeys) {
        builder.frame = self.frame;
        let Some(frame) = self.frame else { return };
        let frame = frame as f32;
        if let (Some(c), Some(base)) = (self.camera, builder.camera.clone()) {
            builder.camera_motion = Some(CameraMotion {
                frame,
                base,
                position: c.position,
                look_at: c.look_at,
                up: c.up,
                fov: c.fov,
                focus_distance: c.focus_distance,
                aperture: c.aperture,
            });
        }
        for (i, track) in self.objects {
            let name = format!("objects[{i}]");
            let index = keys.iter().find_map(|(element, (key, _))| match element {
                SceneElement::Object(index) if *key == name => Some(*index),
                _ => None,
            });
            if let Some(index) = index {
                builder.set_object_motion(index, ObjectMotion { frame, track });
            }
        }
    }
}

fn triple(v: Vec3) -> toml::Value {
    toml::Value::Array(
        v.to_array()
            .iter()
            .map(|&x| toml::Value::Float(x as f64))
            .collect(),
    )
}

/// The camera's shutter as written (the reader checks it later; a malformed one reads as closed).
fn shutter_of(camera: &toml::Table) -> [f32; 2] {
    camera
        .get("shutter")
        .and_then(|v| <[f32; 2]>::deserialize(v.clone()).ok())
        .filter(|s| s[0].is_finite() && s[1].is_finite())
        .unwrap_or([0.0, 0.0])
}
