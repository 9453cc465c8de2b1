//! Agreement with Mitsuba 3 of the plugins of issue 3, one small scene each in
//! `tests/data/plugins` (references by `scripts/mitsuba_plugin_reference.py`): the
//! `directional` and `spot` emitters, the `null` BSDF, the `cylinder` shape (textured, placed
//! by `p0`/`p1` and by `to_world`, and carrying an area light), and `shapegroup` +
//! `instance`.
//!
//! Criterion: see `common/mod.rs`. Each test checks its power with the scene subtly wrong:
//! the light's direction turned by a few degrees, the spot's beam width 3° wider, the null
//! surfaces made thin dielectrics (which reflect a few percent), the emitting tube's radius
//! (so its power) 7% larger, one instance scaled 5% larger.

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
