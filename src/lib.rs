//! glint — a CPU ray tracer for Whitted and distribution ray tracing.
//!
//! The modules follow the path of a ray: [`camera`] makes it from [`sampler`] values, the
//! [`integrator`] shades what it hits in the [`scene`] (found through [`accel`] among the
//! [`geometry`]), using [`material`]s, [`optics`] and [`light`]s; the [`film`] accumulates the
//! results and [`image_io`] writes them. [`scene_file`] turns a TOML description into a scene;
//! [`render()`] drives it all over every core.
//!
//! An embedder needs only the items re-exported here: [`load_scene`] / [`parse_scene`] (or a
//! [`SceneBuilder`]), [`render()`] with [`RenderOptions`], [`write_image`], and the error types
//! [`SceneError`], [`MeshError`], [`ImageError`] and [`CheckpointError`]. Build with
//! `default-features = false` to leave out the command line's dependencies (the `cli` feature).
#![warn(missing_docs)]

pub mod accel;
pub mod animation;
pub mod aov;
pub mod aov_image;
pub mod aov_trace;
pub mod bench;
pub mod camera;
pub mod checkpoint;
pub mod color;
pub mod emitters;
pub(crate) mod encoding;

pub mod environment;
pub mod error;
pub mod explain;
pub mod farm;
pub mod film;
pub mod filter;
pub mod geometry;
pub mod image_io;
pub mod instance;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod mesh_io;
pub mod optics;
pub mod render;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod scene_file;
pub mod shading;
#[cfg(test)]
mod test_support;
pub mod texture;

pub use checkpoint::{CheckpointError, CheckpointProblem};
pub use error::SceneError;
pub use image_io::{write_image, ImageError, ImageFormat, WriteError};
pub use mesh_io::{load_mesh, MeshError};
pub use render::{render, Outcome, RenderError, RenderOptions, RenderOutput};
pub use scene::{RenderSettings, Scene, SceneBuilder};
pub use scene_file::{load_scene, parse_scene};

/// The README's examples, compiled and run as doctests so that they cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
