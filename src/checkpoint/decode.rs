//! Reading a checkpoint's fields: the preamble, the checksum, the identity and the AOV section,
//! through a [`FieldReader`] that turns a short read into a "truncated" problem, and the largest
//! size a checkpoint of a render can have.

use std::io::{self, Read};

use crate::aov::{AovFilm, AovSet};
use crate::encoding::{read_varint, unzigzag, MAX_VARINT_BYTES};
use crate::render::{tiles, Crop};
use crate::scene::identity::ContentHash;

use super::{CheckpointProblem, RenderIdentity, FORMAT_VERSION, MAGIC, PREAMBLE_BYTES};

/// Largest possible checkpoint of a render (every varint at its longest), so that a hostile
/// length is refused before anything is read.
pub(super) fn maximum_size(expected: &RenderIdentity) -> u64 {
    let pixels = expected.width as u64 * expected.height as u64;
    let tiles = tiles(expected.width, expected.height, expected.crop).len() as u64;
    // the AOV section at most: 14 fixed sums, 2 ids and a ray count per pixel, within 16 varints
    4096 + tiles * 20
        + pixels * (4 * MAX_VARINT_BYTES as u64 + 5)
        + pixels * 16 * MAX_VARINT_BYTES as u64
}

pub(super) fn read_preamble<R: Read>(reader: &mut FieldReader<R>) -> Result<(), CheckpointProblem> {
    let mut magic = [0u8; 8];
    let got = reader.read_up_to(&mut magic)?;
    if got < magic.len() || magic != MAGIC {
        return Err(
            if got < magic.len() && magic[..got] == MAGIC[..got] && got > 0 {
                CheckpointProblem::Corrupt(format!("truncated after {got} bytes"))
            } else {
                CheckpointProblem::NotACheckpoint
            },
        );
    }
    let version = reader.u32()?;
    if version != FORMAT_VERSION {
        return Err(CheckpointProblem::UnsupportedVersion(version));
    }
    Ok(())
}

pub(super) fn verify_checksum(source: impl Read, length: u64) -> Result<(), CheckpointProblem> {
    if length < PREAMBLE_BYTES + 4 {
        return Err(CheckpointProblem::Corrupt(format!(
            "truncated: only {length} bytes"
        )));
    }
    let mut hasher = crc32fast::Hasher::new();
    let mut body = source.take(length - 4);
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = body
            .read(&mut buffer)
            .map_err(|e| CheckpointProblem::Corrupt(e.to_string()))?;
        if n == 0 {
            break;
        }
        hasher.update(&buffer[..n]);
    }
    let mut stored = [0u8; 4];
    body.into_inner()
        .read_exact(&mut stored)
        .map_err(|_| CheckpointProblem::Corrupt("truncated before the checksum".into()))?;
    if hasher.finalize() != u32::from_le_bytes(stored) {
        return Err(CheckpointProblem::Corrupt(
            "checksum mismatch: the file is truncated or was modified".into(),
        ));
    }
    Ok(())
}

/// The AOV section (see the file format in the [`checkpoint`](super) module's documentation).
pub(super) fn read_aovs<R: Read>(
    reader: &mut FieldReader<R>,
    width: u32,
    height: u32,
) -> Result<Option<AovFilm>, CheckpointProblem> {
    let bits = reader.u16()?;
    if bits == 0 {
        return Ok(None);
    }
    let set = AovSet::from_bits(bits)
        .ok_or_else(|| CheckpointProblem::Corrupt(format!("unknown AOV bits {bits:#x}")))?;
    let mut aov = AovFilm::new(set, width, height);
    let (fixed, ids) = (aov.fixed_per_pixel(), aov.ids_per_pixel());
    let with_cost = !aov.cost().is_empty();
    for i in 0..width as usize * height as usize {
        for c in 0..fixed {
            aov.fixed_sums_mut()[i * fixed + c] = reader.i128()?;
        }
        for c in 0..ids {
            aov.id_slots_mut()[i * ids + c] = reader.varint_u32()?;
        }
        if with_cost {
            let rays = reader.varint()?;
            aov.cost_mut()[i] = u64::try_from(rays).map_err(|_| {
                CheckpointProblem::Corrupt(format!("a ray count of {rays} is out of range"))
            })?;
        }
    }
    Ok(Some(aov))
}

pub(super) fn read_identity_fields<R: Read>(
    reader: &mut FieldReader<R>,
) -> Result<RenderIdentity, CheckpointProblem> {
    let version_length = reader.u16()? as usize;
    let mut version = vec![0u8; version_length];
    reader.exact(&mut version)?;
    let glint_version = String::from_utf8(version)
        .map_err(|_| CheckpointProblem::Corrupt("the glint version is not UTF-8".into()))?;
    let scene_hash = ContentHash(u128::from_le_bytes(reader.array()?));
    let settings_hash = ContentHash(u128::from_le_bytes(reader.array()?));
    let count = reader.u16()? as usize;
    let mut settings = Vec::with_capacity(count.min(256));
    for _ in 0..count {
        let mut text = || -> Result<String, CheckpointProblem> {
            let length = reader.u16()? as usize;
            let mut bytes = vec![0u8; length];
            reader.exact(&mut bytes)?;
            String::from_utf8(bytes)
                .map_err(|_| CheckpointProblem::Corrupt("a setting is not UTF-8".into()))
        };
        let name = text()?;
        settings.push((name, text()?));
    }
    let (width, height) = (reader.u32()?, reader.u32()?);
    let crop = match reader.u8()? {
        0 => None,
        1 => Some(Crop {
            x0: reader.u32()?,
            y0: reader.u32()?,
            x1: reader.u32()?,
            y1: reader.u32()?,
        }),
        other => {
            return Err(CheckpointProblem::Corrupt(format!(
                "invalid crop flag {other}"
            )))
        }
    };
    let sample_range = (reader.u32()?, reader.u32()?);
    Ok(RenderIdentity {
        glint_version,
        scene_hash,
        settings_hash,
        settings,
        width,
        height,
        crop,
        sample_range,
    })
}

/// Reads fixed-size fields and varints, turning a short read into a "truncated" problem.
pub(super) struct FieldReader<R> {
    pub(super) inner: R,
}

impl<R: Read> FieldReader<R> {
    pub(super) fn new(inner: R) -> Self {
        FieldReader { inner }
    }

    /// Reads as many bytes as are available up to `buffer.len()`; returns how many.
    pub(super) fn read_up_to(&mut self, buffer: &mut [u8]) -> Result<usize, CheckpointProblem> {
        let mut filled = 0;
        while filled < buffer.len() {
            match self.inner.read(&mut buffer[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(CheckpointProblem::Read(e)),
            }
        }
        Ok(filled)
    }

    pub(super) fn exact(&mut self, buffer: &mut [u8]) -> Result<(), CheckpointProblem> {
        if self.read_up_to(buffer)? < buffer.len() {
            return Err(CheckpointProblem::Corrupt("truncated".into()));
        }
        Ok(())
    }

    pub(super) fn array<const N: usize>(&mut self) -> Result<[u8; N], CheckpointProblem> {
        let mut bytes = [0u8; N];
        self.exact(&mut bytes)?;
        Ok(bytes)
    }

    pub(super) fn u8(&mut self) -> Result<u8, CheckpointProblem> {
        Ok(self.array::<1>()?[0])
    }

    pub(super) fn u16(&mut self) -> Result<u16, CheckpointProblem> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    pub(super) fn u32(&mut self) -> Result<u32, CheckpointProblem> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    pub(super) fn u64(&mut self) -> Result<u64, CheckpointProblem> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    pub(super) fn varint(&mut self) -> Result<u128, CheckpointProblem> {
        read_varint(|| self.u8())?
            .ok_or_else(|| CheckpointProblem::Corrupt("an over-long number".into()))
    }

    pub(super) fn i128(&mut self) -> Result<i128, CheckpointProblem> {
        Ok(unzigzag(self.varint()?))
    }

    pub(super) fn varint_u32(&mut self) -> Result<u32, CheckpointProblem> {
        u32::try_from(self.varint()?)
            .map_err(|_| CheckpointProblem::Corrupt("a sample count out of range".into()))
    }
}
