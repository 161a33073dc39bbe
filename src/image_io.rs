//! Image output: 8-bit sRGB PNG and linear 32-bit float EXR, written atomically.
//!
//! Every file is first written to a temporary file beside its destination and then renamed over
//! it, so a crash or an error never leaves a half-written image (or checkpoint) behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::color::{linear_to_srgb8, Color};

/// Output formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit sRGB, clamped to [0, 1].
    Png,
    /// Linear 32-bit float RGB.
    Exr,
}

impl ImageFormat {
    /// The format for a path's extension (case-insensitive), if supported.
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(ImageFormat::Png),
            "exr" => Some(ImageFormat::Exr),
            _ => None,
        }
    }
}

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The extension names no supported format.
    #[error("{0}: unsupported output format (use .png or .exr)")]
    UnsupportedFormat(PathBuf),
    /// Encoding or file-system failure.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// The destination.
        path: PathBuf,
        /// What failed.
        #[source]
        source: WriteError,
    },
}

/// What failed while writing a file (an image, a checkpoint or any other output written through
/// [`write_atomically`]). A caller matches on it to tell a full disk or a missing folder
/// ([`WriteError::Io`] with its [`std::io::ErrorKind`]) from an encoder failure.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The file system refused: missing folder, no permission, disk full, …
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Png(#[source] image::ImageError),
    /// The EXR encoder failed.
    #[error("EXR encoding failed: {0}")]
    Exr(#[source] exr::error::Error),
    /// A value could not be serialised (e.g. statistics as JSON).
    #[error("serialisation failed: {0}")]
    Serialize(#[source] Box<dyn std::error::Error + Send + Sync>),
}

impl From<image::ImageError> for WriteError {
    fn from(error: image::ImageError) -> Self {
        match error {
            image::ImageError::IoError(e) => WriteError::Io(e),
            other => WriteError::Png(other),
        }
    }
}

impl From<exr::error::Error> for WriteError {
    fn from(error: exr::error::Error) -> Self {
        match error {
            exr::error::Error::Io(e) => WriteError::Io(e),
            other => WriteError::Exr(other),
        }
    }
}

/// A temporary path in the same folder as `path` (so the final rename stays on one file system).
pub fn temporary_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Checks, without leaving anything behind, that a file can be created at `path`: its folder
/// exists and is writable. Callers run it for every output before a long computation, so that a
/// typo in a folder name fails at once rather than after the work is done.
pub fn check_writable(path: &Path) -> Result<(), WriteError> {
    if path.is_dir() {
        return Err(WriteError::Io(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "it is a folder",
        )));
    }
    let temporary = temporary_path_for(path);
    std::fs::File::create(&temporary)?;
    let _ = std::fs::remove_file(&temporary);
    Ok(())
}

/// Writes a file at `path` atomically: `write` fills a temporary file beside it, which is then
/// renamed over `path`. On failure the temporary is removed and `path` is untouched.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), WriteError>,
) -> Result<(), WriteError> {
    let temporary = temporary_path_for(path);
    let fail = |error: WriteError| {
        let _ = std::fs::remove_file(&temporary);
        error
    };
    write(&temporary).map_err(fail)?;
    std::fs::rename(&temporary, path).map_err(|e| fail(e.into()))?;
    // Make the rename itself durable (a power loss could otherwise undo it on some file
    // systems). Best effort: not every platform or file system can sync a folder.
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if let Ok(folder) = std::fs::File::open(folder) {
        let _ = folder.sync_all();
    }
    Ok(())
}

/// Writes a row-major linear RGB image to `path` in the format its extension names.
pub fn write_image(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[Color],
) -> Result<(), ImageError> {
    assert_eq!(
        pixels.len(),
        width as usize * height as usize,
        "pixel count must match the size"
    );
    let format = ImageFormat::from_path(path)
        .ok_or_else(|| ImageError::UnsupportedFormat(path.to_path_buf()))?;
    write_atomically(path, |temporary| match format {
        ImageFormat::Png => {
            let bytes = encode_png(width, height, pixels)?;
            let mut file = std::fs::File::create(temporary)?;
            file.write_all(&bytes)?;
            Ok(file.sync_all()?)
        }
        ImageFormat::Exr => {
            use exr::prelude::*;
            let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
                let c = pixels[y * width as usize + x];
                (c.x, c.y, c.z)
            });
            Image::from_encoded_channels((width as usize, height as usize), EXR_ENCODING, channels)
                .write()
                .to_file(temporary)?;
            // on disk before the rename, like the PNG
            Ok(std::fs::File::open(temporary).and_then(|file| file.sync_all())?)
        }
    })
    .map_err(|source| ImageError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// How glint's EXR files are encoded: run-length tiles of 64×64 (the exr crate's fast lossless
/// default) in increasing line order. The default's unspecified order lets the parallel
/// compressor write tiles as they finish, so the same pixels gave different bytes from run to
/// run; increasing order makes the file a function of the pixels alone.
pub(crate) const EXR_ENCODING: exr::prelude::Encoding = exr::prelude::Encoding {
    line_order: exr::prelude::LineOrder::Increasing,
    ..exr::prelude::Encoding::FAST_LOSSLESS
};

/// The PNG bytes of an image (8-bit sRGB).
pub fn encode_png(width: u32, height: u32, pixels: &[Color]) -> Result<Vec<u8>, WriteError> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = pixels
        .iter()
        .flat_map(|c| {
            [
                linear_to_srgb8(c.x),
                linear_to_srgb8(c.y),
                linear_to_srgb8(c.z),
            ]
        })
        .collect();
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes).write_image(
        &rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(bytes)
}

/// Reads an EXR written by [`write_image`] back as linear RGB (used by tests and tools).
pub fn read_exr(path: &Path) -> Result<(u32, u32, Vec<Color>), String> {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                vec![Color::ZERO; resolution.width() * resolution.height()],
            )
        },
        |(width, pixels), position, (r, g, b, _a): (f32, f32, f32, f32)| {
            pixels[position.y() * *width + position.x()] = Color::new(r, g, b)
        },
    )
    .map_err(|e| e.to_string())?;
    let size = image.layer_data.size;
    Ok((
        size.width() as u32,
        size.height() as u32,
        image.layer_data.channel_data.pixels.1,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trips_linear_values_and_png_decodes() {
        let dir = tempfile::tempdir().unwrap();
        let pixels: Vec<Color> = (0..6)
            .map(|i| Color::new(i as f32 * 0.5, 2.5, 1e-3))
            .collect();
        let exr = dir.path().join("a.exr");
        write_image(&exr, 3, 2, &pixels).unwrap();
        let (w, h, back) = read_exr(&exr).unwrap();
        assert_eq!((w, h), (3, 2));
        assert_eq!(back, pixels);
        let png = dir.path().join("a.png");
        write_image(&png, 3, 2, &pixels).unwrap();
        let decoded = image::open(&png).unwrap().to_rgb8();
        assert_eq!(decoded.get_pixel(0, 0).0, [0, 255, linear_to_srgb8(1e-3)]);
        // nothing temporary left behind
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn exr_bytes_depend_on_the_pixels_only() {
        // 300×200 is 5×4 tiles of 64², compressed in parallel: with the crate's unspecified
        // line order the tiles landed in the file in the order they finished
        let (width, height) = (300u32, 200u32);
        let pixels: Vec<Color> = (0..width * height)
            .map(|i| Color::new((i % 97) as f32 * 0.25, (i / 311) as f32, (i % 7) as f32))
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let first = dir.path().join("first.exr");
        write_image(&first, width, height, &pixels).unwrap();
        let meta = exr::meta::MetaData::read_from_file(&first, false).unwrap();
        assert_eq!(
            meta.headers[0].line_order,
            exr::prelude::LineOrder::Increasing
        );
        let expected = std::fs::read(&first).unwrap();
        for round in 0..8 {
            let again = dir.path().join(format!("again{round}.exr"));
            write_image(&again, width, height, &pixels).unwrap();
            assert!(std::fs::read(&again).unwrap() == expected, "round {round}");
        }
        assert_eq!(read_exr(&first).unwrap().2, pixels);
    }

    #[test]
    fn unsupported_extension_is_an_error_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.jpg");
        assert!(matches!(
            write_image(&path, 1, 1, &[Color::ONE]),
            Err(ImageError::UnsupportedFormat(_))
        ));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_missing_folder_is_a_typed_io_error_found_before_and_after() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no-such-folder").join("a.png");
        let early = check_writable(&path).unwrap_err();
        assert!(
            matches!(&early, WriteError::Io(e) if e.kind() == std::io::ErrorKind::NotFound),
            "{early:?}"
        );
        match write_image(&path, 1, 1, &[Color::ONE]) {
            Err(ImageError::Write {
                source: WriteError::Io(e),
                ..
            }) => assert_eq!(e.kind(), std::io::ErrorKind::NotFound),
            other => panic!("expected a typed I/O error, got {other:?}"),
        }
        // a writable folder passes and keeps nothing
        check_writable(&dir.path().join("a.png")).unwrap();
        assert!(check_writable(dir.path()).is_err(), "a folder is no file");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
