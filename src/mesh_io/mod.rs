//! Mesh files: Wavefront OBJ (with its MTL materials, [`mtl`]) and PLY (ASCII and binary, either
//! endianness), optionally gzipped.
//!
//! A scene reaches this module through a mesh geometry:
//!
//! ```toml
//! [geometry.bunny]
//! type = "mesh"
//! file = "../assets/bunny.ply"   # .obj, .ply, .obj.gz or .ply.gz
//! smooth = true                  # compute vertex normals when the file has none
//! ```
//!
//! [`load_mesh`] reads a file into one [`TriangleMesh`]: OBJ groups and objects are merged, quads and
//! polygons are fan-triangulated, degenerate triangles are skipped (counted in
//! [`LoadedMesh::degenerate_triangles_skipped`], with a warning). Every problem with the input is a
//! [`MeshError`] whose message names the file and the line (text formats) or byte offset (binary
//! PLY); no input makes the loader panic or allocate more than the file's size justifies. An OBJ
//! file's `usemtl` groups are recorded per triangle ([`LoadedMesh::materials`]);
//! [`LoadedMesh::split_by_material`] makes one mesh of each.
//!
//! Normals: normals given by the file are normalised and kept (interpolated by the shading code).
//! If any of them is NaN, infinite or zero-length, the file's normals are discarded and area-weighted
//! vertex normals are recomputed from the faces, with a warning. Without normals in the file,
//! [`LoadOptions::smooth`] decides between computed vertex normals and none (flat shading with the
//! geometric normal). Texture coordinates are kept as given.
//!
//! Gzip is recognised by its magic bytes, so `.gz` files and mislabelled ones both work; line numbers
//! and byte offsets then refer to the decompressed data.

pub mod mtl;
mod obj;
mod ply;
mod split;

pub use split::MaterialUse;

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::geometry::TriangleMesh;
use crate::math::{Vec2, Vec3};

/// The largest mesh file, after decompression, that [`load_mesh`] reads (4 GiB): a guard against
/// gzip bombs and runaway memory use. Larger inputs give [`MeshError::FileTooLarge`].
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// How [`load_mesh`] treats the file's contents.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Compute area-weighted per-vertex normals when the file has none (smooth shading). Files
    /// that carry normals keep them whatever this says.
    pub smooth: bool,
}

/// A mesh read from a file, with what the loader had to repair on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedMesh {
    /// The triangles, ready to build an acceleration structure over.
    pub mesh: TriangleMesh,
    /// Triangles left out because they had zero area or repeated a vertex index.
    pub degenerate_triangles_skipped: usize,
    /// Human-readable notes about repaired or ignored input, each naming the file.
    pub warnings: Vec<String>,
    /// The OBJ file's `mtllib` and `usemtl` statements, when it has any (`None` for PLY).
    pub materials: Option<MaterialUse>,
}

/// The file formats [`parse_mesh`] understands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ text.
    Obj,
    /// Stanford PLY, ASCII or binary.
    Ply,
}

impl MeshFormat {
    /// The format named by a path's extension (`.obj`, `.ply`, either followed by `.gz`; any case).
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        if name.ends_with(".obj") {
            Some(MeshFormat::Obj)
        } else if name.ends_with(".ply") {
            Some(MeshFormat::Ply)
        } else {
            None
        }
    }
}

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshLocation {
    /// A 1-based line number (OBJ, PLY headers, ASCII PLY data).
    Line(usize),
    /// A 0-based byte offset (binary PLY data).
    ByteOffset(u64),
}

impl fmt::Display for MeshLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshLocation::Line(line) => write!(f, "line {line}"),
            MeshLocation::ByteOffset(offset) => write!(f, "byte offset {offset}"),
        }
    }
}

/// Why a mesh file could not be loaded. Every message starts with the file's path and, where the
/// problem sits at one place, the line or byte offset.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be opened or read (missing, a directory, no permission, I/O failure).
    #[error("{}: cannot read mesh file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The gzip stream is corrupt or ends early.
    #[error("{}: corrupt or truncated gzip data: {source}", path.display())]
    Gzip {
        /// The file.
        path: PathBuf,
        /// What the decompressor said.
        #[source]
        source: std::io::Error,
    },
    /// The file, after decompression, exceeds [`MAX_FILE_BYTES`].
    #[error("{}: file is larger than the limit of {limit} bytes", path.display())]
    FileTooLarge {
        /// The file.
        path: PathBuf,
        /// The limit that was exceeded.
        limit: u64,
    },
    /// The extension is not one of `.obj`, `.ply`, `.obj.gz`, `.ply.gz`.
    #[error("{}: unsupported mesh format (expected .obj, .ply, .obj.gz or .ply.gz)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// A line or value that does not follow the format.
    #[error("{}: {location}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where.
        location: MeshLocation,
        /// What is wrong.
        message: String,
    },
    /// A malformed PLY header.
    #[error("{}: line {line}: PLY header: {message}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// The header line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Valid input that glint does not support (a PLY encoding or property type).
    #[error("{}: {location}: unsupported: {message}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Where.
        location: MeshLocation,
        /// What is not supported.
        message: String,
    },
    /// A face refers to a vertex (or texture coordinate, or normal) that does not exist.
    #[error("{}: {location}: {kind} index {index} is out of range ({kind} count {count})", path.display())]
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// Where the index is.
        location: MeshLocation,
        /// `"vertex"`, `"texture coordinate"` or `"normal"`.
        kind: &'static str,
        /// The index as written in the file.
        index: i64,
        /// How many entries of that kind the index could refer to.
        count: u64,
    },
    /// A coordinate is NaN or infinite.
    #[error("{}: {location}: {what} is not finite ({value})", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Where.
        location: MeshLocation,
        /// Which value, e.g. `"vertex 3 position"`.
        what: String,
        /// The value as read.
        value: String,
    },
    /// The data ends before everything the header announced was read.
    #[error("{}: {location}: file ends early: {message}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where the data ran out.
        location: MeshLocation,
        /// What was being read.
        message: String,
    },
    /// The header claims more elements than the file could hold (or than 32-bit indices address).
    #[error("{}: line {line}: header claims {claimed} {element} elements, {reason}", path.display())]
    TooManyElements {
        /// The file.
        path: PathBuf,
        /// The header line declaring the element.
        line: usize,
        /// The element's name.
        element: String,
        /// The claimed count.
        claimed: u64,
        /// Why that cannot be.
        reason: String,
    },
    /// A problem of the file as a whole, not of one place in it (e.g. a limit exceeded).
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// After skipping degenerate faces nothing is left to render.
    #[error("{}: mesh has no triangles: {reason}", path.display())]
    EmptyMesh {
        /// The file.
        path: PathBuf,
        /// Why (no faces at all, or all of them degenerate).
        reason: String,
    },
}

/// Loads the mesh at `path`, choosing the parser by extension (`.obj`, `.ply`, `.obj.gz`,
/// `.ply.gz`).
pub fn load_mesh(path: &Path, options: &LoadOptions) -> Result<LoadedMesh, MeshError> {
    let format = MeshFormat::from_path(path).ok_or_else(|| MeshError::UnsupportedFormat {
        path: path.to_path_buf(),
    })?;
    let bytes = read_file_bytes(path)?;
    parse_mesh(&bytes, format, path, options)
}

/// Parses mesh file contents already in memory (gzip recognised by its magic bytes); `path` is used
/// only in messages. This is what [`load_mesh`] does after reading the file, exposed for fuzzing and
/// for meshes that do not come from disk.
pub fn parse_mesh(
    bytes: &[u8],
    format: MeshFormat,
    path: &Path,
    options: &LoadOptions,
) -> Result<LoadedMesh, MeshError> {
    let decompressed;
    let bytes = if is_gzip(bytes) {
        decompressed = gunzip(bytes, path)?;
        &decompressed[..]
    } else {
        bytes
    };
    let raw = match format {
        MeshFormat::Obj => obj::parse_obj(bytes, path)?,
        MeshFormat::Ply => ply::parse_ply(bytes, path)?,
    };
    finish_mesh(raw, path, options)
}

/// Area-weighted vertex normals: each vertex gets the normalised sum of the (unnormalised) geometric
/// normals `(p1 − p0) × (p2 − p0)` of the triangles around it, so large faces count more than slivers.
///
/// A vertex whose sum cancels to zero takes the normal of its first non-degenerate triangle; a
/// vertex used by no such triangle gets +Z. Every result has unit length.
pub fn area_weighted_vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    // f64 sums keep the weighting exact enough on meshes with millions of faces.
    let mut sums = vec![glam::DVec3::ZERO; positions.len()];
    let face_normal = |triangle: &[u32; 3]| {
        let [a, b, c] = triangle.map(|index| positions[index as usize].as_dvec3());
        (b - a).cross(c - a)
    };
    for triangle in triangles {
        let normal = face_normal(triangle);
        for &index in triangle {
            sums[index as usize] += normal;
        }
    }
    let mut normals: Vec<Vec3> = sums
        .iter()
        .map(|sum| sum.try_normalize().unwrap_or(glam::DVec3::ZERO).as_vec3())
        .collect();
    if normals.contains(&Vec3::ZERO) {
        for triangle in triangles {
            if let Some(normal) = face_normal(triangle).try_normalize() {
                for &index in triangle {
                    if normals[index as usize] == Vec3::ZERO {
                        normals[index as usize] = normal.as_vec3();
                    }
                }
            }
        }
        for normal in normals.iter_mut().filter(|normal| **normal == Vec3::ZERO) {
            *normal = Vec3::Z;
        }
    }
    normals
}

/// What a format parser hands to the shared post-processing: indices checked, coordinates finite,
/// file normals not yet validated, degenerate triangles still present.
#[derive(Debug, Default)]
struct RawMesh {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    triangles: Vec<[u32; 3]>,
    warnings: Vec<String>,
    /// OBJ `mtllib`/`usemtl`; `triangle_material` runs beside `triangles`.
    materials: Option<MaterialUse>,
}

fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

fn read_file_bytes(path: &Path) -> Result<Vec<u8>, MeshError> {
    let io_error = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io_error)?;
    let mut bytes = Vec::new();
    // Reading one byte past the limit tells "exactly at the limit" from "over it" without trusting
    // the size in the metadata (which special files do not have).
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io_error)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(MeshError::FileTooLarge {
            path: path.to_path_buf(),
            limit: MAX_FILE_BYTES,
        });
    }
    Ok(bytes)
}

fn gunzip(bytes: &[u8], path: &Path) -> Result<Vec<u8>, MeshError> {
    let mut decompressed = Vec::new();
    flate2::read::MultiGzDecoder::new(bytes)
        .take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut decompressed)
        .map_err(|source| MeshError::Gzip {
            path: path.to_path_buf(),
            source,
        })?;
    if decompressed.len() as u64 > MAX_FILE_BYTES {
        return Err(MeshError::FileTooLarge {
            path: path.to_path_buf(),
            limit: MAX_FILE_BYTES,
        });
    }
    Ok(decompressed)
}

/// True for triangles that can never be hit: a repeated index or exactly zero area.
fn is_degenerate(positions: &[Vec3], triangle: &[u32; 3]) -> bool {
    let [i0, i1, i2] = *triangle;
    if i0 == i1 || i1 == i2 || i0 == i2 {
        return true;
    }
    // In f64 the cross product of f32 inputs neither underflows for tiny triangles nor rounds a
    // thin but real triangle to zero.
    let [a, b, c] = triangle.map(|index| positions[index as usize].as_dvec3());
    (b - a).cross(c - a) == glam::DVec3::ZERO
}

/// Shared by both formats: skips degenerate triangles, validates and normalises the file's normals
/// (or computes them), and refuses an empty result.
fn finish_mesh(
    mut raw: RawMesh,
    path: &Path,
    options: &LoadOptions,
) -> Result<LoadedMesh, MeshError> {
    let triangles_in_file = raw.triangles.len();
    let positions = &raw.positions;
    if let Some(materials) = raw
        .materials
        .as_mut()
        .filter(|m| !m.triangle_material.is_empty())
    {
        let keep: Vec<bool> = raw
            .triangles
            .iter()
            .map(|triangle| !is_degenerate(positions, triangle))
            .collect();
        let mut flags = keep.iter();
        materials
            .triangle_material
            .retain(|_| *flags.next().expect("one flag per triangle"));
        let mut flags = keep.iter();
        raw.triangles
            .retain(|_| *flags.next().expect("one flag per triangle"));
    } else {
        raw.triangles
            .retain(|triangle| !is_degenerate(positions, triangle));
    }
    let degenerate_triangles_skipped = triangles_in_file - raw.triangles.len();
    if raw.triangles.is_empty() {
        let reason = if triangles_in_file == 0 {
            "the file contains no faces with three or more vertices".to_string()
        } else {
            format!("all {triangles_in_file} triangles are degenerate")
        };
        return Err(MeshError::EmptyMesh {
            path: path.to_path_buf(),
            reason,
        });
    }
    if degenerate_triangles_skipped > 0 {
        raw.warnings.push(format!(
            "{}: skipped {degenerate_triangles_skipped} degenerate triangles (zero area or a \
             repeated vertex) of {triangles_in_file}",
            path.display()
        ));
    }

    let normals = match raw.normals.take() {
        Some(mut normals) => {
            let bad_normals = normals
                .iter()
                .filter(|normal| !normal.is_finite() || normal.length_squared() == 0.0)
                .count();
            if bad_normals == 0 {
                for normal in &mut normals {
                    // Tiny but nonzero normals can square to subnormal or zero lengths in f32;
                    // normalising in f64 keeps them.
                    *normal = normal.as_dvec3().normalize().as_vec3();
                }
                Some(normals)
            } else {
                raw.warnings.push(format!(
                    "{}: {bad_normals} vertex normals in the file are NaN, infinite or zero; all \
                     vertex normals were recomputed from the faces",
                    path.display()
                ));
                Some(area_weighted_vertex_normals(&raw.positions, &raw.triangles))
            }
        }
        None if options.smooth => {
            Some(area_weighted_vertex_normals(&raw.positions, &raw.triangles))
        }
        None => None,
    };

    Ok(LoadedMesh {
        mesh: TriangleMesh {
            colors: None,
            tangents: None,
            positions: raw.positions,
            normals,
            uvs: raw.uvs,
            triangles: raw.triangles,
        },
        degenerate_triangles_skipped,
        warnings: raw.warnings,
        materials: raw.materials,
    })
}

/// Helpers shared by the format parsers' tests.
#[cfg(test)]
mod test_support {
    use super::*;

    /// Writes `contents` to a fresh temporary directory under `name` and loads it.
    pub fn load_bytes(
        name: &str,
        contents: &[u8],
        options: &LoadOptions,
    ) -> Result<LoadedMesh, MeshError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        std::fs::write(&path, contents).unwrap();
        load_mesh(&path, options)
    }

    /// Loads and unwraps, for inputs that must succeed.
    pub fn load_ok(name: &str, contents: &[u8]) -> LoadedMesh {
        load_bytes(name, contents, &LoadOptions::default())
            .unwrap_or_else(|error| panic!("{name} should load: {error}"))
    }

    /// Loads input that must fail and returns the message, checking that it names the file.
    pub fn load_err(name: &str, contents: &[u8]) -> String {
        match load_bytes(name, contents, &LoadOptions::default()) {
            Ok(mesh) => panic!("{name} should fail but loaded {mesh:?}"),
            Err(error) => {
                let message = error.to_string();
                assert!(
                    message.contains(name),
                    "message does not name the file: {message}"
                );
                message
            }
        }
    }

    pub fn gzip(bytes: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        encoder.write_all(bytes).unwrap();
        encoder.finish().unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::*;
    use super::*;

    /// The regular octahedron with vertices on the axes, wound outward.
    fn octahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let positions = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let mut triangles = Vec::new();
        for (x, y, z) in [
            (0, 2, 4),
            (2, 1, 4),
            (1, 3, 4),
            (3, 0, 4),
            (2, 0, 5),
            (1, 2, 5),
            (3, 1, 5),
            (0, 3, 5),
        ] {
            triangles.push([x, y, z]);
        }
        (positions, triangles)
    }

    #[test]
    fn octahedron_vertex_normals_are_the_axes() {
        let (positions, triangles) = octahedron();
        // Every triangle's geometric normal points away from the origin.
        for triangle in &triangles {
            let [a, b, c] = triangle.map(|index| positions[index as usize]);
            assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
        }
        let normals = area_weighted_vertex_normals(&positions, &triangles);
        for (normal, position) in normals.iter().zip(&positions) {
            assert!(
                (*normal - *position).length() < 1e-6,
                "{normal} vs {position}"
            );
        }
    }

    #[test]
    fn area_weighting_favours_the_larger_face() {
        // Two triangles sharing vertex 0: a big one in the xy-plane (normal +Z, area 2) and a
        // small one in the xz-plane (normal −Y, area 1/2); their normals weigh 4 : 1 at vertex 0.
        let positions = vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let triangles = vec![[0, 1, 2], [0, 3, 4]];
        let normals = area_weighted_vertex_normals(&positions, &triangles);
        // Cross products: (2,0,0)×(0,2,0) = (0,0,4); (1,0,0)×(0,0,1) = (0,−1,0).
        let expected = Vec3::new(0.0, -1.0, 4.0).normalize();
        assert!((normals[0] - expected).length() < 1e-6);
        assert!((normals[1] - Vec3::Z).length() < 1e-6);
        assert!((normals[4] + Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn cancelling_and_unused_vertices_still_get_unit_normals() {
        // The same triangle twice with opposite winding: sums cancel at every vertex.
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::splat(5.0)];
        let triangles = vec![[0, 1, 2], [0, 2, 1]];
        let normals = area_weighted_vertex_normals(&positions, &triangles);
        assert_eq!(&normals[..3], &[Vec3::Z; 3]);
        assert_eq!(normals[3], Vec3::Z);
        for normal in normals {
            assert!((normal.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn degenerate_detection() {
        let positions = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::X * 2.0,
            Vec3::splat(1e-20),
        ];
        assert!(!is_degenerate(&positions, &[0, 1, 2]));
        assert!(is_degenerate(&positions, &[0, 1, 1]));
        assert!(is_degenerate(&positions, &[0, 1, 3]), "collinear");
        // A tiny triangle is not degenerate (its f32 cross product would underflow to zero).
        let tiny = vec![
            Vec3::ZERO,
            Vec3::new(1e-25, 0.0, 0.0),
            Vec3::new(0.0, 1e-25, 0.0),
        ];
        assert!(!is_degenerate(&tiny, &[0, 1, 2]));
    }

    #[test]
    fn format_from_extension() {
        assert_eq!(
            MeshFormat::from_path(Path::new("a/b.OBJ")),
            Some(MeshFormat::Obj)
        );
        assert_eq!(
            MeshFormat::from_path(Path::new("x.ply.gz")),
            Some(MeshFormat::Ply)
        );
        assert_eq!(
            MeshFormat::from_path(Path::new("x.obj.gz")),
            Some(MeshFormat::Obj)
        );
        assert_eq!(MeshFormat::from_path(Path::new("x.gz")), None);
        assert_eq!(MeshFormat::from_path(Path::new("x.stl")), None);
    }

    #[test]
    fn missing_file_names_the_file() {
        let error = load_mesh(
            Path::new("/nonexistent/dir/ghost.ply"),
            &LoadOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(error, MeshError::Io { .. }));
        let message = error.to_string();
        assert!(message.contains("/nonexistent/dir/ghost.ply"), "{message}");
        assert!(message.contains("cannot read"), "{message}");
    }

    #[test]
    fn directory_is_an_io_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("folder.obj");
        std::fs::create_dir(&path).unwrap();
        let error = load_mesh(&path, &LoadOptions::default()).unwrap_err();
        assert!(matches!(error, MeshError::Io { .. }), "{error}");
    }

    #[test]
    fn unsupported_extension() {
        let message = load_err("model.stl", b"solid x\nendsolid x\n");
        assert!(message.contains("unsupported mesh format"), "{message}");
    }

    #[test]
    fn corrupt_gzip_is_reported() {
        let mut data = gzip(b"ply\nformat ascii 1.0\nend_header\n");
        data.truncate(data.len() / 2);
        let message = load_err("broken.ply.gz", &data);
        assert!(message.contains("gzip"), "{message}");
    }

    #[test]
    fn degenerate_triangles_are_counted_and_warned() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n";
        let loaded = load_ok("degenerate.obj", obj);
        assert_eq!(loaded.mesh.triangles, vec![[0, 1, 2]]);
        assert_eq!(loaded.degenerate_triangles_skipped, 2);
        assert_eq!(loaded.warnings.len(), 1);
        assert!(loaded.warnings[0].contains("degenerate.obj"));
        assert!(loaded.warnings[0].contains("skipped 2 degenerate"));
    }

    #[test]
    fn all_degenerate_is_an_empty_mesh() {
        let message = load_err("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
        assert!(
            message.contains("all 1 triangles are degenerate"),
            "{message}"
        );
    }

    #[test]
    fn smooth_option_computes_normals_only_when_missing() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let flat = load_ok("flat.obj", obj);
        assert_eq!(flat.mesh.normals, None);
        let smooth = load_bytes("smooth.obj", obj, &LoadOptions { smooth: true }).unwrap();
        assert_eq!(smooth.mesh.normals, Some(vec![Vec3::Z; 3]));
    }

    #[test]
    fn file_normals_are_normalised_and_kept_even_when_smooth() {
        let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 3 4\nf 1//1 2//1 3//1\n";
        let loaded = load_bytes("normals.obj", obj, &LoadOptions { smooth: true }).unwrap();
        let expected = Vec3::new(0.0, 0.6, 0.8);
        for normal in loaded.mesh.normals.unwrap() {
            assert!((normal - expected).length() < 1e-6);
        }
    }

    #[test]
    fn nan_or_zero_file_normals_are_recomputed_with_a_warning() {
        for bad in ["nan 0 1", "0 0 0", "inf 0 0"] {
            let obj = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn {bad}\nf 1//1 2//1 3//2\n");
            let loaded = load_ok("badnormals.obj", obj.as_bytes());
            assert_eq!(loaded.mesh.normals, Some(vec![Vec3::Z; 3]), "{bad}");
            assert!(loaded.warnings[0].contains("badnormals.obj"));
            assert!(loaded.warnings[0].contains("recomputed"));
        }
    }

    /// Loads a fetched asset (see `scripts/fetch-assets.sh`), printing counts and the load time.
    fn load_asset(name: &str, options: &LoadOptions) -> LoadedMesh {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets")
            .join(name);
        assert!(
            path.exists(),
            "{} is missing: run scripts/fetch-assets.sh",
            path.display()
        );
        let start = std::time::Instant::now();
        let loaded = load_mesh(&path, options).unwrap();
        println!(
            "{name}: {} vertices, {} triangles, {} degenerate skipped, loaded in {:.3} s \
             (smooth = {})",
            loaded.mesh.positions.len(),
            loaded.mesh.triangles.len(),
            loaded.degenerate_triangles_skipped,
            start.elapsed().as_secs_f64(),
            options.smooth,
        );
        for warning in &loaded.warnings {
            println!("  warning: {warning}");
        }
        loaded
    }

    #[test]
    #[ignore = "needs scripts/fetch-assets.sh"]
    fn standard_assets_load_with_the_expected_counts() {
        let bunny = load_asset("bunny.ply", &LoadOptions { smooth: true });
        assert_eq!(bunny.mesh.positions.len(), 1839);
        assert_eq!(
            bunny.mesh.triangles.len() + bunny.degenerate_triangles_skipped,
            3674
        );
        let teapot = load_asset("teapot.ply", &LoadOptions { smooth: true });
        assert_eq!(teapot.mesh.positions.len(), 792);
        assert_eq!(
            teapot.mesh.triangles.len() + teapot.degenerate_triangles_skipped,
            992
        );
        let dragon = load_asset("dragon.ply.gz", &LoadOptions::default());
        assert_eq!(dragon.mesh.positions.len(), 437_645);
        // The header lists 871,414 faces, 108 of which are degenerate.
        assert_eq!(dragon.mesh.triangles.len(), 871_306);
        assert_eq!(dragon.degenerate_triangles_skipped, 108);
        let smooth_dragon = load_asset("dragon.ply.gz", &LoadOptions { smooth: true });
        assert_eq!(smooth_dragon.mesh.triangles, dragon.mesh.triangles);
    }

    #[test]
    fn octahedron_obj_with_smooth_normals() {
        let (positions, triangles) = octahedron();
        let mut obj = String::new();
        for p in &positions {
            obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
        }
        for t in &triangles {
            obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        let loaded = load_bytes("octa.obj", obj.as_bytes(), &LoadOptions { smooth: true }).unwrap();
        let mesh = loaded.mesh;
        let normals = mesh.normals.unwrap();
        assert_eq!(mesh.triangles.len(), 8);
        for (normal, position) in normals.iter().zip(&mesh.positions) {
            assert!(
                (*normal - *position).length() < 1e-6,
                "{normal} vs {position}"
            );
        }
    }
}
