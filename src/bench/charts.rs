//! The report's SVG charts, drawn with `plotters`.

use super::*;
use plotters::coord::combinators::WithKeyPoints;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Line colours by scene (and bar colours by structure).
const COLOURS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];

/// A log axis around every value of `v`, out to whole decades, with a tick
/// at each decade.
fn decades(v: impl Iterator<Item = f64>) -> WithKeyPoints<LogCoord<f64>> {
    let (lo, hi) = v
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::MAX, 1e-3f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let lo = lo.min(hi).max(1e-3).log10().floor() as i32;
    let hi = (hi.log10().ceil() as i32).max(lo + 1);
    let ticks = (lo..=hi).map(|e| 10f64.powi(e)).collect();
    (10f64.powi(lo)..10f64.powi(hi))
        .log_scale()
        .with_key_points(ticks)
}

/// A legend line in the series' colour and dash.
fn legend_line<DB: DrawingBackend>(
    colour: RGBColor,
    dash: Option<(i32, i32)>,
) -> impl Fn((i32, i32)) -> DynElement<'static, DB, (i32, i32)> {
    move |(x, y)| match dash {
        None => PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2)).into_dyn(),
        Some((size, gap)) => {
            DashedPathElement::new(vec![(x, y), (x + 24, y)], size, gap, colour.stroke_width(2))
                .into_dyn()
        }
    }
}

/// Draws `f` into an SVG of `size` and returns the text (an error drawing
/// into a string is a bug in the chart: it is reported in the text).
fn svg(
    size: (u32, u32),
    f: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> std::result::Result<(), String>,
) -> String {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        let drawn = root
            .fill(&WHITE)
            .map_err(|e| e.to_string())
            .and_then(|_| f(&root))
            .and_then(|_| root.present().map_err(|e| e.to_string()));
        if let Err(e) = drawn {
            drop(root);
            return format!(
                "<svg xmlns=\"http://www.w3.org/2000/svg\"><text>chart: {e}</text></svg>\n"
            );
        }
    }
    out
}

/// A chart on `root` with the report's caption style and margins.
fn builder<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: String,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(root);
    b.caption(caption, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64);
    b
}

impl BenchReport {
    /// Frame time by depth (log scale), one line per (scene, variant): the
    /// scene by colour, the variant by dash, as SVG.
    pub fn chart_svg(&self) -> String {
        let mut depths: Vec<u32> = self.results.iter().map(|m| m.max_depth).collect();
        depths.sort_unstable();
        depths.dedup();
        let y = decades(self.results.iter().map(|m| m.frame_ms));
        let x = -0.25..(depths.len().max(1) as f64 - 0.75);
        svg((760, 440), |root| {
            let e = |e: DrawingAreaErrorKind<_>| e.to_string();
            let mut chart = builder(root, format!("Frame time by max depth — {}", self.device))
                .build_cartesian_2d(x, y)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                // A label at each depth's index, none between.
                .x_labels(2 * depths.len().max(1) + 1)
                .x_label_formatter(&|v| match depths.get(v.round() as usize) {
                    Some(d) if (v - v.round()).abs() < 1e-6 => d.to_string(),
                    _ => String::new(),
                })
                .y_label_formatter(&|v| format!("{v} ms"))
                .x_desc("max depth")
                .draw()
                .map_err(e)?;
            for (ci, c) in self.scenes.iter().enumerate() {
                let colour = COLOURS[ci % COLOURS.len()];
                for (variant, dash) in [
                    ("megakernel", None),
                    ("wavefront", Some((6, 3))),
                    ("wavefront-naive", Some((2, 3))),
                ] {
                    let points: Vec<(f64, f64)> = depths
                        .iter()
                        .enumerate()
                        .filter_map(|(i, &d)| {
                            self.find(&c.scene, variant, d)
                                .map(|m| (i as f64, m.frame_ms.max(1e-3)))
                        })
                        .collect();
                    if points.is_empty() {
                        continue;
                    }
                    let style = colour.stroke_width(2);
                    // A marker at each measurement (one depth draws no line).
                    let marks = points.iter().map(|&p| Circle::new(p, 3, colour.filled()));
                    chart.draw_series(marks).map_err(e)?;
                    let label = format!("{} {variant}", c.scene);
                    let series = match dash {
                        None => chart.draw_series(LineSeries::new(points, style)),
                        Some((size, gap)) => {
                            chart.draw_series(DashedLineSeries::new(points, size, gap, style))
                        }
                    }
                    .map_err(e)?;
                    series.label(label).legend(legend_line(colour, dash));
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(e)
        })
    }

    /// Diffuse-ray Mrays/s per scene and structure as grouped bars (log
    /// scale), the `--accels` chart.
    pub fn accel_chart_svg(&self) -> String {
        let mut scenes: Vec<&str> = Vec::new();
        for t in &self.accel_tests {
            if !scenes.contains(&t.scene.as_str()) {
                scenes.push(&t.scene);
            }
        }
        let kinds = AccelKind::ALL;
        let y = decades(self.accel_tests.iter().map(|t| t.diffuse_mrays));
        let bottom = y.range().start;
        let x = 0.0..scenes.len().max(1) as f64;
        let bar = 1.0 / (kinds.len() as f64 + 1.0);
        svg((760, 400), |root| {
            let e = |e: DrawingAreaErrorKind<_>| e.to_string();
            let mut chart = builder(
                root,
                format!(
                    "Diffuse-bounce rays, Mrays/s by structure — {}",
                    self.device
                ),
            )
            .build_cartesian_2d(x, y)
            .map_err(e)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                // Each group is labelled at its centre (i + 0.5), none between.
                .x_labels(2 * scenes.len().max(1) + 1)
                .x_label_formatter(&|v| {
                    let i = (v - 0.5).round();
                    match scenes.get(i as usize) {
                        Some(s) if (v - 0.5 - i).abs() < 1e-6 => s.to_string(),
                        _ => String::new(),
                    }
                })
                .y_label_formatter(&|v| format!("{v}"))
                .y_desc("Mrays/s")
                .draw()
                .map_err(e)?;
            for (ki, k) in kinds.iter().enumerate() {
                if !self.accel_tests.iter().any(|t| t.stats.kind == *k) {
                    continue;
                }
                let colour = COLOURS[ki % COLOURS.len()];
                let bars = scenes.iter().enumerate().filter_map(|(gi, scene)| {
                    let t = self
                        .accel_tests
                        .iter()
                        .find(|t| t.scene == *scene && t.stats.kind == *k)?;
                    let x0 = gi as f64 + bar * (0.5 + ki as f64);
                    Some(Rectangle::new(
                        [(x0, bottom), (x0 + 0.9 * bar, t.diffuse_mrays.max(bottom))],
                        colour.filled(),
                    ))
                });
                chart
                    .draw_series(bars)
                    .map_err(e)?
                    .label(k.name())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled())
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(e)
        })
    }
}
