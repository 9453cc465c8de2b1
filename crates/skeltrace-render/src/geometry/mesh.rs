//! Triangle meshes in world space, with Mitsuba 3's conventions for normals and uvs.

use super::transform::{transform_normal, transform_point};
use super::{face_forward, LocalGeometry, PositionSample};
use crate::digest::ContentHasher;
use crate::emitters::AliasTable;
use crate::math::{Frame, Mat4, Vec2, Vec3};
use skeltrace_scene::TriangleMesh;

/// The vector type of mesh files (`skeltrace_scene`), converted on construction.
type FileVec3 = glam::Vec3;

/// A world-space triangle mesh with an area distribution for uniform point sampling.
#[derive(Debug)]
pub struct Mesh {
    positions: Vec<Vec3>,
    /// Shading normals per vertex (world space, unit); `None` means face normals.
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    indices: Vec<[u32; 3]>,
    flip_normals: bool,
    /// What every hit on a triangle shares, one record per triangle.
    faces: Vec<Face>,
    /// Triangles by area, for uniform sampling.
    area_pmf: AliasTable,
    area: f32,
    /// `1 / area`, the density of every area sample: one division at construction instead of
    /// one per sample.
    inv_area: f32,
    /// Zero-area triangles removed, by the file parser or at construction.
    pub dropped_degenerate: usize,
    /// Set for Mitsuba's `rectangle`, which is sampled as Mitsuba samples it.
    parallelogram: Option<Parallelogram>,
}

/// A mesh that is one parallelogram with affine uvs (a `rectangle` under any `to_world`):
/// uniform points are then `corner + u.x edge_u + u.y edge_v` with uv `u`, as Mitsuba's
/// rectangle samples them, without choosing a triangle or warping into it (a square root
/// and a table lookup at every emitter sample on the commonest area light).
#[derive(Clone, Copy, Debug)]
struct Parallelogram {
    corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    /// The shading normal, the same all over.
    n: Vec3,
}

impl Mesh {
    /// Transforms `data` (as read by `skeltrace_scene`, or generated) to world space and
    /// validates it.
    ///
    /// Vertex normals are transformed by the inverse transpose of `to_world`. As in Mitsuba,
    /// a mesh without normals gets angle-weighted vertex normals, unless `face_normals` is
    /// set, which discards vertex normals altogether. `flip_normals` flips geometric and
    /// shading normals. Triangles with zero area are dropped (counted in
    /// [`Mesh::dropped_degenerate`]); the error names what is wrong otherwise.
    pub fn new(
        data: TriangleMesh,
        to_world: &Mat4,
        face_normals: bool,
        flip_normals: bool,
    ) -> Result<Self, String> {
        let TriangleMesh {
            positions,
            normals,
            uvs,
            indices,
            degenerate_dropped,
        } = data;
        validate_attributes(&positions, normals.as_deref(), uvs.as_deref(), &indices)?;
        let positions: Vec<Vec3> = positions
            .iter()
            .map(|&p| transform_point(to_world, p.into()))
            .collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("vertex {i} is not finite after to_world"));
        }
        let total = indices.len();
        let indices: Vec<[u32; 3]> = indices
            .into_iter()
            .filter(|t| triangle_area(&positions, t) > 0.0)
            .collect();
        if indices.is_empty() {
            return Err(format!("all {total} triangles have zero area"));
        }
        let normals = if face_normals {
            None
        } else {
            Some(match normals {
                Some(ns) => ns
                    .iter()
                    .map(|&n| transform_normal(to_world, n.into()))
                    .collect(),
                None => vertex_normals(&positions, &indices),
            })
        };
        let areas: Vec<f32> = indices
            .iter()
            .map(|t| triangle_area(&positions, t))
            .collect();
        let area_pmf = AliasTable::new(&areas);
        let faces = indices
            .iter()
            .map(|t| {
                Face::new(
                    t,
                    &positions,
                    normals.as_deref(),
                    uvs.as_deref(),
                    flip_normals,
                )
            })
            .collect();
        Ok(Self {
            dropped_degenerate: degenerate_dropped + total - indices.len(),
            positions,
            normals,
            uvs,
            indices,
            flip_normals,
            faces,
            area: area_pmf.total() as f32,
            inv_area: 1.0 / area_pmf.total() as f32,
            area_pmf,
            parallelogram: None,
        })
    }

    /// Adds what defines the mesh to a digest: its kind, its world-space vertices, normals
    /// and uvs, its triangles and whether its normals are flipped (the rest follows).
    pub(crate) fn hash_content(&self, h: &mut ContentHasher) {
        h.str(if self.parallelogram.is_some() {
            "rectangle"
        } else {
            "mesh"
        });
        h.f32s(self.positions.iter().flat_map(|p| p.to_array()));
        let normals = self.normals.as_deref().unwrap_or_default();
        h.u64(self.normals.is_some() as u64);
        h.f32s(normals.iter().flat_map(|n| n.to_array()));
        let uvs = self.uvs.as_deref().unwrap_or_default();
        h.u64(self.uvs.is_some() as u64);
        h.f32s(uvs.iter().flat_map(|uv| uv.to_array()));
        h.u64(self.indices.len() as u64);
        let indices = self.indices.iter().flatten().flat_map(|i| i.to_le_bytes());
        h.bytes(&indices.collect::<Vec<u8>>());
        h.u64(self.flip_normals as u64);
    }

    /// Mitsuba's `rectangle`: `[-1, 1]²` in the `z = 0` plane, normal `+z`,
    /// `uv = ((x + 1) / 2, (y + 1) / 2)`, then `to_world`.
    pub fn rectangle(to_world: &Mat4, flip_normals: bool) -> Result<Self, String> {
        let positions = vec![
            FileVec3::new(-1.0, -1.0, 0.0),
            FileVec3::new(1.0, -1.0, 0.0),
            FileVec3::new(1.0, 1.0, 0.0),
            FileVec3::new(-1.0, 1.0, 0.0),
        ];
        let uvs = positions
            .iter()
            .map(|p| (p.truncate() + 1.0) * 0.5)
            .collect();
        let data = TriangleMesh {
            positions,
            normals: Some(vec![FileVec3::Z; 4]),
            uvs: Some(uvs),
            indices: vec![[0, 1, 2], [2, 3, 0]],
            degenerate_dropped: 0,
        };
        let mut mesh = Self::new(data, to_world, false, flip_normals)?;
        // Vertices 0, 1 and 3 are the corners at uv (0, 0), (1, 0) and (0, 1); the mapping
        // is affine, so the parallelogram and its uvs are exact.
        let [p0, p1, _, p3] = [0, 1, 2, 3].map(|i| mesh.positions[i]);
        mesh.parallelogram = Some(Parallelogram {
            corner: p0,
            edge_u: p1 - p0,
            edge_v: p3 - p0,
            n: mesh.local_geometry(0, Vec2::ZERO).sh_n,
        });
        Ok(mesh)
    }

    /// Mitsuba's `cube`: `[-1, 1]³`, 24 vertices and 12 triangles with outward normals, each
    /// face mapped onto `[0, 1]²` exactly as Mitsuba 3's cube plugin does, then `to_world`.
    pub fn cube(to_world: &Mat4, flip_normals: bool) -> Result<Self, String> {
        // Faces in Mitsuba's vertex order: -y, +y, +x, +z, -x, -z; four corners each.
        const FACES: [(FileVec3, [[f32; 3]; 4]); 6] = [
            (
                FileVec3::NEG_Y,
                [
                    [1., -1., -1.],
                    [1., -1., 1.],
                    [-1., -1., 1.],
                    [-1., -1., -1.],
                ],
            ),
            (
                FileVec3::Y,
                [[1., 1., -1.], [-1., 1., -1.], [-1., 1., 1.], [1., 1., 1.]],
            ),
            (
                FileVec3::X,
                [[1., -1., -1.], [1., 1., -1.], [1., 1., 1.], [1., -1., 1.]],
            ),
            (
                FileVec3::Z,
                [[1., -1., 1.], [1., 1., 1.], [-1., 1., 1.], [-1., -1., 1.]],
            ),
            (
                FileVec3::NEG_X,
                [
                    [-1., -1., 1.],
                    [-1., 1., 1.],
                    [-1., 1., -1.],
                    [-1., -1., -1.],
                ],
            ),
            (
                FileVec3::NEG_Z,
                [
                    [1., 1., -1.],
                    [1., -1., -1.],
                    [-1., -1., -1.],
                    [-1., 1., -1.],
                ],
            ),
        ];
        const CORNER_UVS: [[f32; 2]; 4] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.]];
        let mut data = TriangleMesh::default();
        let (mut normals, mut uvs) = (Vec::new(), Vec::new());
        for (f, (n, corners)) in FACES.iter().enumerate() {
            let base = 4 * f as u32;
            for (c, uv) in corners.iter().zip(CORNER_UVS) {
                data.positions.push(FileVec3::from(*c));
                normals.push(*n);
                uvs.push(Vec2::from(uv));
            }
            data.indices.push([base, base + 1, base + 2]);
            data.indices.push([base + 3, base, base + 2]);
        }
        data.normals = Some(normals);
        data.uvs = Some(uvs);
        Self::new(data, to_world, false, flip_normals)
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The three world-space vertices of triangle `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let [a, b, c] = self.indices[i];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Total surface area.
    pub fn surface_area(&self) -> f32 {
        self.area
    }

    /// Bounding box of the vertices.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions
            .iter()
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            })
    }

    /// A point uniform by area: a triangle chosen in proportion to its area with `u.y`
    /// (the sample is then rescaled and reused, as Mitsuba does), and a point uniform in it.
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        if let Some(pg) = &self.parallelogram {
            return PositionSample {
                p: pg.corner + pg.edge_u * u.x + pg.edge_v * u.y,
                n: pg.n,
                uv: u,
                pdf: self.inv_area,
            };
        }
        let (i, uy) = self.area_pmf.sample_reuse(u.y);
        // Uniform point in a triangle (Mitsuba's square_to_uniform_triangle).
        let s = (1.0 - u.x).max(0.0).sqrt();
        let b = Vec2::new(1.0 - s, s * uy);
        let g = self.local_geometry(i as u32, b);
        PositionSample {
            p: g.p,
            n: g.sh_n,
            uv: g.uv,
            pdf: self.inv_area,
        }
    }

    /// Position, normals and uv at barycentric coordinates `b = (b1, b2)` of triangle `prim`.
    /// Always inlined, so that callers that drop the uv (emitter sampling) do not compute it.
    #[inline(always)]
    pub(crate) fn local_geometry(&self, prim: u32, b: Vec2) -> LocalGeometry {
        let idx = self.indices[prim as usize].map(|i| i as usize);
        let b0 = 1.0 - b.x - b.y;
        let [p0, p1, p2] = idx.map(|i| self.positions[i]);
        let p = p0 * b0 + p1 * b.x + p2 * b.y;
        let sign = if self.flip_normals { -1.0 } else { 1.0 };
        let face = &self.faces[prim as usize];
        let n = face.n;
        let sh_n = match (&face.sh_frame, &self.normals) {
            (Some(frame), _) => frame.n,
            (None, Some(ns)) => {
                let s = ns[idx[0]] * b0 + ns[idx[1]] * b.x + ns[idx[2]] * b.y;
                // A degenerate interpolated normal falls back to the face normal.
                let s = s.normalize_or_zero() * sign;
                if s == Vec3::ZERO {
                    n
                } else {
                    s
                }
            }
            (None, None) => n,
        };
        let uv = match &self.uvs {
            Some(uvs) => uvs[idx[0]] * b0 + uvs[idx[1]] * b.x + uvs[idx[2]] * b.y,
            None => b,
        };
        LocalGeometry {
            p,
            n: face_forward(n, sh_n),
            sh_n,
            uv,
            dp_du: face.dp_du,
            dp_dv: face.dp_dv,
            sh_frame: face.sh_frame,
        }
    }
}

/// The parts of a triangle's local geometry that do not depend on the point: computed once
/// at construction rather than at every hit, and kept together, one record per triangle.
#[derive(Clone, Copy, Debug)]
struct Face {
    /// Unit geometric normal, `flip_normals` applied.
    n: Vec3,
    /// Position derivatives (see [`LocalGeometry::dp_du`]).
    dp_du: Vec3,
    dp_dv: Vec3,
    /// The shading frame, when the shading normal is the same all over the triangle: the
    /// three vertex normals are one unit vector (faces of `rectangle`, `cube`, flat-shaded
    /// files), or there are none and it is the face normal. Hits then neither interpolate and
    /// normalise the normal nor build the frame (a division on the way to the next ray).
    sh_frame: Option<Frame>,
}

impl Face {
    fn new(
        t: &[u32; 3],
        positions: &[Vec3],
        normals: Option<&[Vec3]>,
        uvs: Option<&[Vec2]>,
        flip_normals: bool,
    ) -> Self {
        let sign = if flip_normals { -1.0 } else { 1.0 };
        let idx = t.map(|i| i as usize);
        let p = idx.map(|i| positions[i]);
        let n = sign * (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let (dp_du, dp_dv) = uvs
            .and_then(|uvs| uv_derivatives(p, idx.map(|i| uvs[i])))
            .unwrap_or_else(|| {
                // Mitsuba's stand-in, built around the face normal before flip_normals.
                let f = Frame::from_normal(n * sign);
                (f.s, f.t)
            });
        let sh_n = match normals {
            Some(ns) => {
                let [a, b, c] = idx.map(|i| ns[i]);
                (a == b && a == c && a != Vec3::ZERO).then_some(a * sign)
            }
            None => Some(n),
        };
        Self {
            n,
            dp_du,
            dp_dv,
            sh_frame: sh_n.map(|n| Frame::from_normal_tangent(n, dp_du)),
        }
    }
}

/// `(dp/du, dp/dv)` of the triangle `p` with texture coordinates `uv`: the solution of
/// `p1 − p0 = dp_du·Δu₁ + dp_dv·Δv₁`, `p2 − p0 = dp_du·Δu₂ + dp_dv·Δv₂`; `None` when the uv
/// triangle is degenerate (zero determinant), where Mitsuba keeps its stand-in frame.
fn uv_derivatives(p: [Vec3; 3], uv: [Vec2; 3]) -> Option<(Vec3, Vec3)> {
    let (duv0, duv1) = (uv[1] - uv[0], uv[2] - uv[0]);
    let (dp0, dp1) = (p[1] - p[0], p[2] - p[0]);
    let det = duv0.x * duv1.y - duv0.y * duv1.x;
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    Some((
        (duv1.y * dp0 - duv0.y * dp1) * inv_det,
        (duv0.x * dp1 - duv1.x * dp0) * inv_det,
    ))
}

fn triangle_area(positions: &[Vec3], t: &[u32; 3]) -> f32 {
    let [a, b, c] = t.map(|i| positions[i as usize]);
    0.5 * (b - a).cross(c - a).length()
}

/// Checks indices, attribute counts and finiteness before anything is transformed.
fn validate_attributes(
    positions: &[FileVec3],
    normals: Option<&[FileVec3]>,
    uvs: Option<&[Vec2]>,
    indices: &[[u32; 3]],
) -> Result<(), String> {
    if indices.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(format!(
            "vertex {i} has a non-finite position {:?}",
            positions[i]
        ));
    }
    let n = positions.len();
    if normals.is_some_and(|ns| ns.len() != n) || uvs.is_some_and(|uv| uv.len() != n) {
        return Err(format!("normal or uv count differs from the {n} positions"));
    }
    if let Some(ns) = normals {
        if let Some(i) = ns.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite normal"));
        }
    }
    if let Some(uv) = uvs {
        if let Some(i) = uv.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has non-finite texture coordinates"));
        }
    }
    for (f, t) in indices.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= n) {
            return Err(format!(
                "triangle {f} uses vertex {i}, but there are {n} vertices"
            ));
        }
    }
    Ok(())
}

/// Angle-weighted vertex normals (Thürmer & Wüthrich), what Mitsuba computes for meshes
/// without normals.
fn vertex_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for t in indices {
        let p = t.map(|i| positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for k in 0..3 {
            let e1 = (p[(k + 1) % 3] - p[k]).normalize();
            let e2 = (p[(k + 2) % 3] - p[k]).normalize();
            let angle = e1.dot(e2).clamp(-1.0, 1.0).acos();
            acc[t[k] as usize] += n * angle;
        }
    }
    acc.into_iter().map(|n| n.normalize_or_zero()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> TriangleMesh {
        TriangleMesh {
            positions: vec![
                FileVec3::ZERO,
                FileVec3::X,
                FileVec3::new(1.0, 1.0, 0.0),
                FileVec3::Y,
            ],
            normals: None,
            uvs: None,
            indices: vec![[0, 1, 2], [0, 2, 3]],
            degenerate_dropped: 0,
        }
    }

    #[test]
    fn rectangle_matches_mitsuba_parameterisation() {
        let m = Mat4::from_scale(glam::Vec3::new(2.0, 3.0, 1.0));
        let r = Mesh::rectangle(&m, false).unwrap();
        assert!((r.surface_area() - 24.0).abs() < 1e-5);
        for prim in 0..2 {
            for b in [Vec2::new(0.2, 0.3), Vec2::new(0.6, 0.1)] {
                let g = r.local_geometry(prim, b);
                let expected = Vec2::new(g.p.x / 2.0 + 1.0, g.p.y / 3.0 + 1.0) * 0.5;
                assert!((g.uv - expected).length() < 1e-6);
                assert!((g.n - Vec3::Z).length() < 1e-6);
            }
        }
        let flipped = Mesh::rectangle(&m, true).unwrap();
        assert!((flipped.local_geometry(0, Vec2::splat(0.3)).n + Vec3::Z).length() < 1e-6);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

        /// A rectangle's samples (taken on its parallelogram) are points of its triangles,
        /// with the normal and uv that a hit there gets, under any affine `to_world`.
        #[test]
        fn rectangle_samples_are_its_surface_points(
            m in proptest::array::uniform12(-2.0f32..2.0),
            flip in proptest::bool::ANY,
            u in proptest::array::uniform2(0.0f32..1.0),
        ) {
            let to_world = Mat4::from_cols_array(&[
                m[0], m[1], m[2], 0.0, m[3], m[4], m[5], 0.0,
                m[6], m[7], m[8], 0.0, m[9], m[10], m[11], 1.0,
            ]);
            proptest::prop_assume!(to_world.determinant().abs() > 1e-2);
            let r = Mesh::rectangle(&to_world, flip).unwrap();
            let s = r.sample_position(Vec2::from(u));
            // The local point of the sample: uv maps [0, 1]² onto [-1, 1]².
            let local = to_world.inverse().transform_point3a(s.p);
            let expected = Vec3::from((s.uv * 2.0 - 1.0).extend(0.0));
            proptest::prop_assert!((local - expected).length() < 1e-3, "{local} vs {expected}");
            // The triangle under the point, and its geometry there.
            let (prim, b) = if s.uv.x >= s.uv.y {
                (0, Vec2::new(s.uv.x - s.uv.y, s.uv.y))
            } else {
                (1, Vec2::new(s.uv.y - s.uv.x, 1.0 - s.uv.y))
            };
            let g = r.local_geometry(prim, b);
            proptest::prop_assert!((g.p - s.p).length() < 1e-4 * (1.0 + g.p.length()));
            proptest::prop_assert!((g.uv - s.uv).length() < 1e-5);
            proptest::prop_assert!((g.sh_n - s.n).length() < 1e-6);
            proptest::prop_assert!((s.pdf * r.surface_area() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn cube_normals_point_outward_and_agree_with_winding() {
        let c = Mesh::cube(&Mat4::IDENTITY, false).unwrap();
        assert_eq!(c.triangle_count(), 12);
        assert!((c.surface_area() - 24.0).abs() < 1e-5);
        for prim in 0..12 {
            let g = c.local_geometry(prim, Vec2::splat(1.0 / 3.0));
            assert!(g.n.dot(g.p) > 0.0, "face {prim} points inward");
            assert!(
                (g.n - g.sh_n).length() < 1e-6,
                "face {prim}: winding vs normal"
            );
        }
    }

    #[test]
    fn sampling_is_uniform_by_area() {
        // Two triangles of areas 1 and 3: the second should get 3/4 of the samples.
        let data = TriangleMesh {
            positions: vec![
                FileVec3::ZERO,
                FileVec3::new(2.0, 0.0, 0.0),
                FileVec3::new(0.0, 1.0, 0.0),
                FileVec3::new(10.0, 0.0, 0.0),
                FileVec3::new(12.0, 0.0, 0.0),
                FileVec3::new(10.0, 3.0, 0.0),
            ],
            indices: vec![[0, 1, 2], [3, 4, 5]],
            ..Default::default()
        };
        let m = Mesh::new(data, &Mat4::IDENTITY, false, false).unwrap();
        let n = 64;
        let mut second = 0;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let s = m.sample_position(u);
                assert!((s.pdf - 0.25).abs() < 1e-6);
                second += (s.p.x >= 10.0) as usize;
            }
        }
        assert_eq!(second, n * n * 3 / 4);
    }

    #[test]
    fn bad_meshes_are_rejected_with_reasons() {
        let mut nan = unit_square();
        nan.positions[2].y = f32::NAN;
        let err = Mesh::new(nan, &Mat4::IDENTITY, false, false).unwrap_err();
        assert!(err.contains("vertex 2"), "{err}");
        let mut out = unit_square();
        out.indices[1][2] = 7;
        let err = Mesh::new(out, &Mat4::IDENTITY, false, false).unwrap_err();
        assert!(err.contains("triangle 1 uses vertex 7"), "{err}");
        let mut flat = unit_square();
        flat.positions = vec![
            FileVec3::ZERO,
            FileVec3::X,
            FileVec3::new(2.0, 0.0, 0.0),
            FileVec3::X * 3.0,
        ];
        let err = Mesh::new(flat, &Mat4::IDENTITY, false, false).unwrap_err();
        assert!(err.contains("zero area"), "{err}");
        let mut one_flat = unit_square();
        one_flat.indices.push([1, 1, 2]);
        let m = Mesh::new(one_flat, &Mat4::IDENTITY, false, false).unwrap();
        assert_eq!(m.dropped_degenerate, 1);
    }

    proptest::proptest! {
        /// The shortcut for triangles with equal vertex normals gives the normalised
        /// interpolation of the vertex normals that other triangles get.
        #[test]
        fn flat_shading_normals_equal_the_interpolated_ones(
            m in proptest::array::uniform16(-2.0f32..2.0),
            b1 in 0.0f32..1.0,
            b2 in 0.0f32..1.0,
            flip in proptest::bool::ANY,
        ) {
            let to_world = Mat4::from_cols_array(&m);
            proptest::prop_assume!(to_world.determinant().abs() > 1e-2);
            let Ok(cube) = Mesh::cube(&to_world, flip) else {
                return Ok(());
            };
            let b = Vec2::new(b1, b2) * 0.5;
            for prim in 0..cube.triangle_count() {
                let ns = cube.normals.as_ref().unwrap();
                let idx = cube.indices[prim].map(|i| i as usize);
                proptest::prop_assert!(cube.faces[prim].sh_frame.is_some());
                let sign = if flip { -1.0 } else { 1.0 };
                let b0 = 1.0 - b.x - b.y;
                let interpolated = (ns[idx[0]] * b0 + ns[idx[1]] * b.x + ns[idx[2]] * b.y)
                    .normalize() * sign;
                let g = cube.local_geometry(prim as u32, b);
                proptest::prop_assert!((g.sh_n - interpolated).length() < 1e-6);
            }
        }
    }

    #[test]
    fn only_triangles_with_equal_vertex_normals_are_flat() {
        let curved = Mesh::new(
            TriangleMesh {
                normals: Some(vec![FileVec3::Z, FileVec3::X, FileVec3::Z, FileVec3::Z]),
                ..unit_square()
            },
            &Mat4::IDENTITY,
            false,
            false,
        )
        .unwrap();
        assert_eq!(
            curved
                .faces
                .iter()
                .map(|f| f.sh_frame.is_some())
                .collect::<Vec<_>>(),
            [false, true]
        );
        let g = curved.local_geometry(0, Vec2::new(0.5, 0.25));
        let expected = (Vec3::Z * 0.25 + Vec3::X * 0.5 + Vec3::Z * 0.25).normalize();
        assert!((g.sh_n - expected).length() < 1e-6);
    }

    #[test]
    fn recomputed_normals_of_a_flat_mesh_are_the_face_normal() {
        let m = Mesh::new(unit_square(), &Mat4::IDENTITY, false, false).unwrap();
        let g = m.local_geometry(1, Vec2::new(0.25, 0.5));
        assert!((g.sh_n - Vec3::Z).length() < 1e-6);
        assert!(
            (g.uv - Vec2::new(0.25, 0.5)).length() < 1e-6,
            "uv defaults to barycentrics"
        );
    }
}
