//! A scene's experiment as a LAMMPS input on granular's pair styles (`rgran/hertz/history`,
//! `rgran/hooke/history`), and the manifest `granular analyze` reads its outputs by.
//!
//! What is written: `data.lammps` (the packing granular prepared, at the scene's solid fraction,
//! in the flow of the shear rate), `in.lammps` (one `run` a point: the transient, a settling
//! strain of one, then the blocks), `lammps.json` (the manifest: the grains' diameter, density
//! and solid volume, each point's rate and block cadence), `scene.toml` (the scene, resolved).
//! The outputs, one set a point `K` (one point: a shear run), by `fix ave/time` at the block
//! cadence:
//! - `blocks-K.txt`: each block's means over its every step: `sigma_yy`, `-sigma_xy` and the
//!   mean stress (contact and kinetic, `compute pressure` with `temp/deform`), the contacts'
//!   `sigma_yy` and `-sigma_xy`, the kinetic energy per grain relative to the flow (translation
//!   and rotation), the shear power `-sigma_xy V gammadot`;
//! - `samples-K.txt`: each block's means over its samples: the coordination (the pair style's
//!   count of contacts, `c_ledger[10]`), the elastic energy per contact, the solid fraction;
//! - `ends-K.txt`: at each block's ends: the time, the nine ledger channels summed over the
//!   contacts (`compute pair`, summed since the style was defined), the cell height, the
//!   kinetic energy relative to the flow.
//!
//! The coordination is counted by the pair style, which tests every pair of its list anyway:
//! `compute contact/atom` builds a neighbour list of its own each time it is asked (what that
//! cost: benches/RESULTS.md).
//! Lees-Edwards shear at constant volume only: `fix deform xy erate ... remap v`. Under a
//! normal stress the LAMMPS the pair styles build against (29 Sep 2021) has no control for a
//! sheared (triclinic) cell that leaves the equations of motion alone: `fix press/berendsen`
//! refuses triclinic boxes, `fix nph/sphere` makes the grains' motion part of a barostat's. So
//! neither a scene's sweep nor its transient (both hold the pressure); between rough walls, not
//! yet.

use crate::SimError;
use crate::io::protocol::Protocol;
use crate::io::scene::Scene;
use crate::law_choice::{
    AttractionChoice, DampingChoice, FrameChoice, NormalChoice, TangentialChoice,
};
use crate::limits::SAMPLES_PER_BLOCK;
use crate::presets::Preset;
use crate::protocol::prepare::{bring_to_solid_fraction, equivalent_diameter, prepare_with};
use crate::simulation::{Simulation, Velocities};
use crate::state::boundary::BoundaryKind;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The manifest's file name.
pub const MANIFEST: &str = "lammps.json";

/// The manifest's format.
pub const FORMAT: u32 = 1;

/// What `in.lammps` runs, as `granular analyze` needs it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: u32,
    /// The scene's label (its preset's name, or `scene`).
    pub scene: String,
    /// The scene's protocol (`shear`).
    pub protocol: String,
    /// Grains.
    pub grains: usize,
    /// Equivalent diameter of Eq. 1.
    pub diameter: f64,
    /// Grain density.
    pub density: f64,
    /// The grains' volume.
    pub solid_volume: f64,
    /// The confining pressure the shear rates are set by.
    pub pressure: f64,
    /// Time step.
    pub dt: f64,
    /// Whether the pair style books the ledger (`ledger no` otherwise).
    pub ledger: bool,
    /// The points, in the order they run (one: a shear run).
    pub points: Vec<Point>,
}

/// One shear rate of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// The inertial number the rate is set for (at the scene's pressure).
    pub inertial: f64,
    /// `gammadot`.
    pub shear_rate: f64,
    /// The run's first step.
    pub first_step: u64,
    /// The first measured block's first step (its ends row).
    pub measure_step: u64,
    /// Steps a block.
    pub per_block: u64,
    /// Steps between the samples of `samples-K.txt`.
    pub sample_every: u64,
    /// Blocks.
    pub blocks: usize,
    /// Strain sheared before the blocks.
    pub transient_strain: f64,
}

impl Point {
    /// The output files of point `k`: blocks, samples, ends.
    pub fn files(k: usize) -> [String; 3] {
        [
            format!("blocks-{k}.txt"),
            format!("samples-{k}.txt"),
            format!("ends-{k}.txt"),
        ]
    }
}

/// The strain sheared after the transient before the blocks start: the least the steady-state
/// test of a shear run takes (four chunks of a quarter); LAMMPS's run has no such test.
pub const SETTLE_STRAIN: f64 = 1.0;

/// The pair style of `preset`'s law, with `limit_damping` where it clamps the normal force;
/// refused, naming the key, where the plugin does not have the law.
fn pair_style(preset: &Preset) -> Result<String, SimError> {
    if !preset.material_laws.is_empty() {
        return Err(SimError::Invalid(
            "[[material]]: the scene has several materials; the LAMMPS pair styles take one law \
             for every pair"
                .into(),
        ));
    }
    let l = &preset.law;
    let refuse = |key: &str, value: String| {
        Err(SimError::Invalid(format!(
            "material.{key} = \"{value}\": the LAMMPS pair styles (rgran/hooke/history, \
             rgran/hertz/history) have the viscoelastic dashpot, the history spring projected \
             into the tangent plane, and nothing else"
        )))
    };
    if l.damping != DampingChoice::Viscoelastic {
        return refuse("damping", l.damping.to_string());
    }
    if l.tangential != TangentialChoice::History {
        return refuse("tangential", l.tangential.to_string());
    }
    if l.frame != FrameChoice::Project {
        return refuse("frame", l.frame.to_string());
    }
    let normal = match l.normal {
        NormalChoice::Hertz => "hertz",
        NormalChoice::Hooke => "hooke",
    };
    let clamp = if l.attraction == AttractionChoice::Clamp {
        " limit_damping"
    } else {
        ""
    };
    Ok(format!(
        "rgran/{normal}/history {} {} {} {} {} 1{clamp}",
        l.kn, l.kt, l.damping_parameter, l.gamma_t, l.friction
    ))
}

/// The inertial numbers `scene` runs, refused where the export cannot write its experiment.
fn points_of(scene: &Scene) -> Result<Vec<f64>, SimError> {
    match scene.boundary {
        BoundaryKind::LeesEdwardsConstantVolume => {}
        BoundaryKind::LeesEdwards => {
            return Err(SimError::Invalid(
                "boundary = \"lees-edwards\": the LAMMPS the pair styles build against (29 Sep \
                 2021, setup.sh's) has no sigma_yy control for a sheared (triclinic) cell that \
                 leaves the grains' equations of motion alone (fix press/berendsen refuses \
                 triclinic boxes; fix nph/sphere couples them to a barostat); export boundary = \"lees-edwards-constant-volume\" at the solid \
                 fraction of a granular run (cell.solid_fraction)"
                    .into(),
            ));
        }
        BoundaryKind::Walls => {
            return Err(SimError::Invalid(
                "boundary = \"walls\": the export writes Lees-Edwards shear at constant volume \
                 only (boundary = \"lees-edwards-constant-volume\")"
                    .into(),
            ));
        }
    }
    match &scene.protocol {
        Protocol::Shear => Ok(vec![scene.inertial]),
        // A scene's sweep holds the pressure (the scene refuses one at constant volume).
        other => Err(SimError::Invalid(format!(
            "[protocol] kind = \"{}\": the export writes one shear run at constant volume",
            other.name()
        ))),
    }
}

/// Prepare `scene`'s packing (at its `cell.solid_fraction` when given), tile it `copies` times
/// along x, y and z (`[1, 1, 1]`: as prepared; more: a packing too large to prepare here, made
/// of copies identical at the start, which the scene's transient must shear apart; nothing
/// here tests how long that takes), put it in the flow of its shear rate, and write `data.lammps`, `in.lammps`, `lammps.json` and `scene.toml` into `dir`.
pub fn export_experiment(
    scene: &Scene,
    copies: [usize; 3],
    dir: &Path,
) -> Result<Manifest, SimError> {
    let inertial = points_of(scene)?;
    let preset = scene.setup()?;
    let style = pair_style(&preset)?;
    let run = scene.run();
    let mut sim = prepare_with(
        preset.contact_law()?,
        &preset,
        run.particles,
        run.seed,
        run.dt_fraction,
    )?;
    if let crate::protocol::shear::Hold::Volume {
        solid_fraction: Some(target),
    } = scene.hold()
    {
        sim.set_pressure_control(None)?;
        bring_to_solid_fraction(&mut sim, &preset, target, run.max_steps)?;
    }
    sim.set_pressure_control(None)?;
    if copies != [1, 1, 1] {
        let (cell, grains) = crate::state::packing::tile(sim.cell(), sim.grains(), copies)?;
        crate::limits::check_particles(grains.len(), crate::limits::available_memory())?;
        sim = Simulation::new(sim.law(), cell, grains, sim.dt(), sim.skin())?;
    }
    let d = equivalent_diameter(&sim);
    let rate_of = |i: f64| i / d * (preset.pressure / preset.density).sqrt();
    let first = inertial.first().copied().unwrap_or(scene.inertial);
    sim.set_shear_rate(rate_of(first), Velocities::RelativeToFlow)?;
    let dt = sim.dt();
    let mut points = Vec::with_capacity(inertial.len());
    let mut step = 0u64;
    for &i in &inertial {
        let shear_rate = rate_of(i);
        let steps_per_strain = 1.0 / (shear_rate * dt);
        crate::protocol::shear::ShearRun { inertial: i, ..run }.check(steps_per_strain)?;
        let block = ((run.strain / run.blocks as f64) * steps_per_strain).ceil() as u64;
        let sample_every = (block / SAMPLES_PER_BLOCK).max(1);
        let per_block = block.div_ceil(sample_every) * sample_every;
        let before = ((run.transient_strain + SETTLE_STRAIN) * steps_per_strain).ceil() as u64;
        // The blocks end on multiples of per_block (fix ave/time's cadence).
        let measure_step = (step + before).div_ceil(per_block) * per_block;
        points.push(Point {
            inertial: i,
            shear_rate,
            first_step: step,
            measure_step,
            per_block,
            sample_every,
            blocks: run.blocks,
            transient_strain: (measure_step - step) as f64 / steps_per_strain,
        });
        step = measure_step + per_block * run.blocks as u64;
    }
    let manifest = Manifest {
        format: FORMAT,
        scene: preset.label().to_string(),
        protocol: scene.protocol.name().to_string(),
        grains: sim.grains().len(),
        diameter: d,
        density: preset.density,
        solid_volume: sim.grains().solid_volume(),
        pressure: preset.pressure,
        dt,
        ledger: run.ledger,
        points,
    };
    let output = |path: &Path, e: std::io::Error| SimError::output(path, e.to_string());
    std::fs::create_dir_all(dir).map_err(|e| output(dir, e))?;
    let header = format!(
        "granular export-lammps: scene {}, {} grains, Lees-Edwards shear at constant volume",
        manifest.scene, manifest.grains
    );
    write_data(&sim, &header, true, &dir.join("data.lammps"))?;
    let input = experiment_input(&manifest, &style, sim.skin());
    let input_path = dir.join("in.lammps");
    std::fs::write(&input_path, input).map_err(|e| output(&input_path, e))?;
    let json = serde_json::to_string_pretty(&manifest)
        .map_err(|e| SimError::Invalid(format!("the manifest: {e}")))?;
    let manifest_path = dir.join(MANIFEST);
    std::fs::write(&manifest_path, json + "\n").map_err(|e| output(&manifest_path, e))?;
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, scene.to_toml()?).map_err(|e| output(&scene_path, e))?;
    Ok(manifest)
}

/// `in.lammps` of `manifest`: the pair style `style` (its `ledger no` where the manifest books
/// none), the skin `skin`, one run a point.
fn experiment_input(m: &Manifest, style: &str, skin: f64) -> String {
    let ledger = if m.ledger { "" } else { " ledger no" };
    let pair = style.split(' ').next().unwrap_or("rgran/hertz/history");
    let mut s = format!(
        "# granular export-lammps: scene {scene}, {n} grains, {protocol} of {points} point(s),\n\
         # Lees-Edwards shear at constant volume (fix deform xy erate, remap v).\n\
         # Run in this folder: lmp -in in.lammps -var plugin PATH/rgranplugin.so\n\
         #   (mpirun -np N lmp ... on N ranks); then: granular analyze THIS_FOLDER\n\
         variable plugin index rgranplugin.so\n\
         units lj\natom_style sphere\nboundary p p p\nnewton off\ncomm_modify vel yes\n\
         read_data data.lammps\n\
         plugin load ${{plugin}}\n\
         pair_style {style}{ledger}\npair_coeff * *\n\
         neighbor {skin} bin\nneigh_modify delay 0 every 1 check yes\n\
         timestep {dt}\n\
         fix integrate all nve/sphere\n\
         compute ledger all pair {pair}\n\
         compute peculiar all temp/deform\n\
         compute_modify peculiar extra/dof 0\n\
         compute rotation all erotate/sphere\n\
         compute stress all pressure peculiar\n\
         compute contact all pressure NULL pair\n\
         variable now equal time\n\
         variable height equal ly\n\
         variable pyy equal c_stress[2]\n\
         variable tau equal -c_stress[4]\n\
         variable mean equal (c_stress[1]+c_stress[2]+c_stress[3])/3\n\
         variable contact_pyy equal c_contact[2]\n\
         variable contact_tau equal -c_contact[4]\n\
         variable kinetic equal 1.5*atoms*c_peculiar+c_rotation\n\
         variable kinetic_per_grain equal v_kinetic/atoms\n\
         variable coordination equal 2*c_ledger[10]/atoms\n\
         variable elastic_per_contact equal c_ledger[8]/(c_ledger[10]+1e-300)\n\
         variable phi equal {solid}/vol\n",
        scene = m.scene,
        n = m.grains,
        protocol = m.protocol,
        points = m.points.len(),
        dt = m.dt,
        solid = m.solid_volume,
    );
    for (k, p) in m.points.iter().enumerate() {
        let [blocks, samples, ends] = Point::files(k);
        let rate = p.shear_rate;
        let _ = writeln!(s, "# point {k}: I = {} at P = {}", p.inertial, m.pressure);
        let rows = p.per_block / p.sample_every;
        let _ = write!(
            s,
            "fix shear all deform 1 xy erate {rate} remap v\n\
             variable power equal v_tau*vol*{rate}\n\
             fix blocks all ave/time 1 {pb} {pb} v_pyy v_tau v_mean v_contact_pyy v_contact_tau \
             v_kinetic_per_grain v_power start {after} file {blocks}\n\
             fix samples all ave/time {se} {rows} {pb} v_coordination v_elastic_per_contact v_phi \
             start {after} file {samples}\n\
             fix ends all ave/time {pb} 1 {pb} v_now c_ledger[1] c_ledger[2] c_ledger[3] \
             c_ledger[4] c_ledger[5] c_ledger[6] c_ledger[7] c_ledger[8] c_ledger[9] v_height \
             v_kinetic start {start} file {ends}\n\
             thermo_style custom step time cpu v_pyy v_tau v_coordination\nthermo {pb}\n\
             run {steps}\n\
             unfix blocks\nunfix samples\nunfix ends\n",
            pb = p.per_block,
            se = p.sample_every,
            start = p.measure_step,
            // A block's means are output at its last step: the first block's, started after
            // the ends row at measure_step.
            after = p.measure_step + 1,
            steps = p.measure_step + p.per_block * p.blocks as u64 - p.first_step,
        );
    }
    s
}

/// A number as a data file holds it: the shortest digits that read back to the same double,
/// in exponent notation where plain digits would run long (`1e-300` is 302 characters plain;
/// LAMMPS reads a data file's lines into 256 bytes).
struct Number(f64);

impl std::fmt::Display for Number {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let magnitude = self.0.abs();
        if magnitude == 0.0 || (1e-4..1e16).contains(&magnitude) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// Write `sim`'s grains as a LAMMPS data file (`atom_style sphere`, one atom type), the
/// Lees-Edwards offset as the tilt (kept within half the cell length, the same image).
/// `boost`: the velocities in LAMMPS's frame of `temp/deform`, whose flow is at rest at the
/// bottom of the cell (granular's is at rest at its middle).
pub fn write_data(
    sim: &Simulation,
    header: &str,
    boost: bool,
    path: &Path,
) -> Result<(), SimError> {
    let (g, cell) = (&sim.grains(), sim.cell());
    let l = cell.length;
    let mut tilt = cell.shear_offset;
    if tilt > 0.5 * l.x {
        tilt -= l.x;
    }
    let shift = if boost {
        0.5 * cell.shear_rate * l.y
    } else {
        0.0
    };
    let mut data = String::with_capacity(150 * g.len() + 500);
    let _ = writeln!(
        data,
        "{header}\n\n{} atoms\n1 atom types\n\n0 {} xlo xhi\n0 {} ylo yhi\n0 {} zlo zhi\n\
         {} 0 0 xy xz yz\n\nAtoms # sphere\n",
        g.len(),
        Number(l.x),
        Number(l.y),
        Number(l.z),
        Number(tilt)
    );
    for i in 0..g.len() {
        let p = g.position[i];
        let volume = 4.0 / 3.0 * core::f64::consts::PI * g.radius[i].powi(3);
        let _ = writeln!(
            data,
            "{} 1 {} {} {} {} {}",
            g.id_of(i) + 1,
            Number(2.0 * g.radius[i]),
            Number(g.mass[i] / volume),
            Number(p.x),
            Number(p.y),
            Number(p.z)
        );
    }
    let _ = writeln!(data, "\nVelocities\n");
    for i in 0..g.len() {
        let (v, w) = (g.velocity[i], g.angular_velocity[i]);
        let _ = writeln!(
            data,
            "{} {} {} {} {} {} {}",
            g.id_of(i) + 1,
            Number(v.x + shift),
            Number(v.y),
            Number(v.z),
            Number(w.x),
            Number(w.y),
            Number(w.z)
        );
    }
    std::fs::write(path, data).map_err(|e| SimError::output(path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::Number;

    #[test]
    fn numbers_read_back_exactly_and_stay_short() {
        for x in [
            0.0,
            -0.0,
            0.1,
            25.053342686216244,
            4.7046453918822306e-5,
            1e-300,
            -3e200,
        ] {
            let text = Number(x).to_string();
            assert!(text.len() <= 24, "{x}: {text}");
            assert_eq!(
                text.parse::<f64>().unwrap().to_bits(),
                x.to_bits(),
                "{text}"
            );
        }
    }
}
