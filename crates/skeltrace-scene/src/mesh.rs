//! Indexed triangle meshes, and the checks every mesh file goes through.

use crate::{FileSource, SceneError};
use glam::{Vec2, Vec3};
use std::path::Path;

/// An indexed triangle mesh as read from a file, in the file's own coordinates.
///
/// Every index is in range, every coordinate is finite, no triangle repeats a vertex and no
/// triangle has zero area (those are dropped and counted in `degenerate_dropped`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals, as stored in the file (not normalised), if every vertex
    /// has one.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, if every vertex has them (conventions: see the
    /// [`obj`](crate::obj) and [`ply`](crate::ply) modules).
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles, as indices into the vertex arrays, counter-clockwise as in the file.
    pub indices: Vec<[u32; 3]>,
    /// How many zero-area triangles (with distinct indices) were dropped, so that callers
    /// can warn about them.
    pub degenerate_dropped: usize,
}

impl TriangleMesh {
    /// The number of triangles.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the mesh has no triangles (never true for a mesh returned by a parser).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        self.indices[t].map(|i| self.positions[i as usize])
    }
}

/// Reads the mesh file at `path` through `source`, choosing the format by extension:
/// `.obj` (all groups merged, as Mitsuba's `obj` shape) or `.ply`.
pub fn load_mesh(path: &Path, source: &dyn FileSource) -> Result<TriangleMesh, SceneError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("obj") => Ok(crate::obj::parse(&source.read(path)?, path)?.merged()),
        Some("ply") => crate::ply::parse(&source.read(path)?, path),
        _ => Err(mesh_error(
            path,
            None,
            "unknown mesh format: expected a .obj or .ply file",
        )),
    }
}

/// A [`SceneError::Mesh`] for `path`, at `line` for text formats.
pub(crate) fn mesh_error(path: &Path, line: Option<u32>, message: impl Into<String>) -> SceneError {
    SceneError::Mesh {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// Whether all components of every vector are finite.
pub(crate) fn all_finite(values: &[f32]) -> bool {
    values.iter().all(|v| v.is_finite())
}

/// Checks that a polygon has at least three vertices and uses none twice.
pub(crate) fn check_polygon(polygon: &[u32]) -> Result<(), String> {
    if polygon.len() < 3 {
        return Err(format!(
            "a face needs at least 3 vertices, found {}",
            polygon.len()
        ));
    }
    for (k, i) in polygon.iter().enumerate() {
        if polygon[..k].contains(i) {
            return Err(format!("a face uses vertex {i} twice"));
        }
    }
    Ok(())
}

/// Whether a triangle has zero area: its edge vectors are parallel to within the precision
/// of single-precision coordinates (this also covers coincident positions).
pub(crate) fn is_degenerate(p: [Vec3; 3]) -> bool {
    let (e1, e2) = ((p[1] - p[0]).as_dvec3(), (p[2] - p[0]).as_dvec3());
    e1.cross(e2).length() <= f64::from(f32::EPSILON) * e1.length() * e2.length()
}

/// Triangles accumulated from polygons, fan-triangulated around their first vertex.
#[derive(Debug, Default)]
pub(crate) struct Triangles {
    pub indices: Vec<[u32; 3]>,
    pub dropped: usize,
}

impl Triangles {
    /// Adds the fan `(p0, p_k, p_k+1)` of a checked polygon whose indices are valid in
    /// `positions`, dropping zero-area triangles.
    pub fn add_fan(&mut self, polygon: &[u32], positions: &[Vec3]) {
        for k in 1..polygon.len() - 1 {
            let tri = [polygon[0], polygon[k], polygon[k + 1]];
            if is_degenerate(tri.map(|i| positions[i as usize])) {
                self.dropped += 1;
            } else {
                self.indices.push(tri);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MemorySource;

    #[test]
    fn load_mesh_dispatches_on_the_extension() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                   property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                   end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let src = MemorySource::new()
            .with("m/a.OBJ", tri)
            .with("m/b.ply", ply)
            .with("m/c.stl", tri);
        let a = load_mesh(Path::new("m/a.OBJ"), &src).unwrap();
        let b = load_mesh(Path::new("m/b.ply"), &src).unwrap();
        assert_eq!(a, b);
        let e = load_mesh(Path::new("m/c.stl"), &src)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m/c.stl: unknown mesh format"), "{e}");
        let e = load_mesh(Path::new("m/d.ply"), &src)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m/d.ply"), "{e}");
    }

    #[test]
    fn polygons_are_checked_and_fans_drop_zero_area_triangles() {
        assert!(check_polygon(&[0, 1]).is_err());
        assert!(check_polygon(&[0, 1, 2, 1])
            .unwrap_err()
            .contains("vertex 1 twice"));
        let positions = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
        ];
        let mut t = Triangles::default();
        t.add_fan(&[0, 1, 2, 3], &positions);
        assert_eq!(t.indices, vec![[0, 2, 3]]);
        assert_eq!(t.dropped, 1);
    }

    #[test]
    fn thin_but_real_triangles_are_kept() {
        let p = [
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.5, 1e-4, 0.0),
        ];
        assert!(!is_degenerate(p));
        let q = [
            Vec3::ZERO,
            Vec3::new(0.1, 0.1, 0.1),
            Vec3::new(0.3, 0.3, 0.3),
        ];
        assert!(is_degenerate(q));
    }
}
