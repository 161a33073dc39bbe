//! Statistics: counts of what a scene holds and the bytes its geometry and acceleration
//! structures take (measured after building, estimated before it by the builder).

use super::graph::{Geometry, Object, ObjectKind, ObjectSet};
use super::Scene;
use crate::color::Color;
use crate::geometry::TriangleMesh;

/// Counts of what a scene holds, for summaries and statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneCounts {
    /// Top-level objects (area-light emitters excluded).
    pub objects: usize,
    /// Instances anywhere.
    pub instances: usize,
    /// Geometries.
    pub geometries: usize,
    /// Triangles stored (each mesh once).
    pub triangles: usize,
}

/// Bytes of a mesh's vertex and index data.
pub(super) fn mesh_data_bytes(m: &TriangleMesh) -> usize {
    m.positions.len() * 12
        + m.normals.as_ref().map_or(0, |n| n.len() * 12)
        + m.uvs.as_ref().map_or(0, |u| u.len() * 8)
        + m.triangles.len() * 12
        + m.attribute_bytes()
}

/// What a mesh's acceleration structure takes per triangle, about: packs of four triangles that
/// hold their vertices (40 bytes a triangle when full) and 8-wide nodes; measured at 60–61 on the
/// bunny and the dragon.
pub const ACCEL_BYTES_PER_TRIANGLE: u64 = 64;

/// What a scene level's BVH takes per object, about (a 256-byte node per four to eight objects,
/// and an index).
pub(super) const BVH_BYTES_PER_OBJECT: u64 = 64;

impl Scene {
    /// Counts of objects, instances, geometries and triangles.
    pub fn counts(&self) -> SceneCounts {
        let mut c = SceneCounts {
            objects: self
                .top
                .objects
                .iter()
                .filter(|o| o.emission == Color::ZERO)
                .count(),
            geometries: self.geometries.len(),
            ..Default::default()
        };
        let count_instances = |objects: &[Object]| {
            objects
                .iter()
                .filter(|o| matches!(o.kind, ObjectKind::Instance { .. }))
                .count()
        };
        c.instances = count_instances(&self.top.objects);
        for g in &self.geometries {
            match g {
                Geometry::Mesh(m, _) => c.triangles += m.data.triangles.len(),
                Geometry::Group(set) => c.instances += count_instances(&set.objects),
                Geometry::Shape(..) => {}
            }
        }
        c
    }

    /// Seconds spent building acceleration structures.
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes held by acceleration structures (every BVH, each mesh's once).
    pub fn acceleration_bytes(&self) -> usize {
        self.top.memory_bytes()
            + self
                .geometries
                .iter()
                .map(|g| match g {
                    Geometry::Mesh(m, _) => m.accel.memory_bytes(),
                    Geometry::Group(set) => set.memory_bytes(),
                    Geometry::Shape(..) => 0,
                })
                .sum::<usize>()
    }

    /// Bytes held by geometry: objects and instances, and each mesh's vertex and index data once.
    pub fn geometry_bytes(&self) -> usize {
        let mesh_bytes = mesh_data_bytes;
        let object_bytes = |set: &ObjectSet| set.objects.len() * std::mem::size_of::<Object>();
        object_bytes(&self.top)
            + self
                .geometries
                .iter()
                .map(|g| {
                    std::mem::size_of::<Geometry>()
                        + match g {
                            Geometry::Mesh(m, _) => mesh_bytes(&m.data),
                            Geometry::Group(set) => object_bytes(set),
                            Geometry::Shape(..) => 0,
                        }
                })
                .sum::<usize>()
    }
}
