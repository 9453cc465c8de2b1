//! Applying a `to_world` matrix to points, vectors and normals.

use crate::math::{Mat4, Vec3};

/// `m · (p, 1)`, with the projective divide (a no-op for affine matrices).
#[inline]
pub fn transform_point(m: &Mat4, p: Vec3) -> Vec3 {
    m.project_point3a(p)
}

/// `m · (v, 0)`: the linear part applied to a direction.
#[inline]
pub fn transform_vector(m: &Mat4, v: Vec3) -> Vec3 {
    m.transform_vector3a(v)
}

/// A normal transformed by the inverse transpose of `m`'s linear part, normalised; stays
/// perpendicular to transformed tangents under non-uniform scales.
#[inline]
pub fn transform_normal(m: &Mat4, n: Vec3) -> Vec3 {
    let inv = glam::Mat3A::from_mat4(*m).inverse().transpose();
    (inv * n).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Transformed normals stay perpendicular to transformed tangents, for any invertible
        /// affine map (including shears and non-uniform scales).
        #[test]
        fn normals_stay_perpendicular(c in prop::array::uniform9(-2.0f32..2.0),
                                      t in prop::array::uniform3(-1.0f32..1.0)) {
            let m3 = glam::Mat3::from_cols_array(&c);
            prop_assume!(m3.determinant().abs() > 0.1);
            let m = Mat4::from_mat3_translation(m3, glam::Vec3::from(t));
            let n = Vec3::new(0.3, -0.4, 0.866).normalize();
            let tangent = n.cross(Vec3::X).normalize();
            let n2 = transform_normal(&m, n);
            let t2 = transform_vector(&m, tangent).normalize();
            prop_assert!(n2.dot(t2).abs() < 1e-3);
            prop_assert!((n2.length() - 1.0).abs() < 1e-4);
        }
    }
}
