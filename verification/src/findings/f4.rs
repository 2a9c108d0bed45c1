//! Finding 4: `<Gamma_s>/Gamma~` scales close to `I^2`, `<Gamma_n>/Gamma~` faster (DS1).

use super::{Claim, Exponent, exponent, sweep};
use crate::Error;
use crate::plan::Data;
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::PresetName;
use serde::Serialize;

/// `<Gamma_n> / Gamma~` of a point.
pub fn gamma_n_ratio(s: &ShearSummary) -> f64 {
    s.gamma_n_per_contact.mean / s.gamma_tilde.mean
}

/// `<Gamma_s> / Gamma~` of a point.
pub fn gamma_s_ratio(s: &ShearSummary) -> f64 {
    s.gamma_s_per_contact.mean / s.gamma_tilde.mean
}

/// The exponents of `<Gamma_s>/Gamma~` and `<Gamma_n>/Gamma~` over the whole sweep.
pub fn dissipation_scaling(points: &[ShearSummary]) -> Result<(Exponent, Exponent), Error> {
    Ok((
        exponent(points, 0.0, f64::INFINITY, gamma_s_ratio)?,
        exponent(points, 0.0, f64::INFINITY, gamma_n_ratio)?,
    ))
}

/// Finding 4, judged on DS1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The exponent of the sliding dissipation.
    pub sliding: Exponent,
    /// The exponent of the viscous dissipation.
    pub viscous: Exponent,
}

impl Verdict {
    /// The viscous exponent above the sliding one, their 95% intervals apart.
    pub fn viscous_faster(&self) -> bool {
        self.viscous.exponent.lower > self.sliding.exponent.upper
    }

    /// The paper's sliding dissipation as `I^2`: 2 within its 95% interval.
    pub fn sliding_as_i_squared(&self) -> bool {
        self.sliding.admits(2.0)
    }

    /// The paper's viscous dissipation faster than `I^2`: its 95% interval above 2.
    pub fn viscous_faster_than_i_squared(&self) -> bool {
        self.viscous.exponent.lower > 2.0
    }

    /// The claims.
    pub fn claims(&self) -> Vec<Claim> {
        vec![
            Claim::reported(
                "Gamma_s as I^2: 2 within its interval",
                self.sliding_as_i_squared(),
            ),
            Claim::reported(
                "Gamma_n faster than I^2: its interval above 2",
                self.viscous_faster_than_i_squared(),
            ),
            Claim::asserted(
                "Gamma_n grows faster than Gamma_s, intervals apart",
                self.viscous_faster(),
            ),
        ]
    }
}

/// Judge finding 4 on the DS1 sweep of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let (sliding, viscous) = dissipation_scaling(sweep(data, PresetName::Ds1)?)?;
    Ok(Verdict { sliding, viscous })
}
