//! `granular`: the command line of the granular shear-flow simulator. Argument parsing here;
//! the runs are `granular_sim`'s, the reproduction's analysis `verification`'s, and the report
//! writers (Markdown, CSV, JSON, PNG) this crate's own modules.

mod accuracy;
mod error;
mod fit;
mod plot;
mod progress;
mod reproduce;
mod sweep;
mod transient;

use clap::{Parser, Subcommand};
use error::{Error, invalid};
use fit::{FitModel, FitRequest, LossChoice};
use granular_core::{ContactLaw, DampingModel, NormalModel, RestitutionTarget, TangentialModel};
use granular_sim::SimError;
use granular_sim::boundary::BoundaryKind;
use granular_sim::collide::{Collision, CollisionReport, Partner, TimeStep, collide};
use granular_sim::law_choice::{
    AttractionChoice, DampingChoice, FrameChoice, LawSpec, LawVisitor, NormalChoice,
    TangentialChoice,
};
use granular_sim::names::Named;
use granular_sim::presets::{Preset, PresetName};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "granular",
    version,
    about = "DEM of granular friction in rapid shear"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Binary collisions: restitution, duration, spin and the energy ledger of each impact.
    Collide(CollideArgs),
    /// Fit a model (eq10, eq11, mu-linear, mu-jop, power, power2) to two columns of a CSV file.
    Fit(FitArgs),
    /// Prepare a packing at P = 1, shear it at constant normal stress (Lees-Edwards), measure.
    Shear(ShearArgs),
    /// A sweep in I, each point started from the previous state: table, CSV, JSON and plots.
    Sweep(SweepArgs),
    /// Rough walls: pre-shear at a slow rate, step to a fast one, Eq. 6 against Eq. 7 in the
    /// middle layer (the paper's Fig. 4b and 4c).
    Transient(TransientArgs),
    /// The paper's findings: sweeps of DS1, DS2, DS3, the transient and the fits; figures like
    /// the paper's, CSV, JSON and REPRODUCTION.md in one folder.
    Reproduce(ReproduceArgs),
    /// Time S steps of steady Lees-Edwards shear at constant volume (the state export-lammps
    /// writes): particle-steps per second, contacts per grain, mu, P, Z.
    Bench(BenchArgs),
    /// Write data.lammps and in.lammps for LAMMPS to run the same S steps of the same system.
    ExportLammps(ExportArgs),
    /// Speed against error: dt from t_c/10 to t_c/200 and skins from 0.025 d to 0.4 d on a
    /// sheared DS1 packing, and binary collisions; tables, JSON and Pareto plots.
    Accuracy(AccuracyArgs),
    /// Cost of a neighbour build and of a step per grain against N (a prepared 1000-grain
    /// packing tiled to each size, sheared at I = 0.1).
    Scaling(ScalingArgs),
}

#[derive(clap::Args)]
struct AccuracyArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: PresetName,
    /// Grains of the sheared packing.
    #[arg(long, default_value_t = 1000)]
    particles: usize,
    /// Strain of each shear run.
    #[arg(long, default_value_t = 1.0)]
    strain: f64,
    /// 300 grains, strain 0.2 (a minute).
    #[arg(long)]
    quick: bool,
    /// Threads of the force loop.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Folder for accuracy.json, accuracy.md and the plots.
    #[arg(long, default_value = "runs/accuracy")]
    out: std::path::PathBuf,
}

#[derive(clap::Args)]
struct ScalingArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: PresetName,
    /// Sizes (grains), each rounded to a tiling of the 1000-grain packing.
    #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000")]
    sizes: Vec<usize>,
    /// Steps timed at each size.
    #[arg(long, default_value_t = 20)]
    steps: u64,
    /// Threads of the force loop.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// One JSON object per size, one per line.
    #[arg(long)]
    json: bool,
}

fn run_accuracy(args: &AccuracyArgs) -> Result<(), Error> {
    use granular_sim::accuracy;
    let preset = Preset::new(args.preset)?;
    let (particles, strain) = if args.quick {
        (300, 0.2)
    } else {
        (args.particles, args.strain)
    };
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
    crate::accuracy::write(&args.out, &collisions, &shear)?;
    println!(
        "# granular accuracy: {} grains, strain {strain} per run, {} thread(s); written to {}\n{}",
        particles,
        args.threads,
        args.out.display(),
        crate::accuracy::markdown(&collisions, &shear)
    );
    Ok(())
}

fn run_scaling(args: &ScalingArgs) -> Result<(), Error> {
    let preset = Preset::new(args.preset)?;
    let rows = with_threads(args.threads, || {
        granular_sim::bench::scaling(&preset, &args.sizes, args.steps)
    })?;
    if !args.json {
        println!(
            "# granular scaling: {} thread(s), {} steps each\n| N | neighbour build, ns per grain | step, ns per grain | contacts per grain |\n|---|---|---|---|",
            args.threads, args.steps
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
struct StateArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: PresetName,
    /// Number of grains.
    #[arg(long, default_value_t = 1000)]
    particles: usize,
    /// Steps to time (or for LAMMPS to run).
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Inertial number of the steady shear.
    #[arg(long, default_value_t = 0.1)]
    inertial: f64,
    /// Packing seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Checkpoint of the steady state: read when the file exists (its grain count must match),
    /// written after preparing it otherwise, so that repeated runs skip the preparation.
    #[arg(long)]
    state: Option<std::path::PathBuf>,
}

impl StateArgs {
    /// The steady state, from the checkpoint when there is one.
    fn steady(&self, preset: &Preset) -> Result<granular_sim::runner::PresetSimulation, SimError> {
        let prepare =
            || granular_sim::bench::steady_state(preset, self.particles, self.seed, self.inertial);
        let Some(path) = &self.state else {
            return prepare();
        };
        if path.exists() {
            let sim = granular_sim::runner::PresetSimulation::load(path)?;
            if sim.grains().len() != self.particles || *sim.law() != preset.law()? {
                return Err(SimError::Invalid(format!(
                    "state {} holds {} grains of another run; --particles {} --preset {} asked \
                     (delete the file to prepare it afresh)",
                    path.display(),
                    sim.grains().len(),
                    self.particles,
                    self.preset
                )));
            }
            return Ok(sim);
        }
        let sim = prepare()?;
        if let Some(folder) = path.parent().filter(|f| !f.as_os_str().is_empty()) {
            std::fs::create_dir_all(folder).map_err(|e| SimError::Output {
                path: folder.display().to_string(),
                message: e.to_string(),
            })?;
        }
        sim.save(path)?;
        Ok(sim)
    }
}

#[derive(clap::Args)]
struct BenchArgs {
    #[command(flatten)]
    state: StateArgs,
    /// Threads for the force loop; a list (1,2) times each from the same state.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    threads: Vec<usize>,
    /// One JSON object per thread count, one per line.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct ExportArgs {
    #[command(flatten)]
    state: StateArgs,
    /// Folder for data.lammps and in.lammps.
    #[arg(long)]
    out: std::path::PathBuf,
}

fn run_bench(args: &BenchArgs) -> Result<(), Error> {
    let s = &args.state;
    let preset = Preset::new(s.preset)?;
    let first = args.threads.first().copied().unwrap_or(1);
    let state = with_threads(first, || s.steady(&preset))?;
    for &threads in &args.threads {
        let mut sim = state.clone();
        let report = with_threads(threads, || {
            granular_sim::bench::time_steps(&mut sim, s.steps, threads)
        })?;
        print_bench(&report, args.json)?;
    }
    Ok(())
}

fn print_bench(report: &granular_sim::bench::BenchReport, json: bool) -> Result<(), Error> {
    if json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| SimError::Invalid(e.to_string()))?
        );
    } else {
        println!(
            "# granular bench: {} grains, {} steps, {} thread(s)\nparticle_steps_per_second {:.4e}\n\
             contacts_per_grain {:.3}\nneighbors_per_grain {:.2}\nneighbor_builds {}\nmu {:.4}\n\
             mu_contact {:.4}\npressure {:.4}\ncoordination {:.3}",
            report.particles,
            report.steps,
            report.threads,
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

fn run_export(args: &ExportArgs) -> Result<(), Error> {
    let s = &args.state;
    let preset = Preset::new(s.preset)?;
    let sim = s.steady(&preset)?;
    granular_sim::bench::export_lammps(&sim, &preset, s.steps, &args.out)?;
    println!(
        "wrote {} and {}: run with `lmp -in in.lammps` in that folder",
        args.out.join("data.lammps").display(),
        args.out.join("in.lammps").display()
    );
    Ok(())
}

#[derive(clap::Args)]
struct ReproduceArgs {
    /// Quick (the default): 500 grains, I from 0.01 to 1, about 6 minutes on 2 cores.
    #[arg(long, conflicts_with = "full")]
    quick: bool,
    /// Full: 10,000 grains, I from 0.001 to 1; a day or more on 2 cores (README); resumes
    /// from the checkpoints in the run folder.
    #[arg(long)]
    full: bool,
    /// Run folder (default runs/reproduce-quick or runs/reproduce-full).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Threads (the presets and the transient run side by side on them).
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

fn run_reproduce(args: &ReproduceArgs) -> Result<(), Error> {
    use verification::{Plan, collect};
    let (plan, name) = if args.full {
        (Plan::full(), "full")
    } else {
        (Plan::quick(), "quick")
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from(format!("runs/reproduce-{name}")));
    let bar = progress::bar(
        "reproduce",
        (plan.presets.len() * plan.inertial.len() + 1) as u64,
        args.quiet,
    );
    let started = std::time::Instant::now();
    let checkpoints = out.join("checkpoints");
    let data = with_threads(args.threads, || {
        collect(&plan, Some(&checkpoints), &|message| {
            bar.inc(1);
            bar.println(message);
        })
    })?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let report = reproduce::write(&out, &data, seconds)?;
    println!("{report}");
    println!("(written to {})", out.display());
    Ok(())
}

#[derive(clap::Args)]
struct TransientArgs {
    /// Preset (ds1, ds2, ds3; the paper used ds1).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: PresetName,
    /// Inertial number of the pre-shear (default 0.001; 0.01 with --quick).
    #[arg(long)]
    from: Option<f64>,
    /// Inertial number after the step.
    #[arg(long, default_value_t = 0.5)]
    to: f64,
    /// Quick: 1000 grains, from I = 0.01.
    #[arg(long)]
    quick: bool,
    /// Number of grains, walls included (default 1000 quick, 4000 otherwise).
    #[arg(long)]
    particles: Option<usize>,
    /// Strain recorded after the step.
    #[arg(long, default_value_t = 4.0)]
    strain: f64,
    /// Global damping rate (1/time) on the grains and the top wall.
    #[arg(long, default_value_t = 0.05)]
    damping: f64,
    /// Drag rate (1/time) on the top wall's vertical motion.
    #[arg(long, default_value_t = 1.0)]
    wall_drag: f64,
    #[command(flatten)]
    common: RunArgs,
}

/// Seed, run folder and threads, shared by the long-running commands.
#[derive(clap::Args)]
struct RunArgs {
    /// Packing seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Run folder (default runs/COMMAND-PRESET).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Threads for the force loop (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

impl RunArgs {
    fn folder(&self, command: &str, preset: PresetName) -> std::path::PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| std::path::PathBuf::from(format!("runs/{command}-{preset}")))
    }
}

fn run_transient(args: &TransientArgs) -> Result<(), Error> {
    use granular_sim::transient::TransientRun;
    use verification::transient::transient;
    let preset = Preset::new(args.preset)?;
    let mut run =
        TransientRun::paper(
            args.particles
                .unwrap_or(if args.quick { 1000 } else { 4000 }),
        );
    run.from = args.from.unwrap_or(if args.quick { 0.01 } else { 0.001 });
    run.to = args.to;
    run.strain = args.strain;
    run.seed = args.common.seed;
    run.global_damping = args.damping;
    run.wall_drag = args.wall_drag;
    let out = args.common.folder("transient", preset.name);
    let report = with_threads(args.common.threads, || transient(&preset, &run))?;
    print!("{}", transient::write(&report, &out)?);
    Ok(())
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: PresetName,
    /// Inertial numbers (default log-spaced from 0.01 to 1).
    #[arg(long, value_delimiter = ',')]
    inertial: Option<Vec<f64>>,
    /// A quick sweep: 300 grains, I = 0.01, 0.03, 0.1, 0.3, 1, strain 2 per point.
    #[arg(long)]
    quick: bool,
    /// Number of grains (default 300 quick, 1000 otherwise).
    #[arg(long)]
    particles: Option<usize>,
    /// Strain measured per point (default 2 quick, 5 otherwise).
    #[arg(long)]
    strain: Option<f64>,
    #[command(flatten)]
    common: RunArgs,
}

fn run_sweep(args: &SweepArgs) -> Result<(), Error> {
    use granular_sim::shear::ShearRun;
    let preset = Preset::new(args.preset)?;
    let inertial = args.inertial.clone().unwrap_or_else(|| {
        if args.quick {
            vec![0.01, 0.03, 0.1, 0.3, 1.0]
        } else {
            (0..9)
                .map(|k| 10f64.powf(-2.0 + 0.25 * f64::from(k)))
                .collect()
        }
    });
    let template = ShearRun {
        particles: args
            .particles
            .unwrap_or(if args.quick { 300 } else { 1000 }),
        inertial: 0.0,
        transient_strain: 1.0,
        strain: args.strain.unwrap_or(if args.quick { 2.0 } else { 5.0 }),
        blocks: 5,
        seed: args.common.seed,
        dt_fraction: 0.02,
    };
    let out = args.common.folder("sweep", preset.name);
    let table = with_threads(args.common.threads, || {
        sweep::sweep(&preset, &inertial, &template, &out)
    })?;
    print!("{table}");
    Ok(())
}

#[derive(clap::Args)]
struct ShearArgs {
    /// A TOML scene (see granular_sim::scene::Scene for keys and defaults); flags override it.
    #[arg(long)]
    scene: Option<std::path::PathBuf>,
    /// Preset (ds1, ds2, ds3).
    #[arg(long, value_parser = named::<PresetName>())]
    preset: Option<PresetName>,
    /// Target inertial number.
    #[arg(long)]
    inertial: Option<f64>,
    /// Number of grains.
    #[arg(long)]
    particles: Option<usize>,
    /// Strain measured over (after the transient).
    #[arg(long)]
    strain: Option<f64>,
    /// Blocks of the block averages.
    #[arg(long)]
    blocks: Option<usize>,
    /// Packing seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Time step as a fraction of the contact time at the confining pressure.
    #[arg(long)]
    dt_fraction: Option<f64>,
    /// Threads for the force loop (results do not depend on it).
    #[arg(long)]
    threads: Option<usize>,
    /// Boundary: lees-edwards (periodic, sheared images) or walls (rough walls, measured in the
    /// middle layer).
    #[arg(long, value_parser = named::<BoundaryKind>())]
    boundary: Option<BoundaryKind>,
    /// Run folder: the resolved scene (scene.toml), checkpoints (checkpoint.json), the summary
    /// (summary.json) and the layer profiles (profile.csv) go there.
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Continue the run in DIR from its checkpoint (bit-identical to an uninterrupted run).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out"])]
    resume: Option<std::path::PathBuf>,
    /// Seconds of wall time between checkpoints (with --out or --resume).
    #[arg(long, default_value_t = 60.0)]
    checkpoint_every: f64,
    /// Stop after writing this many checkpoints, as if interrupted (to test --resume).
    #[arg(long, hide = true)]
    halt_after: Option<usize>,
    /// Write a LAMMPS-style dump (dump.lammpstrj in the run folder) every EVERY steps.
    #[arg(long, value_name = "EVERY")]
    dump: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// One JSON summary object.
    #[arg(long)]
    json: bool,
}

/// A parser of a [`Named`] choice: its names in the help and in completions, and the choice's
/// own error (the value and the names) otherwise.
fn named<T: Named + Send + Sync + Clone>() -> NamedParser<T> {
    NamedParser(std::marker::PhantomData)
}

/// See [`named`].
#[derive(Clone)]
struct NamedParser<T>(std::marker::PhantomData<T>);

impl<T: Named + Send + Sync + Clone> clap::builder::TypedValueParser for NamedParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let flag = arg.map_or(String::new(), |a| format!("{a}: "));
        let parsed = value
            .to_str()
            .ok_or_else(|| format!("{value:?} is not UTF-8"))
            .and_then(T::parse);
        parsed.map_err(|message| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                format!("{flag}{message}\n"),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(
        &self,
    ) -> Option<Box<dyn Iterator<Item = clap::builder::PossibleValue> + '_>> {
        Some(Box::new(
            T::NAMES
                .iter()
                .map(|n| clap::builder::PossibleValue::new(*n)),
        ))
    }
}

/// Run `work` on a pool of `threads` threads.
fn with_threads<R: Send, E: From<SimError> + Send>(
    threads: usize,
    work: impl FnOnce() -> Result<R, E> + Send,
) -> Result<R, E> {
    if threads == 0 {
        return Err(SimError::Invalid("--threads 0: at least one thread is needed".into()).into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Invalid(format!("--threads {threads}: {e}")))?;
    pool.install(work)
}

fn output_error(path: &std::path::Path, e: impl ToString) -> SimError {
    SimError::output(path, e.to_string())
}

fn write_file(dir: &std::path::Path, name: &str, text: &str) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| output_error(dir, e))?;
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| output_error(&path, e))?;
    Ok(())
}

fn write_profile(
    dir: &std::path::Path,
    profile: &[granular_sim::shear::ProfileRow],
) -> Result<(), Error> {
    let path = dir.join("profile.csv");
    let mut writer = csv::Writer::from_path(&path).map_err(|e| output_error(&path, e))?;
    for row in profile {
        writer.serialize(row).map_err(|e| output_error(&path, e))?;
    }
    writer.flush().map_err(|e| output_error(&path, e))?;
    Ok(())
}

fn run_shear(args: &ShearArgs) -> Result<(), Error> {
    use granular_sim::runner::{Monitor, Outcome, ShearCheckpoint, drive, load_checkpoint};
    use granular_sim::scene::Scene;
    use granular_sim::shear::{ShearState, flat_json, prepare};
    let mut scene = match (&args.scene, &args.resume) {
        (Some(path), _) => Scene::read(path)?,
        (None, Some(dir)) => Scene::read(&dir.join("scene.toml"))?,
        (None, None) => Scene::default(),
    };
    if let Some(v) = args.preset {
        scene.preset = v;
    }
    if let Some(v) = args.boundary {
        scene.boundary = v;
    }
    scene.inertial = args.inertial.unwrap_or(scene.inertial);
    scene.particles = args.particles.unwrap_or(scene.particles);
    scene.strain = args.strain.unwrap_or(scene.strain);
    scene.blocks = args.blocks.unwrap_or(scene.blocks);
    scene.seed = args.seed.unwrap_or(scene.seed);
    scene.dt_fraction = args.dt_fraction.unwrap_or(scene.dt_fraction);
    scene.threads = args.threads.unwrap_or(scene.threads);
    scene.validate()?;
    let preset = Preset::new(scene.preset)?;
    let out = args.resume.clone().or_else(|| args.out.clone());
    if args.dump.is_some() && out.is_none() {
        return Err(invalid(
            "--dump needs a run folder (--out DIR) to write dump.lammpstrj into",
        ));
    }
    if !(args.checkpoint_every.is_finite() && args.checkpoint_every >= 0.0) {
        return Err(invalid(format!(
            "--checkpoint-every {} must be a number of seconds >= 0",
            args.checkpoint_every
        )));
    }
    if let Some(dir) = &out
        && args.resume.is_none()
    {
        write_file(dir, "scene.toml", &scene.to_toml()?)?;
    }
    let run = scene.run();
    let (summary, profile) = if scene.boundary == BoundaryKind::Walls {
        if args.resume.is_some() || args.dump.is_some() {
            return Err(invalid(
                "--resume and --dump are implemented for the lees-edwards boundary only",
            ));
        }
        with_threads(scene.threads, || {
            granular_sim::transient::shear_walls(&preset, &run, 0.3, 3.0)
        })?
    } else {
        let mut monitor = Monitor::quiet();
        monitor.progress = Box::new(progress::Bar(progress::bar("shear", 1000, args.quiet)));
        monitor.checkpoint_every = std::time::Duration::from_secs_f64(args.checkpoint_every);
        monitor.halt_after = args.halt_after;
        if let Some(dir) = &out {
            monitor.checkpoint = Some(dir.join("checkpoint.json"));
            if let Some(every) = args.dump {
                monitor.dump = Some(granular_sim::dump::Dump::open(
                    &dir.join("dump.lammpstrj"),
                    every,
                    args.resume.is_some(),
                )?);
            }
        }
        let outcome = with_threads(scene.threads, || {
            let (mut sim, mut state) = match &args.resume {
                Some(dir) => {
                    let ShearCheckpoint { sim, state } =
                        load_checkpoint(&dir.join("checkpoint.json"))?;
                    (sim, state)
                }
                None => {
                    let mut sim = prepare(&preset, run.particles, run.seed, run.dt_fraction)?;
                    let state = ShearState::begin(&mut sim, &run, &preset)?;
                    (sim, state)
                }
            };
            let outcome = drive(&mut sim, &mut state, &mut monitor)?;
            Ok::<_, SimError>((outcome, state.profile()))
        })?;
        match outcome {
            (Outcome::Finished(summary), profile) => (*summary, profile),
            (Outcome::Halted, _) => {
                eprintln!(
                    "granular shear: halted after {} checkpoint(s); continue with --resume {}",
                    args.halt_after.unwrap_or(0),
                    out.as_deref()
                        .unwrap_or(std::path::Path::new("."))
                        .display()
                );
                return Ok(());
            }
        }
    };
    let value = flat_json(&summary);
    if let Some(dir) = &out {
        write_file(dir, "summary.json", &format!("{value:#}\n"))?;
        write_profile(dir, &profile)?;
    }
    if args.json {
        println!("{value}");
    } else if let Some(object) = value.as_object() {
        println!(
            "# granular shear: preset {}, {} grains, I = {}, strain {}, boundary {}",
            preset.name, run.particles, run.inertial, run.strain, scene.boundary
        );
        for (key, v) in object.iter().filter(|(k, _)| !k.ends_with("_err")) {
            match object.get(&format!("{key}_err")) {
                Some(e) => println!("{key:<28} {v:<24} +- {e}"),
                None => println!("{key:<28} {v}"),
            }
        }
    }
    Ok(())
}

#[derive(clap::Args)]
struct FitArgs {
    /// The model.
    #[arg(value_enum)]
    model: FitModel,
    /// CSV file with a header row.
    file: std::path::PathBuf,
    /// x column, by name or 0-based index (default: the first).
    #[arg(long)]
    x: Option<String>,
    /// y column, by name or 0-based index (default: the second).
    #[arg(long)]
    y: Option<String>,
    /// Loss: least squares, or a robust Huber or Cauchy loss.
    #[arg(long, value_enum, default_value = "squares")]
    loss: LossChoice,
    /// Width of the break of power2 in ln x (0: sharp corner).
    #[arg(long, default_value_t = 0.0)]
    smoothness: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Draw data and fit into this PNG.
    #[arg(long)]
    plot: Option<std::path::PathBuf>,
}

#[derive(clap::Args)]
struct CollideArgs {
    /// Take the law and grains of these presets (comma list of ds1, ds2, ds3); other flags
    /// override them.
    #[arg(long, value_delimiter = ',', value_parser = named::<PresetName>(), default_value = "ds1")]
    preset: Vec<PresetName>,
    /// Diameter of grain 1 (default: the preset's small diameter).
    #[arg(long)]
    d1: Option<f64>,
    /// Diameter of grain 2 (default: the preset's small diameter).
    #[arg(long)]
    d2: Option<f64>,
    /// Grain density (default: the preset's).
    #[arg(long)]
    density: Option<f64>,
    /// Hit a flat wall of infinite mass instead of grain 2.
    #[arg(long)]
    wall: bool,
    /// Normal model.
    #[arg(long, value_parser = named::<NormalChoice>(), default_value = "hertz")]
    normal: NormalChoice,
    /// Damping model.
    #[arg(long, value_parser = named::<DampingChoice>(), default_value = "viscoelastic")]
    damping: DampingChoice,
    /// Tangential model.
    #[arg(long, value_parser = named::<TangentialChoice>(), default_value = "history")]
    tangential: TangentialChoice,
    /// Normal stiffness Kn (LAMMPS convention).
    #[arg(long)]
    kn: Option<f64>,
    /// Tangential stiffness Kt (default 2/7 Kn).
    #[arg(long)]
    kt: Option<f64>,
    /// gamma_n (viscoelastic, linear).
    #[arg(long)]
    gamma_n: Option<f64>,
    /// alpha of Tsuji damping.
    #[arg(long)]
    alpha: Option<f64>,
    /// gamma_t.
    #[arg(long)]
    gamma_t: Option<f64>,
    /// Grain friction mu_p.
    #[arg(long)]
    mu_p: Option<f64>,
    /// Set the damping from this restitution of a grain-1/grain-2 pair at --v-ref.
    #[arg(long)]
    restitution: Option<f64>,
    /// Reference impact speed of --restitution.
    #[arg(long, default_value_t = 0.1)]
    v_ref: f64,
    /// Normal impact speeds (comma list).
    #[arg(long, value_delimiter = ',', default_value = "0.01,0.1,1")]
    vn: Vec<f64>,
    /// Tangential impact speeds at the contact point (comma list).
    #[arg(long, value_delimiter = ',', default_value = "0")]
    vt: Vec<f64>,
    /// Absolute time step.
    #[arg(long, conflicts_with = "dt_fraction")]
    dt: Option<f64>,
    /// Time step as a fraction of the elastic contact time at each impact speed.
    #[arg(long, default_value_t = 0.01)]
    dt_fraction: f64,
    /// Whether the damped normal force may pull before separation (clamp: LAMMPS limit_damping).
    #[arg(long, value_parser = named::<AttractionChoice>(), default_value = "clamp")]
    attraction: AttractionChoice,
    /// How the history is carried into a new tangent plane.
    #[arg(long, value_parser = named::<FrameChoice>(), default_value = "project")]
    frame: FrameChoice,
    /// Also run at dt/2 and report Richardson-extrapolated e_n and duration.
    #[arg(long)]
    extrapolate: bool,
    /// One JSON object per impact.
    #[arg(long)]
    json: bool,
}

struct Impacts<'a> {
    collisions: &'a [Collision],
    extrapolate: bool,
}

impl LawVisitor for Impacts<'_> {
    type Output = Vec<(CollisionReport, Option<(f64, f64)>)>;
    fn visit<N: NormalModel, D: DampingModel, T: TangentialModel>(
        self,
        law: ContactLaw<N, D, T>,
    ) -> Result<Self::Output, SimError> {
        let mut out = Vec::with_capacity(self.collisions.len());
        for collision in self.collisions {
            let report = collide(law, collision)?;
            let extrapolated = if self.extrapolate {
                let halved = Collision {
                    time_step: TimeStep::Absolute(0.5 * report.dt),
                    ..*collision
                };
                let fine = collide(law, &halved)?;
                Some((
                    (4.0 * fine.e_n - report.e_n) / 3.0,
                    (4.0 * fine.contact_duration - report.contact_duration) / 3.0,
                ))
            } else {
                None
            };
            out.push((report, extrapolated));
        }
        Ok(out)
    }
}

fn run_collide(args: &CollideArgs) -> Result<(), Error> {
    let presets = args
        .preset
        .iter()
        .map(|name| Preset::new(*name))
        .collect::<Result<Vec<_>, _>>()?;
    for preset in presets {
        run_preset(args, preset)?;
    }
    Ok(())
}

fn run_preset(args: &CollideArgs, preset: Preset) -> Result<(), Error> {
    let p = preset.parameters;
    let d1 = args.d1.unwrap_or(preset.small_diameter);
    let d2 = args.d2.unwrap_or(preset.small_diameter);
    let density = args.density.unwrap_or(preset.density);
    let kn = args.kn.unwrap_or(p.kn);
    let damping_parameter = match args.damping {
        DampingChoice::Tsuji => match (args.alpha, args.restitution) {
            (Some(alpha), _) => alpha,
            (None, Some(_)) => 0.0,
            (None, None) => {
                return Err(invalid("--damping tsuji needs --alpha or --restitution"));
            }
        },
        _ => args.gamma_n.unwrap_or(p.gamma_n),
    };
    let mass = |d: f64| density * std::f64::consts::PI * d * d * d / 6.0;
    let (m_eff, r_eff) = if args.wall {
        (mass(d1), 0.5 * d1)
    } else {
        (
            mass(d1) * mass(d2) / (mass(d1) + mass(d2)),
            0.25 * d1 * d2 / (d1 + d2),
        )
    };
    let spec = LawSpec {
        normal: args.normal,
        damping: args.damping,
        tangential: args.tangential,
        kn,
        kt: args
            .kt
            .unwrap_or(granular_core::LammpsParameters::default_kt(kn)),
        damping_parameter,
        gamma_t: args.gamma_t.unwrap_or(p.gamma_t),
        friction: args.mu_p.unwrap_or(p.xmu),
        attraction: args.attraction,
        frame: args.frame,
        restitution: args.restitution.map(|e| RestitutionTarget {
            restitution: e,
            impact_speed: args.v_ref,
            effective_mass: m_eff,
            effective_radius: r_eff,
        }),
    };
    let time_step = match args.dt {
        Some(dt) => TimeStep::Absolute(dt),
        None => TimeStep::FractionOfContact(args.dt_fraction),
    };
    let mut collisions = Vec::new();
    for &vn in &args.vn {
        for &vt in &args.vt {
            collisions.push(Collision {
                diameter_1: d1,
                diameter_2: d2,
                density,
                partner: if args.wall {
                    Partner::Wall
                } else {
                    Partner::Sphere
                },
                normal_speed: vn,
                tangential_speed: vt,
                time_step,
            });
        }
    }
    let reports = spec.visit(Impacts {
        collisions: &collisions,
        extrapolate: args.extrapolate,
    })?;
    if args.json {
        for (report, extrapolated) in &reports {
            let mut value =
                serde_json::to_value(report).map_err(|e| SimError::Invalid(e.to_string()))?;
            if let Some(object) = value.as_object_mut() {
                object.insert("preset".into(), preset.name.name().into());
                if let Some((e_n, duration)) = extrapolated {
                    object.insert("e_n_extrapolated".into(), (*e_n).into());
                    object.insert("contact_duration_extrapolated".into(), (*duration).into());
                }
            }
            println!("{value}");
        }
    } else {
        println!(
            "# preset {} | {:?} + {:?} + {:?} | attraction {:?} | d1 {d1} d2 {d2} density {density}{}",
            preset.name,
            spec.normal,
            spec.damping,
            spec.tangential,
            spec.attraction,
            if args.wall { " | against a wall" } else { "" }
        );
        println!(
            "{:>9} {:>9} {:>9} {:>9} {:>12} {:>12} {:>11} {:>11} {:>11} {:>10}",
            "v_n",
            "v_t",
            "e_n",
            "e_t",
            "duration",
            "max_overlap",
            "viscous_n",
            "viscous_t",
            "sliding",
            "residual%"
        );
        for (r, _) in &reports {
            println!(
                "{:>9.4} {:>9.4} {:>9.5} {:>9} {:>12.5e} {:>12.5e} {:>11.4e} {:>11.4e} {:>11.4e} {:>10.2e}",
                r.v_n,
                r.v_t,
                r.e_n,
                r.e_t.map_or("-".to_string(), |e| format!("{e:.5}")),
                r.contact_duration,
                r.max_overlap,
                r.normal_viscous,
                r.tangential_viscous,
                r.coulomb_sliding,
                100.0 * r.residual_fraction
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Collide(args) => run_collide(args),
        Command::Shear(args) => run_shear(args),
        Command::Sweep(args) => run_sweep(args),
        Command::Transient(args) => run_transient(args),
        Command::Reproduce(args) => run_reproduce(args),
        Command::Bench(args) => run_bench(args),
        Command::ExportLammps(args) => run_export(args),
        Command::Accuracy(args) => run_accuracy(args),
        Command::Scaling(args) => run_scaling(args),
        Command::Fit(args) => fit::run(&FitRequest {
            model: args.model,
            file: args.file.clone(),
            x: args.x.clone(),
            y: args.y.clone(),
            loss: args.loss,
            smoothness: args.smoothness,
            json: args.json,
            plot: args.plot.clone(),
        })
        .map(|text| print!("{text}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("granular: error: {error}");
            ExitCode::FAILURE
        }
    }
}
