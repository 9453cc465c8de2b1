//! The convergence chart of `skeltrace bench`: 8-bit MSE against seconds, log-log, every
//! method on one chart with the MSE thresholds marked (the paper's Fig. 7 measure).
//!
//! Drawn with `plotters`, as SVG (text left to the viewer's fonts, laid out with the
//! metrics of an embedded DejaVu Sans) and as PNG, whose text is rasterised from that font,
//! so that no system font is needed.

use anyhow::anyhow;
use plotters::coord::Shift;
use plotters::prelude::*;
use skeltrace_render::convergence::Checkpoint;
use std::sync::OnceLock;

/// Chart size in pixels.
const SIZE: (u32, u32) = (900, 600);

/// The family name the embedded font is registered under (plotters' default family).
const FONT: &str = "sans-serif";

/// Line colours of the methods, in order (then repeated).
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One method's curve.
pub struct Series<'a> {
    /// The method's name, for the legend.
    pub name: &'a str,
    /// Its checkpoints, in order.
    pub checkpoints: &'a [Checkpoint],
}

/// What the chart shows.
pub struct Chart<'a> {
    /// Title (the scene).
    pub title: &'a str,
    /// The curves.
    pub series: &'a [Series<'a>],
    /// The 8-bit MSE thresholds, drawn as horizontal lines.
    pub thresholds: &'a [f64],
}

/// The chart as an SVG document.
pub fn svg(chart: &Chart) -> anyhow::Result<String> {
    // Laying out the text needs the font's metrics, even in SVG.
    register_font()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| anyhow!("cannot draw the chart: {e}"))?;
    }
    Ok(text)
}

/// The chart as PNG bytes.
pub fn png(chart: &Chart) -> anyhow::Result<Vec<u8>> {
    register_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, chart).map_err(|e| anyhow!("cannot draw the chart: {e}"))?;
    }
    let mut bytes = Vec::new();
    let image = image::RgbImage::from_raw(w, h, rgb).expect("the buffer has the chart's size");
    image.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )?;
    Ok(bytes)
}

/// Registers the embedded font with plotters' rasteriser, once per process.
fn register_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    ok.then_some(())
        .ok_or_else(|| anyhow!("the embedded chart font does not load"))
}

/// The range of a log axis holding every value of `values`, with some room around them.
fn log_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi == 0.0 {
        return 0.1..10.0;
    }
    let (lo, hi) = if lo == hi {
        (lo / 2.0, hi * 2.0)
    } else {
        (lo, hi)
    };
    lo / 1.25..hi * 1.25
}

/// Tick values of a log axis: 1, 2 and 5 times the powers of ten within `range`.
fn ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let (lo, hi) = (
        range.start.log10().floor() as i32,
        range.end.log10().ceil() as i32,
    );
    (lo..=hi)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(k)))
        .filter(|v| range.contains(v))
        .collect()
}

/// A tick value without trailing zeros or float noise (0.30000000000000004 is "0.3").
fn tick_label(v: f64) -> String {
    let text = format!("{v:.6}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let all = || chart.series.iter().flat_map(|s| s.checkpoints.iter());
    let x = log_range(all().map(|c| c.seconds));
    let y = log_range(
        all()
            .map(|c| c.mse8)
            .chain(chart.thresholds.iter().copied()),
    );
    let mut plot = ChartBuilder::on(root)
        .caption(chart.title, (FONT, 24))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(
            x.clone().log_scale().with_key_points(ticks(&x)),
            y.clone().log_scale().with_key_points(ticks(&y)),
        )?;
    plot.configure_mesh()
        .x_desc("seconds (preprocessing included)")
        .y_desc("8-bit MSE")
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style((FONT, 15))
        .draw()?;
    let grey = RGBColor(110, 110, 110);
    for &t in chart.thresholds {
        let line = [(x.start, t), (x.end, t)];
        plot.draw_series(DashedLineSeries::new(line, 8, 6, grey.stroke_width(1)))?;
        let label = Text::new(format!("MSE {t}"), (x.start * 1.08, t * 1.06), (FONT, 15));
        plot.draw_series(std::iter::once(label))?;
    }
    for (i, series) in chart.series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let points: Vec<(f64, f64)> = series
            .checkpoints
            .iter()
            .filter(|c| c.seconds > 0.0 && c.mse8 > 0.0)
            .map(|c| (c.seconds, c.mse8))
            .collect();
        plot.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
            .label(series.name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], colour.stroke_width(2)));
        plot.draw_series(
            points
                .into_iter()
                .map(|p| Circle::new(p, 2, colour.filled())),
        )?;
    }
    plot.configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    root.present()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(scale: f64) -> Vec<Checkpoint> {
        (1..=20)
            .map(|spp| Checkpoint {
                seconds: 0.1 * f64::from(spp),
                spp,
                mse8: scale / f64::from(spp),
                relmse: 0.0,
            })
            .collect()
    }

    fn decode(bytes: &[u8]) -> image::RgbImage {
        image::load_from_memory(bytes).unwrap().to_rgb8()
    }

    /// The PNG's text is drawn: a chart with a long title differs from one without, in the
    /// title's band at the top (the font rasterises without system fonts).
    #[test]
    fn png_text_is_rendered_from_the_embedded_font() {
        let (a, b) = (curve(800.0), curve(300.0));
        let series = [
            Series {
                name: "none",
                checkpoints: &a,
            },
            Series {
                name: "other",
                checkpoints: &b,
            },
        ];
        let chart = |title| Chart {
            title,
            series: &series,
            thresholds: &[100.0, 40.0],
        };
        let titled = decode(&png(&chart("Convergence of a long title")).unwrap());
        let untitled = decode(&png(&chart("")).unwrap());
        assert_eq!(titled.dimensions(), SIZE);
        let band_differs = (0..SIZE.0)
            .flat_map(|x| (0..40).map(move |y| (x, y)))
            .filter(|&(x, y)| titled.get_pixel(x, y) != untitled.get_pixel(x, y))
            .count();
        assert!(band_differs > 200, "{band_differs} title pixels");
        // Each method's colour appears (its line).
        for colour in &COLOURS[..2] {
            let rgb = image::Rgb([colour.0, colour.1, colour.2]);
            assert!(titled.pixels().filter(|p| **p == rgb).count() > 100);
        }
    }

    #[test]
    fn svg_names_every_method_and_threshold() {
        let a = curve(500.0);
        let series = [Series {
            name: "none",
            checkpoints: &a,
        }];
        let text = svg(&Chart {
            title: "corridor",
            series: &series,
            thresholds: &[100.0, 40.0],
        })
        .unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let texts: Vec<&str> = doc
            .descendants()
            .filter_map(|n| n.text())
            .map(str::trim)
            .collect();
        for needle in [
            "corridor",
            "none",
            "MSE 100",
            "MSE 40",
            "8-bit MSE",
            "0.5",
            "2",
        ] {
            assert!(texts.contains(&needle), "{needle} missing from {texts:?}");
        }
    }

    #[test]
    fn ticks_are_one_two_five_per_decade_and_read_plainly() {
        assert_eq!(
            ticks(&(0.15..60.0)),
            [0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]
        );
        assert_eq!(tick_label(0.1 * 3.0), "0.3");
        assert_eq!(tick_label(2000.0), "2000");
        assert_eq!(tick_label(0.005), "0.005");
    }

    #[test]
    fn log_ranges_hold_their_values() {
        let r = log_range([3.0, 0.5, 40.0, f64::NAN, 0.0].into_iter());
        assert!(r.start < 0.5 && r.end > 40.0 && r.start > 0.0);
        let single = log_range([2.0].into_iter());
        assert!(single.start < 2.0 && single.end > 2.0);
        assert_eq!(log_range(std::iter::empty()), 0.1..10.0);
    }
}
