//! The transient's analysis (docs/physics.md §2, Eqs. 6, 10 and 11): the recorded windows of
//! `granular_sim::protocol::transient::record`, with beta fitted by Eq. 10 and the stored-energy term by
//! Eq. 11 (its derivative taken analytically) before they enter Eq. 6,
//!
//! `mu = mu_ss + mu_t + beta`,
//!
//! compared with Eq. 7 window by window. As in the paper's Appendix A, `mu_ss` is used as
//! measured.

use crate::Error;
use granular_fit::models::{Eq10, Eq11, StartingValues};
use granular_fit::{FitOptions, FitReport, fit};
use granular_sim::presets::Preset;
use granular_sim::protocol::transient::{TransientRecord, TransientRun, WindowMeasurement, record};
use serde::Serialize;

/// One time window after the step: what the layer measured and the terms of Eq. 6.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Window {
    /// Time since the step (window middle).
    pub time: f64,
    /// Gap between the walls (window end).
    pub gap: f64,
    /// Local inertial number of the layer.
    pub inertial_number: f64,
    /// Layer `sigma_yy`.
    pub pressure: f64,
    /// Layer solid fraction.
    pub solid_fraction: f64,
    /// Layer coordination.
    pub coordination: f64,
    /// `<U_c>`.
    pub elastic_per_contact: f64,
    /// `<T_p>`.
    pub kinetic_per_grain: f64,
    /// `<Gamma_c>`.
    pub gamma_per_contact: f64,
    /// `Gamma~` of the layer.
    pub gamma_tilde: f64,
    /// Eq. 7, total stress.
    pub mu_eq7_total: f64,
    /// Eq. 7, contact stress.
    pub mu_eq7_contact: f64,
    /// `mu_ss`, the first term of Eq. 6 (Eq. 5's form).
    pub mu_ss: f64,
    /// `Z phi <U_c> + 2 phi <T_p>`, measured.
    pub stored_term: f64,
    /// Its Eq. 11 fit.
    pub stored_term_fit: f64,
    /// `mu_t`, from the fit's analytic derivative.
    pub mu_t: f64,
    /// `beta`, measured from the gap over the window: `d ln H / dt / gammadot`.
    pub beta: f64,
    /// Its Eq. 10 fit.
    pub beta_fit: f64,
    /// Eq. 6: `mu_ss + mu_t + beta_fit`.
    pub mu_eq6: f64,
}

impl Window {
    /// The measured window, its fitted terms not yet known (NaN).
    fn measured(w: &WindowMeasurement) -> Self {
        Self {
            time: w.time,
            gap: w.gap,
            inertial_number: w.inertial_number,
            pressure: w.pressure,
            solid_fraction: w.solid_fraction,
            coordination: w.coordination,
            elastic_per_contact: w.elastic_per_contact,
            kinetic_per_grain: w.kinetic_per_grain,
            gamma_per_contact: w.gamma_per_contact,
            gamma_tilde: w.gamma_tilde,
            mu_eq7_total: w.mu_eq7_total,
            mu_eq7_contact: w.mu_eq7_contact,
            mu_ss: w.mu_ss,
            stored_term: w.stored_term,
            stored_term_fit: f64::NAN,
            mu_t: f64::NAN,
            beta: w.beta,
            beta_fit: f64::NAN,
            mu_eq6: f64::NAN,
        }
    }
}

/// What a transient gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientReport {
    /// The run.
    pub run: TransientRun,
    /// Grains that flow.
    pub flowing_grains: usize,
    /// Wall grains.
    pub wall_grains: usize,
    /// Strain of the pre-shear (until steady).
    pub preshear_strain: f64,
    /// Wall speed before and after the step.
    pub wall_speed: (f64, f64),
    /// The windows.
    pub windows: Vec<Window>,
    /// Eq. 10 fit of beta.
    pub beta_fit: Option<FitReport>,
    /// Eq. 11 fit of the stored-energy term.
    pub stored_fit: Option<FitReport>,
    /// Why a fit failed, if one did.
    pub fit_errors: Vec<String>,
    /// Mean of `mu_eq6 - mu_eq7_total` over the windows.
    pub mean_difference: f64,
    /// Standard deviation of `mu_eq7_total` about a running mean of five windows (its scatter).
    pub eq7_scatter: f64,
    /// Standard deviation of `mu_eq6 - mu_eq7_total` over the windows.
    pub difference_scatter: f64,
    /// Standard error of `mean_difference` from the means of [`DIFFERENCE_BATCHES`] batches of
    /// consecutive windows: neighbouring windows are correlated, so `scatter / sqrt(windows)`
    /// would understate it.
    pub difference_error: f64,
    /// Number of batches `difference_error` comes from.
    pub difference_batches: usize,
    /// Largest `|mu_t|` over the windows.
    pub largest_mu_t: f64,
    /// Mean `mu_ss` over the last quarter of the windows (the new steady state).
    pub final_mu_ss: f64,
    /// Ledger residual over the record, as a fraction of the dissipation.
    pub energy_residual_fraction: f64,
    /// Steps of the whole run.
    pub steps: u64,
}

/// Batches of consecutive windows for [`TransientReport::difference_error`].
pub const DIFFERENCE_BATCHES: usize = 8;

impl TransientReport {
    /// Finding 7's bound on `|mean_difference|`: the two-sided 99% Student-t quantile with
    /// `difference_batches - 1` degrees of freedom times `difference_error`.
    pub fn tracking_bound(&self) -> f64 {
        let dof = (self.difference_batches.max(2) - 1) as f64;
        granular_fit::stats::student_t_quantile(0.995, dof) * self.difference_error
    }

    /// Finding 7's first claim: Eq. 6 tracks Eq. 7, their mean difference within
    /// [`TransientReport::tracking_bound`].
    pub fn tracks(&self) -> bool {
        self.mean_difference.abs() <= self.tracking_bound()
    }
}

/// Standard error of the mean of a correlated series: the standard deviation of the means of
/// `batches` runs of consecutive values (the last run takes the remainder), over
/// `sqrt(batches)`. NaN with fewer values than two batches need.
pub fn batch_mean_error(values: &[f64], batches: usize) -> f64 {
    if batches < 2 || values.len() < batches {
        return f64::NAN;
    }
    let size = values.len() / batches;
    let means: Vec<f64> = (0..batches)
        .map(|b| {
            let end = if b + 1 == batches {
                values.len()
            } else {
                (b + 1) * size
            };
            let run = &values[b * size..end];
            run.iter().sum::<f64>() / run.len() as f64
        })
        .collect();
    let mean = means.iter().sum::<f64>() / batches as f64;
    let variance = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (batches as f64 - 1.0);
    (variance / batches as f64).sqrt()
}

/// Standard deviation of a series about its running mean over `width` points (NaN with fewer
/// than `width + 2` points).
pub fn running_scatter(values: &[f64], width: usize) -> f64 {
    let n = values.len();
    if n < width + 2 {
        return f64::NAN;
    }
    let half = width / 2;
    let deviations: Vec<f64> = (half..n - half)
        .map(|k| {
            let mean = values[k - half..=k + half].iter().sum::<f64>() / width as f64;
            values[k] - mean
        })
        .collect();
    let m = deviations.len() as f64;
    // The deviation from a running mean of `width` points has variance sigma^2 (1 - 1/width).
    (deviations.iter().map(|d| d * d).sum::<f64>() / m / (1.0 - 1.0 / width as f64)).sqrt()
}

/// Run the transient with the preset's grains and analyse it.
pub fn transient(preset: &Preset, run: &TransientRun) -> Result<TransientReport, Error> {
    analyse(&record(preset, run)?)
}

/// Fit Eqs. 10 and 11 to a record and form Eq. 6 in every window. A fit that fails leaves its
/// term as measured (beta) or zero (`mu_t`), and says why in `fit_errors`.
pub fn analyse(record: &TransientRecord) -> Result<TransientReport, Error> {
    if record.windows.len() < 2 {
        return Err(Error::Invalid(format!(
            "{} windows: the analysis needs at least 2",
            record.windows.len()
        )));
    }
    let mut windows: Vec<Window> = record.windows.iter().map(Window::measured).collect();
    let times: Vec<f64> = windows.iter().map(|w| w.time).collect();
    let mut fit_errors = Vec::new();
    let options = FitOptions::default();
    let beta: Vec<f64> = windows.iter().map(|w| w.beta).collect();
    let beta_fit = Eq10
        .start(&times, &beta)
        .and_then(|start| fit(Eq10, times.clone(), 1, beta.clone(), &start, options))
        .map_err(|e| fit_errors.push(format!("Eq. 10 fit of beta: {e}")))
        .ok();
    let stored: Vec<f64> = windows.iter().map(|w| w.stored_term).collect();
    let stored_fit = Eq11
        .start(&times, &stored)
        .and_then(|start| fit(Eq11, times.clone(), 1, stored.clone(), &start, options))
        .map_err(|e| fit_errors.push(format!("Eq. 11 fit of the stored-energy term: {e}")))
        .ok();
    for w in &mut windows {
        let t = w.time;
        w.beta_fit = beta_fit.as_ref().map_or(w.beta, |f| {
            let p = f.values();
            p[0] * (t / p[1]) * (1.0 - t / p[1]).exp()
        });
        match &stored_fit {
            Some(f) => {
                let p = f.values();
                w.stored_term_fit = Eq11::value(t, p[0], p[1], p[2]);
                w.mu_t = Eq11::rate(t, p[0], p[1], p[2]) / (w.inertial_number * w.gamma_tilde);
            }
            None => w.mu_t = 0.0,
        }
        w.mu_eq6 = w.mu_ss + w.mu_t + w.beta_fit;
    }
    let n = windows.len() as f64;
    let differences: Vec<f64> = windows.iter().map(|w| w.mu_eq6 - w.mu_eq7_total).collect();
    let mean_difference = differences.iter().sum::<f64>() / n;
    let difference_scatter = (differences
        .iter()
        .map(|d| (d - mean_difference).powi(2))
        .sum::<f64>()
        / (n - 1.0))
        .sqrt();
    let difference_batches = DIFFERENCE_BATCHES.min(differences.len() / 2).max(2);
    let difference_error = batch_mean_error(&differences, difference_batches);
    let eq7: Vec<f64> = windows.iter().map(|w| w.mu_eq7_total).collect();
    let eq7_scatter = running_scatter(&eq7, 5);
    let last = &windows[windows.len() * 3 / 4..];
    let final_mu_ss = last.iter().map(|w| w.mu_ss).sum::<f64>() / last.len() as f64;
    Ok(TransientReport {
        run: record.run,
        flowing_grains: record.flowing_grains,
        wall_grains: record.wall_grains,
        preshear_strain: record.preshear_strain,
        wall_speed: record.wall_speed,
        largest_mu_t: windows.iter().map(|w| w.mu_t.abs()).fold(0.0, f64::max),
        windows,
        beta_fit,
        stored_fit,
        fit_errors,
        mean_difference,
        eq7_scatter,
        difference_scatter,
        difference_error,
        difference_batches,
        final_mu_ss,
        energy_residual_fraction: record.energy_residual_fraction,
        steps: record.steps,
    })
}

#[cfg(test)]
mod tests {
    use super::batch_mean_error;

    /// Batch means 1, 2, 3, 4: standard deviation sqrt(5/3), error sqrt(5/3) / 2 = 0.645497.
    /// The last batch takes the remainder; too few values give NaN.
    #[test]
    fn batch_mean_error_is_the_error_of_the_batch_means() {
        let values = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0];
        assert!((batch_mean_error(&values, 4) - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        let uneven = [1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 4.0];
        assert!((batch_mean_error(&uneven, 4) - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
        assert!(batch_mean_error(&values[..3], 4).is_nan());
        assert!(batch_mean_error(&values, 1).is_nan());
    }
}
