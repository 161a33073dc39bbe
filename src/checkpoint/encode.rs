//! Writing a checkpoint: the byte layout of the module documentation, its checksum, and the
//! durable atomic save.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::aov::AovFilm;
use crate::encoding::{push_varint, zigzag, HashingWriter, MAX_VARINT_BYTES};
use crate::image_io::write_atomically;
use crate::render::RenderState;

use super::{CheckpointError, CheckpointProblem, RenderIdentity, FORMAT_VERSION, MAGIC};

/// Writes `state` with its `identity` to `path` atomically.
pub fn save(
    path: &Path,
    identity: &RenderIdentity,
    state: &RenderState,
) -> Result<(), CheckpointError> {
    write_atomically(path, |temporary| {
        let file = File::create(temporary)?;
        let mut writer = HashingWriter::new(BufWriter::with_capacity(1 << 20, file));
        encode(identity, state, &mut writer)?;
        let checksum = writer.checksum();
        let mut inner = writer.into_inner();
        inner.write_all(&checksum.to_le_bytes())?;
        let file = inner.into_inner().map_err(|e| e.into_error())?;
        // on disk before the rename, so that a power loss cannot leave an empty checkpoint
        Ok(file.sync_all()?)
    })
    .map_err(|e| CheckpointProblem::Write(e).at(path))
}

/// The complete checkpoint bytes (including the checksum) of `state`, for tests and tools.
pub fn to_bytes(identity: &RenderIdentity, state: &RenderState) -> Vec<u8> {
    let mut writer = HashingWriter::new(Vec::new());
    encode(identity, state, &mut writer).expect("writing to memory cannot fail");
    let checksum = writer.checksum();
    let mut bytes = writer.into_inner();
    bytes.extend_from_slice(&checksum.to_le_bytes());
    bytes
}

fn encode(identity: &RenderIdentity, state: &RenderState, out: &mut impl Write) -> io::Result<()> {
    out.write_all(&MAGIC)?;
    out.write_all(&FORMAT_VERSION.to_le_bytes())?;
    write_identity_fields(identity, out)?;
    let c = &state.counters;
    for v in [
        c.camera,
        c.shadow,
        c.reflection,
        c.refraction,
        c.environment,
        c.emitter,
    ] {
        out.write_all(&v.to_le_bytes())?;
    }
    out.write_all(&(state.tiles.len() as u32).to_le_bytes())?;
    for (tile, &next) in state.tiles.iter().zip(&state.tile_samples) {
        for v in [tile.x0, tile.y0, tile.width, tile.height, next] {
            out.write_all(&v.to_le_bytes())?;
        }
    }
    out.write_all(&state.film.width().to_le_bytes())?;
    out.write_all(&state.film.height().to_le_bytes())?;
    let mut scratch = Vec::with_capacity(4 * MAX_VARINT_BYTES + 5);
    for pixel in state.film.pixels() {
        scratch.clear();
        for v in [pixel.rgb[0], pixel.rgb[1], pixel.rgb[2], pixel.weight] {
            push_varint(&mut scratch, zigzag(v));
        }
        push_varint(&mut scratch, pixel.count as u128);
        out.write_all(&scratch)?;
    }
    write_aovs(state.aov.as_ref(), out)
}

pub(super) fn write_identity_fields(
    identity: &RenderIdentity,
    out: &mut impl Write,
) -> io::Result<()> {
    let version = identity.glint_version.as_bytes();
    let version = &version[..version.len().min(u16::MAX as usize)];
    out.write_all(&(version.len() as u16).to_le_bytes())?;
    out.write_all(version)?;
    out.write_all(&identity.scene_hash.0.to_le_bytes())?;
    out.write_all(&identity.settings_hash.0.to_le_bytes())?;
    out.write_all(&(identity.settings.len() as u16).to_le_bytes())?;
    for (name, value) in &identity.settings {
        for text in [name, value] {
            let bytes = &text.as_bytes()[..text.len().min(u16::MAX as usize)];
            out.write_all(&(bytes.len() as u16).to_le_bytes())?;
            out.write_all(bytes)?;
        }
    }
    for v in [identity.width, identity.height] {
        out.write_all(&v.to_le_bytes())?;
    }
    match identity.crop {
        None => out.write_all(&[0])?,
        Some(c) => {
            out.write_all(&[1])?;
            for v in [c.x0, c.y0, c.x1, c.y1] {
                out.write_all(&v.to_le_bytes())?;
            }
        }
    }
    for v in [identity.sample_range.0, identity.sample_range.1] {
        out.write_all(&v.to_le_bytes())?;
    }
    Ok(())
}

fn write_aovs(aov: Option<&AovFilm>, out: &mut impl Write) -> io::Result<()> {
    let Some(aov) = aov else {
        return out.write_all(&0u16.to_le_bytes());
    };
    out.write_all(&aov.set().bits().to_le_bytes())?;
    let (fixed, ids) = (aov.fixed_per_pixel(), aov.ids_per_pixel());
    let mut scratch = Vec::with_capacity((fixed + ids + 1) * MAX_VARINT_BYTES);
    for i in 0..(aov.width() * aov.height()) as usize {
        scratch.clear();
        for &v in &aov.fixed_sums()[i * fixed..(i + 1) * fixed] {
            push_varint(&mut scratch, zigzag(v));
        }
        for &v in &aov.id_slots()[i * ids..(i + 1) * ids] {
            push_varint(&mut scratch, v as u128);
        }
        if let Some(&rays) = aov.cost().get(i) {
            push_varint(&mut scratch, rays as u128);
        }
        out.write_all(&scratch)?;
    }
    Ok(())
}
