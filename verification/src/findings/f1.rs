//! Finding 1: Eq. 5 (energy) agrees with Eq. 7 (stress) for every data set and every I.

use super::{Claim, mean_of};
use crate::Error;
use crate::plan::Data;
use granular_sim::measure::summary::{Estimate, ShearSummary};
use granular_sim::presets::PresetName;
use serde::Serialize;

/// Eq. 5 against Eq. 7 at one point.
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

impl Agreement {
    /// The point of a sweep.
    pub fn at(s: &ShearSummary) -> Self {
        Self {
            inertial: s.inertial_number.mean,
            eq5: s.mu_eq5,
            eq7_total: s.mu_eq7_total,
            eq7_contact: s.mu_eq7_contact,
            difference: s.mu_eq5_minus_eq7,
            kinetic_share: s.mu_kinetic,
            pressure_control: s.mu_pressure_control,
            unexplained: s.mu_unexplained,
        }
    }

    /// Eq. 5 - Eq. 7 within three of its block standard errors, or, where the pressure
    /// control measurably takes energy out of the flow, Eq. 5 plus that share within three
    /// standard errors of Eq. 7 (both block by block).
    pub fn agrees(&self) -> bool {
        self.difference.mean.abs() <= 3.0 * self.difference.error
            || self.unexplained.mean.abs() <= 3.0 * self.unexplained.error
    }

    /// The far side: both the difference and, with the pressure control's share, the
    /// unexplained part lie beyond `bound` standard errors.
    pub fn beyond(&self, bound: f64) -> bool {
        self.difference.mean.abs() > bound * self.difference.error
            && self.unexplained.mean.abs() > bound * self.unexplained.error
    }
}

/// Eq. 5 against Eq. 7 at every point of a sweep.
pub fn agreement(points: &[ShearSummary]) -> Vec<Agreement> {
    points.iter().map(Agreement::at).collect()
}

/// The mean over a sweep of `Eq. 5 - Eq. 7`, with its standard error (the points are
/// independent runs): the systematic part of the difference.
pub fn mean_difference(points: &[ShearSummary]) -> Estimate {
    mean_of(points.iter().map(|s| s.mu_eq5_minus_eq7))
}

/// Family-wise false-alarm probability of the point criteria: the chance that they fail where
/// Eq. 5 equals Eq. 7 at every point.
pub const FALSE_ALARM: f64 = 0.01;

/// The point criteria for a set of `points` points whose errors each come from `blocks`
/// blocks. Where Eq. 5 equals Eq. 7, a difference over its block standard error is Student-t
/// with `blocks - 1` degrees of freedom: beyond three errors with probability `beyond_three`.
/// The criteria: at most `most_outside` points outside three errors (binomial tail beyond it
/// at most [`FALSE_ALARM`]), and no point beyond `bound` errors (per point
/// `1 - (1 - FALSE_ALARM)^(1/points)`, two-sided).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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
    while 1.0 - cumulative > FALSE_ALARM && most_outside < points {
        let j = most_outside as f64;
        term *= (f64::from(n) - j) / (j + 1.0) * p / (1.0 - p);
        cumulative += term;
        most_outside += 1;
    }
    let per_point = 1.0 - (1.0 - FALSE_ALARM).powf(1.0 / points.max(1) as f64);
    PointCriteria {
        beyond_three: p,
        most_outside,
        bound: granular_fit::stats::student_t_quantile(1.0 - 0.5 * per_point, dof),
    }
}

/// One point, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The set.
    pub preset: PresetName,
    /// Its numbers.
    pub agreement: Agreement,
    /// [`Agreement::agrees`].
    pub agrees: bool,
    /// `|Eq. 5 - Eq. 7| <= 0.01`, the paper's scale (not a criterion: at single points the
    /// error of the difference can reach it).
    pub within_hundredth: bool,
    /// Beyond the family-wise bound ([`Agreement::beyond`]).
    pub beyond_bound: bool,
}

/// One set's mean difference, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetMean {
    /// The set.
    pub preset: PresetName,
    /// [`mean_difference`].
    pub difference: Estimate,
    /// Within 0.01 and within three of its standard errors.
    pub holds: bool,
}

/// Finding 1, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Independent values each point's errors come from: the blocks, or the replicas where
    /// there are several ([`crate::Plan::error_samples`]).
    pub blocks: usize,
    /// The criteria for the points of the data.
    pub criteria: PointCriteria,
    /// Every point, set by set.
    pub points: Vec<Point>,
    /// Every set's mean difference.
    pub means: Vec<SetMean>,
    /// Points outside three errors ([`Agreement::agrees`] false).
    pub outside: usize,
    /// Points the plan asked for.
    pub planned: usize,
    /// Every set's kinetic-stress share at its highest I beyond three of its errors.
    pub kinetic_matters_at_high_i: bool,
    /// Every set's kinetic-stress share at its lowest I below the error of Eq. 7 there.
    pub kinetic_negligible_at_low_i: bool,
}

impl Verdict {
    /// The finding as the paper states it, judged by the criteria.
    pub fn agrees(&self) -> bool {
        self.means.iter().all(|m| m.holds)
            && !self.points.iter().any(|p| p.beyond_bound)
            && self.outside <= self.criteria.most_outside
    }

    /// The claims.
    pub fn claims(&self) -> Vec<Claim> {
        vec![
            Claim::asserted(
                format!(
                    "Eq. 5 agrees with Eq. 7: at most {} of {} points outside three errors \
                     ({} are), none beyond {:.1} errors, each set's mean difference within 0.01 \
                     and three of its errors",
                    self.criteria.most_outside,
                    self.points.len(),
                    self.outside,
                    self.criteria.bound
                ),
                self.agrees(),
            ),
            Claim::asserted(
                format!(
                    "every point of the plan measured ({} of {})",
                    self.points.len(),
                    self.planned
                ),
                self.points.len() == self.planned,
            ),
            Claim::asserted(
                "the kinetic stress shifts Eq. 7 by more than three errors at the highest I",
                self.kinetic_matters_at_high_i,
            ),
            Claim::asserted(
                "the kinetic stress shifts Eq. 7 by less than its error at the lowest I",
                self.kinetic_negligible_at_low_i,
            ),
        ]
    }
}

/// Judge finding 1 on every sweep of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let total: usize = data.sweeps.iter().map(|(_, sweep)| sweep.len()).sum();
    let criteria = point_criteria(total, data.plan.error_samples());
    let (mut points, mut means) = (Vec::new(), Vec::new());
    let (mut high, mut low) = (true, true);
    for (preset, sweep) in &data.sweeps {
        let m = mean_difference(sweep);
        means.push(SetMean {
            preset: *preset,
            difference: m,
            holds: m.mean.abs() <= 0.01 && m.mean.abs() <= 3.0 * m.error,
        });
        let agreements = agreement(sweep);
        if let (Some(first), Some(last)) = (agreements.first(), agreements.last()) {
            high &= last.kinetic_share.mean.abs() > 3.0 * last.kinetic_share.error;
            low &= first.kinetic_share.mean.abs() < first.eq7_total.error;
        }
        for a in agreements {
            points.push(Point {
                preset: *preset,
                agrees: a.agrees(),
                within_hundredth: a.difference.mean.abs() <= 0.01,
                beyond_bound: a.beyond(criteria.bound),
                agreement: a,
            });
        }
    }
    Ok(Verdict {
        blocks: data.plan.error_samples(),
        criteria,
        outside: points.iter().filter(|p| !p.agrees).count(),
        planned: data.plan.presets.len() * data.plan.inertial.len(),
        points,
        means,
        kinetic_matters_at_high_i: high,
        kinetic_negligible_at_low_i: low,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against an independent computation (Student t with 4 degrees of freedom by quadrature of
    /// its density, binomial sums in Python): P(|t| > 3) = 0.039942; P(X > 4) = 0.00228 and
    /// P(X > 3) = 0.01425 of 24 points; 0.00393 and 0.02142 of 27; the 1% family-wise bound over
    /// 24 points 10.788.
    #[test]
    fn point_criteria_match_the_distributions() {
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
