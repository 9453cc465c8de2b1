//! Reconstruction filters (`<rfilter>`), with Mitsuba 3's definitions and default radii.

use skeltrace_scene::{Object, SceneError};

/// A separable pixel reconstruction filter: a sample at offset `(dx, dy)` from a pixel centre
/// contributes with weight `eval(dx) · eval(dy)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// `box`: 1 within `radius` (default 0.5, plus Mitsuba's 1e-5 so that samples exactly on
    /// a pixel boundary are not lost).
    Box {
        /// Half-width in pixels.
        radius: f32,
    },
    /// `tent`: `1 − |x|/radius` (default radius 1).
    Tent {
        /// Half-width in pixels.
        radius: f32,
    },
    /// `gaussian`: a Gaussian of standard deviation `stddev` (default 0.5) cut at 4·stddev
    /// and shifted down so that it reaches zero there (Mitsuba's windowed Gaussian).
    Gaussian {
        /// Standard deviation in pixels.
        stddev: f32,
    },
}

/// Mitsuba's epsilon added to the box filter's radius.
const BOX_RADIUS_EPSILON: f32 = 1e-5;

impl Default for Filter {
    /// Mitsuba's default when a film names no filter: `gaussian` with stddev 0.5.
    fn default() -> Self {
        Filter::Gaussian { stddev: 0.5 }
    }
}

impl Filter {
    /// Reads an `<rfilter>` object (`box` and `tent` take `radius`, `gaussian` `stddev`).
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        let positive = |name: &str, default: f32| -> Result<f32, SceneError> {
            let v = obj.float_or(name, default)?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(obj.property_error(name, "expected a positive number"))
            }
        };
        match obj.plugin.as_str() {
            "box" => Ok(Filter::Box {
                radius: positive("radius", 0.5)? + BOX_RADIUS_EPSILON,
            }),
            "tent" => Ok(Filter::Tent {
                radius: positive("radius", 1.0)?,
            }),
            "gaussian" => Ok(Filter::Gaussian {
                stddev: positive("stddev", 0.5)?,
            }),
            other => Err(obj.error(format!(
                "unsupported reconstruction filter '{other}' (supported: box, tent, gaussian)"
            ))),
        }
    }

    /// The box filter of Mitsuba's default radius.
    pub fn default_box() -> Self {
        Filter::Box {
            radius: 0.5 + BOX_RADIUS_EPSILON,
        }
    }

    /// The half-width beyond which the filter is zero, in pixels.
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box { radius } | Filter::Tent { radius } => radius,
            Filter::Gaussian { stddev } => 4.0 * stddev,
        }
    }

    /// The 1D filter at offset `x` pixels from a pixel centre.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        match *self {
            Filter::Box { radius } => {
                if x.abs() <= radius {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Tent { radius } => (1.0 - x.abs() / radius).max(0.0),
            Filter::Gaussian { stddev } => {
                let alpha = -1.0 / (2.0 * stddev * stddev);
                let bias = (alpha * (4.0 * stddev).powi(2)).exp();
                ((alpha * x * x).exp() - bias).max(0.0)
            }
        }
    }

    /// How many pixels beyond a tile a sample inside it can reach (Mitsuba's border size).
    pub fn border_size(&self) -> u32 {
        (self.radius() - 0.5).ceil().max(0.0) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> [Filter; 5] {
        [
            Filter::default_box(),
            Filter::Box { radius: 1.5 },
            Filter::Tent { radius: 1.0 },
            Filter::Tent { radius: 2.5 },
            Filter::Gaussian { stddev: 0.5 },
        ]
    }

    #[test]
    fn filters_are_even_nonnegative_and_vanish_beyond_their_radius() {
        for f in all() {
            let r = f.radius();
            for i in 0..=200 {
                let x = 2.0 * r * i as f32 / 200.0;
                assert_eq!(f.eval(x), f.eval(-x), "{f:?} at {x}");
                assert!(f.eval(x) >= 0.0);
                if x > r {
                    assert_eq!(f.eval(x), 0.0, "{f:?} at {x}");
                }
            }
            assert!(f.eval(0.0) > 0.0);
        }
    }

    /// Integrals of the 1D profiles against their closed forms (midpoint rule).
    #[test]
    fn filter_integrals_match_closed_forms() {
        let integral = |f: Filter| {
            let r = f.radius() as f64;
            let n = 100_000;
            let h = 2.0 * r / n as f64;
            (0..n)
                .map(|i| f.eval((-r + (i as f64 + 0.5) * h) as f32) as f64 * h)
                .sum::<f64>()
        };
        let tent = integral(Filter::Tent { radius: 2.5 });
        assert!((tent - 2.5).abs() < 1e-4, "{tent}");
        let boxed = integral(Filter::Box { radius: 1.5 });
        assert!((boxed - 3.0).abs() < 1e-3, "{boxed}");
        // ∫ exp(-x²/2σ²) over ±4σ is σ√(2π)·erf(2√2); minus the bias times the window.
        let s = 0.5f64;
        let erf_2sqrt2 = 0.999_936_657_516_334_3;
        let bias = (-8.0f64).exp();
        let expected = s * (2.0 * std::f64::consts::PI).sqrt() * erf_2sqrt2 - bias * 8.0 * s;
        let gauss = integral(Filter::Gaussian { stddev: s as f32 });
        assert!((gauss - expected).abs() < 1e-4, "{gauss} vs {expected}");
    }

    #[test]
    fn border_sizes_are_mitsubas() {
        assert_eq!(Filter::default_box().border_size(), 1);
        assert_eq!(Filter::Tent { radius: 1.0 }.border_size(), 1);
        assert_eq!(Filter::Gaussian { stddev: 0.5 }.border_size(), 2);
    }
}
