//! Checkpoints: everything a render has computed so far, in one binary file, so that an
//! interrupted render continues exactly where it stopped.
//!
//! A checkpoint stores the [`RenderState`](crate::render::RenderState) (tile layout, samples
//! finished per tile, the film's exact fixed-point sums and the ray counters) together with a
//! [`RenderIdentity`]: hashes of the scene's canonical content and of every setting that affects
//! pixels. Because the film sums are integers and every sample depends only on (seed, pixel,
//! sample index), a resumed render ends with exactly the bytes an uninterrupted render would have
//! produced. A checkpoint that belongs to another scene or other settings, or that is damaged, is
//! refused with a [`CheckpointError`] — never mixed in.
//!
//! The submodules split the work: `encode` writes the layout below and saves it atomically,
//! `decode` reads its fields back, `resume` refuses a checkpoint unless it is intact and fits the
//! render, and `identity` says which render a checkpoint belongs to.
//!
//! # File format (version 4, all integers little-endian)
//!
//! | field | encoding |
//! |---|---|
//! | magic | the 8 bytes `GLINTCKP` |
//! | format version | `u32` ([`FORMAT_VERSION`]) |
//! | glint version | `u16` length + UTF-8 bytes |
//! | scene hash, settings hash | 16 bytes each (128-bit FNV-1a, little-endian; see [`RenderIdentity`]) |
//! | settings | `u16` count, then per setting its name and its value as text, each `u16` length + UTF-8 |
//! | width, height | `u32` each |
//! | crop | `u8` 0, or `u8` 1 + `x0 y0 x1 y1` as `u32` |
//! | sample range | `first`, `end` as `u32` |
//! | ray counters | camera, shadow, reflection, refraction, environment, emitter as `u64` |
//! | tiles | `u32` count, then per tile `x0 y0 width height next_sample` as `u32` |
//! | film | `u32` width, `u32` height, then per pixel (row-major) the sums r, g, b and the weight as zig-zag LEB128 `i128`, and the sample count as LEB128 `u32` |
//! | AOVs | `u16` bit mask of [`crate::aov::AovSet`] (0: none); then per pixel (row-major) its fixed-point AOV sums as zig-zag LEB128 `i128`, its id slots as LEB128 `u32` and, with `cost`, its ray count as LEB128 `u64` (see [`crate::aov::AovFilm`]) |
//! | checksum | CRC-32 (IEEE) of every byte before it, `u32` |
//!
//! Version 4 added the AOV section; a version-3 checkpoint is refused with the version message.
//!
//! Files are written atomically (a temporary file beside the destination, flushed to disk, then
//! renamed), so a crash or a `SIGKILL` leaves either the previous checkpoint or the new one.

mod decode;
mod encode;
mod identity;
mod resume;
#[cfg(test)]
mod tests;

use std::io;
use std::path::{Path, PathBuf};

use crate::image_io::WriteError;

pub use encode::{save, to_bytes};
pub use identity::{Difference, IdentityField, RenderIdentity};
pub use resume::{decode, load, read_identity};

/// The first eight bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"GLINTCKP";

/// The version of the file layout this glint writes and reads.
pub const FORMAT_VERSION: u32 = 4;

/// Extension appended to the output path to name its checkpoint (`OUT.png` → `OUT.png.ckpt`).
pub const CHECKPOINT_EXTENSION: &str = "ckpt";

/// Bytes of the magic plus the format version, read before anything else.
const PREAMBLE_BYTES: u64 = 12;

/// The checkpoint that belongs to an output image: the output path with `.ckpt` appended.
pub fn checkpoint_path_for(output: &Path) -> PathBuf {
    let mut name = output.as_os_str().to_os_string();
    name.push(".");
    name.push(CHECKPOINT_EXTENSION);
    PathBuf::from(name)
}

/// Why a checkpoint could not be written or was refused.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct CheckpointError {
    /// The checkpoint file.
    pub path: PathBuf,
    /// What is wrong.
    pub problem: CheckpointProblem,
}

/// What is wrong with a checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointProblem {
    /// The file could not be opened or read.
    #[error("cannot read the checkpoint: {0}")]
    Read(io::Error),
    /// The file could not be written.
    #[error("cannot write the checkpoint: {0}")]
    Write(#[source] WriteError),
    /// The file does not start with [`MAGIC`].
    #[error("not a glint checkpoint (it does not start with the bytes GLINTCKP)")]
    NotACheckpoint,
    /// The file has another layout version.
    #[error(
        "checkpoint format version {0} cannot be read by this glint (it reads version {FORMAT_VERSION})"
    )]
    UnsupportedVersion(u32),
    /// Truncated, damaged or internally inconsistent.
    #[error("the checkpoint is damaged ({0}); it was not used")]
    Corrupt(String),
    /// A valid checkpoint of another render.
    #[error("the checkpoint belongs to a different render ({0}); it was not used")]
    Mismatch(String),
}

impl CheckpointProblem {
    fn at(self, path: &Path) -> CheckpointError {
        CheckpointError {
            path: path.to_path_buf(),
            problem: self,
        }
    }
}
