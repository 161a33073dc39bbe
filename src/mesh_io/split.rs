//! An OBJ mesh's `usemtl` groups: which material each triangle uses, and the split into one
//! mesh per material (so that no per-triangle material ids reach the renderer).

use super::LoadedMesh;
use crate::geometry::TriangleMesh;

/// Which materials an OBJ file's faces use, as its `mtllib` and `usemtl` statements say; the
/// libraries themselves are read by [`super::mtl`] when a scene wants the materials.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MaterialUse {
    /// `mtllib` file names as written (relative to the OBJ file's folder), with their line.
    pub libraries: Vec<(String, usize)>,
    /// `usemtl` names in order of first use, with the line of that first use.
    pub names: Vec<(String, usize)>,
    /// Per triangle of the loaded mesh: an index into `names`, or `u32::MAX` for faces before the
    /// first `usemtl`. Empty when the file has no `usemtl`.
    pub triangle_material: Vec<u32>,
}

impl LoadedMesh {
    /// The mesh split by `usemtl` material: one mesh per material used (in order of first use;
    /// `None` for faces before the first `usemtl`), each with only the vertices it uses. A mesh
    /// without `usemtl` gives itself, whole, with `None`.
    pub fn split_by_material(self) -> Vec<(Option<usize>, TriangleMesh)> {
        let groups = match &self.materials {
            Some(use_) if !use_.triangle_material.is_empty() => &use_.triangle_material,
            _ => return vec![(None, self.mesh)],
        };
        let mesh = &self.mesh;
        let mut order: Vec<u32> = Vec::new();
        let mut part_of: std::collections::HashMap<u32, usize> = Default::default();
        for &group in groups {
            part_of.entry(group).or_insert_with(|| {
                order.push(group);
                order.len() - 1
            });
        }
        if order.len() == 1 {
            let group = order[0];
            return vec![((group != u32::MAX).then_some(group as usize), self.mesh)];
        }
        let mut parts: Vec<TriangleMesh> = order
            .iter()
            .map(|_| TriangleMesh {
                positions: Vec::new(),
                normals: mesh.normals.as_ref().map(|_| Vec::new()),
                uvs: mesh.uvs.as_ref().map(|_| Vec::new()),
                colors: mesh.colors.as_ref().map(|_| Vec::new()),
                tangents: mesh.tangents.as_ref().map(|_| Vec::new()),
                triangles: Vec::new(),
            })
            .collect();
        // Renumbering per part: `local[v]` is vertex v's index in the part that last took it.
        let mut local = vec![(usize::MAX, 0u32); mesh.positions.len()];
        for (triangle, group) in mesh.triangles.iter().zip(groups) {
            let index = part_of[group];
            let part = &mut parts[index];
            let renumbered = triangle.map(|vertex| {
                let slot = &mut local[vertex as usize];
                if slot.0 != index {
                    *slot = (index, part.positions.len() as u32);
                    part.positions.push(mesh.positions[vertex as usize]);
                    if let (Some(out), Some(all)) = (&mut part.normals, &mesh.normals) {
                        out.push(all[vertex as usize]);
                    }
                    if let (Some(out), Some(all)) = (&mut part.uvs, &mesh.uvs) {
                        out.push(all[vertex as usize]);
                    }
                    if let (Some(out), Some(all)) = (&mut part.colors, &mesh.colors) {
                        out.push(all[vertex as usize]);
                    }
                    if let (Some(out), Some(all)) = (&mut part.tangents, &mesh.tangents) {
                        out.push(all[vertex as usize]);
                    }
                }
                slot.1
            });
            part.triangles.push(renumbered);
        }
        order
            .into_iter()
            .map(|group| (group != u32::MAX).then_some(group as usize))
            .zip(parts)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::load_ok;
    use crate::math::Vec3;

    #[test]
    fn split_keeps_each_material_s_triangles_and_only_their_vertices() {
        // a strip of three quads: a, b, a again; the shared edges are duplicated per part
        let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\nv 3 1 0\n\
                   f 1 2 3\nusemtl a\nf 1 2 6 5\nusemtl b\nf 2 3 7 6\nusemtl a\nf 3 4 8 7\n";
        let loaded = load_ok("strip.obj", obj.as_bytes());
        let use_ = loaded.materials.clone().unwrap();
        assert_eq!(use_.names, [("a".to_string(), 10), ("b".to_string(), 12)]);
        // the first face is degenerate (collinear): skipped, and its material entry with it
        assert_eq!(use_.triangle_material, [0, 0, 1, 1, 0, 0]);
        let parts = loaded.split_by_material();
        let summary: Vec<_> = parts
            .iter()
            .map(|(m, mesh)| (*m, mesh.triangles.len(), mesh.positions.len()))
            .collect();
        assert_eq!(summary, [(Some(0), 4, 8), (Some(1), 2, 4)]);
        // the b part is the middle quad, renumbered from 0
        let b = &parts[1].1;
        let corners: Vec<Vec3> = b.triangles[0]
            .iter()
            .map(|&i| b.positions[i as usize])
            .collect();
        assert_eq!(
            corners,
            [Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 0.0)]
        );
    }

    #[test]
    fn one_material_or_none_is_the_whole_mesh() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl only\nf 1 2 3\n";
        let parts = load_ok("one.obj", obj.as_bytes()).split_by_material();
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].0, Some(0));
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let parts = load_ok("none.obj", obj.as_bytes()).split_by_material();
        assert_eq!((parts.len(), parts[0].0), (1, None));
    }
}
