//! The speed commands: `granular bench`, `export-lammps`, `scaling` and `accuracy`.

use crate::args::*;
use crate::error::Error;
use crate::with_threads;
use granular_sim::SimError;
use granular_sim::names::Named as _;
use granular_sim::presets::{Preset, PresetName};
use granular_sim::protocol::bench::ScalingOrder;

#[derive(clap::Args)]
pub(crate) struct BenchArgs {
    #[command(flatten)]
    pub(crate) state: StateArgs,
    /// Threads for the force loop; a list (1,2) times each from the same state.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub(crate) threads: Vec<usize>,
    /// One JSON object per thread count, one per line.
    #[arg(long)]
    pub(crate) json: bool,
    /// Book the energy ledger in the timed steps: off by default, as LAMMPS computes none
    /// (the forces are the same to the bit either way).
    #[arg(long, value_enum, default_value_t = Ledger::Off)]
    pub(crate) ledger: Ledger,
}

/// Whether a timed run books the energy ledger.
#[derive(Clone, Copy, PartialEq, Eq, Debug, clap::ValueEnum)]
pub(crate) enum Ledger {
    On,
    Off,
}

#[derive(clap::Args)]
pub(crate) struct ExportArgs {
    /// A scene whose experiment LAMMPS is to run (a shear run in Lees-Edwards at constant
    /// volume), on granular's pair styles; `granular analyze` reads its outputs.
    /// Without one: the state `granular bench` times, on LAMMPS's own gran/hertz/history.
    #[arg(conflicts_with_all = ["preset", "particles", "steps", "inertial", "seed", "state"])]
    pub(crate) scene: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub(crate) state: StateArgs,
    /// With a scene: its prepared packing tiled NX,NY,NZ times, for a packing larger than
    /// granular prepares in reasonable time (identical copies at the start: give the scene a
    /// transient_strain long enough for them to part).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "NX,NY,NZ",
        requires = "scene"
    )]
    pub(crate) tile: Option<Vec<usize>>,
    /// Folder for data.lammps and in.lammps (and, with a scene, lammps.json and scene.toml).
    #[arg(long)]
    pub(crate) out: std::path::PathBuf,
}

pub(crate) fn run_bench(args: &BenchArgs) -> Result<(), Error> {
    let s = &args.state;
    let preset = Preset::new(s.preset)?;
    granular_sim::protocol::bench::check_timed_steps(s.steps)?;
    let first = args.threads.first().copied().unwrap_or(1);
    let state = with_threads(first, || s.steady(&preset))?;
    for &threads in &args.threads {
        let mut sim = state.clone();
        let report = with_threads(threads, || {
            granular_sim::protocol::bench::time_steps(
                &mut sim,
                s.steps,
                threads,
                args.ledger == Ledger::On,
            )
        })?;
        print_bench(&report, args.json)?;
    }
    Ok(())
}

pub(crate) fn print_bench(
    report: &granular_sim::protocol::bench::BenchReport,
    json: bool,
) -> Result<(), Error> {
    if json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| SimError::Invalid(e.to_string()))?
        );
    } else {
        println!(
            "# granular bench: {} grains, {} steps, {} thread(s), ledger {}, pair loop {}\n\
             particle_steps_per_second {:.4e}\n\
             contacts_per_grain {:.3}\nneighbors_per_grain {:.2}\nneighbor_builds {}\nmu {:.4}\n\
             mu_contact {:.4}\npressure {:.4}\ncoordination {:.3}",
            report.particles,
            report.steps,
            report.threads,
            if report.ledger { "on" } else { "off" },
            report.pair_loop,
            report.particle_steps_per_second,
            report.contacts_per_grain,
            report.neighbors_per_grain,
            report.neighbor_builds,
            report.mu,
            report.mu_contact,
            report.pressure,
            report.coordination
        );
    }
    Ok(())
}

pub(crate) fn run_export(args: &ExportArgs) -> Result<(), Error> {
    if let Some(scene) = &args.scene {
        let scene = granular_sim::io::scene::Scene::read(scene)?;
        granular_sim::io::files::check_writable_folder(&args.out)?;
        let copies = match args.tile.as_deref() {
            None => [1, 1, 1],
            Some(&[x, y, z]) if x > 0 && y > 0 && z > 0 => [x, y, z],
            Some(other) => {
                return Err(crate::error::invalid(format!(
                    "--tile {other:?}: three counts, each at least 1"
                )));
            }
        };
        let manifest = with_threads(scene.threads, || {
            granular_sim::io::lammps::export_experiment(&scene, copies, &args.out)
        })?;
        let steps = manifest
            .points
            .last()
            .map_or(0, |p| p.measure_step + p.per_block * p.blocks as u64);
        println!(
            "wrote {}: {} grains, {} point(s), {steps} steps; run in that folder with `lmp -in \
             in.lammps -var plugin PATH/rgranplugin.so`, then `granular analyze {}`",
            args.out.display(),
            manifest.grains,
            manifest.points.len(),
            args.out.display()
        );
        return Ok(());
    }
    let s = &args.state;
    let preset = Preset::new(s.preset)?;
    granular_sim::protocol::bench::check_timed_steps(s.steps)?;
    granular_sim::io::files::check_writable_folder(&args.out)?;
    let sim = s.steady(&preset)?;
    granular_sim::protocol::bench::export_lammps(&sim, &preset, s.steps, &args.out)?;
    println!(
        "wrote {} and {}: run with `lmp -in in.lammps` in that folder",
        args.out.join("data.lammps").display(),
        args.out.join("in.lammps").display()
    );
    Ok(())
}

#[derive(clap::Args)]
pub(crate) struct ScalingArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: PresetName,
    /// Sizes (grains), each rounded to a tiling of the 1000-grain packing.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000")]
    pub(crate) sizes: Vec<usize>,
    /// Steps timed at each size.
    #[arg(long, default_value_t = 20)]
    pub(crate) steps: u64,
    /// Threads of the force loop.
    #[arg(long, default_value_t = 1)]
    pub(crate) threads: usize,
    /// The grains' numbering: tiled (each copy's together), mixed (at random, as a long run
    /// mixes them), sorted (mixed, then renumbered in spatial order as a run's sorts do).
    #[arg(long, value_parser = named::<ScalingOrder>(), default_value = "tiled")]
    pub(crate) order: ScalingOrder,
    /// One JSON object per size, one per line.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn run_scaling(args: &ScalingArgs) -> Result<(), Error> {
    let preset = Preset::new(args.preset)?;
    let rows = with_threads(args.threads, || {
        granular_sim::protocol::bench::scaling(
            &preset,
            granular_sim::protocol::bench::SCALING_BASE,
            &args.sizes,
            args.steps,
            args.order,
        )
    })?;
    if !args.json {
        println!(
            "# granular scaling: {} thread(s), {} steps each, grains {}\n| N | neighbour build, ns per grain | step, ns per grain | contacts per grain |\n|---|---|---|---|",
            args.threads,
            args.steps,
            args.order.name()
        );
    }
    for r in rows {
        if args.json {
            println!(
                "{}",
                serde_json::to_string(&r).map_err(|e| SimError::Invalid(e.to_string()))?
            );
        } else {
            println!(
                "| {} | {:.0} | {:.0} | {:.2} |",
                r.particles, r.build_ns_per_grain, r.step_ns_per_grain, r.contacts_per_grain
            );
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub(crate) struct AccuracyArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    pub(crate) preset: PresetName,
    /// Grains of the sheared packing.
    #[arg(long, default_value_t = 1000)]
    pub(crate) particles: usize,
    /// Strain of each shear run.
    #[arg(long, default_value_t = 1.0)]
    pub(crate) strain: f64,
    /// 300 grains, strain 0.2 (a minute).
    #[arg(long)]
    pub(crate) quick: bool,
    /// Threads of the force loop.
    #[arg(long, default_value_t = 1)]
    pub(crate) threads: usize,
    /// Folder for accuracy.json, accuracy.md and the plots.
    #[arg(long, default_value = "runs/accuracy")]
    pub(crate) out: std::path::PathBuf,
}

pub(crate) fn run_accuracy(args: &AccuracyArgs) -> Result<(), Error> {
    use granular_sim::protocol::accuracy;
    let preset = Preset::new(args.preset)?;
    let (particles, strain) = if args.quick {
        (300, 0.2)
    } else {
        (args.particles, args.strain)
    };
    granular_sim::io::files::check_writable_folder(&args.out)?;
    let collisions = accuracy::collisions(&preset, &accuracy::DT_FRACTIONS)?;
    let shear = with_threads(args.threads, || -> Result<_, Error> {
        Ok(accuracy::shear(
            &preset,
            particles,
            strain,
            &accuracy::DT_FRACTIONS,
            &accuracy::SKINS,
        )?)
    })?;
    crate::report::accuracy::write(&args.out, &collisions, &shear)?;
    println!(
        "# granular accuracy: {} grains, strain {strain} per run, {} thread(s); written to {}\n{}",
        particles,
        args.threads,
        args.out.display(),
        crate::report::accuracy::markdown(&collisions, &shear)
    );
    Ok(())
}
