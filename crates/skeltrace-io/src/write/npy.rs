//! `.npy` output: `uint8` volumes in C order of the axes (x, y, z), version 1.0 header.

use super::{write_atomically, SkeletonRecord};
use crate::read::NPY_MAGIC;
use crate::Error;
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::Volume;
use std::io::{self, Write};
use std::path::Path;

/// Writes a volume as a `uint8` `.npy` array indexed `[x, y, z]` (C order), 1 for object
/// voxels and 0 elsewhere; `read_volume` reads it back unchanged.
pub fn write_volume_npy(path: impl AsRef<Path>, volume: &Volume) -> Result<(), Error> {
    let shape = volume.shape();
    write_atomically(path.as_ref(), |out| {
        write_u8_array(out, shape, |x, y, z| {
            volume.get(x as isize, y as isize, z as isize)
        })
    })
}

/// The skeleton as voxels, x-fastest like [`Volume`]: `true` in every voxel whose closed
/// cube contains a face of the skeleton (what a skeleton's `.npy` file holds).
///
/// A face is contained in the cube of voxel `v` iff, on each axis `t`, the face's interval
/// lies in `[v_t, v_t + 1]`. Each face contains a vertex and every vertex of the skeleton is
/// one of its faces, so the marked voxels are those around the skeleton's vertices: for the
/// corner `(i, j, k)`, the voxels `(i-1..=i, j-1..=j, k-1..=k)` clipped to the grid.
pub fn skeleton_voxels(graph: &SkeletonGraph) -> Vec<bool> {
    let shape = graph.shape;
    let [sx, sy, sz] = shape;
    let mut marked = vec![false; sx * sy * sz];
    for &corner in &graph.vertices {
        for [x, y, z] in voxels_around(corner, shape) {
            marked[x + sx * (y + sy * z)] = true;
        }
    }
    marked
}

/// Writes [`skeleton_voxels`] as a `uint8` array.
pub(super) fn write_skeleton_voxels(
    out: &mut dyn Write,
    record: &SkeletonRecord,
) -> io::Result<()> {
    let [sx, sy, _] = record.graph.shape;
    let marked = skeleton_voxels(record.graph);
    write_u8_array(out, record.graph.shape, |x, y, z| {
        marked[x + sx * (y + sy * z)]
    })
}

/// The voxels whose cube contains the grid corner `c`, clipped to the grid.
pub(super) fn voxels_around(c: [u32; 3], shape: [usize; 3]) -> impl Iterator<Item = [usize; 3]> {
    let range = move |t: usize| {
        let c = c[t] as usize;
        c.saturating_sub(1)..(c + 1).min(shape[t])
    };
    range(0).flat_map(move |x| range(1).flat_map(move |y| range(2).map(move |z| [x, y, z])))
}

/// Writes a `|u1` array of `shape` in C order, `value(x, y, z)` as 0 or 1.
fn write_u8_array(
    out: &mut dyn Write,
    shape: [usize; 3],
    value: impl Fn(usize, usize, usize) -> bool,
) -> io::Result<()> {
    let [sx, sy, sz] = shape;
    let mut dict =
        format!("{{'descr': '|u1', 'fortran_order': False, 'shape': ({sx}, {sy}, {sz}), }}");
    // The preamble (10 bytes) plus the dict and its '\n' must fill a multiple of 64 bytes.
    let padded = (10 + dict.len() + 1).div_ceil(64) * 64;
    dict.extend(std::iter::repeat_n(' ', padded - 10 - dict.len() - 1));
    dict.push('\n');
    out.write_all(NPY_MAGIC)?;
    out.write_all(&[1, 0])?;
    out.write_all(&(dict.len() as u16).to_le_bytes())?;
    out.write_all(dict.as_bytes())?;
    let mut row = vec![0u8; sz];
    for x in 0..sx {
        for y in 0..sy {
            for (z, byte) in row.iter_mut().enumerate() {
                *byte = u8::from(value(x, y, z));
            }
            out.write_all(&row)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxels_around_a_corner_are_those_whose_cube_contains_it() {
        let shape = [3, 4, 2];
        for x in 0..=3u32 {
            for y in 0..=4u32 {
                for z in 0..=2u32 {
                    let got: Vec<_> = voxels_around([x, y, z], shape).collect();
                    // Brute force: voxel v contains corner c iff v_t <= c_t <= v_t + 1.
                    let mut want = Vec::new();
                    for vx in 0..3 {
                        for vy in 0..4 {
                            for vz in 0..2 {
                                let v = [vx, vy, vz];
                                if (0..3).all(|t| {
                                    v[t] <= [x, y, z][t] as usize
                                        && [x, y, z][t] as usize <= v[t] + 1
                                }) {
                                    want.push(v);
                                }
                            }
                        }
                    }
                    assert_eq!(got, want, "corner ({x}, {y}, {z})");
                }
            }
        }
    }
}
