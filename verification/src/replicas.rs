//! Whether the block errors within one run account for the scatter between independent runs
//! (replicas from other packings): the check that tells whether a verdict judged by block
//! errors can be trusted where there are no replicas.
//!
//! At each point `p`, `R` replicas give means with sample variance `s_p^2` (`R - 1` degrees of
//! freedom) and block errors `e_ip`. Where the block errors are right, `s_p^2` estimates the
//! same variance as their mean square `b_p^2 = mean_i e_ip^2`, and over `P` points
//! `X = sum_p (R - 1) s_p^2 / b_p^2` is chi-squared with `P (R - 1)` degrees of freedom (taking
//! `b_p` as exact: with five blocks each `e_ip^2` has 4 degrees of freedom, so `b_p^2` from R
//! replicas has `4 R`, a spread the interval below leaves out). The ratio
//! `rho = sqrt(X / (P (R - 1)))` is how many block errors the scatter between packings is; its
//! 95% interval is `sqrt(X / q_0.975)` to `sqrt(X / q_0.025)` with `q` chi-squared's quantiles.

use granular_fit::stats::chi_squared_quantile;
use granular_sim::measure::summary::{Estimate, ShearSummary};
use serde::Serialize;

/// The scatter between replicas in units of the block error, over some points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorRatio {
    /// Points pooled.
    pub points: usize,
    /// `P (R - 1)`.
    pub degrees_of_freedom: f64,
    /// `rho`: 1 where the block errors account for the scatter.
    pub ratio: f64,
    /// Its 95% interval.
    pub interval: (f64, f64),
}

impl ErrorRatio {
    /// The block errors consistent with the scatter: 1 inside the 95% interval.
    pub fn consistent(&self) -> bool {
        self.interval.0 <= 1.0 && 1.0 <= self.interval.1
    }
}

/// The ratio from each point's standard error across the `replicas` (`s_p / sqrt(R)`) and the
/// block error of its mean (`sqrt(sum_i e_ip^2) / R`), as [`crate::Data`] holds them: their
/// squared ratio is `s_p^2 / b_p^2`. Points where either is not finite and positive are left
/// out; `None` without replicas or points.
pub fn error_ratio(pairs: &[(f64, f64)], replicas: usize) -> Option<ErrorRatio> {
    if replicas < 2 {
        return None;
    }
    let used: Vec<f64> = pairs
        .iter()
        .filter(|(across, block)| across.is_finite() && block.is_finite() && *block > 0.0)
        .map(|(across, block)| (across / block).powi(2))
        .collect();
    if used.is_empty() {
        return None;
    }
    let dof = (used.len() * (replicas - 1)) as f64;
    let x: f64 = used.iter().map(|q| q * (replicas - 1) as f64).sum();
    Some(ErrorRatio {
        points: used.len(),
        degrees_of_freedom: dof,
        ratio: (x / dof).sqrt(),
        interval: (
            (x / chi_squared_quantile(0.975, dof)).sqrt(),
            (x / chi_squared_quantile(0.025, dof)).sqrt(),
        ),
    })
}

/// [`error_ratio`] of one quantity over the points of replicated sweeps: `across` with the
/// errors across replicas, `block` the same means with the block errors.
pub fn quantity_ratio(
    across: &[ShearSummary],
    block: &[ShearSummary],
    replicas: usize,
    value: Quantity,
) -> Option<ErrorRatio> {
    let pairs: Vec<(f64, f64)> = across
        .iter()
        .zip(block)
        .map(|(a, b)| (value(a).error, value(b).error))
        .collect();
    error_ratio(&pairs, replicas)
}

/// One estimate of a summary.
pub type Quantity = fn(&ShearSummary) -> Estimate;

/// The quantities whose errors the findings judge by, with their names.
pub const QUANTITIES: [(&str, Quantity); 5] = [
    ("mu (Eq. 7)", |s| s.mu_eq7_total),
    ("mu (Eq. 5)", |s| s.mu_eq5),
    ("Eq. 5 - Eq. 7", |s| s.mu_eq5_minus_eq7),
    ("mu_n", |s| s.mu_n),
    ("mu_s", |s| s.mu_s),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Scatter equal to the block errors gives 1, twice them 2; the interval is chi-squared's:
    /// for 8 degrees of freedom (four points, three replicas) and X = 8, from sqrt(8 / 17.5345)
    /// to sqrt(8 / 2.17973); a point without a block error is left out; one replica gives
    /// nothing.
    #[test]
    fn the_ratio_and_its_interval() {
        let same = error_ratio(&[(0.1, 0.1); 4], 3).unwrap();
        assert_eq!(same.degrees_of_freedom, 8.0);
        assert!((same.ratio - 1.0).abs() < 1e-15);
        assert!((same.interval.0 - (8.0_f64 / 17.5345).sqrt()).abs() < 1e-5);
        assert!((same.interval.1 - (8.0_f64 / 2.17973).sqrt()).abs() < 1e-5);
        assert!(same.consistent());
        let twice = error_ratio(&[(0.2, 0.1), (0.4, 0.2), (0.2, 0.0)], 5).unwrap();
        assert_eq!(twice.points, 2);
        assert!((twice.ratio - 2.0).abs() < 1e-12);
        assert!(!twice.consistent());
        assert!(error_ratio(&[(0.1, 0.1)], 1).is_none());
    }
}
