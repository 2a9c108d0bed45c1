//! # granular-fit
//!
//! Levenberg-Marquardt as an argmin [`Solver`](argmin::core::Solver) ([`LevenbergMarquardt`]),
//! in the manner of MINPACK's `lmder`, certified on the NIST StRD nonlinear regression problems;
//! the models the paper fits (Eq. 10, Eq. 11), the empirical mu(I) laws and power laws, with
//! standard errors, correlations and confidence intervals ([`fit`], [`FitReport`]).
//!
//! A problem written for argmin's `GaussNewton` runs unchanged:
//! ```
//! use granular_fit::argmin::core::{Executor, State};
//! use granular_fit::nalgebra::DVector;
//! use granular_fit::{CurveFit, LevenbergMarquardt, models::Eq11};
//! let t: Vec<f64> = (1..=20).map(|i| i as f64).collect();
//! let y: Vec<f64> = t.iter().map(|t| 0.2 + (0.5 - 0.2) / (3.0 / t + 1.0)).collect();
//! let problem = CurveFit::new(Eq11, t, 1, y)?;
//! let start = problem.to_solver(&DVector::from_vec(vec![0.1, 0.6, 1.0]));
//! let result = Executor::new(problem.clone(), LevenbergMarquardt::new())
//!     .configure(|s| s.param(start).max_iters(100))
//!     .run()?;
//! let best = problem.to_model(result.state.get_best_param().unwrap());
//! assert!((best[2] - 3.0).abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(not(test), warn(clippy::unwrap_used, clippy::expect_used))]

pub mod dual;
mod error;
pub mod models;
pub mod nist;
mod problem;
mod report;
mod solver;
pub mod stats;

/// The argmin this crate was built with.
pub use argmin;
/// The nalgebra this crate was built with.
pub use nalgebra;

pub use error::FitError;
pub use problem::{CurveFit, Model, ResidualsOnly, forward_difference};
pub use report::{FitOptions, FitReport, Loss, Parameter, covariance, fit, fit_auto, solve};
pub use solver::{LevenbergMarquardt, LmState, StopReason};
