//! Image error metrics against a reference, including the paper's (NOTES §8).
//!
//! Images are row-major linear RGB pixels of the same size. All metrics average over every
//! pixel and channel.

use crate::image_io::linear_to_srgb;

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
/// sRGB transfer curve, rounded to 0..255, as PNG output is), then the MSE of those integers.
pub fn srgb8_mse(a: &[[f32; 3]], b: &[[f32; 3]]) -> Result<f64, SizeMismatch> {
    Srgb8Reference::new(b).mse(a)
}

/// A linear value as an 8-bit sRGB code (NaN maps to 0).
pub fn srgb8(v: f32) -> u8 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (linear_to_srgb(v) * 255.0).round() as u8
}

/// A reference image held as its 8-bit sRGB codes, for measuring many images against it
/// with [`srgb8_mse`]'s metric (a convergence curve) without encoding it each time.
#[derive(Clone, Debug, PartialEq)]
pub struct Srgb8Reference {
    codes: Vec<[u8; 3]>,
}

impl Srgb8Reference {
    /// Encodes `reference`'s linear pixels.
    pub fn new(reference: &[[f32; 3]]) -> Self {
        Self {
            codes: reference.iter().map(|p| p.map(srgb8)).collect(),
        }
    }

    /// The 8-bit MSE of `image` (linear pixels) against the reference.
    pub fn mse(&self, image: &[[f32; 3]]) -> Result<f64, SizeMismatch> {
        if image.len() != self.codes.len() {
            return Err(SizeMismatch {
                a: image.len(),
                b: self.codes.len(),
            });
        }
        if image.is_empty() {
            return Ok(0.0);
        }
        let sum: u64 = image
            .iter()
            .zip(&self.codes)
            .flat_map(|(p, r)| (0..3).map(move |c| i64::from(srgb8(p[c])) - i64::from(r[c])))
            .map(|d| (d * d) as u64)
            .sum();
        Ok(sum as f64 / (3 * image.len()) as f64)
    }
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

    /// An 8-bit code found without the forward curve: the number of codes `k` ≥ 1 whose
    /// lower rounding edge, decoded by the inverse sRGB curve, lies at or below `v`.
    fn code_by_counting_edges(v: f64) -> i64 {
        (1..=255)
            .filter(|&k| v >= srgb_to_linear_f64((f64::from(k) - 0.5) / 255.0))
            .count() as i64
    }

    fn srgb_to_linear_f64(e: f64) -> f64 {
        if e <= 0.04045 {
            e / 12.92
        } else {
            ((e + 0.055) / 1.055).powf(2.4)
        }
    }

    /// A value at least 1e-4 (relative) away from every rounding edge, so that f32 and f64
    /// arithmetic agree on its code.
    fn off_edge() -> impl Strategy<Value = f32> {
        (-0.5f32..1.5).prop_filter("near a rounding edge", |&v| {
            let v = f64::from(v);
            (1..=255).all(|k| {
                let edge = srgb_to_linear_f64((f64::from(k) - 0.5) / 255.0);
                (v - edge).abs() > 1e-4 * edge
            })
        })
    }

    proptest! {
        /// The 8-bit MSE against a brute-force one: codes by counting decoded edges, then
        /// the mean of squared integer differences.
        #[test]
        fn srgb8_mse_matches_a_brute_force_oracle(
            pixels in prop::collection::vec((prop::array::uniform3(off_edge()), prop::array::uniform3(off_edge())), 1..24)
        ) {
            let (a, b): (Vec<[f32; 3]>, Vec<[f32; 3]>) = pixels.into_iter().unzip();
            let mut sum = 0i64;
            for (pa, pb) in a.iter().zip(&b) {
                for c in 0..3 {
                    let d = code_by_counting_edges(f64::from(pa[c])) - code_by_counting_edges(f64::from(pb[c]));
                    sum += d * d;
                }
            }
            let expected = sum as f64 / (3 * a.len()) as f64;
            prop_assert_eq!(srgb8_mse(&a, &b).unwrap(), expected);
            prop_assert_eq!(Srgb8Reference::new(&b).mse(&a).unwrap(), expected);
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
        let reference = Srgb8Reference::new(&[[0.5; 3]; 4]);
        assert_eq!(
            reference.mse(&[[0.5; 3]; 5]).unwrap_err(),
            SizeMismatch { a: 5, b: 4 }
        );
    }
}
