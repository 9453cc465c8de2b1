//! OBJ/MTL/PLY parsers on the shared meshes and on random meshes written by the test.

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use skeltrace_scene::{mtl, obj, ply, serialized, TriangleMesh};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> PathBuf {
    let shared = skeltrace_testdata::shared_dir().expect("guarded by require_shared!");
    shared.join("scenes").join(rel)
}

fn read(rel: &str) -> (Vec<u8>, PathBuf) {
    let path = shared(rel);
    (
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
        path,
    )
}

/// The element counts declared in a PLY header (read here, independently of the parser).
fn ply_counts(bytes: &[u8]) -> (usize, usize) {
    let end = bytes.windows(10).position(|w| w == b"end_header").unwrap();
    let header = String::from_utf8_lossy(&bytes[..end]);
    let count = |name: &str| {
        header
            .lines()
            .find_map(|l| l.strip_prefix(&format!("element {name} ")))
            .unwrap()
            .trim()
            .parse::<usize>()
            .unwrap()
    };
    (count("vertex"), count("face"))
}

#[test]
fn veach_ajar_teapots_parse() {
    skeltrace_testdata::require_shared!("scenes");
    for name in [
        "veach-ajar/models/Mesh000.ply",
        "veach-ajar/models/Mesh009.ply",
    ] {
        let (bytes, path) = read(name);
        let (vertices, faces) = ply_counts(&bytes);
        let mesh = ply::parse(&bytes, &path).unwrap();
        assert_eq!(mesh.positions.len(), vertices, "{name}");
        // Every face of these files is a triangle: kept + dropped = declared.
        assert_eq!(mesh.len() + mesh.degenerate_dropped, faces, "{name}");
        assert_eq!(mesh.normals.as_ref().map(Vec::len), Some(vertices));
        assert_eq!(mesh.uvs.as_ref().map(Vec::len), Some(vertices));
        let normals = mesh.normals.as_ref().unwrap();
        assert!(
            normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-2),
            "{name}: unit normals"
        );
    }
}

#[test]
fn every_shared_obj_parses() {
    skeltrace_testdata::require_shared!("scenes");
    let dir = shared("veach-ajar/models");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "obj") {
            let bytes = std::fs::read(&path).unwrap();
            let text = String::from_utf8_lossy(&bytes);
            let faces = text.lines().filter(|l| l.starts_with("f ")).count();
            let file = obj::parse(&bytes, &path).unwrap();
            let mesh = file.merged();
            assert_eq!(
                mesh.len() + mesh.degenerate_dropped,
                faces,
                "{}",
                path.display()
            );
            count += 1;
        }
    }
    assert_eq!(count, 15);
    let (bytes, path) = read("corridor/corridor.obj");
    assert_eq!(obj::parse(&bytes, &path).unwrap().merged().len(), 20);
}

#[test]
fn corridor_mtl_groups_and_materials() {
    skeltrace_testdata::require_shared!("scenes");
    let (bytes, path) = read("corridor-mtl/corridor.obj");
    let file = obj::parse(&bytes, &path).unwrap();
    assert_eq!(file.mtllibs, ["corridor.mtl"]);
    let groups: Vec<_> = file
        .groups
        .iter()
        .map(|g| {
            (
                g.name.as_str(),
                g.material.as_deref().unwrap(),
                g.mesh.len(),
            )
        })
        .collect();
    assert_eq!(
        groups,
        [
            ("floor", "floor", 4),
            ("ceiling", "ceiling", 4),
            ("walls", "walls", 12),
            ("light", "light", 2)
        ]
    );
    let (bytes, path) = read("corridor-mtl/corridor.mtl");
    let materials = mtl::parse(&bytes, &path).unwrap();
    let names: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["floor", "ceiling", "walls", "light"]);
    assert_eq!(materials[3].ke, Some([20.0; 3]));
    assert_eq!(materials[0].kd, Some([0.6; 3]));
}

// ------------------------------- random round trips -------------------------------

/// A random polygon mesh: per-vertex attributes and polygons of distinct indices, each
/// with a group number.
#[derive(Clone, Debug)]
struct Polygons {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    faces: Vec<(Vec<u32>, usize)>,
}

impl Polygons {
    /// The fan triangles, per group in order of first appearance.
    fn fans(&self, group: Option<usize>) -> Vec<[u32; 3]> {
        let mut out = Vec::new();
        for (f, g) in &self.faces {
            if group.is_none_or(|x| x == *g) {
                out.extend((1..f.len() - 1).map(|k| [f[0], f[k], f[k + 1]]));
            }
        }
        out
    }

    fn group_order(&self) -> Vec<usize> {
        let mut order = Vec::new();
        for (_, g) in &self.faces {
            if !order.contains(g) {
                order.push(*g);
            }
        }
        order
    }
}

fn vec3() -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-10.0f32..10.0).prop_map(Vec3::from_array)
}

fn polygons() -> impl Strategy<Value = Polygons> {
    (4usize..40, any::<bool>(), any::<bool>()).prop_flat_map(|(n, with_n, with_uv)| {
        let indices = prop::sample::subsequence((0..n as u32).collect::<Vec<_>>(), 3..=4.min(n));
        let face = (indices.prop_shuffle(), 0usize..3);
        (
            prop::collection::vec(vec3(), n),
            prop::collection::vec(vec3(), n),
            prop::collection::vec(
                prop::array::uniform2(0.0f32..1.0).prop_map(Vec2::from_array),
                n,
            ),
            prop::collection::vec(face, 1..30),
        )
            .prop_map(move |(positions, normals, uvs, faces)| Polygons {
                positions,
                normals: with_n.then_some(normals),
                uvs: with_uv.then_some(uvs),
                faces,
            })
    })
}

/// Whether a fan triangle is far from degenerate (the parser would keep it).
fn well_shaped(p: &Polygons) -> bool {
    p.fans(None).iter().all(|t| {
        let [a, b, c] = t.map(|i| p.positions[i as usize]);
        (b - a).cross(c - a).length() > 1e-3 * (b - a).length() * (c - a).length()
    })
}

fn write_obj(p: &Polygons, negative: &[bool]) -> String {
    let mut s = String::from("# random mesh\n");
    for v in &p.positions {
        writeln!(s, "v {} {} {}", v.x, v.y, v.z).unwrap();
    }
    for t in p.uvs.iter().flatten() {
        writeln!(s, "vt {} {}", t.x, 1.0 - t.y).unwrap();
    }
    for n in p.normals.iter().flatten() {
        writeln!(s, "vn {} {} {}", n.x, n.y, n.z).unwrap();
    }
    let count = p.positions.len() as i64;
    let mut current = None;
    for (k, (f, g)) in p.faces.iter().enumerate() {
        if current != Some(*g) {
            writeln!(s, "usemtl m{g}").unwrap();
            current = Some(*g);
        }
        s.push('f');
        for &i in f {
            let idx = if negative[k % negative.len()] {
                i as i64 - count
            } else {
                i as i64 + 1
            };
            match (p.uvs.is_some(), p.normals.is_some()) {
                (false, false) => write!(s, " {idx}"),
                (true, false) => write!(s, " {idx}/{idx}"),
                (false, true) => write!(s, " {idx}//{idx}"),
                (true, true) => write!(s, " {idx}/{idx}/{idx}"),
            }
            .unwrap();
        }
        s.push('\n');
    }
    s
}

/// Compares a parsed mesh with the expected triangles corner by corner (the parser may
/// renumber vertices).
fn same_corners(
    mesh: &TriangleMesh,
    p: &Polygons,
    expected: &[[u32; 3]],
) -> Result<(), TestCaseError> {
    prop_assert_eq!(mesh.len(), expected.len());
    prop_assert_eq!(mesh.normals.is_some(), p.normals.is_some());
    prop_assert_eq!(mesh.uvs.is_some(), p.uvs.is_some());
    for (got, want) in mesh.indices.iter().zip(expected) {
        for (&g, &w) in got.iter().zip(want) {
            let (g, w) = (g as usize, w as usize);
            prop_assert_eq!(mesh.positions[g], p.positions[w]);
            if let (Some(a), Some(b)) = (&mesh.normals, &p.normals) {
                prop_assert_eq!(a[g], b[w]);
            }
            if let (Some(a), Some(b)) = (&mesh.uvs, &p.uvs) {
                prop_assert!(
                    (a[g] - b[w]).abs().max_element() < 1e-6,
                    "{} vs {}",
                    a[g],
                    b[w]
                );
            }
        }
    }
    Ok(())
}

#[derive(Clone, Copy, Debug)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

fn write_ply(p: &Polygons, enc: Encoding, count_ty: &str, index_ty: &str) -> Vec<u8> {
    let format = match enc {
        Encoding::Ascii => "ascii",
        Encoding::Little => "binary_little_endian",
        Encoding::Big => "binary_big_endian",
    };
    let mut h = format!(
        "ply\nformat {format} 1.0\ncomment random\nelement vertex {}\n",
        p.positions.len()
    );
    h += "property double x\nproperty float y\nproperty float z\nproperty uchar red\n";
    if p.normals.is_some() {
        h += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if p.uvs.is_some() {
        h += "property float texture_u\nproperty float texture_v\n";
    }
    h += "element material 2\nproperty list uchar float weights\nproperty short id\n";
    write!(
        h,
        "element face {}\nproperty list {count_ty} {index_ty} vertex_indices\n",
        p.faces.len()
    )
    .unwrap();
    h += "property int flags\nend_header\n";
    let mut out = h.into_bytes();
    let mut rec = Record { enc, out: &mut out };
    for (k, v) in p.positions.iter().enumerate() {
        rec.num("double", v.x as f64);
        rec.num("float", v.y as f64);
        rec.num("float", v.z as f64);
        rec.num("uchar", (k % 256) as f64);
        for n in p.normals.iter().map(|n| n[k]) {
            n.to_array()
                .iter()
                .for_each(|&c| rec.num("float", c as f64));
        }
        for t in p.uvs.iter().map(|t| t[k]) {
            t.to_array()
                .iter()
                .for_each(|&c| rec.num("float", c as f64));
        }
        rec.end();
    }
    for m in 0..2 {
        rec.num("uchar", m as f64);
        (0..m).for_each(|_| rec.num("float", 0.5));
        rec.num("short", -(m as f64));
        rec.end();
    }
    for (f, _) in &p.faces {
        rec.num(count_ty, f.len() as f64);
        f.iter().for_each(|&i| rec.num(index_ty, i as f64));
        rec.num("int", -7.0);
        rec.end();
    }
    out
}

/// Writes values of one record in an encoding.
struct Record<'a> {
    enc: Encoding,
    out: &'a mut Vec<u8>,
}

impl Record<'_> {
    fn num(&mut self, ty: &str, v: f64) {
        let bytes: Vec<u8> = match ty {
            "uchar" => vec![v as u8],
            "short" => (v as i16).to_le_bytes().to_vec(),
            "ushort" => (v as u16).to_le_bytes().to_vec(),
            "int" => (v as i32).to_le_bytes().to_vec(),
            "uint" => (v as u32).to_le_bytes().to_vec(),
            "float" => (v as f32).to_le_bytes().to_vec(),
            _ => v.to_le_bytes().to_vec(),
        };
        match self.enc {
            Encoding::Ascii => {
                let text = match ty {
                    "float" => format!("{} ", v as f32),
                    _ => format!("{v} "),
                };
                self.out.extend_from_slice(text.as_bytes());
            }
            Encoding::Little => self.out.extend(bytes),
            Encoding::Big => self.out.extend(bytes.into_iter().rev()),
        }
    }

    fn end(&mut self) {
        if let Encoding::Ascii = self.enc {
            self.out.push(b'\n');
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn obj_round_trip(p in polygons(), negative in prop::collection::vec(any::<bool>(), 1..4)) {
        prop_assume!(well_shaped(&p));
        let text = write_obj(&p, &negative);
        let file = obj::parse(text.as_bytes(), Path::new("r.obj")).unwrap();
        let order = p.group_order();
        prop_assert_eq!(file.groups.len(), order.len());
        for (group, g) in file.groups.iter().zip(order) {
            prop_assert_eq!(group.material.clone(), Some(format!("m{g}")));
            prop_assert_eq!(group.mesh.degenerate_dropped, 0);
            same_corners(&group.mesh, &p, &p.fans(Some(g)))?;
            // One vertex per distinct (v, vt, vn) triple used by the group.
            let mut used: Vec<u32> = p.fans(Some(g)).into_iter().flatten().collect();
            used.sort_unstable();
            used.dedup();
            prop_assert_eq!(group.mesh.positions.len(), used.len());
        }
    }

    #[test]
    fn ply_round_trip(
        p in polygons(),
        enc in prop_oneof![Just(Encoding::Ascii), Just(Encoding::Little), Just(Encoding::Big)],
        count_ty in prop_oneof![Just("uchar"), Just("int"), Just("uint")],
        index_ty in prop_oneof![Just("int"), Just("uint"), Just("ushort")],
    ) {
        prop_assume!(well_shaped(&p));
        let bytes = write_ply(&p, enc, count_ty, index_ty);
        let mesh = ply::parse(&bytes, Path::new("r.ply")).unwrap();
        prop_assert_eq!(mesh.degenerate_dropped, 0);
        prop_assert_eq!(&mesh.positions, &p.positions);
        prop_assert_eq!(&mesh.indices, &p.fans(None));
        same_corners(&mesh, &p, &p.fans(None))?;
        // A truncated binary file is an error, never a panic or a short mesh.
        if !matches!(enc, Encoding::Ascii) {
            let cut = &bytes[..bytes.len() - 3];
            let err = ply::parse(cut, Path::new("r.ply")).unwrap_err().to_string();
            prop_assert!(err.contains("unexpected end of file"), "{}", err);
        }
    }
}

// ------------------------------- corrupted files -------------------------------

/// A parser's verdict on a corrupted file: a mesh or material list, or a one-line error
/// naming the file; a panic fails the test by itself.
fn refused_cleanly<T>(
    result: Result<T, skeltrace_scene::SceneError>,
    name: &str,
) -> Result<(), TestCaseError> {
    if let Err(e) = result {
        let msg = e.to_string();
        prop_assert!(msg.contains(name), "{msg:?} names {name}");
        prop_assert!(!msg.contains('\n'), "{msg:?} is one line");
    }
    Ok(())
}

const MTL: &str = "# materials\nnewmtl red\nKd 0.8 0.1 0.1\nKs 0.2 0.2 0.2\nNs 120\nd 1\n\
                   newmtl lamp\nKe 10 9 8\nNi 1.5\nmap_Kd tex/wood.png\n";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn corrupted_meshes_give_an_error_naming_the_file_never_a_panic(
        p in polygons(),
        format in 0usize..5,
        m in skeltrace_testdata::corrupt::mutation(),
    ) {
        let (name, bytes) = match format {
            0 => ("c.obj", write_obj(&p, &[false, true]).into_bytes()),
            1 => ("c.ply", write_ply(&p, Encoding::Ascii, "uchar", "int")),
            2 => ("c.ply", write_ply(&p, Encoding::Little, "uint", "ushort")),
            3 => ("c.ply", write_ply(&p, Encoding::Big, "int", "uint")),
            _ => ("c.mtl", MTL.as_bytes().to_vec()),
        };
        let bad = m.apply(&bytes);
        let path = Path::new(name);
        match format {
            0 => refused_cleanly(obj::parse(&bad, path), name)?,
            4 => refused_cleanly(mtl::parse(&bad, path), name)?,
            _ => refused_cleanly(ply::parse(&bad, path), name)?,
        }
    }
}

// ------------------------------- Mitsuba's serialized format -------------------------------

/// What the test's own `.serialized` encoder writes for one mesh.
struct SerializedOptions {
    version: u16,
    double: bool,
    colors: bool,
    face_normals: bool,
}

/// One mesh, encoded independently of the parser: header, then the zlib stream.
fn serialized_mesh(p: &Polygons, name: &str, o: &SerializedOptions) -> Vec<u8> {
    use flate2::write::ZlibEncoder;
    use std::io::Write as _;
    let mut data = Vec::new();
    let flags = u32::from(p.normals.is_some())
        | u32::from(p.uvs.is_some()) << 1
        | u32::from(o.colors) << 3
        | u32::from(o.face_normals) << 4
        | if o.double { 0x2000 } else { 0x1000 };
    data.extend(flags.to_le_bytes());
    if o.version == 4 {
        data.extend(name.as_bytes());
        data.push(0);
    }
    let tris = p.fans(None);
    data.extend((p.positions.len() as u64).to_le_bytes());
    data.extend((tris.len() as u64).to_le_bytes());
    let mut floats = |values: &mut dyn Iterator<Item = f32>| {
        for v in values {
            if o.double {
                data.extend(f64::from(v).to_le_bytes());
            } else {
                data.extend(v.to_le_bytes());
            }
        }
    };
    floats(&mut p.positions.iter().flat_map(|v| v.to_array()));
    if let Some(n) = &p.normals {
        floats(&mut n.iter().flat_map(|v| v.to_array()));
    }
    if let Some(t) = &p.uvs {
        floats(&mut t.iter().flat_map(|v| v.to_array()));
    }
    if o.colors {
        floats(&mut p.positions.iter().flat_map(|_| [0.25, 0.5, 0.75]));
    }
    for t in &tris {
        t.iter().for_each(|i| data.extend(i.to_le_bytes()));
    }
    let mut out = 0x041Cu16.to_le_bytes().to_vec();
    out.extend(o.version.to_le_bytes());
    let mut z = ZlibEncoder::new(out, flate2::Compression::default());
    z.write_all(&data).unwrap();
    z.finish().unwrap()
}

/// A whole file: the meshes one after the other, then the end-of-file dictionary.
fn serialized_file(meshes: &[Vec<u8>], version: u16) -> Vec<u8> {
    let mut out = Vec::new();
    let mut offsets = Vec::new();
    for m in meshes {
        offsets.push(out.len() as u64);
        out.extend(m);
    }
    for o in offsets {
        if version == 4 {
            out.extend(o.to_le_bytes());
        } else {
            out.extend((o as u32).to_le_bytes());
        }
    }
    out.extend((meshes.len() as u32).to_le_bytes());
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn serialized_round_trip(
        meshes in prop::collection::vec(polygons(), 1..4),
        version in 3u16..5, double: bool, colors: bool, face_normals: bool, pick: usize,
    ) {
        prop_assume!(meshes.iter().all(well_shaped));
        let o = SerializedOptions { version, double, colors, face_normals };
        let encoded: Vec<Vec<u8>> = meshes
            .iter()
            .enumerate()
            .map(|(k, p)| serialized_mesh(p, &format!("part{k}"), &o))
            .collect();
        let file = serialized_file(&encoded, version);
        let index = pick % meshes.len();
        let got = serialized::parse(&file, Path::new("m.serialized"), index).unwrap();
        let p = &meshes[index];
        prop_assert_eq!(&got.mesh.positions, &p.positions);
        prop_assert_eq!(&got.mesh.normals, &p.normals);
        prop_assert_eq!(&got.mesh.uvs, &p.uvs);
        prop_assert_eq!(&got.mesh.indices, &p.fans(None));
        let name = if version == 4 { format!("part{index}") } else { String::new() };
        prop_assert_eq!(got.name, name);
        // Past the last mesh: an error that says how many there are.
        let err = serialized::parse(&file, Path::new("m.serialized"), meshes.len()).unwrap_err();
        let expected = format!("the file has {} meshes", meshes.len());
        prop_assert!(err.to_string().contains(&expected), "{}", err);
    }

    #[test]
    fn corrupted_serialized_files_give_an_error_naming_the_file_never_a_panic(
        meshes in prop::collection::vec(polygons(), 1..3),
        version in 3u16..5, double: bool, pick in 0usize..3,
        m in skeltrace_testdata::corrupt::mutation(),
    ) {
        let o = SerializedOptions { version, double, colors: true, face_normals: false };
        let encoded: Vec<Vec<u8>> = meshes.iter().map(|p| serialized_mesh(p, "x", &o)).collect();
        let bad = m.apply(&serialized_file(&encoded, version));
        refused_cleanly(serialized::parse(&bad, Path::new("c.serialized"), pick), "c.serialized")?;
    }
}

#[test]
fn serialized_meshes_read_as_mitsuba_reads_them() {
    // tests/data/two-meshes.* come from scripts/mitsuba_serialized_reference.py: a file
    // written by Python's own encoder and what Mitsuba 3.9's `serialized` plugin read from it.
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let bytes = std::fs::read(data.join("two-meshes.serialized")).unwrap();
    let reference = std::fs::read_to_string(data.join("two-meshes.json")).unwrap();
    let reference: serde_json::Value = serde_json::from_str(&reference).unwrap();
    let meshes = reference.as_array().unwrap();
    assert_eq!(meshes.len(), 2);
    for (index, entry) in meshes.iter().enumerate() {
        let field = |name: &str| -> Option<Vec<Vec<f64>>> {
            let rows = entry.get(name)?.as_array().unwrap();
            let row = |r: &serde_json::Value| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect()
            };
            Some(rows.iter().map(row).collect())
        };
        let got = serialized::parse(&bytes, Path::new("two-meshes.serialized"), index).unwrap();
        let mesh = &got.mesh;
        let positions: Vec<Vec<f64>> = mesh
            .positions
            .iter()
            .map(|p| p.to_array().map(f64::from).to_vec())
            .collect();
        assert_eq!(positions, field("positions").unwrap(), "mesh {index}");
        let faces: Vec<Vec<f64>> = mesh
            .indices
            .iter()
            .map(|t| t.map(f64::from).to_vec())
            .collect();
        assert_eq!(faces, field("faces").unwrap(), "mesh {index}");
        let uvs = mesh.uvs.as_ref().map(|t| {
            t.iter()
                .map(|v| v.to_array().map(f64::from).to_vec())
                .collect::<Vec<_>>()
        });
        assert_eq!(uvs, field("uvs"), "mesh {index}");
        match (&mesh.normals, field("normals")) {
            (Some(ours), Some(theirs)) => {
                for (n, m) in ours.iter().zip(&theirs) {
                    // Mitsuba normalises the stored normals; the parser keeps them as stored.
                    let n = n.normalize();
                    assert!(
                        (0..3).all(|k| (f64::from(n[k]) - m[k]).abs() < 1e-6),
                        "{n:?} vs {m:?}"
                    );
                }
            }
            (None, None) => {}
            (ours, theirs) => panic!("mesh {index}: normals {ours:?} vs Mitsuba's {theirs:?}"),
        }
        assert_eq!(got.name, ["quad", "tetra"][index]);
    }
}
