//! Running a fit and reporting it with the uncertainties a physicist quotes.

use crate::FitError;
use crate::problem::{CurveFit, Model};
use crate::solver::{LevenbergMarquardt, StopReason};
use crate::stats::student_t_quantile;
use argmin::core::{Executor, State};
use nalgebra::{DMatrix, DVector};

/// A robust loss, applied by iteratively reweighted least squares with the residual scale
/// from the median absolute deviation (`1.4826 MAD`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Loss {
    /// Ordinary least squares.
    #[default]
    Squares,
    /// Huber, `k = 1.345` scale units (95% efficiency under Gaussian noise).
    Huber,
    /// Cauchy, `c = 2.385` scale units (95% efficiency under Gaussian noise).
    Cauchy,
}

impl Loss {
    /// IRLS weight `sqrt(psi(u) / u)` of a standardized residual `u`.
    fn weight(self, u: f64) -> f64 {
        match self {
            Self::Squares => 1.0,
            Self::Huber => {
                const K: f64 = 1.345;
                if u.abs() <= K {
                    1.0
                } else {
                    (K / u.abs()).sqrt()
                }
            }
            Self::Cauchy => {
                const C: f64 = 2.385;
                1.0 / (1.0 + (u / C).powi(2)).sqrt()
            }
        }
    }
}

/// Options of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Loss.
    pub loss: Loss,
    /// Residual-evaluation budget (0: the solver's default, 1000 (n + 1)).
    pub max_evaluations: u64,
    /// Confidence level of the intervals.
    pub confidence: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            loss: Loss::Squares,
            max_evaluations: 0,
            confidence: 0.95,
        }
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Parameter {
    /// Name.
    pub name: &'static str,
    /// Estimate.
    pub value: f64,
    /// Standard error, `sqrt` of the diagonal of `s^2 (J^T J)^-1`.
    pub standard_error: f64,
    /// Lower end of the confidence interval, `value - t(dof) se`.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
}

/// A fit and its statistics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FitReport {
    /// The parameters with their errors and intervals.
    pub parameters: Vec<Parameter>,
    /// Correlation matrix, row by row.
    pub correlation: Vec<Vec<f64>>,
    /// Residual sum of squares (unweighted; on `ln y` for log models).
    pub residual_sum_of_squares: f64,
    /// `RSS / (m - n)`.
    pub reduced_chi_square: f64,
    /// `1 - RSS / TSS`.
    pub r_squared: f64,
    /// Degrees of freedom `m - n`.
    pub degrees_of_freedom: usize,
    /// Outer iterations.
    pub iterations: u64,
    /// Residual evaluations.
    pub evaluations: u64,
    /// Why the solver stopped.
    pub stop: StopReason,
    /// Confidence level of the intervals.
    pub confidence: f64,
}

impl FitReport {
    /// The estimates.
    pub fn values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }
}

/// Run the solver from `start` (model parameters) and return the best point, its stop reason,
/// iterations and evaluations.
pub fn solve<M: Model + Clone>(
    fit: &CurveFit<M>,
    start: &DVector<f64>,
    max_evaluations: u64,
) -> Result<(DVector<f64>, StopReason, u64, u64), FitError> {
    let q0 = fit.to_solver(start);
    if let Some((index, value)) = fit
        .residuals(&q0)
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(FitError::NonFiniteStart {
            index,
            value: *value,
        });
    }
    let solver = LevenbergMarquardt::new().with_max_evaluations(max_evaluations);
    let result = Executor::new(fit.clone(), solver)
        .configure(|s| s.param(q0))
        .run()?;
    let q = result
        .state
        .get_best_param()
        .cloned()
        .ok_or_else(|| FitError::Argmin("no parameter in the final state".into()))?;
    let stop = result
        .solver
        .stop_reason()
        .unwrap_or(StopReason::MaxEvaluations);
    Ok((
        fit.to_model(&q),
        stop,
        result.solver.iterations(),
        result.solver.evaluations(),
    ))
}

/// [`fit`] of one x column against y from the model's own starting values
/// ([`StartingValues`](crate::models::StartingValues)) with the given loss and the default
/// options otherwise.
pub fn fit_auto<M: Model + crate::models::StartingValues + Clone>(
    model: M,
    x: &[f64],
    y: &[f64],
    loss: Loss,
) -> Result<FitReport, FitError> {
    let start = model.start(x, y)?;
    fit(
        model,
        x.to_vec(),
        1,
        y.to_vec(),
        &start,
        FitOptions {
            loss,
            ..FitOptions::default()
        },
    )
}

/// Fit `model` to rows `x` (`stride` predictors each) and `y` from `start`.
pub fn fit<M: Model + Clone>(
    model: M,
    x: Vec<f64>,
    stride: usize,
    y: Vec<f64>,
    start: &[f64],
    options: FitOptions,
) -> Result<FitReport, FitError> {
    let n = model.names().len();
    if start.len() != n {
        return Err(FitError::WrongParameterCount {
            given: start.len(),
            expected: n,
        });
    }
    if !(options.confidence > 0.0 && options.confidence < 1.0) {
        return Err(FitError::InvalidOption {
            name: "confidence",
            value: options.confidence,
            requirement: "in (0, 1)",
        });
    }
    let mut problem = CurveFit::new(model, x, stride, y)?;
    let first = problem.y()[0];
    if problem.y().iter().all(|v| *v == first) {
        return Err(FitError::ConstantData {
            count: problem.len(),
            value: first,
        });
    }
    let mut p = DVector::from_column_slice(start);
    let (mut iterations, mut evaluations);
    let mut stop;
    (p, stop, iterations, evaluations) = solve(&problem, &p, options.max_evaluations)?;
    if options.loss != Loss::Squares {
        for _ in 0..50 {
            let residuals = problem.untransformed().residuals(&p);
            let scale = 1.4826 * median_absolute(&residuals);
            if scale.is_nan() || scale <= 0.0 {
                break;
            }
            let weights = DVector::from_iterator(
                problem.len(),
                residuals.iter().map(|r| options.loss.weight(r / scale)),
            );
            problem.set_weights(weights);
            let previous = p.clone();
            let (next, s, i, e) = solve(&problem, &previous, options.max_evaluations)?;
            (p, stop) = (next, s);
            iterations += i;
            evaluations += e;
            if (&p - &previous).norm() <= 1e-10 * p.norm().max(1e-300) {
                break;
            }
        }
    }
    statistics(
        &problem,
        &p,
        stop,
        iterations,
        evaluations,
        options.confidence,
    )
}

fn median_absolute(values: &DVector<f64>) -> f64 {
    let mut sorted: Vec<f64> = values.iter().map(|v| v.abs()).collect();
    sorted.sort_by(f64::total_cmp);
    let m = sorted.len();
    if m == 0 {
        return 0.0;
    }
    if m % 2 == 1 {
        sorted[m / 2]
    } else {
        0.5 * (sorted[m / 2 - 1] + sorted[m / 2])
    }
}

/// The most QR sweeps an SVD may take (a well-posed Jacobian needs a few dozen).
pub const SVD_SWEEPS: usize = 10_000;

/// The SVD's convergence tolerance: nalgebra's own default (`5 epsilon`), so that results do not
/// change from its `svd`.
pub const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

/// Covariance `s^2 (J^T J)^-1` from the SVD of `J` (in the model's own parameters), or the
/// names of the unidentifiable parameters when `J` is singular.
pub fn covariance<M: Model + Clone>(
    fit: &CurveFit<M>,
    p: &DVector<f64>,
    s2: f64,
) -> Result<DMatrix<f64>, FitError> {
    let plain = fit.untransformed();
    let jacobian = plain.jacobian_matrix(p);
    let n = p.len();
    if jacobian.iter().any(|v| !v.is_finite()) {
        return Err(FitError::NotFinite {
            what: "Jacobian at the solution",
        });
    }
    // A bounded number of sweeps: nalgebra's unbounded default never returns on some inputs.
    let svd = jacobian
        .try_svd(false, true, SVD_EPSILON, SVD_SWEEPS)
        .ok_or(FitError::NotFinite {
            what: "SVD of the Jacobian (it did not converge)",
        })?;
    let v_t = svd
        .v_t
        .ok_or_else(|| FitError::Argmin("SVD failed".into()))?;
    let sigma = &svd.singular_values;
    let largest = sigma.max();
    let threshold = largest * 1e-13 * (n as f64);
    if sigma.iter().any(|&s| s.is_nan() || s <= threshold) {
        let names = fit.model.names();
        let mut involved = Vec::new();
        for (k, &s) in sigma.iter().enumerate() {
            if s.is_nan() || s <= threshold {
                let row = v_t.row(k);
                let top = row.iter().map(|v| v.abs()).fold(0.0, f64::max);
                for (j, v) in row.iter().enumerate() {
                    if v.abs() >= 0.1 * top {
                        if let Some(name) = names.get(j) {
                            if !involved.contains(name) {
                                involved.push(*name);
                            }
                        }
                    }
                }
            }
        }
        return Err(FitError::SingularJacobian {
            parameters: involved.join(", "),
            condition: largest / sigma.min().max(f64::MIN_POSITIVE),
        });
    }
    let inverse_squares = DMatrix::from_diagonal(&sigma.map(|s| 1.0 / (s * s)));
    Ok(v_t.transpose() * inverse_squares * v_t * s2)
}

fn statistics<M: Model + Clone>(
    fit: &CurveFit<M>,
    p: &DVector<f64>,
    stop: StopReason,
    iterations: u64,
    evaluations: u64,
    confidence: f64,
) -> Result<FitReport, FitError> {
    let plain = fit.untransformed();
    let residuals = plain.residuals(p);
    let rss = residuals.norm_squared();
    let (m, n) = (fit.len(), p.len());
    let dof = m.saturating_sub(n);
    let s2 = if dof > 0 { rss / dof as f64 } else { f64::NAN };
    let covariance = covariance(fit, p, s2)?;
    let t = if dof > 0 {
        student_t_quantile(0.5 + 0.5 * confidence, dof as f64)
    } else {
        f64::NAN
    };
    let names = fit.model.names();
    let parameters = (0..n)
        .map(|j| {
            let se = covariance[(j, j)].sqrt();
            Parameter {
                name: names.get(j).copied().unwrap_or("?"),
                value: p[j],
                standard_error: se,
                lower: p[j] - t * se,
                upper: p[j] + t * se,
            }
        })
        .collect();
    let correlation = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| covariance[(i, j)] / (covariance[(i, i)] * covariance[(j, j)]).sqrt())
                .collect()
        })
        .collect();
    let observed: Vec<f64> = fit
        .y()
        .iter()
        .map(|&y| if fit.model.log_response() { y.ln() } else { y })
        .collect();
    let mean = observed.iter().sum::<f64>() / m as f64;
    let total: f64 = observed.iter().map(|y| (y - mean).powi(2)).sum();
    Ok(FitReport {
        parameters,
        correlation,
        residual_sum_of_squares: rss,
        reduced_chi_square: s2,
        r_squared: 1.0 - rss / total,
        degrees_of_freedom: dof,
        iterations,
        evaluations,
        stop,
        confidence,
    })
}
