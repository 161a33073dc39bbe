//! Stanford PLY: ASCII, binary_little_endian and binary_big_endian.
//!
//! Read from the `vertex` element: `x y z` (required), `nx ny nz` (optional), texture coordinates
//! as `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t` (optional), all of any scalar
//! type. From the `face` element: the list `vertex_indices` (or `vertex_index`) with any integer
//! count and index types; polygons are fan-triangulated. Every other element and property is
//! skipped, in all three encodings.
//!
//! The parser never trusts a count from the file: before anything is allocated, the header's
//! element counts are checked against the bytes that follow it (each element needs a known minimum
//! number of bytes), and each binary list's length against the bytes left.
//!
//! ASCII data is read one element per line, so a line with too few or too many values is an error
//! at that line rather than a silent misalignment of everything after it. Large ASCII bodies are
//! read in runs of lines on several threads (`parallel`), with the same result.

use std::path::Path;

mod body;
mod header;
mod parallel;
#[cfg(test)]
mod tests;

use super::{MeshError, RawMesh};
use body::{read_body, AsciiSource, BinarySource};
use header::{parse_header, Encoding, Layout};

pub(super) fn parse_ply(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let header = parse_header(bytes, path)?;
    let layout = Layout::new(&header, bytes.len(), path)?;
    match header.encoding {
        Encoding::Ascii => {
            if parallel::worth_it(&header, &layout) {
                let lines = parallel::LINES_PER_RUN;
                if let Some(raw) = parallel::read_ascii_body(bytes, &header, &layout, path, lines) {
                    return Ok(raw);
                }
            }
            let mut source = AsciiSource {
                data: bytes,
                position: header.data_offset,
                line: header.line_count,
                rest_of_line: &[],
            };
            read_body(&mut source, &header, &layout, path)
        }
        Encoding::Binary { big_endian } => {
            let mut source = BinarySource {
                data: bytes,
                position: header.data_offset,
                big_endian,
            };
            read_body(&mut source, &header, &layout, path)
        }
    }
}
