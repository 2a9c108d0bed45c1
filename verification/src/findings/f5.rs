//! Finding 5: sliding furnishes most of mu at low I; mu_n overtakes mu_s near I = 0.62 (DS1)
//! and 0.55 (DS3), never for DS2.

use super::{Claim, column, sweep};
use crate::Error;
use crate::plan::Data;
use granular_sim::measure::summary::ShearSummary;
use granular_sim::presets::PresetName;
use serde::Serialize;

/// Where `mu_n` overtakes `mu_s`, if it does within the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossover {
    /// I where `mu_n - mu_s` crosses zero (linear in `ln I` between the bracketing points).
    pub inertial: f64,
    /// The same with `mu_n - mu_s` shifted by plus and minus two standard errors (an interval;
    /// NaN where a shifted difference does not cross within the sweep).
    pub interval: (f64, f64),
}

/// `mu_n / (mu_n + mu_s)` at each point.
pub fn viscous_share(points: &[ShearSummary]) -> Vec<f64> {
    column(points, |s| s.mu_n.mean / (s.mu_n.mean + s.mu_s.mean))
}

/// Where `mu_n` overtakes `mu_s`.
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

/// One set's viscous share and crossover.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Set {
    /// The set.
    pub preset: PresetName,
    /// [`viscous_share`].
    pub share: Vec<f64>,
    /// [`crossover`].
    pub crossover: Option<Crossover>,
}

/// Finding 5, judged.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Every set, in the data's order.
    pub sets: Vec<Set>,
    /// DS1's share below one half at the lowest I, growing to the highest, and DS2's below
    /// DS1's at every I.
    pub sliding_dominates: bool,
}

impl Verdict {
    /// The claims.
    pub fn claims(&self) -> Vec<Claim> {
        vec![Claim::asserted(
            "sliding share above half at the lowest I, viscous share growing, DS2's below DS1's \
             at every I",
            self.sliding_dominates,
        )]
    }
}

/// Judge finding 5 on the sweeps of `data` (DS1 and DS2 needed).
pub fn check(data: &Data) -> Result<Verdict, Error> {
    let (a, b) = (
        viscous_share(sweep(data, PresetName::Ds1)?),
        viscous_share(sweep(data, PresetName::Ds2)?),
    );
    let sliding_dominates = a.first().is_some_and(|v| *v < 0.5)
        && a.last() > a.first()
        && a.iter().zip(&b).all(|(x, y)| y < x);
    Ok(Verdict {
        sets: data
            .sweeps
            .iter()
            .map(|(name, sweep)| Set {
                preset: *name,
                share: viscous_share(sweep),
                crossover: crossover(sweep),
            })
            .collect(),
        sliding_dominates,
    })
}
