//! The paper's seven findings (docs/physics.md §7), each judged once, by one `check` in its
//! own module: the finding's numbers with their errors and intervals, and its [`Claim`]s.
//! `granular reproduce` prints them; `tests/paper/findings.rs` asserts the claims marked
//! [`Claim::asserted`].

pub mod f1;
pub mod f2;
pub mod f3;
pub mod f4;
pub mod f5;
pub mod f6;
pub mod f7;

use crate::Error;
use granular_fit::models::{Power, StartingValues};
use granular_fit::{FitReport, Loss, Model, Parameter, fit_auto};
use granular_sim::measure::summary::{Estimate, ShearSummary};
use serde::Serialize;

/// One claim of a finding, judged on the data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// What is claimed, with its bound.
    pub statement: String,
    /// Whether the data bear it out.
    pub holds: bool,
    /// Whether the verification suite asserts it: the claims the suite's size resolves (the
    /// rest are the paper's, reported with their numbers).
    pub asserted: bool,
}

impl Claim {
    /// A claim of the paper's that the suite reports but does not assert.
    pub fn reported(statement: impl Into<String>, holds: bool) -> Self {
        Self {
            statement: statement.into(),
            holds,
            asserted: false,
        }
    }

    /// A claim the suite asserts.
    pub fn asserted(statement: impl Into<String>, holds: bool) -> Self {
        Self {
            statement: statement.into(),
            holds,
            asserted: true,
        }
    }
}

/// The asserted claims of `claims` that do not hold.
pub fn failed_assertions(claims: &[Claim]) -> Vec<&Claim> {
    claims.iter().filter(|c| c.asserted && !c.holds).collect()
}

/// The least-squares fit of `model` from its own starting values.
pub(crate) fn fit_model<M: Model + StartingValues + Clone>(
    model: M,
    x: &[f64],
    y: &[f64],
) -> Result<FitReport, Error> {
    Ok(fit_auto(model, x, y, Loss::Squares)?)
}

/// The parameter of `report` named `name`.
pub(crate) fn parameter<'a>(report: &'a FitReport, name: &str) -> Option<&'a Parameter> {
    report.parameters.iter().find(|p| p.name == name)
}

/// The mean of independent estimates, with its standard error `sqrt(sum error^2) / n`.
pub fn mean_of(values: impl Iterator<Item = Estimate>) -> Estimate {
    let (mut n, mut sum, mut variance) = (0.0, 0.0, 0.0);
    for v in values {
        n += 1.0;
        sum += v.mean;
        variance += v.error * v.error;
    }
    Estimate {
        mean: sum / n,
        error: variance.sqrt() / n,
    }
}

/// `value` at each point of a sweep.
pub(crate) fn column(points: &[ShearSummary], value: impl Fn(&ShearSummary) -> f64) -> Vec<f64> {
    points.iter().map(value).collect()
}

/// The measured I of each point.
pub(crate) fn inertial(points: &[ShearSummary]) -> Vec<f64> {
    column(points, |s| s.inertial_number.mean)
}

/// A power law fitted over part of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exponent {
    /// Range of I fitted.
    pub range: (f64, f64),
    /// Points fitted.
    pub points: usize,
    /// The fitted exponent with its interval.
    pub exponent: Parameter,
    /// The fit.
    pub fit: FitReport,
}

impl Exponent {
    /// Whether `target` lies in the exponent's 95% interval.
    pub fn admits(&self, target: f64) -> bool {
        self.exponent.lower <= target && target <= self.exponent.upper
    }
}

/// `y = c I^p` fitted in log space over the points with `low <= I <= high`.
pub fn exponent(
    points: &[ShearSummary],
    low: f64,
    high: f64,
    value: impl Fn(&ShearSummary) -> f64,
) -> Result<Exponent, Error> {
    let chosen: Vec<&ShearSummary> = points
        .iter()
        .filter(|s| (low..=high).contains(&s.inertial_number.mean))
        .collect();
    let x: Vec<f64> = chosen.iter().map(|s| s.inertial_number.mean).collect();
    let y: Vec<f64> = chosen.iter().map(|s| value(s)).collect();
    let report = fit_model(Power { log_space: true }, &x, &y)?;
    let p = parameter(&report, "p")
        .cloned()
        .ok_or_else(|| Error::Invalid("no exponent in the power fit".into()))?;
    Ok(Exponent {
        range: (low, high),
        points: x.len(),
        exponent: p,
        fit: report,
    })
}

/// The fewest points a power fit with an interval needs: one more than its two parameters, so
/// that the scatter about the line has a degree of freedom.
pub const FEWEST_POINTS: usize = 3;

/// [`exponent`] where the range holds at least [`FEWEST_POINTS`] points, `None` where it holds
/// fewer (a sweep whose measured I does not reach into the range); a fit that fails on enough
/// points is still an error.
pub fn exponent_where_resolved(
    points: &[ShearSummary],
    low: f64,
    high: f64,
    value: impl Fn(&ShearSummary) -> f64,
) -> Result<Option<Exponent>, Error> {
    let inside = points
        .iter()
        .filter(|s| (low..=high).contains(&s.inertial_number.mean))
        .count();
    if inside < FEWEST_POINTS {
        return Ok(None);
    }
    exponent(points, low, high, value).map(Some)
}

/// The sweep of `preset`, or an error naming it.
pub(crate) fn sweep(
    data: &crate::plan::Data,
    preset: granular_sim::presets::PresetName,
) -> Result<&[ShearSummary], Error> {
    data.sweep(preset)
        .ok_or_else(|| Error::Invalid(format!("the data hold no sweep of {preset}")))
}
