//! Resuming from a checkpoint: loading it for a render and refusing it unless it is intact,
//! belongs to that render and fits the render's tile layout exactly.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use crate::film::{Film, PixelSum};
use crate::integrator::RayCounters;
use crate::render::{tiles, RenderState, Tile};

use super::decode::{
    maximum_size, read_aovs, read_identity_fields, read_preamble, verify_checksum, FieldReader,
};
use super::{CheckpointError, CheckpointProblem, RenderIdentity};

/// Reads only the identity of the checkpoint at `path` (checking magic and version, not the
/// checksum): enough to tell which render it belongs to.
pub fn read_identity(path: &Path) -> Result<RenderIdentity, CheckpointError> {
    let file = File::open(path).map_err(|e| CheckpointProblem::Read(e).at(path))?;
    let mut reader = FieldReader::new(BufReader::new(file));
    read_preamble(&mut reader).map_err(|p| p.at(path))?;
    read_identity_fields(&mut reader).map_err(|p| p.at(path))
}

/// Loads the checkpoint at `path` for a render whose identity is `expected`.
///
/// Refuses a file that is not a checkpoint, has another format version, fails its checksum
/// (truncated or damaged), belongs to another render, or whose contents are inconsistent with
/// the render's tile layout.
pub fn load(path: &Path, expected: &RenderIdentity) -> Result<RenderState, CheckpointError> {
    let open = || File::open(path).map_err(|e| CheckpointProblem::Read(e).at(path));
    let length = open()?
        .metadata()
        .map_err(|e| CheckpointProblem::Read(e).at(path))?
        .len();
    // the preamble first, so that another kind of file gets the plainest message
    let mut reader = FieldReader::new(BufReader::new(open()?));
    read_preamble(&mut reader).map_err(|p| p.at(path))?;
    let upper_bound = maximum_size(expected);
    if length > upper_bound {
        return Err(CheckpointProblem::Corrupt(format!(
            "{length} bytes is more than a checkpoint of this render can hold ({upper_bound})"
        ))
        .at(path));
    }
    verify_checksum(BufReader::new(open()?), length).map_err(|p| p.at(path))?;
    let mut reader = FieldReader::new(BufReader::new(open()?).take(length - 4));
    decode_after_checksum(&mut reader, expected).map_err(|p| p.at(path))
}

/// Decodes checkpoint bytes (as written by [`save`](super::save) or
/// [`to_bytes`](super::to_bytes)) for a render whose identity is `expected`; the same checks as
/// [`load`].
pub fn decode(bytes: &[u8], expected: &RenderIdentity) -> Result<RenderState, CheckpointProblem> {
    read_preamble(&mut FieldReader::new(bytes))?;
    if bytes.len() as u64 > maximum_size(expected) {
        return Err(CheckpointProblem::Corrupt(
            "more bytes than a checkpoint of this render can hold".into(),
        ));
    }
    verify_checksum(bytes, bytes.len() as u64)?;
    decode_after_checksum(&mut FieldReader::new(&bytes[..bytes.len() - 4]), expected)
}

/// The whole checkpoint except its checksum, once the checksum is known to be right: the
/// identity must match, then the state must fit the render's tile layout exactly.
fn decode_after_checksum<R: Read>(
    reader: &mut FieldReader<R>,
    expected: &RenderIdentity,
) -> Result<RenderState, CheckpointProblem> {
    read_preamble(reader)?;
    let identity = read_identity_fields(reader)?;
    let differences = identity.differences(expected);
    if !differences.is_empty() {
        return Err(CheckpointProblem::Mismatch(differences.join("; ")));
    }
    let corrupt = |what: String| CheckpointProblem::Corrupt(what);
    let counters = RayCounters {
        camera: reader.u64()?,
        shadow: reader.u64()?,
        reflection: reader.u64()?,
        refraction: reader.u64()?,
        environment: reader.u64()?,
        emitter: reader.u64()?,
    };
    let expected_tiles = tiles(expected.width, expected.height, expected.crop);
    let tile_count = reader.u32()? as usize;
    if tile_count != expected_tiles.len() {
        return Err(corrupt(format!(
            "{tile_count} tiles, but this render has {}",
            expected_tiles.len()
        )));
    }
    let (first, end) = expected.sample_range;
    let mut tile_samples = Vec::with_capacity(tile_count);
    for expected_tile in &expected_tiles {
        let tile = Tile {
            x0: reader.u32()?,
            y0: reader.u32()?,
            width: reader.u32()?,
            height: reader.u32()?,
        };
        if tile != *expected_tile {
            return Err(corrupt(format!(
                "tile {tile:?} does not match the layout {expected_tile:?}"
            )));
        }
        let next = reader.u32()?;
        if !(first..=end).contains(&next) {
            return Err(corrupt(format!(
                "a tile is at sample {next}, outside the sample range [{first}, {end}]"
            )));
        }
        tile_samples.push(next);
    }
    let (width, height) = (reader.u32()?, reader.u32()?);
    if (width, height) != (expected.width, expected.height) {
        return Err(corrupt(format!(
            "the film is {width}x{height}, the render {}x{}",
            expected.width, expected.height
        )));
    }
    let mut film = Film::new(width, height);
    for pixel in film.pixels_mut() {
        *pixel = PixelSum {
            rgb: [reader.i128()?, reader.i128()?, reader.i128()?],
            weight: reader.i128()?,
            count: reader.varint_u32()?,
        };
    }
    let aov = read_aovs(reader, width, height)?;
    if reader.read_up_to(&mut [0u8; 1])? != 0 {
        return Err(corrupt("unexpected bytes after the AOVs".into()));
    }
    // every pixel must hold exactly the samples its tile claims: catches a checkpoint whose
    // film and tile table disagree even though the checksum is right
    let mut covered = vec![false; width as usize * height as usize];
    for (tile, &next) in expected_tiles.iter().zip(&tile_samples) {
        for y in tile.y0..tile.y0 + tile.height {
            for x in tile.x0..tile.x0 + tile.width {
                covered[(y * width + x) as usize] = true;
                let count = film.pixel(x, y).count;
                if count != next - first {
                    return Err(corrupt(format!(
                        "pixel ({x}, {y}) holds {count} samples, its tile claims {}",
                        next - first
                    )));
                }
            }
        }
    }
    if let Some(i) = film
        .pixels()
        .iter()
        .zip(&covered)
        .position(|(p, &inside)| !inside && *p != PixelSum::default())
    {
        return Err(corrupt(format!(
            "pixel ({}, {}) lies outside the rendered window but holds samples",
            i as u32 % width,
            i as u32 / width
        )));
    }
    Ok(RenderState {
        film,
        tiles: expected_tiles,
        tile_samples,
        counters,
        aov,
    })
}
