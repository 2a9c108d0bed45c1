//! `granular bench` and `granular export-lammps`: one steady sheared state, timed here or
//! written out for LAMMPS to time the same steps.
//!
//! The state: the preset's packing prepared at P = 1 (seed 1), sheared in a Lees-Edwards cell at
//! I = 0.1 through the transient and the steady-state test; then the pressure control is
//! switched off, so that both codes run the timed steps at constant volume, and the contact
//! histories are cleared (LAMMPS starts the exported state without them).

use crate::SimError;
use crate::presets::Preset;
use crate::protocol::prepare::prepare;
use crate::protocol::shear::{ShearRun, ShearState, Stage};
use crate::simulation::Simulation;
use serde::Serialize;
use std::path::Path;

/// The neighbour skin of the shear runs, in small diameters.
pub const SKIN: f64 = 0.1;

/// The steady sheared state both commands start from.
pub fn steady_state(
    preset: &Preset,
    particles: usize,
    seed: u64,
    inertial: f64,
) -> Result<Simulation, SimError> {
    let mut sim = prepare(preset, particles, seed, 0.02)?;
    let run = ShearRun {
        particles,
        inertial,
        transient_strain: 1.0,
        strain: 1.0,
        blocks: 2,
        seed,
        dt_fraction: 0.02,
        max_steps: crate::limits::DEFAULT_MAX_STEPS,
        ledger: true,
    };
    let mut state = ShearState::begin(&mut sim, &run, preset)?;
    while state.stage != Stage::Measuring {
        state.advance(&mut sim)?;
    }
    sim.set_pressure_control(None)?;
    sim.clear_histories();
    Ok(sim)
}

/// What `granular bench` measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchReport {
    /// Grains.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Threads of the force loop.
    pub threads: usize,
    /// Whether the timed steps booked the energy ledger (LAMMPS books none).
    pub ledger: bool,
    /// The build the pair loop ran in (`x86-64-v3` or `portable`:
    /// [`Simulation::pair_loop_build`]).
    pub pair_loop: &'static str,
    /// Wall seconds of the timed steps.
    pub seconds: f64,
    /// `particles * steps / seconds`.
    pub particle_steps_per_second: f64,
    /// Contacts per grain `N_c / N` at the end.
    pub contacts_per_grain: f64,
    /// Pairs in the neighbour list per grain at the end.
    pub neighbors_per_grain: f64,
    /// Neighbour-list builds during the timed steps.
    pub neighbor_builds: u64,
    /// `-sigma_xy / sigma_yy` (total stress) averaged over the timed steps (every 10th).
    pub mu: f64,
    /// The same with the contact stress alone (what LAMMPS's pair virial gives).
    pub mu_contact: f64,
    /// `sigma_yy` averaged likewise.
    pub pressure: f64,
    /// Contact part of `sigma_yy` averaged likewise.
    pub pressure_contact: f64,
    /// Coordination `2 N_c / N` averaged likewise.
    pub coordination: f64,
    /// Shear rate.
    pub shear_rate: f64,
    /// Time step.
    pub dt: f64,
}

/// Refuse fewer timed steps than one sample needs: mu, P and Z are sampled every 10th step.
pub fn check_timed_steps(steps: u64) -> Result<(), SimError> {
    if steps < 10 {
        return Err(SimError::Invalid(format!(
            "--steps {steps}: at least 10 are needed (mu, P and Z are sampled every 10th step)"
        )));
    }
    Ok(())
}

/// Time `steps` steps of `sim`, booking the energy ledger or not (`ledger`).
pub fn time_steps(
    sim: &mut Simulation,
    steps: u64,
    threads: usize,
    ledger: bool,
) -> Result<BenchReport, SimError> {
    check_timed_steps(steps)?;
    // Timed steps keep no per-contact records (neither does LAMMPS).
    sim.set_record_contacts(false);
    sim.set_ledger(ledger);
    let builds = sim.neighbor_builds();
    let (mut mu, mut pressure, mut coordination, mut samples) = (0.0, 0.0, 0.0, 0.0);
    let (mut mu_contact, mut pressure_contact) = (0.0, 0.0);
    let mut busy = 0.0;
    for s in 0..steps {
        let started = std::time::Instant::now();
        sim.step()?;
        busy += started.elapsed().as_secs_f64();
        if s % 10 == 0 {
            let stress = sim.stress();
            mu += -stress[(0, 1)] / stress[(1, 1)];
            pressure += stress[(1, 1)];
            let contact = sim.contact_sums().stress / sim.cell().volume();
            mu_contact += -contact[(0, 1)] / contact[(1, 1)];
            pressure_contact += contact[(1, 1)];
            coordination += 2.0 * sim.contact_sums().contacts as f64 / sim.grains().len() as f64;
            samples += 1.0;
        }
    }
    let n = sim.grains().len();
    Ok(BenchReport {
        particles: n,
        steps,
        threads,
        ledger,
        pair_loop: sim.pair_loop_build(),
        seconds: busy,
        particle_steps_per_second: (n as f64) * steps as f64 / busy.max(1e-12),
        contacts_per_grain: sim.contact_sums().contacts as f64 / n as f64,
        neighbors_per_grain: sim.neighbor_pairs() as f64 / n as f64,
        neighbor_builds: sim.neighbor_builds() - builds,
        mu: mu / samples,
        mu_contact: mu_contact / samples,
        pressure: pressure / samples,
        pressure_contact: pressure_contact / samples,
        coordination: coordination / samples,
        shear_rate: sim.cell().shear_rate,
        dt: sim.dt(),
    })
}

/// Write `data.lammps` and `in.lammps` into `dir` for LAMMPS to run `steps` steps of the same
/// system: `pair gran/hertz/history` with the preset's parameters, `fix nve/sphere`, `fix
/// deform xy erate` with `remap v` (the Lees-Edwards offset as the tilt), the same dt and skin.
pub fn export_lammps(
    sim: &Simulation,
    preset: &Preset,
    steps: u64,
    dir: &Path,
) -> Result<(), SimError> {
    let output = |path: &Path, e: std::io::Error| SimError::output(path, e.to_string());
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
    let g = sim.grains();
    let header = format!(
        "granular export: preset {}, {} grains, steady shear at gammadot {}",
        preset.label(),
        g.len(),
        sim.cell().shear_rate
    );
    crate::io::lammps::write_data(sim, &header, false, &dir.join("data.lammps"))?;
    // The presets' law only: `gran/hertz/history` is what LAMMPS is given.
    preset.law()?;
    let p = &preset.law;
    let input = format!(
        "# granular export-lammps: the state `granular bench` times, {n} grains, {steps} steps.\n\
         # Constant volume, Lees-Edwards shear by fix deform (tilt = the image offset).\n\
         # Differences from granular: LAMMPS lets the normal force turn attractive at the end of a\n\
         # contact (granular's presets clamp it at zero) and its dashpot sees half-step velocities.\n\
         units lj\natom_style sphere\nboundary p p p\nnewton off\ncomm_modify vel yes\n\
         read_data data.lammps\n\
         pair_style gran/hertz/history {kn} {kt} {gn} {gt} {mu} 1\npair_coeff * *\n\
         neighbor {skin} bin\nneigh_modify delay 0 every 1 check yes\n\
         fix integrate all nve/sphere\n\
         fix shear all deform 1 xy erate {rate} remap v\n\
         timestep {dt}\n\
         compute pairstress all pressure NULL pair\n\
         compute contacts all contact/atom\ncompute total all reduce sum c_contacts\n\
         variable mucontact equal -c_pairstress[4]/c_pairstress[2]\n\
         variable coordination equal c_total/atoms\n\
         fix average all ave/time 10 {samples} {steps} v_mucontact c_pairstress[2] v_coordination\n\
         thermo_style custom step c_pairstress[2] v_mucontact v_coordination\nthermo {steps}\n\
         run {steps}\n\
         print \"granular-compare mu_contact $(f_average[1]) pressure_contact $(f_average[2]) coordination $(f_average[3])\"\n",
        n = g.len(),
        kn = p.kn,
        kt = p.kt,
        gn = p.damping_parameter,
        gt = p.gamma_t,
        mu = p.friction,
        skin = SKIN * preset.small_diameter,
        rate = sim.cell().shear_rate,
        dt = sim.dt(),
        samples = (steps / 10).max(1),
    );
    let input_path = dir.join("in.lammps");
    std::fs::write(&input_path, input).map_err(|e| output(&input_path, e))
}

/// A prepared `preset` packing of `base` grains (seed 1, P = 1, at rest) tiled `copies` times
/// ([`crate::state::packing::tile`]) and set in homogeneous shear at the rate of `inertial`, the
/// velocities given the mean flow: one packing for every size of the scaling benchmarks.
pub fn tiled_shear(
    preset: &Preset,
    base: &Simulation,
    copies: [usize; 3],
    inertial: f64,
) -> Result<Simulation, SimError> {
    let (mut cell, mut grains) = crate::state::packing::tile(base.cell(), base.grains(), copies)?;
    let d = crate::protocol::prepare::equivalent_diameter(base);
    cell.shear_rate = inertial / d * (preset.pressure / preset.density).sqrt();
    for (v, p) in grains.velocity.iter_mut().zip(&grains.position) {
        *v += cell.streaming_velocity(p.y);
    }
    crate::simulation::Simulation::new(
        preset.law()?,
        cell,
        grains,
        base.dt(),
        SKIN * preset.small_diameter,
    )
}

/// Tile counts for about `particles` grains from a packing of `base`: the nearest product of
/// three integers as even as can be.
pub fn copies_for(particles: usize, base: usize) -> [usize; 3] {
    let target = (particles as f64 / base as f64).max(1.0);
    let mut best = [1, 1, 1];
    let mut error = f64::INFINITY;
    let side = target.cbrt().ceil() as usize + 1;
    for a in 1..=side {
        for b in a..=side {
            for c in b..=2 * side {
                let product = (a * b * c) as f64;
                let e = (product / target).ln().abs() + 1e-3 * (c - a) as f64;
                if e < error {
                    error = e;
                    best = [a, b, c];
                }
            }
        }
    }
    best
}

/// The numbering of the grains `granular scaling` times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(into = "&'static str")]
pub enum ScalingOrder {
    /// As tiled: each copy's grains together, in the prepared packing's spatial order.
    #[default]
    Tiled,
    /// Numbered at random (seeded): the order a long run mixes its grains into.
    Mixed,
    /// Numbered at random, then renumbered in spatial order by the simulation
    /// ([`crate::simulation::Simulation::sort_grains`]): what the run's sorts give it.
    Sorted,
}

crate::named!(ScalingOrder, "grain order", Tiled => "tiled", Mixed => "mixed", Sorted => "sorted");

/// The grains of `sim` numbered at random (a seeded shuffle, the same on every machine).
fn mixed(sim: &Simulation) -> Result<Simulation, SimError> {
    let order = crate::state::packing::Random::new(1).permutation(sim.grains().len());
    crate::simulation::Simulation::new(
        sim.law(),
        *sim.cell(),
        sim.grains().permuted(&order),
        sim.dt(),
        sim.skin(),
    )
}

/// One size of `granular scaling`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScalingRow {
    /// Grains.
    pub particles: usize,
    /// Their numbering.
    pub order: ScalingOrder,
    /// Seconds per neighbour build, per grain (nanoseconds).
    pub build_ns_per_grain: f64,
    /// Seconds per step, per grain (nanoseconds).
    pub step_ns_per_grain: f64,
    /// Contacts per grain during the timed steps (at the end).
    pub contacts_per_grain: f64,
    /// Steps timed.
    pub steps: u64,
}

/// Grains of the prepared packing `granular scaling` tiles to every size.
pub const SCALING_BASE: usize = 1000;

/// Cost of one neighbour build and of one step per grain at each of `sizes` (a prepared
/// packing of `base` grains tiled, in shear at I = 0.1, its grains numbered in `order`),
/// `steps` steps each, the simulation's own sorts off. `granular scaling` tiles
/// [`SCALING_BASE`] grains.
pub fn scaling(
    preset: &Preset,
    base: usize,
    sizes: &[usize],
    steps: u64,
    order: ScalingOrder,
) -> Result<Vec<ScalingRow>, SimError> {
    if steps == 0 {
        return Err(SimError::Invalid(
            "--steps 0: at least one step is needed to time it".into(),
        ));
    }
    let available = crate::limits::available_memory();
    for &particles in sizes {
        crate::limits::check_particles(particles, available)?;
    }
    let packing = prepare(preset, base, 1, 0.02)?;
    sizes
        .iter()
        .map(|&particles| {
            let mut sim = tiled_shear(preset, &packing, copies_for(particles, base), 0.1)?;
            if order != ScalingOrder::Tiled {
                sim = mixed(&sim)?;
            }
            if order == ScalingOrder::Sorted {
                sim.sort_grains();
            }
            sim.set_sort_interval(Some(0));
            sim.set_record_contacts(false);
            let n = sim.grains().len();
            let started = std::time::Instant::now();
            let builds = 3;
            for _ in 0..builds {
                std::hint::black_box(crate::neighbors::NeighborList::build(
                    sim.cell(),
                    sim.grains(),
                    SKIN * preset.small_diameter,
                ));
            }
            let build = started.elapsed().as_secs_f64() / builds as f64;
            sim.step()?; // the first step fills the buffers
            let started = std::time::Instant::now();
            for _ in 0..steps {
                sim.step()?;
            }
            let step = started.elapsed().as_secs_f64() / steps as f64;
            Ok(ScalingRow {
                particles: n,
                order,
                build_ns_per_grain: 1e9 * build / n as f64,
                step_ns_per_grain: 1e9 * step / n as f64,
                contacts_per_grain: sim.contact_sums().contacts as f64 / n as f64,
                steps,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_counts_come_near_the_size() {
        assert_eq!(copies_for(1000, 1000), [1, 1, 1]);
        assert_eq!(copies_for(1_000_000, 1000), [10, 10, 10]);
        let ten = copies_for(10_000, 1000);
        assert_eq!(ten.iter().product::<usize>(), 10);
        let hundred = copies_for(100_000, 1000);
        assert_eq!(hundred.iter().product::<usize>(), 100);
    }
}
