//! SWC, the neuron-morphology format (Cannon et al., 1998; read by NEURON, kimimaro,
//! navis, Vaa3D): one line `id type x y z radius parent` per node, parents first.
//!
//! SWC holds a forest, a skeleton a graph with cycles (b1 of them). Each connected part is
//! written as a breadth-first tree from its lowest vertex; an edge that would close a cycle
//! is written as a new node at the position of the vertex it reaches, whose parent is the
//! other end. Merging the nodes that share a position gives back the skeleton's vertices
//! and edges exactly. Squares, which SWC cannot hold, are left out (a comment counts them).
//!
//! Type is 0 (undefined). Radius is the L1 depth of the vertex: the largest D1 (Sec. 4.2)
//! of the voxels whose cube contains it, times the smallest spacing; 0 when the record has
//! no volume.

use super::npy::voxels_around;
use super::SkeletonRecord;
use skeltrace_skel::distance::distance_map;
use std::collections::VecDeque;
use std::io::{self, Write};

/// Writes `record` as SWC.
pub(super) fn write(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let g = record.graph;
    let radius = radii(record);
    writeln!(out, "# skeltrace skeleton ({} variant)", record.variant)?;
    writeln!(
        out,
        "# shape {} {} {}, spacing {} {} {}, {} components, {} cycles",
        g.shape[0],
        g.shape[1],
        g.shape[2],
        record.spacing[0],
        record.spacing[1],
        record.spacing[2],
        record.components,
        record.cycles
    )?;
    if !g.squares.is_empty() {
        writeln!(
            out,
            "# {} squares left out (SWC holds lines only)",
            g.squares.len()
        )?;
    }
    writeln!(out, "# id type x y z radius parent")?;
    let s = record.spacing;
    let mut next_id = 0u64;
    let mut node = |out: &mut dyn Write, v: u32, parent: Option<u64>| -> io::Result<u64> {
        next_id += 1;
        let p = g.vertices[v as usize];
        let [x, y, z] = std::array::from_fn::<f64, 3, _>(|t| f64::from(p[t]) * s[t]);
        let parent = parent.map_or(-1, |p| p as i64);
        writeln!(
            out,
            "{next_id} 0 {x} {y} {z} {} {parent}",
            radius[v as usize]
        )?;
        Ok(next_id)
    };
    // Adjacency with edge indices, so that each edge is written once.
    let mut adjacent: Vec<Vec<(u32, usize)>> = vec![Vec::new(); g.vertices.len()];
    for (e, &[a, b]) in g.edges.iter().enumerate() {
        adjacent[a as usize].push((b, e));
        adjacent[b as usize].push((a, e));
    }
    let mut id: Vec<Option<u64>> = vec![None; g.vertices.len()];
    let mut written = vec![false; g.edges.len()];
    for root in 0..g.vertices.len() {
        if id[root].is_some() {
            continue;
        }
        id[root] = Some(node(out, root as u32, None)?);
        let mut queue = VecDeque::from([root as u32]);
        while let Some(v) = queue.pop_front() {
            for &(w, e) in &adjacent[v as usize] {
                if std::mem::replace(&mut written[e], true) {
                    continue;
                }
                let here = id[v as usize];
                match id[w as usize] {
                    None => {
                        id[w as usize] = Some(node(out, w, here)?);
                        queue.push_back(w);
                    }
                    // A cycle closes: repeat w's position as a child of v.
                    Some(_) => {
                        node(out, w, here)?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// The radius of each vertex (see the module's doc).
fn radii(record: &SkeletonRecord) -> Vec<f64> {
    let g = record.graph;
    let Some(volume) = record.volume.filter(|v| v.shape() == g.shape) else {
        return vec![0.0; g.vertices.len()];
    };
    let d1 = distance_map(volume);
    let unit = record.spacing.iter().copied().fold(f64::INFINITY, f64::min);
    g.vertices
        .iter()
        .map(|&c| {
            let depth = voxels_around(c, g.shape)
                .map(|[x, y, z]| d1[volume.index(x, y, z)])
                .max()
                .unwrap_or(0);
            f64::from(depth) * unit
        })
        .collect()
}
