//! Wavefront OBJ files: `v`, `vt`, `vn`, `f`, `o`/`g`/`usemtl` groups and `mtllib` names.
//!
//! Polygons are triangulated as fans around their first vertex, as Mitsuba 3 does. Vertex
//! indices may be negative (relative to the vertices read so far), and each distinct
//! `(v, vt, vn)` triple of a group becomes one vertex of that group's mesh.
//!
//! **Texture coordinates:** Mitsuba 3's OBJ loader stores `(u, 1 - v)` (checked with
//! Mitsuba 3.9: `vt 0.1 0.2` gives the texcoord `(0.1, 0.8)`), so that images are addressed
//! with `v = 0` at their top row. This parser does the same, so a [`TriangleMesh::uvs`]
//! from an OBJ file is `(u, 1 - v)`. (Mitsuba's PLY loader keeps `v` as stored.)
//!
//! Other statements (`s`, `l`, `p`, `vp`, `cstype`, ...) are ignored.

use crate::mesh::{all_finite, check_polygon, mesh_error, TriangleMesh, Triangles};
use crate::SceneError;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// The faces of one object/group with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjGroup {
    /// The name from the last `o` or `g` statement (empty before any).
    pub name: String,
    /// The material from the last `usemtl` statement, if any.
    pub material: Option<String>,
    /// The group's triangles, with their own vertex arrays.
    pub mesh: TriangleMesh,
    /// The file's indices of each vertex of `mesh`, by which [`ObjFile::merged`] joins the
    /// vertices that groups share.
    pub corners: Vec<Corner>,
}

/// A parsed OBJ file.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjFile {
    /// The non-empty groups, in order of first appearance; faces with the same
    /// `(name, material)` are gathered in one group even when not contiguous.
    pub groups: Vec<ObjGroup>,
    /// The material libraries named by `mtllib` statements, in file order.
    pub mtllibs: Vec<String>,
}

impl ObjFile {
    /// All groups in one mesh (what Mitsuba's `obj` shape loads), one vertex per distinct
    /// `(v, vt, vn)` triple of the whole file, as Mitsuba's: a vertex on the border of two
    /// groups is shared by the triangles of both, so that the vertex normals computed for a
    /// file without `vn` are smooth across the border. Normals and texture coordinates are
    /// kept only if every group has them.
    pub fn merged(&self) -> TriangleMesh {
        let mut out = TriangleMesh::default();
        let all_normals = self.groups.iter().all(|g| g.mesh.normals.is_some());
        let all_uvs = self.groups.iter().all(|g| g.mesh.uvs.is_some());
        let (mut normals, mut uvs) = (Vec::new(), Vec::new());
        let mut merged_index: HashMap<Corner, u32> = HashMap::new();
        for g in &self.groups {
            let mut merged_vertex = |(i, corner): (usize, &Corner)| {
                *merged_index.entry(*corner).or_insert_with(|| {
                    out.positions.push(g.mesh.positions[i]);
                    normals.extend(g.mesh.normals.as_ref().map(|n| n[i]));
                    uvs.extend(g.mesh.uvs.as_ref().map(|uv| uv[i]));
                    (out.positions.len() - 1) as u32
                })
            };
            let local: Vec<u32> = g
                .corners
                .iter()
                .enumerate()
                .map(&mut merged_vertex)
                .collect();
            out.indices
                .extend(g.mesh.indices.iter().map(|t| t.map(|i| local[i as usize])));
            out.degenerate_dropped += g.mesh.degenerate_dropped;
        }
        out.normals = all_normals.then_some(normals);
        out.uvs = all_uvs.then_some(uvs);
        out
    }
}

/// A vertex of a face: indices (0-based) into the file's `v`, `vt` and `vn` arrays.
pub type Corner = (u32, Option<u32>, Option<u32>);

/// One group being built.
struct GroupBuilder {
    name: String,
    material: Option<String>,
    vertices: HashMap<Corner, u32>,
    corners: Vec<Corner>,
    positions: Vec<Vec3>,
    uvs: Vec<Option<Vec2>>,
    normals: Vec<Option<Vec3>>,
    triangles: Triangles,
}

impl GroupBuilder {
    fn new(name: String, material: Option<String>) -> Self {
        GroupBuilder {
            name,
            material,
            vertices: HashMap::new(),
            corners: Vec::new(),
            positions: Vec::new(),
            uvs: Vec::new(),
            normals: Vec::new(),
            triangles: Triangles::default(),
        }
    }

    fn vertex(&mut self, corner: Corner, file: &Attributes) -> u32 {
        if let Some(&i) = self.vertices.get(&corner) {
            return i;
        }
        let i = self.positions.len() as u32;
        self.positions.push(file.positions[corner.0 as usize]);
        self.uvs.push(corner.1.map(|t| file.uvs[t as usize]));
        self.normals
            .push(corner.2.map(|n| file.normals[n as usize]));
        self.vertices.insert(corner, i);
        self.corners.push(corner);
        i
    }

    fn finish(self) -> ObjGroup {
        ObjGroup {
            name: self.name,
            material: self.material,
            mesh: TriangleMesh {
                positions: self.positions,
                normals: complete(self.normals),
                uvs: complete(self.uvs),
                indices: self.triangles.indices,
                degenerate_dropped: self.triangles.dropped,
            },
            corners: self.corners,
        }
    }
}

/// `Some` of all values if every vertex has one.
fn complete<T>(values: Vec<Option<T>>) -> Option<Vec<T>> {
    values.into_iter().collect()
}

/// The file-wide vertex attribute arrays.
#[derive(Default)]
struct Attributes {
    positions: Vec<Vec3>,
    uvs: Vec<Vec2>,
    normals: Vec<Vec3>,
}

/// Parses an OBJ file; `path` names it in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<ObjFile, SceneError> {
    let text = String::from_utf8_lossy(bytes);
    let mut reader = Reader::default();
    for (n, raw) in text.lines().enumerate() {
        let content = raw.split('#').next().unwrap_or("").trim();
        if let Some((keyword, rest)) = split_keyword(content) {
            reader
                .statement(keyword, rest)
                .map_err(|m| mesh_error(path, Some((n + 1) as u32), m))?;
        }
    }
    let groups: Vec<ObjGroup> = reader
        .groups
        .into_iter()
        .map(GroupBuilder::finish)
        .filter(|g| !g.mesh.is_empty())
        .collect();
    if groups.is_empty() {
        return Err(mesh_error(
            path,
            None,
            "the file has no (non-degenerate) faces",
        ));
    }
    Ok(ObjFile {
        groups,
        mtllibs: reader.mtllibs,
    })
}

/// The state of a file being read.
#[derive(Default)]
struct Reader {
    attrs: Attributes,
    groups: Vec<GroupBuilder>,
    /// Group index by `(name, material)`.
    by_key: HashMap<(String, Option<String>), usize>,
    name: String,
    material: Option<String>,
    /// The group that faces go to, until the next `o`, `g` or `usemtl`.
    current: Option<usize>,
    mtllibs: Vec<String>,
}

impl Reader {
    fn statement(&mut self, keyword: &str, rest: &str) -> Result<(), String> {
        match keyword {
            "v" => self
                .attrs
                .positions
                .push(Vec3::from_array(floats::<3>(rest, 3)?)),
            "vt" => {
                let [u, v] = floats::<2>(rest, 1)?;
                self.attrs.uvs.push(Vec2::new(u, 1.0 - v));
            }
            "vn" => self
                .attrs
                .normals
                .push(Vec3::from_array(floats::<3>(rest, 3)?)),
            "f" => self.face(rest)?,
            "o" | "g" => {
                self.name = rest.split_whitespace().collect::<Vec<_>>().join(" ");
                self.current = None;
            }
            "usemtl" => {
                self.material = Some(rest.to_string()).filter(|m| !m.is_empty());
                self.current = None;
            }
            "mtllib" => self
                .mtllibs
                .extend(rest.split_whitespace().map(str::to_string)),
            _ => {}
        }
        Ok(())
    }

    fn face(&mut self, rest: &str) -> Result<(), String> {
        let corners = rest
            .split_whitespace()
            .map(|t| corner(t, &self.attrs))
            .collect::<Result<Vec<_>, _>>()?;
        let v: Vec<u32> = corners.iter().map(|c| c.0).collect();
        check_polygon(&v)?;
        let g = self.current_group();
        let group = &mut self.groups[g];
        let local: Vec<u32> = corners
            .iter()
            .map(|&c| group.vertex(c, &self.attrs))
            .collect();
        group.triangles.add_fan(&local, &group.positions);
        Ok(())
    }

    /// The group of the current name and material, created on its first face.
    fn current_group(&mut self) -> usize {
        if let Some(g) = self.current {
            return g;
        }
        let key = (self.name.clone(), self.material.clone());
        let groups = &mut self.groups;
        let g = *self.by_key.entry(key).or_insert_with(|| {
            groups.push(GroupBuilder::new(self.name.clone(), self.material.clone()));
            groups.len() - 1
        });
        self.current = Some(g);
        g
    }
}

/// The first word of a statement and the rest of it, trimmed.
pub(crate) fn split_keyword(content: &str) -> Option<(&str, &str)> {
    if content.is_empty() {
        return None;
    }
    Some(match content.split_once(char::is_whitespace) {
        Some((k, rest)) => (k, rest.trim()),
        None => (content, ""),
    })
}

/// The first `N` finite floats of `rest` (at least `required` must be present; missing
/// ones are 0). Extra values (`w`, vertex colours) are ignored.
pub(crate) fn floats<const N: usize>(rest: &str, required: usize) -> Result<[f32; N], String> {
    let mut out = [0.0; N];
    let mut count = 0;
    for (k, token) in rest.split_whitespace().take(N).enumerate() {
        out[k] = token
            .parse::<f32>()
            .map_err(|_| format!("expected a number, found '{token}'"))?;
        count += 1;
    }
    if count < required {
        return Err(format!("expected {required} numbers, found {count}"));
    }
    if !all_finite(&out) {
        return Err(format!("NaN or infinite value in '{rest}'"));
    }
    Ok(out)
}

/// A face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn`, resolved to 0-based indices.
fn corner(token: &str, attrs: &Attributes) -> Result<Corner, String> {
    let mut parts = token.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next().filter(|s| !s.is_empty());
    let vn = parts.next().filter(|s| !s.is_empty());
    if parts.next().is_some() {
        return Err(format!("bad face vertex '{token}'"));
    }
    Ok((
        index(v, attrs.positions.len(), "vertex")?,
        vt.map(|t| index(t, attrs.uvs.len(), "texture coordinate"))
            .transpose()?,
        vn.map(|t| index(t, attrs.normals.len(), "normal"))
            .transpose()?,
    ))
}

/// A 1-based (or negative, relative) OBJ index into an array of `count` items, 0-based.
fn index(token: &str, count: usize, what: &str) -> Result<u32, String> {
    let i: i64 = token
        .parse()
        .map_err(|_| format!("expected a {what} index, found '{token}'"))?;
    let resolved = if i < 0 { count as i64 + i } else { i - 1 };
    if i == 0 || resolved < 0 || resolved >= count as i64 {
        return Err(format!(
            "{what} index {i} out of range ({count} defined so far)"
        ));
    }
    Ok(resolved as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(text: &str) -> Result<ObjFile, SceneError> {
        parse(text.as_bytes(), Path::new("t.obj"))
    }

    #[test]
    fn quads_are_fans_and_triples_are_deduplicated() {
        let f = obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0.25\n\
                     f 1/1 2/2 3/1 4/2\nf -4/1 -2/1 -1/2\n")
        .unwrap();
        let m = &f.groups[0].mesh;
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(m.positions.len(), 4);
        assert_eq!(m.uvs.as_ref().unwrap()[1], Vec2::new(1.0, 0.75));
        assert!(m.normals.is_none());
    }

    #[test]
    fn groups_split_by_name_and_material() {
        let f = obj(
            "mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\no a\nusemtl red\nf 1 2 3\n\
                     usemtl blue\nf 1 2 3\no a\nusemtl red\nf 3 2 1\ng\nf 1 2 3\n",
        )
        .unwrap();
        let keys: Vec<_> = f
            .groups
            .iter()
            .map(|g| (g.name.as_str(), g.material.as_deref(), g.mesh.len()))
            .collect();
        assert_eq!(
            keys,
            vec![
                ("a", Some("red"), 2),
                ("a", Some("blue"), 1),
                ("", Some("red"), 1)
            ]
        );
        assert_eq!(f.mtllibs, vec!["a.mtl", "b.mtl"]);
        assert_eq!(f.merged().len(), 4);
    }

    proptest::proptest! {
        /// Group statements anywhere among the faces of a quad grid (with texture
        /// coordinates, with or without normals) leave the merged mesh as it is without
        /// them: the vertices that groups share stay shared, as in Mitsuba's single mesh.
        #[test]
        fn groups_do_not_split_the_merged_mesh(
            cols in 1usize..5,
            rows in 1usize..4,
            with_normals: bool,
            breaks in proptest::collection::vec(0usize..20, 1..4),
        ) {
            let mut head = String::new();
            for y in 0..=rows {
                for x in 0..=cols {
                    head += &format!("v {x} {y} {}\nvt {x} {y}\nvn 0 0.{x} 1\n", (x * y) % 3);
                }
            }
            let vertex = |x: usize, y: usize| {
                let i = y * (cols + 1) + x + 1;
                if with_normals { format!("{i}/{i}/{i}") } else { format!("{i}/{i}") }
            };
            let (mut plain, mut grouped) = (head.clone(), head);
            for (k, (x, y)) in (0..rows).flat_map(|y| (0..cols).map(move |x| (x, y))).enumerate() {
                let face = format!(
                    "f {} {} {} {}\n",
                    vertex(x, y),
                    vertex(x + 1, y),
                    vertex(x + 1, y + 1),
                    vertex(x, y + 1)
                );
                if breaks.contains(&k) {
                    grouped += &format!("g part{k}\nusemtl m{k}\n");
                }
                plain += &face;
                grouped += &face;
            }
            let merged = |text: &str| obj(text).unwrap().merged();
            proptest::prop_assert_eq!(merged(&grouped), merged(&plain));
        }
    }

    #[test]
    fn errors_name_the_line() {
        for (text, expected) in [
            (
                "v 0 0 0\nv 1 0 0\nf 1 2 3\n",
                "t.obj:3: vertex index 3 out of range",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1\n",
                "t.obj:4: a face uses vertex 0 twice",
            ),
            ("v 0 0 0\nv 1 nan 0\n", "t.obj:2: NaN or infinite"),
            (
                "v 0 0 0\nv 1 x 0\n",
                "t.obj:2: expected a number, found 'x'",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 0\n",
                "t.obj:5: vertex index 0 out of range",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2 3\n",
                "t.obj:4: texture coordinate index 1",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
                "t.obj: the file has no",
            ),
            ("# nothing\n", "t.obj: the file has no"),
        ] {
            let e = obj(text).unwrap_err().to_string();
            assert!(e.starts_with(expected), "{e} / {expected}");
        }
        let f = obj("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n").unwrap();
        assert_eq!(f.groups[0].mesh.degenerate_dropped, 1);
    }
}
