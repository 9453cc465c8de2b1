//! The `skeltrace-skeleton` JSON schema, version 1 (documented on
//! [`write_skeleton`](super::write_skeleton)).

use super::SkeletonRecord;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::io::{self, Write};

/// The file's top-level object; field order is the documented key order.
#[derive(Serialize)]
struct SkeletonJson<'a> {
    format: &'static str,
    version: u32,
    shape: [usize; 3],
    spacing: [f64; 3],
    vertices: &'a [[u32; 3]],
    edges: &'a [[u32; 2]],
    squares: Vec<[u32; 4]>,
    cubes: usize,
    components: usize,
    cycles: usize,
    variant: &'a str,
    timings_s: Timings<'a>,
    stats: Stats,
}

#[derive(Serialize)]
struct Stats {
    endpoints: usize,
    junctions: usize,
    branches: usize,
    squares: usize,
    /// `null` when undefined (NaN: no edge).
    mean_decenterness: f64,
}

/// Step timings as a JSON object `{name: seconds}`, in pipeline order.
struct Timings<'a>(&'a [(&'a str, f64)]);

impl Serialize for Timings<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, seconds) in self.0 {
            map.serialize_entry(name, seconds)?;
        }
        map.end()
    }
}

/// Writes `record` as one JSON object followed by a newline.
pub(super) fn write(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let g = record.graph;
    let json = SkeletonJson {
        format: "skeltrace-skeleton",
        version: 1,
        shape: g.shape,
        spacing: record.spacing,
        vertices: &g.vertices,
        edges: &g.edges,
        squares: g
            .squares
            .iter()
            .map(|&([x, y, z], axis)| [x, y, z, u32::from(axis)])
            .collect(),
        cubes: g.cubes,
        components: record.components,
        cycles: record.cycles,
        variant: record.variant,
        timings_s: Timings(record.timings),
        stats: Stats {
            endpoints: g.endpoints().len(),
            junctions: g.junctions().len(),
            branches: g.branches().len(),
            squares: g.squares.len(),
            mean_decenterness: record.mean_decenterness,
        },
    };
    serde_json::to_writer(&mut *out, &json)?;
    writeln!(out)
}
