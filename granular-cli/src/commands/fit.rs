//! `granular fit MODEL FILE.csv`: fit one of the paper's models to two columns of a CSV file,
//! print the parameters with their errors (or JSON), and draw data and fit.

use crate::error::Error;
use crate::error::invalid;
use crate::report::plot::{Axes, Mark, Series, plot};
use granular_fit::models::{Eq10, Eq11, MuJop, MuLinear, Power, Power2};
use granular_fit::{FitReport, Loss, Model, fit_auto};
use granular_sim::SimError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The models `granular fit` knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitModel {
    /// Eq. 10: beta(t) = beta* (t/t*) exp(1 - t/t*).
    Eq10,
    /// Eq. 11: f(t) = a* + (b* - a*) / (t*/t + 1).
    Eq11,
    /// mu(I) = a + b I.
    MuLinear,
    /// mu(I) = mu_1 + (mu_2 - mu_1) / (I_0/I + 1).
    MuJop,
    /// y = c x^p, in log space and directly.
    Power,
    /// Two power-law regimes with a break x_b.
    Power2,
}

/// Robust loss names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LossChoice {
    /// Least squares.
    Squares,
    /// Huber.
    Huber,
    /// Cauchy.
    Cauchy,
}

/// A `granular fit` request.
#[derive(Debug, Clone, PartialEq)]
pub struct FitRequest {
    /// Model.
    pub model: FitModel,
    /// CSV file with a header row.
    pub file: PathBuf,
    /// x column (name or 0-based index; default the first).
    pub x: Option<String>,
    /// y column (default the second).
    pub y: Option<String>,
    /// Loss.
    pub loss: LossChoice,
    /// Width of the break of `power2` in ln x (0: sharp).
    pub smoothness: f64,
    /// Print JSON.
    pub json: bool,
    /// Draw data and fit into this PNG.
    pub plot: Option<PathBuf>,
}

fn input_error(path: &Path, message: impl Into<String>) -> SimError {
    SimError::input(path, message.into())
}

/// Two named columns: `(x name, x, y name, y)`.
type Columns = (String, Vec<f64>, String, Vec<f64>);

/// The two columns, with errors that name the line and column.
pub fn read_columns(path: &Path, x: Option<&str>, y: Option<&str>) -> Result<Columns, SimError> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| input_error(path, e.to_string()))?;
    let headers: Vec<String> = reader
        .headers()
        .map_err(|e| input_error(path, e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let column = |wanted: Option<&str>, default: usize| -> Result<usize, SimError> {
        match wanted {
            None => {
                if default < headers.len() {
                    Ok(default)
                } else {
                    Err(input_error(
                        path,
                        format!(
                            "needs at least {} columns, has {}",
                            default + 1,
                            headers.len()
                        ),
                    ))
                }
            }
            Some(name) => headers
                .iter()
                .position(|h| h == name)
                .or_else(|| name.parse::<usize>().ok().filter(|i| *i < headers.len()))
                .ok_or_else(|| {
                    input_error(
                        path,
                        format!("no column '{name}' (columns: {})", headers.join(", ")),
                    )
                }),
        }
    };
    let (ix, iy) = (column(x, 0)?, column(y, 1)?);
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| input_error(path, e.to_string()))?;
        let line = record.position().map_or(row + 2, |p| p.line() as usize);
        for (index, out) in [(ix, &mut xs), (iy, &mut ys)] {
            let field = record.get(index).unwrap_or("");
            let value = field.parse::<f64>().map_err(|_| {
                input_error(
                    path,
                    format!(
                        "line {line}, column '{}': '{field}' is not a number",
                        headers.get(index).map_or("?", String::as_str)
                    ),
                )
            })?;
            out.push(value);
        }
    }
    let name = |i: usize| headers.get(i).cloned().unwrap_or_default();
    Ok((name(ix), xs, name(iy), ys))
}

fn curve<M: Model>(model: &M, values: &[f64], x: &[f64], log: bool) -> Vec<(f64, f64)> {
    let positive = x.iter().copied().filter(|v| !log || *v > 0.0);
    let (low, high) = positive.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    (0..=200)
        .map(|k| {
            let s = k as f64 / 200.0;
            let xv = if log {
                low * (high / low).powf(s)
            } else {
                low + (high - low) * s
            };
            (xv, model.evaluate(&[xv], values))
        })
        .collect()
}

fn table(out: &mut String, label: &str, report: &FitReport) {
    let level = 100.0 * report.confidence;
    let _ = writeln!(out, "{label}");
    let _ = writeln!(
        out,
        "  {:<10} {:>14} {:>12}   {level:.0}% interval",
        "parameter", "value", "std error"
    );
    for p in &report.parameters {
        let _ = writeln!(
            out,
            "  {:<10} {:>14.6e} {:>12.4e}   [{:.6e}, {:.6e}]",
            p.name, p.value, p.standard_error, p.lower, p.upper
        );
    }
    let _ = writeln!(
        out,
        "  RSS {:.6e}, reduced chi-square {:.6e}, R^2 {:.6}, dof {}, iterations {}, evaluations {}\n  {}",
        report.residual_sum_of_squares,
        report.reduced_chi_square,
        report.r_squared,
        report.degrees_of_freedom,
        report.iterations,
        report.evaluations,
        report.stop.describe()
    );
    let _ = writeln!(out, "  correlation:");
    for row in &report.correlation {
        let _ = writeln!(
            out,
            "    {}",
            row.iter()
                .map(|c| format!("{c:>8.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

/// A fit with its label and the fitted curve for the plot.
type LabelledFit = (&'static str, FitReport, Vec<(f64, f64)>);

/// Run the request; returns what to print.
pub fn run(request: &FitRequest) -> Result<String, Error> {
    if !(request.smoothness.is_finite() && request.smoothness >= 0.0) {
        return Err(invalid(format!(
            "--smoothness = {} must be finite and >= 0",
            request.smoothness
        )));
    }
    if let Some(path) = &request.plot {
        // Before the fit: a plot that cannot be written fails the command at once.
        std::fs::File::create(path).map_err(|e| SimError::output(path, e))?;
    }
    let (x_name, x, y_name, y) =
        read_columns(&request.file, request.x.as_deref(), request.y.as_deref())?;
    let loss = match request.loss {
        LossChoice::Squares => Loss::Squares,
        LossChoice::Huber => Loss::Huber,
        LossChoice::Cauchy => Loss::Cauchy,
    };
    let mut fits: Vec<LabelledFit> = Vec::new();
    let log = matches!(request.model, FitModel::Power | FitModel::Power2);
    macro_rules! one {
        ($label:expr, $model:expr) => {{
            let report = fit_auto($model, &x, &y, loss)?;
            let line = curve(&$model, &report.values(), &x, log);
            fits.push(($label, report, line));
        }};
    }
    match request.model {
        FitModel::Eq10 => one!("eq10", Eq10),
        FitModel::Eq11 => one!("eq11", Eq11),
        FitModel::MuLinear => one!("mu-linear", MuLinear),
        FitModel::MuJop => one!("mu-jop", MuJop),
        FitModel::Power => {
            one!("power (log space)", Power { log_space: true });
            one!("power (direct)", Power { log_space: false });
        }
        FitModel::Power2 => one!(
            "power2",
            Power2 {
                smoothness: request.smoothness
            }
        ),
    }
    if let Some(path) = &request.plot {
        let mut series = vec![Series {
            label: "data".into(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            mark: Mark::Points,
            ..Series::default()
        }];
        for (label, _, line) in &fits {
            series.push(Series {
                label: (*label).to_string(),
                points: line.clone(),
                mark: Mark::Line,
                ..Series::default()
            });
        }
        let title = format!(
            "{} fit of {y_name} against {x_name}",
            fits.first().map_or("", |f| f.0)
        );
        plot(
            path,
            &Axes {
                title,
                x_label: x_name.clone(),
                y_label: y_name.clone(),
                log_x: log,
                log_y: log,
            },
            &series,
        )?;
    }
    let mut out = String::new();
    if request.json {
        let value = serde_json::json!({
            "model": request.model,
            "file": request.file.display().to_string(),
            "x": x_name,
            "y": y_name,
            "points": x.len(),
            "fits": fits.iter().map(|(label, report, _)| serde_json::json!({ "label": label, "report": report })).collect::<Vec<_>>(),
        });
        let _ = writeln!(out, "{value}");
    } else {
        let _ = writeln!(
            out,
            "# {} against {} ({}, {} points)",
            y_name,
            x_name,
            request.file.display(),
            x.len()
        );
        for (label, report, _) in &fits {
            table(&mut out, label, report);
        }
    }
    Ok(out)
}

#[derive(clap::Args)]
pub(crate) struct FitArgs {
    /// The model.
    #[arg(value_enum)]
    pub(crate) model: FitModel,
    /// CSV file with a header row.
    pub(crate) file: std::path::PathBuf,
    /// x column, by name or 0-based index (default: the first).
    #[arg(long)]
    pub(crate) x: Option<String>,
    /// y column, by name or 0-based index (default: the second).
    #[arg(long)]
    pub(crate) y: Option<String>,
    /// Loss: least squares, or a robust Huber or Cauchy loss.
    #[arg(long, value_enum, default_value = "squares")]
    pub(crate) loss: LossChoice,
    /// Width of the break of power2 in ln x (0: sharp corner).
    #[arg(long, default_value_t = 0.0)]
    pub(crate) smoothness: f64,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
    /// Draw data and fit into this PNG.
    #[arg(long)]
    pub(crate) plot: Option<std::path::PathBuf>,
}

/// Run `granular fit` with its arguments; prints the report.
pub(crate) fn run_fit(args: &FitArgs) -> Result<(), Error> {
    let text = run(&FitRequest {
        model: args.model,
        file: args.file.clone(),
        x: args.x.clone(),
        y: args.y.clone(),
        loss: args.loss,
        smoothness: args.smoothness,
        json: args.json,
        plot: args.plot.clone(),
    })?;
    print!("{text}");
    Ok(())
}
