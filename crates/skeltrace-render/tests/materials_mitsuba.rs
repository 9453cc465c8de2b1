//! Agreement with Mitsuba 3 of meshes, textures and materials, one small scene each in
//! `tests/data/materials` (references and generated inputs by
//! `scripts/mitsuba_materials_reference.py`):
//! - `meshes`: a binary PLY and an OBJ (vertex normals and uvs), each with and without
//!   `face_normals`, an OBJ of non-planar quads without normals, a `cube` and a `disk`,
//!   one-sided area lights (a `rectangle`, an OBJ mesh) turned to face down by
//!   `flip_normals`, and a coarse emitting PLY with vertex normals (Mitsuba's emitter
//!   sampling takes the cosine to the interpolated normal, so `face_normals` changes its
//!   light by a few percent);
//! - `groups`: an OBJ without normals in three groups, one mesh for Mitsuba, whose computed
//!   vertex normals are smooth across the groups' borders (they were split there before
//!   `ObjFile::merged` joined the vertices groups share: 13 tile-channels failed);
//! - `winding`: meshes whose triangles wind against their outward vertex normals (a rough
//!   plastic, a rough conductor, an emitting lamp), which face as the shading normals say;
//! - `textures`: `bitmap` wrap modes (repeat, mirror, clamp), filters (bilinear, nearest),
//!   `raw`, sRGB PNG and JPEG, a `checkerboard` with `to_uv`, and a `roughconductor` with a
//!   textured `alpha`;
//! - `metals`: conductor presets (Au, Cu, Ag, Cr, Al), smooth, rough (GGX, Beckmann) and
//!   anisotropic (on a flat plate, whose shading frame is exact); dielectrics with named
//!   IORs (water in air, BK7); a `plastic` with a bitmap `diffuse_reflectance`; a
//!   `twosided` with a different BSDF on each face;
//! - `anisotropic`: an anisotropic GGX aluminium on a PLY blob, an OBJ torus (vertex normals
//!   and uvs) and a sphere, whose highlights follow the shading frame's tangent (Mitsuba's
//!   dp_du made orthogonal to the shading normal); before the frames followed dp_du, 69 of
//!   192 tile-channels were more than 4 standard errors off (8 × 512 spp).
//!
//! Criterion: see `common/mod.rs`. Each test checks its power with the scene subtly wrong:
//! the emitting PLY given `face_normals`, the copper torus's roughness 0.1 instead of 0.05,
//! the reversed plastic blob given `face_normals` (which then face inward), the first
//! panel's wrap mode `mirror` instead of `repeat`, the gold (the smooth sphere and the
//! twosided's back) made copper, `alpha_u` 0.05 instead of 0.03.

mod common;

use common::assert_agrees_with_mitsuba;

#[test]
fn meshes_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "meshes", &[("lamp_face_normals", "true")]);
}

#[test]
fn obj_groups_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "groups", &[("alpha", "0.1")]);
}

#[test]
fn reversed_windings_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "winding", &[("blob_face_normals", "true")]);
}

#[test]
fn textures_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "textures", &[("wrap_first", "mirror")]);
}

#[test]
fn metals_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "metals", &[("gold", "Cu")]);
}

#[test]
fn anisotropic_frames_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("materials", "anisotropic", &[("alpha_u", "0.05")]);
}
