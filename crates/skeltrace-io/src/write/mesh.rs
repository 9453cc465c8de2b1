//! Polygonal skeleton formats: Wavefront OBJ, ASCII PLY and legacy VTK `POLYDATA`.
//!
//! All three list the vertices (voxel-corner coordinates times the record's spacing), the
//! edges as line segments, and the squares left in the skeleton as quads.

use super::SkeletonRecord;
use skeltrace_skel::graph::SkeletonGraph;
use std::collections::HashMap;
use std::io::{self, Write};

/// The skeleton as points, segments and quads (0-based indices into `points`).
struct Mesh<'a> {
    graph: &'a SkeletonGraph,
    spacing: [f64; 3],
    /// Square corners missing from `graph.vertices` (none for a closed complex).
    extra: Vec<[u32; 3]>,
    quads: Vec<[usize; 4]>,
}

impl<'a> Mesh<'a> {
    fn new(record: &SkeletonRecord<'a>) -> Self {
        let graph = record.graph;
        let mut index: HashMap<[u32; 3], usize> = graph
            .vertices
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i))
            .collect();
        let mut extra = Vec::new();
        let quads = graph
            .squares
            .iter()
            .map(|&(corner, axis)| {
                square_corners(corner, axis).map(|p| {
                    *index.entry(p).or_insert_with(|| {
                        extra.push(p);
                        graph.vertices.len() + extra.len() - 1
                    })
                })
            })
            .collect();
        Self {
            graph,
            spacing: record.spacing,
            extra,
            quads,
        }
    }

    /// Corner coordinates times the spacing (written as integers when they are).
    fn points(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        let s = self.spacing;
        self.graph
            .vertices
            .iter()
            .chain(&self.extra)
            .map(move |p| std::array::from_fn(|t| f64::from(p[t]) * s[t]))
    }

    fn point_count(&self) -> usize {
        self.graph.vertices.len() + self.extra.len()
    }

    fn edges(&self) -> impl Iterator<Item = [usize; 2]> + '_ {
        self.graph.edges.iter().map(|e| e.map(|i| i as usize))
    }
}

/// The four corners, in cyclic order, of the square with lowest corner `c` normal to `axis`.
pub(crate) fn square_corners(c: [u32; 3], axis: u8) -> [[u32; 3]; 4] {
    let axis = usize::from(axis % 3);
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    // Plain calls, not a closure applied to its own result: rustc 1.95 at opt-level 1
    // miscompiled `step(step(c, u), v)` with `step` a closure (it added e_u twice).
    let cu = unit_step(c, u);
    [c, cu, unit_step(cu, v), unit_step(c, v)]
}

/// `p + e_t`.
fn unit_step(p: [u32; 3], t: usize) -> [u32; 3] {
    let mut q = p;
    q[t] += 1;
    q
}

/// Wavefront OBJ: `v x y z`, `l i j`, `f a b c d`, indices 1-based.
pub(super) fn write_obj(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let mesh = Mesh::new(record);
    writeln!(out, "# skeltrace skeleton ({} variant)", record.variant)?;
    for [x, y, z] in mesh.points() {
        writeln!(out, "v {x} {y} {z}")?;
    }
    for [i, j] in mesh.edges() {
        writeln!(out, "l {} {}", i + 1, j + 1)?;
    }
    for q in &mesh.quads {
        writeln!(out, "f {} {} {} {}", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1)?;
    }
    Ok(())
}

/// ASCII PLY with `vertex` (x, y, z), `edge` (vertex1, vertex2) and `face` elements.
pub(super) fn write_ply(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let mesh = Mesh::new(record);
    write!(
        out,
        "ply\nformat ascii 1.0\ncomment skeltrace skeleton ({} variant)\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element edge {}\nproperty int vertex1\nproperty int vertex2\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        record.variant,
        mesh.point_count(),
        record.graph.edges.len(),
        mesh.quads.len()
    )?;
    for [x, y, z] in mesh.points() {
        writeln!(out, "{x} {y} {z}")?;
    }
    for [i, j] in mesh.edges() {
        writeln!(out, "{i} {j}")?;
    }
    for q in &mesh.quads {
        writeln!(out, "4 {} {} {} {}", q[0], q[1], q[2], q[3])?;
    }
    Ok(())
}

/// Legacy VTK ASCII `POLYDATA`: `POINTS`, then `LINES` and `POLYGONS` when non-empty.
pub(super) fn write_vtk(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let mesh = Mesh::new(record);
    write!(
        out,
        "# vtk DataFile Version 3.0\nskeltrace skeleton ({} variant)\nASCII\nDATASET POLYDATA\n\
         POINTS {} float\n",
        record.variant,
        mesh.point_count()
    )?;
    for [x, y, z] in mesh.points() {
        writeln!(out, "{x} {y} {z}")?;
    }
    let edges = record.graph.edges.len();
    if edges > 0 {
        writeln!(out, "LINES {edges} {}", 3 * edges)?;
        for [i, j] in mesh.edges() {
            writeln!(out, "2 {i} {j}")?;
        }
    }
    if !mesh.quads.is_empty() {
        writeln!(
            out,
            "POLYGONS {} {}",
            mesh.quads.len(),
            5 * mesh.quads.len()
        )?;
        for q in &mesh.quads {
            writeln!(out, "4 {} {} {} {}", q[0], q[1], q[2], q[3])?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_corners_are_a_unit_cycle_normal_to_the_axis() {
        for axis in 0..3u8 {
            let c = square_corners([5, 6, 7], axis);
            assert!(c
                .iter()
                .all(|p| p[axis as usize] == [5, 6, 7][axis as usize]));
            for k in 0..4 {
                let (p, q) = (c[k], c[(k + 1) % 4]);
                let l1: u32 = (0..3).map(|t| p[t].abs_diff(q[t])).sum();
                assert_eq!(l1, 1, "consecutive corners {p:?} {q:?} are adjacent");
            }
            assert_eq!(c[0], [5, 6, 7]);
        }
    }
}
