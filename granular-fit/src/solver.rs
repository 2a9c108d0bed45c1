//! Levenberg-Marquardt in the manner of MINPACK's `lmder` (More 1978), as an argmin `Solver`.
//!
//! Each outer iteration: Marquardt scaling `D = diag(max |J_j| seen so far)`; the SVD of the
//! scaled Jacobian `J D^-1 = U S V^T` (stable where `J^T J` would square the condition number);
//! the trust-region subproblem `min |f + J p|` subject to `|D p| <= delta` solved for the
//! Levenberg parameter `lambda` by Hebden's Newton iteration on `1/|D p(lambda)| = 1/delta`, as
//! `lmpar` does; the step accepted when the actual reduction is at least 1e-4 of the predicted
//! one; `delta` shrunk or grown from that ratio with `lmder`'s constants. It stops on `ftol`,
//! `xtol`, `gtol` or the evaluation budget, and says which.

use argmin::core::{
    Error, IterState, Jacobian, KV, Operator, Problem, Solver, TerminationReason, TerminationStatus,
};
use nalgebra::{DMatrix, DVector};

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Actual and predicted relative reductions of the sum of squares both below `ftol`.
    Ftol,
    /// Relative change of the scaled parameters below `xtol`.
    Xtol,
    /// Both `ftol` and `xtol`.
    FtolAndXtol,
    /// The gradient is orthogonal to the Jacobian's columns within `gtol`.
    Gtol,
    /// The residuals are exactly zero.
    ZeroResidual,
    /// The evaluation budget ran out: the best point so far is returned.
    MaxEvaluations,
    /// `ftol` is below machine precision: no further reduction is possible.
    FtolTooSmall,
    /// `xtol` is below machine precision: no further improvement of the parameters is possible.
    XtolTooSmall,
    /// `gtol` is below machine precision.
    GtolTooSmall,
}

impl StopReason {
    /// Whether this is convergence (as opposed to a budget or precision limit).
    pub fn converged(self) -> bool {
        matches!(
            self,
            Self::Ftol | Self::Xtol | Self::FtolAndXtol | Self::Gtol | Self::ZeroResidual
        )
    }

    /// A sentence for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Ftol => "converged: relative reduction of the sum of squares below ftol",
            Self::Xtol => "converged: relative step below xtol",
            Self::FtolAndXtol => "converged: both ftol and xtol",
            Self::Gtol => "converged: gradient below gtol",
            Self::ZeroResidual => "converged: zero residual",
            Self::MaxEvaluations => "stopped: evaluation budget exhausted (best point returned)",
            Self::FtolTooSmall => {
                "stopped: ftol below machine precision, no further reduction possible"
            }
            Self::XtolTooSmall => "stopped: xtol below machine precision",
            Self::GtolTooSmall => "stopped: gtol below machine precision",
        }
    }
}

/// The argmin state this solver runs on (the same as argmin's Gauss-Newton).
pub type LmState = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

/// Levenberg-Marquardt with Marquardt scaling and a trust region.
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    ftol: f64,
    xtol: f64,
    gtol: f64,
    factor: f64,
    max_evaluations: u64,
    // State between iterations.
    diag: DVector<f64>,
    delta: f64,
    lambda: f64,
    evaluations: u64,
    iterations: u64,
    stop: Option<StopReason>,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self::new()
    }
}

impl LevenbergMarquardt {
    /// Tolerances `ftol = xtol = 30 eps`, `gtol = 0`, initial step bound factor 100 (as
    /// `lmder`), and a budget of 1000 (n + 1) residual evaluations set at `init` (`lmder1` uses
    /// 100 (n + 1); MGH17 and Bennett5 from NIST's far start need 954 and 763).
    pub fn new() -> Self {
        Self {
            ftol: 30.0 * f64::EPSILON,
            xtol: 30.0 * f64::EPSILON,
            gtol: 0.0,
            factor: 100.0,
            max_evaluations: 0,
            diag: DVector::zeros(0),
            delta: 0.0,
            lambda: 0.0,
            evaluations: 0,
            iterations: 0,
            stop: None,
        }
    }

    fn check(name: &'static str, value: f64) -> Result<f64, crate::FitError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(crate::FitError::InvalidOption {
                name,
                value,
                requirement: "finite and >= 0",
            })
        }
    }

    /// Relative reduction tolerance of the sum of squares.
    pub fn with_ftol(mut self, ftol: f64) -> Result<Self, crate::FitError> {
        self.ftol = Self::check("ftol", ftol)?;
        Ok(self)
    }

    /// Relative step tolerance.
    pub fn with_xtol(mut self, xtol: f64) -> Result<Self, crate::FitError> {
        self.xtol = Self::check("xtol", xtol)?;
        Ok(self)
    }

    /// Gradient (cosine) tolerance.
    pub fn with_gtol(mut self, gtol: f64) -> Result<Self, crate::FitError> {
        self.gtol = Self::check("gtol", gtol)?;
        Ok(self)
    }

    /// Budget of residual evaluations (0: 1000 (n + 1)).
    pub fn with_max_evaluations(mut self, evaluations: u64) -> Self {
        self.max_evaluations = evaluations;
        self
    }

    /// Why it stopped (`None` while running, or when argmin's own limits stopped it).
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }

    /// Residual evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Outer iterations so far.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }
}

fn missing(what: &str) -> Error {
    argmin::core::ArgminError::NotInitialized {
        text: format!("Levenberg-Marquardt: {what}"),
    }
    .into()
}

/// Scaled step `D p` and the Levenberg parameter for trust radius `delta`, from the SVD of the
/// scaled Jacobian (`U^T f` = `c`).
fn trust_region_step(
    sigma: &DVector<f64>,
    c: &DVector<f64>,
    v: &DMatrix<f64>,
    delta: f64,
    previous: f64,
) -> (DVector<f64>, f64) {
    let cutoff = sigma.max() * f64::EPSILON * sigma.len().max(1) as f64;
    let coefficients = |lambda: f64| -> DVector<f64> {
        DVector::from_iterator(
            sigma.len(),
            sigma.iter().zip(c.iter()).map(|(&s, &ci)| {
                if lambda == 0.0 {
                    if s > cutoff { ci / s } else { 0.0 }
                } else {
                    s * ci / (s * s + lambda)
                }
            }),
        )
    };
    let norm_at = |lambda: f64| coefficients(lambda).norm();
    let gauss_newton = norm_at(0.0);
    let mut lambda = 0.0;
    if gauss_newton > 1.1 * delta {
        // Bracket [low, high] (More 1978): high = |S c| / delta.
        let gradient_norm = sigma.component_mul(c).norm();
        let mut high = gradient_norm / delta;
        let full_rank = sigma.iter().all(|&s| s > cutoff);
        let mut low = if full_rank {
            // Newton step from lambda = 0 on 1/phi: a lower bound.
            let phi = gauss_newton;
            let derivative: f64 = sigma
                .iter()
                .zip(c.iter())
                .map(|(&s, &ci)| ci * ci / (s * s * s * s))
                .sum::<f64>()
                / phi;
            ((phi - delta) / delta * phi / derivative).max(0.0)
        } else {
            0.0
        };
        lambda = previous.clamp(low, high);
        if lambda == 0.0 {
            lambda = gradient_norm / delta;
        }
        for _ in 0..30 {
            if lambda <= 0.0 || lambda < low || lambda > high {
                lambda = (0.001 * high).max((low * high).sqrt());
            }
            let q = coefficients(lambda);
            let phi = q.norm();
            if (phi - delta).abs() <= 0.1 * delta {
                break;
            }
            if phi > delta {
                low = low.max(lambda);
            } else {
                high = high.min(lambda);
            }
            // d phi / d lambda = -(1/phi) sum s^2 c^2 / (s^2 + lambda)^3.
            let derivative: f64 = -sigma
                .iter()
                .zip(c.iter())
                .map(|(&s, &ci)| s * s * ci * ci / (s * s + lambda).powi(3))
                .sum::<f64>()
                / phi;
            lambda += phi / (-derivative) * (phi - delta) / delta;
        }
    }
    let step = -(v * coefficients(lambda));
    (step, lambda)
}

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt (MINPACK lmder trust region, SVD subproblem)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let x = state.take_param().ok_or_else(|| {
            missing("an initial parameter vector is required (configure(|s| s.param(p0)))")
        })?;
        let f = problem.apply(&x)?;
        let jacobian = problem.jacobian(&x)?;
        self.evaluations = 1;
        self.iterations = 0;
        self.stop = None;
        if self.max_evaluations == 0 {
            self.max_evaluations = 1000 * (x.len() as u64 + 1);
        }
        self.diag = DVector::from_iterator(
            x.len(),
            jacobian.column_iter().map(|c| {
                let n = c.norm();
                if n > 0.0 { n } else { 1.0 }
            }),
        );
        let scaled = self.diag.component_mul(&x).norm();
        self.delta = if scaled > 0.0 {
            self.factor * scaled
        } else {
            self.factor
        };
        self.lambda = 0.0;
        let cost = f.norm();
        if !cost.is_finite() {
            return Err(missing(
                "the residuals are not finite at the starting point",
            ));
        }
        if cost == 0.0 {
            self.stop = Some(StopReason::ZeroResidual);
        }
        Ok((
            state.param(x).residuals(f).jacobian(jacobian).cost(cost),
            None,
        ))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let x = state.take_param().ok_or_else(|| missing("param not set"))?;
        let f = state
            .take_residuals()
            .ok_or_else(|| missing("residuals not set"))?;
        let jacobian = state
            .take_jacobian()
            .ok_or_else(|| missing("jacobian not set"))?;
        let fnorm = f.norm();
        let first = self.iterations == 0;
        self.iterations += 1;
        // Gradient test (scaled cosine between f and the columns of J).
        let column_norms: Vec<f64> = jacobian.column_iter().map(|c| c.norm()).collect();
        let gradient = jacobian.tr_mul(&f);
        let gnorm = gradient
            .iter()
            .zip(&column_norms)
            .filter(|(_, n)| **n > 0.0)
            .map(|(g, n)| (g / (n * fnorm)).abs())
            .fold(0.0, f64::max);
        if fnorm == 0.0 {
            self.stop = Some(StopReason::ZeroResidual);
        } else if gnorm <= self.gtol {
            self.stop = Some(StopReason::Gtol);
        }
        if self.stop.is_some() {
            return Ok((
                state.param(x).residuals(f).jacobian(jacobian).cost(fnorm),
                None,
            ));
        }
        for (d, n) in self.diag.iter_mut().zip(&column_norms) {
            *d = d.max(*n);
        }
        let mut scaled = jacobian.clone();
        for (j, mut column) in scaled.column_iter_mut().enumerate() {
            column /= self.diag[j];
        }
        if scaled.iter().any(|v| !v.is_finite()) {
            return Err(missing("the scaled Jacobian is not finite"));
        }
        let svd = scaled
            .try_svd(
                true,
                true,
                crate::report::SVD_EPSILON,
                crate::report::SVD_SWEEPS,
            )
            .ok_or_else(|| missing("the SVD of the scaled Jacobian did not converge"))?;
        let (u, v_t) = match (&svd.u, &svd.v_t) {
            (Some(u), Some(v_t)) => (u, v_t),
            _ => return Err(missing("SVD failed")),
        };
        let c = u.tr_mul(&f);
        let v = v_t.transpose();
        let xnorm = self.diag.component_mul(&x).norm();
        loop {
            let (scaled_step, lambda) =
                trust_region_step(&svd.singular_values, &c, &v, self.delta, self.lambda);
            self.lambda = lambda;
            let step = scaled_step.component_div(&self.diag);
            let pnorm = scaled_step.norm();
            if first {
                self.delta = self.delta.min(pnorm);
            }
            let candidate = &x + &step;
            let f_new = problem.apply(&candidate)?;
            self.evaluations += 1;
            let fnorm1 = f_new.norm();
            let actual = if fnorm1.is_finite() && 0.1 * fnorm1 < fnorm {
                1.0 - (fnorm1 / fnorm).powi(2)
            } else {
                -1.0
            };
            let temp1 = (&jacobian * &step).norm() / fnorm;
            let temp2 = lambda.sqrt() * pnorm / fnorm;
            let predicted = temp1 * temp1 + 2.0 * temp2 * temp2;
            let directional = -(temp1 * temp1 + temp2 * temp2);
            let ratio = if predicted != 0.0 {
                actual / predicted
            } else {
                0.0
            };
            if ratio <= 0.25 {
                let mut shrink = if actual >= 0.0 {
                    0.5
                } else {
                    0.5 * directional / (directional + 0.5 * actual)
                };
                if fnorm1.is_nan() || 0.1 * fnorm1 >= fnorm || shrink < 0.1 {
                    shrink = 0.1;
                }
                self.delta = shrink * self.delta.min(pnorm / 0.1);
                self.lambda /= shrink;
            } else if lambda == 0.0 || ratio >= 0.75 {
                self.delta = pnorm / 0.5;
                self.lambda *= 0.5;
            }
            let accepted = ratio >= 1e-4;
            let ftol = actual.abs() <= self.ftol && predicted <= self.ftol && 0.5 * ratio <= 1.0;
            let xnorm_new = if accepted {
                self.diag.component_mul(&candidate).norm()
            } else {
                xnorm
            };
            let xtol = self.delta <= self.xtol * xnorm_new;
            self.stop = match (ftol, xtol) {
                (true, true) => Some(StopReason::FtolAndXtol),
                (true, false) => Some(StopReason::Ftol),
                (false, true) => Some(StopReason::Xtol),
                _ if self.evaluations >= self.max_evaluations => Some(StopReason::MaxEvaluations),
                _ if actual.abs() <= f64::EPSILON
                    && predicted <= f64::EPSILON
                    && 0.5 * ratio <= 1.0 =>
                {
                    Some(StopReason::FtolTooSmall)
                }
                _ if self.delta <= f64::EPSILON * xnorm_new => Some(StopReason::XtolTooSmall),
                _ if gnorm <= f64::EPSILON => Some(StopReason::GtolTooSmall),
                _ => None,
            };
            if accepted {
                let jacobian_new = problem.jacobian(&candidate)?;
                return Ok((
                    state
                        .param(candidate)
                        .residuals(f_new)
                        .jacobian(jacobian_new)
                        .cost(fnorm1),
                    None,
                ));
            }
            if self.stop.is_some() {
                return Ok((
                    state.param(x).residuals(f).jacobian(jacobian).cost(fnorm),
                    None,
                ));
            }
        }
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        match self.stop {
            Some(reason) if reason.converged() => {
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
            }
            Some(reason) => TerminationStatus::Terminated(TerminationReason::SolverExit(
                reason.describe().to_string(),
            )),
            None => TerminationStatus::NotTerminated,
        }
    }
}
