//! Mesh primitives to [`TriangleMesh`]: triangles, strips and fans, indexed or not; positions,
//! normals (area-weighted when absent), `TEXCOORD_0`, `TANGENT` and `COLOR_0` (float or
//! normalised 8/16-bit, RGB or RGBA, kept per vertex as linear RGBA). Every accessor
//! is checked for its component type, dimensions and count before the crate's readers touch it,
//! every index against the vertex count and every position for finiteness.

use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use super::document::Document;
use super::GltfError;
use crate::geometry::mesh::TriangleMesh;
use crate::math::{Vec2, Vec3};
use crate::mesh_io::area_weighted_vertex_normals;

/// A primitive read from the file.
pub struct ReadPrimitive {
    /// Its triangles (degenerate ones dropped).
    pub mesh: TriangleMesh,
    /// Whether the primitive has `COLOR_0` (in `mesh.colors`).
    pub has_colors: bool,
    /// Triangles dropped because they had no area.
    pub degenerate: usize,
}

/// What a primitive is, when it is not triangles.
pub fn skipped_mode(mode: Mode) -> Option<&'static str> {
    match mode {
        Mode::Points => Some("points"),
        Mode::Lines => Some("lines"),
        Mode::LineLoop => Some("line loops"),
        Mode::LineStrip => Some("line strips"),
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => None,
    }
}

fn check_type(
    doc: &Document,
    accessor: &gltf::Accessor,
    key: &str,
    dims: &[Dimensions],
    types: &[DataType],
) -> Result<(), GltfError> {
    if !dims.contains(&accessor.dimensions()) || !types.contains(&accessor.data_type()) {
        return Err(doc.error(
            key,
            format!(
                "accessor {} is {:?} {:?}; expected {} of {}",
                accessor.index(),
                accessor.dimensions(),
                accessor.data_type(),
                dims.iter()
                    .map(|d| format!("{d:?}"))
                    .collect::<Vec<_>>()
                    .join("/"),
                types
                    .iter()
                    .map(|d| format!("{d:?}"))
                    .collect::<Vec<_>>()
                    .join("/"),
            ),
        ));
    }
    Ok(())
}

/// Reads primitive `p` of mesh `mesh_index` (its key is `meshes[m].primitives[p]`).
pub fn read_primitive(
    doc: &Document,
    primitive: &gltf::Primitive,
    key: &str,
) -> Result<ReadPrimitive, GltfError> {
    let attr = |name: &str| format!("{key}.attributes.{name}");
    let Some(pos_acc) = primitive.get(&gltf::Semantic::Positions) else {
        return Err(doc.error(attr("POSITION"), "is missing"));
    };
    check_type(
        doc,
        &pos_acc,
        &attr("POSITION"),
        &[Dimensions::Vec3],
        &[DataType::F32],
    )?;
    let n = pos_acc.count();
    if n > u32::MAX as usize {
        return Err(doc.error(attr("POSITION"), "has more than 2³² vertices"));
    }
    for (semantic, accessor) in primitive.attributes() {
        if accessor.count() != n {
            return Err(doc.error(
                attr(&semantic.to_string()),
                format!("has {} elements but POSITION has {n}", accessor.count()),
            ));
        }
    }
    let reader = primitive.reader(doc.buffer_data());
    let unreadable = |k: String| doc.error(k, "cannot be read from its buffer view");
    let positions: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| unreadable(attr("POSITION")))?
        .map(Vec3::from_array)
        .collect();
    if positions.len() != n {
        return Err(unreadable(attr("POSITION")));
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(doc.error(
            attr("POSITION"),
            format!("vertex {i} is not finite: {:?}", positions[i].to_array()),
        ));
    }
    let normals = match primitive.get(&gltf::Semantic::Normals) {
        Some(acc) => {
            check_type(
                doc,
                &acc,
                &attr("NORMAL"),
                &[Dimensions::Vec3],
                &[DataType::F32],
            )?;
            let v: Vec<Vec3> = reader
                .read_normals()
                .ok_or_else(|| unreadable(attr("NORMAL")))?
                .map(|a| Vec3::from_array(a).normalize_or_zero())
                .collect();
            if v.len() != n || v.iter().any(|x| !x.is_finite()) {
                return Err(doc.error(attr("NORMAL"), "has non-finite or missing normals"));
            }
            Some(v)
        }
        None => None,
    };
    let uvs = match primitive.get(&gltf::Semantic::TexCoords(0)) {
        Some(acc) => {
            check_type(
                doc,
                &acc,
                &attr("TEXCOORD_0"),
                &[Dimensions::Vec2],
                &[DataType::F32, DataType::U8, DataType::U16],
            )?;
            let v: Vec<Vec2> = reader
                .read_tex_coords(0)
                .ok_or_else(|| unreadable(attr("TEXCOORD_0")))?
                .into_f32()
                .map(Vec2::from_array)
                .collect();
            if v.len() != n || v.iter().any(|x| !x.is_finite()) {
                return Err(doc.error(attr("TEXCOORD_0"), "has non-finite or missing values"));
            }
            Some(v)
        }
        None => None,
    };
    let colors = match primitive.get(&gltf::Semantic::Colors(0)) {
        Some(acc) => {
            check_type(
                doc,
                &acc,
                &attr("COLOR_0"),
                &[Dimensions::Vec3, Dimensions::Vec4],
                &[DataType::F32, DataType::U8, DataType::U16],
            )?;
            // the crate turns normalised integers into [0, 1] and RGB into alpha 1
            let v: Vec<[f32; 4]> = reader
                .read_colors(0)
                .ok_or_else(|| unreadable(attr("COLOR_0")))?
                .into_rgba_f32()
                .collect();
            if v.len() != n || v.iter().any(|c| !c.iter().all(|x| x.is_finite())) {
                return Err(doc.error(attr("COLOR_0"), "has non-finite or missing colours"));
            }
            Some(v)
        }
        None => None,
    };
    let tangents = match primitive.get(&gltf::Semantic::Tangents) {
        Some(acc) => {
            check_type(
                doc,
                &acc,
                &attr("TANGENT"),
                &[Dimensions::Vec4],
                &[DataType::F32],
            )?;
            let v: Vec<[f32; 4]> = reader
                .read_tangents()
                .ok_or_else(|| unreadable(attr("TANGENT")))?
                .map(|[x, y, z, w]| {
                    let t = Vec3::new(x, y, z).normalize_or_zero();
                    [t.x, t.y, t.z, if w < 0.0 { -1.0 } else { 1.0 }]
                })
                .collect();
            if v.len() != n || v.iter().any(|c| !c.iter().all(|x| x.is_finite())) {
                return Err(doc.error(attr("TANGENT"), "has non-finite or missing tangents"));
            }
            Some(v)
        }
        None => None,
    };
    let indices: Vec<u32> = match primitive.indices() {
        Some(acc) => {
            let k = format!("{key}.indices");
            check_type(
                doc,
                &acc,
                &k,
                &[Dimensions::Scalar],
                &[DataType::U8, DataType::U16, DataType::U32],
            )?;
            let v: Vec<u32> = reader
                .read_indices()
                .ok_or_else(|| unreadable(k.clone()))?
                .into_u32()
                .collect();
            if let Some(bad) = v.iter().find(|&&i| i as usize >= n) {
                return Err(doc.error(k, format!("index {bad} is out of range for {n} vertices")));
            }
            v
        }
        None => (0..n as u32).collect(),
    };
    let triangles = assemble(primitive.mode(), &indices);
    let before = triangles.len();
    let triangles: Vec<[u32; 3]> = triangles
        .into_iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            (b - a).cross(c - a).length_squared() > 0.0
        })
        .collect();
    let degenerate = before - triangles.len();
    let normals = normals.or_else(|| Some(area_weighted_vertex_normals(&positions, &triangles)));
    let has_colors = colors.is_some();
    Ok(ReadPrimitive {
        mesh: TriangleMesh {
            colors,
            tangents,
            positions,
            normals,
            uvs,
            triangles,
        },
        has_colors,
        degenerate,
    })
}

/// Index triples of a triangle list, strip or fan (strips alternate their winding back).
fn assemble(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i + 1], idx[i], idx[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .map(|i| [idx[0], idx[i], idx[i + 1]])
            .collect(),
        _ => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_a_consistent_winding() {
        // a quad 0-1-2-3 as a strip (0,1,2,3) and as a fan (0,1,2,3): two triangles each
        assert_eq!(
            assemble(Mode::TriangleStrip, &[0, 1, 2, 3]),
            vec![[0, 1, 2], [2, 1, 3]]
        );
        assert_eq!(
            assemble(Mode::TriangleFan, &[0, 1, 2, 3]),
            vec![[0, 1, 2], [0, 2, 3]]
        );
        assert_eq!(assemble(Mode::Triangles, &[0, 1, 2, 3]), vec![[0, 1, 2]]);
        assert!(assemble(Mode::TriangleStrip, &[0, 1]).is_empty());
        assert!(assemble(Mode::TriangleFan, &[]).is_empty());
    }
}
