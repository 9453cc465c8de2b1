//! The elementary transforms of a `<transform>` element, in double precision.
//!
//! Conventions follow Mitsuba 3's `Transform4f` (checked against Mitsuba 3.9): matrices act
//! on column vectors, `rotate` angles are in degrees (right-handed), and `lookat` maps the
//! local frame (x = left, y = up, z = view direction) to world space, so a camera looks along
//! its local +z.

use glam::{DMat4, DVec3, DVec4};

/// A translation by `t`.
pub fn translate(t: DVec3) -> DMat4 {
    DMat4::from_translation(t)
}

/// A (possibly non-uniform) scale by `s`.
pub fn scale(s: DVec3) -> DMat4 {
    DMat4::from_scale(s)
}

/// A right-handed rotation of `angle_deg` degrees around `axis`, or `None` for a zero axis.
///
/// The axis is normalised first. (Mitsuba 3.9 uses the axis as given, which for a non-unit
/// axis yields a matrix that is not a rotation; with a unit axis the results agree.)
pub fn rotate(axis: DVec3, angle_deg: f64) -> Option<DMat4> {
    let axis = axis.try_normalize()?;
    Some(DMat4::from_axis_angle(axis, angle_deg.to_radians()))
}

/// Mitsuba's `Transform::look_at`: columns `left = normalize(up × dir)`, `up' = dir × left`,
/// `dir = normalize(target - origin)` and `origin`. `None` when `target == origin` or `up`
/// is parallel to the view direction.
pub fn look_at(origin: DVec3, target: DVec3, up: DVec3) -> Option<DMat4> {
    let dir = (target - origin).try_normalize()?;
    let left = up.cross(dir).try_normalize()?;
    let new_up = dir.cross(left);
    Some(DMat4::from_cols(
        left.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        origin.extend(1.0),
    ))
}

/// A matrix given row by row (16 values), or a 3×3 linear part row by row (9 values).
pub fn from_rows(values: &[f64]) -> Option<DMat4> {
    let row = |r: &[f64]| DVec4::new(r[0], r[1], r[2], r[3]);
    match values.len() {
        16 => Some(
            DMat4::from_cols(
                row(&values[0..4]),
                row(&values[4..8]),
                row(&values[8..12]),
                row(&values[12..16]),
            )
            .transpose(),
        ),
        9 => {
            let v = values;
            let rows = [
                v[0], v[1], v[2], 0.0, v[3], v[4], v[5], 0.0, v[6], v[7], v[8], 0.0, 0.0, 0.0, 0.0,
                1.0,
            ];
            from_rows(&rows)
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values printed by Mitsuba 3.9 (`ScalarTransform4f().look_at(...)`).
    #[test]
    fn look_at_matches_mitsuba() {
        let m = look_at(
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(4.0, 6.0, 3.0),
            DVec3::Z,
        )
        .unwrap();
        let expected = from_rows(&[
            -0.8, 0.0, 0.6, 1.0, 0.6, 0.0, 0.8, 2.0, 0.0, 1.0, 0.0, 3.0, 0.0, 0.0, 0.0, 1.0,
        ])
        .unwrap();
        assert!(m.abs_diff_eq(expected, 1e-12), "{m}");
    }

    #[test]
    fn degenerate_inputs_are_rejected() {
        assert!(look_at(DVec3::ONE, DVec3::ONE, DVec3::Y).is_none());
        assert!(look_at(DVec3::ZERO, DVec3::Y, DVec3::Y).is_none());
        assert!(rotate(DVec3::ZERO, 10.0).is_none());
        assert!(from_rows(&[1.0; 12]).is_none());
    }

    #[test]
    fn rotate_quarter_turn_about_z_maps_x_to_y() {
        let m = rotate(DVec3::new(0.0, 0.0, 2.0), 90.0).unwrap();
        assert!(m.transform_vector3(DVec3::X).abs_diff_eq(DVec3::Y, 1e-12));
    }
}
