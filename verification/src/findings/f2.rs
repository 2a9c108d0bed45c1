//! Finding 2: mu rises with I (rate strengthening) in the inertial regime.

use super::{Claim, column, fit_model, inertial};
use crate::Error;
use crate::plan::Data;
use granular_fit::FitReport;
use granular_fit::models::{MuJop, MuLinear};
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::PresetName;
use serde::Serialize;

/// The friction laws fitted to one sweep's Eq. 7 (total stress).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateStrengthening {
    /// `a + b ln I`: `b` is the rise per e-fold of I.
    pub log_linear: FitReport,
    /// `mu_1 + (mu_2 - mu_1) / (I_0 / I + 1)` (Jop, Forterre and Pouliquen), when it converges.
    pub jop: Option<FitReport>,
    /// `a + b I` (da Cruz et al.), when it converges.
    pub linear: Option<FitReport>,
}

/// The fits for one sweep.
pub fn rate_strengthening(points: &[ShearSummary]) -> Result<RateStrengthening, Error> {
    let i = inertial(points);
    let mu = column(points, |s| s.mu_eq7_total.mean);
    let ln_i: Vec<f64> = i.iter().map(|v| v.ln()).collect();
    Ok(RateStrengthening {
        log_linear: fit_model(MuLinear, &ln_i, &mu)?,
        jop: fit_model(MuJop, &i, &mu).ok(),
        linear: fit_model(MuLinear, &i, &mu).ok(),
    })
}

/// Finding 2, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Each set's fits, in the data's order.
    pub sets: Vec<(PresetName, RateStrengthening)>,
}

impl Verdict {
    /// The slope `d mu / d ln I` of every set has its 95% interval above zero.
    pub fn rising(&self) -> bool {
        self.sets
            .iter()
            .all(|(_, fits)| fits.log_linear.parameters[1].lower > 0.0)
    }

    /// The claims.
    pub fn claims(&self) -> Vec<Claim> {
        vec![Claim::asserted(
            "d mu / d ln I above zero (95% interval) for every set",
            self.rising(),
        )]
    }
}

/// Judge finding 2 on every sweep of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    Ok(Verdict {
        sets: data
            .sweeps
            .iter()
            .map(|(name, sweep)| Ok((*name, rate_strengthening(sweep)?)))
            .collect::<Result<_, Error>>()?,
    })
}
