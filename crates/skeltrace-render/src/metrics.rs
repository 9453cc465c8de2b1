//! Image error metrics against a reference, including the paper's (NOTES §8).
//!
//! Images are row-major linear RGB pixels of the same size. All metrics average over every
//! pixel and channel.

/// Two images with different numbers of pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("images differ in size: {a} pixels vs {b} pixels")]
pub struct SizeMismatch {
    /// Pixels of the first image.
    pub a: usize,
    /// Pixels of the second image.
    pub b: usize,
}

/// The mean over all pixels and channels of `f(a, b)`.
fn mean_over_channels(
    a: &[[f32; 3]],
    b: &[[f32; 3]],
    f: impl Fn(f64, f64) -> f64,
) -> Result<f64, SizeMismatch> {
    if a.len() != b.len() {
        return Err(SizeMismatch {
            a: a.len(),
            b: b.len(),
        });
    }
    if a.is_empty() {
        return Ok(0.0);
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .flat_map(|(pa, pb)| (0..3).map(move |c| (f64::from(pa[c]), f64::from(pb[c]))))
        .map(|(x, y)| f(x, y))
        .sum();
    Ok(sum / (3 * a.len()) as f64)
}

/// Mean squared error of linear values.
pub fn mse(a: &[[f32; 3]], b: &[[f32; 3]]) -> Result<f64, SizeMismatch> {
    mean_over_channels(a, b, |x, y| (x - y).powi(2))
}

/// Relative MSE of `image` against `reference`: mean of `(a − b)² / (b² + 10⁻²)`, where the
/// small constant keeps black reference pixels from dominating.
pub fn rel_mse(image: &[[f32; 3]], reference: &[[f32; 3]]) -> Result<f64, SizeMismatch> {
    mean_over_channels(image, reference, |x, y| (x - y).powi(2) / (y * y + 1e-2))
}

/// The paper's error (NOTES §8): both images tonemapped to 8-bit sRGB (clamped to [0, 1],
/// sRGB transfer curve, rounded to 0..255), then the MSE of those integers.
pub fn srgb8_mse(a: &[[f32; 3]], b: &[[f32; 3]]) -> Result<f64, SizeMismatch> {
    mean_over_channels(a, b, |x, y| {
        (f64::from(srgb8(x as f32)) - f64::from(srgb8(y as f32))).powi(2)
    })
}

/// A linear value as an 8-bit sRGB code (NaN maps to 0).
pub fn srgb8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    let encoded = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (encoded * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn image(max_len: usize) -> impl Strategy<Value = Vec<[f32; 3]>> {
        prop::collection::vec(prop::array::uniform3(0.0f32..4.0), 1..max_len)
    }

    fn pair() -> impl Strategy<Value = (Vec<[f32; 3]>, Vec<[f32; 3]>)> {
        (1usize..40).prop_flat_map(|n| {
            let img = prop::collection::vec(prop::array::uniform3(0.0f32..4.0), n);
            (img.clone(), img)
        })
    }

    proptest! {
        #[test]
        fn metrics_vanish_on_equal_images(a in image(50)) {
            prop_assert_eq!(mse(&a, &a).unwrap(), 0.0);
            prop_assert_eq!(rel_mse(&a, &a).unwrap(), 0.0);
            prop_assert_eq!(srgb8_mse(&a, &a).unwrap(), 0.0);
        }

        #[test]
        fn mse_and_srgb8_mse_are_symmetric((a, b) in pair()) {
            prop_assert_eq!(mse(&a, &b).unwrap(), mse(&b, &a).unwrap());
            prop_assert_eq!(srgb8_mse(&a, &b).unwrap(), srgb8_mse(&b, &a).unwrap());
        }

        /// Scaling both images by k scales MSE by k²; a constant offset d gives MSE d².
        #[test]
        fn mse_scales_quadratically((a, b) in pair(), k in 0.1f32..10.0, d in -2.0f32..2.0) {
            let scale = |img: &[[f32; 3]], k: f32| img.iter().map(|p| p.map(|v| v * k)).collect::<Vec<_>>();
            let m = mse(&a, &b).unwrap();
            let scaled = mse(&scale(&a, k), &scale(&b, k)).unwrap();
            prop_assert!((scaled - f64::from(k * k) * m).abs() <= 1e-4 * scaled.max(1e-6));
            let shifted: Vec<_> = a.iter().map(|p| p.map(|v| v + d)).collect();
            let md = mse(&shifted, &a).unwrap();
            prop_assert!((md - f64::from(d * d)).abs() < 1e-4);
        }

        /// relMSE with a reference scaled by k against the reference: (k−1)²·b²/(b²+ε) per
        /// channel, brute-forced.
        #[test]
        fn rel_mse_of_a_scaled_reference(b in image(30), k in 0.0f32..3.0) {
            let a: Vec<_> = b.iter().map(|p| p.map(|v| v * k)).collect();
            let expected = b.iter().flatten().map(|&v| {
                let v = f64::from(v);
                (f64::from(k) - 1.0).powi(2) * v * v / (v * v + 1e-2)
            }).sum::<f64>() / (3 * b.len()) as f64;
            let got = rel_mse(&a, &b).unwrap();
            prop_assert!((got - expected).abs() <= 1e-4 * expected.max(1e-6));
        }

        /// The sRGB curve is monotone, and 8-bit MSE is bounded by 255².
        #[test]
        fn srgb8_is_monotone_and_bounded(x in -1.0f32..3.0, y in -1.0f32..3.0, (a, b) in pair()) {
            if x <= y { prop_assert!(srgb8(x) <= srgb8(y)); }
            prop_assert!(srgb8_mse(&a, &b).unwrap() <= 255.0 * 255.0);
        }
    }

    #[test]
    fn srgb8_known_codes() {
        // Black, white, saturation above 1, the linear segment, and mid-grey (0.2159 → 128.01).
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(7.5), 255);
        assert_eq!(srgb8(0.001), 3);
        assert_eq!(srgb8(0.2159), 128);
        // Black against white is 255² in every channel.
        assert_eq!(
            srgb8_mse(&[[0.0; 3]; 4], &[[1.0; 3]; 4]).unwrap(),
            255.0 * 255.0
        );
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let e = mse(&[[0.0; 3]; 3], &[[0.0; 3]; 4]).unwrap_err();
        assert_eq!(e, SizeMismatch { a: 3, b: 4 });
        assert!(srgb8_mse(&[[0.0; 3]; 2], &[]).is_err());
    }
}
