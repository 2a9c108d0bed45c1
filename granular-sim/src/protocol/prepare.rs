//! Preparing a packing: a random loose packing of a preset's or a scene's grains compressed
//! isotropically to the confining pressure with global damping; the contact time that sets
//! the time step.

use crate::SimError;
use crate::presets::Preset;
use crate::simulation::{Confinement, PressureControl, Simulation};
use crate::state::packing::{random_loose, spatial_order};
use granular_core::TangentialModel;

/// Contact time of a Hertz contact of the preset's small grains at the confining pressure
/// (overlap `(P d^2 / (k_n sqrt(R)))^(2/3)`): `pi / omega`, `omega^2 = (3/2) k_n sqrt(R delta) / m_eff`.
pub fn contact_time(preset: &Preset, pressure: f64) -> f64 {
    let d = preset.small_diameter;
    let r = 0.25 * d;
    let m = preset.density * core::f64::consts::PI * d * d * d / 12.0;
    let k = preset.parameters.kn;
    let overlap = (pressure * d * d / (k * r.sqrt())).powf(2.0 / 3.0);
    core::f64::consts::PI / (1.5 * k * (r * overlap).sqrt() / m).sqrt()
}

/// Equivalent diameter `(6 V_s / (pi N))^(1/3)` (docs/physics.md §1).
pub fn equivalent_diameter<N, D, T: TangentialModel>(sim: &Simulation<N, D, T>) -> f64 {
    (6.0 * sim.grains().solid_volume() / (core::f64::consts::PI * sim.grains().len() as f64)).cbrt()
}

/// The equivalent diameter of the packing [`prepare`] makes of `particles` grains with `seed`,
/// before it is made: `(mean d^3)^(1/3)` of its diameters (of a thousand grains at most for a
/// discrete mixture, whose fractions are fixed; of all of them for a drawn distribution).
pub fn mixture_diameter(preset: &Preset, particles: usize, seed: u64) -> f64 {
    let count = if preset.sizes.is_random() {
        particles.max(1)
    } else {
        particles.clamp(1, 1000)
    };
    let diameters = preset.sizes.diameters(count, seed);
    (diameters.iter().map(|d| d * d * d).sum::<f64>() / diameters.len() as f64).cbrt()
}

/// A random loose packing of the preset's grains, compressed isotropically to its pressure `P`
/// with global damping until the mean stress is within 1% of it and the grains are nearly at
/// rest (kinetic energy per grain below `1e-6 P d^3`, `d` the smallest diameter).
pub fn prepare(
    preset: &Preset,
    particles: usize,
    seed: u64,
    dt_fraction: f64,
) -> Result<
    Simulation<granular_core::Hertz, granular_core::Viscoelastic, granular_core::HistorySpring>,
    SimError,
> {
    if particles < 10 {
        return Err(SimError::Invalid(format!(
            "particles = {particles} (--particles): at least 10 grains are needed"
        )));
    }
    crate::limits::check_particles(particles, crate::limits::available_memory())?;
    let diameters = preset.sizes.diameters(particles, seed);
    let (cell, grains) = random_loose(&diameters, preset.density, 0.3, seed)?;
    // Spatial order, on bins of the neighbour search's size: the compression is affine and the
    // shear moves rows of grains as one, so neighbours stay close in memory through the run.
    let grains = spatial_order(&cell, &grains, 2.0 * preset.large_diameter);
    let pressure = preset.pressure;
    let dt = dt_fraction * contact_time(preset, pressure);
    let mut sim = Simulation::new(preset.law()?, cell, grains, dt, 0.1 * preset.small_diameter)?;
    // Relaxation over ~ 20 contact times per unit of relative pressure error.
    sim.set_pressure_control(Some(PressureControl {
        target: pressure,
        rate: preset.compression_rate(),
        confinement: Confinement::Isotropic,
        max_strain: preset.control_strain_limit(),
    }))?;
    sim.set_global_damping(1.0 / (5.0 * contact_time(preset, pressure)))?;
    let d = preset.small_diameter;
    let quiet_energy = 1e-6 * pressure * d * d * d;
    let budget = (2e4 / dt_fraction) as u64;
    let mut settled = 0;
    for _ in 0..budget {
        sim.step()?;
        if sim.steps() % 100 == 0 {
            let mean_stress = sim.stress().trace() / 3.0;
            let (translation, rotation) = sim.kinetic_energy();
            let quiet = (translation + rotation) / (particles as f64) < quiet_energy;
            settled = if (mean_stress / pressure - 1.0).abs() < 0.01 && quiet {
                settled + 1
            } else {
                0
            };
            if settled >= 5 {
                sim.set_global_damping(0.0)?;
                sim.set_pressure_control(None)?;
                return Ok(sim);
            }
        }
    }
    Err(SimError::Invalid(format!(
        "the packing did not settle at P = {pressure} within {budget} steps"
    )))
}
