//! Agreement with Mitsuba 3 of the sensors and the crop window: a cropped perspective camera
//! (`crop.xml`), a thin lens with `sample_border` (`thinlens.xml`) and a scaled orthographic
//! camera (`orthographic.xml`), against the references of
//! `scripts/mitsuba_sensor_reference.py` in `tests/data/sensors`.
//!
//! Criterion: that of the CLI's Mitsuba agreement tests, see `common/mod.rs` (the sky is
//! noiseless, hence its rounding floor). The test checks its power on each scene: a render
//! with the camera subtly wrong (the window 2 pixels off, a pinhole instead of the lens, a 4%
//! larger extent) must fail.

mod common;

use common::assert_agrees_with_mitsuba;

#[test]
fn cropped_perspective_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("sensors", "crop", &[("crop_offset_x", "16")]);
}

#[test]
fn thin_lens_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("sensors", "thinlens", &[("aperture_radius", "0")]);
}

#[test]
fn orthographic_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("sensors", "orthographic", &[("extent", "2.6")]);
}
