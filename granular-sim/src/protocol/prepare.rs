//! Preparing a packing: a random loose packing of a preset's or a scene's grains compressed
//! isotropically to the confining pressure with global damping; the contact time that sets
//! the time step.

use crate::SimError;
use crate::presets::Preset;
use crate::simulation::Law;
use crate::simulation::{Confinement, PressureControl, Simulation};
use crate::state::packing::{random_loose, spatial_order};

/// Contact time of an undamped contact of the preset's small grains at the confining pressure,
/// `pi / omega`: for Hertz linearised about the overlap `(P d^2 / (k_n sqrt(R)))^(2/3)`,
/// `omega^2 = (3/2) k_n sqrt(R delta) / m_eff`; for Hooke `omega^2 = k_n / m_eff` at any
/// pressure (`R` and `m_eff` the pair's effective radius and mass); with several materials, of
/// the stiffest pair's law between grains of the lightest material.
pub fn contact_time(preset: &Preset, pressure: f64) -> f64 {
    let d = preset.small_diameter;
    let r = 0.25 * d;
    // With several materials, the stiffest law and the lightest grains: the shortest time.
    let density = preset
        .material_densities
        .iter()
        .copied()
        .fold(preset.density, f64::min);
    let k = preset
        .material_laws
        .iter()
        .map(|l| l.kn)
        .fold(preset.law.kn, f64::max);
    let m = density * core::f64::consts::PI * d * d * d / 12.0;
    let stiffness = match preset.law.normal {
        crate::law_choice::NormalChoice::Hertz => {
            let overlap = (pressure * d * d / (k * r.sqrt())).powf(2.0 / 3.0);
            1.5 * k * (r * overlap).sqrt()
        }
        crate::law_choice::NormalChoice::Hooke => k,
    };
    core::f64::consts::PI / (stiffness / m).sqrt()
}

/// Equivalent diameter `(6 V_s / (pi N))^(1/3)` (docs/physics.md §1).
pub fn equivalent_diameter(sim: &Simulation) -> f64 {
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
) -> Result<Simulation, SimError> {
    prepare_with(preset.law()?, preset, particles, seed, dt_fraction)
}

/// [`prepare`] with the grains of `preset` made of `law`.
pub fn prepare_with(
    law: impl Into<Law>,
    preset: &Preset,
    particles: usize,
    seed: u64,
    dt_fraction: f64,
) -> Result<Simulation, SimError> {
    let law: Law = law.into();
    if particles < 10 {
        return Err(SimError::Invalid(format!(
            "particles = {particles} (--particles): at least 10 grains are needed"
        )));
    }
    crate::limits::check_particles(particles, crate::limits::available_memory())?;
    let classes = preset.sizes.classes(particles, seed);
    let diameters: Vec<f64> = classes.iter().map(|c| c.0).collect();
    let (cell, mut grains) = random_loose(&diameters, preset.density, 0.3, seed)?;
    if !preset.material_laws.is_empty() {
        // Each grain of its class's material, its mass of that material's density.
        for (i, &(_, class)) in classes.iter().enumerate() {
            let material = preset.class_materials.get(class).copied().unwrap_or(0);
            let r = grains.radius[i];
            grains.mass[i] =
                preset.material_densities[material] * 4.0 / 3.0 * core::f64::consts::PI * r * r * r;
            grains.material.push(material as u16);
        }
    }
    // Spatial order, on bins of the neighbour search's size: the compression is affine and the
    // shear moves rows of grains as one, so neighbours stay close in memory through the run.
    let grains = spatial_order(&cell, &grains, 2.0 * preset.large_diameter);
    let pressure = preset.pressure;
    let dt = dt_fraction * contact_time(preset, pressure);
    let mut sim = Simulation::new(law, cell, grains, dt, 0.1 * preset.small_diameter)?;
    if !preset.material_laws.is_empty() {
        sim.set_material_laws(preset.material_laws()?)?;
    }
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
    // The control's gain a step, `rate dt dlnP/dstrain`, is near 2 at the presets' time step
    // (1.5 d / delta for Hertz); where the packing's response is the affine one, as for
    // frictionless grains, it exceeds 2 and the pressure flips about its target step by step at
    // the strain limit, a limit cycle of the control, not of the grains. Seen at five checks
    // running (the error more than 1% and of opposite signs on consecutive steps), the rate is
    // halved.
    let (mut previous_error, mut flipping) = (0.0, 0);
    for _ in 0..budget {
        sim.step()?;
        if sim.steps() % 100 == 99 {
            previous_error = sim.stress().trace() / 3.0 / pressure - 1.0;
        }
        if sim.steps() % 100 == 0 {
            let mean_stress = sim.stress().trace() / 3.0;
            let error = mean_stress / pressure - 1.0;
            flipping =
                if error * previous_error < 0.0 && error.abs().min(previous_error.abs()) > 0.01 {
                    flipping + 1
                } else {
                    0
                };
            if flipping >= 5
                && let Some(control) = sim.pressure_control()
            {
                sim.set_pressure_control(Some(PressureControl {
                    rate: 0.5 * control.rate,
                    ..control
                }))?;
                flipping = 0;
            }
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

/// Bring a prepared packing to the solid fraction `target` (in [[`MIN_SOLID_FRACTION`],
/// [`MAX_SOLID_FRACTION`]])
/// by an isotropic affine strain spread over steps, each at most the preset's
/// [`Preset::control_strain_limit`] (the pressure control's own limit, so that overlaps change
/// as gently as under the control), with the preparation's global damping on, the last strain
/// sized to land on the target; then the damping is off again. Refused before any step when
/// the strain needs more than `max_steps` steps. Returns the steps taken. The ledger is not
/// reopened here: whatever measures next opens it.
pub fn bring_to_solid_fraction(
    sim: &mut Simulation,
    preset: &Preset,
    target: f64,
    max_steps: u64,
) -> Result<u64, SimError> {
    check_solid_fraction(target)?;
    let limit = preset.control_strain_limit();
    let prepared = sim.grains().solid_volume() / sim.cell().volume();
    // Each step strains every length by at most `limit`: ln(phi / target) / 3 in all.
    crate::limits::check_steps(
        ((prepared / target).ln().abs() / 3.0 / limit).ceil() + 1.0,
        max_steps,
        &format!(
            "cell.solid_fraction = {target} from the prepared packing's {prepared:.4}, a strain \
             of at most {limit:.1e} a step"
        ),
    )?;
    let damping = sim.global_damping();
    sim.set_global_damping(1.0 / (5.0 * contact_time(preset, preset.pressure)))?;
    let mut steps = 0;
    loop {
        let phi = sim.grains().solid_volume() / sim.cell().volume();
        // Each length times (phi / target)^(1/3) lands on the target (to rounding).
        let needed = (phi / target).cbrt() - 1.0;
        sim.strain_isotropically(needed.clamp(-limit, limit))?;
        sim.step()?;
        steps += 1;
        if needed.abs() <= limit {
            break;
        }
    }
    sim.set_global_damping(damping)?;
    Ok(steps)
}

/// The densest solid fraction a scene may ask for: that of the densest packing of equal spheres,
/// `pi / sqrt(18)`; beyond it equal grains must overlap.
pub const MAX_SOLID_FRACTION: f64 = 0.740_480_489_693_061;

/// The most dilute solid fraction a scene may ask for: the neighbour search bins the cell by the
/// largest diameter, so its bins grow as `1 / phi`; at 0.01 the cell is about sixty times a
/// dense packing's volume, and below it a cell of a few thousand grains needs bins by the
/// million.
pub const MIN_SOLID_FRACTION: f64 = 0.01;

/// Check a solid fraction a scene asks for: finite, in [[`MIN_SOLID_FRACTION`],
/// [`MAX_SOLID_FRACTION`]].
pub fn check_solid_fraction(target: f64) -> Result<(), SimError> {
    if !(target.is_finite() && (MIN_SOLID_FRACTION..=MAX_SOLID_FRACTION).contains(&target)) {
        return Err(SimError::Invalid(format!(
            "cell.solid_fraction = {target}: must lie in [{MIN_SOLID_FRACTION}, \
             {MAX_SOLID_FRACTION:.4}]: at most the densest packing of equal spheres \
             (pi / sqrt(18)), at least what the neighbour search's bins allow"
        )));
    }
    Ok(())
}
