//! Finding 6: DS3 (higher grain friction) lies above DS1 with a similar shape.

use super::f2::rate_strengthening;
use super::{Claim, mean_of, sweep};
use crate::Error;
use crate::plan::Data;
use granular_fit::Parameter;
use granular_sim::measure::summary::{Estimate, ShearSummary};
use granular_sim::presets::PresetName;
use serde::Serialize;

/// `upper - lower` at each common I (Eq. 7, total), with the combined error.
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

/// The mean of shifts over a sweep, with its standard error (independent points).
pub fn mean_shift(shifts: &[(f64, Estimate)]) -> Estimate {
    mean_of(shifts.iter().map(|(_, d)| *d))
}

/// Finding 6, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// DS3 - DS1 at each I.
    pub shifts: Vec<(f64, Estimate)>,
    /// Their mean.
    pub mean: Estimate,
    /// `d mu / d ln I` of DS1.
    pub slope_ds1: Parameter,
    /// `d mu / d ln I` of DS3.
    pub slope_ds3: Parameter,
}

impl Verdict {
    /// Above three standard errors at every I.
    pub fn above_everywhere(&self) -> bool {
        self.shifts.iter().all(|(_, d)| d.mean > 3.0 * d.error)
    }

    /// The mean shift above two of its standard errors.
    pub fn above_on_average(&self) -> bool {
        self.mean.mean > 2.0 * self.mean.error
    }

    /// The claims.
    pub fn claims(&self) -> Vec<Claim> {
        vec![
            Claim::reported(
                "DS3 above DS1 by three errors at every I",
                self.above_everywhere(),
            ),
            Claim::asserted(
                "the mean shift above two of its errors",
                self.above_on_average(),
            ),
            Claim::asserted(
                "both slopes d mu / d ln I positive",
                self.slope_ds1.value > 0.0 && self.slope_ds3.value > 0.0,
            ),
        ]
    }
}

/// Judge finding 6 on the DS1 and DS3 sweeps of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let (ds1, ds3) = (sweep(data, PresetName::Ds1)?, sweep(data, PresetName::Ds3)?);
    let shifts = shift(ds1, ds3);
    let slope = |s| -> Result<Parameter, Error> {
        Ok(rate_strengthening(s)?.log_linear.parameters[1].clone())
    };
    Ok(Verdict {
        mean: mean_shift(&shifts),
        shifts,
        slope_ds1: slope(ds1)?,
        slope_ds3: slope(ds3)?,
    })
}
