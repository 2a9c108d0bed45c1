//! PNG plots drawn from crates alone: plotters' bitmap backend with ab_glyph and the DejaVu
//! Sans font shipped in `assets/` (with its licence), so a fresh machine needs no system font
//! libraries.

use granular_sim::SimError;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Circles at the points.
    Points,
    /// A line through the points.
    Line,
    /// A dashed line.
    Dashed,
}

/// One series of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub mark: Mark,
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

/// Draw `series` on `axes` into a 900 x 650 PNG at `path`.
pub fn plot(path: &Path, axes: &Axes, series: &[Series]) -> Result<(), SimError> {
    let mut registered = Ok(());
    REGISTER.call_once(|| {
        registered =
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).map_err(|_| ());
    });
    registered.map_err(|_| output_error(path, "the shipped font could not be loaded"))?;
    // The backend reports a file it cannot write as its own debug text: try the file first.
    std::fs::File::create(path).map_err(|e| output_error(path, e))?;
    let root = BitMapBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| output_error(path, e))?;
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let (x0, x1) = range(xs, axes.log_x);
    let (y0, y1) = range(ys, axes.log_y);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&axes.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| output_error(path, e))?;
            chart
                .configure_mesh()
                .x_desc(axes.x_label.as_str())
                .y_desc(axes.y_label.as_str())
                .label_style(("sans-serif", 15))
                .draw()
                .map_err(|e| output_error(path, e))?;
            for (k, s) in series.iter().enumerate() {
                let color = Palette99::pick(k).to_rgba();
                let points: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| {
                        x.is_finite()
                            && y.is_finite()
                            && (!axes.log_x || *x > 0.0)
                            && (!axes.log_y || *y > 0.0)
                    })
                    .collect();
                let annotation =
                    match s.mark {
                        Mark::Points => chart
                            .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled()))),
                        Mark::Line => chart
                            .draw_series(LineSeries::new(points.clone(), color.stroke_width(2))),
                        Mark::Dashed => chart.draw_series(DashedLineSeries::new(
                            points.clone(),
                            8,
                            5,
                            color.stroke_width(2),
                        )),
                    }
                    .map_err(|e| output_error(path, e))?;
                annotation.label(s.label.as_str()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 4), (x + 16, y + 4)], color.filled())
                });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(|e| output_error(path, e))?;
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
    root.present().map_err(|e| output_error(path, e))?;
    Ok(())
}
