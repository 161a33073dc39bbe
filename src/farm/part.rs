//! The `.glpart` file: the exact film sums of one part of a render, what it covers, and which
//! render it belongs to.
//!
//! A part is written by `glint render … -o NAME.glpart` and read by `glint merge`. The reader
//! streams: [`PartReader::open`] reads and checks the small header alone (so a merge can check
//! every part's identity and coverage before reading any sums), then [`PartReader::add_to`] adds
//! the sums to a film as they are read, and checks the final checksum and the end of the file.
//!
//! # File format (version 2, all integers little-endian)
//!
//! | field | encoding |
//! |---|---|
//! | magic | the 8 bytes `GLINTPRT` |
//! | format version | `u32` ([`FORMAT_VERSION`]) |
//! | glint version | `u16` length + UTF-8 bytes (at most [`MAX_VERSION_BYTES`]) |
//! | render identity | `u32` length + bytes (at most [`MAX_IDENTITY_BYTES`]): [`RenderIdentity::to_bytes`] of the whole render, without crop or sample range; parts merge only when these bytes are equal |
//! | width, height, spp | `u32` each: the whole render's image size and samples per pixel |
//! | crop | `x0 y0 x1 y1` as `u32`: the pixel window `[x0, x1) × [y0, y1)`, non-empty, inside the image |
//! | samples | `a b` as `u32`: samples `[a, b)` of every pixel in the crop, `a < b ≤ spp` |
//! | AOVs | `u16` bit mask of [`crate::aov::AovSet`] (0: none); part of the render's identity, so parts with other AOV sets do not merge |
//! | header checksum | CRC-32 (IEEE) of every byte before it, `u32` |
//! | sums | per pixel of the crop, row-major: Σw·r, Σw·g, Σw·b and Σw as zig-zag LEB128 `i128` (the film's 2⁻⁴⁰ fixed point, [`crate::film`]); the sample count is `b − a` and not stored. With AOVs, each pixel's four numbers are followed by its AOV sums as the checkpoint stores them ([`crate::checkpoint`]): the fixed-point sums as zig-zag LEB128 `i128`, the id slots as LEB128 `u32` and, with `cost`, the ray count as LEB128 `u64` |
//! | checksum | CRC-32 (IEEE) of every byte before it (header included), `u32`; nothing may follow |
//!
//! Version 1 (no AOVs) is refused with [`PartProblem::UnsupportedVersion`]: re-render the part.
//!
//! A truncated file fails either a field read, the header checksum or the final checksum; a
//! damaged one fails a checksum. Files are written like images and checkpoints: to a temporary
//! file beside the destination, flushed to disk, then renamed.

use std::fs::File;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::aov::{AovFilm, AovSet};
use crate::checkpoint::{Difference, IdentityField, RenderIdentity};
use crate::encoding::{
    push_varint, read_varint, unzigzag, zigzag, HashingWriter, MAX_VARINT_BYTES,
};
use crate::film::{Film, PixelSum};
use crate::image_io::write_atomically;
use crate::render::Crop;

use super::coverage::Coverage;

/// The first eight bytes of every part.
pub const MAGIC: [u8; 8] = *b"GLINTPRT";

/// The version of the file layout this glint writes and reads.
pub const FORMAT_VERSION: u32 = 2;

/// The file extension that makes `glint render` write a part instead of an image.
pub const EXTENSION: &str = "glpart";

/// Longest glint version string a part may record.
pub const MAX_VERSION_BYTES: usize = 256;

/// Longest render identity a part may record (a guard against allocating for garbage).
pub const MAX_IDENTITY_BYTES: usize = 1 << 20;

/// True when `path` names a part file (extension `.glpart`, any case).
pub fn is_part_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(EXTENSION))
}

/// Everything a part records besides its sums.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartHeader {
    /// Version of the glint that rendered the part.
    pub glint_version: String,
    /// [`RenderIdentity::to_bytes`] of the whole render (opaque here: compared byte for byte).
    pub identity: Vec<u8>,
    /// The whole image's width in pixels.
    pub width: u32,
    /// The whole image's height in pixels.
    pub height: u32,
    /// The whole render's samples per pixel.
    pub spp: u32,
    /// What this part holds.
    pub coverage: Coverage,
    /// The AOVs whose sums follow the image's (empty: none).
    pub aovs: AovSet,
}

impl PartHeader {
    /// The header of a part of the render `identity` (of the whole image and every sample).
    pub fn new(identity: &RenderIdentity, coverage: Coverage) -> Self {
        PartHeader {
            glint_version: env!("CARGO_PKG_VERSION").to_string(),
            identity: identity.to_bytes(),
            width: identity.width,
            height: identity.height,
            spp: identity.sample_range.1,
            coverage,
            aovs: AovSet::EMPTY,
        }
    }

    /// The header with the AOV set `aovs` (whose sums the part then carries).
    pub fn with_aovs(self, aovs: AovSet) -> Self {
        PartHeader { aovs, ..self }
    }

    /// The decoded render identity, for explaining why two parts do not belong together.
    pub fn render_identity(&self) -> Option<RenderIdentity> {
        RenderIdentity::from_bytes(&self.identity).ok()
    }

    /// True when both headers belong to the same render.
    pub fn same_render(&self, other: &PartHeader) -> bool {
        self.identity == other.identity
            && self.glint_version == other.glint_version
            && (self.width, self.height, self.spp) == (other.width, other.height, other.spp)
            && self.aovs == other.aovs
    }

    /// Why `other` does not belong to the same render as `self`, field by field.
    pub fn compare(&self, other: &PartHeader) -> Vec<Difference> {
        let mut out = Vec::new();
        if self.glint_version != other.glint_version {
            out.push(Difference {
                field: IdentityField::GlintVersion,
                this: self.glint_version.clone(),
                other: other.glint_version.clone(),
            });
        }
        if let (Some(ours), Some(theirs)) = (self.render_identity(), other.render_identity()) {
            for difference in ours.compare(&theirs) {
                // the identity records the glint version too
                if !out.contains(&difference) {
                    out.push(difference);
                }
            }
        }
        if self.aovs != other.aovs {
            out.push(Difference {
                field: IdentityField::Setting("AOVs (--aov)".into()),
                this: self.aovs.to_string(),
                other: other.aovs.to_string(),
            });
        }
        out
    }

    /// Why `other` (a part given after `self`) does not belong to the same render as `self`, as
    /// a human-readable list.
    pub fn differences(&self, other: &PartHeader) -> Vec<String> {
        let mut out: Vec<String> = self
            .compare(other)
            .iter()
            .map(|d| d.describe("the first part", "this part"))
            .collect();
        if out.is_empty() && !self.same_render(other) {
            out.push("their render identities differ".into());
        }
        out
    }

    /// Checks the fields against each other (a header that passed its checksum can still be
    /// nonsense if it was written by something else).
    fn validate(&self) -> Result<(), PartProblem> {
        let c = &self.coverage.crop;
        let bad = |what: String| Err(PartProblem::Corrupt(what));
        if self.width == 0 || self.height == 0 || self.spp == 0 {
            return bad(format!(
                "an empty render ({}x{}, {} spp)",
                self.width, self.height, self.spp
            ));
        }
        if !(c.x0 < c.x1 && c.x1 <= self.width && c.y0 < c.y1 && c.y1 <= self.height) {
            return bad(format!(
                "the crop {},{},{},{} is empty or outside the {}x{} image",
                c.x0, c.y0, c.x1, c.y1, self.width, self.height
            ));
        }
        let (a, b) = self.coverage.samples;
        if !(a < b && b <= self.spp) {
            return bad(format!(
                "the sample range {a}..{b} is empty or beyond {} spp",
                self.spp
            ));
        }
        Ok(())
    }
}

/// Why a part could not be written or read.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct PartError {
    /// The part file.
    pub path: PathBuf,
    /// What is wrong.
    pub problem: PartProblem,
}

/// What is wrong with a part.
#[derive(Debug, thiserror::Error)]
pub enum PartProblem {
    /// The file could not be opened or read.
    #[error("cannot read the part: {0}")]
    Read(io::Error),
    /// The file could not be written.
    #[error("cannot write the part: {0}")]
    Write(#[source] crate::image_io::WriteError),
    /// The file does not start with [`MAGIC`].
    #[error("not a glint part (it does not start with the bytes GLINTPRT)")]
    NotAPart,
    /// The file has another layout version.
    #[error(
        "part format version {0} cannot be read by this glint (it reads version {FORMAT_VERSION})"
    )]
    UnsupportedVersion(u32),
    /// The file ends early.
    #[error("the part is truncated ({0})")]
    Truncated(String),
    /// Damaged or inconsistent.
    #[error("the part is damaged ({0})")]
    Corrupt(String),
    /// The film given to write does not hold exactly the coverage's samples.
    #[error("the render is incomplete: {0}")]
    Incomplete(String),
}

impl PartProblem {
    fn at(self, path: &Path) -> PartError {
        PartError {
            path: path.to_path_buf(),
            problem: self,
        }
    }
}

/// Writes the part `header` with the sums of `film` (the whole render's film, or any film that
/// holds the part's crop) and of `aov` (likewise; needed exactly when the header names AOVs) to
/// `path` atomically. Every pixel in the coverage must hold exactly its `b − a` samples.
pub fn write(
    path: &Path,
    header: &PartHeader,
    film: &Film,
    aov: Option<&AovFilm>,
) -> Result<(), PartError> {
    check_film(header, film, aov).map_err(|p| p.at(path))?;
    write_atomically(path, |temporary| {
        let file = File::create(temporary)?;
        let mut out = HashingWriter::new(BufWriter::with_capacity(1 << 20, file));
        encode(header, film, aov, &mut out)?;
        let file = out.into_inner().into_inner().map_err(|e| e.into_error())?;
        // on disk before the rename, so that a power loss cannot leave an empty part
        Ok(file.sync_all()?)
    })
    .map_err(|e| PartProblem::Write(e).at(path))
}

/// The complete bytes of a part, for tests and tools.
pub fn to_bytes(
    header: &PartHeader,
    film: &Film,
    aov: Option<&AovFilm>,
) -> Result<Vec<u8>, PartProblem> {
    check_film(header, film, aov)?;
    let mut out = HashingWriter::new(Vec::new());
    encode(header, film, aov, &mut out).expect("writing to memory cannot fail");
    Ok(out.into_inner())
}

fn check_film(header: &PartHeader, film: &Film, aov: Option<&AovFilm>) -> Result<(), PartProblem> {
    header.validate()?;
    let c = header.coverage.crop;
    let aov_set = aov.map_or(AovSet::EMPTY, AovFilm::set);
    if aov_set != header.aovs {
        return Err(PartProblem::Incomplete(format!(
            "the render has the AOVs {aov_set}, the part names {}",
            header.aovs
        )));
    }
    if let Some(aov) = aov {
        if !(aov.contains(c.x0, c.y0) && aov.contains(c.x1 - 1, c.y1 - 1)) {
            return Err(PartProblem::Incomplete(
                "the AOV sums do not hold the part's crop".into(),
            ));
        }
    }
    // the whole image's film, or one of the crop's window (see `RenderState::for_crop`)
    if !(film.contains(c.x0, c.y0) && film.contains(c.x1 - 1, c.y1 - 1)) {
        let (x0, y0) = film.origin();
        return Err(PartProblem::Incomplete(format!(
            "the film holds {x0},{y0},{},{}, not the part's crop {},{},{},{}",
            x0 + film.width(),
            y0 + film.height(),
            c.x0,
            c.y0,
            c.x1,
            c.y1
        )));
    }
    let (a, b) = header.coverage.samples;
    for y in c.y0..c.y1 {
        for x in c.x0..c.x1 {
            let count = film.pixel(x, y).count;
            if count != b - a {
                return Err(PartProblem::Incomplete(format!(
                    "pixel ({x}, {y}) has {count} samples, the part covers {}",
                    b - a
                )));
            }
        }
    }
    Ok(())
}

fn encode<W: Write>(
    header: &PartHeader,
    film: &Film,
    aov: Option<&AovFilm>,
    out: &mut HashingWriter<W>,
) -> io::Result<()> {
    encode_header(header, out)?;
    let c = header.coverage.crop;
    let (fixed, ids) = aov.map_or((0, 0), |a| (a.fixed_per_pixel(), a.ids_per_pixel()));
    let per_pixel = 4 + fixed + ids + 1;
    let mut row = Vec::with_capacity((c.x1 - c.x0) as usize * per_pixel * MAX_VARINT_BYTES);
    for y in c.y0..c.y1 {
        row.clear();
        for x in c.x0..c.x1 {
            let p = film.pixel(x, y);
            for v in [p.rgb[0], p.rgb[1], p.rgb[2], p.weight] {
                push_varint(&mut row, zigzag(v));
            }
            if let Some(aov) = aov {
                // the checkpoint's per-pixel AOV encoding
                let i = aov.index_of(x, y);
                for &v in &aov.fixed_sums()[i * fixed..(i + 1) * fixed] {
                    push_varint(&mut row, zigzag(v));
                }
                for &v in &aov.id_slots()[i * ids..(i + 1) * ids] {
                    push_varint(&mut row, v as u128);
                }
                if let Some(&rays) = aov.cost().get(i) {
                    push_varint(&mut row, rays as u128);
                }
            }
        }
        out.write_all(&row)?;
    }
    let checksum = out.checksum();
    out.write_all(&checksum.to_le_bytes())?;
    out.flush()
}

fn encode_header<W: Write>(header: &PartHeader, out: &mut HashingWriter<W>) -> io::Result<()> {
    out.write_all(&MAGIC)?;
    out.write_all(&FORMAT_VERSION.to_le_bytes())?;
    let version = header.glint_version.as_bytes();
    let version = &version[..version.len().min(MAX_VERSION_BYTES)];
    out.write_all(&(version.len() as u16).to_le_bytes())?;
    out.write_all(version)?;
    out.write_all(&(header.identity.len() as u32).to_le_bytes())?;
    out.write_all(&header.identity)?;
    let c = header.coverage.crop;
    let (a, b) = header.coverage.samples;
    for v in [
        header.width,
        header.height,
        header.spp,
        c.x0,
        c.y0,
        c.x1,
        c.y1,
        a,
        b,
    ] {
        out.write_all(&v.to_le_bytes())?;
    }
    out.write_all(&header.aovs.bits().to_le_bytes())?;
    let checksum = out.checksum();
    out.write_all(&checksum.to_le_bytes())
}

/// A part being read: its header, and the sums still to come.
pub struct PartReader<R> {
    header: PartHeader,
    input: Input<R>,
}

impl PartReader<File> {
    /// Opens the part at `path` and reads its header (checking magic, version, the header
    /// checksum and that the fields make sense), leaving the sums unread.
    pub fn open(path: &Path) -> Result<Self, PartError> {
        let file = File::open(path).map_err(|e| PartProblem::Read(e).at(path))?;
        PartReader::new(file).map_err(|p| p.at(path))
    }
}

impl<R: Read> PartReader<R> {
    /// Reads the header from `source`.
    pub fn new(source: R) -> Result<Self, PartProblem> {
        let mut input = Input::new(source);
        let header = read_header(&mut input)?;
        Ok(PartReader { header, input })
    }

    /// The part's header.
    pub fn header(&self) -> &PartHeader {
        &self.header
    }

    /// Adds the part's sums to `film` (the whole render's film) and its AOV sums to `aov` (the
    /// whole render's, of the header's AOV set; `None` exactly when the part has no AOVs) as they
    /// are read, then checks the checksum and that nothing follows it. On an error the films hold
    /// some of the sums: a caller that refuses the part must drop them.
    pub fn add_to(
        mut self,
        film: &mut Film,
        mut aov: Option<&mut AovFilm>,
    ) -> Result<(), PartProblem> {
        let h = &self.header;
        let aov_set = aov.as_deref().map_or(AovSet::EMPTY, AovFilm::set);
        if aov_set != h.aovs {
            return Err(PartProblem::Corrupt(format!(
                "a part with the AOVs {} merged as one with {aov_set}",
                h.aovs
            )));
        }
        if let Some(a) = aov.as_deref() {
            if (a.origin(), a.width(), a.height()) != ((0, 0), h.width, h.height) {
                return Err(PartProblem::Corrupt(format!(
                    "a {}x{} part for a {}x{} AOV film",
                    h.width,
                    h.height,
                    a.width(),
                    a.height()
                )));
            }
        }
        let (fixed, ids, with_cost) = aov.as_deref().map_or((0, 0, false), |a| {
            (a.fixed_per_pixel(), a.ids_per_pixel(), !a.cost().is_empty())
        });
        // one pixel's AOV values at a time: no allocation per pixel
        let mut fixed_sums = [0i128; 32];
        let mut id_slots = [0u32; 8];
        debug_assert!(fixed <= fixed_sums.len() && ids <= id_slots.len());
        if (film.width(), film.height()) != (h.width, h.height) {
            return Err(PartProblem::Corrupt(format!(
                "a {}x{} part for a {}x{} film",
                h.width,
                h.height,
                film.width(),
                film.height()
            )));
        }
        let c = h.coverage.crop;
        let count = h.coverage.samples.1 - h.coverage.samples.0;
        for y in c.y0..c.y1 {
            for x in c.x0..c.x1 {
                let sum = PixelSum {
                    rgb: [self.input.i128()?, self.input.i128()?, self.input.i128()?],
                    weight: self.input.i128()?,
                    count,
                };
                film.pixel_mut(x, y).merge(&sum);
                if let Some(a) = aov.as_deref_mut() {
                    for slot in &mut fixed_sums[..fixed] {
                        *slot = self.input.i128()?;
                    }
                    for slot in &mut id_slots[..ids] {
                        *slot = u32::try_from(self.input.u128()?)
                            .map_err(|_| PartProblem::Corrupt("an id out of range".into()))?;
                    }
                    let rays = if with_cost {
                        u64::try_from(self.input.u128()?)
                            .map_err(|_| PartProblem::Corrupt("a ray count out of range".into()))?
                    } else {
                        0
                    };
                    let i = a.index_of(x, y);
                    a.add_stored(i, &fixed_sums[..fixed], &id_slots[..ids], rays);
                }
            }
        }
        let computed = self.input.checksum();
        let stored = self.input.u32()?;
        if stored != computed {
            return Err(PartProblem::Corrupt("its checksum does not match".into()));
        }
        if self.input.byte().is_ok() {
            return Err(PartProblem::Corrupt("bytes after the checksum".into()));
        }
        Ok(())
    }
}

/// Decodes a whole part held in memory into a film (and, if it has AOVs, an AOV film) of its
/// render's size.
pub fn decode(bytes: &[u8]) -> Result<(PartHeader, Film, Option<AovFilm>), PartProblem> {
    let reader = PartReader::new(bytes)?;
    let header = reader.header().clone();
    let mut film = Film::new(header.width, header.height);
    let mut aov =
        (!header.aovs.is_empty()).then(|| AovFilm::new(header.aovs, header.width, header.height));
    reader.add_to(&mut film, aov.as_mut())?;
    Ok((header, film, aov))
}

fn read_header<R: Read>(input: &mut Input<R>) -> Result<PartHeader, PartProblem> {
    let mut magic = [0u8; 8];
    let got = input.up_to(&mut magic)?;
    if got < magic.len() || magic != MAGIC {
        return Err(
            if got > 0 && got < magic.len() && magic[..got] == MAGIC[..got] {
                PartProblem::Truncated(format!("{got} bytes"))
            } else {
                PartProblem::NotAPart
            },
        );
    }
    let version = input.u32()?;
    if version != FORMAT_VERSION {
        return Err(PartProblem::UnsupportedVersion(version));
    }
    let length = input.u16()? as usize;
    if length > MAX_VERSION_BYTES {
        return Err(PartProblem::Corrupt(format!(
            "a glint version of {length} bytes"
        )));
    }
    let glint_version = String::from_utf8(input.bytes(length)?)
        .map_err(|_| PartProblem::Corrupt("the glint version is not UTF-8".into()))?;
    let length = input.u32()? as usize;
    if length > MAX_IDENTITY_BYTES {
        return Err(PartProblem::Corrupt(format!(
            "a render identity of {length} bytes"
        )));
    }
    let identity = input.bytes(length)?;
    let mut v = [0u32; 9];
    for slot in &mut v {
        *slot = input.u32()?;
    }
    let bits = input.u16()?;
    let computed = input.checksum();
    if input.u32()? != computed {
        return Err(PartProblem::Corrupt(
            "its header checksum does not match".into(),
        ));
    }
    let header = PartHeader {
        glint_version,
        identity,
        width: v[0],
        height: v[1],
        spp: v[2],
        coverage: Coverage {
            crop: Crop {
                x0: v[3],
                y0: v[4],
                x1: v[5],
                y1: v[6],
            },
            samples: (v[7], v[8]),
        },
        aovs: AovSet::from_bits(bits)
            .ok_or_else(|| PartProblem::Corrupt(format!("an unknown AOV bit mask {bits:#x}")))?,
    };
    header.validate()?;
    Ok(header)
}

/// A buffered reader that hashes the bytes it hands out (not those it has only buffered), so
/// that a checksum can be compared at any point of the stream.
struct Input<R> {
    inner: R,
    buffer: Box<[u8]>,
    position: usize,
    filled: usize,
    hashed: usize,
    hasher: crc32fast::Hasher,
    offset: u64,
}

impl<R: Read> Input<R> {
    fn new(inner: R) -> Self {
        Input {
            inner,
            buffer: vec![0u8; 1 << 16].into_boxed_slice(),
            position: 0,
            filled: 0,
            hashed: 0,
            hasher: crc32fast::Hasher::new(),
            offset: 0,
        }
    }

    /// Refills the buffer; false at the end of the input.
    fn refill(&mut self) -> Result<bool, PartProblem> {
        self.hasher.update(&self.buffer[self.hashed..self.position]);
        self.offset += self.position as u64;
        self.position = 0;
        self.hashed = 0;
        self.filled = 0;
        loop {
            match self.inner.read(&mut self.buffer) {
                Ok(n) => {
                    self.filled = n;
                    return Ok(n > 0);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(PartProblem::Read(e)),
            }
        }
    }

    #[inline]
    fn byte(&mut self) -> Result<u8, PartProblem> {
        if self.position == self.filled && !self.refill()? {
            return Err(PartProblem::Truncated(format!(
                "it ends after {} bytes",
                self.offset
            )));
        }
        let byte = self.buffer[self.position];
        self.position += 1;
        Ok(byte)
    }

    /// Fills as much of `out` as the input has; returns how many bytes.
    fn up_to(&mut self, out: &mut [u8]) -> Result<usize, PartProblem> {
        for (i, slot) in out.iter_mut().enumerate() {
            if self.position == self.filled && !self.refill()? {
                return Ok(i);
            }
            *slot = self.buffer[self.position];
            self.position += 1;
        }
        Ok(out.len())
    }

    fn bytes(&mut self, length: usize) -> Result<Vec<u8>, PartProblem> {
        let mut out = vec![0u8; length];
        for slot in &mut out {
            *slot = self.byte()?;
        }
        Ok(out)
    }

    fn u16(&mut self) -> Result<u16, PartProblem> {
        Ok(u16::from_le_bytes([self.byte()?, self.byte()?]))
    }

    fn u32(&mut self) -> Result<u32, PartProblem> {
        let mut b = [0u8; 4];
        for slot in &mut b {
            *slot = self.byte()?;
        }
        Ok(u32::from_le_bytes(b))
    }

    #[inline]
    fn i128(&mut self) -> Result<i128, PartProblem> {
        self.u128().map(unzigzag)
    }

    #[inline]
    fn u128(&mut self) -> Result<u128, PartProblem> {
        read_varint(|| self.byte())?
            .ok_or_else(|| PartProblem::Corrupt("an over-long number".into()))
    }

    /// CRC-32 of every byte handed out so far.
    fn checksum(&mut self) -> u32 {
        self.hasher.update(&self.buffer[self.hashed..self.position]);
        self.hashed = self.position;
        self.hasher.clone().finalize()
    }
}

#[cfg(test)]
mod tests;
