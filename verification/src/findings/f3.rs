//! Finding 3: `Z phi / I` scales as `I^-1` at low I and as `I^-2` at high I (DS1).

use super::{Claim, Exponent, exponent, sweep};
use crate::Error;
use crate::plan::Data;
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::PresetName;
use serde::Serialize;

/// `Z phi / I` of a point.
pub fn z_phi_over_i(s: &ShearSummary) -> f64 {
    s.coordination.mean * s.solid_fraction.mean / s.inertial_number.mean
}

/// The low regime's range of I: up to this.
pub const LOW_I_UP_TO: f64 = 0.055;

/// The high regime's range of I: from this.
pub const HIGH_I_FROM: f64 = 0.19;

/// The two regimes of `Z phi / I`: power laws fitted below [`LOW_I_UP_TO`] and above
/// [`HIGH_I_FROM`].
pub fn coordination_scaling(points: &[ShearSummary]) -> Result<(Exponent, Exponent), Error> {
    Ok((
        exponent(points, 0.0, LOW_I_UP_TO, z_phi_over_i)?,
        exponent(points, HIGH_I_FROM, f64::INFINITY, z_phi_over_i)?,
    ))
}

/// [`coordination_scaling`] where each range holds enough points for its fit
/// ([`super::FEWEST_POINTS`]), `None` for a range that does not (a sweep between walls, whose
/// middle layer's I lies below 0.055 at two points only).
pub fn coordination_scaling_where_resolved(
    points: &[ShearSummary],
) -> Result<(Option<Exponent>, Option<Exponent>), Error> {
    Ok((
        super::exponent_where_resolved(points, 0.0, LOW_I_UP_TO, z_phi_over_i)?,
        super::exponent_where_resolved(points, HIGH_I_FROM, f64::INFINITY, z_phi_over_i)?,
    ))
}

/// Finding 3, judged on DS1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The exponent below I = 0.055.
    pub low: Exponent,
    /// The exponent above I = 0.19.
    pub high: Exponent,
}

impl Verdict {
    /// The high exponent steeper than the low one, their 95% intervals apart.
    pub fn steeper_at_high_i(&self) -> bool {
        self.high.exponent.upper < self.low.exponent.lower
    }

    /// The paper's low regime: -1 within the low exponent's 95% interval.
    pub fn low_is_minus_one(&self) -> bool {
        self.low.admits(-1.0)
    }

    /// The paper's high regime: -2 within the high exponent's 95% interval.
    pub fn high_is_minus_two(&self) -> bool {
        self.high.admits(-2.0)
    }

    /// The claims: the two regimes apart is asserted; whether each exponent is the paper's is
    /// reported, since three points below I = 0.055 leave the low fit one degree of freedom
    /// (its interval is the scatter of three points about a line, not the spread between
    /// realisations), so no interval of it is a resolvable bound at the suite's size.
    pub fn claims(&self) -> Vec<Claim> {
        vec![
            Claim::reported(
                "-1 within the low exponent's interval",
                self.low_is_minus_one(),
            ),
            Claim::reported(
                "-2 within the high exponent's interval",
                self.high_is_minus_two(),
            ),
            Claim::asserted(
                "the high exponent steeper than the low one, intervals apart",
                self.steeper_at_high_i(),
            ),
        ]
    }
}

/// Judge finding 3 on the DS1 sweep of `data`.
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let (low, high) = coordination_scaling(sweep(data, PresetName::Ds1)?)?;
    Ok(Verdict { low, high })
}
