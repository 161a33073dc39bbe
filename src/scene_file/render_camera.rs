//! The `[render]` and `[camera]` tables: render settings, a checked camera, and a camera taken
//! from a glTF file (`[camera] from`).

use std::collections::BTreeMap;

use super::schema::{CameraTable, ObjectTable, RenderTable, Triple};
use super::values::unit_vector;
use super::{gltf, Loader, Result};
use crate::camera::{CameraDescription, Projection};
use crate::error::SceneError;
use crate::scene::{RenderSettings, SceneBuilder};

impl Loader<'_> {
    pub(super) fn settings(
        &self,
        render: Option<&toml::Spanned<RenderTable>>,
    ) -> Result<RenderSettings> {
        let mut s = RenderSettings::default();
        let Some(table) = render else {
            return Ok(s);
        };
        let span = Some(table.span());
        let r = table.get_ref();
        // ranges and limits are the builder's checks (mapped back to these keys)
        s.width = r.width.unwrap_or(s.width);
        s.height = r.height.unwrap_or(s.height);
        s.spp = r.spp.unwrap_or(s.spp);
        s.glossy_samples = r.glossy_samples.unwrap_or(s.glossy_samples);
        s.max_depth = r.max_depth.unwrap_or(s.max_depth);
        if let Some(c) = r.background {
            s.background = self.color(span.clone(), "render.background", c)?;
        }
        if let Some(c) = r.ambient {
            s.ambient = self.color(span.clone(), "render.ambient", c)?;
        }
        s.filter = r.filter.unwrap_or_default();
        s.filter_radius = r.filter_radius;
        s.sampler = r.sampler.unwrap_or_default();
        s.seed = r.seed.unwrap_or(0);
        s.fresnel = r.fresnel.unwrap_or_default();
        Ok(s)
    }

    pub(super) fn camera(&self, camera: &toml::Spanned<CameraTable>) -> Result<CameraDescription> {
        let span = Some(camera.span());
        let c = camera.get_ref();
        if c.from.is_some() {
            // resolved once the geometry is known (see `camera_from`)
            return Ok(CameraDescription::default());
        }
        let required = |v: Option<Triple>, name: &str| {
            v.ok_or_else(|| {
                self.invalid(
                    span.clone(),
                    "camera",
                    format!("missing field `{name}` (or take a glTF file's camera with `from`)"),
                )
            })
        };
        let position = self.point(
            span.clone(),
            "camera.position",
            required(c.position, "position")?,
        )?;
        let look_at = self.point(
            span.clone(),
            "camera.look_at",
            required(c.look_at, "look_at")?,
        )?;
        if position == look_at {
            return Err(self.invalid(span, "camera.look_at", "must differ from camera.position"));
        }
        let up = self.direction(span.clone(), "camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
        let offset = look_at - position;
        let Some(forward) = unit_vector(offset) else {
            return Err(self.invalid(
                span,
                "camera.look_at",
                "is too far from camera.position: their difference overflows 32-bit floats",
            ));
        };
        if offset.length_squared() < f32::MIN_POSITIVE {
            // the camera normalises this offset itself, so its squared length must not underflow
            return Err(self.invalid(
                span,
                "camera.look_at",
                "is too close to camera.position (keep them at least 1e-18 apart)",
            ));
        }
        if forward.cross(up).length() < 1e-6 {
            return Err(self.invalid(
                span,
                "camera.up",
                "must not be parallel to the viewing direction",
            ));
        }
        let fov = c.fov.unwrap_or(40.0);
        if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
            return Err(self.invalid(
                span,
                "camera.fov",
                format!("must be in (0, 180) degrees, got {fov}"),
            ));
        }
        let aperture =
            self.non_negative(span.clone(), "camera.aperture", c.aperture.unwrap_or(0.0))?;
        let focus_distance = match c.focus_distance {
            Some(f) if !(f.is_finite() && f > 0.0) => {
                return Err(self.invalid(
                    span,
                    "camera.focus_distance",
                    format!("must be a positive distance, got {f}"),
                ))
            }
            other => other,
        };
        let shutter = c.shutter.unwrap_or([0.0, 0.0]);
        if !(shutter[0].is_finite() && shutter[1].is_finite() && shutter[0] <= shutter[1]) {
            return Err(self.invalid(
                span,
                "camera.shutter",
                format!("must be [open, close] with open <= close, got {shutter:?}"),
            ));
        }
        let projection = match c.kind.as_deref() {
            None | Some("perspective") => Projection::Perspective,
            Some("orthographic") => {
                let height = c.height.ok_or_else(|| {
                    self.invalid(
                        span.clone(),
                        "camera.height",
                        "an orthographic camera needs `height` (scene units)",
                    )
                })?;
                Projection::Orthographic {
                    height: self.positive(span.clone(), "camera.height", height)?,
                }
            }
            Some(other) => {
                return Err(self.invalid(
                    span,
                    "camera.type",
                    format!("unknown camera type `{other}` (perspective, orthographic)"),
                ))
            }
        };
        if c.height.is_some() && projection == Projection::Perspective {
            return Err(self.invalid(
                span,
                "camera.height",
                "only an orthographic camera has a height (set type = \"orthographic\")",
            ));
        }
        Ok(CameraDescription {
            projection,
            position,
            look_at,
            up,
            fov_degrees: fov,
            aperture,
            focus_distance,
            shutter,
        })
    }

    /// `[camera] from = "NAME"`: the first camera of the glTF file of `[geometry.NAME]`, in the
    /// file's own coordinates (a geometry may be placed many times; its instances' transforms
    /// do not move the camera).
    pub(super) fn camera_from(
        &self,
        camera: &toml::Spanned<CameraTable>,
        name: &str,
        geometry: &BTreeMap<String, toml::Spanned<ObjectTable>>,
    ) -> Result<CameraDescription> {
        let span = Some(camera.span());
        let c = camera.get_ref();
        if c.position.is_some() || c.look_at.is_some() || c.fov.is_some() || c.kind.is_some() {
            return Err(self.invalid(
                span,
                "camera.from",
                "takes the whole camera from the file: give no position, look_at, fov or type",
            ));
        }
        let Some(ObjectTable::Gltf { file, scene, .. }) = geometry.get(name).map(|g| g.get_ref())
        else {
            return Err(self.invalid(
                span,
                "camera.from",
                format!("`{name}` is not a `[geometry.NAME]` of type \"gltf\""),
            ));
        };
        let base = self
            .path
            .parent()
            .map(|p| p.to_path_buf())
            .unwrap_or_default();
        let path = base.join(file);
        // a scratch builder: only the cameras are kept (the file is read a second time)
        let imported = gltf::import(&path, *scene, &mut SceneBuilder::default()).map_err(|e| {
            SceneError::Gltf {
                path: self.path.clone(),
                key: "camera.from".into(),
                source: Box::new(e),
            }
        })?;
        let Some(first) = imported.cameras.into_iter().next() else {
            return Err(self.invalid(
                span,
                "camera.from",
                format!("{} has no camera", path.display()),
            ));
        };
        let mut description = first.description;
        description.aperture =
            self.non_negative(span.clone(), "camera.aperture", c.aperture.unwrap_or(0.0))?;
        description.shutter = c.shutter.unwrap_or([0.0, 0.0]);
        Ok(description)
    }
}
