//! ASCII PLY bodies read on several threads.
//!
//! Turning text into numbers is most of an ASCII PLY's load time (the dragon: 33.8 MB, 1.3 million
//! lines). One instance is one line, so the vertex and face elements are cut into runs of whole
//! lines by a serial scan that only finds line ends (the same line walk the serial reader does),
//! each run is read by the serial element readers of [`super::body`] on its own, and the runs are
//! joined in order: the result is the one the serial reader gives.
//!
//! Only the clean path runs here. Anything unusual — a malformed or non-finite value, an index out
//! of range, a face with fewer than three vertices, data ending early — makes this give up
//! (`None`), and the caller reads the file again serially, which reports exactly what it always
//! reported. Such files are rare, and they pay the read twice.

use std::path::Path;

use rayon::prelude::*;

use super::super::RawMesh;
use super::body::{read_faces, read_vertices, AsciiSource, ValueSource};
use super::header::{Element, Header, Layout};

/// Lines one thread reads at a time: long enough that a run costs far more than handing it out.
pub(super) const LINES_PER_RUN: u64 = 16_384;

/// True when the file's vertex and face elements are worth cutting into runs.
pub(super) fn worth_it(header: &Header, layout: &Layout) -> bool {
    let faces = layout
        .face
        .map_or(0, |(face, _)| header.elements[face].count);
    header.elements[layout.vertex_element].count + faces > 4 * LINES_PER_RUN
}

/// Reads an ASCII body like `read_body` over an [`AsciiSource`], the vertex and face elements in
/// runs of `lines_per_run` lines on the rayon pool; `None` when anything needs the serial reader's
/// error or warning (see the module documentation).
pub(super) fn read_ascii_body(
    bytes: &[u8],
    header: &Header,
    layout: &Layout,
    path: &Path,
    lines_per_run: u64,
) -> Option<RawMesh> {
    let mut source = AsciiSource {
        data: bytes,
        position: header.data_offset,
        line: header.line_count,
        rest_of_line: &[],
    };
    let vertex_count = header.elements[layout.vertex_element].count;
    let mut raw = RawMesh::default();
    for (element_index, element) in header.elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue; // occupies no data
        }
        let face_list = layout
            .face
            .filter(|(face, _)| *face == element_index)
            .map(|(_, list)| list);
        if element_index != layout.vertex_element && face_list.is_none() {
            source.skip_element(element).ok()?;
            continue;
        }
        let runs = split_into_runs(&mut source, element.count, lines_per_run)?;
        let parts: Vec<Option<RawMesh>> = runs
            .into_par_iter()
            .with_max_len(1)
            .map(|(mut run, count)| {
                let piece = Element {
                    count,
                    ..element.clone()
                };
                let mut part = RawMesh::default();
                match face_list {
                    None => read_vertices(&mut run, &piece, layout, path, &mut part).ok()?,
                    Some(list) => {
                        let layout = Layout {
                            triangle_reserve: count as usize,
                            ..layout.clone()
                        };
                        read_faces(
                            &mut run,
                            &piece,
                            list,
                            vertex_count,
                            &layout,
                            path,
                            &mut part,
                        )
                        .ok()?;
                    }
                }
                // A warning counts over the whole element; the serial reader words it.
                part.warnings.is_empty().then_some(part)
            })
            .collect();
        match face_list {
            None => join_vertices(&mut raw, parts, layout, vertex_count as usize)?,
            Some(_) => {
                raw.triangles.reserve(layout.triangle_reserve);
                for part in parts {
                    raw.triangles.extend_from_slice(&part?.triangles);
                }
            }
        }
    }
    if let Some(note) = source.trailing_data() {
        raw.warnings.push(format!("{}: {note}", path.display()));
    }
    Some(raw)
}

/// Cuts the next `count` instances (non-blank lines) into runs of at most `lines_per_run`, each a
/// source positioned at its first line and numbered as the serial reader would number it; moves
/// `source` past them. `None` when the lines run out (the serial reader reports where).
fn split_into_runs<'a>(
    source: &mut AsciiSource<'a>,
    count: u64,
    lines_per_run: u64,
) -> Option<Vec<(AsciiSource<'a>, u64)>> {
    let mut runs = Vec::with_capacity(count.div_ceil(lines_per_run.max(1)) as usize);
    let mut left = count;
    while left > 0 {
        let lines = left.min(lines_per_run.max(1));
        runs.push((
            AsciiSource {
                data: source.data,
                position: source.position,
                line: source.line,
                rest_of_line: &[],
            },
            lines,
        ));
        for _ in 0..lines {
            source.next_nonblank_line()?;
        }
        left -= lines;
    }
    source.rest_of_line = &[];
    Some(runs)
}

/// Appends the vertex runs to `raw` in order, with normals and texture coordinates if the file has
/// them.
fn join_vertices(
    raw: &mut RawMesh,
    parts: Vec<Option<RawMesh>>,
    layout: &Layout,
    count: usize,
) -> Option<()> {
    raw.positions.reserve(count);
    let mut normals = Vec::with_capacity(if layout.has_normals { count } else { 0 });
    let mut uvs = Vec::with_capacity(if layout.has_uvs { count } else { 0 });
    for part in parts {
        let part = part?;
        raw.positions.extend_from_slice(&part.positions);
        if let Some(part_normals) = &part.normals {
            normals.extend_from_slice(part_normals);
        }
        if let Some(part_uvs) = &part.uvs {
            uvs.extend_from_slice(part_uvs);
        }
    }
    raw.normals = layout.has_normals.then_some(normals);
    raw.uvs = layout.has_uvs.then_some(uvs);
    Some(())
}

#[cfg(test)]
mod tests {
    use super::super::body::read_body;
    use super::super::header::parse_header;
    use super::*;

    /// An ASCII PLY with a skipped element before the vertices, normals and texture coordinates
    /// among extra properties, polygons of three to five corners, blank lines, and trailing lines.
    fn ascii_ply(
        vertices: usize,
        faces: usize,
        mangle: impl Fn(usize, String) -> String,
    ) -> Vec<u8> {
        let mut text = format!(
            "ply\nformat ascii 1.0\ncomment made by a test\nelement camera 2\nproperty float f\n\
             property list uchar int ids\nelement vertex {vertices}\nproperty float x\n\
             property double y\nproperty float confidence\nproperty float z\nproperty float nx\n\
             property float ny\nproperty float nz\nproperty float s\nproperty float t\n\
             element face {faces}\nproperty uchar flags\nproperty list uchar uint vertex_indices\n\
             end_header\n1.5 2 7 8\n\n-3 0\n"
        );
        let mut line = 0;
        let mut push = |text: &mut String, content: String| {
            text.push_str(&mangle(line, content));
            text.push('\n');
            line += 1;
            if line % 97 == 0 {
                text.push_str("   \n");
            }
        };
        for i in 0..vertices {
            let f = i as f32;
            push(
                &mut text,
                format!(
                    "{} {} 0.5 {} 0 {} 1 {} {}",
                    f * 0.37,
                    -(f as f64) / 3.0,
                    (f * 0.011).sin(),
                    f * 1e-7,
                    (f * 0.1).fract(),
                    1.0 / (f + 1.0)
                ),
            );
        }
        for i in 0..faces {
            let corners = 3 + i % 3;
            let indices: Vec<String> = (0..corners)
                .map(|k| ((i * 7 + k * 13) % vertices).to_string())
                .collect();
            push(
                &mut text,
                format!("{} {corners} {}", i % 4, indices.join(" ")),
            );
        }
        text.push_str("trailing line\n\nanother\n");
        text.into_bytes()
    }

    fn read_both(bytes: &[u8], lines_per_run: u64) -> (String, Option<String>) {
        let path = Path::new("test.ply");
        let header = parse_header(bytes, path).unwrap();
        let layout = Layout::new(&header, bytes.len(), path).unwrap();
        let mut source = AsciiSource {
            data: bytes,
            position: header.data_offset,
            line: header.line_count,
            rest_of_line: &[],
        };
        let serial = match read_body(&mut source, &header, &layout, path) {
            Ok(raw) => format!("{raw:?}"),
            Err(error) => error.to_string(),
        };
        let parallel = read_ascii_body(bytes, &header, &layout, path, lines_per_run)
            .map(|raw| format!("{raw:?}"));
        (serial, parallel)
    }

    #[test]
    fn runs_of_any_length_read_what_the_serial_reader_reads() {
        let bytes = ascii_ply(500, 700, |_, line| line);
        for lines_per_run in [1, 3, 64, 499, 500, 501, 10_000] {
            let (serial, parallel) = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .unwrap()
                .install(|| read_both(&bytes, lines_per_run));
            assert!(
                serial.contains("warnings: [\"test.ply: ignored 2 lines after the last element\"]")
            );
            assert_eq!(parallel.as_ref(), Some(&serial), "runs of {lines_per_run}");
        }
    }

    /// Rewrites data line `i` (vertex lines first, then face lines) of a test file.
    type Mangle = dyn Fn(usize, String) -> String;

    /// Whatever the serial reader reports an error or a warning for, the runs give up on, so the
    /// serial reader's words are the ones the user sees.
    #[test]
    fn anything_the_serial_reader_would_report_is_left_to_it() {
        let cases: [(&str, Box<Mangle>); 5] = [
            (
                "malformed value",
                Box::new(|i, l| {
                    if i == 250 {
                        l.replacen("0.5", "0.5x", 1)
                    } else {
                        l
                    }
                }),
            ),
            (
                "too many values",
                Box::new(|i, l| if i == 10 { l + " 9" } else { l }),
            ),
            (
                "index out of range",
                Box::new(|i, l| if i == 900 { "0 3 0 1 500".into() } else { l }),
            ),
            (
                "short face",
                Box::new(|i, l| if i == 1100 { "0 2 0 1".into() } else { l }),
            ),
            (
                "non-finite",
                Box::new(|i, l| {
                    if i == 3 {
                        format!("inf {}", l.split_once(' ').unwrap().1)
                    } else {
                        l
                    }
                }),
            ),
        ];
        for (what, mangle) in cases {
            let bytes = ascii_ply(500, 700, mangle);
            let (serial, parallel) = read_both(&bytes, 64);
            assert_eq!(
                parallel, None,
                "{what}: the runs did not give up ({serial})"
            );
        }
        // Data ending early.
        let mut bytes = ascii_ply(500, 700, |_, l| l);
        let end = bytes.len() - 2000;
        bytes.truncate(end);
        assert!(read_both(&bytes, 64).1.is_none());
    }

    /// End to end through `parse_ply` above the size where runs are used: a clean file gives the
    /// serial reader's mesh, a broken one its error.
    #[test]
    fn large_files_load_alike_and_fail_alike() {
        let path = Path::new("test.ply"); // the name `read_both` uses
        let vertices = 3 * LINES_PER_RUN as usize;
        let clean = ascii_ply(vertices, 2 * LINES_PER_RUN as usize, |_, l| l);
        let header = parse_header(&clean, path).unwrap();
        assert!(worth_it(
            &header,
            &Layout::new(&header, clean.len(), path).unwrap()
        ));
        let (serial, _) = read_both(&clean, LINES_PER_RUN);
        let loaded = super::super::parse_ply(&clean, path).unwrap();
        assert_eq!(format!("{loaded:?}"), serial);
        let broken = ascii_ply(vertices, 2 * LINES_PER_RUN as usize, |i, l| {
            if i == vertices + 20_000 {
                "1 3 0 1 x".into()
            } else {
                l
            }
        });
        let (serial, _) = read_both(&broken, LINES_PER_RUN);
        let error = super::super::parse_ply(&broken, path)
            .unwrap_err()
            .to_string();
        assert_eq!(error, serial);
        assert!(error.contains("line "), "{error}");
    }
}
