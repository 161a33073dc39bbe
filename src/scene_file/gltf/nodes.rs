//! The node hierarchy of one glTF scene to glint geometry: each glTF mesh becomes one geometry
//! (a mesh, or a group of its primitives' meshes) that exists once however many nodes use it,
//! and each node that draws a mesh becomes an instance of it under the node's world transform
//! (TRS or matrix, composed down the hierarchy), one per `EXT_mesh_gpu_instancing` instance.
//!
//! glTF nodes form a tree (a node has at most one parent), so a nested glint group per node
//! would share nothing and only deepen every ray's traversal; the hierarchy is therefore
//! composed into world transforms here, and the instances, side by side, are returned as
//! [`super::Imported::instances`].

use std::collections::{BTreeMap, HashMap};

use glam::{Mat4, Quat};

use super::cameras::{read_camera, GltfCamera};
use super::document::Document;
use super::lights::read_light;
use super::materials::{map_material, read_material, AlphaCut};
use super::primitives::{read_primitive, skipped_mode};
use super::GltfError;
use crate::color::Color;
use crate::instance::Transform;
use crate::light::Light;
use crate::material::MaterialId;
use crate::math::Vec3;
use crate::scene::{GeometryDraft, GeometryId, Object, ObjectKind, SceneBuilder};

/// What the traversal found.
pub struct Traversal {
    /// Instances of meshes, in scene coordinates.
    pub instances: Vec<Object>,
    /// Cameras in node order.
    pub cameras: Vec<GltfCamera>,
    /// Lights in node order.
    pub lights: Vec<Light>,
    /// Bounding box of the instances, if any.
    pub bounds: Option<(Vec3, Vec3)>,
    /// Triangles stored (each mesh once) and triangles placed (per instance).
    pub triangles: (usize, usize),
}

struct MeshGeometry {
    id: GeometryId,
    lo: Vec3,
    hi: Vec3,
    triangles: usize,
}

/// Walks scene `scene_index` of `doc`, adding meshes and materials to `builder`.
pub fn traverse(
    doc: &mut Document,
    builder: &mut SceneBuilder,
    scene_index: usize,
) -> Result<Traversal, GltfError> {
    let mut meshes: HashMap<usize, Option<MeshGeometry>> = HashMap::new();
    let mut materials: HashMap<(Option<usize>, bool), Option<MaterialId>> = HashMap::new();
    let mut skipped: BTreeMap<&'static str, Vec<String>> = BTreeMap::new();
    let mut degenerate = 0usize;
    let mut out = Traversal {
        instances: Vec::new(),
        cameras: Vec::new(),
        lights: Vec::new(),
        bounds: None,
        triangles: (0, 0),
    };
    let node_count = doc.gltf.nodes().len();
    let mut visited = vec![false; node_count];
    let scene = doc
        .gltf
        .scenes()
        .nth(scene_index)
        .expect("checked by the caller");
    let mut stack: Vec<(usize, Mat4)> =
        scene.nodes().map(|n| (n.index(), Mat4::IDENTITY)).collect();
    stack.reverse();
    let gltf = doc.gltf.clone();
    while let Some((index, parent)) = stack.pop() {
        let key = format!("nodes[{index}]");
        if std::mem::replace(&mut visited[index], true) {
            return Err(doc.error(
                key,
                "is reached twice from the scene (a node may have only one parent, and no cycles)",
            ));
        }
        let node = gltf.nodes().nth(index).expect("validated index");
        let local = node_matrix(&node).ok_or_else(|| {
            doc.error(
                &key,
                "its transform (matrix or translation/rotation/scale) is not finite",
            )
        })?;
        let world = parent * local;
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child.index(), world));
        }
        if let Some(camera) = node.camera() {
            let fail = |k: String, m: String| doc.error(k, m);
            out.cameras.push(read_camera(&camera, &world, fail)?);
        }
        if let Some(light) = node.light() {
            let fail = |k: String, m: String| doc.error(k, m);
            out.lights.push(read_light(&light, &world, fail)?);
        }
        let Some(mesh) = node.mesh() else { continue };
        if node.skin().is_some() && !doc.notes.iter().any(|n| n.contains("skins")) {
            let note = format!(
                "{}: skins are not supported; skinned meshes are drawn in their bind pose",
                doc.path.display()
            );
            doc.notes.push(note);
        }
        if let std::collections::hash_map::Entry::Vacant(slot) = meshes.entry(mesh.index()) {
            slot.insert(mesh_geometry(
                doc,
                builder,
                &mesh,
                &mut materials,
                &mut skipped,
                &mut degenerate,
            )?);
        }
        let Some(geometry) = &meshes[&mesh.index()] else {
            continue;
        };
        let placements = match gpu_instances(doc, &node, &key)? {
            Some(list) => list.into_iter().map(|m| world * m).collect(),
            None => vec![world],
        };
        for matrix in placements {
            let Some(transform) = Transform::from_mat4(matrix) else {
                // a zero scale hides a node (a common way to switch one off); nothing to draw
                continue;
            };
            let (lo, hi) = transformed_box(&matrix, geometry.lo, geometry.hi);
            out.bounds = Some(match out.bounds {
                None => (lo, hi),
                Some((a, b)) => (a.min(lo), b.max(hi)),
            });
            out.triangles.1 += geometry.triangles;
            out.instances.push(Object {
                kind: ObjectKind::Instance {
                    geometry: geometry.id,
                    transform,
                },
                material: None,
                velocity: Vec3::ZERO,
                emission: Color::ZERO,
            });
        }
    }
    out.triangles.0 = meshes.values().flatten().map(|m| m.triangles).sum();
    if !skipped.is_empty() {
        let parts: Vec<String> = skipped
            .iter()
            .map(|(what, keys)| {
                let shown: Vec<&str> = keys.iter().take(3).map(String::as_str).collect();
                let more = if keys.len() > 3 { ", …" } else { "" };
                format!("{} {what} ({}{more})", keys.len(), shown.join(", "))
            })
            .collect();
        builder.warnings.push(format!(
            "{}: skipped primitives glint cannot draw: {}",
            doc.path.display(),
            parts.join("; ")
        ));
    }
    if degenerate > 0 {
        builder.warnings.push(format!(
            "{}: skipped {degenerate} degenerate triangles (zero area)",
            doc.path.display()
        ));
    }
    Ok(out)
}

/// A node's local matrix, `None` when not finite.
fn node_matrix(node: &gltf::Node) -> Option<Mat4> {
    let m = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = Quat::from_array(rotation);
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                Quat::IDENTITY
            };
            Mat4::from_scale_rotation_translation(
                Vec3::from_array(scale),
                q,
                Vec3::from_array(translation),
            )
        }
    };
    m.is_finite().then_some(m)
}

/// The corners of `[lo, hi]` through `m`, boxed again.
fn transformed_box(m: &Mat4, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    let mut a = Vec3::splat(f32::INFINITY);
    let mut b = Vec3::splat(f32::NEG_INFINITY);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let p = m.transform_point3(c);
        a = a.min(p);
        b = b.max(p);
    }
    (a, b)
}

/// One glTF mesh as one glint geometry (`None`: nothing drawable in it).
fn mesh_geometry(
    doc: &mut Document,
    builder: &mut SceneBuilder,
    mesh: &gltf::Mesh,
    materials: &mut HashMap<(Option<usize>, bool), Option<MaterialId>>,
    skipped: &mut BTreeMap<&'static str, Vec<String>>,
    degenerate: &mut usize,
) -> Result<Option<MeshGeometry>, GltfError> {
    let mut parts = Vec::new();
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    let mut triangles = 0;
    for primitive in mesh.primitives() {
        let key = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        if let Some(what) = skipped_mode(primitive.mode()) {
            skipped.entry(what).or_default().push(key);
            continue;
        }
        let read = read_primitive(doc, &primitive, &key)?;
        *degenerate += read.degenerate;
        if read.mesh.triangles.is_empty() {
            continue;
        }
        let c = read.has_colors;
        let cache_key = (primitive.material().index(), c);
        let material = match materials.get(&cache_key) {
            Some(m) => *m,
            None => {
                let (params, cut) = read_material(doc, primitive.material().index(), c)?;
                let id = (cut != AlphaCut::Invisible)
                    .then(|| builder.add_material(map_material(&params)));
                materials.insert(cache_key, id);
                id
            }
        };
        let Some(material) = material else { continue };
        for p in &read.mesh.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        triangles += read.mesh.triangles.len();
        parts.push(builder.add_geometry(GeometryDraft::Mesh(read.mesh, Some(material))));
    }
    let id = match parts.len() {
        0 => return Ok(None),
        1 => parts[0],
        _ => builder.add_geometry(GeometryDraft::Group(
            parts
                .into_iter()
                .map(|g| Object {
                    kind: ObjectKind::Mesh(g),
                    material: None,
                    velocity: Vec3::ZERO,
                    emission: Color::ZERO,
                })
                .collect(),
        )),
    };
    Ok(Some(MeshGeometry {
        id,
        lo,
        hi,
        triangles,
    }))
}

/// `EXT_mesh_gpu_instancing`'s per-instance matrices (TRS from its accessors), if present.
fn gpu_instances(
    doc: &Document,
    node: &gltf::Node,
    key: &str,
) -> Result<Option<Vec<Mat4>>, GltfError> {
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
        return Ok(None);
    };
    let key = format!("{key}.extensions.EXT_mesh_gpu_instancing.attributes");
    let attributes = ext.get("attributes").and_then(|a| a.as_object());
    let Some(attributes) = attributes else {
        return Err(doc.error(key, "is missing"));
    };
    let read = |name: &str, dims: usize| -> Result<Option<Vec<[f32; 4]>>, GltfError> {
        let Some(v) = attributes.get(name) else {
            return Ok(None);
        };
        let k = format!("{key}.{name}");
        let accessor = v
            .as_u64()
            .and_then(|i| doc.gltf.accessors().nth(i as usize))
            .ok_or_else(|| doc.error(&k, "must be the index of an accessor"))?;
        let want = if dims == 3 {
            gltf::accessor::Dimensions::Vec3
        } else {
            gltf::accessor::Dimensions::Vec4
        };
        if accessor.dimensions() != want || accessor.data_type() != gltf::accessor::DataType::F32 {
            return Err(doc.error(
                &k,
                format!(
                    "must be a float {want:?} accessor (normalised integers are not supported)"
                ),
            ));
        }
        let get = doc.buffer_data();
        let values: Option<Vec<[f32; 4]>> = if dims == 3 {
            gltf::accessor::Iter::<[f32; 3]>::new(accessor, get)
                .map(|it| it.map(|[x, y, z]| [x, y, z, 0.0]).collect())
        } else {
            gltf::accessor::Iter::<[f32; 4]>::new(accessor, get).map(|it| it.collect())
        };
        let values = values.ok_or_else(|| doc.error(&k, "cannot be read from its buffer view"))?;
        if values.iter().flatten().any(|v| !v.is_finite()) {
            return Err(doc.error(&k, "has non-finite values"));
        }
        Ok(Some(values))
    };
    let t = read("TRANSLATION", 3)?;
    let r = read("ROTATION", 4)?;
    let s = read("SCALE", 3)?;
    let counts: Vec<usize> = [&t, &r, &s]
        .iter()
        .filter_map(|v| v.as_ref().map(Vec::len))
        .collect();
    let Some(&n) = counts.first() else {
        return Err(doc.error(key, "names none of TRANSLATION, ROTATION, SCALE"));
    };
    if counts.iter().any(|&c| c != n) {
        return Err(doc.error(
            key,
            format!("its accessors have different counts: {counts:?}"),
        ));
    }
    Ok(Some(
        (0..n)
            .map(|i| {
                let tr = t
                    .as_ref()
                    .map_or(Vec3::ZERO, |v| Vec3::new(v[i][0], v[i][1], v[i][2]));
                let sc = s
                    .as_ref()
                    .map_or(Vec3::ONE, |v| Vec3::new(v[i][0], v[i][1], v[i][2]));
                let q = r.as_ref().map_or(Quat::IDENTITY, |v| {
                    let q = Quat::from_array(v[i]);
                    if q.length_squared() > 0.0 {
                        q.normalize()
                    } else {
                        Quat::IDENTITY
                    }
                });
                Mat4::from_scale_rotation_translation(sc, q, tr)
            })
            .collect(),
    ))
}
