//! `.png`: a picture of the skeleton, for a look without a 3D viewer.
//!
//! Three orthographic views side by side, each inside the outline of the volume's grid:
//! looking down z (x to the right, y up), looking down x (z to the right, y up) and looking
//! down y (x to the right, z up), each with its two axes named. Edges are drawn in dark red
//! over squares in light blue, over the projection of the object (the voxels of S seen
//! along the view's axis) in light grey, so that one can see whether the skeleton is
//! centred.

use super::SkeletonRecord;
use crate::draw::{Pen, Views, EDGE, OBJECT, SQUARE};
use std::io::{self, Write};

/// Writes the three views of the skeleton as a PNG.
pub(super) fn write_png(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let graph = record.graph;
    let views = Views::new(graph.shape);
    let mut picture = views.picture();
    let corner = |p: [u32; 3]| p.map(f64::from);
    for view in 0..3 {
        if let Some(volume) = record.volume.filter(|v| v.shape() == graph.shape) {
            views.columns(&mut picture, view, volume.data(), OBJECT);
        }
        views.frame(&mut picture, view);
        for &(anchor, axis) in &graph.squares {
            let lo = corner(anchor);
            let mut hi = lo;
            (0..3)
                .filter(|&t| t != usize::from(axis))
                .for_each(|t| hi[t] += 1.0);
            let (a, b) = (views.project(view, lo), views.project(view, hi));
            picture.fill(a, b, SQUARE);
        }
        for &[i, j] in &graph.edges {
            let (p, q) = (graph.vertices[i as usize], graph.vertices[j as usize]);
            views.segment(&mut picture, view, corner(p), corner(q), Pen::solid(EDGE));
        }
    }
    picture.write_png(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeltrace_skel::graph::SkeletonGraph;
    use skeltrace_skel::CubicalComplex;

    /// Decodes a PNG written by `write_png`.
    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        (info.width as usize, info.height as usize, pixels)
    }

    #[test]
    fn every_edge_is_drawn_in_every_view_and_nothing_else_is_red() {
        // An L of edges: along x from (2,3,4), then along z.
        let complex = CubicalComplex::empty([10, 8, 9]);
        for x in 2..7 {
            complex.insert_closure(complex.face_at([x, 3, 4], 1));
        }
        for z in 4..8 {
            complex.insert_closure(complex.face_at([7, 3, z], 4));
        }
        let graph = SkeletonGraph::from_complex(&complex);
        let record = SkeletonRecord {
            graph: &graph,
            variant: "one-pass",
            components: 1,
            cycles: 0,
            mean_decenterness: 0.0,
            timings: &[],
            spacing: [1.0; 3],
            volume: None,
        };
        let mut bytes = Vec::new();
        write_png(&mut bytes, &record).unwrap();
        let (width, height, pixels) = decode(&bytes);
        let views = Views::new(graph.shape);
        assert_eq!((width, height), views.size());
        let at = |(x, y): (usize, usize)| {
            let i = 3 * (y * width + x);
            [pixels[i], pixels[i + 1], pixels[i + 2]]
        };
        let mut expected_red = std::collections::HashSet::new();
        for &[i, j] in &graph.edges {
            let (p, q) = (graph.vertices[i as usize], graph.vertices[j as usize]);
            let mid = [0, 1, 2].map(|t| (p[t] + q[t]) as f64 / 2.0);
            for view in 0..3 {
                assert_eq!(
                    at(views.project(view, mid)),
                    EDGE,
                    "edge {p:?}-{q:?}, view {view}"
                );
                for end in [p, q] {
                    let (x, y) = views.project(view, end.map(f64::from));
                    expected_red.extend([(x, y), (x + 1, y)]);
                }
            }
        }
        // Red pixels lie on the projected segments only: on the rows or columns of the
        // projected end points.
        for y in 0..height {
            for x in 0..width {
                if at((x, y)) == EDGE {
                    assert!(
                        expected_red.iter().any(|&(ex, ey)| ex == x || ey == y),
                        "stray red pixel at ({x}, {y})"
                    );
                }
            }
        }
        assert_eq!(at((0, 0)), crate::draw::BACKGROUND);
    }
}
