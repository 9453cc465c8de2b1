//! The guide cache's file format, version [`FORMAT_VERSION`], all numbers little-endian:
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `SKTGUIDE` |
//! | 4 | format version (u32) |
//! | 1 + n | the writing crate's version: length (u8), UTF-8 |
//! | 32 | the cache key the file was stored under |
//! | 8 | payload length (u64) |
//! | 32 | BLAKE3 digest of the payload |
//! | … | payload: the grid, the graph (positions, edges), the importance points, the nearest-node grid, the report |
//!
//! Counts are u64; a graph's edges are stored in an order that gives
//! [`WorldGraph::new`] back each node's neighbours in the same order
//! ([`edges_in_adjacency_order`]). Reading checks every length, index and the digest, so a
//! truncated, damaged or foreign file is an error, never a panic nor a wrong guide.

use crate::grid::VoxelGrid;
use crate::importance::WorldGraph;
use crate::nearest::NO_NODE;
use crate::{GuideReport, SkeletonGuide};
use skeltrace_render::math::Vec3;

/// Version of the file layout; a file of another version is refused (and rebuilt).
pub const FORMAT_VERSION: u32 = 1;
/// The first bytes of every guide cache file.
pub const MAGIC: &[u8; 8] = b"SKTGUIDE";
/// The version of this crate, written into every file.
pub const CRATE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why a file's bytes are not a guide this build can use.
#[derive(Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The file does not start with [`MAGIC`].
    NotAGuide,
    /// Another format or crate version wrote it.
    Version {
        /// Its format version.
        format: u32,
        /// Its crate version.
        crate_version: String,
    },
    /// The file is truncated or damaged: what is wrong.
    Corrupt(String),
}

/// The file's bytes for `guide` stored under `key`.
pub fn encode(key: &[u8; 32], guide: &SkeletonGuide) -> Result<Vec<u8>, String> {
    let payload = payload(guide)?;
    let mut out = Vec::with_capacity(payload.len() + 128);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(CRATE_VERSION.len() as u8);
    out.extend_from_slice(CRATE_VERSION.as_bytes());
    out.extend_from_slice(key);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(blake3::hash(&payload).as_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// The guide in `bytes`, which must have been stored under `key`. Its report has no
/// timings (the caller records the load's).
pub fn decode(key: &[u8; 32], bytes: &[u8]) -> Result<SkeletonGuide, DecodeError> {
    let mut r = Reader { bytes, pos: 0 };
    if r.take(MAGIC.len()).ok() != Some(MAGIC.as_slice()) {
        return Err(DecodeError::NotAGuide);
    }
    let format = r.u32()?;
    let len = r.u8()? as usize;
    let crate_version = String::from_utf8_lossy(r.take(len)?).into_owned();
    if format != FORMAT_VERSION || crate_version != CRATE_VERSION {
        return Err(DecodeError::Version {
            format,
            crate_version,
        });
    }
    if r.take(32)? != key {
        return Err(corrupt("it holds the guide of another key"));
    }
    let len = r.u64()?;
    let digest: [u8; 32] = r.take(32)?.try_into().expect("32 bytes");
    let payload = &bytes[r.pos..];
    if payload.len() as u64 != len {
        return Err(corrupt(format!(
            "truncated: {} of {len} payload bytes",
            payload.len()
        )));
    }
    if blake3::hash(payload).as_bytes() != &digest {
        return Err(corrupt("its payload does not match its digest"));
    }
    read_payload(&mut Reader {
        bytes: payload,
        pos: 0,
    })
    .map_err(DecodeError::Corrupt)
}

fn corrupt(what: impl Into<String>) -> DecodeError {
    DecodeError::Corrupt(what.into())
}

/// The edges of `graph` in an order from which [`WorldGraph::new`] lists every node's
/// neighbours as `graph` does: an edge is taken once it heads the remaining neighbours of
/// both its ends (such an order exists, the one `graph` was built from). `None` for a graph
/// with a loop, which no skeleton has.
pub fn edges_in_adjacency_order(graph: &WorldGraph) -> Option<Vec<[u32; 2]>> {
    let n = graph.len();
    let total: usize = (0..n as u32).map(|a| graph.neighbours(a).len()).sum();
    let mut next = vec![0usize; n];
    let mut order = Vec::with_capacity(total / 2);
    let mut pending: Vec<u32> = (0..n as u32).rev().collect();
    while let Some(a) = pending.pop() {
        let Some(&b) = graph.neighbours(a).get(next[a as usize]) else {
            continue;
        };
        if a == b {
            return None;
        }
        if graph.neighbours(b).get(next[b as usize]) != Some(&a) {
            continue; // `b` comes back here once its earlier edges are taken.
        }
        order.push([a, b]);
        next[a as usize] += 1;
        next[b as usize] += 1;
        pending.extend([b, a]);
    }
    (2 * order.len() == total).then_some(order)
}

fn payload(guide: &SkeletonGuide) -> Result<Vec<u8>, String> {
    let edges = edges_in_adjacency_order(&guide.graph)
        .ok_or("its graph has a loop edge, which the format cannot hold")?;
    let mut w = Writer::default();
    let g = &guide.grid;
    w.vec3(g.origin);
    w.f32(g.voxel);
    g.dims.iter().for_each(|&d| w.u64(d as u64));
    w.u64(guide.graph.len() as u64);
    guide.graph.positions.iter().for_each(|&p| w.vec3(p));
    w.u64(edges.len() as u64);
    edges.iter().flatten().for_each(|&i| w.u32(i));
    w.u64(guide.importance.len() as u64);
    for p in &guide.importance {
        w.0.push(p.is_some() as u8);
        w.vec3(p.unwrap_or(Vec3::ZERO));
    }
    w.u64(guide.nearest.len() as u64);
    guide.nearest.iter().for_each(|&n| w.u32(n));
    write_report(&mut w, &guide.report);
    Ok(w.0)
}

fn write_report(w: &mut Writer, r: &GuideReport) {
    r.grid.iter().for_each(|&d| w.u64(d as u64));
    w.f32(r.voxel_size);
    let counts = [
        r.solid_voxels,
        r.void_voxels,
        r.nodes,
        r.edges,
        r.components,
        r.cycles,
        r.squares,
        r.guided_nodes,
    ];
    counts.iter().for_each(|&c| w.u64(c as u64));
    w.u64(r.light_nodes.len() as u64);
    for &(e, n) in &r.light_nodes {
        w.u64(e as u64);
        w.u32(n);
    }
    w.u64(r.unseen_emitters.len() as u64);
    r.unseen_emitters.iter().for_each(|&e| w.u64(e as u64));
}

fn read_payload(r: &mut Reader) -> Result<SkeletonGuide, String> {
    let origin = r.vec3()?;
    let voxel = r.f32()?;
    let dims = [r.usize()?, r.usize()?, r.usize()?];
    let cells = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    if !(origin.is_finite() && voxel.is_finite() && voxel > 0.0) || cells.is_none_or(|c| c == 0) {
        return Err(format!(
            "bad grid: origin {origin}, voxel {voxel}, dims {dims:?}"
        ));
    }
    let grid = VoxelGrid {
        origin,
        voxel,
        dims,
    };
    let count = r.count(12)?;
    let positions = (0..count)
        .map(|_| r.vec3())
        .collect::<Result<Vec<_>, _>>()?;
    let nodes = u32::try_from(positions.len()).map_err(|_| "too many nodes")?;
    let count = r.count(8)?;
    let edges = (0..count)
        .map(|_| Ok([r.node(nodes)?, r.node(nodes)?]))
        .collect::<Result<Vec<_>, String>>()?;
    let graph = WorldGraph::new(positions, &edges);
    let count = r.count(13)?;
    let importance = (0..count)
        .map(|_| {
            Ok(if r.u8()? != 0 {
                Some(r.vec3()?)
            } else {
                r.vec3().map(|_| None)?
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    if importance.len() != graph.len() {
        return Err(format!(
            "{} importance points for {nodes} nodes",
            importance.len()
        ));
    }
    let count = r.count(4)?;
    let nearest = (0..count)
        .map(|_| r.u32())
        .collect::<Result<Vec<_>, String>>()?;
    if nearest.len() != grid.len() || nearest.iter().any(|&n| n >= nodes && n != NO_NODE) {
        return Err("the nearest-node grid does not fit the grid and graph".into());
    }
    let report = read_report(r, nodes)?;
    if r.pos != r.bytes.len() {
        return Err(format!("{} bytes after the guide", r.bytes.len() - r.pos));
    }
    Ok(SkeletonGuide {
        grid,
        graph,
        importance,
        nearest,
        report,
    })
}

fn read_report(r: &mut Reader, nodes: u32) -> Result<GuideReport, String> {
    let grid = [r.usize()?, r.usize()?, r.usize()?];
    let voxel_size = r.f32()?;
    let mut counts = [0usize; 8];
    for c in &mut counts {
        *c = r.usize()?;
    }
    let [solid_voxels, void_voxels, nodes_count, edges, components, cycles, squares, guided_nodes] =
        counts;
    let count = r.count(12)?;
    let light_nodes = (0..count)
        .map(|_| Ok((r.usize()?, r.node(nodes)?)))
        .collect::<Result<Vec<_>, String>>()?;
    let count = r.count(8)?;
    let unseen_emitters = (0..count)
        .map(|_| r.usize())
        .collect::<Result<Vec<_>, String>>()?;
    Ok(GuideReport {
        grid,
        voxel_size,
        solid_voxels,
        void_voxels,
        nodes: nodes_count,
        edges,
        components,
        cycles,
        squares,
        guided_nodes,
        light_nodes,
        unseen_emitters,
        timings: Vec::new(),
    })
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    fn vec3(&mut self, v: Vec3) {
        v.to_array().iter().for_each(|&c| self.f32(c));
    }
}

/// Reads numbers off a byte slice; running past its end is an error.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| format!("truncated at byte {}", self.pos))?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        Ok(self.take(N)?.try_into().expect("N bytes"))
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.array::<1>()?[0])
    }

    fn u32(&mut self) -> Result<u32, String> {
        self.array().map(u32::from_le_bytes)
    }

    fn u64(&mut self) -> Result<u64, String> {
        self.array().map(u64::from_le_bytes)
    }

    fn usize(&mut self) -> Result<usize, String> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| format!("{v} does not fit in memory"))
    }

    fn f32(&mut self) -> Result<f32, String> {
        self.array().map(f32::from_le_bytes)
    }

    fn vec3(&mut self) -> Result<Vec3, String> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }

    /// A node index, which must be below `nodes`.
    fn node(&mut self, nodes: u32) -> Result<u32, String> {
        let n = self.u32()?;
        (n < nodes)
            .then_some(n)
            .ok_or_else(|| format!("node {n} of {nodes}"))
    }

    /// A count of items of `size` bytes each, which the rest of the bytes must hold (so
    /// that a damaged count never asks for a huge allocation).
    fn count(&mut self, size: usize) -> Result<usize, String> {
        let n = self.usize()?;
        let left = self.bytes.len() - self.pos;
        if n.checked_mul(size).is_none_or(|b| b > left) {
            return Err(format!("{n} items of {size} bytes, {left} bytes left"));
        }
        Ok(n)
    }
}

impl From<String> for DecodeError {
    fn from(what: String) -> Self {
        DecodeError::Corrupt(what)
    }
}
