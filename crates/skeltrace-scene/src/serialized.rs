//! Mitsuba's `.serialized` meshes -> [`TriangleMesh`].
//!
//! The format, as Mitsuba 3's `serialized` plugin documents and reads it (all little endian):
//! a file holds one or more meshes one after the other, each a `u16` identifier `0x041C`, a
//! `u16` version (3 or 4) and a zlib stream with
//! - `u32` flags: `0x0001` vertex normals, `0x0002` texture coordinates, `0x0008` vertex
//!   colours (skipped), `0x2000` double precision (else single); `0x0010`, "use face
//!   normals", is ignored, as Mitsuba 3 ignores it (checked with 3.9): only the shape's
//!   `face_normals` property counts;
//! - version 4 only: the mesh's name, UTF-8, null-terminated;
//! - `u64` vertex count, `u64` triangle count;
//! - positions, then normals, texture coordinates and colours when flagged, 3 (2 for
//!   texture coordinates) floats per vertex;
//! - the triangles' vertex indices, `u32` (`u64` past 2³² vertices, which is refused here).
//!
//! The file ends with the offset of every mesh (`u64`, `u32` in version 3) and their number
//! (`u32`), which [`parse`] uses to find mesh `shape_index`. Texture coordinates are kept
//! as stored (Mitsuba flips `v` for OBJ files only).

use crate::mesh::{all_finite, mesh_error, TriangleMesh, Triangles};
use crate::SceneError;
use flate2::read::ZlibDecoder;
use glam::{Vec2, Vec3};
use std::io::Read;
use std::path::Path;

/// The identifier every mesh of a `.serialized` file starts with.
const MAGIC: u16 = 0x041C;

/// Flag bits of a mesh's header.
const HAS_NORMALS: u32 = 0x0001;
const HAS_TEXCOORDS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const DOUBLE_PRECISION: u32 = 0x2000;

/// How many values are read (and allocated) at a time, so that an absurd count in a
/// corrupted header fails at the end of the data instead of allocating it up front.
const CHUNK: usize = 1 << 16;

/// One mesh of a `.serialized` file.
#[derive(Clone, Debug, PartialEq)]
pub struct SerializedMesh {
    /// The mesh, with zero-area triangles dropped as for every format.
    pub mesh: TriangleMesh,
    /// The name stored with it (version 4; empty in version 3).
    pub name: String,
}

/// Parses mesh `shape_index` (0 is the first) of the `.serialized` file `bytes`; `path`
/// names it in errors.
pub fn parse(bytes: &[u8], path: &Path, shape_index: usize) -> Result<SerializedMesh, SceneError> {
    read_mesh(bytes, shape_index).map_err(|m| mesh_error(path, None, m))
}

fn read_mesh(bytes: &[u8], shape_index: usize) -> Result<SerializedMesh, String> {
    let version = header(bytes, 0)?;
    let start = if shape_index == 0 {
        0
    } else {
        mesh_offset(bytes, version, shape_index)?
    };
    if header(bytes, start)? != version {
        return Err(format!(
            "mesh {shape_index} has another version than the file"
        ));
    }
    let mut z = Stream {
        inner: ZlibDecoder::new(&bytes[start + 4..]),
    };
    let flags = z.u32()?;
    let name = if version == 4 {
        z.name()?
    } else {
        String::new()
    };
    let vertex_count = z.u64()?;
    let triangle_count = z.u64()?;
    if vertex_count > u64::from(u32::MAX) {
        return Err(format!(
            "{vertex_count} vertices: at most 2³² − 1 are supported"
        ));
    }
    let vertices = vertex_count as usize;
    let double = flags & DOUBLE_PRECISION != 0;
    let positions = z.vectors(vertices, double, |v| Vec3::new(v[0], v[1], v[2]), 3)?;
    let normals = match flags & HAS_NORMALS {
        0 => None,
        _ => Some(z.vectors(vertices, double, |v| Vec3::new(v[0], v[1], v[2]), 3)?),
    };
    let uvs = match flags & HAS_TEXCOORDS {
        0 => None,
        _ => Some(z.vectors(vertices, double, |v| Vec2::new(v[0], v[1]), 2)?),
    };
    if flags & HAS_COLORS != 0 {
        z.vectors(vertices, double, |_| (), 3)?;
    }
    let mut triangles = Triangles::default();
    let mut done = 0u64;
    while done < triangle_count {
        let n = (triangle_count - done).min(CHUNK as u64) as usize;
        let mut raw = vec![0u8; n * 12];
        z.fill(&mut raw, "triangle indices")?;
        for t in raw.chunks_exact(12) {
            let tri = [0, 4, 8].map(|k| u32::from_le_bytes(t[k..k + 4].try_into().unwrap()));
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= vertices) {
                return Err(format!(
                    "vertex index {i} out of range (the mesh has {vertices} vertices)"
                ));
            }
            triangles.add_fan(&tri, &positions);
        }
        done += n as u64;
    }
    if triangles.indices.is_empty() {
        return Err(match triangles.dropped {
            0 => "the mesh has no triangles".to_string(),
            d => format!("all {d} triangles have zero area"),
        });
    }
    Ok(SerializedMesh {
        mesh: TriangleMesh {
            positions,
            normals,
            uvs,
            indices: triangles.indices,
            degenerate_dropped: triangles.dropped,
        },
        name,
    })
}

/// The version of the mesh header at `at`, checked.
fn header(bytes: &[u8], at: usize) -> Result<u16, String> {
    let field = |k: usize| {
        bytes
            .get(at + k..at + k + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
    };
    match (field(0), field(2)) {
        (Some(MAGIC), Some(v @ (3 | 4))) => Ok(v),
        (Some(MAGIC), Some(v)) => Err(format!("unsupported version {v} (expected 3 or 4)")),
        (Some(_), Some(_)) => Err(format!(
            "not a Mitsuba serialized mesh at byte {at} (no 0x041C identifier)"
        )),
        _ => Err("unexpected end of file in a mesh header".into()),
    }
}

/// Where mesh `index` starts, from the dictionary at the end of the file.
fn mesh_offset(bytes: &[u8], version: u16, index: usize) -> Result<usize, String> {
    let truncated = || "the file is too short for its end-of-file dictionary".to_string();
    let len = bytes.len();
    let count_at = len.checked_sub(4).ok_or_else(truncated)?;
    let count = u32::from_le_bytes(bytes[count_at..].try_into().unwrap()) as usize;
    if index >= count {
        return Err(format!(
            "shape_index {index} is out of range: the file has {count} meshes"
        ));
    }
    let width = if version == 4 { 8 } else { 4 };
    let at = count
        .checked_mul(width)
        .and_then(|table| count_at.checked_sub(table))
        .ok_or_else(truncated)?
        + index * width;
    let mut raw = [0u8; 8];
    raw[..width].copy_from_slice(&bytes[at..at + width]);
    let offset = u64::from_le_bytes(raw);
    usize::try_from(offset)
        .ok()
        .filter(|&o| o < count_at)
        .ok_or_else(|| format!("mesh {index}'s offset {offset} is past the end of the file"))
}

/// The decompressed data of one mesh.
struct Stream<'a> {
    inner: ZlibDecoder<&'a [u8]>,
}

impl Stream<'_> {
    fn fill(&mut self, buf: &mut [u8], what: &str) -> Result<(), String> {
        self.inner.read_exact(buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => format!("unexpected end of data in the {what}"),
            _ => format!("corrupt compressed data in the {what}: {e}"),
        })
    }

    fn u32(&mut self) -> Result<u32, String> {
        let mut b = [0u8; 4];
        self.fill(&mut b, "mesh header")?;
        Ok(u32::from_le_bytes(b))
    }

    fn u64(&mut self) -> Result<u64, String> {
        let mut b = [0u8; 8];
        self.fill(&mut b, "mesh header")?;
        Ok(u64::from_le_bytes(b))
    }

    /// The null-terminated name of a version-4 mesh.
    fn name(&mut self) -> Result<String, String> {
        let mut name = Vec::new();
        loop {
            let mut b = [0u8];
            self.fill(&mut b, "mesh name")?;
            match b[0] {
                0 => break,
                c => name.push(c),
            }
        }
        String::from_utf8(name).map_err(|_| "the mesh name is not UTF-8".to_string())
    }

    /// `count` vectors of `dim` finite floats (`f64` when `double`), made by `make`.
    fn vectors<T>(
        &mut self,
        count: usize,
        double: bool,
        make: impl Fn(&[f32]) -> T,
        dim: usize,
    ) -> Result<Vec<T>, String> {
        let size = if double { 8 } else { 4 };
        let mut out = Vec::with_capacity(count.min(CHUNK));
        let mut raw = Vec::new();
        let mut values = Vec::new();
        while out.len() < count {
            let n = (count - out.len()).min(CHUNK);
            raw.resize(n * dim * size, 0);
            self.fill(&mut raw, "vertex data")?;
            values.clear();
            values.extend(raw.chunks_exact(size).map(|b| match double {
                true => f64::from_le_bytes(b.try_into().unwrap()) as f32,
                false => f32::from_le_bytes(b.try_into().unwrap()),
            }));
            if !all_finite(&values) {
                return Err("NaN or infinite vertex data".into());
            }
            out.extend(values.chunks_exact(dim).map(&make));
        }
        Ok(out)
    }
}
