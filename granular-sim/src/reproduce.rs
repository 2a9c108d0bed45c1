//! The paper's findings (PHYSICS.md section 3) from sweeps of DS1, DS2, DS3 and the transient:
//! each finding's numbers with their errors and intervals, used alike by `granular reproduce`
//! (figures, CSV, JSON and REPRODUCTION.md) and by the verification suite's tests.

use crate::SimError;
use crate::presets::Preset;
use crate::shear::{Estimate, ShearRun, ShearSummary};
use crate::transient::{TransientReport, TransientRun, transient};
use granular_fit::models::{MuJop, MuLinear, Power, StartingValues};
use granular_fit::{FitReport, Model, Parameter};
use rayon::prelude::*;
use serde::Serialize;

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// Presets swept.
    pub presets: Vec<&'static str>,
    /// Inertial numbers of each sweep, increasing.
    pub inertial: Vec<f64>,
    /// The shear run of each point (its `inertial` is replaced).
    pub template: ShearRun,
    /// The transient.
    pub transient: TransientRun,
}

impl Plan {
    /// `--quick`: 500 grains, nine I from 0.01 to 1, strain 2 per point; the transient with 1000
    /// grains from I = 0.01 to 0.5.
    pub fn quick() -> Self {
        let mut transient = TransientRun::paper(1000);
        transient.from = 0.01;
        Self {
            presets: vec!["ds1", "ds2", "ds3"],
            inertial: vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0],
            template: ShearRun {
                particles: 500,
                inertial: 0.0,
                transient_strain: 1.0,
                strain: 2.0,
                blocks: 5,
                seed: 1,
                dt_fraction: 0.02,
            },
            transient,
        }
    }

    /// `--full`: the paper's 10,000 grains, 13 I log-spaced from 0.001 to 1, strain 5 per
    /// point; the transient from I = 0.001 to 0.5.
    pub fn full() -> Self {
        Self {
            presets: vec!["ds1", "ds2", "ds3"],
            inertial: (0..13)
                .map(|k| 10f64.powf(-3.0 + 0.25 * f64::from(k)))
                .collect(),
            template: ShearRun {
                particles: 10_000,
                inertial: 0.0,
                transient_strain: 1.0,
                strain: 5.0,
                blocks: 5,
                seed: 1,
                dt_fraction: 0.02,
            },
            transient: TransientRun::paper(10_000),
        }
    }

    /// The verification suite's size: 300 grains, eight I from 0.01 to 1; the transient with
    /// 800 grains from I = 0.01.
    pub fn verification() -> Self {
        let mut plan = Self::quick();
        plan.inertial = vec![0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0];
        plan.template.particles = 300;
        plan.transient.particles = 800;
        plan
    }
}

/// The runs of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Data {
    /// The plan.
    pub plan: Plan,
    /// One sweep per preset, in the plan's order.
    pub sweeps: Vec<(String, Vec<ShearSummary>)>,
    /// The transient.
    pub transient: TransientReport,
}

impl Data {
    /// The sweep of `preset`.
    pub fn sweep(&self, preset: &str) -> Option<&[ShearSummary]> {
        self.sweeps
            .iter()
            .find(|(name, _)| name == preset)
            .map(|(_, points)| points.as_slice())
    }
}

/// Run the sweeps (presets in parallel) and the transient; `progress` is told each point. With
/// `checkpoints`, each sweep saves its state after every point into that folder and resumes
/// from it.
pub fn collect(
    plan: &Plan,
    checkpoints: Option<&std::path::Path>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Data, SimError> {
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|e| SimError::Output {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
    }
    enum Job<'a> {
        Sweep(&'a str),
        Transient,
    }
    /// A sweep or the transient.
    type Outcome = (Option<(String, Vec<ShearSummary>)>, Option<TransientReport>);
    let jobs: Vec<Job> = plan
        .presets
        .iter()
        .map(|p| Job::Sweep(p))
        .chain(std::iter::once(Job::Transient))
        .collect();
    let results: Vec<Result<Outcome, SimError>> = jobs
        .par_iter()
        .map(|job| match job {
            Job::Sweep(name) => {
                let preset = Preset::named(name)?;
                let checkpoint = checkpoints.map(|d| d.join(format!("sweep-{name}.json")));
                let points = crate::sweep::resumable_points(
                    &preset,
                    &plan.inertial,
                    &plan.template,
                    checkpoint.as_deref(),
                    |s| {
                        progress(&format!(
                            "{name}: I = {:.4}, mu_eq7 = {:.4}",
                            s.inertial_number.mean, s.mu_eq7_total.mean
                        ));
                        Ok(())
                    },
                )?;
                Ok((Some(((*name).to_string(), points)), None))
            }
            Job::Transient => {
                let report = transient(&Preset::named("ds1")?, &plan.transient)?;
                progress("transient done");
                Ok((None, Some(report)))
            }
        })
        .collect();
    let mut sweeps = Vec::new();
    let mut report = None;
    for result in results {
        let (sweep, transient) = result?;
        sweeps.extend(sweep);
        if transient.is_some() {
            report = transient;
        }
    }
    Ok(Data {
        plan: plan.clone(),
        sweeps,
        transient: report.ok_or_else(|| SimError::Invalid("the transient did not run".into()))?,
    })
}

fn parameter<'a>(report: &'a FitReport, name: &str) -> Option<&'a Parameter> {
    report.parameters.iter().find(|p| p.name == name)
}

fn fit_model<M: Model + StartingValues + Clone>(
    model: M,
    x: &[f64],
    y: &[f64],
) -> Result<FitReport, SimError> {
    crate::fit_command::run_one(model, x, y, granular_fit::Loss::Squares)
}

/// Finding 1 at one point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Agreement {
    /// Measured I.
    pub inertial: f64,
    /// Eq. 5.
    pub eq5: Estimate,
    /// Eq. 7, total stress.
    pub eq7_total: Estimate,
    /// Eq. 7, contact stress.
    pub eq7_contact: Estimate,
    /// Eq. 5 less Eq. 7 (total), block by block.
    pub difference: Estimate,
    /// `mu_eq7_total - mu_eq7_contact`, block by block: the kinetic stress's share.
    pub kinetic_share: Estimate,
    /// What the pressure control takes out of the flow, in Eq. 5's form.
    pub pressure_control: Estimate,
    /// Eq. 5 + pressure control - Eq. 7: what the energy balance leaves unexplained.
    pub unexplained: Estimate,
}

/// Finding 1 at a point: Eq. 5 - Eq. 7 within three of its block standard errors, or, where
/// the pressure control measurably takes energy out of the flow, Eq. 5 plus that share within
/// three standard errors of Eq. 7 (both block by block).
pub fn agrees(a: &Agreement) -> bool {
    a.difference.mean.abs() <= 3.0 * a.difference.error
        || a.unexplained.mean.abs() <= 3.0 * a.unexplained.error
}

/// Family-wise false-alarm probability of finding 1's point criteria: the chance that they
/// fail where Eq. 5 equals Eq. 7 at every point.
pub const FINDING_1_FALSE_ALARM: f64 = 0.01;

/// Finding 1's point criteria for a set of `points` points whose errors each come from `blocks`
/// blocks. Where Eq. 5 equals Eq. 7, a difference over its block standard error is Student-t
/// with `blocks - 1` degrees of freedom: beyond three errors with probability
/// `beyond_three` (0.040 for 5 blocks), so that over 24 points one or more lie outside three
/// errors with probability 0.62. The criteria: at most `most_outside` points outside three
/// errors (binomial tail beyond it at most [`FINDING_1_FALSE_ALARM`]), and no point beyond
/// `bound` errors (per point `1 - (1 - 0.01)^(1/points)`, two-sided).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCriteria {
    /// Probability that one point lies beyond three errors.
    pub beyond_three: f64,
    /// The most points that may lie outside three errors.
    pub most_outside: usize,
    /// The number of errors no point may exceed.
    pub bound: f64,
}

/// [`PointCriteria`] for `points` points with errors from `blocks` blocks (at least 2).
pub fn point_criteria(points: usize, blocks: usize) -> PointCriteria {
    let dof = (blocks.max(2) - 1) as f64;
    let p = 2.0 * (1.0 - granular_fit::stats::student_t_cdf(3.0, dof));
    // Binomial tail P(X > k) for n = points: the smallest k with tail <= the false alarm.
    let n = points as i32;
    let mut term = (1.0 - p).powi(n); // P(X = 0)
    let mut cumulative = term;
    let mut most_outside = 0;
    while 1.0 - cumulative > FINDING_1_FALSE_ALARM && most_outside < points {
        let j = most_outside as f64;
        term *= (f64::from(n) - j) / (j + 1.0) * p / (1.0 - p);
        cumulative += term;
        most_outside += 1;
    }
    let per_point = 1.0 - (1.0 - FINDING_1_FALSE_ALARM).powf(1.0 / points.max(1) as f64);
    PointCriteria {
        beyond_three: p,
        most_outside,
        bound: granular_fit::stats::student_t_quantile(1.0 - 0.5 * per_point, dof),
    }
}

/// Finding 1 at a point, far side: both the difference and, with the pressure control's
/// share, the unexplained part lie beyond `bound` standard errors.
pub fn beyond(a: &Agreement, bound: f64) -> bool {
    a.difference.mean.abs() > bound * a.difference.error
        && a.unexplained.mean.abs() > bound * a.unexplained.error
}

/// Finding 1: Eq. 5 against Eq. 7 at every point of a sweep.
pub fn agreement(points: &[ShearSummary]) -> Vec<Agreement> {
    points
        .iter()
        .map(|s| Agreement {
            inertial: s.inertial_number.mean,
            eq5: s.mu_eq5,
            eq7_total: s.mu_eq7_total,
            eq7_contact: s.mu_eq7_contact,
            difference: s.mu_eq5_minus_eq7,
            kinetic_share: s.mu_kinetic,
            pressure_control: s.mu_pressure_control,
            unexplained: s.mu_unexplained,
        })
        .collect()
}

/// The mean over a sweep of `Eq. 5 - Eq. 7`, with its standard error (the points are
/// independent runs): the systematic part of the difference.
pub fn mean_difference(points: &[ShearSummary]) -> Estimate {
    mean_of(points.iter().map(|s| s.mu_eq5_minus_eq7))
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

fn column(points: &[ShearSummary], value: impl Fn(&ShearSummary) -> f64) -> Vec<f64> {
    points.iter().map(value).collect()
}

fn inertial(points: &[ShearSummary]) -> Vec<f64> {
    column(points, |s| s.inertial_number.mean)
}

/// Finding 2: `mu = a + b ln I` fitted to Eq. 7 (total), and the Jop-Forterre-Pouliquen law.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateStrengthening {
    /// `a + b ln I`: `b` is the rise per e-fold of I.
    pub log_linear: FitReport,
    /// `mu_1 + (mu_2 - mu_1) / (I_0 / I + 1)`, when it converges.
    pub jop: Option<FitReport>,
    /// `a + b I` (da Cruz et al.).
    pub linear: Option<FitReport>,
}

/// Finding 2 for one sweep.
pub fn rate_strengthening(points: &[ShearSummary]) -> Result<RateStrengthening, SimError> {
    let i = inertial(points);
    let mu = column(points, |s| s.mu_eq7_total.mean);
    let ln_i: Vec<f64> = i.iter().map(|v| v.ln()).collect();
    Ok(RateStrengthening {
        log_linear: fit_model(MuLinear, &ln_i, &mu)?,
        jop: fit_model(MuJop, &i, &mu).ok(),
        linear: fit_model(MuLinear, &i, &mu).ok(),
    })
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

/// `y = c I^p` fitted in log space over the points with `low <= I <= high`.
pub fn exponent(
    points: &[ShearSummary],
    low: f64,
    high: f64,
    value: impl Fn(&ShearSummary) -> f64,
) -> Result<Exponent, SimError> {
    let chosen: Vec<&ShearSummary> = points
        .iter()
        .filter(|s| (low..=high).contains(&s.inertial_number.mean))
        .collect();
    let x: Vec<f64> = chosen.iter().map(|s| s.inertial_number.mean).collect();
    let y: Vec<f64> = chosen.iter().map(|s| value(s)).collect();
    let report = fit_model(Power { log_space: true }, &x, &y)?;
    let p = parameter(&report, "p")
        .cloned()
        .ok_or_else(|| SimError::Invalid("no exponent in the power fit".into()))?;
    Ok(Exponent {
        range: (low, high),
        points: x.len(),
        exponent: p,
        fit: report,
    })
}

/// `Z phi / I` of a point.
pub fn z_phi_over_i(s: &ShearSummary) -> f64 {
    s.coordination.mean * s.solid_fraction.mean / s.inertial_number.mean
}

/// `<Gamma_n> / Gamma~` of a point.
pub fn gamma_n_ratio(s: &ShearSummary) -> f64 {
    s.gamma_n_per_contact.mean / s.gamma_tilde.mean
}

/// `<Gamma_s> / Gamma~` of a point.
pub fn gamma_s_ratio(s: &ShearSummary) -> f64 {
    s.gamma_s_per_contact.mean / s.gamma_tilde.mean
}

/// Finding 3: the two regimes of `Z phi / I` (below 0.05 and above 0.2).
pub fn coordination_scaling(points: &[ShearSummary]) -> Result<(Exponent, Exponent), SimError> {
    Ok((
        exponent(points, 0.0, 0.055, z_phi_over_i)?,
        exponent(points, 0.19, f64::INFINITY, z_phi_over_i)?,
    ))
}

/// Finding 4: the exponents of `<Gamma_s>/Gamma~` and `<Gamma_n>/Gamma~` over the whole sweep.
pub fn dissipation_scaling(points: &[ShearSummary]) -> Result<(Exponent, Exponent), SimError> {
    Ok((
        exponent(points, 0.0, f64::INFINITY, gamma_s_ratio)?,
        exponent(points, 0.0, f64::INFINITY, gamma_n_ratio)?,
    ))
}

/// Where `mu_n` overtakes `mu_s`, if it does within the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossover {
    /// I where `mu_n - mu_s` crosses zero (linear in `ln I` between the bracketing points).
    pub inertial: f64,
    /// The same with `mu_n - mu_s` shifted by minus and plus two standard errors (an interval).
    pub interval: (f64, f64),
}

/// `mu_n / (mu_n + mu_s)` at each point.
pub fn viscous_share(points: &[ShearSummary]) -> Vec<f64> {
    column(points, |s| s.mu_n.mean / (s.mu_n.mean + s.mu_s.mean))
}

/// Finding 5's crossover.
pub fn crossover(points: &[ShearSummary]) -> Option<Crossover> {
    let difference = |s: &ShearSummary, shift: f64| {
        let error = (s.mu_n.error.powi(2) + s.mu_s.error.powi(2)).sqrt();
        s.mu_n.mean - s.mu_s.mean + shift * error
    };
    let crossing = |shift: f64| {
        points.windows(2).find_map(|w| {
            let (a, b) = (difference(&w[0], shift), difference(&w[1], shift));
            (a < 0.0 && b >= 0.0).then(|| {
                let (la, lb) = (
                    w[0].inertial_number.mean.ln(),
                    w[1].inertial_number.mean.ln(),
                );
                (la + (lb - la) * (-a) / (b - a)).exp()
            })
        })
    };
    let inertial = crossing(0.0)?;
    // A larger mu_n - mu_s crosses earlier.
    let low = crossing(2.0).unwrap_or(f64::NAN);
    let high = crossing(-2.0).unwrap_or(f64::NAN);
    Some(Crossover {
        inertial,
        interval: (low, high),
    })
}

/// The mean of shifts over a sweep, with its standard error (independent points).
pub fn mean_shift(shifts: &[(f64, Estimate)]) -> Estimate {
    mean_of(shifts.iter().map(|(_, d)| *d))
}

/// Finding 7: the largest `|mu_t|` over the second half of the transient's record.
pub fn late_mu_t(report: &TransientReport) -> f64 {
    let half = report.windows.len() / 2;
    report.windows[half..]
        .iter()
        .map(|w| w.mu_t.abs())
        .fold(0.0, f64::max)
}

/// Finding 6: DS3 less DS1 at each common I (Eq. 7, total), with the combined error.
pub fn shift(lower: &[ShearSummary], upper: &[ShearSummary]) -> Vec<(f64, Estimate)> {
    lower
        .iter()
        .zip(upper)
        .map(|(a, b)| {
            (
                a.inertial_number.mean,
                Estimate {
                    mean: b.mu_eq7_total.mean - a.mu_eq7_total.mean,
                    error: (a.mu_eq7_total.error.powi(2) + b.mu_eq7_total.error.powi(2)).sqrt(),
                },
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against an independent computation (Student t with 4 degrees of freedom by quadrature of
    /// its density, binomial sums in Python): P(|t| > 3) = 0.039942; P(X > 4) = 0.00228 and
    /// P(X > 3) = 0.01425 of 24 points; 0.00393 and 0.02142 of 27; the 1% family-wise bound over
    /// 24 points 10.788.
    #[test]
    fn finding_1_point_criteria_match_the_distributions() {
        let c = point_criteria(24, 5);
        assert!((c.beyond_three - 0.039942).abs() < 1e-5, "{c:?}");
        assert_eq!(c.most_outside, 4);
        assert!((c.bound - 10.788).abs() < 2e-3, "{c:?}");
        assert_eq!(point_criteria(27, 5).most_outside, 4);
        // More blocks, tighter: with 20 blocks p = 0.007362, P(X > 1) = 0.0134 and
        // P(X > 2) = 0.00072 of 24.
        let many = point_criteria(24, 20);
        assert!((many.beyond_three - 0.007362).abs() < 1e-5, "{many:?}");
        assert_eq!(many.most_outside, 2);
    }
}
