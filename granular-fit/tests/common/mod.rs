//! Shared by the NIST test and the table example: locating the data, and the reference
//! solvers (the MINPACK port `levenberg-marquardt` 0.15, argmin's Gauss-Newton).
#![allow(dead_code)]

use granular_fit::argmin::core::{Executor, State};
use granular_fit::argmin::solver::gaussnewton::GaussNewton;
use granular_fit::nalgebra::{DMatrix, DVector, Dyn, Owned};
use granular_fit::nist::{Certification, NistModel, NistProblem, PROBLEMS};
use granular_fit::{CurveFit, StopReason};
use std::path::PathBuf;

/// The NIST StRD files committed under `tests/data/`, or `$GRANULAR_NIST_DIR` when set.
/// Missing data is a failure: a clone has the files, so a skip would hide a broken checkout.
pub fn nist_dir() -> PathBuf {
    let dir = std::env::var_os("GRANULAR_NIST_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data"));
    assert!(
        dir.join("Misra1a.dat").is_file(),
        "NIST StRD data not found at {}",
        dir.display()
    );
    dir
}

pub fn problems(dir: &std::path::Path) -> Vec<NistProblem> {
    PROBLEMS
        .iter()
        .map(|name| {
            let text = std::fs::read_to_string(dir.join(format!("{name}.dat"))).unwrap();
            NistProblem::parse(name, &text).unwrap()
        })
        .collect()
}

struct Reference {
    fit: CurveFit<NistModel>,
    p: DVector<f64>,
}

impl levenberg_marquardt::LeastSquaresProblem<f64, Dyn, Dyn> for Reference {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;
    fn set_params(&mut self, p: &DVector<f64>) {
        self.p = p.clone();
    }
    fn params(&self) -> DVector<f64> {
        self.p.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.fit.residuals(&self.p))
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        Some(self.fit.jacobian_matrix(&self.p))
    }
}

/// The MINPACK port on the same problem and start.
pub fn minpack(problem: &NistProblem, which: usize) -> Certification {
    let fit = CurveFit::new(
        problem.model,
        problem.x.clone(),
        problem.stride,
        problem.y.clone(),
    )
    .unwrap();
    let reference = Reference {
        fit: fit.clone(),
        p: DVector::from_vec(problem.starts[which].clone()),
    };
    let (solved, report) = levenberg_marquardt::LevenbergMarquardt::new().minimize(reference);
    let stop = if report.termination.was_successful() {
        StopReason::Ftol
    } else {
        StopReason::MaxEvaluations
    };
    problem.compare(&fit, &solved.p, stop, report.number_of_evaluations as u64)
}

/// argmin's Gauss-Newton on the same problem (unchanged: the same `CurveFit`).
pub fn gauss_newton(problem: &NistProblem, which: usize) -> Certification {
    let fit = CurveFit::new(
        problem.model,
        problem.x.clone(),
        problem.stride,
        problem.y.clone(),
    )
    .unwrap();
    let start = DVector::from_vec(problem.starts[which].clone());
    let run = Executor::new(fit.clone(), GaussNewton::<f64>::new())
        .configure(|s| s.param(start.clone()).max_iters(200))
        .run();
    match run {
        Ok(result) => {
            let p = result.state.get_best_param().cloned().unwrap_or(start);
            let evaluations = result.state.get_iter();
            problem.compare(&fit, &p, StopReason::Ftol, evaluations)
        }
        Err(_) => Certification {
            parameter_digits: 0.0,
            error_digits: 0.0,
            rss_digits: 0.0,
            evaluations: 0,
            stop: StopReason::MaxEvaluations,
        },
    }
}
