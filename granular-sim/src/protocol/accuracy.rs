//! `granular accuracy`: speed against error, for choosing the time step and the neighbour skin.
//!
//! Binary collisions: a head-on DS pair at `v = 0.1` (the grain speed of a shear at I = 0.1,
//! `v ~ I sqrt(P / rho)`), restitution against the core's RK4 reference impact, and the ledger
//! residual of an oblique impact (`v_t = v_n`, sliding then sticking).
//!
//! Shear: one steady DS1 state in a Lees-Edwards cell at I = 0.1 (the `granular shear` state at
//! the end of its transient at constant sigma_yy, histories kept), continued at constant volume
//! over the same strain at each dt (t_c/10 ... t_c/200, skin 0.1 d) and each skin (0.025 d ... 0.4 d, dt =
//! t_c/50): wall time per unit strain against the ledger residual over the run (a fraction of the
//! dissipation) and the change of mu and Z from the run at the smallest dt. mu and Z carry block
//! standard errors: a change below about twice them is noise, not time-step error.

use crate::SimError;
use crate::presets::Preset;
use crate::protocol::collide::{Collision, Partner, TimeStep, collide};
use crate::protocol::prepare::{contact_time, prepare};
use crate::protocol::shear::{ShearRun, ShearState, Stage};
use crate::simulation::Simulation;
use serde::Serialize;

/// The dt fractions of t_c the command runs.
pub const DT_FRACTIONS: [f64; 5] = [0.1, 0.05, 0.02, 0.01, 0.005];
/// The skins, in small diameters, it runs at dt = t_c/50.
pub const SKINS: [f64; 5] = [0.025, 0.05, 0.1, 0.2, 0.4];
/// The default dt fraction of the shear runs (`ShearRun::dt_fraction`).
pub const DEFAULT_DT_FRACTION: f64 = 0.02;
/// The default skin, in small diameters.
pub const DEFAULT_SKIN: f64 = 0.1;

/// One head-on and one oblique impact at one dt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionAccuracy {
    /// dt as a fraction of the elastic contact time.
    pub dt_fraction: f64,
    /// Restitution of the head-on impact.
    pub restitution: f64,
    /// The RK4 reference's.
    pub reference: f64,
    /// `restitution / reference - 1`.
    pub restitution_error: f64,
    /// Ledger residual of the oblique impact over its dissipation.
    pub oblique_residual_fraction: f64,
    /// Steps of the head-on contact.
    pub steps: usize,
}

/// One shear run at one (dt, skin).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShearAccuracy {
    /// dt as a fraction of the contact time at P = 1.
    pub dt_fraction: f64,
    /// Skin in small diameters.
    pub skin: f64,
    /// Steps taken over the strain.
    pub steps: u64,
    /// Wall seconds per unit strain.
    pub seconds_per_strain: f64,
    /// Grains times steps per wall second.
    pub particle_steps_per_second: f64,
    /// Neighbour-list builds per unit strain.
    pub builds_per_strain: f64,
    /// Ledger residual over the run, a fraction of the dissipation.
    pub energy_residual_fraction: f64,
    /// `-sigma_xy / sigma_yy` (total stress), mean over the run.
    pub mu: f64,
    /// Its block standard error.
    pub mu_err: f64,
    /// Coordination `2 N_c / N`, mean over the run.
    pub coordination: f64,
    /// Its block standard error.
    pub coordination_err: f64,
    /// `mu` less the smallest-dt run's.
    pub mu_change: f64,
    /// `coordination` less the smallest-dt run's.
    pub coordination_change: f64,
}

/// The collision table at each of `fractions`.
pub fn collisions(preset: &Preset, fractions: &[f64]) -> Result<Vec<CollisionAccuracy>, SimError> {
    let law = preset.law()?;
    let speed = 0.1;
    let mass = preset.density * core::f64::consts::PI * preset.small_diameter.powi(3) / 6.0;
    let reference = granular_core::restitution::normal_impact(
        &law,
        0.5 * mass,
        0.25 * preset.small_diameter,
        speed,
    )?
    .restitution;
    fractions
        .iter()
        .map(|&fraction| {
            let impact = |tangential_speed: f64| {
                collide(
                    law,
                    &Collision {
                        diameter_1: preset.small_diameter,
                        diameter_2: preset.small_diameter,
                        density: preset.density,
                        density_2: None,
                        partner: Partner::Sphere,
                        normal_speed: speed,
                        tangential_speed,
                        time_step: TimeStep::FractionOfContact(fraction),
                    },
                )
            };
            let head_on = impact(0.0)?;
            let oblique = impact(speed)?;
            Ok(CollisionAccuracy {
                dt_fraction: fraction,
                restitution: head_on.e_n,
                reference,
                restitution_error: head_on.e_n / reference - 1.0,
                oblique_residual_fraction: oblique.residual_fraction,
                steps: head_on.steps,
            })
        })
        .collect()
}

/// The steady state every shear run continues: `particles` grains of `preset` through the
/// transient of `granular shear` at I = 0.1 (dt = t_c/50, skin 0.1 d).
pub fn steady(preset: &Preset, particles: usize) -> Result<Simulation, SimError> {
    let mut sim = prepare(preset, particles, 1, DEFAULT_DT_FRACTION)?;
    let run = ShearRun {
        particles,
        inertial: 0.1,
        transient_strain: 1.0,
        strain: 1.0,
        blocks: 2,
        seed: 1,
        dt_fraction: DEFAULT_DT_FRACTION,
        max_steps: crate::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let mut state = ShearState::begin(&mut sim, &run, preset)?;
    while state.stage != Stage::Measuring {
        state.advance(&mut sim)?;
    }
    Ok(sim)
}

/// Blocks of the shear runs' means.
const BLOCKS: usize = 5;

/// Continue `base` over `strain` at `fraction` of t_c and `skin` small diameters.
fn shear_run(
    preset: &Preset,
    base: &Simulation,
    strain: f64,
    fraction: f64,
    skin: f64,
) -> Result<ShearAccuracy, SimError> {
    let mut sim = base.clone();
    sim.set_dt(fraction * contact_time(preset, 1.0))?;
    sim.set_skin(skin * preset.small_diameter)?;
    // Constant volume from the steady state on (as `granular bench`): under the pressure
    // control the residual falls with dt at a lower order than the integrator's (a known defect,
    // granular-sim/tests/engine/pressure_work.rs), which would hide the time-step error this command
    // measures.
    sim.set_pressure_control(None)?;
    sim.set_record_contacts(false);
    sim.open_ledger();
    let steps = (strain / (sim.cell().shear_rate * sim.dt())).ceil() as u64;
    let every = (steps / 500).max(1);
    let builds = sim.neighbor_builds();
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let started = std::time::Instant::now();
    for s in 0..steps {
        sim.step()?;
        if s % every == 0 {
            let stress = sim.stress();
            let coordination = 2.0 * sim.contact_sums().contacts as f64 / sim.grains().len() as f64;
            samples.push((-stress[(0, 1)] / stress[(1, 1)], coordination));
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    let (mu, mu_err) = block_mean(samples.iter().map(|s| s.0));
    let (coordination, coordination_err) = block_mean(samples.iter().map(|s| s.1));
    Ok(ShearAccuracy {
        dt_fraction: fraction,
        skin,
        steps,
        seconds_per_strain: seconds / strain,
        particle_steps_per_second: (sim.grains().len() as f64) * steps as f64 / seconds.max(1e-12),
        builds_per_strain: (sim.neighbor_builds() - builds) as f64 / strain,
        energy_residual_fraction: sim.ledger().residual().abs() / sim.ledger().dissipated(),
        mu,
        mu_err,
        coordination,
        coordination_err,
        mu_change: 0.0,
        coordination_change: 0.0,
    })
}

/// Mean of `values` and the standard error from [`BLOCKS`] consecutive blocks.
fn block_mean(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let values: Vec<f64> = values.collect();
    let size = (values.len() / BLOCKS).max(1);
    let means: Vec<f64> = values
        .chunks(size)
        .filter(|c| c.len() == size)
        .map(|c| c.iter().sum::<f64>() / size as f64)
        .collect();
    let k = means.len() as f64;
    let mean = means.iter().sum::<f64>() / k;
    let variance = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (k - 1.0).max(1.0);
    (mean, (variance / k).sqrt())
}

/// The shear table: every dt of `fractions` at the default skin, then every skin of `skins`
/// at the default dt (the shared run once), over `strain` each from one steady state of
/// `particles` grains; changes against the smallest dt.
pub fn shear(
    preset: &Preset,
    particles: usize,
    strain: f64,
    fractions: &[f64],
    skins: &[f64],
) -> Result<Vec<ShearAccuracy>, SimError> {
    if !(strain.is_finite() && strain > 0.0) {
        return Err(SimError::Invalid(format!(
            "--strain {strain} must be positive"
        )));
    }
    let base = steady(preset, particles)?;
    let mut rows = Vec::new();
    for &fraction in fractions {
        rows.push(shear_run(preset, &base, strain, fraction, DEFAULT_SKIN)?);
    }
    for &skin in skins {
        let shared = skin == DEFAULT_SKIN && fractions.contains(&DEFAULT_DT_FRACTION);
        if !shared {
            rows.push(shear_run(preset, &base, strain, DEFAULT_DT_FRACTION, skin)?);
        }
    }
    let finest = rows
        .iter()
        .filter(|r| r.skin == DEFAULT_SKIN)
        .min_by(|a, b| a.dt_fraction.total_cmp(&b.dt_fraction))
        .copied();
    if let Some(finest) = finest {
        for r in &mut rows {
            r.mu_change = r.mu - finest.mu;
            r.coordination_change = r.coordination - finest.coordination;
        }
    }
    Ok(rows)
}

/// The points of `rows` no other row beats on both wall time per strain and `error`, by time.
pub fn pareto_front(rows: &[ShearAccuracy], error: impl Fn(&ShearAccuracy) -> f64) -> Vec<usize> {
    let mut front: Vec<usize> = (0..rows.len())
        .filter(|&i| {
            !rows.iter().enumerate().any(|(j, other)| {
                j != i
                    && other.seconds_per_strain <= rows[i].seconds_per_strain
                    && error(other) <= error(&rows[i])
                    && (other.seconds_per_strain < rows[i].seconds_per_strain
                        || error(other) < error(&rows[i]))
            })
        })
        .collect();
    front.sort_by(|&a, &b| {
        rows[a]
            .seconds_per_strain
            .total_cmp(&rows[b].seconds_per_strain)
    });
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seconds: f64, residual: f64) -> ShearAccuracy {
        ShearAccuracy {
            dt_fraction: 0.02,
            skin: 0.1,
            steps: 1,
            seconds_per_strain: seconds,
            particle_steps_per_second: 1.0,
            builds_per_strain: 1.0,
            energy_residual_fraction: residual,
            mu: 0.4,
            mu_err: 0.0,
            coordination: 3.0,
            coordination_err: 0.0,
            mu_change: 0.0,
            coordination_change: 0.0,
        }
    }

    #[test]
    fn pareto_front_keeps_the_undominated() {
        let rows = [
            row(1.0, 1e-2),
            row(2.0, 1e-3),
            row(3.0, 2e-3),
            row(4.0, 1e-4),
        ];
        assert_eq!(
            pareto_front(&rows, |r| r.energy_residual_fraction),
            vec![0, 1, 3]
        );
    }
}
