//! Reconstruction filters (`<rfilter>`), with Mitsuba 3's definitions and default radii.
//!
//! `mitchell`, `catmullrom` and `lanczos` have negative lobes: a pixel's weight sum can then
//! come close to zero, which the film guards against ([`super::Film::develop`]).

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
    /// `mitchell` (Mitchell and Netravali's cubic, radius 2, parameters `B` and `C`, both ⅓
    /// by default) and `catmullrom` (the same with `B = 0`, `C = ½`).
    Mitchell {
        /// The blur parameter `B`.
        b: f32,
        /// The ringing parameter `C`.
        c: f32,
    },
    /// `lanczos`: the windowed sinc `sinc(x) · sinc(x / lobes)` of radius `lobes` (default 3).
    Lanczos {
        /// Lobes of the sinc kept on each side, and the radius in pixels.
        lobes: u32,
    },
}

/// The radius of Mitsuba's `mitchell` and `catmullrom` filters.
const MITCHELL_RADIUS: f32 = 2.0;

/// Below this offset Mitsuba's `lanczos` is 1 (`sinc(0)`), avoiding `0 / 0`.
const LANCZOS_EPSILON: f32 = 1e-4;

/// Mitsuba's epsilon added to the box filter's radius.
const BOX_RADIUS_EPSILON: f32 = 1e-5;

impl Default for Filter {
    /// Mitsuba's default when a film names no filter: `gaussian` with stddev 0.5.
    fn default() -> Self {
        Filter::Gaussian { stddev: 0.5 }
    }
}

impl Filter {
    /// Reads an `<rfilter>` object (`box` and `tent` take `radius`, `gaussian` `stddev`,
    /// `mitchell` `B` and `C`, `lanczos` `lobes`; `catmullrom` takes none).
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
            "mitchell" => {
                let finite = |name: &str, default: f32| -> Result<f32, SceneError> {
                    let v = obj.float_or(name, default)?;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(obj.property_error(name, "expected a finite number"))
                    }
                };
                Ok(Filter::Mitchell {
                    b: finite("B", 1.0 / 3.0)?,
                    c: finite("C", 1.0 / 3.0)?,
                })
            }
            "catmullrom" => Ok(Filter::Mitchell { b: 0.0, c: 0.5 }),
            "lanczos" => {
                let lobes = obj.int_or("lobes", 3)?;
                // Beyond 64 lobes the film's blocks would be mostly border.
                let lobes = u32::try_from(lobes)
                    .ok()
                    .filter(|n| (1..=64).contains(n))
                    .ok_or_else(|| obj.property_error("lobes", "expected an integer in 1..=64"))?;
                Ok(Filter::Lanczos { lobes })
            }
            other => Err(obj.error(format!(
                "unsupported reconstruction filter '{other}' (supported: box, tent, gaussian, \
                 mitchell, catmullrom, lanczos)"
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
            Filter::Mitchell { .. } => MITCHELL_RADIUS,
            Filter::Lanczos { lobes } => lobes as f32,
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
            Filter::Mitchell { b, c } => mitchell(x.abs(), b, c),
            Filter::Lanczos { lobes } => lanczos(x.abs(), lobes as f32),
        }
    }

    /// Whether the filter can be negative (`mitchell`, `catmullrom`, `lanczos`): only then
    /// does a pixel's `Σ |w|` differ from its `Σ w`.
    pub fn has_negative_lobes(&self) -> bool {
        matches!(self, Filter::Mitchell { .. } | Filter::Lanczos { .. })
    }

    /// How many pixels beyond a tile a sample inside it can reach (Mitsuba's border size).
    pub fn border_size(&self) -> u32 {
        (self.radius() - 0.5).ceil().max(0.0) as u32
    }
}

/// Mitchell and Netravali's cubic at `x ≥ 0` (on Mitsuba's radius 2, hence unscaled).
fn mitchell(x: f32, b: f32, c: f32) -> f32 {
    let (x2, x3) = (x * x, x * x * x);
    let v = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x3 + (-18.0 + 12.0 * b + 6.0 * c) * x2 + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x3
            + (6.0 * b + 30.0 * c) * x2
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v / 6.0
}

/// The Lanczos window `sinc(x) · sinc(x / a)` at `x ≥ 0`, zero beyond `a`.
fn lanczos(x: f32, a: f32) -> f32 {
    if x > a {
        return 0.0;
    }
    if x < LANCZOS_EPSILON {
        return 1.0;
    }
    let px = std::f32::consts::PI * x;
    let pxa = px / a;
    (px.sin() * pxa.sin()) / (px * pxa)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> [Filter; 9] {
        [
            Filter::default_box(),
            Filter::Box { radius: 1.5 },
            Filter::Tent { radius: 1.0 },
            Filter::Tent { radius: 2.5 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Mitchell {
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            Filter::Mitchell { b: 0.0, c: 0.5 },
            Filter::Lanczos { lobes: 3 },
            Filter::Lanczos { lobes: 1 },
        ]
    }

    fn rings(f: Filter) -> bool {
        f.has_negative_lobes()
    }

    #[test]
    fn filters_are_even_and_vanish_beyond_their_radius() {
        for f in all() {
            let r = f.radius();
            for i in 0..=200 {
                let x = 2.0 * r * i as f32 / 200.0;
                assert_eq!(f.eval(x), f.eval(-x), "{f:?} at {x}");
                assert!(f.eval(x) >= 0.0 || rings(f), "{f:?} at {x}");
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
        // Mitchell–Netravali cubics integrate to 1 for every B and C (their normalisation).
        for (b, c) in [(1.0 / 3.0, 1.0 / 3.0), (0.0, 0.5), (1.0, 0.0), (0.2, 0.7)] {
            let m = integral(Filter::Mitchell { b, c });
            assert!((m - 1.0).abs() < 1e-4, "B {b} C {c}: {m}");
        }
    }

    /// The Mitchell cubic is continuous with a continuous slope at its knots 0, 1 and 2 (so
    /// are its published coefficients), and Lanczos is zero at the integers inside its radius.
    #[test]
    fn ringing_filters_are_smooth_and_interpolate_as_designed() {
        for (b, c) in [(1.0 / 3.0, 1.0 / 3.0), (0.0, 0.5), (0.6, 0.1)] {
            let f = Filter::Mitchell { b, c };
            for knot in [1.0f32, 2.0] {
                let h = 1e-3;
                let (lo, at, hi) = (f.eval(knot - h), f.eval(knot), f.eval(knot + h));
                assert!(
                    (lo - at).abs() < 2e-3 && (hi - at).abs() < 2e-3,
                    "{f:?} at {knot}"
                );
                let slope = |a: f32, b: f32| (b - a) / h;
                assert!(
                    (slope(lo, at) - slope(at, hi)).abs() < 1e-2,
                    "{f:?} at {knot}"
                );
            }
            let h = 1e-3;
            assert!(
                (f.eval(h) - f.eval(0.0)).abs() < 1e-5,
                "{f:?}: not flat at 0"
            );
        }
        // Catmull-Rom interpolates: 1 at 0, 0 at ±1.
        let cr = Filter::Mitchell { b: 0.0, c: 0.5 };
        assert!((cr.eval(0.0) - 1.0).abs() < 1e-6 && cr.eval(1.0).abs() < 1e-6);
        for lobes in [1, 2, 3, 5] {
            let f = Filter::Lanczos { lobes };
            assert_eq!(f.eval(0.0), 1.0);
            for k in 1..=lobes {
                assert!(f.eval(k as f32).abs() < 1e-6, "{f:?} at {k}");
            }
            assert!(f.eval(1.5) < 0.0 || lobes == 1, "{f:?}: no negative lobe");
        }
    }

    /// The `<rfilter>` of a film given as XML, read.
    fn read(rfilter: &str) -> Result<Filter, String> {
        use skeltrace_scene::{load_str, MemorySource, ObjectKind};
        let xml = format!(
            "<scene version=\"3.0.0\">\n<film type=\"hdrfilm\">\n{rfilter}\n</film></scene>"
        );
        let root = load_str(
            &xml,
            std::path::Path::new("f.xml"),
            &[],
            &MemorySource::new(),
        )
        .map_err(|e| e.to_string())?;
        let film = root.children_of(ObjectKind::Film).next().unwrap();
        let rfilter = film
            .children_of(ObjectKind::ReconstructionFilter)
            .next()
            .unwrap();
        Filter::from_object(rfilter).map_err(|e| e.to_string())
    }

    #[test]
    fn ringing_filters_read_mitsubas_parameters() {
        let mitchell = read(
            r#"<rfilter type="mitchell"><float name="B" value="0.5"/><float name="C" value="0.25"/></rfilter>"#,
        );
        assert_eq!(mitchell, Ok(Filter::Mitchell { b: 0.5, c: 0.25 }));
        assert_eq!(
            read(r#"<rfilter type="catmullrom"/>"#),
            Ok(Filter::Mitchell { b: 0.0, c: 0.5 })
        );
        assert_eq!(
            read(r#"<rfilter type="lanczos"/>"#),
            Ok(Filter::Lanczos { lobes: 3 })
        );
        let lobes = read(r#"<rfilter type="lanczos"><integer name="lobes" value="2"/></rfilter>"#);
        assert_eq!(lobes, Ok(Filter::Lanczos { lobes: 2 }));
    }

    /// Bad parameters are errors naming the file, the line, the property and what was
    /// expected.
    #[test]
    fn bad_filter_parameters_are_located_errors() {
        let cases = [
            (
                r#"<rfilter type="lanczos"><integer name="lobes" value="0"/></rfilter>"#,
                "expected an integer in 1..=64",
            ),
            (
                r#"<rfilter type="lanczos"><integer name="lobes" value="-2"/></rfilter>"#,
                "lobes",
            ),
            (
                r#"<rfilter type="lanczos"><float name="lobes" value="3"/></rfilter>"#,
                "expected an integer",
            ),
            (
                r#"<rfilter type="mitchell"><string name="B" value="soft"/></rfilter>"#,
                "B",
            ),
            (
                r#"<rfilter type="sinc"/>"#,
                "supported: box, tent, gaussian, mitchell, catmullrom, lanczos",
            ),
        ];
        for (xml, what) in cases {
            let e = read(xml).unwrap_err();
            assert!(e.contains("f.xml:3") && e.contains(what), "{xml}: {e}");
        }
    }

    #[test]
    fn border_sizes_are_mitsubas() {
        assert_eq!(Filter::default_box().border_size(), 1);
        assert_eq!(Filter::Tent { radius: 1.0 }.border_size(), 1);
        assert_eq!(Filter::Gaussian { stddev: 0.5 }.border_size(), 2);
        // Mitsuba 3.9's `border_size()` of mitchell and of lanczos with 1, 2, 4 lobes.
        assert_eq!(Filter::Mitchell { b: 0.0, c: 0.5 }.border_size(), 2);
        for (lobes, border) in [(1, 1), (2, 2), (3, 3), (4, 4)] {
            assert_eq!(Filter::Lanczos { lobes }.border_size(), border);
        }
    }
}
