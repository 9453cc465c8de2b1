//! Stanford PLY files (ascii, binary_little_endian, binary_big_endian) -> [`TriangleMesh`].
//!
//! The `vertex` element gives `x y z`, optionally `nx ny nz`, and optionally texture
//! coordinates named `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t`, kept as
//! stored (Mitsuba 3's PLY loader does not flip `v`, unlike its OBJ loader; checked with
//! Mitsuba 3.9). The `face` element's `vertex_indices` (or `vertex_index`) list, of any
//! integer types, gives polygons, triangulated as fans. Every other element and property
//! is read and skipped.

use crate::mesh::{all_finite, check_polygon, mesh_error, TriangleMesh, Triangles};
use crate::SceneError;
use glam::{Vec2, Vec3};
use std::path::Path;

/// Parses a PLY file; `path` names it in errors (with a line for ascii files).
pub fn parse(bytes: &[u8], path: &Path) -> Result<TriangleMesh, SceneError> {
    let header = Header::parse(bytes).map_err(|(line, m)| mesh_error(path, Some(line), m))?;
    let body = &bytes[header.body_start..];
    let result = match header.format {
        Format::Ascii => read_body(&header, &mut AsciiReader::new(body, header.lines)),
        Format::BinaryLittleEndian => read_body(&header, &mut BinaryReader::new(body, false)),
        Format::BinaryBigEndian => read_body(&header, &mut BinaryReader::new(body, true)),
    };
    result.map_err(|(line, m)| mesh_error(path, line, m))
}

// ----------------------------------- header -----------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A scalar property type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar {
        name: String,
        ty: Scalar,
    },
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Debug)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body_start: usize,
    /// Number of header lines (ascii bodies count lines from there).
    lines: u32,
}

/// A header error: the 1-based line and the message.
type HeaderError = (u32, String);

impl Header {
    fn parse(bytes: &[u8]) -> Result<Header, HeaderError> {
        let mut format = None;
        let mut elements: Vec<Element> = Vec::new();
        let mut offset = 0;
        let mut line = 0u32;
        loop {
            line += 1;
            let Some(len) = bytes[offset..].iter().position(|&b| b == b'\n') else {
                return Err((line, "the header has no end_header line".into()));
            };
            let text = String::from_utf8_lossy(&bytes[offset..offset + len]);
            offset += len + 1;
            let words: Vec<&str> = text.split_whitespace().collect();
            let err = |m: String| Err((line, m));
            if line == 1 {
                if words != ["ply"] {
                    return err("not a PLY file: the first line must be 'ply'".into());
                }
                continue;
            }
            match words.as_slice() {
                [] | ["comment", ..] | ["obj_info", ..] => {}
                ["format", f, _version] => {
                    format = Some(match *f {
                        "ascii" => Format::Ascii,
                        "binary_little_endian" => Format::BinaryLittleEndian,
                        "binary_big_endian" => Format::BinaryBigEndian,
                        other => return err(format!("unknown format '{other}'")),
                    })
                }
                ["element", name, count] => elements.push(Element {
                    name: name.to_string(),
                    count: count
                        .parse()
                        .map_err(|_| (line, format!("bad element count '{count}'")))?,
                    properties: Vec::new(),
                }),
                ["property", rest @ ..] => {
                    let Some(element) = elements.last_mut() else {
                        return err("property before any element".into());
                    };
                    element
                        .properties
                        .push(parse_property(rest).map_err(|m| (line, m))?);
                }
                ["end_header"] => break,
                _ => return err(format!("unexpected header line '{}'", text.trim())),
            }
        }
        let format = format.ok_or((line, "the header has no format line".to_string()))?;
        Ok(Header {
            format,
            elements,
            body_start: offset,
            lines: line,
        })
    }
}

fn parse_property(words: &[&str]) -> Result<Property, String> {
    let ty = |name: &str| Scalar::from_name(name).ok_or(format!("unknown property type '{name}'"));
    match words {
        ["list", count, item, name] => Ok(Property::List {
            name: name.to_string(),
            count: ty(count)?,
            item: ty(item)?,
        }),
        [t, name] => Ok(Property::Scalar {
            name: name.to_string(),
            ty: ty(t)?,
        }),
        _ => Err(format!("bad property line 'property {}'", words.join(" "))),
    }
}

// ----------------------------------- body -----------------------------------

/// A body error: the line (ascii only) and the message.
type BodyError = (Option<u32>, String);

/// Reads scalar values one after the other, whatever the encoding.
trait ValueReader {
    /// The next value of type `ty`, as `f64` (exact for every PLY type).
    fn read(&mut self, ty: Scalar) -> Result<f64, String>;
    /// The current line, for ascii files.
    fn line(&self) -> Option<u32>;
}

struct AsciiReader<'a> {
    body: &'a [u8],
    pos: usize,
    line: u32,
}

impl<'a> AsciiReader<'a> {
    fn new(body: &'a [u8], header_lines: u32) -> Self {
        AsciiReader {
            body,
            pos: 0,
            line: header_lines + 1,
        }
    }
}

impl ValueReader for AsciiReader<'_> {
    fn read(&mut self, ty: Scalar) -> Result<f64, String> {
        while let Some(&b) = self.body.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            self.line += u32::from(b == b'\n');
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .body
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Err("unexpected end of file".into());
        }
        let token = String::from_utf8_lossy(&self.body[start..self.pos]);
        let value: f64 = token
            .parse()
            .map_err(|_| format!("expected a number, found '{token}'"))?;
        if ty.is_integer() && value.fract() != 0.0 {
            return Err(format!("expected an integer, found '{token}'"));
        }
        Ok(value)
    }

    fn line(&self) -> Option<u32> {
        Some(self.line)
    }
}

struct BinaryReader<'a> {
    body: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> BinaryReader<'a> {
    fn new(body: &'a [u8], big_endian: bool) -> Self {
        BinaryReader {
            body,
            pos: 0,
            big_endian,
        }
    }
}

impl ValueReader for BinaryReader<'_> {
    fn read(&mut self, ty: Scalar) -> Result<f64, String> {
        let n = ty.size();
        let bytes = self
            .body
            .get(self.pos..self.pos + n)
            .ok_or("unexpected end of file")?;
        self.pos += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(bytes);
        if self.big_endian {
            b[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    fn line(&self) -> Option<u32> {
        None
    }
}

/// Where each wanted vertex property sits in a vertex record.
struct VertexLayout {
    position: [usize; 3],
    normal: Option<[usize; 3]>,
    uv: Option<[usize; 2]>,
}

impl VertexLayout {
    fn new(element: &Element) -> Result<Self, String> {
        let find = |name: &str| {
            element
                .properties
                .iter()
                .position(|p| matches!(p, Property::Scalar { name: n, .. } if n == name))
        };
        let all = |names: &[&str]| names.iter().map(|n| find(n)).collect::<Option<Vec<_>>>();
        let position = all(&["x", "y", "z"]).ok_or("the vertex element has no x, y, z")?;
        let normal = all(&["nx", "ny", "nz"]).map(|v| [v[0], v[1], v[2]]);
        let uv = [
            ["u", "v"],
            ["s", "t"],
            ["texture_u", "texture_v"],
            ["texture_s", "texture_t"],
        ]
        .iter()
        .find_map(|pair| all(pair))
        .map(|v| [v[0], v[1]]);
        Ok(VertexLayout {
            position: [position[0], position[1], position[2]],
            normal,
            uv,
        })
    }
}

fn read_body(header: &Header, r: &mut dyn ValueReader) -> Result<TriangleMesh, BodyError> {
    let mut body = Body {
        vertex_count: header
            .elements
            .iter()
            .find(|e| e.name == "vertex")
            .map_or(0, |e| e.count),
        ..Body::default()
    };
    for element in &header.elements {
        let role = Role::of(element).map_err(|m| (None, m))?;
        for k in 0..element.count {
            body.record(element, &role, r)
                .map_err(|m| (r.line(), format!("element '{}' #{k}: {m}", element.name)))?;
        }
    }
    body.finish().map_err(|m| (None, m))
}

/// What the records of an element are used for.
enum Role {
    Vertex(VertexLayout),
    /// A face element, with the position of its vertex index list.
    Face(usize),
    Skipped,
}

impl Role {
    fn of(element: &Element) -> Result<Role, String> {
        match element.name.as_str() {
            "vertex" => Ok(Role::Vertex(VertexLayout::new(element)?)),
            "face" => element
                .properties
                .iter()
                .position(|p| {
                    matches!(p, Property::List { name, .. }
                        if name == "vertex_indices" || name == "vertex_index")
                })
                .map(Role::Face)
                .ok_or_else(|| "the face element has no vertex_indices list".into()),
            _ => Ok(Role::Skipped),
        }
    }
}

/// The mesh data read so far.
#[derive(Default)]
struct Body {
    vertex_count: usize,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    /// All polygons' indices, one after the other, and where each polygon ends.
    polygons: Vec<u32>,
    polygon_ends: Vec<usize>,
    /// The scalar values of the current record.
    scalars: Vec<f64>,
}

impl Body {
    /// Reads one record of `element`, keeping what `role` asks for.
    fn record(
        &mut self,
        element: &Element,
        role: &Role,
        r: &mut dyn ValueReader,
    ) -> Result<(), String> {
        self.scalars.clear();
        for (p, property) in element.properties.iter().enumerate() {
            match *property {
                Property::Scalar { ty, .. } => self.scalars.push(r.read(ty)?),
                Property::List { count, item, .. } => {
                    let n = r.read(count)?;
                    if n < 0.0 {
                        return Err(format!("negative list length {n}"));
                    }
                    let keep = matches!(role, Role::Face(list) if *list == p);
                    for _ in 0..n as usize {
                        let v = r.read(item)?;
                        if keep {
                            self.polygons.push(vertex_index(v, self.vertex_count)?);
                        }
                    }
                    if keep {
                        let start = self.polygon_ends.last().copied().unwrap_or(0);
                        check_polygon(&self.polygons[start..])?;
                        self.polygon_ends.push(self.polygons.len());
                    }
                }
            }
        }
        match role {
            Role::Vertex(layout) => self.vertex(layout),
            _ => Ok(()),
        }
    }

    /// Keeps the vertex attributes of the current record.
    fn vertex(&mut self, layout: &VertexLayout) -> Result<(), String> {
        let get = |i: usize| self.scalars[i] as f32;
        let p = layout.position.map(get);
        let n = layout.normal.map(|i| i.map(get));
        let t = layout.uv.map(|i| i.map(get));
        let finite =
            all_finite(&p) && n.is_none_or(|n| all_finite(&n)) && t.is_none_or(|t| all_finite(&t));
        if !finite {
            return Err("NaN or infinite coordinate".into());
        }
        self.positions.push(Vec3::from_array(p));
        self.normals.extend(n.map(Vec3::from_array));
        self.uvs.extend(t.map(Vec2::from_array));
        Ok(())
    }

    /// Triangulates the polygons into the final mesh.
    fn finish(self) -> Result<TriangleMesh, String> {
        let mut triangles = Triangles::default();
        let mut start = 0;
        for &end in &self.polygon_ends {
            triangles.add_fan(&self.polygons[start..end], &self.positions);
            start = end;
        }
        if triangles.indices.is_empty() {
            return Err(match triangles.dropped {
                0 => "the file has no faces".to_string(),
                d => format!("all {d} triangles have zero area"),
            });
        }
        Ok(TriangleMesh {
            positions: self.positions,
            normals: (!self.normals.is_empty()).then_some(self.normals),
            uvs: (!self.uvs.is_empty()).then_some(self.uvs),
            indices: triangles.indices,
            degenerate_dropped: triangles.dropped,
        })
    }
}

/// A face's vertex index, checked against the number of vertices.
fn vertex_index(v: f64, vertex_count: usize) -> Result<u32, String> {
    if v < 0.0 || v >= vertex_count as f64 {
        return Err(format!(
            "vertex index {v} out of range (the file has {vertex_count} vertices)"
        ));
    }
    Ok(v as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ply(text: &str) -> Result<TriangleMesh, SceneError> {
        parse(text.as_bytes(), Path::new("t.ply"))
    }

    const HEAD: &str = "ply\nformat ascii 1.0\ncomment c\nelement vertex 4\nproperty float x\n\
                        property float y\nproperty float z\nproperty float s\nproperty float t\n\
                        element edge 1\nproperty list uchar int vertex_indices\n\
                        element face 1\nproperty uchar flags\nproperty list uchar uint vertex_index\n\
                        end_header\n";

    #[test]
    fn ascii_quads_with_skipped_elements() {
        let m = ply(&format!(
            "{HEAD}0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 0.5\n2 0 1\n7 4 0 1 2 3\n"
        ))
        .unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.uvs.unwrap()[3], Vec2::new(0.0, 0.5));
        assert!(m.normals.is_none());
    }

    #[test]
    fn errors_name_the_line_for_ascii() {
        let v = "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 0\n2 0 1\n";
        for (body, expected) in [
            (
                format!("{v}7 3 0 1 4\n"),
                "t.ply:21: element 'face' #0: vertex index 4 out of range",
            ),
            (
                format!("{v}7 3 0 1 1\n"),
                "t.ply:21: element 'face' #0: a face uses vertex 1 twice",
            ),
            (
                format!("{v}7 3 0 1\n"),
                "t.ply:22: element 'face' #0: unexpected end of file",
            ),
            (
                v.replace("1 1 0 1 1", "1 nan 0 1 1"),
                "t.ply:18: element 'vertex' #2: NaN",
            ),
            (
                v.replace("1 1 0 1 1", "1 y 0 1 1"),
                "t.ply:18: element 'vertex' #2: expected a number",
            ),
            (
                format!("{v}7.5 3 0 1 2\n"),
                "t.ply:21: element 'face' #0: expected an integer",
            ),
        ] {
            let e = ply(&format!("{HEAD}{body}")).unwrap_err().to_string();
            assert!(e.starts_with(expected), "{e} / {expected}");
        }
        for (text, expected) in [
            ("plx\n", "t.ply:1: not a PLY file"),
            (
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\n",
                "t.ply:4: unknown property type 'half'",
            ),
            (
                "ply\nformat ascii 1.0\n",
                "t.ply:3: the header has no end_header",
            ),
            (
                "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nend_header\n",
                "t.ply: the vertex element has no x, y, z",
            ),
        ] {
            let e = ply(text).unwrap_err().to_string();
            assert!(e.starts_with(expected), "{e} / {expected}");
        }
    }

    #[test]
    fn binary_reader_decodes_every_type_in_both_byte_orders() {
        let cases: [(Scalar, f64, Vec<u8>); 8] = [
            (Scalar::I8, -128.0, (-128i8).to_le_bytes().to_vec()),
            (Scalar::U8, 255.0, 255u8.to_le_bytes().to_vec()),
            (Scalar::I16, -30000.0, (-30000i16).to_le_bytes().to_vec()),
            (Scalar::U16, 65000.0, 65000u16.to_le_bytes().to_vec()),
            (
                Scalar::I32,
                -2e9,
                (-2_000_000_000i32).to_le_bytes().to_vec(),
            ),
            (Scalar::U32, 4e9, 4_000_000_000u32.to_le_bytes().to_vec()),
            (Scalar::F32, -1.5, (-1.5f32).to_le_bytes().to_vec()),
            (Scalar::F64, 1e300, 1e300f64.to_le_bytes().to_vec()),
        ];
        for (ty, value, le) in cases {
            assert_eq!(
                BinaryReader::new(&le, false).read(ty).unwrap(),
                value,
                "{ty:?}"
            );
            let be: Vec<u8> = le.iter().rev().copied().collect();
            assert_eq!(
                BinaryReader::new(&be, true).read(ty).unwrap(),
                value,
                "{ty:?}"
            );
            assert!(BinaryReader::new(&le[1..], false).read(ty).is_err());
        }
    }
}
