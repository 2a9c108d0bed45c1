//! The transient of the paper's section 3.3 and Fig. 4 (docs/physics.md §2, Eq. 6): DS1 grains
//! between rough walls under the confining pressure, pre-sheared at a slow rate to steady state,
//! then the walls stepped to a fast rate; the middle layer is recorded at fine time resolution.
//!
//! This module records the windows ([`record`]): each window's Eq. 7, `mu_ss` (Eq. 5's form),
//! the stored-energy term `Z phi <U_c> + 2 phi <T_p>` and beta from the gap. The fits of Eqs. 10
//! and 11 that turn the record into Eq. 6 are the analysis's (`verification::transient`).

use crate::SimError;
use crate::measure::layers::{LayerSample, middle};
use crate::measure::summary::ShearSummary;
use crate::presets::Preset;
use crate::protocol::prepare::{equivalent_diameter, prepare};
use crate::simulation::Simulation;
use granular_core::{DampingModel, NormalModel, TangentialModel};
use serde::Serialize;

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

    /// Check every value against its limit.
    pub fn validate(&self) -> Result<(), SimError> {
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
        for (name, value) in [
            ("--damping", self.global_damping),
            ("--wall-drag", self.wall_drag),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::Invalid(format!(
                    "{name} = {value}: a damping rate must be finite and >= 0"
                )));
            }
        }
        if !(self.dt_fraction.is_finite() && self.dt_fraction > 0.0 && self.dt_fraction <= 0.1) {
            return Err(SimError::Invalid(format!(
                "dt fraction {} must lie in (0, 0.1]",
                self.dt_fraction
            )));
        }
        crate::limits::check_particles(self.particles, crate::limits::available_memory())?;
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

/// One time window after the step, averaged over its samples: what the layer measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowMeasurement {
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
    /// `beta`, measured from the gap over the window: `d ln H / dt / gammadot`.
    pub beta: f64,
}

/// What a transient records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransientRecord {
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
    /// The windows, in time order.
    pub windows: Vec<WindowMeasurement>,
    /// Ledger residual over the record, as a fraction of the dissipation.
    pub energy_residual_fraction: f64,
    /// Steps of the whole run.
    pub steps: u64,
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
    let Some(walls) = sim.walls() else {
        return f64::NAN;
    };
    let (fx, fy) = sim
        .grains()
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
    let chunk = (0.25 / (sim.shear_rate() * sim.dt())).ceil() as u64;
    let (mut mu, mut gap) = (Vec::new(), Vec::new());
    let mut strain = 0.0;
    while strain < limit {
        let (mut m, mut h, mut samples) = (0.0, 0.0, 0.0);
        for s in 0..chunk {
            sim.step()?;
            if s % 20 == 0 {
                m += wall_friction(sim);
                h += sim.walls().map_or(f64::NAN, |w| w.gap());
                samples += 1.0;
            }
        }
        strain += 0.25;
        mu.push(m / samples);
        gap.push(h / samples);
        let last = mu.len().saturating_sub(4);
        if strain >= least
            && mu.len() >= 4
            && crate::protocol::shear::steady(&mu[last..])
            && crate::protocol::shear::steady(&gap[last..])
        {
            break;
        }
    }
    Ok(strain)
}

/// Run the transient with the preset's grains and record its windows.
pub fn record(preset: &Preset, run: &TransientRun) -> Result<TransientRecord, SimError> {
    run.validate()?;
    let mut sim = prepare(preset, run.particles, run.seed, run.dt_fraction)?;
    let thickness = preset.large_diameter;
    let d = equivalent_diameter(&sim);
    let rho = preset.density;
    // Wall speed for a nominal I across the gap: V = I H sqrt(P / rho) / d, P = 1.
    let gap = sim.cell().length.y - 2.0 * thickness;
    let speed = |inertial: f64| inertial * gap / d / rho.sqrt();
    sim.attach_walls(thickness, speed(run.from), 1.0)?;
    sim.set_global_damping(run.global_damping)?;
    sim.set_wall_drag(run.wall_drag)?;
    let preshear = settle_walls(
        &mut sim,
        run.preshear_strain,
        10.0 * run.preshear_strain.max(1.0),
    )?;
    let fast = speed(run.to);
    sim.set_wall_speed(fast)?;
    sim.open_ledger();
    sim.restart_sliding_dissipation();
    let duration = run.strain * gap / fast;
    let steps = (duration / sim.dt()).ceil() as u64;
    let per_window = (steps / run.windows as u64).max(1);
    // Dissipation is sampled, not integrated: every other step keeps its noise low.
    let sample_every = 2.min(per_window);
    let mut windows = Vec::with_capacity(run.windows);
    let start_time = sim.time();
    let mut gap_before = sim.walls().map_or(f64::NAN, |w| w.gap());
    for _ in 0..run.windows {
        let window_start = sim.time();
        let mut samples = Vec::new();
        for s in 0..per_window {
            // Per-contact records only for the steps that are sampled.
            sim.set_record_contacts(s % sample_every == 0);
            sim.step()?;
            if s % sample_every == 0 {
                samples.push(middle(&sim, run.layer_fraction)?);
            }
        }
        let layer = average(&samples);
        let gap_after = sim.walls().map_or(f64::NAN, |w| w.gap());
        let length = sim.time() - window_start;
        windows.push(WindowMeasurement {
            time: 0.5 * (window_start + sim.time()) - start_time,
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
            beta: (gap_after / gap_before).ln() / length / layer.shear_rate,
        });
        gap_before = gap_after;
    }
    let walls = sim
        .walls()
        .ok_or_else(|| SimError::Invalid("walls lost".into()))?;
    Ok(TransientRecord {
        run: *run,
        flowing_grains: walls.free,
        wall_grains: sim.grains().len() - walls.free,
        preshear_strain: preshear,
        wall_speed: (speed(run.from), fast),
        windows,
        energy_residual_fraction: sim.residual_fraction(),
        steps: sim.steps(),
    })
}

/// Steady shear between rough walls at a nominal `run.inertial` across the gap: prepared as for
/// the transient, sheared until [`settle_walls`] finds no drift (after `run.transient_strain`),
/// then measured in the middle layer (`layer_fraction` of the gap) over `run.strain` in
/// `run.blocks` blocks. `beta` is the rate of change of the gap.
pub fn shear_walls(
    preset: &Preset,
    run: &crate::protocol::shear::ShearRun,
    layer_fraction: f64,
    wall_drag: f64,
) -> Result<(ShearSummary, Vec<crate::measure::summary::ProfileRow>), SimError> {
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
    let gap = sim.cell().length.y - 2.0 * thickness;
    sim.attach_walls(thickness, run.inertial * gap / d / rho.sqrt(), 1.0)?;
    sim.set_wall_drag(wall_drag)?;
    let settling = settle_walls(
        &mut sim,
        run.transient_strain,
        10.0 * run.transient_strain.max(1.0),
    )?;
    sim.open_ledger();
    let started = std::time::Instant::now();
    let steps_before = sim.steps();
    let per_block =
        ((run.strain / run.blocks as f64) / (sim.shear_rate() * sim.dt())).ceil() as u64;
    let sample_every = (per_block / 100).max(1);
    let mut rows: Vec<crate::measure::summary::BlockRow> = Vec::new();
    let mut profile = vec![
        crate::measure::summary::ProfileRow::default();
        crate::measure::summary::PROFILE_LAYERS
    ];
    for _ in 0..run.blocks {
        let (time, gap_before) = (sim.time(), sim.walls().map_or(f64::NAN, |w| w.gap()));
        let mut samples = Vec::new();
        let mut rattler_free = 0.0;
        for s in 0..per_block {
            sim.set_record_contacts(s % sample_every == 0);
            sim.step()?;
            if s % sample_every == 0 {
                samples.push(middle(&sim, layer_fraction)?);
                rattler_free += sim.coordination_without_rattlers();
                for (row, layer) in profile.iter_mut().zip(crate::measure::layers::profile(
                    &sim,
                    crate::measure::summary::PROFILE_LAYERS,
                )?) {
                    row.add(&layer);
                }
            }
        }
        let layer = average(&samples);
        let gap_after = sim.walls().map_or(f64::NAN, |w| w.gap());
        let (inertial, gamma_tilde) = (layer.inertial(d, rho), layer.gamma_tilde(d, rho));
        let scale = layer.coordination() * layer.solid_fraction() / inertial / gamma_tilde;
        let viscous = (layer.dissipation - layer.sliding) / layer.contacts;
        let sliding = layer.sliding / layer.contacts;
        rows.push(crate::measure::summary::BlockRow {
            inertial_number: inertial,
            pressure: layer.pressure(),
            solid_fraction: layer.solid_fraction(),
            coordination: layer.coordination(),
            mu_eq7_contact: layer.mu_contact(),
            mu_eq7_total: layer.mu_total(),
            mu_eq5: layer.mu_eq5(d, rho),
            mu_n: scale * viscous,
            mu_s: scale * sliding,
            gamma_tilde,
            gamma_n_per_contact: viscous,
            gamma_s_per_contact: sliding,
            kinetic_per_grain: layer.kinetic_per_grain(),
            elastic_per_contact: layer.elastic_per_contact(),
            coordination_nonrattler: rattler_free / samples.len() as f64,
            beta: (gap_after / gap_before).ln() / ((sim.time() - time) * layer.shear_rate),
            velocity_profile_slope: layer.shear_rate,
            mu_stiffness: scale * layer.stiffness / layer.contacts,
            mu_eq5_minus_eq7: layer.mu_eq5(d, rho) - layer.mu_total(),
            mu_kinetic: layer.mu_total() - layer.mu_contact(),
            mu_pressure_control: 0.0,
            mu_unexplained: f64::NAN,
        });
    }
    let elapsed = started.elapsed().as_secs_f64();
    let summary = crate::measure::summary::summary_from_blocks(
        &rows,
        sim.shear_rate(),
        run.strain,
        settling,
        sim.steps(),
        (sim.steps() - steps_before) as f64 * sim.grains().len() as f64 / elapsed.max(1e-9),
        sim.residual_fraction(),
    );
    Ok((
        summary,
        profile
            .iter()
            .map(crate::measure::summary::ProfileRow::mean)
            .collect(),
    ))
}
