//! Cameras: a pinhole, or a thin lens for depth of field, with a shutter interval for motion blur;
//! or an orthographic projection (parallel rays from a rectangle of `height` scene units).
//!
//! ```toml
//! [camera]
//! type = "perspective"    # default; or "orthographic" with `height` instead of `fov`
//! position = [0, 1.5, 6]
//! look_at = [0, 1, 0]
//! up = [0, 1, 0]          # default
//! fov = 40                # vertical field of view in degrees, in (0, 180)
//! aperture = 0            # lens diameter in scene units; 0 = pinhole
//! focus_distance = 5.5    # distance of the plane in focus; default: |look_at − position|
//! shutter = [0, 1]        # open and close time
//!
//! [camera]                 # an orthographic camera
//! type = "orthographic"
//! position = [0, 1, 10]
//! look_at = [0, 1, 0]
//! height = 4               # scene units covered by the image's height; width = height·aspect
//! ```

use crate::animation::CameraMotion;
use crate::math::{Ray, Vec2, Vec3};
use crate::sampling;

/// A perspective camera with an optional thin lens.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    position: Vec3,
    /// Unit vectors of the camera frame: right, up, and forward (towards `look_at`).
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Half extent of the image plane at distance 1.
    tan_half_fov: f32,
    /// Orthographic cameras: half the height of the viewed rectangle (scene units).
    ortho_half_height: Option<f32>,
    aspect: f32,
    lens_radius: f32,
    focus_distance: f32,
    shutter: [f32; 2],
    /// Keyframed motion within the frame (`None`: the camera stands still).
    motion: Option<std::sync::Arc<CameraMotion>>,
}

/// How points are projected onto the film.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Projection {
    /// Rays from the eye (or the lens) through the image plane, with the description's `fov`.
    #[default]
    Perspective,
    /// Parallel rays along the view direction from a rectangle `height` scene units tall
    /// (`height × aspect` wide) centred on the eye position; the lens and `fov` are unused.
    Orthographic {
        /// Height of the viewed rectangle in scene units.
        height: f32,
    },
}

/// What a camera is built from (validated by the scene loader).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraDescription {
    /// Perspective or orthographic.
    pub projection: Projection,
    /// Eye position.
    pub position: Vec3,
    /// Point looked at.
    pub look_at: Vec3,
    /// Up hint.
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov_degrees: f32,
    /// Lens diameter.
    pub aperture: f32,
    /// Distance in focus (`None`: the distance to `look_at`).
    pub focus_distance: Option<f32>,
    /// Shutter open and close times.
    pub shutter: [f32; 2],
}

impl Default for CameraDescription {
    /// The camera of a scene that names none: at `(0, 0, 5)` looking at the origin, 40° fov.
    fn default() -> Self {
        CameraDescription {
            projection: Projection::Perspective,
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_degrees: 40.0,
            aperture: 0.0,
            focus_distance: None,
            shutter: [0.0, 0.0],
        }
    }
}

impl Camera {
    /// Builds a camera for an image of `width × height` pixels.
    pub fn new(description: &CameraDescription, width: u32, height: u32) -> Self {
        Self::with_aspect(description, width as f32 / height as f32)
    }

    /// The same camera following keyframed `motion` over its shutter (see [`crate::animation`]).
    pub fn with_motion(mut self, motion: Option<std::sync::Arc<CameraMotion>>) -> Self {
        self.motion = motion;
        self
    }

    /// The keyframed motion, if any.
    pub fn motion(&self) -> Option<&CameraMotion> {
        self.motion.as_deref()
    }

    fn with_aspect(description: &CameraDescription, aspect: f32) -> Self {
        let forward = (description.look_at - description.position).normalize();
        let right = forward.cross(description.up).normalize();
        let up = right.cross(forward);
        Camera {
            position: description.position,
            right,
            up,
            forward,
            tan_half_fov: (description.fov_degrees.to_radians() * 0.5).tan(),
            ortho_half_height: match description.projection {
                Projection::Perspective => None,
                Projection::Orthographic { height } => Some(height * 0.5),
            },
            aspect,
            lens_radius: match description.projection {
                Projection::Perspective => description.aperture * 0.5,
                Projection::Orthographic { .. } => 0.0,
            },
            focus_distance: description
                .focus_distance
                .unwrap_or_else(|| (description.look_at - description.position).length()),
            shutter: description.shutter,
            motion: None,
        }
    }

    /// The eye position.
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// Whether the lens sample of [`Camera::generate_ray`] matters (a thin lens, not a pinhole,
    /// or keyed aperture that may open during the shutter).
    pub fn uses_lens(&self) -> bool {
        self.lens_radius > 0.0 || self.motion.as_ref().is_some_and(|m| m.aperture.is_some())
    }

    /// Whether the time sample of [`Camera::generate_ray`] matters (the shutter is open for a
    /// while, not an instant).
    pub fn uses_time(&self) -> bool {
        self.shutter[1] != self.shutter[0]
    }

    /// The ray through normalised film position `film` (`[0,1]²`, `(0,0)` = top-left corner),
    /// through lens position `lens` (`[0,1)²`, ignored for a pinhole) at shutter fraction `time`.
    // always: the render loop has two instantiations (with and without AOVs), and inlining
    // stops short of a function with several callers; the sample loop is measurably slower then
    #[inline(always)]
    pub fn generate_ray(&self, film: Vec2, lens: Vec2, time: f32) -> Ray {
        if let Some(motion) = &self.motion {
            return self.generate_ray_in_motion(motion, film, lens, time);
        }
        self.generate_ray_still(film, lens, time)
    }

    /// [`Camera::generate_ray`] of a camera in keyframed motion: the ray of the camera of the
    /// sample's instant. Out of line, so that the still camera's ray (the common case, and not
    /// recursive) inlines into the render loop.
    #[inline(never)]
    fn generate_ray_in_motion(
        &self,
        motion: &CameraMotion,
        film: Vec2,
        lens: Vec2,
        time: f32,
    ) -> Ray {
        // the camera of this instant: the keys at frame + shutter time
        let shutter_time = self.shutter[0] + (self.shutter[1] - self.shutter[0]) * time;
        let now = motion.description_at(motion.frame + shutter_time);
        Camera::with_aspect(&now, self.aspect).generate_ray_still(film, lens, time)
    }

    /// [`Camera::generate_ray`] of a camera that is not in motion (or of one instant of it).
    #[inline(always)]
    fn generate_ray_still(&self, film: Vec2, lens: Vec2, time: f32) -> Ray {
        if let Some(half) = self.ortho_half_height {
            let x = (2.0 * film.x - 1.0) * half * self.aspect;
            let y = (1.0 - 2.0 * film.y) * half;
            let time = self.shutter[0] + (self.shutter[1] - self.shutter[0]) * time;
            let origin = self.position + self.right * x + self.up * y;
            return Ray::with_time(origin, self.forward, time);
        }
        let x = (2.0 * film.x - 1.0) * self.tan_half_fov * self.aspect;
        let y = (1.0 - 2.0 * film.y) * self.tan_half_fov;
        let direction = (self.forward + self.right * x + self.up * y).normalize();
        let time = self.shutter[0] + (self.shutter[1] - self.shutter[0]) * time;
        if self.lens_radius <= 0.0 {
            return Ray::with_time(self.position, direction, time);
        }
        // a thin lens: all rays through the lens meet at the point in focus on the focal plane
        let focus_point =
            self.position + direction * (self.focus_distance / direction.dot(self.forward));
        let disk = sampling::sample_uniform_disk_concentric(lens) * self.lens_radius;
        let origin = self.position + self.right * disk.x + self.up * disk.y;
        Ray::with_time(origin, (focus_point - origin).normalize(), time)
    }

    /// The rays of [`Camera::generate_ray`] for the first `count` of `N` camera samples, bit for
    /// bit the same (lanes from `count` on are left as rays from the eye along the view
    /// direction). A still pinhole's rays are computed one step at a time over all lanes, so that
    /// the arithmetic vectorises (the same operations in the same order per lane, hence the same
    /// bits: Rust never fuses them); the other cameras take one ray at a time.
    #[inline(always)]
    pub fn generate_rays<const N: usize>(
        &self,
        film: &[Vec2; N],
        lens: &[Vec2; N],
        time: &[f32; N],
        count: usize,
    ) -> [Ray; N] {
        let mut rays = [Ray::new(self.position, self.forward); N];
        let count = count.min(N);
        if self.motion.is_some() || self.ortho_half_height.is_some() || self.lens_radius > 0.0 {
            for k in 0..count {
                rays[k] = self.generate_ray(film[k], lens[k], time[k]);
            }
            return rays;
        }
        let (mut x, mut y, mut z) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
        for k in 0..N {
            let u = (2.0 * film[k].x - 1.0) * self.tan_half_fov * self.aspect;
            let v = (1.0 - 2.0 * film[k].y) * self.tan_half_fov;
            // `(forward + right·u + up·v).normalize()`, spelt out as glam evaluates it
            let dx = self.forward.x + self.right.x * u + self.up.x * v;
            let dy = self.forward.y + self.right.y * u + self.up.y * v;
            let dz = self.forward.z + self.right.z * u + self.up.z * v;
            let recip = 1.0 / (dx * dx + dy * dy + dz * dz).sqrt();
            (x[k], y[k], z[k]) = (dx * recip, dy * recip, dz * recip);
        }
        let open = self.shutter[1] - self.shutter[0];
        for k in 0..count {
            rays[k] = Ray::with_time(
                self.position,
                Vec3::new(x[k], y[k], z[k]),
                self.shutter[0] + open * time[k],
            );
        }
        rays
    }

    /// Where a world point appears on the film (normalised `[0,1]²`), if in front of the camera.
    pub fn project(&self, point: Vec3) -> Option<Vec2> {
        let v = point - self.position;
        let depth = v.dot(self.forward);
        if depth <= 0.0 {
            return None;
        }
        if let Some(half) = self.ortho_half_height {
            let x = v.dot(self.right) / (half * self.aspect);
            let y = v.dot(self.up) / half;
            return Some(Vec2::new((x + 1.0) * 0.5, (1.0 - y) * 0.5));
        }
        let x = v.dot(self.right) / depth / (self.tan_half_fov * self.aspect);
        let y = v.dot(self.up) / depth / self.tan_half_fov;
        Some(Vec2::new((x + 1.0) * 0.5, (1.0 - y) * 0.5))
    }

    /// Radius, in normalised vertical film units, of the circle of confusion of a point at
    /// `depth` along the view axis: `lens_radius · |depth − focus| / depth` on the focal plane,
    /// scaled to the image plane.
    pub fn circle_of_confusion(&self, depth: f32) -> f32 {
        if self.lens_radius <= 0.0 {
            return 0.0;
        }
        let on_focal_plane = self.lens_radius * (depth - self.focus_distance).abs() / depth;
        on_focal_plane / (self.focus_distance * self.tan_half_fov) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description() -> CameraDescription {
        CameraDescription {
            fov_degrees: 90.0,
            shutter: [0.0, 1.0],
            ..CameraDescription::default()
        }
    }

    #[test]
    fn orthographic_rays_are_parallel_and_cover_height_by_aspect() {
        let mut d = description();
        d.projection = Projection::Orthographic { height: 4.0 };
        d.aperture = 1.0; // ignored: no lens on an orthographic camera
        let cam = Camera::new(&d, 300, 100);
        assert!(!cam.uses_lens());
        let corners = [
            (Vec2::new(0.0, 0.0), Vec3::new(-6.0, 2.0, 5.0)),
            (Vec2::new(1.0, 0.0), Vec3::new(6.0, 2.0, 5.0)),
            (Vec2::new(1.0, 1.0), Vec3::new(6.0, -2.0, 5.0)),
            (Vec2::new(0.5, 0.5), Vec3::new(0.0, 0.0, 5.0)),
        ];
        for (film, origin) in corners {
            let r = cam.generate_ray(film, Vec2::new(0.9, 0.1), 0.0);
            assert_eq!(r.direction, -Vec3::Z, "parallel to the view direction");
            assert!(
                (r.origin - origin).length() < 1e-5,
                "{film}: {:?}",
                r.origin
            );
        }
        // projection is the inverse, whatever the depth
        let p = cam.project(Vec3::new(3.0, -1.0, -20.0)).unwrap();
        assert!((p - Vec2::new(0.75, 0.75)).length() < 1e-6);
        assert_eq!(cam.circle_of_confusion(2.0), 0.0);
    }

    #[test]
    fn centre_and_corner_rays_of_a_pinhole() {
        let cam = Camera::new(&description(), 200, 100);
        let centre = cam.generate_ray(Vec2::splat(0.5), Vec2::ZERO, 0.0);
        assert!((centre.direction - -Vec3::Z).length() < 1e-6);
        // fov 90: the top edge is 45° up; aspect 2: the right edge is at x = 2 at depth 1
        let top = cam.generate_ray(Vec2::new(0.5, 0.0), Vec2::ZERO, 0.0);
        assert!((top.direction - Vec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-6);
        let right = cam.generate_ray(Vec2::new(1.0, 0.5), Vec2::ZERO, 0.0);
        assert!((right.direction - Vec3::new(2.0, 0.0, -1.0).normalize()).length() < 1e-6);
        let p = cam.project(Vec3::new(1.0, 0.5, 3.0)).unwrap();
        let back = cam.generate_ray(p, Vec2::ZERO, 0.0);
        assert!(
            (back.direction - (Vec3::new(1.0, 0.5, 3.0) - cam.position()).normalize()).length()
                < 1e-5
        );
    }

    /// Batches of rays equal single rays bit for bit, for every kind of camera, with film
    /// points anywhere (also outside the film, as wide filters give) and any lens and time.
    #[test]
    fn ray_batches_equal_single_rays() {
        // (a camera in keyframed motion takes the single-ray path as a whole)
        let cameras = [
            Camera::new(&description(), 200, 100),
            Camera::new(
                &CameraDescription {
                    aperture: 0.3,
                    ..description()
                },
                64,
                48,
            ),
            Camera::new(
                &CameraDescription {
                    projection: Projection::Orthographic { height: 3.0 },
                    ..description()
                },
                50,
                70,
            ),
            Camera::new(
                &CameraDescription {
                    position: Vec3::new(1.0, 2.0, 3.0),
                    look_at: Vec3::new(-0.3, 0.2, -1.0),
                    fov_degrees: 33.0,
                    shutter: [0.25, 0.75],
                    ..description()
                },
                640,
                360,
            ),
        ];
        let mut state = 0x1234_5678_9abc_def1u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for camera in &cameras {
            for round in 0..500 {
                let film: [Vec2; 8] =
                    std::array::from_fn(|_| Vec2::new(next() * 1.4 - 0.2, next() * 1.4 - 0.2));
                let lens: [Vec2; 8] = std::array::from_fn(|_| Vec2::new(next(), next()));
                let time: [f32; 8] = std::array::from_fn(|_| next());
                let count = 1 + round % 8;
                let rays = camera.generate_rays(&film, &lens, &time, count);
                for k in 0..count {
                    let single = camera.generate_ray(film[k], lens[k], time[k]);
                    for (a, b) in [
                        (rays[k].origin, single.origin),
                        (rays[k].direction, single.direction),
                    ] {
                        assert_eq!(
                            a.to_array().map(f32::to_bits),
                            b.to_array().map(f32::to_bits)
                        );
                    }
                    assert_eq!(rays[k].time.to_bits(), single.time.to_bits());
                }
            }
        }
    }

    #[test]
    fn thin_lens_rays_meet_at_the_focal_plane() {
        let mut d = description();
        d.aperture = 0.5;
        let cam = Camera::new(&d, 100, 100);
        let film = Vec2::new(0.3, 0.6);
        let pinhole = Camera::new(&description(), 100, 100).generate_ray(film, Vec2::ZERO, 0.0);
        let focus = pinhole.at(5.0 / pinhole.direction.dot(-Vec3::Z));
        for lens in [Vec2::new(0.1, 0.9), Vec2::new(0.8, 0.2), Vec2::splat(0.5)] {
            let r = cam.generate_ray(film, lens, 0.5);
            let t = (focus - r.origin).length();
            assert!((r.at(t) - focus).length() < 1e-4);
            assert_eq!(r.time, 0.5);
        }
    }
}
