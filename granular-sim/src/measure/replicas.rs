//! Independent replicas of one run (packings from consecutive seeds, everything else the same):
//! their summaries combined into the mean, the error from the scatter across replicas, and the
//! block error within them, so that the two can be compared.

use crate::SimError;
use crate::measure::summary::{Estimate, ShearSummary, flat_json};

/// The summaries of `R >= 1` replicas combined, the same means twice: `block` with the block
/// error of each mean, `sqrt(sum e_i^2) / R`, and `across` with the standard error across the
/// replicas, `s / sqrt(R)` (`s` their sample standard deviation; NaN for one replica). Other
/// numbers are averaged over the replicas, but `particles` (the first replica's: all have the
/// same) and `steps` (the replicas' total).
#[derive(Debug, Clone, PartialEq)]
pub struct Replicated {
    /// Means with the block error of the mean.
    pub block: ShearSummary,
    /// Means with the standard error across the replicas.
    pub across: ShearSummary,
    /// R.
    pub replicas: usize,
}

/// Combine the replicas' summaries ([`Replicated`]). Errors on none.
pub fn replicated(summaries: &[ShearSummary]) -> Result<Replicated, SimError> {
    if summaries.is_empty() {
        return Err(SimError::Invalid(
            "replicas = 0: at least one replica is needed".into(),
        ));
    }
    let r = summaries.len() as f64;
    let mean_of = |x: &[f64]| x.iter().sum::<f64>() / r;
    let block = merged(summaries, |e| Estimate {
        mean: mean_of(&e.iter().map(|e| e.mean).collect::<Vec<_>>()),
        error: e.iter().map(|e| e.error * e.error).sum::<f64>().sqrt() / r,
    });
    let across = merged(summaries, |e| {
        let x: Vec<f64> = e.iter().map(|e| e.mean).collect();
        let mean = mean_of(&x);
        let error = if x.len() > 1 {
            (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (r - 1.0)).sqrt() / r.sqrt()
        } else {
            f64::NAN
        };
        Estimate { mean, error }
    });
    Ok(Replicated {
        block,
        across,
        replicas: summaries.len(),
    })
}

/// Replicated sweeps combined point by point: `sweeps[k][p]` is replica k's summary at point p;
/// point p's [`Replicated`] combines every replica's p-th summary.
pub fn replicated_sweeps<S: AsRef<[ShearSummary]>>(
    sweeps: &[S],
    points: usize,
) -> Result<Vec<Replicated>, SimError> {
    (0..points)
        .map(|p| {
            let point: Vec<ShearSummary> = sweeps
                .iter()
                .filter_map(|s| s.as_ref().get(p).cloned())
                .collect();
            replicated(&point)
        })
        .collect()
}

/// One summary from the replicas' (not empty): each estimate by `combine`, other numbers
/// averaged, `particles` the first's, `steps` the total. Every field is named, so that a field
/// added to the summary cannot be left out here.
fn merged(summaries: &[ShearSummary], combine: impl Fn(&[Estimate]) -> Estimate) -> ShearSummary {
    let estimate = |get: fn(&ShearSummary) -> Estimate| {
        combine(&summaries.iter().map(get).collect::<Vec<_>>())
    };
    let average = |get: fn(&ShearSummary) -> f64| {
        summaries.iter().map(get).sum::<f64>() / summaries.len() as f64
    };
    ShearSummary {
        inertial_number: estimate(|s| s.inertial_number),
        pressure: estimate(|s| s.pressure),
        mean_stress: estimate(|s| s.mean_stress),
        inertial_number_mean_stress: estimate(|s| s.inertial_number_mean_stress),
        solid_fraction: estimate(|s| s.solid_fraction),
        coordination: estimate(|s| s.coordination),
        coordination_nonrattler: estimate(|s| s.coordination_nonrattler),
        beta: estimate(|s| s.beta),
        velocity_profile_slope: estimate(|s| s.velocity_profile_slope),
        mu_eq7_contact: estimate(|s| s.mu_eq7_contact),
        mu_eq7_total: estimate(|s| s.mu_eq7_total),
        mu_eq7_mean_stress: estimate(|s| s.mu_eq7_mean_stress),
        mu_eq5: estimate(|s| s.mu_eq5),
        mu_eq5_minus_eq7: estimate(|s| s.mu_eq5_minus_eq7),
        mu_pressure_control: estimate(|s| s.mu_pressure_control),
        mu_unexplained: estimate(|s| s.mu_unexplained),
        mu_kinetic: estimate(|s| s.mu_kinetic),
        mu_stiffness: estimate(|s| s.mu_stiffness),
        mu_n: estimate(|s| s.mu_n),
        mu_s: estimate(|s| s.mu_s),
        gamma_tilde: estimate(|s| s.gamma_tilde),
        gamma_n_per_contact: estimate(|s| s.gamma_n_per_contact),
        gamma_s_per_contact: estimate(|s| s.gamma_s_per_contact),
        kinetic_per_grain: estimate(|s| s.kinetic_per_grain),
        elastic_per_contact: estimate(|s| s.elastic_per_contact),
        shear_rate: average(|s| s.shear_rate),
        particles: summaries.first().map_or(0, |s| s.particles),
        strain: average(|s| s.strain),
        transient_strain: average(|s| s.transient_strain),
        steps: summaries.iter().map(|s| s.steps).sum(),
        particle_steps_per_second: average(|s| s.particle_steps_per_second),
        energy_residual_fraction: average(|s| s.energy_residual_fraction),
    }
}

/// The summaries of `R >= 1` replicas as one flat JSON object. For each estimated quantity
/// `KEY`: `KEY`, the mean over the replicas; `KEY_err`, the block error of that mean;
/// `KEY_replica_err`, the standard error across the replicas (null for one replica)
/// ([`replicated`]). `replicas` is R, and `mu_eq7_total_replica_chi2` is
/// `sum (x_i - mean)^2 / e_i^2` over the replicas' Eq. 7 friction, chi-squared with `R - 1`
/// degrees of freedom where the block errors are right.
pub fn combine(summaries: &[ShearSummary]) -> Result<serde_json::Value, SimError> {
    let combined = replicated(summaries)?;
    let mut out = flat_json(&combined.block)
        .as_object()
        .cloned()
        .unwrap_or_default();
    add_replica_errors(&mut out, &combined.across, summaries.len());
    let mean = combined.block.mu_eq7_total.mean;
    let chi2 = if summaries.len() > 1 {
        summaries
            .iter()
            .map(|s| ((s.mu_eq7_total.mean - mean) / s.mu_eq7_total.error).powi(2))
            .sum::<f64>()
    } else {
        f64::NAN
    };
    out.insert("mu_eq7_total_replica_chi2".into(), number(chi2));
    Ok(serde_json::Value::Object(out))
}

/// Beside each `KEY_err` of a flat summary (`flat_json`), `KEY_replica_err` from `across`'s
/// errors; and `replicas`.
pub fn add_replica_errors(
    flat: &mut serde_json::Map<String, serde_json::Value>,
    across: &ShearSummary,
    replicas: usize,
) {
    let spread = flat_json(across);
    let keys: Vec<String> = flat.keys().cloned().collect();
    for key in keys {
        if let Some(base) = key.strip_suffix("_err")
            && flat.contains_key(base)
        {
            let e = spread.get(&key).cloned().unwrap_or(serde_json::Value::Null);
            flat.insert(format!("{base}_replica_err"), e);
        }
    }
    flat.insert("replicas".into(), replicas.into());
}

/// A JSON number, or null where it is not finite.
fn number(x: f64) -> serde_json::Value {
    if x.is_finite() {
        x.into()
    } else {
        serde_json::Value::Null
    }
}
