//! Agreement with Mitsuba 3 of whole renders of small scenes in `tests/data/plugins`
//! (references, and the images the scenes read, by `scripts/mitsuba_plugin_reference.py`):
//! one per plugin of issue 3, the `directional` and `spot` emitters, the `null` BSDF, the
//! `cylinder` shape (textured, placed by `p0`/`p1` and by `to_world`, and carrying an area
//! light), and `shapegroup` + `instance`; and three that combine plugins: `envmap` (an
//! importance-sampled environment map, rotated and scaled, over `plastic`, `roughplastic`
//! GGX `nonlinear`, Beckmann and anisotropic `roughconductor` spheres), `glass` (a `point`
//! light and a `sphere` area light, `roughdielectric`, `dielectric` and `thindielectric`)
//! and `blend` (a `constant` emitter and a `disk` area light, `blendbsdf` with a
//! `checkerboard` weight, `mask` with a `bitmap` opacity, an sRGB `bitmap` reflectance, and
//! `twosided` with two different BSDFs), and `mesh` (an OBJ with vertex normals and texture
//! coordinates, a smooth and a two-sided rough `conductor`, under an environment map read from
//! a Radiance HDR file with Mitsuba's `#?RGBE` signature and mirrored by a `to_world`
//! matrix).
//!
//! Criterion: see `common/mod.rs`. Each test checks its power with the scene subtly wrong:
//! the light's direction turned by a few degrees, the spot's beam width 3° wider, the null
//! surfaces made thin dielectrics (which reflect a few percent), the emitting tube's radius
//! (so its power) 7% larger, one instance scaled 5% larger, the environment map turned 2°
//! further (a third of a texel), the rough glass's IOR 1.5 → 1.65, the blend's larger weight
//! 0.8 → 0.7, the HDR sky 4% brighter.

mod common;

use common::assert_agrees_with_mitsuba;

#[test]
fn directional_emitter_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "directional", &[("direction", "0.65, -1, -0.5")]);
}

#[test]
fn spot_emitter_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "spot", &[("beam_width", "17")]);
}

#[test]
fn null_bsdf_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "null", &[("null_bsdf", "thindielectric")]);
}

#[test]
fn cylinder_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "cylinder", &[("light_radius", "0.16")]);
}

#[test]
fn instances_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "instance", &[("scale", "1.37")]);
}

#[test]
fn envmap_and_plastics_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "envmap", &[("sky_angle", "42")]);
}

#[test]
fn glass_and_point_light_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "glass", &[("rough_ior", "1.65")]);
}

#[test]
fn blend_mask_and_bitmaps_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "blend", &[("weight1", "0.7")]);
}

#[test]
fn obj_mesh_and_hdr_envmap_agree_with_mitsuba() {
    assert_agrees_with_mitsuba("plugins", "mesh", &[("sky_scale", "0.83")]);
}
