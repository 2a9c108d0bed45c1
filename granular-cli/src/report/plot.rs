//! PNG plots drawn from crates alone: plotters' bitmap backend with ab_glyph and the DejaVu
//! Sans font shipped in `assets/` (with its licence), so a fresh machine needs no system font
//! libraries.

use granular_sim::SimError;
use plotters::prelude::*;
pub use plotters::style::RGBColor;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mark {
    /// Markers at the points.
    #[default]
    Points,
    /// A line through the points.
    Line,
    /// A dashed line.
    Dashed,
    /// A shaded band of half-width `errors` about the points (an uncertainty band).
    Band,
}

/// The marker of a [`Mark::Points`] series: one per quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// A filled circle.
    #[default]
    Circle,
    /// A filled triangle.
    Triangle,
    /// An open square.
    Square,
    /// A cross.
    Cross,
}

/// Colours distinguishable in colour-blind vision and in print (Okabe and Ito's palette, its
/// yellow and orange left out: too faint on white); one per preset, black for references.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(90, 90, 90),
];

/// The colour of references (fits, guides, the paper's values).
pub const REFERENCE: RGBColor = RGBColor(0, 0, 0);

/// One series of a plot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
    /// Its colour (by default the palette's, in order of the series).
    pub color: Option<RGBColor>,
    /// Its marker, for [`Mark::Points`].
    pub marker: Marker,
    /// One standard error per point: error bars for [`Mark::Points`], the band's half-width for
    /// [`Mark::Band`]; none when empty.
    pub errors: Vec<f64>,
}

/// Axes of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes {
    /// Title.
    pub title: String,
    /// x label.
    pub x_label: String,
    /// y label.
    pub y_label: String,
    /// Logarithmic x.
    pub log_x: bool,
    /// Logarithmic y.
    pub log_y: bool,
}

fn output_error(path: &Path, message: impl ToString) -> SimError {
    SimError::output(path, message.to_string())
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        low = low.min(v);
        high = high.max(v);
    }
    if !(low.is_finite() && high.is_finite()) {
        return (if log { 0.1 } else { 0.0 }, 1.0);
    }
    if log {
        (low / 1.2, high * 1.2)
    } else {
        let pad = 0.05 * (high - low).max(1e-12 * high.abs().max(1.0));
        (low - pad, high + pad)
    }
}

/// Draw `series` on `axes` into a 1000 x 650 PNG at `path`, the legend in a column of its own
/// right of the plot (never over the data).
pub fn plot(path: &Path, axes: &Axes, series: &[Series]) -> Result<(), SimError> {
    let mut registered = Ok(());
    REGISTER.call_once(|| {
        registered =
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| ());
    });
    registered.map_err(|_| output_error(path, "the shipped font could not be loaded"))?;
    // The backend reports a file it cannot write as its own debug text: try the file first.
    std::fs::File::create(path).map_err(|e| output_error(path, e))?;
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| output_error(path, e))?;
    let (area, legend) = root.split_horizontally(740);
    let finite = |(x, y): &(f64, f64)| {
        x.is_finite() && y.is_finite() && (!axes.log_x || *x > 0.0) && (!axes.log_y || *y > 0.0)
    };
    let spans = |s: &Series| -> Vec<(f64, f64, f64)> {
        s.points
            .iter()
            .enumerate()
            .filter(|(_, p)| finite(p))
            .map(|(k, &(x, y))| {
                let e = s
                    .errors
                    .get(k)
                    .copied()
                    .filter(|e| e.is_finite())
                    .unwrap_or(0.0);
                // On a log axis a bar that would reach zero stops at a tenth of the point.
                let low = if axes.log_y {
                    (y - e).max(0.1 * y)
                } else {
                    y - e
                };
                (x, low, y + e)
            })
            .collect()
    };
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series
        .iter()
        .flat_map(|s| spans(s).into_iter().flat_map(|(_, l, h)| [l, h]));
    let (x0, x1) = range(xs, axes.log_x);
    let (y0, y1) = range(ys, axes.log_y);
    let color_of = |k: usize, s: &Series| {
        s.color
            .unwrap_or(PALETTE.get(k % PALETTE.len()).copied().unwrap_or(REFERENCE))
    };
    let mut builder = ChartBuilder::on(&area);
    builder
        .caption(&axes.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(75);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| output_error(path, e))?;
            chart
                .configure_mesh()
                .x_desc(axes.x_label.as_str())
                .y_desc(axes.y_label.as_str())
                .label_style(("sans-serif", 16))
                .x_label_formatter(&|x| tick(*x, x1 - x0))
                .y_label_formatter(&|y| tick(*y, y1 - y0))
                .axis_desc_style(("sans-serif", 20))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(|e| output_error(path, e))?;
            for (k, s) in series.iter().enumerate() {
                let color = color_of(k, s);
                let bars = spans(s);
                let points: Vec<(f64, f64)> = s.points.iter().copied().filter(finite).collect();
                let drawn = match s.mark {
                    Mark::Points => {
                        if !s.errors.is_empty() {
                            chart
                                .draw_series(bars.iter().map(|&(x, l, h)| {
                                    PathElement::new(vec![(x, l), (x, h)], color.stroke_width(2))
                                }))
                                .map_err(|e| output_error(path, e))?;
                        }
                        let style = color.filled();
                        match s.marker {
                            Marker::Circle => {
                                chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, style)))
                            }
                            Marker::Triangle => chart.draw_series(
                                points.iter().map(|&p| TriangleMarker::new(p, 6, style)),
                            ),
                            Marker::Square => chart.draw_series(points.iter().map(|&p| {
                                (EmptyElement::at(p)
                                    + Rectangle::new([(-4, -4), (4, 4)], color.stroke_width(2)))
                            })),
                            Marker::Cross => chart.draw_series(
                                points
                                    .iter()
                                    .map(|&p| Cross::new(p, 5, color.stroke_width(2))),
                            ),
                        }
                    }
                    Mark::Line => {
                        chart.draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                    }
                    Mark::Dashed => chart.draw_series(DashedLineSeries::new(
                        points.clone(),
                        8,
                        5,
                        color.stroke_width(2),
                    )),
                    Mark::Band => {
                        let mut outline: Vec<(f64, f64)> =
                            bars.iter().map(|&(x, _, h)| (x, h)).collect();
                        outline.extend(bars.iter().rev().map(|&(x, l, _)| (x, l)));
                        chart.draw_series(std::iter::once(Polygon::new(
                            outline,
                            color.mix(0.18).filled(),
                        )))
                    }
                }
                .map_err(|e| output_error(path, e))?;
                let _ = drawn;
            }
        }};
    }
    match (axes.log_x, axes.log_y) {
        (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)),
        (true, false) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)),
        (false, true) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())),
        (true, true) => {
            draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()))
        }
    }
    draw_legend(&legend, series, &color_of).map_err(|e| output_error(path, e))?;
    root.present().map_err(|e| output_error(path, e))?;
    Ok(())
}

/// A tick label: the value to seven significant digits, printed in its shortest form (a log
/// axis's 0.30000000000000004 reads 0.3), and 0 for what is zero but for rounding on an axis
/// of that `span`.
fn tick(value: f64, span: f64) -> String {
    if value.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    format!("{value:.6e}")
        .parse::<f64>()
        .map_or_else(|_| value.to_string(), |v| v.to_string())
}

/// The legend, one row a series: a sample of its mark in its colour, then its label.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    series: &[Series],
    color_of: &dyn Fn(usize, &Series) -> RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 15).into_font().color(&BLACK);
    for (k, s) in series.iter().enumerate() {
        let y = 70 + 26 * k as i32;
        let color = color_of(k, s);
        let (x0, x1) = (8, 40);
        match s.mark {
            Mark::Points => {
                let at = ((x0 + x1) / 2, y);
                match s.marker {
                    Marker::Circle => area.draw(&Circle::new(at, 4, color.filled()))?,
                    Marker::Triangle => area.draw(&TriangleMarker::new(at, 6, color.filled()))?,
                    Marker::Square => area.draw(&Rectangle::new(
                        [(at.0 - 4, at.1 - 4), (at.0 + 4, at.1 + 4)],
                        color.stroke_width(2),
                    ))?,
                    Marker::Cross => area.draw(&Cross::new(at, 5, color.stroke_width(2)))?,
                }
                if !s.errors.is_empty() {
                    area.draw(&PathElement::new(
                        vec![(at.0, y - 8), (at.0, y + 8)],
                        color.stroke_width(2),
                    ))?;
                }
            }
            Mark::Line => area.draw(&PathElement::new(
                vec![(x0, y), (x1, y)],
                color.stroke_width(2),
            ))?,
            Mark::Dashed => {
                for start in [x0, x0 + 13, x0 + 26] {
                    area.draw(&PathElement::new(
                        vec![(start, y), ((start + 8).min(x1), y)],
                        color.stroke_width(2),
                    ))?;
                }
            }
            Mark::Band => area.draw(&Rectangle::new(
                [(x0, y - 6), (x1, y + 6)],
                color.mix(0.18).filled(),
            ))?,
        }
        area.draw(&Text::new(s.label.clone(), (x1 + 8, y - 8), font.clone()))?;
    }
    Ok(())
}
