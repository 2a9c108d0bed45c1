//! The transient of the paper's section 3.3 and Fig. 4: DS1 grains between rough walls under
//! the confining pressure, pre-sheared at a slow rate to steady state, then the walls stepped to
//! a fast rate; the middle layer is recorded at fine time resolution and Eq. 6,
//!
//! `mu = (Z phi / I) <Gamma_c> / Gamma~ + (1 / (I Gamma~)) d/dt (Z phi <U_c> + 2 phi <T_p>) + beta`
//! `   = mu_ss + mu_t + beta`,
//!
//! is compared with Eq. 7. As in the paper's Appendix A, beta is fitted by Eq. 10 and the
//! stored-energy term by Eq. 11 (its derivative taken analytically) before they enter Eq. 6;
//! `mu_ss` is used as measured.

use crate::SimError;
use crate::layers::{LayerSample, middle};
use crate::plot::{Axes, Mark, Series, plot};
use crate::presets::Preset;
use crate::shear::{ShearSummary, equivalent_diameter, prepare};
use crate::simulation::Simulation;
use granular_core::{DampingModel, NormalModel, TangentialModel};
use granular_fit::models::{Eq10, Eq11, StartingValues};
use granular_fit::{FitOptions, FitReport, fit};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// A transient run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TransientRun {
    /// Number of grains (flowing and wall grains together).
    pub particles: usize,
    /// Inertial number of the pre-shear.
    pub from: f64,
    /// Inertial number after the step.
    pub to: f64,
    /// Least strain of the pre-shear (then on until steady, up to ten times as much).
    pub preshear_strain: f64,
    /// Strain recorded after the step (at the nominal fast rate).
    pub strain: f64,
    /// Packing seed.
    pub seed: u64,
    /// Time step as a fraction of the contact time at the confining pressure.
    pub dt_fraction: f64,
    /// Thickness of the middle layer, as a fraction of the gap.
    pub layer_fraction: f64,
    /// Global damping rate (1/time), on the grains' velocities relative to the wall profile and
    /// on the top wall's vertical motion.
    pub global_damping: f64,
    /// Drag rate on the top wall's vertical motion (1/time).
    pub wall_drag: f64,
    /// Time windows the record is averaged into.
    pub windows: usize,
}

impl TransientRun {
    /// The paper's step, I = 0.001 to 0.5, at `particles` grains.
    pub fn paper(particles: usize) -> Self {
        Self {
            particles,
            from: 0.001,
            to: 0.5,
            preshear_strain: 1.0,
            strain: 4.0,
            seed: 1,
            dt_fraction: 0.02,
            layer_fraction: 0.3,
            global_damping: 0.05,
            wall_drag: 1.0,
            windows: 80,
        }
    }

    fn validate(&self) -> Result<(), SimError> {
        for (name, value) in [
            ("--from", self.from),
            ("--to", self.to),
            ("strain", self.strain),
            ("preshear strain", self.preshear_strain),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} = {value} must be positive"
                )));
            }
        }
        if !(self.layer_fraction > 0.0 && self.layer_fraction <= 1.0) {
            return Err(SimError::Invalid(format!(
                "layer fraction {} must lie in (0, 1]",
                self.layer_fraction
            )));
        }
        if self.windows < 8 {
            return Err(SimError::Invalid(format!(
                "{} windows: at least 8 are needed for the fits",
                self.windows
            )));
        }
        Ok(())
    }
}

/// One time window after the step, averaged over its samples.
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

/// What a transient gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientReport {
    /// The run.
    pub run: TransientRun,
    /// Grains that flow, and wall grains.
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
    /// consecutive windows: neighbouring windows are correlated (lag-1 autocorrelation 0.37 and
    /// 0.45 in two realisations of the quick reproduction), so `scatter / sqrt(windows)` would
    /// understate it (0.0118 and 0.0128 there, against 0.0230 and 0.0298 by batches).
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
    /// `difference_batches - 1` degrees of freedom times `difference_error` (3.50 errors for 8
    /// batches).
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

fn average(samples: &[LayerSample]) -> LayerSample {
    let n = samples.len() as f64;
    let mut mean = LayerSample::default();
    for s in samples {
        mean.bottom += s.bottom / n;
        mean.top += s.top / n;
        mean.volume += s.volume / n;
        mean.contact_stress += s.contact_stress / n;
        mean.kinetic_stress += s.kinetic_stress / n;
        mean.grains += s.grains / n;
        mean.contacts += s.contacts / n;
        mean.solid_volume += s.solid_volume / n;
        mean.shear_rate += s.shear_rate / n;
        mean.velocity += s.velocity / n;
        mean.elastic += s.elastic / n;
        mean.kinetic += s.kinetic / n;
        mean.dissipation += s.dissipation / n;
        mean.sliding += s.sliding / n;
        mean.stiffness += s.stiffness / n;
    }
    mean
}

/// `-F_x / F_y` of the grains on the top wall.
fn wall_friction<N: NormalModel, D: DampingModel, T: TangentialModel>(
    sim: &Simulation<N, D, T>,
) -> f64 {
    let Some(walls) = sim.walls else {
        return f64::NAN;
    };
    let (fx, fy) = sim
        .grains
        .position
        .iter()
        .enumerate()
        .skip(walls.top_start)
        .fold((0.0, 0.0), |(x, y), (i, _)| {
            let f = sim.force(i);
            (x + f.x, y + f.y)
        });
    -fx / fy
}

/// Shear between the walls in chunks of 0.25 strain until the last four chunk means of the top
/// wall's friction and of the gap show no significant drift, after `least` strain, or until
/// `limit` strain. Returns the strain sheared.
pub fn settle_walls<N: NormalModel, D: DampingModel, T: TangentialModel>(
    sim: &mut Simulation<N, D, T>,
    least: f64,
    limit: f64,
) -> Result<f64, SimError> {
    let chunk = (0.25 / (sim.shear_rate() * sim.dt)).ceil() as u64;
    let (mut mu, mut gap) = (Vec::new(), Vec::new());
    let mut strain = 0.0;
    while strain < limit {
        let (mut m, mut h, mut samples) = (0.0, 0.0, 0.0);
        for s in 0..chunk {
            sim.step()?;
            if s % 20 == 0 {
                m += wall_friction(sim);
                h += sim.walls.map_or(f64::NAN, |w| w.gap());
                samples += 1.0;
            }
        }
        strain += 0.25;
        mu.push(m / samples);
        gap.push(h / samples);
        let last = mu.len().saturating_sub(4);
        if strain >= least
            && mu.len() >= 4
            && crate::shear::steady(&mu[last..])
            && crate::shear::steady(&gap[last..])
        {
            break;
        }
    }
    Ok(strain)
}

/// Run the transient with the preset's grains.
pub fn transient(preset: &Preset, run: &TransientRun) -> Result<TransientReport, SimError> {
    run.validate()?;
    let mut sim = prepare(preset, run.particles, run.seed, run.dt_fraction)?;
    let thickness = preset.large_diameter;
    let d = equivalent_diameter(&sim);
    let rho = preset.density;
    // Wall speed for a nominal I across the gap: V = I H sqrt(P / rho) / d, P = 1.
    let gap = sim.cell.length.y - 2.0 * thickness;
    let speed = |inertial: f64| inertial * gap / d / rho.sqrt();
    sim.attach_walls(thickness, speed(run.from), 1.0)?;
    sim.global_damping = run.global_damping;
    if let Some(walls) = &mut sim.walls {
        walls.drag = run.wall_drag;
    }
    let preshear = settle_walls(
        &mut sim,
        run.preshear_strain,
        10.0 * run.preshear_strain.max(1.0),
    )?;
    let fast = speed(run.to);
    sim.set_wall_speed(fast)?;
    sim.open_ledger();
    sim.sliding_dissipation = 0.0;
    let duration = run.strain * gap / fast;
    let steps = (duration / sim.dt).ceil() as u64;
    let per_window = (steps / run.windows as u64).max(1);
    // Dissipation is sampled, not integrated: every other step keeps its noise low.
    let sample_every = 2.min(per_window);
    let mut windows = Vec::with_capacity(run.windows);
    let start_time = sim.time;
    let mut gap_before = sim.walls.map_or(f64::NAN, |w| w.gap());
    for _ in 0..run.windows {
        let window_start = sim.time;
        let mut samples = Vec::new();
        for s in 0..per_window {
            // Per-contact records only for the steps that are sampled.
            sim.record_contacts = s % sample_every == 0;
            sim.step()?;
            if s % sample_every == 0 {
                samples.push(middle(&sim, run.layer_fraction)?);
            }
        }
        let layer = average(&samples);
        let gap_after = sim.walls.map_or(f64::NAN, |w| w.gap());
        let length = sim.time - window_start;
        windows.push(Window {
            time: 0.5 * (window_start + sim.time) - start_time,
            gap: gap_after,
            inertial_number: layer.inertial(d, rho),
            pressure: layer.pressure(),
            solid_fraction: layer.solid_fraction(),
            coordination: layer.coordination(),
            elastic_per_contact: layer.elastic_per_contact(),
            kinetic_per_grain: layer.kinetic_per_grain(),
            gamma_per_contact: layer.dissipation_per_contact(),
            gamma_tilde: layer.gamma_tilde(d, rho),
            mu_eq7_total: layer.mu_total(),
            mu_eq7_contact: layer.mu_contact(),
            mu_ss: layer.mu_eq5(d, rho),
            stored_term: layer.stored_energy_term(),
            stored_term_fit: f64::NAN,
            mu_t: f64::NAN,
            beta: (gap_after / gap_before).ln() / length / layer.shear_rate,
            beta_fit: f64::NAN,
            mu_eq6: f64::NAN,
        });
        gap_before = gap_after;
    }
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
    let walls = sim
        .walls
        .ok_or_else(|| SimError::Invalid("walls lost".into()))?;
    Ok(TransientReport {
        run: *run,
        flowing_grains: walls.free,
        wall_grains: sim.grains.len() - walls.free,
        preshear_strain: preshear,
        wall_speed: (speed(run.from), fast),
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
        energy_residual_fraction: sim.residual_fraction(),
        steps: sim.steps,
    })
}

/// Standard deviation of a series about its running mean over `width` points.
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

/// Write `transient.csv`, `transient.json`, `fig4b.png` and `fig4c.png` into `out`; returns a
/// short table for the terminal.
pub fn write(report: &TransientReport, out: &Path) -> Result<String, SimError> {
    let output = |path: &Path, message: String| SimError::Output {
        path: path.display().to_string(),
        message,
    };
    std::fs::create_dir_all(out).map_err(|e| output(out, e.to_string()))?;
    let csv_path = out.join("transient.csv");
    let mut writer =
        csv::Writer::from_path(&csv_path).map_err(|e| output(&csv_path, e.to_string()))?;
    for w in &report.windows {
        writer
            .serialize(w)
            .map_err(|e| output(&csv_path, e.to_string()))?;
    }
    writer
        .flush()
        .map_err(|e| output(&csv_path, e.to_string()))?;
    let json_path = out.join("transient.json");
    let json =
        serde_json::to_string_pretty(report).map_err(|e| output(&json_path, e.to_string()))?;
    std::fs::write(&json_path, json + "\n").map_err(|e| output(&json_path, e.to_string()))?;
    let series = |label: &str, mark: Mark, value: fn(&Window) -> f64| Series {
        label: label.into(),
        points: report.windows.iter().map(|w| (w.time, value(w))).collect(),
        mark,
    };
    let axes = |title: &str, y: &str| Axes {
        title: title.into(),
        x_label: "time since the step".into(),
        y_label: y.into(),
        log_x: false,
        log_y: false,
    };
    plot(
        &out.join("fig4b.png"),
        &axes("Transient friction in the middle layer (Fig. 4b)", "mu"),
        &[
            series("Eq. 6", Mark::Line, |w| w.mu_eq6),
            series("Eq. 7 (total stress)", Mark::Dashed, |w| w.mu_eq7_total),
        ],
    )?;
    plot(
        &out.join("fig4c.png"),
        &axes("The three terms of Eq. 6 (Fig. 4c)", "term"),
        &[
            series("mu_ss", Mark::Line, |w| w.mu_ss),
            series("beta (Eq. 10 fit)", Mark::Dashed, |w| w.beta_fit),
            series("beta (measured)", Mark::Points, |w| w.beta),
            series("mu_t (Eq. 11 fit, derivative)", Mark::Line, |w| w.mu_t),
        ],
    )?;
    let mut table = String::new();
    let _ = writeln!(
        table,
        "# granular transient: I {} -> {}, {} flowing + {} wall grains, pre-shear strain {}",
        report.run.from,
        report.run.to,
        report.flowing_grains,
        report.wall_grains,
        report.preshear_strain
    );
    let _ = writeln!(
        table,
        "{:>8} {:>7} {:>7} {:>8} {:>8} {:>8} {:>9} {:>8}",
        "t", "I", "P", "mu_eq7", "mu_eq6", "mu_ss", "mu_t", "beta"
    );
    let stride = (report.windows.len() / 16).max(1);
    for w in report.windows.iter().step_by(stride) {
        let _ = writeln!(
            table,
            "{:>8.3} {:>7.3} {:>7.3} {:>8.4} {:>8.4} {:>8.4} {:>9.2e} {:>8.4}",
            w.time,
            w.inertial_number,
            w.pressure,
            w.mu_eq7_total,
            w.mu_eq6,
            w.mu_ss,
            w.mu_t,
            w.beta_fit
        );
    }
    let _ = writeln!(
        table,
        "mean(mu_eq6 - mu_eq7) = {:.4} (scatter {:.4}; Eq. 7 scatter {:.4}); max |mu_t| = {:.2e}; \
         energy residual {:.2e}",
        report.mean_difference,
        report.difference_scatter,
        report.eq7_scatter,
        report.largest_mu_t,
        report.energy_residual_fraction
    );
    for e in &report.fit_errors {
        let _ = writeln!(table, "fit failed: {e}");
    }
    Ok(table)
}

/// Steady shear between rough walls at a nominal `run.inertial` across the gap: prepared as for
/// the transient, sheared until [`settle_walls`] finds no drift (after `run.transient_strain`),
/// then measured in the middle layer (`layer_fraction` of the gap) over `run.strain` in
/// `run.blocks` blocks. `beta` is the rate of change of the gap.
pub fn shear_walls(
    preset: &Preset,
    run: &crate::shear::ShearRun,
    layer_fraction: f64,
    wall_drag: f64,
) -> Result<(ShearSummary, Vec<crate::shear::ProfileRow>), SimError> {
    if !(run.inertial.is_finite() && run.inertial > 0.0) {
        return Err(SimError::Invalid(format!(
            "inertial number I = {} must be positive",
            run.inertial
        )));
    }
    let mut sim = prepare(preset, run.particles, run.seed, run.dt_fraction)?;
    let thickness = preset.large_diameter;
    let d = equivalent_diameter(&sim);
    let rho = preset.density;
    let gap = sim.cell.length.y - 2.0 * thickness;
    sim.attach_walls(thickness, run.inertial * gap / d / rho.sqrt(), 1.0)?;
    if let Some(walls) = &mut sim.walls {
        walls.drag = wall_drag;
    }
    let settling = settle_walls(
        &mut sim,
        run.transient_strain,
        10.0 * run.transient_strain.max(1.0),
    )?;
    sim.open_ledger();
    let started = std::time::Instant::now();
    let steps_before = sim.steps;
    let per_block = ((run.strain / run.blocks as f64) / (sim.shear_rate() * sim.dt)).ceil() as u64;
    let sample_every = (per_block / 100).max(1);
    let mut rows: Vec<crate::shear::BlockRow> = Vec::new();
    let mut profile = vec![crate::shear::ProfileRow::default(); crate::shear::PROFILE_LAYERS];
    for _ in 0..run.blocks {
        let (time, gap_before) = (sim.time, sim.walls.map_or(f64::NAN, |w| w.gap()));
        let mut samples = Vec::new();
        let mut rattler_free = 0.0;
        for s in 0..per_block {
            sim.record_contacts = s % sample_every == 0;
            sim.step()?;
            if s % sample_every == 0 {
                samples.push(middle(&sim, layer_fraction)?);
                rattler_free += sim.coordination_without_rattlers();
                for (row, layer) in profile
                    .iter_mut()
                    .zip(crate::layers::profile(&sim, crate::shear::PROFILE_LAYERS)?)
                {
                    row.add(&layer);
                }
            }
        }
        let layer = average(&samples);
        let gap_after = sim.walls.map_or(f64::NAN, |w| w.gap());
        let (inertial, gamma_tilde) = (layer.inertial(d, rho), layer.gamma_tilde(d, rho));
        let scale = layer.coordination() * layer.solid_fraction() / inertial / gamma_tilde;
        let viscous = (layer.dissipation - layer.sliding) / layer.contacts;
        let sliding = layer.sliding / layer.contacts;
        rows.push([
            inertial,
            layer.pressure(),
            layer.solid_fraction(),
            layer.coordination(),
            layer.mu_contact(),
            layer.mu_total(),
            layer.mu_eq5(d, rho),
            scale * viscous,
            scale * sliding,
            gamma_tilde,
            viscous,
            sliding,
            layer.kinetic_per_grain(),
            layer.elastic_per_contact(),
            rattler_free / samples.len() as f64,
            (gap_after / gap_before).ln() / ((sim.time - time) * layer.shear_rate),
            layer.shear_rate,
            scale * layer.stiffness / layer.contacts,
            layer.mu_eq5(d, rho) - layer.mu_total(),
            layer.mu_total() - layer.mu_contact(),
            0.0,
            f64::NAN,
        ]);
    }
    let elapsed = started.elapsed().as_secs_f64();
    let summary = crate::shear::summary_from_blocks(
        &rows,
        sim.shear_rate(),
        run.strain,
        settling,
        sim.steps,
        (sim.steps - steps_before) as f64 * sim.grains.len() as f64 / elapsed.max(1e-9),
        sim.residual_fraction(),
    );
    Ok((
        summary,
        profile.iter().map(crate::shear::ProfileRow::mean).collect(),
    ))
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
