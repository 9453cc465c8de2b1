//! Agreement with Mitsuba 3.9 of the `bumpmap` and `normalmap` BSDFs, one small scene each in
//! `tests/data/bump` (references by `scripts/mitsuba_bump_reference.py --renders`): a
//! bump-mapped diffuse sphere and a normal-mapped rough metal panel under an area light.
//!
//! Criterion: see `common/mod.rs`. Each test checks its power with the scene subtly wrong:
//! the bump scale 1.5 times too large, the normal map's `y` negated.

mod common;

use common::assert_agrees_with_mitsuba;

#[test]
fn bumpmap_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("bump", "bumpmap", &[("scale", "1.5")]);
}

#[test]
fn normalmap_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("bump", "normalmap", &[("normals", "normals_flipy.png")]);
}
